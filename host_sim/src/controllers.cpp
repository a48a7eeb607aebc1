// The simulator's controller registry. Add new controllers here (one entry each).
#include "quadfx/sim/controllers.hpp"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <type_traits>

#include "quadfx/sim/stand_controller.hpp"

// The shipped trained networks (quadfx::weights); the example networks are kept for the tests
// of the code generator and never stand in for them.
#include "quadfx/fw/deployed_models.hpp"
#define QUADFX_SIM_HAVE_NETWORKS 1

// codegen's FloatModel (host only) for --float; host_sim/CMakeLists.txt links it when built.
#if defined(QUADFX_SIM_HAVE_FLOAT_MODEL) && QUADFX_SIM_HAVE_FLOAT_MODEL && QUADFX_SIM_HAVE_NETWORKS
#include "quadfx/codegen/float_model.hpp"
#define QUADFX_SIM_FLOAT 1
#else
#define QUADFX_SIM_FLOAT 0
#endif

#if __has_include("quadfx/fw/reference_controller.hpp")
#include "quadfx/fw/reference_controller.hpp"
#define QUADFX_SIM_HAVE_REFERENCE 1
#else
#define QUADFX_SIM_HAVE_REFERENCE 0
#endif

namespace quadfx::sim {

bool has_reference_controller() noexcept { return QUADFX_SIM_HAVE_REFERENCE != 0; }
bool has_network_controllers() noexcept { return QUADFX_SIM_HAVE_NETWORKS != 0; }
bool has_float_inference() noexcept { return QUADFX_SIM_FLOAT != 0; }

std::string executable_dir() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.parent_path().string();
}

std::string find_near_executable(const std::vector<std::string>& relative_paths) {
  const std::string start = executable_dir();
  if (start.empty()) return {};
  std::error_code ec;
  for (std::filesystem::path dir(start);; dir = dir.parent_path()) {
    for (const std::string& rel : relative_paths) {
      const std::filesystem::path p = dir / rel;
      if (std::filesystem::exists(p, ec)) return p.string();
    }
    if (dir == dir.parent_path()) break;
  }
  return {};
}

std::string default_weights_dir() {
  // A build tree (build/<preset>/bin/quadfx-sim: the source tree's weights/ three levels up)
  // or an installed one (<prefix>/bin/quadfx-sim, <prefix>/share/quadfx/weights).
  const std::string marker = deployed_policy_name() + ".spec.json";
  const std::string found = find_near_executable({"weights/" + marker, "share/quadfx/weights/" + marker});
  return found.empty() ? std::string() : std::filesystem::path(found).parent_path().string();
}

std::string deployed_policy_name() { return "policy"; }
std::string deployed_estimator_name() { return "estimator"; }

namespace {

std::string resolve_weights_dir(const ControllerOptions& o, const std::string& name) {
  std::string dir = o.weights_dir.empty() ? default_weights_dir() : o.weights_dir;
  if (dir.empty()) {
    throw std::runtime_error("--float needs the float weights of '" + name + "': no weights/ folder with " + name +
                             ".spec.json found beside " + (executable_dir().empty() ? "the executable" : executable_dir()) +
                             " or its parent folders (set --weights DIR)");
  }
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  return dir;
}

#if QUADFX_SIM_HAVE_NETWORKS

#if QUADFX_SIM_FLOAT
/// fw::FloatNetwork on codegen's FloatModel: the spec's float maths (double inside) on the
/// same safetensors the fixed-point model was generated from. Host only (allocates).
class FloatModelNetwork final : public fw::FloatNetwork {
 public:
  explicit FloatModelNetwork(codegen::FloatModel model)
      : model_(std::move(model)), state_(model_.make_state()) {}
  void reset_state() noexcept override { state_.reset(); }
  void forward(const float* raw, float* out) noexcept override {
    model_.forward(raw, model_.has_lstm() ? &state_ : nullptr, out);
  }

