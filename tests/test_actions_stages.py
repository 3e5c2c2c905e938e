"""The features -> segment -> cluster -> metrics stages end to end, through the CLI, on
small synthetic takes from a seed nobody tuned on, and on composed real captures."""

from __future__ import annotations

import copy
import json
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from pipeline.cli import app
from pipeline.compose import compose
from pipeline.ingest import ingest
from pipeline.schemas import ACTIONS_SCHEMA, SEGMENTS_SCHEMA
from pipeline.segmentation import limb_signals
from pipeline.synth.generate import generate

ROOT = Path(__file__).resolve().parents[1]
PARAMS = yaml.safe_load((ROOT / "params.yaml").read_text())
runner = CliRunner()


def _run(*args: str) -> None:
    result = runner.invoke(app, list(args))
    assert result.exit_code == 0, result.output


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """Four 75-s takes (seed 31337), the whole chain through the CLI."""
    d = tmp_path_factory.mktemp("stages")
    params = copy.deepcopy(PARAMS)
    params["synth"].update(seed=31337, takes=4, seconds=75)
    (d / "params.yaml").write_text(yaml.safe_dump(params))
    generate(params["synth"], d / "raw", d / "labels")
    ingest(d / "raw", d / "interim")
    p = str(d / "params.yaml")
    _run("features", "--interim", str(d / "interim"))
    _run("segment", "--interim", str(d / "interim"), "--labels", str(d / "labels"), "--params", p)
    _run("cluster", "--interim", str(d / "interim"), "--labels", str(d / "labels"),
         "--out", str(d / "curated"), "--params", p)
    _run("metrics", "--raw", str(d / "raw"), "--interim", str(d / "interim"), "--curated",
         str(d / "curated"), "--labels", str(d / "labels"), "--out",
         str(d / "curated" / "metrics.json"), "--params", p)
    return d


def test_tables_follow_their_schemas(built):
    segs = pq_schema(built / "interim" / "segments.parquet")
    assert segs.names == SEGMENTS_SCHEMA.names
    acts = pq_schema(built / "curated" / "actions.parquet")
    assert acts.names == ACTIONS_SCHEMA.names
    assert acts.metadata[b"schema_version"] == b"1"


def pq_schema(path):
    import pyarrow.parquet as pq

    return pq.read_schema(path)


def test_quality_against_the_truth(built):
    m = json.loads((built / "curated" / "metrics.json").read_text())["by_seed_labels"]
    three, none = m["seeds_3_per_class"], m["seeds_0_per_class"]
    assert three["boundary_f1"] >= 0.93
    assert none["hungarian_accuracy"] >= 0.65  # small data; the full figures are in metrics.json
    assert three["hungarian_accuracy"] >= 0.8
    assert three["label_accuracy"] >= 0.85
    assert m["seeds_0_per_class"]["label_accuracy"] == 0.0  # nothing named: cluster names only
    assert three["label_accuracy"] > m["seeds_1_per_class"]["label_accuracy"]


def _truth(built: Path) -> pd.DataFrame:
    return pd.concat(pd.read_parquet(p) for p in sorted((built / "raw").glob("*/truth.parquet")))


def _with_truth(acts: pd.DataFrame, truth: pd.DataFrame) -> pd.DataFrame:
    """The actions whose boundaries are a true segment's, with its ``label_true`` and the rest."""
    return acts.merge(truth, on=["take_id", "fighter", "start_frame", "end_frame"],
                      suffixes=("", "_true"))


