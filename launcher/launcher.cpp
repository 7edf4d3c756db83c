// Above 350 lines on purpose: the Launcher's methods are the phases of one run (prepare, start,
// watch, shut down, finish) around the state they share; each part with a job of its own lives in
// its own file (supervisor, fleet_status, fleet_metrics, stop_rule, experiment/run_folder,
// experiment/progress_line, evaluation/).
#include "launcher/launcher.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "core/dds/keystore.hpp"
#include "core/dds/node.hpp"
#include "core/dds/wire.hpp"
#include "core/data_files.hpp"
#include "core/io/snapshot_store.hpp"
#include "core/log.hpp"
#include "core/policy_file.hpp"
#include "core/quoted.hpp"
#include "core/signals.hpp"
#include "evaluation/evaluator.hpp"
#include "experiment/progress_line.hpp"
#include "experiment/roles.hpp"
#include "experiment/run_config.hpp"
#include "experiment/run_folder.hpp"
#include "launcher/fleet_metrics.hpp"
#include "launcher/fleet_status.hpp"
#include "launcher/run_registry.hpp"
#include "launcher/shm_cleanup.hpp"
#include "launcher/stop_rule.hpp"
#include "launcher/supervisor.hpp"
#include "learner/learner_snapshot.hpp"

namespace ddsrl::launcher {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;
namespace fs = std::filesystem;
namespace wire = core::dds::wire;
namespace log = core::log;
using experiment::RunFolder;
using core::dds::StopCause;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The longest the loop sleeps: a dead child is reaped, and Ctrl-C obeyed, within it.
constexpr auto kTick = std::chrono::milliseconds(50);
// Participants of a run besides its actors, for the domain's port check: replay, learner,
// launcher, and room for monitors, `ddsrl control` and hand-started processes.
constexpr int kOtherParticipants = 16;

class Launcher {
 public:
  explicit Launcher(LaunchOptions o) : o_(std::move(o)) {}

  int run() {
    prepare();
    // Who the launcher's Roster, stop and Status say they come from: receivers obey only their
    // own run's commands.
    id_ = core::dds::NodeId{fleet_.run, "launcher", 0, static_cast<std::uint32_t>(getpid())};
    core::install_stop_handlers();
    {
      core::dds::ParticipantOptions po{.qos_file = fleet_.qos, .domain = fleet_.domain, .run = fleet_.run, .name = "launcher"};
      po.security = fleet_.security;
      po.identity = "launcher";
      core::dds::Participant participant(po);
      participant_ = &participant;
      status_ = participant.reader<msg::Status>(core::dds::profile::kStatusReader, &signal_);
      params_ = participant.reader<msg::Parameters>(core::dds::profile::kParametersReader, &signal_);
      control_ = participant.writer<msg::Control>(core::dds::profile::kControlWriter);
      roster_ = participant.writer<msg::Roster>(core::dds::profile::kControlWriter);
      // Its own heartbeat (what `ddsrl top` shows of the run: evaluations, restarts, budget)
      // and the Control commands of others: a stop from outside ends the run, and says who.
      link_ = std::make_unique<core::dds::NodeLink>(participant, id_, &signal_);
      start_all();
      watch();
      shutdown();
      status_.reset();
      params_.reset();
      control_.reset();
      roster_.reset();
      link_.reset();
      participant_ = nullptr;
    }
    finish();
    log::close_file();
    return exit_code_;
  }

 private:
  void prepare() {
    log::set_source("launcher");
    // Fast DDS files of runs whose launcher was killed before it could remove them.
    const RunRegistry::Cleaned cleaned = registry_.clean_dead_runs();
    dead_runs_files_removed_ = cleaned.files;
    if (cleaned.files > 0) {
      log::info() << "removed " << cleaned.files << " Fast DDS files of " << cleaned.runs.size() << " dead runs";
    }
    if (!o_.resume.empty()) {
      resume_from(o_.resume);
    } else {
      start_new();
    }
    if (folder_) log::add_file(folder_->path("launcher.log"));  // a resumed run's refusal is logged there too
    check_before_start();
    // A new run's folder is written only now: a run refused above leaves nothing to --overwrite.
    if (!folder_) {
      create_folder();
      log::add_file(folder_->path("launcher.log"));
    }
    problem_ = experiment::problem(c_);
    model_ = experiment::make_model(c_, problem_, 0);
    if (!o_.resume.empty()) refuse_misfit_learner_snapshots(folder_->dir(), model_->layout());
    evaluator_ = std::make_unique<evaluation::Evaluator>(c_.env_id, c_.env_options, c_.eval_episodes, c_.seed + 1000);
    progress_ = std::make_unique<experiment::ProgressLine>(static_cast<double>(c_.stop_env_steps), c_.stop_seconds);
    // In the registry before the first participant exists: killed before it notes a file, the
    // run's entry still says when it started, which is how its files are found (shm_cleanup.hpp).
    registry_.record(fleet_.run, fleet_.domain, shm_locked_);
    registered_ = true;
    say("run " + fleet_.run + " on domain " + std::to_string(fleet_.domain) + ", folder " + folder_->dir().string() +
        ", config " + o_.config + ", QoS " + fleet_.qos);
  }

  // Fail here, before any process starts or a new run's folder is written, on what the roles
  // would refuse.
  void check_before_start() {
    if (const std::string why =
            core::dds::domain_problem(fleet_.domain, c_.fleet.actors + c_.fleet.replay_shards - 1 + c_.fleet.learners - 1 +
                                                     kOtherParticipants);
        !why.empty()) {
      throw core::ConfigError(why);
    }
    experiment::actor_options(c_, fleet_);
    experiment::replay_options(c_, fleet_);
    experiment::learner_options(c_, fleet_);
    core::dds::load_qos_file(fleet_.qos);
    if (!fleet_.security.empty()) {
      // Every identity the fleet will use, before a process starts: a refused one names its file.
      for (const char* role : {"launcher", "replay", "learner", "actor"}) {
        if (const std::string why = core::dds::keystore_problem(fleet_.security, role); !why.empty()) {
          throw core::dds::DdsError("DDS Security: " + why);
        }
        if (const std::string why = core::dds::keystore_identity_mismatch(fleet_.security, role); !why.empty()) {
          throw core::dds::DdsError("DDS Security: " + why);
        }
      }
    }
  }

