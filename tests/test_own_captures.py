"""A user's own, unlabelled captures through the whole pipeline: plain `dvc repro` in a fresh
copy of the project with `data.raw` pointing at takes composed from the shared real files."""

from __future__ import annotations

import json

import pandas as pd
import pytest
import yaml
from conftest import REAL
from test_pipeline_repro import BIN, _copy_repo, _repro, _sh

KICK, PUNCH = REAL / "dataset-1_kick_normal_001.bvh", REAL / "dataset-1_punch_normal_001.bvh"


@pytest.fixture(scope="module")
def project(tmp_path_factory, real_dir):
    repo = _copy_repo(tmp_path_factory.mktemp("own"))
    composed = _sh(repo, str(BIN / "ringside"), "compose", "--a", str(KICK), "--b", str(PUNCH),
                   "--out", "captures/kick_vs_punch", "--distance", "2.2")
    assert composed.returncode == 0, composed.stdout + composed.stderr
    params = yaml.safe_load((repo / "params.yaml").read_text())
    params["data"]["raw"] = "captures"
    (repo / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    log = _repro(repo)  # exit 0 asserted there
    return repo, log


def test_the_synthetic_generator_stays_off(project):
    repo, log = project
    assert "synth: off" in log
    assert not list((repo / "data" / "raw").glob("synth_*"))
    assert len(pd.read_parquet(repo / "data" / "labels" / "seed_labels.parquet")) == 0
    assert len(pd.read_parquet(repo / "data" / "labels" / "labels.parquet")) == 0
    frames = pd.read_parquet(repo / "data" / "interim" / "frames" / "kick_vs_punch.parquet")
    assert set(frames["fighter"]) == {"A", "B"}


def test_a_first_run_suggests_labels_and_finds_attacks(project):
    repo, _ = project
    acts = pd.read_parquet(repo / "data" / "curated" / "actions.parquet")
    assert (acts["label_source"] == "suggested").all()  # nothing labelled: all suggestions
    kicks = acts[(acts["fighter"] == "A") & (acts["category"] == "attack")]
    assert (kicks["limb"] == "r_foot").any()  # fighter A is the kicking file
    # What issue #14 asks of a first run: attacks, defenses and transitions to confirm (the
    # 4-take repertoire's forest names these files' pauses transitions, not guards).
    assert {"attack", "defense", "transition"} <= set(acts["category"])
    responses = pd.read_parquet(repo / "data" / "curated" / "responses.parquet")
    assert len(responses) > 0  # interactions now finds attacks to pair
    metrics = json.loads((repo / "data" / "curated" / "metrics.json").read_text())
    assert "nothing measured" in metrics["note"]


def test_bouts_and_experiments_say_why_in_one_line_and_write_empty_results(project):
    repo, log = project
    lines = [ln for ln in log.splitlines() if "not played:" in ln]
    assert len(lines) == 4, log  # two bouts, the experiments and the crowd
    # The suggestions name guards and attacks, but the planner plans from confirmed labels only.
    assert all("no labelled guard, attacks or reactions" in ln and "make app" in ln
               for ln in lines)
    bout = repo / "data" / "bouts" / "long_vs_short"
    assert len(pd.read_parquet(bout / "bout.parquet")) == 0
    assert json.loads((bout / "summary.json").read_text())["played"] is False
    from pipeline.bvh import read_bvh

    rig = read_bvh(bout / "A.bvh")
    assert rig.n_frames == 0 and rig.n_joints > 10  # the source performer's skeleton
    report = json.loads((repo / "data" / "bouts" / "experiments.json").read_text())
    assert report["played"] is False and report["matchups"] == {} and report["claims"] == {}
    assert "not played" in (repo / "data" / "bouts" / "experiments.html").read_text()
    crowd = repo / "data" / "crowd"
    assert len(pd.read_parquet(crowd / "crowd.parquet")) == 0
    assert json.loads((crowd / "summary.json").read_text())["played"] is False
    assert not list((crowd / "fighters").iterdir())
    assert "not planned" in (crowd / "crowd.html").read_text()


def test_the_summary_says_what_is_missing_and_what_to_do(project):
    repo, _ = project
    proc = _sh(repo, str(BIN / "ringside"), "summary")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    text = " ".join(proc.stdout.split())
    assert "takes 1" in text
    assert "missing: fighters A and B have no labelled guard, attacks or reactions" in text
    assert "label some in the app (`make app`), then rebuild" in text


def test_status_is_clean_and_a_second_repro_runs_nothing(project):
    repo, _ = project
    assert _sh(repo, str(BIN / "dvc"), "status", "-q").returncode == 0
    assert "Running stage" not in _repro(repo)


@pytest.mark.parametrize(("rows", "expected"), [
    ([("A", "guard", "idle"), ("A", "jab", "attack"), ("A", "head_hit", "reaction"),
      ("B", "guard", "idle"), ("B", "cross", "attack"), ("B", "body_hit", "reaction")], None),
    ([("A", "guard", "idle"), ("A", "jab", "attack"), ("A", "head_hit", "reaction"),
      ("B", "guard", "idle"), ("B", "cross", "attack")], "fighter B has no labelled reactions"),
    ([("A", "rest", "idle"), ("A", "jab", "attack"), ("A", "head_hit", "reaction"),
      ("B", "cluster_03", "transition")],
     "fighter A has no labelled guard; fighter B has no labelled guard, attacks or reactions"),
    ([("A", "guard", "idle", "human"), ("A", "jab", "attack", "human"),
      ("A", "head_hit", "reaction", "human"), ("B", "guard", "idle", "human"),
      ("B", "cross", "attack", "human"), ("B", "body_hit", "reaction", "suggested")],
     "fighter B has no labelled reactions"),
])
def test_unplayable_names_what_each_fighter_lacks(tmp_path, rows, expected):
    from planner.bouts import unplayable

    columns = ["fighter", "label", "category", "label_source"][:len(rows[0])]
    pd.DataFrame(rows, columns=columns).to_parquet(
        tmp_path / "actions.parquet")
    reason = unplayable(tmp_path)
    if expected is None:
        assert reason is None
    else:
        assert reason.startswith(expected + " yet: label some in the app")
