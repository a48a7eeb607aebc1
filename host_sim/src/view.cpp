// `quadfx-sim view`: the viewer page with replays embedded, written to a file or served on
// 127.0.0.1 (replay.hpp).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "quadfx/sim/controllers.hpp"
#include "quadfx/sim/replay.hpp"
#include "quadfx/sim/run.hpp"

namespace quadfx::sim {

namespace {

constexpr const char* kReplayMarker = "<!--QUADFX_REPLAYS-->";

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(path + ": cannot be read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string base64(const std::string& bytes) {
  static const char* kDigits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const auto b = [&](std::size_t k) { return static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i + k])); };
    const std::uint32_t v = (b(0) << 16) | (b(1) << 8) | b(2);
    for (int s = 18; s >= 0; s -= 6) out.push_back(kDigits[(v >> s) & 63u]);
  }
  if (i < bytes.size()) {
    const std::uint32_t b0 = static_cast<unsigned char>(bytes[i]);
    const std::uint32_t b1 = i + 1 < bytes.size() ? static_cast<unsigned char>(bytes[i + 1]) : 0u;
    const std::uint32_t v = (b0 << 16) | (b1 << 8);
    out.push_back(kDigits[(v >> 18) & 63u]);
    out.push_back(kDigits[(v >> 12) & 63u]);
    out.push_back(i + 1 < bytes.size() ? kDigits[(v >> 6) & 63u] : '=');
    out.push_back('=');
  }
  return out;
}

std::string html_attribute(const std::string& text) {
  std::string out;
  for (char ch : text) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      default: out.push_back(ch);
    }
  }
  return out;
}

bool send_all(int fd, const std::string& data) {
  std::size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t n = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) {
      if (n < 0 && errno == EINTR) continue;
      return false;
    }
    sent += static_cast<std::size_t>(n);
  }
  return true;
}

// One HTTP/1.0 exchange: GET / (or /index.html) gets the page, anything else 404.
void serve_one(int fd, const std::string& page) {
  std::string request;
  char buf[4096];
  while (request.find("\r\n\r\n") == std::string::npos && request.size() < 65536) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    request.append(buf, static_cast<std::size_t>(n));
  }
  std::string path;
  if (request.rfind("GET ", 0) == 0) path = request.substr(4, request.find(' ', 4) - 4);
  path = path.substr(0, path.find('?'));
  if (path == "/" || path == "/index.html") {
    send_all(fd, "HTTP/1.0 200 OK\r\nContent-Type: text/html; charset=utf-8\r\nCache-Control: no-store\r\nContent-Length: " +
                     std::to_string(page.size()) + "\r\nConnection: close\r\n\r\n" + page);
  } else {
    const std::string body = "not found (the viewer is at /)\n";
    send_all(fd, "HTTP/1.0 404 Not Found\r\nContent-Type: text/plain\r\nContent-Length: " + std::to_string(body.size()) +
                     "\r\nConnection: close\r\n\r\n" + body);
  }
  ::close(fd);
}

int serve(const std::string& page, int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // loopback only
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd, 16) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    throw std::runtime_error("cannot listen on 127.0.0.1:" + std::to_string(port) + ": " + why);
  }
  socklen_t len = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  std::printf("quadfx-sim view: http://127.0.0.1:%u/ (loopback only; Ctrl-C stops)\n", ntohs(addr.sin_port));
  std::fflush(stdout);
  for (;;) {
    const int client = ::accept(fd, nullptr, nullptr);
    if (client < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw std::runtime_error("accept: " + why);
    }
    serve_one(client, page);
  }
}

}  // namespace

std::string viewer_page(const std::string& page, const std::vector<EmbeddedReplay>& replays) {
  const std::size_t at = page.find(kReplayMarker);
  if (at == std::string::npos || page.find(kReplayMarker, at + 1) != std::string::npos) {
    throw std::invalid_argument(std::string("the viewer page does not hold the marker ") + kReplayMarker + " exactly once");
  }
  std::string embedded;
  for (const EmbeddedReplay& r : replays) {
    embedded += "<script type=\"application/octet-stream\" class=\"quadfx-replay\" data-label=\"" + html_attribute(r.label) +
                "\" data-source=\"" + html_attribute(r.source) + "\">" + base64(r.bytes) + "</script>\n";
  }
  return page.substr(0, at) + embedded + page.substr(at + std::strlen(kReplayMarker));
}

int view_main(const ViewOptions& o) {
  if (o.runs.empty() || o.runs.size() > 4) throw std::invalid_argument("give 1 to 4 run folders (DIR with replay.qfxr)");
  if (!o.labels.empty() && o.labels.size() != o.runs.size()) {
    throw std::invalid_argument("--label: " + std::to_string(o.labels.size()) + " labels for " +
                                std::to_string(o.runs.size()) + " runs");
  }
  if (o.port < 0 || o.port > 65535) throw std::invalid_argument("--port " + std::to_string(o.port) + ": must be 0 .. 65535");
  std::vector<EmbeddedReplay> replays;
  for (std::size_t i = 0; i < o.runs.size(); ++i) {
    namespace fs = std::filesystem;
    const fs::path run(o.runs[i]);
    if (!fs::exists(run)) throw std::invalid_argument(run.string() + ": no such run folder or replay file");
    const fs::path file = fs::is_directory(run) ? run / kReplayFileName : run;
    if (!fs::is_regular_file(file)) {
      throw std::invalid_argument(file.string() + ": no replay (write one with quadfx-sim run --out DIR --replay)");
    }
    EmbeddedReplay r;
    r.source = file.string();
    r.bytes = read_file(r.source);
    fs::path name = fs::is_directory(run) ? fs::absolute(run).lexically_normal() : run.stem();
    if (name.filename().empty()) name = name.parent_path();
    r.label = o.labels.empty() ? name.filename().string() : o.labels[i];
    const std::string problem = check_replay_prefix(r.bytes);
    if (!problem.empty()) {
      std::fprintf(stderr, "quadfx-sim view: warning: %s: %s (the page shows this message)\n", r.source.c_str(),
                   problem.c_str());
    }
    replays.push_back(std::move(r));
  }
  const std::string tmpl_path = find_near_executable({"viewer/dist/viewer.html", "share/quadfx/viewer/viewer.html"});
  if (tmpl_path.empty()) {
    throw std::runtime_error("viewer/dist/viewer.html not found beside the executable or its parent folders "
                             "(build it with viewer/build.sh)");
  }
  const std::string page = viewer_page(read_file(tmpl_path), replays);
  if (!o.html_out.empty()) {
    write_file_atomic(o.html_out, page);
    std::printf("quadfx-sim view: wrote %s (%zu bytes, self-contained: open it in a browser)\n", o.html_out.c_str(),
                page.size());
    return 0;
  }
  return serve(page, o.port);
}

}  // namespace quadfx::sim
