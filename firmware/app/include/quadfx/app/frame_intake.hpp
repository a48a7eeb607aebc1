// Frame intake: bytes from the link -> the newest valid-looking Sensor frame, handed to the
// next control period without a lock.
//
//   bytes -> FrameDecoder (COBS, CRC, version, sequence) -> Sensor frame
//         -> refused when its tick is not after the tick of the last frame a period used
//            (late: counted); otherwise published in the mailbox, replacing a frame no period
//            took yet (superseded: counted as late)
//         -> Sync frame: returned to the caller (lock-step: it runs the period)
//
// Contexts (firmware/app/README.md, "Contexts"): feed() and offer() run in ONE producer
// context (the UART receive interrupt, or the thread that reads the UART); take(),
// mark_used() and reset() in ONE consumer context (the period: a timer interrupt, a
// low-priority interrupt or the thread). Each may preempt the other at any instruction: the
// hand-over is a triple buffer (LatestMailbox) whose one shared word is swapped atomically, so
// a period sees a whole frame or none, never parts of two; neither side waits. Counters the
// producer writes are single words read as snapshots. No heap, no blocking.
#pragma once

#include <cstddef>
#include <cstdint>

#include "quadfx/app/shared_word.hpp"
#include "quadfx/fw/types.hpp"
#include "quadfx/link/protocol.hpp"

namespace quadfx::app {

/// A sensor frame as the intake keeps it: its content and the sender's sequence number.
struct PendingFrame {
  link::SensorFrame frame{};
  std::uint16_t seq = 0;
};

/// Single-producer single-consumer hand-over of the latest value (a triple buffer): the
/// producer fills back() and publish()es it; the consumer take()s the newest published one.
/// Three slots: the producer's, the consumer's, and the latest published, whose index (and a
/// "not yet taken" bit) is the one atomic word both sides exchange. Wait-free on both sides.
template <class T>
class LatestMailbox {
 public:
  /// Producer: the slot to fill; nobody else reads it until publish().
  T& back() noexcept { return slots_[back_]; }
  /// Producer: makes back() the latest value. Returns true when the value it replaces was
  /// never taken (superseded).
  bool publish() noexcept {
    const std::uint8_t prev = latest_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = prev & kIndex;
    return (prev & kFresh) != 0;
  }
  /// Consumer: the latest value published since the last take, or nullptr. The pointer is
  /// valid until the next take() or clear().
  const T* take() noexcept {
    if ((latest_.load(std::memory_order_acquire) & kFresh) == 0) return nullptr;
    const std::uint8_t prev = latest_.exchange(front_, std::memory_order_acq_rel);
    front_ = prev & kIndex;
    return &slots_[front_];
  }
  /// Consumer: drops a published value not yet taken.
  void clear() noexcept { (void)take(); }

 private:
  static constexpr std::uint8_t kIndex = 0x3u;
  static constexpr std::uint8_t kFresh = 0x4u;
  T slots_[3]{};
  SharedWord<std::uint8_t> latest_{1};
  std::uint8_t back_ = 0;   // producer's slot
  std::uint8_t front_ = 2;  // consumer's slot
};

class FrameIntake {
 public:
  enum class Fed : std::uint8_t { Done, Sync };

  /// Producer: decodes bytes from data[0 .. size) and consumes them up to and including the
  /// first Sync frame (then returns Sync with it in `sync`, data / size advanced past it) or
  /// to the end (Done). Sensor frames are published; other frame types are counted.
  Fed feed(const std::uint8_t*& data, std::size_t& size, link::SyncFrame& sync) noexcept;

  /// Producer: a sensor frame that did not come over the link (the in-process bridge): no
  /// tick check, the sequence number one more than the last frame's.
  void offer(const link::SensorFrame& frame) noexcept;

  /// Consumer: the newest frame published since the last take, or nullptr.
  const PendingFrame* take() noexcept { return mailbox_.take(); }
  /// Consumer: a period used a frame for `tick`; frames for this tick or older are late.
  void mark_used(std::uint32_t tick) noexcept {
    last_used_tick_.store(tick, std::memory_order_relaxed);
    have_used_.store(true, std::memory_order_release);
  }
  /// Consumer (with the producer quiet): decoder, mailbox, late check and counts reset. The
  /// sequence number of offer() goes on.
  void reset() noexcept;

  /// Sensor frames refused or superseded here (late), frames of a type the board never
  /// receives, counted by the producer.
  std::uint32_t late_frames() const noexcept { return late_frames_.load(std::memory_order_relaxed); }
  std::uint32_t type_errors() const noexcept { return type_errors_.load(std::memory_order_relaxed); }
  const link::FrameDecoder& decoder() const noexcept { return decoder_; }

 private:
  void on_sensor_frame(const link::FrameView& f) noexcept;
  void publish(std::uint16_t seq) noexcept;
  static void bump(SharedWord<std::uint32_t>& c) noexcept {
    c.store(c.load(std::memory_order_relaxed) + 1u, std::memory_order_relaxed);  // one writer
  }

  link::FrameDecoder decoder_{};
  LatestMailbox<PendingFrame> mailbox_{};
  SharedWord<std::uint32_t> last_used_tick_{0};
  SharedWord<bool> have_used_{false};
  SharedWord<std::uint32_t> late_frames_{0};
  SharedWord<std::uint32_t> type_errors_{0};
  std::uint16_t last_seq_ = 0;  // the last published frame's sequence number
};

}  // namespace quadfx::app
