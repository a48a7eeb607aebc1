"""The checkpoint side of the rsl_rl importer's test (test_rsl_rl_import.py): rsl_rl-style
modules written from rsl_rl's documented layout, held-out observations, and the helpers that
run the importer in process and read its outputs. Needs PyTorch (the test checks first)."""

import contextlib
import importlib.util
import io
import json
import os
import struct

import torch
import torch.nn as nn

OBS, ACT, HIDDEN = 48, 12, (256, 128, 64)
EPS = 1e-2  # EmpiricalNormalization's default eps


# ---------------------------------------------------------------------------------------------
# rsl_rl-style modules, written from its documented layout (an nn.Sequential of Linear +
# activation per network; EmpiricalNormalization buffers _mean, _var, _std [1, obs] and count)


def mlp(inputs, hidden, outputs, act):
    layers, d = [], inputs
    for h in hidden:
        layers += [nn.Linear(d, h), act()]
        d = h
    layers.append(nn.Linear(d, outputs))
    return nn.Sequential(*layers)


class Normaliser(nn.Module):
    def __init__(self, n):
        super().__init__()
        self.register_buffer("_mean", torch.zeros(1, n))
        self.register_buffer("_var", torch.ones(1, n))
        self.register_buffer("_std", torch.ones(1, n))
        self.register_buffer("count", torch.tensor(0, dtype=torch.long))

    def update(self, x):  # running moments merged batch by batch
        n = x.shape[0]
        self.count += n
        rate = n / float(self.count)
        mean_x, var_x = x.mean(0, keepdim=True), x.var(0, unbiased=False, keepdim=True)
        delta = mean_x - self._mean
        self._mean += rate * delta
        self._var += rate * (var_x - self._var + delta * (mean_x - self._mean))
        self._std = self._var.sqrt()

    def forward(self, x):
        return (x - self._mean) / (self._std + EPS)


class ActorCritic(nn.Module):
    """rsl_rl <= 3 names: actor.*, critic.*, std or log_std, optional actor/critic_obs_normalizer."""

    def __init__(self, act, log_std=False, inner_normaliser=False):
        super().__init__()
        self.actor = mlp(OBS, HIDDEN, ACT, act)
        self.critic = mlp(OBS, HIDDEN, 1, act)
        if inner_normaliser:
            self.actor_obs_normalizer = Normaliser(OBS)
            self.critic_obs_normalizer = Normaliser(OBS)
        if log_std:
            self.log_std = nn.Parameter(torch.zeros(ACT))
        else:
            self.std = nn.Parameter(torch.ones(ACT))


class Memory(nn.Module):
    def __init__(self, inputs, hidden, rnn_type, layers):
        super().__init__()
        self.rnn = (nn.GRU if rnn_type == "gru" else nn.LSTM)(inputs, hidden, num_layers=layers)


class ActorCriticRecurrent(ActorCritic):
    """rsl_rl <= 3 names: memory_a.rnn (nn.LSTM, or nn.GRU for rnn_type 'gru') feeds the actor,
    memory_c.rnn the critic."""

    def __init__(self, hidden=64, rnn_type="lstm", layers=1):
        super().__init__(nn.ELU, inner_normaliser=True)
        self.actor = mlp(hidden, (128, 64), ACT, nn.ELU)
        self.critic = mlp(hidden, (128, 64), 1, nn.ELU)
        self.memory_a = Memory(OBS, hidden, rnn_type, layers)
        self.memory_c = Memory(OBS, hidden, rnn_type, layers)

    def reference(self, episodes):
        """[S, T, obs] -> [S * T, actions], the state zero at each episode start."""
        h, _ = self.memory_a.rnn(self.actor_obs_normalizer(episodes).transpose(0, 1))  # [T, S, hidden]
        return self.actor(h.transpose(0, 1)).reshape(-1, ACT)


class MlpModel(nn.Module):
    """rsl_rl >= 4 actor: obs_normalizer, mlp, distribution.std_param."""

    def __init__(self, act):
        super().__init__()
        self.obs_normalizer = Normaliser(OBS)
        self.mlp = mlp(OBS, HIDDEN, ACT, act)
        self.distribution = nn.Module()
        self.distribution.std_param = nn.Parameter(torch.ones(ACT))


def optimizer_state(params):
    opt = torch.optim.Adam(params, lr=1e-3)
    loss = sum((p * p).sum() for p in params)
    loss.backward()
    opt.step()
    return opt.state_dict()


class Observations:
    """Raw observations with per-dimension offsets and scales (some near-constant, where the
    normaliser's eps matters)."""

    def __init__(self, seed, spread):
        g = torch.Generator().manual_seed(seed)
        self.mean = (torch.rand(OBS, generator=g) * 2 - 1) * spread
        self.scale = torch.exp(torch.rand(OBS, generator=g) * 4.5 - 3.0)
        self.g = g

    def draw(self, n):
        return self.mean + self.scale * torch.randn(n, OBS, generator=self.g)

    def episodes(self, s, t, rho=0.9):
        """[s, t, obs]: each dimension an AR(1) process in time with the same marginals."""
        z = torch.randn(s, OBS, generator=self.g)
        steps = []
        for _ in range(t):
            steps.append(self.mean + self.scale * z)
            z = rho * z + (1 - rho * rho) ** 0.5 * torch.randn(s, OBS, generator=self.g)
        return torch.stack(steps, dim=1)


# ---------------------------------------------------------------------------------------------


def load_importer(path):
    spec = importlib.util.spec_from_file_location("rsl_rl_import", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def run_inprocess(importer, argv):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = importer.run(argv)
        except SystemExit as e:  # argparse
            rc = e.code
    return rc, err.getvalue()


def snapshot(folder):
    """{name: bytes, or 'dir'} of a folder's entries."""
    out = {}
    for n in sorted(os.listdir(folder)):
        p = os.path.join(folder, n)
        if os.path.isfile(p):
            with open(p, "rb") as f:
                out[n] = f.read()
        else:
            out[n] = "dir"
    return out


def read_json(path):
    with open(path) as f:
        return json.load(f)


def read_safetensors_header(path):
    with open(path, "rb") as f:
        n = struct.unpack("<Q", f.read(8))[0]
        return json.loads(f.read(n))
