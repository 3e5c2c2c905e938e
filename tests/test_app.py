"""The annotation app through Streamlit's AppTest: every view and every edit flow."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml
from conftest import build_small_data
from streamlit import config
from streamlit.testing.v1 import AppTest

from annotate_app.access import Users
from pipeline.label_store import Edit, LabelStore

ROOT = Path(__file__).resolve().parents[1]
APP = str(ROOT / "annotate_app" / "app.py")
PARAMS = yaml.safe_load((ROOT / "params.yaml").read_text())


@pytest.fixture(scope="module")
def data_root(tmp_path_factory):
    return build_small_data(tmp_path_factory.mktemp("appdata"), takes=2, seconds=20)


def _serve_on(address: str | None) -> None:
    """What `--server.address` would say (AppTest runs no server of its own)."""
    config.set_option("server.address", address)


@pytest.fixture()
def fresh(data_root, tmp_path, monkeypatch):
    """A copy of the data with an empty store, and the app pointed at it, served locally."""
    d = tmp_path / "data"
    shutil.copytree(data_root, d)
    monkeypatch.setenv("RINGSIDE_DATA", str(d))
    monkeypatch.delenv("RINGSIDE_APP_USERS", raising=False)
    monkeypatch.chdir(ROOT)
    _serve_on("127.0.0.1")
    yield d
    _serve_on(None)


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


def _segments(d: Path, take: str = "synth_000", fighter: str = "A") -> pd.DataFrame:
    """The pipeline's segments of one fighter, in time order (the app's numbering before any
    edit), read from the curated table itself."""
    a = pd.read_parquet(d / "curated" / "actions.parquet")
    return a[(a["take_id"] == take) & (a["fighter"] == fighter)].sort_values(
        "start_t", ignore_index=True)


def _events(d: Path) -> pd.DataFrame:
    return LabelStore(d / "labels" / "labels.sqlite").events()


def _controls(at: AppTest) -> tuple[int, str, float, int]:
    return (int(at.number_input(key="segment").value), at.selectbox(key="label_choice").value,
            float(at.number_input(key="new_start").value), int(at.slider(key="frame").value))


def test_edit_controls_follow_the_selection(fresh):
    """Every route to another segment resets the label, the new start and the frame to it."""
    segs = _segments(fresh)
    at = _annotate(_app())
    at.number_input(key="segment").set_value(3).run()
    k, label, start, _ = _controls(at)
    assert (k, label) == (3, segs.loc[3, "label"])
    assert start == pytest.approx(segs.loc[3, "start_t"], abs=1e-3)
    at.button(key="next_seg").click().run()  # j
    k, label, start, frame = _controls(at)
    assert (k, label) == (4, segs.loc[4, "label"])
    assert start == pytest.approx(segs.loc[4, "start_t"], abs=1e-3)
    assert frame == round(segs.loc[4, "start_t"] * 60)
    at.button(key="prev_seg").click().run()
    at.button(key="prev_seg").click().run()  # k, k
    assert _controls(at)[:2] == (2, segs.loc[2, "label"])
    at.radio(key="fighter").set_value("B").run()
    b = _segments(fresh, fighter="B")
    k = _controls(at)[0]
    assert b.loc[k, "start_t"] <= segs.loc[2, "start_t"] < b.loc[k, "end_t"]  # same moment
    assert _controls(at)[1] == b.loc[k, "label"]
    at.selectbox(key="take").set_value("synth_001").run()
    other = _segments(fresh, "synth_001", "B")
    k, label, start, _ = _controls(at)
    assert label == other.loc[k, "label"]
    assert start == pytest.approx(other.loc[k, "start_t"], abs=1e-3)
    assert not at.exception


def test_relabel_untouched_saves_nothing_and_relabel_hits_the_selected_range(fresh):
    segs = _segments(fresh)
    at = _annotate(_app())
    at.number_input(key="segment").set_value(5).run()
    at.button(key="next_seg").click().run()  # now 6
    at.button(key="relabel").click().run()  # the box offers segment 6's own label
    assert _events(fresh).empty
    new = next(n for n in ("jab", "guard", "cross") if n != segs.loc[6, "label"])
    at.selectbox(key="label_choice").set_value(new).run()
    at.button(key="relabel").click().run()
    cur = _human(fresh)
    assert cur[["fighter", "label", "annotator"]].values.tolist() == [["A", new, "ann"]]
    assert cur["start_t"].iloc[0] == pytest.approx(segs.loc[6, "start_t"])
    assert cur["end_t"].iloc[0] == pytest.approx(segs.loc[6, "end_t"])
    assert at.selectbox(key="label_choice").value == new  # the segment now says so


def test_relabel_is_saved_with_the_annotator(fresh):
    at = _annotate(_app())
    at.number_input(key="segment").set_value(3).run()
    at.text_input(key="label_new").input("my new label").run()
    at.button(key="relabel").click().run()
    assert not at.exception
    cur = _human(fresh)
    assert cur["label"].tolist() == ["my new label"] and cur["annotator"].tolist() == ["ann"]
    assert at.text_input(key="label_new").value == ""  # the box is cleared for the next one


def test_move_start_starts_from_the_current_start(fresh):
    segs = _segments(fresh)
    at = _annotate(_app())
    at.number_input(key="segment").set_value(8).run()
    at.button(key="next_seg").click().run()
    at.button(key="next_seg").click().run()  # 10
    assert at.number_input(key="new_start").value == pytest.approx(segs.loc[10, "start_t"],
                                                                     abs=1e-3)
    new_t = round(float(segs.loc[10, "start_t"]) + 0.05, 3)
    at.number_input(key="new_start").set_value(new_t).run()
    at.button(key="move").click().run()
    assert not at.error, [e.value for e in at.error]
    cur = _human(fresh).sort_values("start_t")
    assert cur["start_t"].tolist() == pytest.approx([segs.loc[9, "start_t"], new_t])
    assert cur["end_t"].tolist() == pytest.approx([new_t, segs.loc[10, "end_t"]])
    assert cur["label"].tolist() == [segs.loc[9, "label"], segs.loc[10, "label"]]


def test_split_merge_verify_undo_redo_act_on_the_selected_segment(fresh):
    segs = _segments(fresh)
    at = _annotate(_app())
    at.number_input(key="segment").set_value(1).run()
    at.button(key="next_seg").click().run()  # 2
    mid = int((segs.loc[2, "start_t"] + segs.loc[2, "end_t"]) / 2 * 60)
    at.slider(key="frame").set_value(mid).run()
    at.button(key="split").click().run()
    cur = _human(fresh).sort_values("start_t")
    assert cur["start_t"].tolist() == pytest.approx([segs.loc[2, "start_t"], mid / 60])
    assert cur["end_t"].tolist() == pytest.approx([mid / 60, segs.loc[2, "end_t"]])
    at.button(key="undo_btn").click().run()
    assert _human(fresh).empty
    at.button(key="redo_btn").click().run()
    assert len(_human(fresh)) == 2
    at.number_input(key="segment").set_value(7).run()  # 6 and 7 after the split
    at.button(key="prev_seg").click().run()  # 6: the pipeline's segment 5
    at.button(key="merge").click().run()  # with the next: pipeline segments 5 and 6
    merged = _human(fresh).sort_values("start_t").iloc[-1]
    assert (merged["start_t"], merged["end_t"]) == pytest.approx(
        (segs.loc[5, "start_t"], segs.loc[6, "end_t"]))
    assert merged["label"] == segs.loc[5, "label"]
    at.button(key="next_seg").click().run()  # the pipeline's segment 7
    at.button(key="verify").click().run()
    ver = _human(fresh).sort_values("start_t").iloc[-1]
    assert ver["verified"] and ver["start_t"] == pytest.approx(segs.loc[7, "start_t"])
    assert not at.exception


def test_accept_a_cluster_label(fresh):
    segs = _segments(fresh)
    at = _annotate(_app())
    at.number_input(key="segment").set_value(0).run()
    at.button(key="next_seg").click().run()  # 1
    cluster = int(segs.loc[1, "cluster_id"])
    label = at.button(key="accept_cluster").proto.label
    assert f"'{segs.loc[1, 'label']}' for all of cluster {cluster} " in label
    at.selectbox(key="label_choice").set_value("guard").run()
    at.button(key="accept_cluster").click().run()
    actions = pd.read_parquet(fresh / "curated" / "actions.parquet")
    n = ((actions["cluster_id"] == cluster) & (actions["take_id"] == "synth_000")).sum()
    assert (_human(fresh)["label"] == "guard").sum() == n == len(_human(fresh))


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
    assert {"attack", "answer", "share", "avoided", "delay median"} <= set(all_rows.columns)
    responses = pd.read_parquet(fresh / "curated" / "responses.parquet")
    nobody = at.dataframe[1].value
    assert all_rows["times"].sum() + nobody["times"].sum() == len(responses)  # every attack
    assert not all_rows.isna().any().any()  # no empty cells
    assert all_rows["times"].sum() == responses["defense_label"].notna().sum()
    assert len(at.get("plotly_chart")) == 3  # by attack, hit/avoided by defense, unanswered
    at.selectbox(key="timing_fighter").set_value("A").run()
    only_a = at.dataframe[0].value["times"].sum() + at.dataframe[1].value["times"].sum()
    assert only_a == (responses["defender"] == "A").sum()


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


def test_rebuild_outside_a_dvc_project_says_so(fresh):
    at = _app()
    at.switch_page("views/rebuild.py").run()
    assert any("not inside a DVC project" in i.value for i in at.info)


TOY_PIPELINE = """stages:
  interactions:
    cmd: python -c "open('a.txt', 'w').write(open('labels.txt').read())"
    deps: [labels.txt]
    outs: [a.txt]
  graph:
    cmd: python -c "open('b.txt', 'w').write(open('a.txt').read())"
    deps: [a.txt]
    outs: [b.txt]
  metrics:
    cmd: python -c "open('m.txt', 'w').write(open('a.txt').read())"
    deps: [a.txt]
    outs: [m.txt]
  experiments:
    cmd: python -c "open('e.txt', 'w').write(open('b.txt').read())"
    deps: [b.txt]
    outs: [e.txt]
