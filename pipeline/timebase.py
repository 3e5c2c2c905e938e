"""Frame rates: a table's rate is read from its timestamps in one way everywhere."""

from __future__ import annotations

import numpy as np

from pipeline.errors import RingsideError


def fps_from_times(t: np.ndarray, *, what: str = "frames") -> float:
    """Frames per second of evenly spaced timestamps ``t`` (seconds): 1 / median step."""
    t = np.asarray(t, dtype=np.float64)
    if t.size < 2:
        raise RingsideError(f"{what}: {t.size} frame(s); a frame rate needs at least two")
    step = float(np.median(np.diff(t)))
    if not (np.isfinite(step) and step > 0):
        raise RingsideError(f"{what}: timestamps do not increase (median step {step!r} s)")
    return 1.0 / step
