"""Two fighters as 3-D stick figures: the one drawing the annotation app and ``bout.html`` share.

Everything here is plain plotly dicts (no ``graph_objects``): the app redraws the view on every
frame step, and building validated plotly objects for a looped clip costs ~0.2 s where dicts
cost a few milliseconds. Plotly's axes: x = world x, y = world z, z = up (world y).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pipeline.skeleton import CANONICAL_JOINTS

FIGHTER_COLOURS: dict[str, str] = {"A": "#c62828", "B": "#1565c0"}  # red and blue corners

# The stick figure over the canonical joints (parent, child).
CANONICAL_BONES: tuple[tuple[str, str], ...] = (
    ("pelvis", "spine"), ("spine", "chest"), ("chest", "neck"), ("neck", "head"),
    ("chest", "l_shoulder"), ("l_shoulder", "l_elbow"), ("l_elbow", "l_wrist"),
    ("chest", "r_shoulder"), ("r_shoulder", "r_elbow"), ("r_elbow", "r_wrist"),
    ("pelvis", "l_hip"), ("l_hip", "l_knee"), ("l_knee", "l_ankle"), ("l_ankle", "l_toe"),
    ("pelvis", "r_hip"), ("r_hip", "r_knee"), ("r_knee", "r_ankle"), ("r_ankle", "r_toe"))
CANONICAL_BONE_INDEX: np.ndarray = np.array(
    [(CANONICAL_JOINTS.index(a), CANONICAL_JOINTS.index(b)) for a, b in CANONICAL_BONES])
HEAD_RADIUS_M = 0.11
LIMB_WIDTH_PX = 9


def bones_from_parents(parents: Sequence[int]) -> np.ndarray:
    """(parent, child) index pairs of a rig's hierarchy (roots skipped)."""
    return np.array([(int(p), j) for j, p in enumerate(parents) if p >= 0], dtype=int)


def _bone_lines(pos: np.ndarray, bones: np.ndarray) -> tuple[list, list, list]:
    """Plotly line coordinates of every bone of one pose (J, 3), NaN between bones."""
    seg = np.full((len(bones), 3, 3), np.nan)
    seg[:, 0], seg[:, 1] = pos[bones[:, 0]], pos[bones[:, 1]]
    flat = seg.reshape(-1, 3)
    return _coords(flat[:, 0]), _coords(flat[:, 2]), _coords(flat[:, 1])


def _coords(values: np.ndarray) -> list:
    """Rounded floats for the page (to the millimetre), None where a line breaks."""
    return [None if np.isnan(v) else round(float(v), 3) for v in values]


def fighter_traces(pos: np.ndarray, bones: np.ndarray, head: int, fighter: str,
                   name: str | None = None) -> list[dict]:
    """One fighter's pose (J, 3) in metres: thick limbs and a head, in the fighter's colour."""
    xs, ys, zs = _bone_lines(pos, bones)
    colour = FIGHTER_COLOURS.get(fighter, "#555555")
    label = name or f"fighter {fighter}"
    return [
        {"type": "scatter3d", "mode": "lines", "x": xs, "y": ys, "z": zs, "name": label,
         "legendgroup": fighter, "line": {"color": colour, "width": LIMB_WIDTH_PX},
         "hoverinfo": "skip"},
        {"type": "scatter3d", "mode": "markers", "x": _coords(pos[head, [0]]),
         "y": _coords(pos[head, [2]]), "z": _coords(pos[head, [1]]),
         "name": label, "legendgroup": fighter, "showlegend": False, "hoverinfo": "skip",
         "marker": {"color": colour, "size": 16, "line": {"color": "#222222", "width": 1}}},
    ]


def floor_traces(x_range: tuple[float, float], z_range: tuple[float, float],
                 step_m: float = 0.5) -> list[dict]:
    """A light floor at y = 0 with a grid every ``step_m`` metres."""
    (x0, x1), (z0, z1) = x_range, z_range
    plane = {"type": "mesh3d", "x": [x0, x1, x1, x0], "y": [z0, z0, z1, z1], "z": [0, 0, 0, 0],
             "i": [0, 0], "j": [1, 2], "k": [2, 3], "color": "#e8e4da", "opacity": 1.0,
             "hoverinfo": "skip", "showlegend": False, "flatshading": True,
             "lighting": {"ambient": 1.0, "diffuse": 0.0, "specular": 0.0}}
    xs: list = []
    ys: list = []
    for x in np.arange(np.ceil(x0 / step_m) * step_m, x1 + 1e-9, step_m):
        xs += [float(x), float(x), None]
        ys += [z0, z1, None]
    for z in np.arange(np.ceil(z0 / step_m) * step_m, z1 + 1e-9, step_m):
        xs += [x0, x1, None]
        ys += [float(z), float(z), None]
    grid = {"type": "scatter3d", "mode": "lines", "x": xs, "y": ys, "z": [0.001 if v is not None
                                                                         else None for v in xs],
            "line": {"color": "#bdb6a6", "width": 1}, "hoverinfo": "skip", "showlegend": False}
    return [plane, grid]


