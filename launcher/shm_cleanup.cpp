#include "launcher/shm_cleanup.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace ddsrl::launcher {
namespace {
const std::filesystem::path kShm = "/dev/shm";

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }
bool ends_with(const std::string& s, const std::string& p) {
  return s.size() >= p.size() && s.compare(s.size() - p.size(), p.size(), p) == 0;
}

// True when the lock file exists and nobody holds it: its owner is gone.
bool lock_is_free(const std::filesystem::path& lock_file) {
  const int fd = open(lock_file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool free = flock(fd, LOCK_EX | LOCK_NB) == 0;
  close(fd);  // releases the lock if we took it
  return free;
}

bool held(const std::filesystem::path& lock_file) {
  return std::filesystem::exists(lock_file) && !lock_is_free(lock_file);
}

int remove(const std::string& name) {
  std::error_code ec;
  return std::filesystem::remove(kShm / name, ec) ? 1 : 0;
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

bool remove_if_unused(const std::string& name) {
  // O_NONBLOCK: another's lease on it would otherwise block this open until broken.
  const int fd = ::open((kShm / name).c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return false;
  bool removed = false;
  if (fcntl(fd, F_SETLEASE, F_WRLCK) == 0) {  // nobody else has it open or mapped, until released
    removed = ::unlink((kShm / name).c_str()) == 0;
    fcntl(fd, F_SETLEASE, F_UNLCK);
  }
  ::close(fd);
  return removed;
}

int remove_unnamed_dead_segments(double since, const std::set<std::string>& named) {
  const double young = static_cast<double>(std::time(nullptr)) - 2.0;
  int removed = 0;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(kShm, ec)) {
    const std::string lock = e.path().filename().string();
    if (!starts_with(lock, "fastrtps_") || starts_with(lock, "fastrtps_port") || !ends_with(lock, "_el") ||
        named.count(lock)) {
      continue;
    }
    struct stat st {};
    if (lstat(e.path().c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
    const double made = static_cast<double>(st.st_mtim.tv_sec) + st.st_mtim.tv_nsec * 1e-9;
    if (made < since || made > young || !lock_is_free(e.path())) continue;
    const std::string segment = lock.substr(0, lock.size() - 3);
    removed += remove(segment) + remove(lock) + remove("sem." + segment + "_mutex");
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
      if (!remove_if_unused(segment)) continue;
      removed += 1;
    } else {
      removed += remove(segment);
    }
    removed += remove(lock) + remove("sem." + segment + "_mutex");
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
    if (port < first || port > last || held(kShm / (name + "_el")) || held(kShm / (name + "_sl")) ||
        !remove_if_unused(name)) {
      continue;
    }
    removed += 1 + remove(name + "_el") + remove(name + "_sl") + remove("sem." + name + "_mutex");
  }
  return removed;
}

}  // namespace ddsrl::launcher
