"""The synthetic fighters' repertoire: 25 actions in four categories.

Each action is keyframed on a few tracks (pelvis drop, spine bend, neck, hands, kicking foot)
as offsets from the guard pose; a keyframe's time is a fraction of the action's duration and
the first keyframe is always "where the previous action left off", so actions chain smoothly
even when a hit cuts one short.

Angles (degrees) are (Z, X, Y) in the fighter's frame: +X flexes forward, -Z bends towards
the fighter's left, +Y turns the chest to the fighter's left. Lengths are metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, TypeAlias

Category: TypeAlias = Literal["attack", "defense", "transition", "reaction", "idle"]
Limb: TypeAlias = Literal["l_hand", "r_hand", "l_foot", "r_foot"]
Key: TypeAlias = tuple[float, tuple[float, ...]]


@dataclass(frozen=True)
class HandMove:
    """A hand leaving the guard: towards the opponent (``goal='strike'``) or to a point in the
    fighter's chest frame (``goal=(x, y, z)``), with weight keyframes (0 = guard, 1 = goal)
    and an arc (chest frame, metres) bulging the path midway. ``pole`` (where the elbow
    points, chest frame) is given for the left hand and mirrored for the right; goals and arcs
    are given per hand as they are."""

    goal: Literal["strike"] | tuple[float, float, float]
    weight: tuple[tuple[float, float], ...]
    arc: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pole: tuple[float, float, float] = (0.4, -1.0, -0.3)


@dataclass(frozen=True)
class ActionSpec:
    label: str
    category: Category
    duration_s: float
    move: tuple[float, float] = (0.0, 0.0)  # (lateral to the left, forward), metres
    impact: float | None = None  # fraction of the duration at which a strike lands
    limb: Limb | None = None
    target: Literal["head", "torso"] | None = None
    drop: tuple[tuple[float, float], ...] = ()
    spine: tuple[Key, ...] = ()
    neck: tuple[Key, ...] = ()
    hands: dict[str, HandMove] = field(default_factory=dict)


def _w(rise: float, hold: float) -> tuple[tuple[float, float], ...]:
    """Weight keyframes: up to 1 at ``rise``, held until ``hold``, back to 0 at the end."""
    return ((0.0, 0.0), (rise, 1.0), (hold, 1.0), (1.0, 0.0))


_STRAIGHT_POLE = (0.5, -1.0, -0.2)
_HOOK_POLE = (1.0, 0.1, -0.3)

REPERTOIRE: dict[str, ActionSpec] = {s.label: s for s in [
    # ---- attacks (orthodox: left = lead hand and foot)
    ActionSpec("jab", "attack", 0.40, move=(0.0, 0.04), impact=0.42, limb="l_hand", target="head",
               spine=((0.42, (0, 6, -8)), (1.0, (0, 0, 0))),
               hands={"l": HandMove("strike", _w(0.42, 0.5), pole=_STRAIGHT_POLE)}),
    ActionSpec("cross", "attack", 0.50, move=(0.0, 0.08), impact=0.45, limb="r_hand",
               target="head", spine=((0.45, (0, 10, 28)), (1.0, (0, 0, 0))),
               hands={"r": HandMove("strike", _w(0.45, 0.52), pole=_STRAIGHT_POLE)}),
    ActionSpec("lead_hook", "attack", 0.55, move=(0.0, 0.03), impact=0.5, limb="l_hand",
               target="head", spine=((0.2, (0, 4, 12)), (0.5, (0, 6, -30)), (1.0, (0, 0, 0))),
               hands={"l": HandMove("strike", _w(0.5, 0.56), arc=(0.35, 0.0, -0.05),
                                    pole=_HOOK_POLE)}),
    ActionSpec("rear_hook", "attack", 0.60, move=(0.0, 0.06), impact=0.5, limb="r_hand",
               target="head", spine=((0.2, (0, 4, -10)), (0.5, (0, 6, 34)), (1.0, (0, 0, 0))),
               hands={"r": HandMove("strike", _w(0.5, 0.56), arc=(-0.35, 0.0, -0.05),
                                    pole=_HOOK_POLE)}),
    ActionSpec("lead_uppercut", "attack", 0.55, move=(0.0, 0.05), impact=0.5, limb="l_hand",
               target="head", drop=((0.25, 0.06), (0.5, 0.0), (1.0, 0.0)),
               spine=((0.25, (-6, 10, -10)), (0.5, (0, -4, -18)), (1.0, (0, 0, 0))),
               hands={"l": HandMove("strike", _w(0.5, 0.56), arc=(0.0, -0.3, -0.05),
                                    pole=(0.3, -1.0, 0.6))}),
    ActionSpec("rear_uppercut", "attack", 0.60, move=(0.0, 0.07), impact=0.5, limb="r_hand",
               target="head", drop=((0.25, 0.07), (0.5, 0.0), (1.0, 0.0)),
               spine=((0.25, (6, 10, 10)), (0.5, (0, -4, 26)), (1.0, (0, 0, 0))),
               hands={"r": HandMove("strike", _w(0.5, 0.56), arc=(0.0, -0.3, -0.05),
                                    pole=(-0.3, -1.0, 0.6))}),
    ActionSpec("body_shot", "attack", 0.55, move=(0.0, 0.08), impact=0.5, limb="r_hand",
               target="torso", drop=((0.5, 0.12), (1.0, 0.0)),
               spine=((0.5, (6, 18, 24)), (1.0, (0, 0, 0))),
               hands={"r": HandMove("strike", _w(0.5, 0.58), arc=(-0.1, -0.15, 0.0),
                                    pole=_STRAIGHT_POLE)}),
    ActionSpec("front_kick", "attack", 0.95, move=(0.0, 0.12), impact=0.45, limb="r_foot",
               target="torso", spine=((0.45, (0, -14, 10)), (1.0, (0, 0, 0))),
               hands={"r": HandMove((-0.15, 0.05, 0.05), _w(0.3, 0.6))}),
    ActionSpec("roundhouse_kick", "attack", 1.05, move=(0.0, 0.10), impact=0.5, limb="r_foot",
               target="torso", spine=((0.5, (18, -8, 40)), (1.0, (0, 0, 0))),
               hands={"r": HandMove((-0.28, 0.0, 0.12), _w(0.4, 0.6), pole=(0.3, -1.0, -0.2)),
                      "l": HandMove((0.05, 0.3, 0.2), _w(0.35, 0.65))}),
    # ---- defenses
    ActionSpec("slip_left", "defense", 0.45, spine=((0.4, (-32, 8, 6)), (1.0, (0, 0, 0))),
               drop=((0.4, 0.05), (1.0, 0.0))),
    ActionSpec("slip_right", "defense", 0.45, spine=((0.4, (32, 8, -6)), (1.0, (0, 0, 0))),
               drop=((0.4, 0.05), (1.0, 0.0))),
    ActionSpec("parry", "defense", 0.40, spine=((0.4, (0, 0, -8)), (1.0, (0, 0, 0))),
               hands={"r": HandMove((0.02, 0.32, 0.42), _w(0.35, 0.5))}),
    ActionSpec("high_block", "defense", 0.55, spine=((0.3, (0, 14, 0)), (1.0, (0, 0, 0))),
               drop=((0.3, 0.04), (1.0, 0.0)),
               hands={"l": HandMove((0.09, 0.46, 0.16), _w(0.25, 0.7), pole=(1.0, -0.5, 0.0)),
                      "r": HandMove((-0.09, 0.46, 0.16), _w(0.25, 0.7),
                                    pole=(1.0, -0.5, 0.0))}),
    ActionSpec("duck", "defense", 0.55, drop=((0.4, 0.24), (1.0, 0.0)),
               spine=((0.4, (0, 26, 0)), (1.0, (0, 0, 0))), neck=((0.4, (0, -16, 0)),
                                                                  (1.0, (0, 0, 0)))),
    ActionSpec("sway_back", "defense", 0.50, move=(0.0, -0.06),
               spine=((0.4, (0, -24, 0)), (1.0, (0, 0, 0))), neck=((0.4, (0, 10, 0)),
                                                                   (1.0, (0, 0, 0)))),
    ActionSpec("step_back", "defense", 0.50, move=(0.0, -0.42), drop=((0.35, 0.07), (1.0, 0.0)),
               spine=((0.3, (0, -16, 0)), (1.0, (0, 0, 0)))),
    # ---- transitions and idle
    ActionSpec("step_forward", "transition", 0.45, move=(0.0, 0.26)),
    ActionSpec("step_backward", "transition", 0.45, move=(0.0, -0.26)),
    ActionSpec("step_left", "transition", 0.45, move=(0.26, 0.0),
               spine=((0.5, (-4, 0, 0)), (1.0, (0, 0, 0)))),
    ActionSpec("step_right", "transition", 0.45, move=(-0.26, 0.0),
               spine=((0.5, (4, 0, 0)), (1.0, (0, 0, 0)))),
    ActionSpec("circle", "transition", 1.15, move=(0.55, 0.0),
               spine=((0.5, (-3, 0, 6)), (1.0, (0, 0, 0)))),
    ActionSpec("guard", "idle", 0.9),
    # ---- reactions (forced when a strike lands)
    ActionSpec("head_hit", "reaction", 0.55, move=(0.0, -0.12),
               spine=((0.2, (-8, -14, 16)), (1.0, (0, 0, 0))), neck=((0.15, (-10, -30, 16)),
                                                                    (1.0, (0, 0, 0))),
               hands={"l": HandMove((0.30, 0.28, 0.02), _w(0.25, 0.45)),
                      "r": HandMove((-0.30, 0.28, 0.02), _w(0.25, 0.45))}),
    ActionSpec("body_hit", "reaction", 0.60, move=(0.0, -0.06), drop=((0.3, 0.10), (1.0, 0.0)),
               spine=((0.3, (0, 30, 0)), (1.0, (0, 0, 0))),
               hands={"l": HandMove((0.12, 0.0, 0.22), _w(0.25, 0.6)),
                      "r": HandMove((-0.12, 0.0, 0.22), _w(0.25, 0.6))}),
    ActionSpec("stagger", "reaction", 1.00, move=(0.12, -0.40), drop=((0.3, 0.08), (1.0, 0.0)),
               spine=((0.25, (10, -18, 14)), (0.6, (-6, 6, -6)), (1.0, (0, 0, 0))),
               neck=((0.2, (0, -22, 0)), (1.0, (0, 0, 0))),
               hands={"l": HandMove((0.28, -0.15, 0.1), _w(0.3, 0.6)),
                      "r": HandMove((-0.28, -0.15, 0.1), _w(0.3, 0.6))}),
]}

ATTACKS = [s.label for s in REPERTOIRE.values() if s.category == "attack"]
