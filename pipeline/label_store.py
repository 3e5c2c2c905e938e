"""The annotation store: an append-only log of annotators' edits in SQLite (WAL mode).

Nothing is ever overwritten: every edit is an event (take, fighter, time range, operation,
value, annotator, timestamp, base revision); the current labels are derived from the log.
Each save is one transaction, so a crash loses at most the edit being saved. Saving against
a stale revision (two annotators on one take) keeps both edits and reports the conflict.
After each save the WAL is checkpointed into the main file, so tools that look only at
``labels.sqlite`` (``dvc status``) see every committed edit.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Literal, TypeAlias

import pandas as pd

from pipeline.errors import RingsideError

Operation: TypeAlias = Literal["label", "verify", "undo"]
OPERATIONS: tuple[str, ...] = ("label", "verify", "undo")
MAX_LABEL_LENGTH = 64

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
    """An edit the store refuses; the message names the field and what was expected."""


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
        with self._connect() as db:
            db.executescript(_SCHEMA)

    def _connect(self) -> sqlite3.Connection:
        db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
        db.execute("PRAGMA journal_mode=WAL")
        db.execute("PRAGMA synchronous=FULL")
        return db

    def revision(self, take_id: str) -> int:
        with self._connect() as db:
            row = db.execute("SELECT MAX(event_id) FROM events WHERE take_id = ?",
                             (take_id,)).fetchone()
        return int(row[0] or 0)

    def save(self, edits: Sequence[Edit], *, annotator: str, base_revision: int) -> SaveResult:
        """Append ``edits`` (all of one take) in one transaction."""
        if not edits:
            raise LabelStoreError("save: expected at least one edit")
        takes = {e.take_id for e in edits}
        if len(takes) != 1:
            raise LabelStoreError(f"save: one take per save, got {sorted(takes)}")
        who = " ".join(str(annotator).split())[:MAX_LABEL_LENGTH]
        if not who:
            raise LabelStoreError("annotator: expected a name")
        rows = [self._row(e, who, base_revision) for e in edits]
        take_id = takes.pop()
        db = self._connect()
        try:
            db.execute("BEGIN IMMEDIATE")  # serialises writers: no lost update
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
    def _row(e: Edit, annotator: str, base_revision: int) -> tuple:
        if e.fighter not in ("A", "B"):
            raise LabelStoreError(f"fighter: expected A or B, got {e.fighter!r}")
        if e.op not in OPERATIONS:
            raise LabelStoreError(f"op: expected one of {', '.join(OPERATIONS)}, got {e.op!r}")
        if not (float(e.end_t) > float(e.start_t) >= 0):
            raise LabelStoreError(f"time range: expected 0 <= start_t < end_t, got "
                                  f"[{e.start_t}, {e.end_t})")
        value = clean_label(e.value) if e.op == "label" else (
            str(int(e.value)) if e.op == "undo" and e.value is not None else None)
        if e.op == "undo" and value is None:
            raise LabelStoreError("undo: expected the event id to undo as value")
        return (e.take_id, e.fighter, float(e.start_t), float(e.end_t), e.op, value, annotator,
                datetime.now(UTC).isoformat(timespec="milliseconds"), int(base_revision))

    def events(self, take_id: str | None = None) -> pd.DataFrame:
        query = "SELECT * FROM events"
        args: tuple = ()
        if take_id is not None:
            query += " WHERE take_id = ?"
            args = (take_id,)
        with self._connect() as db:
            return pd.read_sql_query(query + " ORDER BY event_id", db, params=args)

    def current_labels(self, take_ids: Iterable[str] | None = None) -> pd.DataFrame:
        """The labelled ranges as the log says now. Live ``label`` events are painted in
        order onto each fighter's timeline: a later range replaces whatever part of earlier
        ones it covers (that is how a split, a merge or a moved boundary is saved). Undone
        events do not count; ``verified`` marks ranges a human confirmed as they stand."""
        ev = self.events()
        if take_ids is not None:
            ev = ev[ev["take_id"].isin(list(take_ids))]
        undone = set(pd.to_numeric(ev.loc[ev["op"] == "undo", "value"]).astype(int))
        live = ev[~ev["event_id"].isin(undone)]
        rows = []
        for (take_id, fighter), g in live.groupby(["take_id", "fighter"], sort=True):
            painted: list[list] = []
            for e in g.sort_values("event_id").itertuples():
                if e.op != "label":
                    continue
                painted = _paint(painted, [e.start_t, e.end_t, e.value, e.annotator, e.event_id])
            verified = {(v.start_t, v.end_t) for v in g.itertuples() if v.op == "verify"}
            for a, b, label, who, eid in painted:
                rows.append((take_id, fighter, a, b, label, who, (a, b) in verified, eid))
        return pd.DataFrame(rows, columns=["take_id", "fighter", "start_t", "end_t", "label",
                                           "annotator", "verified", "event_id"])


def _paint(intervals: list[list], new: list) -> list[list]:
    """Intervals [start, end, ...] with ``new`` laid over them (earlier parts cut away)."""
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


def export_labels(store: LabelStore, seeds: pd.DataFrame | None) -> pd.DataFrame:
    """Seed labels overlaid by the store's current labels (a human's word on a range wins)."""
    cols = ["take_id", "fighter", "start_t", "end_t", "label", "annotator"]
    human = store.current_labels()[cols] if store.path.exists() else pd.DataFrame(columns=cols)
    parts = [human]
    if seeds is not None and len(seeds):
        key = ["take_id", "fighter", "start_t", "end_t"]
        s = seeds[cols].merge(human[key], on=key, how="left", indicator=True)
        parts.append(s[s["_merge"] == "left_only"][cols])
    out = pd.concat([p for p in parts if len(p)], ignore_index=True) if any(
        len(p) for p in parts) else pd.DataFrame(columns=cols)
    out = out.astype({"start_t": float, "end_t": float})
    return out.sort_values(["take_id", "fighter", "start_t", "end_t"], ignore_index=True)
