// quadfx-gen-golden: writes the golden integer vectors of the kernels (golden_vectors.hpp).
//
// Inputs come from a fixed-seed splitmix64 generator; expected outputs come from an
// independent naive implementation written here (row-major weights, exact __int128
// requantisation, the LSTM cell written out again), NOT from dense.hpp / lstm.hpp. The
// activation tables are the definition of the table activations, so their golden outputs are
// the table functions' outputs (their accuracy against libm is tested separately).
// The same header is checked bit-exact on the host (tests/kernels) and in QEMU on the M4 and
// M7 builds (tests/target). Reproducible: no timestamps; `--check` compares with a file.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "quadfx/kernels/activations.hpp"
#include "quadfx/kernels/qformat.hpp"

namespace {

using quadfx::kern::Requant;

struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  std::int64_t range(std::int64_t lo, std::int64_t hi) {  // inclusive; in unsigned arithmetic, so
    // that a span of 2^63 or more (the bias bounds +-2^62) does not overflow
    const std::uint64_t span = static_cast<std::uint64_t>(hi) - static_cast<std::uint64_t>(lo) + 1u;
    return static_cast<std::int64_t>(static_cast<std::uint64_t>(lo) + next() % span);
  }
};

std::int16_t sat16_ref(__int128 v) {
  return static_cast<std::int16_t>(v > 32767 ? 32767 : (v < -32768 ? -32768 : v));
}

// Independent requantisation: sat16(floor((acc * m + 2^(T-1)) / 2^T)), T = 31 + s, in 128 bits.
std::int16_t requant_ref(std::int64_t acc, Requant r) {
  const int t = 31 + r.shift;
  __int128 v = static_cast<__int128>(acc) * r.multiplier + (static_cast<__int128>(1) << (t - 1));
  v >>= t;  // arithmetic shift = floor division
  return sat16_ref(v);
}

struct Emitter {
  std::ostringstream os;
  template <typename T>
  void array(const char* type, const std::string& name, const std::vector<T>& v) {
    os << "inline constexpr " << type << " " << name << "[" << v.size() << "] = {";
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i % 16 == 0) os << "\n    ";
      os << static_cast<long long>(v[i]) << (i + 1 < v.size() ? ", " : "");
    }
    os << "};\n";
  }
  void requants(const std::string& name, const std::vector<Requant>& v) {
    os << "inline constexpr quadfx::kern::Requant " << name << "[" << v.size() << "] = {";
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i % 4 == 0) os << "\n    ";
      os << "{" << v[i].multiplier << ", " << v[i].shift << "}" << (i + 1 < v.size() ? ", " : "");
    }
    os << "};\n";
  }
  void constant(const std::string& name, long long v) {
    os << "inline constexpr int " << name << " = " << v << ";\n";
  }
};

std::vector<std::int64_t> naive_acc(const std::vector<std::int64_t>& w, const std::vector<std::int64_t>& b,
                                    const std::int64_t* x, int in, int out) {
  std::vector<std::int64_t> acc(out);
  for (int o = 0; o < out; ++o) {
    std::int64_t a = b.empty() ? 0 : b[o];
    for (int i = 0; i < in; ++i) a += w[static_cast<std::size_t>(o) * in + i] * x[i];
    acc[o] = a;
  }
  return acc;
}

// Per-channel requant that maps the largest |acc| seen to about `target` (some saturate).
std::vector<Requant> choose_requant(const std::vector<std::vector<std::int64_t>>& accs, int out,
                                    double target, Rng& rng) {
  std::vector<Requant> rq(out);
  for (int o = 0; o < out; ++o) {
    double mx = 1.0;
    for (const auto& a : accs) mx = std::max(mx, std::fabs(static_cast<double>(a[o])));
    // vary the target per channel: 0.3x .. 1.3x
    const double t = target * (0.3 + 0.1 * static_cast<double>(rng.range(0, 10)));
    rq[o] = quadfx::kern::make_requant(t / mx);
  }
  return rq;
}

