"""Ringside's annotation app: `make app` (streamlit run annotate_app/app.py).

Works on the data folder in ``RINGSIDE_DATA`` (default ``data/``). The annotator's name is
asked once per browser session and recorded on every saved edit.
"""

from __future__ import annotations

import sys
from pathlib import Path

import streamlit as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # `streamlit run` from anywhere

from annotate_app.data import DataRoot  # noqa: E402
from pipeline.label_store import clean_label  # noqa: E402

st.set_page_config(page_title="Ringside", layout="wide")
data = DataRoot.from_env()
st.session_state.setdefault("data_root", str(data.root))

if not st.session_state.get("annotator"):
    st.title("Ringside")
    name = st.text_input("Your name (recorded on every edit you save)", key="name_input")
    if st.button("Start", key="start") and name.strip():
        st.session_state["annotator"] = clean_label(name)
        st.rerun()
    st.stop()

here = Path(__file__).parent / "views"
pages = [
    st.Page(str(here / "takes.py"), title="Takes", default=True),
    st.Page(str(here / "annotate.py"), title="Annotate"),
    st.Page(str(here / "timing.py"), title="Timing"),
    st.Page(str(here / "agreement.py"), title="Agreement"),
    st.Page(str(here / "bouts.py"), title="Bouts"),
    st.Page(str(here / "rebuild.py"), title="Rebuild"),
]
st.sidebar.caption(f"annotator: **{st.session_state['annotator']}** · data: `{data.root}`")
st.navigation(pages).run()
