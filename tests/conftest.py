from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

# The real captures live in ../shared/data beside the repository (never copied into it).
SHARED = Path(os.environ.get("RINGSIDE_SHARED_DATA",
                             Path(__file__).resolve().parents[2] / "shared" / "data"))
REAL = SHARED / "real"
REFERENCE = SHARED / "reference"
REAL_FILES = ["Boxing_Toes", "dataset-1_punch_normal_001", "dataset-1_kick_normal_001"]


def numpy_vector_features() -> list[str]:
    """The features numpy dispatches on beyond its baseline that this CPU has: switched off
    (``NPY_DISABLE_CPU_FEATURES``), numpy runs its baseline kernels, another CPU's last bits."""
    from numpy._core import _multiarray_umath as umath  # numpy's own record (private)

    return [f for f in umath.__cpu_dispatch__ if umath.__cpu_features__.get(f)]


@pytest.fixture(autouse=True)
def app_served_locally():
    """AppTest runs no server: tell the app it is served on 127.0.0.1 (its single-user mode),
    as `make app` does; tests of the exposed mode set another address themselves."""
    from streamlit import config

    config.set_option("server.address", "127.0.0.1")
    yield
    config.set_option("server.address", "127.0.0.1")


@pytest.fixture(autouse=True)
def main_module_kept():
    """AppTest runs the app script as ``__main__`` and leaves it there; a process spawned
    later (a Dask worker) would then run the app script as its own main: put ours back."""
    main = sys.modules["__main__"]
    yield
    sys.modules["__main__"] = main


@pytest.fixture(scope="session")
def real_dir() -> Path:
    if not REAL.is_dir():
        pytest.fail(f"the real captures are expected in {REAL} (shared/data beside the repo, "
                    f"or set RINGSIDE_SHARED_DATA)")
    return REAL


def build_small_data(dest: Path, *, takes: int, seconds: float, through: str = "interactions",
                     **synth) -> Path:
    """Default params, a few short synthetic takes, the data stages run up to ``through``
    (``cluster``, ``interactions`` or ``graph``) in ``dest``; returns ``dest``."""
    import yaml

    from bench.fixtures import synthetic_tables

    params = yaml.safe_load((Path(__file__).resolve().parents[1] / "params.yaml").read_text())
    return synthetic_tables(dest, params, through=through, takes=takes, seconds=seconds,
                            **synth)
