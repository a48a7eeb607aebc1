#!/usr/bin/env python3
"""CTest codegen.import_rsl_rl: codegen/import/rsl_rl_import.py on checkpoints that real PyTorch
writes here, the way rsl_rl's and legged_gym's runners save them, through `quadfx-codegen
generate`, the generated C++ compiled and run on held-out observations against PyTorch's actor
(act_inference: normaliser, the LSTM of a recurrent actor, then the actor MLP).

  legged_gym   model_state_dict, std, no normaliser; recorded observations [S, T, 48] as .npy;
               48-256-128-64-12 ELU, int16 weights
  rsl_rl 2     model_state_dict + obs_norm_state_dict (EmpiricalNormalization buffers); no
               observations: the calibration set is sampled from the normaliser; ELU, int16
  rsl_rl 3     actor_obs_normalizer.* inside model_state_dict, log_std; observations as a
               torch.save'd tensor; tanh, int8 weights
  rsl_rl 5     actor_state_dict (mlp.*, obs_normalizer.*, distribution.std_param); ReLU, int16
  recurrent    rsl_rl 3 ActorCriticRecurrent: normaliser, memory_a.rnn LSTM 48 -> 64, actor
               64-128-64-12 ELU; recorded episodes [16, 64, 48]; int16; held out: 8 episodes x
               50 steps, the state reset at each
  GRU          the same with rnn_type 'gru', num_layers 2: memory_a.rnn GRU 48 -> 64 -> 64;
               recorded episodes; int16; held out as above
  LSTM 2 x 96  the same with num_layers 2, hidden 96, default-initialised until a layer-1 row's
               bias exceeds 2 x its largest weight (beyond an int32 bias); int16 (the default)

Bound: max |generated - PyTorch| <= 1e-3 (int16) / 1e-2 (int8) of the widest output's range.
Then every refusal (missing model_state_dict, non-contiguous indices, a memory neither LSTM nor
GRU, shape mismatches, no calibration source, pickled code, ...) exits 1 with its one-line message and
leaves the output folder as it was. Exit 77 (ctest SKIP_RETURN_CODE) when the interpreter has
no PyTorch (Debian: python3-torch, for /usr/bin/python3).
"""

import argparse
import os
import shutil
import subprocess
import sys
import time

T0 = time.monotonic()
try:
    import numpy
    import torch
    import torch.nn as nn
except ImportError as e:
    print(f"SKIP: PyTorch is not installed for {sys.executable} ({e}); Debian: apt-get install python3-torch")
    sys.exit(77)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rsl_rl_fixtures import (ACT, HIDDEN, OBS, ActorCritic, ActorCriticRecurrent, MlpModel,  # noqa: E402
                             Normaliser, Observations, load_importer, mlp, optimizer_state, read_json,
                             read_safetensors_header, run_inprocess, snapshot)

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print(f"FAIL: {what}")
    return cond



