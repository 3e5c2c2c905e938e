"""Crowd scenes: many pairs fighting at once, each pair's bout in its own area of the arena.

The scene is laid out before any planning (so bad input fails at once): the arena holds a
grid of areas (discs of ``crowd.area_m``, ``crowd.clearance_m`` apart, so fighters of
different pairs that stay in their areas are never closer than the clearance); the fighters
are placed at random in the arena, paired by proximity, and every pair is given the free area
nearest to it, its bout turned along the line between the two. Each pair's bout is planned
and stitched on its own (a job of the executor, so it runs on any Dask worker), re-centred
and turned into its area; a bout whose fighters leave the area is planned again with the
pair's next seed. The jobs return motions and rows, and the caller writes every file.
"""

from __future__ import annotations

import math
import os
import resource
import socket
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.optimize import linear_sum_assignment
from scipy.spatial.transform import Rotation

from pipeline.bvh import Motion, read_bvh
from pipeline.errors import RingsideError
from pipeline.skeleton import scale_of_stature
from planner.bout import run_bout
from planner.library import ActionLibrary, load_library
from planner.styles import load_rules, style

MAX_FIGHTERS = 10_000  # pairing compares every two fighters: N^2 distances in memory


class CrowdError(RingsideError):
    """A crowd that cannot be laid out or planned; the message names the option."""


@dataclass(frozen=True)
class CrowdSpec:
    """What `ringside crowd` was asked for (metres, seconds)."""

    fighters: int
    arena: tuple[float, float]  # width (x) and depth (z)
    mix: dict[str, float]  # style -> weight
    seconds: float
    seed: int
    clearance_m: float
    area_m: float
    attempts: int


@dataclass(frozen=True)
class Pair:
    """Two fighters and their area: the bout's local +z (A to B) turned by ``theta``."""

    pair: int
    fighters: tuple[int, int]  # fighter numbers (A side, B side)
    styles: tuple[str, str]
    centre: tuple[float, float]  # area centre x, z
    theta: float  # radians about +y
    seeds: tuple[int, ...]  # bout seeds, tried in turn


@dataclass(frozen=True)
class Layout:
    spec: CrowdSpec
    styles: tuple[str, ...]  # per fighter
    start: np.ndarray  # (N, 2) where each fighter was placed before pairing
    pairs: tuple[Pair, ...]


def parse_mix(text: str, known: Sequence[str]) -> dict[str, float]:
    """``"long:2,short:1"`` -> {"long": 2.0, "short": 1.0}; a bare name weighs 1."""
    mix: dict[str, float] = {}
    for part in (p.strip() for p in str(text).split(",")):
        if not part:
            continue
        name, _, weight = part.partition(":")
        name = name.strip()
        if name not in known:
            raise CrowdError(f"--styles: unknown style {name!r}; planner.styles has "
                             f"{', '.join(known)}")
        try:
            w = float(weight) if weight.strip() else 1.0
        except ValueError:
            w = math.nan
        if not (math.isfinite(w) and w > 0):
            raise CrowdError(f"--styles: the weight of {name!r} must be a positive number, "
                             f"found {weight.strip()!r}")
        mix[name] = mix.get(name, 0.0) + w
    if not mix:
        raise CrowdError("--styles: expected style names with weights, e.g. long:2,short:1")
    return mix


def area_centres(arena: tuple[float, float], area_m: float, clearance_m: float) -> np.ndarray:
    """(K, 2) centres of the areas a W x D arena holds: a grid of pitch area + clearance,
    centred, every disc inside the arena."""
    pitch = area_m + clearance_m
    axes = []
    for size in arena:
        n = int(math.floor((size - area_m) / pitch + 1e-9)) + 1 if size >= area_m else 0
        first = (size - (n - 1) * pitch) / 2
        axes.append(first + pitch * np.arange(n))
    gx, gz = np.meshgrid(axes[0], axes[1], indexing="ij")
    return np.stack([gx.ravel(), gz.ravel()], axis=1)


