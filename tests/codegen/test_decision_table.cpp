// Decision table: parsing, bilinear lookup with clamping, and the committed generated header.
#include <algorithm>
#include <gtest/gtest.h>

#include "quadfx/weights/decision_table.hpp"
#include "quadfx/codegen/decision_table.hpp"
#include "quadfx/codegen/error.hpp"

namespace qc = quadfx::codegen;
namespace dt = quadfx::weights::decision_table;

namespace {
const char* kTable = R"({"friction_axis": [0.1, 1.0], "speed_axis_mps": [0.0, 2.0],
                         "com_height_offset_m": [[0.0, -0.1], [0.0, -0.02]]})";
}

TEST(DecisionTable, BilinearInsideClampedOutside) {
  const auto t = qc::parse_decision_table_text(kTable, "t.json");
  EXPECT_DOUBLE_EQ(t.lookup(0.1, 2.0), -0.1);
  EXPECT_DOUBLE_EQ(t.lookup(0.55, 1.0), 0.5 * (-0.05 + -0.01));
  EXPECT_DOUBLE_EQ(t.lookup(-5.0, 9.0), -0.1) << "clamped to the corner";
  EXPECT_DOUBLE_EQ(t.lookup(2.0, -1.0), 0.0);
}

TEST(DecisionTable, RejectsBadTablesNamingTheField) {
  auto err = [](const std::string& text) {
    try {
      qc::parse_decision_table_text(text, "t.json");
    } catch (const qc::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(err(R"({"friction_axis": [1.0, 0.1], "speed_axis_mps": [0, 1], "com_height_offset_m": [[0, 0], [0, 0]]})").find("strictly increasing"),
            std::string::npos);
  EXPECT_NE(err(R"({"friction_axis": [0.1, 1.0], "speed_axis_mps": [0, 1], "com_height_offset_m": [[0, 0]]})").find("one row per"),
            std::string::npos);
  EXPECT_NE(err(R"({"friction_axis": [0.1, 1.0], "speed_axis_mps": [0, 1], "com_height_offset_m": [[0, 0], [0]]})").find("row 1"),
            std::string::npos);
  EXPECT_NE(err(R"({"axis": []})").find("unknown field 'axis'"), std::string::npos);
  // A key twice: refused by name (JSON parsers differ on which one wins).
  const std::string dup = err(R"({"friction_axis": [0.1, 1.0], "friction_axis": [0.2, 1.0], "speed_axis_mps": [0, 1],
                                  "com_height_offset_m": [[0, 0], [0, 0]]})");
  EXPECT_NE(dup.find("t.json: file: duplicate key 'friction_axis'"), std::string::npos) << dup;
  EXPECT_TRUE(err(kTable).empty());
}

TEST(DecisionTable, CommittedTableIsWithinTheTrainedBand) {
  // The table is derived from a sweep (host_sim/train/sweep_decision_table.py; its
  // reproduction from the sweep's CSV is the train.decision_table_from_sweep test), so no trend
  // is assumed here: every entry is a CoM offset the policy was trained on, at or below nominal
  // (the sweep's --max-offset 0: above nominal the policy rolls), and standing still keeps the
  // nominal height.
  for (int i = 0; i < dt::kNumFriction; ++i)
    for (int j = 0; j < dt::kNumSpeed; ++j) {
      const float v = dt::kComHeightOffsetM[i][j];
      EXPECT_GE(v, -0.10f);
      EXPECT_LE(v, 0.0f);
      if (dt::kSpeedAxisMps[j] == 0.0f) {
        EXPECT_EQ(v, 0.0f) << "row " << i;
      }
      EXPECT_EQ(dt::com_height_offset_m(dt::kFrictionAxis[i], dt::kSpeedAxisMps[j]), v) << i << "," << j;
    }
  static_assert(dt::com_height_offset_m(0.05f, 2.0f) == dt::kComHeightOffsetM[0][4], "lookup is constexpr and exact on grid points");
  EXPECT_FLOAT_EQ(dt::com_height_offset_m(1.0f, 0.0f), 0.0f);
  EXPECT_FLOAT_EQ(dt::com_height_offset_m(-1.0f, 100.0f), dt::kComHeightOffsetM[0][dt::kNumSpeed - 1]);
  // Between grid points the lookup is bilinear: within the four corners' range.
  for (int i = 0; i + 1 < dt::kNumFriction; ++i)
    for (int j = 0; j + 1 < dt::kNumSpeed; ++j) {
      const float mu = 0.5f * (dt::kFrictionAxis[i] + dt::kFrictionAxis[i + 1]);
      const float v = 0.5f * (dt::kSpeedAxisMps[j] + dt::kSpeedAxisMps[j + 1]);
      const float c[4] = {dt::kComHeightOffsetM[i][j], dt::kComHeightOffsetM[i][j + 1],
                          dt::kComHeightOffsetM[i + 1][j], dt::kComHeightOffsetM[i + 1][j + 1]};
      const float h = dt::com_height_offset_m(mu, v);
      EXPECT_GE(h, *std::min_element(c, c + 4) - 1e-7f);
      EXPECT_LE(h, *std::max_element(c, c + 4) + 1e-7f);
      const float mean = 0.25f * (c[0] + c[1] + c[2] + c[3]);
      EXPECT_NEAR(h, mean, 1e-6f) << "cell centre is the corners' mean";
    }
  // The generated lookup agrees with codegen's own (double) lookup of the JSON table.
  const auto t = qc::parse_decision_table(QUADFX_WEIGHTS_DIR "/decision_table.json");
  for (float mu : {0.0f, 0.05f, 0.1f, 0.3f, 0.77f, 1.0f, 1.4f})
    for (float v : {-0.5f, 0.0f, 0.3f, 1.2f, 1.9f, 2.5f, 4.0f}) EXPECT_NEAR(dt::com_height_offset_m(mu, v), t.lookup(mu, v), 1e-6);
}
