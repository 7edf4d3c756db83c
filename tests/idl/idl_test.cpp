// The generated wire types: an Experience chunk survives serialization through Fast DDS's
// generated type support unchanged.
#include <gtest/gtest.h>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "idl/ddsrlPubSubTypes.h"

TEST(Idl, ExperienceRoundTripsThroughTheGeneratedTypeSupport) {
  ddsrl::msg::Experience chunk;
  chunk.run("test-run");
  chunk.role("actor");
  chunk.index(3);
  chunk.incarnation(7);
  chunk.chunk_number(42);
  chunk.policy_version(5);
  chunk.obs_dim(4);
  chunk.action_dim(1);
  chunk.env_index({0, 1});
  chunk.obs({0.1f, 0.2f, 0.3f, 0.4f, 1.1f, 1.2f, 1.3f, 1.4f});
  chunk.action({1.0f, 0.0f});
  chunk.reward({1.0f, 1.0f});
  chunk.next_obs({0.5f, 0.6f, 0.7f, 0.8f, 1.5f, 1.6f, 1.7f, 1.8f});
  chunk.terminated({false, true});
  chunk.truncated({false, false});

  ddsrl::msg::ExperiencePubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&chunk)());
  ASSERT_TRUE(type.serialize(&chunk, &payload));
  ddsrl::msg::Experience back;
  ASSERT_TRUE(type.deserialize(&payload, &back));
  EXPECT_EQ(back, chunk);
  EXPECT_EQ(back.obs()[5], 1.2f);
  EXPECT_TRUE(back.terminated()[1]);
  EXPECT_EQ(std::string(type.getName()), "ddsrl::msg::Experience");
}