// bias_bits: random biases in +-2^bias_bits (20: int32 sized; 40 and 62 need the int64 bias).
void dense_case(Emitter& e, Rng& rng, const std::string& name, int in, int out, int wbits, int nvec,
                bool extreme = false, int bias_bits = 20) {
  const std::int64_t wmax = (1 << (wbits - 1)) - 1, wmin = -(1 << (wbits - 1));
  std::vector<std::int64_t> w(static_cast<std::size_t>(in) * out), b(out), x(static_cast<std::size_t>(nvec) * in);
  for (auto& v : w) v = extreme ? wmin : rng.range(wmin, wmax);
  for (auto& v : b) v = extreme ? 0 : rng.range(-(std::int64_t{1} << bias_bits), std::int64_t{1} << bias_bits);
  for (auto& v : x) v = extreme ? -32768 : rng.range(-32768, 32767);
  if (bias_bits >= 62) {  // the contract's bounds: |bias| = 2^62 on the first two rows
    b[0] = std::int64_t{1} << 62;
    b[1] = -(std::int64_t{1} << 62);
  }
  if (!extreme) {  // a few extremes inside the random data
    x[0] = -32768;
    x[1] = 32767;
    w[0] = wmin;
    w[1] = wmax;
  }
  std::vector<std::vector<std::int64_t>> accs;
  for (int k = 0; k < nvec; ++k) accs.push_back(naive_acc(w, b, &x[static_cast<std::size_t>(k) * in], in, out));
  std::vector<Requant> rq = choose_requant(accs, out, extreme ? 1e4 : 30000.0, rng);
  if (extreme) rq.assign(out, quadfx::kern::make_requant(1.0 / 1e9));
  std::vector<std::int64_t> y;
  for (int k = 0; k < nvec; ++k)
    for (int o = 0; o < out; ++o) y.push_back(requant_ref(accs[k][o], rq[o]));
  e.os << "\n// dense " << name << ": " << in << " -> " << out << ", int" << wbits << " weights, " << nvec
       << " input vectors" << (extreme ? " (all weights and inputs at the negative extreme)" : "")
       << (bias_bits > 20 ? ", biases up to 2^" + std::to_string(bias_bits) : std::string()) << "\n";
  e.os << "namespace " << name << " {\n";
  e.constant("kIn", in);
  e.constant("kOut", out);
  e.constant("kVectors", nvec);
  e.array(wbits == 8 ? "std::int8_t" : "std::int16_t", "w", w);
  e.array("std::int64_t", "bias", b);
  e.requants("requant", rq);
  e.array("std::int16_t", "x", x);
  e.array("std::int16_t", "y", y);
  e.os << "}  // namespace " << name << "\n";
}

