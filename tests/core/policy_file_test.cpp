// Policy files and the models in them: exact round trips of every model kind, and the hostile
// files of issue 10 (an input map longer than the observation, layer sizes of gigabytes in a
// file of a few hundred bytes, NaN weights, trailing junk), each refused with an error that
// names the section and the field, before anything of the claimed size is allocated.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <random>

#include "allocation_limit.hpp"
#include "core/io/atomic_file.hpp"
#include "core/io/snapshot_file.hpp"
#include "core/policy.hpp"
#include "core/policy_file.hpp"
#include "core/q_network.hpp"

using namespace ddsrl::core;
namespace fs = std::filesystem;

namespace {

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// The deterministic actions of two models on the same random observations, bit for bit.
void expect_same_policy(Model& a, Model& b, int obs_dim) {
  std::mt19937_64 rng(3);
  std::normal_distribution<float> n(0.0f, 2.0f);
  Eigen::MatrixXf obs(obs_dim, 64);
  for (Eigen::Index i = 0; i < obs.size(); ++i) obs.data()[i] = n(rng);
  std::vector<int> da, db;
  Eigen::MatrixXf ca, cb;
  a.act_deterministic(obs, da, ca);
  b.act_deterministic(obs, db, cb);
  EXPECT_EQ(da, db);
  ASSERT_EQ(ca.size(), cb.size());
  EXPECT_EQ(std::memcmp(ca.data(), cb.data(), sizeof(float) * ca.size()), 0);
  std::vector<float> wa, wb;
  a.get_weights(wa);
  b.get_weights(wb);
  EXPECT_EQ(std::memcmp(wa.data(), wb.data(), sizeof(float) * wa.size()), 0);
  EXPECT_EQ(a.layout(), b.layout());
}

// A policy file around a hand-written model payload (checksums valid: what a crafted file
// looks like).
std::vector<std::uint8_t> crafted(const std::string& kind, const std::function<void(io::Writer&)>& payload,
                                  const std::string& metadata_kind = "") {
  io::SnapshotBuilder b(kPolicyFileKind);
  b.section("metadata").string("{\"model\":\"" + (metadata_kind.empty() ? kind : metadata_kind) + "\"}");
  io::Writer& m = b.section("model");
  m.string(kind);
  payload(m);
  return b.finish();
}

// A Q network payload: dueling flag, the network with `sizes` and `params` parameters, the
// input map.
void q_payload(io::Writer& m, std::vector<std::int32_t> sizes, std::vector<float> params, std::vector<float> scale,
               std::vector<float> offset) {
  m.boolean(false);
  m.u32(4);
  m.i32s(sizes);
  m.i32(2);  // relu
  m.i32(0);  // identity
  m.floats(params);
  m.floats(scale);
  m.floats(offset);
}

std::vector<float> params_for(const std::vector<std::int32_t>& sizes, float value) {
  std::size_t n = 0;
  for (std::size_t l = 1; l < sizes.size(); ++l) n += static_cast<std::size_t>(sizes[l - 1] * sizes[l] + sizes[l]);
  return std::vector<float>(n, value);
}

}  // namespace

TEST(PolicyFile, RoundTripsEveryModelExactly) {
  const fs::path dir = fs::path(testing::TempDir()) / ("ddsrl_policy_" + std::to_string(::getpid()));
  fs::create_directories(dir);

  PolicySpec box;
  box.obs_dim = 3;
  box.discrete = false;
  box.action_dim = 2;
  box.normalize_obs = true;
  box.init_log_std = -0.5f;
  ActorCritic ac(box, 7);
  ac.normalizer().update(Eigen::MatrixXf::Random(3, 50) * 4.0f);
  PolicySpec choice = box;
  choice.discrete = true;
  choice.action_dim = 4;
  choice.normalize_obs = false;
  ActorCritic discrete(choice, 8);
  QNetworkSpec qs;
  qs.obs_dim = 3;
  qs.num_actions = 2;
  qs.hidden = {16};
  qs.dueling = true;
  qs.obs_scale = {0.5f, 1.0f, 2.0f};
  qs.obs_offset = {0.0f, -1.0f, 0.25f};
  QNetwork q(qs, 9);
  PolicySpec sde = box;
  sde.hidden = {8, 5};
  sde.sde = true;
  ActorCritic gsde(sde, 10);
  ASSERT_EQ(gsde.log_std().size(), 5 * 2);
  gsde.log_std() = Eigen::VectorXf::LinSpaced(10, -1.0f, 0.5f);

  for (Model* model : std::vector<Model*>{&ac, &discrete, &q, &gsde}) {
    const std::string path = (dir / "policy.bin").string();
    write_policy_file(path, {{"env", "Test-v0"}, {"seed", 3}}, *model);
    PolicyFile back = read_policy_file(path);
    EXPECT_EQ(back.metadata.at("env"), "Test-v0");
    EXPECT_EQ(back.metadata.at("model"), model->layout().kind);
    expect_same_policy(*model, *back.model, 3);
    if (model == &ac || model == &gsde) {
      auto* restored = dynamic_cast<ActorCritic*>(back.model.get());
      ASSERT_NE(restored, nullptr);
      const auto& saved = dynamic_cast<ActorCritic&>(*model);
      EXPECT_EQ(restored->normalizer().count(), saved.normalizer().count());
      EXPECT_EQ(restored->normalizer().mean(), saved.normalizer().mean());
      EXPECT_EQ(restored->log_std(), saved.log_std());
      EXPECT_EQ(restored->spec().sde, model == &gsde);
      EXPECT_EQ(restored->layout().hash(), model->layout().hash());
    }
  }
  fs::remove_all(dir);
}

