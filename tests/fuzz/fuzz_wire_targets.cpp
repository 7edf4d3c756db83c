// The wire's fuzz entry points (fuzz_targets.hpp): CDR bytes -> the generated type's
// deserialize (what Fast DDS runs on every received sample, on its own thread, where an
// escaping exception would end the process) -> the code that takes the message in.
#include <fastdds/rtps/common/SerializedPayload.h>

#include <Eigen/Core>
#include <cstring>

#include "core/chunk_validator.hpp"
#include "core/dds/identity_gate.hpp"
#include "core/dds/safe_type_support.hpp"
#include "core/dds/wire.hpp"
#include "core/paths.hpp"
#include "core/policy.hpp"
#include "core/replay_shards.hpp"
#include "core/q_network.hpp"
#include "core/config.hpp"
#include "core/io/snapshot_file.hpp"
#include "learner/algorithm.hpp"
#include "learner/learner_snapshot.hpp"
#include "learner/node/group_round.hpp"
#include "fuzz_targets.hpp"
#include "idl/ddsrlPubSubTypes.h"
#include "launcher/fleet_status.hpp"
#include "monitor/fleet_view.hpp"
#include "replay/experience_ingest.hpp"
#include "replay/table.hpp"

namespace ddsrl::fuzz {
namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;
namespace wire = core::dds::wire;

// As every ddsrl reader decodes (core/dds/safe_type_support.hpp).
template <class Generated, class T>
bool deserialize(const std::uint8_t* data, std::size_t size, T& out) {
  core::dds::SafeTypeSupport<Generated> support;
  SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  return support.deserialize(&payload, &out);
}

template <class Support, class T>
std::vector<std::uint8_t> serialize(const T& m, std::uint8_t selector) {
  Support support;
  SerializedPayload_t payload(support.getSerializedSizeProvider(const_cast<T*>(&m))());
  support.serialize(const_cast<T*>(&m), &payload);
  std::vector<std::uint8_t> out{selector};
  out.insert(out.end(), payload.data, payload.data + payload.length);
  return out;
}

constexpr const char* kRun = "fuzz";

// The spaces byte 0 of an experience input selects: CartPole-like discrete off-policy, a
// 3-input 1-action box off-policy, CartPole on-policy.
core::ChunkExpectation expectation(std::uint8_t selector) {
  switch (selector % 3) {
    case 0: return {kRun, 4, 1, 2, false};
    case 1: return {kRun, 3, 1, 0, false};
    default: return {kRun, 4, 1, 2, true};
  }
}

core::ExperienceChunk seed_chunk(std::uint8_t selector) {
  const core::ChunkExpectation e = expectation(selector);
  core::ExperienceChunk c;
  c.header = {1, 7, 0, 3};
  c.obs_dim = e.obs_dim;
  c.action_dim = 1;
  const int steps = 3, envs = 2, n = steps * envs;
  c.envs = envs;
  for (int i = 0; i < n; ++i) {
    c.env_index.push_back(static_cast<std::uint32_t>(i % envs));
    for (int k = 0; k < e.obs_dim; ++k) {
      c.obs.push_back(0.1f * static_cast<float>(i + k));
      c.next_obs.push_back(0.1f * static_cast<float>(i + k + 1));
    }
    c.action.push_back(e.num_actions > 0 ? static_cast<float>(i % 2) : 0.5f);
    c.reward.push_back(1.0f);
    c.terminated.push_back(i == n - 1 ? 1 : 0);
    c.truncated.push_back(0);
  }
  if (e.on_policy) {
    c.steps = steps;
    c.log_prob.assign(n, -0.69f);
    c.value.assign(n, 1.0f);
    c.bootstrap_value.assign(n, 0.0f);
    c.last_value.assign(envs, 1.0f);
    c.last_obs.assign(static_cast<std::size_t>(envs * e.obs_dim), 0.0f);
  }
  return c;
}

msg::Experience seed_message(std::uint8_t selector) {
  msg::Experience m;
  wire::to_message(seed_chunk(selector), m);
  m.run(kRun);
  m.role("actor");
  m.index(1);
  m.incarnation(7);
  return m;
}

std::unique_ptr<core::Model> model(std::uint8_t selector) {
  if (selector % 2 == 0) {
    core::QNetworkSpec q;
    q.obs_dim = 4;
    q.num_actions = 2;
    q.hidden = {8, 8};
    return std::make_unique<core::QNetwork>(q, 1);
  }
  core::PolicySpec p;
  p.obs_dim = 3;
  p.discrete = false;
  p.action_dim = 1;
  p.hidden = {8};
  p.normalize_obs = true;
  return std::make_unique<core::ActorCritic>(p, 1);
}

void act(core::Model& m) {
  const core::ModelLayout layout = m.layout();
  const Eigen::MatrixXf obs = Eigen::MatrixXf::Zero(layout.obs_dim, 1);
  std::vector<int> discrete;
  Eigen::MatrixXf continuous;
  m.act_deterministic(obs, discrete, continuous);
}

// The replay's prioritized table of a DQN run: the priority exponent PER uses (0.6) or the
// largest a config may give (1).
replay::TableOptions priority_table(std::uint8_t selector) {
  replay::TableOptions o;
  o.sampler = "prioritized";
  o.priority_exponent = selector % 2 == 0 ? 0.6 : 1.0;
  o.capacity = 8;
  o.rate_limiter.samples_per_insert = 0;
  return o;
}

core::Transition transition(int i) { return {{0.1f * static_cast<float>(i), 1, 2, 3}, {1}, 1.0f, {1, 2, 3, 4}, 0.99f}; }

}  // namespace

