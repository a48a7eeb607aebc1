// End-to-end exporter: builds networks in LibTorch, saves their state_dict through the project's
// safetensors writer with PyTorch names, plus a calibration set, model specs, and LibTorch's own
// outputs on the calibration set and on held-out inputs. CMake runs it at build time; codegen
// then generates C++ from the files and test_e2e.cpp compares that C++ with LibTorch.
//   MLP  70-512-256-128-12, ELU, nn.Sequential "actor.<i>" (specs e2e_mlp_i8, e2e_mlp_i16)
//   LSTM 45 -> 64, nn.LSTM with no prefix, output h       (specs e2e_lstm_i16, e2e_lstm_i8)
//   LSTM 45 -> 64 -> 64, nn.LSTM(num_layers=2) "lstm", output h, saturation counter
//                                                           (specs e2e_lstm2_i16, e2e_lstm2_i8)
//   GRU 45 -> 64, nn.GRU with no prefix, output h         (specs e2e_gru_i16, e2e_gru_i8)
//   GRU 45 -> 64 -> 64, nn.GRU(num_layers=2) "gru"         (specs e2e_gru2_i16, e2e_gru2_i8)
//   LibTorch's GRU gates step by step on one sequence      (e2e_gru.gates, e2e_gru2.gates)
//   MLP 58-256-128-12 ELU, nn.Linear(bias=false) throughout (specs e2e_nobias_i16, e2e_nobias_i8)
//   the shipped policy (weights/policy.safetensors) cast to bfloat16 by LibTorch and saved as
//   BF16                                                   (specs e2e_policy_bf16_i16, _i8)
// Biases far larger than their rows' weights, int16 weights only (an int32 bias at the
// accumulator scale could not hold them; the int64 bias does):
//   2-layer LSTM 45 -> 64 -> 64 with forget-gate bias 1.0  (e2e_fgb_i16)
//   LSTM 45 -> 64 + head Linear(64, 4) with bias 0.3       (e2e_head_bias_i16)
//   MLP 3 -> tanh -> Linear(1, 1), w 0.1, b 0.25           (e2e_tanh_lin_i16)
//   MLP 8-16-3 tanh, output row 1: weights 1e-6, bias 0.5  (e2e_tiny_row_i16)
//   default-init nn.LSTM(45, 64, num_layers=2), the first seed whose layer 1 has a row with
//   |b_ih + b_hh| > 2 max |w_ih| (about 13 % of seeds)    (e2e_lstm2_default_i16)
#include <torch/torch.h>

#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "quadfx/codegen/safetensors.hpp"

namespace qc = quadfx::codegen;
using nlohmann::json;

