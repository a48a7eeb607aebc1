// Ground friction model: combine modes, patches of floor with their own coefficient.
//
// Bullet computes one coefficient per contact from the two touching materials. quadfx offers
// two rules (why both: docs/design.md, "Friction"):
//   average  : mu_eff = (mu_ground + mu_foot) / 2   (PhysX / Isaac Gym default; the paper)
//   multiply : mu_eff =  mu_ground * mu_foot        (Bullet default; with a foot of 1.0 the
//                                                    ground's mu is the Coulomb coefficient)
// The foot (every robot collider) is a material of kFootMaterialMu = 1.0.
//
// A FrictionField belongs to one World: the Bullet callbacks read it through the ground
// object's user pointer, so worlds with different modes and floors coexist in one process and
// step in parallel. Fixed capacity: no allocation, safe to copy.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace quadfx::sim {

enum class CombineMode : std::uint8_t { Average = 0, Multiply = 1 };

inline constexpr float kFootMaterialMu = 1.0f;

constexpr const char* to_string(CombineMode mode) noexcept {
  return mode == CombineMode::Average ? "average" : "multiply";
}

/// Parses "average" / "multiply"; returns false (and leaves out untouched) otherwise.
inline bool parse_combine_mode(std::string_view text, CombineMode& out) noexcept {
  if (text == "average") {
    out = CombineMode::Average;
    return true;
  }
  if (text == "multiply") {
    out = CombineMode::Multiply;
    return true;
  }
  return false;
}

/// The coefficient the contact solver uses for a ground of mu_ground touching a foot.
constexpr float combine_mu(CombineMode mode, float mu_ground,
                           float mu_foot = kFootMaterialMu) noexcept {
  return mode == CombineMode::Average ? 0.5f * (mu_ground + mu_foot) : mu_ground * mu_foot;
}

/// A region of floor x_min_m <= x < x_max_m (world frame) with its own ground coefficient.
struct FrictionPatch {
  float x_min_m = 0.0f;
  float x_max_m = 0.0f;
  float mu = 1.0f;
};

/// At time t_s the floor's base coefficient becomes mu (switching-floor experiments).
struct FrictionSwitch {
  double t_s = 0.0;
  float mu = 1.0f;
};

class FrictionField {
 public:
  static constexpr int kMaxPatches = 16;

  FrictionField() = default;
  FrictionField(float base_mu, CombineMode mode) noexcept : base_mu_(base_mu), mode_(mode) {}

  /// Adds a patch; later patches win where they overlap. False when full.
  bool add_patch(const FrictionPatch& patch) noexcept {
    if (num_patches_ >= kMaxPatches) return false;
    patches_[static_cast<std::size_t>(num_patches_++)] = patch;
    return true;
  }
  void clear_patches() noexcept { num_patches_ = 0; }

  void set_base_mu(float mu) noexcept { base_mu_ = mu; }
  void set_mode(CombineMode mode) noexcept { mode_ = mode; }
  float base_mu() const noexcept { return base_mu_; }
  CombineMode mode() const noexcept { return mode_; }
  int num_patches() const noexcept { return num_patches_; }
  const FrictionPatch& patch(int i) const noexcept { return patches_[static_cast<std::size_t>(i)]; }

  /// Ground material coefficient at world x.
  float ground_mu_at(float x_m) const noexcept {
    float mu = base_mu_;
    for (int i = 0; i < num_patches_; ++i) {
      const FrictionPatch& p = patches_[static_cast<std::size_t>(i)];
      if (x_m >= p.x_min_m && x_m < p.x_max_m) mu = p.mu;
    }
    return mu;
  }
  /// Effective (combined) coefficient at world x against a material of mu_other.
  float effective_mu_at(float x_m, float mu_other = kFootMaterialMu) const noexcept {
    return combine_mu(mode_, ground_mu_at(x_m), mu_other);
  }
  /// Effective coefficient of the base floor (outside every patch).
  float effective_base_mu(float mu_other = kFootMaterialMu) const noexcept {
    return combine_mu(mode_, base_mu_, mu_other);
  }

 private:
  float base_mu_ = 1.0f;
  CombineMode mode_ = CombineMode::Average;
  std::array<FrictionPatch, kMaxPatches> patches_{};
  int num_patches_ = 0;
};

}  // namespace quadfx::sim
