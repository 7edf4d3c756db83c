#include "fleet/shm_cleanup.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>

namespace ddsrl::fleet {
namespace {
const std::filesystem::path kShm = "/dev/shm";

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }
bool ends_with(const std::string& s, const std::string& p) {
  return s.size() >= p.size() && s.compare(s.size() - p.size(), p.size(), p) == 0;
}

// True when nobody holds the lock file: its owner is gone.
bool abandoned(const std::filesystem::path& lock_file) {
  const int fd = open(lock_file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool free = flock(fd, LOCK_EX | LOCK_NB) == 0;
  close(fd);  // releases the lock if we took it
  return free;
}
}  // namespace

std::set<std::string> shm_entries() {
  std::set<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(kShm, ec)) names.insert(e.path().filename().string());
  return names;
}

int remove_abandoned_fastdds_files(const std::set<std::string>& before) {
  int removed = 0;
  std::error_code ec;
  for (const std::string& name : shm_entries()) {
    // A segment "fastrtps_X" (a participant's, or a port's "fastrtps_portN") comes with its
    // lock "fastrtps_X_el" and, for ports, the semaphore "sem.fastrtps_X_mutex".
    if (!starts_with(name, "fastrtps_") || !ends_with(name, "_el") || before.count(name)) continue;
    const std::string segment = name.substr(0, name.size() - 3);
    if (!abandoned(kShm / name)) continue;
    for (const std::string& f : {segment, name, "sem." + segment + "_mutex"}) {
      if (!before.count(f) && std::filesystem::remove(kShm / f, ec)) ++removed;
    }
  }
  return removed;
}

}  // namespace ddsrl::fleet
