"""One take: both fighters' timelines, a 3-D view, the review list, the segment table, and the
edits (relabel, move a boundary, split, merge, verify, accept a cluster, undo, redo).

The selection (take, fighter, segment) is the centre. It changes only through callbacks
(keys, buttons, the number box, a timeline click, a review or table row), and whenever it
changes every edit control is reset to the selected segment's values before any widget is
drawn: Streamlit widgets with fixed keys otherwise keep the values of the first segment shown.
"""

from __future__ import annotations

import json
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd
import streamlit as st

from annotate_app import data as d
from annotate_app.figure import prebuilt
from pipeline.label_store import Edit
from pipeline.labels import review_next
from pipeline.skeleton import CANONICAL_JOINTS
from pipeline.stick_figure import CANONICAL_BONE_INDEX, bar_text, pose_figure

WINDOW_S = 5.0  # the timeline shows this much either side of the selected segment
PX_PER_S = 85.0  # about what 2 x WINDOW_S take on a 1400-px-wide page
state = st.session_state
root = d.DataRoot.from_env()
st.title("Annotate")
takes = root.takes()
if not takes:
    st.info("No takes yet: run `make run` first.")
    st.stop()


@st.cache_data(max_entries=4, show_spinner=False)
def _poses(path: str, mtime: float) -> tuple[dict[str, np.ndarray], float]:
    return d.poses(pd.read_parquet(path))


@st.cache_data(max_entries=2, show_spinner=False)
def _table(path: str, mtime: float) -> pd.DataFrame:
    return pd.read_parquet(path) if Path(path).exists() else pd.DataFrame()


def _mtime(path: Path) -> float:
    return path.stat().st_mtime if path.exists() else 0.0


# ---- the take: from the URL on arrival, then from the box
if "take" not in state:
    asked = st.query_params.get("take", state.get("_take", takes[0]))
    try:
        state["take"] = root.check_take(asked)
    except d.UnknownTake as exc:
        st.error(str(exc))
        state["take"] = takes[0]
if state["take"] not in takes:
    state["take"] = takes[0]
take = root.check_take(state["take"])
state["_take"] = take
st.query_params["take"] = take
store = root.store()
actions_path = root.curated / "actions.parquet"
actions = _table(str(actions_path), _mtime(actions_path))
seeds_path = root.labels_dir / "seed_labels.parquet"
seeds = _table(str(seeds_path), _mtime(seeds_path))
taxonomy = root.taxonomy()
frames_path = root.frames_dir / f"{take}.parquet"
positions, fps = _poses(str(frames_path), _mtime(frames_path))
n_frames = min(len(positions["A"]), len(positions["B"]))
rev_key = f"rev_{take}"
state.setdefault(rev_key, store.revision(take))
undo_stack = state.setdefault(f"undo_{take}", [])
redo_stack = state.setdefault(f"redo_{take}", [])
lines = {f: d.timeline(actions, store, take, f, taxonomy, seeds) for f in ("A", "B")}


# ---- the selection and the callbacks that change it
def _select(fighter: str, segment: int) -> None:
    state["fighter"] = fighter
    state["segment"] = int(segment)


def _step(delta: int) -> None:
    tl = lines[state.get("fighter", "A")]
    _select(state.get("fighter", "A"), int(np.clip(int(state.get("segment", 0)) + delta, 0,
                                                   len(tl) - 1)))


def _on_take() -> None:
    state.pop("segment", None)  # the new take's first proposal to review
    state.pop("_synced", None)


def _on_fighter() -> None:
    """Keep the time: the other fighter's segment under the current frame."""
    tl = lines[state["fighter"]]
    t = int(state.get("frame", 0)) / fps
    under = np.flatnonzero((tl["start_t"] <= t) & (t < tl["end_t"]).to_numpy())
    state["segment"] = int(under[0]) if len(under) else 0


def _on_timeline_click() -> None:
    points = (state.get("timeline") or {}).get("selection", {}).get("points", [])
    custom = [p.get("customdata") for p in points if p.get("customdata")]
    # A chart may report its last click again when redrawn: act on new clicks only (a click
    # that clears the selection forgets the last one, so the same bar can be picked again).
    if not custom:
        state["_last_click"] = None
    elif custom[0] != state.get("_last_click"):
        state["_last_click"] = custom[0]
        _select(str(custom[0][1]), int(custom[0][0]))


