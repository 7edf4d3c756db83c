// A CartPole experience chunk as an actor sends it, for tests that play actors.
#pragma once

#include <cstdint>
#include <string>

#include "idl/ddsrl.h"

namespace ddsrl::testing_fleet {

// A chunk of `steps` CartPole steps of `actor` (incarnation 1), one env. On-policy: with the
// log-probabilities, values and bootstrap values a rollout carries.
inline msg::Experience cartpole_chunk(const std::string& run, std::uint64_t number, int steps, bool on_policy = false,
                                      std::uint32_t actor = 3) {
  msg::Experience c;
  c.run(run);
  c.role("actor");
  c.index(actor);
  c.incarnation(1);
  c.chunk_number(number);
  c.obs_dim(4);
  c.action_dim(1);
  c.envs(1);
  for (int s = 0; s < steps; ++s) {
    c.env_index().push_back(0);
    for (int j = 0; j < 4; ++j) {
      c.obs().push_back(0.01f * static_cast<float>(s + j));
      if (!on_policy) c.next_obs().push_back(0.01f * static_cast<float>(s + j + 1));
    }
    c.action().push_back(static_cast<float>(s % 2));
    c.reward().push_back(1.0f);
    c.terminated().push_back(false);
    c.truncated().push_back(false);
    if (on_policy) {
      c.log_prob().push_back(-0.69f);
      c.value().push_back(1.0f);
      c.bootstrap_value().push_back(0.0f);
    }
  }
  if (on_policy) {
    c.steps(static_cast<std::uint32_t>(steps));
    c.last_value({1.0f});
  }
  return c;
}

}  // namespace ddsrl::testing_fleet
