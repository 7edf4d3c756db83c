#include "launcher/run_registry.hpp"

#include <sys/stat.h>
#include <signal.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cmath>
#include <limits>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string_view>

#include "core/dds/participant.hpp"
#include "core/quoted.hpp"
#include "launcher/shm_cleanup.hpp"

namespace ddsrl::launcher {

namespace fs = std::filesystem;
using nlohmann::json;

long long process_start_time(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  if (!std::getline(stat, text)) return -1;
  // The command name (field 2) may hold spaces and parentheses: fields are counted after the last ')'.
  const auto close = text.rfind(')');
  if (close == std::string::npos) return -1;
  std::istringstream fields(text.substr(close + 2));
  std::string field;
  for (int i = 3; i <= 22; ++i) {
    if (!(fields >> field)) return -1;
  }
  try {
    return std::stoll(field);
  } catch (const std::exception&) {
    return -1;
  }
}

RunRegistry::RunRegistry(std::string folder) : folder_(std::move(folder)) {
  std::error_code ec;
  fs::create_directories(folder_, ec);
}

bool is_scratch_folder(const std::string& path) {
  static constexpr std::string_view kPrefix = "/tmp/ddsrl-bench-";
  if (path.size() != kPrefix.size() + 6 || path.rfind(kPrefix, 0) != 0) return false;
  for (char c : path.substr(kPrefix.size())) {
    if (!std::isalnum(static_cast<unsigned char>(c))) return false;
  }
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0 || !S_ISDIR(st.st_mode) || st.st_uid != ::getuid()) return false;
  // And its owner is gone: the folder's own record (mark_scratch_folder), not the entry's word
  // (an entry naming a live benchmark's folder must not get it removed).
  std::ifstream owner(path + "/.owner");
  long long pid = 0, start = -1;
  if (!(owner >> pid >> start) || pid <= 0) return false;
  return process_start_time(static_cast<pid_t>(pid)) != start;
}

void mark_scratch_folder(const std::string& path) {
  std::ofstream(path + "/.owner") << getpid() << ' ' << process_start_time(getpid()) << '\n';
}

void RunRegistry::record(const std::string& run, int domain, const std::set<std::string>& files,
                         const std::string& scratch) const {
  json entry = {{"run", run},
                {"domain", domain},
                {"launcher_pid", getpid()},
                {"launcher_start", process_start_time(getpid())},
                {"files", files}};
  if (!scratch.empty()) entry["scratch"] = scratch;
  const fs::path path = fs::path(folder_) / (run + ".json"), tmp = fs::path(folder_) / (run + ".json.tmp");
  {
    std::ofstream out(tmp);
    out << entry.dump();
    if (!out) return;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
}

void RunRegistry::forget(const std::string& run) const {
  std::error_code ec;
  fs::remove(fs::path(folder_) / (run + ".json"), ec);
}

namespace {

// When the process that started `start_ticks` after boot started, in seconds since the epoch
// (NaN when /proc/stat has no boot time).
double started_at(long long start_ticks) {
  std::ifstream stat("/proc/stat");
  for (std::string key; stat >> key;) {
    if (key == "btime") {
      double boot = 0;
      if (!(stat >> boot)) break;
      return boot + static_cast<double>(start_ticks) / static_cast<double>(sysconf(_SC_CLK_TCK));
    }
    stat.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
  }
  return NAN;
}

// A cleaner renames a dead run's entry NAME.json to NAME.json.cleaning-PID before it removes
// the run's files. Such a name whose cleaner is gone (killed mid-way) is a dead run's entry
// still to clean.
constexpr std::string_view kEntry = ".json", kClaimInfix = ".cleaning-";

bool abandoned_claim(const std::string& name) {
  const std::size_t at = name.rfind(std::string(kEntry) + std::string(kClaimInfix));
  if (at == std::string::npos) return false;
  const std::string pid = name.substr(at + kEntry.size() + kClaimInfix.size());
  if (pid.empty() || pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos) return false;
  return ::kill(static_cast<pid_t>(std::stol(pid)), 0) != 0 && errno == ESRCH;
}

// A dead run's entry, every field read (an entry found unreadable removes nothing).
struct DeadRun {
  fs::path entry;
  std::string run, scratch;
  std::set<std::string> files;
  int domain = 0;
  long long start = -1;
};

}  // namespace

RunRegistry::Cleaned RunRegistry::clean_dead_runs() const {
  Cleaned cleaned;
  std::vector<DeadRun> dead;
  std::set<std::string> named;  // by any readable entry, alive or dead
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder_, ec)) {
    if (e.path().extension() != kEntry && !abandoned_claim(e.path().filename().string())) continue;
    try {
      // Not opened unless a plain file: a FIFO planted here would block the read for good.
      std::error_code type_ec;
      if (!fs::is_regular_file(fs::symlink_status(e.path(), type_ec))) throw std::runtime_error("not a regular file");
      std::ifstream in(e.path());
      const json entry = json::parse(in);
      DeadRun r;
      r.entry = e.path();
      const pid_t pid = entry.at("launcher_pid").get<pid_t>();
      r.start = entry.at("launcher_start").get<long long>();
      if (r.start >= 0 && process_start_time(pid) == r.start) {  // alive: its files are its own
        if (const auto files = entry.find("files"); files != entry.end() && files->is_array()) {
          for (const json& f : *files) {
            if (f.is_string()) named.insert(f.get<std::string>());
          }
        }
        continue;
      }
      r.files = entry.at("files").get<std::set<std::string>>();
      named.insert(r.files.begin(), r.files.end());
      const json& d = entry.at("domain");
      if (!d.is_number_integer() || d.get<long long>() < 0 || d.get<long long>() > core::dds::kMaxDomain) {
        throw std::runtime_error("domain " + d.dump() + " is not one of 0.." + std::to_string(core::dds::kMaxDomain));
      }
      r.domain = d.get<int>();
      r.scratch = entry.value("scratch", std::string());
      r.run = entry.at("run").get<std::string>();
      dead.push_back(std::move(r));
    } catch (const std::exception& error) {
      // Unreadable: written by something else, or torn. Leave files alone; drop the entry.
      cleaned.unreadable.push_back(core::quoted(e.path().filename().string()) + ": " + core::quoted(error.what(), 120));
      fs::remove(e.path(), ec);
    }
  }
  for (const DeadRun& r : dead) {
    // Claimed first, by one rename: of two cleaners at once (a `ddsrl clean` and a starting
    // launcher's), one takes the run and the other skips it, so that each dead run is cleaned,
    // counted and named once (two at once had one count a folder the other removed as 0).
    const std::string entry = r.entry.string();
    const fs::path claimed = entry.substr(0, entry.rfind(kEntry) + kEntry.size()) + std::string(kClaimInfix) +
                             std::to_string(::getpid());
    if (claimed != r.entry && ::rename(r.entry.c_str(), claimed.c_str()) != 0) continue;
    cleaned.files += remove_abandoned_fastdds_files(r.files, r.domain);
    // What its processes made in their last second, never seen (shm_cleanup.hpp): since the
    // launcher started (a second early: /proc/stat's boot time is whole seconds).
    if (const double since = started_at(r.start); r.start >= 0 && !std::isnan(since)) {
      cleaned.files += remove_unnamed_dead_segments(since - 1.0, named);
    }
    if (is_scratch_folder(r.scratch)) {
      std::error_code failed;
      fs::remove_all(r.scratch, failed);
      if (!failed) ++cleaned.scratch_folders;
    }
    cleaned.runs.push_back(r.run);
    fs::remove(claimed, ec);
  }
  return cleaned;
}

}  // namespace ddsrl::launcher
