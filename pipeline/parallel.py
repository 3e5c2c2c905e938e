"""Per-take work over processes: ``data.jobs`` in params.yaml (1 runs in this process)."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, TypeVar

T = TypeVar("T")
R = TypeVar("R")


def map_takes(fn: Callable[[T], R], items: Sequence[T], *, jobs: int = 1,
              names: Iterable[str] | None = None, catch: tuple[type[BaseException], ...] = (),
              progress: Callable[[str], None] | None = None) -> list[R | BaseException]:
    """``fn`` over ``items`` in input order; exceptions of the ``catch`` types are returned in
    place of the result (so one bad take does not stop the others), any other propagates.
    Results do not depend on ``jobs``: every item is computed alone."""
    labels = list(names) if names is not None else [str(i) for i in items]
    out: list[Any] = [None] * len(items)
    if jobs <= 1 or len(items) <= 1:
        for k, item in enumerate(items):
            try:
                out[k] = fn(item)
            except catch as exc:
                out[k] = exc
            if progress:
                progress(labels[k])
        return out
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(fn, item): k for k, item in enumerate(items)}
        for fut in as_completed(futures):
            k = futures[fut]
            try:
                out[k] = fut.result()
            except catch as exc:
                out[k] = exc
            if progress:
                progress(labels[k])
    return out