TEST(PolicyFile, InputMapLongerThanTheObservationIsRefused) {
  const std::vector<std::int32_t> sizes = {4, 8, 2};
  const auto file = crafted("q", [&](io::Writer& m) {
    q_payload(m, sizes, params_for(sizes, 0.1f), std::vector<float>(1000, 1.0f), std::vector<float>(1000, 0.0f));
  });
  const std::string m = message_of([&] { decode_policy_file(file, "evil.bin"); });
  EXPECT_NE(m.find("evil.bin: section 'model'"), std::string::npos) << m;
  EXPECT_NE(m.find("obs_scale"), std::string::npos) << m;
  EXPECT_NE(m.find("1000 values for an observation of 4"), std::string::npos) << m;
  // Scale and offset of different sizes, too.
  const auto uneven = crafted("q", [&](io::Writer& m) {
    q_payload(m, sizes, params_for(sizes, 0.1f), std::vector<float>(4, 1.0f), {});
  });
  EXPECT_NE(message_of([&] { decode_policy_file(uneven, "u"); }).find("0 offsets for 4 scales"), std::string::npos);
}

TEST(PolicyFile, GiantLayersInATinyFileFailBeforeAllocating) {
  const auto file = crafted("q", [](io::Writer& m) { q_payload(m, {4, 30000, 30000, 2}, {}, {}, {}); });
  EXPECT_LT(file.size(), 256u) << "a file of a few hundred bytes";
  ddsrl::test::reset_largest_allocation();
  const std::string m = message_of([&] { decode_policy_file(file, "giant.bin"); });
  EXPECT_NE(m.find("section 'model'"), std::string::npos) << m;
  EXPECT_NE(m.find("layer sizes [4, 30000, 30000, 2] need 900240002 parameters"), std::string::npos) << m;
  if (ddsrl::test::allocations_tracked()) {
    EXPECT_LT(ddsrl::test::largest_allocation(), 64u * 1024u);
    // The tracker sees Eigen's allocations (the network's parameters are an Eigen vector).
    ddsrl::test::reset_largest_allocation();
    const Eigen::VectorXf big = Eigen::VectorXf::Zero(1 << 20);
    EXPECT_GE(ddsrl::test::largest_allocation(), 4u << 20) << big.size();
  }
  // Widths beyond the sane maximum, and too many layers, whatever the bytes.
  const auto wide = crafted("q", [](io::Writer& m) { q_payload(m, {4, 1 << 21, 2}, {}, {}, {}); });
  EXPECT_NE(message_of([&] { decode_policy_file(wide, "w"); }).find("every size must be in [1, 1048576]"),
            std::string::npos);
  const auto deep = crafted("q", [](io::Writer& m) { q_payload(m, std::vector<std::int32_t>(100, 2), {}, {}, {}); });
  EXPECT_NE(message_of([&] { decode_policy_file(deep, "d"); }).find("exceeds the maximum 65"), std::string::npos);
  const auto zero = crafted("q", [](io::Writer& m) { q_payload(m, {4, 0, 2}, {}, {}, {}); });
  EXPECT_THROW(decode_policy_file(zero, "z"), io::FormatError);
}

TEST(PolicyFile, NaNWeightsAreRefused) {
  const std::vector<std::int32_t> sizes = {4, 8, 2};
  std::vector<float> params = params_for(sizes, 0.1f);
  params[17] = std::nanf("");
  const auto file = crafted("q", [&](io::Writer& m) { q_payload(m, sizes, params, {}, {}); });
  const std::string m = message_of([&] { decode_policy_file(file, "nan.bin"); });
  EXPECT_NE(m.find("field 'network parameters'"), std::string::npos) << m;
  EXPECT_NE(m.find("NaN or infinite"), std::string::npos) << m;
  params[17] = INFINITY;
  EXPECT_THROW(decode_policy_file(crafted("q", [&](io::Writer& w) { q_payload(w, sizes, params, {}, {}); }), "inf"),
               io::FormatError);
  // A NaN input map or observation statistic too.
  params[17] = 0.1f;
  EXPECT_THROW(decode_policy_file(crafted("q", [&](io::Writer& w) {
                                    q_payload(w, sizes, params, {1, 1, std::nanf(""), 1}, {0, 0, 0, 0});
                                  }),
                                  "map"),
               io::FormatError);
}

