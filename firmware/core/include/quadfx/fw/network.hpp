// How the firmware controllers call a network, in either of two inference modes.
//
// A generated model (quadfx/weights/<name>.hpp, quadfx-codegen) is a type with
//   static constexpr int kInputSize, kOutputSize;
//   static void forward_float(const float* raw, float* out) noexcept;            // MLP
//   static void forward_float(const float* raw, State& s, float* out) noexcept;  // LSTM
// where forward_float normalises, quantises, runs the integer network and dequantises: that
// is the fixed-point path the board runs (InferenceMode::FixedPoint).
//
// InferenceMode::FloatReference runs the same network in floating point instead. The source
// of the float network is, in order of preference:
//   1. a FloatNetwork installed with set_float_reference() (the host simulator installs one
//      built on codegen's FloatModel from the same safetensors + spec), or
//   2. a static Model::forward_reference(raw, out) / (raw, state, out) if codegen emits one;
//   otherwise the controller stays on the fixed-point path and reports
//   float_reference_available() == false.
#pragma once

#include <cstdint>
#include <type_traits>
#include <utility>

namespace quadfx::fw {

enum class InferenceMode : std::uint8_t { FixedPoint = 0, FloatReference = 1 };

/// A float network supplied by the host (no ownership is taken; it must outlive the
/// controller). Recurrent networks keep their own state and clear it in reset_state().
class FloatNetwork {
 public:
  virtual void reset_state() noexcept = 0;
  virtual void forward(const float* raw, float* out) noexcept = 0;

 protected:
  FloatNetwork() = default;
  ~FloatNetwork() = default;
  FloatNetwork(const FloatNetwork&) = default;
  FloatNetwork& operator=(const FloatNetwork&) = default;
};

namespace detail {

template <class M, class = void>
struct HasState : std::false_type {};
template <class M>
struct HasState<M, std::void_t<typename M::State>> : std::true_type {};

template <class M, class = void>
struct HasStatelessReference : std::false_type {};
template <class M>
struct HasStatelessReference<M, std::void_t<decltype(M::forward_reference(
                                    std::declval<const float*>(), std::declval<float*>()))>>
    : std::true_type {};

template <class M, class = void>
struct HasStatefulReference : std::false_type {};
template <class M>
struct HasStatefulReference<
    M, std::void_t<decltype(M::forward_reference(std::declval<const float*>(),
                                                 std::declval<typename M::State&>(),
                                                 std::declval<float*>()))>> : std::true_type {};

struct NoState {
  void reset() noexcept {}
};

}  // namespace detail

/// One network with its (caller-owned, static) recurrent state and the mode switch.
template <class Model>
class NetworkRunner {
 public:
  static constexpr bool kRecurrent = detail::HasState<Model>::value;
  static constexpr int kInputSize = Model::kInputSize;
  static constexpr int kOutputSize = Model::kOutputSize;

  void set_float_reference(FloatNetwork* net) noexcept { float_net_ = net; }

  bool float_reference_available() const noexcept {
    if (float_net_ != nullptr) return true;
    if constexpr (kRecurrent) return detail::HasStatefulReference<Model>::value;
    return detail::HasStatelessReference<Model>::value;
  }

  /// Clears the recurrent state; selects the mode (falls back to fixed point when no float
  /// network is available). Returns the mode actually in use.
  InferenceMode reset(InferenceMode mode) noexcept {
    state_.reset();
    if (float_net_ != nullptr) float_net_->reset_state();
    mode_ = (mode == InferenceMode::FloatReference && float_reference_available())
                ? InferenceMode::FloatReference
                : InferenceMode::FixedPoint;
    return mode_;
  }

  InferenceMode mode() const noexcept { return mode_; }

  void forward(const float* raw, float* out) noexcept {
    if (mode_ == InferenceMode::FloatReference) {
      if (float_net_ != nullptr) {
        float_net_->forward(raw, out);
        return;
      }
      if constexpr (kRecurrent) {
        if constexpr (detail::HasStatefulReference<Model>::value) {
          Model::forward_reference(raw, state_, out);
          return;
        }
      } else {
        if constexpr (detail::HasStatelessReference<Model>::value) {
          Model::forward_reference(raw, out);
          return;
        }
      }
    }
    if constexpr (kRecurrent) {
      Model::forward_float(raw, state_, out);
    } else {
      Model::forward_float(raw, out);
    }
  }

 private:
  template <class M, bool R>
  struct StateOf {
    using type = detail::NoState;
  };
  template <class M>
  struct StateOf<M, true> {
    using type = typename M::State;
  };

  typename StateOf<Model, kRecurrent>::type state_{};
  FloatNetwork* float_net_ = nullptr;
  InferenceMode mode_ = InferenceMode::FixedPoint;
};

}  // namespace quadfx::fw
