"""Canonical skeleton: every rig's joints map onto the same 19 names, and units become metres.

Name matching strips namespace prefixes (``mixamorig:``, ``CC_Base_``), finds the side marker
(``Left``/``Right``, ``L_``/``_R``, ``.l``) and compares the remaining base name with ordered
synonym lists, so the first synonym present wins (``LeftArm`` before ``LeftShoulder``, which
is the clavicle in CMU and Mixamo rigs but the upper arm in others).
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal, TypeAlias

import numpy as np

from pipeline.errors import RingsideError

CANONICAL_JOINTS: tuple[str, ...] = (
    "pelvis", "spine", "chest", "neck", "head",
    "l_shoulder", "l_elbow", "l_wrist", "r_shoulder", "r_elbow", "r_wrist",
    "l_hip", "l_knee", "l_ankle", "l_toe", "r_hip", "r_knee", "r_ankle", "r_toe",
)

Side: TypeAlias = Literal["l", "r", ""]
UNIT_SCALE: dict[str, float] = {"m": 1.0, "cm": 0.01, "mm": 0.001, "inch": 0.0254}

# Base-name synonyms per canonical joint, most specific first.
_SYNONYMS: dict[str, tuple[str, ...]] = {
    "pelvis": ("hips", "pelvis", "hip", "root"),
    "spine": ("spine", "ab", "abdomen", "waist", "lowerback", "spine01", "spine1", "torso"),
    "chest": ("chest", "upperchest", "spine2", "spine02", "spine1", "spine01", "thorax",
              "spine3", "upperback"),
    "neck": ("neck", "neck1", "necktwist01", "neck01", "lowerneck"),
    "head": ("head",),
    "shoulder": ("upperarm", "arm", "humerus", "shoulder"),
    "elbow": ("forearm", "lowerarm", "elbow"),
    "wrist": ("hand", "wrist"),
    "hip": ("upleg", "upperleg", "thigh", "hip", "femur"),
    "knee": ("lowerleg", "leg", "knee", "calf", "shin", "tibia"),
    "ankle": ("foot", "ankle"),
    "toe": ("toebase", "toes", "toe", "toe0", "ball"),
}

_PREFIXES = re.compile(r"^(?:.*:|cc_base_|bip0?1[ _]?|b_)", re.IGNORECASE)
_SIDE_PATTERNS: tuple[tuple[re.Pattern[str], int], ...] = (
    (re.compile(r"^(left|right)(.+)$", re.IGNORECASE), 1),
    (re.compile(r"^(.+?)(left|right)$", re.IGNORECASE), 2),
    (re.compile(r"^([lr])[_.\s-](.+)$", re.IGNORECASE), 1),
    (re.compile(r"^(.+?)[_.\s-]([lr])$", re.IGNORECASE), 2),
    (re.compile(r"^([LR])([A-Z].*)$"), 1),
)


class SkeletonError(RingsideError):
    """A rig that cannot be mapped onto the canonical joints."""


def split_name(name: str) -> tuple[Side, str]:
    """Split a joint name into (side, normalised base name): ``'mixamorig:LeftArm'`` -> ('l', 'arm')."""
    bare = _PREFIXES.sub("", name.strip())
    side: Side = ""
    for pattern, side_group in _SIDE_PATTERNS:
        m = pattern.match(bare)
        if m:
            marker = m.group(side_group).lower()
            side = "l" if marker.startswith("l") else "r"
            bare = m.group(3 - side_group)
            break
    return side, re.sub(r"[\s_.\-]", "", bare).lower()


def _performer_prefix(joint_names: Sequence[str]) -> str:
    """A prefix every joint shares up to a separator (``A_``, ``fighter2.``), e.g. when one
    file holds two performers whose joints are told apart by a prefix."""
    if len(joint_names) < 2:
        return ""
    prefix = os.path.commonprefix(list(joint_names))
    cut = max(prefix.rfind(c) for c in ":_.- ")
    return prefix[: cut + 1] if cut >= 0 else ""


def auto_joint_map(joint_names: Sequence[str]) -> dict[str, str]:
    """Best guess of canonical joint -> rig joint name; canonical joints not found are absent."""
    by_key: dict[tuple[str, str], str] = {}
    cut = len(_performer_prefix(joint_names))
    for name in joint_names:
        by_key.setdefault(split_name(name[cut:]), name)
    mapping: dict[str, str] = {}
    for canon in CANONICAL_JOINTS:
        side, base = (canon[0], canon[2:]) if canon[1] == "_" else ("", canon)
        for synonym in _SYNONYMS[base]:
            found = by_key.get((side, synonym))
            if found is not None and found not in mapping.values():
                mapping[canon] = found
                break
    return mapping


def resolve_joint_map(joint_names: Sequence[str], override: Mapping[str, str] | None = None,
                      *, source: str = "<rig>") -> dict[str, int]:
    """Canonical joint -> index into ``joint_names``; ``override`` (from params.yaml) wins.

    Raises :class:`SkeletonError` listing the canonical joints that stay unmapped and the
    joint names the rig has.
    """
    mapping = auto_joint_map(joint_names)
    for canon, rig_name in (override or {}).items():
        if canon not in CANONICAL_JOINTS:
            raise SkeletonError(f"{source}: joint map names {canon!r}, which is not a canonical "
                                f"joint; expected one of {', '.join(CANONICAL_JOINTS)}")
        if rig_name not in joint_names:
            raise SkeletonError(f"{source}: joint map sends {canon!r} to {rig_name!r}, which the "
                                f"rig does not have; it has {', '.join(joint_names)}")
        mapping[canon] = rig_name
    missing = [c for c in CANONICAL_JOINTS if c not in mapping]
    if missing:
        raise SkeletonError(
            f"{source}: cannot map the rig onto the canonical skeleton; missing "
            f"{', '.join(missing)}. The rig has joints: {', '.join(joint_names)}. "
            f"Add a joint map under 'skeletons' in params.yaml and name it in take.yaml")
    index = {n: i for i, n in enumerate(joint_names)}
    return {c: index[mapping[c]] for c in CANONICAL_JOINTS}


def scale_of_stature(stature: float) -> float:
    """Metres per file unit: the unit that makes a rig ``stature`` file units tall (all its
    joints, top to bottom) a person's height, 1-2.4 m; 1 when none does."""
    return next((v for v in UNIT_SCALE.values() if 1.0 <= stature * v <= 2.4), 1.0)