  // A new run: its name and folder (refused when the folder holds a run, unless --overwrite);
  // the folder is made by create_folder().
  void start_new() {
    if (o_.config.empty()) o_.config = core::data_file("configs/cartpole_ppo.yaml");
    if (o_.actors > 0) o_.overrides.push_back("fleet.actors=" + std::to_string(o_.actors));
    c_ = experiment::read_config(o_.config, o_.overrides);
    fleet_.run = !o_.run.empty() ? o_.run : experiment::default_run_name(o_.config);
    if (const std::string why = core::dds::run_name_problem(fleet_.run); !why.empty()) throw core::ConfigError(why);
    fleet_.domain = o_.domain >= 0 ? o_.domain : 1 + static_cast<int>(getpid() % 199);
    fleet_.qos = o_.qos.empty() ? experiment::default_qos_file() : fs::absolute(o_.qos).string();
    fleet_.security = o_.security.empty() ? "" : fs::absolute(o_.security).lexically_normal().string();
    new_dir_ = o_.run_dir.empty() ? fs::path("runs") / fleet_.run : fs::path(o_.run_dir);
    if (RunFolder::holds_a_run(new_dir_) && !o_.overwrite) {
      // Only a launch's folder (run.json) can be resumed; a train's can be replaced.
      const std::string resume = fs::exists(new_dir_ / "run.json")
                                     ? "`ddsrl launch --resume " + new_dir_.string() + "` continues it, "
                                     : std::string("it is not a launch's (no run.json), ");
      throw core::ConfigError(new_dir_.string() + " holds a run already: " + resume +
                              "--overwrite replaces it, or choose another --run-dir");
    }
  }

  void create_folder() {
    // With its lock taken: a live run's folder is never cleared, and a run that started in it
    // since start_new() looked is not written over.
    folder_ = std::make_unique<RunFolder>(new_dir_, o_.config, c_.resolved_yaml,
                                          o_.overwrite ? RunFolder::Existing::kClear : RunFolder::Existing::kRefuse);
    std::ofstream(folder_->path("run.json"))
        << json{{"run", fleet_.run}, {"domain", fleet_.domain}, {"qos", fleet_.qos}, {"security", fleet_.security},
                {"source_config", fs::absolute(o_.config).string()}, {"log_level", o_.log_level}}
               .dump(2)
        << '\n';
  }

  // A run whose launcher died: its name, domain, QoS file and resolved config from its folder;
  // counts continue from its last metrics row; replay and learner from their snapshots.
  void resume_from(const fs::path& dir) {
    // A resumed run is the run as it was: an option that would change it is refused, not
    // silently dropped.
    std::vector<std::string> ignored;
    if (!o_.config.empty()) ignored.push_back("CONFIG");
    if (!o_.overrides.empty()) ignored.push_back("--set");
    if (o_.actors > 0) ignored.push_back("--actors");
    if (!o_.qos.empty()) ignored.push_back("--qos");
    if (!o_.run.empty()) ignored.push_back("--run");
    if (o_.domain >= 0) ignored.push_back("--domain");
    if (!o_.run_dir.empty()) ignored.push_back("--run-dir");
    if (o_.remote_actors) ignored.push_back("--remote-actors");
    if (o_.overwrite) ignored.push_back("--overwrite");
    if (!o_.security.empty()) ignored.push_back("--security");
    if (!ignored.empty()) {
      std::string list;
      for (const auto& name : ignored) list += (list.empty() ? "" : ", ") + name;
      throw core::ConfigError("--resume continues the run of " + dir.string() + " with its own config, name, domain and QoS; " +
                              list + " cannot be given with it");
    }
    if (const std::string who = RunFolder::holder(dir); !who.empty()) {
      throw core::ConfigError(dir.string() + ": in use by " + who + " (its launch is still running: nothing to resume)");
    }
    // A run that met its stop rule is done (a SIGTERMed, interrupted, stopped or failed one
    // may go on; a killed one wrote no summary).
    if (std::ifstream in{dir / "summary.json"}) {
      const json done = json::parse(in, nullptr, false);
      const std::string why = done.is_object() && done.contains("summary") && done["summary"].is_object()
                                  ? done["summary"].value("stop_reason", std::string())
                                  : std::string();
      if (why == "env_steps" || why == "seconds" || why == "target_return") {
        throw core::ConfigError(dir.string() + ": the run ended (its stop rule: " + why +
                                ", summary.json): nothing to resume");
      }
    }
    json run;
    try {
      std::ifstream in(dir / "run.json");
      if (!in) throw std::runtime_error("cannot be read");
      run = json::parse(in);
      fleet_.run = run.at("run").get<std::string>();
      fleet_.domain = run.at("domain").get<int>();
      fleet_.qos = run.at("qos").get<std::string>();
      fleet_.security = run.value("security", std::string());
    } catch (const std::exception& e) {
      throw core::ConfigError((dir / "run.json").string() + ": " + e.what() + " (is it a run folder of ddsrl launch?)");
    }
    if (const std::string why = core::dds::run_name_problem(fleet_.run); !why.empty()) throw core::ConfigError(why);
    o_.config = (dir / "config.yaml").string();
    c_ = experiment::read_config(o_.config, {});
    folder_ = RunFolder::reopen(dir);
    const auto last = experiment::last_csv_row(dir, "metrics.csv");
    const auto value = [&](const char* name) { return last.count(name) ? last.at(name) : 0.0; };
    fleet_status_.continue_from(static_cast<std::uint64_t>(value("env_steps")), static_cast<std::uint64_t>(value("episodes")));
    // Its clock from the latest row of either file: a launch killed after an evaluation and
    // before its next metrics row wrote a later time there.
    const auto evaluated = experiment::last_csv_row(dir, "evaluations.csv");
    resumed_seconds_ = std::max(value("seconds"), evaluated.count("seconds") ? evaluated.at("seconds") : 0.0);
    resumed_steps_ = fleet_status_.env_steps();
    min_version_ = static_cast<std::uint64_t>(value("policy_version")) + 1;
    // Incarnations past the last run's: the processes' Status of both can never be mixed.
    first_incarnation_ = static_cast<std::uint32_t>(std::time(nullptr) % 1000000) * 1000;
    log::info() << "resuming run " << fleet_.run << " at " << value("env_steps") << " env steps";
  }

