"""Benchmark inputs built from the real captures in ../shared/data (never copied into the repo)."""

from __future__ import annotations

import copy
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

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


def synthetic_tables(dest: Path, params: Mapping[str, Any], *, through: str = "graph",
                     suggest: bool = False, **synth: Any) -> Path:
    """Synthetic takes (params' ``synth`` section with ``synth`` overriding it) and the data
    stages run on them up to ``through`` (``cluster``, ``interactions`` or ``graph``) in
    ``dest``; returns ``dest``. The tests' small data and the feet bench's fresh seeds.
    ``suggest``: the cluster stage with the label suggester, as ``make run`` has it (its
    prior and committee shape the propagated labels; off, the tests skip training it)."""
    from pipeline.config import config_from_document
    from pipeline.ingest import ingest
    from pipeline.stages import run_cluster, run_features, run_interactions, run_segment, suggester_of
    from pipeline.synth.generate import generate

    cfg = copy.deepcopy(dict(params["synth"]))
    cfg.update(synth)
    generate(cfg, dest / "raw", dest / "labels")
    ingest(dest / "raw", dest / "interim")
    run_features(dest / "interim")
    run_segment(dest / "interim", dest / "labels", params["segment"])
    suggester = suggester_of(config_from_document(params)) if suggest else None
    run_cluster(dest / "interim", dest / "labels", dest / "curated", params["cluster"],
                params["taxonomy"], suggester)
    if through in ("interactions", "graph"):
        run_interactions(dest / "interim", dest / "curated", params["interactions"])
    if through == "graph":
        from planner.stage import run_graph

        run_graph(dest / "interim", dest / "curated", params["graph"])
    return dest
