"""What sweep_decision_table.py and measure_targets.py share: running `quadfx-sim run` for its
summary JSON, running a grid through `quadfx-sim sweep` (the one runner: threads, progress,
resume) and reading its rows, checking the executable, and writing outputs atomically
(temporary file + rename, so an interrupted run never leaves a half-written table)."""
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


def sweep(sim, grid, rows_path, jobs):
    """`sim sweep` over grid (a dict, host_sim/src/sweep.hpp) into rows_path (JSON lines; cells
    already there are skipped); returns the rows' summaries. RuntimeError when the sweep fails."""
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(grid, f)
    try:
        proc = subprocess.run([sim, "sweep", f.name, "--out", rows_path, "--jobs", str(jobs)])
    finally:
        os.unlink(f.name)
    if proc.returncode != 0:
        raise RuntimeError(f"{sim} sweep failed ({proc.returncode}); the rows so far are in {rows_path}")
    return read_rows(rows_path)


def read_rows(rows_path):
    """The summaries of a sweep's rows file, one per cell."""
    out = {}
    with open(rows_path) as f:
        for n, line in enumerate(f, 1):
            if line.strip():
                try:
                    row = json.loads(line)
                    out.setdefault(row["cell"], row["summary"])
                except (ValueError, KeyError) as e:
                    raise RuntimeError(f"{rows_path}:{n}: not a sweep row ({e})")
    return list(out.values())