def _on_row(key: str, segments: list[int]) -> None:
    rows = (state.get(key) or {}).get("selection", {}).get("rows", [])
    if rows and rows[0] < len(segments):
        _select(state.get("fighter", "A"), segments[rows[0]])


state.setdefault("fighter", "A")
fighter = state["fighter"]
tl = lines[fighter]
review = review_next(tl).head(8)
if "segment" not in state:
    state["segment"] = state.get("_segment", int(review["segment"].iloc[0]) if len(review)
                                 else 0)
state["segment"] = int(np.clip(int(state["segment"]), 0, len(tl) - 1))
k = int(state["segment"])
state["_segment"] = k
seg = tl.iloc[k]
start_frame = int(np.clip(round(float(seg["start_t"]) * fps), 0, n_frames - 1))
end_frame = int(np.clip(round(float(seg["end_t"]) * fps), start_frame + 1, n_frames))
names = sorted(set(taxonomy) | set(lines["A"]["label"]) | set(lines["B"]["label"]))

# Reset every edit control to the selected segment (before any widget is drawn).
identity = (take, fighter, k, float(seg["start_t"]), float(seg["end_t"]), str(seg["label"]))
if state.get("_synced") != identity:
    selection_moved = state.get("_synced", (None,) * 3)[:3] != identity[:3]
    state["label_choice"] = str(seg["label"])
    state["label_new"] = ""
    state["new_start"] = round(float(seg["start_t"]), 3)
    if selection_moved or "frame" not in state:
        state["frame"] = start_frame
    state["_synced"] = identity
state["frame"] = int(np.clip(int(state.get("frame", start_frame)), 0, n_frames - 1))
frame = int(state["frame"])


def save(edits: list[Edit], *, record: bool = True) -> None:
    result = store.save(edits, annotator=state["annotator"], base_revision=state[rev_key],
                        take_seconds=n_frames / fps)  # ranges past the take are refused
    first = result.revision - len(edits) + 1
    if result.conflict:
        others = store.events(take)
        others = others[others["event_id"].isin(result.others)]
        state["conflict"] = (
            f"Someone else saved on this take since you loaded it ({len(others)} edit(s) by "
            f"{', '.join(sorted(set(others['annotator'])))}); both edits are kept.")
    state[rev_key] = result.revision
    if record:
        undo_stack.append((edits, list(range(first, result.revision + 1))))
        redo_stack.clear()


if msg := state.pop("conflict", None):
    st.warning(msg)
if msg := state.pop("notice", None):
    st.info(msg)


# ---- timelines: +-5 s around the selection (drag to pan over the whole take)
def timeline_window() -> tuple[float, float]:
    """The 2 x WINDOW_S seconds shown, centred on the selected segment where the take allows."""
    t_end = float(max(lines["A"]["end_t"].max(), lines["B"]["end_t"].max()))
    centre = (float(seg["start_t"]) + float(seg["end_t"])) / 2
    lo = float(np.clip(centre - WINDOW_S, 0, max(t_end - 2 * WINDOW_S, 0)))
    return lo, min(lo + 2 * WINDOW_S, t_end)


MARGIN = {"l": 40, "r": 10}  # the timeline and the playhead strip line up on the time axis


