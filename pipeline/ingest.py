"""Ingest: take folders -> ``frames/<take>.parquet``, canonical joints in metres, one world frame.

Per fighter: read the BVH, forward kinematics, map onto the canonical joints, convert units,
put the floor (lowest ankle/toe over the take) at y = 0, then apply the take's yaw and
translation. Both fighters are resampled to one rate so opponent-relative features line up.
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from pipeline.bvh import BVHError, BVHWarning, Motion, read_bvh
from pipeline.executor import map_jobs
from pipeline.io import remove_temporaries, write_json, write_table
from pipeline.repro import quantised
from pipeline.schemas import FRAMES_SCHEMA
from pipeline.skeleton import (
    CANONICAL_JOINTS,
    UNIT_SCALE,
    SkeletonError,
    facing_yaw_deg,
    guess_units,
    resolve_joint_map,
)
from pipeline.take import FIGHTERS, FighterSpec, TakeError, TakeSpec, discover_takes, load_take

FLOOR_JOINTS = ("l_ankle", "l_toe", "r_ankle", "r_toe")
MIN_FRAMES = 2  # velocities (features) need two frames


@dataclass
class FighterFrames:
    """One fighter's canonical joint positions (F, 19, 3) in metres, at ``frame_time``."""

    positions: np.ndarray
    frame_time: float
    units: str
    warnings: list[str] = field(default_factory=list)

    @property
    def yaw_deg(self) -> np.ndarray:
        return facing_yaw_deg(self.positions)


def yaw_matrix(yaw_deg: float) -> np.ndarray:
    """Rotation about +y by ``yaw_deg``: a heading psi becomes psi + yaw_deg."""
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def select_performer(motion: Motion, root: int, *, source: str) -> list[int]:
    """Joint indices of one performer: the hierarchy under ROOT number ``root``."""
    roots = motion.roots
    if root >= len(roots):
        raise TakeError(f"{source}: root {root} requested but the file has {len(roots)} ROOT "
                        f"hierarchies")
    return motion.subtree(roots[root])


def canonical_fighter(motion: Motion, spec: FighterSpec, *, root: int, units: str,
                      joint_map: Mapping[str, str] | None, place: bool = True,
                      world: np.ndarray | None = None) -> FighterFrames:
    """Canonical positions of one performer of ``motion``, in metres, floor at y = 0
    (``world``: ``motion.positions()`` if the caller already has them)."""
    source = str(spec.file)
    if motion.n_frames == 0:
        raise TakeError(f"{source}: no motion frames; a fighter needs at least {MIN_FRAMES}")
    joints = select_performer(motion, root, source=source)
    names = [motion.joint_names[j] for j in joints]
    index = resolve_joint_map(names, joint_map, source=source)
    world = motion.positions() if world is None else world
    canon = world[:, [joints[index[c]] for c in CANONICAL_JOINTS]]
    notes: list[str] = []
    if units == "auto":
        guess = guess_units(canon, source=source)
        units = guess.units
        notes.append(f"{source}: units guessed as {units} (head {guess.stature:.3g} above feet)")
    canon = canon * UNIT_SCALE[units]
    floor_idx = [CANONICAL_JOINTS.index(j) for j in FLOOR_JOINTS]
    if canon.shape[0]:
        canon[:, :, 1] -= canon[:, floor_idx, 1].min()
    if place:
        canon = canon @ yaw_matrix(spec.yaw_deg).T + np.asarray(spec.translate)
    return FighterFrames(canon, motion.frame_time, units, notes)


def resample(positions: np.ndarray, frame_time: float, target_frame_time: float,
             n_target: int) -> np.ndarray:
    """Linear resampling of (F, J, 3) positions onto ``n_target`` frames at the target rate."""
    t_src = np.arange(positions.shape[0]) * frame_time
    t_dst = np.arange(n_target) * target_frame_time
    flat = positions.reshape(positions.shape[0], -1)
    out = np.empty((n_target, flat.shape[1]))
    for k in range(flat.shape[1]):
        out[:, k] = np.interp(t_dst, t_src, flat[:, k])
    return out.reshape(n_target, *positions.shape[1:])