 private:
  codegen::FloatModel model_;
  codegen::FloatModel::State state_;
};
#else
class FloatModelNetwork final : public fw::FloatNetwork {
 public:
  void reset_state() noexcept override {}
  void forward(const float*, float*) noexcept override {}
};
#endif

bool readable(const std::string& path) { return std::ifstream(path, std::ios::binary).good(); }

/// Loads weights/<name>.spec.json + <name>.safetensors as a float network; throws
/// std::runtime_error with a clear reason when the files are missing or do not fit.
std::unique_ptr<FloatModelNetwork> load_float_network(const ControllerOptions& o, const std::string& name,
                                                      int input_size, int output_size, bool recurrent) {
#if QUADFX_SIM_FLOAT
  const std::string dir = resolve_weights_dir(o, name);
  const std::string spec = dir + "/" + name + ".spec.json";
  const std::string weights = dir + "/" + name + ".safetensors";
  for (const std::string& f : {spec, weights}) {
    if (!readable(f)) {
      throw std::runtime_error("--float needs the float weights of '" + name + "': cannot read " + f +
                               " (set --weights DIR to the folder with " + name + ".spec.json and " + name +
                               ".safetensors)");
    }
  }
  codegen::FloatModel model = [&] {
    try {
      return codegen::load_float_model(spec, weights);
    } catch (const std::exception& e) {
      throw std::runtime_error("--float: cannot load " + spec + " / " + weights + ": " + e.what());
    }
  }();
  if (model.input_size() != input_size || model.output_size() != output_size || model.has_lstm() != recurrent) {
    throw std::runtime_error("--float: " + spec + " describes a " + std::to_string(model.input_size()) + " -> " +
                             std::to_string(model.output_size()) + (model.has_lstm() ? " LSTM" : " MLP") +
                             " but the deployed model '" + name + "' is " + std::to_string(input_size) + " -> " +
                             std::to_string(output_size) + (recurrent ? " LSTM" : " MLP"));
  }
  return std::make_unique<FloatModelNetwork>(std::move(model));
#else
  (void)o;
  (void)input_size;
  (void)output_size;
  (void)recurrent;
  throw std::runtime_error("--float for '" + name +
                           "' is not available in this build (the codegen library was not built)");
#endif
}

/// Owns the firmware controller, its robot description and (for --float) the float networks.
/// The float networks are declared before the controller, so they outlive it.
template <class C>
class NetworkSimController final : public SimController {
 public:
  NetworkSimController(const fw::RobotDescription& robot, std::unique_ptr<FloatModelNetwork> policy,
                       std::unique_ptr<FloatModelNetwork> estimator, const fw::PolicyConfig& config,
                       const fw::AdaptiveConfig& adaptive = {})
      : robot_(robot), policy_net_(std::move(policy)), estimator_net_(std::move(estimator)),
        controller_(make_controller(robot_, config, adaptive)) {
    if (policy_net_ == nullptr) {
      controller_.reset(fw::InferenceMode::FixedPoint);
      return;
    }
    if constexpr (std::is_same_v<C, fw::DeployedAdaptiveController>) {
      controller_.set_float_reference(policy_net_.get(), estimator_net_.get());
    } else {
      controller_.set_float_reference(policy_net_.get());
    }
    if (controller_.reset(fw::InferenceMode::FloatReference) != fw::InferenceMode::FloatReference) {
      throw std::runtime_error("--float: the controller did not accept the float networks");
    }
  }
  NetworkSimController(const NetworkSimController&) = delete;
  NetworkSimController& operator=(const NetworkSimController&) = delete;

  fw::Controller& get() noexcept override { return controller_; }
  const float* policy_observation() const noexcept override { return controller_.observation(); }
  static C make_controller(const fw::RobotDescription& robot, const fw::PolicyConfig& config,
                           const fw::AdaptiveConfig& adaptive) {
    if constexpr (std::is_same_v<C, fw::DeployedAdaptiveController>) {
      return C(robot, config, adaptive);
    } else {
      (void)adaptive;
      return C(robot, config);
    }
  }
  const float* policy_action() const noexcept override {
    if constexpr (std::is_same_v<C, fw::DeployedAdaptiveController>) {
      return nullptr;  // fw::AdaptiveController does not expose its action
    } else {
      return controller_.action();
    }
  }
  const float* estimator_input() const noexcept override {
    if constexpr (std::is_same_v<C, fw::DeployedAdaptiveController>) {
      return controller_.estimator_input();
    } else {
      return nullptr;
    }
  }
  bool float_inference() const noexcept override { return controller_.mode() == fw::InferenceMode::FloatReference; }
  bool estimates_friction() const noexcept override { return std::is_same_v<C, fw::DeployedAdaptiveController>; }

 private:
  fw::RobotDescription robot_;
  std::unique_ptr<FloatModelNetwork> policy_net_;
  std::unique_ptr<FloatModelNetwork> estimator_net_;
  C controller_;
};

/// An optional numeric option's value (fallback when unset); outside lo .. hi it throws
/// `rule` followed by the value given.
float option_in_range(const std::optional<float>& v, float fallback, float lo, float hi, const char* rule) {
  if (!v) return fallback;
  if (!(*v >= lo && *v <= hi)) throw std::invalid_argument(std::string(rule) + " (got " + std::to_string(*v) + ")");
  return *v;
}

}  // namespace