  // A learner that restores no snapshot starts afresh: after a crash the best it can do, but
  // on a resume a silent restart of the training. So a resume is refused when a learner's
  // snapshots hold another model than the run's config.yaml makes (the file edited since the
  // run began: another network, policy.sde, another algorithm). Snapshots that do not verify
  // are the learner's to skip, as after a crash; none at all (killed before the first) is a
  // fresh start either way.
  void refuse_misfit_learner_snapshots(const fs::path& dir, const core::ModelLayout& want) const {
    static constexpr std::string_view kMisfit = "it holds ";
    for (int k = 0; k < c_.fleet.learners; ++k) {
      core::io::SnapshotStore store(dir / "snapshots", k == 0 ? "learner" : "learner" + std::to_string(k));
      if (store.list().empty()) continue;
      std::vector<core::io::SnapshotStore::Skipped> skipped;
      const auto loaded = store.load_newest(learner::kLearnerSnapshotKind, [&](const core::io::SnapshotFile& f) {
        core::io::Reader in = f.section("model");
        const core::ModelLayout have = core::read_model(in)->layout();
        if (have.hash() != want.hash()) {
          throw std::runtime_error(std::string(kMisfit) + "a model " + have.describe() + ", config.yaml makes " +
                                   want.describe());
        }
        // And the state of the run's algorithm (another one's of the same model, e.g. ppo's
        // for a2c, is of no use to it either: learner::write_state_header puts its name first).
        core::io::Reader state = f.section("learner");
        if (const std::string name = state.string("learner algorithm", 64); name != c_.algorithm_name) {
          throw std::runtime_error(std::string(kMisfit) + "the state of a " + core::quoted(name, 64) +
                                   " learner, config.yaml runs " + c_.algorithm_name);
        }
      }, &skipped);
      const auto misfit = std::find_if(skipped.begin(), skipped.end(),
                                       [](const auto& s) { return s.reason.rfind(kMisfit, 0) == 0; });
      if (!loaded && misfit != skipped.end()) {
        throw core::ConfigError(dir.string() + ": learner " + std::to_string(k) + "'s snapshots do not fit the run's " +
                                "config.yaml (" + core::quoted(misfit->file, 200) + ": " + misfit->reason +
                                "): resumed, it would start training afresh (was config.yaml edited?)");
      }
    }
  }

  void say(const std::string& line) { log::info() << line; }

  // What every role process is started with.
  std::vector<std::string> role_arguments() const {
    std::vector<std::string> a{folder_->path("config.yaml"), "--qos", fleet_.qos, "--run", fleet_.run, "--domain",
                               std::to_string(fleet_.domain), "--log-level", o_.log_level};
    if (!fleet_.security.empty()) a.insert(a.end(), {"--security", fleet_.security});
    return a;
  }

  void start_all() {
    supervisor_ = std::make_unique<Supervisor>(
        fs::read_symlink("/proc/self/exe").string(),
        role_arguments(),
        folder_->dir().string(), [this](const Proc& p) { return role_extras(p); });
    supervisor_->set_first_incarnation(first_incarnation_);
    for (int r = 0; r < c_.fleet.replay_shards; ++r) supervisor_->start("replay", static_cast<std::uint32_t>(r));
    for (int k = 0; k < c_.fleet.learners; ++k) supervisor_->start("learner", static_cast<std::uint32_t>(k));
    for (int i = 0; i < c_.fleet.actors; ++i) {
      if (o_.remote_actors) {
        fleet_status_.expect_remote("actor-" + std::to_string(i));
      } else {
        supervisor_->start("actor", static_cast<std::uint32_t>(i));
      }
    }
    for (const auto& p : supervisor_->procs()) fleet_status_.expect(p->key(), p->incarnation);
    publish_roster();
  }

  // Who speaks for which role and index of the run: the processes' IdentityGate refuses others.
  // A process waiting for its restart is listed as the incarnation to come (the supervisor
  // counts one up at the restart), so what its dead predecessor left in flight is refused at
  // once: a learner's request still waiting at the replay would otherwise take the chunks the
  // restarted learner needs, and the on-policy fleet would wait for them.
  void publish_roster() {
    msg::Roster r;
    core::dds::stamp(id_, r);
    r.sequence_number(roster_sequence_++);
    for (const auto& p : supervisor_->procs()) {
      msg::RosterMember m;
      m.role(p->role);
      m.index(p->index);
      m.incarnation(p->waiting_restart ? p->incarnation + 1 : p->incarnation);
      r.members().push_back(m);
    }
    roster_->write(r, Clock::now() + std::chrono::milliseconds(500));
  }

  // A process of the run claiming a role and index the launcher started, with an incarnation
  // it never started: a duplicate (refused by the run's processes), reported once.
  void report_impostors() {
    for (const auto& [key, incarnation] : fleet_status_.impostors()) {
      if (reported_impostors_.insert({key, incarnation}).second) {
        log::warn() << "a second process claims " << key << " (incarnation " << incarnation
                    << "): not started by this launcher; the run's processes refuse its data";
      }
    }
  }

  // What a (re)started replay or learner needs to continue: its snapshots and, for the
  // learner, versions above every one its earlier lives published.
  std::vector<std::string> role_extras(const Proc& p) const {
    if (p.role == "actor") return {};
    std::vector<std::string> extra = {"--snapshots", folder_->path("snapshots")};
    if (p.role == "learner") {
      extra.insert(extra.end(), {"--min-version", std::to_string(std::max(min_version_, version() + 1))});
      if (latest_) extra.insert(extra.end(), {"--min-epoch", std::to_string(latest_->epoch() + 1)});
    }
    return extra;
  }

