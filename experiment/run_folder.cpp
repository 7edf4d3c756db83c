#include "experiment/run_folder.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <sstream>
#include <stdexcept>

#include "core/quoted.hpp"

namespace ddsrl::experiment {

namespace fs = std::filesystem;

namespace {

// %.10g, integers in full, NaN and infinities as an empty cell.
std::string cell(double v) {
  if (!std::isfinite(v)) return "";
  char out[64];
  if (v == std::floor(v) && std::abs(v) < 1e15) {
    std::snprintf(out, sizeof out, "%.0f", v);
  } else {
    std::snprintf(out, sizeof out, "%.10g", v);
  }
  return out;
}

void open_csv(std::ofstream& f, const fs::path& path, const char* header) {
  f.open(path);
  // Flushed now: a run killed before its first row (SIGTERM ends a train with _exit) leaves
  // a file report can read, not an empty one.
  f << header << '\n' << std::flush;
  if (!f) throw std::runtime_error(path.string() + ": cannot be written");
}

}  // namespace

double Rates::rate(const std::string& name, double count, double seconds) {
  const auto per_second = [&](const Sample& from) { return (count - from.count) / (seconds - from.seconds); };
  auto it = last_.find(name);
  if (it == last_.end()) {
    last_[name].latest = {count, seconds};
    return NAN;
  }
  Anchors& a = it->second;
  const double since_latest = seconds - a.latest.seconds;
  if (since_latest > 0 && since_latest >= min_seconds_) {
    const double r = per_second(a.latest);
    a.before = a.latest;
    a.has_before = true;
    a.latest = {count, seconds};
    return r;
  }
  // Too soon after the latest kept call: measured from the one before it, which is far enough.
  return a.has_before && seconds > a.before.seconds ? per_second(a.before) : NAN;
}

namespace {

constexpr const char* kLockFile = ".lock";

// The pid a holder wrote into its lock file ("" when unreadable).
std::string lock_owner(int fd) {
  char buf[32] = {};
  const ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
  return n > 0 ? "process " + core::quoted(std::string(buf, static_cast<std::size_t>(n))) : "another process";
}

}  // namespace

std::string RunFolder::holder(const fs::path& dir) {
  const int fd = ::open((dir / kLockFile).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return "";
  std::string who;
  if (flock(fd, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK) who = lock_owner(fd);
  ::close(fd);  // releases the lock if this call took it
  return who;
}

void RunFolder::lock() {
  // Close-on-exec: the launcher's children must not hold the folder after it died.
  lock_.fd = ::open((dir_ / kLockFile).c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_.fd < 0) throw std::runtime_error(path(kLockFile) + ": cannot be opened: " + std::strerror(errno));
  if (flock(lock_.fd, LOCK_EX | LOCK_NB) != 0) {
    const std::string who = errno == EWOULDBLOCK ? lock_owner(lock_.fd) : std::string(std::strerror(errno));
    ::close(lock_.fd);
    lock_.fd = -1;
    throw std::runtime_error(dir_.string() + ": in use by " + who + " (a launch or train running in it)");
  }
  // The pid, for a second process's message (best effort: the lock is what counts).
  const std::string pid = std::to_string(getpid());
  [[maybe_unused]] const bool named =
      ftruncate(lock_.fd, 0) == 0 && pwrite(lock_.fd, pid.data(), pid.size(), 0) == static_cast<ssize_t>(pid.size());
}

RunFolder::Lock::~Lock() {
  if (fd >= 0) ::close(fd);
}

RunFolder::RunFolder(const fs::path& dir, const std::string& source_config, const std::string& resolved_yaml,
                     Existing existing) {
  fs::create_directories(dir);
  dir_ = fs::canonical(dir);
  lock();
  if (holds_a_run(dir_)) {
    if (existing == Existing::kRefuse) throw std::runtime_error(dir.string() + " holds a run already (--overwrite replaces it)");
    clear(dir_);
  }
  std::ofstream config(dir_ / "config.yaml");
  config << "# resolved from " << fs::absolute(source_config).string() << "\n" << resolved_yaml;
  if (!config) throw std::runtime_error(path("config.yaml") + ": cannot be written");
  open_csv(metrics_, dir_ / "metrics.csv", kMetricsColumns);
  open_csv(evaluations_, dir_ / "evaluations.csv", kEvaluationColumns);
  open_csv(learner_, dir_ / "learner_metrics.csv", kLearnerColumns);
}

std::unique_ptr<RunFolder> RunFolder::reopen(const fs::path& dir) {
  if (!holds_a_run(dir) || !fs::exists(dir / "config.yaml")) {
    throw std::runtime_error(dir.string() + ": no run to resume there (no config.yaml)");
  }
  std::unique_ptr<RunFolder> f(new RunFolder());
  f->dir_ = fs::canonical(dir);
  f->lock();
  const auto append = [&](std::ofstream& out, const char* name, const char* header) {
    const bool fresh = !fs::exists(f->dir_ / name);
    out.open(f->dir_ / name, std::ios::app);
    if (fresh) out << header << '\n' << std::flush;
    if (!out) throw std::runtime_error(f->path(name) + ": cannot be written");
  };
  append(f->metrics_, "metrics.csv", kMetricsColumns);
  append(f->evaluations_, "evaluations.csv", kEvaluationColumns);
  append(f->learner_, "learner_metrics.csv", kLearnerColumns);
  return f;
}

bool RunFolder::holds_a_run(const fs::path& dir) {
  for (const char* name : {"config.yaml", "run.json", "metrics.csv", "summary.json"}) {
    if (fs::exists(dir / name)) return true;
  }
  return false;
}

void RunFolder::clear(const fs::path& dir) {
  std::error_code ec;
  for (const char* name : {"config.yaml", "run.json", "metrics.csv", "evaluations.csv", "learner_metrics.csv",
                           "status.json", "summary.json", "policy.bin"}) {
    fs::remove(dir / name, ec);
  }
  fs::remove_all(dir / "snapshots", ec);
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".log") fs::remove(e.path(), ec);
  }
}

std::map<std::string, double> last_csv_row(const fs::path& dir, const std::string& file) {
  std::ifstream in(dir / file);
  std::string header, line, last;
  if (!std::getline(in, header)) return {};
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  std::map<std::string, double> row;
  std::stringstream names(header), cells(last);
  for (std::string name, cell_text; std::getline(names, name, ',');) {
    if (!std::getline(cells, cell_text, ',')) break;
    try {
      if (!cell_text.empty()) row[name] = std::stod(cell_text);
    } catch (const std::exception&) {
    }
  }
  return row;
}

void RunFolder::append_metrics(const MetricsRow& r) {
  const double cells[] = {r.seconds,        r.env_steps,          r.steps_per_second,   r.episodes,
                          r.mean_return_100, r.eval_mean,         r.policy_version,     r.policy_lag,
                          r.replay_size,    r.inserts_per_second, r.samples_per_second, r.updates,
                          r.updates_per_second, r.actors_running, r.actor_restarts, r.replay_steps};
  std::string line;
  for (double v : cells) line += (line.empty() ? "" : ",") + cell(v);
  // A first cell is always there (seconds), so the row never reads as empty.
  metrics_ << line << '\n';
  metrics_.flush();
}

void RunFolder::append_evaluation(const EvaluationRow& r) {
  evaluations_ << cell(r.seconds) << ',' << cell(r.env_steps) << ',' << cell(r.policy_version) << ','
               << cell(r.eval_mean) << ',' << cell(r.eval_std) << ',' << cell(r.eval_episodes) << '\n';
  evaluations_.flush();
}

void RunFolder::append_learner_metrics(double seconds, double env_steps, double updates, const core::Metrics& metrics) {
  for (const core::Metric& m : metrics) {
    // Names are the learners' own (no commas, no quotes); a name that has one is not written.
    if (m.name.find('/') == std::string::npos || m.name.find_first_of(",\"\n") != std::string::npos) continue;
    learner_ << cell(seconds) << ',' << cell(env_steps) << ',' << cell(updates) << ',' << m.name << ','
             << cell(m.value) << '\n';
  }
  learner_.flush();
}

void RunFolder::write_status(const nlohmann::json& status) const {
  const fs::path tmp = dir_ / "status.json.tmp";
  // Names and strings come from the wire: never let invalid UTF-8 make the file invalid JSON.
  std::ofstream(tmp) << status.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
  std::error_code ec;
  fs::rename(tmp, dir_ / "status.json", ec);
}

void RunFolder::write_summary(const nlohmann::json& summary) const {
  std::ofstream(dir_ / "summary.json") << summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
}

std::string default_run_name(const std::string& config) {
  return fs::path(config).stem().string() + "-" + std::to_string(static_cast<long>(std::time(nullptr))) + "-" +
         std::to_string(getpid());
}

}  // namespace ddsrl::experiment
