// Decision table: parsing, bilinear lookup with clamping, and the committed generated header.
#include <gtest/gtest.h>

#include "decision_table.hpp"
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
}

TEST(DecisionTable, CommittedTableFollowsThePaperTrend) {
  // Lower CoM on lower friction and at higher speed; never raised; within the Go1 range.
  for (int i = 0; i < dt::kNumFriction; ++i)
    for (int j = 0; j < dt::kNumSpeed; ++j) {
      const float v = dt::kComHeightOffsetM[i][j];
      EXPECT_LE(v, 0.0f);
      EXPECT_GE(v, -0.10f);
      if (j > 0) {
        EXPECT_LE(v, dt::kComHeightOffsetM[i][j - 1]) << "higher speed must not raise the CoM";
      }
      if (i > 0) {
        EXPECT_GE(v, dt::kComHeightOffsetM[i - 1][j]) << "higher friction must not lower the CoM";
      }
    }
  static_assert(dt::com_height_offset_m(0.05f, 2.0f) == dt::kComHeightOffsetM[0][4], "lookup is constexpr and exact on grid points");
  EXPECT_FLOAT_EQ(dt::com_height_offset_m(1.0f, 0.0f), 0.0f);
  EXPECT_FLOAT_EQ(dt::com_height_offset_m(-1.0f, 100.0f), dt::kComHeightOffsetM[0][dt::kNumSpeed - 1]);
  const float mid = dt::com_height_offset_m(0.125f, 1.75f);
  EXPECT_LT(mid, dt::com_height_offset_m(1.0f, 1.75f));
  EXPECT_GT(mid, dt::com_height_offset_m(0.05f, 2.0f));
  // The generated lookup agrees with codegen's own (double) lookup of the JSON table.
  const auto t = qc::parse_decision_table(QUADFX_WEIGHTS_DIR "/decision_table.json");
  for (float mu : {0.0f, 0.05f, 0.1f, 0.3f, 0.77f, 1.0f, 1.4f})
    for (float v : {-0.5f, 0.0f, 0.3f, 1.2f, 1.9f, 2.5f, 4.0f}) EXPECT_NEAR(dt::com_height_offset_m(mu, v), t.lookup(mu, v), 1e-6);
}