int fuzz_experience(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  msg::Experience m;
  if (!deserialize<msg::ExperiencePubSubType>(data + 1, size - 1, m)) return 0;
  const core::ChunkExpectation e = expectation(data[0]);
  if (!core::validate_chunk(wire::view_of(m), e).empty()) return 0;
  if (e.on_policy) {
    core::Rollout rollout;
    wire::to_rollout({&m}, true, rollout);
    return 0;
  }
  // The replay's intake: n-step streams, then a table.
  replay::ExperienceIngest ingest(3, 0.99f);
  std::vector<core::Transition> out;
  ingest.add(wire::view_of(m), out);
  ingest.add(wire::view_of(m), out);  // the same chunk again: a stream break, not a crash
  replay::TableOptions o;
  o.capacity = 16;
  o.rate_limiter.samples_per_insert = 0;
  replay::Table table(o);
  for (core::Transition& t : out) table.try_move_in(t);
  return 0;
}

int fuzz_sample_reply(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  msg::SampleReply m;
  if (!deserialize<msg::SampleReplyPubSubType>(data + 1, size - 1, m)) return 0;
  core::TransitionBatch batch;
  if (wire::from_reply(m, 4, 1, batch).empty()) {
    // As a sharded learner takes it: one part of a batch beside another shard's, asked for a
    // portion that data[0] may make wrong, the split by the sizes it reports.
    const auto portion = static_cast<std::uint32_t>(batch.size()) + (data[0] % 3 == 0 ? 1u : 0u);
    core::TransitionBatch merged;
    core::merge_shard_batches({{&batch, portion}, {&batch, static_cast<std::uint32_t>(batch.size())}}, merged);
    const std::uint32_t total = static_cast<std::uint32_t>(data[0]) * 257u;
    const auto portions = core::shard_portions(total, {batch.table_size, m.table_size(), -1 + data[0] % 2});
    if (portions[0] + portions[1] + portions[2] != total) __builtin_trap();
  }
  const core::ChunkExpectation e = expectation(2);
  for (const msg::Experience& c : m.chunks()) core::validate_chunk(wire::view_of(c), e);
  return 0;
}

