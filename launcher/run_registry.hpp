// Which Fast DDS files in /dev/shm belong to which run, kept where they are (/dev/shm/ddsrl-runs,
// a tmpfs with their lifetime), so that no run's files outlive it even when its launcher was
// SIGKILLed: the next launch, `launch --resume` and `ddsrl clean` remove the files of runs whose
// launcher is gone, and only those (a file is removed only when Fast DDS's own lock test says
// nobody holds it, so a live run's files are never touched; see launcher/shm_cleanup.hpp).
//
// One entry per run: <run>.json with the run's domain, its launcher's pid and start time (so a
// reused pid is not mistaken for the launcher) and the lock files seen held by the run's
// processes. Not thread-safe; several launchers may share the folder (each writes its own entry,
// atomically).
#pragma once

#include <sys/types.h>

#include <set>
#include <string>
#include <vector>

namespace ddsrl::launcher {

class RunRegistry {
 public:
  // The folder (created when missing); `folder` is for tests.
  explicit RunRegistry(std::string folder = "/dev/shm/ddsrl-runs");

  // This process's run: records it with `files` (lock file names), replacing its entry, and
  // its `scratch` folder if it has one (a benchmark's /tmp/ddsrl-bench-XXXXXX: removed with
  // the files when the process is gone without forgetting its entry, i.e. was killed).
  // Errors are ignored (the registry is a safety net, never a reason to stop a run).
  void record(const std::string& run, int domain, const std::set<std::string>& files,
              const std::string& scratch = "") const;
  // Removes the entry of `run` (after its files were cleaned).
  void forget(const std::string& run) const;

  struct Cleaned {
    std::vector<std::string> runs;  // dead runs whose entries were removed
    int files = 0;                  // Fast DDS files removed
    int scratch_folders = 0;        // dead benchmarks' folders removed
    // Entries that could not be read ("NAME.json: why"), dropped with their files left alone.
    std::vector<std::string> unreadable;
  };
  // Removes the abandoned files of every run whose launcher is gone, and their entries.
  Cleaned clean_dead_runs() const;

 private:
  std::string folder_;
};

// Whether `path` may be removed as a dead run's scratch folder: exactly /tmp/ddsrl-bench-XXXXXX
// (mkdtemp's six characters, nothing else: an entry is a file in a shared tmpfs, and what it
// names is removed recursively), a folder and not a link, owned by this user, and marked by a
// process (mark_scratch_folder) that is gone.
bool is_scratch_folder(const std::string& path);
// Records this process as the owner of scratch folder `path` (its .owner file).
void mark_scratch_folder(const std::string& path);

// The start time of process `pid` in clock ticks since boot (/proc/PID/stat field 22), or -1
// when there is no such process: with the pid, it names one process for ever.
long long process_start_time(pid_t pid);

}  // namespace ddsrl::launcher
