// Above 350 lines on purpose: the benchmark, its writer and reader child processes and their
// protocol are one experiment that reads best in one place.
#include "bench/bench_transport.hpp"

#include <signal.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <thread>

#include "bench/transport_chunks.hpp"
#include "core/chunk_validator.hpp"
#include "core/config.hpp"
#include "core/data_files.hpp"
#include "core/dds/participant.hpp"
#include "core/dds/raw_pair.hpp"
#include "core/dds/wire.hpp"
#include "core/log.hpp"
#include "core/model.hpp"
#include "core/signals.hpp"
#include "experiment/roles.hpp"
#include "experiment/run_config.hpp"
#include "launcher/child_process.hpp"
#include "launcher/run_registry.hpp"
#include "launcher/shm_cleanup.hpp"

namespace ddsrl::bench {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;
namespace fs = std::filesystem;

constexpr std::uint64_t kLastParameters = ~0ULL;

std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count());
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::min<double>(v.size() - 1, q * (v.size() - 1) + 0.5))];
}

// Bytes of a chunk's arrays (what the transitions weigh; headers left out).
double array_bytes(const msg::Experience& c) {
  return 4.0 * static_cast<double>(c.obs().size() + c.next_obs().size() + c.action().size() + c.reward().size() +
                                   c.env_index().size()) +
         static_cast<double>(c.terminated().size() + c.truncated().size());
}

experiment::RunConfig load(const TransportArgs& a) {
  experiment::RunConfig c = experiment::read_config(a.config, {});
  if (c.algorithm->experience() != core::ExperienceKind::kTransitions) {
    throw core::ConfigError(a.config + ": bench transport takes an off-policy config (its algorithm '" + c.algorithm_name +
                            "' learns from rollouts)");
  }
  if (a.chunk_steps > 0) c.fleet.chunk_steps = a.chunk_steps;
  return c;
}

// A participant of the benchmark; with a keystore, as `identity` (the role whose traffic it
// stands for), so that it is held to that role's permissions.
core::dds::ParticipantOptions participant_options(const TransportArgs& a, const std::string& partition,
                                                  const std::string& name, const std::string& identity) {
  core::dds::ParticipantOptions o{.qos_file = a.qos, .domain = a.domain, .run = partition, .name = name};
  o.security = a.security;
  o.identity = identity;
  return o;
}

// ---- children ----

