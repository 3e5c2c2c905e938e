"""``ringside synth``: seeded paired-sparring takes written as real capture folders.

Each take folder gets ``take.yaml``, ``A.bvh``, ``B.bvh`` (centimetres, ZXY channels),
``truth.parquet`` (every frame of both fighters in exactly one segment) and
``truth_responses.parquet`` (every attack with its true answer).
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from pipeline.bvh import write_bvh
from pipeline.errors import RingsideError
from pipeline.io import atomic_writer, write_table
from pipeline.repro import quantised
from pipeline.schemas import SEED_LABELS_SCHEMA, TRUTH_RESPONSES_SCHEMA, TRUTH_SCHEMA
from pipeline.synth import body as bodies
from pipeline.synth.director import Director, Segment
from pipeline.synth.rig import Performer, motion_from_channels
from pipeline.take import write_take_yaml


class SynthError(RingsideError):
    """Synthetic-generator parameters that cannot work; the message names the field."""


def take_rngs(seed: int, takes: int) -> list[np.random.Generator]:
    """One independent generator per take, all derived from the one seed in params.yaml."""
    return [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(takes)]


def take_id(k: int) -> str:
    return f"synth_{k:03d}"


def generate_take(cfg: dict[str, Any], rng: np.random.Generator, tid: str, out: Path,
                  seconds: float, fps: float) -> dict[str, Any]:
    """Generate one take folder; returns its truth tables (as pyarrow tables)."""
    performers = {f: Performer(f, float(cfg["performers"][f]["scale"])) for f in ("A", "B")}
    director = Director(cfg, rng, seconds, start_distance=cfg["range_m"]["preferred"])
    director.run()
    n = int(round(seconds * fps))
    geometry = bodies.centre_and_heading(director, fps, n)
    body_cfg = cfg["body"]
    torsos = {}
    for f in ("A", "B"):
        centre, heading = geometry[f]
        tr = bodies.tracks(director.segments[f], fps, n)
        torsos[f] = bodies.torso(performers[f], centre, heading, tr, fps, body_cfg,
                                 phase=float(rng.uniform(0, 2 * np.pi)))
    folder = Path(out) / tid
    folder.mkdir(parents=True, exist_ok=True)
    for f, o in (("A", "B"), ("B", "A")):
        me, opp = torsos[f], torsos[o]
        segs = director.segments[f]
        hand = bodies.hands(segs, me, opp, fps, body_cfg)
        goals = {id(s): bodies.kick_goal(s, me, opp, fps, body_cfg) for s in segs
                 if s.spec.limb in ("l_foot", "r_foot")}
        foot = bodies.feet(segs, me, fps, body_cfg, goals)
        root, euler = bodies.channels(me, hand, foot, body_cfg, rng)
        write_bvh(motion_from_channels(performers[f], root, euler, 1.0 / fps), folder / f"{f}.bvh")
    truth, responses = truth_tables(director, tid, fps, n)
    write_table(truth, folder / "truth.parquet")  # times are frame / fps: exact anywhere
    # the sampled delays come out of erf/exp, whose last bits vary with the CPU
    write_table(quantised(responses, columns=("delay_s", "sampled_delay_s")),
                folder / "truth_responses.parquet")
    write_take_yaml(folder, {"A": {"file": "A.bvh"}, "B": {"file": "B.bvh"}}, units="auto",
                    synthetic={"seed_stream": tid, "seconds": seconds, "fps": fps})
    return {"truth": truth, "responses": responses}


def _frame_segments(segs: list[Segment], fps: float, n: int) -> list[tuple[Segment, int, int]]:
    """Segments on frames, consecutive guards merged, covering [0, n) exactly."""
    out: list[list] = []
    for seg in segs:
        a, b = int(round(seg.start * fps)), int(round(seg.end * fps))
        if out and out[-1][0].label == "guard" and seg.label == "guard":
            out[-1][2] = b
            continue
        if b <= a:
            continue
        out.append([seg, a, b])
    out[0][1] = 0
    for prev, cur in zip(out, out[1:], strict=False):
        cur[1] = prev[2]
    out[-1][2] = n
    return [(s, a, b) for s, a, b in out if b > a]


def truth_tables(director: Director, tid: str, fps: float, n: int) -> tuple[pa.Table, pa.Table]:
    rows: dict[str, list] = {f.name: [] for f in TRUTH_SCHEMA}
    for f in ("A", "B"):
        for k, (seg, a, b) in enumerate(_frame_segments(director.segments[f], fps, n)):
            seg.segment_id = k
            for name, value in (("take_id", tid), ("fighter", f), ("segment_id", k),
                                ("start_frame", a), ("end_frame", b), ("start_t", a / fps),
                                ("end_t", b / fps), ("label", seg.label),
                                ("category", seg.category)):
                rows[name].append(value)
    truth = pa.Table.from_pydict(rows, schema=TRUTH_SCHEMA)
    rrows: dict[str, list] = {f.name: [] for f in TRUTH_RESPONSES_SCHEMA}
    for r in sorted(director.responses, key=lambda r: (r.attack.start, r.attack.fighter)):
        if r.attack.segment_id < 0:
            continue  # an attack past the end of the take
        defense_ok = r.defense is not None and r.defense.segment_id >= 0
        for name, value in (
                ("take_id", tid), ("attacker", r.attack.fighter),
                ("attack_segment_id", r.attack.segment_id), ("attack_label", r.attack.label),
                ("attack_start_t", int(round(r.attack.start * fps)) / fps),
                ("defender", "B" if r.attack.fighter == "A" else "A"),
                ("defense_segment_id", r.defense.segment_id if defense_ok else None),
                ("defense_label", r.defense.label if defense_ok else None),
                ("delay_s", r.delay_s if defense_ok else None), ("outcome", r.outcome),
                ("sampled_defense_label", r.sampled_defense),
                ("sampled_delay_s", r.sampled_delay_s)):
            rrows[name].append(value)
    return truth, pa.Table.from_pydict(rrows, schema=TRUTH_RESPONSES_SCHEMA)


def seed_labels(truths: list[pa.Table], per_class: int, rng: np.random.Generator) -> pa.Table:
    """A few true segments per label, as an expert's first pass would label them."""
    rows: dict[str, list] = {f.name: [] for f in SEED_LABELS_SCHEMA}
    if per_class > 0 and truths:
        table = pa.concat_tables(truths).to_pandas()
        for label in sorted(table["label"].unique()):
            pool = table[table["label"] == label]
            pick = rng.choice(len(pool), size=min(per_class, len(pool)), replace=False)
            for _, row in pool.iloc[np.sort(pick)].iterrows():
                for name in ("take_id", "fighter", "start_t", "end_t", "label"):
                    rows[name].append(row[name])
                rows["annotator"].append("seed")
    return pa.Table.from_pydict(rows, schema=SEED_LABELS_SCHEMA)


