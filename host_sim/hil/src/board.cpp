#include "quadfx/hil/board.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "quadfx/app/board_controller.hpp"
#include "quadfx/app/control_loop.hpp"
#include "quadfx/fw/robot.hpp"

namespace quadfx::hil {

namespace {

std::string errno_text(const std::string& what) { return what + ": " + std::strerror(errno); }

}  // namespace

void check_firmware_image(const std::string& path, const std::string& machine) {
  std::ifstream f(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const auto u8 = [&bytes](std::size_t i) { return static_cast<unsigned char>(bytes[i]); };
  if (!f.good() && !f.eof()) throw std::runtime_error("firmware '" + path + "': cannot be read");
  if (bytes.size() < 52 || bytes.compare(0, 4, "\x7f" "ELF") != 0)
    throw std::runtime_error("firmware '" + path + "' is not an ELF file");
  const unsigned machine_id = u8(18) | (u8(19) << 8);  // e_machine, little-endian
  if (u8(4) != 1 || u8(5) != 1 || machine_id != 40u)
    throw std::runtime_error("firmware '" + path + "' is not a 32-bit little-endian ARM ELF (e_machine " +
                             std::to_string(machine_id) + ", class " + std::to_string(u8(4)) + "): not a board image");
  const std::string tag = "quadfx-board=";
  const std::size_t at = bytes.find(tag);
  if (at == std::string::npos)
    throw std::runtime_error("firmware '" + path + "' records no board (no '" + tag +
                             "' in the image): rebuild it with the cross presets");
  const std::size_t end = bytes.find('\0', at);
  const std::string built_for = bytes.substr(at + tag.size(), end == std::string::npos ? std::string::npos : end - at - tag.size());
  if (built_for != machine)
    throw std::runtime_error("firmware '" + path + "' was built for " + built_for + ", not for --board " + machine +
                             " (the cortex-m4 preset builds mps2-an386 images, cortex-m7 mps2-an500)");
}

namespace {

class Fd {
 public:
  explicit Fd(int fd = -1) noexcept : fd_(fd) {}
  ~Fd() { reset(); }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  void reset(int fd = -1) noexcept {
    if (fd_ >= 0) ::close(fd_);
    fd_ = fd;
  }
  int get() const noexcept { return fd_; }

 private:
  int fd_;
};

class QemuBoard final : public Board {
 public:
  explicit QemuBoard(const QemuOptions& o) : options_(o) {
    struct stat st {};
    if (o.firmware_elf.empty() || ::stat(o.firmware_elf.c_str(), &st) != 0) {
      throw std::runtime_error("firmware ELF '" + o.firmware_elf +
                               "' not found (build the cross preset, e.g. cmake --build --preset cortex-m4, "
                               "or pass --firmware)");
    }
    check_firmware_image(o.firmware_elf, o.machine);
    // Listening socket on loopback, ephemeral port.
    listen_.reset(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (listen_.get() < 0) throw std::runtime_error(errno_text("socket"));
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;
    if (::bind(listen_.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0)
      throw std::runtime_error(errno_text("bind 127.0.0.1"));
    if (::listen(listen_.get(), 1) != 0) throw std::runtime_error(errno_text("listen"));
    socklen_t len = sizeof addr;
    ::getsockname(listen_.get(), reinterpret_cast<sockaddr*>(&addr), &len);
    const int port = ntohs(addr.sin_port);

    log_path_ = o.log_path;
    if (log_path_.empty()) {
      char tmpl[] = "/tmp/quadfx-hil-qemu-XXXXXX";
      const int fd = ::mkstemp(tmpl);
      if (fd < 0) throw std::runtime_error(errno_text("mkstemp"));
      ::close(fd);
      log_path_ = tmpl;
      remove_log_ = true;
    }
    std::vector<std::string> args = {o.qemu, "-M", o.machine, "-display", "none", "-monitor", "none",
                                      "-serial", "tcp:127.0.0.1:" + std::to_string(port) + ",nodelay",
                                      "-semihosting-config", "enable=on,target=native",
                                      "-kernel", o.firmware_elf};
    if (o.icount_shift >= 0) {
      args.push_back("-icount");
      args.push_back("shift=" + std::to_string(o.icount_shift));
    }
    command_line_.clear();
    for (const auto& a : args) command_line_ += (command_line_.empty() ? "" : " ") + a;
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);

    // fork + exec rather than posix_spawn: the child asks for SIGKILL when this process dies,
    // so an interrupted run never leaves an emulator behind.
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error(errno_text("fork"));
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(127);
      const int log_fd = ::open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int null_fd = ::open("/dev/null", O_RDONLY);
      if (log_fd < 0 || null_fd < 0) ::_exit(127);
      ::dup2(null_fd, 0);
      ::dup2(log_fd, 1);
      ::dup2(log_fd, 2);
      ::execvp(argv[0], argv.data());
      const char msg[] = "quadfx-hil: cannot execute qemu\n";
      (void)!::write(2, msg, sizeof msg - 1);
      ::_exit(127);
    }
    // QEMU connects to us.
    pollfd p{listen_.get(), POLLIN, 0};
    const auto t0 = std::chrono::steady_clock::now();
    for (;;) {
      const int r = ::poll(&p, 1, 200);
      if (r > 0) break;
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        const bool not_run = WIFEXITED(status) && WEXITSTATUS(status) == 127;
        throw std::runtime_error((not_run ? "cannot run '" + o.qemu + "'" : std::string("QEMU exited before connecting its UART")) +
                                 " (" + command_line_ + "):\n" + log());
      }
      if (std::chrono::steady_clock::now() - t0 > std::chrono::milliseconds(o.connect_timeout_ms))
        throw std::runtime_error("QEMU did not connect its UART within " +
                                 std::to_string(o.connect_timeout_ms) + " ms (" + command_line_ + ")");
    }
    conn_.reset(::accept4(listen_.get(), nullptr, nullptr, SOCK_CLOEXEC));
    if (conn_.get() < 0) throw std::runtime_error(errno_text("accept"));
    const int one = 1;
    ::setsockopt(conn_.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    if (o.wait_for_ready_byte) {
      std::uint8_t ready = 0xFF;
      if (receive(&ready, 1, o.connect_timeout_ms) != 1 || ready != 0x00)
        throw std::runtime_error("the board did not send its ready byte (0x00) within " +
                                 std::to_string(o.connect_timeout_ms) + " ms (" + command_line_ + "):\n" + log());
    }
  }

  ~QemuBoard() override {
    conn_.reset();
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      int status = 0;
      for (int i = 0; i < 50 && ::waitpid(pid_, &status, WNOHANG) == 0; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (::waitpid(pid_, &status, WNOHANG) == 0) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
      }
    }
    if (remove_log_) ::unlink(log_path_.c_str());
  }

  void send(const std::uint8_t* data, std::size_t size) override {
    while (size > 0) {
      const ssize_t n = ::send(conn_.get(), data, size, MSG_NOSIGNAL);
      if (n < 0) {
        if (errno == EINTR) continue;
        throw std::runtime_error(errno_text("board link send") + exit_text() + "; QEMU's output:\n" + log());
      }
      data += n;
      size -= static_cast<std::size_t>(n);
    }
  }

  std::size_t receive(std::uint8_t* out, std::size_t capacity, int timeout_ms) override {
    pollfd p{conn_.get(), POLLIN, 0};
    const int r = ::poll(&p, 1, timeout_ms);
    if (r == 0) return 0;
    if (r < 0) {
      if (errno == EINTR) return 0;
      throw std::runtime_error(errno_text("board link poll"));
    }
    const ssize_t n = ::recv(conn_.get(), out, capacity, 0);
    if (n == 0) throw std::runtime_error("the board closed its UART link (QEMU exited?)" + exit_text() + ":\n" + log());
    if (n < 0) throw std::runtime_error(errno_text("board link recv") + exit_text() + "; QEMU's output:\n" + log());
    return static_cast<std::size_t>(n);
  }

  int finish(int timeout_ms) override {
    if (pid_ <= 0) return -1;
    const auto t0 = std::chrono::steady_clock::now();
    int status = 0;
    while (::waitpid(pid_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() - t0 > std::chrono::milliseconds(timeout_ms)) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        pid_ = -1;
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  std::string log() const override {
    std::ifstream f(log_path_);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  }

  std::string name() const override { return options_.machine + " (QEMU, " + options_.firmware_elf + ")"; }

 private:
  /// ", QEMU exited with status N" once QEMU is gone (waits up to a second for it).
  std::string exit_text() {
    if (pid_ <= 0) return {};
    int status = 0;
    for (int i = 0; i < 50; ++i) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        if (WIFEXITED(status)) return ", QEMU exited with status " + std::to_string(WEXITSTATUS(status));
        if (WIFSIGNALED(status)) return ", QEMU killed by signal " + std::to_string(WTERMSIG(status));
        return ", QEMU ended";
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return {};
  }

  QemuOptions options_;
  Fd listen_, conn_;
  pid_t pid_ = -1;
  std::string log_path_;
  bool remove_log_ = false;
  std::string command_line_;
};

template <class C>
class HostBoard final : public Board {
 public:
  explicit HostBoard(const char* controller_name)
      : loop_(controller_, fw::kGo1, &HostBoard::tx, this), controller_name_(controller_name) {
    loop_.set_network_trace(&app::network_trace<C>, &controller_);
  }
  void send(const std::uint8_t* data, std::size_t size) override { loop_.receive(data, size); }
  std::size_t receive(std::uint8_t* out, std::size_t capacity, int) override {
    std::size_t n = 0;
    while (n < capacity && !out_.empty()) {
      out[n++] = out_.front();
      out_.pop_front();
    }
    return n;
  }
  int finish(int) override { return loop_.stop_requested() ? 0 : -1; }
  std::string log() const override { return {}; }
  std::string name() const override { return std::string("host (same loop, ") + controller_name_ + ")"; }

 private:
  static void tx(void* ctx, const std::uint8_t* d, std::size_t n) {
    auto* self = static_cast<HostBoard*>(ctx);
    self->out_.insert(self->out_.end(), d, d + n);
  }
  C controller_{};
  app::ControlLoop loop_;
  const char* controller_name_;
  std::deque<std::uint8_t> out_;
};

}  // namespace

std::unique_ptr<Board> make_qemu_board(const QemuOptions& options) {
  return std::make_unique<QemuBoard>(options);
}
bool have_adaptive_controller() noexcept { return true; }  // quadfx::weights is linked

std::unique_ptr<Board> make_host_board(const std::string& controller) {
  if (controller == "reference")
    return std::make_unique<HostBoard<app::ReferenceBoardController>>(app::kReferenceControllerName);
  if (controller == "adaptive")
    return std::make_unique<HostBoard<app::AdaptiveBoardController>>(app::kAdaptiveControllerName);
  throw std::invalid_argument("controller '" + controller + "' is not in this build (known: adaptive, reference)");
}

}  // namespace quadfx::hil
