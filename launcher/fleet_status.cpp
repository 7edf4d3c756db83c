#include "launcher/fleet_status.hpp"

#include <cmath>
#include <numeric>

#include "core/dds/wire.hpp"

namespace ddsrl::launcher {

using nlohmann::json;

json counters_json(const core::Metrics& counters) {
  json out = json::object();
  for (const core::Metric& m : counters) {
    json* at = &out;
    std::size_t from = 0;
    for (std::size_t dot = m.name.find('.'); dot != std::string::npos; dot = m.name.find('.', from)) {
      json& next = (*at)[m.name.substr(from, dot - from)];
      if (!next.is_object()) next = json::object();
      at = &next;
      from = dot + 1;
    }
    const double v = m.value;
    const bool integral = std::isfinite(v) && v == std::floor(v) && std::abs(v) < 9007199254740992.0;
    (*at)[m.name.substr(from)] = integral ? json(static_cast<std::int64_t>(v)) : std::isfinite(v) ? json(v) : json();
  }
  return out;
}

void FleetStatus::expect(const std::string& key, std::uint32_t incarnation) {
  Process& p = known_[key];
  const bool replay = key.rfind("replay-", 0) == 0;
  if (replay && !p.counters.empty()) {
    ReplayDeath d;
    for (const core::Metric& m : p.counters) {
      if (m.name == "steps") d.accepted = m.value;
    }
    // The incarnation that died was the successor of the death before: what it had not yet
    // had re-delivered is still the actors' to resend (replay_recovery_json()).
    std::vector<ReplayDeath>& deaths = replay_deaths_[key];  // each shard its own
    if (!deaths.empty()) d.carried = deaths.back().shortfall();
    deaths.push_back(d);
  }
  // A replay's steps continue from its snapshot: not summed over its incarnations.
  if (!replay) p.earlier_steps += p.env_steps;
  p.counters.clear();
  p.env_steps = 0;
  p.incarnation = incarnation;
  p.incarnations.insert(incarnation);
  p.ready = false;
  p.spoke = false;
  p.heard = std::chrono::steady_clock::now();
}

void FleetStatus::expect_remote(const std::string& key) {
  Process& p = known_[key];
  p.remote = true;
  p.heard = std::chrono::steady_clock::now();
}

void FleetStatus::mark_down(const std::string& key) {
  auto p = known_.find(key);
  if (p != known_.end()) p->second.ready = false;
}

json FleetStatus::replay_recovery_json() const {
  json deaths = json::array();
  std::size_t restarts = 0;
  for (const auto& [key, list] : replay_deaths_) {
    for (std::size_t i = 0; i < list.size(); ++i) {
      const ReplayDeath& d = list[i];
      const bool last = i + 1 == list.size();
      deaths.push_back({{"replay", key},
                        {"accepted_before", d.accepted},
                        {"carried", d.carried},
                        {"restored", d.heard_after ? json(d.restored) : json()},
                        {"redelivered", d.heard_after ? json(d.redelivered) : json()},
                        {"shortfall", d.shortfall()},
                        {"lost", last ? d.shortfall() : 0.0}});
    }
    restarts += list.size();
  }
  double missing = 0;
  for (const auto& key : keys("replay")) missing += counter(key, "missing_steps");
  return {{"restarts", restarts}, {"transitions_lost", transitions_lost()}, {"missing_steps", missing}, {"deaths", deaths}};
}

std::uint64_t FleetStatus::transitions_lost() const {
  // Of each shard, every shortfall but the last was carried into the next death.
  double lost = 0;
  for (const auto& [key, list] : replay_deaths_) lost += list.empty() ? 0.0 : list.back().shortfall();
  return static_cast<std::uint64_t>(lost);
}

std::string FleetStatus::state(const std::string& key) const {
  auto p = known_.find(key);
  return p != known_.end() ? p->second.state : "";
}

std::chrono::steady_clock::time_point FleetStatus::last_heard(const std::string& key) const {
  auto p = known_.find(key);
  return p != known_.end() ? p->second.heard : std::chrono::steady_clock::time_point{};
}

bool FleetStatus::heard_from(const std::string& key) const {
  auto p = known_.find(key);
  return p != known_.end() && p->second.spoke;
}

void FleetStatus::take(const msg::Status& s) {
  if (s.role() == "launcher") return;  // its own (or another launcher's) heartbeat
  const std::string key = s.role() + "-" + std::to_string(s.index());
  auto known = known_.find(key);
  Process* p = nullptr;
  if (known != known_.end()) {
    Process& k = known->second;
    if (k.remote && s.incarnation() != k.incarnation && !k.incarnations.count(s.incarnation()) &&
        k.incarnations.size() < 1024) {
      k.earlier_steps += k.env_steps;  // the remote process was (re)started
      k.env_steps = 0;
      k.incarnation = s.incarnation();
      k.incarnations.insert(s.incarnation());
      k.ready = false;
    }
    if (s.incarnation() != known->second.incarnation) {
      // A previous life's last words, or someone else claiming this role and index (bounded: a
      // hostile sender cannot grow the set for ever).
      if (!known->second.incarnations.count(s.incarnation()) && impostors_.size() < 64) {
        impostors_.insert({key, s.incarnation()});
      }
      return;
    }
    p = &known->second;
  } else {
    // Guests are processes started by hand into the run: roles that exist, and a bounded
    // number of them, so that a sender cannot grow the map (and status.json) for ever.
    if (s.role() != "replay" && s.role() != "learner" && s.role() != "actor") return;
    if (!guests_.count(key) && guests_.size() >= kMaxGuests) return;
    p = &guests_[key];
    p->incarnation = s.incarnation();
  }
  if (s.state() == "ready") p->ready = true;
  p->state = s.state();
  p->spoke = true;
  p->heard = std::chrono::steady_clock::now();
  p->env_steps = s.env_steps();
  p->version = s.policy_version();
  p->counters = core::dds::wire::counters_of(s);
  if (known == known_.end()) return;  // guests' episodes are theirs
  if (auto deaths = replay_deaths_.find(key); deaths != replay_deaths_.end() && !deaths->second.empty()) {
    ReplayDeath& d = deaths->second.back();
    d.heard_after = true;
    for (const core::Metric& m : p->counters) {
      if (m.name == "restored_steps") d.restored = m.value;
      if (m.name == "redelivered_steps") d.redelivered = m.value;
    }
  }
  for (double r : s.returns()) {
    recent_.push_back(r);
    if (recent_.size() > 100) recent_.pop_front();
    ++episodes_;
  }
}

bool FleetStatus::ready(const std::string& key) const {
  auto p = known_.find(key);
  return p != known_.end() && p->second.ready;
}

std::uint64_t FleetStatus::env_steps() const {
  std::uint64_t n = base_steps_;
  for (const auto& [key, p] : known_) {
    if (key.rfind("actor-", 0) == 0) n += p.earlier_steps + p.env_steps;
  }
  return n;
}

double FleetStatus::mean_return_100() const {
  return recent_.empty() ? NAN : std::accumulate(recent_.begin(), recent_.end(), 0.0) / recent_.size();
}

double FleetStatus::counter(const std::string& key, const std::string& name, double fallback) const {
  auto p = known_.find(key);
  if (p == known_.end()) return fallback;
  for (const core::Metric& m : p->second.counters) {
    if (m.name == name) return m.value;
  }
  return fallback;
}

const core::Metrics& FleetStatus::counters(const std::string& key) const {
  static const core::Metrics none;
  auto p = known_.find(key);
  return p == known_.end() ? none : p->second.counters;
}

double FleetStatus::sum(const std::string& role, const std::string& name, double fallback) const {
  double total = 0;
  bool any = false;
  for (const auto& [key, p] : known_) {
    if (key.rfind(role + "-", 0) != 0) continue;
    for (const core::Metric& m : p.counters) {
      if (m.name != name) continue;
      total += m.value;
      any = true;
      break;
    }
  }
  return any ? total : fallback;
}

std::vector<std::string> FleetStatus::keys(const std::string& role) const {
  std::vector<std::string> out;
  for (const auto& [key, p] : known_) {
    if (key.rfind(role + "-", 0) == 0) out.push_back(key);
  }
  return out;
}

std::string FleetStatus::lead_learner() const {
  for (const std::string& key : keys("learner")) {
    if (counter(key, "group.coordinator") == 1) return key;
  }
  return "learner-0";
}

std::optional<core::dds::StopCause> FleetStatus::stop_cause(const std::string& key) const {
  auto p = known_.find(key);
  if (p == known_.end() || p->second.state != "stopping") return std::nullopt;
  return core::dds::StopCause::from_counters(p->second.counters);
}

json FleetStatus::processes_json(const std::map<std::string, int>& restarts) const {
  json processes = json::object();
  for (const auto& [key, p] : known_) {
    auto r = restarts.find(key);
    processes[key] = {{"incarnation", p.incarnation},
                      {"restarts", r != restarts.end() ? r->second : 0},
                      {"ready", p.ready},
                      {"state", p.state},
                      {"env_steps", p.earlier_steps + p.env_steps},
                      {"policy_version", p.version},
                      {"counters", counters_json(p.counters)}};
  }
  return processes;
}

json FleetStatus::guests_json() const {
  json guests = json::object();
  for (const auto& [key, p] : guests_) {
    guests[key] = {{"incarnation", p.incarnation},
                   {"state", p.state},
                   {"env_steps", p.env_steps},
                   {"policy_version", p.version},
                   {"counters", counters_json(p.counters)}};
  }
  return guests;
}

}  // namespace ddsrl::launcher
