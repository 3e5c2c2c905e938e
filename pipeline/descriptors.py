"""Fixed-length descriptors of segments and the per-action geometry the planner needs.

A descriptor is the segment's trajectory of the canonical joints in the fighter's facing
frame, resampled to ``samples`` instants (time-normalised), plus its root displacement and
turn in the start-facing frame, pelvis height, and log duration. Left and right stay apart:
nothing is mirrored, so a jab and a cross never look alike.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from pipeline.features import position_columns
from pipeline.geometry import to_heading_frame
from pipeline.segmentation import limb_signals
from pipeline.skeleton import CANONICAL_JOINTS
from pipeline.timebase import fps_from_times

EFFECTORS = {"l_hand": "l_wrist", "r_hand": "r_wrist", "l_foot": "l_ankle", "r_foot": "r_ankle"}
# A segment whose pelvis moves less than this (m) has no meaningful share of it done at impact.
MIN_TRAVEL_M = 0.05
# Statures a toe must rise in a segment for its foot to be the striking limb (the
# segmenter's default ``segment.strikes.kick_height``).
KICK_LIFT = 0.2


def reach_signals(features: pd.DataFrame) -> dict[str, np.ndarray]:
    """Per hand and frame, how far the wrist is out from the pelvis in a straight line."""
    return {limb: features[f"extension_{j}"].to_numpy(np.float64)
            for limb, j in EFFECTORS.items() if limb.endswith("hand")}


def stroke_stop(speed: np.ndarray) -> int | None:
    """Where a strike's limb stops between its stroke out and its stroke back, which is
    where it lands: the frame of ``speed`` (over one segment, ``stop_speeds``) with the
    deepest valley, the lesser of the fastest speeds before and after it less its own. None
    when the speed never dips between two faster frames (a segment that cuts the stroke).

    The furthest-out frame misses that for strikes that travel on an arc or low: a hook's hand
    is furthest from the pelvis in mid-swing, a body shot's in guard (on the default tables
    52% of body shots and 27-33% of hooks were off by more than 0.15 s that way)."""
    before = np.maximum.accumulate(speed)
    after = np.maximum.accumulate(speed[::-1])[::-1]
    depth = np.minimum(before, after) - speed
    i = int(np.argmax(depth))
    return i if depth[i] > 0 else None


def stop_speeds(features: pd.DataFrame) -> dict[str, np.ndarray]:
    """Per hand and frame, the lesser of the wrist's world speed and its speed relative to
    the pelvis: a fist that meets a target stops in the world, one that meets none stops
    against the body at full extension, however the fighter moves (in shared/data/real's
    Boxing_Toes the world speed alone keeps a jab's snap-back at 3 m/s, 0.16 s past full
    extension)."""
    pelvis = features[[f"v_pelvis_{a}" for a in "xyz"]].to_numpy(np.float64)
    out = {}
    for limb, j in EFFECTORS.items():
        if limb.endswith("hand"):
            rel = np.linalg.norm(features[[f"v_{j}_{a}" for a in "xyz"]].to_numpy(np.float64)
                                 - pelvis, axis=1)
            out[limb] = np.minimum(features[f"speed_{j}"].to_numpy(np.float64), rel)
    return out


def segment_geometry(features: pd.DataFrame, frames: pd.DataFrame,
                     segments: pd.DataFrame) -> pd.DataFrame:
    """dx, dz (metres, start-facing frame: x left, z forward), dyaw (degrees), duration_s,
    and for every segment the striking limb's guess (``limb_guess``: the foot whose toe
    rises highest if one rises ``KICK_LIFT``, else the hand whose outward speed peaks
    highest) and, for each limb (``impact_t_<limb>``, ``impact_share_<limb>``), when it
    lands (seconds from the take's start: a hand where its stroke stops, ``stroke_stop``,
    else where it is furthest out; a foot where its toe is highest) and how far through the
    segment's ground travel the pelvis is then (its displacement at impact projected on the
    whole, over the whole; NaN below ``MIN_TRAVEL_M``). The actions table keeps the impact
    of the limb that strikes: the taxonomy's, else the guess. A strike's lunge is mostly
    done by the time it lands, so the planner places the striker there rather than at the
    time's share."""
    heading = np.radians(features["heading_deg"].to_numpy(np.float64))
    px = frames["pelvis_x"].to_numpy(np.float64)
    pz = frames["pelvis_z"].to_numpy(np.float64)
    t = features["t"].to_numpy(np.float64)
    reach = reach_signals(features)
    speed = stop_speeds(features)
    signals = limb_signals(features)
    lift = {limb: signals[f"{limb[0]}_foot_height"] for limb in EFFECTORS if limb.endswith("foot")}
    out_speed = {limb: signals[f"{limb[0]}_hand_speed"] for limb in reach}
    a = segments["start_frame"].to_numpy()
    b = np.maximum(segments["end_frame"].to_numpy() - 1, a)
    lat, fwd = to_heading_frame(px[b] - px[a], pz[b] - pz[a], heading[a])
    limbs: list[str] = []
    impacts: dict[str, list[float]] = {limb: [] for limb in EFFECTORS}
    shares: dict[str, list[float]] = {limb: [] for limb in EFFECTORS}
    for s, e in zip(a, b + 1, strict=True):
        # Only a kick lifts a toe this high; else the hand that shoots out fastest. (A foot's
        # reach along the ground named a hand for 4 of 17 kicks on seed 607477; the hand's
        # gain in reach named the left for 46 of 130 body shots, which strike low.)
        lifted = {limb: h[s:e].max() for limb, h in lift.items() if h[s:e].max() >= KICK_LIFT}
        shot = {limb: v[s:e].max() for limb, v in out_speed.items()}
        limbs.append(max(lifted, key=lambda k: lifted[k]) if lifted
                     else max(shot, key=lambda k: shot[k]))
        wx, wz = px[e - 1] - px[s], pz[e - 1] - pz[s]
        travel = wx * wx + wz * wz
        for limb in EFFECTORS:
            if limb in lift:  # a kick lands at the toe's highest, as the segmenter has it
                i = s + int(np.argmax(lift[limb][s:e]))
            else:
                stop = stroke_stop(speed[limb][s:e])
                i = s + (int(np.argmax(reach[limb][s:e])) if stop is None else stop)
            impacts[limb].append(float(t[i]))
            shares[limb].append(float(((px[i] - px[s]) * wx + (pz[i] - pz[s]) * wz) / travel)
                                if travel >= MIN_TRAVEL_M ** 2 else math.nan)
    return pd.DataFrame({
        "duration_s": segments["end_t"].to_numpy() - segments["start_t"].to_numpy(),
        "dx": lat, "dz": fwd, "dyaw": np.degrees(heading[b] - heading[a]),
        "limb_guess": limbs,
        **{f"impact_t_{limb}": v for limb, v in impacts.items()},
        **{f"impact_share_{limb}": v for limb, v in shares.items()},
    }, index=segments.index)


