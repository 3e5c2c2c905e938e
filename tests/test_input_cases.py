"""Careless input to the stages, the store and the command line: one clear line naming the
file, option or field, the bad take reported while the others go on (issue #15)."""

from __future__ import annotations

import re
import sqlite3
import warnings

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from pipeline.bvh import BVHWarning
from pipeline.cli import app
from pipeline.compose import compose
from pipeline.errors import RingsideError
from pipeline.ingest import ingest
from pipeline.label_store import (
    Edit,
    LabelStore,
    LabelStoreError,
    LabelStoreWarning,
    export_labels,
)

runner = CliRunner()
PUNCH, KICK = "dataset-1_punch_normal_001.bvh", "dataset-1_kick_normal_001.bvh"


@pytest.fixture()
def raw(real_dir, tmp_path):
    """A folder with one good composed take (kick vs punch, 224 frames at 30 fps)."""
    compose(real_dir / KICK, real_dir / PUNCH, tmp_path / "raw" / "good", distance=2.2)
    return tmp_path / "raw"


def _bad_take(raw, name: str, frames: int | None, **fields) -> None:
    """A take whose fighter A holds ``frames`` motion lines of the punch file."""
    folder = raw / name
    folder.mkdir()
    src = (raw / "good" / "B.bvh").read_text()
    head, _, body = src.partition("MOTION")
    lines = body.strip().splitlines()
    keep = lines[2:] if frames is None else lines[2:2 + frames]
    (folder / "A.bvh").write_text(f"{head}MOTION\nFrames: {len(keep)}\n{lines[1]}\n"
                                  + "".join(ln + "\n" for ln in keep))
    (folder / "B.bvh").write_text(src)
    doc = {"fighters": {"A": {"file": "A.bvh"}, "B": {"file": "B.bvh", "translate": [0, 0, 2]}},
           **fields}
    (folder / "take.yaml").write_text(yaml.safe_dump(doc))


