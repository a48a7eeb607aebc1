// Writes the seed corpus of the frame-decoder fuzzer: one file per frame type, a stream of
// several frames, and a stream with garbage between frames. Usage: make_fuzz_corpus <dir>
#include <cstdio>
#include <string>
#include <vector>

#include "quadfx/link/protocol.hpp"

namespace ql = quadfx::link;

namespace {

bool write_file(const std::string& path, const std::vector<std::uint8_t>& data) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return false;
  const bool ok = std::fwrite(data.data(), 1, data.size(), f) == data.size();
  if (std::fclose(f) != 0 || !ok) return false;
  return std::rename(tmp.c_str(), path.c_str()) == 0;
}

template <typename Frame>
std::vector<std::uint8_t> wire(const Frame& frame, std::uint16_t seq) {
  std::vector<std::uint8_t> out(ql::kMaxWireSize);
  out.resize(ql::encode(frame, seq, out.data(), out.size()));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <output directory>\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  ql::SensorFrame s;
  s.tick = 12;
  s.sensors.q_rad[3] = 0.8f;
  s.commands.vx_mps = 1.0f;
  ql::ActuationFrame a;
  a.tick = 12;
  a.mode = ql::SafetyMode::Run;
  a.actuation.kp_nm_rad.fill(20.0f);
  ql::TelemetryFrame t;
  t.tick = 12;
  t.stages[0] = 1000;
  const ql::SyncFrame y{12};

  std::vector<std::pair<std::string, std::vector<std::uint8_t>>> files = {
      {"sensor.bin", wire(s, 1)},
      {"sync.bin", wire(y, 2)},
      {"actuation.bin", wire(a, 3)},
      {"telemetry.bin", wire(t, 4)},
  };
  std::vector<std::uint8_t> stream, noisy;
  for (const auto& f : files) stream.insert(stream.end(), f.second.begin(), f.second.end());
  for (const auto& f : files) {
    noisy.insert(noisy.end(), {0x13, 0x37, 0x05, 0xFF});
    noisy.insert(noisy.end(), f.second.begin(), f.second.end() - 3);
  }
  files.emplace_back("stream.bin", stream);
  files.emplace_back("noisy.bin", noisy);
  for (const auto& f : files) {
    if (!write_file(dir + "/" + f.first, f.second)) {
      std::fprintf(stderr, "make_fuzz_corpus: cannot write %s/%s\n", dir.c_str(), f.first.c_str());
      return 1;
    }
  }
  return 0;
}