namespace {

qc::Tensor to_tensor(const torch::Tensor& t, qc::DType dtype = qc::DType::F32) {
  const auto c = t.detach().to(torch::kFloat32).contiguous();  // exact for bfloat16 tensors
  qc::Tensor out;
  out.dtype = dtype;
  for (auto d : c.sizes()) out.shape.push_back(d);
  const float* p = c.data_ptr<float>();
  out.values.assign(p, p + c.numel());
  return out;
}

// A module's named parameters under `prefix`, PyTorch names.
template <typename Module>
void add_parameters(std::map<std::string, qc::Tensor>& weights, Module& m, const std::string& prefix) {
  for (const auto& p : m->named_parameters()) weights[prefix + p.key()] = to_tensor(p.value());
}

// DIR/<family>.safetensors (weights), .calib.safetensors (calibration inputs) and
// .torch.safetensors (LibTorch's `run` on them and on the held-out inputs).
template <typename Run>
void write_family_files(const std::string& dir, const std::string& family, const std::map<std::string, qc::Tensor>& weights,
                        const torch::Tensor& calib, const torch::Tensor& held, Run run) {
  qc::write_safetensors(dir + "/" + family + ".safetensors", weights, {{"format", "pt"}});
  qc::write_safetensors(dir + "/" + family + ".calib.safetensors", {{"inputs", to_tensor(calib)}});
  qc::write_safetensors(dir + "/" + family + ".torch.safetensors",
                        {{"calib_outputs", to_tensor(run(calib))}, {"heldout_inputs", to_tensor(held)}, {"heldout_outputs", to_tensor(run(held))}});
}

// LibTorch's recurrent output on sequences [S, T, I] (nn.LSTM / nn.GRU take [T, B, I]).
template <typename Rnn>
torch::Tensor run_sequences(Rnn& rnn, const torch::Tensor& s) {
  return std::get<0>(rnn->forward(s.transpose(0, 1))).transpose(0, 1).contiguous();
}

// A recurrent module's tensors (PyTorch names under `prefix`), the calibration sequences
// [S, T, I] and LibTorch's outputs on them and on held-out ones.
template <typename Rnn>
void export_recurrent(const std::string& dir, const std::string& family, Rnn& rnn, const std::string& prefix,
                      const torch::Tensor& seqs, const torch::Tensor& held_seqs) {
  std::map<std::string, qc::Tensor> weights;
  add_parameters(weights, rnn, prefix);
  write_family_files(dir, family, weights, seqs, held_seqs, [&](const torch::Tensor& s) { return run_sequences(rnn, s); });
}

void write_spec(const std::string& path, const json& j) {
  std::string text = j.dump(2) + "\n";
  qc::write_file_atomic(path, text);
}

// DIR/<family>_i<bits>.spec.json: model <family>_i<bits> on <family>.safetensors and
// <family>.calib.safetensors, with `fields` (the model's stages) besides.
void write_family_spec(const std::string& dir, const std::string& family, int bits, int input_size, json fields) {
  const std::string name = family + "_i" + std::to_string(bits);
  fields["name"] = name;
  fields["weights"] = family + ".safetensors";
  fields["calibration"] = family + ".calib.safetensors";
  fields["input_size"] = input_size;
  fields["weight_bits"] = bits;
  write_spec(dir + "/" + name + ".spec.json", fields);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s OUT_DIR SHIPPED_POLICY.safetensors\n", argv[0]);
    return 1;
  }
  const std::string dir = argv[1];
  torch::NoGradGuard no_grad;
  torch::manual_seed(20250);

  // ---- MLP 70-512-256-128-12 ELU ----
  torch::nn::Sequential actor(torch::nn::Linear(70, 512), torch::nn::ELU(), torch::nn::Linear(512, 256), torch::nn::ELU(),
                              torch::nn::Linear(256, 128), torch::nn::ELU(), torch::nn::Linear(128, 12));
  std::map<std::string, qc::Tensor> mlp_weights;
  for (const auto& p : actor->named_parameters()) mlp_weights["actor." + p.key()] = to_tensor(p.value());
  const double mean = 0.2, stdev = 1.5, out_scale = 0.25;
  const auto calib = torch::randn({256, 70}) * stdev + mean;
  const auto held = torch::randn({64, 70}) * stdev + mean;
  const auto calib_out = actor->forward((calib - mean) / stdev) * out_scale;
  const auto held_out = actor->forward((held - mean) / stdev) * out_scale;
  qc::write_safetensors(dir + "/e2e_mlp.safetensors", mlp_weights, {{"format", "pt"}});
  qc::write_safetensors(dir + "/e2e_mlp.calib.safetensors", {{"inputs", to_tensor(calib)}});
  qc::write_safetensors(dir + "/e2e_mlp.torch.safetensors",
                        {{"calib_outputs", to_tensor(calib_out)}, {"heldout_inputs", to_tensor(held)}, {"heldout_outputs", to_tensor(held_out)}});
  for (int bits : {8, 16}) {
    json layers = json::array();
    for (int i = 0; i < 4; ++i) layers.push_back({{"index", 2 * i}, {"activation", i < 3 ? "elu" : "none"}});
    write_family_spec(dir, "e2e_mlp", bits, 70,
                      {{"input", {{"mean", mean}, {"std", stdev}}},
                       {"mlp", {{"prefix", "actor"}, {"layers", layers}}},
                       {"output", {{"scale", out_scale}}}});
  }