void requant_case(Emitter& e, Rng& rng) {
  std::vector<std::int64_t> acc, mult, shift, out;
  const std::int64_t specials[] = {0, 1, -1, 2, -2, 3, -3, INT32_MAX, INT32_MIN, 0x7fffffffffffll,
                                   -0x7fffffffffffll, INT64_MAX / 2, INT64_MIN / 2, INT64_MAX, INT64_MIN + 1};
  for (int t = 1; t <= 62; ++t) {
    for (int k = 0; k < 8; ++k) {
      Requant r{static_cast<std::int32_t>(rng.range(1ll << 30, (1ll << 31) - 1)), t - 31};
      std::int64_t a;
      if (k < 3) {
        a = specials[rng.range(0, 14)];
      } else {
        // magnitudes around the saturation edge for this shift
        const int bits = std::max(0, std::min(62, t - 16 + static_cast<int>(rng.range(0, 3))));
        a = static_cast<std::int64_t>(rng.next() >> (64 - bits - 1)) * (rng.range(0, 1) ? 1 : -1);
      }
      acc.push_back(a);
      mult.push_back(r.multiplier);
      shift.push_back(r.shift);
      out.push_back(requant_ref(a, r));
    }
  }
  // exact half-way points: acc * m = (2k + 1) * 2^(T-1) must round up (m = 2^30, T >= 31)
  for (int t = 31; t <= 61; ++t) {
    Requant r{1 << 30, t - 31};
    const std::int64_t a = (static_cast<std::int64_t>(rng.range(-100, 100)) * 2 + 1) * (std::int64_t{1} << (t - 31));
    acc.push_back(a);
    mult.push_back(r.multiplier);
    shift.push_back(r.shift);
    out.push_back(requant_ref(a, r));
  }
  e.os << "\n// requantize: (acc, multiplier, shift) -> out, every total shift 1..62, saturation edges\n";
  e.os << "namespace requant {\n";
  e.constant("kCount", static_cast<long long>(acc.size()));
  e.os << "inline constexpr std::int64_t acc[" << acc.size() << "] = {";
  for (std::size_t i = 0; i < acc.size(); ++i) {
    if (i % 6 == 0) e.os << "\n    ";
    if (acc[i] == INT64_MIN) e.os << "INT64_MIN"; else e.os << acc[i] << "ll";
    e.os << (i + 1 < acc.size() ? ", " : "");
  }
  e.os << "};\n";
  e.array("std::int32_t", "multiplier", mult);
  e.array("std::int32_t", "shift", shift);
  e.array("std::int16_t", "out", out);
  e.os << "}  // namespace requant\n";
}

void activation_case(Emitter& e, Rng& rng) {
  std::vector<std::int64_t> x;
  const std::int64_t specials[] = {-32768, -32767, -1, 0, 1, 32767, 32766, -4096, 4096, 64, -64, 63, -63, 65, -65};
  for (auto v : specials) x.push_back(v);
  for (int i = -32768; i < 32768; i += 97) x.push_back(i);
  while (x.size() < 1024) x.push_back(rng.range(-32768, 32767));
  using namespace quadfx::kern;
  std::vector<std::int64_t> th, sg, e12, e10, e15, e4, e0, rl;
  for (auto v : x) {
    const auto q = static_cast<q15_t>(v);
    th.push_back(tanh_q15(q));
    sg.push_back(sigmoid_q15(q));
    e12.push_back(elu_q<12>(q));
    e10.push_back(elu_q<10>(q));
    e15.push_back(elu_q<15>(q));
    e4.push_back(elu_q<4>(q));
    e0.push_back(elu_q<0>(q));
    rl.push_back(relu_q(q));
  }
  e.os << "\n// activations on 1024 inputs (grid, extremes, random)\nnamespace act {\n";
  e.constant("kCount", static_cast<long long>(x.size()));
  e.array("std::int16_t", "x", x);
  e.array("std::int16_t", "tanh_q15", th);
  e.array("std::int16_t", "sigmoid_q15", sg);
  e.array("std::int16_t", "elu_q12", e12);
  e.array("std::int16_t", "elu_q10", e10);
  e.array("std::int16_t", "elu_q15", e15);
  e.array("std::int16_t", "elu_q4", e4);
  e.array("std::int16_t", "elu_q0", e0);
  e.array("std::int16_t", "relu", rl);
  e.os << "}  // namespace act\n";
}