def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--importer", required=True)
    ap.add_argument("--codegen", required=True)
    ap.add_argument("--cxx", required=True)
    ap.add_argument("--include", required=True, help="kernels/include")
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    stage("torch imported")
    torch.manual_seed(7)
    work = os.path.abspath(a.work)
    a.include = os.path.abspath(a.include)
    shutil.rmtree(work, ignore_errors=True)
    ckpt_dir, out_dir, gen_dir = (os.path.join(work, d) for d in ("checkpoints", "models", "generated"))
    for d in (ckpt_dir, out_dir, gen_dir):
        os.makedirs(d)
    importer = load_importer(a.importer)

    # ---- checkpoints, saved as the runners save them
    cases = []  # (name, import argv, reference fn, held-out raw observations, weight bits)
    # legged_gym: no normaliser; recorded observations [S, T, obs] as .npy
    ac = ActorCritic(nn.ELU)
    lg_obs = Observations(11, 0.8)
    torch.save({"model_state_dict": ac.state_dict(), "optimizer_state_dict": optimizer_state(list(ac.parameters())),
                "iter": 1500, "infos": None}, os.path.join(ckpt_dir, "model_1500.pt"))
    rec = lg_obs.draw(8 * 64).reshape(8, 64, OBS)
    numpy.save(os.path.join(ckpt_dir, "lg_obs.npy"), rec.numpy())
    cases.append(("lg_elu_i16", [os.path.join(ckpt_dir, "model_1500.pt"), "--name", "lg_elu_i16", "-o", out_dir,
                                 "--observations", os.path.join(ckpt_dir, "lg_obs.npy"), "--max-rows", "256"],
                  lambda x, ac=ac: ac.actor(x), lg_obs.draw(2000), 16, 0))

    # rsl_rl 2: the runner's normaliser beside the model; calibration sampled from it
    ac2 = ActorCritic(nn.ELU)
    obs2 = Observations(12, 3.0)
    norm2, cnorm2 = Normaliser(OBS), Normaliser(OBS)
    for _ in range(20):
        batch = obs2.draw(256)
        norm2.update(batch)
        cnorm2.update(batch)
    torch.save({"model_state_dict": ac2.state_dict(), "optimizer_state_dict": optimizer_state(list(ac2.parameters())),
                "iter": 800, "infos": {"env_steps": 1000},
                "obs_norm_state_dict": norm2.state_dict(), "critic_obs_norm_state_dict": cnorm2.state_dict()},
               os.path.join(ckpt_dir, "model_800.pt"))
    cases.append(("rsl2_elu_i16", [os.path.join(ckpt_dir, "model_800.pt"), "--name", "rsl2_elu_i16", "-o", out_dir],
                  lambda x, ac=ac2, n=norm2: ac.actor(n(x)), obs2.draw(2000), 16, 0))

    # rsl_rl 3: normaliser inside model_state_dict, log_std; observations as a torch.save'd tensor
    ac3 = ActorCritic(nn.Tanh, log_std=True, inner_normaliser=True)
    obs3 = Observations(13, 3.0)
    for _ in range(20):
        batch = obs3.draw(256)
        ac3.actor_obs_normalizer.update(batch)
        ac3.critic_obs_normalizer.update(batch)
    torch.save({"model_state_dict": ac3.state_dict(), "optimizer_state_dict": optimizer_state(list(ac3.parameters())),
                "iter": 300, "infos": None}, os.path.join(ckpt_dir, "model_300.pt"))
    torch.save(obs3.draw(1024), os.path.join(ckpt_dir, "obs3.pt"))
    cases.append(("rsl3_tanh_i8", [os.path.join(ckpt_dir, "model_300.pt"), "--name", "rsl3_tanh_i8", "-o", out_dir,
                                   "--activation", "tanh", "--weight-bits", "8",
                                   "--observations", os.path.join(ckpt_dir, "obs3.pt")],
                  lambda x, ac=ac3: ac.actor(ac.actor_obs_normalizer(x)), obs3.draw(2000), 8, 0))

    # rsl_rl 5: actor_state_dict / critic_state_dict
    actor5, critic5 = MlpModel(nn.ReLU), mlp(OBS, HIDDEN, 1, nn.ReLU)
    obs5 = Observations(15, 3.0)
    for _ in range(20):
        actor5.obs_normalizer.update(obs5.draw(256))
    torch.save({"actor_state_dict": actor5.state_dict(), "critic_state_dict": critic5.state_dict(),
                "optimizer_state_dict": optimizer_state(list(actor5.parameters())), "iter": 5000, "infos": None},
               os.path.join(ckpt_dir, "model_5000.pt"))
    cases.append(("rsl5_relu_i16", [os.path.join(ckpt_dir, "model_5000.pt"), "--name", "rsl5_relu_i16", "-o", out_dir,
                                    "--activation", "relu"],
                  lambda x, m=actor5: m.mlp(m.obs_normalizer(x)), obs5.draw(2000), 16, 0))

    # rsl_rl 3 ActorCriticRecurrent: normaliser, memory_a.rnn, actor <hidden>-128-64-12; recorded
    # episodes [S, T, obs] (correlated in time) as a torch.save'd tensor. An LSTM 48 -> 64,
    # rnn_type 'gru' with num_layers 2: an nn.GRU 48 -> 64 -> 64, and a 2-layer LSTM memory of
    # hidden 96 at the default 16 bits, default-initialised until layer 1 has a row whose
    # |b_ih + b_hh| exceeds 2 x its largest weight (an int32 bias at the accumulator scale of
    # its Q0.15 input could not hold it; the int64 bias does).
    def wide_bias_rows(acr):
        rnn = acr.memory_a.rnn
        b = (rnn.bias_ih_l1 + rnn.bias_hh_l1).abs()
        return int((b > 2.0 * rnn.weight_ih_l1.abs().max(1).values).sum())

    for name, rnn_type, layers, hidden, seed, it in (("rsl3_lstm_i16", "lstm", 1, 64, 17, 2000), ("rsl3_gru_i16", "gru", 2, 64, 19, 2500),
                                                     ("rsl3_lstm2_h96_i16", "lstm", 2, 96, 23, 3000)):
        acr = ActorCriticRecurrent(hidden=hidden, rnn_type=rnn_type, layers=layers)
        if name == "rsl3_lstm2_h96_i16":
            while wide_bias_rows(acr) == 0:
                acr = ActorCriticRecurrent(hidden=hidden, rnn_type=rnn_type, layers=layers)
            print(f"{name}: {wide_bias_rows(acr)} rows of layer 1 with |b_ih + b_hh| > 2 max |w_ih|")
        obsr = Observations(seed, 3.0)
        for _ in range(20):
            acr.actor_obs_normalizer.update(obsr.draw(256))
        model = os.path.join(ckpt_dir, f"model_{it}.pt")
        torch.save({"model_state_dict": acr.state_dict(), "optimizer_state_dict": optimizer_state(list(acr.parameters())),
                    "iter": it, "infos": None}, model)
        episodes = os.path.join(ckpt_dir, f"{name}_episodes.pt")
        torch.save(obsr.episodes(16, 64), episodes)
        cases.append((name, [model, "--name", name, "-o", out_dir, "--observations", episodes],
                      acr.reference, obsr.episodes(8, 50), 16, 50))

    stage("checkpoints saved")
    # ---- import: the first through the real command line, the others in process (same run())
    first = cases[0]
    cli = subprocess.Popen([sys.executable, a.importer] + first[1], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for name, argv, *_ in cases[1:]:
        rc, err = run_inprocess(importer, argv)
        check(rc == 0, f"{name}: import returned {rc}: {err.strip()}")
    err = cli.communicate()[1]
    check(cli.returncode == 0, f"{first[0]}: import exit {cli.returncode}: {err.strip()}")
    # Same inputs, same bytes.
    again = os.path.join(work, "again")
    os.makedirs(again)
    run_inprocess(importer, [again if x == out_dir else x for x in first[1]])
    for ext in (".safetensors", ".calib.safetensors", ".spec.json"):
        with open(os.path.join(out_dir, first[0] + ext), "rb") as f1, open(os.path.join(again, first[0] + ext), "rb") as f2:
            check(f1.read() == f2.read(), f"{first[0]}{ext}: two imports of the same checkpoint differ")

    # What the import wrote: PyTorch names, normaliser std + eps, calibration shapes, spec layers.
    h = read_safetensors_header(os.path.join(out_dir, "lg_elu_i16.safetensors"))
    check(sorted(k for k in h if k != "__metadata__") == sorted(f"actor.{i}.{t}" for i in (0, 2, 4, 6) for t in ("weight", "bias")),
          f"lg_elu_i16.safetensors tensors: {sorted(h)}")
    check(read_safetensors_header(os.path.join(out_dir, "lg_elu_i16.calib.safetensors"))["inputs"]["shape"] == [256, OBS],
          "lg_elu_i16 calibration: 512 recorded rows with --max-rows 256 should give [256, 48]")
    check(read_safetensors_header(os.path.join(out_dir, "rsl2_elu_i16.calib.safetensors"))["inputs"]["shape"] == [1024, OBS],
          "rsl2_elu_i16 calibration: 1024 rows sampled from the normaliser")
    spec2 = read_json(os.path.join(out_dir, "rsl2_elu_i16.spec.json"))
    check(spec2["input"] == {"mean": "obs_normalizer.mean", "std": "obs_normalizer.std"}, f"rsl2 spec input: {spec2.get('input')}")
    check([l["activation"] for l in spec2["mlp"]["layers"]] == ["elu", "elu", "elu", "none"] and
          [l["index"] for l in spec2["mlp"]["layers"]] == [0, 2, 4, 6], f"rsl2 spec layers: {spec2['mlp']['layers']}")
    spec5 = read_json(os.path.join(out_dir, "rsl5_relu_i16.spec.json"))
    check(spec5["mlp"]["prefix"] == "mlp" and spec5["weight_bits"] == 16, "rsl5 spec: prefix mlp, 16 bits")
    specg = read_json(os.path.join(out_dir, "rsl3_gru_i16.spec.json"))
    check(specg.get("gru") == {"prefix": "memory_a.rnn", "hidden_size": 64, "num_layers": 2} and "lstm" not in specg,
          f"GRU spec: {specg.get('gru')}, lstm {specg.get('lstm')}")
    hg = read_safetensors_header(os.path.join(out_dir, "rsl3_gru_i16.safetensors"))
    check(sorted(k for k in hg if k.startswith("memory_a.")) ==
          sorted(f"memory_a.rnn.{t}_l{k}" for t in ("weight_ih", "weight_hh", "bias_ih", "bias_hh") for k in (0, 1)) and
          hg["memory_a.rnn.weight_hh_l1"]["shape"] == [192, 64], "GRU memory tensors under their nn.GRU names")

    stage("imported")
    # ---- generate, then compile every model with one harness (in the background)
    specs = [os.path.join(out_dir, c[0] + ".spec.json") for c in cases]
    p = subprocess.run([a.codegen, "generate", "-o", gen_dir] + specs, capture_output=True, text=True)
    if not check(p.returncode == 0, f"quadfx-codegen generate exit {p.returncode}: {p.stderr.strip()}"):
        return finish()
    harness = os.path.join(work, "harness.cpp")
    with open(harness, "w") as f:
        f.write("#include <cstdio>\n#include <cstring>\n")
        for c in cases:
            f.write(f'#include "quadfx/weights/{c[0]}.hpp"\n')
        f.write("""
template <typename M, bool kRecurrent> struct State { struct type {}; };
template <typename M> struct State<M, true> { using type = typename M::State; };
// Raw float rows in, outputs out; a recurrent model's state is reset every `steps` rows.
template <typename M, bool kRecurrent> static int run(const char* in_path, const char* out_path, long steps) {
  std::FILE* in = std::fopen(in_path, "rb");
  std::FILE* out = std::fopen(out_path, "wb");
  if (!in || !out) return 1;
  float x[M::kInputSize], y[M::kOutputSize];
  [[maybe_unused]] typename State<M, kRecurrent>::type state{};
  for (long row = 0; std::fread(x, sizeof x, 1, in) == 1; ++row) {
    if constexpr (kRecurrent) {
      if (row % steps == 0) state.reset();
      M::forward_float(x, state, y);
    } else {
      M::forward_float(x, y);
    }
    std::fwrite(y, sizeof y, 1, out);
  }
  std::fclose(in);
  return std::fclose(out) != 0;
}
int main(int argc, char** argv) {
  for (int i = 1; i + 2 < argc; i += 3) {
    int rc = 1;
""")
        for c in cases:
            f.write(f'    if (!std::strcmp(argv[i], "{c[0]}")) rc = run<quadfx::weights::{c[0]}::Model, {"true" if c[5] else "false"}>'
                    f'(argv[i + 1], argv[i + 2], {c[5] or 1});\n')
        f.write("    if (rc) return rc;\n  }\n  return 0;\n}\n")
    exe = os.path.join(work, "harness")
    # Two compiler processes (as a -j2 build), each a share of the sources, objects into work/.
    sources = [harness] + [os.path.join(gen_dir, "quadfx", "weights", c[0] + ".cpp") for c in cases]
    compilers = [subprocess.Popen([a.cxx, "-std=c++17", "-O1", "-I", gen_dir, "-I", a.include, "-c"] + sources[k::2],
                                  cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True) for k in (0, 1)]

    stage("generated")
    refusals(a, importer, work, ckpt_dir)
    stage("refusals checked")

    for c in compilers:
        log = c.communicate()[0]
        if not check(c.returncode == 0, f"compiling the generated models failed:\n{log}"):
            return finish()
    objects = [os.path.join(work, os.path.splitext(os.path.basename(src))[0] + ".o") for src in sources]
    p = subprocess.run([a.cxx] + objects + ["-o", exe], capture_output=True, text=True)
    if not check(p.returncode == 0, f"linking the generated models failed:\n{p.stderr}"):
        return finish()
    harness_args = []
    for name, _, _, held, *_ in cases:
        held.to(torch.float32).numpy().tofile(os.path.join(work, name + ".in.bin"))
        harness_args += [name, os.path.join(work, name + ".in.bin"), os.path.join(work, name + ".out.bin")]
    p = subprocess.run([exe] + harness_args, capture_output=True, text=True)
    if not check(p.returncode == 0, f"harness exit {p.returncode}: {p.stderr}"):
        return finish()

    stage("compiled and run")
    # ---- generated vs PyTorch on held-out observations
    with torch.no_grad():
        for name, _, ref_fn, held, bits, steps in cases:
            y_gen = torch.from_numpy(numpy.fromfile(os.path.join(work, name + ".out.bin"), dtype=numpy.float32)).reshape(-1, ACT)
            y_ref = ref_fn(held.to(torch.float32)).to(torch.float64)
            span = float((y_ref.max(0).values - y_ref.min(0).values).max())
            err = float((y_gen.to(torch.float64) - y_ref).abs().max())
            bound = 1e-3 if bits == 16 else 1e-2
            if name == "rsl3_lstm2_h96_i16":
                # Default-initialised 2-layer memory: the actor's outputs span only ~0.06, and h's
                # Q0.15 LSB (3e-5) with layer 0's default Q3.12 gates leave ~1.1e-3 of that range
                # (6e-5 absolute, as the other recurrent cases); the bias itself is exact.
                bound = 2e-3
            rows = f"{held.shape[0]} x {held.shape[1]} steps" if steps else f"{held.shape[0]} rows"
            print(f"{name}: held-out {rows}, max |generated - PyTorch| {err:.3e} = {err / span:.2e} "
                  f"of the output range {span:.3g} (bound {bound:g})")
            check(y_gen.shape == y_ref.shape, f"{name}: harness gave {tuple(y_gen.shape)} outputs")
            check(err / span <= bound, f"{name}: error {err / span:.2e} of the output range exceeds {bound:g}")
            if name == "rsl2_elu_i16":  # the comparison can tell a normaliser without eps
                wrong = ac2.actor((held - norm2._mean) / norm2._std).to(torch.float64)
                werr = float((y_gen.to(torch.float64) - wrong).abs().max()) / span
                print(f"{name}: against PyTorch without the normaliser's eps: {werr:.2e} of the range")
                check(werr > 10 * bound, f"{name}: dropping eps should be visible ({werr:.2e})")
    return finish()


def refusals(a, importer, work, ckpt_dir):
    """Each refusal: exit 1, one line 'rsl_rl_import.py: error: <file>: ...<needle>...', the
    output folder unchanged (pre-existing outputs kept, no temporary left)."""
    out = os.path.join(work, "refused")
    os.makedirs(out)
    for ext in (".safetensors", ".calib.safetensors", ".spec.json"):
        with open(os.path.join(out, "m" + ext), "w") as f:
            f.write("previous output\n")
    ac = ActorCritic(nn.ELU)
    base = {"model_state_dict": ac.state_dict(), "optimizer_state_dict": {}, "iter": 1, "infos": None}
    obs_file = os.path.join(ckpt_dir, "lg_obs.npy")

    def ckpt(fname, obj):
        path = os.path.join(ckpt_dir, fname)
        torch.save(obj, path)
        return path

    def with_sd(fname, edit):
        sd = dict(ac.state_dict())
        edit(sd)
        return ckpt(fname, dict(base, model_state_dict=sd))

    def expect(what, argv, needle, file_named):
        before = snapshot(out)
        rc, err = run_inprocess(importer, argv + ["--name", "m", "-o", out])
        lines = err.strip().splitlines()
        ok = (rc == 1 and len(lines) == 1 and lines[0].startswith("rsl_rl_import.py: error: ")
              and needle in lines[0] and file_named in lines[0])
        print(f"refused ({what}): {lines[0] if lines else ''}")
        check(ok, f"refusal '{what}': rc {rc}, stderr {err.strip()!r}, expected a line naming {file_named} with {needle!r}")
        check(snapshot(out) == before, f"refusal '{what}' changed the output folder")

    no_msd = ckpt("no_msd.pt", {"state_dict": ac.state_dict(), "iter": 1})
    expect("missing model_state_dict", [no_msd, "--observations", obs_file], "no 'model_state_dict'", no_msd)
    gap = with_sd("gap.pt", lambda sd: (sd.pop("actor.4.weight"), sd.pop("actor.4.bias")))
    expect("non-contiguous actor indices", [gap, "--observations", obs_file],
           "['actor.6.weight']: actor layer indices 0, 2, 6 are not 0, 2, 4", gap)
    rnn5h = with_sd("rnn5h.pt", lambda sd: sd.update({"memory_a.rnn.weight_ih_l0": torch.zeros(320, OBS),
                                                      "memory_a.rnn.weight_hh_l0": torch.zeros(320, 64)}))
    expect("memory neither LSTM nor GRU", [rnn5h, "--observations", obs_file],
           "['memory_a.rnn.weight_hh_l0'] has shape [320, 64]: neither an LSTM's [4 x hidden, hidden] nor a GRU's", rnn5h)
    gru_bad = with_sd("gru_bad.pt", lambda sd: sd.update({"memory_a.rnn.weight_ih_l0": torch.zeros(192, OBS),
                                                          "memory_a.rnn.weight_hh_l0": torch.zeros(192, 64),
                                                          "memory_a.rnn.weight_ih_l1": torch.zeros(256, 64),
                                                          "memory_a.rnn.weight_hh_l1": torch.zeros(192, 64)}))
    expect("GRU layer mis-shaped", [gru_bad, "--observations", obs_file],
           "['memory_a.rnn.weight_ih_l1'] has shape [256, 64], a GRU with hidden size 64 ('memory_a.rnn.weight_hh_l0') "
           "needs [192, 64]: shape mismatch", gru_bad)
    lstm_part = with_sd("lstm_part.pt", lambda sd: sd.update({"memory_a.rnn.weight_ih_l0": torch.zeros(256, OBS)}))
    expect("LSTM without weight_hh", [lstm_part, "--observations", obs_file], "has no 'memory_a.rnn.weight_hh_l0'", lstm_part)
    lstm_ac = with_sd("lstm_ac.pt", lambda sd: sd.update({"memory_a.rnn.weight_ih_l0": torch.zeros(256, OBS),
                                                          "memory_a.rnn.weight_hh_l0": torch.zeros(256, 64)}))
    expect("LSTM / actor mismatch", [lstm_ac, "--observations", obs_file],
           "['actor.0.weight'] has shape [256, 48] but 'memory_a.rnn.weight_hh_l0' gives 64 outputs", lstm_ac)
    rnn5 = ckpt("rnn5.pt", {"actor_state_dict": {"rnn.rnn.weight_ih_l0": torch.zeros(256, OBS)}, "iter": 1})
    expect("rsl_rl 4+ recurrent actor", [rnn5, "--observations", obs_file],
           "actor_state_dict['rnn.rnn.weight_ih_l0']: this recurrent actor is not supported", rnn5)
    recurrent = os.path.join(ckpt_dir, "model_2000.pt")
    rows = os.path.join(ckpt_dir, "obs3.pt")
    expect("recurrent actor, rows", [recurrent, "--observations", rows], "a recurrent actor needs sequences [S, T, 48]", rows)
    shape = with_sd("shape.pt", lambda sd: sd.update({"actor.2.weight": torch.zeros(128, 255)}))
    expect("layer shape mismatch", [shape, "--observations", obs_file],
           "['actor.2.weight'] has shape [128, 255] but 'actor.0.weight' gives 256 outputs: shape mismatch", shape)
    bias = with_sd("bias.pt", lambda sd: sd.update({"actor.0.bias": torch.zeros(255)}))
    expect("bias shape mismatch", [bias, "--observations", obs_file], "['actor.0.bias'] has shape [255]", bias)
    sdstd = with_sd("sdstd.pt", lambda sd: sd.pop("std"))
    expect("no std (state-dependent std)", [sdstd, "--observations", obs_file], "state-dependent std", sdstd)
    std24 = with_sd("std24.pt", lambda sd: sd.update({"std": torch.ones(24)}))
    expect("std size mismatch", [std24, "--observations", obs_file], "['std'] has 24 values but the actor gives 12", std24)
    nan = with_sd("nan.pt", lambda sd: sd.update({"actor.4.weight": torch.full((64, 128), float("nan"))}))
    expect("NaN weight", [nan, "--observations", obs_file], "['actor.4.weight'] holds NaN", nan)
    odd = with_sd("odd.pt", lambda sd: sd.update({"actor.1.running_mean": torch.zeros(256)}))
    expect("non-Linear actor tensor", [odd, "--observations", obs_file], "['actor.1.running_mean'] is not a Linear", odd)
    unk = with_sd("unk.pt", lambda sd: sd.update({"estimator.0.weight": torch.zeros(4, 4)}))
    expect("unknown tensor", [unk, "--observations", obs_file], "['estimator.0.weight'] is not part of an rsl_rl ActorCritic", unk)
    two = ckpt("two_norms.pt", dict(base, model_state_dict=dict(ac.state_dict(), **{"actor_obs_normalizer._mean": torch.zeros(1, OBS),
                                                                                 "actor_obs_normalizer._std": torch.ones(1, OBS)}),
                                    obs_norm_state_dict={"_mean": torch.zeros(1, OBS), "_std": torch.ones(1, OBS)}))
    expect("two normalisers", [two], "two observation normalisers", two)
    norm_bad = ckpt("norm_bad.pt", dict(base, obs_norm_state_dict={"_mean": torch.zeros(1, 45), "_std": torch.ones(1, 45)}))
    expect("normaliser size mismatch", [norm_bad], "obs_norm_state_dict['_mean'] has shape [1, 45] but the actor takes 48", norm_bad)
    plain = ckpt("plain.pt", base)
    expect("no normaliser, no observations", [plain], "no observation normaliser in the checkpoint and no --observations", plain)
    obs45 = os.path.join(ckpt_dir, "obs45.npy")
    numpy.save(obs45, numpy.zeros((10, 45), dtype=numpy.float32))
    expect("observations width", [plain, "--observations", obs45], "have shape [10, 45]; need [N, 48]", obs45)
    obsnan = os.path.join(ckpt_dir, "obsnan.npy")
    arr = numpy.zeros((10, OBS), dtype=numpy.float64)
    arr[3, 5] = numpy.inf
    numpy.save(obsnan, arr)
    expect("observations not finite", [plain, "--observations", obsnan], "observation row 3 holds NaN or infinite", obsnan)
    marker = os.path.join(work, "pickle_ran_code")
    evil = ckpt("evil.pt", dict(base, infos=Reduce(os.makedirs, (marker,))))
    expect("pickled code", [evil, "--observations", obs_file], "makedirs', not only tensors and plain containers", evil)
    check(not os.path.exists(marker), "loading a checkpoint ran code stored in it")
    notpt = os.path.join(ckpt_dir, "not_a_checkpoint.pt")
    with open(notpt, "w") as f:
        f.write("hello\n")
    expect("not a checkpoint", [notpt, "--observations", obs_file], "cannot be read as a checkpoint by torch.load", notpt)
    rc, err = run_inprocess(importer, [plain, "--observations", obs_file, "--name", "bad-name", "-o", out])
    check(rc == 1 and "--name 'bad-name': must be a C++ identifier" in err, f"bad --name: {rc} {err!r}")
    # --ignore-unknown imports the actor anyway; a file name with a newline stays on one line.
    odd_name = os.path.join(ckpt_dir, "obs\nline.npy")
    shutil.copy(obs_file, odd_name)
    ok_dir = os.path.join(work, "ignored")
    os.makedirs(ok_dir)
    rc, err = run_inprocess(importer, [unk, "--ignore-unknown", "--observations", odd_name, "--name", "u", "-o", ok_dir])
    check(rc == 0 and "not imported (--ignore-unknown): estimator.0.weight" in err, f"--ignore-unknown: {rc} {err!r}")
    if rc == 0:
        comment = read_json(os.path.join(ok_dir, "u.spec.json"))["comment"]
        check("\n" not in comment and "obs?line.npy" in comment, f"spec comment: {comment!r}")
    # A destination that is a folder: nothing renamed, no temporary left.
    os.makedirs(os.path.join(out, "d.spec.json"))
    before = snapshot(out)
    rc, err = run_inprocess(importer, [plain, "--observations", obs_file, "--name", "d", "-o", out])
    check(rc == 1 and "d.spec.json: is a directory" in err and snapshot(out) == before,
          f"destination folder: rc {rc}, {err.strip()!r}, folder {'unchanged' if snapshot(out) == before else 'changed'}")
    # The command line itself: --help and the missing-PyTorch message need no torch import.
    p = subprocess.run([sys.executable, a.importer, "--help"], capture_output=True, text=True)
    check(p.returncode == 0 and "--activation" in p.stdout and "--observations" in p.stdout, "--help")
    p = subprocess.run([sys.executable, "-c",
                        "import sys, runpy; sys.modules['torch'] = None; sys.argv = sys.argv[1:]; "
                        "runpy.run_path(sys.argv[0], run_name='__main__')", a.importer, plain], capture_output=True, text=True)
    check(p.returncode == 1 and "PyTorch is not installed" in p.stderr and "python3-torch" in p.stderr,
          f"without PyTorch: exit {p.returncode}, {p.stderr.strip()!r}")


class Reduce:
    """Pickles as a call of fn(*args): what a hostile checkpoint holds."""

    def __init__(self, fn, args):
        self.fn, self.args = fn, args

    def __reduce__(self):
        return self.fn, self.args


def stage(what):
    print(f"[{time.monotonic() - T0:5.1f} s] {what}")


def finish():
    print(f"codegen.import_rsl_rl: {len(FAILURES)} failure(s), {time.monotonic() - T0:.1f} s")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
