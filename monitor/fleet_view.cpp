#include "monitor/fleet_view.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/dds/node.hpp"
#include "core/dds/wire.hpp"

namespace ddsrl::monitor {

namespace {

double seconds_between(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

double counter(const core::Metrics& c, const std::string& name, double fallback = NAN) {
  for (const core::Metric& m : c) {
    if (m.name == name) return m.value;
  }
  return fallback;
}

// The sum of counters named table_<t>.<what>, or `fallback` (a counter) when there is none.
double table_sum(const core::Metrics& c, const std::string& what, const std::string& fallback) {
  double sum = 0;
  bool any = false;
  const std::string end = "." + what;
  for (const core::Metric& m : c) {
    if (m.name.rfind("table_", 0) == 0 && m.name.size() > end.size() &&
        m.name.compare(m.name.size() - end.size(), end.size(), end) == 0) {
      sum += m.value;
      any = true;
    }
  }
  return any ? sum : counter(c, fallback);
}

int role_rank(const std::string& role) {
  if (role == "launcher") return 0;
  if (role == "replay") return 1;
  if (role == "learner") return 2;
  if (role == "actor") return 3;
  return 4;
}

}  // namespace

void FleetView::take(const msg::Status& s, Clock::time_point now) {
  if (!runs_.count(s.run()) && runs_.size() >= kMaxRuns) return;
  auto [it, fresh] = runs_.try_emplace(s.run());
  if (fresh) order_.push_back(s.run());
  Run& run = it->second;
  const std::string key = s.role() + "-" + std::to_string(s.index());
  if (!run.processes.count(key) && run.processes.size() >= kMaxProcesses) return;
  run.heard = now;
  Process& p = run.processes[key];
  if (p.incarnations == 0 || p.incarnation != s.incarnation()) {
    p.earlier_steps += p.env_steps;
    p.earlier_episodes += p.episodes;
    p.env_steps = p.episodes = 0;
    p.history.clear();
    p.incarnation = s.incarnation();
    ++p.incarnations;
  }
  p.role = s.role();
  p.index = s.index();
  p.state = s.state();
  p.uptime = s.seconds();
  p.env_steps = static_cast<double>(s.env_steps());
  p.episodes = static_cast<double>(s.episodes());
  p.version = static_cast<double>(s.policy_version());
  p.counters = core::dds::wire::counters_of(s);
  p.heard = now;
  const double updates = counter(p.counters, "updates", 0);
  // Transitions sampled: the replay's tables', or on-policy the learner's consumed steps.
  const double samples = s.role() == "learner" ? counter(p.counters, "consumed_steps")
                                               : table_sum(p.counters, "samples", "no such counter");
  p.history.push_back({s.seconds(), p.env_steps, updates, table_sum(p.counters, "inserts", "steps"), samples});
  while (p.history.size() > 2 &&
         (p.history.back().seconds - p.history.front().seconds > 5 || p.history.size() > kMaxHistory)) {
    p.history.pop_front();
  }
  if (s.role() == "actor") {
    for (double r : s.returns()) {
      run.returns.push_back(r);
      if (run.returns.size() > 100) run.returns.pop_front();
    }
  }
}

std::vector<RunRow> FleetView::snapshot(Clock::time_point now) {
  std::vector<RunRow> out;
  std::vector<std::string> keep;
  for (const std::string& name : order_) {
    Run& run = runs_[name];
    const double silent = seconds_between(run.heard, now);
    if (silent > 120) {
      runs_.erase(name);
      continue;
    }
    keep.push_back(name);
    RunRow r;
    r.run = name;
    r.heard = silent;
    double steps_rate = 0, updates_rate = NAN, inserts_rate = NAN, samples_rate = NAN;
    bool any_starting = false, any_stopping = false, replay_sampled = false;
    double launcher_steps = 0, launcher_episodes = 0;  // the whole run's, a resumed one's earlier steps too
    const auto rate_of = [](const Process& p, double Sample::*field) -> double {
      if (p.history.size() < 2) return NAN;
      const Sample &a = p.history.front(), &b = p.history.back();
      return b.seconds - a.seconds >= 0.4 ? (b.*field - a.*field) / (b.seconds - a.seconds) : NAN;
    };
    for (auto& [key, p] : run.processes) {
      ProcessRow row;
      row.key = key;
      row.role = p.role;
      row.index = p.index;
      row.incarnation = p.incarnation;
      row.heard = seconds_between(p.heard, now);
      row.state = row.heard > 2 && p.state != "stopping" ? "silent" : p.state;
      row.uptime = p.uptime;
      row.env_steps = p.earlier_steps + p.env_steps;
      row.policy_version = p.version;
      row.restarts = p.incarnations - 1;
      if (p.state == "stopping") {
        if (auto cause = core::dds::StopCause::from_counters(p.counters)) row.stop = cause->describe();
      }
      ++r.processes;
      r.ready += p.state == "ready" && row.heard <= 2;
      any_starting = any_starting || p.state == "starting";
      any_stopping = any_stopping || p.state == "stopping";
      if (p.role == "actor") {
        r.env_steps += row.env_steps;
        r.episodes += p.earlier_episodes + p.episodes;
        if (row.heard <= 2) {
          const double v = rate_of(p, &Sample::env_steps);
          if (std::isfinite(v)) steps_rate += v;
        }
      } else if (p.role == "learner") {
        r.version = std::isnan(r.version) ? p.version : std::max(r.version, p.version);
        r.policy_lag = counter(p.counters, "policy_lag");
        r.idle_fraction = counter(p.counters, "idle_fraction");
        updates_rate = rate_of(p, &Sample::updates);
        if (!replay_sampled) samples_rate = rate_of(p, &Sample::samples);
        for (const core::Metric& m : p.counters) {
          if (m.name.find('/') != std::string::npos) r.losses.push_back(m);
        }
      } else if (p.role == "replay") {
        // Replay shards: summed.
        const auto add = [](double& to, double v) {
          if (std::isfinite(v)) to = (std::isfinite(to) ? to : 0) + v;
        };
        add(r.replay_size, counter(p.counters, "size"));
        add(inserts_rate, rate_of(p, &Sample::inserts));
        double sampled = rate_of(p, &Sample::samples);
        if (std::isfinite(sampled)) {
          if (!replay_sampled) samples_rate = NAN;  // the replay's count, not the learner's
          replay_sampled = true;
          add(samples_rate, sampled);
        }
      } else if (p.role == "launcher") {
        r.eval = counter(p.counters, "eval.mean");
        launcher_steps = std::max(launcher_steps, row.env_steps);
        launcher_episodes = std::max(launcher_episodes, p.earlier_episodes + p.episodes);
      }
      for (const core::Metric& m : p.counters) {
        if (m.name.rfind("rejected_", 0) == 0 && m.value > 0) r.rejected[p.role + " " + m.name.substr(9)] = m.value;
      }
      r.rows.push_back(std::move(row));
    }
    // The actors count what they did; the launcher the run's whole (since before a resume).
    r.env_steps = std::max(r.env_steps, launcher_steps);
    r.episodes = std::max(r.episodes, launcher_episodes);
    // The launcher's restart counts, when it reports them, are the truth (it sees deaths
    // whose heartbeats never came).
    for (ProcessRow& row : r.rows) {
      for (const auto& [key, p] : run.processes) {
        if (p.role != "launcher") continue;
        row.restarts = counter(p.counters, "restarts." + row.key, row.restarts);
      }
      if (row.role != "launcher") r.restarts += row.restarts;
    }
    std::sort(r.rows.begin(), r.rows.end(), [](const ProcessRow& a, const ProcessRow& b) {
      return std::make_pair(role_rank(a.role), a.index) < std::make_pair(role_rank(b.role), b.index);
    });
    r.steps_per_second = steps_rate;
    r.updates_per_second = updates_rate;
    r.inserts_per_second = inserts_rate;
    r.samples_per_second = samples_rate;
    if (!run.returns.empty()) {
      r.return_100 = std::accumulate(run.returns.begin(), run.returns.end(), 0.0) / run.returns.size();
    }
    r.state = silent > 5 ? "ended" : any_stopping ? "stopping" : any_starting ? "starting" : "running";
    out.push_back(std::move(r));
  }
  order_ = keep;
  return out;
}

nlohmann::json to_json(const std::vector<RunRow>& runs) {
  using nlohmann::json;
  const auto n = [](double v) { return std::isfinite(v) ? json(v) : json(); };
  json out = json::array();
  for (const RunRow& r : runs) {
    json processes = json::array();
    for (const ProcessRow& p : r.rows) {
      processes.push_back({{"key", p.key},
                           {"role", p.role},
                           {"index", p.index},
                           {"incarnation", p.incarnation},
                           {"state", p.state},
                           {"restarts", p.restarts},
                           {"uptime", p.uptime},
                           {"heard", p.heard},
                           {"env_steps", p.env_steps},
                           {"policy_version", p.policy_version},
                           {"stop", p.stop}});
    }
    json losses = json::object();
    for (const core::Metric& m : r.losses) losses[m.name] = n(m.value);
    out.push_back({{"run", r.run},
                   {"state", r.state},
                   {"processes_heard", r.processes},
                   {"processes_ready", r.ready},
                   {"env_steps", r.env_steps},
                   {"steps_per_second", n(r.steps_per_second)},
                   {"episodes", r.episodes},
                   {"return_100", n(r.return_100)},
                   {"eval", n(r.eval)},
                   {"policy_version", n(r.version)},
                   {"policy_lag", n(r.policy_lag)},
                   {"replay_size", n(r.replay_size)},
                   {"inserts_per_second", n(r.inserts_per_second)},
                   {"samples_per_second", n(r.samples_per_second)},
                   {"updates_per_second", n(r.updates_per_second)},
                   {"idle_fraction", n(r.idle_fraction)},
                   {"restarts", r.restarts},
                   {"rejected", r.rejected},
                   {"losses", losses},
                   {"heard", r.heard},
                   {"processes", processes}});
  }
  return {{"runs", out}};
}

}  // namespace ddsrl::monitor