int fuzz_parameters(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  msg::Parameters m;
  if (!deserialize<msg::ParametersPubSubType>(data + 1, size - 1, m)) return 0;
  std::unique_ptr<core::Model> target = model(data[0]);
  if (wire::unpack(m, *target).empty()) act(*target);
  wire::return_statistics_of(m);
  wire::describe(m.layout());
  return 0;
}

// The algorithms a learner group's state is decoded for: dqn (even) or ppo (odd) on a
// CartPole-sized problem with small networks.
struct GroupProblem {
  std::shared_ptr<learner::Algorithm> algorithm;
  learner::Problem problem;
};
const GroupProblem& group_problem(std::uint8_t selector) {
  static const std::vector<GroupProblem> all = [] {
    std::vector<GroupProblem> out;
    for (const char* name : {"dqn", "ppo"}) {
      core::ConfigNode root = core::ConfigNode::load_string(std::string(name) + ": {}\n", "fuzz.yaml");
      GroupProblem g{learner::find_algorithm(name).configure(root.child(name)), {}};
      g.problem.network.obs_dim = 4;
      g.problem.network.discrete = true;
      g.problem.network.action_dim = 2;
      g.problem.network.hidden = {8, 8};
      g.problem.obs_low.assign(4, -1e30f);
      g.problem.obs_high.assign(4, 1e30f);
      out.push_back(std::move(g));
    }
    return out;
  }();
  return all[selector % 2];
}

int fuzz_learner_state(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  msg::LearnerState m;
  if (!deserialize<msg::LearnerStatePubSubType>(data + 1, size - 1, m)) return 0;
  // What a joining learner does with it (learner/node: adopt_group_state): the whole learner,
  // verified and decoded for its own algorithm and problem, or refused with the reason.
  const GroupProblem& g = group_problem(data[0]);
  try {
    const core::io::SnapshotFile f = core::io::SnapshotFile::parse(m.snapshot(), "fuzz", learner::kLearnerSnapshotKind);
    learner::RestoredLearner r = learner::decode_learner_snapshot(f, *g.algorithm, g.problem, 1);
    act(*r.model);
  } catch (const core::io::FormatError&) {
  }
  return 0;
}

int fuzz_gradient(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  msg::Gradient m;
  if (!deserialize<msg::GradientPubSubType>(data + 1, size - 1, m)) return 0;
  // What a member does with another's part of a round (learner/node/learner_group.cpp ->
  // combine_round): combined with its own values, the sender as the coordinator or as another
  // member, of the same weights or not. Byte 0: own length (bits 0-2), whether the sender
  // coordinates (3), the operation (4-5), whether the fingerprints agree (6).
  const std::size_t n = data[0] & 7;
  std::vector<double> own(n);
  for (std::size_t i = 0; i < n; ++i) own[i] = 0.5 * static_cast<double>(i) - 1.0;
  const bool sender_coordinates = (data[0] & 8) != 0;
  const auto op = static_cast<learner::GradientSync::Op>(((data[0] >> 4) & 3) % 3);
  const std::uint64_t own_fingerprint = (data[0] & 64) != 0 ? m.weights_hash() : m.weights_hash() ^ 1;
  // In index order: the sender is learner 1; this learner 2 when the sender coordinates, else 0.
  const std::uint32_t self = sender_coordinates ? 2 : 0;
  std::vector<learner::RoundPart> parts = {{1, &m}};
  parts.insert(sender_coordinates ? parts.end() : parts.begin(), learner::RoundPart{self, nullptr});
  std::vector<double> result;
  const learner::RoundOutcome out =
      learner::combine_round(op, own, own_fingerprint, sender_coordinates ? 1 : self, parts, result);
  if (!out.expelled.empty()) return 0;
  // Our own values are finite: they are in the result, whatever the other part was.
  if (result.size() != n || out.combined < 1 || out.combined > 2) std::abort();
  if (out.combined == 1 && op != learner::GradientSync::Op::kMax && n > 0 && result != own) std::abort();
  return 0;
}