def validate(cfg: dict[str, Any]) -> None:
    required = ("seed", "takes", "seconds", "fps", "offense_defense", "attack_weights",
                "transition_weights", "range_m", "reach_m", "performers", "body")
    missing = [k for k in required if k not in cfg]
    if missing:
        raise SynthError(f"section 'synth' lacks {', '.join(missing)}")
    for attack, table in cfg["offense_defense"].items():
        total = sum(float(v["share"]) for v in table.values())
        if abs(total - 1.0) > 1e-6:
            raise SynthError(f"synth.offense_defense.{attack}: shares sum to "
                             f"{total:.3f}, expected 1")
        for defense, pair in table.items():
            if defense != "none" and float(pair.get("delay_sd_s", 0)) <= 0:
                raise SynthError(f"synth.offense_defense.{attack}.{defense}."
                                 f"delay_sd_s must be positive")
    if cfg["fps"] <= 0 or cfg["seconds"] <= 0 or cfg["takes"] < 1:
        raise SynthError("synth.fps, synth.seconds and synth.takes must be positive")


def generate(cfg: dict[str, Any], out: Path, labels: Path | None,
             progress: Callable[[str], None] | None = None) -> list[str]:
    """Generate ``cfg['takes']`` takes into ``out``; seed labels into ``labels``."""
    validate(cfg)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rngs = take_rngs(int(cfg["seed"]), int(cfg["takes"]) + 1)
    truths, ids = [], []
    for k in range(int(cfg["takes"])):
        tid = take_id(k)
        tables = generate_take(cfg, rngs[k], tid, out, float(cfg["seconds"]), float(cfg["fps"]))
        truths.append(tables["truth"])
        ids.append(tid)
        if progress is not None:
            progress(tid)
    # Take folders left from a run with more takes would be ingested as if they were current.
    for stale in out.glob("synth_*"):
        if stale.is_dir() and stale.name not in ids:
            for p in sorted(stale.rglob("*"), reverse=True):
                p.unlink() if p.is_file() else p.rmdir()
            stale.rmdir()
    if labels is not None:
        table = seed_labels(truths, int(cfg["seed_labels_per_class"]), rngs[-1])
        write_table(table, Path(labels) / "seed_labels.parquet")
    return ids


def switched_off(out: Path, labels: Path | None, raw: Path) -> None:
    """What the synth stage leaves when ``data.raw`` points at other captures: no takes, a
    note in ``out`` and no seed labels (an empty table), so nothing synthetic reaches them."""
    out = Path(out)
    for stale in out.glob("synth_*"):
        if stale.is_dir():
            shutil.rmtree(stale)
    out.mkdir(parents=True, exist_ok=True)
    with atomic_writer(out / "SYNTH_OFF.txt") as fh:
        fh.write(f"The synthetic generator is off: params.yaml data.raw is '{raw}', not '{out}'.\n"
                 f"Set data.raw back to '{out}' to generate the default takes here.\n")
    if labels is not None:
        write_table(seed_labels([], 0, np.random.default_rng(0)), Path(labels) / "seed_labels.parquet")
