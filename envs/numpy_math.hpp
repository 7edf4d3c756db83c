// Elementary functions exactly as Gymnasium's numpy evaluates them, so that the chaotic
// classic-control environments track the reference traces bit for bit.
//
// pow2(x) is Python's x**2: CPython and numpy both call the C library's pow(), which is not
// always the correctly rounded x*x (it can differ in the last bit).
//
// sin and cos are numpy's on an AVX-512 machine.
// numpy 1.22+ evaluates float64 np.sin / np.cos with Intel's SVML, low-accuracy variant (up to
// 4 ulp from the correctly rounded result), when the CPU has AVX-512. The reference traces of
// the classic-control environments were taken that way, and CartPole and Acrobot are chaotic
// enough that a 1-ulp difference in one step grows past 1e-5 within a few hundred steps.
// These scalar functions reproduce that algorithm bit for bit (checked against numpy on
// 45,000 arguments in [-1000, 1000] and on every step of the reference traces):
//   cos: x + pi/2 = N pi + R with N = floor(|x| / pi) + 1/2, cos x = (-1)^N sin R;
//   sin: x = N pi + R with N = rint(x / pi), sin x = (-1)^N sin R;
// with a three-part Cody-Waite reduction and a degree-15 odd minimax polynomial for sin R,
// evaluated with fused multiply-adds. Arguments beyond the algorithm's reduction range
// (|x| > 2^23 pi for cos, > 2^24 for sin) fall back to the C library, which there differs from
// numpy's Payne-Hanek path in the last bits; no environment reaches such angles.
//
// Use them only where the Gymnasium source calls numpy's sin/cos or **2; math.cos stays
// std::cos.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>

namespace ddsrl::envs::numpy_math {

namespace detail {
inline constexpr double kInvPi = 0x1.45f306dc9c883p-2;
// pi = kPi1 + kPi2 + kPi3 to about 160 bits.
inline constexpr double kPi1 = 0x1.921fb54442d18p+1;
inline constexpr double kPi2 = 0x1.1a62633145c06p-53;
inline constexpr double kPi3 = 0x1.c1cd129024e09p-106;

inline double flip_sign_if(double v, std::uint64_t sign_bit) {
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(v) ^ sign_bit);
}
}  // namespace detail

// x**2 as Python computes it: the C library's pow(x, 2), bit for bit, mostly without calling
// it. glibc's pow is accurate to 0.52 ulp; x*x = p + e exactly (e from a fused multiply-add),
// so when the exact square lies within 0.45 ulp of p = fl(x*x), every other double is more
// than 0.52 ulp away and pow must return p. Only the rest (about one square in ten, and
// powers of two, zeros, subnormals and non-finite values) pays for the library call.
inline double pow2(double x) {
  const double p = x * x;
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(p);
  const std::uint64_t exponent = bits & 0x7ff0000000000000ULL;
  const bool ordinary = exponent > 0x0010000000000000ULL && exponent < 0x7fe0000000000000ULL &&
                        (bits & 0x000fffffffffffffULL) != 0;  // not a power of two
  if (ordinary) {
    const double ulp = std::bit_cast<double>(exponent) * 0x1p-52;
    if (std::fabs(std::fma(x, x, -p)) < 0.45 * ulp) return p;
  }
  static volatile double two = 2.0;  // a constant 2.0 would let the compiler emit x*x
  return std::pow(x, two);
}

inline double cos(double x) {
  using namespace detail;
  const double a = std::fabs(x);
  if (a < 0x1p-27) return 1.0;
  // k = floor(a / pi), from the exact product (SVML rounds a*invpi + 2^52 toward zero).
  const double p = a * kInvPi;
  double k = std::floor(p);
  if (p == k && std::fma(a, kInvPi, -p) < 0.0) k -= 1.0;
  if (!(k <= 8388606.0)) return std::cos(x);  // also NaN and infinities
  const std::uint64_t odd = static_cast<std::uint64_t>(k) << 63;
  const double n = k + 0.5;
  double r = std::fma(n, kPi1, -a);  // r = n pi - a, so cos a = (-1)^k sin r
  r = std::fma(kPi2, n, r);
  const double r2 = r * r;
  r = flip_sign_if(std::fma(kPi3, n, r), odd);
  double y = std::fma(-0x1.9f0d60811aac8p-41, r2, 0x1.60e6857a2f220p-33);
  y = std::fma(r2, y, -0x1.ae63546002231p-26);
  y = std::fma(r2, y, 0x1.71de38030fea0p-19);
  y = std::fma(r2, y, -0x1.a01a019a5b87bp-13);
  y = std::fma(r2, y, 0x1.111111110a4a8p-7);
  y = std::fma(r2, y, -0x1.55555555554a7p-3);
  return std::fma(r * r2, y, r);
}

inline double sin(double x) {
  using namespace detail;
  if (x == 0.0) return x;
  if (!(std::fabs(x) <= 0x1p24)) return std::sin(x);  // also NaN and infinities
  constexpr double kShift = 0x1.8p52;  // adding it rounds to an integer
  const double t = std::fma(x, kInvPi, kShift);
  const std::uint64_t odd = std::bit_cast<std::uint64_t>(t) << 63;
  const double n = t - kShift;
  double r = std::fma(-n, kPi1, x);
  r = std::fma(-kPi2, n, r);
  const double r2 = r * r;
  r = std::fma(-kPi3, n, r);
  double y = std::fma(-0x1.9f1517e9f65f0p-41, r2, 0x1.60e6bee01d83ep-33);
  y = std::fma(r2, y, -0x1.ae6355aaa4a53p-26);
  y = std::fma(r2, y, 0x1.71de3806add1ap-19);
  y = std::fma(r2, y, -0x1.a01a019a659ddp-13);
  y = std::fma(r2, y, 0x1.111111110a573p-7);
  y = std::fma(r2, y, -0x1.55555555554a8p-3);
  return flip_sign_if(std::fma(r * r2, y, r), odd);
}

}  // namespace ddsrl::envs::numpy_math
