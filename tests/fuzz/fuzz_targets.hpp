// Entry points for fuzzing everything ddsrl takes from outside (libFuzzer's signature: bytes
// in, 0 out). Each feeds the bytes to the code that takes them in and accepts exactly the
// outcomes that code documents for bad input (a refusal with a reason, core::io::FormatError,
// core::ConfigError); any other exception escapes and any crash is a crash, so a fuzzer (or
// fuzz_regression_test, which runs them over tests/fuzz/corpus and mutations in every build)
// reports it.
//   policy_file    core::decode_policy_file, then the model acts on an observation
//   snapshot_file  core::io::SnapshotFile::parse of any kind, then every section of a "replay"
//                  file as a table (table.*: then batches, an insert at the largest priority,
//                  batches) or an n-step ingest (ingest), and the "model" section of any file
//                  as a model
//   config         a run config's YAML text: experiment::read_config, then problem()
//   env_trace      `ddsrl env trace` input lines: evaluation::run_env_trace
// and the wire (fuzz_wire_targets.cpp): CDR bytes as Fast DDS hands them to a reader (the
// encapsulation header first), deserialized into the wire type, then given to its intake:
//   experience     byte 0 picks the run's spaces (discrete, box, on-policy); the rest is an
//                  Experience: core::validate_chunk, then the replay's n-step ingest and table
//                  (off-policy) or the learner's rollout assembly (on-policy)
//   sample_reply   a SampleReply: wire::from_reply against a 4-input network, and every chunk
//                  it carries through validate_chunk as the learner does
//   parameters     byte 0 picks a Q network or an actor-critic; the rest is Parameters:
//                  wire::unpack into it (then it acts) and return_statistics_of
//   control        byte 0 picks Control, Roster, Status or ReplayProgress: the checkpoint path
//                  confinement, the IdentityGate, the launcher's FleetStatus and status.json,
//                  ddsrl top's FleetView and its JSON, positions_of
//   priorities     byte 0 picks the priority exponent (0.6 or 1); the rest is Priorities: the
//                  replay's Table::update_priorities on a prioritized table, then inserts at the
//                  largest priority and a batch, which must be one the learner accepts
//   learner_state  byte 0 picks dqn or ppo; the rest is a LearnerState (a learner group's
//                  state for a joiner): SnapshotFile::parse and decode_learner_snapshot as the
//                  joiner does, then the restored model acts
// A table that a target loads or updates must go on serving batches the learner takes in
// (wire::from_reply: every probability in (0, 1]); expect_servable throws std::logic_error
// (which no target accepts) otherwise.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/transition.hpp"

namespace ddsrl::fuzz {

using Entry = int (*)(const std::uint8_t* data, std::size_t size);

int fuzz_policy_file(const std::uint8_t* data, std::size_t size);
int fuzz_snapshot_file(const std::uint8_t* data, std::size_t size);
int fuzz_config(const std::uint8_t* data, std::size_t size);
int fuzz_env_trace(const std::uint8_t* data, std::size_t size);
int fuzz_experience(const std::uint8_t* data, std::size_t size);
int fuzz_sample_reply(const std::uint8_t* data, std::size_t size);
int fuzz_parameters(const std::uint8_t* data, std::size_t size);
int fuzz_control(const std::uint8_t* data, std::size_t size);
int fuzz_priorities(const std::uint8_t* data, std::size_t size);
int fuzz_learner_state(const std::uint8_t* data, std::size_t size);
int fuzz_gradient(const std::uint8_t* data, std::size_t size);

void expect_servable(const std::vector<core::SampledItem>& batch);

struct Target {
  const char* name;  // tests/fuzz/corpus/<name>, the binary fuzz_<name>
  Entry entry;
};
const std::vector<Target>& targets();

// Generated seeds (fuzz_seeds writes them into tests/fuzz/corpus): valid inputs of `target`;
// none for config and env_trace, whose seeds are text files (presets, reference trace lines).
std::vector<std::vector<std::uint8_t>> seeds(const char* target);
std::vector<std::vector<std::uint8_t>> wire_seeds(const char* target);  // fuzz_wire_targets.cpp

}  // namespace ddsrl::fuzz
