from __future__ import annotations

import os
from pathlib import Path

import pytest

# The real captures live in ../shared/data beside the repository (never copied into it).
SHARED = Path(os.environ.get("RINGSIDE_SHARED_DATA",
                             Path(__file__).resolve().parents[2] / "shared" / "data"))
REAL = SHARED / "real"
REFERENCE = SHARED / "reference"
REAL_FILES = ["Boxing_Toes", "dataset-1_punch_normal_001", "dataset-1_kick_normal_001"]


@pytest.fixture(scope="session")
def real_dir() -> Path:
    if not REAL.is_dir():
        pytest.fail(f"the real captures are expected in {REAL} (shared/data beside the repo, "
                    f"or set RINGSIDE_SHARED_DATA)")
    return REAL
