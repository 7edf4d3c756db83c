#include "fleet/launch_command.hpp"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>

#include "core/config.hpp"
#include "core/node.hpp"
#include "core/wire.hpp"
#include "fleet/child_process.hpp"
#include "fleet/fleet_roles.hpp"
#include "fleet/policies.hpp"
#include "fleet/run_config.hpp"
#include "fleet/shm_cleanup.hpp"

namespace ddsrl::fleet {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;
namespace fs = std::filesystem;

struct LaunchArgs {
  std::string config;
  int actors = 0;  // 0: fleet.actors of the config
  std::string qos;
  std::vector<std::string> overrides;
  std::string run_dir;
  std::string run;
  int domain = -1;  // -1: chosen from the process id
  bool json = false;
};

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// One role process and what its heartbeats said.
struct Proc {
  std::string role;
  std::uint32_t index = 0, incarnation = 0;
  std::unique_ptr<ChildProcess> child;
  std::string log;
  bool ready = false;
  std::uint64_t env_steps = 0;      // of the current incarnation
  std::uint64_t earlier_steps = 0;  // of the incarnations before it
  std::uint64_t version = 0;
  json counters = json::object();
  int restarts = 0, quick_deaths = 0;
  Clock::time_point started, restart_at;
  bool waiting_restart = false;
  std::string name() const { return role + (role == "actor" ? " " + std::to_string(index) : ""); }
};

// Evaluates Parameters with the run's model: the launcher's view of how good the policy is.
class PolicyJudge {
 public:
  PolicyJudge(const RunConfig& c, const actor::ActorNodeOptions& a) : c_(c), a_(a) {
    if (a.on_policy) {
      policy_ = std::make_unique<core::ActorCritic>(a.policy, 0);
    } else {
      q_ = std::make_unique<core::nn::Mlp<float>>(a.q_spec);
    }
  }

  // Loads the weights; returns the reason when they do not fit.
  std::string load(const msg::Parameters& p) {
    return policy_ ? core::wire::unpack(p, *policy_) : core::wire::unpack(p, *q_, a_.dueling);
  }

  EpisodeStats evaluate_now() {
    const ActFn act = policy_ ? greedy(*policy_) : greedy(*q_, a_.dueling, a_.obs_scale, a_.obs_offset);
    return evaluate([&act](envs::Env&) { return act; }, c_.env_id, c_.env_options, c_.eval_episodes, c_.seed + 1000);
  }

  void save(const std::string& path, long env_steps) {
    json meta = policy_metadata(c_, env_steps);
    if (q_) {
      meta["obs_scale"] = a_.obs_scale;
      meta["obs_offset"] = a_.obs_offset;
      write_policy(path, meta, [&](std::ostream& o) { q_->save(o); });
    } else {
      write_policy(path, meta, [&](std::ostream& o) { policy_->save(o); });
    }
  }

 private:
  const RunConfig& c_;
  actor::ActorNodeOptions a_;
  std::unique_ptr<core::ActorCritic> policy_;
  std::unique_ptr<core::nn::Mlp<float>> q_;
};

class Launcher {
 public:
  explicit Launcher(LaunchArgs args) : args_(std::move(args)) {}

  int run() {
    prepare();
    core::install_stop_handlers();
    {
      core::dds::Participant participant({fleet_.qos, fleet_.domain, fleet_.run, "launcher"});
      status_ = participant.reader<msg::Status>(core::dds::profile::kStatusReader, &signal_);
      params_ = participant.reader<msg::Parameters>(core::dds::profile::kParametersReader, &signal_);
      control_ = participant.writer<msg::Control>(core::dds::profile::kControlWriter);
      start_all();
      watch();
      shutdown();
      status_.reset();
      params_.reset();
      control_.reset();
    }
    finish();
    return exit_code_;
  }

