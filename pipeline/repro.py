"""What keeps a rebuild byte-identical across machines, in one place.

A stage's bytes must not depend on the machine: not on its core count (BLAS and OpenMP
thread pools split reductions by thread), nor on its CPU's vector units (numpy's and
OpenBLAS's kernels differ in the last bits; code that makes a discrete choice from a float
rounds it first, see ``pipeline.synth.body.feet``).
"""

from __future__ import annotations

import os
from collections.abc import Collection

import pyarrow as pa
import pyarrow.compute as pc

THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def pin_numeric_threads() -> None:
    """One BLAS/OpenMP thread per process unless the caller set otherwise. Call it before
    numpy is imported (the ``ringside`` entry point does); per-take stages get their
    parallelism from processes (``data.jobs``) instead."""
    for name in THREAD_VARIABLES:
        os.environ.setdefault(name, "1")


# Written floats are rounded to this many decimals (a micrometre, a microdegree, a
# microsecond): far coarser than the last-bit differences between CPUs, so those almost never
# reach the bytes, and far finer than anything a capture measures.
DECIMALS = 6


def quantised(table: pa.Table, decimals: int = DECIMALS, *,
              columns: Collection[str] | None = None, keep: Collection[str] = ()) -> pa.Table:
    """``table`` with its floating columns (or only ``columns``), except ``keep``, rounded to
    ``decimals`` places, types kept."""
    for i, f in enumerate(table.schema):
        if (pa.types.is_floating(f.type) and (columns is None or f.name in columns)
                and f.name not in keep):
            rounded = pc.round(table.column(i).cast(pa.float64()), decimals)
            table = table.set_column(i, f, rounded.cast(f.type))
    return table