  // Which Fast DDS files are this run's: those its living processes hold locked. Recorded in
  // the run registry too, for whoever cleans up after this launcher if it is killed.
  void note_shm_files() {
    const std::size_t before = shm_locked_.size();
    // The launcher's own participant too: a SIGKILLed launcher leaves its segment like any child.
    std::set<pid_t> pids = supervisor_->running_pids();
    pids.insert(getpid());
    for (const std::string& f : shm_files_locked_by(pids)) shm_locked_.insert(f);
    if (shm_locked_.size() != before || !registered_) {
      registry_.record(fleet_.run, fleet_.domain, shm_locked_);
      registered_ = true;
    }
  }

  void take_messages() {
    msg::Status s;
    while (status_->take(s)) fleet_status_.take(s);
    msg::Parameters p;
    while (params_->take(p)) {
      // Ordered by (learner epoch, version): a restarted learner's weights supersede.
      if (!latest_ || wire::order_of(p) >= wire::order_of(*latest_)) latest_ = p;
      if (p.role() == "learner") first_updates_.try_emplace(p.incarnation(), p.updates());
    }
  }

  void fail(const std::string& reason) {
    if (!failure_.empty()) return;
    failure_ = reason;
    log::error() << reason;
  }

  // A stop from outside: a Control of another participant, or a replay or learner that
  // obeyed one (or a signal) before the launcher heard of it. The run ends; not a failure.
  void stopped_from_outside(const StopCause& cause, const std::string& who) {
    if (stopped_by_) return;
    stopped_by_ = cause;
    stop_reason_ = "stopped";
    stopped_how_ = (who.empty() ? "" : who + " stopped by ") + cause.describe();
    // The run's end warns with the reason (a summary line); this is when it came.
    log::info() << "stopping the fleet: " << stopped_how_;
  }

  // A replay or learner that exited 0 stopped on request (the node loop ends on nothing else);
  // its last Status says why. It may still be on its way: wait for it a moment.
  void role_exited_cleanly(const Proc& p) {
    const auto deadline = Clock::now() + std::chrono::seconds(1);
    std::optional<StopCause> cause;
    while (!(cause = fleet_status_.stop_cause(p.key())) && !link_stop() && Clock::now() < deadline) {
      signal_.wait_until(signal_seen_, Clock::now() + kTick);
      take_messages();
    }
    if (stopped_by_) return;  // a Control to the launcher too: that one names the sender
    if (cause) {
      stopped_from_outside(*cause, p.name());
    } else {
      StopCause unknown;
      stopped_from_outside(unknown, p.name());
      stopped_how_ = p.name() + " exited with 0 (a stop on request) without saying why; see " + p.log;
    }
  }

  // Takes Control commands sent to the run by others; true (and stopped_by_ set) on a stop.
  bool link_stop() {
    if (!link_->take_commands()) return stopped_by_.has_value();
    StopCause cause;
    cause.kind = StopCause::kControl;
    cause.by = *link_->stop_from();
    stopped_from_outside(cause, "");
    return true;
  }

  void reap() {
    for (const Supervisor::Event& e : supervisor_->reap()) {
      const Proc& p = *e.proc;
      switch (e.kind) {
        case Supervisor::Event::kExited:
          role_exited_cleanly(p);
          break;
        case Supervisor::Event::kGaveUp:
          fail(p.name() + " " + e.how + " and died " + std::to_string(Supervisor::kMaxQuickDeaths) +
               " times in a row within 10 s of starting; gave up (see " + p.log + ")");
          break;
        case Supervisor::Event::kRestarting:
          log::warn() << p.name() << " " << e.how << "; restarting in " << std::to_string(e.backoff).substr(0, 3)
                      << " s (" << (p.count_when_restarted ? "it exited as asked to stop; counted if it restarts"
                                                       : "restart " + std::to_string(p.restarts))
                      << ", see " << p.log << ")";
          died_at_[p.key()] = Clock::now();
          fleet_status_.mark_down(p.key());
          ready_mark_.erase(p.key());
          publish_roster();
          break;
        case Supervisor::Event::kRestarted:
          fleet_status_.expect(p.key(), p.incarnation);
          publish_roster();
          break;
      }
    }
  }

  // A process that sent no Status for fleet.stall_seconds (stopped, or wedged in a step) is
  // reported, killed and restarted.
  void kill_stalled() {
    const auto bound = std::chrono::milliseconds(static_cast<long>(c_.fleet.stall_seconds * 1000));
    for (const auto& p : supervisor_->procs()) {
      if (!p->running() || p->killed || Clock::now() - fleet_status_.last_heard(p->key()) < bound) continue;
      log::warn() << p->name() << " sent no Status for " << std::chrono::duration<double>(Clock::now() - fleet_status_.last_heard(p->key())).count()
                  << " s (stopped or wedged; the bound is fleet.stall_seconds = " << c_.fleet.stall_seconds
                  << " s): killing it to restart it";
      supervisor_->kill_stalled(*p);
      ++stalls_;
    }
  }

  // With DDS Security, a process the launcher has not heard from for kHandshakeStallAfter
  // since it started, while a handshake of the launcher's participant has been open that long
  // (Fast DDS 2.9's handshake stall, core::dds::Participant::stalled_handshakes), is killed
  // and restarted: a new participant makes a new handshake. The process cannot see it itself
  // (its own job may go on), and the launcher's participant must stay. Before the fleet is
  // ready only; afterwards kill_stalled() does the same for any process gone silent.
  void restart_unheard() {
    if (fleet_.security.empty() || participant_ == nullptr) return;
    const auto after = core::dds::NodeLoop::kHandshakeStallAfter;
    std::vector<Proc*> unheard;
    for (const auto& p : supervisor_->procs()) {
      if (p->running() && !p->killed && !p->waiting_restart && Clock::now() - p->started >= after &&
          !fleet_status_.heard_from(p->key())) {
        unheard.push_back(p.get());
      }
    }
    if (unheard.empty()) return;
    const std::vector<std::string> open = participant_->stalled_handshakes(after);
    if (open.empty()) return;
    std::string names;
    for (const auto& n : open) names += (names.empty() ? "" : ", ") + n;
    for (Proc* p : unheard) {
      log::warn() << p->name() << " not heard " << after.count() << " s after its start while the launcher's DDS Security "
                  << "handshake with " << names << " is still open (Fast DDS 2.9 stalls so now and then): "
                  << "killing it to restart it with a new participant";
      supervisor_->kill_stalled(*p);
      ++handshake_restarts_;
    }
  }

