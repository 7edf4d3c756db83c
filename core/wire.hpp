// The in-process types <-> the wire types of idl/ddsrl.idl, in one place so that what an
// actor sends and what a learner reads can never drift apart: model weights and their layout
// (Parameters), and on-policy rollouts (Experience chunks). Pure functions; no DDS here.
#pragma once

#include <string>
#include <vector>

#include "core/nn/mlp.hpp"
#include "core/policy.hpp"
#include "core/rollout.hpp"
#include "idl/ddsrl.h"

namespace ddsrl::core::wire {

// The layout of an actor-critic or a Q network, with its hash filled in.
msg::ModelLayout layout_of(const ActorCritic& policy);
msg::ModelLayout layout_of(const nn::Mlp<float>& q, bool dueling);

// A hash of every field of `layout` except `hash` (FNV-1a over a canonical text form).
std::uint64_t layout_hash(const msg::ModelLayout& layout);

// Describes the layout for log lines: "actor_critic 4-64-64-2 / 4-64-64-1 tanh".
std::string describe(const msg::ModelLayout& layout);

// Fills parameters' layout, weights and normalizer statistics from the model (version and
// sender fields are the caller's).
void pack(const ActorCritic& policy, msg::Parameters& out);
void pack(const nn::Mlp<float>& q, bool dueling, msg::Parameters& out);

// Copies the weights into the model when the message's layout (and its hash, and the
// weight count) match the model's; otherwise leaves the model alone and returns the reason,
// e.g. "layout actor_critic 4-32-2 ... does not match 4-64-64-2 ...". Empty string: applied.
std::string unpack(const msg::Parameters& in, ActorCritic& policy);
std::string unpack(const msg::Parameters& in, nn::Mlp<float>& q, bool dueling);

// A rollout as one on-policy Experience chunk (the sender fields and policy version are the
// caller's).
void to_message(const Rollout& rollout, bool discrete, msg::Experience& out);

// Concatenates on-policy chunks of equal length T into one rollout whose envs are the
// chunks' envs side by side (step t of chunk c's env i is column t*K + offset_c + i, the
// layout GAE reads). Chunks must have been validated (replay/chunk_validator); throws
// std::invalid_argument when their lengths or sizes differ.
void from_messages(const std::vector<const msg::Experience*>& chunks, bool discrete, Rollout& out);

}  // namespace ddsrl::core::wire
