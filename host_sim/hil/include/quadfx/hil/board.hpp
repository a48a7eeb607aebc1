// The two boards host-in-the-loop can talk to, behind one byte-stream interface:
//
//   QemuBoard  qemu-system-arm running the firmware ELF (quadfx-fw); its UART0 is connected
//              to a TCP socket on 127.0.0.1 that this process listens on (an ephemeral port,
//              bound before QEMU starts, so no port can be stolen in between). QEMU's stdout
//              (the firmware's semihosting log) goes to a log file.
//   HostBoard  the same control loop (firmware/app) and controller type compiled for the
//              host, in process: the host-loop reference the board is compared with.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

namespace quadfx::hil {

class Board {
 public:
  virtual ~Board() = default;
  /// Sends bytes to the board's UART. Throws std::runtime_error when the board is gone.
  virtual void send(const std::uint8_t* data, std::size_t size) = 0;
  /// Up to `capacity` bytes from the board, waiting at most timeout_ms; 0 on timeout.
  /// Throws std::runtime_error when the board closed the link or died.
  virtual std::size_t receive(std::uint8_t* out, std::size_t capacity, int timeout_ms) = 0;
  /// Waits for the board to end after a stop frame; returns its exit status (-1: killed).
  virtual int finish(int timeout_ms) = 0;
  /// The board's own log (semihosting output), empty for the host board.
  virtual std::string log() const = 0;
  virtual std::string name() const = 0;
};

struct QemuOptions {
  std::string qemu = "qemu-system-arm";
  std::string machine = "mps2-an386";
  std::string firmware_elf;
  int icount_shift = 0;  // < 0: no -icount
  std::string log_path;  // QEMU stdout + stderr; empty: a temporary file
  int connect_timeout_ms = 20000;
  /// Wait for the board's ready byte (a lone 0x00, an empty frame to the link) before the
  /// first frame: for a board whose UART drops what arrives before the firmware enabled it
  /// (QEMU's netduinoplus2 USART).
  bool wait_for_ready_byte = false;
};

/// Throws std::runtime_error unless `path` is a 32-bit ARM ELF that records (in its
/// "quadfx-board=<board>" string, firmware/boards/common/common.cpp) the board `machine`.
void check_firmware_image(const std::string& path, const std::string& machine);

std::unique_ptr<Board> make_qemu_board(const QemuOptions& options);
/// controller: "adaptive" (the networks, when this build has them) or "reference".
std::unique_ptr<Board> make_host_board(const std::string& controller);
/// True when this build has networks for the adaptive controller.
bool have_adaptive_controller() noexcept;

}  // namespace quadfx::hil