  // Where the learner's updates stood when a restarted replay or learner was ready again.
  struct UpdateMark {
    std::uint32_t learner = 0;  // incarnation; 0: no weights yet
    std::uint64_t updates = 0;
  };

  // Whether the fleet learns again after `p` came back: the learner published the weights of
  // an update made after `mark`. A restarted learner's own first weights are the restored
  // ones, so its mark is that first publication (first_updates_), whenever it comes.
  bool learning_again(const Proc& p, const UpdateMark& mark) const {
    if (!latest_) return false;
    if (p.role == "learner" && c_.fleet.learners > 1) {
      // One of a group: it took the group's weights as it joined; the group goes on learning.
      return fleet_status_.counter(p.key(), "group.members") > 0 && latest_->updates() > mark.updates;
    }
    if (p.role == "learner") {
      const auto first = first_updates_.find(p.incarnation);
      return first != first_updates_.end() && latest_->incarnation() == p.incarnation && latest_->updates() > first->second;
    }
    return latest_->incarnation() != mark.learner || latest_->updates() > mark.updates;
  }

  // A restarted process is back: ready again, and for a replay or learner, the fleet learning
  // again (learning_again()).
  void note_recoveries() {
    for (auto it = died_at_.begin(); it != died_at_.end();) {
      const Proc* p = nullptr;
      for (const auto& q : supervisor_->procs()) {
        if (q->key() == it->first) p = q.get();
      }
      // Its new incarnation's readiness: until the restart, the dead one's last Status says ready.
      if (p && p->running() && !p->waiting_restart && fleet_status_.ready(p->key())) {
        const double seconds = std::chrono::duration<double>(Clock::now() - it->second).count();
        if (!ready_mark_.count(p->key())) {
          log::info() << p->name() << " ready again " << seconds << " s after it died (incarnation " << p->incarnation << ")";
          ready_mark_[p->key()] = latest_ ? UpdateMark{latest_->incarnation(), latest_->updates()} : UpdateMark{};
        }
        if (p->role == "actor" || learning_again(*p, ready_mark_[p->key()])) {
          recoveries_[p->role].push_back(seconds);
          if (p->role != "actor") log::info() << p->name() << " recovered: versions rising again " << seconds << " s after it died";
          ready_mark_.erase(p->key());
          it = died_at_.erase(it);
          continue;
        }
      }
      ++it;
    }
  }

  // Why a process is not ready: what it is doing, and the last line of its log.
  std::string not_ready_because(const Proc& p) const {
    std::string why = p.name();
    if (!p.running()) {
      why += " " + (p.child ? p.child->describe_exit() : std::string("never started"));
    } else if (fleet_status_.last_heard(p.key()) == Clock::time_point{} || p.restarts > 0) {
      why += " running";
    }
    const std::string state = fleet_status_.state(p.key());
    why += state.empty() ? ", never sent a Status" : ", state " + state;
    if (p.restarts > 0) why += ", restarted " + std::to_string(p.restarts) + " times";
    std::ifstream log(p.log);
    std::string line, last;
    while (std::getline(log, line)) {
      if (!line.empty()) last = line;
    }
    return why + (last.empty() ? ", empty log " + p.log : ", its log " + p.log + " ends: " + last);
  }

  bool all_ready() const {
    for (const auto& p : supervisor_->procs()) {
      if (!fleet_status_.ready(p->key())) return false;
    }
    return true;
  }

  // Of every replay shard.
  std::uint64_t replay_size() const { return static_cast<std::uint64_t>(fleet_status_.sum("replay", "size")); }
  // Env steps the replay accepted: what the learner can have seen (lossy profiles lose some).
  std::uint64_t replay_steps() const { return static_cast<std::uint64_t>(fleet_status_.sum("replay", "steps")); }
  // How many versions behind the learner's weights the data of its last update was.
  std::uint64_t policy_lag() const {
    return static_cast<std::uint64_t>(fleet_status_.counter(fleet_status_.lead_learner(), "policy_lag"));
  }
  std::uint64_t version() const { return latest_ ? latest_->version() : 0; }
  double eval_mean() const { return judged_ ? eval_.mean : NAN; }

  std::map<std::string, int> restarts() const {
    std::map<std::string, int> r;
    for (const auto& p : supervisor_->procs()) r[p->key()] = p->restarts;
    return r;
  }

  // The run's clock: seconds since its processes were ready, a resumed run's before it included
  // (so metrics.csv's seconds never go back).
  double run_seconds() const { return resumed_seconds_ + since(start_); }
  // This launch's env steps per second of its wall time (a resumed run's earlier steps are not
  // this launch's).
  double steps_per_second(std::uint64_t steps) const {
    return wall_ > 0 ? static_cast<double>(steps - std::min(steps, resumed_steps_)) / wall_ : 0.0;
  }