 private:
  void prepare() {
    if (args_.config.empty()) args_.config = std::string(DDSRL_SOURCE_DIR) + "/deploy/configs/cartpole_ppo.yaml";
    if (args_.actors > 0) args_.overrides.push_back("fleet.actors=" + std::to_string(args_.actors));
    c_ = read_config(args_.config, args_.overrides);
    const std::string stem = fs::path(args_.config).stem().string();
    const long now = static_cast<long>(std::time(nullptr));
    fleet_.run = !args_.run.empty() ? args_.run : stem + "-" + std::to_string(now) + "-" + std::to_string(getpid());
    fleet_.domain = args_.domain >= 0 ? args_.domain : 1 + static_cast<int>(getpid() % 199);
    fleet_.qos = args_.qos.empty() ? default_qos_file() : fs::absolute(args_.qos).string();
    run_dir_ = args_.run_dir.empty() ? fs::path("runs") / fleet_.run : fs::path(args_.run_dir);
    fs::create_directories(run_dir_);
    run_dir_ = fs::canonical(run_dir_);
    config_path_ = (run_dir_ / "config.yaml").string();
    std::ofstream(config_path_) << "# resolved from " << fs::absolute(args_.config).string() << "\n" << c_.resolved_yaml;
    // Fail here, before any process starts, on what the roles would refuse.
    actor_ = actor_options(c_, fleet_, args_.config);
    replay_options(c_, fleet_, args_.config);
    learner_options(c_, fleet_, args_.config);
    core::dds::load_qos_file(fleet_.qos);
    judge_ = std::make_unique<PolicyJudge>(c_, actor_);
    metrics_.open(run_dir_ / "metrics.csv");
    metrics_ << "seconds,env_steps,steps_per_second,episodes,mean_return_100,policy_version,replay_size,policy_lag,"
                "eval_mean,actors_running,actor_restarts\n";
    exe_ = fs::read_symlink("/proc/self/exe").string();
    say("run " + fleet_.run + " on domain " + std::to_string(fleet_.domain) + ", folder " + run_dir_.string());
  }

  void say(const std::string& line) {
    if (live_line_) std::fputc('\n', stderr);
    live_line_ = false;
    std::fprintf(stderr, "launch: %s\n", line.c_str());
  }

  void spawn(Proc& p) {
    std::vector<std::string> argv = {exe_,      p.role,      config_path_,
                                     "--qos",   fleet_.qos,  "--run",
                                     fleet_.run, "--domain", std::to_string(fleet_.domain),
                                     "--index", std::to_string(p.index), "--incarnation",
                                     std::to_string(p.incarnation)};
    p.child = std::make_unique<ChildProcess>(argv, p.log);
    p.started = Clock::now();
    p.ready = false;
    p.env_steps = 0;
    p.waiting_restart = false;
  }

  void start_all() {
    auto add = [&](const std::string& role, std::uint32_t index) {
      auto p = std::make_unique<Proc>();
      p->role = role;
      p->index = index;
      p->log = (run_dir_ / (role + (role == "actor" ? "-" + std::to_string(index) : "") + ".log")).string();
      spawn(*p);
      procs_.push_back(std::move(p));
    };
    add("replay", 0);
    add("learner", 0);
    for (int i = 0; i < c_.fleet.actors; ++i) add("actor", static_cast<std::uint32_t>(i));
  }

  Proc* find(const std::string& role, std::uint32_t index) {
    for (auto& p : procs_) {
      if (p->role == role && p->index == index) return p.get();
    }
    return nullptr;
  }

  // Which Fast DDS files are this run's: those its living processes hold locked.
  void note_shm_files() {
    std::set<pid_t> pids;
    for (const auto& p : procs_) {
      if (p->child && p->child->running()) pids.insert(p->child->pid());
    }
    for (const std::string& f : shm_files_locked_by(pids)) shm_locked_.insert(f);
  }