@dataclass(frozen=True)
class UnitGuess:
    units: str
    stature: float


def guess_units(canonical_positions: np.ndarray, *, source: str = "<rig>") -> UnitGuess:
    """Guess the file's length unit from stature (head above the lowest foot joint).

    ``canonical_positions`` is (F, 19, 3) in file units with y up. A standing adult's head
    joint is 1.3-1.9 m above the feet; a span outside every unit's plausible range is an error.
    """
    head = canonical_positions[:, CANONICAL_JOINTS.index("head"), 1]
    feet = canonical_positions[:, [CANONICAL_JOINTS.index(j) for j in
                                   ("l_ankle", "l_toe", "r_ankle", "r_toe")], 1].min(axis=1)
    stature = float(np.median(head - feet))
    # Ranges for the head-joint height of people from children to tall adults, per unit.
    for units, (lo, hi) in {"m": (0.6, 2.4), "inch": (24.0, 95.0), "cm": (60.0, 240.0),
                            "mm": (600.0, 2400.0)}.items():
        if lo <= stature <= hi:
            return UnitGuess(units, stature)
    raise SkeletonError(
        f"{source}: cannot guess the units from a head height of {stature:.3g} file units above "
        f"the feet (expected about 1.6 m, 63 inch or 160 cm); set 'units' in take.yaml")


def facing_yaw_deg(canonical_positions: np.ndarray) -> np.ndarray:
    """Heading (F,) in degrees about +y; 0 means facing +z, 90 facing +x.

    Estimated from the hips and shoulders: forward is the left-to-right axis crossed with up.
    """
    ix = CANONICAL_JOINTS.index
    lateral = (canonical_positions[:, ix("l_hip")] - canonical_positions[:, ix("r_hip")]
               + canonical_positions[:, ix("l_shoulder")] - canonical_positions[:, ix("r_shoulder")])
    # forward = lateral x up, with up = +y: (lx, ly, lz) x (0, 1, 0) = (-lz, 0, lx)
    fwd_x, fwd_z = -lateral[:, 2], lateral[:, 0]
    return np.degrees(np.arctan2(fwd_x, fwd_z))
