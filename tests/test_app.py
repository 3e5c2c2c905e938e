"""The annotation app through Streamlit's AppTest: every view and every edit flow."""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd
import pytest
import yaml
from conftest import build_small_data
from streamlit.testing.v1 import AppTest

from pipeline.label_store import Edit, LabelStore

ROOT = Path(__file__).resolve().parents[1]
APP = str(ROOT / "annotate_app" / "app.py")
PARAMS = yaml.safe_load((ROOT / "params.yaml").read_text())


@pytest.fixture(scope="module")
def data_root(tmp_path_factory):
    return build_small_data(tmp_path_factory.mktemp("appdata"), takes=2, seconds=20)


@pytest.fixture()
def fresh(data_root, tmp_path, monkeypatch):
    """A copy of the data with an empty store, and the app pointed at it."""
    d = tmp_path / "data"
    shutil.copytree(data_root, d)
    monkeypatch.setenv("RINGSIDE_DATA", str(d))
    monkeypatch.chdir(ROOT)
    return d


def _app(name: str = "ann") -> AppTest:
    at = AppTest.from_file(APP, default_timeout=60)
    at.session_state["annotator"] = name
    return at.run()


def test_name_is_asked_once(fresh):
    at = AppTest.from_file(APP, default_timeout=60).run()
    assert at.text_input(key="name_input") is not None
    at.text_input(key="name_input").input("  Ann   Lee ").run()
    at.button(key="start").click().run()
    assert at.session_state["annotator"] == "Ann Lee"
    assert not at.exception


def test_takes_view(fresh):
    at = _app()
    assert not at.exception
    table = at.dataframe[0].value
    assert list(table["take"]) == ["synth_000", "synth_001"]
    assert (table["actions"] > 10).all() and (~table["stale"]).all()
    assert (table["verified_share"] == 0).all()
    store = LabelStore(fresh / "labels" / "labels.sqlite")
    store.save([Edit("synth_001", "B", 1.0, 1.5, "label", "jab"),
                Edit("synth_001", "B", 1.0, 1.5, "verify")], annotator="bob", base_revision=0)
    store.save([Edit("synth_001", "B", 1.0, 1.5, "verify")], annotator="bob", base_revision=2)
    table = at.run().dataframe[0].value.set_index("take")
    n = table.loc["synth_001", "actions"]
    assert table.loc["synth_001", "verified_share"] == round(1 / n, 3)  # one range, verified twice
    assert table.loc["synth_001", "last_annotator"] == "bob" and table.loc["synth_001", "stale"]


def _annotate(at: AppTest) -> AppTest:
    at.switch_page("views/annotate.py").run()
    assert not at.exception, at.exception
    return at


def _human(d: Path) -> pd.DataFrame:
    return LabelStore(d / "labels" / "labels.sqlite").current_labels()


def test_relabel_is_saved_with_the_annotator(fresh):
    at = _annotate(_app())
    at.number_input(key="segment").set_value(3).run()
    at.text_input(key="label_new").input("my new label").run()
    at.button(key="relabel").click().run()
    assert not at.exception
    cur = _human(fresh)
    assert cur["label"].tolist() == ["my new label"] and cur["annotator"].tolist() == ["ann"]
    seg = at.dataframe[1].value.iloc[3]
    assert seg["label"] == "my new label" and seg["label_source"] == "human"


def test_split_merge_move_verify_undo_redo(fresh):
    at = _annotate(_app())
    at.number_input(key="segment").set_value(2).run()
    seg = at.dataframe[1].value.iloc[2]
    n_before = len(at.dataframe[1].value)
    fps = 60
    mid = int((seg["start_t"] + seg["end_t"]) / 2 * fps)
    at.slider(key="frame").set_value(mid).run()
    at.button(key="split").click().run()
    assert len(at.dataframe[1].value) == n_before + 1
    at.button(key="undo_btn").click().run()
    assert len(at.dataframe[1].value) == n_before
    at.button(key="redo_btn").click().run()
    assert len(at.dataframe[1].value) == n_before + 1
    at.number_input(key="segment").set_value(2).run()
    at.button(key="merge").click().run()
    assert len(at.dataframe[1].value) == n_before
    at.number_input(key="segment").set_value(4).run()
    start = at.dataframe[1].value.iloc[4]["start_t"]
    at.number_input(key="new_start").set_value(float(start) + 0.05).run()
    at.button(key="move").click().run()
    assert at.dataframe[1].value.iloc[4]["start_t"] == pytest.approx(start + 0.05)
    at.button(key="verify").click().run()
    assert at.dataframe[1].value.iloc[4]["verified"]
    assert not at.exception


def test_accept_a_cluster_label(fresh):
    at = _annotate(_app())
    at.number_input(key="segment").set_value(1).run()
    cluster = int(at.dataframe[1].value.iloc[1]["cluster_id"])
    at.selectbox(key="label_choice").set_value("guard").run()
    at.button(key="accept_cluster").click().run()
    actions = pd.read_parquet(fresh / "curated" / "actions.parquet")
    n = ((actions["cluster_id"] == cluster) & (actions["take_id"] == "synth_000")).sum()
    assert (_human(fresh)["label"] == "guard").sum() == n


def test_conflict_between_two_sessions_keeps_both(fresh):
    ann = _annotate(_app("ann"))
    bob = _annotate(_app("bob"))
    ann.number_input(key="segment").set_value(1).run()
    ann.text_input(key="label_new").input("from ann").run()
    ann.button(key="relabel").click().run()
    bob.number_input(key="segment").set_value(5).run()
    bob.text_input(key="label_new").input("from bob").run()
    bob.button(key="relabel").click().run()
    assert any("both edits are kept" in w.value for w in bob.warning)
    assert sorted(_human(fresh)["label"]) == ["from ann", "from bob"]


def test_unknown_take_in_the_url_is_refused(fresh):
    at = _app()
    at.query_params["take"] = "../../etc/passwd"
    at.switch_page("views/annotate.py").run()
    assert any("unknown take" in e.value for e in at.error)
    assert at.selectbox(key="take").value == "synth_000"


def test_timing_view_filters_and_downloads(fresh):
    at = _app()
    at.switch_page("views/timing.py").run()
    assert not at.exception
    all_rows = at.dataframe[0].value
    assert set(all_rows.columns) >= {"attack_label", "defense_label", "share", "success_rate"}
    at.selectbox(key="timing_fighter").set_value("A").run()
    only_a = at.dataframe[0].value
    assert only_a["count"].sum() <= all_rows["count"].sum()


def test_agreement_view(fresh):
    store = LabelStore(fresh / "labels" / "labels.sqlite")
    store.save([Edit("synth_000", "A", 0.0, 1.0, "label", "guard"),
                Edit("synth_000", "A", 1.0, 1.5, "label", "jab")], annotator="ann", base_revision=0)
    store.save([Edit("synth_000", "A", 0.0, 1.05, "label", "guard"),
                Edit("synth_000", "A", 1.05, 1.5, "label", "jab")], annotator="bob", base_revision=2)
    at = _app()
    at.switch_page("views/agreement.py").run()
    assert not at.exception
    row = at.dataframe[0].value.iloc[0]
    assert row["annotators"] == "ann / bob"
    assert 0.5 < row["kappa"] < 1.0 and row["boundary_f1"] == 1.0
    assert at.metric[1].value == "1.000"  # overall boundary F1


def test_rebuild_view_renders(fresh):
    at = _app()
    at.switch_page("views/rebuild.py").run()
    assert not at.exception
    assert at.button(key="rebuild_btn") is not None
