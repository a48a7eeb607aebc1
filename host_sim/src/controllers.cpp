// The simulator's controller registry. Add new controllers here (one entry each).
#include "quadfx/sim/controllers.hpp"

#include <stdexcept>

#include "quadfx/sim/stand_controller.hpp"

#if __has_include("quadfx/fw/reference_controller.hpp")
#include "quadfx/fw/reference_controller.hpp"
#define QUADFX_SIM_HAVE_REFERENCE 1
#else
#define QUADFX_SIM_HAVE_REFERENCE 0
#endif

namespace quadfx::sim {

bool has_reference_controller() noexcept { return QUADFX_SIM_HAVE_REFERENCE != 0; }

const std::vector<ControllerEntry>& controller_registry() {
  static const std::vector<ControllerEntry> registry = [] {
    std::vector<ControllerEntry> r;
#if QUADFX_SIM_HAVE_REFERENCE
    r.push_back({"reference", "model-based reference gait controller (firmware/core)",
                 [](const ControllerOptions& o) -> std::unique_ptr<SimController> {
                   return std::make_unique<RobotOwningController<fw::ReferenceController>>(o.robot);
                 }});
#endif
    r.push_back({"stand", "PD to the default pose (simulator test stand-in)",
                 [](const ControllerOptions& o) -> std::unique_ptr<SimController> {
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

std::unique_ptr<SimController> make_controller(const std::string& name, const ControllerOptions& options) {
  for (const ControllerEntry& e : controller_registry()) {
    if (e.name == name) return e.make(options);
  }
  std::string why = "unknown controller '" + name + "' (known: " + controller_names() + ")";
  if (name == "reference" && !has_reference_controller()) {
    why += "; the reference controller was not built (firmware/core has no reference_controller.hpp yet)";
  }
  throw std::invalid_argument(why);
}

}  // namespace quadfx::sim