def check_spec(spec: CrowdSpec) -> np.ndarray:
    """The area centres, or a one-line error for a crowd that cannot be laid out."""
    n = spec.fighters
    if not 2 <= n <= MAX_FIGHTERS:
        raise CrowdError(f"--fighters: expected 2 (one pair) to {MAX_FIGHTERS} fighters, "
                         f"found {n}")
    if n % 2:
        raise CrowdError(f"--fighters: {n} is odd, and every fighter fights one opponent, so "
                         f"one fighter would stand without one; use {n - 1} or {n + 1}")
    w, d = spec.arena
    if not (w > 0 and d > 0 and math.isfinite(w) and math.isfinite(d)):
        raise CrowdError(f"--arena: expected width and depth in metres > 0, found {w:g} {d:g}")
    if not 0 < spec.seconds <= 3600:
        raise CrowdError(f"--seconds: expected seconds > 0 and at most 3600, got {spec.seconds:g}")
    if spec.seed < 0:
        raise CrowdError(f"--seed: expected a whole number >= 0, got {spec.seed}")
    centres = area_centres(spec.arena, spec.area_m, spec.clearance_m)
    if len(centres) < n // 2:
        raise CrowdError(
            f"--arena {w:g} {d:g}: holds {len(centres)} pair area(s) of {spec.area_m:g} m "
            f"at a clearance of {spec.clearance_m:g} m (crowd.area_m, crowd.clearance_m), "
            f"{n} fighters need {n // 2}; make it at least {_needed(n // 2, spec)}")
    return centres


def _needed(pairs: int, spec: CrowdSpec) -> str:
    """The smallest arena of the same proportions that holds ``pairs`` areas (5% steps)."""
    w, d = spec.arena
    k = 1.0
    while len(area_centres((w * k, d * k), spec.area_m, spec.clearance_m)) < pairs:
        k *= 1.05
    return f"{w * k:.1f} x {d * k:.1f} m"


def _style_counts(mix: Mapping[str, float], n: int) -> list[str]:
    """``n`` styles in the proportions of ``mix`` (largest remainder, ties by name order)."""
    names = list(mix)
    total = sum(mix.values())
    exact = [mix[s] / total * n for s in names]
    counts = [math.floor(e) for e in exact]
    order = sorted(range(len(names)), key=lambda k: (-(exact[k] - counts[k]), k))
    for k in order[: n - sum(counts)]:
        counts[k] += 1
    return [s for s, c in zip(names, counts, strict=True) for _ in range(c)]


def _pair_by_proximity(points: np.ndarray) -> list[tuple[int, int]]:
    """Greedy matching: the closest two unpaired fighters, again and again (a perfect
    minimum-weight matching would shorten the walk a little; greedy keeps near pairs near)."""
    n = len(points)
    d = np.hypot(*(points[:, None, :] - points[None, :, :]).transpose(2, 0, 1))
    iu, ju = np.triu_indices(n, 1)
    order = np.lexsort((ju, iu, d[iu, ju]))  # ties: by fighter numbers, so it is repeatable
    free = np.ones(n, dtype=bool)
    pairs = []
    for k in order:
        i, j = int(iu[k]), int(ju[k])
        if free[i] and free[j]:
            free[i] = free[j] = False
            pairs.append((i, j))
    return pairs