def test_actions_carry_what_the_planner_needs(built):
    acts = pd.read_parquet(built / "curated" / "actions.parquet")
    truth = _truth(built)
    assert set(acts["category"]) <= {"attack", "defense", "transition", "reaction", "idle"}
    assert set(acts["label_source"]) == {"human", "propagated"}
    assert ((acts["confidence"] >= 0) & (acts["confidence"] <= 1)).all()
    assert np.allclose(acts["duration_s"], acts["end_t"] - acts["start_t"])
    attacks = acts[acts["category"] == "attack"]
    assert set(attacks["limb"]) <= {"l_hand", "r_hand", "l_foot", "r_foot"}
    inside = (attacks["impact_t"] >= attacks["start_t"]) & (attacks["impact_t"] <= attacks["end_t"])
    assert inside.all()
    assert acts[acts["category"] != "attack"]["impact_t"].isna().all()
    # Geometry agrees with what the generator did: forward steps go forward, and so on.
    merged = _with_truth(acts, truth)
    fwd = merged[merged["label_true"] == "step_forward"]["dz"]
    back = merged[merged["label_true"] == "step_backward"]["dz"]
    left = merged[merged["label_true"] == "step_left"]["dx"]
    assert len(fwd) > 5 and (fwd > 0.05).mean() > 0.9
    assert (back < -0.05).mean() > 0.9 and (left > 0.05).mean() > 0.9
    jabs = merged[(merged["label_true"] == "jab") & (merged["label"] == "jab")]
    assert (jabs["limb"] == "l_hand").all()
    # The generator completes a strike's step-in when it lands: the measured share of the
    # pelvis travel done at impact is most of it, well above the share of the time gone.
    assert acts[acts["category"] != "attack"]["impact_share"].isna().all()
    strikes = merged[(merged["category_true"] == "attack") & (merged["category"] == "attack")]
    share = strikes["impact_share"].dropna()
    timed = (strikes["impact_t"] - strikes["start_t"]) / strikes["duration_s"]
    assert len(share) > 10 and share.median() >= 0.7 and share.median() > timed.median() + 0.2


def test_strikes_land_when_the_generator_lands_them(built):
    """A strike's limb and impact against the generator's own: its repertoire lands a strike
    at a set share of its duration. A kick lands at the toe's highest, a punch where the
    hand's stroke stops (pipeline.descriptors.stroke_stop)."""
    from pipeline.synth.repertoire import REPERTOIRE

    acts = pd.read_parquet(built / "curated" / "actions.parquet")
    truth = _truth(built)
    merged = _with_truth(acts, truth)
    strikes = merged[merged["category_true"] == "attack"]
    lands = strikes["start_t"] + strikes["label_true"].map(
        {k: v.impact for k, v in REPERTOIRE.items()}) * strikes["duration_s"]
    error = (strikes["impact_t"] - lands).abs()
    right_limb = strikes["limb"] == strikes["label_true"].map(
        {k: v.limb for k, v in REPERTOIRE.items()})
    kicks = strikes["label_true"].str.endswith("kick")
    assert kicks.sum() >= 5 and (~kicks).sum() >= 20
    # with the foot's straight-line distance: a median 0.20 s off, a third the right foot
    assert error[kicks].median() < 0.05 and (error[kicks] > 0.15).mean() < 0.1
    assert right_limb[kicks].mean() >= 0.8
    # with the hand furthest from the pelvis: hooks and body shots a quarter to a half off
    assert error[~kicks].median() < 0.03 and (error[~kicks] > 0.15).mean() < 0.03
    # The guess alone (what a label without a taxonomy limb gets), on the true strikes:
    # with the straight-line distance it named the right foot for a third of the kicks.
    from pipeline.descriptors import segment_geometry

    guesses = []
    for (take, fighter), true in truth[truth["category"] == "attack"].groupby(
            ["take_id", "fighter"]):
        feats = pd.read_parquet(built / "interim" / "features" / f"{take}.parquet")
        frames = pd.read_parquet(built / "interim" / "frames" / f"{take}.parquet")
        geo = segment_geometry(
            feats[feats["fighter"] == fighter].sort_values("frame").reset_index(drop=True),
            frames[frames["fighter"] == fighter].sort_values("frame").reset_index(drop=True),
            true.reset_index(drop=True))
        guesses += list(zip(true["label"], geo["limb_guess"], strict=True))
    right = pd.Series([REPERTOIRE[label].limb == g for label, g in guesses])
    kicked = pd.Series([label.endswith("kick") for label, _ in guesses])
    assert kicked.sum() >= 10 and right[kicked].mean() >= 0.95
    # No lunge's foot taken for the punching hand, nor the guarding hand for a body shot's
    # (the hand's gain in reach named the left for a third of them).
    assert right[~kicked].mean() >= 0.97


