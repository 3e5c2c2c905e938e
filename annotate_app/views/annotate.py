"""One take: both fighters' timelines, a 3-D view at the current frame, the segment list,
and the edits (relabel, move a boundary, split, merge, verify, accept a cluster, undo, redo)."""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go
import streamlit as st
import streamlit.components.v1 as components

from annotate_app import data as d
from pipeline.label_store import Edit

root = d.DataRoot.from_env()
st.title("Annotate")
takes = root.takes()
if not takes:
    st.info("No takes yet: run `make run` first.")
    st.stop()
requested = st.query_params.get("take", takes[0])
try:
    default = root.check_take(requested)
except d.UnknownTake as exc:
    st.error(str(exc))
    default = takes[0]
take = root.check_take(st.selectbox("Take", takes, index=takes.index(default), key="take"))
st.query_params["take"] = take
store = root.store()
actions = root.actions()
taxonomy = root.taxonomy()
frames = root.frames(take)
fps = 1.0 / float(np.median(np.diff(frames[frames["fighter"] == "A"]["t"])))
n_frames = int(frames["frame"].max()) + 1
rev_key = f"rev_{take}"
st.session_state.setdefault(rev_key, store.revision(take))
st.session_state.setdefault("undo", [])
st.session_state.setdefault("redo", [])
lines = {f: d.timeline(actions, store, take, f, taxonomy) for f in ("A", "B")}


def save(edits: list[Edit], *, record: bool = True) -> None:
    result = store.save(edits, annotator=st.session_state["annotator"],
                        base_revision=st.session_state[rev_key])
    first = result.revision - len(edits) + 1
    if result.conflict:
        others = store.events(take)
        others = others[others["event_id"].isin(result.others)]
        st.session_state["conflict"] = (
            f"Someone else saved on this take since you loaded it ({len(others)} edit(s) by "
            f"{', '.join(sorted(set(others['annotator'])))}); both edits are kept.")
    st.session_state[rev_key] = result.revision
    if record:
        st.session_state["undo"].append((edits, list(range(first, result.revision + 1))))
        st.session_state["redo"].clear()


if msg := st.session_state.pop("conflict", None):
    st.warning(msg)

# ---- timelines (click a segment to jump there)
fig = go.Figure()
for row, f in enumerate(("A", "B")):
    tl = lines[f]
    for cat, g in tl.groupby("category"):
        fig.add_trace(go.Bar(
            y=[f"fighter {f}"] * len(g), x=g["end_t"] - g["start_t"], base=g["start_t"],
            orientation="h", marker_color=d.CATEGORY_COLOURS.get(cat, "#777"), name=cat,
            text=g["label"], textposition="inside", insidetextanchor="middle",
            customdata=np.column_stack([g["segment"], np.full(len(g), f)]),
            hovertemplate="%{text}<br>%{base:.2f}-%{x:.2f} s<extra></extra>",
            legendgroup=cat, showlegend=row == 0))
frame = int(st.session_state.get("frame", 0))
fig.add_vline(x=frame / fps, line_color="black")
fig.update_layout(barmode="overlay", height=230, margin=dict(l=10, r=10, t=10, b=30),
                  xaxis_title="time (s)")
event = st.plotly_chart(fig, key="timeline", on_select="rerun", selection_mode="points")
if event and event.get("selection", {}).get("points"):
    point = event["selection"]["points"][0]
    seg_id, f_sel = int(point["customdata"][0]), str(point["customdata"][1])
    st.session_state["fighter"] = f_sel
    st.session_state["segment"] = seg_id
    st.session_state["frame"] = int(lines[f_sel].iloc[seg_id]["start_t"] * fps)

left, right = st.columns([3, 2])
with right:
    frame = st.slider("Frame", 0, n_frames - 1, key="frame")
    bones = [("pelvis", "spine"), ("spine", "chest"), ("chest", "neck"), ("neck", "head"),
             ("chest", "l_shoulder"), ("l_shoulder", "l_elbow"), ("l_elbow", "l_wrist"),
             ("chest", "r_shoulder"), ("r_shoulder", "r_elbow"), ("r_elbow", "r_wrist"),
             ("pelvis", "l_hip"), ("l_hip", "l_knee"), ("l_knee", "l_ankle"), ("l_ankle", "l_toe"),
             ("pelvis", "r_hip"), ("r_hip", "r_knee"), ("r_knee", "r_ankle"), ("r_ankle", "r_toe")]

    def sticks(k: int) -> list:
        pose = frames[frames["frame"] == k]
        traces = []
        for f, colour in (("A", "#d62728"), ("B", "#1f77b4")):
            p = pose[pose["fighter"] == f].iloc[0]
            xs, ys, zs = [], [], []
            for a, b in bones:
                xs += [p[f"{a}_x"], p[f"{b}_x"], None]
                ys += [p[f"{a}_z"], p[f"{b}_z"], None]
                zs += [p[f"{a}_y"], p[f"{b}_y"], None]
            traces.append(go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", name=f"fighter {f}",
                                       line=dict(color=colour, width=6)))
        return traces

    # Play runs in the browser: the next 2 s as animation frames, at about 15 per second.
    step = max(1, int(round(fps / 15)))
    ahead = range(frame, min(n_frames, frame + int(2 * fps)), step)
    view = go.Figure(data=sticks(frame),
                     frames=[go.Frame(data=sticks(k), name=str(k)) for k in ahead])
    view.update_layout(
        height=380, margin=dict(l=0, r=0, t=0, b=0),
        scene=dict(aspectmode="data", zaxis_title="up"),
        updatemenus=[dict(type="buttons", showactive=False, x=0.02, y=0.02, buttons=[dict(
            label="Play 2 s", method="animate",
            args=[None, {"frame": {"duration": 1000 / 15, "redraw": True},
                         "fromcurrent": True}])])])
    st.plotly_chart(view, key="pose")

