"""The DVC pipeline, end to end, in a throwaway copy of the repository (git + dvc)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
STAGES = ["synth", "ingest", "labels", "features", "segment", "cluster", "interactions",
          "graph", "metrics", "bouts@long_vs_short", "bouts@outboxer_vs_infighter",
          "experiments", "crowd"]
PLANNED = {"bouts@long_vs_short", "bouts@outboxer_vs_infighter", "experiments", "crowd"}


def _sh(cwd: Path, *cmd: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}",
           "DVC_NO_ANALYTICS": "1", "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t",
           "GIT_COMMITTER_NAME": "t", "GIT_COMMITTER_EMAIL": "t@t"}
    return subprocess.run(list(cmd), cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def _copy_repo(dest: Path, seed: int = 99) -> Path:
    """The tracked files of this repository (no data, no venv), with tiny synthetic data."""
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                           check=True).stdout.split()
    for f in files:
        if f == "dvc.lock" or not (ROOT / f).is_file():
            continue
        (dest / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, dest / f)
    params = yaml.safe_load((dest / "params.yaml").read_text())
    params["synth"].update(seed=seed, takes=2, seconds=20)
    params["data"]["jobs"] = 1
    params["bouts"]["seconds"] = 3
    params["experiments"].update(bouts=1, seconds=3)
    params["crowd"]["scene"].update(fighters=4, seconds=3)
    # A small repertoire for the suggester: every cluster stage of these runs trains it anew.
    params["cluster"]["suggest"].update(takes=1, seconds=30, trees=50)
    (dest / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    assert _sh(dest, "git", "init", "-q").returncode == 0
    assert _sh(dest, "git", "add", "-A").returncode == 0
    assert _sh(dest, "git", "commit", "-qm", "copy").returncode == 0
    return dest  # nothing else first: plain `dvc repro` must work in a fresh clone


def _repro(repo: Path) -> str:
    proc = _sh(repo, str(BIN / "dvc"), "repro")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc.stdout + proc.stderr


def _ran(log: str) -> set[str]:
    return {s for s in STAGES if f"Running stage '{s}'" in log}


@pytest.fixture(scope="module")
def repo(tmp_path_factory):
    if shutil.which("git") is None:
        pytest.fail("git is needed for the DVC pipeline test")
    r = _copy_repo(tmp_path_factory.mktemp("repo"))
    log = _repro(r)
    assert _ran(log) == set(STAGES)
    return r


def test_a_fresh_clone_gets_an_empty_store_of_the_same_bytes_everywhere(repo):
    store = repo / "data" / "labels" / "labels.sqlite"
    assert store.stat().st_size == 0  # zero bytes: no SQLite version in its header
    assert "labels.sqlite" in (repo / "dvc.lock").read_text()


def test_status_clean_and_second_run_does_nothing(repo):
    assert _sh(repo, str(BIN / "dvc"), "status", "-q").returncode == 0
    log = _repro(repo)
    assert _ran(log) == set()
    for stage in STAGES:
        assert f"Stage '{stage}' didn't change, skipping" in log


def test_two_fresh_runs_give_the_same_bytes(repo, tmp_path):
    other = _copy_repo(tmp_path / "again")
    _repro(other)
    assert (other / "dvc.lock").read_text() == (repo / "dvc.lock").read_text()


def test_metrics_and_plots_need_no_code(repo):
    shown = _sh(repo, str(BIN / "dvc"), "metrics", "show")
    assert shown.returncode == 0 and "boundary_f1" in shown.stdout
    assert "experiments.json" in shown.stdout
    for bout in ("long_vs_short", "outboxer_vs_infighter"):
        assert (repo / "data" / "bouts" / bout / "summary.json").exists()
    plots = _sh(repo, str(BIN / "dvc"), "plots", "show", "-o", "plots_out")
    assert plots.returncode == 0 and (repo / "plots_out" / "index.html").exists()


def _ran_after_param_change(dest: Path, section: str, key: str, value: object) -> set[str]:
    """A fresh copy, run once, one parameter changed: the stages the second run ran."""
    other = _copy_repo(dest)
    _repro(other)
    params = yaml.safe_load((other / "params.yaml").read_text())
    params[section][key] = value
    (other / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    return _ran(_repro(other))


def test_a_new_seed_reruns_everything(repo, tmp_path):
    assert _ran_after_param_change(tmp_path / "seeded", "synth", "seed", 12345) == set(STAGES)


def test_a_segmentation_parameter_reruns_only_what_follows(repo, tmp_path):
    assert _ran_after_param_change(tmp_path / "tuned", "segment", "threshold", 0.45) == {
        "segment", "cluster", "interactions", "graph", "metrics", *PLANNED}


def test_one_annotation_reruns_only_what_follows_labels(repo, tmp_path):
    other = _copy_repo(tmp_path / "annotated")
    _repro(other)
    added = _sh(other, str(BIN / "ringside"), "label", "--take", "synth_000", "--fighter", "B",
                "--start", "3.0", "--end", "3.4", "--value", "jab", "--annotator", "ann")
    assert added.returncode == 0, added.stdout + added.stderr
    assert _ran(_repro(other)) == {"labels", "segment", "cluster", "interactions", "graph",
                                   "metrics", *PLANNED}
    import pandas as pd

    labels = pd.read_parquet(other / "data" / "labels" / "labels.parquet")
    mine = labels[labels["annotator"] == "ann"]
    assert mine[["take_id", "fighter", "start_t", "end_t", "label"]].values.tolist() == [
        ["synth_000", "B", 3.0, 3.4, "jab"]]


def test_a_style_parameter_reruns_only_the_bouts(repo, tmp_path):
    other = _copy_repo(tmp_path / "styled")
    _repro(other)
    params = yaml.safe_load((other / "params.yaml").read_text())
    params["planner"]["styles"]["long"]["wl"] = 0.7
    (other / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    assert _ran(_repro(other)) == PLANNED
