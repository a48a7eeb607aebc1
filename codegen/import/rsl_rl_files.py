"""The files of the rsl_rl importer (rsl_rl_import.py): its one-line refusals, checkpoints and
observation files read (a restricted unpickler: no code in a file is run; .npy parsed here),
and its outputs written (safetensors bytes, all files renamed into place together).

Stdlib + PyTorch only; `torch` is passed in (imported by the caller, so --help works without it).
"""

import ast
import io
import json
import os
import struct
import sys


class Refusal(Exception):
    """A refusal: printed as one line 'rsl_rl_import.py: error: <message>', exit 1."""


def one_line(text):
    """A message as one line of printable ASCII: other bytes (newline, escape, non-ASCII) and the backslash as \\xNN."""
    return "".join(c if " " <= c <= "~" and c != "\\" else "".join(f"\\x{b:02x}" for b in c.encode("utf-8", "surrogateescape"))
                   for c in str(text))


def fail(message):
    raise Refusal(message)


# ---------------------------------------------------------------------------------------------
# Reading


class NotPlainData(Exception):
    pass


def restricted_pickle(torch):
    """The pickle module with an Unpickler that rebuilds tensors and plain containers only: a
    global outside the list below (the classes and rebuild functions torch.load(weights_only=True)
    trusts) is refused instead of imported, so loading a checkpoint runs no code stored in it.
    Torch 1.13's own weights_only reader refuses float values too (optimizer_state_dict has them)."""
    import collections
    import pickle
    import types

    allowed = {("collections", "OrderedDict"): collections.OrderedDict,
               ("torch.nn.parameter", "Parameter"): torch.nn.Parameter,
               ("torch", "Size"): torch.Size,
               ("torch", "Tensor"): torch.Tensor,
               ("torch.serialization", "_get_layout"): torch.serialization._get_layout}
    for fn in ("_rebuild_tensor", "_rebuild_tensor_v2", "_rebuild_parameter"):
        allowed[("torch._utils", fn)] = getattr(torch._utils, fn)
    for dt in ("float16", "bfloat16", "float32", "float64", "int8", "int16", "int32", "int64", "uint8", "bool"):
        allowed[("torch", dt)] = getattr(torch, dt)
    for st in torch._storage_classes:
        allowed[(st.__module__, st.__name__)] = st

    class Unpickler(pickle.Unpickler):
        def find_class(self, module, name):
            obj = allowed.get((module, name))
            if obj is None:
                raise NotPlainData(f"it holds a '{module}.{name}', not only tensors and plain containers")
            return obj

    mod = types.ModuleType("restricted_pickle")
    mod.__dict__.update({k: getattr(pickle, k) for k in dir(pickle) if not k.startswith("__")})
    mod.Unpickler = Unpickler
    mod.load = lambda f, **kw: Unpickler(f, **kw).load()
    mod.loads = lambda data, **kw: Unpickler(io.BytesIO(data), **kw).load()
    return mod


def torch_load(torch, path, what, trust):
    if not os.path.isfile(path):
        fail(f"{path}: {what} not found or not a regular file")
    try:
        if trust:
            return torch.load(path, map_location="cpu", weights_only=False)
        # torch 1.13's torch.load(weights_only=False) ignores its pickle_module argument and uses
        # torch.serialization's global 'pickle': both are set for the call.
        restricted, saved = restricted_pickle(torch), torch.serialization.pickle
        torch.serialization.pickle = restricted
        try:
            return torch.load(path, map_location="cpu", pickle_module=restricted, weights_only=False)
        finally:
            torch.serialization.pickle = saved
    except NotPlainData as e:
        fail(f"{path}: refused: {e} (--trust-pickle loads it anyway, running any code stored in the file)")
    except Exception as e:  # torch.load raises many kinds; report the first line of any
        first = (str(e).strip().splitlines() or [type(e).__name__])[0]
        fail(f"{path}: cannot be read as a {what} by torch.load: {type(e).__name__}: {first}")


