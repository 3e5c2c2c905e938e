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


def _doubled_boxing(real_dir, tmp_path, odd_line: int | None = None):
    text = (real_dir / "Boxing_Toes.bvh").read_text()
    head, _, body = text.partition("MOTION")
    lines = [ln for ln in body.splitlines()[3:] if ln.strip()] * 2
    if odd_line is not None:  # respace one line: the fast reader must hand over to loadtxt
        lines[odd_line] = " ".join(lines[odd_line].split())
    path = tmp_path / "long.bvh"
    path.write_text(f"{head}MOTION\nFrames: {len(lines)}\nFrame Time: 0.01\n" + "\n".join(lines))
    return path


@pytest.mark.parametrize("odd_line", [None, 5500])
def test_files_longer_than_a_read_slice(real_dir, tmp_path, odd_line):
    path = _doubled_boxing(real_dir, tmp_path, odd_line)
    assert path.stat().st_size > 4 << 20  # more than one slice of the streaming reader
    ref = np.load(REFERENCE / "Boxing_Toes.npz")["positions"]
    positions = read_bvh(path).positions()
    assert positions.shape[0] == 2 * ref.shape[0]
    assert np.abs(positions - np.concatenate([ref, ref])).max() < 1e-3


def test_bad_value_deep_in_a_long_file_names_its_line(real_dir, tmp_path):
    path = _doubled_boxing(real_dir, tmp_path)
    lines = path.read_text().splitlines()
    first_motion = lines.index("Frame Time: 0.01") + 1
    lines[first_motion + 6000] = lines[first_motion + 6000].replace("-", "x", 1)
    path.write_text("\n".join(lines) + "\n")
    from pipeline.bvh import BVHError

    with pytest.raises(BVHError, match=rf"line {first_motion + 6001}: motion value 'x"):
        read_bvh(path)
