"""The annotation store: append-only, derived state, conflicts, concurrency, crashes."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time

import pandas as pd
import pytest

from pipeline.label_store import Edit, LabelStore, LabelStoreError, export_labels


def test_edits_append_and_the_last_label_wins(tmp_path):
    store = LabelStore(tmp_path / "labels.sqlite")
    r1 = store.save([Edit("t1", "A", 1.0, 1.5, "label", "jab")], annotator="ann", base_revision=0)
    r2 = store.save([Edit("t1", "A", 1.0, 1.5, "label", "  cross  ")], annotator="ann",
                    base_revision=r1.revision)
    assert (r1.conflict, r2.conflict) == (False, False)
    assert len(store.events()) == 2  # nothing overwritten
    cur = store.current_labels()
    assert cur["label"].tolist() == ["cross"]  # trimmed, and the later edit wins


def test_undo_and_verify(tmp_path):
    store = LabelStore(tmp_path / "labels.sqlite")
    store.save([Edit("t1", "A", 1.0, 1.5, "label", "jab")], annotator="a", base_revision=0)
    r = store.save([Edit("t1", "A", 1.0, 1.5, "label", "cross")], annotator="a", base_revision=1)
    store.save([Edit("t1", "A", 1.0, 1.5, "undo", str(r.revision))], annotator="a",
               base_revision=r.revision)
    assert store.current_labels()["label"].tolist() == ["jab"]
    store.save([Edit("t1", "A", 1.0, 1.5, "verify")], annotator="a", base_revision=3)
    assert store.current_labels()["verified"].tolist() == [True]


def test_stale_revision_keeps_both_and_reports(tmp_path):
    store = LabelStore(tmp_path / "labels.sqlite")
    base = store.revision("t1")
    first = store.save([Edit("t1", "A", 0.0, 0.5, "label", "guard")], annotator="ann",
                       base_revision=base)
    second = store.save([Edit("t1", "B", 0.0, 0.5, "label", "jab")], annotator="bob",
                        base_revision=base)
    assert not first.conflict and second.conflict and second.others == (first.revision,)
    assert sorted(store.current_labels()["label"]) == ["guard", "jab"]


@pytest.mark.parametrize(("edit", "field"), [
    (Edit("t", "C", 0, 1, "label", "jab"), "fighter"),
    (Edit("t", "A", 1, 1, "label", "jab"), "time range"),
    (Edit("t", "A", 0, 1, "rename", "jab"), "op"),
    (Edit("t", "A", 0, 1, "label", "   "), "label"),
    (Edit("t", "A", 0, 1, "label", "x" * 65), "label"),
    (Edit("t", "A", 0, 1, "undo", None), "undo"),
])
def test_bad_edits_are_refused_by_field(tmp_path, edit, field):
    store = LabelStore(tmp_path / "labels.sqlite")
    with pytest.raises(LabelStoreError, match=field):
        store.save([edit], annotator="ann", base_revision=0)
    assert store.events().empty


def test_export_overlays_people_on_seeds(tmp_path):
    store = LabelStore(tmp_path / "labels.sqlite")
    seeds = pd.DataFrame({"take_id": ["t1", "t1"], "fighter": ["A", "A"], "start_t": [1.0, 2.0],
                          "end_t": [1.5, 2.5], "label": ["jab", "duck"], "annotator": "seed"})
    store.save([Edit("t1", "A", 1.0, 1.5, "label", "cross")], annotator="ann", base_revision=0)
    out = export_labels(store, seeds)
    assert out[["start_t", "label", "annotator"]].values.tolist() == [
        [1.0, "cross", "ann"], [2.0, "duck", "seed"]]


_WRITER = """
import sys
from pipeline.label_store import Edit, LabelStore
path, who, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
store = LabelStore(path)
for k in range(n):
    store.save([Edit("t1", "A", float(k), k + 0.5, "label", f"{who}{k}")], annotator=who,
               base_revision=store.revision("t1"))
"""


def _writer(path: str, who: str, n: int) -> subprocess.Popen:
    """A separate Python process saving ``n`` edits (a plain subprocess: multiprocessing would
    re-import whatever __main__ is, and the app tests make that a Streamlit script)."""
    return subprocess.Popen([sys.executable, "-c", _WRITER, path, who, str(n)])


def test_two_processes_saving_at_once_lose_nothing(tmp_path):
    path = str(tmp_path / "labels.sqlite")
    LabelStore(path)
    procs = [_writer(path, w, 40) for w in "xy"]
    for p in procs:
        assert p.wait(120) == 0
    ev = LabelStore(path).events()
    assert len(ev) == 80 and ev["event_id"].is_unique
    assert set(ev["value"]) == {f"{w}{k}" for w in "xy" for k in range(40)}


def test_killed_writer_leaves_a_readable_store(tmp_path):
    path = str(tmp_path / "labels.sqlite")
    LabelStore(path)
    proc = _writer(path, "z", 100000)
    deadline = time.time() + 60
    while time.time() < deadline and LabelStore(path).revision("t1") < 20:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(10)
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    db.close()
    ev = LabelStore(path).events()
    assert len(ev) >= 20
    # Every committed event is whole and in order: z0, z1, ... without gaps.
    assert ev["value"].tolist() == [f"z{k}" for k in range(len(ev))]


def test_split_merge_and_moved_boundaries_paint_over_earlier_ranges(tmp_path):
    store = LabelStore(tmp_path / "labels.sqlite")
    store.save([Edit("t1", "A", 0.0, 2.0, "label", "guard")], annotator="a", base_revision=0)
    # split at 1.2: the second part relabelled
    store.save([Edit("t1", "A", 1.2, 2.0, "label", "jab")], annotator="a", base_revision=1)
    cur = store.current_labels()
    assert cur[["start_t", "end_t", "label"]].values.tolist() == [[0.0, 1.2, "guard"],
                                                                  [1.2, 2.0, "jab"]]
    # move the boundary to 1.0: both sides saved with their new extents
    store.save([Edit("t1", "A", 0.0, 1.0, "label", "guard"), Edit("t1", "A", 1.0, 2.0, "label", "jab")],
               annotator="a", base_revision=2)
    assert store.current_labels()["start_t"].tolist() == [0.0, 1.0]
    # merge: one range over both
    store.save([Edit("t1", "A", 0.0, 2.0, "label", "guard")], annotator="a", base_revision=4)
    assert store.current_labels()[["start_t", "end_t"]].values.tolist() == [[0.0, 2.0]]