  void take_messages() {
    msg::Status s;
    while (status_->take(s)) {
      Proc* p = find(s.role(), s.index());
      if (p == nullptr) {  // a process of this run that the launcher did not start
        guests_[s.role() + "-" + std::to_string(s.index())] = {
            {"incarnation", s.incarnation()}, {"state", s.state()}, {"env_steps", s.env_steps()},
            {"policy_version", s.policy_version()}, {"counters", json::parse(s.counters().empty() ? "{}" : s.counters(), nullptr, false)}};
        continue;
      }
      if (s.incarnation() != p->incarnation) continue;  // a previous life's last words
      if (s.state() == "ready") p->ready = true;
      p->env_steps = s.env_steps();
      p->version = s.policy_version();
      try {
        p->counters = json::parse(s.counters().empty() ? "{}" : s.counters());
      } catch (const json::exception&) {
        p->counters = json::object();
      }
      for (double r : s.returns()) {
        recent_.push_back(r);
        if (recent_.size() > 100) recent_.pop_front();
        ++episodes_;
      }
    }
    msg::Parameters p;
    while (params_->take(p)) {
      if (!latest_ || p.version() >= latest_->version()) latest_ = p;
    }
  }

  std::uint64_t env_steps() const {
    std::uint64_t n = 0;
    for (const auto& p : procs_) {
      if (p->role == "actor") n += p->earlier_steps + p->env_steps;
    }
    return n;
  }

  // Reaps exited children; an actor is restarted with backoff, any other death ends the run.
  void reap() {
    for (auto& p : procs_) {
      if (p->waiting_restart || !p->child || !p->child->running() || !p->child->poll()) continue;
      const std::string how = p->child->describe_exit();
      if (p->role != "actor") {
        fail(p->name() + " " + how + " (see " + p->log + ")");
        return;
      }
      p->earlier_steps += p->env_steps;
      p->env_steps = 0;
      p->quick_deaths = since(p->started) < 10 ? p->quick_deaths + 1 : 0;
      const double backoff = std::min(8.0, 0.5 * std::pow(2.0, p->quick_deaths));
      p->waiting_restart = true;
      p->restart_at = Clock::now() + std::chrono::milliseconds(static_cast<long>(backoff * 1000));
      ++p->restarts;
      ++restarts_;
      say(p->name() + " " + how + "; restarting in " + std::to_string(backoff).substr(0, 3) + " s (restart " +
          std::to_string(p->restarts) + ", see " + p->log + ")");
    }
    for (auto& p : procs_) {
      if (p->waiting_restart && Clock::now() >= p->restart_at) {
        ++p->incarnation;
        spawn(*p);
      }
    }
  }

  void fail(const std::string& reason) {
    if (!failure_.empty()) return;
    failure_ = reason;
    say(reason);
  }

  bool all_ready() const {
    for (const auto& p : procs_) {
      if (!p->ready) return false;
    }
    return true;
  }

  double mean_recent() const {
    return recent_.empty() ? NAN : std::accumulate(recent_.begin(), recent_.end(), 0.0) / recent_.size();
  }

  std::uint64_t replay_size() {
    Proc* r = find("replay", 0);
    return r ? r->counters.value("size", 0ULL) : 0;
  }

  // How many versions behind the learner's weights the data of its last update was.
  std::uint64_t policy_lag() {
    Proc* l = find("learner", 0);
    return l ? l->counters.value("policy_lag", 0ULL) : 0;
  }

