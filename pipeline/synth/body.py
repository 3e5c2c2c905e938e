"""From the director's timeline to joint channels: tracks, footwork, strikes, IK.

Per fighter and frame: the body centre and heading (always towards the opponent), keyframed
tracks (pelvis drop, spine, neck, hand weights), hand targets (guard, strike, block...),
feet planted until their stance anchor drifts away (then one foot steps at a time, so a
planted foot never slides), legs and arms solved by two-bone IK.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline import ik
from pipeline.geometry import wrap_pi
from pipeline.synth.director import Director, Segment, min_jerk
from pipeline.synth.repertoire import HandMove
from pipeline.synth.rig import ANKLE_HEIGHT_CM, INDEX, JOINT_NAMES, Performer

# Guard hand positions and elbow poles in the chest frame (x left, y up, z forward), metres.
_GUARD = {"l": np.array([0.13, 0.24, 0.30]), "r": np.array([-0.10, 0.22, 0.17])}
_GUARD_POLE = np.array([0.6, -1.0, -0.5])
_BLEND_S = 0.15  # a cut action hands over to the next one over this long
_SPINE_SHARE = (("Spine", 0.3), ("Spine1", 0.3), ("Chest", 0.4))


@dataclass
class Body:
    """Everything computed for one fighter, frame by frame (world metres, degrees)."""

    performer: Performer
    centre: np.ndarray  # (F, 2)
    heading: np.ndarray  # (F,) radians
    drop: np.ndarray
    spine: np.ndarray  # (F, 3)
    neck: np.ndarray  # (F, 3)
    rot: dict[str, np.ndarray]  # world rotation matrices of the torso chain
    pos: dict[str, np.ndarray]  # world positions of the torso chain


def _frames(seg: Segment, fps: float) -> tuple[int, int]:
    return int(round(seg.start * fps)), int(round(seg.end * fps))


def _keyframed(keys: tuple, tau: np.ndarray, width: int) -> np.ndarray:
    """Evaluate keyframes [(tau, value)] from a zero start, min-jerk between keys."""
    out = np.zeros((tau.size, width))
    prev_t, prev_v = 0.0, np.zeros(width)
    for kt, kv in keys:
        v = np.atleast_1d(np.asarray(kv, dtype=float))
        inside = (tau >= prev_t) & (tau <= kt)
        if kt > prev_t:
            s = min_jerk((tau[inside] - prev_t) / (kt - prev_t))
            out[inside] = prev_v + np.asarray(s)[:, None] * (v - prev_v)
        prev_t, prev_v = kt, v
    out[tau > prev_t] = prev_v
    return out


def _blend_cuts(track: np.ndarray, starts: list[int], fps: float) -> None:
    """Make a track continuous where one action cut another: the jump at each start decays
    to zero over ``_BLEND_S`` with a min-jerk profile (in place)."""
    n = int(round(_BLEND_S * fps))
    ramp = 1.0 - np.asarray(min_jerk(np.arange(n) / n))
    for s in starts:
        if s <= 0 or s >= track.shape[0]:
            continue
        jump = track[s - 1] - track[s]
        if np.any(np.abs(jump) > 1e-9):
            m = min(n, track.shape[0] - s)
            track[s:s + m] += ramp[:m, None] * jump if track.ndim == 2 else ramp[:m] * jump


def centre_and_heading(director: Director, fps: float, n: int) -> dict[str, tuple]:
    t = np.arange(n) / fps
    centres = {}
    for f, segs in director.segments.items():
        c = np.empty((n, 2))
        c[:] = director.start_centre[f]
        for seg in segs:
            a, b = _frames(seg, fps)
            tau = (t[a:b] - seg.start) / (seg.planned * seg.move_end)
            c[a:b] = seg.c0 + np.asarray(min_jerk(tau))[:, None] * seg.disp
        centres[f] = c
    out = {}
    for f, o in (("A", "B"), ("B", "A")):
        d = centres[o] - centres[f]
        out[f] = (centres[f], np.arctan2(d[:, 0], d[:, 1]))
    return out


def tracks(segs: list[Segment], fps: float, n: int) -> dict[str, np.ndarray]:
    """Pelvis drop, spine and neck offsets, and per-hand weights, over all frames."""
    t = np.arange(n) / fps
    drop, spine, neck = np.zeros((n, 1)), np.zeros((n, 3)), np.zeros((n, 3))
    starts = []
    for seg in segs:
        a, b = _frames(seg, fps)
        if b <= a:
            continue
        starts.append(a)
        tau = (t[a:b] - seg.start) / seg.planned
        spec = seg.spec
        if spec.drop:
            drop[a:b] = seg.amp * _keyframed(spec.drop, tau, 1)
        if spec.spine:
            spine[a:b] = seg.amp * _keyframed(spec.spine, tau, 3)
        if spec.neck:
            neck[a:b] = seg.amp * _keyframed(spec.neck, tau, 3)
    for track in (drop, spine, neck):
        _blend_cuts(track, starts, fps)
    return {"drop": drop[:, 0], "spine": spine, "neck": neck, "starts": np.array(starts)}


def torso(performer: Performer, centre: np.ndarray, heading: np.ndarray, tr: dict,
          fps: float, cfg: dict, phase: float) -> Body:
    """World rotations and positions of the pelvis, spine chain, neck, head and shoulders."""
    n = centre.shape[0]
    t = np.arange(n) / fps
    off = performer.offsets_cm / 100.0
    leg = performer.leg_m
    pelvis_y = ANKLE_HEIGHT_CM * performer.scale / 100 + off[INDEX["LeftHip"], 1] * -1 \
        + cfg["crouch"] * leg
    root = np.column_stack([centre[:, 0], pelvis_y - tr["drop"], centre[:, 1]])
    yaw = np.degrees(heading) + cfg["blade_deg"]
    rot = {"Hips": ik.yaw_matrices(yaw)}
    pos = {"Hips": root}
    breathing = cfg["breath_deg"] * np.sin(2 * np.pi * t / cfg["breath_period_s"] + phase)
    base = np.array(cfg["spine_base_deg"], dtype=float)
    parent = "Hips"
    euler: dict[str, np.ndarray] = {}
    for joint, share in _SPINE_SHARE:
        e = (tr["spine"] + base) * share
        if joint == "Chest":
            e = e.copy()
            e[:, 1] += breathing
        euler[joint] = e
        pos[joint] = pos[parent] + np.einsum("fij,j->fi", rot[parent], off[INDEX[joint]])
        rot[joint] = rot[parent] @ ik.euler_matrices(e)
        parent = joint
    neck_base = np.array(cfg["neck_base_deg"], dtype=float)
    for joint, parent_j in (("Neck", "Chest"), ("Head", "Neck")):
        e = (tr["neck"] + neck_base) * 0.5
        euler[joint] = e
        pos[joint] = pos[parent_j] + np.einsum("fij,j->fi", rot[parent_j], off[INDEX[joint]])
        rot[joint] = rot[parent_j] @ ik.euler_matrices(e)
    for side in ("Left", "Right"):
        collar = pos["Chest"] + np.einsum("fij,j->fi", rot["Chest"], off[INDEX[f"{side}Collar"]])
        pos[f"{side}Shoulder"] = collar + np.einsum("fij,j->fi", rot["Chest"],
                                                    off[INDEX[f"{side}Shoulder"]])
    body = Body(performer, centre, heading, tr["drop"], tr["spine"], tr["neck"], rot, pos)
    body.euler = euler  # type: ignore[attr-defined]
    return body


def strike_point(body: Body, target: str, frame: int, towards: np.ndarray,
                 standoff: float) -> np.ndarray:
    """Where a strike aims on ``body`` at ``frame``: the face or the solar plexus, ``standoff``
    metres out towards the attacker (``towards`` is a unit vector to the attacker, world)."""
    if target == "head":
        p = body.pos["Head"][frame] + np.array([0.0, 0.05, 0.0])
    else:
        p = body.pos["Spine1"][frame].copy()
    return p + standoff * towards


def hands(segs: list[Segment], me: Body, opp: Body, fps: float, cfg: dict) -> dict:
    """World targets and elbow poles of both hands over all frames."""
    n = me.centre.shape[0]
    t = np.arange(n) / fps
    chest_r, chest_p = me.rot["Chest"], me.pos["Chest"]
    out = {}
    for side in ("l", "r"):
        mirror = np.array([1.0 if side == "l" else -1.0, 1.0, 1.0])
        guard = chest_p + np.einsum("fij,j->fi", chest_r, _GUARD[side])
        weight = np.zeros(n)
        goal = guard.copy()
        arc = np.zeros((n, 3))
        pole_local = np.tile(_GUARD_POLE * mirror, (n, 1))
        starts = []
        for seg in segs:
            move: HandMove | None = seg.spec.hands.get(side)
            a, b = _frames(seg, fps)
            if b <= a:
                continue
            starts.append(a)
            if move is None:
                continue
            tau = (t[a:b] - seg.start) / seg.planned
            w = np.clip(_keyframed(move.weight, tau, 1)[:, 0], 0.0, 1.0)
            weight[a:b] = w
            if move.goal == "strike":
                goal[a:b] = _strike_goal(seg, me, opp, fps, cfg)
            else:
                goal[a:b] = chest_p[a:b] + np.einsum("fij,j->fi", chest_r[a:b],
                                                     np.array(move.goal) * seg.amp ** 0.5)
            arc[a:b] = np.einsum("fij,j->fi", chest_r[a:b], np.array(move.arc)) \
                * np.sin(np.pi * w)[:, None]
            pole_local[a:b] = (1 - w)[:, None] * _GUARD_POLE * mirror \
                + w[:, None] * np.array(move.pole) * mirror
        target = guard + weight[:, None] * (goal - guard) + arc
        offset = target - guard
        _blend_cuts(offset, starts, fps)
        pole = np.einsum("fij,fj->fi", chest_r, pole_local)
        out[side] = (guard + offset, pole)
    return out


def _strike_goal(seg: Segment, me: Body, opp: Body, fps: float, cfg: dict) -> np.ndarray:
    """The fixed world point a strike travels to (see Director for the aim modes)."""
    assert seg.impact_t is not None and seg.spec.target is not None
    n = me.centre.shape[0]
    if seg.aim.get("mode") == "track":
        frame = min(int(round(seg.impact_t * fps)), n - 1)
    else:
        frame = min(int(round(seg.aim["seen_t"] * fps)), n - 1)
    f0 = min(int(round(seg.start * fps)), n - 1)
    towards = np.array([me.centre[f0, 0] - opp.centre[f0, 0], 0.0,
                        me.centre[f0, 1] - opp.centre[f0, 1]])
    towards /= max(np.linalg.norm(towards), 1e-9)
    # A landing strike's wrist stops at the surface (the fist beyond it makes the contact); a
    # missed one ends short of where the head was, since the head is already moving away.
    standoff = cfg["standoff_m"]["hit" if seg.aim.get("mode") == "track" else "miss"]
    point = strike_point(opp, seg.spec.target, frame, towards, standoff)
    deflect = seg.aim.get("deflect")
    if deflect == "parry":
        lateral = np.array([towards[2], 0.0, -towards[0]])
        point = point + cfg["parry_deflect_m"] * lateral
    elif deflect == "high_block":
        point = point + cfg["block_stop_m"] * towards
    return point


def feet(segs: list[Segment], body: Body, fps: float, cfg: dict,
         kick_goals: dict[int, np.ndarray]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Ankle targets (F,3) and foot yaw (F,) per foot: planted feet stay put; a foot steps
    when its stance anchor drifts more than ``step_trigger_m`` away; kicks override."""
    n = body.centre.shape[0]
    s = body.performer.scale
    ankle_y = ANKLE_HEIGHT_CM * s / 100
    yaw = body.heading
    stance = {"l": np.array(cfg["stance_m"]["lead"]) * s, "r": np.array(cfg["stance_m"]["rear"]) * s}
    yaw_off = {"l": math.radians(cfg["foot_yaw_deg"]["lead"]),
               "r": math.radians(cfg["foot_yaw_deg"]["rear"])}
    anchors = {}
    for side, (lx, lz) in stance.items():
        c, si = np.cos(yaw), np.sin(yaw)
        anchors[side] = np.column_stack([body.centre[:, 0] + lx * c + lz * si,
                                         np.full(n, ankle_y),
                                         body.centre[:, 1] - lx * si + lz * c])
    # Kick intervals: frames where one foot follows a kick path instead of the stepping rule.
    kick_frames: dict[str, list[tuple[int, int, Segment]]] = {"l": [], "r": []}
    for seg in segs:
        if seg.spec.limb in ("l_foot", "r_foot"):
            a, b = _frames(seg, fps)
            kick_frames[seg.spec.limb[0]].append((a, min(b, n), seg))
    swing_n = max(2, int(round(cfg["swing_s"] * fps)))
    trigger = cfg["step_trigger_m"] * s
    lift = cfg["step_lift_m"] * s
    pos = {k: np.empty((n, 3)) for k in "lr"}
    fyaw = {k: np.empty(n) for k in "lr"}
    planted = {k: anchors[k][0].copy() for k in "lr"}
    planted_yaw = {k: yaw[0] + yaw_off[k] for k in "lr"}
    swing: dict[str, tuple[int, np.ndarray, np.ndarray, float, float] | None] = {"l": None, "r": None}
    kick_at = {k: {a: (a, b, seg) for a, b, seg in kick_frames[k]} for k in "lr"}
    in_kick: dict[str, tuple[int, int, Segment] | None] = {"l": None, "r": None}
    for i in range(n):
        for k in "lr":
            # A kick ends before the next starts: a kick thrown on the frame the last one
            # ends was skipped once (its foot stayed planted under a kick's label).
            if in_kick[k] is not None and i >= in_kick[k][1]:
                in_kick[k] = None
                planted[k] = pos[k][i - 1].copy()
                planted[k][1] = ankle_y
                planted_yaw[k] = fyaw[k][i - 1]
            if in_kick[k] is None and i in kick_at[k]:
                in_kick[k] = kick_at[k][i]
                if swing[k] is not None and i > 0:  # a kick out of a step starts where the foot is
                    planted[k] = pos[k][i - 1].copy()
                swing[k] = None
        moving = [k for k in "lr" if swing[k] is not None or in_kick[k] is not None]
        if not moving:
            # Rounded to a nanometre: the two feet often drift equally (a straight step), and
            # which one steps must not hang on the last bits of sin/cos, which vary by CPU.
            errs = {k: round(float(np.linalg.norm(anchors[k][min(i + swing_n, n - 1)]
                                                  - planted[k])), 9) for k in "lr"}
            k = max(errs, key=lambda key: errs[key])  # ties: the lead (left) foot
            if errs[k] > trigger:
                j = min(i + swing_n, n - 1)
                swing[k] = (i, planted[k].copy(), anchors[k][j].copy(), planted_yaw[k],
                            yaw[j] + yaw_off[k])
        for k in "lr":
            if in_kick[k] is not None:
                a, b, seg = in_kick[k]
                pos[k][i] = _kick_position(seg, i, a, b, planted[k], anchors[k][b - 1],
                                           kick_goals[id(seg)], body, fps, ankle_y)
                fyaw[k][i] = planted_yaw[k]
                continue
            sw = swing[k]
            if sw is None:
                pos[k][i], fyaw[k][i] = planted[k], planted_yaw[k]
                continue
            i0, p0, p1, y0, y1 = sw
            tau = (i - i0) / swing_n
            m = float(min_jerk(tau))
            pos[k][i] = p0 + m * (p1 - p0)
            pos[k][i, 1] = ankle_y + lift * 4 * tau * (1 - tau)
            fyaw[k][i] = y0 + m * wrap_pi(y1 - y0)
            if tau >= 1.0:
                planted[k], planted_yaw[k] = p1.copy(), y1
                swing[k] = None
    return {k: (pos[k], fyaw[k]) for k in "lr"}


