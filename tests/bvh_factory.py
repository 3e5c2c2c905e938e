"""Hypothesis strategies for random skeletons and motions, and a helper to build Motions."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from pipeline.bvh import Motion

ROTATION_ORDERS = ["ZXY", "XYZ", "YXZ", "ZYX", "XZY", "YZX"]


@st.composite
def motions(draw, max_joints: int = 8, max_frames: int = 6) -> Motion:
    n_roots = draw(st.integers(1, 2))
    n_joints = draw(st.integers(n_roots, max_joints))
    parents = []
    for j in range(n_joints):
        if j < n_roots:
            parents.append(-1)
        else:
            parents.append(draw(st.integers(0, j - 1)))
    # File order must be depth-first; sort joints so each subtree is contiguous.
    order = _dfs_order(parents)
    remap = {old: new for new, old in enumerate(order)}
    parents = [-1 if parents[o] < 0 else remap[parents[o]] for o in order]
    finite = st.floats(-500, 500, allow_nan=False, allow_infinity=False, width=32)
    offsets = np.array([[draw(finite) for _ in range(3)] for _ in range(n_joints)])
    channels = []
    for j in range(n_joints):
        rot = tuple(f"{a}rotation" for a in draw(st.sampled_from(ROTATION_ORDERS)))
        with_pos = parents[j] < 0 or draw(st.booleans())
        pos = ("Xposition", "Yposition", "Zposition") if with_pos else ()
        channels.append(pos + rot if draw(st.booleans()) or not with_pos else rot + pos)
    n_frames = draw(st.integers(0, max_frames))
    n_channels = sum(len(c) for c in channels)
    frames = np.array([[draw(finite) for _ in range(n_channels)] for _ in range(n_frames)],
                      dtype=np.float64).reshape(n_frames, n_channels)
    leaves = [j for j in range(n_joints) if j not in parents]
    end_sites = {j: [np.array([draw(finite) for _ in range(3)])] for j in leaves
                 if draw(st.booleans())}
    frame_time = draw(st.sampled_from([1 / 30, 1 / 60, 0.0083333, 0.01, 1 / 120]))
    return Motion([f"joint_{k}" for k in range(n_joints)], np.array(parents), offsets,
                  channels, frames, frame_time, end_sites)


def _dfs_order(parents: list[int]) -> list[int]:
    children: dict[int, list[int]] = {}
    for j, p in enumerate(parents):
        children.setdefault(p, []).append(j)
    order: list[int] = []
    stack = list(reversed(children.get(-1, [])))
    while stack:
        j = stack.pop()
        order.append(j)
        stack.extend(reversed(children.get(j, [])))
    return order
