// The replay writer (quadfx/sim/replay.hpp): frames, header, size, the prefix check, the page.
#include <gtest/gtest.h>

#include <cstring>

#include <nlohmann/json.hpp>

#include "quadfx/sim/replay.hpp"
#include "quadfx/sim/run.hpp"

namespace qs = quadfx::sim;
namespace fw = quadfx::fw;

namespace {

qs::RunConfig trot(double seconds, double fps) {
  qs::RunConfig c;
  c.controller = "reference";
  c.commands.gait = fw::Gait::Trot;
  c.commands.vx_mps = 0.5f;
  c.commands.freq_hz = 2.0f;
  c.seconds = seconds;
  c.replay_fps = fps;
  c.world.patches.push_back(qs::FrictionPatch{1.0f, 2.0f, 0.05f});
  return c;
}

float frame_value(const std::string& bytes, std::size_t frame, const std::string& channel) {
  const auto& names = qs::replay_channels();
  std::size_t col = 0;
  while (col < names.size() && names[col] != channel) ++col;
  EXPECT_LT(col, names.size()) << channel;
  std::uint32_t header = 0;
  std::memcpy(&header, bytes.data() + 8, 4);
  float v = 0.0f;
  std::memcpy(&v, bytes.data() + qs::kReplayPrefixBytes + header + 4 * (frame * names.size() + col), 4);
  return v;
}

nlohmann::json header_of(const std::string& bytes) {
  std::uint32_t header = 0;
  std::memcpy(&header, bytes.data() + 8, 4);
  return nlohmann::json::parse(bytes.substr(qs::kReplayPrefixBytes, header));
}

}  // namespace

TEST(Replay, TwentySecondsAtFiftyFramesPerSecondFitInTwoMegabytes) {
  const qs::RunConfig c = trot(20.0, 50.0);
  const qs::RunResult r = qs::run_episode(c);
  ASSERT_EQ(r.summary.falls, 0);
  EXPECT_EQ(r.replay.frames(), 1001u);  // t = 0 and every 0.02 s to 20 s
  const std::string bytes = qs::encode_replay(c, r, qs::summary_json(c, r));
  const nlohmann::json h = header_of(bytes);
  EXPECT_EQ(bytes.size(), qs::kReplayPrefixBytes + h.dump().size() + (4 - h.dump().size() % 4) % 4 +
                              4 * 1001 * qs::replay_channels().size());
  EXPECT_LE(bytes.size(), 2u * 1024u * 1024u);
  std::printf("replay of a 20 s run at 50 frames/s: %zu bytes (%zu channels)\n", bytes.size(), qs::replay_channels().size());
  EXPECT_EQ(qs::check_replay_prefix(bytes), "");
}

TEST(Replay, FramesAreTheRecordedStatesAtTheirTimes) {
  qs::RunConfig c = trot(3.0, 50.0);
  const qs::RunResult r = qs::run_episode(c);
  const std::string bytes = qs::encode_replay(c, r, qs::summary_json(c, r));
  ASSERT_EQ(r.replay.frames(), 151u);
  EXPECT_EQ(frame_value(bytes, 0, "safety_mode"), static_cast<float>(quadfx::link::SafetyMode::Boot));
  for (std::size_t k : {1u, 37u, 150u}) {
    const qs::TimeRecord& row = r.series[4 * k - 1];  // the time series has every control period
    EXPECT_NEAR(frame_value(bytes, k, "t_s"), 0.02 * static_cast<double>(k), 1e-6);
    EXPECT_NEAR(row.t_s, 0.02 * static_cast<double>(k), 1e-9);
    EXPECT_EQ(frame_value(bytes, k, "base_x_m"), row.base_pos_m[0]);
    EXPECT_EQ(frame_value(bytes, k, "base_z_m"), row.base_pos_m[2]);
    EXPECT_EQ(frame_value(bytes, k, "vel_yaw_x_mps"), row.vel_yaw_mps[0]);
    EXPECT_EQ(frame_value(bytes, k, "normal_force_RL_n"), row.normal_force_n[2]);
    EXPECT_EQ(frame_value(bytes, k, "stance_slip_FR_cm"), row.stance_slip_cm[1]);
    EXPECT_EQ(frame_value(bytes, k, "cmd_vx_mps"), 0.5f);
    EXPECT_EQ(frame_value(bytes, k, "safety_mode"), static_cast<float>(quadfx::link::SafetyMode::Run));
  }
  // The robot's geometry is the simulator's own description.
  const nlohmann::json h = header_of(bytes);
  const fw::RobotDescription& robot = c.world.robot;
  EXPECT_FLOAT_EQ(h["robot"]["thigh_length_m"].get<float>(), robot.thigh_length_m);
  EXPECT_FLOAT_EQ(h["robot"]["calf_length_m"].get<float>(), robot.calf_length_m);
  EXPECT_FLOAT_EQ(h["robot"]["hip_offset_x_m"].get<float>(), robot.hip_offset_x_m);
  EXPECT_FLOAT_EQ(h["robot"]["foot_radius_m"].get<float>(), robot.foot_radius_m);
  EXPECT_FLOAT_EQ(h["robot"]["calf_radius_m"].get<float>(), c.world.limbs.calf_radius_m);
  EXPECT_EQ(h["version"], qs::kReplayVersion);
  EXPECT_EQ(h["frames"], 151);
  EXPECT_EQ(h["channels"].size(), qs::replay_channels().size());
  ASSERT_EQ(h["floor"]["patches"].size(), 1u);
  EXPECT_FLOAT_EQ(h["floor"]["patches"][0]["effective_mu"].get<float>(), qs::combine_mu(c.world.combine, 0.05f));
}

