#include "launcher/supervisor.hpp"

#include <signal.h>
#include <sys/wait.h>

#include <cmath>
#include <filesystem>

namespace ddsrl::launcher {

using Clock = std::chrono::steady_clock;

namespace {
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
}  // namespace

Supervisor::Supervisor(std::string exe, std::vector<std::string> role_args, std::string run_dir,
                       std::function<std::vector<std::string>(const Proc&)> extra_args)
    : exe_(std::move(exe)),
      role_args_(std::move(role_args)),
      run_dir_(std::move(run_dir)),
      extra_args_(std::move(extra_args)) {}

void Supervisor::start(const std::string& role, std::uint32_t index) {
  auto p = std::make_unique<Proc>();
  p->role = role;
  p->index = index;
  // actor-I.log; replay.log and learner.log for the first (or only) replay shard and learner,
  // replay-R.log and learner-K.log for the others.
  const bool numbered = role == "actor" || index > 0;
  p->log = (std::filesystem::path(run_dir_) / (role + (numbered ? "-" + std::to_string(index) : "") + ".log")).string();
  p->incarnation = first_incarnation_;
  spawn(*p);
  procs_.push_back(std::move(p));
}

void Supervisor::spawn(Proc& p) {
  std::vector<std::string> argv = {exe_, p.role};
  argv.insert(argv.end(), role_args_.begin(), role_args_.end());
  if (extra_args_) {
    const std::vector<std::string> extra = extra_args_(p);
    argv.insert(argv.end(), extra.begin(), extra.end());
  }
  argv.insert(argv.end(), {"--index", std::to_string(p.index), "--incarnation", std::to_string(p.incarnation)});
  // A restart follows a death, often a SIGKILL: core::dds::ParticipantOptions::shared_memory.
  if (p.incarnation != first_incarnation_) argv.push_back("--no-shared-memory");
  p.child = std::make_unique<ChildProcess>(argv, p.log);
  p.started = Clock::now();
  p.waiting_restart = false;
  p.killed = false;
}

std::vector<Supervisor::Event> Supervisor::reap() {
  std::vector<Event> events;
  for (auto& p : procs_) {
    if (p->waiting_restart || p->given_up || !p->child || !p->child->running() || !p->child->poll()) continue;
    const std::string how = p->child->describe_exit();
    const std::optional<int> status = p->child->exit_status();
    if (p->role != "actor" && status && WIFEXITED(*status) && WEXITSTATUS(*status) == 0) {
      events.push_back({Event::kExited, p.get(), how});
      continue;
    }
    p->quick_deaths = since(p->started) < 10 ? p->quick_deaths + 1 : 0;
    if (p->quick_deaths >= kMaxQuickDeaths) {
      p->given_up = true;
      events.push_back({Event::kGaveUp, p.get(), how});
      continue;
    }
    const double backoff = std::min(8.0, 0.5 * std::pow(2.0, p->quick_deaths));
    p->waiting_restart = true;
    p->restart_at = Clock::now() + std::chrono::milliseconds(static_cast<long>(backoff * 1000));
    // A death is counted at once. An actor that exited 0 was asked to stop (a signal, or a
    // stop Control the launcher may not have read yet): it counts only once restarted, so a
    // fleet's stop is not counted as restarts.
    p->count_when_restarted = status && WIFEXITED(*status) && WEXITSTATUS(*status) == 0;
    if (!p->count_when_restarted) {
      ++p->restarts;
      ++restarts_;
    }
    events.push_back({Event::kRestarting, p.get(), how, backoff});
  }
  for (auto& p : procs_) {
    if (p->waiting_restart && Clock::now() >= p->restart_at) {
      if (p->count_when_restarted) {
        ++p->restarts;
        ++restarts_;
      }
      ++p->incarnation;
      spawn(*p);
      events.push_back({Event::kRestarted, p.get(), ""});
    }
  }
  return events;
}

void Supervisor::stop_all(const std::function<void()>& meanwhile) {
  auto all_gone = [&] {
    bool gone = true;
    for (auto& p : procs_) gone = (!p->child || p->child->poll()) && gone;
    return gone;
  };
  const auto t0 = Clock::now();
  bool terminated = false;
  while (!all_gone()) {
    if (!terminated && since(t0) > 2.0) {
      for (auto& p : procs_) p->child->signal(SIGTERM);
      terminated = true;
    }
    if (since(t0) > 3.5) {
      for (auto& p : procs_) p->child->signal(SIGKILL);
    }
    meanwhile();
  }
}

void Supervisor::terminate_all(const std::function<void()>& meanwhile) {
  const auto t0 = Clock::now();
  for (auto& p : procs_) {
    if (p->child) p->child->signal(SIGTERM);
  }
  for (;;) {
    bool gone = true;
    for (auto& p : procs_) gone = (!p->child || p->child->poll()) && gone;
    if (gone) return;
    if (since(t0) > 10.0) {
      for (auto& p : procs_) p->child->signal(SIGKILL);
    }
    meanwhile();
  }
}

bool Supervisor::kill_stalled(Proc& proc) {
  if (!proc.child || proc.killed) return false;
  proc.child->signal(SIGKILL);
  proc.killed = true;
  return true;
}

int Supervisor::restarts(const std::string& role) const {
  int n = 0;
  for (const auto& p : procs_) n += p->role == role ? p->restarts : 0;
  return n;
}

const Proc* Supervisor::find(const std::string& role, std::uint32_t index) const {
  for (const auto& p : procs_) {
    if (p->role == role && p->index == index) return p.get();
  }
  return nullptr;
}

std::set<pid_t> Supervisor::running_pids() const {
  std::set<pid_t> pids;
  for (const auto& p : procs_) {
    if (p->running()) pids.insert(p->child->pid());
  }
  return pids;
}

int Supervisor::running(const std::string& role) const {
  int n = 0;
  for (const auto& p : procs_) n += p->role == role && p->running();
  return n;
}

}  // namespace ddsrl::launcher