@pytest.mark.parametrize(("frames", "fields", "pattern"), [
    (0, {"units": "cm"}, r"A\.bvh: no motion frames; a fighter needs at least 2"),
    (0, {"units": "auto"}, r"A\.bvh: no motion frames"),
    (1, {"units": "cm"}, r"fighter A \(A\.bvh\) has 1 frame\(s\).*at least 2"),
    (None, {"fps": 10_000_000}, r"take\.yaml: field 'fps': expected a frame rate above 0 and at "
                                r"most 1000"),
])
def test_a_bad_take_is_reported_and_the_others_go_on_through_features(raw, tmp_path, frames,
                                                                       fields, pattern):
    _bad_take(raw, "bad", frames, **fields)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        report = ingest(raw, tmp_path / "interim")
    assert report.takes_read == 1 and [f["take"] for f in report.failed] == ["bad"]
    assert re.search(pattern, report.failed[0]["error"]), report.failed[0]["error"]
    result = runner.invoke(app, ["features", "--interim", str(tmp_path / "interim")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "interim" / "features" / "good.parquet").exists()


def test_a_translate_of_two_numbers_keeps_its_brackets_in_the_message(raw, tmp_path):
    _bad_take(raw, "bad", None)
    doc = yaml.safe_load((raw / "bad" / "take.yaml").read_text())
    doc["fighters"]["B"]["translate"] = [0, 2]
    (raw / "bad" / "take.yaml").write_text(yaml.safe_dump(doc))
    result = runner.invoke(app, ["ingest", "--raw", str(raw), "--out", str(tmp_path / "i"),
                                 "--strict"])
    assert result.exit_code == 1
    assert "expected three numbers [x, y, z] in metres, found [0, 2]" in result.output


def test_compose_with_unknown_units_names_the_option(real_dir, tmp_path):
    result = runner.invoke(app, ["compose", "--a", str(real_dir / KICK), "--b",
                                 str(real_dir / PUNCH), "--out", str(tmp_path / "t"),
                                 "--units", "furlongs"])
    assert result.exit_code == 1
    assert "error: --units: expected auto, m, cm, mm, inch, got 'furlongs'" in result.output
    assert not (tmp_path / "t").exists()


@pytest.mark.parametrize(("args", "pattern"), [
    (["--seed", "-1"], "error: --seed: expected a whole number >= 0, got -1"),
    (["--seconds", "0"], "error: --seconds: expected seconds > 0"),
    (["--a", "brawler"], "error: --a: unknown style 'brawler'"),
])
def test_bout_options_are_named_in_their_errors(tmp_path, args, pattern):
    base = {"--a": "long", "--b": "short"}
    for k in range(0, len(args), 2):
        base[args[k]] = args[k + 1]
    cli = ["bout", *[x for kv in base.items() for x in kv], "--tables", str(tmp_path),
           "--out", str(tmp_path / "b")]
    result = runner.invoke(app, cli)
    assert result.exit_code == 1 and pattern in result.output, result.output
    assert len([ln for ln in result.output.splitlines() if ln.strip()]) == 1


def test_bout_out_on_an_existing_file_says_what_out_must_be(tmp_path):
    (tmp_path / "taken").write_text("x")
    result = runner.invoke(app, ["bout", "--a", "long", "--b", "short", "--tables",
                                 str(tmp_path), "--out", str(tmp_path / "taken")])
    assert result.exit_code == 1
    assert f"error: --out: {tmp_path / 'taken'} is a file; expected a bout folder" in result.output


# -- the annotation store

@pytest.mark.parametrize(("start", "end", "pattern"), [
    (10.0, float("inf"), "end_t: expected a finite time"),
    (float("nan"), 1.0, "start_t: expected a finite time"),
    (-1.0, 1.0, "start_t: expected a finite time in seconds between 0"),
    (1e300, 1e301, "start_t: expected a finite time"),
    (5000.0, 6000.0, r"ends past the take's end at 7\.467 s"),
])
def test_the_label_command_refuses_poisoned_ranges(raw, tmp_path, start, end, pattern):
    result = runner.invoke(app, ["label", "--take", "good", "--fighter", "A", "--start",
                                 str(start), "--end", str(end), "--value", "jab",
                                 "--annotator", "me", "--labels", str(tmp_path / "labels"),
                                 "--raw", str(raw)])
    assert result.exit_code == 1
    assert re.search(pattern, result.output), result.output
    assert len(LabelStore(tmp_path / "labels" / "labels.sqlite").events()) == 0


def test_the_label_command_accepts_a_range_inside_the_take(raw, tmp_path):
    result = runner.invoke(app, ["label", "--take", "good", "--fighter", "A", "--start", "1",
                                 "--end", "1.4", "--value", "jab", "--annotator", "me",
                                 "--labels", str(tmp_path / "labels"), "--raw", str(raw)])
    assert result.exit_code == 0, result.output


def test_undo_of_an_event_that_does_not_exist_is_refused(tmp_path):
    store = LabelStore(tmp_path / "labels.sqlite")
    with pytest.raises(LabelStoreError, match="undo: expected the id of an event of take 't'"):
        store.save([Edit("t", "A", 0, 1, "undo", "99")], annotator="a", base_revision=0)
    with pytest.raises(LabelStoreError, match="undo: expected the event id"):
        store.save([Edit("t", "A", 0, 1, "undo", "x")], annotator="a", base_revision=0)


def _poison(path, rows) -> None:
    db = sqlite3.connect(path)
    db.executemany("INSERT INTO events (take_id, fighter, start_t, end_t, op, value, annotator, "
                   "created_at, base_revision) VALUES (?, ?, ?, ?, ?, ?, 'old', 'then', 0)", rows)
    db.commit()
    db.close()


def test_bad_events_of_an_old_store_are_reported_and_skipped(tmp_path):
    store = LabelStore(tmp_path / "labels.sqlite")
    store.save([Edit("t", "A", 1.0, 1.5, "label", "jab")], annotator="a", base_revision=0)
    _poison(store.path, [("t", "A", 10.0, float("inf"), "label", "cross"),
                         ("t", "B", 2.0, 3.0, "undo", "not-an-id")])
    with pytest.warns(LabelStoreWarning, match=r"event 2 \(take t, label \[10\.0, inf\)"):
        labels = export_labels(store, None)
    assert labels[["start_t", "end_t", "label"]].values.tolist() == [[1.0, 1.5, "jab"]]


def test_segmenting_over_an_old_poisoned_store_is_not_fatal(tmp_path):
    from pipeline.actions import human_edits

    labels = pd.DataFrame({"take_id": ["t", "t"], "fighter": ["A", "A"], "start_t": [1.0, 10.0],
                           "end_t": [1.5, np.inf], "label": ["jab", "x"],
                           "annotator": ["a", "b"]})
    with pytest.warns(LabelStoreWarning, match="cannot be used"):
        edit = human_edits(labels, "t", "A", 60.0)
    assert edit.keep_whole == ((60, 90),)


def test_a_read_only_store_is_one_clear_error(tmp_path, monkeypatch):
    store = LabelStore(tmp_path / "labels.sqlite")
    store.save([Edit("t", "A", 1.0, 1.5, "label", "jab")], annotator="a", base_revision=0)
    # As root, chmod does not stop writes; SQLite's own read-only mode does.
    monkeypatch.setattr(LabelStore, "_connect", lambda self: sqlite3.connect(
        f"file:{self.path}?mode=ro", uri=True, isolation_level=None))
    ro = LabelStore(store.path)
    assert len(ro.events()) == 1  # reading still works
    with pytest.raises(LabelStoreError, match=r"labels\.sqlite: the annotation store is "
                                              r"read-only; cannot save the edit"):
        ro.save([Edit("t", "A", 2.0, 2.5, "label", "jab")], annotator="a", base_revision=1)


def test_a_file_that_is_not_a_store_is_one_clear_error(tmp_path):
    (tmp_path / "labels.sqlite").write_text("not a database at all " * 100)
    with pytest.raises(LabelStoreError, match="not an annotation store"):
        LabelStore(tmp_path / "labels.sqlite")


# -- the bout export reads the source takes as ingest did

def test_export_loads_a_source_take_with_its_named_joint_map(real_dir, tmp_path):
    from planner.export import load_source

    raw = tmp_path / "raw"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BVHWarning)
        compose(real_dir / "Boxing_Toes.bvh", real_dir / "Boxing_Toes.bvh", raw / "box")
    for fid in "AB":  # a root no name matcher knows: only the take's joint map finds the pelvis
        path = raw / "box" / f"{fid}.bvh"
        path.write_text(path.read_text().replace("ROOT Hips", "ROOT Body_Base"))
    doc = yaml.safe_load((raw / "box" / "take.yaml").read_text())
    doc["skeleton"] = "odd_rig"
    (raw / "box" / "take.yaml").write_text(yaml.safe_dump(doc))
    maps = {"odd_rig": {"pelvis": "Body_Base"}}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BVHWarning)
        report = ingest(raw, tmp_path / "interim", skeletons=maps)
        assert report.takes_read == 1, report.failed
        src = load_source(raw, "box", "A", maps)
    assert src.motion.joint_names[0] == "Body_Base" and src.motion.n_frames == 3070
    with pytest.raises(RingsideError, match="no joint map named 'odd_rig'"):
        load_source(raw, "box", "A")  # without the map, as the export used to read it
