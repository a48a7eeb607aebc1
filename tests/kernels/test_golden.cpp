// Golden integer vectors (golden_vectors.hpp, from the generator's independent naive
// implementation) checked bit-exact on the host. The same checks run in QEMU (tests/target).
#include <gtest/gtest.h>

#include "golden_check.hpp"

using namespace quadfx_golden;

TEST(Golden, Requantize) { EXPECT_EQ(check_requant(), 0); }
TEST(Golden, Activations) { EXPECT_EQ(check_activations(), 0); }
TEST(Golden, DenseInt16) {
  EXPECT_EQ(QUADFX_GOLDEN_DENSE(dense_i16_70x12, std::int16_t), 0);
  EXPECT_EQ(QUADFX_GOLDEN_DENSE(dense_i16_37x5, std::int16_t), 0);
  EXPECT_EQ(QUADFX_GOLDEN_DENSE(dense_i16_3x3, std::int16_t), 0);
  EXPECT_EQ(QUADFX_GOLDEN_DENSE(dense_i16_256x16, std::int16_t), 0);
  EXPECT_EQ(QUADFX_GOLDEN_DENSE(dense_i16_extreme_600x2, std::int16_t), 0);
}
TEST(Golden, DenseInt8) {
  EXPECT_EQ(QUADFX_GOLDEN_DENSE(dense_i8_70x12, std::int8_t), 0);
  EXPECT_EQ(QUADFX_GOLDEN_DENSE(dense_i8_37x5, std::int8_t), 0);
  EXPECT_EQ(QUADFX_GOLDEN_DENSE(dense_i8_3x3, std::int8_t), 0);
  EXPECT_EQ(QUADFX_GOLDEN_DENSE(dense_i8_256x16, std::int8_t), 0);
  EXPECT_EQ(QUADFX_GOLDEN_DENSE(dense_i8_600x6, std::int8_t), 0);
  EXPECT_EQ(QUADFX_GOLDEN_DENSE(dense_i8_extreme_600x4, std::int8_t), 0);
}
// Biases beyond int32 (up to the contract's 2^62): the int64 accumulator start.
TEST(Golden, DenseInt64Bias) {
  EXPECT_EQ(QUADFX_GOLDEN_DENSE(dense_i16_bias40_37x5, std::int16_t), 0);
  EXPECT_EQ(QUADFX_GOLDEN_DENSE(dense_i8_bias40_70x12, std::int8_t), 0);
  EXPECT_EQ(QUADFX_GOLDEN_DENSE(dense_i16_bias62_9x6, std::int16_t), 0);
}
TEST(Golden, LstmSteps) {
  EXPECT_EQ(QUADFX_GOLDEN_LSTM(lstm_i16_45x16, std::int16_t), 0);
  EXPECT_EQ(QUADFX_GOLDEN_LSTM(lstm_i8_45x16, std::int8_t), 0);
  EXPECT_EQ(QUADFX_GOLDEN_LSTM(lstm_i16_7x5, std::int16_t), 0);
}
// A corrupted expectation must be noticed (guards against a checker that always returns 0).
TEST(Golden, CheckerDetectsAMismatch) {
  std::int16_t y[dense_i16_3x3::kOut * dense_i16_3x3::kVectors];
  for (int i = 0; i < dense_i16_3x3::kOut * dense_i16_3x3::kVectors; ++i) y[i] = dense_i16_3x3::y[i];
  y[4] = static_cast<std::int16_t>(y[4] + 1);
  const int bad = check_dense<std::int16_t, dense_i16_3x3::kIn, dense_i16_3x3::kOut, dense_i16_3x3::kVectors>(
      dense_i16_3x3::w, dense_i16_3x3::bias, dense_i16_3x3::requant, dense_i16_3x3::x, y);
  EXPECT_EQ(bad, 2);  // forward and forward_portable both differ from the corrupted value
}