def timeline_figure() -> dict:
    traces = []
    for row, f in ((1, "A"), (0, "B")):
        g = lines[f]
        for cat, part in g.groupby("category", sort=True):
            traces.append({
                "type": "bar", "orientation": "h", "y": [row] * len(part),
                "x": (part["end_t"] - part["start_t"]).round(3).tolist(),
                "base": part["start_t"].round(3).tolist(), "width": 0.8,
                "marker": {"color": d.CATEGORY_COLOURS.get(cat, "#777"),
                           "line": {"color": "white", "width": 1}},
                "name": cat, "legendgroup": cat, "showlegend": row == 1,
                "text": bar_text(d.shown_labels(part["label"], part["label_source"]),
                                 part["end_t"] - part["start_t"], PX_PER_S),
                "hovertext": [f"{lab} ({src})" for lab, src in
                              zip(part["label"], part["label_source"], strict=True)],
                "textposition": "inside",
                "insidetextanchor": "middle", "textangle": 0,
                "textfont": {"size": 11, "color": "white"},
                "customdata": [[int(s), f] for s in part["segment"]],
                "hovertemplate": "%{hovertext}<br>%{base:.2f} s, %{x:.2f} s long<extra></extra>",
                "selected": {"marker": {"opacity": 1}}, "unselected": {"marker": {"opacity": 1}},
            })
    row = 1 if fighter == "A" else 0
    lo, hi = timeline_window()
    shapes = [
        {"type": "rect", "x0": float(seg["start_t"]), "x1": float(seg["end_t"]),
         "y0": row - 0.48, "y1": row + 0.48, "line": {"color": "#111", "width": 3},
         "fillcolor": "rgba(255, 235, 59, 0.35)", "layer": "above"}]
    return {"data": traces, "layout": {
        "barmode": "overlay", "height": 230, "margin": {**MARGIN, "t": 30, "b": 10},
        "shapes": shapes, "dragmode": "pan",
        "uirevision": f"{take}/{fighter}/{k}", "clickmode": "event+select",
        "legend": {"orientation": "h", "x": 0, "y": 1.02, "yanchor": "bottom"},
        "yaxis": {"tickvals": [0, 1], "ticktext": ["B", "A"], "range": [-0.5, 1.5],
                  "fixedrange": True, "automargin": False},
        "xaxis": {"range": [lo, hi], "minallowed": 0, "automargin": False,
                  "maxallowed": float(lines["A"]["end_t"].max())}}}


def playhead_figure(frame: int) -> dict:
    """A thin strip under the timeline: the selected segment's span and the current frame."""
    lo, hi = timeline_window()
    t = frame / fps
    return {"data": [{"type": "scatter", "x": [t], "y": [0.5], "mode": "markers+text",
                      "text": [f"{t:.2f} s"], "textposition": "middle right",
                      "marker": {"symbol": "triangle-down", "size": 12, "color": "black"},
                      "hoverinfo": "skip", "showlegend": False}],
            "layout": {"height": 48, "margin": {**MARGIN, "t": 0, "b": 20},
                       "xaxis": {"range": [lo, hi], "fixedrange": True, "automargin": False,
                                 "title": {"text": "time (s)", "standoff": 2}},
                       "yaxis": {"range": [0, 1], "visible": False, "fixedrange": True},
                       "shapes": [
                           {"type": "rect", "x0": float(seg["start_t"]), "y0": 0, "y1": 1,
                            "x1": float(seg["end_t"]), "fillcolor": "rgba(255, 235, 59, 0.6)",
                            "line": {"width": 0}, "layer": "below"},
                           {"type": "line", "x0": t, "x1": t, "y0": 0, "y1": 1,
                            "line": {"color": "black", "width": 2}}]}}


# A click on the timeline reruns the whole page (the edit controls follow the selection).
st.plotly_chart(prebuilt(timeline_figure()), key="timeline", selection_mode="points",
                on_select=_on_timeline_click, config={"displayModeBar": False})


@st.fragment
def viewer() -> None:
    """The playhead and the 3-D view: a frame step reruns only this."""
    frame = int(state["frame"])
    st.plotly_chart(prebuilt(playhead_figure(frame)), key="playhead",
                    config={"displayModeBar": False, "staticPlot": True})
    view, side = st.columns([3, 2])
    step = max(1, int(round(fps / 15)))  # the loop plays at about 15 frames per second
    figure = pose_figure(
        {f: positions[f] for f in ("A", "B")}, {f: CANONICAL_BONE_INDEX for f in ("A", "B")},
        {f: CANONICAL_JOINTS.index("head") for f in ("A", "B")}, current=frame,
        loop=range(start_frame, end_frame, step), fps=fps / step, uirevision=take)
    view.plotly_chart(prebuilt(figure), key="pose")
    side.slider("Frame", 0, n_frames - 1, key="frame",
                help=f"{fps:g} fps; selecting a segment moves here to its start")
    side.caption(f"Frame {frame} · {frame / fps:.2f} s · ▶ loops the selected segment "
                 f"({seg['start_t']:.2f}-{seg['end_t']:.2f} s); drag the view to turn the "
                 f"camera: it stays.")


