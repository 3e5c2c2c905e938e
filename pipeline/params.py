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
    try:
        doc = yaml.safe_load(p.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        problem = " ".join(str(getattr(exc, "problem", None) or exc).split())  # one line
        raise ParamsError(f"{p}: {where}not valid YAML ({problem})") from None
    except UnicodeDecodeError:
        raise ParamsError(f"{p}: not UTF-8 text") from None
    if not isinstance(doc, dict):
        raise ParamsError(f"{p}: expected a mapping of stage sections")
    return doc