void lstm_case(Emitter& e, Rng& rng, const std::string& name, int in, int hid, int wbits, int steps) {
  using namespace quadfx::kern;
  const int g4 = 4 * hid;
  const std::int64_t wmax = (1 << (wbits - 1)) - 1, wmin = -(1 << (wbits - 1));
  std::vector<std::int64_t> wih(static_cast<std::size_t>(g4) * in), whh(static_cast<std::size_t>(g4) * hid), b(g4);
  for (auto& v : wih) v = rng.range(wmin, wmax);
  for (auto& v : whh) v = rng.range(wmin, wmax);
  for (auto& v : b) v = rng.range(-(1 << 18), 1 << 18);
  std::vector<std::int64_t> xs(static_cast<std::size_t>(steps) * in);
  for (auto& v : xs) v = rng.range(-12000, 12000);
  // requant to Q3.12 pre-activations: input part maps typical |acc| to ~2.5, recurrent to ~1.5
  const double wscale = static_cast<double>(wmax);
  const double rms_ih = std::sqrt(static_cast<double>(in)) * wscale / std::sqrt(3.0) * 12000 / std::sqrt(3.0);
  const double rms_hh = std::sqrt(static_cast<double>(hid)) * wscale / std::sqrt(3.0) * 16000;
  std::vector<Requant> rq_ih(g4), rq_hh(g4);
  for (int k = 0; k < g4; ++k) {
    rq_ih[k] = make_requant(4096.0 * (1.0 + 0.1 * static_cast<double>(rng.range(0, 10))) / rms_ih);
    rq_hh[k] = make_requant(4096.0 * (0.5 + 0.1 * static_cast<double>(rng.range(0, 10))) / rms_hh);
  }
  // naive LSTM, written out again
  std::vector<std::int64_t> h(hid, 0), c(hid, 0), hs, cs, gates;
  for (int t = 0; t < steps; ++t) {
    const std::int64_t* x = &xs[static_cast<std::size_t>(t) * in];
    const auto ax = naive_acc(wih, b, x, in, g4);
    const auto ah = naive_acc(whh, {}, h.data(), hid, g4);
    std::vector<std::int64_t> act(g4);
    for (int k = 0; k < g4; ++k) {
      const std::int64_t pre = std::max<std::int64_t>(-32768, std::min<std::int64_t>(32767,
          static_cast<std::int64_t>(requant_ref(ax[k], rq_ih[k])) + requant_ref(ah[k], rq_hh[k])));
      const int gate = k / hid;
      act[k] = gate == 2 ? tanh_q15(static_cast<q15_t>(pre)) : sigmoid_q15(static_cast<q15_t>(pre));
    }
    for (int j = 0; j < hid; ++j) {
      const std::int64_t ig = act[j], fg = act[hid + j], gg = act[2 * hid + j], og = act[3 * hid + j];
      const std::int64_t sum = 16 * fg * c[j] + ig * gg;
      const std::int64_t cn = sat16_ref((static_cast<__int128>(sum) + (1 << 18)) >> 19);
      const std::int64_t c2 = std::max<std::int64_t>(-32768, std::min<std::int64_t>(32767, 2 * cn));
      const std::int64_t th = tanh_q15(static_cast<q15_t>(c2));
      c[j] = cn;
      h[j] = (og * th + (1 << 14)) >> 15;
    }
    for (int j = 0; j < hid; ++j) hs.push_back(h[j]);
    for (int j = 0; j < hid; ++j) cs.push_back(c[j]);
    for (int k = 0; k < g4; ++k) gates.push_back(act[k]);
  }
  e.os << "\n// LSTM " << name << ": " << in << " -> " << hid << ", int" << wbits << " weights, " << steps
       << " steps from a zero state; h, c and the four gates after every step\n";
  e.os << "namespace " << name << " {\n";
  e.constant("kIn", in);
  e.constant("kHidden", hid);
  e.constant("kSteps", steps);
  const char* wt = wbits == 8 ? "std::int8_t" : "std::int16_t";
  e.array(wt, "w_ih", wih);
  e.array(wt, "w_hh", whh);
  e.array("std::int64_t", "bias", b);
  e.requants("requant_ih", rq_ih);
  e.requants("requant_hh", rq_hh);
  e.array("std::int16_t", "x", xs);
  e.array("std::int16_t", "h", hs);
  e.array("std::int16_t", "c", cs);
  e.array("std::int16_t", "gates", gates);
  e.os << "}  // namespace " << name << "\n";
}