TEST(Replay, FrameRateMustDivideTheControlRate) {
  EXPECT_EQ(qs::replay_stride(50.0, 0.005), 4);
  EXPECT_EQ(qs::replay_stride(200.0, 0.005), 1);
  EXPECT_EQ(qs::replay_stride(25.0, 0.005), 8);
  for (double bad : {30.0, 0.0, -5.0, 400.0}) EXPECT_THROW(qs::replay_stride(bad, 0.005), std::invalid_argument) << bad;
  qs::RunConfig c = trot(1.0, 25.0);
  const qs::RunResult r = qs::run_episode(c);
  EXPECT_EQ(r.replay.frames(), 26u);
  EXPECT_DOUBLE_EQ(r.replay.fps, 25.0);
}

TEST(Replay, PrefixCheckNamesTruncationAndForeignFiles) {
  qs::RunConfig c = trot(1.0, 50.0);
  const qs::RunResult r = qs::run_episode(c);
  const std::string bytes = qs::encode_replay(c, r, nlohmann::json::object());
  EXPECT_EQ(qs::check_replay_prefix(bytes), "");
  EXPECT_NE(qs::check_replay_prefix(bytes.substr(0, bytes.size() - 1)).find("truncated: 51 frames of"), std::string::npos);
  EXPECT_NE(qs::check_replay_prefix(bytes.substr(0, 10)).find("truncated: 10 bytes"), std::string::npos);
  EXPECT_NE(qs::check_replay_prefix(bytes + "x").find("1 bytes after the last frame"), std::string::npos);
  std::string other = bytes;
  other[0] = 'P';
  EXPECT_NE(qs::check_replay_prefix(other).find("not a quadfx replay"), std::string::npos);
  other = bytes;
  other[4] = 9;
  EXPECT_NE(qs::check_replay_prefix(other).find("replay version 9"), std::string::npos);
  qs::RunConfig none = trot(1.0, 0.0);
  EXPECT_THROW(qs::encode_replay(none, qs::run_episode(none), nlohmann::json::object()), std::invalid_argument);
}

TEST(Replay, PageEmbedsEachReplayAsBase64AtTheMarker) {
  const std::string page = qs::viewer_page("<p><!--QUADFX_REPLAYS--></p>", {{"a<b", "d/replay.qfxr", "abc"}, {"x", "y", "ab"}});
  EXPECT_EQ(page,
            "<p><script type=\"application/octet-stream\" class=\"quadfx-replay\" data-label=\"a&lt;b\" "
            "data-source=\"d/replay.qfxr\">YWJj</script>\n"
            "<script type=\"application/octet-stream\" class=\"quadfx-replay\" data-label=\"x\" data-source=\"y\">YWI=</script>\n</p>");
  EXPECT_THROW(qs::viewer_page("<p>no marker</p>", {}), std::invalid_argument);
  EXPECT_THROW(qs::viewer_page("<!--QUADFX_REPLAYS--><!--QUADFX_REPLAYS-->", {}), std::invalid_argument);
}

TEST(Replay, SweepCellFileNamesAreSafeAndDistinct) {
  const std::string a = qs::replay_file_name("--gait trot --vx 0.5 --patch 1:2:0.05 --seed 1");
  const std::string b = qs::replay_file_name("--gait trot --vx 0.5 --patch 1:2:0.05 --seed 2");
  EXPECT_EQ(a.substr(0, 42), "--gait_trot_--vx_0.5_--patch_1_2_0.05_--se");
  EXPECT_NE(a, b);
  EXPECT_EQ(a.size(), std::string("--gait trot --vx 0.5 --patch 1:2:0.05 --seed 1").size() + 1 + 16 + 5);
  EXPECT_EQ(a.find('/'), std::string::npos);
  const std::string long_cell(400, 'x');
  EXPECT_EQ(qs::replay_file_name(long_cell).size(), 160u + 1 + 16 + 5);
  EXPECT_EQ(qs::replay_file_name("a/b"), qs::replay_file_name("a/b"));
}