  // ---- LSTM 45 -> 64 ----
  torch::nn::LSTM lstm(torch::nn::LSTMOptions(45, 64));
  // Sequences [S, T, I]; nn.LSTM takes [T, B, I].
  auto seqs = torch::randn({8, 40, 45}) * 0.8;
  auto held_seqs = torch::randn({4, 40, 45}) * 0.8;
  export_recurrent(dir, "e2e_lstm", lstm, "", seqs, held_seqs);
  for (int bits : {8, 16}) {
    write_family_spec(dir, "e2e_lstm", bits, 45, {{"lstm", {{"prefix", ""}, {"hidden_size", 64}}}});
  }
  // ---- stacked LSTM 45 -> 64 -> 64 ----
  torch::nn::LSTM lstm2(torch::nn::LSTMOptions(45, 64).num_layers(2));
  export_recurrent(dir, "e2e_lstm2", lstm2, "lstm.", seqs, held_seqs);
  for (int bits : {8, 16}) {
    write_family_spec(dir, "e2e_lstm2", bits, 45,
                      {{"count_saturations", true}, {"lstm", {{"prefix", "lstm"}, {"hidden_size", 64}, {"num_layers", 2}}}});
  }

  // ---- GRU 45 -> 64 ----
  torch::nn::GRU gru(torch::nn::GRUOptions(45, 64));
  export_recurrent(dir, "e2e_gru", gru, "", seqs, held_seqs);
  for (int bits : {8, 16}) {
    write_family_spec(dir, "e2e_gru", bits, 45, {{"count_saturations", true}, {"gru", {{"prefix", ""}, {"hidden_size", 64}}}});
  }

  // ---- stacked GRU 45 -> 64 -> 64 ----
  torch::nn::GRU gru2(torch::nn::GRUOptions(45, 64).num_layers(2));
  export_recurrent(dir, "e2e_gru2", gru2, "gru.", seqs, held_seqs);
  for (int bits : {8, 16}) {
    write_family_spec(dir, "e2e_gru2", bits, 45, {{"gru", {{"prefix", "gru"}, {"hidden_size", 64}, {"num_layers", 2}}}});
  }
  // Gate by gate on the first held-out sequence, from LibTorch's ops (r, z, n; n_pre = W_in x +
  // b_in + r (W_hn h + b_hn)), every layer on LibTorch's own previous h; plus nn.GRU's output.
  auto gate_trace = [&](torch::nn::GRU g, const std::string& file) {
    auto p = g->named_parameters();
    const auto x = held_seqs[0];  // [T, 45]
    const int layers = static_cast<int>(g->options.num_layers());
    std::map<std::string, std::vector<torch::Tensor>> rows;
    std::vector<torch::Tensor> h(static_cast<std::size_t>(layers), torch::zeros({64}));
    for (int t = 0; t < x.size(0); ++t) {
      torch::Tensor in = x[t];
      for (int k = 0; k < layers; ++k) {
        const std::string sfx = "_l" + std::to_string(k);
        const auto gx = (torch::matmul(p["weight_ih" + sfx], in) + p["bias_ih" + sfx]).chunk(3);
        const auto gh = (torch::matmul(p["weight_hh" + sfx], h[k]) + p["bias_hh" + sfx]).chunk(3);
        const auto r_pre = gx[0] + gh[0], z_pre = gx[1] + gh[1];
        const auto r = torch::sigmoid(r_pre), z = torch::sigmoid(z_pre);
        const auto n_pre = gx[2] + r * gh[2];
        const auto n = torch::tanh(n_pre);
        h[k] = (1 - z) * n + z * h[k];
        for (const auto& [name, v] : std::map<std::string, torch::Tensor>{
                 {"r", r}, {"z", z}, {"n", n}, {"r_pre", r_pre}, {"z_pre", z_pre}, {"n_pre", n_pre}, {"h", h[k]}})
          rows[name + sfx].push_back(v);
        in = h[k];
      }
    }
    std::map<std::string, qc::Tensor> out{{"inputs", to_tensor(x)}, {"output", to_tensor(std::get<0>(g->forward(x.unsqueeze(1))).squeeze(1))}};
    for (const auto& [name, v] : rows) out[name] = to_tensor(torch::stack(v));
    qc::write_safetensors(file, out);
  };
  gate_trace(gru, dir + "/e2e_gru.gates.safetensors");
  gate_trace(gru2, dir + "/e2e_gru2.gates.safetensors");

