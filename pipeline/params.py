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
        raise ParamsError(f"{p}: not valid YAML ({exc})") from None
    if not isinstance(doc, dict):
        raise ParamsError(f"{p}: expected a mapping of stage sections")
    return doc


def section(params: dict[str, Any], name: str) -> dict[str, Any]:
    value = params.get(name) or {}
    if not isinstance(value, dict):
        raise ParamsError(f"params.yaml: section '{name}' must be a mapping")
    return value
