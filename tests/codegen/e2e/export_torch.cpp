// End-to-end exporter: builds networks in LibTorch, saves their state_dict through the project's
// safetensors writer with PyTorch names, plus a calibration set, model specs, and LibTorch's own
// outputs on the calibration set and on held-out inputs. CMake runs it at build time; codegen
// then generates C++ from the files and test_e2e.cpp compares that C++ with LibTorch.
//   MLP  70-512-256-128-12, ELU, nn.Sequential "actor.<i>" (specs e2e_mlp_i8, e2e_mlp_i16)
//   LSTM 45 -> 64, nn.LSTM with no prefix, output h       (specs e2e_lstm_i16, e2e_lstm_i8)
#include <torch/torch.h>

#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "quadfx/codegen/safetensors.hpp"

namespace qc = quadfx::codegen;
using nlohmann::json;

namespace {

qc::Tensor to_tensor(const torch::Tensor& t) {
  const auto c = t.detach().to(torch::kFloat32).contiguous();
  qc::Tensor out;
  out.dtype = qc::DType::F32;
  for (auto d : c.sizes()) out.shape.push_back(d);
  const float* p = c.data_ptr<float>();
  out.values.assign(p, p + c.numel());
  return out;
}

void write_spec(const std::string& path, const json& j) {
  std::string text = j.dump(2) + "\n";
  qc::write_file_atomic(path, text);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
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
    write_spec(dir + "/e2e_mlp_i" + std::to_string(bits) + ".spec.json",
               {{"name", "e2e_mlp_i" + std::to_string(bits)},
                {"weights", "e2e_mlp.safetensors"},
                {"calibration", "e2e_mlp.calib.safetensors"},
                {"input_size", 70},
                {"weight_bits", bits},
                {"input", {{"mean", mean}, {"std", stdev}}},
                {"mlp", {{"prefix", "actor"}, {"layers", layers}}},
                {"output", {{"scale", out_scale}}}});
  }

  // ---- LSTM 45 -> 64 ----
  torch::nn::LSTM lstm(torch::nn::LSTMOptions(45, 64));
  std::map<std::string, qc::Tensor> lstm_weights;
  for (const auto& p : lstm->named_parameters()) lstm_weights[p.key()] = to_tensor(p.value());
  // Sequences [S, T, I]; nn.LSTM takes [T, B, I].
  auto seqs = torch::randn({8, 40, 45}) * 0.8;
  auto held_seqs = torch::randn({4, 40, 45}) * 0.8;
  auto run = [&](const torch::Tensor& s) { return std::get<0>(lstm->forward(s.transpose(0, 1))).transpose(0, 1).contiguous(); };
  qc::write_safetensors(dir + "/e2e_lstm.safetensors", lstm_weights, {{"format", "pt"}});
  qc::write_safetensors(dir + "/e2e_lstm.calib.safetensors", {{"inputs", to_tensor(seqs)}});
  qc::write_safetensors(dir + "/e2e_lstm.torch.safetensors",
                        {{"calib_outputs", to_tensor(run(seqs))}, {"heldout_inputs", to_tensor(held_seqs)}, {"heldout_outputs", to_tensor(run(held_seqs))}});
  for (int bits : {8, 16}) {
    write_spec(dir + "/e2e_lstm_i" + std::to_string(bits) + ".spec.json",
               {{"name", "e2e_lstm_i" + std::to_string(bits)},
                {"weights", "e2e_lstm.safetensors"},
                {"calibration", "e2e_lstm.calib.safetensors"},
                {"input_size", 45},
                {"weight_bits", bits},
                {"lstm", {{"prefix", ""}, {"hidden_size", 64}}}});
  }
  std::printf("wrote e2e models to %s\n", dir.c_str());
  return 0;
}
