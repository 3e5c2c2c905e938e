"""What keeps rebuilds byte-identical across machines: rounding written floats, one thread,
and outputs that do not depend on the CPU's vector units."""

from __future__ import annotations

import copy
import hashlib
import io
import os
import subprocess
import sys
from pathlib import Path

import pyarrow as pa
import pytest
import yaml
from conftest import numpy_vector_features
from rich.console import Console

from pipeline.progress import StageProgress
from pipeline.repro import THREAD_VARIABLES, quantised

ROOT = Path(__file__).resolve().parents[1]


def test_quantised_rounds_floats_and_keeps_every_type():
    t = pa.table({"x": pa.array([0.1234564999, 2.0000004, None], pa.float64()),
                  "y": pa.array([1.2345678, -3e-7, 5.5], pa.float32()),
                  "n": pa.array([1, 2, 3], pa.int32()), "s": ["a", "b", "c"]})
    q = quantised(t)
    assert q.schema == t.schema
    assert q.column("x").to_pylist() == [0.123456, 2.0, None]
    assert q.column("y").to_pylist() == pytest.approx([1.234568, 0.0, 5.5], abs=1e-7)
    assert q.column("n").equals(t.column("n")) and q.column("s").equals(t.column("s"))
    # last-bit noise of the kind that differs between CPUs gives the same bytes
    assert quantised(t, keep=("x",)).column("x").equals(t.column("x"))
    assert quantised(t, columns=("y",)).column("x").equals(t.column("x"))
    noisy = pa.table({"x": pa.array([0.1234564999 * (1 + 4e-16)], pa.float64())})
    assert quantised(noisy).column("x").to_pylist() == [0.123456]


def test_the_cli_pins_one_blas_thread_unless_told_otherwise():
    code = ("import os, pipeline.cli; "
            "print(' '.join(os.environ[v] for v in pipeline.repro.THREAD_VARIABLES))")
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["1"] * len(THREAD_VARIABLES)
    env["OMP_NUM_THREADS"] = "3"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout.split()
    assert out[THREAD_VARIABLES.index("OMP_NUM_THREADS")] == "3"


def _synth_hashes(dest: Path, env: dict[str, str], sort_keys: bool) -> dict[str, str]:
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    cfg = copy.deepcopy(params)
    cfg["synth"]["takes"] = 2  # synth_001 is a take where both feet drift alike (a tie)
    (dest / "params.yaml").write_text(yaml.safe_dump(cfg, sort_keys=sort_keys))
    subprocess.run([str(Path(sys.executable).parent / "ringside"), "synth", "--out", "raw",
                    "--labels", "labels"], cwd=dest, env={**os.environ, **env}, check=True,
                   capture_output=True)
    return {str(p.relative_to(dest)): hashlib.md5(p.read_bytes()).hexdigest()
            for p in sorted(dest.rglob("*")) if p.is_file() and p.name != "params.yaml"}


@pytest.mark.parametrize("sort_keys", [False, True], ids=["default", "reordered"])
def test_synthetic_takes_do_not_depend_on_the_cpus_vector_units(tmp_path, sort_keys):
    """The default takes, and those of params with their keys reordered (other draws)."""
    extra = numpy_vector_features()
    if not extra:
        pytest.skip("this CPU has no vector units beyond numpy's baseline to switch off")
    (tmp_path / "simd").mkdir()
    (tmp_path / "baseline").mkdir()
    with_simd = _synth_hashes(tmp_path / "simd", {}, sort_keys)
    without = _synth_hashes(tmp_path / "baseline",
                            {"NPY_DISABLE_CPU_FEATURES": " ".join(extra)}, sort_keys)
    assert len(with_simd) == 2 * 5 + 1
    assert with_simd == without


def test_progress_off_a_terminal_prints_done_elapsed_and_time_left():
    console = Console(file=io.StringIO(), force_terminal=False, width=200)
    with StageProgress("experiments", 4, "bouts", console=console, every_s=0.0) as p:
        for k in range(4):
            p.advance(f"b{k}")
    lines = console.file.getvalue().splitlines()
    assert lines[0].startswith("experiments: 1/4 bouts, 0:00 elapsed, about 0:00 left")
    assert lines[-1] == "experiments: 4/4 bouts, 0:00 elapsed"
    assert len(lines) == 4  # one per bout at every_s=0, the last without an estimate


def test_progress_reaches_a_count_of_units_never_past_the_total():
    console = Console(file=io.StringIO(), force_terminal=False)
    with StageProgress("bout x", 30, "s planned", console=console, every_s=1e9) as p:
        p.reach(12)
        assert p.done == 12 and p.left_s() is not None
        p.reach(99)
        assert p.done == 30
    assert console.file.getvalue().strip() == "bout x: 30/30 s planned, 0:00 elapsed"
