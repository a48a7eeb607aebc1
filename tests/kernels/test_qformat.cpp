// Q formats, rounding, saturation, requantisation: the rules stated in qformat.hpp.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "quadfx/kernels/qformat.hpp"

using namespace quadfx::kern;

TEST(QFormat, RoundHalfUp) {
  EXPECT_EQ(rounding_rshift(std::int32_t{5}, 1), 3);    // 2.5 -> 3
  EXPECT_EQ(rounding_rshift(std::int32_t{-5}, 1), -2);  // -2.5 -> -2
  EXPECT_EQ(rounding_rshift(std::int32_t{-3}, 1), -1);  // -1.5 -> -1
  EXPECT_EQ(rounding_rshift(std::int32_t{3}, 1), 2);    // 1.5 -> 2
  EXPECT_EQ(rounding_rshift(std::int32_t{-6}, 2), -1);  // -1.5 -> -1
  EXPECT_EQ(rounding_rshift(std::int32_t{7}, 0), 7);
  EXPECT_EQ(rounding_rshift(std::int64_t{-(1ll << 40) - 1}, 40), -1);
  for (int x = -1000; x <= 1000; ++x)
    for (int n = 1; n < 6; ++n)
      EXPECT_EQ(rounding_rshift(std::int32_t{x}, n),
                static_cast<std::int32_t>(std::floor(x / std::ldexp(1.0, n) + 0.5)));
}

TEST(QFormat, Saturation) {
  EXPECT_EQ(sat16(std::int32_t{40000}), 32767);
  EXPECT_EQ(sat16(std::int32_t{-40000}), -32768);
  EXPECT_EQ(sat16(std::int64_t{1} << 40), 32767);
  EXPECT_EQ(add_sat16(30000, 30000), 32767);
  EXPECT_EQ(add_sat16(-30000, -30000), -32768);
  EXPECT_EQ(shl_sat16(20000, 1), 32767);
  EXPECT_EQ((convert_q<12, 11>(-3)), -1);   // -1.5 -> -1
  EXPECT_EQ((convert_q<11, 12>(-20000)), -32768);
}

TEST(QFormat, QTypes) {
  EXPECT_EQ(Q3_12::from_float(1.0f), 4096);
  EXPECT_EQ(Q3_12::from_float(100.0f), 32767);
  EXPECT_EQ(Q3_12::from_float(-100.0f), -32768);
  EXPECT_EQ(Q0_15::from_float(-0.5f), -16384);
  EXPECT_FLOAT_EQ(Q4_11::to_float(2048), 1.0f);
  EXPECT_EQ(Q3_12::from_float(-1.0f / 8192.0f), 0);  // -0.5 LSB rounds up to 0
}

TEST(QFormat, MakeRequantIsPrecise) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> e(-31.9, 28.9);  // the range with m in [2^30, 2^31)
  for (int i = 0; i < 10000; ++i) {
    const double s = std::exp2(e(rng));
    const Requant r = make_requant(s);
    ASSERT_GE(r.multiplier, 1 << 30);
    ASSERT_GE(r.shift, -30);
    ASSERT_LE(r.shift, 31);
    EXPECT_NEAR(requant_scale(r) / s, 1.0, 1e-9);
  }
  EXPECT_EQ(make_requant(0.0).multiplier, 0);
  EXPECT_EQ(make_requant(-1.0).multiplier, 0);
  EXPECT_EQ(make_requant(std::nan("")).multiplier, 0);
  const Requant tiny = make_requant(std::ldexp(1.0, -40));  // below 2^-31: shift pinned at 31
  EXPECT_EQ(tiny.shift, 31);
  EXPECT_NEAR(requant_scale(tiny), std::ldexp(1.0, -40), 1e-20);
}

// Factors beyond the representable range: no endless normalisation loop on +inf or 1e308, no
// shift by >= 64 on tiny factors (UB; x86 masked it to {1339694, 31}), clamping at 2^30.
TEST(QFormat, MakeRequantOutOfRangeFactors) {
  const Requant inf = make_requant(std::numeric_limits<double>::infinity());
  EXPECT_EQ(inf.multiplier, 2147483647);
  EXPECT_EQ(inf.shift, -30);
  const Requant huge = make_requant(1e308);
  EXPECT_EQ(huge.multiplier, 2147483647);
  EXPECT_EQ(huge.shift, -30);
  EXPECT_EQ(make_requant(std::ldexp(1.0, 30)).shift, -30);
  for (double tiny : {1e-300, std::ldexp(1.0, -80), std::ldexp(1.0, -64), std::ldexp(0.99, -63),
                      std::numeric_limits<double>::denorm_min()}) {
    const Requant r = make_requant(tiny);
    EXPECT_EQ(r.multiplier, 0) << tiny;
    EXPECT_EQ(r.shift, 0) << tiny;
  }
  const Requant edge = make_requant(std::ldexp(1.0, -62));  // smallest non-zero: m = 1, s = 31
  EXPECT_EQ(edge.multiplier, 1);
  EXPECT_EQ(edge.shift, 31);
  EXPECT_EQ(make_requant(std::ldexp(1.0, -63)).multiplier, 0);
}

// requantize against a 128-bit evaluation of the stated formula, random accumulators of all
// magnitudes and every total shift.
__extension__ typedef __int128 int128_t;

TEST(QFormat, RequantizeMatchesDefinition) {
  std::mt19937_64 rng(11);
  for (int i = 0; i < 200000; ++i) {
    const int total = 1 + static_cast<int>(rng() % 62);
    const Requant r{static_cast<std::int32_t>((1u << 30) + (rng() % (1u << 30))), total - 31};
    const int bits = static_cast<int>(rng() % 64);
    std::int64_t acc = static_cast<std::int64_t>(rng() >> (63 - bits));
    if (rng() & 1) acc = -acc;
    int128_t v = static_cast<int128_t>(acc) * r.multiplier + (static_cast<int128_t>(1) << (total - 1));
    v >>= total;
    const std::int16_t want = static_cast<std::int16_t>(v > 32767 ? 32767 : (v < -32768 ? -32768 : v));
    ASSERT_EQ(requantize(acc, r), want) << "acc " << acc << " m " << r.multiplier << " s " << r.shift;
  }
}

TEST(QFormat, RequantizeAppliesTheRealFactor) {
  const Requant r = make_requant(1.0 / 1024.0);  // exact power of two
  EXPECT_EQ(requantize(1024000, r), 1000);
  EXPECT_EQ(requantize(-1024000, r), -1000);
  EXPECT_EQ(requantize(1536, r), 2);    // 1.5 -> 2
  EXPECT_EQ(requantize(-1536, r), -1);  // -1.5 -> -1
  EXPECT_EQ(requantize(-1537, r), -2);
  EXPECT_EQ(requantize(100000000, r), 32767);
  const Requant k = make_requant(0.001);
  EXPECT_EQ(requantize(1000000, k), 1000);
  const Requant up = make_requant(3.0);  // factor above 1 (total shift < 32)
  EXPECT_EQ(requantize(1000, up), 3000);
  EXPECT_EQ(requantize(-20000, up), -32768);
}
