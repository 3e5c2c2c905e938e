"""Compose a paired take from two single-performer captures placed facing each other."""

from __future__ import annotations

import math
import shutil
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from pipeline.bvh import read_bvh
from pipeline.geometry import wrap_180
from pipeline.ingest import canonical_fighter, yaw_matrix
from pipeline.io import atomic_writer
from pipeline.skeleton import CANONICAL_JOINTS, UNIT_SCALE
from pipeline.take import FighterSpec, TakeError, write_take_yaml


def placement(pelvis_xz: np.ndarray, facing_deg: float, target_xz: tuple[float, float],
              target_facing_deg: float) -> tuple[list[float], float]:
    """Yaw and translation that move a pelvis at ``pelvis_xz`` facing ``facing_deg`` onto
    ``target_xz`` facing ``target_facing_deg``."""
    yaw = wrap_180(target_facing_deg - facing_deg)
    rotated = yaw_matrix(yaw) @ np.array([pelvis_xz[0], 0.0, pelvis_xz[1]])
    return [float(target_xz[0] - rotated[0]), 0.0, float(target_xz[1] - rotated[2])], float(yaw)


def compose(a: Path, b: Path, out: Path, *, distance: float = 2.0, units: str = "auto",
            joint_map: Mapping[str, str] | None = None) -> Path:
    """Write ``out/`` with A.bvh, B.bvh and a take.yaml placing the pelvises ``distance`` m
    apart at the first frame, A at the origin facing +z and B facing A."""
    if not (math.isfinite(distance) and distance > 0):
        raise TakeError(f"--distance: expected a positive number of metres, got {distance}")
    if units not in ("auto", *UNIT_SCALE):
        raise TakeError(f"--units: expected auto, {', '.join(UNIT_SCALE)}, got {units!r}")
    specs = {"A": Path(a), "B": Path(b)}
    fighters: dict[str, dict] = {}
    targets = {"A": ((0.0, 0.0), 0.0), "B": ((0.0, float(distance)), 180.0)}
    for fid, path in specs.items():
        motion = read_bvh(path)
        if motion.n_frames == 0:
            raise TakeError(f"{path}: no motion frames to place")
        ff = canonical_fighter(motion, FighterSpec(path), root=0, units=units,
                               joint_map=joint_map, place=False)
        pelvis = ff.positions[0, CANONICAL_JOINTS.index("pelvis")]
        translate, yaw = placement(pelvis[[0, 2]], float(ff.yaw_deg[0]), *targets[fid])
        fighters[fid] = {"file": f"{fid}.bvh", "translate": [round(v, 6) for v in translate],
                         "yaw_deg": round(yaw, 6)}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for fid, path in specs.items():
        with atomic_writer(out / f"{fid}.bvh", "wb") as fh, open(path, "rb") as src:
            shutil.copyfileobj(src, fh)
    return write_take_yaml(out, fighters, units=units,
                           source={fid: p.name for fid, p in specs.items()})
