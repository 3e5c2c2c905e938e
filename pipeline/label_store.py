"""The annotation store: an append-only log of annotators' edits in SQLite (WAL mode).

Nothing is ever overwritten: every edit is an event (take, fighter, time range, operation,
value, annotator, timestamp, base revision); the current labels are derived from the log.
Each save is one transaction, so a crash loses at most the edit being saved. Saving against
a stale revision (two annotators on one take) keeps both edits and reports the conflict.
After each save the WAL is checkpointed into the main file, so tools that look only at
``labels.sqlite`` (``dvc status``) see every committed edit.
"""

from __future__ import annotations

import contextlib
import math
import numbers
import os
import sqlite3
import stat
import warnings
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Literal, TypeAlias

import pandas as pd

from pipeline.errors import RingsideError

Operation: TypeAlias = Literal["label", "verify", "undo"]
OPERATIONS: tuple[str, ...] = ("label", "verify", "undo")
MAX_LABEL_LENGTH = 64
MAX_TIME_S = 1e6  # 11 days: any time a take can have, and frame numbers that fit any integer

_SCHEMA = """
CREATE TABLE IF NOT EXISTS events (
    event_id INTEGER PRIMARY KEY AUTOINCREMENT,
    take_id TEXT NOT NULL,
    fighter TEXT NOT NULL CHECK (fighter IN ('A', 'B')),
    start_t REAL NOT NULL,
    end_t REAL NOT NULL CHECK (end_t > start_t),
    op TEXT NOT NULL CHECK (op IN ('label', 'verify', 'undo')),
    value TEXT,
    annotator TEXT NOT NULL,
    created_at TEXT NOT NULL,
    base_revision INTEGER NOT NULL
);
CREATE INDEX IF NOT EXISTS events_take ON events (take_id, event_id);
"""


class LabelStoreError(RingsideError):
    """An edit the store refuses, or a store that cannot be opened or written; the message
    names the field (or the file) and what was expected."""


class LabelStoreWarning(UserWarning):
    """An event already in the store that no reader can use (written by an older version);
    it is reported and skipped, never fatal."""


@contextlib.contextmanager
def _sqlite_errors(path: Path, doing: str) -> Iterator[None]:
    """SQLite's errors on the store file as one clear LabelStoreError."""
    try:
        yield
    except sqlite3.OperationalError as exc:
        text = str(exc)
        if "readonly" in text or "read-only" in text:
            raise LabelStoreError(f"{path}: the annotation store is read-only; cannot {doing} "
                                  f"(make the file and its folder writable)") from None
        raise LabelStoreError(f"{path}: cannot {doing}: {text}") from None
    except sqlite3.DatabaseError as exc:
        raise LabelStoreError(f"{path}: not an annotation store ({exc}); expected the SQLite "
                              f"file 'ringside labels --init' creates") from None


@dataclass(frozen=True)
class Edit:
    take_id: str
    fighter: str
    start_t: float
    end_t: float
    op: str
    value: str | None = None


@dataclass(frozen=True)
class SaveResult:
    revision: int  # the take's revision after the save
    conflict: bool  # somebody saved on this take since ``base_revision``
    others: tuple[int, ...]  # their event ids


def clean_label(text: str) -> str:
    """A label as stored: trimmed, inner whitespace collapsed, at most 64 characters."""
    label = " ".join(str(text).split())
    if not label:
        raise LabelStoreError("label: expected a non-empty label")
    if len(label) > MAX_LABEL_LENGTH:
        raise LabelStoreError(f"label: at most {MAX_LABEL_LENGTH} characters, got {len(label)}")
    return label


