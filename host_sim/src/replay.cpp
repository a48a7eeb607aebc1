// Replay files (replay.hpp): the frames EpisodeRecorder samples and their encoding.
#include "quadfx/sim/replay.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "quadfx/sim/run.hpp"

namespace quadfx::sim {

namespace {

constexpr const char* kJointNames[fw::kJointsPerLeg] = {"hip", "thigh", "calf"};
constexpr const char* kSafetyModeNames[] = {"boot", "run", "hold", "damping", "stance"};

std::vector<std::string> make_channels() {
  std::vector<std::string> c{"t_s", "base_x_m", "base_y_m", "base_z_m", "base_qw", "base_qx", "base_qy", "base_qz"};
  for (const char* leg : kFootNames)
    for (const char* joint : kJointNames) c.push_back(std::string("q_") + leg + "_" + joint + "_rad");
  for (const char* leg : kFootNames)
    for (const char* axis : {"x", "y", "z"}) c.push_back(std::string("foot_") + leg + "_" + axis + "_m");
  for (const char* what : {"normal_force_%_n", "desired_contact_%", "stance_slip_%_cm"}) {
    for (const char* leg : kFootNames) {
      std::string name(what);
      name.replace(name.find('%'), 1, leg);
      c.push_back(name);
    }
  }
  for (const char* name : {"cmd_vx_mps", "cmd_vy_mps", "cmd_wz_rad_s", "vel_yaw_x_mps", "vel_yaw_y_mps", "wz_rad_s",
                           "com_height_offset_cmd_m", "friction_estimate", "effective_mu_true", "safety_mode",
                           "collisions"})
    c.emplace_back(name);
  return c;
}

void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}

std::uint32_t get_u32(const std::string& in, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(static_cast<unsigned char>(in[at + static_cast<std::size_t>(i)])) << (8 * i);
  return v;
}

double r6(float v) { return typed_decimal(v); }  // run.hpp

}  // namespace

const std::vector<std::string>& replay_channels() {
  static const std::vector<std::string> channels = make_channels();
  return channels;
}

std::size_t ReplayTrack::frames() const noexcept { return values.size() / replay_channels().size(); }

std::int64_t replay_stride(double fps, double dt_s) {
  const double rate_hz = 1.0 / dt_s;
  char what[64];
  std::snprintf(what, sizeof what, "--replay-fps %g", fps);
  if (!(std::isfinite(fps) && fps > 0.0 && fps <= rate_hz * (1.0 + 1e-9))) {
    throw std::invalid_argument(std::string(what) + ": must be > 0 and at most the control rate " +
                                std::to_string(static_cast<long>(std::lround(rate_hz))) + " Hz");
  }
  const std::int64_t stride = std::llround(rate_hz / fps);
  if (stride < 1 || std::fabs(static_cast<double>(stride) * fps - rate_hz) > 1e-6 * rate_hz) {
    throw std::invalid_argument(std::string(what) + ": must divide the control rate " +
                                std::to_string(static_cast<long>(std::lround(rate_hz))) + " Hz (e.g. 50, 40, 25)");
  }
  return stride;
}

void append_replay_frame(ReplayTrack& track, const GroundTruth& gt, const fw::Commands& commands,
                         const fw::Telemetry& tel, link::SafetyMode mode, const fw::LegVec& stance_slip_cm) {
  std::vector<float>& v = track.values;
  v.push_back(static_cast<float>(gt.time_s));
  for (float x : gt.base_pos_world_m) v.push_back(x);
  for (float x : gt.base_quat_wxyz) v.push_back(x);
  for (float x : gt.q_rad) v.push_back(x);
  for (const FootTruth& f : gt.feet)
    for (float x : f.pos_world_m) v.push_back(x);
  for (const FootTruth& f : gt.feet) v.push_back(f.normal_force_n);
  for (float x : tel.desired_contact) v.push_back(x);
  for (float x : stance_slip_cm) v.push_back(x);
  v.push_back(commands.vx_mps);
  v.push_back(commands.vy_mps);
  v.push_back(commands.wz_rad_s);
  v.push_back(gt.base_lin_vel_yaw_mps[0]);
  v.push_back(gt.base_lin_vel_yaw_mps[1]);
  v.push_back(gt.base_omega_world_rad_s[2]);
  v.push_back(tel.com_height_offset_m);
  v.push_back(tel.friction_estimate);
  v.push_back(gt.effective_mu_under_base);
  v.push_back(static_cast<float>(mode));
  v.push_back(static_cast<float>(gt.num_collisions));
}

