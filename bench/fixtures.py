"""Benchmark inputs built from the real captures in ../shared/data (never copied into the repo)."""

from __future__ import annotations

import os
from pathlib import Path

SHARED_REAL = Path(os.environ.get("RINGSIDE_SHARED_DATA",
                                  Path(__file__).resolve().parents[2] / "shared" / "data")) / "real"


def long_boxing_file(out: Path, repeats: int = 10) -> Path:
    """Boxing_Toes with its motion lines repeated ``repeats`` times and a header that agrees."""
    text = (SHARED_REAL / "Boxing_Toes.bvh").read_text()
    head, _, body = text.partition("MOTION")
    lines = [ln for ln in body.splitlines()[3:] if ln.strip()]
    motion = "\n".join(lines * repeats)
    frame_time = body.splitlines()[2].split(":", 1)[1].strip()
    out.write_text(f"{head}MOTION\nFrames: {len(lines) * repeats}\nFrame Time: {frame_time}\n"
                   f"{motion}\n")
    return out