  // Once a second: a row of metrics.csv and learner_metrics.csv, status.json, the progress line.
  void report(bool final_line = false) {
    const double t = run_seconds();
    experiment::MetricsRow row = fleet_row(fleet_status_, rates_, t);
    row.policy_version = static_cast<double>(version());
    row.eval_mean = eval_mean();
    row.actors_running = supervisor_->running("actor");
    row.actor_restarts = supervisor_->restarts();
    folder_->append_metrics(row);
    folder_->append_learner_metrics(t, row.env_steps, row.updates, fleet_learner_metrics(fleet_status_));
    json evaluation = {{"running", evaluator_->busy()}, {"version", evaluating_}};
    if (judged_) evaluation["last"] = {{"version", judged_->tag}, {"mean", eval_.mean}, {"episodes", eval_.episodes}};
    folder_->write_status({{"seconds", t},
                           {"env_steps", fleet_status_.env_steps()},
                           {"evaluation", evaluation},
                           {"processes", fleet_status_.processes_json(restarts())},
                           {"guests", fleet_status_.guests_json()},
                           {"replay_recovery", fleet_status_.replay_recovery_json()},
                           {"impostors", impostors_json()}});
    char details[256];
    std::snprintf(details, sizeof details, "episodes %llu  return(100) %.2f  version %llu  replay %.0f  lag %.0f",
                  static_cast<unsigned long long>(fleet_status_.episodes()), fleet_status_.mean_return_100(),
                  static_cast<unsigned long long>(version()), std::isnan(row.replay_size) ? 0.0 : row.replay_size,
                  std::isnan(row.policy_lag) ? 0.0 : row.policy_lag);
    std::string line = details;
    if (judged_) {
      char e[48];
      std::snprintf(e, sizeof e, "  eval %.1f", eval_.mean);
      line += e;
    }
    if (stop_rule_->has_target()) {
      char e[48];
      std::snprintf(e, sizeof e, "  target %g", *c_.stop_target_return);
      line += e;
    }
    progress_->show(t, row.env_steps, row.steps_per_second, line, final_line);
  }

  // The launcher's own Status: what `ddsrl top` shows of the run beyond its processes.
  void heartbeat(const std::string& state, bool force = false) {
    link_->heartbeat(state, [this](msg::Status& s) {
      s.env_steps(fleet_status_.env_steps());
      s.episodes(fleet_status_.episodes());
      s.policy_version(version());
      core::Metrics c = {{"budget.env_steps", static_cast<double>(c_.stop_env_steps)},
                         {"budget.seconds", c_.stop_seconds},
                         {"evaluations", static_cast<double>(evaluations_)}};
      if (stop_rule_ && stop_rule_->has_target()) c.push_back({"target_return", *c_.stop_target_return});
      if (judged_) {
        c.push_back({"eval.mean", eval_.mean});
        c.push_back({"eval.std", eval_.std});
        c.push_back({"eval.version", static_cast<double>(judged_->tag)});
      }
      for (const auto& [key, n] : restarts()) c.push_back({"restarts." + key, static_cast<double>(n)});
      wire::set_counters(c, s);
    }, force);
  }

  // The newest weights in a model of their own, or the reason they do not fit the run's model.
  std::shared_ptr<core::Model> latest_model(std::string& why) {
    std::shared_ptr<core::Model> m = model_->clone();
    why = wire::unpack(*latest_, *m);
    return why.empty() ? m : nullptr;
  }

  // Starts evaluating the newest weights when none is running.
  void start_evaluation() {
    if (!latest_ || evaluator_->busy()) return;
    std::string why;
    std::shared_ptr<core::Model> m = latest_model(why);
    if (!m) {
      fail("the learner's parameters do not fit the run's model: " + why);
      return;
    }
    if (evaluator_->submit(m, latest_->version())) {
      evaluating_ = latest_->version();
      evaluated_at_ = fleet_status_.env_steps();
    }
  }

  // Takes a finished evaluation; true when it reached the target.
  bool take_evaluation(std::optional<evaluation::Evaluation> e) {
    if (!e || e->cancelled) return false;
    if (!e->error.empty()) {
      fail("the evaluation failed: " + e->error);
      return false;
    }
    eval_ = e->stats;
    judged_ = std::move(e);
    judged_steps_ = evaluated_at_;
    ++evaluations_;
    folder_->append_evaluation({run_seconds(), static_cast<double>(evaluated_at_), static_cast<double>(judged_->tag),
                                eval_.mean, eval_.std, static_cast<double>(eval_.episodes)});
    log::info() << "evaluation of version " << judged_->tag << " (at " << evaluated_at_ << " env steps): " << eval_.mean
                << " ± " << eval_.std << " over " << eval_.episodes << " episodes";
    return stop_rule_->meets_target(eval_.mean);
  }

  void watch() {
    const auto ready_deadline = Clock::now() + std::chrono::milliseconds(static_cast<long>(c_.fleet.ready_seconds * 1000));
    stop_rule_ = std::make_unique<StopRule>(c_);
    bool started = false;
    double next_report = 1.0;
    while (failure_.empty()) {
      signal_.wait_until(signal_seen_, Clock::now() + kTick);
      take_messages();
      if (Clock::now() >= next_shm_check_) {
        note_shm_files();
        next_shm_check_ = Clock::now() + std::chrono::milliseconds(250);
      }
      reap();
      if (!failure_.empty()) break;
      if (core::stop_requested()) {
        if (core::stop_signal() == SIGTERM) {
          stop_reason_ = "terminated";
          say("terminated (SIGTERM): every process snapshots and exits; `ddsrl launch --resume " +
              folder_->dir().string() + "` continues the run");
        } else {
          stop_reason_ = "interrupted";
          say("interrupted: stopping the fleet");
        }
        break;
      }
      if (started) {
        kill_stalled();
        note_recoveries();
      }
      report_impostors();
      if (stopped_by_ || link_stop()) break;
      heartbeat(started ? "ready" : "starting");
      if (!started) {
        restart_unheard();
        if (all_ready()) {
          started = true;
          start_ = Clock::now();
          say("all " + std::to_string(supervisor_->procs().size()) + " processes ready after " +
              std::to_string(since(launched_)).substr(0, 4) + " s");
        } else if (Clock::now() > ready_deadline) {
          std::string missing;
          for (const auto& p : supervisor_->procs()) {
            if (!fleet_status_.ready(p->key())) missing += (missing.empty() ? "" : "; ") + not_ready_because(*p);
          }
          fail("not ready after " + std::to_string(static_cast<int>(c_.fleet.ready_seconds)) + " s: " + missing);
        }
        continue;
      }
      if (since(start_) >= next_report) {
        report();
        next_report += 1.0;
      }
      if (take_evaluation(evaluator_->take_result())) {
        stop_reason_ = "target_return";
        break;
      }
      const std::uint64_t steps = fleet_status_.env_steps();
      if (stop_rule_->evaluation_due(steps) && latest_ && !evaluator_->busy()) {
        stop_rule_->evaluation_started(steps);
        start_evaluation();
      }
      const std::string spent = stop_rule_->budget_spent(steps, run_seconds());
      if (!spent.empty()) {
        stop_reason_ = spent;
        break;
      }
    }
    if (started) report(true);
    wall_ = started ? since(start_) : 0;
    heartbeat("stopping", true);
  }