int fuzz_control(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t* body = data + 1;
  const std::size_t n = size - 1;
  switch (data[0] % 4) {
    case 0: {
      msg::Control m;
      if (!deserialize<msg::ControlPubSubType>(body, n, m)) return 0;
      std::string why;
      core::confined_path("/nonexistent/run/checkpoints", m.path(), why);
      break;
    }
    case 1: {
      msg::Roster m;
      if (!deserialize<msg::RosterPubSubType>(body, n, m)) return 0;
      core::dds::IdentityGate gate(kRun);
      gate.take(m);
      for (const msg::RosterMember& r : m.members()) gate.admit(r.role(), r.index(), r.incarnation());
      break;
    }
    case 2: {
      msg::Status m;
      if (!deserialize<msg::StatusPubSubType>(body, n, m)) return 0;
      launcher::FleetStatus fleet;
      fleet.expect(m.role() + "-" + std::to_string(m.index()), m.incarnation());
      fleet.take(m);
      fleet.take(m);
      // As status.json and ddsrl top --json write them: invalid UTF-8 replaced.
      const auto dump = [](const nlohmann::json& j) { return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace); };
      dump(launcher::counters_json(wire::counters_of(m)));
      monitor::FleetView view;
      view.take(m);
      view.take(m);
      dump(monitor::to_json(view.snapshot()));
      break;
    }
    default: {
      msg::ReplayProgress m;
      if (!deserialize<msg::ReplayProgressPubSubType>(body, n, m)) return 0;
      wire::positions_of(m);
      break;
    }
  }
  return 0;
}

int fuzz_priorities(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  msg::Priorities m;
  if (!deserialize<msg::PrioritiesPubSubType>(data + 1, size - 1, m)) return 0;
  replay::Table table(priority_table(data[0]));
  for (int i = 0; i < 6; ++i) table.try_insert(transition(i));  // keys 1..6
  // As the replay applies them (ReplayService::apply_priorities, after its run check).
  try {
    table.update_priorities(std::vector<core::Key>(m.keys().begin(), m.keys().end()), m.values());
  } catch (const std::invalid_argument&) {
    return 0;  // counted as bad_priorities
  }
  std::vector<core::SampledItem> batch;
  table.try_sample(8, batch);
  expect_servable(batch);
  for (int i = 6; i < 9; ++i) table.try_insert(transition(i));  // at the largest priority, evicting
  batch.clear();
  table.try_sample(8, batch);
  expect_servable(batch);
  return 0;
}

