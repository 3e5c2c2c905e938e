"""Per-frame features of each fighter: kinematics in the fighter's own facing frame, and
opponent-relative geometry. Input: one take's frames table; output: one row per frame and
fighter (``features/<take>.parquet``).

The facing frame: origin at the pelvis on the ground, +z the way the hips face, +x the
fighter's left, y up (heights stay absolute so a duck shows as a lower pelvis).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa
from scipy.ndimage import uniform_filter1d

from pipeline.errors import RingsideError
from pipeline.geometry import to_heading_frame, wrap_pi
from pipeline.skeleton import CANONICAL_JOINTS
from pipeline.timebase import fps_from_times

END_EFFECTORS = ("l_wrist", "r_wrist", "l_ankle", "r_ankle")
HEAD_TARGETS = ("head", "neck")
TORSO_TARGETS = ("chest", "spine", "pelvis")


def joint_positions(frames: pd.DataFrame) -> np.ndarray:
    """(F, 19, 3) canonical joint positions from one fighter's frame rows."""
    cols = [f"{j}_{a}" for j in CANONICAL_JOINTS for a in "xyz"]
    return frames[cols].to_numpy(dtype=np.float64).reshape(len(frames), len(CANONICAL_JOINTS), 3)


def hip_heading(pos: np.ndarray, fps: float) -> np.ndarray:
    """Heading (F,) in radians from the hips alone (the shoulders twist with every punch),
    smoothed over 0.1 s; unwrapped so that it can be differentiated."""
    ix = CANONICAL_JOINTS.index
    lateral = pos[:, ix("l_hip")] - pos[:, ix("r_hip")]
    heading = np.unwrap(np.arctan2(-lateral[:, 2], lateral[:, 0]))
    return uniform_filter1d(heading, size=max(1, int(round(0.1 * fps))), mode="nearest")


def body_frame(pos: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Joint positions in the facing frame: relative to the pelvis (x, z), rotated by -heading."""
    pelvis = pos[:, CANONICAL_JOINTS.index("pelvis")]
    rel = pos - np.stack([pelvis[:, 0], np.zeros(len(pos)), pelvis[:, 2]], axis=1)[:, None]
    out = rel.copy()
    out[..., 0], out[..., 2] = to_heading_frame(rel[..., 0], rel[..., 2], heading[:, None])
    return out


def fighter_features(me: pd.DataFrame, opp: pd.DataFrame, fps: float) -> pd.DataFrame:
    """Feature columns for one fighter (rows aligned with ``me``, sorted by frame)."""
    pos, opp_pos = joint_positions(me), joint_positions(opp)
    n = min(len(pos), len(opp_pos))
    pos, opp_pos = pos[:n], opp_pos[:n]
    heading = hip_heading(pos, fps)
    local = body_frame(pos, heading)
    vel = np.gradient(local, 1.0 / fps, axis=0)
    pelvis = pos[:, CANONICAL_JOINTS.index("pelvis")]
    root_vel = np.gradient(pelvis[:, [0, 2]], 1.0 / fps, axis=0)
    cols: dict[str, np.ndarray] = {}
    for j, name in enumerate(CANONICAL_JOINTS):
        for a, axis in enumerate("xyz"):
            cols[f"p_{name}_{axis}"] = local[:, j, a]
    for j, name in enumerate(CANONICAL_JOINTS):
        for a, axis in enumerate("xyz"):
            cols[f"v_{name}_{axis}"] = vel[:, j, a]
    cols["root_v_lateral"], cols["root_v_forward"] = to_heading_frame(
        root_vel[:, 0], root_vel[:, 1], heading)
    cols["yaw_rate"] = np.degrees(np.gradient(heading, 1.0 / fps))
    world_speed = np.linalg.norm(np.gradient(pos, 1.0 / fps, axis=0), axis=2)
    for name in END_EFFECTORS:
        j = CANONICAL_JOINTS.index(name)
        cols[f"speed_{name}"] = world_speed[:, j]
        cols[f"extension_{name}"] = np.linalg.norm(local[:, j] - local[:, CANONICAL_JOINTS.index(
            "pelvis")], axis=1)
    cols["body_speed"] = np.sqrt(np.mean(np.sum(vel**2, axis=2), axis=1))
    # Opponent-relative geometry.
    to_opp = opp_pos[:, CANONICAL_JOINTS.index("pelvis")] - pelvis
    cols["opp_distance"] = np.hypot(to_opp[:, 0], to_opp[:, 2])
    bearing = np.arctan2(to_opp[:, 0], to_opp[:, 2])
    cols["opp_facing_deg"] = np.degrees(wrap_pi(bearing - heading))
    hands = pos[:, [CANONICAL_JOINTS.index(h) for h in ("l_wrist", "r_wrist")]]
    feet = pos[:, [CANONICAL_JOINTS.index(f) for f in ("l_ankle", "r_ankle")]]
    head = opp_pos[:, [CANONICAL_JOINTS.index(h) for h in HEAD_TARGETS]]
    torso = opp_pos[:, [CANONICAL_JOINTS.index(t) for t in TORSO_TARGETS]]
    cols["hand_to_opp_head"] = np.linalg.norm(hands[:, :, None] - head[:, None], axis=3).min((1, 2))
    cols["foot_to_opp_torso"] = np.linalg.norm(feet[:, :, None] - torso[:, None], axis=3).min((1, 2))
    out = pd.DataFrame({k: v.astype(np.float32) for k, v in cols.items()})
    out.insert(0, "t", me["t"].to_numpy()[:n])
    out.insert(0, "frame", me["frame"].to_numpy()[:n].astype(np.int32))
    out.insert(0, "fighter", me["fighter"].to_numpy()[:n])
    out.insert(0, "take_id", me["take_id"].to_numpy()[:n])
    out["heading_deg"] = np.degrees(heading).astype(np.float32)
    return out


def take_features(frames: pd.DataFrame) -> pa.Table:
    """Features of both fighters of one take's frames table."""
    parts = []
    by_fighter = {f: g.sort_values("frame") for f, g in frames.groupby("fighter")}
    take_id = str(frames["take_id"].iloc[0]) if len(frames) else "?"
    if sorted(by_fighter) != ["A", "B"]:
        raise RingsideError(f"take {take_id!r}: expected fighters A and B, found "
                            f"{', '.join(sorted(by_fighter)) or 'no frames'}")
    fps = fps_from_times(by_fighter["A"]["t"].to_numpy(), what=f"take {take_id!r} fighter A")
    for f, o in (("A", "B"), ("B", "A")):
        parts.append(fighter_features(by_fighter[f], by_fighter[o], fps))
    table = pa.Table.from_pandas(pd.concat(parts, ignore_index=True), preserve_index=False)
    return table.replace_schema_metadata({"schema_version": "1", "table": "features",
                                          "fps": f"{fps:.9g}"})


def position_columns() -> list[str]:
    return [f"p_{j}_{a}" for j in CANONICAL_JOINTS for a in "xyz"]


def velocity_columns() -> list[str]:
    return [f"v_{j}_{a}" for j in CANONICAL_JOINTS for a in "xyz"]