void apply_odometry_options(std::optional<float> load_floor_n, bool load_loops, fw::ReferenceGains& gains) {
  gains.odometry_load_floor_n = option_in_range(load_floor_n, gains.odometry_load_floor_n, 0.0f, 200.0f,
                                                "--odometry-load-floor must be in 0 .. 200 N");
  if (load_loops) {
    if (!(gains.odometry_load_floor_n > 0.0f))
      throw std::invalid_argument("--odometry-load-loops needs a load floor above 0 (--odometry-load-floor)");
    gains.odometry_load_hold_only = false;
  }
}

namespace {

/// The firmware's PolicyConfig with --command-accel and the contact schedule applied (throws
/// on a bad value or a schedule the policy was not trained on).
fw::PolicyConfig policy_config(const char* controller, const ControllerOptions& o) {
  fw::PolicyConfig c;
  c.reference.contact_mode = *contact_schedule(controller, o);
  c.command_accel_mps2 = option_in_range(o.command_accel_mps2, c.command_accel_mps2, 0.0f, 100.0f,
                                         "--command-accel must be in 0 .. 100 m/s^2");
  c.heading_gain = option_in_range(o.heading_gain, c.heading_gain, 0.0f, 10.0f,
                                   "--heading-gain must be in 0 .. 10 (rad/s)/rad");
  c.position_gain = option_in_range(o.position_gain, c.position_gain, 0.0f, 10.0f,
                                    "--position-gain must be in 0 .. 10 (m/s)/m");
  // Up to the across-path limit, as quadfx-train checks it: above it the per-axis clip would
  // make the extra reach moot.
  c.position_v_max_along_mps =
      option_in_range(o.position_v_max_along_mps, c.position_v_max_along_mps, 0.0f, c.position_v_max_mps,
                      ("--position-along-max must be in 0 .. " + std::to_string(c.position_v_max_mps).substr(0, 4) +
                       " m/s (the across-path limit)")
                          .c_str());
  apply_odometry_options(o.odometry_load_floor_n, o.odometry_load_loops, c.reference);
  return c;
}

/// The firmware's AdaptiveConfig with --estimate-tau applied (throws on a bad value).
fw::AdaptiveConfig adaptive_config(const ControllerOptions& o) {
  fw::AdaptiveConfig c;
  c.estimate_filter_tau_s = option_in_range(o.estimate_filter_tau_s, c.estimate_filter_tau_s, 0.0f, 10.0f,
                                            "--estimate-tau must be in 0 .. 10 s");
  return c;
}

std::unique_ptr<SimController> make_policy(const ControllerOptions& o) {
  if (o.estimate_filter_tau_s) {
    throw std::invalid_argument("--estimate-tau is for the adaptive controller (policy has no estimator)");
  }
  using P = fw::DeployedPolicy;
  std::unique_ptr<FloatModelNetwork> policy;
  if (o.float_inference) policy = load_float_network(o, deployed_policy_name(), P::kInputSize, P::kOutputSize, false);
  return std::make_unique<NetworkSimController<fw::DeployedPolicyController>>(o.robot, std::move(policy), nullptr,
                                                                               policy_config("policy", o));
}

std::unique_ptr<SimController> make_adaptive(const ControllerOptions& o) {
  if (o.com_height_offset_m) {
    throw std::invalid_argument(
        "--com-height is for fixed-height controllers (policy); adaptive chooses its own CoM height");
  }
  using P = fw::DeployedPolicy;
  using E = fw::DeployedEstimator;
  std::unique_ptr<FloatModelNetwork> policy;
  std::unique_ptr<FloatModelNetwork> estimator;
  if (o.float_inference) {
    policy = load_float_network(o, deployed_policy_name(), P::kInputSize, P::kOutputSize, false);
    estimator = load_float_network(o, deployed_estimator_name(), E::kInputSize, E::kOutputSize, true);
  }
  return std::make_unique<NetworkSimController<fw::DeployedAdaptiveController>>(o.robot, std::move(policy),
                                                                                 std::move(estimator), policy_config("adaptive", o),
                                                                                 adaptive_config(o));
}

#endif  // QUADFX_SIM_HAVE_NETWORKS

}  // namespace