viewer()
left, right = st.columns([1, 1])
with left:
    c_take, c_fighter = st.columns([2, 1])
    c_take.selectbox("Take", takes, key="take", on_change=_on_take)
    c_fighter.radio("Fighter", ["A", "B"], horizontal=True, key="fighter", on_change=_on_fighter)
    n1, n2, n3 = st.columns([1, 1, 2])
    n1.button("Previous (k)", key="prev_seg", on_click=_step, args=(-1,), width="stretch")
    n2.button("Next (j)", key="next_seg", on_click=_step, args=(1,), width="stretch")
    n3.number_input("Segment", 0, len(tl) - 1, key="segment", step=1)
    verified = " · verified" if seg["verified"] else ""
    by = f" by {seg['annotator']}" if isinstance(seg["annotator"], str) else ""
    st.markdown(f"**{seg['label']}** ({seg['category']}, {seg['label_source']}{by}, confidence "
                f"{seg['confidence']:.2f}{verified}) from **{seg['start_t']:.2f}** to "
                f"**{seg['end_t']:.2f} s**, cluster {int(seg['cluster_id'])}")
    if seg["label_source"] == "suggested":
        st.caption("Suggested (a classifier trained on the synthetic repertoire), not a label "
                   "yet: Verify confirms it, Relabel corrects it.")
    c1, c2 = st.columns(2)
    c1.selectbox("Label", names, key="label_choice")
    c2.text_input("or a new label", key="label_new")
    b = st.columns([1, 1, 1.2, 1.4])
    chosen = (state["label_new"] or "").strip() or state["label_choice"]
    try:
        if b[0].button("Relabel", key="relabel", width="stretch"):
            if chosen == seg["label"]:
                state["notice"] = (f"'{chosen}' is already this segment's label: nothing "
                                   f"saved (Verify confirms it as it stands).")
            else:
                save(d.relabel(seg, take, fighter, chosen))
            st.rerun()
        if b[1].button("Verify (a)", key="verify", width="stretch"):
            save(d.verify(seg, take, fighter))
            st.rerun()
        if b[2].button("Split at frame", key="split", width="stretch"):
            save(d.split(seg, take, fighter, frame / fps))
            st.rerun()
        if b[3].button("Merge with next", key="merge", width="stretch"):
            save(d.merge_next(tl, k, take, fighter))
            st.rerun()
        m1, m2 = st.columns(2)
        m1.number_input("New start (s)", step=round(1 / fps, 4), format="%.3f", key="new_start")
        if m2.button("Move start", key="move", width="stretch"):
            save(d.move_start(tl, k, float(state["new_start"]), take, fighter))
            st.rerun()
        if seg["cluster_id"] >= 0 and st.button(
                f"Accept '{chosen}' for all of cluster {int(seg['cluster_id'])} in this take",
                key="accept_cluster"):
            save(d.accept_cluster(actions, int(seg["cluster_id"]), chosen, take))
            st.rerun()
    except ValueError as exc:
        st.error(str(exc))
    u1, u2 = st.columns(2)
    if u1.button("Undo (u)", key="undo_btn", disabled=not undo_stack, width="stretch"):
        edits, ids = undo_stack.pop()
        save([Edit(e.take_id, e.fighter, e.start_t, e.end_t, "undo", str(i))
              for e, i in zip(edits, ids, strict=True)], record=False)
        redo_stack.append(edits)
        st.rerun()
    if u2.button("Redo", key="redo_btn", disabled=not redo_stack, width="stretch"):
        save(redo_stack.pop())
        st.rerun()

two_decimals = {c: st.column_config.NumberColumn(format="%.2f")
                for c in ("start_t", "end_t", "confidence")}
with right:
    st.caption("Review next: least confident proposals first (click a row)")
    st.dataframe(review[["segment", "start_t", "end_t", "label", "label_source", "confidence"]],
                 hide_index=True, key="review", selection_mode="single-row",
                 on_select=partial(_on_row, "review", review["segment"].tolist()),
                 column_config=two_decimals,
                 width="stretch")
with right:
    lo = max(0, k - 6)
    near = tl.iloc[lo:lo + 13][["segment", "start_t", "end_t", "label", "label_source",
                                "confidence", "verified"]]
    st.caption(f"Segments {lo}-{lo + len(near) - 1} of {len(tl)} (the selected one "
               f"highlighted; click a row)")
    styled = near.style.apply(lambda r: ["background-color: #fff3b0; font-weight: bold"
                                         if r["segment"] == k else "" for _ in r], axis=1)
    st.dataframe(styled, hide_index=True, key="segments", selection_mode="single-row",
                 on_select=partial(_on_row, "segments", near["segment"].tolist()),
                 column_config=two_decimals, width="stretch")