with left:
    fighter = st.radio("Fighter", ["A", "B"], horizontal=True, key="fighter")
    tl = lines[fighter]
    review = tl[tl["label_source"] != "human"].sort_values("confidence").head(8)
    st.caption("Review next (least confident proposals first)")
    st.dataframe(review[["segment", "start_t", "end_t", "label", "confidence"]], hide_index=True,
                 key="review")
    st.session_state.setdefault("segment", int(review["segment"].iloc[0]) if len(review) else 0)
    st.session_state["segment"] = min(int(st.session_state["segment"]), len(tl) - 1)
    n1, n2, _ = st.columns([1, 1, 4])
    if n1.button("Previous (k)", key="prev_seg"):
        st.session_state["segment"] = max(0, int(st.session_state["segment"]) - 1)
    if n2.button("Next (j)", key="next_seg"):
        st.session_state["segment"] = min(len(tl) - 1, int(st.session_state["segment"]) + 1)
    k = st.number_input("Segment", 0, len(tl) - 1, key="segment", step=1)
    seg = tl.iloc[int(k)]
    st.write(f"**{seg['label']}** ({seg['category']}, {seg['label_source']}, confidence "
             f"{seg['confidence']:.2f}) from {seg['start_t']:.2f} to {seg['end_t']:.2f} s")
    names = sorted(set(taxonomy) | set(tl["label"]))
    c1, c2 = st.columns(2)
    choice = c1.selectbox("Label", names, index=names.index(seg["label"]) if seg["label"] in names
                          else 0, key="label_choice")
    typed = c2.text_input("or a new label", key="label_new")
    b = st.columns(4)
    try:
        if b[0].button("Relabel", key="relabel"):
            save(d.relabel(seg, take, fighter, typed or choice))
            st.rerun()
        if b[1].button("Verify (a)", key="verify"):
            save(d.verify(seg, take, fighter))
            st.rerun()
        if b[2].button("Split at frame", key="split"):
            save(d.split(seg, take, fighter, frame / fps))
            st.rerun()
        if b[3].button("Merge with next", key="merge"):
            save(d.merge_next(tl, int(k), take, fighter))
            st.rerun()
        m1, m2 = st.columns(2)
        new_start = m1.number_input("New start (s)", value=float(seg["start_t"]), step=1 / fps,
                                    format="%.3f", key="new_start")
        if m2.button("Move start", key="move"):
            save(d.move_start(tl, int(k), float(new_start), take, fighter))
            st.rerun()
        if seg["cluster_id"] >= 0 and st.button(
                f"Accept '{choice}' for all of cluster {int(seg['cluster_id'])} in this take",
                key="accept_cluster"):
            save(d.accept_cluster(actions, int(seg["cluster_id"]), choice, take))
            st.rerun()
    except ValueError as exc:
        st.error(str(exc))
    u1, u2 = st.columns(2)
    if u1.button("Undo (u)", key="undo_btn", disabled=not st.session_state["undo"]):
        edits, ids = st.session_state["undo"].pop()
        save([Edit(take, e.fighter, e.start_t, e.end_t, "undo", str(i))
              for e, i in zip(edits, ids, strict=True)], record=False)
        st.session_state["redo"].append(edits)
        st.rerun()
    if u2.button("Redo", key="redo_btn", disabled=not st.session_state["redo"]):
        edits = st.session_state["redo"].pop()
        save(edits)
        st.rerun()
    st.dataframe(tl, hide_index=True, key="segments", height=260)

# Keyboard: j/k next/previous segment, a accept (verify), u undo. Streamlit has no key
# bindings, so a tiny script in the page clicks the buttons (ignored while typing).
components.html("""<script>
const doc = window.parent.document;
if (!doc.ringsideKeys) {
  doc.ringsideKeys = true;
  const names = {j: "Next (j)", k: "Previous (k)", a: "Verify (a)", u: "Undo (u)"};
  doc.addEventListener("keydown", (e) => {
    const tag = (e.target.tagName || "").toLowerCase();
    if (tag === "input" || tag === "textarea" || e.ctrlKey || e.metaKey || e.altKey) return;
    const name = names[e.key];
    if (!name) return;
    const button = [...doc.querySelectorAll("button")].find((b) => b.innerText.trim() === name);
    if (button && !button.disabled) { button.click(); e.preventDefault(); }
  });
}
</script>""", height=0)