  // Stop command to everyone, then signals for whoever does not listen: within 5 s every
  // child is gone.
  void shutdown() {
    evaluator_->cancel();  // an evaluation of weights the run no longer needs
    note_shm_files();
    if (stop_reason_ == "terminated") {  // snapshot and exit, to be resumed
      supervisor_->terminate_all([this] {
        take_messages();
        signal_.wait_until(signal_seen_, Clock::now() + std::chrono::milliseconds(20));
      });
      take_messages();
      return;
    }
    msg::Control stop;
    core::dds::stamp(id_, stop);
    stop.command("stop");
    control_->write(stop, Clock::now() + std::chrono::milliseconds(300));
    // Processes started by hand into this run obey it too; they need it delivered before
    // this writer goes away (transient-local: also to a reader that matches just now).
    control_->wait_for_acknowledgments(Clock::now() + std::chrono::seconds(1));
    supervisor_->stop_all([this] {
      take_messages();  // the learner's final parameters
      signal_.wait_until(signal_seen_, Clock::now() + std::chrono::milliseconds(20));
    });
    take_messages();
  }

  void finish() {
    const int removed = remove_abandoned_fastdds_files(shm_locked_, fleet_.domain);
    registry_.forget(fleet_.run);
    if (removed > 0) say("removed " + std::to_string(removed) + " abandoned Fast DDS files from /dev/shm");
    const std::uint64_t steps = fleet_status_.env_steps();
    // The policy that met the target is the run's result (later updates may be worse: DQN's
    // are noisy); otherwise the newest weights, evaluated now.
    evaluator_->wait();
    if (stop_reason_ != "target_return" && latest_ && failure_.empty() && stop_reason_ != "interrupted" &&
        stop_reason_ != "terminated" &&
        !(judged_ && judged_->tag == latest_->version())) {
      start_evaluation();
      take_evaluation(evaluator_->wait());
    }
    std::shared_ptr<core::Model> result;
    if (stop_reason_ == "target_return") {
      result = judged_->model;
    } else if (latest_) {
      std::string why;
      result = latest_model(why);
    }
    std::string policy_path;
    if (result) {
      policy_path = folder_->path("policy.bin");
      core::write_policy_file(policy_path, experiment::policy_metadata(c_, static_cast<long>(steps)), *result);
    }
    const bool target = stop_rule_->has_target();
    const bool reached = judged_ && stop_rule_->meets_target(eval_.mean);
    std::string reason;
    if (!failure_.empty()) {
      reason = failure_;
      exit_code_ = 1;
    } else if (stop_reason_ == "interrupted") {
      reason = "interrupted";
      exit_code_ = 130;
    } else if (stop_reason_ == "terminated") {
      reason = "terminated: resumable with ddsrl launch --resume " + folder_->dir().string();
      exit_code_ = 143;
    } else if (stop_reason_ == "stopped") {
      reason = "stopped from outside: " + stopped_how_;
      exit_code_ = 3;
    } else if (target && !reached) {
      reason = "target return " + std::to_string(*c_.stop_target_return) + " not reached: " +
               (judged_ ? "evaluation " + std::to_string(eval_.mean) : std::string("not evaluated")) + " after " +
               std::to_string(steps) + " env steps";
      exit_code_ = 2;
    }
    const json summary = {{"run", fleet_.run},
                          {"run_dir", folder_->dir().string()},
                          {"domain", fleet_.domain},
                          {"env", c_.env_id},
                          {"algorithm", c_.algorithm_name},
                          {"actors", c_.fleet.actors},
                          {"env_steps", steps},
                          {"replay_env_steps", replay_steps()},
                          // Env steps when the evaluated weights were taken: for a run stopped on its
                          // target, the steps it needed (env_steps also counts those taken while the
                          // evaluation ran).
                          {"evaluated_env_steps", judged_ ? json(judged_steps_) : json()},
                          {"wall_seconds", wall_},
                          {"launch_seconds", since(launched_)},
                          {"steps_per_second", steps_per_second(steps)},
                          {"episodes", fleet_status_.episodes()},
                          {"policy_version", version()},
                          {"actor_restarts", supervisor_->restarts("actor")},
                          {"restarts", {{"replay", supervisor_->restarts("replay")},
                                        {"learner", supervisor_->restarts("learner")},
                                        {"actor", supervisor_->restarts("actor")}}},
                          {"stalls", stalls_},
                          {"handshake_restarts", handshake_restarts_},
                          {"recovery_seconds", recoveries_},
                          {"transitions_lost", fleet_status_.transitions_lost()},
                          {"replay_recovery", fleet_status_.replay_recovery_json()},
                          {"resumed", !o_.resume.empty()},
                          {"resumed_env_steps", resumed_steps_},  // the steps of the run before this launch
                          {"seed", c_.seed},
                          {"updates", fleet_status_.counter(fleet_status_.lead_learner(), "updates")},
                          {"stop_reason", failure_.empty() ? stop_reason_ : "failed"},
                          {"stopped_by", stopped_by_json()},
                          {"eval_mean", judged_ ? json(eval_.mean) : json()},
                          {"eval_std", judged_ ? json(eval_.std) : json()},
                          {"eval_episodes", eval_.episodes},
                          {"target_return", target ? json(*c_.stop_target_return) : json()},
                          {"target_reached", reached},
                          {"policy", policy_path},
                          {"ok", exit_code_ == 0},
                          {"reason", reason},
                          {"shm_files_removed", removed},  // this run's, at its end
                          {"dead_runs_shm_files_removed", dead_runs_files_removed_}};  // others', at its start
    folder_->write_summary({{"summary", summary}, {"processes", fleet_status_.processes_json(restarts())}});
    if (!failure_.empty()) {
      log::error() << "failed: " << reason;
    } else if (exit_code_ != 0) {
      log::warn() << reason;
    }
    if (o_.json) {
      std::cout << summary.dump(-1, ' ', false, json::error_handler_t::replace) << std::endl;
    } else {
      char evaluation[64] = "not evaluated";
      if (judged_) std::snprintf(evaluation, sizeof evaluation, "evaluation %.1f", eval_.mean);
      char resumed[64] = "";
      if (resumed_steps_ > 0) std::snprintf(resumed, sizeof resumed, " (resumed at %llu)", static_cast<unsigned long long>(resumed_steps_));
      std::printf("%s %s with %d actors: %llu env steps%s in %.1f s (%.0f steps/s), %s; %s; run folder %s\n",
                  c_.env_id.c_str(), c_.algorithm_name.c_str(), c_.fleet.actors,
                  static_cast<unsigned long long>(steps), resumed, wall_, steps_per_second(steps), evaluation,
                  reason.empty() ? stop_reason_.c_str() : reason.c_str(), folder_->dir().c_str());
    }
  }

