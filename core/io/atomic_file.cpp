#include "core/io/atomic_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>

namespace ddsrl::core::io {
namespace {

std::runtime_error system_error(const std::string& what, const std::filesystem::path& path, int err) {
  return std::runtime_error(path.string() + ": " + what + ": " + std::strerror(err));
}

// The crash hook: its setting as last read, and the bytes counted since it was set. The
// variable is read at every write (a test may set it in a forked child); a new value starts a
// new count.
struct CrashHook {
  std::mutex mutex;
  std::string setting;
  bool armed = false;
  std::uint64_t limit = 0;
  std::string filter;
  std::uint64_t written = 0;
};

// How many of the next `n` bytes for `name` may be written before the hook fires (n when it
// does not; `crash` says whether it does).
std::size_t allowed_before_crash(const std::string& name, std::size_t n, bool& crash) {
  static CrashHook hook;
  crash = false;
  const char* v = std::getenv("DDSRL_TEST_CRASH_SNAPSHOT");
  const std::string setting = v == nullptr ? "" : v;
  std::lock_guard lock(hook.mutex);
  if (setting != hook.setting) {
    hook.setting = setting;
    hook.armed = false;
    hook.written = 0;
    hook.filter.clear();
    char* end = nullptr;
    const unsigned long long limit = std::strtoull(setting.c_str(), &end, 10);
    if (!setting.empty() && end != setting.c_str()) {
      hook.armed = true;
      hook.limit = limit;
      if (*end == ':') hook.filter = end + 1;
    }
  }
  if (!hook.armed || (!hook.filter.empty() && name.find(hook.filter) == std::string::npos)) return n;
  const std::uint64_t left = hook.limit > hook.written ? hook.limit - hook.written : 0;
  if (n < left) {
    hook.written += n;
    return n;
  }
  crash = true;
  return static_cast<std::size_t>(left);
}

void write_all(int fd, const std::uint8_t* p, std::size_t n, const std::filesystem::path& path) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, std::min<std::size_t>(n, 1u << 30));
    if (w < 0) {
      if (errno == EINTR) continue;
      throw system_error("write failed", path, errno);
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

void fsync_folder(const std::filesystem::path& folder) {
  const int fd = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw system_error("cannot open the folder to sync it", folder, errno);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  // Some file systems cannot sync a folder (EINVAL); the rename is as durable as they allow.
  if (rc != 0 && err != EINVAL) throw system_error("fsync of the folder failed", folder, err);
}

}  // namespace

void write_file_atomic(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
  const std::filesystem::path folder = path.parent_path();
  const std::string name = path.filename().string();
  if (name.empty()) throw std::runtime_error(path.string() + ": not a file name");
  const std::filesystem::path temp = folder / ("." + name + ".tmp-" + std::to_string(::getpid()));
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw system_error("cannot create the temporary file " + temp.filename().string(), path, errno);
  bool fd_open = true;
  try {
    bool crash = false;
    const std::size_t n = allowed_before_crash(name, bytes.size(), crash);
    write_all(fd, bytes.data(), n, path);
    if (crash) {
      ::fsync(fd);
      std::fprintf(stderr, "DDSRL_TEST_CRASH_SNAPSHOT: abort after %zu of %zu bytes of %s\n", n, bytes.size(),
                   temp.c_str());
      std::abort();
    }
    if (::fsync(fd) != 0) throw system_error("fsync failed", path, errno);
    fd_open = false;
    if (::close(fd) != 0) throw system_error("close failed", path, errno);
  } catch (...) {
    if (fd_open) ::close(fd);
    ::unlink(temp.c_str());
    throw;
  }
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(temp.c_str());
    throw system_error("cannot rename the temporary file into place", path, err);
  }
  fsync_folder(folder);
}

std::vector<std::uint8_t> read_file(const std::filesystem::path& path, std::uint64_t max_bytes) {
  // O_NONBLOCK: a FIFO planted in a file's place (a snapshot, a policy) would block the open
  // until a writer came; this way it is refused below as not a regular file. Reads of a
  // regular file never block anyway.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw system_error("cannot be read", path, errno);
  std::vector<std::uint8_t> bytes;
  try {
    struct stat st {};
    if (::fstat(fd, &st) != 0) throw system_error("cannot be read", path, errno);
    if (!S_ISREG(st.st_mode)) throw std::runtime_error(path.string() + ": not a regular file");
    const auto size = static_cast<std::uint64_t>(st.st_size);
    if (size > max_bytes) {
      throw std::runtime_error(path.string() + ": " + std::to_string(size) + " bytes, more than the " +
                               std::to_string(max_bytes) + " allowed");
    }
    bytes.resize(static_cast<std::size_t>(size));
    std::size_t got = 0;
    while (got < bytes.size()) {
      const ssize_t r = ::read(fd, bytes.data() + got, bytes.size() - got);
      if (r < 0) {
        if (errno == EINTR) continue;
        throw system_error("read failed", path, errno);
      }
      if (r == 0) break;  // shrank while being read: what is there is what the checksums judge
      got += static_cast<std::size_t>(r);
    }
    bytes.resize(got);
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  return bytes;
}

bool is_temp_file_name(std::string_view name, long* pid) {
  const std::size_t at = name.rfind(".tmp-");
  if (name.size() < 2 || name[0] != '.' || at == std::string_view::npos || at < 2) return false;
  const std::string_view digits = name.substr(at + 5);
  if (digits.empty() || digits.size() > 9) return false;
  long p = 0;
  for (char c : digits) {
    if (c < '0' || c > '9') return false;
    p = p * 10 + (c - '0');
  }
  if (pid != nullptr) *pid = p;
  return true;
}

int remove_stale_temp_files(const std::filesystem::path& folder) {
  std::error_code ec;
  int removed = 0;
  for (std::filesystem::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    long pid = 0;
    if (!is_temp_file_name(it->path().filename().string(), &pid)) continue;
    const bool alive = pid != ::getpid() && pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM);
    if (alive) continue;
    std::error_code rm;
    if (std::filesystem::remove(it->path(), rm)) ++removed;
  }
  return removed;
}

}  // namespace ddsrl::core::io
