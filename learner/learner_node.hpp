// `ddsrl learner`: one algorithm of learner/ fed over DDS (DESIGN.md, "The shape"). It keeps
// `inflight` sample requests outstanding at the replay service, so a reply is already on its
// way while it trains on the previous one and it never idles on a round trip; it publishes
// Parameters every `publish_every` updates with a version rising by one.
//
// On-policy (ppo, a2c, trpo): requests whole rollout chunks from the replay's queue, drops and
// counts chunks whose policy version is more than `max_policy_lag` behind its own, and
// updates on `chunks_per_update` chunks side by side (one version per update).
// DQN: requests transition batches and returns new priorities for prioritized tables.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "core/dds/participant.hpp"
#include "core/node.hpp"
#include "core/policy.hpp"
#include "learner/a2c.hpp"
#include "learner/dqn.hpp"
#include "learner/ppo.hpp"
#include "learner/trpo.hpp"

namespace ddsrl::learner {

struct LearnerNodeOptions {
  core::dds::ParticipantOptions dds;
  core::NodeId id;  // role "learner"
  std::string algorithm = "ppo";  // ppo | a2c | trpo | dqn
  std::uint64_t seed = 1;
  long total_env_steps = 100000;  // the run's budget, for learning-rate and beta schedules
  int publish_every = 1;          // updates between Parameters
  int inflight = 4;               // sample requests kept outstanding
  // On-policy.
  core::PolicySpec policy;
  PpoConfig ppo;
  A2cConfig a2c;
  TrpoConfig trpo;
  int chunks_per_update = 1;
  int max_policy_lag = 0;
  // DQN.
  core::nn::MlpSpec q_spec;
  double q_output_gain = 1.0;  // orthogonal-init gain of the Q head
  DqnConfig dqn;
  std::string table = "replay";
  bool prioritized = false;
  double samples_per_insert = 32;  // for the expected number of updates (beta's schedule)
  // Written as the checkpoint header of policy files (see core/checkpoint.hpp).
  std::string checkpoint_metadata = "{}";
};

class LearnerNode {
 public:
  // Creates the participant and the model. Throws DdsError or std::invalid_argument.
  explicit LearnerNode(LearnerNodeOptions options);
  ~LearnerNode();

  // Trains until core::stop_requested() or a "stop" Control; publishes the last weights
  // before returning. Returns 0.
  int run();

 private:
  void request(std::uint32_t batch);
  void on_policy_reply(const msg::SampleReply& reply);
  void dqn_reply(const msg::SampleReply& reply);
  void publish();
  void checkpoint(const std::string& path);
  std::string counters() const;
  double idle_fraction() const;  // of the time since the first request, spent waiting

  LearnerNodeOptions options_;
  bool on_policy_;
  core::dds::Signal signal_;
  std::unique_ptr<core::dds::Participant> participant_;
  std::unique_ptr<core::NodeLink> link_;
  std::unique_ptr<core::dds::Writer<msg::Parameters>> parameters_;
  std::unique_ptr<core::dds::Writer<msg::SampleRequest>> requests_;
  std::unique_ptr<core::dds::Writer<msg::Priorities>> priorities_;
  std::unique_ptr<core::dds::Reader<msg::SampleReply>> replies_;
  std::unique_ptr<core::ActorCritic> policy_;
  std::unique_ptr<Ppo> ppo_;
  std::unique_ptr<A2c> a2c_;
  std::unique_ptr<Trpo> trpo_;
  std::unique_ptr<core::nn::Mlp<float>> q_;
  std::unique_ptr<Dqn> dqn_;
  std::vector<msg::Experience> batch_;  // on-policy chunks waiting for an update
  // version_: of the weights last published (published_ - 1).
  std::uint64_t version_ = 0, published_ = 0, updates_ = 0, next_request_ = 0, outstanding_ = 0;
  std::uint64_t consumed_steps_ = 0, stale_chunks_ = 0, policy_lag_ = 0;
  std::string last_stats_;
  std::chrono::steady_clock::time_point requested_at_{};
  double idle_seconds_ = 0;
};

}  // namespace ddsrl::learner
