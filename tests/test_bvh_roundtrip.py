"""write_bvh then read_bvh reproduces the motion; FK agrees with scipy on random skeletons."""

from __future__ import annotations

import numpy as np
from bvh_factory import motions
from hypothesis import HealthCheck, given, settings
from scipy.spatial.transform import Rotation

from pipeline.bvh import Motion, read_bvh, write_bvh


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(motion=motions())
def test_write_read_round_trip(tmp_path, motion):
    path = tmp_path / "m.bvh"
    write_bvh(motion, path)
    back = read_bvh(path)
    assert back.joint_names == motion.joint_names
    assert back.parents.tolist() == motion.parents.tolist()
    assert back.channels == motion.channels
    assert back.frame_time == motion.frame_time
    assert np.abs(back.offsets - motion.offsets).max(initial=0) <= 1e-6
    assert back.frames.shape == motion.frames.shape
    assert np.abs(back.frames - motion.frames).max(initial=0) <= 1e-6
    assert sorted(back.end_sites) == sorted(motion.end_sites)
    assert back.roots == motion.roots


def _slow_positions(motion):
    """Plain per-frame FK with scipy, the textbook way, as an oracle."""
    n_f, n_j = motion.n_frames, motion.n_joints
    out = np.zeros((n_f, n_j, 3))
    starts = motion.channel_offsets
    for f in range(n_f):
        glob = {}
        for j in range(n_j):
            t = motion.offsets[j].copy()
            seq, ang = "", []
            for k, ch in enumerate(motion.channels[j]):
                v = motion.frames[f, starts[j] + k]
                if ch.endswith("position"):
                    t["XYZ".index(ch[0])] = v
                else:
                    seq += ch[0]
                    ang.append(v)
            local = Rotation.from_euler(seq, ang, degrees=True) if seq else Rotation.identity()
            p = motion.parents[j]
            if p < 0:
                out[f, j] = t
                glob[j] = local
            else:
                out[f, j] = out[f, p] + glob[p].apply(t)
                glob[j] = glob[p] * local
    return out


@settings(max_examples=40, deadline=None)
@given(motion=motions(max_frames=4))
def test_vectorised_fk_matches_per_frame_fk(motion):
    assert np.allclose(motion.positions(), _slow_positions(motion), atol=1e-6)


def test_two_roots_are_two_performers(tmp_path):
    m = Motion(["a_hips", "a_head", "b_hips", "b_head"], np.array([-1, 0, -1, 2]),
               np.array([[0, 0, 0], [0, 50, 0], [0, 0, 0], [0, 60, 0]], float),
               [("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"),
                ("Zrotation", "Xrotation", "Yrotation")] * 2,
               np.zeros((2, 18)), 1 / 60)
    m.frames[:, 9] = 100.0  # B's root x
    write_bvh(m, tmp_path / "pair.bvh")
    back = read_bvh(tmp_path / "pair.bvh")
    assert back.roots == [0, 2]
    assert back.subtree(2) == [2, 3]
    assert np.allclose(back.positions()[0, 3], [100, 60, 0])
