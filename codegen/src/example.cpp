#include "quadfx/codegen/example.hpp"

#include <cmath>
#include <filesystem>
#include <system_error>

#include "quadfx/codegen/error.hpp"
#include "quadfx/codegen/safetensors.hpp"
#include "quadfx/codegen/spec.hpp"

namespace quadfx::codegen {

std::uint64_t SeededRng::next() noexcept {
  std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

double SeededRng::uniform() noexcept { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }

double SeededRng::normal() noexcept {
  const double u1 = 1.0 - uniform();  // (0, 1]
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

namespace {

Tensor make(std::vector<std::int64_t> shape) {
  Tensor t;
  t.dtype = DType::F32;
  t.shape = std::move(shape);
  t.values.assign(static_cast<std::size_t>(t.numel()), 0.0);
  return t;
}

// PyTorch's default init for Linear and LSTM: U(-1/sqrt(fan), 1/sqrt(fan)).
void fill_uniform(Tensor& t, double bound, SeededRng& rng) {
  for (auto& v : t.values) v = rng.uniform(-bound, bound);
}

}  // namespace

void write_example(const ExampleOptions& o, const std::string& dir) {
  SeededRng rng(o.seed);
  std::map<std::string, Tensor> weights;
  std::map<std::string, Tensor> calib;
  ModelSpec spec;
  spec.name = o.name;
  spec.weights = o.name + ".safetensors";
  spec.calibration = o.name + ".calib.safetensors";
  spec.weight_bits = o.weight_bits;
  spec.headroom = 1.25;
  if (o.kind == "mlp") {
    if (o.sizes.size() < 2) throw Error("example '" + o.name + "': an mlp needs at least input and output sizes");
    for (int v : o.sizes)
      if (v <= 0) throw Error("example '" + o.name + "': mlp sizes must be positive");
    const int in = o.sizes.front();
    spec.comment = "seeded example policy (random weights, seed " + std::to_string(o.seed) + "), not a trained network";
    spec.input_size = in;
    // Observation statistics as a running-mean/std normaliser would export them.
    Tensor mean = make({in}), stdev = make({in});
    for (int i = 0; i < in; ++i) {
      mean.values[i] = 0.5 * rng.normal();
      stdev.values[i] = 0.2 + 1.8 * rng.uniform();
    }
    weights["obs_mean"] = mean;
    weights["obs_std"] = stdev;
    spec.input_mean.tensor = "obs_mean";
    spec.input_std.tensor = "obs_std";
    spec.input_clip = 5.0;
    spec.mlp_prefix = "actor";
    const auto hidden_activation = activation_from_name(o.activation);
    if (!hidden_activation)
      throw Error("example '" + o.name + "': unknown activation '" + o.activation + "' (elu, tanh, relu, sigmoid, none)");
    for (std::size_t l = 0; l + 1 < o.sizes.size(); ++l) {
      const int fi = o.sizes[l], fo = o.sizes[l + 1];
      const std::string base = "actor." + std::to_string(2 * l);
      Tensor w = make({fo, fi}), b = make({fo});
      fill_uniform(w, 1.0 / std::sqrt(static_cast<double>(fi)), rng);
      fill_uniform(b, 1.0 / std::sqrt(static_cast<double>(fi)), rng);
      weights[base + ".weight"] = w;
      weights[base + ".bias"] = b;
      const bool last = l + 2 == o.sizes.size();
      DenseSpec d;
      d.index = static_cast<int>(2 * l);
      d.weight = base + ".weight";
      d.bias = base + ".bias";
      d.activation = last ? Activation::None : *hidden_activation;
      spec.mlp.push_back(d);
    }
    spec.output_scale.values = {1.0};
    spec.output_offset.values = {0.0};
    Tensor x = make({o.calib_samples, in});
    for (int n = 0; n < o.calib_samples; ++n)
      for (int i = 0; i < in; ++i)
        x.values[static_cast<std::size_t>(n) * in + i] = mean.values[i] + stdev.values[i] * rng.normal();
    calib["inputs"] = x;
  } else if (o.kind == "lstm" || o.kind == "gru") {
    if (o.sizes.size() != 3)
      throw Error("example '" + o.name + "': an " + o.kind + " example takes sizes input,hidden,head_output (0: no head)");
    const int in = o.sizes[0], hidden = o.sizes[1], head = o.sizes[2];
    if (in <= 0 || hidden <= 0 || head < 0) throw Error("example '" + o.name + "': " + o.kind + " input and hidden sizes must be positive");
    if (o.layers < 1 || o.layers > 16) throw Error("example '" + o.name + "': layers must be in [1, 16]");
    spec.comment = "seeded example estimator (random weights, seed " + std::to_string(o.seed) + "), not a trained network";
    spec.input_size = in;
    const double k = 1.0 / std::sqrt(static_cast<double>(hidden));
    const int rows = (o.kind == "lstm" ? 4 : 3) * hidden;
    for (int layer = 0; layer < o.layers; ++layer) {  // nn.LSTM / nn.GRU(num_layers) names and init
      Tensor w_ih = make({rows, layer == 0 ? in : hidden}), w_hh = make({rows, hidden}), b_ih = make({rows}), b_hh = make({rows});
      fill_uniform(w_ih, k, rng);
      fill_uniform(w_hh, k, rng);
      fill_uniform(b_ih, k, rng);
      fill_uniform(b_hh, k, rng);
      const std::string sfx = "_l" + std::to_string(layer);
      weights[o.kind + ".weight_ih" + sfx] = w_ih;
      weights[o.kind + ".weight_hh" + sfx] = w_hh;
      weights[o.kind + ".bias_ih" + sfx] = b_ih;
      weights[o.kind + ".bias_hh" + sfx] = b_hh;
    }
    if (head > 0) {
      Tensor hw = make({head, hidden}), hb = make({head});
      fill_uniform(hw, k, rng);
      fill_uniform(hb, k, rng);
      weights["head.weight"] = hw;
      weights["head.bias"] = hb;
    }
    spec.input_mean.values = {0.0};
    spec.input_std.values = {1.0};
    spec.input_clip = 5.0;
    LstmSpec rec;
    rec.cell = o.kind == "lstm" ? Cell::Lstm : Cell::Gru;
    rec.prefix = o.kind;
    rec.hidden_size = hidden;
    rec.num_layers = o.layers;
    spec.lstm = rec;
    if (head > 0) {
      DenseSpec d;
      d.weight = "head.weight";
      d.bias = "head.bias";
      spec.mlp.push_back(d);
      // A friction-like output: mu = 0.5 + 0.5 * net.
      spec.output_scale.values = {0.5};
      spec.output_offset.values = {0.5};
    }
    // Sequences of smooth proprioceptive-like signals: per-feature sinusoids plus noise.
    Tensor x = make({o.calib_samples, o.calib_steps, in});
    for (int s = 0; s < o.calib_samples; ++s) {
      std::vector<double> amp(in), freq(in), phase(in);
      for (int i = 0; i < in; ++i) {
        amp[i] = 0.2 + 1.3 * rng.uniform();
        freq[i] = 0.5 + 3.0 * rng.uniform();
        phase[i] = 6.283185307179586 * rng.uniform();
      }
      for (int t = 0; t < o.calib_steps; ++t)
        for (int i = 0; i < in; ++i)
          x.values[(static_cast<std::size_t>(s) * o.calib_steps + t) * in + i] =
              amp[i] * std::sin(6.283185307179586 * freq[i] * 0.02 * t + phase[i]) + 0.05 * rng.normal();
    }
    calib["inputs"] = x;
  } else {
    throw Error("example '" + o.name + "': unknown kind '" + o.kind + "' (mlp, lstm, gru)");
  }
  const std::string d = dir.empty() ? std::string(".") : dir;
  std::error_code ec;
  std::filesystem::create_directories(d, ec);
  if (ec) fail(d, "cannot create folder: " + ec.message());
  const std::map<std::string, std::string> meta{{"generator", "quadfx-codegen example"}, {"seed", std::to_string(o.seed)}};
  write_safetensors(d + "/" + o.name + ".safetensors", weights, meta);
  write_safetensors(d + "/" + o.name + ".calib.safetensors", calib, meta);
  write_spec(d + "/" + o.name + ".spec.json", spec);
}

}  // namespace quadfx::codegen
