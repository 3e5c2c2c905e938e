"""Automatic action boundaries, overridden wherever annotators have placed their own.

The detector works on an *activity* signal: upper-body joint speed in the fighter's facing
frame, plus root speed and turning rate, plus how far the upper body and pelvis are from
the fighter's neutral (median) pose. Fighters pass through a near-neutral, near-still pose
between actions, so boundaries are (a) local minima of the smoothed activity below a
threshold and (b) the two ends of every rest interval. Both stop short of the within-action
pauses (a fist held at full extension is far from the neutral pose).

Chosen by measurement against the generator's truth (``python -m bench.segment_methods``):
on the first default take the minima and rest edges alone reach boundary F1 0.97 at
+-0.1 s in 6 ms per take; ruptures' KernelCPD (rbf kernel, PELT) reaches at best 0.55 on the
same signal and 0.49 on the upper-body velocities, at 0.8-2 s per take and quadratic cost in
its length.
A third kind of boundary: the root speed collapsing within a few frames while the upper body
is near its neutral pose, which is how a defense cutting a step short looks (F1 0.974 ->
0.985 on the default takes; the deviation gate keeps out the end of a strike's step-in).
Turning is left out of the activity on purpose: fighters turn to follow the opponent all
through their guard, and counting it put most false boundaries inside guards (F1 0.91 -> 0.97).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.ndimage import uniform_filter1d
from scipy.signal import argrelmin, find_peaks
from sklearn.base import BaseEstimator

from pipeline.features import position_columns, velocity_columns
from pipeline.skeleton import CANONICAL_JOINTS

UPPER_BODY = ("spine", "chest", "neck", "head", "l_shoulder", "l_elbow", "l_wrist",
              "r_shoulder", "r_elbow", "r_wrist")


def activity_components(features: pd.DataFrame) -> dict[str, np.ndarray]:
    """One fighter's per-frame motion measures: upper-body joint speed (m/s), upper-body
    distance from its median pose (m), pelvis height change (m), root speed (m/s) and turning
    rate (deg/s / 100)."""
    n = len(features)
    up = [CANONICAL_JOINTS.index(j) for j in UPPER_BODY]
    vel = features[velocity_columns()].to_numpy(np.float64).reshape(n, -1, 3)
    pos = features[position_columns()].to_numpy(np.float64).reshape(n, -1, 3)
    neutral = np.median(pos, axis=0)
    return {
        "speed": np.sqrt((vel[:, up] ** 2).sum(axis=2).mean(axis=1)),
        "deviation": np.sqrt(((pos[:, up] - neutral[up]) ** 2).sum(axis=2).mean(axis=1)),
        "pelvis": np.abs(pos[:, 0, 1] - neutral[0, 1]),
        "root": np.hypot(features["root_v_lateral"].to_numpy(), features["root_v_forward"].to_numpy()),
        "yaw": np.abs(features["yaw_rate"].to_numpy()) / 100.0,
    }


def activity_signal(features: pd.DataFrame, *, pose_weight: float = 5.0,
                    root_weight: float = 0.7, yaw_weight: float = 0.0,
                    pelvis_weight: float = 5.0) -> np.ndarray:
    """One fighter's per-frame activity (arbitrary units, about 0 at rest) from its features."""
    c = activity_components(features)
    return (c["speed"] + root_weight * c["root"] + yaw_weight * c["yaw"]
            + pose_weight * c["deviation"] + pelvis_weight * c["pelvis"])


def stature_of(features: pd.DataFrame) -> float:
    """The fighter's standing height (m): the median height of its head (feet are on y = 0)."""
    return max(float(np.median(features["p_head_y"].to_numpy(np.float64))), 1e-6)


def _limb_length(pos: np.ndarray, chain: tuple[str, ...]) -> float:
    ix = [CANONICAL_JOINTS.index(j) for j in chain]
    return float(sum(np.median(np.linalg.norm(pos[:, a] - pos[:, b], axis=1))
                     for a, b in zip(ix[:-1], ix[1:], strict=True)))