# Which limb strikes and how hard, whatever the phase the segment's boundaries cut it at:
# per limb, the peak speed and reach (``limb_signals``) over the segment.
STRIKE_WEIGHT = 0.5  # on the default data and seed 777: label accuracy 0.91 (1.5: 0.87)
_STRIKE_SIGNALS = ("l_hand_speed", "l_hand_reach", "r_hand_speed", "r_hand_reach",
                   "l_foot_speed", "l_foot_height", "r_foot_speed", "r_foot_height")

# Block weights: after standardising every column, each block's columns are scaled so the
# block counts ``weight`` in distances, however many columns it has. Legs weigh little:
# a fighter steps to keep range during every kind of action.
BLOCKS: dict[str, float] = {"arms": 1.0, "torso": 1.5, "legs": 0.2, "feet_height": 0.4,
                            "height": 1.5, "path": 2.0, "turn": 0.4, "duration": 1.0,
                            "strike": STRIKE_WEIGHT}
_BLOCK_JOINTS = {"arms": ("l_elbow", "l_wrist", "r_elbow", "r_wrist"),
                 "torso": ("head", "neck", "chest"), "legs": ("l_knee", "l_ankle", "r_knee", "r_ankle")}


def descriptors(features: pd.DataFrame, segments: pd.DataFrame, samples: int = 8
                ) -> tuple[np.ndarray, np.ndarray]:
    """(segments, D) descriptor matrix for one fighter's segments, and the block weight of
    each column (see ``BLOCKS``)."""
    n = len(features)
    pos = features[position_columns()].to_numpy(np.float64).reshape(n, -1, 3)
    # Relative to the fighter's own neutral pose and in units of its stature, so that two
    # performers' jabs look alike and one performer's guard does not look like its steps.
    neutral = np.median(pos, axis=0)
    stature = max(float(neutral[CANONICAL_JOINTS.index("head"), 1]), 1e-6)
    raw_y = pos[:, :, 1]
    pos = (pos - neutral) / stature
    pelvis_y = pos[:, CANONICAL_JOINTS.index("pelvis"), 1]
    feet_y = raw_y[:, [CANONICAL_JOINTS.index("l_ankle"), CANONICAL_JOINTS.index("r_ankle")]]
    feet_y = (feet_y - feet_y.min(axis=0)) / stature
    heading = np.radians(features["heading_deg"].to_numpy(np.float64))
    vlat = features["root_v_lateral"].to_numpy(np.float64)
    vfwd = features["root_v_forward"].to_numpy(np.float64)
    fps = fps_from_times(features["t"].to_numpy(), what="segment descriptors")
    limbs = limb_signals(features)
    limb = np.stack([limbs[k] for k in _STRIKE_SIGNALS], axis=1)
    trajs = {b: pos[:, [CANONICAL_JOINTS.index(j) for j in js]].reshape(n, -1)
             for b, js in _BLOCK_JOINTS.items()}
    out = []
    for s, e in zip(segments["start_frame"].to_numpy(), segments["end_frame"].to_numpy(),
                    strict=True):
        e = max(e, s + 1)
        idx = np.linspace(s, e - 1, samples)
        lo = np.floor(idx).astype(int)
        frac = (idx - lo)[:, None]
        hi = np.minimum(lo + 1, e - 1)
        blocks = {b: (t[lo] * (1 - frac) + t[hi] * frac).ravel() for b, t in trajs.items()}
        blocks["height"] = pelvis_y[lo] * (1 - frac[:, 0]) + pelvis_y[hi] * frac[:, 0]
        # How high each foot gets: only kicks lift a foot much above a step's clearance.
        blocks["feet_height"] = (feet_y[lo] * (1 - frac) + feet_y[hi] * frac).ravel()
        # Velocities are in the current facing frame; over one action the turn is small.
        k = np.linspace(0, e - s - 1, samples).astype(int)
        blocks["path"] = np.concatenate([np.cumsum(vlat[s:e])[k], np.cumsum(vfwd[s:e])[k]]) / (
            fps * stature)
        blocks["turn"] = np.array([np.degrees(heading[e - 1] - heading[s])])
        # Saturated: a long guard is a guard, however long.
        blocks["duration"] = np.array([np.log(np.clip((e - s) / fps, 0.2, 1.3))])
        blocks["strike"] = limb[s:e].max(axis=0)
        out.append(np.concatenate([blocks[b] for b in BLOCKS]))
    sizes = {b: (samples * 3 * len(_BLOCK_JOINTS[b]) if b in _BLOCK_JOINTS else
                 {"height": samples, "feet_height": 2 * samples, "path": 2 * samples,
                  "turn": 1, "duration": 1, "strike": len(_STRIKE_SIGNALS)}[b])
             for b in BLOCKS}
    weights = np.concatenate([np.full(sizes[b], w / np.sqrt(sizes[b])) for b, w in BLOCKS.items()])
    return np.asarray(out), weights