"""


def _rebuild_and_wait(at: AppTest) -> AppTest:
    at.button(key="rebuild_btn").click().run()
    assert not at.error, [e.value for e in at.error]
    proc = at.session_state["rebuild"]
    assert proc is not None
    proc.wait(120)
    return at.run()


def test_rebuild_runs_the_tables_by_default_and_reports_its_plan(tmp_path, monkeypatch):
    project = tmp_path / "project"
    project.mkdir()
    subprocess.run([str(Path(sys.executable).parent / "dvc"), "init", "--no-scm", "-q"],
                   cwd=project, check=True)
    (project / "dvc.yaml").write_text(TOY_PIPELINE)
    (project / "labels.txt").write_text("before")
    subprocess.run([str(Path(sys.executable).parent / "dvc"), "repro", "-q"], cwd=project,
                   check=True, env={"PATH": f"{Path(sys.executable).parent}:/usr/bin:/bin"})
    (project / "labels.txt").write_text("after an edit")
    monkeypatch.setenv("RINGSIDE_DATA", str(project / "data"))
    monkeypatch.chdir(ROOT)
    _serve_on("127.0.0.1")
    at = _app()
    at.switch_page("views/rebuild.py").run()
    assert any(str(project) in c.value for c in at.caption)
    at = _rebuild_and_wait(at)
    assert at.session_state["rebuild_plan"] == ["interactions", "graph", "metrics"]
    assert any(p.proto.text.startswith("3 of 3 stages done") for p in at.get("progress"))
    assert not at.button(key="rebuild_btn").proto.disabled  # usable again
    assert [(project / f).read_text() for f in ("a.txt", "b.txt", "m.txt", "e.txt")] == [
        "after an edit"] * 3 + ["before"]  # the experiments are not rebuilt
    log = project / ".dvc" / "tmp" / "ringside-rebuild.log"
    assert "Running stage 'graph'" in log.read_text()
    assert all("git add" not in c.value for c in at.code)
    at.checkbox(key="rebuild_all").check().run()
    at = _rebuild_and_wait(at)
    assert at.session_state["rebuild_plan"] == ["experiments"]  # the rest is up to date
    assert (project / "e.txt").read_text() == "after an edit"
    _serve_on(None)


def test_the_name_survives_a_reload_and_a_deep_link_opens_its_view(fresh):
    at = AppTest.from_file(APP, default_timeout=60)
    at.query_params["annotator"] = "Bob"
    at.query_params["take"] = "synth_001"
    at.switch_page("views/annotate.py").run()  # as the URL /annotate?... does
    assert not at.exception
    assert at.session_state["annotator"] == "Bob"
    assert at.selectbox(key="take").value == "synth_001"


def test_an_empty_name_is_refused_with_a_reason(fresh):
    at = AppTest.from_file(APP, default_timeout=60).run()
    at.text_input(key="name_input").input("   ").run()
    at.button(key="start").click().run()
    assert any("Enter your name" in e.value for e in at.error)
    assert "annotator" not in at.session_state


def test_takes_counts_current_labels_and_seeds(fresh):
    store = LabelStore(fresh / "labels" / "labels.sqlite")
    r = store.save([Edit("synth_000", "A", 1.0, 1.5, "label", "jab"),
                    Edit("synth_000", "A", 2.0, 2.5, "label", "cross")], annotator="ann",
                   base_revision=0)
    store.save([Edit("synth_000", "A", 2.0, 2.5, "undo", str(r.revision))], annotator="ann",
               base_revision=r.revision)
    table = _app().dataframe[0].value.set_index("take")
    assert table.loc["synth_000", "human_labels"] == 1  # the undone one does not count
    seeds = pd.read_parquet(fresh / "labels" / "seed_labels.parquet")
    assert table.loc["synth_000", "seed_labels"] == (seeds["take_id"] == "synth_000").sum() > 0
    at = _annotate(_app())
    rows = at.dataframe[1].value
    assert "seed" in set(rows["label_source"]) or (seeds["take_id"] == "synth_000").sum() == 0


def test_agreement_applies_undo(fresh):
    store = LabelStore(fresh / "labels" / "labels.sqlite")
    store.save([Edit("synth_000", "A", 0.0, 1.0, "label", "guard")], annotator="ann",
               base_revision=0)
    r = store.save([Edit("synth_000", "A", 0.0, 1.0, "label", "jab")], annotator="bob",
                   base_revision=1)
    at = _app()
    at.switch_page("views/agreement.py").run()
    assert at.dataframe[0].value.iloc[0]["kappa"] <= 0.0  # they disagree
    store.save([Edit("synth_000", "A", 0.0, 1.0, "undo", str(r.revision))], annotator="bob",
               base_revision=r.revision)
    at.run()
    assert any("No take has been labelled by two annotators" in i.value for i in at.info)


def _users(tmp_path: Path, monkeypatch) -> Path:
    path = tmp_path / "users"
    Users(path, create=True).add("carol", "correct horse")
    monkeypatch.setenv("RINGSIDE_APP_USERS", str(path))
    return path


def test_exposed_without_a_login_refuses(fresh):
    _serve_on("0.0.0.0")
    at = AppTest.from_file(APP, default_timeout=60).run()
    assert any("refusing to serve" in e.value for e in at.error)
    assert not at.text_input  # no name box, no page


def test_exposed_asks_a_password_and_records_the_logged_in_name(fresh, tmp_path, monkeypatch):
    _users(tmp_path, monkeypatch)
    _serve_on("0.0.0.0")
    at = AppTest.from_file(APP, default_timeout=60)
    at.query_params["annotator"] = "mallory"  # a name in the URL is no login
    at.run()
    assert "annotator" not in at.session_state
    at.text_input(key="login_name").input("carol")
    at.text_input(key="login_password").input("wrong password")
    at.button[0].click().run()
    assert any("Wrong user name or password" in e.value for e in at.error)
    at.text_input(key="login_password").input("correct horse")
    at.button[0].click().run()
    assert at.session_state["annotator"] == "carol"
    assert any("served to the network" in w.value for w in at.warning)
    at.switch_page("views/annotate.py").run()
    at.text_input(key="label_new").input("from carol").run()
    at.button(key="relabel").click().run()
    assert _human(fresh)["annotator"].tolist() == ["carol"]


def test_the_store_is_its_owners_alone(fresh):
    path = fresh / "labels" / "new.sqlite"
    LabelStore(path)
    assert path.stat().st_mode & 0o777 == 0o600
    path.chmod(0o666)
    assert LabelStore(path).writable_by_others() == [str(path)]


def test_a_store_others_can_write_is_reported_at_start_up(fresh):
    store = fresh / "labels" / "labels.sqlite"
    LabelStore(store)
    store.chmod(0o664)
    at = _app()
    assert any("can be written by other users" in e.value for e in at.sidebar.error)


def test_a_suggested_label_is_shown_as_one_and_verify_makes_it_a_label(fresh):
    path = fresh / "curated" / "actions.parquet"
    acts = pd.read_parquet(path)
    segs = _segments(fresh)
    row = (acts["take_id"] == "synth_000") & (acts["fighter"] == "A") & (
        acts["start_t"] == segs.loc[3, "start_t"])
    acts.loc[row, ["label", "category", "label_source", "confidence"]] = [
        "jab", "attack", "suggested", 0.42]
    acts.to_parquet(path)
    from annotate_app import data as d

    assert d.shown_labels(pd.Series(["jab", "guard"]), pd.Series(["suggested", "human"])) == [
        "jab?", "guard"]
    at = _annotate(_app())
    at.number_input(key="segment").set_value(3).run()
    assert any("Suggested" in c.value for c in at.caption)
    assert any("suggested" in m.value for m in at.markdown)
    review = at.dataframe(key="review").value
    assert "label_source" in review.columns
    # Review next: one segment of each cluster before a second of any (pipeline.labels).
    mine = acts[(acts["take_id"] == "synth_000") & (acts["fighter"] == "A")]
    cluster = dict(zip(mine["start_t"].round(3), mine["cluster_id"], strict=True))
    shown = [cluster[round(t, 3)] for t in review["start_t"]]
    todo = mine[~mine["label_source"].isin(["human", "seed"])]
    distinct = min(len(shown), todo["cluster_id"].nunique())
    assert len(set(shown[:distinct])) == distinct, shown
    assert not _human(fresh).query("label == 'jab'").size
    at.button(key="verify").click().run()
    saved = _human(fresh)
    assert ((saved["label"] == "jab") & (saved["start_t"].round(3) == round(
        segs.loc[3, "start_t"], 3))).any()
    assert not at.exception