def limb_signals(features: pd.DataFrame) -> dict[str, np.ndarray]:
    """Per frame, in units of the fighter's stature and limb lengths (so any performer and
    frame rate compare): ``<side>_hand_speed`` (wrist speed relative to the pelvis while the
    arm extends, statures/s, 0 while it retracts), ``<side>_hand_reach`` (shoulder to wrist
    over the arm's length), ``<side>_foot_speed`` (toe speed relative to the pelvis,
    statures/s) and ``<side>_foot_height`` (toe height, statures)."""
    n = len(features)
    pos = features[position_columns()].to_numpy(np.float64).reshape(n, -1, 3)
    vel = features[velocity_columns()].to_numpy(np.float64).reshape(n, -1, 3)
    ix = CANONICAL_JOINTS.index
    stature = stature_of(features)
    rel_speed = np.linalg.norm(vel - vel[:, [ix("pelvis")]], axis=2) / stature
    out: dict[str, np.ndarray] = {}
    for side in "lr":
        sh, wr, toe = ix(f"{side}_shoulder"), ix(f"{side}_wrist"), ix(f"{side}_toe")
        arm = _limb_length(pos, (f"{side}_shoulder", f"{side}_elbow", f"{side}_wrist"))
        reach = np.linalg.norm(pos[:, wr] - pos[:, sh], axis=1) / max(arm, 1e-6)
        out[f"{side}_hand_speed"] = rel_speed[:, wr] * (
            np.gradient(reach) > 0 if n > 1 else np.zeros(n, bool))
        out[f"{side}_hand_reach"] = reach
        out[f"{side}_foot_speed"] = rel_speed[:, toe]
        out[f"{side}_foot_height"] = pos[:, toe, 1] / stature
    return out


def strike_frames(features: pd.DataFrame, fps: float, *, punch_speed: float = 1.5,
                  reach: float = 0.9, kick_speed: float = 4.0, kick_height: float = 0.2,
                  window_s: float = 0.8) -> list[tuple[int, str]]:
    """Impact frames of one fighter's strikes, with the striking limb, from end-effector speed
    peaks (``limb_signals``): a wrist moving outwards faster than ``punch_speed`` that then
    reaches ``reach`` of the arm's length (impact: the farthest reach), or a toe faster than
    ``kick_speed`` lifted above ``kick_height`` (impact: the highest point). Speeds are
    relative to the pelvis, so stepping is no strike; an arm swinging to balance a kick
    (within ``window_s``) is no punch. Sorted by frame."""
    n = len(features)
    if n < 5:
        return []
    sig = limb_signals(features)
    # Out and back are two speed peaks of one strike: half an out-and-back apart at least.
    near, gap = max(1, int(round(0.3 * fps))), max(1, int(round(0.15 * fps)))
    kicks: list[tuple[int, str]] = []
    for side in "lr":
        height = sig[f"{side}_foot_height"]
        peaks, _ = find_peaks(sig[f"{side}_foot_speed"], height=kick_speed, distance=gap)
        for p in peaks:
            a, b = max(0, p - near), min(n, p + near + 1)
            top = a + int(np.argmax(height[a:b]))
            if height[top] >= kick_height:
                kicks.append((top, f"{side}_foot"))
    punches: list[tuple[int, str]] = []
    balance = int(round(window_s * fps))
    for side in "lr":
        extension = sig[f"{side}_hand_reach"]
        peaks, _ = find_peaks(sig[f"{side}_hand_speed"], height=punch_speed, distance=gap)
        for p in peaks:
            b = min(n, p + near + 1)
            top = p + int(np.argmax(extension[p:b]))
            if extension[top] >= reach and all(abs(top - k) > balance for k, _ in kicks):
                punches.append((top, f"{side}_hand"))
    # A fighter whose head is below 70% of its standing height is down (a fall, an arm
    # catching it), not striking; a duck keeps the head far higher.
    head = features["p_head_y"].to_numpy(np.float64) / stature_of(features)
    out: list[tuple[int, str]] = []
    for frame, limb in sorted(set(kicks + punches)):
        if head[frame] < 0.7:
            continue
        if out and out[-1][1] == limb and frame - out[-1][0] < gap:
            continue  # the same strike found from two of its speed peaks
        out.append((frame, limb))
    return out


def strike_boundaries(s: np.ndarray, boundaries: list[int], strikes: list[int], *,
                      window: int, gap: int) -> list[int]:
    """Boundaries added so that every strike (impact frame) lies in a segment of its own
    reaching at most ``window`` frames either side of its impact: each one at the quietest
    moment of the activity ``s`` where one is missing (between two strikes, or before and
    after one), never closer than ``gap`` to an impact."""
    n = len(s)
    out = sorted(boundaries)

    def add(lo: int, hi: int) -> None:
        lo, hi = max(lo, gap), min(hi, n - gap + 1)
        if hi <= lo or any(lo <= b < hi for b in out):
            return
        frames = np.arange(lo, hi)
        # never closer than ``gap`` to a boundary already there: no segment below the minimum
        free = np.all(np.abs(frames[:, None] - np.array(out + [-gap])[None]) >= gap, axis=1)
        if free.any():
            out.append(int(frames[free][np.argmin(s[lo:hi][free])]))
            out.sort()

    for prev, cur in zip(strikes[:-1], strikes[1:], strict=True):
        if cur - prev >= 2 * gap:
            add(prev + gap, cur - gap + 1)
    for p in strikes:
        add(p - window, p - gap + 1)
        add(p + gap, p + window + 1)
    return out


