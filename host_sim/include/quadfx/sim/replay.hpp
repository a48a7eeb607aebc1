// Replay files: what the 3D viewer (viewer/) draws of one run, frame by frame.
//
// A replay is recorded by EpisodeRecorder (run.hpp) when RunConfig::replay_fps > 0: one frame
// at t = 0 (the reset pose) and one every 1 / fps s after it, sampled from the control periods
// (fps must divide the control rate). `quadfx-sim run --out DIR --replay` writes it to
// DIR/replay.qfxr; `quadfx-sim view DIR [DIR2]` shows it.
//
// Format (version 1, little-endian; viewer/README.md documents it for readers):
//   bytes 0..3    magic "QFXR"
//   u32           version (kReplayVersion)
//   u32           header_bytes: length of the JSON header, a multiple of 4 (space-padded)
//   u32           frames
//   u32           channels
//   header_bytes  JSON: format, version, fps, frames, channels (names, in frame order), robot
//                 geometry (from WorldConfig::robot, the simulator's own description), floor
//                 (base friction, combine mode, patches, switches), the run's settings and
//                 summary
//   frames x channels float32, frame after frame
// A file's size is exactly 20 + header_bytes + 4 * frames * channels; anything else is
// truncated or padded, and readers say so.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quadfx/fw/types.hpp"
#include "quadfx/link/protocol.hpp"

namespace quadfx::sim {

struct RunConfig;
struct RunResult;
struct GroundTruth;

inline constexpr std::uint32_t kReplayVersion = 1;
inline constexpr char kReplayMagic[4] = {'Q', 'F', 'X', 'R'};
inline constexpr std::size_t kReplayPrefixBytes = 20;
/// Default frame rate of `quadfx-sim run --replay`, frames/s.
inline constexpr double kReplayDefaultFps = 50.0;
/// The file name `quadfx-sim run --out DIR --replay` writes and `quadfx-sim view DIR` reads.
inline constexpr const char* kReplayFileName = "replay.qfxr";

/// The channel names of one frame, in order (units in the names; world frame z up; "yaw":
/// the yaw-aligned frame, x forward on the floor). Per leg FL, FR, RL, RR; joints per leg hip,
/// thigh, calf.
const std::vector<std::string>& replay_channels();

/// The frames of one run as EpisodeRecorder samples them.
struct ReplayTrack {
  double fps = 0.0;            // frames per second (control rate / stride)
  std::int64_t stride = 0;     // control periods per frame
  std::int64_t periods = 0;    // control periods seen since the t = 0 frame
  std::vector<float> values;   // frames x replay_channels().size()

  std::size_t frames() const noexcept;
};

/// Control periods per frame for `fps` at control period dt_s. Throws std::invalid_argument
/// ("--replay-fps 30: ...") unless fps is in (0, 1 / dt_s] and divides the control rate.
std::int64_t replay_stride(double fps, double dt_s);

/// Appends one frame: the truth after a period, the commands it ran under, the controller's
/// telemetry, the supervisor's mode and each foot's stance slip so far (cm, 0 in the air).
void append_replay_frame(ReplayTrack& track, const GroundTruth& truth, const fw::Commands& commands,
                         const fw::Telemetry& telemetry, link::SafetyMode mode, const fw::LegVec& stance_slip_cm);

/// The replay file of a run recorded with config.replay_fps > 0, as bytes; `summary` (the
/// run's summary_json) goes into the header. Throws std::invalid_argument when the run has no
/// frames.
std::string encode_replay(const RunConfig& config, const RunResult& result, const nlohmann::json& summary);

/// The file name of a sweep cell's replay (`quadfx-sim sweep --replays DIR`): the cell's run
/// arguments with every character but letters, digits, '.', '-' and '_' made '_' (cut to 160
/// characters), then 16 hex digits of the full text's FNV-1a hash, then ".qfxr".
std::string replay_file_name(const std::string& cell);

/// Checks the fixed prefix of a replay file's bytes (magic, version, header length, size) and
/// returns what is wrong ("truncated: 1000 frames of 55 channels need 220,040 bytes, the file
/// has 8,192"), or an empty string. The JSON header is read by the viewer.
std::string check_replay_prefix(const std::string& bytes);

}  // namespace quadfx::sim

namespace quadfx::sim {

/// `quadfx-sim view`: the viewer page (viewer/dist/viewer.html, found beside the executable)
/// with the replays embedded, served on 127.0.0.1 or written to one self-contained file.
struct ViewOptions {
  std::vector<std::string> runs;    // run folders (DIR/replay.qfxr) or .qfxr files, drawn side by side
  std::vector<std::string> labels;  // one per run (default: the folder's name)
  std::string html_out;             // non-empty: write the page here instead of serving it
  int port = 0;                     // 0: a free port chosen by the system
};

/// The page with `replays` (label, source path, file bytes) embedded, from the page template
/// `page` (which holds the marker <!--QUADFX_REPLAYS--> once). Throws std::invalid_argument
/// when the marker is missing.
struct EmbeddedReplay {
  std::string label;
  std::string source;
  std::string bytes;
};
std::string viewer_page(const std::string& page, const std::vector<EmbeddedReplay>& replays);

/// Runs `quadfx-sim view`: reads the replays (a missing one throws std::invalid_argument
/// naming it; a malformed one is warned about on stderr and embedded, the page says what is
/// wrong), then writes options.html_out or serves the page on 127.0.0.1 until interrupted
/// (prints the address; only loopback). Returns the exit status.
int view_main(const ViewOptions& options);

}  // namespace quadfx::sim
