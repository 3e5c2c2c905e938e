"""params.yaml: every tunable number of the pipeline, grouped by stage."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from pipeline.errors import RingsideError

DEFAULT_PARAMS = Path("params.yaml")


class ParamsError(RingsideError):
    """params.yaml missing, unreadable, or without a field a stage needs."""


def load_params(path: Path | None = None) -> dict[str, Any]:
    """The parsed params.yaml (an empty mapping when the default file does not exist)."""
    p = Path(path) if path is not None else DEFAULT_PARAMS
    if not p.exists():
        if path is None:
            return {}
        raise ParamsError(f"{p}: params file not found")
    doc = read_yaml(p, ParamsError) or {}
    if not isinstance(doc, dict):
        raise ParamsError(f"{p}: expected a mapping of stage sections")
    return doc



def read_yaml(path: Path, error: type[RingsideError]) -> Any:
    """The YAML document at ``path``; bad YAML or text is one line of ``error`` naming the
    file and the line."""
    try:
        return yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        problem = " ".join(str(getattr(exc, "problem", None) or exc).split())  # one line
        raise error(f"{path}: {where}not valid YAML ({problem})") from None
    except UnicodeDecodeError:
        raise error(f"{path}: not UTF-8 text") from None
