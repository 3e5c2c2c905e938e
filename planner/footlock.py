"""Foot locking on a stitched bout: planted feet stay planted.

The stitching (``planner.export``) time-warps, turns and moves each source clip and corrects
it linearly towards the next step, and blends the joints at every junction; all of that
slides a foot the source had planted. Here, while a foot is in contact (the source clip's
contact carried to the bout's frames), its toe's place on the floor and the foot's heading
are held where the contact began; heights and the foot's roll stay the clip's own. The leg
reaches the held foot by two-bone IK (``pipeline.ik.swings``, the solver the generator's
limbs use), with the knee kept on the side the clip bends it to; the lock fades in and out
over ``blend_s``; where a held foot would need the leg longer than ``max_extension`` of its
length, the whole body is lowered by just that much (smoothed, never less than needed).
Works on any rig whose hip, knee and ankle have rotation channels.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.ndimage import maximum_filter1d, uniform_filter1d
from scipy.spatial.transform import Rotation

from pipeline.bvh import Motion
from pipeline.config import FeetConfig, as_section
from pipeline.contacts import drop_short, runs
from pipeline.geometry import wrap_180, wrap_pi
from pipeline.ik import swings

# A lowering or a lift under this share of the leg or of the lift (a micrometre or so) is none:
# what is left there is rounding, whose last bits differ between CPUs' vector kernels.
_NEGLIGIBLE = 1e-6


@dataclass(frozen=True)
class Leg:
    """Joint indices of one leg in the rig (the canonical hip, knee, ankle and toe)."""

    hip: int
    knee: int
    ankle: int
    toe: int


def lock_weights(contact: np.ndarray, blend_frames: int, min_frames: int
                 ) -> tuple[np.ndarray, list[tuple[int, int, np.ndarray]]]:
    """The locks of one foot: (F,) their summed weight, at most 1, and per lock its contact
    ``[a, b)`` with (F,) its weight: 1 in contact, smoothstep fades of ``blend_frames``
    either side; where two fades overlap both are scaled to sum to 1, so the foot crosses
    from one lock to the next without a jump."""
    n = len(contact)
    fade = np.arange(blend_frames, 0, -1) / (blend_frames + 1)
    fade = 3 * fade**2 - 2 * fade**3  # down from ~1 to ~0 away from the contact
    locks = []
    for a, b in runs(drop_short(contact, min_frames)):
        w = np.zeros(n)
        w[a:b] = 1.0
        before = np.arange(a - 1, a - 1 - blend_frames, -1)
        after = np.arange(b, b + blend_frames)
        w[before[before >= 0]] = fade[before >= 0]
        w[after[after < n]] = fade[after < n]
        locks.append((a, b, w))
    total = np.sum([w for *_, w in locks], axis=0) if locks else np.zeros(n)
    over = total > 1.0
    if over.any():
        for *_, w in locks:
            w[over] /= total[over]
        total[over] = 1.0
    return total, locks


def _heading(v: np.ndarray) -> np.ndarray:
    """Heading (radians about +y) of horizontal directions (F,3); 0 = +z."""
    return np.arctan2(v[:, 0], v[:, 2])


def _rot_y(angle: np.ndarray) -> np.ndarray:
    return Rotation.from_rotvec(np.outer(angle, [0.0, 1.0, 0.0])).as_matrix()


def global_rotations(motion: Motion, joints: list[int]) -> dict[int, np.ndarray]:
    """(F,3,3) world rotation of each of ``joints`` and of all their ancestors."""
    need: set[int] = set()
    for j in joints:
        while j >= 0 and j not in need:
            need.add(j)
            j = int(motion.parents[j])
    out: dict[int, np.ndarray] = {}
    eye = np.broadcast_to(np.eye(3), (motion.n_frames, 3, 3))
    for j in sorted(need):  # BVH order: parents come before their children
        local = motion.local_rotations(j)
        mat = eye if local is None else local.as_matrix()
        p = int(motion.parents[j])
        out[j] = mat if p < 0 else out[p] @ mat
    return out


def anchor(toe: np.ndarray, heading: np.ndarray, a: int, b: int, where: str = "mean"
           ) -> tuple[np.ndarray, float]:
    """Where a lock holds the toe (3,) and the foot's heading: as the contact ``[a, b)``
    begins (``start``), or their means over it (``mean``: the stitching drifts the clip's
    foot through a contact; held at its mean, the foot is at most half that drift from the
    clip's and catches up half as far when it lifts)."""
    if where == "start":
        return toe[a], float(heading[a])
    mean = np.arctan2(np.sin(heading[a:b]).mean(), np.cos(heading[a:b]).mean())
    return toe[a:b].mean(axis=0), float(mean)


def lock_targets(world: np.ndarray, rot: Mapping[int, np.ndarray], leg: Leg,
                 locks: list[tuple[int, int, np.ndarray]], where: str = "mean"
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Where the ankle goes (F,3) and the foot's world rotation (F,3,3) with the locks
    applied: the clip's foot turned about the vertical through its toe to each lock's
    heading and moved so the toe is over the lock's place (:func:`anchor`), each by its
    weight; heights and the foot's roll stay the clip's own, except that a held toe never
    sinks below its median height over the contact (a junction's blend can push the clip's
    foot through the floor)."""
    ankle, toe = world[:, leg.ankle], world[:, leg.toe]
    heading = _heading(toe - ankle)
    turn, shift = np.zeros(len(world)), np.zeros_like(toe)
    for a, b, w in locks:
        place, facing = anchor(toe, heading, a, b, where)
        turn += w * wrap_pi(facing - heading)
        step = place - toe
        step[:, 1] = np.maximum(np.median(toe[a:b, 1]) - toe[:, 1], 0.0)
        shift += w[:, None] * step
    r = _rot_y(turn)
    target = toe + np.einsum("fij,fj->fi", r, ankle - toe)
    return target + shift, r @ rot[leg.ankle]


def pace_steps(contact: np.ndarray, toe: np.ndarray, heading: np.ndarray, min_frames: int,
               max_step: float, where: str = "mean", merge: float = 0.0) -> np.ndarray:
    """``contact`` with short contacts dropped; two locks a few frames apart (under
    ``min_frames``, often a junction of the stitching) that hold the foot within ``merge``
    of each other merged into one (no twitch of a step); and where a foot must travel from
    one lock to the next faster than ``max_step`` per frame, the gap between them widened
    (each lock shortened at that end, never under ``min_frames``): the stitching drifts the
    body away from a held foot, and the step that catches up needs the time a step takes."""
    out = drop_short(contact, min_frames)

    def travel(first: tuple[int, int], then: tuple[int, int]) -> float:
        return float(np.hypot(*(anchor(toe, heading, *then, where)[0]
                                - anchor(toe, heading, *first, where)[0])[[0, 2]]))

    held = runs(out)
    for (s1, b1), (a2, e2) in zip(held[:-1], held[1:], strict=True):
        if a2 - b1 < min_frames and travel((s1, b1), (a2, e2)) <= merge:
            out[b1:a2] = True
    held = runs(out)
    for (s1, b1), (a2, e2) in zip(held[:-1], held[1:], strict=True):
        extra = int(np.ceil(travel((s1, b1), (a2, e2)) / max_step)) - (a2 - b1)
        if extra <= 0:
            continue
        room_before, room_after = b1 - s1 - min_frames, e2 - a2 - min_frames
        before = min((extra + 1) // 2, room_before)
        after = min(extra - before, room_after)
        before = min(extra - after, room_before)  # what the later lock could not give
        out[b1 - before:b1] = False
        out[a2:a2 + after] = False
    return out


def swing_lift(toe: np.ndarray, heading: np.ndarray, contact: np.ndarray, min_frames: int,
               lift: float, where: str = "mean") -> np.ndarray:
    """(F,) how far to raise a foot between two of its contacts so the toe clears the floor
    by ``lift`` x sin(pi s) over the gap (at most half the way it travels): a foot that moves
    from one planted place to the next steps there instead of shuffling along the floor
    (the junctions of the stitching can squash a step to a few centimetres' lift)."""
    up = np.zeros(len(toe))
    held = runs(drop_short(contact, min_frames))
    for (start, b), (a, end) in zip(held[:-1], held[1:], strict=True):
        travel = float(np.hypot(*(anchor(toe, heading, a, end, where)[0]
                                  - anchor(toe, heading, start, b, where)[0])[[0, 2]]))
        s = np.arange(1, a - b + 1) / (a - b + 1)
        base = toe[b - 1, 1] + s * (toe[a, 1] - toe[b - 1, 1])
        want = base + min(lift, 0.5 * travel) * np.sin(np.pi * s)
        up[b:a] = np.maximum(want - toe[b:a, 1], 0.0)
    # A foot that does not travel is "raised" by rounding alone, which would make it held.
    up[up <= _NEGLIGIBLE * lift] = 0.0
    return up


def pelvis_drop(hips: np.ndarray, targets: np.ndarray, legs_m: np.ndarray, weights: np.ndarray,
                reach: float, smooth_frames: int, natural: np.ndarray | None = None
                ) -> np.ndarray:
    """(F,) how far to lower the body so every held foot is within ``reach`` x leg length of
    its hip, or as far as the clip's own leg reaches where that is further (hips, targets
    (L, F, 3); legs_m (L, F) leg lengths; weights (L, F); natural (L, F) the clip's
    hip-to-ankle distances): the least that does it, widened and averaged over
    ``smooth_frames`` so it never pops and never falls short."""
    need = np.zeros(hips.shape[1])
    if natural is None:
        natural = np.zeros_like(legs_m)
    for h, t, length, w, own in zip(hips, targets, legs_m, weights, natural, strict=True):
        r = np.maximum(reach * length, own)
        flat = np.hypot(h[:, 0] - t[:, 0], h[:, 2] - t[:, 2])
        rise = h[:, 1] - t[:, 1]
        over = np.sqrt(np.maximum(r**2 - flat**2, 0.0))
        short = rise - over
        # A foot held where the clip's own ankle is lies exactly at its reach: what is left
        # is rounding (of positions whose last bits differ between numpy's AVX-512 and AVX2
        # kernels) and must not decide that a frame needs lowering, and so its IK.
        short[short <= _NEGLIGIBLE * length] = 0.0
        need = np.maximum(need, np.where(w > 0, short, 0.0))
    if smooth_frames > 0 and need.any():
        size = 2 * smooth_frames + 1
        wide = maximum_filter1d(need, size, mode="nearest")
        smooth = uniform_filter1d(wide, size, mode="nearest")
        # The average is a running sum, which leaves rounding (either sign) where its window
        # has passed: exactly 0 where the window saw no need, else whether a frame is
        # lowered, and so solved by IK, hangs on the CPU's last bits.
        need = np.where(maximum_filter1d(wide, size, mode="nearest") > 0, smooth, 0.0)
    return need


def lock_feet(motion: Motion, legs: list[Leg], contacts: np.ndarray, root_y_col: int,
              cfg: FeetConfig | Mapping[str, Any], metres_per_unit: float = 1.0) -> Motion:
    """``motion`` with every foot held while it is in contact (``contacts`` (F, len(legs))),
    and lifted between two contacts where it would shuffle (``swing_lift_m``).

    ``root_y_col`` is the frame column of the root's vertical position channel (lowered
    where a held foot needs it); ``metres_per_unit`` the file's unit. Frames where nothing
    acts keep their channels exactly."""
    cfg = as_section(FeetConfig, cfg, "export.feet")
    n = motion.n_frames
    if n == 0 or not contacts.any():
        return motion
    dt = motion.frame_time
    blend = int(round(cfg.blend_s / dt))
    min_frames = max(1, int(round(cfg.min_contact_s / dt)))
    world = motion.positions().copy()
    rot = global_rotations(motion, [j for leg in legs for j in (leg.hip, leg.knee, leg.ankle)])
    weights, targets, feet_rot = [], [], []
    for k, leg in enumerate(legs):
        toe = world[:, leg.toe]
        heading = _heading(toe - world[:, leg.ankle])
        contact = pace_steps(contacts[:, k], toe, heading, min_frames,
                             cfg.step_speed_mps * dt / metres_per_unit, cfg.anchor,
                             cfg.merge_m / metres_per_unit)
        w, locks = lock_weights(contact, blend, min_frames)
        t, r = lock_targets(world, rot, leg, locks, cfg.anchor)
        up = swing_lift(toe, heading, contact, min_frames, cfg.swing_lift_m / metres_per_unit,
                        cfg.anchor)
        t[:, 1] += up
        weights.append(np.maximum(w, up > 0)), targets.append(t), feet_rot.append(r)
    hips = np.stack([world[:, leg.hip] for leg in legs])
    lengths = np.stack([np.linalg.norm(world[:, leg.knee] - world[:, leg.hip], axis=1)
                        + np.linalg.norm(world[:, leg.ankle] - world[:, leg.knee], axis=1)
                        for leg in legs])
    natural = np.stack([np.linalg.norm(world[:, leg.ankle] - world[:, leg.hip], axis=1)
                        for leg in legs])
    drop = pelvis_drop(hips, np.stack(targets), lengths, np.stack(weights), cfg.max_extension,
                       blend, natural)
    frames = motion.frames.copy()
    frames[:, root_y_col] -= drop
    world[:, :, 1] -= drop[:, None]
    for leg, w, target, foot_rot in zip(legs, weights, targets, feet_rot, strict=True):
        sel = np.flatnonzero((w > 0) | (drop > 0))
        if len(sel):
            _solve_leg(motion, frames, world, rot, leg, sel, target[sel], foot_rot[sel])
    return Motion(motion.joint_names, motion.parents, motion.offsets, motion.channels, frames,
                  motion.frame_time, motion.end_sites, list(motion.warnings), motion.source)


def _solve_leg(motion: Motion, frames: np.ndarray, world: np.ndarray,
               rot: Mapping[int, np.ndarray], leg: Leg, sel: np.ndarray, target: np.ndarray,
               foot_rot: np.ndarray) -> None:
    """Rewrite the hip, knee and ankle channels of frames ``sel`` so the ankle reaches
    ``target`` with world rotation ``foot_rot``; the knee stays on the clip's side."""
    hip, knee, ankle, toe = (world[sel, j] for j in (leg.hip, leg.knee, leg.ankle, leg.toe))
    forward = toe - ankle
    forward[:, 1] = 0.0
    forward /= np.maximum(np.linalg.norm(forward, axis=1, keepdims=True), 1e-9)
    # The pole is the clip's own knee off the hip-ankle line (not the thigh, which lies
    # nearly along that line and would hand the bend to the fallback); 2 mm per metre of
    # leg towards the toes decides only where the clip's leg is straight.
    axis = (ankle - hip) / np.maximum(np.linalg.norm(ankle - hip, axis=1, keepdims=True), 1e-9)
    off = (knee - hip) - np.sum((knee - hip) * axis, axis=1, keepdims=True) * axis
    length = np.linalg.norm(knee - hip, axis=1) + np.linalg.norm(ankle - knee, axis=1)
    pole = off + 0.002 * length[:, None] * forward
    turn_up, turn_low, _ = swings(hip, knee, ankle, target, pole=pole, fallback=forward)
    new_rot = {}
    chain = _chain(motion, leg.hip, leg.ankle)  # hip ... ankle's parent
    for j in chain:
        below_knee = _is_ancestor(motion, leg.knee, j)
        new_rot[j] = (turn_low @ turn_up if below_knee else turn_up) @ rot[j][sel]
    new_rot[leg.ankle] = foot_rot
    for j in (leg.hip, leg.knee, leg.ankle):
        p = int(motion.parents[j])
        parent = new_rot[p] if p in new_rot else rot[p][sel] if p >= 0 else np.eye(3)
        local = np.einsum("fji,fjk->fik", parent, new_rot[j])
        _write_rotation(motion, frames, j, sel, local)


def _chain(motion: Motion, top: int, bottom: int) -> list[int]:
    """Joints from ``top`` down to ``bottom``'s parent (``bottom`` must lie under ``top``)."""
    out = []
    j = int(motion.parents[bottom])
    while j >= 0:
        out.append(j)
        if j == top:
            return out[::-1]
        j = int(motion.parents[j])
    raise ValueError(f"joint {motion.joint_names[bottom]} is not under {motion.joint_names[top]}")


def _is_ancestor(motion: Motion, a: int, j: int) -> bool:
    """Whether ``a`` is ``j`` or one of its ancestors."""
    while j >= 0:
        if j == a:
            return True
        j = int(motion.parents[j])
    return False


def _write_rotation(motion: Motion, frames: np.ndarray, joint: int, sel: np.ndarray,
                    local: np.ndarray) -> None:
    """A joint's rotation channels of frames ``sel`` set to ``local`` (F,3,3), each angle the
    turn nearest its old value (the same rotation, and no 360-degree jumps for players)."""
    start = motion.channel_offsets[joint]
    cols = [int(start + k) for k, c in enumerate(motion.channels[joint]) if c.endswith("rotation")]
    order = "".join(motion.channels[joint][c - start][0] for c in cols)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # gimbal lock: any equivalent angles do
        euler = Rotation.from_matrix(local).as_euler(order, degrees=True)
    old = frames[np.ix_(sel, cols)]
    frames[np.ix_(sel, cols)] = old + wrap_180(euler - old)
