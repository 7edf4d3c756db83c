// experiment/roles: what a role process is given of its config, read from a real preset with
// overrides as `ddsrl launch --set` gives them.
#include "experiment/roles.hpp"

#include <gtest/gtest.h>

#include "core/config.hpp"

namespace ddsrl::experiment {
namespace {

RunConfig preset(const std::vector<std::string>& overrides) {
  return read_config(DDSRL_SOURCE_DIR "/deploy/configs/cartpole_dqn.yaml", overrides);
}

TEST(Roles, LearnerGroupBoundsComeFromTheFleetSection) {
  FleetArgs a;
  a.run = "roles-test";
  const learner::LearnerNodeOptions defaults = learner_options(preset({"fleet.learners=2"}), a);
  EXPECT_EQ(defaults.group_peer_timeout, std::chrono::milliseconds(5000));
  EXPECT_EQ(defaults.group_absent_timeout, std::chrono::milliseconds(60000));
  const learner::LearnerNodeOptions set =
      learner_options(preset({"fleet.learners=2", "fleet.group_peer_seconds=1.5", "fleet.group_round_seconds=7"}), a);
  EXPECT_EQ(set.group_peer_timeout, std::chrono::milliseconds(1500));
  EXPECT_EQ(set.group_absent_timeout, std::chrono::milliseconds(7000));
  for (const char* bad : {"fleet.group_round_seconds=0", "fleet.group_round_seconds=nan", "fleet.group_peer_seconds=0.1",
                          "fleet.group_peer_seconds=[1]"}) {
    EXPECT_THROW(preset({bad}), core::ConfigError) << bad;
  }
}

}  // namespace
}  // namespace ddsrl::experiment