std::string encode_replay(const RunConfig& c, const RunResult& r, const nlohmann::json& summary) {
  const ReplayTrack& track = r.replay;
  const std::vector<std::string>& channels = replay_channels();
  if (track.frames() == 0 || track.values.size() % channels.size() != 0) {
    throw std::invalid_argument("the run recorded no replay frames (RunConfig::replay_fps is 0)");
  }
  const fw::RobotDescription& robot = c.world.robot;
  nlohmann::json h;
  h["format"] = "quadfx-replay";
  h["version"] = kReplayVersion;
  h["fps"] = track.fps;
  h["frames"] = track.frames();
  h["channels"] = channels;
  h["contact_threshold_n"] = 1.0;  // a foot is in stance while its normal force exceeds this
  h["safety_modes"] = kSafetyModeNames;
  h["legs"] = kFootNames;
  h["robot"] = {{"trunk_box_m", {r6(robot.trunk_box_m.x), r6(robot.trunk_box_m.y), r6(robot.trunk_box_m.z)}},
                {"hip_offset_x_m", r6(robot.hip_offset_x_m)},
                {"hip_offset_y_m", r6(robot.hip_offset_y_m)},
                {"thigh_offset_y_m", r6(robot.thigh_offset_y_m)},
                {"thigh_length_m", r6(robot.thigh_length_m)},
                {"calf_length_m", r6(robot.calf_length_m)},
                {"foot_radius_m", r6(robot.foot_radius_m)},
                {"thigh_radius_m", r6(c.world.limbs.thigh_radius_m)},
                {"calf_radius_m", r6(c.world.limbs.calf_radius_m)},
                {"nominal_base_height_m", r6(robot.nominal_base_height_m)}};
  h["floor"] = {{"ground_mu", r6(c.world.mu)},
                {"effective_mu", r6(combine_mu(c.world.combine, c.world.mu))},
                {"combine", to_string(c.world.combine)},
                {"patches", friction_patches_json(c.world)},
                {"switches", friction_switches_json(c.world)}};
  h["run"] = {{"controller", summary.is_object() ? summary.value("controller", c.controller) : c.controller},
              {"gait", gait_name(c.commands.gait)},
              {"seconds", c.seconds},
              {"seed", c.world.seed},
              {"dt_s", r6(c.world.dt_s)}};
  h["summary"] = summary;

  std::string header = h.dump();
  while (header.size() % 4 != 0) header.push_back(' ');
  std::string out;
  out.reserve(kReplayPrefixBytes + header.size() + 4 * track.values.size());
  out.append(kReplayMagic, sizeof kReplayMagic);
  put_u32(out, kReplayVersion);
  put_u32(out, static_cast<std::uint32_t>(header.size()));
  put_u32(out, static_cast<std::uint32_t>(track.frames()));
  put_u32(out, static_cast<std::uint32_t>(channels.size()));
  out += header;
  static_assert(sizeof(float) == 4, "float32 frames");
  for (float x : track.values) {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &x, sizeof bits);
    put_u32(out, bits);
  }
  return out;
}

std::string replay_file_name(const std::string& cell) {
  std::string name;
  for (char ch : cell.substr(0, 160)) {
    const bool keep = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '.' ||
                      ch == '-' || ch == '_';
    name.push_back(keep ? ch : '_');
  }
  std::uint64_t hash = 0xcbf29ce484222325ull;  // FNV-1a, 64 bits
  for (char ch : cell) {
    hash ^= static_cast<unsigned char>(ch);
    hash *= 0x100000001b3ull;
  }
  char hex[20];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(hash));
  return name + "_" + hex + ".qfxr";
}

std::string check_replay_prefix(const std::string& bytes) {
  if (bytes.size() < kReplayPrefixBytes) {
    return "truncated: " + std::to_string(bytes.size()) + " bytes, shorter than the " +
           std::to_string(kReplayPrefixBytes) + "-byte prefix";
  }
  if (std::memcmp(bytes.data(), kReplayMagic, sizeof kReplayMagic) != 0) return "not a quadfx replay (no QFXR magic)";
  const std::uint32_t version = get_u32(bytes, 4);
  if (version != kReplayVersion) {
    return "replay version " + std::to_string(version) + ", this build reads version " + std::to_string(kReplayVersion);
  }
  const std::uint64_t header = get_u32(bytes, 8), frames = get_u32(bytes, 12), channels = get_u32(bytes, 16);
  const std::uint64_t need = kReplayPrefixBytes + header + 4 * frames * channels;
  if (bytes.size() < need) {
    return "truncated: " + std::to_string(frames) + " frames of " + std::to_string(channels) + " channels need " +
           std::to_string(need) + " bytes, the file has " + std::to_string(bytes.size());
  }
  if (bytes.size() > need) {
    return std::to_string(bytes.size() - need) + " bytes after the last frame (" + std::to_string(need) + " expected)";
  }
  return {};
}

}  // namespace quadfx::sim
