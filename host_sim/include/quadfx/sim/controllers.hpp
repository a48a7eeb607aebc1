// Controller registry for the simulator: names -> factories of fw::Controller.
//
// fw::Controller deliberately has no virtual destructor (the firmware link forbids operator
// delete), so the host owns a controller through SimController, a small owning wrapper.
// To add a controller (policy, adaptive, ...), add one entry in host_sim/src/controllers.cpp;
// quadfx-sim run, the benchmark and the tests pick it up by name.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "quadfx/fw/contact.hpp"
#include "quadfx/fw/robot.hpp"
#include "quadfx/fw/types.hpp"

namespace quadfx::fw {
struct ReferenceGains;
}  // namespace quadfx::fw

namespace quadfx::sim {

/// Everything a factory may need; controllers ignore what they do not use.
struct ControllerOptions {
  fw::RobotDescription robot = fw::kGo1;
  std::optional<float> com_height_offset_m;  // --com-height: fixed CoM height offset
  bool float_inference = false;              // --float: float network instead of fixed point
  std::optional<float> estimate_filter_tau_s;  // --estimate-tau: adaptive's low-pass (unset:
                                               // fw::AdaptiveConfig's default, the board's)
  std::optional<float> command_accel_mps2;     // --command-accel: learned controllers' velocity
                                               // command rate limit (unset: fw::PolicyConfig's)
  std::optional<float> odometry_load_floor_n;  // --odometry-load-floor: load floor of the leg
                                               // odometry, N (0: the schedule alone; unset: fw's)
  bool odometry_load_loops = false;            // --odometry-load-loops: the floor weighs the
                                               // reference gait's loops and the estimator input
                                               // too, not only the position hold's odometry
  std::optional<float> position_gain;          // --position-gain: learned controllers' position
                                               // hold, 1/s (0: off; unset: fw::PolicyConfig's)
  std::optional<float> position_v_max_along_mps;  // --position-along-max: the hold's reach along
                                                  // the path, m/s (unset: fw::PolicyConfig's)
  std::optional<float> heading_gain;           // --heading-gain: learned controllers' heading hold
                                               // (0: off; unset: fw::PolicyConfig's)
  std::string weights_dir;                   // where --float finds the safetensors and specs
                                             // (empty: default_weights_dir())
  std::optional<fw::ContactMode> contact;    // --contact: desired contact schedule (unset:
                                             // the policy's trained one; tanh for reference)
};

/// The leg odometry's options on `gains`, the one check the simulator's and the trainer's share:
/// the load floor (--odometry-load-floor, unset: the firmware's) must be in 0 .. 200 N, and
/// --odometry-load-loops needs one above 0. Throws std::invalid_argument naming the option.
void apply_odometry_options(std::optional<float> load_floor_n, bool load_loops, fw::ReferenceGains& gains);

class SimController {
 public:
  virtual ~SimController() = default;
  virtual fw::Controller& get() noexcept = 0;
  /// Learned controllers: the last policy observation (58) and action (12) the network saw
  /// and produced; nullptr for the others. For tests and diagnostics.
  virtual const float* policy_observation() const noexcept { return nullptr; }
  virtual const float* policy_action() const noexcept { return nullptr; }
  /// Adaptive: the last 64-float estimator input; nullptr for the others.
  virtual const float* estimator_input() const noexcept { return nullptr; }
  /// True when the controller runs float networks (--float), false for fixed point or none.
  virtual bool float_inference() const noexcept { return false; }
  /// True when the controller estimates the friction (adaptive): fw::Telemetry's
  /// friction_estimate means something; false for the others (it stays 0).
  virtual bool estimates_friction() const noexcept { return false; }
};

template <class T>
class OwnedController final : public SimController {
 public:
  template <class... Args>
  explicit OwnedController(Args&&... args) : controller_(std::forward<Args>(args)...) {}
  fw::Controller& get() noexcept override { return controller_; }
  T& concrete() noexcept { return controller_; }

 private:
  T controller_;
};

/// For controllers that keep a pointer to their RobotDescription: owns a copy next to them,
/// so the controller never outlives its description.
template <class T>
class RobotOwningController final : public SimController {
 public:
  template <class... Args>
  explicit RobotOwningController(const fw::RobotDescription& robot, Args&&... args)
      : robot_(robot), controller_(robot_, std::forward<Args>(args)...) {}
  RobotOwningController(const RobotOwningController&) = delete;
  RobotOwningController& operator=(const RobotOwningController&) = delete;
  fw::Controller& get() noexcept override { return controller_; }
  T& concrete() noexcept { return controller_; }

 private:
  fw::RobotDescription robot_;  // declared first: built before controller_
  T controller_;
};

struct ControllerEntry {
  std::string name;
  std::string description;
  std::function<std::unique_ptr<SimController>(const ControllerOptions&)> make;
};

/// Every controller the simulator knows, in listing order.
const std::vector<ControllerEntry>& controller_registry();
/// Builds a controller by name; throws std::invalid_argument naming the known ones.
std::unique_ptr<SimController> make_controller(const std::string& name, const ControllerOptions& options);
/// "a, b, c" for help texts and errors.
std::string controller_names();
/// True when the firmware's reference gait controller was available at build time.
bool has_reference_controller() noexcept;
/// True when the network controllers (`policy`, `adaptive`) are built: the trained networks
/// are generated (weights/generated/quadfx/weights/policy.hpp, estimator.hpp). The example networks never
/// stand in for them: without the trained ones, make_controller("policy") says what is missing.
bool has_network_controllers() noexcept;
/// True when `--float` can work in this build (codegen's FloatModel linked in).
bool has_float_inference() noexcept;
/// The folder of the running executable (from /proc/self/exe), empty when unknown.
std::string executable_dir();
/// The first of `relative_paths` that exists under the executable's folder or one of its
/// parents, nearest first; empty when none does. No source path is compiled in.
std::string find_near_executable(const std::vector<std::string>& relative_paths);
/// The weights/ folder found from the executable (a build tree's source weights/, or an
/// installed <prefix>/share/quadfx/weights), empty when none: --weights DIR then.
std::string default_weights_dir();
/// The contact schedule `controller` runs with these options: --contact, else the one the
/// policy was trained on (its safetensors metadata "contact", in the folder of the weights
/// that run: the build's weights/ for the compiled-in fixed point, --weights with --float),
/// else tanh; nullopt for a controller without a schedule (stand). Throws
/// std::invalid_argument when --contact contradicts the policy's training or the controller
/// has no schedule.
std::optional<fw::ContactMode> contact_schedule(const std::string& controller, const ControllerOptions& options);
/// The "contact" metadata of weights_dir/<deployed policy>.safetensors ("" when the file or
/// the field is missing). Throws std::runtime_error when the file exists but is not safetensors.
std::string trained_contact_schedule(const std::string& weights_dir);

/// The safetensors/spec base names of the deployed networks ("policy", "estimator").
std::string deployed_policy_name();
std::string deployed_estimator_name();

}  // namespace quadfx::sim
