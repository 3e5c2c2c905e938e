"""The synthetic performers' rig: 22 joints in centimetres, ZXY rotation channels.

Rest pose: standing, limbs hanging straight down (-y), facing +z, the performer's left on +x.
Lengths are given for a 1.78 m performer and scaled per performer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.bvh import Motion

ROT = ("Zrotation", "Xrotation", "Yrotation")
ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", *ROT)

# name, parent, offset (cm, for scale 1.0)
_JOINTS: tuple[tuple[str, str | None, tuple[float, float, float]], ...] = (
    ("Hips", None, (0.0, 0.0, 0.0)),
    ("Spine", "Hips", (0.0, 10.0, 0.0)),
    ("Spine1", "Spine", (0.0, 12.0, 0.0)),
    ("Chest", "Spine1", (0.0, 12.0, 0.0)),
    ("Neck", "Chest", (0.0, 16.0, 0.0)),
    ("Head", "Neck", (0.0, 10.0, 0.0)),
    ("LeftCollar", "Chest", (3.0, 11.0, 0.0)),
    ("LeftShoulder", "LeftCollar", (15.0, 0.0, 0.0)),
    ("LeftElbow", "LeftShoulder", (0.0, -31.0, 0.0)),
    ("LeftWrist", "LeftElbow", (0.0, -28.0, 0.0)),
    ("RightCollar", "Chest", (-3.0, 11.0, 0.0)),
    ("RightShoulder", "RightCollar", (-15.0, 0.0, 0.0)),
    ("RightElbow", "RightShoulder", (0.0, -31.0, 0.0)),
    ("RightWrist", "RightElbow", (0.0, -28.0, 0.0)),
    ("LeftHip", "Hips", (9.5, -6.0, 0.0)),
    ("LeftKnee", "LeftHip", (0.0, -44.0, 0.0)),
    ("LeftAnkle", "LeftKnee", (0.0, -42.0, 0.0)),
    ("LeftToe", "LeftAnkle", (0.0, -7.0, 13.0)),
    ("RightHip", "Hips", (-9.5, -6.0, 0.0)),
    ("RightKnee", "RightHip", (0.0, -44.0, 0.0)),
    ("RightAnkle", "RightKnee", (0.0, -42.0, 0.0)),
    ("RightToe", "RightAnkle", (0.0, -7.0, 13.0)),
)
_END_SITES = {"Head": (0.0, 18.0, 0.0), "LeftWrist": (0.0, -9.0, 0.0),
              "RightWrist": (0.0, -9.0, 0.0), "LeftToe": (0.0, 0.0, 5.0),
              "RightToe": (0.0, 0.0, 5.0)}

JOINT_NAMES: tuple[str, ...] = tuple(j[0] for j in _JOINTS)
INDEX = {name: i for i, name in enumerate(JOINT_NAMES)}
PARENTS = np.array([-1 if p is None else INDEX[p] for _, p, _ in _JOINTS])
ANKLE_HEIGHT_CM = 7.0  # ankle joint above the floor when the foot is flat


@dataclass(frozen=True)
class Performer:
    """One synthetic performer: the rig scaled to ``stature_m`` (1.78 m at scale 1)."""

    name: str
    scale: float

    @property
    def offsets_cm(self) -> np.ndarray:
        return np.array([o for _, _, o in _JOINTS]) * self.scale

    def length_m(self, joint: str) -> float:
        """Length of the bone ending at ``joint``, metres."""
        return float(np.linalg.norm(self.offsets_cm[INDEX[joint]])) / 100.0

    @property
    def leg_m(self) -> float:
        return self.length_m("LeftKnee") + self.length_m("LeftAnkle")


def motion_from_channels(performer: Performer, root_pos_m: np.ndarray,
                         euler_deg: np.ndarray, frame_time: float) -> Motion:
    """A :class:`Motion` from root positions (F,3) in metres and Euler angles (F,J,3) given
    in channel order (Z, X, Y) per joint, in degrees."""
    n = root_pos_m.shape[0]
    frames = np.empty((n, 3 + 3 * len(JOINT_NAMES)))
    frames[:, :3] = root_pos_m * 100.0
    frames[:, 3:] = euler_deg.reshape(n, -1)
    channels = [ROOT_CHANNELS if i == 0 else ROT for i in range(len(JOINT_NAMES))]
    end_sites = {INDEX[j]: [np.array(o) * performer.scale] for j, o in _END_SITES.items()}
    return Motion(list(JOINT_NAMES), PARENTS.copy(), performer.offsets_cm, channels, frames,
                  frame_time, end_sites)