// Publishes chunks for `seconds`, then waits for their acknowledgment; writes what it sent and
// when it began and ended (steady clock, shared by the processes of the host).
int run_writer(const TransportArgs& a) {
  const experiment::RunConfig c = load(a);
  ChunkSource source(c, c.fleet.actor_envs(c.envs), c.fleet.chunk_steps, a.run, static_cast<std::uint32_t>(a.index));
  // Stepped as an actor steps its envs between writes (random actions: no inference), so the
  // replay's n-step streams see unbroken episodes.
  msg::Experience chunk;
  std::uint64_t sent = 0, failed = 0, first = 0, done = 0;
  auto publish_for = [&](auto& writer) {
    if (!writer.wait_for_reader(Clock::now() + std::chrono::seconds(30))) throw std::runtime_error("no reader matched");
    // Every writer starts at the same moment (given on the shared clock), so that the rate is
    // that of W writers at once, not of whoever matched first.
    while (now_ns() < a.start_ns && !core::stop_requested()) std::this_thread::sleep_for(std::chrono::microseconds(200));
    first = now_ns();
    const auto end = Clock::now() + std::chrono::milliseconds(static_cast<long>(a.seconds * 1000));
    while (Clock::now() < end && !core::stop_requested()) {
      source.next(chunk);
      chunk.chunk_number(sent + failed);
      chunk.policy_version(now_ns());  // the benchmark's send time
      if (writer.write(chunk, std::min(end, Clock::now() + std::chrono::seconds(5)))) {
        ++sent;
      } else if (Clock::now() < end) {
        ++failed;
      }
    }
    writer.wait_for_acknowledgments(Clock::now() + std::chrono::seconds(20));
    done = now_ns();
  };
  if (a.mode == "raw") {
    core::dds::RawExperienceWriter w(a.qos, a.domain, a.run);
    publish_for(w);
  } else {
    // With security, a writer whose handshake with its reader's participant (the replay's, or
    // the bench's own in layer mode) Fast DDS 2.9 left open (README, "Security") never
    // matches; only a new participant gets past it, so it makes one, as `ddsrl control` does
    // (twice at most). It starts late then, and says so (late_writers).
    for (int rebuilds = 0;; ++rebuilds) {
      core::dds::Participant p(participant_options(a, a.run, "bench-writer", "actor"));
      auto w = p.writer<msg::Experience>(core::dds::profile::kExperienceWriter);
      if (!a.security.empty() && rebuilds < 2) {
        const auto deadline = Clock::now() + std::chrono::seconds(30);
        bool stalled = false;
        while (!w->wait_for_matched(1, std::min(deadline, Clock::now() + std::chrono::milliseconds(100))) &&
               Clock::now() < deadline && !core::stop_requested()) {
          const std::string stall = p.handshake_stall(std::chrono::seconds(5));
          if (!stall.empty()) {
            core::log::warn() << stall;
            stalled = true;
            break;
          }
        }
        if (stalled) continue;
        if (w->matched() < 1 && !core::stop_requested()) throw std::runtime_error("no reader matched");
      }
      // Paced as an actor paces itself (actor/node): at most `pace` chunks beyond the newest the
      // replay says it took in (ReplayProgress).
      core::dds::Signal signal;
      std::unique_ptr<core::dds::Reader<msg::ReplayProgress>> progress;
      if (a.pace > 0) progress = p.reader<msg::ReplayProgress>(core::dds::profile::kStatusReader, &signal);
      struct Adapter {
        const TransportArgs& a;
        core::dds::Writer<msg::Experience>& w;
        core::dds::Reader<msg::ReplayProgress>* progress;
        core::dds::Signal& signal;
        std::int64_t taken = -1;
        std::uint64_t seen = 0;
        bool wait_for_reader(Clock::time_point d) { return w.wait_for_matched(1, d); }
        bool write(const msg::Experience& c, Clock::time_point d) {
          while (progress != nullptr) {
            msg::ReplayProgress m;
            while (progress->take(m)) {
              for (const core::ChunkHeader& h : core::dds::wire::positions_of(m)) {
                if (h.actor == static_cast<std::uint32_t>(a.index) && h.incarnation == 1) {
                  taken = std::max(taken, static_cast<std::int64_t>(h.chunk_number));
                }
              }
            }
            if (static_cast<std::int64_t>(c.chunk_number()) - 1 - taken < a.pace) break;
            if (Clock::now() >= d) return false;
            signal.wait_until(seen, std::min(d, Clock::now() + std::chrono::milliseconds(5)));
          }
          return w.write(c, d);
        }
        bool wait_for_acknowledgments(Clock::time_point d) { return w.wait_for_acknowledgments(d); }
      } adapter{a, *w, progress.get(), signal};
      publish_for(adapter);
      break;
    }
  }
  std::ofstream(a.out) << json{{"sent", sent}, {"failed", failed}, {"first_ns", first}, {"done_ns", done}}.dump();
  return 0;
}

int run_param_reader(const TransportArgs& a) {
  core::dds::Participant p(participant_options(a, a.run, "bench-param-reader", "actor"));
  core::dds::Signal signal;
  auto reader = p.reader<msg::Parameters>(core::dds::profile::kParametersReader, &signal);
  std::vector<double> latency_ms;
  std::uint64_t seen = 0;
  const auto deadline = Clock::now() + std::chrono::milliseconds(static_cast<long>((a.seconds + 60) * 1000));
  bool done = false;
  msg::Parameters m;
  while (!done && Clock::now() < deadline && !core::stop_requested()) {
    while (reader->take(m)) {
      if (m.version() == kLastParameters) {
        done = true;
        break;
      }
      if (m.version() > 0) latency_ms.push_back(static_cast<double>(now_ns() - m.updates()) / 1e6);
    }
    signal.wait_until(seen, Clock::now() + std::chrono::milliseconds(50));
  }
  std::ofstream(a.out) << json{{"latency_ms", latency_ms}}.dump();
  return 0;
}