TEST(PolicyFile, TrailingJunkIsRefused) {
  QNetworkSpec qs;
  qs.obs_dim = 4;
  qs.num_actions = 2;
  qs.hidden = {8};
  QNetwork q(qs, 1);
  // Junk after the model, inside its (checksummed) section.
  const auto inside = crafted("q", [&](io::Writer& m) {
    q.save(m);
    m.u32(0xdeadbeef);
  });
  const std::string m = message_of([&] { decode_policy_file(inside, "junk.bin"); });
  EXPECT_NE(m.find("section 'model': 4 trailing bytes after the model"), std::string::npos) << m;
  // Junk after the file's trailer.
  std::vector<std::uint8_t> after = encode_policy_file({{"env", "x"}}, q);
  after.insert(after.end(), {1, 2, 3});
  const std::string tail = message_of([&] { decode_policy_file(after, "after.bin"); });
  // Positions in the file's bytes, not the trailer's: where its own end is, and its size.
  const std::string sizes = "ends the file at byte " + std::to_string(after.size() - 3) + " (the file has " +
                            std::to_string(after.size()) + ")";
  EXPECT_NE(tail.find("3 bytes after the trailer, which " + sizes), std::string::npos) << tail;
  // A trailer cut short, also in the file's bytes: where it starts, and the file's size.
  std::vector<std::uint8_t> cut = encode_policy_file({{"env", "x"}}, q);
  cut.resize(cut.size() - 5);
  const std::string short_tail = message_of([&] { decode_policy_file(cut, "cut.bin"); });
  EXPECT_NE(short_tail.find("truncated: it starts at byte " + std::to_string(cut.size() - 19) + " and needs 24 bytes, " +
                            "the file ends 19 bytes later (the file has " + std::to_string(cut.size()) + ")"),
            std::string::npos)
      << short_tail;
}

TEST(PolicyFile, OtherHostileContent) {
  QNetworkSpec qs;
  qs.obs_dim = 4;
  qs.num_actions = 2;
  qs.hidden = {8};
  QNetwork q(qs, 1);
  // Metadata that is not JSON, or names another model kind.
  {
    io::SnapshotBuilder b(kPolicyFileKind);
    b.section("metadata").string("{not json");
    write_model(b.section("model"), q);
    EXPECT_NE(message_of([&] { decode_policy_file(b.finish(), "m"); }).find("section 'metadata': not a JSON object"),
              std::string::npos);
  }
  const auto mismatch = crafted("q", [&](io::Writer& m) { q.save(m); }, "actor_critic");
  EXPECT_NE(message_of([&] { decode_policy_file(mismatch, "k"); }).find("not the kind of the model section"),
            std::string::npos);
  // A plain actor-critic's payload under the gSDE kind: its log std has A values, not H x A.
  PolicySpec plain;
  plain.obs_dim = 3;
  plain.discrete = false;
  plain.action_dim = 2;
  plain.hidden = {8, 6};
  const ActorCritic ac(plain, 4);
  const auto not_sde = crafted("actor_critic_sde", [&](io::Writer& m) { ac.save(m); });
  EXPECT_NE(message_of([&] { decode_policy_file(not_sde, "g"); }).find("2 values for a gSDE policy of 6 features x 2 actions"),
            std::string::npos)
      << message_of([&] { decode_policy_file(not_sde, "g"); });
  const auto unknown = crafted("transformer", [](io::Writer&) {});
  EXPECT_NE(message_of([&] { decode_policy_file(unknown, "t"); }).find("unknown model kind 'transformer'"),
            std::string::npos);
  // A missing section.
  io::SnapshotBuilder b(kPolicyFileKind);
  b.section("metadata").string("{}");
  EXPECT_NE(message_of([&] { decode_policy_file(b.finish(), "s"); }).find("section 'model': missing"), std::string::npos);
  // Every truncation and every flipped byte of a real policy file: an io::FormatError, never a
  // crash or another exception.
  PolicySpec spec;
  spec.obs_dim = 3;
  spec.discrete = false;
  spec.action_dim = 1;
  spec.hidden = {4};
  spec.normalize_obs = true;
  const auto real = encode_policy_file({{"env", "x"}}, ActorCritic(spec, 2));
  for (std::size_t n = 0; n < real.size(); ++n) {
    EXPECT_THROW(decode_policy_file(std::vector<std::uint8_t>(real.begin(), real.begin() + static_cast<long>(n)), "c"),
                 io::FormatError);
    std::vector<std::uint8_t> flipped = real;
    flipped[n] ^= 0x04;
    EXPECT_THROW(decode_policy_file(flipped, "f"), io::FormatError) << n;
  }
  // A policy file of the earlier format.
  std::vector<std::uint8_t> old(100, 0);
  const std::string magic = "ddsrlckp";
  std::copy(magic.begin(), magic.end(), old.begin());
  old[8] = 2;
  EXPECT_NE(message_of([&] { decode_policy_file(old, "old.bin"); }).find("format before snapshot files"),
            std::string::npos);
}
