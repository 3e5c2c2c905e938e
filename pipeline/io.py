"""Atomic file output: everything Ringside writes goes to a temporary file, then a rename.

A crash or a bad input therefore never leaves a half-written table where a good one was.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import pyarrow as pa
import pyarrow.parquet as pq

_UMASK = os.umask(0)
os.umask(_UMASK)


@contextlib.contextmanager
def atomic_writer(path: Path, mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path``; on success rename it onto ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; outputs are for other people too
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def remove_temporaries(folder: Path) -> None:
    """The temporary files of :func:`atomic_writer` left in ``folder`` by a process killed
    mid-write (a Dask worker that died): never outputs, and DVC would hash them with the
    folder. Call it after every job writing there has ended."""
    for tmp in Path(folder).glob(".*.tmp"):
        tmp.unlink(missing_ok=True)


def write_table(table: pa.Table, path: Path) -> None:
    """Write a Parquet table atomically, deterministically (no timestamps, fixed row groups)."""
    with atomic_writer(Path(path), "wb") as fh:
        pq.write_table(table, fh, compression="zstd", row_group_size=1 << 20,
                       write_statistics=True, store_schema=True)


def write_json(data: Any, path: Path) -> None:
    """Write JSON atomically with sorted keys, so the same data gives the same bytes."""
    with atomic_writer(Path(path), "w") as fh:
        json.dump(data, fh, indent=2, sort_keys=True)
        fh.write("\n")