def is_tensor(torch, v):
    return isinstance(v, torch.Tensor)


def check_float_tensor(torch, path, where, key, t):
    if not is_tensor(torch, t):
        fail(f"{path}: {where}['{key}'] is a {type(t).__name__}, not a tensor")
    if t.dtype not in (torch.float16, torch.bfloat16, torch.float32, torch.float64):
        fail(f"{path}: {where}['{key}'] has dtype {t.dtype}; the weights must be float16, bfloat16, float32 or float64")
    if t.numel() == 0:
        fail(f"{path}: {where}['{key}'] is empty (shape {list(t.shape)})")
    if not bool(torch.isfinite(t).all()):
        fail(f"{path}: {where}['{key}'] holds NaN or infinite values")


NPY_MAGIC = b"\x93NUMPY"
NPY_DTYPES = {"<f2": "float16", "<f4": "float32", "<f8": "float64"}


def read_npy(torch, path, data):
    """A .npy array (format versions 1-3, little-endian float16/32/64, C order) as a tensor."""
    if len(data) < 10:
        fail(f"{path}: truncated .npy header")
    major = data[6]
    if major == 1:
        hlen, start = struct.unpack("<H", data[8:10])[0], 10
    elif major in (2, 3):
        if len(data) < 12:
            fail(f"{path}: truncated .npy header")
        hlen, start = struct.unpack("<I", data[8:12])[0], 12
    else:
        fail(f"{path}: .npy format version {major} is not supported (1, 2 or 3)")
    if start + hlen > len(data):
        fail(f"{path}: .npy header runs past the end of the file")
    try:
        header = ast.literal_eval(data[start:start + hlen].decode("latin1" if major < 3 else "utf8"))
        descr, fortran, shape = header["descr"], header["fortran_order"], tuple(header["shape"])
    except Exception:
        fail(f"{path}: .npy header is not a dict with descr, fortran_order and shape")
    dtype = NPY_DTYPES.get(descr) if isinstance(descr, str) else None
    if dtype is None:
        fail(f"{path}: .npy dtype {descr!r} is not supported (little-endian float16, float32 or float64: '<f2', '<f4', '<f8')")
    if fortran:
        fail(f"{path}: .npy array is in Fortran order; save it C-contiguous (numpy.ascontiguousarray)")
    if not all(isinstance(d, int) and d >= 0 for d in shape):
        fail(f"{path}: .npy shape {shape} is not a tuple of sizes")
    count = 1
    for d in shape:
        count *= d
    tdtype = getattr(torch, dtype)
    size = torch.tensor([], dtype=tdtype).element_size()
    body = data[start + hlen:]
    if len(body) != count * size:
        fail(f"{path}: .npy data holds {len(body)} bytes, shape {list(shape)} x {size} needs {count * size}")
    if count == 0:
        return torch.zeros(shape, dtype=tdtype)
    return torch.frombuffer(bytearray(body), dtype=tdtype).reshape(shape).clone()