  void report(bool final_line = false) {
    const double t = since(start_);
    const std::uint64_t steps = env_steps();
    const double rate = t > 0 ? steps / t : 0;
    int running = 0;
    for (const auto& p : procs_) running += p->role == "actor" && p->child && p->child->running();
    metrics_ << t << ',' << steps << ',' << rate << ',' << episodes_ << ',' << mean_recent() << ','
             << (latest_ ? latest_->version() : 0) << ',' << replay_size() << ',' << policy_lag() << ','
             << eval_.mean << ',' << running << ',' << restarts_ << '\n';
    metrics_.flush();
    write_status();
    char line[256];
    std::snprintf(line, sizeof line,
                  "%7.1f s  steps %9llu  %8.0f steps/s  episodes %6llu  return(100) %8.2f  version %6llu  replay %7llu  "
                  "lag %llu",
                  t, static_cast<unsigned long long>(steps), rate, static_cast<unsigned long long>(episodes_),
                  mean_recent(), static_cast<unsigned long long>(latest_ ? latest_->version() : 0),
                  static_cast<unsigned long long>(replay_size()), static_cast<unsigned long long>(policy_lag()));
    if (isatty(2)) {
      std::fprintf(stderr, "\r%s\033[K", line);
      live_line_ = true;
      if (final_line) std::fputc('\n', stderr), live_line_ = false;
    } else if (final_line || t - last_plain_line_ >= 5) {
      std::fprintf(stderr, "%s\n", line);
      last_plain_line_ = t;
    }
  }

  // status.json: every process's latest counters, rewritten each second (atomically, so a
  // reader never sees half a file).
  json processes_json() const {
    json processes = json::object();
    for (const auto& p : procs_) {
      processes[p->role + "-" + std::to_string(p->index)] = {{"incarnation", p->incarnation},
                                                            {"restarts", p->restarts},
                                                            {"ready", p->ready},
                                                            {"env_steps", p->earlier_steps + p->env_steps},
                                                            {"policy_version", p->version},
                                                            {"counters", p->counters}};
    }
    return processes;
  }

  void write_status() {
    const json processes = processes_json();
    const fs::path tmp = run_dir_ / "status.json.tmp";
    std::ofstream(tmp) << json{{"seconds", since(start_)}, {"env_steps", env_steps()}, {"processes", processes},
                               {"guests", guests_}}.dump(2)
                       << '\n';
    std::error_code ec;
    fs::rename(tmp, run_dir_ / "status.json", ec);
  }

  // Evaluates the newest weights; true when they reach the target.
  bool evaluate_latest() {
    if (!latest_) return false;
    const std::string why = judge_->load(*latest_);
    if (!why.empty()) {
      fail("the learner's parameters do not fit the run's model: " + why);
      return false;
    }
    const EpisodeStats e = judge_->evaluate_now();
    eval_ = e;
    judged_ = latest_;
    return c_.stop_target_return && e.mean >= *c_.stop_target_return;
  }

  void watch() {
    const auto ready_deadline = Clock::now() + std::chrono::milliseconds(static_cast<long>(c_.fleet.ready_seconds * 1000));
    bool started = false;
    double next_report = 1.0;
    long next_eval = c_.eval_every > 0 ? c_.eval_every : -1;
    while (failure_.empty()) {
      signal_.wait_until(signal_seen_, Clock::now() + std::chrono::milliseconds(100));
      take_messages();
      if (Clock::now() >= next_shm_check_) {
        note_shm_files();
        next_shm_check_ = Clock::now() + std::chrono::milliseconds(250);
      }
      reap();
      if (!failure_.empty()) break;
      if (core::stop_requested()) {
        stop_reason_ = "interrupted";
        say("interrupted: stopping the fleet");
        break;
      }
      if (!started) {
        if (all_ready()) {
          started = true;
          start_ = Clock::now();
          say("all " + std::to_string(procs_.size()) + " processes ready after " +
              std::to_string(since(launched_)).substr(0, 4) + " s");
        } else if (Clock::now() > ready_deadline) {
          std::string missing;
          for (const auto& p : procs_) {
            if (!p->ready) missing += (missing.empty() ? "" : ", ") + p->name() + " (" + p->log + ")";
          }
          fail("not ready after " + std::to_string(static_cast<int>(c_.fleet.ready_seconds)) + " s: " + missing);
        }
        continue;
      }
      if (since(start_) >= next_report) {
        report();
        next_report += 1.0;
      }
      const std::uint64_t steps = env_steps();
      if (c_.stop_target_return && next_eval > 0 && static_cast<long>(steps) >= next_eval) {
        next_eval = static_cast<long>(steps) + c_.eval_every;
        if (evaluate_latest()) {
          stop_reason_ = "target_return";
          break;
        }
      }
      if (static_cast<long>(steps) >= c_.stop_env_steps) {
        stop_reason_ = "env_steps";
        break;
      }
      if (c_.stop_seconds > 0 && since(start_) >= c_.stop_seconds) {
        stop_reason_ = "seconds";
        break;
      }
    }
    if (started) report(true);
    wall_ = started ? since(start_) : 0;
  }

