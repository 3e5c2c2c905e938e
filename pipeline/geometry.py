"""Plane geometry every stage shares: angles wrapped the short way round, and vectors on the
ground turned into a fighter's heading frame (x to the fighter's left, z forward).

Headings are radians about +y, 0 facing +z; one formula each, so stages cannot disagree.
"""

from __future__ import annotations

import math
from typing import TypeVar

import numpy as np

Angle = TypeVar("Angle", float, np.ndarray)


def wrap_pi(angle: Angle) -> Angle:
    """``angle`` (radians, scalar or array) into [-pi, pi)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


def wrap_180(angle_deg: Angle) -> Angle:
    """``angle_deg`` (degrees, scalar or array) into [-180, 180)."""
    return (angle_deg + 180.0) % 360.0 - 180.0


def to_heading_frame(dx: Angle, dz: Angle, heading: Angle) -> tuple[Angle, Angle]:
    """World ground vectors (dx, dz) in the frame facing ``heading`` (radians): (lateral,
    forward). World = R_y(heading) @ local, so local = R_y(-heading) @ world."""
    if isinstance(heading, float):
        c, s = math.cos(heading), math.sin(heading)
    else:
        c, s = np.cos(heading), np.sin(heading)
    return c * dx - s * dz, s * dx + c * dz
