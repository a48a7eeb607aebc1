// The command-line options that `quadfx-sim run` and `quadfx-hil` share (the world, the
// commands and the episode), defined once: names, help texts, defaults and their translation
// into a RunConfig. Options only one tool has stay in that tool (quadfx-sim: --controller,
// --float, --weights, --dt, --no-joint-limits, --seeds, --plot; quadfx-hil: --board, the
// faults, --require-*).
//
//   quadfx::sim::RunConfig cfg;
//   quadfx::sim::RunCliOptions text;
//   quadfx::sim::add_run_options(app, cfg, text);   // numbers straight into cfg
//   CLI11_PARSE(app, argc, argv);
//   quadfx::sim::finish_run_options(text, cfg);     // strings -> cfg; throws the reason
//
// The options come in groups, in --help order, so that a tool can put its own options between
// them and keep its --help as it was (quadfx-sim lists --float after --com-height, --dt after
// --seed, --no-joint-limits after --solver-iterations and --seeds after --start-x).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "quadfx/sim/run.hpp"

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace quadfx::sim {

/// The shared options that are not plain RunConfig fields: kept as parsed, turned into the
/// config by finish_run_options.
/// CoM height offsets the body reaches (m against the 0.30 m stance); --com-height outside is
/// refused. The learned controllers were trained on -0.10 .. +0.03 m. Floats, as the option
/// is: both ends are accepted.
inline constexpr float kReachableComOffsetMin = -0.12f, kReachableComOffsetMax = 0.05f;

struct RunCliOptions {
  std::string gait = "trot";            // --gait
  std::string combine = "average";      // --combine
  std::vector<std::string> patches;     // --patch X0:X1:MU (repeatable)
  std::vector<std::string> switches;    // --switch T:MU (repeatable)
  std::string motor_strength;           // --motor-strength MIN:MAX (empty: the config's range)
  std::optional<float> com_height;      // --com-height H (unset: the controller's own)
  bool keep_going = false;              // --keep-going
  const CLI::Option* skip_option = nullptr;  // --skip, to tell a given value from the default
};

/// Throws std::invalid_argument naming `option` unless value is finite and in [lo, hi]
/// ((lo, hi] with lo_open): "--mu inf: not a finite number (mu must be > 0 and at most 10)".
/// `what` and `unit` word the range. For the tools' own numeric options too.
void check_option(const std::string& option, double value, double lo, double hi, bool lo_open = false,
                  const std::string& what = "", const std::string& unit = "");

/// Groups of the shared options, in the order add_run_options adds them.
enum RunOptionGroup : unsigned {
  kCommandOptions = 1u << 0,   // --gait --vx --vy --wz --freq --duty --swing-height --com-height
  kFloorOptions = 1u << 1,     // --mu --combine --patch --switch --seed
  kPhysicsOptions = 1u << 2,   // --substeps --solver-iterations
  kSensorActuatorOptions = 1u << 3,  // --gyro-noise --gravity-noise --joint-noise
                                     // --joint-vel-noise --latency --motor-strength
  kEpisodeOptions = 1u << 4,   // --seconds --skip --start-x
  kFallOptions = 1u << 5,      // --keep-going
  kAllRunOptions = (1u << 6) - 1u,
};

/// Adds the options of `groups` to app, in the order above. Numeric options write straight
/// into config (their defaults are config's current values, shown in --help); the others
/// into options. config and options must outlive the parse.
void add_run_options(CLI::App& app, RunConfig& config, RunCliOptions& options, unsigned groups = kAllRunOptions);

/// After the parse: every numeric option checked by name (finite, in range, --skip below
/// --seconds when given), then gait, combine mode, patches, switches, motor strength, CoM
/// height and --keep-going into config, then validate(config). Throws std::invalid_argument with the
/// reason (the same text from both tools).
void finish_run_options(const RunCliOptions& options, RunConfig& config);

}  // namespace quadfx::sim
