"""Foot contacts and foot skating, on canonical foot positions in metres (floor at y = 0).

A foot is in contact while it is near the floor and nearly still: it enters contact when its
lower joint (toe or ankle, each measured from its own resting height) is under
``height_on_m`` and its horizontal speed under ``speed_on_mps``, and leaves it only when it
rises above ``height_off_m`` or moves faster than ``speed_off_mps`` (hysteresis, so sensor
noise does not flicker it); contacts shorter than ``min_contact_s`` are dropped.

The skate metric is the standard one of the foot-skating literature (e.g. Zhang et al.
2018, "Mode-adaptive neural networks for quadruped motion control"): the horizontal
displacement of each foot joint between frames, weighted by ``2 - 2**(h / H)`` while its
height ``h`` is under ``H`` (full weight on the floor, none at ``H``), per second.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pipeline.config import FeetConfig, as_section

# Canonical foot joints in the order every (F, 4, 3) foot array here uses.
FOOT_JOINTS = ("l_ankle", "l_toe", "r_ankle", "r_toe")
FEET = ("l", "r")


def horizontal_speed(positions: np.ndarray, dt: float) -> np.ndarray:
    """(F, ...) horizontal speed of (F, ..., 3) positions, m/s (central differences)."""
    if positions.shape[0] < 2:
        return np.zeros(positions.shape[:-1])
    return np.linalg.norm(np.gradient(positions[..., [0, 2]], dt, axis=0), axis=-1)


def resting_heights(feet_m: np.ndarray) -> np.ndarray:
    """(4,) each foot joint's height when planted: its 5th percentile over the take."""
    return np.percentile(feet_m[:, :, 1], 5, axis=0) if len(feet_m) else np.zeros(4)


def detect_contacts(feet_m: np.ndarray, dt: float,
                    cfg: FeetConfig | Mapping[str, Any]) -> np.ndarray:
    """(F, 2) bool: whether the left and right foot are planted at each frame.

    ``feet_m`` is (F, 4, 3), the joints of :data:`FOOT_JOINTS` in metres with the floor at
    y = 0, ``dt`` the frame time in seconds."""
    cfg = as_section(FeetConfig, cfg, "export.feet")
    height = feet_m[:, :, 1] - resting_heights(feet_m)
    speed = horizontal_speed(feet_m, dt)
    out = np.zeros((len(feet_m), 2), dtype=bool)
    min_frames = max(1, int(round(cfg.min_contact_s / dt)))
    for k in range(2):
        # The foot's lower joint decides (a heel strike, then the toe as the heel lifts).
        low = np.argmin(height[:, 2 * k:2 * k + 2], axis=1)
        h = height[np.arange(len(feet_m)), 2 * k + low]
        v = speed[np.arange(len(feet_m)), 2 * k + low]
        enter = (h < cfg.height_on_m) & (v < cfg.speed_on_mps)
        leave = (h > cfg.height_off_m) | (v > cfg.speed_off_mps)
        out[:, k] = drop_short(_hysteresis(enter, leave), min_frames)
    return out


def _hysteresis(enter: np.ndarray, leave: np.ndarray) -> np.ndarray:
    """On from a frame where ``enter`` holds until one where ``leave`` does."""
    # A loop over frames: a two-threshold state machine has no vectorised form in numpy.
    state = np.zeros(len(enter), dtype=bool)
    on = False
    for i in range(len(enter)):
        on = (not leave[i]) if on else bool(enter[i])
        state[i] = on
    return state


def runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) frame ranges where ``flags`` is true."""
    edges = np.diff(np.concatenate([[0], flags.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist(),
                    strict=True))


def drop_short(flags: np.ndarray, min_frames: int) -> np.ndarray:
    """``flags`` without the runs shorter than ``min_frames``."""
    out = flags.copy()
    for a, b in runs(flags):
        if b - a < min_frames:
            out[a:b] = False
    return out


@dataclass(frozen=True)
class Skate:
    """Foot sliding of one motion: the skate metric and the toes' speed on the floor."""

    skate_mps: float  # weighted horizontal displacement per second, mean over foot joints
    contact_speed_p50: float  # toes within ``floor_m`` of the floor: horizontal speed, m/s
    contact_speed_p95: float
    on_floor_share: float  # of toe-frames within floor_m

    def as_dict(self) -> dict[str, float]:
        return {k: round(float(v), 4) for k, v in self.__dict__.items()}


def skate(pieces: Sequence[np.ndarray], dt: float, floor_m: float) -> Skate:
    """The skate metric and toe contact speeds of (F, 4, 3) foot joints (metres, floor 0),
    pooled over ``pieces`` (separate takes: no step is measured across two of them)."""
    steps, weights, speeds, frames = [], [], [], 0
    toes = [FOOT_JOINTS.index("l_toe"), FOOT_JOINTS.index("r_toe")]
    for feet_m in pieces:
        if len(feet_m) < 2:
            continue
        steps.append(np.linalg.norm(np.diff(feet_m[:, :, [0, 2]], axis=0), axis=-1))
        h = np.maximum(0.5 * (feet_m[1:, :, 1] + feet_m[:-1, :, 1]), 0.0)
        weights.append(np.where(h < floor_m, np.clip(2.0 - 2.0 ** (h / floor_m), 0.0, 1.0),
                                0.0))
        low = feet_m[:, toes, 1] < floor_m
        speeds.append(horizontal_speed(feet_m[:, toes], dt)[low])
        frames += len(feet_m)
    if not steps:
        return Skate(0.0, 0.0, 0.0, 0.0)
    step, weight = np.concatenate(steps), np.concatenate(weights)
    skate_mps = float((step * weight).sum() / (len(step) * dt * step.shape[1]))
    on_floor = np.concatenate(speeds)
    if not len(on_floor):
        return Skate(skate_mps, 0.0, 0.0, 0.0)
    p50, p95 = np.percentile(on_floor, [50, 95])
    return Skate(skate_mps, float(p50), float(p95), len(on_floor) / (2 * frames))
