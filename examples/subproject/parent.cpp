// The toy parent's program: quadfx's kernels and control loop used from another project.
#include <cstdio>

#include "quadfx/app/control_loop.hpp"
#include "quadfx/fw/reference_controller.hpp"
#include "quadfx/fw/robot.hpp"
#include "quadfx/kernels/qformat.hpp"

#ifndef PARENT_FLAG
#error "the parent's CMAKE_CXX_FLAGS were lost"
#endif

int main() {
  quadfx::fw::ReferenceController controller;
  quadfx::app::ControlLoop loop(controller, quadfx::fw::kGo1, nullptr, nullptr);
  quadfx::fw::Sensors s;
  s.q_rad = quadfx::fw::kGo1.default_q_rad;
  for (unsigned tick = 1; tick <= 20; ++tick) loop.run_period(s, quadfx::fw::Commands{}, tick);
  const bool ok = loop.mode() == quadfx::link::SafetyMode::Run;
  std::printf("parent-app: mode %s\n", quadfx::link::safety_mode_name(loop.mode()));
  return ok ? 0 : 1;
}
