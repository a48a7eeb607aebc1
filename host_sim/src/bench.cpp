// quadfx-sim bench: physics steps per second and real-time factor of one robot walking.
#include <chrono>
#include <cstdio>
#include <ctime>
#include <exception>
#include <string>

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

// One episode of `periods` control periods through the board's loop with no clock read per
// period: the calling thread's CPU seconds for the whole closed loop (controller, physics,
// sensors, truth). A fall resets world and controller and counts.
double untimed_loop_cpu_s(const WorldConfig& wc, const RunConfig& cfg, const std::string& controller, long periods,
                          int& falls) {
  quadfx::sim::World world(wc);
  world.reset(cfg.reset);
  auto owned = quadfx::sim::make_controller(controller, cfg.controller_options);
  quadfx::sim::LoopBridge ctl(owned->get(), cfg.controller_options.robot);
  falls = 0;
  const double cpu0 = thread_cpu_s();
  run_periods(
      world, periods,
      [&](std::int64_t, const quadfx::fw::Sensors& sensors) -> const quadfx::fw::Actuation& {
        return ctl.step(sensors, cfg.commands);
      },
      [&](std::int64_t, const GroundTruth& truth) {
        if (truth.fallen) {
          ++falls;
          world.reset(cfg.reset);
          ctl.reset();
        }
        return true;
      });
  return thread_cpu_s() - cpu0;
}

}  // namespace

// Times one robot walking: the closed loop per core for the reference gait and the policy,
// then physics alone, controller alone, and variants of the physics settings that cost time.
int cmd_bench(CommonOptions& o, double seconds) {
  finish_common(o);
  const auto periods = static_cast<long>(seconds / static_cast<double>(o.cfg.world.dt_s));
  const double sim_s = static_cast<double>(periods) * static_cast<double>(o.cfg.world.dt_s);
  std::printf("quadfx-sim bench: gait %s, vx %.2f m/s, %.2f Hz, %.1f s simulated per line, dt %.4f s\n",
              quadfx::sim::gait_name(o.cfg.commands.gait), o.cfg.commands.vx_mps,
              static_cast<double>(o.cfg.commands.freq_hz), seconds, static_cast<double>(o.cfg.world.dt_s));
  // The headline: the whole closed loop on one core (this thread's CPU clock, read once per
  // episode), for the reference gait and for the policy, same commands.
  for (const char* name : {"reference", "policy"}) {
    int falls = 0;
    try {
      const double cpu_s = untimed_loop_cpu_s(o.cfg.world, o.cfg, name, periods, falls);
      std::printf("closed loop per core, %-9s : %6.0fx real time (%.0f control steps/s of CPU, %d falls)\n", name,
                  sim_s / cpu_s, static_cast<double>(periods) / cpu_s, falls);
    } catch (const std::exception& e) {
      std::printf("closed loop per core, %-9s : not available (%s)\n", name, e.what());
    }
  }
  std::printf("\nper-period timing, controller %s (each period's clocks read around World::apply+step):\n",
              o.cfg.controller.c_str());
  struct Variant {
    const char* name;
    int solver_iterations;
    bool joint_limits;
    int substeps;
    bool skip_idle_narrow_phase;
  };
  const quadfx::sim::WorldConfig& w0 = o.cfg.world;
  const Variant variants[] = {
      {"default (10 iterations, joint limits, 1 substep)", w0.solver_iterations, w0.joint_limits, w0.substeps, true},
      {"narrow phase of every pair (Bullet's default)", w0.solver_iterations, w0.joint_limits, w0.substeps, false},
      {"no joint-limit constraints", w0.solver_iterations, false, w0.substeps, true},
      {"5 solver iterations", 5, w0.joint_limits, w0.substeps, true},
      {"20 solver iterations", 20, w0.joint_limits, w0.substeps, true},
      {"no joint limits, 5 iterations", 5, false, w0.substeps, true},
      {"2 substeps (400 Hz physics)", w0.solver_iterations, w0.joint_limits, 2, true},
  };
  std::printf("%-48s %12s %11s %12s %11s %9s %8s %6s\n", "variant", "phys st/s", "phys RTF", "cpu st/s", "cpu RTF", "loop RTF",
              "ctrl us", "falls");
  for (const Variant& v : variants) {
    quadfx::sim::WorldConfig wc = o.cfg.world;
    wc.solver_iterations = v.solver_iterations;
    wc.joint_limits = v.joint_limits;
    wc.substeps = v.substeps;
    wc.skip_idle_narrow_phase = v.skip_idle_narrow_phase;
    quadfx::sim::World world(wc);
    world.reset(o.cfg.reset);
    auto owned = quadfx::sim::make_controller(o.cfg.controller, o.cfg.controller_options);
    quadfx::sim::LoopBridge ctl(owned->get(), o.cfg.controller_options.robot);  // the board's loop
    double t_phys = 0.0, t_ctl = 0.0, cpu_phys = 0.0;
    int falls = 0;
    using clock = std::chrono::steady_clock;
    clock::time_point b{};
    double cpu0 = 0.0;
    run_periods(
        world, periods,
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
    const double phys_steps = static_cast<double>(periods) * wc.substeps;
    std::printf("%-48s %12.0f %11.0f %12.0f %11.0f %9.0f %8.2f %6d\n", v.name, phys_steps / t_phys, sim_s / t_phys,
                phys_steps / cpu_phys, sim_s / cpu_phys, sim_s / (t_phys + t_ctl),
                1e6 * t_ctl / static_cast<double>(periods), falls);
  }
  std::printf("closed loop per core: the whole loop (the board's loop with the controller, World::apply+step) on this\n"
              "thread's CPU clock, which excludes the time other processes take the core. Per period: phys = wall clock\n"
              "of World::apply+step (Bullet step, PD every physics step, sensors, truth); cpu = the same on the thread's\n"
              "CPU clock (it includes about one clock read per period); loop = physics + controller, wall.\n");
  return 0;
}

}  // namespace quadfx::sim::tool
