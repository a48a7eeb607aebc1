"""What sweep_decision_table.py and measure_targets.py share: running `quadfx-sim run` for its
summary JSON, checking the executable, and writing outputs atomically (temporary file + rename,
so an interrupted run never leaves a half-written table)."""
import json
import os
import subprocess
import sys
import tempfile


def require_executable(path, tool):
    """Exits with a clear message unless path is an executable file."""
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        sys.exit(f"{tool}: {path} is not an executable (build the host preset first)")


def run_summary(sim, args):
    """`sim run ARGS... --json`: the summary as a dict; RuntimeError with the command and its
    stderr when it fails."""
    cmd = [sim, "run", *args, "--json"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.strip()}")
    return json.loads(proc.stdout)


def write_atomic(path, write, newline=None):
    """Calls write(file) on a temporary file beside path, then renames it over path."""
    with tempfile.NamedTemporaryFile("w", dir=os.path.dirname(os.path.abspath(path)), delete=False,
                                     suffix=".tmp", newline=newline) as f:
        write(f)
    os.replace(f.name, path)