std::string generate() {
  Emitter e;
  Rng rng{0x5EEDC0DEull};
  e.os << "// GENERATED by quadfx-gen-golden (tests/kernels/gen_golden.cpp). DO NOT EDIT.\n"
          "// Regenerate: quadfx-gen-golden -o tests/kernels/golden_vectors.hpp (seed 0x5EEDC0DE).\n"
          "// Expected outputs come from the generator's independent naive implementation.\n"
          "#pragma once\n\n#include <cstdint>\n\n#include \"quadfx/kernels/qformat.hpp\"\n\n"
          "namespace quadfx_golden {\n";
  requant_case(e, rng);
  activation_case(e, rng);
  dense_case(e, rng, "dense_i16_70x12", 70, 12, 16, 3);
  dense_case(e, rng, "dense_i8_70x12", 70, 12, 8, 3);
  dense_case(e, rng, "dense_i16_37x5", 37, 5, 16, 3);
  dense_case(e, rng, "dense_i8_37x5", 37, 5, 8, 3);
  dense_case(e, rng, "dense_i16_3x3", 3, 3, 16, 2);
  dense_case(e, rng, "dense_i8_3x3", 3, 3, 8, 2);
  dense_case(e, rng, "dense_i16_256x16", 256, 16, 16, 2);
  dense_case(e, rng, "dense_i8_256x16", 256, 16, 8, 2);
  dense_case(e, rng, "dense_i8_600x6", 600, 6, 8, 2);
  dense_case(e, rng, "dense_i8_extreme_600x4", 600, 4, 8, 1, true);
  dense_case(e, rng, "dense_i16_extreme_600x2", 600, 2, 16, 1, true);
  lstm_case(e, rng, "lstm_i16_45x16", 45, 16, 16, 5);
  lstm_case(e, rng, "lstm_i8_45x16", 45, 16, 8, 5);
  lstm_case(e, rng, "lstm_i16_7x5", 7, 5, 16, 6);
  dense_case(e, rng, "dense_i16_bias40_37x5", 37, 5, 16, 3, false, 40);
  dense_case(e, rng, "dense_i8_bias40_70x12", 70, 12, 8, 3, false, 40);
  dense_case(e, rng, "dense_i16_bias62_9x6", 9, 6, 16, 3, false, 62);
  e.os << "\n}  // namespace quadfx_golden\n";
  return e.os.str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Write the kernels' golden integer vectors (a C++ header) from a fixed seed."};
  std::string out = "golden_vectors.hpp";
  bool check = false;
  app.add_option("-o,--output", out, "header to write (or to compare with --check)");
  app.add_flag("--check", check, "do not write: exit 1 if the file differs from what would be generated");
  CLI11_PARSE(app, argc, argv);
  const std::string text = generate();
  if (check) {
    std::ifstream f(out, std::ios::binary);
    if (!f) {
      std::cerr << "quadfx-gen-golden: cannot read " << out << "\n";
      return 1;
    }
    std::ostringstream ss;
    ss << f.rdbuf();
    if (ss.str() != text) {
      std::cerr << "quadfx-gen-golden: " << out << " differs from the generator's output; regenerate it\n";
      return 1;
    }
    std::cout << out << " is up to date\n";
    return 0;
  }
  const std::string tmp = out + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f || !(f << text) || !f.flush()) {
      std::cerr << "quadfx-gen-golden: cannot write " << tmp << "\n";
      std::remove(tmp.c_str());
      return 1;
    }
  }
  if (std::rename(tmp.c_str(), out.c_str()) != 0) {
    std::cerr << "quadfx-gen-golden: cannot rename " << tmp << " to " << out << "\n";
    std::remove(tmp.c_str());
    return 1;
  }
  std::cout << "wrote " << out << " (" << text.size() << " bytes)\n";
  return 0;
}