def joint_map_of(take: TakeSpec, skeletons: Mapping[str, Mapping[str, str]] | None
                 ) -> Mapping[str, str] | None:
    """The joint map the take names (None for ``skeleton: auto``); an unknown name is an error."""
    skeletons = skeletons or {}
    if take.skeleton == "auto":
        return None
    if take.skeleton not in skeletons:
        raise TakeError(f"{take.folder / 'take.yaml'}: field 'skeleton': no joint map named "
                        f"{take.skeleton!r} under 'skeletons' in params.yaml (have: "
                        f"{', '.join(skeletons) or 'none'})")
    return skeletons[take.skeleton]


def load_fighters(take: TakeSpec, skeletons: Mapping[str, Mapping[str, str]] | None = None,
                  *, place: bool = True) -> dict[str, FighterFrames]:
    """Both fighters of a take as canonical positions in metres (placed unless ``place=False``)."""
    joint_map = joint_map_of(take, skeletons)
    motions: dict[Path, Motion] = {}
    out: dict[str, FighterFrames] = {}
    shared = take.fighters["A"].file == take.fighters["B"].file
    for fid in FIGHTERS:
        spec = take.fighters[fid]
        if spec.file not in motions:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", BVHWarning)  # kept on Motion.warnings instead
                motions[spec.file] = read_bvh(spec.file)
        motion = motions[spec.file]
        root = take.root_of(fid)
        if spec.root is None and not shared and len(motion.roots) > 1:
            raise TakeError(f"{take.folder / 'take.yaml'}: field 'fighters.{fid}.root': "
                            f"{spec.file.name} holds {len(motion.roots)} ROOT hierarchies; "
                            f"say which one is fighter {fid}")
        ff = canonical_fighter(motion, spec, root=root, units=take.units, joint_map=joint_map,
                               place=place)
        ff.warnings[:0] = list(motion.warnings)
        out[fid] = ff
    return out


def take_seconds(take: TakeSpec) -> float:
    """How long the take lasts once ingested (its shorter fighter), from its BVH files."""
    motions: dict[Path, Motion] = {}
    for spec in take.fighters.values():
        if spec.file not in motions:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", BVHWarning)
                motions[spec.file] = read_bvh(spec.file)
    return min(m.n_frames * m.frame_time for m in motions.values())


def take_table(take: TakeSpec, fighters: dict[str, FighterFrames]) -> tuple[pa.Table, list[str]]:
    """The frames table of one take: both fighters on one clock at the take's rate."""
    notes: list[str] = []
    a, b = fighters["A"], fighters["B"]
    frame_time = 1.0 / take.fps if take.fps else a.frame_time
    durations = {fid: ff.positions.shape[0] * ff.frame_time for fid, ff in fighters.items()}
    duration = min(durations.values())
    n = int(math.floor(duration / frame_time + 1e-9))
    if n < MIN_FRAMES:
        short = min(durations, key=lambda f: durations[f])
        raise TakeError(f"{take.folder / 'take.yaml'}: fighter {short} "
                        f"({take.fighters[short].file.name}) has {fighters[short].positions.shape[0]}"
                        f" frame(s), {n} at the take's rate; a take needs at least {MIN_FRAMES}")
    if abs(durations["A"] - durations["B"]) > max(a.frame_time, b.frame_time):
        notes.append(f"{take.take_id}: fighters last {durations['A']:.2f} s and "
                     f"{durations['B']:.2f} s; both are cut to {n * frame_time:.2f} s")
    columns: dict[str, list[np.ndarray]] = {f.name: [] for f in FRAMES_SCHEMA}
    for fid in FIGHTERS:
        ff = fighters[fid]
        if math.isclose(ff.frame_time, frame_time, rel_tol=1e-9):
            pos = ff.positions[:n]
        else:
            notes.append(f"{take.take_id}: fighter {fid} resampled from {1 / ff.frame_time:.4g} "
                         f"to {1 / frame_time:.4g} fps")
            pos = resample(ff.positions, ff.frame_time, frame_time, n)
        count = pos.shape[0]
        columns["take_id"].append(np.full(count, take.take_id, dtype=object))
        columns["fighter"].append(np.full(count, fid, dtype=object))
        columns["frame"].append(np.arange(count, dtype=np.int32))
        columns["t"].append(np.arange(count) * frame_time)
        pelvis = pos[:, CANONICAL_JOINTS.index("pelvis")]
        columns["root_x"].append(pelvis[:, 0])
        columns["root_z"].append(pelvis[:, 2])
        columns["root_yaw"].append(facing_yaw_deg(pos))
        for j, name in enumerate(CANONICAL_JOINTS):
            for axis, letter in enumerate("xyz"):
                columns[f"{name}_{letter}"].append(pos[:, j, axis])
    arrays = [pa.array(np.concatenate(columns[f.name]), type=f.type) for f in FRAMES_SCHEMA]
    return pa.Table.from_arrays(arrays, schema=FRAMES_SCHEMA), notes


