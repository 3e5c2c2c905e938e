"""The planner's action library from the curated tables."""

from __future__ import annotations

import pandas as pd
import pytest
from conftest import build_small_data

from planner.library import LibraryError, build_library, load_library


@pytest.fixture(scope="module")
def curated(tmp_path_factory):
    return build_small_data(tmp_path_factory.mktemp("lib"), takes=2, seconds=40,
                            through="graph") / "curated"


def test_library_summarises_each_fighters_actions(curated):
    lib = load_library(curated)
    assert set(lib.kinds) == {"A", "B"}
    for kinds in lib.kinds.values():
        for k in kinds.values():
            assert k.duration_s > 0 and k.count >= 1
            if k.category == "attack":
                assert k.limb in {"l_hand", "r_hand", "l_foot", "r_foot"}
                assert k.impact_s is not None and 0 <= k.impact_s <= k.duration_s * 1.5
        if "step_forward" in kinds:
            assert kinds["step_forward"].dz > 0.05
        if "step_backward" in kinds:
            assert kinds["step_backward"].dz < -0.05
    table = pd.read_parquet(curated / "offense_defense.parquet")
    row = table[table["defense_label"] != "none"].iloc[0]
    assert lib.success(row["attack_label"], row["defense_label"]) == row["success_rate"]


def test_a_strikes_lunge_at_impact_is_the_median_share_and_optional(curated, tmp_path):
    lib = load_library(curated)
    actions = pd.read_parquet(curated / "actions.parquet")
    jab = actions[(actions["fighter"] == "A") & (actions["label"] == "jab")]
    assert lib.kinds["A"]["jab"].impact_share == pytest.approx(
        min(max(jab["impact_share"].median(), 0.0), 1.0))
    assert all(k.impact_share is None for k in lib.kinds["A"].values() if k.category != "attack")
    # Tables written before the column load, the share unknown (the planner goes by time).
    for name in ("offense_defense", "action_graph"):
        (tmp_path / f"{name}.parquet").write_bytes((curated / f"{name}.parquet").read_bytes())
    actions.drop(columns=["impact_share"]).to_parquet(tmp_path / "actions.parquet")
    old = load_library(tmp_path)
    assert old.kinds["A"]["jab"].impact_share is None
    assert old.kinds["A"]["jab"].impact_s == lib.kinds["A"]["jab"].impact_s


def test_attack_nobody_answered_gets_the_fallback(curated):
    actions = pd.read_parquet(curated / "actions.parquet")
    table = pd.read_parquet(curated / "offense_defense.parquet")
    some_attack = table["attack_label"].iloc[0]
    lib = build_library(actions, table[table["attack_label"] != some_attack])
    assert some_attack in lib.unanswered
    assert lib.success(some_attack, "parry") == 0.0


def test_missing_table_or_column_is_a_clear_error(curated, tmp_path):
    with pytest.raises(LibraryError, match="actions.parquet: missing"):
        load_library(tmp_path)
    for name in ("actions", "action_graph"):
        (tmp_path / f"{name}.parquet").write_bytes((curated / f"{name}.parquet").read_bytes())
    pd.read_parquet(curated / "offense_defense.parquet").drop(columns=["success_rate"]).to_parquet(
        tmp_path / "offense_defense.parquet")
    with pytest.raises(ValueError, match="offense_defense.parquet: missing column.*success_rate"):
        load_library(tmp_path)
    with pytest.raises(LibraryError, match="empty"):
        build_library(pd.read_parquet(curated / "actions.parquet").iloc[:0], pd.DataFrame())


def _graph_without(curated, fighter, label):
    """The action graph with every edge into ``label`` of ``fighter`` removed."""
    g = pd.read_parquet(curated / "action_graph.parquet")
    return g[~((g["fighter"] == fighter) & (g["to_label"] == label))]


def test_unreachable_labels_are_dropped_and_listed(curated):
    actions = pd.read_parquet(curated / "actions.parquet")
    table = pd.read_parquet(curated / "offense_defense.parquet")
    full = build_library(actions, table, pd.read_parquet(curated / "action_graph.parquet"))
    assert full.dropped["A"] == () and "jab" in full.playable("A")
    assert all(b in full.successors["A"] for a in full.successors["A"]
               for b in full.successors["A"][a])
    cut = build_library(actions, table, _graph_without(curated, "A", "jab"))
    assert cut.dropped["A"] == ("jab",)
    assert "jab" not in cut.playable("A") and "jab" in cut.playable("B")
    assert not any("jab" in nxt for nxt in cut.successors["A"].values())
    # Natural successors cost no bridging time; a bridge is never negative.
    assert min(c for nxt in full.successors["A"].values() for c in nxt.values()) == 0.0


def test_no_way_back_to_guard_is_a_clear_error(curated):
    actions = pd.read_parquet(curated / "actions.parquet")
    table = pd.read_parquet(curated / "offense_defense.parquet")
    with pytest.raises(LibraryError, match="fighter B: the action graph leaves no playable set "
                                           "with 'guard'"):
        build_library(actions, table, _graph_without(curated, "B", "guard"))