  // Stop command to everyone, then signals for whoever does not listen: within 5 s every
  // child is gone.
  void shutdown() {
    note_shm_files();
    msg::Control stop;
    core::stamp(core::NodeId{fleet_.run, "launcher", 0, 0}, stop);
    stop.command("stop");
    control_->write(stop, Clock::now() + std::chrono::milliseconds(300));
    // Processes started by hand into this run obey it too; they need it delivered before
    // this writer goes away (transient-local: also to a reader that matches just now).
    control_->wait_for_acknowledgments(Clock::now() + std::chrono::seconds(1));
    auto all_gone = [&] {
      bool gone = true;
      for (auto& p : procs_) gone = (!p->child || p->child->poll()) && gone;
      return gone;
    };
    const auto t0 = Clock::now();
    bool terminated = false;
    while (!all_gone()) {
      take_messages();  // the learner's final parameters
      if (!terminated && since(t0) > 2.0) {
        for (auto& p : procs_) p->child->signal(SIGTERM);
        terminated = true;
      }
      if (since(t0) > 3.5) {
        for (auto& p : procs_) p->child->signal(SIGKILL);
      }
      signal_.wait_until(signal_seen_, Clock::now() + std::chrono::milliseconds(20));
    }
    take_messages();
  }

  void finish() {
    const int removed = remove_abandoned_fastdds_files(shm_locked_, fleet_.domain);
    if (removed > 0) say("removed " + std::to_string(removed) + " abandoned Fast DDS files from /dev/shm");
    const std::uint64_t steps = env_steps();
    // The policy that met the target is the run's result (later updates may be worse: DQN's
    // are noisy); otherwise the newest weights, evaluated now.
    std::string policy_path;
    if (stop_reason_ != "target_return" && latest_ && failure_.empty() && stop_reason_ != "interrupted" &&
        !(judged_ && judged_->version() == latest_->version())) {
      evaluate_latest();
    }
    const std::optional<msg::Parameters>& result = stop_reason_ == "target_return" ? judged_ : latest_;
    if (result && judge_->load(*result).empty()) {
      policy_path = (run_dir_ / "policy.bin").string();
      judge_->save(policy_path, static_cast<long>(steps));
    }
    const bool target = c_.stop_target_return.has_value();
    const bool reached = target && eval_.mean >= *c_.stop_target_return;
    std::string reason;
    if (!failure_.empty()) {
      reason = failure_;
      exit_code_ = 1;
    } else if (stop_reason_ == "interrupted") {
      reason = "interrupted";
      exit_code_ = 130;
    } else if (target && !reached) {
      reason = "target return " + std::to_string(*c_.stop_target_return) + " not reached: evaluation " +
               std::to_string(eval_.mean) + " after " + std::to_string(steps) + " env steps";
      exit_code_ = 2;
    }
    const json summary = {{"run", fleet_.run},
                          {"run_dir", run_dir_.string()},
                          {"domain", fleet_.domain},
                          {"env", c_.env_id},
                          {"algorithm", c_.algorithm},
                          {"actors", c_.fleet.actors},
                          {"env_steps", steps},
                          {"wall_seconds", wall_},
                          {"launch_seconds", since(launched_)},
                          {"steps_per_second", wall_ > 0 ? steps / wall_ : 0.0},
                          {"episodes", episodes_},
                          {"policy_version", latest_ ? latest_->version() : 0},
                          {"actor_restarts", restarts_},
                          {"stop_reason", failure_.empty() ? stop_reason_ : "failed"},
                          {"eval_mean", judged_ ? json(eval_.mean) : json()},
                          {"eval_std", judged_ ? json(eval_.std) : json()},
                          {"eval_episodes", eval_.episodes},
                          {"target_return", target ? json(*c_.stop_target_return) : json()},
                          {"target_reached", reached},
                          {"policy", policy_path},
                          {"ok", exit_code_ == 0},
                          {"reason", reason},
                          {"shm_files_removed", removed}};
    std::ofstream(run_dir_ / "summary.json") << json{{"summary", summary}, {"processes", processes_json()}}.dump(2)
                                              << '\n';
    if (exit_code_ != 0) say("failed: " + reason);
    if (args_.json) {
      std::cout << summary.dump() << std::endl;
    } else {
      std::printf("%s %s with %d actors: %llu env steps in %.1f s (%.0f steps/s), evaluation %.1f; run folder %s\n",
                  c_.env_id.c_str(), c_.algorithm.c_str(), c_.fleet.actors, static_cast<unsigned long long>(steps),
                  wall_, wall_ > 0 ? steps / wall_ : 0.0, eval_.mean, run_dir_.c_str());
    }
  }

