// World::apply / step / sensors / truth allocate nothing once warmed up: neither through
// operator new nor through Bullet's allocator (btAlignedAlloc), with the reference controller
// walking and the metrics running.
#include <gtest/gtest.h>

#include <LinearMath/btAlignedAllocator.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "quadfx/sim/controllers.hpp"
#include "quadfx/sim/metrics.hpp"
#include "quadfx/sim/world.hpp"

namespace {
std::atomic<long> g_news{0};
std::atomic<long> g_bullet_allocs{0};

void* counting_bullet_alloc(size_t size) {
  ++g_bullet_allocs;
  return std::malloc(size);
}
void counting_bullet_free(void* p) { std::free(p); }

// Installed before main: Bullet's raw allocations all go through malloc/free either way.
const bool g_installed = [] {
  btAlignedAllocSetCustom(&counting_bullet_alloc, &counting_bullet_free);
  return true;
}();
}  // namespace

void* operator new(std::size_t size) {
  ++g_news;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace quadfx::sim {
namespace {

TEST(NoAllocation, SteppingAWalkingRobotAllocatesNothing) {
  ASSERT_TRUE(g_installed);
  WorldConfig cfg;
  cfg.randomisation.gyro_noise_rad_s = 0.01f;
  cfg.randomisation.latency_physics_steps = 2;
  cfg.patches.push_back({1.0f, 2.0f, 0.4f});
  const long news_build = g_news.load(), bullet_build = g_bullet_allocs.load();
  World world(cfg);
  // The counters see allocations at all (building a world makes plenty).
  ASSERT_GT(g_news.load(), news_build);
  ASSERT_GT(g_bullet_allocs.load(), bullet_build);
  const char* name = has_reference_controller() ? "reference" : "stand";
  auto owned = make_controller(name, ControllerOptions{});
  fw::Controller& ctl = owned->get();
  ctl.reset();
  MetricsAccumulator metrics;
  fw::Commands cmd;
  cmd.vx_mps = 0.5f;
  fw::Actuation act;
  auto step = [&] {
    ctl.step(world.sensors(), cmd, act);
    world.apply(act);
    world.step();
    metrics.add(make_sample(world.truth(), cmd, ctl.telemetry(), 0.005));
  };
  for (int k = 0; k < 400; ++k) step();  // warm-up: Bullet's arrays reach their sizes
  const long news0 = g_news.load(), bullet0 = g_bullet_allocs.load();
  for (int k = 0; k < 2000; ++k) step();
  EXPECT_EQ(g_news.load() - news0, 0) << "operator new during steps (" << name << ")";
  EXPECT_EQ(g_bullet_allocs.load() - bullet0, 0) << "btAlignedAlloc during steps";
  EXPECT_FALSE(world.truth().fallen);

  // Episodes end and restart all the time in training: reset() allocates nothing either.
  const long news1 = g_news.load(), bullet1 = g_bullet_allocs.load();
  for (int episode = 0; episode < 5; ++episode) {
    ResetOptions o;
    o.yaw_rad = 0.3f * static_cast<float>(episode);
    o.mu = 0.5f;
    world.reset(o);
    ctl.reset();
    metrics.reset();
    for (int k = 0; k < 300; ++k) step();
  }
  EXPECT_EQ(g_news.load() - news1, 0) << "operator new in reset/steps";
  EXPECT_EQ(g_bullet_allocs.load() - bullet1, 0) << "btAlignedAlloc in reset/steps";
}

}  // namespace
}  // namespace quadfx::sim
