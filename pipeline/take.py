"""Take folders: ``take.yaml`` naming two fighters' BVH files and how to place them.

```yaml
fighters:
  A: {file: A.bvh, translate: [0, 0, 0], yaw_deg: 0}
  B: {file: B.bvh, translate: [0, 0, 2.5], yaw_deg: 180}   # metres and degrees
units: auto        # or cm, m, mm, inch
skeleton: auto     # or the name of a joint map under 'skeletons' in params.yaml
fps: null          # optional common rate; default the rate of fighter A
```

A file holding two ROOT hierarchies may be named by both fighters, with ``root: 0`` / ``root: 1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, TypeAlias

import yaml

from pipeline.errors import RingsideError
from pipeline.params import read_yaml
from pipeline.skeleton import UNIT_SCALE

FighterId: TypeAlias = Literal["A", "B"]
FIGHTERS: tuple[FighterId, FighterId] = ("A", "B")
MAX_FPS = 1000.0  # beyond any capture system; higher rates only resample to no use


class TakeError(RingsideError):
    """A take folder or take.yaml that is not valid; the message names the file and the field."""


@dataclass(frozen=True)
class FighterSpec:
    file: Path
    translate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_deg: float = 0.0
    root: int | None = None


@dataclass(frozen=True)
class TakeSpec:
    take_id: str
    folder: Path
    fighters: dict[str, FighterSpec]
    units: str = "auto"
    skeleton: str = "auto"
    fps: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def root_of(self, fighter: str) -> int:
        """Which ROOT hierarchy of its file is ``fighter``: the one named, else A the first and
        B the second when both fighters share one file, else the first."""
        spec = self.fighters[fighter]
        if spec.root is not None:
            return spec.root
        shared = self.fighters["A"].file == self.fighters["B"].file
        return FIGHTERS.index(fighter) if shared else 0  # type: ignore[arg-type]


def _field_error(path: Path, name: str, expected: str, got: object) -> TakeError:
    return TakeError(f"{path}: field '{name}': expected {expected}, found {got!r}")


def _number(path: Path, name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _field_error(path, name, "a finite number", value)
    return float(value)


def load_take(folder: Path) -> TakeSpec:
    """Read and validate ``folder/take.yaml``; file paths are resolved inside the folder."""
    folder = Path(folder)
    path = folder / "take.yaml"
    if not path.is_file():
        raise TakeError(f"{path}: missing; a take folder needs a take.yaml naming fighters A and B")
    doc = read_yaml(path, TakeError)
    if not isinstance(doc, dict):
        raise _field_error(path, "<top level>", "a mapping with 'fighters'", doc)
    known = {"fighters", "units", "skeleton", "fps", "source", "synthetic"}
    unknown = sorted(set(doc) - known)
    if unknown:
        raise TakeError(f"{path}: unknown field(s) {', '.join(map(str, unknown))}; expected "
                        f"{', '.join(sorted(known))}")
    fighters_doc = doc.get("fighters")
    if not isinstance(fighters_doc, dict) or sorted(map(str, fighters_doc)) != ["A", "B"]:
        raise _field_error(path, "fighters", "a mapping with exactly the keys A and B",
                           fighters_doc)
    fighters: dict[str, FighterSpec] = {}
    for fid in FIGHTERS:
        spec = fighters_doc[fid]
        prefix = f"fighters.{fid}"
        if not isinstance(spec, dict):
            raise _field_error(path, prefix, "a mapping with 'file'", spec)
        bad = sorted(set(spec) - {"file", "translate", "yaw_deg", "root"})
        if bad:
            raise TakeError(f"{path}: field '{prefix}': unknown key(s) {', '.join(map(str, bad))}; "
                            f"expected file, translate, yaw_deg, root")
        file = spec.get("file")
        if not isinstance(file, str) or not file.strip():
            raise _field_error(path, f"{prefix}.file", "a BVH file name", file)
        file_path = folder / file  # as given: reports must not depend on where the repo lives
        if not file_path.is_file():
            raise TakeError(f"{path}: field '{prefix}.file': {file!r} does not exist in {folder}")
        translate = spec.get("translate", [0, 0, 0])
        if not isinstance(translate, list | tuple) or len(translate) != 3:
            raise _field_error(path, f"{prefix}.translate", "three numbers [x, y, z] in metres",
                               translate)
        t3 = tuple(_number(path, f"{prefix}.translate", v) for v in translate)
        yaw = _number(path, f"{prefix}.yaw_deg", spec.get("yaw_deg", 0))
        root = spec.get("root")
        if root is not None and (isinstance(root, bool) or not isinstance(root, int) or root < 0):
            raise _field_error(path, f"{prefix}.root", "a ROOT index 0, 1, ...", root)
        fighters[fid] = FighterSpec(file_path, (t3[0], t3[1], t3[2]), yaw, root)
    units = doc.get("units", "auto")
    if units not in ("auto", *UNIT_SCALE):
        raise _field_error(path, "units", "auto, " + ", ".join(UNIT_SCALE), units)
    skeleton = doc.get("skeleton", "auto")
    if not isinstance(skeleton, str) or not skeleton:
        raise _field_error(path, "skeleton", "auto or the name of a joint map", skeleton)
    fps = doc.get("fps")
    if fps is not None:
        fps = _number(path, "fps", fps)
        if not 0 < fps <= MAX_FPS:
            raise _field_error(path, "fps", f"a frame rate above 0 and at most {MAX_FPS:g}", fps)
    extra = {k: doc[k] for k in ("source", "synthetic") if k in doc}
    return TakeSpec(folder.name, folder, fighters, str(units), skeleton, fps, extra)


def write_take_yaml(folder: Path, fighters: dict[str, dict[str, Any]], **fields: Any) -> Path:
    """Write ``folder/take.yaml`` atomically; returns its path."""
    from pipeline.io import atomic_writer

    doc: dict[str, Any] = {"fighters": fighters, **{k: v for k, v in fields.items()
                                                    if v is not None}}
    path = Path(folder) / "take.yaml"
    with atomic_writer(path, "w") as fh:
        yaml.safe_dump(doc, fh, sort_keys=False, default_flow_style=None)
    return path


def discover_takes(raw: Path) -> list[Path]:
    """Take folders under ``raw`` (those holding a take.yaml), sorted by name."""
    raw = Path(raw)
    if not raw.is_dir():
        return []
    return sorted(p for p in raw.iterdir() if p.is_dir() and (p / "take.yaml").exists())