@dataclass
class IngestReport:
    takes_read: int = 0
    frames: int = 0
    warnings: list[str] = field(default_factory=list)
    failed: list[dict[str, str]] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {"takes_read": self.takes_read, "frames": self.frames,
                "warnings": self.warnings, "failed": self.failed}


# Errors that mean "this take is bad", reported per take; anything else is a bug and propagates.
TAKE_ERRORS = (BVHError, TakeError, SkeletonError)


def ingest_one(folder: Path, frames_dir: Path,
               skeletons: Mapping[str, Mapping[str, str]] | None = None) -> tuple[int, list[str]]:
    """Ingest one take folder into ``frames_dir/<take>.parquet``; returns (rows, warnings)."""
    take = load_take(folder)
    fighters = load_fighters(take, skeletons)
    try:
        table, notes = take_table(take, fighters)
    except MemoryError:
        raise TakeError(f"{folder / 'take.yaml'}: not enough memory to resample this take "
                        f"at {take.fps or 1 / fighters['A'].frame_time:g} fps; lower 'fps'") from None
    # t stays exact (frame * frame time): later stages turn it back into a frame rate
    write_table(quantised(table, keep=("t",)), Path(frames_dir) / f"{take.take_id}.parquet")
    return table.num_rows, [w for ff in fighters.values() for w in ff.warnings] + notes


def ingest(raw: Path, out: Path, *, skeletons: Mapping[str, Mapping[str, str]] | None = None,
           strict: bool = False, jobs: int = 1,
           progress: Callable[[str], None] | None = None) -> IngestReport:
    """Ingest every take under ``raw`` into ``out/frames``; writes ``out/ingest_report.json``.

    A bad take is recorded in the report and skipped, unless ``strict``; then its error is
    raised after nothing else has been written for it.
    """
    folders = discover_takes(raw)
    if not folders:
        raise TakeError(f"{raw}: no take folders found (expected sub-folders holding take.yaml)")
    frames_dir = Path(out) / "frames"
    frames_dir.mkdir(parents=True, exist_ok=True)
    report = IngestReport()
    work = functools.partial(ingest_one, frames_dir=frames_dir, skeletons=skeletons)
    results = map_jobs(work, folders, jobs=jobs, names=[f.name for f in folders],
                        catch=TAKE_ERRORS, progress=progress)
    for folder, result in zip(folders, results, strict=True):
        if isinstance(result, BaseException):
            if strict:
                raise result
            report.failed.append({"take": folder.name, "error": str(result)})
        else:
            rows, notes = result
            report.takes_read += 1
            report.frames += rows
            report.warnings.extend(notes)
    # Frames of takes that no longer exist (or now fail) would be read downstream: remove them.
    keep = {f.name for f in folders} - {f["take"] for f in report.failed}
    for stale in frames_dir.glob("*.parquet"):
        if stale.stem not in keep:
            stale.unlink()
    remove_temporaries(frames_dir)
    write_json(report.as_dict(), Path(out) / "ingest_report.json")
    return report
