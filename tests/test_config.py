"""params.yaml as one typed configuration per stage: every mistake is one line naming the
file and the key, before any work; no second set of defaults in code (issue #15)."""

from __future__ import annotations

import copy
import dataclasses
import inspect
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from pipeline.cli import app
from pipeline.config import ConfigError, config_from_document, load_config
from pipeline.errors import RingsideError
from pipeline.segmentation import BoundaryDetector

ROOT = Path(__file__).resolve().parents[1]
DOC = yaml.safe_load((ROOT / "params.yaml").read_text())
runner = CliRunner()


def _with(path: str, value: object, *, doc: dict | None = None) -> dict:
    """A copy of params.yaml with the dotted ``path`` set (or, for value ..., removed)."""
    out = copy.deepcopy(doc or DOC)
    *parents, last = path.split(".")
    node = out
    for key in parents:
        node = node[key]
    if value is ...:
        del node[last]
    else:
        node[last] = value
    return out


def _renamed(section: str, new: str) -> dict:
    out = copy.deepcopy(DOC)
    out[new] = out.pop(section)
    return out


def test_the_project_params_load_into_typed_frozen_sections():
    cfg = load_config(ROOT / "params.yaml")
    assert cfg.segment.threshold == 0.4 and cfg.segment.activity.pose_weight == 5.0
    assert cfg.segment.strikes.reach == 0.9 and cfg.segment.strikes.window_s == 0.8
    assert cfg.cluster.propagation == "spreading" and cfg.cluster.n_neighbors == 20
    assert cfg.cluster.suggest.prior == 2.0 and cfg.cluster.evidence.answer_s == 0.2
    assert cfg.cluster.suggest.unstruck == 0.3 and cfg.cluster.suggest.struck == 0.05
    assert cfg.interactions.min_defense_confidence == 0.6 and cfg.graph.threshold == 0.6
    assert cfg.taxonomy["jab"].limb == "l_hand" and cfg.taxonomy["guard"].limb is None
    assert cfg.planner.styles["long"].beam == (12, 8, 4, 2)
    assert cfg.planner.landing_model == "threshold" and cfg.planner.chance_band == (0.1, 0.9)
    assert cfg.planner.horizon_strikes == "expected"
    assert cfg.experiments.horizons == (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.segment.threshold = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(("doc", "pattern"), [
    (_with("segment.threshhold", 0.5), r"segment\.threshhold: unknown key \(did you mean "
                                       r"'threshold'\?\)"),
    (_with("segment.threshold", "high"), r"segment\.threshold: expected a number > 0, found 'high'"),
    (_with("segment.threshold", True), r"segment\.threshold: expected a number"),
    (_renamed("segment", "segmnet"), r"segmnet: unknown section \(did you mean 'segment'\?\)"),
    (_renamed("planner", "planer"), r"planer: unknown section \(did you mean 'planner'\?\)"),
    (_with("planner.styles.long.horizonn_s", 2.0),
     r"planner\.styles\.long\.horizonn_s: unknown key \(did you mean 'horizon_s'\?\)"),
    (_with("planner.landing_model", "dice"), r"planner\.landing_model: expected one of "
                                             r"threshold, chance"),
    (_with("planner.horizon_strikes", "later"), r"planner\.horizon_strikes: expected one of "
                                                r"expected, ignore"),
    (_with("planner.ring_m", -1), r"planner\.ring_m: expected a number >= 0"),
    (_with("planner.answer_from", ["idle", "attack"]),
     r"planner\.answer_from\.1: expected one of idle, transition, defense, found .attack."),
    (_with("experiments.horizon_style", "brawler"), r"experiments\.horizon_style: expected one "
                                                    r"of the styles"),
    (_with("experiments.performers", "mixed"), r"experiments\.performers: expected one of "
                                               r"same, crossed"),
    (_with("experiments.horizon_against_s", 0), r"experiments\.horizon_against_s: expected a "
                                                r"number > 0"),
    (_with("cluster.n_clusters", 100000), r"cluster\.n_clusters: expected a whole number >= 2 "
                                          r"and <= 500 or one of auto"),
    (_with("cluster.n_clusters", 0), r"cluster\.n_clusters: expected"),
    (_with("cluster.n_clusters", 2.5), r"cluster\.n_clusters: expected"),
    (_with("cluster.k_range", [40, 10]), r"cluster\.k_range: expected \[low, high\]"),
    (_with("cluster.propagation", "magic"), r"cluster\.propagation: expected one of spreading, knn"),
    (_with("cluster.suggest.prior", -1), r"cluster\.suggest\.prior: expected a number >= 0"),
    (_with("cluster.suggest.struck", 2), r"cluster\.suggest\.struck: expected a number >= 0 "
                                         r"and <= 1"),
    (_with("interactions.window.before_s", -0.1), r"interactions\.window\.before_s: expected a "
                                                  r"number >= 0"),
    (_with("interactions.contact_m", ...), r"interactions\.contact_m: missing"),
    (_with("graph.neighbours", "8"), r"graph\.neighbours: expected a whole number"),
    (_with("data.jobs", 0), r"data\.jobs: expected a whole number >= 1"),
    (_with("data.backend", "threads"), r"data\.backend: expected one of inline, processes, dask"),
    (_with("crowd.area_m", 0), r"crowd\.area_m: expected a number > 0"),
    (_with("crowd.scene.arena_m", [20]), r"crowd\.scene\.arena_m: expected a list of 2"),
    (_with("crowd.scene.fighters", 1), r"crowd\.scene\.fighters: expected a whole number >= 2"),
    (_with("synth.fps", 10_000_000), r"synth\.fps: expected a number >= 1 and <= 1000"),
    (_with("taxonomy.jab.category", "punch"), r"taxonomy\.jab\.category: expected one of attack"),
    (_with("bouts.list.long_vs_short.a", "brawler"), r"bouts\.list\.long_vs_short\.a: expected "
                                                      r"one of the styles"),
    (_with("experiments.matchups.long_vs_long", ["long"]), r"experiments\.matchups\.long_vs_long: "
                                                           r"expected a list of 2"),
    (_with("skeletons.example_rig.hips", "Hips"), r"skeletons\.example_rig\.hips: unknown "
                                                  r"canonical joint"),
    (_with("metrics", ...), r"section\(s\) metrics missing"),
    (_with("planner.budget", 5), r"planner\.budget: expected a mapping with nodes, seconds"),
    (_with("export.feet.anchor", "middle"), r"export\.feet\.anchor: expected one of start, mean"),
    (_with("export.feet.max_extension", 1.2), r"export\.feet\.max_extension: expected a number "
                                              r"> 0 and <= 1"),
    (_with("export.feet.blend_s", ...), r"export\.feet\.blend_s: missing"),
    (_with("export", ...), r"section\(s\) export missing"),
])
def test_every_mistake_names_the_file_and_the_key(tmp_path, doc, pattern):
    path = tmp_path / "mine.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    with pytest.raises(ConfigError, match=pattern) as info:
        load_config(path)
    assert str(info.value).startswith(f"{path}: ")  # the file given, never "params.yaml"
    assert isinstance(info.value, RingsideError) and isinstance(info.value, ValueError)


def test_a_missing_params_file_is_an_error(tmp_path):
    with pytest.raises(ConfigError, match=r"nope\.yaml: params file not found"):
        load_config(tmp_path / "nope.yaml")


def test_n_clusters_auto_is_accepted():
    assert config_from_document(_with("cluster.n_clusters", "auto")).cluster.n_clusters == "auto"


@pytest.mark.parametrize("command", [
    ["segment", "--interim", "{d}/interim", "--labels", "{d}/labels"],
    ["cluster", "--interim", "{d}/interim", "--labels", "{d}/labels", "--out", "{d}/curated"],
    ["interactions", "--interim", "{d}/interim", "--curated", "{d}/curated"],
    ["graph", "--interim", "{d}/interim", "--curated", "{d}/curated"],
    ["ingest", "--raw", "{d}/raw", "--out", "{d}/interim"],
    ["features", "--interim", "{d}/interim"],
    ["bout", "--a", "long", "--b", "short", "--tables", "{d}/curated", "--out", "{d}/bout"],
])
def test_a_stage_run_directly_refuses_a_bad_key_before_any_work(tmp_path, command):
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(_with("segment.threshhold", 0.5)))
    args = [a.format(d=tmp_path) for a in command] + ["--params", str(path)]
    result = runner.invoke(app, args)
    assert result.exit_code == 1
    lines = [ln for ln in result.output.splitlines() if ln.strip()]
    assert lines == [f"error: {path}: segment.threshhold: unknown key (did you mean "
                     f"'threshold'?); expected threshold, rest_ratio, min_rest_s, min_segment_s, "
                     f"max_segment_s, smooth_s, cut_ratio, cut_min_speed, cut_max_deviation, "
                     f"activity, strikes"]
    assert not any((tmp_path / d).exists() for d in ("interim", "curated", "bout"))


