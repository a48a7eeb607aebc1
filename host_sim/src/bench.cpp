// quadfx-sim bench: physics steps per second and real-time factor of one robot walking.
#include <chrono>
#include <cstdio>
#include <ctime>

#include "quadfx/sim/closed_loop.hpp"
#include "quadfx/sim/controllers.hpp"
#include "quadfx/sim/loop_bridge.hpp"
#include "sim_commands.hpp"

namespace quadfx::sim::tool {

namespace {

// CPU time of the calling thread, s: on a shared machine this is the figure for "one core".
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

// Times one robot walking: physics alone, controller alone, and variants of the physics
// settings that cost time.
int cmd_bench(CommonOptions& o, double seconds) {
  finish_common(o);
  struct Variant {
    const char* name;
    int solver_iterations;
    bool joint_limits;
    int substeps;
  };
  const Variant variants[] = {
      {"default (10 iterations, joint limits, 1 substep)", o.cfg.world.solver_iterations, o.cfg.world.joint_limits, o.cfg.world.substeps},
      {"no joint-limit constraints", o.cfg.world.solver_iterations, false, o.cfg.world.substeps},
      {"5 solver iterations", 5, o.cfg.world.joint_limits, o.cfg.world.substeps},
      {"20 solver iterations", 20, o.cfg.world.joint_limits, o.cfg.world.substeps},
      {"no joint limits, 5 iterations", 5, false, o.cfg.world.substeps},
      {"2 substeps (400 Hz physics)", o.cfg.world.solver_iterations, o.cfg.world.joint_limits, 2},
  };
  std::printf("quadfx-sim bench: controller %s, gait %s, vx %.2f m/s, %.1f s simulated per variant, dt %.4f s\n",
              o.cfg.controller.c_str(), quadfx::sim::gait_name(o.cfg.commands.gait), o.cfg.commands.vx_mps, seconds,
              o.cfg.world.dt_s);
  std::printf("%-48s %12s %11s %12s %11s %9s %8s %6s\n", "variant", "phys st/s", "phys RTF", "cpu st/s", "cpu RTF", "loop RTF",
              "ctrl us", "falls");
  for (const Variant& v : variants) {
    quadfx::sim::WorldConfig wc = o.cfg.world;
    wc.solver_iterations = v.solver_iterations;
    wc.joint_limits = v.joint_limits;
    wc.substeps = v.substeps;
    quadfx::sim::World world(wc);
    world.reset(o.cfg.reset);
    auto owned = quadfx::sim::make_controller(o.cfg.controller, o.cfg.controller_options);
    quadfx::sim::LoopBridge ctl(owned->get(), o.cfg.controller_options.robot);  // the board's loop
    const auto steps = static_cast<long>(seconds / static_cast<double>(wc.dt_s));
    double t_phys = 0.0, t_ctl = 0.0, cpu_phys = 0.0;
    int falls = 0;
    using clock = std::chrono::steady_clock;
    clock::time_point b{};
    double cpu0 = 0.0;
    run_periods(
        world, steps,
        [&](std::int64_t, const quadfx::fw::Sensors& sensors) -> const quadfx::fw::Actuation& {
          const auto a = clock::now();
          const quadfx::fw::Actuation& act = ctl.step(sensors, o.cfg.commands);
          b = clock::now();
          t_ctl += std::chrono::duration<double>(b - a).count();
          cpu0 = thread_cpu_s();
          return act;
        },
        [&](std::int64_t, const GroundTruth& truth) {  // after World::apply + step
          cpu_phys += thread_cpu_s() - cpu0;
          t_phys += std::chrono::duration<double>(clock::now() - b).count();
          if (truth.fallen) {
            ++falls;
            world.reset(o.cfg.reset);
            ctl.reset();
          }
          return true;
        });
    const double sim_s = static_cast<double>(steps) * static_cast<double>(wc.dt_s);
    const double phys_steps = static_cast<double>(steps) * wc.substeps;
    std::printf("%-48s %12.0f %11.0f %12.0f %11.0f %9.0f %8.2f %6d\n", v.name, phys_steps / t_phys, sim_s / t_phys,
                phys_steps / cpu_phys, sim_s / cpu_phys, sim_s / (t_phys + t_ctl),
                1e6 * t_ctl / static_cast<double>(steps), falls);
  }
  std::printf("phys: wall clock of World::apply+step (Bullet step, PD every physics step, sensors, truth); cpu: same on\n"
              "this thread's CPU clock (excludes time other processes take the core); loop: physics + controller, wall.\n");
  return 0;
}

}  // namespace quadfx::sim::tool