def lay_out(spec: CrowdSpec) -> Layout:
    """Styles, start places, pairs and their areas: all from ``spec.seed``, before planning."""
    centres = check_spec(spec)
    rng = np.random.default_rng(np.random.SeedSequence([spec.seed, 18]))
    styles = _style_counts(spec.mix, spec.fighters)
    rng.shuffle(styles)
    w, d = spec.arena
    start = np.column_stack([rng.uniform(0, w, spec.fighters), rng.uniform(0, d, spec.fighters)])
    matched = _pair_by_proximity(start)
    mids = np.array([(start[i] + start[j]) / 2 for i, j in matched])
    cost = np.hypot(*(mids[:, None, :] - centres[None, :, :]).transpose(2, 0, 1))
    rows, cols = linear_sum_assignment(cost)  # each pair the area nearest it, none shared
    area = dict(zip(rows.tolist(), cols.tolist(), strict=True))
    pairs = []
    for k, (i, j) in enumerate(matched):
        seeds = np.random.SeedSequence([spec.seed, k]).generate_state(spec.attempts)
        dx, dz = start[j] - start[i]
        pairs.append(Pair(k, (i, j), (styles[i], styles[j]),
                          (float(centres[area[k]][0]), float(centres[area[k]][1])),
                          float(math.atan2(dx, dz)), tuple(int(s) >> 1 for s in seeds)))
    return Layout(spec, tuple(styles), start, tuple(pairs))


# -- one pair's job (runs on a worker)

@dataclass(frozen=True)
class PairJob:
    pair: Pair
    seconds: float
    area_m: float
    curated: str
    raw: str
    planner: dict[str, Any]
    blend_s: float
    skeletons: dict[str, dict[str, str]] | None
    feet: dict[str, Any] | None = None  # export.feet: planted feet held, as in `ringside bout`


@dataclass
class PairResult:
    pair: Pair
    seed: int  # the bout seed used
    attempts: int
    steps: pd.DataFrame  # the bout's rows in arena coordinates
    motions: dict[str, Motion]  # "A", "B" in arena coordinates
    roots: np.ndarray  # (2, F, 2) both root ground tracks in metres (arena)
    summary: dict[str, Any]
    seconds: float  # planning and stitching, wall clock
    worker: str
    peak_mb: float  # the worker process's peak memory when the job ended


@lru_cache(maxsize=4)
def _library(curated: str) -> ActionLibrary:
    return load_library(Path(curated))


def plan_pair(job: PairJob) -> PairResult:
    """Plan and stitch one pair's bout, re-planned with the next seed while its fighters
    leave their area; the result placed in the arena."""
    from planner.export import export_bvh

    t0 = time.perf_counter()
    p = job.pair
    lib = _library(job.curated)
    rules = load_rules(job.planner)
    styles = (style(job.planner, p.styles[0]), style(job.planner, p.styles[1]))
    radius = job.area_m / 2
    closest = math.inf
    for seed in p.seeds:
        bout = run_bout(lib, styles, rules, job.seconds, seed, bout_id=f"pair_{p.pair:03d}")
        planned = np.concatenate([bout.track[:, 1:3], bout.track[:, 4:6]])
        if _reach(planned)[0] > radius:  # the plan alone leaves the area: no need to stitch
            closest = min(closest, _reach(planned)[0])
            continue
        with tempfile.TemporaryDirectory(prefix="ringside-crowd-") as tmp:
            clips = export_bvh(bout, Path(job.raw), Path(job.curated), Path(tmp),
                               job.blend_s, skeletons=job.skeletons, feet=job.feet)
            motions = {f: read_bvh(Path(tmp) / f"{f}.bvh") for f in ("A", "B")}
        reach, mid = _reach(np.concatenate([_root_ground(motions[f]) for f in ("A", "B")]))
        closest = min(closest, reach)
        if reach <= radius:
            break
    else:
        raise CrowdError(f"pair {p.pair}: none of {len(p.seeds)} bouts stayed within its "
                         f"{job.area_m:g} m area (the closest spanned {2 * closest:.1f} m); raise "
                         f"crowd.area_m or crowd.attempts")
    cx, cz = p.centre
    placed = {f: place_motion(m, p.theta, mid, (cx, cz)) for f, m in motions.items()}
    table = bout.table()
    x, z = _turn(table["x"].to_numpy() - mid[0], table["z"].to_numpy() - mid[1], p.theta)
    table["x"], table["z"] = x + cx, z + cz
    table["yaw"] = _wrap_deg(table["yaw"].to_numpy() + math.degrees(p.theta))
    src = {f: iter(clips[f]) for f in clips}
    rows = [next(src[f]) for f in table["fighter"]]
    table["source_take"] = [r[0] for r in rows]
    table["source_segment"] = [int(r[1]) for r in rows]
    placed_roots = np.stack([_root_ground(placed[f]) for f in ("A", "B")])
    s = bout.summary
    summary = {"hits": s["hits"], "defenses": s["defenses"], "attacks": s["attacks"],
               "nodes": s["nodes"], "decisions": s["decisions"],
               "mean_distance_m": s["mean_distance_m"], "search_s": s["search_s"]}
    return PairResult(p, seed, p.seeds.index(seed) + 1, table, placed, placed_roots,
                      summary, time.perf_counter() - t0, _worker(), _peak_mb())