def test_annotated_ranges_are_segments_with_their_labels(built):
    acts = pd.read_parquet(built / "curated" / "actions.parquet")
    seeds = pd.read_parquet(built / "labels" / "seed_labels.parquet")
    fps = PARAMS["synth"]["fps"]
    for s in seeds.itertuples():
        row = acts[(acts.take_id == s.take_id) & (acts.fighter == s.fighter)
                   & (acts.start_frame == round(s.start_t * fps))]
        assert len(row) == 1
        assert row["end_frame"].iloc[0] == round(s.end_t * fps)
        assert row["label"].iloc[0] == s.label and row["label_source"].iloc[0] == "human"


def test_composed_real_takes_give_plausible_segments(real_dir, tmp_path):
    raw = tmp_path / "raw"
    compose(real_dir / "dataset-1_kick_normal_001.bvh", real_dir / "dataset-1_punch_normal_001.bvh",
            raw / "kick_punch", distance=2.2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        compose(real_dir / "Boxing_Toes.bvh", real_dir / "Boxing_Toes.bvh", raw / "boxing_pair",
                distance=2.0)
        ingest(raw, tmp_path / "interim")
    params = copy.deepcopy(PARAMS)
    params["cluster"]["n_clusters"] = 6
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    p = str(tmp_path / "params.yaml")
    _run("features", "--interim", str(tmp_path / "interim"))
    _run("segment", "--interim", str(tmp_path / "interim"), "--labels", str(tmp_path / "none"),
         "--params", p)
    _run("cluster", "--interim", str(tmp_path / "interim"), "--labels", str(tmp_path / "none"),
         "--out", str(tmp_path / "curated"), "--params", p)
    acts = pd.read_parquet(tmp_path / "curated" / "actions.parquet")
    assert set(acts["take_id"]) == {"kick_punch", "boxing_pair"}
    # The kicking actor's kicks (segments lifting the right toe above 0.4 m): the right
    # foot strikes, and lands within 0.1 s of the foot's furthest reach from the pelvis
    # along the ground (the impact is the toe's highest; timed by the limb that reached out
    # most, these kicks landed 0.40 s off).
    feats = pd.read_parquet(tmp_path / "interim" / "features" / "kick_punch.parquet")
    feats = feats[feats["fighter"] == "A"].set_index("frame")
    out = np.hypot(feats["p_r_ankle_x"] - feats["p_pelvis_x"],
                   feats["p_r_ankle_z"] - feats["p_pelvis_z"])
    kicked = 0
    for a in acts[(acts["take_id"] == "kick_punch") & (acts["fighter"] == "A")].itertuples():
        if feats.loc[a.start_frame:a.end_frame - 1, "p_r_toe_y"].max() > 0.4:
            kicked += 1
            assert a.limb == "r_foot", a
            furthest = out.loc[a.start_frame:a.end_frame - 1].idxmax()
            assert abs(a.impact_t - feats.loc[furthest, "t"]) <= 0.1, a
    assert kicked >= 2
    # Every punch that straightens the arm (shoulder to wrist 0.9 of its length) lands
    # within two 30-fps frames of its straightest moment, where that is inside the segment
    # (an arm already out at the start is the previous strike's). With the hand furthest from
    # the pelvis a Boxing_Toes hook landed 0.40 s early.
    straight = 0
    for take, fighter in (("kick_punch", "B"), ("boxing_pair", "A")):
        feats = pd.read_parquet(tmp_path / "interim" / "features" / f"{take}.parquet")
        feats = feats[feats["fighter"] == fighter].sort_values("frame").reset_index(drop=True)
        signals, f0 = limb_signals(feats), int(feats["frame"].iloc[0])
        for a in acts[(acts["take_id"] == take) & (acts["fighter"] == fighter)
                      & acts["limb"].isin(["l_hand", "r_hand"])].itertuples():
            reach = signals[f"{a.limb[0]}_hand_reach"][a.start_frame - f0:a.end_frame - f0]
            top = int(np.argmax(reach))
            if reach[top] >= 0.9 and 0 < top < len(reach) - 1:
                straight += 1
                assert abs(a.impact_t - feats["t"].iloc[a.start_frame - f0 + top]) <= 0.07, a
    assert straight >= 10
    assert (acts["duration_s"] >= 0.15 - 1e-9).all() and (acts["duration_s"] <= 5.0 + 1e-9).all()
    # Nothing labelled: every segment carries a suggestion from the synthetic repertoire,
    # marked as such, with the classifier's confidence, and the suggested classes as clusters.
    assert (acts["label_source"] == "suggested").all()
    assert acts["label"].isin(list(PARAMS["taxonomy"])).all()
    assert ((acts["confidence"] > 0) & (acts["confidence"] <= 1)).all()
    assert (acts.groupby("cluster_id")["label"].nunique() == 1).all()
    # Boxing_Toes at 100 fps: some tens of actions in 30 s, not one long blob nor noise.
    boxing = acts[acts["take_id"] == "boxing_pair"].groupby("fighter").size()
    assert (boxing >= 10).all() and (boxing <= 200).all()
    _run("metrics", "--raw", str(raw), "--interim", str(tmp_path / "interim"), "--curated",
         str(tmp_path / "curated"), "--labels", str(tmp_path / "none"), "--out",
         str(tmp_path / "m.json"), "--params", p)
    assert "no truth" in json.loads((tmp_path / "m.json").read_text())["note"]


def test_missing_inputs_are_one_line_errors(tmp_path):
    result = runner.invoke(app, ["segment", "--interim", str(tmp_path)])
    assert result.exit_code == 1
    assert "no features found; run 'ringside features' first" in result.output


def test_interactions_recover_the_true_answers(built):
    _run("interactions", "--interim", str(built / "interim"), "--curated", str(built / "curated"),
         "--params", str(built / "params.yaml"))
    _run("metrics", "--raw", str(built / "raw"), "--interim", str(built / "interim"), "--curated",
         str(built / "curated"), "--labels", str(built / "labels"), "--out",
         str(built / "curated" / "metrics2.json"), "--params", str(built / "params.yaml"))
    q = json.loads((built / "curated" / "metrics2.json").read_text())["interactions"]
    assert q["true_pairs"] > 40
    assert q["defense_named_right_share"] >= 0.9
    assert q["median_delay_error_s"] <= 0.05
    assert q["pairs_found_share"] >= 0.65  # short of the 0.9 goal: see the issue notes
    table = pd.read_parquet(built / "curated" / "offense_defense.parquet")
    shares = table.groupby("attack_label")["share"].sum()
    assert np.allclose(shares, 1.0)
    answered = table[table["defense_label"] != "none"]
    assert (answered["delay_p10_s"] <= answered["delay_median_s"]).all()
    assert (answered["delay_median_s"] <= answered["delay_p90_s"]).all()
    assert ((table["success_rate"] >= 0) & (table["success_rate"] <= 1)).all()
    plots = built / "curated" / "plots"
    hist = pd.read_csv(plots / "delays.csv")
    assert set(hist.columns) == {"attack", "defense", "delay_s", "count"}
    assert hist["count"].sum() == int(pd.read_parquet(built / "curated" / "responses.parquet")
                                      ["delay_s"].notna().sum())
    assert "plotly" in (plots / "delays.html").read_text()[:5000].lower()


def test_one_short_real_take_with_default_params(real_dir, tmp_path):
    """The README's own-captures path: one 7-s composed take, default params (25 classes)."""
    from pipeline.stages import run_cluster, run_features, run_interactions, run_segment
    from planner.stage import run_graph

    compose(real_dir / "dataset-1_kick_normal_001.bvh", real_dir / "dataset-1_punch_normal_001.bvh",
            tmp_path / "captures" / "kick_vs_punch", distance=2.2)
    ingest(tmp_path / "captures", tmp_path / "interim")
    run_features(tmp_path / "interim")
    run_segment(tmp_path / "interim", tmp_path / "labels", PARAMS["segment"])
    acts = run_cluster(tmp_path / "interim", tmp_path / "labels", tmp_path / "curated",
                       PARAMS["cluster"], PARAMS["taxonomy"])
    assert len(acts) >= 4 and acts["cluster_id"].nunique() <= len(acts)
    responses, table = run_interactions(tmp_path / "interim", tmp_path / "curated",
                                        PARAMS["interactions"])
    assert list(table.columns)[:3] == ["attack_label", "defense_label", "count"]
    report = run_graph(tmp_path / "interim", tmp_path / "curated", PARAMS["graph"])
    assert report["A"]["frames"] == 224
