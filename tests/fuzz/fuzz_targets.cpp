#include "fuzz_targets.hpp"

#include <unistd.h>

#include <Eigen/Core>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/config.hpp"
#include "core/policy.hpp"
#include "core/q_network.hpp"
#include "evaluation/env_trace.hpp"
#include "experiment/run_config.hpp"

#include "core/io/snapshot_file.hpp"
#include "core/policy_file.hpp"
#include "replay/experience_ingest.hpp"
#include "replay/table.hpp"

namespace ddsrl::fuzz {
namespace {

// A loaded model must be usable: one deterministic action on a zero observation.
void exercise(core::Model& model) {
  const core::ModelLayout layout = model.layout();
  const Eigen::MatrixXf obs = Eigen::MatrixXf::Zero(layout.obs_dim, 1);
  std::vector<int> discrete;
  Eigen::MatrixXf continuous;
  model.act_deterministic(obs, discrete, continuous);
}

}  // namespace

void expect_servable(const std::vector<core::SampledItem>& batch) {
  for (const core::SampledItem& s : batch) {
    if (!(s.probability > 0.0 && s.probability <= 1.0)) {
      throw std::logic_error("sampled key " + std::to_string(s.key) + " with probability " + std::to_string(s.probability) +
                             ": every reply of this table would be refused");
    }
  }
}

int fuzz_policy_file(const std::uint8_t* data, std::size_t size) {
  try {
    core::PolicyFile p = core::decode_policy_file(std::vector<std::uint8_t>(data, data + size), "fuzz");
    exercise(*p.model);
  } catch (const core::io::FormatError&) {
  }
  return 0;
}

int fuzz_snapshot_file(const std::uint8_t* data, std::size_t size) {
  try {
    const core::io::SnapshotFile f =
        core::io::SnapshotFile::parse(std::vector<std::uint8_t>(data, data + size), "fuzz", "");
    for (const std::string& name : f.section_names()) {
      core::io::Reader r = f.section(name);
      if (name == "model") {
        auto model = core::read_model(r);
        exercise(*model);
      } else if (f.kind() == "replay" && name.rfind("table.", 0) == 0) {
        // A restored replay goes on: inserts at the largest priority, batches for the learner.
        auto table = replay::Table::load(r);
        std::vector<core::SampledItem> out;
        table->try_sample(4, out);
        expect_servable(out);
        table->try_insert(core::Transition{{0.0f}, {0.0f}, 0.0f, {0.0f}, 1.0f});
        out.clear();
        table->try_sample(4, out);
        expect_servable(out);
      } else if (f.kind() == "replay" && name == "ingest") {
        // n and gamma come from the run's config; the state of another n is refused.
        replay::ExperienceIngest ingest(3, 0.99f);
        ingest.load(r);
      }
    }
  } catch (const core::io::FormatError&) {
  }
  return 0;
}

int fuzz_config(const std::uint8_t* data, std::size_t size) {
  // read_config takes a file, as every command does; removed when the process exits.
  struct TempFile {
    std::string path = "/tmp/ddsrl-fuzz-config-" + std::to_string(getpid()) + ".yaml";
    ~TempFile() { std::remove(path.c_str()); }
  };
  static const TempFile file;
  const std::string& path = file.path;
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), static_cast<long>(size));
  try {
    const experiment::RunConfig c = experiment::read_config(path, {});
    experiment::problem(c);
  } catch (const core::ConfigError&) {
  }
  return 0;
}

int fuzz_env_trace(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  std::ostringstream out, err;
  evaluation::run_env_trace(in, out, err);
  return 0;
}

std::vector<std::vector<std::uint8_t>> seeds(const char* target) {
  const std::string t = target;
  std::vector<std::vector<std::uint8_t>> out;
  if (t == "policy_file") {
    core::PolicySpec spec;
    spec.obs_dim = 3;
    spec.discrete = false;
    spec.action_dim = 2;
    spec.hidden = {5};
    spec.normalize_obs = true;
    out.push_back(core::encode_policy_file({{"env", "x"}}, core::ActorCritic(spec, 1)));
    core::QNetworkSpec q;
    q.obs_dim = 3;
    q.num_actions = 2;
    q.hidden = {4};
    q.dueling = true;
    q.obs_scale = {1, 2, 3};
    q.obs_offset = {0, 0, 1};
    out.push_back(core::encode_policy_file({{"env", "x"}}, core::QNetwork(q, 2)));
    spec.sde = true;  // kind actor_critic_sde: a 5 x 2 log std matrix
    out.push_back(core::encode_policy_file({{"env", "x"}}, core::ActorCritic(spec, 3)));
  } else if (t == "snapshot_file") {
    for (const char* sampler : {"uniform", "prioritized", "fifo"}) {
      replay::TableOptions o;
      o.sampler = sampler;
      o.capacity = 6;
      o.max_times_sampled = 3;
      o.rate_limiter = {1, 1.0, 5.0};
      replay::Table table(o);
      for (int i = 0; i < 9; ++i) table.try_insert(core::Transition{{1.0f * i, 2}, {1}, 0.5f, {3, 4}, 0.9f}, 1.0 + i);
      std::vector<core::SampledItem> s;
      table.try_sample(2, s);
      replay::ExperienceIngest ingest(3, 0.99f);
      core::ExperienceChunk c;
      c.header = {1, 1, 0, 0};
      c.obs_dim = 1;
      c.action_dim = 1;
      c.envs = 1;
      c.env_index = {0, 0};
      c.obs = {1, 2};
      c.next_obs = {2, 3};
      c.action = {0, 1};
      c.reward = {1, 1};
      c.terminated = {0, 0};
      c.truncated = {0, 0};
      std::vector<core::Transition> ready;
      ingest.add(core::view(c), ready);
      core::io::SnapshotBuilder b("replay");
      table.save(b.section("table.replay"));
      ingest.save(b.section("ingest"));
      out.push_back(b.finish());
    }
  } else {
    out = wire_seeds(target);
  }
  return out;
}

const std::vector<Target>& targets() {
  static const std::vector<Target> t = {
      {"policy_file", fuzz_policy_file}, {"snapshot_file", fuzz_snapshot_file}, {"config", fuzz_config},
      {"env_trace", fuzz_env_trace},     {"experience", fuzz_experience},       {"sample_reply", fuzz_sample_reply},
      {"parameters", fuzz_parameters},   {"control", fuzz_control},             {"priorities", fuzz_priorities},
      {"learner_state", fuzz_learner_state}, {"gradient", fuzz_gradient},
  };
  return t;
}

}  // namespace ddsrl::fuzz
