"""Run `dvc repro` in the background, stream its log, reload the tables when it ends."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import streamlit as st

from annotate_app.data import DataRoot

data = DataRoot.from_env()
st.title("Rebuild")
log_path = data.root / "rebuild.log"
proc = st.session_state.get("rebuild")
if st.button("Rebuild with dvc repro", key="rebuild_btn", disabled=proc is not None and
             proc.poll() is None):
    bin_dir = Path(sys.executable).parent
    log_path.parent.mkdir(parents=True, exist_ok=True)
    log = open(log_path, "w")  # noqa: SIM115 - the child process owns it until it ends
    st.session_state["rebuild"] = subprocess.Popen(
        [str(bin_dir / "dvc"), "repro"], stdout=log, stderr=subprocess.STDOUT,
        env={"PATH": f"{bin_dir}:/usr/bin:/bin"})
    st.rerun()


@st.fragment(run_every=1.0)
def progress() -> None:
    p = st.session_state.get("rebuild")
    if p is None:
        st.caption("Not running.")
        return
    text = log_path.read_text() if log_path.exists() else ""
    stages = text.count("Running stage") + text.count("didn't change, skipping")
    st.progress(min(stages / 9, 1.0), text=f"{stages} of 9 stages")
    st.code("\n".join(text.splitlines()[-25:]) or "(starting)")
    if p.poll() is not None:
        st.cache_data.clear()
        st.success("Done: tables reloaded." if p.returncode == 0 else
                   f"dvc repro failed (exit {p.returncode}); see the log above.")


progress()
