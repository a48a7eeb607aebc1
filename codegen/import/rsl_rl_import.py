#!/usr/bin/env python3
"""Import an rsl_rl / legged_gym checkpoint for quadfx-codegen.

Reads a torch.save'd runner checkpoint (model_1500.pt) and writes, into --out-dir:

  <name>.safetensors        the actor's tensors under their PyTorch names (actor.0.weight,
                            actor.0.bias, ...; a recurrent actor's memory_a.rnn.weight_ih_l0, ...,
                            an nn.LSTM's or an nn.GRU's)
                            and, when the checkpoint has an observation normaliser,
                            obs_normalizer.mean / obs_normalizer.std (std = the normaliser's
                            _std + --norm-eps, what it divides by)
  <name>.calib.safetensors  'inputs' [N, obs] (a recurrent actor: [S, T, obs]): raw observations,
                            from --observations or, without them, sampled from the normaliser
  <name>.spec.json          the model spec that `quadfx-codegen generate` reads

Checkpoint layouts read (the runner's dict; see codegen/README.md):
  model_state_dict          legged_gym and rsl_rl 1.x - 3.x: actor.<i>.weight/.bias (an
                            nn.Sequential of Linear + activation), critic.*, std or log_std;
                            ActorCriticRecurrent's memory_a.rnn.* before the actor (an
                            nn.LSTM or, rnn_type 'gru', an nn.GRU; any num_layers);
                            rsl_rl 3.x keeps actor_obs_normalizer._mean/_var/_std/count in it,
                            rsl_rl 2.x keeps the normaliser as obs_norm_state_dict beside it
  actor_state_dict          rsl_rl 4.x and later: mlp.<i>.weight/.bias, obs_normalizer.*,
                            distribution.std_param or distribution.log_std_param
The activation is not stored in a checkpoint: give it with --activation (default elu, rsl_rl's).

Stdlib + PyTorch only (Debian: apt-get install python3-torch, then run with /usr/bin/python3).
Any input it cannot import exactly is refused with one line naming the file and the key, exit 1;
outputs are written to temporary files and renamed into place only when all three are complete.
"""

import argparse
import json
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rsl_rl_files import (Refusal, check_float_tensor, fail, is_tensor, one_line,  # noqa: E402
                          read_observations, safetensors_bytes, torch_load, write_all)

PROG = "rsl_rl_import.py"
ACTIVATIONS = ("elu", "relu", "tanh", "sigmoid")
SEQUENCE_STEPS = 64  # steps per sampled calibration sequence of a recurrent actor
DEFAULT_NORM_EPS = 1e-2  # rsl_rl EmpiricalNormalization's default eps: forward = (x - _mean) / (_std + eps)