  // ---- MLP without biases 58-256-128-12 ----
  torch::nn::Sequential nobias(torch::nn::Linear(torch::nn::LinearOptions(58, 256).bias(false)), torch::nn::ELU(),
                               torch::nn::Linear(torch::nn::LinearOptions(256, 128).bias(false)), torch::nn::ELU(),
                               torch::nn::Linear(torch::nn::LinearOptions(128, 12).bias(false)));
  std::map<std::string, qc::Tensor> nobias_weights;
  for (const auto& p : nobias->named_parameters()) nobias_weights["actor." + p.key()] = to_tensor(p.value());
  const auto nb_calib = torch::randn({256, 58});
  const auto nb_held = torch::randn({64, 58});
  qc::write_safetensors(dir + "/e2e_nobias.safetensors", nobias_weights, {{"format", "pt"}});
  qc::write_safetensors(dir + "/e2e_nobias.calib.safetensors", {{"inputs", to_tensor(nb_calib)}});
  qc::write_safetensors(dir + "/e2e_nobias.torch.safetensors", {{"calib_outputs", to_tensor(nobias->forward(nb_calib))},
                                                               {"heldout_inputs", to_tensor(nb_held)},
                                                               {"heldout_outputs", to_tensor(nobias->forward(nb_held))}});
  for (int bits : {8, 16}) {
    json layers = json::array();
    for (int i = 0; i < 3; ++i) layers.push_back({{"index", 2 * i}, {"bias", nullptr}, {"activation", i < 2 ? "elu" : "none"}});
    write_family_spec(dir, "e2e_nobias", bits, 58, {{"mlp", {{"prefix", "actor"}, {"layers", layers}}}});
  }

  // ---- the shipped policy in bfloat16 ----
  const auto shipped = qc::read_safetensors(argv[2]);
  auto from = [&](const std::string& n) {
    const auto& t = shipped.get(n);
    std::vector<float> v(t.values.begin(), t.values.end());
    return torch::from_blob(v.data(), t.shape, torch::kFloat32).clone();
  };
  std::map<std::string, qc::Tensor> bf_weights;
  std::map<std::string, torch::Tensor> bf;  // the bfloat16 tensors, widened back to float32
  for (const auto& kv : shipped.tensors) {
    bf[kv.first] = from(kv.first).to(torch::kBFloat16).to(torch::kFloat32);
    bf_weights[kv.first] = to_tensor(bf[kv.first], qc::DType::BF16);
  }
  auto policy = [&](const torch::Tensor& raw) {
    auto x = ((raw - bf["obs_normalizer.mean"]) / bf["obs_normalizer.std"]).clamp(-5.0, 5.0);
    for (int i = 0; i < 4; ++i) {
      x = torch::nn::functional::linear(x, bf["actor." + std::to_string(2 * i) + ".weight"], bf["actor." + std::to_string(2 * i) + ".bias"]);
      if (i < 3) x = torch::elu(x);
    }
    return x;
  };
  const auto pol_calib = from("obs_normalizer.mean") + torch::randn({256, 58}) * from("obs_normalizer.std");
  const auto pol_held = from("obs_normalizer.mean") + torch::randn({64, 58}) * from("obs_normalizer.std");
  qc::write_safetensors(dir + "/e2e_policy_bf16.safetensors", bf_weights, {{"format", "pt"}});
  qc::write_safetensors(dir + "/e2e_policy_bf16.calib.safetensors", {{"inputs", to_tensor(pol_calib)}});
  qc::write_safetensors(dir + "/e2e_policy_bf16.torch.safetensors", {{"calib_outputs", to_tensor(policy(pol_calib))},
                                                                    {"heldout_inputs", to_tensor(pol_held)},
                                                                    {"heldout_outputs", to_tensor(policy(pol_held))}});
  for (int bits : {8, 16}) {
    json layers = json::array();
    for (int i = 0; i < 4; ++i) layers.push_back({{"index", 2 * i}, {"activation", i < 3 ? "elu" : "none"}});
    write_family_spec(dir, "e2e_policy_bf16", bits, 58,
                      {{"input", {{"mean", "obs_normalizer.mean"}, {"std", "obs_normalizer.std"}, {"clip", 5.0}}},
                       {"mlp", {{"prefix", "actor"}, {"layers", layers}}}});
  }