# Keyboard: j/k next/previous segment, a accept (verify), u undo. Streamlit has no key
# bindings, so a tiny script clicks the buttons (ignored while typing). It is moved into the
# page itself: Streamlit may replace this iframe on a rerun, and code left in a detached
# iframe stops answering. Keys pressed while the app is still answering the last one wait
# their turn: Streamlit merges two clicks of one button that arrive during a rerun into one.
# A rerun's start is caught by an observer, not by polling: a poll can miss a short rerun,
# and the 2-s wait for one it missed let a loaded server's slow-starting rerun swallow the
# next press. The wait is now a safety net only (a click that starts no rerun). A key is
# also held until the page has not changed for 300 ms after the run: a second j clicked the
# moment the first one's run ended came out as one step (its click carried the Segment box's
# old value), and 300 ms after the run's end alone still did once in four fresh-clone runs,
# where a busy browser was still drawing the run's result.
KEYS_JS = """
(() => {
  const names = {j: "Next (j)", k: "Previous (k)", a: "Verify (a)", u: "Undo (u)"};
  const queue = [];
  // After a click: wait for its rerun to start and to end, then for the page to settle, no
  // change to it for SETTLE_MS (a click sent while the run's result is still being drawn can
  // carry the widgets' values from before it, and Streamlit merges two clicks of one button
  // sent while one run is pending).
  let sentAt = 0, sawRun = true, idleSince = Date.now(), changedAt = Date.now();
  // A page that never stops changing (an animating figure) gets its key after CHANGING_MS.
  const SETTLE_MS = 300, CHANGING_MS = 3000, GIVE_UP_MS = 15000;
  new MutationObserver(() => { changedAt = Date.now(); }).observe(document.body, {
    subtree: true, childList: true, attributes: true, characterData: true});
  const app = () => document.querySelector('[data-testid="stApp"]');
  const running = () => {
    const a = app();
    return a && a.getAttribute("data-test-script-state") === "running";
  };
  let watched = null;
  const watch = () => {  // the app element can be replaced: observe the current one
    const a = app();
    if (!a || a === watched) return;
    watched = a;
    new MutationObserver((records) => {  // a run that began and ended between two looks too
      if (running()) { sawRun = true; idleSince = 0; }
      else if (records.some((r) => r.oldValue === "running")) {
        sawRun = true; idleSince = Date.now();
      }
    }).observe(a, {attributes: true, attributeOldValue: true,
                   attributeFilter: ["data-test-script-state"]});
  };
  const pump = () => {
    watch();
    if (running()) { sawRun = true; idleSince = 0; return; }
    const now = Date.now();
    if (!idleSince) idleSince = now;
    if (!queue.length || (!sawRun && now - sentAt < GIVE_UP_MS)) return;
    if (now - idleSince < SETTLE_MS) return;
    if (now - changedAt < SETTLE_MS && now - idleSince < CHANGING_MS) return;
    const button = [...document.querySelectorAll("button")].find(
      (b) => b.innerText.trim() === queue[0]);
    if (button && !button.disabled) {
      queue.shift(); button.click(); sentAt = now; sawRun = false;
    } else if (now - idleSince > GIVE_UP_MS) {
      queue.shift();  // no such button on this page: the key does nothing
    }
  };
  setInterval(pump, 40);
  document.addEventListener("keydown", (e) => {
    const tag = (e.target.tagName || "").toLowerCase();
    if (tag === "input" || tag === "textarea" || e.ctrlKey || e.metaKey || e.altKey) return;
    const name = names[e.key];
    if (!name) return;
    queue.push(name);
    e.preventDefault();
    pump();
  });
})();
"""
st.iframe(f"""<script>
const doc = window.parent.document;
if (!doc.getElementById("ringside-keys")) {{
  const script = doc.createElement("script");
  script.id = "ringside-keys";
  script.textContent = {json.dumps(KEYS_JS)};
  doc.head.appendChild(script);
}}
</script>""", height=1)
