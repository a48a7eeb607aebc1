#include "quadfx/app/frame_intake.hpp"

namespace quadfx::app {

FrameIntake::Fed FrameIntake::feed(const std::uint8_t*& data, std::size_t& size, link::SyncFrame& sync) noexcept {
  while (size > 0) {
    link::FrameDecoder::Result r;
    const std::size_t used = decoder_.feed(data, size, r);
    data += used;
    size -= used;
    if (r != link::FrameDecoder::Result::Frame) continue;
    const link::FrameView& f = decoder_.frame();
    if (f.type == link::FrameType::Sync) {
      link::decode_body(f.body, f.body_size, sync);
      return Fed::Sync;
    }
    if (f.type == link::FrameType::Sensor) {
      on_sensor_frame(f);
    } else {
      bump(type_errors_);  // a board-to-host frame sent to the board
    }
  }
  return Fed::Done;
}

void FrameIntake::on_sensor_frame(const link::FrameView& f) noexcept {
  link::SensorFrame& s = mailbox_.back().frame;
  link::decode_body(f.body, f.body_size, s);
  if (have_used_.load(std::memory_order_acquire) &&
      static_cast<std::int32_t>(s.tick - last_used_tick_.load(std::memory_order_relaxed)) <= 0) {
    bump(late_frames_);  // a period already ran with a newer frame
    return;
  }
  publish(f.seq);
}

void FrameIntake::offer(const link::SensorFrame& frame) noexcept {
  mailbox_.back().frame = frame;
  publish(static_cast<std::uint16_t>(last_seq_ + 1u));
}

void FrameIntake::publish(std::uint16_t seq) noexcept {
  mailbox_.back().seq = seq;
  last_seq_ = seq;
  if (mailbox_.publish()) bump(late_frames_);  // superseded before a period took it
}

void FrameIntake::reset() noexcept {
  decoder_.reset();
  mailbox_.clear();
  have_used_.store(false, std::memory_order_relaxed);
  last_used_tick_.store(0, std::memory_order_relaxed);
  late_frames_.store(0, std::memory_order_relaxed);
  type_errors_.store(0, std::memory_order_relaxed);
}

}  // namespace quadfx::app