def _worker() -> str:
    """Who ran the job: the Dask worker's address, else host and process."""
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


def _peak_mb() -> float:
    """The process's peak resident memory so far (ru_maxrss is in KiB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _reach(points: np.ndarray) -> tuple[float, np.ndarray]:
    """The radius and centre of the circle about the bounding box's centre holding ``points``."""
    mid = (points.min(axis=0) + points.max(axis=0)) / 2
    return float(np.hypot(*(points - mid).T).max()), mid


def _turn(x: np.ndarray, z: np.ndarray, theta: float) -> tuple[np.ndarray, np.ndarray]:
    """Ground vectors turned by ``theta`` about +y (the convention of pipeline.geometry)."""
    c, s = math.cos(theta), math.sin(theta)
    return c * x + s * z, -s * x + c * z


def _wrap_deg(a: np.ndarray) -> np.ndarray:
    return (a + 180.0) % 360.0 - 180.0


def _root_layout(m: Motion) -> tuple[list[int], list[int], str]:
    chans = m.channels[0]
    base = int(m.channel_offsets[0])
    pos = [base + chans.index(f"{a}position") for a in "XYZ"]
    rot = [k for k, c in enumerate(chans) if c.endswith("rotation")]
    return pos, [base + k for k in rot], "".join(chans[k][0] for k in rot)


def _scale(m: Motion) -> float:
    pos = m.positions()
    return scale_of_stature(float(np.median(pos[:, :, 1].max(axis=1) - pos[:, :, 1].min(axis=1))))


def _root_ground(m: Motion) -> np.ndarray:
    """(F, 2) the root's ground position in metres."""
    (px, _, pz), _, _ = _root_layout(m)
    scale = _scale(m)
    return np.column_stack([(m.frames[:, px] + m.offsets[0][0]) * scale,
                            (m.frames[:, pz] + m.offsets[0][2]) * scale])


def place_motion(m: Motion, theta: float, origin: np.ndarray | Sequence[float],
                 to: Sequence[float]) -> Motion:
    """``m`` moved so ground point ``origin`` (metres) lands on ``to`` and turned by ``theta``
    about +y there: root position and rotation rewritten, the rest of the rig untouched."""
    import dataclasses

    (px, _, pz), rot, order = _root_layout(m)
    scale = _scale(m)
    f = m.frames.copy()
    gx = (f[:, px] + m.offsets[0][0]) * scale - origin[0]
    gz = (f[:, pz] + m.offsets[0][2]) * scale - origin[1]
    nx, nz = _turn(gx, gz, theta)
    f[:, px] = (nx + to[0]) / scale - m.offsets[0][0]
    f[:, pz] = (nz + to[1]) / scale - m.offsets[0][2]
    turn = Rotation.from_rotvec([0.0, theta, 0.0])
    f[:, rot] = (turn * Rotation.from_euler(order, f[:, rot], degrees=True)).as_euler(
        order, degrees=True)
    return dataclasses.replace(m, frames=f)