const std::vector<ControllerEntry>& controller_registry() {
  static const std::vector<ControllerEntry> registry = [] {
    std::vector<ControllerEntry> r;
#if QUADFX_SIM_HAVE_REFERENCE
    r.push_back({"reference", "model-based reference gait controller (firmware/core)",
                 [](const ControllerOptions& o) -> std::unique_ptr<SimController> {
                   fw::ReferenceGains gains;
                   gains.contact_mode = *contact_schedule("reference", o);
                   return std::make_unique<RobotOwningController<fw::ReferenceController>>(o.robot, gains);
                 }});
#endif
#if QUADFX_SIM_HAVE_NETWORKS
    r.push_back({"policy",
                 "learned policy at a fixed CoM height (--com-height H), trained '" + deployed_policy_name() +
                     "'; fixed point, --float for the float reference",
                 make_policy});
    r.push_back({"adaptive",
                 "estimator LSTM -> decision table -> CoM height -> policy, trained '" + deployed_estimator_name() +
                     "' + '" + deployed_policy_name() + "'; --float as policy",
                 make_adaptive});
#endif
    r.push_back({"stand", "PD to the default pose (simulator test stand-in)",
                 [](const ControllerOptions& o) -> std::unique_ptr<SimController> {
                   contact_schedule("stand", o);  // refuses --contact
                   return std::make_unique<OwnedController<StandController>>(o.robot);
                 }});
    return r;
  }();
  return registry;
}

std::string controller_names() {
  std::string names;
  for (const ControllerEntry& e : controller_registry()) {
    if (!names.empty()) names += ", ";
    names += e.name;
  }
  return names;
}

std::string trained_contact_schedule(const std::string& weights_dir) {
  std::string dir = weights_dir;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  const std::string path = dir + "/" + deployed_policy_name() + ".safetensors";
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  unsigned char len[8] = {};
  if (!in.read(reinterpret_cast<char*>(len), 8)) throw std::runtime_error(path + ": not a safetensors file (no header length)");
  std::uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | len[i];
  if (n == 0 || n > (std::uint64_t{1} << 26)) throw std::runtime_error(path + ": not a safetensors file (header length " + std::to_string(n) + ")");
  std::string header(static_cast<std::size_t>(n), '\0');
  if (!in.read(header.data(), static_cast<std::streamsize>(n))) throw std::runtime_error(path + ": truncated safetensors header");
  const nlohmann::json h = nlohmann::json::parse(header, nullptr, false);
  if (h.is_discarded() || !h.is_object()) throw std::runtime_error(path + ": the safetensors header is not a JSON object");
  const auto meta = h.find("__metadata__");
  if (meta == h.end() || !meta->is_object()) return "";
  const auto contact = meta->find("contact");
  return contact != meta->end() && contact->is_string() ? contact->get<std::string>() : "";
}

std::optional<fw::ContactMode> contact_schedule(const std::string& controller, const ControllerOptions& o) {
  if (controller == "stand") {
    if (o.contact) throw std::invalid_argument("--contact: controller 'stand' has no contact schedule (reference, policy and adaptive have one)");
    return std::nullopt;
  }
  if (controller != "policy" && controller != "adaptive") return o.contact.value_or(fw::ContactMode::Tanh);
  // The compiled-in fixed-point network was generated from the build's weights/; --float runs --weights.
  const std::string dir = o.float_inference ? resolve_weights_dir(o, deployed_policy_name()) : default_weights_dir();
  const std::string trained = dir.empty() ? std::string() : trained_contact_schedule(dir);
  if (trained.empty()) return o.contact.value_or(fw::ContactMode::Tanh);  // e.g. the untrained example
  fw::ContactMode mode = fw::ContactMode::Tanh;
  const std::string file = dir + "/" + deployed_policy_name() + ".safetensors";
  if (!fw::parse_contact_mode(trained.c_str(), &mode)) {
    throw std::invalid_argument(file + ": metadata contact '" + trained + "' is neither tanh nor binary");
  }
  if (o.contact && *o.contact != mode) {
    throw std::invalid_argument(std::string("--contact ") + fw::contact_mode_name(*o.contact) + ": the " + controller +
                                " controller's policy (" + file + ") was trained on the " + trained + " schedule; run it with --contact " +
                                trained + ", or a policy trained on " + fw::contact_mode_name(*o.contact) +
                                " (--float --weights DIR)");
  }
  return mode;
}

std::unique_ptr<SimController> make_controller(const std::string& name, const ControllerOptions& options) {
  for (const ControllerEntry& e : controller_registry()) {
    if (e.name == name) return e.make(options);
  }
  std::string why = "unknown controller '" + name + "' (known: " + controller_names() + ")";
  if (name == "reference" && !has_reference_controller()) {
    why += "; the reference controller was not built (firmware/core has no reference_controller.hpp yet)";
  }
  if ((name == "policy" || name == "adaptive") && !has_network_controllers()) {
    why += "; '" + name + "' needs the trained networks (quadfx::weights: weights/generated/quadfx/weights/policy.hpp "
           "and estimator.hpp, written by host_sim/train/regenerate-weights.sh)";
  }
  throw std::invalid_argument(why);
}

}  // namespace quadfx::sim