def test_stage_functions_take_no_numbers_of_their_own():
    from pipeline.interactions import offense_defense, take_responses
    from pipeline.stages import run_cluster, run_interactions, run_segment
    from planner.motion_graph import build_frame_graph

    for fn in (offense_defense, take_responses, run_segment, run_cluster, run_interactions,
               build_frame_graph):
        assert all(p.default is inspect.Parameter.empty for p in inspect.signature(fn).parameters
                   .values() if p.name == "cfg"), fn
    with pytest.raises(ConfigError, match=r"interactions\.window: missing"):
        offense_defense(__import__("pandas").DataFrame(), {"timing_bin_s": 0.05})


def test_the_estimator_defaults_are_the_project_numbers():
    # BoundaryDetector keeps scikit-learn-style defaults; they must be params.yaml's.
    det = BoundaryDetector()
    seg = load_config(ROOT / "params.yaml").segment
    assert {k: getattr(det, k) for k in seg.detector_params()} == seg.detector_params()


def test_errors_raised_by_a_bug_keep_their_traceback(monkeypatch, tmp_path):
    import pipeline.stages

    def broken(*args, **kwargs):
        raise ValueError("a bug in numpy")

    monkeypatch.setattr(pipeline.stages, "run_features", broken)
    result = runner.invoke(app, ["features", "--interim", str(tmp_path)])
    assert result.exit_code != 0 and isinstance(result.exception, ValueError)
    assert "error:" not in result.output


@pytest.mark.parametrize("text", ["segment: [1, 2\n", "\x00\x01", "- just\n- a list\n"])
def test_a_params_file_that_is_not_yaml_sections_is_one_line(tmp_path, text):
    path = tmp_path / "p.yaml"
    path.write_text(text)
    with pytest.raises(RingsideError) as info:
        load_config(path)
    assert str(info.value).startswith(f"{path}: ") and "\n" not in str(info.value)


@pytest.mark.parametrize(("doc", "pattern"), [
    (_with("synth.offense_defense.jab.parry.share", 0.9), r"synth\.offense_defense\.jab: expected "
                                                          r"shares summing to 1, found 1\.600"),
    (_with("synth.offense_defense.jab.parry.delay_max_s", ...),
     r"synth\.offense_defense\.jab\.parry: missing delay_max_s"),
    (_with("synth.offense_defense.jab.parry.delay_sd_s", 0), r"parry\.delay_sd_s: expected a "
                                                              r"number > 0"),
])
def test_the_generator_table_is_checked_with_the_rest(tmp_path, doc, pattern):
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match=pattern):
        load_config(path)