// ---- the benchmark ----

struct Result {
  std::string mode;
  std::uint64_t sent = 0, received = 0, transitions = 0, rejected = 0, sampled = 0;
  int late_writers = 0;  // matched more than 100 ms after the common start
  double seconds = 0, bytes = 0;
  std::vector<double> latency_ms;
  double latency_p50 = NAN, latency_p99 = NAN;  // when the latencies are not all here
  double samples_per_second() const { return seconds > 0 ? received / seconds : NAN; }
  json to_json() const {
    const double s = seconds > 0 ? seconds : NAN;
    json j = {{"mode", mode},
              {"samples", received},
              {"samples_per_second", samples_per_second()},
              {"transitions_per_second", transitions / s},
              {"mb_per_second", bytes / s / 1e6},
              {"loss", sent > 0 ? 1.0 - static_cast<double>(received) / static_cast<double>(sent) : 0.0},
              {"rejected", rejected},
              {"late_writers", late_writers},
              {"latency_p50_ms", latency_ms.empty() ? latency_p50 : percentile(latency_ms, 0.5)},
              {"latency_p99_ms", latency_ms.empty() ? latency_p99 : percentile(latency_ms, 0.99)}};
    if (mode == "replay") j["sampled_transitions_per_second"] = sampled / s;
    return j;
  }
};

class Bench {
 public:
  Bench(const TransportArgs& a, experiment::RunConfig c) : a_(a), c_(std::move(c)) {
    run_ = "bench-transport-" + std::to_string(getpid());
    domain_ = a.domain >= 0 ? a.domain : 1 + static_cast<int>(getpid() % 199);
    a_.domain = domain_;
    char tmpl[] = "/tmp/ddsrl-bench-XXXXXX";
    if (mkdtemp(tmpl) == nullptr) throw std::runtime_error("mkdtemp failed");
    tmp_ = tmpl;
    exe_ = fs::read_symlink("/proc/self/exe").string();
    // Registered as a launcher registers its run: if this process is SIGKILLed, the next
    // launch or `ddsrl clean` removes what its participants left in /dev/shm.
    launcher::mark_scratch_folder(tmp_);
    registry_.record(run_, domain_, {}, tmp_);
  }
  ~Bench() {
    // Left in place when the bench fails: its error names a child's log in there.
    std::error_code ec;
    if (std::uncaught_exceptions() == 0) fs::remove_all(tmp_, ec);
    // Port files of this benchmark's domain that Fast DDS leaves behind (see shm_cleanup).
    launcher::remove_abandoned_fastdds_files(seen_locked_, domain_);
    registry_.forget(run_);
  }

  std::vector<std::string> child_args(const std::string& child, const std::string& mode, const std::string& partition,
                                      int index, const std::string& out) const {
    std::vector<std::string> args{exe_, "bench", "transport", "--child", child, "--mode", mode, "--index", std::to_string(index),
                                  "--run", partition, "--domain", std::to_string(domain_), "--qos", a_.qos, "--config",
                                  a_.config, "--chunk-steps", std::to_string(c_.fleet.chunk_steps), "--seconds",
                                  std::to_string(a_.seconds), "--out", out, "--start-ns", std::to_string(start_ns_)};
    if (!a_.security.empty()) args.insert(args.end(), {"--security", a_.security});
    // Into a replay process, the writers pace themselves as the config's actors do.
    if (mode == "replay" || mode == "intake") args.insert(args.end(), {"--pace", std::to_string(pacing_window())});
    return args;
  }

  int pacing_window() const { return a_.pacing_window >= 0 ? a_.pacing_window : c_.fleet.pacing_window; }

  // The replay's expectation of this config's chunks in `partition`.
  core::ChunkExpectation expectation(const std::string& partition) const {
    experiment::FleetArgs f;
    f.run = partition;
    return experiment::replay_options(c_, f).expect;
  }

