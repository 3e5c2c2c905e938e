"""Our reader against positions computed by independent readers (one of them Blender's)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import REAL_FILES, REFERENCE

from pipeline.bvh import BVHWarning, read_bvh


@pytest.mark.parametrize("name", REAL_FILES)
def test_positions_match_reference(real_dir, name):
    ref = np.load(REFERENCE / f"{name}.npz")
    with pytest.warns(BVHWarning) if name == "Boxing_Toes" else _no_warning():
        motion = read_bvh(real_dir / f"{name}.bvh")
    assert motion.joint_names == [str(j) for j in ref["joints"]]
    assert motion.frame_time == float(ref["frame_time"])  # as written, never rounded
    positions = motion.positions()
    assert positions.shape == ref["positions"].shape
    assert np.abs(positions - ref["positions"]).max() < 1e-3


def test_boxing_toes_keeps_the_undeclared_line(real_dir):
    with pytest.warns(BVHWarning, match="declares 3069 frames but 3070"):
        motion = read_bvh(real_dir / "Boxing_Toes.bvh")
    assert motion.n_frames == 3070
    assert any("3070" in w for w in motion.warnings)


def test_end_sites_are_kept(real_dir):
    motion = read_bvh(real_dir / "dataset-1_punch_normal_001.bvh")
    head = motion.joint_index("Head")
    assert head in motion.end_sites
    # Bandai writes position channels on every joint, so every joint has 6 channels.
    assert all(len(c) == 6 for c in motion.channels)


class _no_warning:
    def __enter__(self):
        import warnings

        self._ctx = warnings.catch_warnings()
        self._ctx.__enter__()
        warnings.simplefilter("error", BVHWarning)

    def __exit__(self, *exc):
        return self._ctx.__exit__(*exc)