  json impostors_json() const {
    json out = json::object();
    for (const auto& [key, incarnation] : fleet_status_.impostors()) out[key].push_back(incarnation);
    return out;
  }

  // Who stopped the run from outside, for summary.json: {"role", "index", "incarnation"} of a
  // Control's sender, {"process", "signal"} for a signal, {"process"} when it did not say.
  json stopped_by_json() const {
    if (!stopped_by_) return json();
    if (stopped_by_->kind == StopCause::kControl) {
      return {{"role", stopped_by_->by.role},
              {"index", stopped_by_->by.index},
              {"incarnation", stopped_by_->by.incarnation},
              {"description", stopped_how_}};
    }
    if (stopped_by_->kind == StopCause::kSignal) return {{"signal", stopped_by_->signal}, {"description", stopped_how_}};
    return {{"description", stopped_how_}};
  }

  LaunchOptions o_;
  experiment::RunConfig c_;
  experiment::FleetArgs fleet_;
  learner::Problem problem_;
  std::unique_ptr<core::Model> model_;  // the run's model: Parameters are unpacked into copies of it
  fs::path new_dir_;  // a new run's folder, made once the checks passed
  std::unique_ptr<RunFolder> folder_;
  std::unique_ptr<Supervisor> supervisor_;
  std::unique_ptr<StopRule> stop_rule_;
  std::unique_ptr<evaluation::Evaluator> evaluator_;
  FleetStatus fleet_status_;
  std::set<std::string> shm_locked_;  // Fast DDS lock files seen held by this run's processes
  int dead_runs_files_removed_ = 0;   // Fast DDS files of dead runs removed at the start
  core::dds::Signal signal_;
  std::unique_ptr<core::dds::Reader<msg::Status>> status_;
  std::unique_ptr<core::dds::Reader<msg::Parameters>> params_;
  std::unique_ptr<core::dds::Writer<msg::Control>> control_;
  std::unique_ptr<core::dds::Writer<msg::Roster>> roster_;
  std::uint64_t roster_sequence_ = 0;
  std::set<std::pair<std::string, std::uint32_t>> reported_impostors_;
  std::unique_ptr<core::dds::NodeLink> link_;
  core::dds::NodeId id_;
  std::optional<StopCause> stopped_by_;  // a stop from outside
  std::string stopped_how_;
  std::optional<msg::Parameters> latest_;
  std::optional<evaluation::Evaluation> judged_;  // the last finished evaluation (its stats: eval_)
  evaluation::EpisodeStats eval_{NAN, NAN, NAN, 0};
  std::uint64_t signal_seen_ = 0, evaluating_ = 0;  // evaluating_: the version last submitted
  int exit_code_ = 0;
  core::dds::Participant* participant_ = nullptr;  // while run() is inside its scope
  int handshake_restarts_ = 0;  // restart_unheard()
  double wall_ = 0;
  Clock::time_point launched_ = Clock::now(), start_ = Clock::now(), next_shm_check_{};
  std::string stop_reason_ = "env_steps", failure_;
  std::unique_ptr<experiment::ProgressLine> progress_;
  experiment::Rates rates_{0.5};  // the fleet's counts come in bursts (experiment::Rates)
  int evaluations_ = 0, stalls_ = 0;
  RunRegistry registry_;
  bool registered_ = false;
  // Where a resumed run continues from: its clock (metrics.csv's seconds, the seconds budget)
  // and the steps this launch did not take (its steps/s).
  double resumed_seconds_ = 0;
  std::uint64_t resumed_steps_ = 0;
  std::uint64_t min_version_ = 0;
  std::uint32_t first_incarnation_ = 0;
  std::map<std::string, Clock::time_point> died_at_;                // replay/learner/actor keys, while down
  std::map<std::string, std::vector<double>> recoveries_;          // role -> seconds from death to ready (and versions rising)
  std::map<std::uint32_t, std::uint64_t> first_updates_;  // learner incarnation -> updates of its first Parameters
  std::map<std::string, UpdateMark> ready_mark_;           // a restarted replay/learner, once ready again
  std::uint64_t evaluated_at_ = 0;  // env steps when the running evaluation's weights were taken
  std::uint64_t judged_steps_ = 0;  // ... and of the last finished one
};

}  // namespace

int launch(LaunchOptions options) { return Launcher(std::move(options)).run(); }

}  // namespace ddsrl::launcher