def scene_layout(pelvis_a: np.ndarray, pelvis_b: np.ndarray, *, half_width_m: float | None = None,
                 height_m: float = 2.2) -> dict:
    """Fixed axes around the pair and a camera side-on to the line between them.

    ``pelvis_a``/``pelvis_b`` are world positions (x, y, z) or arrays of them (the mean is used).
    """
    a = np.atleast_2d(np.asarray(pelvis_a, dtype=float)).mean(axis=0)
    b = np.atleast_2d(np.asarray(pelvis_b, dtype=float)).mean(axis=0)
    centre = (a + b) / 2.0
    gap = np.array([b[0] - a[0], b[2] - a[2]])
    half = half_width_m or max(1.6, float(np.hypot(*gap)) / 2.0 + 1.1)
    direction = gap / (np.hypot(*gap) or 1.0) if np.hypot(*gap) > 1e-6 else np.array([0.0, 1.0])
    side = np.array([-direction[1], direction[0]])  # perpendicular to the line A-B
    aspect_z = height_m / (2.0 * half)
    return {
        "xaxis": {"range": [centre[0] - half, centre[0] + half], "title": "x (m)",
                  "showbackground": False},
        "yaxis": {"range": [centre[2] - half, centre[2] + half], "title": "z (m)",
                  "showbackground": False},
        "zaxis": {"range": [0.0, height_m], "title": "up (m)", "showbackground": False},
        "aspectmode": "manual", "aspectratio": {"x": 1.0, "y": 1.0, "z": aspect_z},
        "camera": {"eye": {"x": float(side[0]) * 1.35, "y": float(side[1]) * 1.35,
                           "z": 0.25},
                   "center": {"x": 0.0, "y": 0.0, "z": -0.05 * aspect_z},
                   "up": {"x": 0.0, "y": 0.0, "z": 1.0}},
        "floor": ((centre[0] - half, centre[0] + half), (centre[2] - half, centre[2] + half)),
    }


def pose_figure(frames: dict[str, np.ndarray], bones: dict[str, np.ndarray],
                heads: dict[str, int], *, current: int, loop: Sequence[int] = (),
                loops: int = 20, fps: float = 15.0, labels: dict[str, Sequence[str]] | None = None,
                height_px: int = 560, uirevision: str = "pose") -> dict:
    """Both fighters at frame ``current`` (positions ``frames[f]``: (F, J, 3) metres), a floor,
    fixed axes and a side-on camera, and a Play button that loops over the frames ``loop``.

    ``uirevision`` keeps the user's camera across redraws until it changes.
    """
    scene = scene_layout(frames["A"][current, 0], frames["B"][current, 0])
    floor = floor_traces(*scene.pop("floor"))

    def pose(k: int) -> list[dict]:
        out: list[dict] = []
        for f in frames:
            name = f"{f}: {labels[f][k]}" if labels else None
            out += fighter_traces(frames[f][k], bones[f], heads[f], f, name)
        return out

    figure: dict = {"data": floor + pose(current), "layout": {
        "height": height_px, "margin": {"l": 0, "r": 0, "t": 0, "b": 0}, "scene": scene,
        "uirevision": uirevision, "scene_uirevision": uirevision,
        "legend": {"x": 0.01, "y": 0.99, "bgcolor": "rgba(255,255,255,0.7)"}}}
    if len(loop):
        first = len(floor)  # animation frames replace the fighters' traces only
        traces = list(range(first, first + 2 * len(frames)))
        figure["frames"] = [{"name": str(k), "data": pose(int(k)), "traces": traces}
                            for k in loop]
        names = [str(k) for k in loop] * loops
        figure["layout"]["updatemenus"] = [{
            "type": "buttons", "showactive": False, "x": 0.01, "y": 0.02, "xanchor": "left",
            "yanchor": "bottom", "buttons": [
                {"label": "▶ loop segment", "method": "animate",
                 "args": [names, {"frame": {"duration": 1000 / fps, "redraw": True},
                                  "transition": {"duration": 0}, "mode": "immediate"}]},
                {"label": "❚❚ pause", "method": "animate",
                 "args": [[None], {"mode": "immediate", "frame": {"duration": 0}}]}]}]
    return figure


def bar_text(labels: Sequence[str], durations_s: Sequence[float], px_per_s: float) -> list[str]:
    """Action labels cut to what fits a timeline bar (about 7 px a character), so every bar
    in view says what it is instead of plotly shrinking or hiding the text."""
    out = []
    for label, dur in zip(labels, durations_s, strict=True):
        room = int(float(dur) * px_per_s / 7.0)
        out.append(label if len(label) <= room else (label[:room - 1] + "…" if room > 1 else ""))
    return out