  LaunchArgs args_;
  RunConfig c_;
  FleetArgs fleet_;
  fs::path run_dir_;
  std::string config_path_, exe_;
  actor::ActorNodeOptions actor_;
  std::unique_ptr<PolicyJudge> judge_;
  std::ofstream metrics_;
  std::set<std::string> shm_locked_;  // Fast DDS lock files seen held by this run's processes
  core::dds::Signal signal_;
  std::unique_ptr<core::dds::Reader<msg::Status>> status_;
  std::unique_ptr<core::dds::Reader<msg::Parameters>> params_;
  std::unique_ptr<core::dds::Writer<msg::Control>> control_;
  std::vector<std::unique_ptr<Proc>> procs_;
  std::optional<msg::Parameters> latest_, judged_;  // newest; last evaluated (its result: eval_)
  EpisodeStats eval_{NAN, NAN, NAN, 0};
  std::deque<double> recent_;
  json guests_ = json::object();  // Status of processes started by hand into this run
  std::uint64_t episodes_ = 0, signal_seen_ = 0;
  int restarts_ = 0, exit_code_ = 0;
  double wall_ = 0, last_plain_line_ = -10;
  Clock::time_point launched_ = Clock::now(), start_ = Clock::now(), next_shm_check_{};
  std::string stop_reason_ = "env_steps", failure_;
  bool live_line_ = false;
};

}  // namespace

void add_launch_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<LaunchArgs>();
  CLI::App* cmd = app.add_subcommand("launch", "run a whole fleet (replay, learner, N actors) until the config's stop rule");
  cmd->add_option("config", args->config, "experiment config (default: the CartPole-v1 PPO preset)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--actors", args->actors, "actor processes (default: fleet.actors, 4)")->check(CLI::Range(1, 256));
  cmd->add_option("--qos", args->qos, "Fast DDS profile file (default: deploy/qos/default.xml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--set", args->overrides, "override a config key: dotted.key=value")->take_all();
  cmd->add_option("--run-dir", args->run_dir, "run folder (default: runs/RUN)");
  cmd->add_option("--run", args->run, "run name and DDS partition (default: CONFIG-TIME-PID)");
  cmd->add_option("--domain", args->domain, "DDS domain id (default: from the process id)")->check(CLI::Range(0, 232));
  cmd->add_flag("--json", args->json, "print the summary as one JSON object last");
  cmd->callback([args, &exit_code] { exit_code = Launcher(*args).run(); });
}

}  // namespace ddsrl::fleet