  std::vector<std::unique_ptr<launcher::ChildProcess>> start_writers(const std::string& mode, const std::string& partition) {
    // Time to start and match (a few hundred ms on 2 cores; a late writer is reported).
    start_ns_ = now_ns() + 2'000'000'000ULL;
    std::vector<std::unique_ptr<launcher::ChildProcess>> writers;
    for (int i = 0; i < a_.writers; ++i) {
      writers.push_back(std::make_unique<launcher::ChildProcess>(
          child_args("writer", mode, partition, i, file(mode, i, ".json")), file(mode, i, ".log")));
    }
    return writers;
  }

  // What the writers of `mode` sent; their publishing began at `first` and ended at `done`
  // (steady clock, ns). Throws naming a writer's log when it reported nothing.
  void collect_writers(const std::string& mode, Result& r, std::uint64_t& first, std::uint64_t& done) const {
    first = ~0ULL;
    done = 0;
    for (int i = 0; i < a_.writers; ++i) {
      std::ifstream in(file(mode, i, ".json"));
      if (!in) throw std::runtime_error("bench writer " + std::to_string(i) + " (" + mode + ") failed; its log: " + file(mode, i, ".log"));
      const json j = json::parse(in);
      r.sent += j.value("sent", 0ULL);
      if (j.value("first_ns", std::uint64_t{0}) > start_ns_ + 100'000'000ULL) ++r.late_writers;
      first = std::min(first, j.value("first_ns", std::uint64_t{0}));
      done = std::max(done, j.value("done_ns", std::uint64_t{0}));
    }
  }

  // Notes the Fast DDS files that this process and the living ones of `groups` hold, and
  // records them in the run registry when they grew, as the launcher does: if this process is
  // SIGKILLed (~Bench never runs), the next launch or `ddsrl clean` removes them. At most once
  // a second (it reads /proc/locks).
  void note_locked(std::initializer_list<const std::vector<std::unique_ptr<launcher::ChildProcess>>*> groups) {
    if (Clock::now() < next_note_) return;
    next_note_ = Clock::now() + std::chrono::seconds(1);
    std::set<pid_t> pids{getpid()};
    for (const auto* group : groups) {
      for (const auto& c : *group) {
        if (!c->poll()) pids.insert(c->pid());
      }
    }
    const std::size_t before = seen_locked_.size();
    seen_locked_.merge(launcher::shm_files_locked_by(pids));
    if (seen_locked_.size() != before) registry_.record(run_, domain_, seen_locked_, tmp_);
  }

