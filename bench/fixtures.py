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


def irregular_boxing_file(out: Path, repeats: int = 10) -> Path:
    """Boxing_Toes' frames repeated ``repeats`` times, spaced as hand edits and concatenated
    or column-padded exports space them: each repeat's last line trimmed of its trailing
    spaces, every 7th line padded (runs of spaces, trailing blanks), every 11th led by a tab
    with tabs between values."""
    text = (SHARED_REAL / "Boxing_Toes.bvh").read_text()
    head, _, body = text.partition("MOTION")
    lines = [ln for ln in body.splitlines()[3:] if ln.strip()]
    rows = []
    for r in range(repeats):
        for i, line in enumerate(lines):
            if i == len(lines) - 1:
                line = line.rstrip()
            elif (i + r) % 7 == 0:
                line = line.replace(" ", "  ", 5) + "  "
            elif (i + r) % 11 == 0:
                line = "\t" + line.replace(" ", " \t")
            rows.append(line)
    frame_time = body.splitlines()[2].split(":", 1)[1].strip()
    out.write_text(f"{head}MOTION\nFrames: {len(rows)}\nFrame Time: {frame_time}\n"
                   + "\n".join(rows) + "\n")
    return out