def read_observations(torch, path, obs, max_rows, trust, recurrent):
    """[N, obs] rows for an MLP actor; [S, T, obs] sequences for a recurrent one. At most max_rows
    rows (whole sequences), evenly spaced. Returns (tensor, rows recorded)."""
    if not os.path.isfile(path):
        fail(f"{path}: observations file not found or not a regular file")
    with open(path, "rb") as f:
        head = f.read(len(NPY_MAGIC))
    if head == NPY_MAGIC:
        with open(path, "rb") as f:
            t = read_npy(torch, path, f.read())
    else:
        t = torch_load(torch, path, "observations file (.npy or torch.save'd tensor)", trust)
        if isinstance(t, dict) and len(t) == 1:
            t = next(iter(t.values()))
        if not is_tensor(torch, t):
            fail(f"{path}: observations must be a .npy array or a torch.save'd tensor (or a dict of one tensor); "
                 f"torch.load gives a {type(t).__name__}")
    if t.dtype not in (torch.float16, torch.bfloat16, torch.float32, torch.float64):
        fail(f"{path}: observations have dtype {t.dtype}; need float16, bfloat16, float32 or float64")
    if t.dim() not in (2, 3) or t.shape[-1] != obs:
        fail(f"{path}: observations have shape {list(t.shape)}; need [N, {obs}] or [S, T, {obs}] (the actor takes {obs} inputs)")
    if recurrent and t.dim() != 3:
        fail(f"{path}: observations have shape {list(t.shape)}; a recurrent actor needs sequences [S, T, {obs}] "
             f"(recorded episodes; [1, N, {obs}] if the rows are one sequence)")
    rows = t.reshape(-1, obs)
    if rows.shape[0] == 0:
        fail(f"{path}: observations hold no rows (shape {list(t.shape)})")
    finite = torch.isfinite(rows).all(dim=1)
    if not bool(finite.all()):
        bad = int((~finite).nonzero()[0, 0])
        fail(f"{path}: observation row {bad} holds NaN or infinite values")
    n = rows.shape[0]
    if recurrent:
        seqs = t[:, :max_rows]  # whole sequences, evenly spaced, first kept: deterministic
        keep = max(1, min(seqs.shape[0], max_rows // seqs.shape[1]))
        idx = torch.tensor([(i * seqs.shape[0]) // keep for i in range(keep)], dtype=torch.long)
        out = seqs.index_select(0, idx)
    else:
        out = rows
        if n > max_rows:  # evenly spaced, first row kept: deterministic
            idx = torch.tensor([(i * n) // max_rows for i in range(max_rows)], dtype=torch.long)
            out = rows.index_select(0, idx)
    out = out.to(torch.float32).contiguous()
    if not bool(torch.isfinite(out).all()):
        fail(f"{path}: observations exceed float32 range")
    return out, n


# ---------------------------------------------------------------------------------------------
# Writing


def safetensors_bytes(torch, tensors, metadata):
    """tensors: {name: tensor}; laid out in name order, header padded with spaces to 8 bytes."""
    if sys.byteorder != "little":
        fail("safetensors is little-endian; this importer writes it on little-endian hosts only")
    codes = {torch.float16: "F16", torch.bfloat16: "BF16", torch.float32: "F32", torch.float64: "F64"}
    header, blobs, offset = {}, [], 0
    if metadata:
        header["__metadata__"] = metadata
    for name in sorted(tensors):
        t = tensors[name].detach().cpu().contiguous()
        raw = t.reshape(-1).view(torch.uint8).numpy().tobytes() if t.numel() else b""
        header[name] = {"dtype": codes[t.dtype], "shape": list(t.shape), "data_offsets": [offset, offset + len(raw)]}
        blobs.append(raw)
        offset += len(raw)
    text = json.dumps(header, sort_keys=True, separators=(",", ":")).encode("utf8")
    text += b" " * (-len(text) % 8)
    return struct.pack("<Q", len(text)) + text + b"".join(blobs)


def write_all(out_dir, files):
    """files: [(name, bytes)]. Every file goes to a temporary beside its destination first; they are
    renamed into place only when all are written."""
    temps = []
    try:
        for name, data in files:
            dest = os.path.join(out_dir, name)
            if os.path.isdir(dest):
                fail(f"{dest}: is a directory; cannot write an output there")
            tmp = os.path.join(out_dir, f".{name}.tmp{os.getpid()}")
            temps.append((tmp, dest))
            with open(tmp, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
        for tmp, dest in temps:
            os.replace(tmp, dest)
        temps = []
    except OSError as e:
        fail(f"{e.filename or out_dir}: cannot write: {e.strerror}")
    finally:
        for tmp, _ in temps:
            try:
                os.remove(tmp)
            except OSError:
                pass