class BoundaryDetector(BaseEstimator):
    """Boundaries in a 1-D activity signal (or the row norm of any frames x features array).

    Parameters are stored as given and checked in ``fit``; ``fit`` sets ``boundaries_``
    (frame indices, strictly inside the signal), ``confidence_`` (0..1 per boundary) and
    ``signal_`` (the smoothed signal).
    """

    def __init__(self, *, fps: float = 60.0, threshold: float = 0.4, rest_ratio: float = 0.5,
                 min_rest_s: float = 0.25, min_segment_s: float = 0.15,
                 max_segment_s: float = 5.0, smooth_s: float = 0.05,
                 edge_share: float = 0.3, cut_ratio: float = 0.3, cut_min_speed: float = 0.4,
                 cut_max_deviation: float = 0.05) -> None:
        self.edge_share = edge_share
        self.cut_ratio = cut_ratio
        self.cut_min_speed = cut_min_speed
        self.cut_max_deviation = cut_max_deviation
        self.fps = fps
        self.threshold = threshold
        self.rest_ratio = rest_ratio
        self.min_rest_s = min_rest_s
        self.min_segment_s = min_segment_s
        self.max_segment_s = max_segment_s
        self.smooth_s = smooth_s

    def _check(self) -> None:
        for name in ("fps", "threshold", "min_segment_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"BoundaryDetector: {name} must be positive, got "
                                 f"{getattr(self, name)!r}")
        if not 0 < self.rest_ratio <= 1:
            raise ValueError(f"BoundaryDetector: rest_ratio must be in (0, 1], got {self.rest_ratio!r}")

    def fit(self, X: np.ndarray, y: None = None, *, speed: np.ndarray | None = None,
            pose_deviation: np.ndarray | None = None, strikes: Iterable[int] = (),
            strike_window_s: float = 0.8) -> BoundaryDetector:
        """``speed`` (optional, per frame): where it collapses within a few frames from above
        ``cut_min_speed`` to below ``cut_ratio`` of that, with ``pose_deviation`` (optional)
        under ``cut_max_deviation``, one action was cut short by another (a defense stopping
        a step dead): a boundary although the activity never reaches rest. ``strikes``
        (impact frames, see ``strike_frames``): each gets a segment of its own within
        ``strike_window_s`` of its impact (``strike_boundaries``)."""
        self._check()
        x = np.asarray(X, dtype=np.float64)
        signal = x if x.ndim == 1 else np.linalg.norm(x, axis=1)
        n = signal.shape[0]
        width = max(1, int(round(self.smooth_s * self.fps)))
        s = uniform_filter1d(signal, width, mode="nearest") if n else signal
        candidates = [int(i) for i in argrelmin(s, order=2)[0] if s[i] < self.threshold]
        if speed is not None and self.cut_ratio > 0:
            candidates += self._cuts(np.asarray(speed, dtype=np.float64), pose_deviation)
        # Rest intervals: both ends are boundaries; the minima inside them are noise.
        low = s < self.threshold * self.rest_ratio
        edges = np.flatnonzero(np.diff(low.astype(np.int8))) + 1
        bounds = np.concatenate([[0], edges, [n]])
        rest_edges: list[int] = []
        min_rest = int(round(self.min_rest_s * self.fps))
        for a, b in zip(bounds[:-1], bounds[1:], strict=True):
            if n and low[a] and b - a >= min_rest:
                # Motion starts (and dies out) slowly: place each edge where the activity
                # leaves the rest's floor, not where it crosses the rest level.
                floor = float(np.median(s[a:b]))
                near = np.flatnonzero(s[a:b] <= floor + self.edge_share * (
                    self.threshold * self.rest_ratio - floor))
                rest_edges += ([int(a + near[0]), int(a + near[-1] + 1)] if near.size
                               else [int(a), int(b)])
                candidates = [c for c in candidates if not a <= c < b]
        # Keep the deepest candidates first, never two closer than the minimum segment.
        gap = max(1, int(round(self.min_segment_s * self.fps)))
        chosen: list[int] = []
        pool = sorted(set(candidates) | set(rest_edges), key=lambda c: s[min(c, n - 1)])
        for c in pool:
            if gap <= c <= n - gap and all(abs(c - o) >= gap for o in chosen):
                chosen.append(c)
        hits = sorted(int(p) for p in strikes)
        if hits and n:
            chosen = strike_boundaries(s, chosen, hits, gap=gap,
                                       window=max(gap, int(round(strike_window_s * self.fps))))
        chosen = self._split_long(sorted(chosen), s, gap)
        self.boundaries_ = np.array(sorted(chosen), dtype=np.int64)
        depth = 1.0 - s[np.minimum(self.boundaries_, n - 1)] / self.threshold if n else np.array([])
        self.confidence_ = np.clip(depth, 0.0, 1.0)
        self.signal_ = s
        return self

    def _cuts(self, v: np.ndarray, deviation: np.ndarray | None) -> list[int]:
        """Frames where ``v`` collapses (see ``fit``)."""
        if v.size < 5:
            return []
        i = np.arange(2, v.size - 1)
        drop = ((v[i - 2] > self.cut_min_speed) & (v[i + 1] < self.cut_ratio * v[i - 2])
                & (v[i - 2] > v[i]) & (v[i] > v[i + 1]))
        if deviation is not None:
            drop &= np.asarray(deviation)[i] < self.cut_max_deviation
        return [int(k) for k in i[drop]]

    def _split_long(self, chosen: list[int], s: np.ndarray, gap: int) -> list[int]:
        """Split segments longer than ``max_segment_s`` at their quietest local minimum (a
        capture whose activity never drops below the threshold still gets boundaries)."""
        longest = int(round(self.max_segment_s * self.fps))
        out = list(chosen)
        work = [(a, b) for a, b in zip([0, *chosen], [*chosen, len(s)], strict=True)]
        while work:
            a, b = work.pop()
            if b - a <= longest or b - a < 2 * gap:
                continue
            inner = s[a + gap:b - gap]
            mins = argrelmin(inner, order=2)[0]
            cut = a + gap + int(mins[np.argmin(inner[mins])] if mins.size else np.argmin(inner))
            out.append(cut)
            work += [(a, cut), (cut, b)]
        return sorted(out)

    def fit_predict(self, X: np.ndarray, y: None = None) -> np.ndarray:
        return self.fit(X).boundaries_


