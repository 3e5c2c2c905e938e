"""When strikes land and with which limb, against the synthetic truth.

The generator lands every strike at a set share of its duration (``pipeline.synth.repertoire``)
with a set limb. For each of the actions table's attacks that covers a true strike (more
than half of the segment), the error of its ``impact_t``; for each true strike, whether
``pipeline.descriptors.segment_geometry`` guesses its limb (what an attack label without a
taxonomy limb gets). Kicks and punches apart. README "Quality, measured".

    python -m bench.impacts --data data          # the tables `make run` builds
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline.descriptors import segment_geometry
from pipeline.synth.repertoire import REPERTOIRE

LATE_S = 0.15  # an impact this far off is a different moment of the strike


def _fighter(table: pd.DataFrame, fighter: str) -> pd.DataFrame:
    return table[table["fighter"] == fighter].sort_values("frame").reset_index(drop=True)


def impacts(data: Path) -> dict[str, Any]:
    """The figures over every take under ``data/raw`` that has a ``truth.parquet``."""
    acts = pd.read_parquet(data / "curated" / "actions.parquet")
    rows, guesses = [], []
    for truth_path in sorted((data / "raw").glob("*/truth.parquet")):
        take = truth_path.parent.name
        truth = pd.read_parquet(truth_path)
        truth = truth[truth["category"] == "attack"]
        feats = pd.read_parquet(data / "interim" / "features" / f"{take}.parquet")
        frames = pd.read_parquet(data / "interim" / "frames" / f"{take}.parquet")
        for fighter, true in truth.groupby("fighter"):
            true = true.reset_index(drop=True)
            geo = segment_geometry(_fighter(feats, fighter), _fighter(frames, fighter), true)
            guesses += [(lab, g) for lab, g in zip(true["label"], geo["limb_guess"], strict=True)]
            mine = acts[(acts["take_id"] == take) & (acts["fighter"] == fighter)
                        & (acts["category"] == "attack")]
            for a in mine.itertuples():
                overlap = (np.minimum(true["end_t"], a.end_t)
                           - np.maximum(true["start_t"], a.start_t))
                if overlap.max() <= 0.5 * (a.end_t - a.start_t):
                    continue
                t = true.loc[overlap.idxmax()]
                lands = t.start_t + REPERTOIRE[t.label].impact * (t.end_t - t.start_t)
                rows.append((str(t.label), float(a.impact_t - lands)))
    out: dict[str, Any] = {"data": str(data)}
    for kind, is_kick in (("kicks", True), ("punches", False)):
        err = np.abs([e for lab, e in rows if lab.endswith("kick") == is_kick])
        right = [REPERTOIRE[lab].limb == g for lab, g in guesses
                 if lab.endswith("kick") == is_kick]
        out[kind] = {
            "strikes": len(err),
            "impact_error_median_s": round(float(np.median(err)), 3) if len(err) else None,
            "impact_error_p90_s": round(float(np.quantile(err, 0.9)), 3) if len(err) else None,
            f"share_off_by_more_than_{LATE_S:g}_s": round(float((err > LATE_S).mean()), 3)
            if len(err) else None,
            "limb_guess_right": round(float(np.mean(right)), 3) if right else None,
            "true_strikes": len(right)}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("data"))
    print(json.dumps(impacts(parser.parse_args().data)))


if __name__ == "__main__":
    main()