class LabelStore:
    """The store at ``path`` (created on first use)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # The ground truth: its owner alone may read and write it (SQLite gives the WAL and
        # shm files the database file's mode).
        if not self.path.exists():
            os.close(os.open(self.path, os.O_CREAT | os.O_WRONLY, 0o600))
        with _sqlite_errors(self.path, "open it"), contextlib.closing(self._connect()) as db:
            if not _has_events(db):
                db.executescript(_SCHEMA)

    def writable_by_others(self) -> list[str]:
        """The store's files (database, WAL) that users other than the owner may write."""
        loose = stat.S_IWGRP | stat.S_IWOTH
        return [str(p) for p in (self.path, Path(f"{self.path}-wal"))
                if p.exists() and p.stat().st_mode & loose]

    def _connect(self) -> sqlite3.Connection:
        db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
        db.execute("PRAGMA journal_mode=WAL")
        db.execute("PRAGMA synchronous=FULL")
        return db

    def revision(self, take_id: str) -> int:
        with _sqlite_errors(self.path, "read it"), contextlib.closing(self._connect()) as db:
            row = db.execute("SELECT MAX(event_id) FROM events WHERE take_id = ?",
                             (take_id,)).fetchone()
        return int(row[0] or 0)

    def save(self, edits: Sequence[Edit], *, annotator: str, base_revision: int,
             take_seconds: float | None = None) -> SaveResult:
        """Append ``edits`` (all of one take) in one transaction; with ``take_seconds`` (the
        take's length) a range past the take's end is refused too."""
        if not edits:
            raise LabelStoreError("save: expected at least one edit")
        takes = {e.take_id for e in edits}
        if len(takes) != 1:
            raise LabelStoreError(f"save: one take per save, got {sorted(takes)}")
        who = " ".join(str(annotator).split())[:MAX_LABEL_LENGTH]
        if not who:
            raise LabelStoreError("annotator: expected a name")
        rows = [self._row(e, who, base_revision, take_seconds) for e in edits]
        take_id = takes.pop()
        with _sqlite_errors(self.path, "save the edit"):
            return self._append(take_id, rows, base_revision)

    def _append(self, take_id: str, rows: list[tuple], base_revision: int) -> SaveResult:
        db = self._connect()
        try:
            db.execute("BEGIN IMMEDIATE")  # serialises writers: no lost update
            for row in rows:
                if row[4] == "undo" and db.execute(
                        "SELECT 1 FROM events WHERE event_id = ? AND take_id = ?",
                        (int(row[5]), take_id)).fetchone() is None:
                    raise LabelStoreError(f"undo: expected the id of an event of take "
                                          f"{take_id!r}, got {row[5]}")
            others = tuple(r[0] for r in db.execute(
                "SELECT event_id FROM events WHERE take_id = ? AND event_id > ? ORDER BY event_id",
                (take_id, base_revision)))
            db.executemany(
                "INSERT INTO events (take_id, fighter, start_t, end_t, op, value, annotator, "
                "created_at, base_revision) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)", rows)
            revision = int(db.execute("SELECT MAX(event_id) FROM events WHERE take_id = ?",
                                      (take_id,)).fetchone()[0])
            db.execute("COMMIT")
        except BaseException:
            if db.in_transaction:
                db.execute("ROLLBACK")
            raise
        finally:
            try:
                db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
            finally:
                db.close()
        return SaveResult(revision, bool(others), others)

    @staticmethod
    def _row(e: Edit, annotator: str, base_revision: int, take_seconds: float | None) -> tuple:
        if not isinstance(e.take_id, str) or not e.take_id.strip():
            raise LabelStoreError(f"take: expected a take id, got {e.take_id!r}")
        if e.fighter not in ("A", "B"):
            raise LabelStoreError(f"fighter: expected A or B, got {e.fighter!r}")
        if e.op not in OPERATIONS:
            raise LabelStoreError(f"op: expected one of {', '.join(OPERATIONS)}, got {e.op!r}")
        start, end = _seconds("start_t", e.start_t), _seconds("end_t", e.end_t)
        if not (end > start >= 0):
            raise LabelStoreError(f"time range: expected 0 <= start_t < end_t, got "
                                  f"[{e.start_t}, {e.end_t})")
        if take_seconds is not None and end > take_seconds + 1e-6:
            raise LabelStoreError(f"time range: [{e.start_t}, {e.end_t}) ends past the take's "
                                  f"end at {take_seconds:.3f} s")
        if isinstance(base_revision, bool) or not isinstance(base_revision, numbers.Integral) \
                or base_revision < 0:
            raise LabelStoreError(f"base_revision: expected a revision >= 0, got "
                                  f"{base_revision!r}")
        value = clean_label(e.value) if e.op == "label" else (
            _event_id(e.value) if e.op == "undo" and e.value is not None else None)
        if e.op == "undo" and value is None:
            raise LabelStoreError("undo: expected the event id to undo as value")
        return (e.take_id, e.fighter, start, end, e.op, value, annotator,
                datetime.now(UTC).isoformat(timespec="milliseconds"), int(base_revision))

    def events(self, take_id: str | None = None) -> pd.DataFrame:
        query = "SELECT * FROM events"
        args: tuple = ()
        if take_id is not None:
            query += " WHERE take_id = ?"
            args = (take_id,)
        with _sqlite_errors(self.path, "read it"), contextlib.closing(self._connect()) as db:
            return pd.read_sql_query(query + " ORDER BY event_id", db, params=args)

    def usable_events(self) -> pd.DataFrame:
        """The events, without those no reader can use (non-finite or out-of-range times,
        an undo of nothing), each of which is reported with a :class:`LabelStoreWarning`."""
        ev = self.events()
        start = pd.to_numeric(ev["start_t"], errors="coerce")
        end = pd.to_numeric(ev["end_t"], errors="coerce")
        ok = start.notna() & end.notna() & (start >= 0) & (end > start) & (end <= MAX_TIME_S)
        undo = ev["op"] == "undo"
        ok &= ~undo | pd.to_numeric(ev["value"], errors="coerce").notna()
        ok &= ev["op"].isin(OPERATIONS) & ev["fighter"].isin(["A", "B"])
        for e in ev[~ok].itertuples():
            warnings.warn(f"{self.path}: event {e.event_id} (take {e.take_id}, {e.op} "
                          f"[{e.start_t}, {e.end_t}) {e.value!r}) cannot be used; skipped",
                          LabelStoreWarning, stacklevel=2)
        return ev[ok].astype({"start_t": float, "end_t": float})

    def live_events(self, take_ids: Iterable[str] | None = None) -> pd.DataFrame:
        """The ``label`` and ``verify`` events nobody undid (undo events themselves dropped)."""
        ev = self.usable_events()
        if take_ids is not None:
            ev = ev[ev["take_id"].isin(list(take_ids))]
        undone = set(pd.to_numeric(ev.loc[ev["op"] == "undo", "value"]).astype(int))
        return ev[~ev["event_id"].isin(undone) & (ev["op"] != "undo")]

    def current_labels(self, take_ids: Iterable[str] | None = None, *,
                       annotator: str | None = None) -> pd.DataFrame:
        """The labelled ranges as the log says now. Live ``label`` events are painted in
        order onto each fighter's timeline: a later range replaces whatever part of earlier
        ones it covers (that is how a split, a merge or a moved boundary is saved). Undone
        events do not count; ``verified`` marks ranges a human confirmed as they stand.
        With ``annotator``, only that person's events (what they alone say)."""
        live = self.live_events(take_ids)
        if annotator is not None:
            live = live[live["annotator"] == annotator]
        rows = []
        for (take_id, fighter), g in live.groupby(["take_id", "fighter"], sort=True):
            painted: list[list] = []
            for e in g.sort_values("event_id").itertuples():
                if e.op != "label":
                    continue
                painted = paint_ranges(painted, [e.start_t, e.end_t, e.value, e.annotator,
                                                 e.event_id])
            verified = {(v.start_t, v.end_t) for v in g.itertuples() if v.op == "verify"}
            for a, b, label, who, eid in painted:
                rows.append((take_id, fighter, a, b, label, who, (a, b) in verified, eid))
        return pd.DataFrame(rows, columns=["take_id", "fighter", "start_t", "end_t", "label",
                                           "annotator", "verified", "event_id"])