def parse_args(argv):
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Turn an rsl_rl / legged_gym checkpoint (model_<iter>.pt) into the safetensors weights, "
        "model spec and calibration set that `quadfx-codegen generate` reads.",
        epilog="Example: %(prog)s logs/run/model_1500.pt --name policy -o out && "
        "quadfx-codegen generate -o out/generated out/policy.spec.json  (see codegen/README.md)",
    )
    p.add_argument("checkpoint", help="torch.save'd runner checkpoint (.pt)")
    p.add_argument("-o", "--out-dir", help="folder for the three outputs (default: the checkpoint's folder)")
    p.add_argument("--name", help="model name, a C++ identifier (default: the checkpoint's file stem, e.g. model_1500)")
    p.add_argument("--activation", default="elu", choices=ACTIVATIONS,
                   help="hidden-layer activation the actor was trained with (not stored in the checkpoint; default: %(default)s)")
    p.add_argument("--observations", metavar="FILE",
                   help="recorded raw (un-normalised) observations for the calibration set: a .npy array or a "
                   "torch.save'd tensor, shape [N, obs] or [S, T, obs] (a recurrent actor: [S, T, obs] sequences; the kind "
                   "is read from the content)")
    p.add_argument("--max-rows", type=int, default=4096,
                   help="use at most this many observation rows, evenly spaced (whole sequences for a recurrent actor; "
                   "default: %(default)s)")
    p.add_argument("--samples", type=int, default=1024,
                   help="without --observations: rows sampled from the normaliser's N(mean, std), for a recurrent actor "
                   f"in sequences of {SEQUENCE_STEPS} (default: %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="seed of that sampling (default: %(default)s)")
    p.add_argument("--norm-eps", type=float, default=DEFAULT_NORM_EPS,
                   help="the normaliser's eps, added to its std (not stored in the checkpoint; default: %(default)s)")
    p.add_argument("--clip", type=float, default=0.0,
                   help="clip normalised inputs to +-CLIP in the generated model (default 0: no clip, as rsl_rl)")
    p.add_argument("--weight-bits", type=int, default=16, choices=(8, 16), help="weight bits (default: %(default)s)")
    p.add_argument("--headroom", type=float, default=1.25, help="activation headroom over the calibrated range (default: %(default)s)")
    p.add_argument("--ignore-unknown", action="store_true",
                   help="import the actor even if the state dict holds tensors this importer does not know (listed on stderr)")
    p.add_argument("--trust-pickle", action="store_true",
                   help="let torch.load import any class the file names (running code stored in it); by default only "
                   "tensors and plain containers are read: for files you trust that hold more")
    a = p.parse_args(argv)
    if a.max_rows < 1:
        p.error("--max-rows must be at least 1")
    if a.samples < 1:
        p.error("--samples must be at least 1")
    if not (a.norm_eps >= 0.0 and a.norm_eps < 1e30):
        p.error("--norm-eps must be a finite number >= 0")
    if not (a.clip >= 0.0 and a.clip < 1e30):
        p.error("--clip must be a finite number >= 0")
    if not (1.0 <= a.headroom <= 64.0):
        p.error("--headroom must be in 1..64")
    return a


LINEAR_KEY = re.compile(r"^(\d+)\.(weight|bias)$")


class Layout:
    """Where one checkpoint layout keeps the actor, its normaliser and the action noise."""

    def __init__(self, where, actor_prefix, norm_prefix, noise_keys, memory_prefix, refused_prefixes, known_prefixes):
        self.where = where
        self.actor_prefix = actor_prefix
        self.norm_prefix = norm_prefix
        self.noise_keys = noise_keys
        self.memory_prefix = memory_prefix        # the recurrent actor's nn.LSTM / nn.GRU (None: not read)
        self.refused_prefixes = refused_prefixes  # recurrent parts this importer cannot read
        self.known_prefixes = known_prefixes      # the critic's: not imported


# rsl_rl <= 3: ActorCritic, or ActorCriticRecurrent with memory_a.rnn (nn.LSTM / nn.GRU) before the actor.
LAYOUT_MODEL = Layout("model_state_dict", "actor", "actor_obs_normalizer.", ("std", "log_std"),
                      "memory_a.rnn.", ("memory_a.",), ("critic.", "critic_obs_normalizer.", "memory_c."))
LAYOUT_ACTOR = Layout("actor_state_dict", "mlp", "obs_normalizer.",
                      ("distribution.std_param", "distribution.log_std_param"), None, ("rnn.", "memory."), ())
NORM_BUFFERS = ("_mean", "_var", "_std", "count")


def find_state_dict(torch, path, ckpt):
    if not isinstance(ckpt, dict):
        fail(f"{path}: not an rsl_rl checkpoint: torch.load gives a {type(ckpt).__name__}, not the runner's dict "
             "with 'model_state_dict'")
    for layout in (LAYOUT_MODEL, LAYOUT_ACTOR):
        if layout.where in ckpt:
            sd = ckpt[layout.where]
            if not isinstance(sd, dict) or not all(isinstance(k, str) for k in sd):
                fail(f"{path}: '{layout.where}' is a {type(sd).__name__}, not a state dict (names -> tensors)")
            return layout, sd
    keys = ", ".join(repr(k) for k in list(ckpt)[:8]) or "none"
    fail(f"{path}: no 'model_state_dict' (nor rsl_rl 4's 'actor_state_dict'): not an rsl_rl / legged_gym "
         f"checkpoint (its top-level keys: {keys})")


RNN_KEY = re.compile(r"^(weight_ih|weight_hh|bias_ih|bias_hh)_l(\d+)$")


# Gate rows per hidden unit of each memory kind (PyTorch's layouts: LSTM i, f, g, o; GRU r, z, n)
# and its spec key.
RNN_GATES = {4: "lstm", 3: "gru"}


def read_memory(torch, path, where, prefix, keys, sd):
    """The recurrent actor's nn.LSTM or nn.GRU (rsl_rl's rnn_type 'lstm' / 'gru'; the same tensor
    names, told apart by weight_hh_l0's rows: 4 x hidden or 3 x hidden):
    {cell, prefix, hidden, num_layers, bias, inputs, tensors}."""
    found = {}
    for key in keys:
        m = RNN_KEY.match(key[len(prefix):])
        if not m:
            fail(f"{path}: {where}['{key}'] is not an nn.LSTM / nn.GRU tensor (weight_ih_l<k>, weight_hh_l<k>, bias_ih_l<k>, bias_hh_l<k>)")
        found[(m.group(1), int(m.group(2)))] = key
    n = 1 + max(k for _, k in found)
    for kind in ("weight_ih", "weight_hh"):
        for k in range(n):
            if (kind, k) not in found:
                fail(f"{path}: {where} has no '{prefix}{kind}_l{k}' but has layer {n - 1}: the stacked layers are incomplete")
    w_hh0 = sd[found[("weight_hh", 0)]]
    check_float_tensor(torch, path, where, found[("weight_hh", 0)], w_hh0)
    if w_hh0.dim() != 2:
        fail(f"{path}: {where}['{found[('weight_hh', 0)]}'] has shape {list(w_hh0.shape)}; it is [gates x hidden, hidden]")
    hidden = int(w_hh0.shape[1])
    gates = int(w_hh0.shape[0]) // hidden if w_hh0.shape[0] % hidden == 0 else 0
    if gates not in RNN_GATES:
        fail(f"{path}: {where}['{found[('weight_hh', 0)]}'] has shape {list(w_hh0.shape)}: neither an LSTM's "
             f"[4 x hidden, hidden] nor a GRU's [3 x hidden, hidden]")
    cell = RNN_GATES[gates]
    has_bias = [("bias_ih", k) in found or ("bias_hh", k) in found for k in range(n)]
    if any(has_bias) and not all(("bias_ih", k) in found and ("bias_hh", k) in found for k in range(n)):
        fail(f"{path}: {where}: '{prefix}bias_ih_l<k>' / 'bias_hh_l<k>' are present for some layers only")
    inputs = None
    for (kind, k), key in sorted(found.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        t = sd[key]
        check_float_tensor(torch, path, where, key, t)
        if kind == "weight_ih" and k == 0:
            if t.dim() != 2:
                fail(f"{path}: {where}['{key}'] has shape {list(t.shape)}; it is [{gates} x hidden, inputs]")
            inputs = int(t.shape[1])
            want = [gates * hidden, inputs]
        elif kind.startswith("weight"):
            want = [gates * hidden, hidden]
        else:
            want = [gates * hidden]
        if list(t.shape) != want:
            fail(f"{path}: {where}['{key}'] has shape {list(t.shape)}, {'an LSTM' if cell == 'lstm' else 'a GRU'} with hidden size {hidden} "
                 f"('{found[('weight_hh', 0)]}') needs {want}: shape mismatch")
    return {"cell": cell, "prefix": prefix[:-1], "hidden": hidden, "num_layers": n, "bias": all(has_bias), "inputs": inputs,
            "tensors": {key: sd[key] for key in found.values()}}


def read_actor(torch, path, layout, sd, ignore_unknown):
    """Returns (layers, memory or None, noise_key, normaliser buffers, unknown keys);
    layers = [(index, weight key, weight, bias key or None, bias or None)]."""
    where = layout.where
    memory_keys = [k for k in sorted(sd) if layout.memory_prefix and k.startswith(layout.memory_prefix)]
    for key in sorted(sd):
        if key.startswith(layout.refused_prefixes) and key not in memory_keys:
            fail(f"{path}: {where}['{key}']: this recurrent actor is not supported by this importer (an rsl_rl "
                 "ActorCritic, or an ActorCriticRecurrent with an LSTM or GRU memory_a.rnn, is)")
    memory = read_memory(torch, path, where, layout.memory_prefix, memory_keys, sd) if memory_keys else None
    pre = layout.actor_prefix + "."
    weights, biases, unknown, norm = {}, {}, [], {}
    for key in sorted(sd):
        if key in memory_keys:
            continue
        if key.startswith(pre):
            m = LINEAR_KEY.match(key[len(pre):])
            if not m:
                fail(f"{path}: {where}['{key}'] is not a Linear layer's weight or bias: the actor must be an "
                     f"nn.Sequential of Linear layers and activations ({pre}<i>.weight, {pre}<i>.bias)")
            (weights if m.group(2) == "weight" else biases)[int(m.group(1))] = key
        elif key.startswith(layout.norm_prefix):
            buf = key[len(layout.norm_prefix):]
            if buf not in NORM_BUFFERS:
                fail(f"{path}: {where}['{key}'] is not an EmpiricalNormalization buffer ({', '.join(NORM_BUFFERS)})")
            norm[buf] = sd[key]
        elif key in layout.noise_keys or key.startswith(layout.known_prefixes):
            pass
        else:
            unknown.append(key)
    if unknown and not ignore_unknown:
        fail(f"{path}: {where}['{unknown[0]}'] is not part of an rsl_rl ActorCritic ({len(unknown)} unknown tensor(s)); "
             "--ignore-unknown imports the actor anyway")
    if not weights:
        fail(f"{path}: {where} has no '{pre}0.weight': no actor MLP found")
    for idx, key in sorted(biases.items()):
        if idx not in weights:
            fail(f"{path}: {where}['{key}'] has no matching '{pre}{idx}.weight'")
    indices = sorted(weights)
    expected = list(range(0, 2 * len(indices), 2))
    if indices != expected:
        bad = next(i for i, e in zip(indices, expected) if i != e)
        fail(f"{path}: {where}['{weights[bad]}']: actor layer indices {', '.join(map(str, indices))} are not "
             f"0, 2, 4, ... (Linear layers with one activation between each): cannot tell the network's order")
    layers = []
    prev_out, prev_key = (memory["hidden"], layout.memory_prefix + "weight_hh_l0") if memory else (None, None)
    for idx in indices:
        wkey = weights[idx]
        w = sd[wkey]
        check_float_tensor(torch, path, where, wkey, w)
        if w.dim() != 2:
            fail(f"{path}: {where}['{wkey}'] has shape {list(w.shape)}; a Linear weight is [out, in]")
        if prev_out is not None and w.shape[1] != prev_out:
            fail(f"{path}: {where}['{wkey}'] has shape {list(w.shape)} but '{prev_key}' gives {prev_out} outputs: "
                 "shape mismatch")
        b = None
        if idx in biases:
            bkey = biases[idx]
            b = sd[bkey]
            check_float_tensor(torch, path, where, bkey, b)
            if list(b.shape) != [w.shape[0]]:
                fail(f"{path}: {where}['{bkey}'] has shape {list(b.shape)} but '{wkey}' has {w.shape[0]} outputs: "
                     "shape mismatch")
        layers.append((idx, wkey, w, biases.get(idx), b))
        prev_out, prev_key = int(w.shape[0]), wkey
    noise = [k for k in layout.noise_keys if k in sd]
    if not noise:
        fail(f"{path}: {where} has no {' or '.join(repr(k) for k in layout.noise_keys)}: the action noise is missing, "
             "so the actor's output may hold its std too (state-dependent std), which this importer does not support")
    for k in noise:
        t = sd[k]
        if not is_tensor(torch, t) or t.numel() != prev_out:
            n = t.numel() if is_tensor(torch, t) else type(t).__name__
            fail(f"{path}: {where}['{k}'] has {n} values but the actor gives {prev_out} outputs: shape mismatch "
                 "(state-dependent std or another actor head?)")
    return layers, memory, noise[0], norm, unknown


def read_normaliser(torch, path, where, buffers, obs):
    """(mean, std-of-data) float tensors [obs], or None when the checkpoint has no normaliser."""
    if not buffers:
        return None
    if "_mean" not in buffers or ("_std" not in buffers and "_var" not in buffers):
        have = ", ".join(sorted(buffers))
        fail(f"{path}: {where}: observation normaliser incomplete (has {have}; needs _mean and _std or _var)")
    mean = buffers["_mean"]
    check_float_tensor(torch, path, where, "_mean", mean)
    key = "_std" if "_std" in buffers else "_var"
    spread = buffers[key]
    check_float_tensor(torch, path, where, key, spread)
    for k, t in (("_mean", mean), (key, spread)):
        if t.numel() != obs or t.dim() > 2 or (t.dim() == 2 and t.shape[0] != 1):
            fail(f"{path}: {where}['{k}'] has shape {list(t.shape)} but the actor takes {obs} inputs: shape mismatch")
    if bool((spread < 0).any()):
        fail(f"{path}: {where}['{key}'] has negative values")
    mean = mean.reshape(-1)
    std = spread.reshape(-1) if key == "_std" else spread.reshape(-1).sqrt()
    return mean, std


IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def printable(text):
    """A file name as it may appear in the spec's comment and the metadata: one line of ASCII."""
    return re.sub(r"[^\x20-\x7e]", "?", text)


def calibration_set(torch, a, path, obs, memory, norm):
    """(inputs, description): recorded observations if given, else samples of the normaliser."""
    if a.observations is not None:
        calib, recorded = read_observations(torch, a.observations, obs, a.max_rows, a.trust_pickle, memory is not None)
        shape = f"{calib.shape[0]} x {calib.shape[1]} steps" if memory else f"{calib.shape[0]}"
        return calib, f"{shape} of {recorded} recorded observation rows from {printable(os.path.basename(a.observations))}"
    if norm is None:
        want = f"[S, T, {obs}] episodes" if memory else f"[N, {obs}]"
        fail(f"{path}: no observation normaliser in the checkpoint and no --observations FILE: the calibration set "
             f"needs recorded raw observations ({want}, .npy or torch.save'd tensor)")
    gen = torch.Generator().manual_seed(a.seed)
    mean64, std64 = norm[0].to(torch.float64), norm[1].to(torch.float64)
    # A recurrent actor gets sequences of SEQUENCE_STEPS independent samples.
    shape = (max(1, a.samples // SEQUENCE_STEPS), min(a.samples, SEQUENCE_STEPS)) if memory else (a.samples,)
    z = torch.randn(shape + (obs,), generator=gen, dtype=torch.float64)
    calib = (mean64 + z * std64).to(torch.float32)
    return calib, (f"{' x '.join(map(str, shape))} rows sampled from the normaliser's N(mean, std), seed {a.seed}"
                   + (" (sequences of independent steps)" if memory else ""))


def main(argv):
    a = parse_args(argv)
    try:
        import torch
    except ImportError:
        fail(f"PyTorch is not installed for {sys.executable} (Debian: apt-get install python3-torch, "
             "then run this script with /usr/bin/python3)")
    path = a.checkpoint
    name = a.name if a.name is not None else os.path.splitext(os.path.basename(path))[0]
    if not IDENT.match(name) or "__" in name:
        fail(f"--name '{name}': must be a C++ identifier (letters, digits, '_', no '__', not starting with a digit)"
             + ("" if a.name is not None else f"; the default comes from {path}'s file name"))
    out_dir = a.out_dir if a.out_dir is not None else (os.path.dirname(path) or ".")
    if not os.path.isdir(out_dir):
        fail(f"{out_dir}: --out-dir is not an existing folder")

    ckpt = torch_load(torch, path, "checkpoint", a.trust_pickle)
    layout, sd = find_state_dict(torch, path, ckpt)
    layers, memory, _noise, norm_buffers, unknown = read_actor(torch, path, layout, sd, a.ignore_unknown)
    obs = memory["inputs"] if memory else int(layers[0][2].shape[1])

    norm_where = layout.where
    if layout is LAYOUT_MODEL and "obs_norm_state_dict" in ckpt:  # rsl_rl 2.x: the runner's normaliser
        if norm_buffers:
            fail(f"{path}: two observation normalisers (model_state_dict['actor_obs_normalizer.*'] and "
                 "obs_norm_state_dict): cannot tell which the actor used")
        nsd = ckpt["obs_norm_state_dict"]
        if not isinstance(nsd, dict):
            fail(f"{path}: 'obs_norm_state_dict' is a {type(nsd).__name__}, not a state dict")
        bad = [k for k in nsd if k not in NORM_BUFFERS]
        if bad:
            fail(f"{path}: obs_norm_state_dict['{bad[0]}'] is not an EmpiricalNormalization buffer ({', '.join(NORM_BUFFERS)})")
        norm_buffers, norm_where = dict(nsd), "obs_norm_state_dict"
    norm = read_normaliser(torch, path, norm_where, norm_buffers, obs)

    calib, calib_note = calibration_set(torch, a, path, obs, memory, norm)

    tensors = dict(memory["tensors"]) if memory else {}
    for _, wkey, w, bkey, b in layers:
        tensors[wkey] = w
        if b is not None:
            tensors[bkey] = b
    spec_input = {}
    if norm is not None:
        mean_t = norm_buffers["_mean"].reshape(-1)
        # What EmpiricalNormalization divides by, computed in the buffer's dtype as it does.
        std_t = (norm_buffers["_std"].reshape(-1) if "_std" in norm_buffers else norm[1].to(norm_buffers["_var"].dtype)) + a.norm_eps
        if not bool(torch.isfinite(std_t).all()) or bool((std_t <= 0).any()):
            fail(f"{path}: {norm_where}: the normaliser's std + --norm-eps ({a.norm_eps}) is zero somewhere: "
                 "give --norm-eps > 0 (rsl_rl's default is 0.01)")
        tensors["obs_normalizer.mean"] = mean_t
        tensors["obs_normalizer.std"] = std_t
        spec_input = {"mean": "obs_normalizer.mean", "std": "obs_normalizer.std"}
    if a.clip > 0.0:
        spec_input["clip"] = a.clip

    mlp_layers = []
    for k, (idx, _, w, bkey, _) in enumerate(layers):
        entry = {"index": idx, "activation": a.activation if k + 1 < len(layers) else "none", "out": int(w.shape[0])}
        if bkey is None:
            entry["bias"] = None
        mlp_layers.append(entry)
    source = printable(os.path.basename(path))
    it = ckpt.get("iter")
    sizes = "-".join([str(obs)] + ([f"{memory['cell']}{memory['hidden']}" + (f"x{memory['num_layers']}" if memory["num_layers"] > 1 else "")]
                                    if memory else []) + [str(int(l[2].shape[0])) for l in layers])
    spec = {
        "name": name,
        "weights": f"{name}.safetensors",
        "calibration": f"{name}.calib.safetensors",
        "input_size": obs,
        "weight_bits": a.weight_bits,
        "headroom": a.headroom,
        "mlp": {"prefix": layout.actor_prefix, "layers": mlp_layers},
        "comment": (f"imported by {PROG} from {source} ({layout.where}"
                    + (f", iter {it}" if isinstance(it, int) else "")
                    + f"): actor {sizes} {a.activation}"
                    + (f", normaliser from {norm_where} with eps {a.norm_eps}" if norm is not None else ", no normaliser")
                    + f"; calibration: {calib_note}"),
    }
    if spec_input:
        spec["input"] = spec_input
    if memory:
        cell = memory["cell"]  # spec key "lstm" or "gru"
        spec[cell] = {"prefix": memory["prefix"], "hidden_size": memory["hidden"], "num_layers": memory["num_layers"]}
        if not memory["bias"]:
            spec[cell]["bias"] = False
    meta = {"source": source, "format": f"rsl_rl {layout.where}", "activation": a.activation}
    if isinstance(it, int):
        meta["iter"] = str(it)
    files = [
        (f"{name}.safetensors", safetensors_bytes(torch, tensors, meta)),
        (f"{name}.calib.safetensors", safetensors_bytes(torch, {"inputs": calib}, {"source": calib_note})),
        (f"{name}.spec.json", (json.dumps(spec, indent=2, sort_keys=True) + "\n").encode("utf8")),
    ]
    write_all(out_dir, files)
    print(f"{PROG}: {source}: actor {sizes} ({a.activation}, {layout.where}"
          + (f", normaliser {norm_where}" if norm is not None else ", no normaliser")
          + f") -> {os.path.join(out_dir, name)}.spec.json, .safetensors, .calib.safetensors ({calib_note})")
    if unknown:
        print(f"{PROG}: not imported (--ignore-unknown): {one_line(', '.join(unknown))}", file=sys.stderr)
    return 0


def run(argv):
    """main() with a refusal printed as one line: 1; argparse errors exit 2, --help 0."""
    try:
        return main(argv)
    except Refusal as e:
        print(f"{PROG}: error: {one_line(e)}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(run(sys.argv[1:]))