def _kick_position(seg: Segment, i: int, a: int, b: int, start: np.ndarray, end: np.ndarray,
                   goal: np.ndarray, body: Body, fps: float, ankle_y: float) -> np.ndarray:
    """The kicking ankle: planted -> chamber -> target (at impact) -> chamber -> planted."""
    assert seg.spec.impact is not None
    tau = (i / fps - seg.start) / seg.planned
    hip = body.pos["Hips"][min(i, body.pos["Hips"].shape[0] - 1)]
    # Chamber: the foot tucked under a raised knee, a third of the way to the target.
    chamber = hip + 0.33 * (goal - hip)
    chamber[1] = 0.5 * (hip[1] + ankle_y) + 0.1
    imp = seg.spec.impact
    keys = [(0.0, start), (imp * 0.6, chamber), (imp, goal), (imp + (1 - imp) * 0.45, chamber),
            (1.0, end)]
    for (t0, p0), (t1, p1) in zip(keys, keys[1:], strict=False):
        if tau <= t1:
            m = float(min_jerk((tau - t0) / (t1 - t0)))
            p = p0 + m * (p1 - p0)
            p[1] = max(p[1], ankle_y)
            return p
    return end.copy()


def kick_goal(seg: Segment, me: Body, opp: Body, fps: float, cfg: dict) -> np.ndarray:
    """The ankle's target for a kick: the strike point pulled back by the foot's length."""
    goal = _strike_goal(seg, me, opp, fps, cfg)
    hip = me.pos["Hips"][min(int(round(seg.start * fps)), me.centre.shape[0] - 1)]
    back = hip - goal
    back[1] = 0.0
    back /= max(np.linalg.norm(back), 1e-9)
    return goal + 0.08 * back


