"""Plotly figures handed to Streamlit as ready dicts.

``st.plotly_chart`` re-validates a dict through ``plotly.graph_objects`` (~0.2-0.3 s for a
looped 3-D clip, on every frame step); a figure object is taken as already valid and only
turned into a dict. Our figures are plain dicts built by code we test, so this wrapper
hands over the dict as such (a figure object whose ``to_dict`` is the dict).
"""

from __future__ import annotations

import plotly.graph_objects as go


class _Prebuilt(go.Figure):
    def __init__(self, figure: dict) -> None:  # no super().__init__: nothing to validate
        self._prebuilt = figure

    def to_dict(self) -> dict:
        return self._prebuilt


def prebuilt(figure: dict) -> go.Figure:
    """``figure`` (a plotly dict) as something ``st.plotly_chart`` takes without re-validating."""
    return _Prebuilt(figure)
