"""Ringside's annotation app: `make app` (`ringside app`, which runs Streamlit on this file).

Works on the data folder in ``RINGSIDE_DATA`` (default ``data/``). Served on 127.0.0.1 it is
single-user: the annotator's name is asked once and kept in the URL (``?annotator=``), so a
reload or a deep link keeps it. Served on any other address it asks for a login
(``annotate_app.access``) and records the logged-in name on every edit.
"""

from __future__ import annotations

import sys
from pathlib import Path

import streamlit as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # `streamlit run` from anywhere

from annotate_app.access import AccessError, check_serving  # noqa: E402
from annotate_app.data import DataRoot  # noqa: E402
from pipeline.label_store import LabelStoreError, clean_label  # noqa: E402

st.set_page_config(page_title="Ringside", layout="wide")
data = DataRoot.from_env()
st.session_state.setdefault("data_root", str(data.root))
address = st.get_option("server.address")

here = Path(__file__).parent / "views"
pages = [
    st.Page(str(here / "takes.py"), title="Takes", url_path="takes", default=True),
    st.Page(str(here / "annotate.py"), title="Annotate", url_path="annotate"),
    st.Page(str(here / "timing.py"), title="Timing", url_path="timing"),
    st.Page(str(here / "agreement.py"), title="Agreement", url_path="agreement"),
    st.Page(str(here / "bouts.py"), title="Bouts", url_path="bouts"),
    st.Page(str(here / "crowd.py"), title="Crowd", url_path="crowd"),
    st.Page(str(here / "rebuild.py"), title="Rebuild", url_path="rebuild"),
]


def _name_from_url() -> None:
    """Local mode: the name kept in the URL (``?annotator=``) by an earlier visit."""
    try:
        st.session_state["annotator"] = clean_label(st.query_params.get("annotator", ""))
    except LabelStoreError:
        pass


try:
    users = check_serving(address)
except AccessError as exc:
    st.error(str(exc))
    st.stop()
if users is None and not st.session_state.get("annotator"):
    _name_from_url()
# Navigation before any prompt: a deep link (/annotate?take=...) keeps its page.
page = st.navigation(pages, position="sidebar" if st.session_state.get("annotator") else "hidden")

if users is not None:
    st.warning(f"This app is served to the network ({address or 'every interface'}): "
               "only logged-in annotators can see and edit labels.", icon="🔒")


def _sign_in_local() -> None:
    """Local single-user mode: a name, kept in the URL so a reload keeps it."""
    st.title("Ringside")
    name = st.text_input("Your name (recorded on every edit you save)", key="name_input")
    if st.button("Start", key="start"):
        try:
            st.session_state["annotator"] = clean_label(name)
        except LabelStoreError:
            st.error("Enter your name to start: it is recorded on every edit you save.")
            st.stop()
        st.rerun()
    st.stop()


def _sign_in_login() -> None:
    """Exposed mode: name and password, checked on the server against the users file."""
    st.title("Ringside: log in")
    with st.form("login"):
        name = st.text_input("User name", key="login_name")
        password = st.text_input("Password", type="password", key="login_password")
        pressed = st.form_submit_button("Log in")
    if pressed:
        if users is not None and users.check(name, password):
            st.session_state["annotator"] = clean_label(name)
            st.session_state["logged_in"] = True
            st.rerun()
        st.error("Wrong user name or password.")
    st.stop()


if not st.session_state.get("annotator"):
    _sign_in_local() if users is None else _sign_in_login()
if users is None:
    st.query_params["annotator"] = st.session_state["annotator"]
elif not st.session_state.get("logged_in"):  # a name from elsewhere is no login
    st.session_state.pop("annotator", None)
    st.rerun()

st.sidebar.caption(f"annotator: **{st.session_state['annotator']}** · data: `{data.root}`")
if loose := data.store().writable_by_others():
    st.sidebar.error(f"The label store can be written by other users: {', '.join(loose)}. "
                     f"Run `chmod 600` on it.")
page.run()
