// numpy_math against values numpy 1.24 printed on an AVX-512 machine (np.sin, np.cos and
// np.float64 ** 2), the machine kind the Gymnasium reference traces come from.
#include <gtest/gtest.h>

#include <cmath>

#include "envs/numpy_math.hpp"

namespace nm = ddsrl::envs::numpy_math;

namespace {
struct Sample {
  double x, sin, cos;
};
constexpr Sample kNumpy[] = {
    {0x0.0p+0, 0x0.0p+0, 0x1.0000000000000p+0},
    {0x1.12e0be826d695p-30, 0x1.12e0be826d695p-30, 0x1.0000000000000p+0},
    {-0x1.01b2b29a4692bp-25, -0x1.01b2b29a4692ap-25, 0x1.ffffffffffffcp-1},
    {0x1.14762a03cdabep-5, 0x1.1468bb0b6eba0p-5, 0x1.ffb55e0ff4685p-1},
    {-0x1.0000000000000p-1, -0x1.eaee8744b05efp-2, 0x1.c1528065b7d4ep-1},
    {0x1.0000000000000p+0, 0x1.aed548f090ceep-1, 0x1.14a280fb5068bp-1},
    {0x1.921fb54442d18p+0, 0x1.0000000000000p+0, 0x1.1a62633145c07p-54},
    {0x1.921fb54442d18p+1, 0x1.1a62633145c07p-53, -0x1.0000000000000p+0},
    {-0x1.7292f72fb9e56p+1, -0x1.f3b35667efcc5p-3, -0x1.f0869051c7f3fp-1},
    {0x1.a000000000000p+2, 0x1.b890d40c6cb3dp-3, 0x1.f4034b145c3c9p-1},
    {-0x1.8800000000000p+3, 0x1.3e96127b2fac9p-2, 0x1.e69701f67477bp-1},
    {0x1.9000000000000p+6, -0x1.03425b78c4db7p-1, 0x1.b981dbf665fdfp-1},
    {0x1.34a0000000000p+10, 0x1.29c531dfd031bp-3, -0x1.fa8f2ceb78371p-1},
    {-0x1.68ca5e0d58b24p+1, -0x1.44f336930aab8p-2, -0x1.e58963c05c94ep-1},
    {-0x1.6587cb4d766c8p+2, 0x1.4892dd868f1e8p-1, 0x1.88a96f00a8d7bp-1},
    {0x1.351d220c5c7fcp+1, 0x1.54275fc2cd8ffp-1, -0x1.7eac8b27306b5p-1},
    {-0x1.b5d34316e07c0p+2, -0x1.0f06f2d8fdbfap-1, 0x1.b261f56f02981p-1},
    {0x1.25f2046063a00p-1, 0x1.160fd165d406bp-1, 0x1.ade9dcf86ffc4p-1},
    {-0x1.1311b06ace67cp+1, -0x1.acc74f876353fp-1, -0x1.17cf0baccfae4p-1},
    {-0x1.c49bee0b8ed14p+2, -0x1.6b47991105f5dp-1, 0x1.68cb1bff4e48bp-1},
    {0x1.e74ee6deceb80p-4, 0x1.e628d12677188p-4, 0x1.fc617aad2dc6dp-1},
    {-0x1.d99abcf4ffae6p+2, -0x1.cc2775ce88388p-1, 0x1.c1022f5fc2234p-2},
    {-0x1.0fc98b29e5570p+0, -0x1.bf102aeb463d7p-1, 0x1.f31d04e64e041p-2},
    {-0x1.b877d1e131f48p+2, -0x1.20ba730fb772bp-1, 0x1.a6d2e3f83e9b2p-1},
    {-0x1.a31c20b97748ap+2, -0x1.0c98c6264d7f4p-2, 0x1.ee12a3ca80a29p-1},
};

// Distance in units in the last place.
double ulps(double a, double b) { return std::abs(a - b) / std::ldexp(1.0, std::ilogb(b) - 52); }
}  // namespace

TEST(NumpyMath, SinAndCosMatchNumpyBitForBit) {
  for (const Sample& s : kNumpy) {
    EXPECT_EQ(nm::sin(s.x), s.sin) << std::hexfloat << "sin(" << s.x << ")";
    EXPECT_EQ(nm::cos(s.x), s.cos) << std::hexfloat << "cos(" << s.x << ")";
  }
}

TEST(NumpyMath, StaysWithinFourUlpsOfTheCorrectlyRoundedResult) {
  double worst = 0.0;
  for (int i = -20000; i <= 20000; ++i) {
    const double x = i * 1e-3 + 1e-7;
    if (std::abs(std::cos(x)) > 1e-3) worst = std::max(worst, ulps(nm::cos(x), std::cos(x)));
    if (std::abs(std::sin(x)) > 1e-3) worst = std::max(worst, ulps(nm::sin(x), std::sin(x)));
  }
  EXPECT_LE(worst, 4.0);
  EXPECT_GT(worst, 0.0);  // it really is numpy's approximation, not the C library
}

TEST(NumpyMath, Pow2IsTheLibraryPowNotTheProduct) {
  // numpy printed 0x1.87fffffddaeafp+1 for np.float64(0x1.bffffffec63d2p+0) ** 2; the
  // correctly rounded product is one ulp above.
  const double x = 0x1.bffffffec63d2p+0;
  EXPECT_EQ(nm::pow2(x), 0x1.87fffffddaeafp+1);
  EXPECT_EQ(x * x, 0x1.87fffffddaeb0p+1);
}

TEST(NumpyMath, Pow2AgreesWithTheLibraryPowEverywhere) {
  // The fast path may only answer where pow would have answered the same.
  static volatile double two = 2.0;
  std::uint64_t state = 12345;
  auto next = [&state] {
    state ^= state << 13, state ^= state >> 7, state ^= state << 17;
    return state;
  };
  long differences = 0, checked = 0;
  for (double scale : {1e-3, 0.1, 1.0, 3.0, 100.0, 1e10}) {
    for (int i = 0; i < 300000; ++i) {
      const double x = scale * (static_cast<double>(next() >> 11) * 0x1p-53 - 0.5);
      differences += nm::pow2(x) != std::pow(x, two);
      ++checked;
    }
  }
  for (double x : {0.0, -0.0, 1.0, 2.0, 0.5, 1e-160, 1e160, 1e-310, double(INFINITY), -double(INFINITY)}) {
    EXPECT_EQ(nm::pow2(x), std::pow(x, two)) << x;
  }
  EXPECT_EQ(differences, 0) << "of " << checked;
}

TEST(NumpyMath, SpecialValues) {
  EXPECT_TRUE(std::isnan(nm::sin(NAN)));
  EXPECT_TRUE(std::isnan(nm::cos(NAN)));
  EXPECT_TRUE(std::isnan(nm::sin(INFINITY)));
  EXPECT_TRUE(std::signbit(nm::sin(-0.0)));
  EXPECT_EQ(nm::cos(-0.0), 1.0);
  EXPECT_NEAR(nm::cos(1e9), std::cos(1e9), 1e-15);  // beyond the reduction range: the library
}
