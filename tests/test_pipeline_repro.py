"""The DVC pipeline, end to end, in a throwaway copy of the repository (git + dvc)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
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


def _repro_both(*repos: Path) -> list[str]:
    """``dvc repro`` in each project, two at a time: each run is one process after another on
    one core, and the machine has two."""
    with ThreadPoolExecutor(max_workers=2) as pool:
        return list(pool.map(_repro, repos))


def _ran(log: str) -> set[str]:
    return {s for s in STAGES if f"Running stage '{s}'" in log}


def _built_copy(repo: Path, dest: Path) -> Path:
    """A copy of the built project (git, DVC cache, data) under a new path, as a second
    checkout of it would be; building each from nothing cost a whole pipeline run."""
    def ignore(folder: str, names: list[str]) -> list[str]:
        return ["tmp"] if Path(folder) == repo / ".dvc" else []  # locks and state: per checkout

    shutil.copytree(repo, dest, symlinks=True, ignore=ignore)
    return dest


def _set_param(repo: Path, keys: tuple[str, ...], value: object) -> None:
    params = yaml.safe_load((repo / "params.yaml").read_text())
    *path, last = keys
    section = params
    for key in path:
        section = section[key]
    section[last] = value
    (repo / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """Two fresh copies built from nothing, side by side: the one the tests go on with, and
    the other, to compare bytes with."""
    if shutil.which("git") is None:
        pytest.fail("git is needed for the DVC pipeline test")
    first = _copy_repo(tmp_path_factory.mktemp("repo"))
    other = _copy_repo(tmp_path_factory.mktemp("again"))
    logs = _repro_both(first, other)
    for log in logs:
        assert _ran(log) == set(STAGES)
    return first, other


@pytest.fixture(scope="module")
def repo(built):
    return built[0]


@pytest.fixture(scope="module")
def reruns(built, tmp_path_factory):
    """One change each in copies of the built project, then ``dvc repro``: its log."""
    repo = built[0]
    copies = {name: _built_copy(repo, tmp_path_factory.mktemp(name) / "r")
              for name in ("seed", "segment", "label", "style")}
    # the copy is up to date as it stands (checked once, before anything changes)
    assert _ran(_repro(copies["label"])) == set()
    _set_param(copies["seed"], ("synth", "seed"), 12345)
    _set_param(copies["segment"], ("segment", "threshold"), 0.45)
    _set_param(copies["style"], ("planner", "styles", "long", "wl"), 0.7)
    added = _sh(copies["label"], str(BIN / "ringside"), "label", "--take", "synth_000",
                "--fighter", "B", "--start", "3.0", "--end", "3.4", "--value", "jab",
                "--annotator", "ann")
    assert added.returncode == 0, added.stdout + added.stderr
    logs = _repro_both(*copies.values())
    return {name: (path, log) for (name, path), log in zip(copies.items(), logs, strict=True)}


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


def test_two_fresh_runs_give_the_same_bytes(built):
    repo, other = built
    assert (other / "dvc.lock").read_text() == (repo / "dvc.lock").read_text()


def test_metrics_and_plots_need_no_code(repo):
    shown = _sh(repo, str(BIN / "dvc"), "metrics", "show")
    assert shown.returncode == 0 and "boundary_f1" in shown.stdout
    assert "experiments.json" in shown.stdout
    for bout in ("long_vs_short", "outboxer_vs_infighter"):
        assert (repo / "data" / "bouts" / bout / "summary.json").exists()
    plots = _sh(repo, str(BIN / "dvc"), "plots", "show", "-o", "plots_out")
    assert plots.returncode == 0 and (repo / "plots_out" / "index.html").exists()


def test_a_new_seed_reruns_everything(reruns):
    assert _ran(reruns["seed"][1]) == set(STAGES)


def test_a_segmentation_parameter_reruns_only_what_follows(reruns):
    assert _ran(reruns["segment"][1]) == {
        "segment", "cluster", "interactions", "graph", "metrics", *PLANNED}


def test_one_annotation_reruns_only_what_follows_labels(reruns):
    other, log = reruns["label"]
    assert _ran(log) == {"labels", "segment", "cluster", "interactions", "graph", "metrics",
                         *PLANNED}
    import pandas as pd

    labels = pd.read_parquet(other / "data" / "labels" / "labels.parquet")
    mine = labels[labels["annotator"] == "ann"]
    assert mine[["take_id", "fighter", "start_t", "end_t", "label"]].values.tolist() == [
        ["synth_000", "B", 3.0, 3.4, "jab"]]


def test_a_style_parameter_reruns_only_the_bouts(reruns):
    assert _ran(reruns["style"][1]) == PLANNED
