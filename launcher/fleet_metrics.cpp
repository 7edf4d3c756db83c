#include "launcher/fleet_metrics.hpp"

#include <cmath>

namespace ddsrl::launcher {

namespace {

// The sum of the replay's counters named table_<name>.<what>, or NaN when it has no table.
double table_sum(const core::Metrics& replay, const std::string& what) {
  double sum = 0;
  bool any = false;
  const std::string end = "." + what;
  for (const core::Metric& m : replay) {
    if (m.name.rfind("table_", 0) == 0 && m.name.size() > end.size() &&
        m.name.compare(m.name.size() - end.size(), end.size(), end) == 0) {
      sum += m.value;
      any = true;
    }
  }
  return any ? sum : NAN;
}

}  // namespace

experiment::MetricsRow fleet_row(const FleetStatus& f, experiment::Rates& rates, double t) {
  experiment::MetricsRow row;
  const double steps = static_cast<double>(f.env_steps());
  row.seconds = t;
  row.env_steps = steps;
  row.steps_per_second = rates.rate("env_steps", steps, t);
  if (std::isnan(row.steps_per_second)) row.steps_per_second = t > 0 ? steps / t : NAN;
  row.episodes = static_cast<double>(f.episodes());
  row.mean_return_100 = f.mean_return_100();
  const std::string lead = f.lead_learner();
  row.policy_lag = f.counter(lead, "policy_lag", NAN);
  // Replay shards: what they hold and move together.
  row.replay_size = f.sum("replay", "size", NAN);
  double inserts = NAN, samples = NAN;
  for (const std::string& key : f.keys("replay")) {
    const double i = table_sum(f.counters(key), "inserts"), s = table_sum(f.counters(key), "samples");
    if (!std::isnan(i)) inserts = (std::isnan(inserts) ? 0 : inserts) + i;
    if (!std::isnan(s)) samples = (std::isnan(samples) ? 0 : samples) + s;
  }
  if (std::isnan(inserts)) inserts = f.sum("replay", "steps", NAN);
  if (std::isnan(samples)) samples = f.counter(lead, "consumed_steps", NAN);
  row.inserts_per_second = rates.rate("inserts", inserts, t);
  row.samples_per_second = rates.rate("samples", samples, t);
  row.updates = f.counter(lead, "updates", NAN);
  row.updates_per_second = rates.rate("updates", row.updates, t);
  row.replay_steps = f.sum("replay", "steps", NAN);
  return row;
}

core::Metrics fleet_learner_metrics(const FleetStatus& f) {
  core::Metrics out;
  for (const core::Metric& m : f.counters(f.lead_learner())) {
    if (m.name.find('/') != std::string::npos) out.push_back(m);
  }
  double epsilon = 0;
  int actors = 0;
  for (const std::string& key : f.keys("actor")) {
    const double e = f.counter(key, "rollout/exploration_rate", NAN);
    if (std::isfinite(e)) {
      epsilon += e;
      ++actors;
    }
  }
  if (actors > 0) out.push_back({"rollout/exploration_rate", epsilon / actors});
  return out;
}

}  // namespace ddsrl::launcher