def _has_events(db: sqlite3.Connection) -> bool:
    """Whether the store's table exists (then a read-only store can still be read)."""
    return db.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'events'"
                      ).fetchone() is not None


def _seconds(name: str, value: object) -> float:
    """A time of an edit: a finite number of seconds in [0, MAX_TIME_S]."""
    try:
        t = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise LabelStoreError(f"{name}: expected a number of seconds, got {value!r}") from None
    if isinstance(value, bool) or not math.isfinite(t) or not 0 <= t <= MAX_TIME_S:
        raise LabelStoreError(f"{name}: expected a finite time in seconds between 0 and "
                              f"{MAX_TIME_S:g}, got {value!r}")
    return t


def _event_id(value: object) -> str:
    try:
        eid = int(str(value))
    except ValueError:
        raise LabelStoreError(f"undo: expected the event id to undo as value, got {value!r}") \
            from None
    if eid < 1:
        raise LabelStoreError(f"undo: expected an event id >= 1, got {value!r}")
    return str(eid)


def paint_ranges(intervals: list[list], new: list) -> list[list]:
    """Intervals [start, end, ...] with ``new`` laid over them (earlier parts cut away): how a
    later labelled range wins over what it covers, in the store and in the app alike."""
    a, b = new[0], new[1]
    out = []
    for iv in intervals:
        if iv[1] <= a or iv[0] >= b:
            out.append(iv)
            continue
        if iv[0] < a:
            out.append([iv[0], a, *iv[2:]])
        if iv[1] > b:
            out.append([b, iv[1], *iv[2:]])
    out.append(list(new))
    return sorted(out, key=lambda iv: iv[0])


def export_labels(store: LabelStore | None, seeds: pd.DataFrame | None) -> pd.DataFrame:
    """Seed labels overlaid by the store's current labels (a human's word on a range wins)."""
    cols = ["take_id", "fighter", "start_t", "end_t", "label", "annotator"]
    human = (store.current_labels()[cols] if store is not None and store.path.exists()
             else pd.DataFrame(columns=cols))
    parts = [human]
    if seeds is not None and len(seeds):
        key = ["take_id", "fighter", "start_t", "end_t"]
        s = seeds[cols].merge(human[key], on=key, how="left", indicator=True)
        parts.append(s[s["_merge"] == "left_only"][cols])
    out = pd.concat([p for p in parts if len(p)], ignore_index=True) if any(
        len(p) for p in parts) else pd.DataFrame(columns=cols)
    out = out.astype({"start_t": float, "end_t": float})
    return out.sort_values(["take_id", "fighter", "start_t", "end_t"], ignore_index=True)