@dataclass(frozen=True)
class HumanEdit:
    """Annotators' word on one fighter's timeline: boundaries they placed (frames), and
    intervals [start, end) inside which they want no boundary."""

    boundaries: tuple[int, ...] = ()
    keep_whole: tuple[tuple[int, int], ...] = ()


def apply_human(auto: np.ndarray, confidence: np.ndarray, edit: HumanEdit, n: int,
                min_gap: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge automatic boundaries with annotators': theirs win. Automatic boundaries closer
    than ``min_gap`` to a human one, or inside an interval kept whole, are dropped.
    Returns (boundaries, confidence, source) with source ``auto`` or ``human``."""
    human = sorted({b for b in edit.boundaries if 0 < b < n})
    keep = []
    for b, c in zip(auto.tolist(), confidence.tolist(), strict=True):
        if any(abs(b - h) < min_gap for h in human):
            continue
        if any(a < b < e for a, e in edit.keep_whole):
            continue
        keep.append((b, c, "auto"))
    keep += [(h, 1.0, "human") for h in human]
    keep.sort()
    return (np.array([k[0] for k in keep], dtype=np.int64),
            np.array([k[1] for k in keep], dtype=np.float64),
            np.array([k[2] for k in keep], dtype=object))


def segments_from_boundaries(take_id: str, fighter: str, boundaries: Iterable[int],
                             sources: Iterable[str], confidence: Iterable[float], n: int,
                             fps: float) -> pd.DataFrame:
    """The segments table of one fighter: [start_frame, end_frame) between boundaries.

    A segment's ``boundary_source`` and ``boundary_confidence`` describe its start boundary
    (the first segment starts at the take's start: ``auto``, 1.0).
    """
    b = [int(x) for x in boundaries]
    starts = [0, *b]
    ends = [*b, n]
    src = ["auto", *list(sources)]
    conf = [1.0, *list(confidence)]
    return pd.DataFrame({
        "take_id": take_id, "fighter": fighter, "segment_id": np.arange(len(starts), dtype=np.int32),
        "start_frame": np.array(starts, dtype=np.int32), "end_frame": np.array(ends, dtype=np.int32),
        "start_t": np.array(starts) / fps, "end_t": np.array(ends) / fps,
        "boundary_source": src, "boundary_confidence": np.array(conf, dtype=np.float64),
    })
