#include "launcher/shm_cleanup.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>
#include <vector>

namespace ddsrl::launcher {
namespace {
const std::filesystem::path kShm = "/dev/shm";

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }
bool ends_with(const std::string& s, const std::string& p) {
  return s.size() >= p.size() && s.compare(s.size() - p.size(), p.size(), p) == 0;
}

// True when the lock file exists, is a regular file and nobody holds it: its owner is gone.
// Anything else planted in world-writable /dev/shm under such a name (a FIFO, whose open would
// wait for a writer for good; a link) is not free, so nothing near it is removed.
bool lock_is_free(const std::filesystem::path& lock_file) {
  const int fd = open(lock_file.c_str(), O_RDONLY | O_NONBLOCK | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return false;
  struct stat st {};
  const bool free = fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && flock(fd, LOCK_EX | LOCK_NB) == 0;
  close(fd);  // releases the lock if we took it
  return free;
}

bool held(const std::filesystem::path& lock_file) {
  return std::filesystem::exists(lock_file) && !lock_is_free(lock_file);
}

// Removes /dev/shm/`name` if it is a regular file: Fast DDS makes nothing else there.
int remove(const std::string& name) {
  struct stat st {};
  if (lstat((kShm / name).c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return 0;
  return ::unlink((kShm / name).c_str()) == 0 ? 1 : 0;
}

// Seconds since the epoch, now and when a file was last modified (made, for a lock file).
double now_seconds() {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return static_cast<double>(t.tv_sec) + t.tv_nsec * 1e-9;
}
double made_at(const struct stat& st) { return static_cast<double>(st.st_mtim.tv_sec) + st.st_mtim.tv_nsec * 1e-9; }

// A listener takes its lock right after making the file; one unlinked in between would lock a
// file nobody sees. Lock files younger than this are left for the next cleanup.
constexpr double kSettle = 0.5;

// Removes a lock file nobody holds that was made over kSettle ago.
int remove_settled(const std::string& lock) {
  struct stat st {};
  if (lstat((kShm / lock).c_str(), &st) != 0 || !S_ISREG(st.st_mode) || made_at(st) > now_seconds() - kSettle ||
      !lock_is_free(kShm / lock)) {
    return 0;
  }
  return remove(lock);
}
}  // namespace

std::set<std::string> shm_files_locked_by(const std::set<pid_t>& pids) {
  std::set<std::string> names;
  // /proc/locks: "1: FLOCK  ADVISORY  WRITE 1234 00:1a:4619 0 EOF"
  std::map<unsigned long, bool> inodes;
  std::ifstream locks("/proc/locks");
  for (std::string line; std::getline(locks, line);) {
    std::istringstream in(line);
    std::string id, kind, mode, access, device;
    long pid = 0;
    if (!(in >> id >> kind)) continue;
    if (kind == "->") in >> kind;  // a blocked waiter
    if (!(in >> mode >> access >> pid >> device) || kind != "FLOCK" || !pids.count(static_cast<pid_t>(pid))) continue;
    const auto colon = device.rfind(':');
    if (colon != std::string::npos) inodes[std::stoul(device.substr(colon + 1))] = true;
  }
  if (inodes.empty()) return names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(kShm, ec)) {
    struct stat st {};
    if (stat(e.path().c_str(), &st) == 0 && inodes.count(st.st_ino)) names.insert(e.path().filename().string());
  }
  return names;
}

Removal remove_if_unused(const std::string& name) {
  // O_NONBLOCK: another's lease on it would otherwise block this open until broken.
  const int fd = ::open((kShm / name).c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return errno == ENOENT ? Removal::kGone : Removal::kInUse;
  Removal result = Removal::kInUse;
  // A lease's holder is signalled when another process opens the file: SIGIO by default, which
  // kills; SIGURG's default is to ignore it, and nothing here handles SIGURG.
  if (fcntl(fd, F_SETSIG, SIGURG) == 0 && fcntl(fd, F_SETLEASE, F_WRLCK) == 0) {
    // Nobody else has it open or mapped. An open since then waits for the lease (its path
    // already resolved to this file): F_GETLEASE says so, and the file is kept. An open between
    // this check and the unlink still gets the unlinked file: a window of a system call.
    if (fcntl(fd, F_GETLEASE) == F_WRLCK && ::unlink((kShm / name).c_str()) == 0) result = Removal::kRemoved;
    fcntl(fd, F_SETLEASE, F_UNLCK);
  }
  ::close(fd);
  return result;
}

int remove_unnamed_dead_segments(double since, const std::set<std::string>& named) {
  // One made within kSettle is looked at again once that old, and removed only if its lock is
  // free then.
  int removed = 0;
  std::vector<std::string> settling;
  double newest = 0;
  const auto take = [&](const std::string& lock) {
    const std::string segment = lock.substr(0, lock.size() - 3);
    removed += remove(segment) + remove(lock) + remove("sem." + segment + "_mutex");
  };
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(kShm, ec)) {
    const std::string lock = e.path().filename().string();
    if (!starts_with(lock, "fastrtps_") || starts_with(lock, "fastrtps_port") || !ends_with(lock, "_el") ||
        named.count(lock)) {
      continue;
    }
    struct stat st {};
    if (lstat(e.path().c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
    const double made = made_at(st);
    if (made < since || !lock_is_free(e.path())) continue;
    if (made > now_seconds() - kSettle) {
      settling.push_back(lock);
      newest = std::max(newest, made);
    } else {
      take(lock);
    }
  }
  if (settling.empty()) return removed;
  const double wait = newest + kSettle - now_seconds();
  if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(std::min(wait, kSettle)));
  for (const std::string& lock : settling) {
    if (lock_is_free(kShm / lock)) take(lock);
  }
  return removed;
}

int remove_abandoned_fastdds_files(const std::set<std::string>& seen_locked, int domain) {
  int removed = 0;
  for (const std::string& lock : seen_locked) {
    // A plain name in /dev/shm only: the list comes from a registry entry, a file in a shared
    // tmpfs, and "fastrtps_x/../../home/..." must not reach outside it.
    if (lock.find('/') != std::string::npos || !starts_with(lock, "fastrtps_") || !ends_with(lock, "_el") ||
        !lock_is_free(kShm / lock)) {
      continue;
    }
    const std::string segment = lock.substr(0, lock.size() - 3);
    // A listener's port may still be mapped by its senders (shm_cleanup.hpp); a participant's
    // segment only by readers of what its dead owner wrote, which a new one never shares.
    if (starts_with(segment, "fastrtps_port")) {
      // The dead listener's lock goes whatever becomes of the port (a listener to come makes
      // its own). A port in use keeps its semaphore: the last of its senders to close it
      // removes both (Fast DDS's Port destructor), which left alone its listener's lock.
      const Removal r = remove_if_unused(segment);
      removed += (r == Removal::kRemoved ? 1 : 0) + remove(lock);
      if (r != Removal::kInUse) removed += remove("sem." + segment + "_mutex");
    } else {
      removed += remove(segment) + remove(lock) + remove("sem." + segment + "_mutex");
    }
  }
  const int first = 7400 + 250 * domain, last = first + 249;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(kShm, ec)) {
    const std::string name = e.path().filename().string();
    if (!starts_with(name, "fastrtps_port") || ends_with(name, "_el") || ends_with(name, "_sl")) continue;
    int port = 0;
    try {
      port = std::stoi(name.substr(13));
    } catch (const std::exception&) {
      continue;
    }
    if (port < first || port > last || held(kShm / (name + "_el")) || held(kShm / (name + "_sl"))) continue;
    if (remove_if_unused(name) == Removal::kRemoved) {
      removed += 1 + remove(name + "_el") + remove(name + "_sl") + remove("sem." + name + "_mutex");
    } else {  // in use by its senders: only its dead listener's locks go (see above)
      removed += remove_settled(name + "_el") + remove_settled(name + "_sl");
    }
  }
  return removed;
}

}  // namespace ddsrl::launcher