  // ---- biases an int32 at the accumulator scale could not hold (int16 weights) ----
  const json lstm2_fields = {{"lstm", {{"prefix", "lstm"}, {"hidden_size", 64}, {"num_layers", 2}}}};
  {  // 2-layer LSTM, forget-gate bias 1.0 (bias_ih rows H..2H of every layer)
    torch::nn::LSTM fgb(torch::nn::LSTMOptions(45, 64).num_layers(2));
    for (auto& p : fgb->named_parameters())
      if (p.key().rfind("bias_ih", 0) == 0) p.value().narrow(0, 64, 64).fill_(1.0);
    export_recurrent(dir, "e2e_fgb", fgb, "lstm.", seqs, held_seqs);
    write_family_spec(dir, "e2e_fgb", 16, 45, lstm2_fields);
  }
  {  // LSTM + head with output bias 0.3
    torch::nn::LSTM rnn(torch::nn::LSTMOptions(45, 64));
    torch::nn::Linear head(64, 4);
    head->bias.fill_(0.3);
    std::map<std::string, qc::Tensor> w;
    add_parameters(w, rnn, "lstm.");
    add_parameters(w, head, "head.");
    write_family_files(dir, "e2e_head_bias", w, seqs, held_seqs, [&](const torch::Tensor& s) { return head->forward(run_sequences(rnn, s)); });
    write_family_spec(dir, "e2e_head_bias", 16, 45,
                      {{"lstm", {{"prefix", "lstm"}, {"hidden_size", 64}}},
                       {"mlp", {{"layers", {{{"weight", "head.weight"}, {"bias", "head.bias"}, {"activation", "none"}}}}}}});
  }
  auto export_mlp = [&](const std::string& family, torch::nn::Sequential& net, int in, const char* hidden_act) {
    std::map<std::string, qc::Tensor> w;
    add_parameters(w, net, "actor.");
    write_family_files(dir, family, w, torch::randn({256, in}), torch::randn({64, in}), [&](const torch::Tensor& x) { return net->forward(x); });
    write_family_spec(dir, family, 16, in,
                      {{"mlp", {{"prefix", "actor"}, {"layers", {{{"index", 0}, {"activation", hidden_act}}, {{"index", 2}, {"activation", "none"}}}}}}});
  };
  {  // tanh -> Linear(1, 1), w 0.1, b 0.25
    torch::nn::Sequential net(torch::nn::Linear(3, 1), torch::nn::Tanh(), torch::nn::Linear(1, 1));
    auto* last = net[2]->as<torch::nn::Linear>();
    last->weight.fill_(0.1);
    last->bias.fill_(0.25);
    export_mlp("e2e_tanh_lin", net, 3, "tanh");
  }
  {  // a row of 1e-6 weights with a 0.5 bias
    torch::nn::Sequential net(torch::nn::Linear(8, 16), torch::nn::Tanh(), torch::nn::Linear(16, 3));
    auto* last = net[2]->as<torch::nn::Linear>();
    last->weight[1].fill_(1e-6);
    last->bias[1].fill_(0.5);
    export_mlp("e2e_tiny_row", net, 8, "tanh");
  }
  {  // default-init nn.LSTM(45, 64, num_layers=2) with a layer-1 row |b| > 2 max |w_ih|
    for (int seed = 1;; ++seed) {
      torch::manual_seed(seed);
      torch::nn::LSTM rnn(torch::nn::LSTMOptions(45, 64).num_layers(2));
      auto p = rnn->named_parameters();
      const auto b = (p["bias_ih_l1"] + p["bias_hh_l1"]).abs();
      const auto wmax = std::get<0>(p["weight_ih_l1"].abs().max(1));
      if ((b > 2.0 * wmax).any().item<bool>() || seed == 200) {
        std::printf("e2e_lstm2_default: seed %d, %lld rows of layer 1 with |b| > 2 max |w_ih|\n", seed,
                    static_cast<long long>((b > 2.0 * wmax).sum().item<std::int64_t>()));
        export_recurrent(dir, "e2e_lstm2_default", rnn, "lstm.", seqs, held_seqs);
        write_family_spec(dir, "e2e_lstm2_default", 16, 45, lstm2_fields);
        break;
      }
    }
  }
  std::printf("wrote e2e models to %s\n", dir.c_str());
  return 0;
}