def channels(body: Body, hand: dict, foot: dict, cfg: dict, rng: np.random.Generator) -> tuple:
    """Root positions (F,3) metres and Euler angles (F,22,3) in (Z,X,Y) channel order."""
    perf = body.performer
    off = perf.offsets_cm / 100.0
    n = body.centre.shape[0]
    euler = np.zeros((n, len(JOINT_NAMES), 3))
    # Euler arrays are stored as (Z, X, Y) to match the channel order.
    yaw = np.degrees(body.heading) + cfg["blade_deg"]
    euler[:, INDEX["Hips"], 2] = yaw
    for joint, e in body.euler.items():  # type: ignore[attr-defined]
        euler[:, INDEX[joint]] = e
    for side, name in (("l", "Left"), ("r", "Right")):
        target, pole = hand[side]
        shoulder = body.pos[f"{name}Shoulder"]
        outward = body.rot["Chest"][:, :, 0] * (1.0 if side == "l" else -1.0)
        _, e_sh, flex = ik.two_bone(shoulder, target, pole, perf.length_m(f"{name}Elbow"),
                                    perf.length_m(f"{name}Wrist"), body.rot["Chest"],
                                    fallback=outward)
        euler[:, INDEX[f"{name}Shoulder"]] = e_sh
        euler[:, INDEX[f"{name}Elbow"], 1] = flex  # bends about x, away from the pole
    hips_r = body.rot["Hips"]
    forward = hips_r[:, :, 2]
    for side, name in (("l", "Left"), ("r", "Right")):
        ankle, fyaw = foot[side]
        hip = body.pos["Hips"] + np.einsum("fij,j->fi", hips_r, off[INDEX[f"{name}Hip"]])
        lateral = hips_r[:, :, 0] * (0.15 if side == "l" else -0.15)
        up = np.broadcast_to(np.array([0.0, 1.0, 0.0]), hip.shape)
        # Knees point forward and up: for a standing leg the up part lies along the limb and
        # drops out; for a raised (kicking) leg it keeps the knee from flipping.
        g_thigh, e_hip, flex = ik.two_bone(hip, ankle, forward + lateral + 0.8 * up,
                                           perf.length_m(f"{name}Knee"),
                                           perf.length_m(f"{name}Ankle"), hips_r, fallback=up)
        euler[:, INDEX[f"{name}Hip"]] = e_hip
        euler[:, INDEX[f"{name}Knee"], 1] = flex
        g_shin = g_thigh @ ik.flexion_matrices(flex)
        g_foot = ik.yaw_matrices(np.degrees(fyaw))
        euler[:, INDEX[f"{name}Ankle"]] = ik.local_euler(g_shin, g_foot)
    root = body.pos["Hips"].copy()
    jitter = cfg["jitter"]
    euler += rng.normal(0.0, jitter["angle_deg"], euler.shape)
    root += rng.normal(0.0, jitter["position_m"], root.shape)
    # scipy returns (Z, X, Y) for "ZXY": already channel order.
    return root, euler
