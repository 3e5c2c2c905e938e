"""Rebuild the curated tables after edits: `dvc repro` in the background, its plan, progress and
log. By default only what annotators' edits change (tables, graph, metrics); bouts and the
experiments on request."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import networkx as nx  # DVC's own dependency
import streamlit as st

from annotate_app.data import DataRoot

TABLE_STAGES = ("interactions", "graph", "metrics")  # and everything upstream of them
# DVC's advice to developers (git add, autostage): noise to an annotator.
DEVELOPER_HINT = re.compile(r"git add|To track the changes with git|autostage|core\.autostage")


def project_of(data_root: Path) -> Path | None:
    """The DVC project holding ``data_root`` (the folder with dvc.yaml and .dvc/)."""
    for folder in [data_root.resolve(), *data_root.resolve().parents]:
        if (folder / "dvc.yaml").exists() and (folder / ".dvc").is_dir():
            return folder
    return None


def dvc(project: Path, *args: str, **kwargs) -> subprocess.Popen | subprocess.CompletedProcess:
    bin_dir = Path(sys.executable).parent
    cmd = [str(bin_dir / "dvc"), *args]
    env = {"PATH": f"{bin_dir}:/usr/bin:/bin", "DVC_NO_ANALYTICS": "1"}
    if kwargs.pop("background", False):
        return subprocess.Popen(cmd, cwd=project, env=env, **kwargs)
    return subprocess.run(cmd, cwd=project, env=env, capture_output=True, text=True, **kwargs)


def _dvc_ok(out: subprocess.CompletedProcess, what: str) -> str:
    if out.returncode != 0:
        errors = [line for line in (out.stderr + out.stdout).splitlines() if "ERROR" in line]
        raise RuntimeError(errors[-1] if errors else f"{what} exited {out.returncode}")
    return out.stdout + out.stderr


def planned_stages(project: Path, targets: list[str]) -> list[str]:
    """The stages `dvc repro` will run, in order: those whose inputs changed (a dry run) and
    everything downstream of them (the DAG; a dry run cannot see that an upstream rerun will
    change their inputs). Raises RuntimeError with DVC's own message when it cannot tell."""
    changed = re.findall(r"Running stage '([^']+)'",
                         _dvc_ok(dvc(project, "repro", "--dry", *targets), "dvc repro --dry"))
    dot = _dvc_ok(dvc(project, "dag", "--dot"), "dvc dag")
    graph = nx.DiGraph(re.findall(r'"([^"]+)" -> "([^"]+)"', dot))
    graph.add_nodes_from(re.findall(r'^"([^"]+)";$', dot, flags=re.MULTILINE))
    todo = set(changed).union(*(nx.descendants(graph, s) for s in changed if s in graph))
    if targets:  # only what the targets need
        todo &= set(targets).union(*(nx.ancestors(graph, t) for t in targets if t in graph))
    return [s for s in nx.lexicographical_topological_sort(graph) if s in todo]


data = DataRoot.from_env()
st.title("Rebuild")
project = project_of(data.root)
if project is None:
    st.info(f"The data folder {data.root.resolve()} (RINGSIDE_DATA) is not inside a DVC project, "
            "so there is nothing to rebuild from here.")
    st.stop()
st.caption(f"Rebuilds the DVC project at `{project}` (its `dvc.yaml`), whose data this app shows "
           f"from `{data.root}`.")
log_path = project / ".dvc" / "tmp" / "ringside-rebuild.log"  # DVC's own tmp: git ignores it
everything = st.checkbox("Also the bouts and the experiments (several minutes)", key="rebuild_all")
targets = [] if everything else list(TABLE_STAGES)
proc = st.session_state.get("rebuild")
running = proc is not None and proc.poll() is None
if st.button("Rebuild", key="rebuild_btn", disabled=running, type="primary"):
    with st.spinner("working out what needs rebuilding"):
        try:
            plan = planned_stages(project, targets)
        except RuntimeError as exc:
            st.error(f"Cannot rebuild: {exc}")
            st.stop()
    st.session_state["rebuild_plan"] = plan
    if not plan:
        st.session_state["rebuild"] = None
        st.success("Nothing to rebuild: the tables are up to date with the store.")
    else:
        log_path.parent.mkdir(parents=True, exist_ok=True)
        log = open(log_path, "w")  # noqa: SIM115 - the child process owns it until it ends
        st.session_state["rebuild"] = dvc(project, "repro", *targets, background=True,
                                          stdout=log, stderr=subprocess.STDOUT)
        st.session_state["rebuild_reported"] = False
        st.rerun()


@st.fragment(run_every=1.0)
def progress() -> None:
    p = st.session_state.get("rebuild")
    plan = st.session_state.get("rebuild_plan", [])
    if p is None:
        st.caption("Not running.")
        return
    text = log_path.read_text() if log_path.exists() else ""
    started = re.findall(r"Running stage '([^']+)'", text)
    skipped = re.findall(r"Stage '([^']+)' didn't change", text)
    done = len(started) - (1 if p.poll() is None and started else 0) + len(
        set(skipped) & set(plan))
    if p.poll() is not None and p.returncode == 0:
        done = len(plan)
    st.progress(min(done / max(len(plan), 1), 1.0),
                text=f"{done} of {len(plan)} stages done" + (
                    f" · running {started[-1]}" if p.poll() is None and started else ""))
    st.caption("Plan: " + ", ".join(plan))
    shown = [line for line in text.splitlines() if not DEVELOPER_HINT.search(line)]
    st.code("\n".join(shown[-25:]) or "(starting)")
    if p.poll() is not None:
        st.cache_data.clear()
        if p.returncode == 0:
            st.success("Done: tables reloaded.")
        else:
            st.error(f"dvc repro failed (exit {p.returncode}); see the log above.")
        if not st.session_state.get("rebuild_reported"):
            st.session_state["rebuild_reported"] = True
            st.rerun(scope="app")  # the button above comes back


progress()