  static bool all_exited(std::vector<std::unique_ptr<launcher::ChildProcess>>& children) {
    bool gone = true;
    for (auto& w : children) gone = w->poll() && gone;
    return gone;
  }
  // SIGKILLs and reaps `children`, noting first the Fast DDS files they hold: a SIGKILLed
  // participant leaves its segments, which ~Bench then removes (launcher/shm_cleanup).
  void kill_all(std::vector<std::unique_ptr<launcher::ChildProcess>>& children) {
    std::set<pid_t> pids;
    for (auto& w : children) {
      if (!w->poll()) pids.insert(w->pid());
    }
    seen_locked_.merge(launcher::shm_files_locked_by(pids));
    for (auto& w : children) {
      w->signal(SIGKILL);
      while (!w->poll()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  // Kills and reaps `children` however the scope ends (an error, a stop), so that none holds
  // Fast DDS files when ~Bench removes them.
  struct Reaped {
    Bench& bench;
    std::vector<std::unique_ptr<launcher::ChildProcess>>& children;
    ~Reaped() { bench.kill_all(children); }
  };

  // raw and layer: this process is the reader.
  Result in_process(const std::string& mode) {
    const std::string partition = run_ + "-" + mode;
    Result r;
    r.mode = mode;
    std::unique_ptr<core::dds::RawExperienceReader> raw;
    std::unique_ptr<core::dds::Participant> participant;
    std::unique_ptr<core::dds::Reader<msg::Experience>> reader;
    core::dds::Signal signal;
    if (mode == "raw") {
      raw = std::make_unique<core::dds::RawExperienceReader>(a_.qos, domain_, partition);
    } else {
      participant = std::make_unique<core::dds::Participant>(participant_options(a_, partition, "bench-reader", "replay"));
      reader = participant->reader<msg::Experience>(core::dds::profile::kExperienceReader, &signal);
    }
    const core::ChunkExpectation expect = expectation(partition);
    auto writers = start_writers(mode, partition);
    const Reaped reaped_writers{*this, writers};
    msg::Experience chunk;
    Clock::time_point first{}, last{};
    std::uint64_t seen = 0;
    const auto hard_deadline = Clock::now() + std::chrono::milliseconds(static_cast<long>((a_.seconds + 60) * 1000));
    Clock::time_point exited_at{};
    const auto count = [&](const msg::Experience& c) {
      last = Clock::now();
      if (r.received == 0) first = last;
      ++r.received;
      r.latency_ms.push_back(static_cast<double>(now_ns() - c.policy_version()) / 1e6);
      r.bytes += array_bytes(c);
      if (mode != "raw" && !core::validate_chunk(core::dds::wire::view_of(c), expect).empty()) {
        ++r.rejected;
        return;
      }
      r.transitions += c.reward().size();
    };
    while (Clock::now() < hard_deadline && !core::stop_requested()) {
      bool got = false;
      if (raw) {
        while (raw->take(chunk)) {
          got = true;
          count(chunk);
        }
      } else {
        // As the replay takes them: many at once.
        while (reader->take_each(16, [&](msg::Experience& c, std::chrono::system_clock::time_point) { count(c); }) > 0) got = true;
      }
      if (!got) {
        note_locked({&writers});
        if (all_exited(writers)) {
          if (exited_at == Clock::time_point{}) exited_at = Clock::now();
          // Every writer waited for its acknowledgments before exiting: what is not here
          // within a moment more is lost.
          if (Clock::now() - exited_at > std::chrono::milliseconds(500)) break;
        }
        if (raw) {
          raw->wait(std::chrono::milliseconds(20));
        } else {
          signal.wait_until(seen, Clock::now() + std::chrono::milliseconds(20));
        }
      }
    }
    kill_all(writers);
    if (core::stop_requested()) return r;  // interrupted: the writers may have left no result
    std::uint64_t first_ns = 0, done_ns = 0;
    collect_writers(mode, r, first_ns, done_ns);
    r.seconds = std::chrono::duration<double>(last - first).count();
    return r;
  }

  // replay and intake: a `ddsrl replay` process is the reader; this process reads its Status
  // and, for "replay", plays its learner.
  Result replay_process(const std::string& mode) {
    const std::string partition = run_ + "-" + mode;
    Result r;
    r.mode = mode;
    std::vector<std::string> argv{exe_, "replay", a_.config, "--qos", a_.qos, "--run", partition, "--domain",
                                  std::to_string(domain_), "--index", "0", "--incarnation", "1", "--log-level", "warn",
                                  "--set", "fleet.chunk_steps=" + std::to_string(c_.fleet.chunk_steps),
                                  // One replay process, on the unsharded topics the writers use.
                                  "--set", "fleet.replay_shards=1"};
    if (mode == "intake") argv.insert(argv.end(), {"--set", c_.algorithm_name + ".samples_per_insert=1e-6"});
    if (!a_.security.empty()) argv.insert(argv.end(), {"--security", a_.security});
    std::vector<std::unique_ptr<launcher::ChildProcess>> service;
    service.push_back(std::make_unique<launcher::ChildProcess>(argv, file(mode + "-replay", 0, ".log")));
    const Reaped reaped_service{*this, service};

    // Status as the launcher reads it; requests as the learner makes them (with a keystore,
    // each under the identity whose permissions allow it).
    core::dds::Participant watcher(participant_options(a_, partition, "bench-watcher", "launcher"));
    core::dds::Signal signal;
    auto status = watcher.reader<msg::Status>(core::dds::profile::kStatusReader, &signal);
    core::dds::Participant learner(participant_options(a_, partition, "bench-learner", "learner"));
    auto requests = learner.writer<msg::SampleRequest>(core::dds::profile::kRequestWriter);
    auto replies = learner.reader<msg::SampleReply>(core::dds::profile::kReplyReader, &signal);
    core::Metrics counters;
    bool ready = false;
    const auto take_status = [&] {
      msg::Status s;
      while (status->take(s)) {
        if (s.role() != "replay" || s.run() != partition) continue;
        ready = ready || s.state() == "ready";
        counters = core::dds::wire::counters_of(s);
      }
    };
    const auto counter = [&](const std::string& name) {
      for (const auto& m : counters) {
        if (m.name == name) return m.value;
      }
      return 0.0;
    };
    std::uint64_t seen = 0;
    const auto start_deadline = Clock::now() + std::chrono::seconds(30);
    while (!(ready && requests->matched() > 0 && replies->matched() > 0) && Clock::now() < start_deadline) {
      if (all_exited(service)) throw std::runtime_error("the replay process exited at start; its log: " + file(mode + "-replay", 0, ".log"));
      note_locked({&service});
      take_status();
      signal.wait_until(seen, Clock::now() + std::chrono::milliseconds(20));
    }
    if (!ready) throw std::runtime_error("the replay process was not ready within 30 s; its log: " + file(mode + "-replay", 0, ".log"));

    const core::ReplaySpec spec = c_.algorithm->replay();
    const std::string table = experiment::replay_options(c_, experiment::FleetArgs{}).tables.at(0).name;
    std::uint64_t next_request = 0, answered = 0;
    const auto ask = [&] {
      msg::SampleRequest q;
      q.run(partition);
      q.role("learner");
      q.index(0);
      q.incarnation(1);
      q.request_id(next_request++);
      q.table(table);
      q.batch_size(static_cast<std::uint32_t>(spec.batch_size));
      requests->write(q, Clock::now() + std::chrono::seconds(1));
    };
    if (mode == "replay") {
      for (int i = 0; i < c_.fleet.inflight; ++i) ask();
    }
    auto writers = start_writers(mode, partition);
    const Reaped reaped_writers{*this, writers};
    msg::SampleReply reply;
    const auto serve = [&] {
      while (replies->take(reply)) {
        ++answered;
        r.sampled += reply.reward().size();
        ask();
      }
    };
    const auto hard_deadline = Clock::now() + std::chrono::milliseconds(static_cast<long>((a_.seconds + 60) * 1000));
    while (!all_exited(writers) && Clock::now() < hard_deadline && !core::stop_requested()) {
      note_locked({&service, &writers});
      if (mode == "replay") serve();
      take_status();
      signal.wait_until(seen, Clock::now() + std::chrono::milliseconds(20));
    }
    kill_all(writers);
    if (core::stop_requested()) return r;  // interrupted: the writers may have left no result
    std::uint64_t first_ns = 0, done_ns = 0;
    collect_writers(mode, r, first_ns, done_ns);
    // Every chunk was acknowledged, so it is in the replay's reader: wait until its Status has
    // counted them all (or stopped counting: the rest is lost).
    double last_count = -1;
    auto changed = Clock::now();
    while (Clock::now() < hard_deadline && Clock::now() - changed < std::chrono::seconds(2) && !core::stop_requested()) {
      if (mode == "replay") serve();  // what the rate limiter holds back goes in as batches go out
      take_status();
      if (counter("chunks") + counter("rejected") >= static_cast<double>(r.sent)) break;
      if (counter("chunks") != last_count) {
        last_count = counter("chunks");
        changed = Clock::now();
      }
      signal.wait_until(seen, Clock::now() + std::chrono::milliseconds(20));
    }
    service.front()->signal(SIGTERM);
    const auto stop_deadline = Clock::now() + std::chrono::seconds(10);
    while (!service.front()->poll() && Clock::now() < stop_deadline) {
      take_status();  // its last Status, sent as it stops, has its final counters
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    take_status();
    kill_all(service);
    r.received = static_cast<std::uint64_t>(counter("chunks"));
    r.transitions = static_cast<std::uint64_t>(counter("steps"));
    r.rejected = static_cast<std::uint64_t>(counter("rejected"));
    r.bytes = static_cast<double>(r.transitions) * bytes_per_step();
    r.latency_p50 = counter("intake_latency_p50_ms");
    r.latency_p99 = counter("intake_latency_p99_ms");
    r.seconds = static_cast<double>(done_ns - first_ns) / 1e9;
    return r;
  }

  double bytes_per_step() const {
    const experiment::FleetArgs f;
    const core::ChunkExpectation e = experiment::replay_options(c_, f).expect;
    return 4.0 * (2 * e.obs_dim + e.action_dim + 2) + 2;
  }

  Result experience(const std::string& mode) {
    return mode == "raw" || mode == "layer" ? in_process(mode) : replay_process(mode);
  }

  json parameters() {
    const std::string partition = run_ + "-parameters";
    core::dds::Participant p(participant_options(a_, partition, "bench-learner", "learner"));
    auto writer = p.writer<msg::Parameters>(core::dds::profile::kParametersWriter);
    std::vector<std::unique_ptr<launcher::ChildProcess>> readers;
    const Reaped reaped_readers{*this, readers};
    for (int i = 0; i < a_.param_readers; ++i) {
      readers.push_back(std::make_unique<launcher::ChildProcess>(child_args("param-reader", "layer", partition, i, file("param", i, ".json")),
                                                                 file("param", i, ".log")));
    }
    if (!writer->wait_for_matched(a_.param_readers, Clock::now() + std::chrono::seconds(30))) {
      throw std::runtime_error("parameter readers did not match within 30 s");
    }
    note_locked({&readers});
    // The config's model, as its learner broadcasts it.
    const std::unique_ptr<core::Model> model = experiment::make_model(c_, experiment::problem(c_), 1);
    msg::Parameters m;
    core::dds::wire::pack(*model, m);
    const auto period = std::chrono::nanoseconds(static_cast<long>(1e9 / a_.param_hz));
    const auto end = Clock::now() + std::chrono::milliseconds(static_cast<long>(a_.seconds * 1000));
    std::uint64_t version = 1;
    for (auto next = Clock::now(); Clock::now() < end && !core::stop_requested(); next += period) {
      std::this_thread::sleep_until(next);
      m.version(version++);
      m.updates(now_ns());
      writer->write(m, Clock::now() + std::chrono::seconds(1));
    }
    m.version(kLastParameters);
    writer->write(m, Clock::now() + std::chrono::seconds(1));
    writer->wait_for_acknowledgments(Clock::now() + std::chrono::seconds(5));
    std::vector<double> all;
    for (int i = 0; i < a_.param_readers; ++i) {
      const auto deadline = Clock::now() + std::chrono::seconds(20);
      while (!readers[static_cast<std::size_t>(i)]->poll() && Clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      readers[static_cast<std::size_t>(i)]->signal(SIGKILL);
      while (!readers[static_cast<std::size_t>(i)]->poll()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      std::ifstream in(file("param", i, ".json"));
      if (!in) throw std::runtime_error("parameter reader " + std::to_string(i) + " failed; its log: " + file("param", i, ".log"));
      const auto v = json::parse(in).at("latency_ms").get<std::vector<double>>();
      all.insert(all.end(), v.begin(), v.end());
    }
    return {{"readers", a_.param_readers},
            {"bytes", m.weights().size() * 4},
            {"rate_hz", a_.param_hz},
            {"received", all.size()},
            {"expected", (version - 1) * static_cast<std::uint64_t>(a_.param_readers)},
            {"latency_p50_ms", percentile(all, 0.5)},
            {"latency_p99_ms", percentile(all, 0.99)}};
  }

 private:
  std::string file(const std::string& what, int i, const char* ext) const {
    return tmp_ + "/" + what + "-" + std::to_string(i) + ext;
  }

  TransportArgs a_;
  experiment::RunConfig c_;
  std::string run_, tmp_, exe_;
  int domain_ = 0;
  launcher::RunRegistry registry_;
  std::set<std::string> seen_locked_;  // Fast DDS files this process and its children held
  Clock::time_point next_note_{};      // note_locked()'s next turn
  std::uint64_t start_ns_ = 0;  // when the writers of the current mode begin
};

}  // namespace

int run_bench_transport(TransportArgs a) {
  if (a.qos.empty()) a.qos = experiment::default_qos_file();
  a.qos = fs::absolute(a.qos).string();
  if (a.config.empty()) a.config = core::resolve_config("cartpole_dqn");
  a.config = fs::absolute(a.config).string();
  if (!a.security.empty()) a.security = fs::absolute(a.security).lexically_normal().string();
  core::install_stop_handlers();
  if (a.child == "writer") return run_writer(a);
  if (a.child == "param-reader") return run_param_reader(a);
  core::dds::load_qos_file(a.qos);
  experiment::RunConfig c = load(a);
  const int steps_per_chunk = c.fleet.chunk_steps * c.fleet.actor_envs(c.envs);
  Bench bench(a, c);
  std::vector<Result> results;
  for (const std::string& mode : a.modes) {
    // The raw pair's topic is in no role's permissions: with security it is not measured.
    if (mode == "raw" && !a.security.empty()) continue;
    results.push_back(bench.experience(mode));
    if (core::stop_requested()) break;
  }
  // SIGINT or SIGTERM, in either phase: what was measured so far is not a result. 130 for
  // both, as the help's table says of every command but launch (whose 143 means "resumable").
  const auto interrupted = [] {
    if (!core::stop_requested()) return false;
    std::cerr << "ddsrl bench transport: interrupted (signal " << core::stop_signal() << "); no result\n";
    return true;
  };
  if (interrupted()) return 130;
  const json params = bench.parameters();
  if (interrupted()) return 130;
  json out = {{"qos", a.qos}, {"security", a.security}, {"config", a.config}, {"env", c.env_id},
              {"writers", a.writers}, {"chunk_steps", c.fleet.chunk_steps}, {"transitions_per_chunk", steps_per_chunk},
              {"seconds", a.seconds}, {"pacing_window", a.pacing_window >= 0 ? a.pacing_window : c.fleet.pacing_window}};
  std::map<std::string, double> rate;
  for (const Result& r : results) {
    out[r.mode] = r.to_json();
    rate[r.mode] = r.samples_per_second();
  }
  if (rate.count("raw") && rate.count("layer")) out["layer_over_raw"] = rate["layer"] / rate["raw"];
  out["parameters"] = params;
  if (a.json) {
    std::cout << out.dump() << std::endl;
    return 0;
  }
  std::printf("%s, %s: %d writers, chunks of %d transitions (%s)\n", fs::path(a.config).filename().c_str(), c.env_id.c_str(),
              a.writers, steps_per_chunk, fs::path(a.qos).filename().c_str());
  std::printf("%-7s %10s %14s %8s %8s %9s %9s %16s\n", "mode", "chunks/s", "transitions/s", "MB/s", "loss", "p50 ms",
              "p99 ms", "sampled trans/s");
  for (const Result& r : results) {
    const json j = r.to_json();
    std::printf("%-7s %10.0f %14.0f %8.1f %8.4f %9.2f %9.2f %16s\n", r.mode.c_str(), j["samples_per_second"].get<double>(),
                j["transitions_per_second"].get<double>(), j["mb_per_second"].get<double>(), j["loss"].get<double>(),
                j["latency_p50_ms"].get<double>(), j["latency_p99_ms"].get<double>(),
                j.contains("sampled_transitions_per_second")
                    ? std::to_string(static_cast<long>(j["sampled_transitions_per_second"].get<double>())).c_str()
                    : "");
  }
  if (out.contains("layer_over_raw")) std::printf("layer / raw throughput: %.2f\n", out["layer_over_raw"].get<double>());
  std::printf("parameters (%zu bytes) to %d readers at %.0f Hz: p50 %.2f ms, p99 %.2f ms, %zu of %zu received\n",
              params["bytes"].get<std::size_t>(), a.param_readers, a.param_hz, params["latency_p50_ms"].get<double>(),
              params["latency_p99_ms"].get<double>(), params["received"].get<std::size_t>(),
              params["expected"].get<std::size_t>());
  return 0;
}

}  // namespace ddsrl::bench