std::vector<std::vector<std::uint8_t>> wire_seeds(const char* target) {
  const std::string t = target;
  std::vector<std::vector<std::uint8_t>> seeds;
  if (t == "experience") {
    for (std::uint8_t s = 0; s < 3; ++s) seeds.push_back(serialize<msg::ExperiencePubSubType>(seed_message(s), s));
  } else if (t == "sample_reply") {
    std::vector<core::SampledItem> items(2);
    for (std::size_t i = 0; i < items.size(); ++i) {
      items[i].key = i + 1;
      items[i].probability = 0.5;
      items[i].table_size = 10;
      items[i].item = core::Transition{{1, 2, 3, 4}, {1}, 1.0f, {2, 3, 4, 5}, 0.99f};
    }
    msg::SampleReply r;
    wire::to_reply(items, 4, 1, r);
    r.run(kRun);
    r.table_size(10);
    seeds.push_back(serialize<msg::SampleReplyPubSubType>(r, 0));
    // The defect the target found: two shards' table sizes whose sum overflowed in
    // merge_shard_batches (first byte 1: the parts fit, so the sizes are summed).
    r.table_size(6917529027641081866);
    seeds.push_back(serialize<msg::SampleReplyPubSubType>(r, 1));
    msg::SampleReply q;
    q.run(kRun);
    q.chunks().push_back(seed_message(2));
    seeds.push_back(serialize<msg::SampleReplyPubSubType>(q, 0));
  } else if (t == "parameters") {
    for (std::uint8_t s = 0; s < 2; ++s) {
      msg::Parameters p;
      wire::pack(*model(s), p);
      p.run(kRun);
      p.version(3);
      seeds.push_back(serialize<msg::ParametersPubSubType>(p, s));
    }
  } else if (t == "control") {
    msg::Control c;
    c.run(kRun);
    c.command("checkpoint");
    c.path("a/b");
    seeds.push_back(serialize<msg::ControlPubSubType>(c, 0));
    msg::Roster r;
    r.run(kRun);
    r.role("launcher");
    r.sequence_number(1);
    msg::RosterMember member;
    member.role("actor");
    member.index(0);
    member.incarnation(5);
    r.members().push_back(member);
    seeds.push_back(serialize<msg::RosterPubSubType>(r, 1));
    msg::Status s;
    s.run(kRun);
    s.role("replay");
    s.state("ready");
    s.seconds(3);
    s.env_steps(100);
    s.returns({1, 2});
    msg::Counter k;
    k.name("replay.size");
    k.value(5);
    s.counters().push_back(k);
    k.name("rejected.wrong_sizes");
    s.counters().push_back(k);
    seeds.push_back(serialize<msg::StatusPubSubType>(s, 2));
    msg::ReplayProgress g;
    g.run(kRun);
    msg::ActorPosition a;
    a.index(1);
    a.chunk_number(4);
    g.positions().push_back(a);
    seeds.push_back(serialize<msg::ReplayProgressPubSubType>(g, 3));
  } else if (t == "learner_state") {
    // A fresh learner's whole state, as a coordinator sends it to a joiner.
    for (std::uint8_t sel = 0; sel < 2; ++sel) {
      const GroupProblem& g = group_problem(sel);
      auto m = g.algorithm->make_model(g.problem, 1);
      std::unique_ptr<learner::RolloutLearner> rollout;
      std::unique_ptr<learner::TransitionLearner> transition;
      if (sel == 0) {
        transition = g.algorithm->make_transition_learner(*m, g.problem, 1);
      } else {
        rollout = g.algorithm->make_rollout_learner(*m, g.problem, 1);
      }
      msg::LearnerState s;
      s.run(kRun);
      s.role("learner");
      s.to_index(1);
      s.round(7);
      s.members(3);
      s.snapshot(learner::encode_learner_snapshot({}, *m, rollout.get(), transition.get()));
      seeds.push_back(serialize<msg::LearnerStatePubSubType>(s, sel));
    }
  } else if (t == "gradient") {
    // A member's parts as they go out: single precision, double precision, a hello.
    msg::Gradient g;
    g.run(kRun);
    g.role("learner");
    g.index(1);
    g.incarnation(3);
    g.round(12);
    g.members(3);
    g.op(1);
    g.weights_hash(0x1234);
    g.floats({0.25f, -1.5f, 3.0f});
    seeds.push_back(serialize<msg::GradientPubSubType>(g, 3 | 64));
    g.floats({});
    g.values({0.1, -0.2, 1e-300, 7.0});
    g.op(0);
    seeds.push_back(serialize<msg::GradientPubSubType>(g, 4 | 8 | 64));
    g.values({});
    g.op(3);
    g.members(0);
    seeds.push_back(serialize<msg::GradientPubSubType>(g, 0));
  } else if (t == "priorities") {
    for (std::uint8_t s = 0; s < 2; ++s) {
      msg::Priorities p;
      p.run(kRun);
      p.role("learner");
      p.table("replay");
      p.keys({1, 3, 5, 7});
      p.values({0.5, 2.0, 1e-6, 3.0});
      seeds.push_back(serialize<msg::PrioritiesPubSubType>(p, s));
    }
  }
  return seeds;
}

}  // namespace ddsrl::fuzz
