#include "learner/learner_node.hpp"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>

#include "core/checkpoint.hpp"
#include "core/rollout.hpp"
#include "core/wire.hpp"

namespace ddsrl::learner {

using Clock = std::chrono::steady_clock;

LearnerNode::LearnerNode(LearnerNodeOptions options)
    : options_(std::move(options)), on_policy_(options_.algorithm != "dqn") {
  if (on_policy_) {
    policy_ = std::make_unique<core::ActorCritic>(options_.policy, options_.seed);
    if (options_.algorithm == "a2c") {
      a2c_ = std::make_unique<A2c>(*policy_, options_.a2c);
    } else if (options_.algorithm == "trpo") {
      trpo_ = std::make_unique<Trpo>(*policy_, options_.trpo, options_.seed + 1);
    } else {
      ppo_ = std::make_unique<Ppo>(*policy_, options_.ppo, options_.seed + 1);
    }
  } else {
    q_ = std::make_unique<core::nn::Mlp<float>>(options_.q_spec);
    Dqn::init_network(*q_, options_.q_output_gain, options_.seed);
    dqn_ = std::make_unique<Dqn>(*q_, options_.dqn);
  }
  participant_ = std::make_unique<core::dds::Participant>(options_.dds);
  link_ = std::make_unique<core::NodeLink>(*participant_, options_.id, &signal_);
  parameters_ = participant_->writer<msg::Parameters>(core::dds::profile::kParametersWriter);
  requests_ = participant_->writer<msg::SampleRequest>(core::dds::profile::kRequestWriter);
  priorities_ = participant_->writer<msg::Priorities>(core::dds::profile::kRequestWriter);
  replies_ = participant_->reader<msg::SampleReply>(core::dds::profile::kReplyReader, &signal_);
}

LearnerNode::~LearnerNode() = default;

int LearnerNode::run() {
  publish();  // version 0: actors start at once, and late joiners get it (transient-local)
  std::uint64_t seen = 0;
  bool stopping = false;
  bool requested = false;
  const auto on_checkpoint = [this](const std::string& path) { checkpoint(path); };
  // A learner asks for rollout chunks one at a time, or for DQN batches.
  const std::uint32_t batch = on_policy_ ? 1U : static_cast<std::uint32_t>(options_.dqn.batch_size);
  const auto fill = [this](msg::Status& s) {
    s.policy_version(version_);
    s.counters(counters());
  };
  while (!stopping && !core::stop_requested()) {
    stopping = link_->take_commands(on_checkpoint);
    // Requests go out once the replay service listens and can answer: a request or reply
    // written before its reader matched would reach nobody (the topics are volatile).
    if (!requested && requests_->matched() > 0 && replies_->matched() > 0) {
      for (int i = 0; i < options_.inflight; ++i) request(batch);
      requested = true;
      requested_at_ = Clock::now();
    }
    msg::SampleReply reply;
    while (!stopping && replies_->take(reply)) {
      if (reply.learner_index() != options_.id.index || reply.learner_incarnation() != options_.id.incarnation) continue;
      --outstanding_;
      // Ask for the next batch before training on this one: the pipeline stays full.
      request(batch);
      if (on_policy_) {
        on_policy_reply(reply);
      } else {
        dqn_reply(reply);
      }
      stopping = link_->take_commands(on_checkpoint);
      link_->heartbeat("ready", fill);
    }
    link_->heartbeat(requested ? "ready" : "starting", fill);
    // Time spent here with requests out is time the pipeline did not hide a round trip
    // (or the rate limiter held the learner back): the idle fraction in the counters.
    const auto idle_from = Clock::now();
    signal_.wait_until(seen, Clock::now() + std::chrono::milliseconds(50));
    if (requested) idle_seconds_ += std::chrono::duration<double>(Clock::now() - idle_from).count();
  }
  publish();
  link_->heartbeat("stopping", fill, true);
  return 0;
}

void LearnerNode::request(std::uint32_t batch) {
  msg::SampleRequest r;
  core::stamp(options_.id, r);
  r.request_id(next_request_++);
  r.table(on_policy_ ? "queue" : options_.table);
  r.batch_size(batch);
  if (requests_->write(r, Clock::now() + std::chrono::seconds(5))) ++outstanding_;
}

void LearnerNode::on_policy_reply(const msg::SampleReply& reply) {
  batch_.insert(batch_.end(), reply.chunks().begin(), reply.chunks().end());
  // Off by more than the allowed lag (on arrival, or after waiting here while an update
  // ran): the data of a policy too old to correct for.
  std::erase_if(batch_, [&](const msg::Experience& c) {
    const bool stale = c.policy_version() + static_cast<std::uint64_t>(options_.max_policy_lag) < version_;
    stale_chunks_ += stale;
    return stale;
  });
  if (batch_.size() < static_cast<std::size_t>(options_.chunks_per_update)) return;
  std::vector<const msg::Experience*> use;
  std::uint64_t oldest = version_;
  for (int i = 0; i < options_.chunks_per_update; ++i) {
    use.push_back(&batch_[static_cast<std::size_t>(i)]);
    oldest = std::min(oldest, use.back()->policy_version());
  }
  policy_lag_ = version_ - oldest;
  core::Rollout rollout;
  core::wire::from_messages(use, options_.policy.discrete, rollout);
  const float progress =
      std::max(0.0f, 1.0f - static_cast<float>(consumed_steps_) / static_cast<float>(options_.total_env_steps));
  consumed_steps_ += static_cast<std::uint64_t>(rollout.size());
  char stats[128];
  if (ppo_) {
    const PpoStats s = ppo_->update(rollout, progress);
    std::snprintf(stats, sizeof stats, "entropy %.3f kl %.4f", s.entropy, s.approx_kl);
  } else if (a2c_) {
    const A2cStats s = a2c_->update(rollout, progress);
    std::snprintf(stats, sizeof stats, "entropy %.3f value loss %.4f", s.entropy, s.value_loss);
  } else {
    const TrpoStats s = trpo_->update(rollout);
    std::snprintf(stats, sizeof stats, "kl %.4f gain %.4f", s.kl, s.surrogate_gain);
  }
  last_stats_ = stats;
  batch_.erase(batch_.begin(), batch_.begin() + options_.chunks_per_update);
  ++updates_;
  if (updates_ % static_cast<std::uint64_t>(options_.publish_every) == 0) publish();
}

void LearnerNode::dqn_reply(const msg::SampleReply& reply) {
  const std::size_t n = reply.keys().size(), obs = reply.obs_dim(), act = reply.action_dim();
  if (n == 0 || reply.obs().size() != n * obs || reply.next_obs().size() != n * obs ||
      reply.action().size() != n * act || reply.reward().size() != n || reply.discount().size() != n) {
    return;  // not what this learner asked for; the replay only sends validated data
  }
  std::vector<core::SampledItem> batch(n);
  for (std::size_t i = 0; i < n; ++i) {
    core::SampledItem& s = batch[i];
    s.key = reply.keys()[i];
    s.probability = reply.probabilities()[i];
    s.table_size = reply.table_size();
    s.item.obs.assign(reply.obs().begin() + static_cast<long>(i * obs), reply.obs().begin() + static_cast<long>((i + 1) * obs));
    s.item.action.assign(reply.action().begin() + static_cast<long>(i * act),
                         reply.action().begin() + static_cast<long>((i + 1) * act));
    s.item.reward = reply.reward()[i];
    s.item.next_obs.assign(reply.next_obs().begin() + static_cast<long>(i * obs),
                           reply.next_obs().begin() + static_cast<long>((i + 1) * obs));
    s.item.discount = reply.discount()[i];
  }
  const double expected_updates =
      std::max(1.0, options_.total_env_steps * options_.samples_per_insert / options_.dqn.batch_size);
  const float progress = static_cast<float>(std::min(1.0, static_cast<double>(updates_) / expected_updates));
  std::vector<core::Key> keys;
  std::vector<double> priorities;
  const DqnStats s = dqn_->update(batch, progress, keys, priorities);
  char stats[128];
  std::snprintf(stats, sizeof stats, "loss %.4f q %.2f", s.loss, s.mean_q);
  last_stats_ = stats;
  if (options_.prioritized) {
    msg::Priorities p;
    core::stamp(options_.id, p);
    p.table(options_.table);
    p.keys(keys);
    p.priorities(priorities);
    priorities_->write(p, Clock::now() + std::chrono::seconds(5));
  }
  ++updates_;
  if (updates_ % static_cast<std::uint64_t>(options_.publish_every) == 0) publish();
}

void LearnerNode::publish() {
  msg::Parameters p;
  core::stamp(options_.id, p);
  version_ = published_++;
  p.version(version_);
  p.updates(updates_);
  if (on_policy_) {
    core::wire::pack(*policy_, p);
  } else {
    core::wire::pack(*q_, options_.dqn.dueling, p);
  }
  if (!parameters_->write(p, Clock::now() + std::chrono::seconds(5))) {
    std::cerr << "learner: parameters version " << p.version() << " could not be published\n";
  }
}

void LearnerNode::checkpoint(const std::string& path) {
  std::ofstream file(path, std::ios::binary);
  core::write_checkpoint_header(file, options_.checkpoint_metadata);
  if (on_policy_) {
    policy_->save(file);
  } else {
    q_->save(file);
  }
  if (!file) std::cerr << "learner: could not write the checkpoint " << path << '\n';
}

double LearnerNode::idle_fraction() const {
  if (requested_at_ == Clock::time_point{}) return 1.0;
  const double busy_and_idle = std::chrono::duration<double>(Clock::now() - requested_at_).count();
  return busy_and_idle > 0 ? idle_seconds_ / busy_and_idle : 1.0;
}

std::string LearnerNode::counters() const {
  return nlohmann::json{{"updates", updates_},
                        {"version", version_},
                        {"consumed_steps", consumed_steps_},
                        {"stale_chunks_dropped", stale_chunks_},
                        {"policy_lag", policy_lag_},
                        {"requests_outstanding", outstanding_},
                        {"idle_fraction", idle_fraction()},
                        {"stats", last_stats_}}
      .dump();
}

}  // namespace ddsrl::learner
