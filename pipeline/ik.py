"""Two-bone inverse kinematics (legs and arms), vectorised over frames: one solver for the
synthetic generator's limbs and the bout export's foot locking.

Hand-written because both need one closed-form solve per frame and limb (no library in our
stack offers it); rotations are converted with scipy. :func:`middle_joint` is the solve
(law of cosines, the middle joint pushed towards a pole); :func:`two_bone` turns it into the
generator rig's rotations, :func:`swings` into rotations for any rig.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

_EPS = 1e-9


def _normalise(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), _EPS)


def two_bone(root: np.ndarray, target: np.ndarray, pole: np.ndarray, upper: float,
             lower: float, parent_rot: np.ndarray,
             fallback: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve a limb whose bones hang along -y in the rest pose and bend about local x.

    ``root``, ``target``, ``pole`` are (F,3) world positions / a world direction towards which
    the middle joint (knee, elbow) is pushed; ``parent_rot`` is (F,3,3), the world rotation of
    the limb's parent. ``fallback`` (F,3) takes over smoothly as the bend direction where the
    pole lines up with the limb (which would otherwise flip the middle joint).
    Returns (upper global rotation (F,3,3), upper local Euler ZXY degrees
    (F,3), middle joint flexion angle degrees (F,)). Targets beyond reach are clamped onto it.
    """
    middle, d, axis, bend = middle_joint(root, target, pole, upper, lower, fallback)
    bone1 = _normalise(middle - root)
    end = root + d[:, None] * axis
    bone2 = _normalise(end - middle)
    # Upper bone frame: local -y along the bone, local +z towards the bend side.
    y_axis = -bone1
    z_axis = _normalise(bend - np.sum(bend * bone1, axis=1, keepdims=True) * bone1)
    x_axis = np.cross(y_axis, z_axis)
    global_rot = np.stack([x_axis, y_axis, z_axis], axis=2)
    local = np.einsum("fji,fjk->fik", parent_rot, global_rot)
    euler = Rotation.from_matrix(local).as_euler("ZXY", degrees=True)
    flex = np.degrees(np.arccos(np.clip(np.sum(bone1 * bone2, axis=1), -1.0, 1.0)))
    return global_rot, euler, flex


def middle_joint(root: np.ndarray, target: np.ndarray, pole: np.ndarray,
                 upper: float | np.ndarray, lower: float | np.ndarray,
                 fallback: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Where the middle joint (knee, elbow) of a two-bone limb goes: ``root`` and ``target``
    (F,3) positions, ``pole`` (F,3) the direction it is pushed towards, bone lengths
    ``upper`` and ``lower`` (floats or (F,) arrays), ``fallback`` (F,3) taking over smoothly
    where the pole lines up with the limb. Targets beyond reach are clamped onto it.
    Returns (middle (F,3), root-to-end distance (F,), unit axis root->target (F,3), unit
    bend direction (F,3))."""
    to_target = target - root
    dist = np.linalg.norm(to_target, axis=1)
    reach = 0.9995 * (upper + lower)
    d = np.clip(dist, abs(upper - lower) + 1e-4, reach)
    axis = _normalise(to_target)
    # Law of cosines: distance of the middle joint along the axis, and its height off it.
    along = (upper**2 - lower**2 + d**2) / (2 * d)
    height = np.sqrt(np.maximum(upper**2 - along**2, 0.0))
    bend = _perpendicular(_normalise(pole), axis)
    if fallback is not None:
        # Weight the fallback by how degenerate the pole is: continuous, never a flip.
        share = (1.0 - np.minimum(np.linalg.norm(bend, axis=1, keepdims=True), 1.0)) ** 2
        bend = bend + share * _normalise(_perpendicular(_normalise(fallback), axis))
    bend = _normalise(bend)
    middle = root + along[:, None] * axis + height[:, None] * bend
    return middle, d, axis, bend


def swing(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(F,3,3) the smallest rotations taking directions ``a`` onto ``b`` (both (F,3))."""
    a, b = _normalise(a), _normalise(b)
    cross = np.cross(a, b)
    sin = np.linalg.norm(cross, axis=1)
    angle = np.arctan2(sin, np.sum(a * b, axis=1))
    rotvec = cross / np.maximum(sin, _EPS)[:, None] * angle[:, None]
    return Rotation.from_rotvec(rotvec).as_matrix()


def swings(root: np.ndarray, middle: np.ndarray, end: np.ndarray, target: np.ndarray,
           pole: np.ndarray, fallback: np.ndarray | None = None
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two-bone IK for any rig, as world rotations added to the limb's current pose.

    ``root``, ``middle``, ``end`` (F,3) are the limb's joints now, ``target`` where the end
    must go. Returns (the upper bone's world rotation change (F,3,3), the lower bone's change
    applied after it (F,3,3), the middle joint's new position (F,3)): the upper joint's
    world rotation becomes ``upper @ R`` and the middle joint's ``lower @ upper @ R``.
    """
    upper = np.linalg.norm(middle - root, axis=1)
    lower = np.linalg.norm(end - middle, axis=1)
    new_middle, d, axis, _ = middle_joint(root, target, pole, upper, lower, fallback)
    turn_upper = swing(middle - root, new_middle - root)
    shin = np.einsum("fij,fj->fi", turn_upper, end - middle)
    turn_lower = swing(shin, root + d[:, None] * axis - new_middle)
    return turn_upper, turn_lower, new_middle


def _perpendicular(v: np.ndarray, axis: np.ndarray) -> np.ndarray:
    return v - np.sum(v * axis, axis=1, keepdims=True) * axis


def local_euler(parent_rot: np.ndarray, global_rot: np.ndarray) -> np.ndarray:
    """Local ZXY Euler angles (F,3), degrees, of a joint with world rotation ``global_rot``."""
    local = np.einsum("fji,fjk->fik", parent_rot, global_rot)
    return Rotation.from_matrix(local).as_euler("ZXY", degrees=True)


def euler_matrices(euler_deg: np.ndarray) -> np.ndarray:
    """(F,3,3) rotation matrices from ZXY Euler angles in degrees (BVH channel order)."""
    return Rotation.from_euler("ZXY", euler_deg, degrees=True).as_matrix()


def flexion_matrices(angle_deg: np.ndarray) -> np.ndarray:
    """(F,3,3) rotations about local x (a knee or elbow bending)."""
    return Rotation.from_euler("X", angle_deg[:, None], degrees=True).as_matrix()


def yaw_matrices(yaw_deg: np.ndarray) -> np.ndarray:
    return Rotation.from_euler("Y", yaw_deg[:, None], degrees=True).as_matrix()
