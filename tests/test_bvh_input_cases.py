"""BVH input as careless exports and hand edits write it: each case read like any file, a
warning, or one clear BVHError naming the file and the line (issue #15)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from pipeline.bvh import BVHError, BVHWarning, parse_bvh, read_bvh
from tests.test_bvh_errors import GOOD


def _read(tmp_path, data: str | bytes):
    path = tmp_path / "case.bvh"
    path.write_bytes(data.encode() if isinstance(data, str) else data)
    return read_bvh(path)


def test_a_utf8_bom_reads_like_any_file(tmp_path):
    motion = _read(tmp_path, b"\xef\xbb\xbf" + GOOD.encode())
    assert motion.joint_names == ["Hips", "Spine"] and motion.n_frames == 2


@pytest.mark.parametrize("ending", ["\r", "\r\n"])
def test_cr_only_and_crlf_line_ends_read_like_any_file(tmp_path, ending):
    motion = _read(tmp_path, GOOD.replace("\n", ending))
    plain = parse_bvh(GOOD.encode())
    assert np.array_equal(motion.frames, plain.frames) and motion.joint_names == plain.joint_names


def test_cr_only_motion_lines_under_an_lf_header(tmp_path):
    head, _, body = GOOD.partition("1 2 3 4 5 6 7 8 9\n")
    motion = _read(tmp_path, head + ("1 2 3 4 5 6 7 8 9\r" + body).replace("\n", "\r"))
    assert motion.n_frames == 2 and motion.frames[1, 8] == 9.5


def test_a_duplicated_axis_is_an_error_naming_the_joint_and_line(tmp_path):
    bad = GOOD.replace("CHANNELS 3 Zrotation Xrotation Yrotation",
                       "CHANNELS 3 Xrotation Xrotation Yrotation")
    with pytest.raises(BVHError, match=r"case\.bvh: line 9: channel Xrotation listed twice in "
                                       r"joint 'Spine'"):
        _read(tmp_path, bad)


def test_a_duplicated_position_channel_is_an_error(tmp_path):
    bad = GOOD.replace("Xposition Yposition Zposition", "Xposition Xposition Zposition")
    with pytest.raises(BVHError, match="line 5: channel Xposition listed twice"):
        _read(tmp_path, bad)


def test_a_joint_named_twice_is_a_warning_naming_both_lines(tmp_path):
    twice = GOOD.replace("JOINT Spine", "JOINT Hips")
    with pytest.warns(BVHWarning, match=r"line 6: joint 'Hips' is named twice \(first on line 2\)"):
        motion = _read(tmp_path, twice)
    assert motion.joint_names == ["Hips", "Hips"]


@pytest.mark.parametrize(("old", "new", "line"), [
    ("7 8 9.5", "7 8 1e308", 20),
    ("1 2 3 4 5 6 7 8 9\n", "1 2 -3e9 4 5 6 7 8 9\n", 19),
    ("OFFSET 0 10 0", "OFFSET 0 1e300 0", 8),
])
def test_an_absurd_magnitude_is_an_error_not_a_joint_far_away(tmp_path, old, new, line):
    with pytest.raises(BVHError, match=rf"line {line}: .*at most 1e\+07 in magnitude"):
        _read(tmp_path, GOOD.replace(old, new))


@pytest.mark.parametrize("frame_time", ["1e-9", "0.00001", "11", "1e300"])
def test_a_frame_time_outside_any_capture_rate_is_an_error(tmp_path, frame_time):
    with pytest.raises(BVHError, match=r"line 18: 'Frame Time:' must be .* between 0\.0001 and 10"):
        _read(tmp_path, GOOD.replace("0.0333333", frame_time))


def test_a_last_line_without_a_line_end_warns_that_it_may_be_cut(tmp_path):
    with pytest.warns(BVHWarning, match="line 20: the file ends without a line end"):
        motion = _read(tmp_path, GOOD.replace("7 8 9.5\n", "7 8 9"))
    assert motion.n_frames == 2 and motion.frames[1, 8] == 9.0


def test_a_complete_file_gives_no_warning(tmp_path, recwarn):
    _read(tmp_path, GOOD)
    assert not [w for w in recwarn if issubclass(w.category, BVHWarning)]


LINES = ["1 2 3 4 5 6 7 8 9", "1 2 3 4 5 6 7 8 9.5"]


@pytest.mark.parametrize("spaced", [
    ["1 2 3 4 5 6 7 8 9 ", "1 2 3 4 5 6 7 8 9.5"],          # trailing space on one line
    ["1  2 3 4 5 6 7 8 9", "1 2 3 4 5 6 7 8   9.5   "],      # runs of spaces
    ["\t1\t2\t3\t4\t5\t6\t7\t8\t9", " 1 2 3 4 5 6 7 8 9.5"],  # leading tab / space
    ["1 \t 2 3 4 5 6 7 8 9", "1 2 3 4 5 6 7 8 9.5"],         # mixed run
    ["1 2 3 4 5 6 7 8 9", "", "   ", "1 2 3 4 5 6 7 8 9.5"],  # blank lines between
])
def test_any_spacing_line_by_line_reads_the_same_numbers(tmp_path, spaced):
    head = GOOD.split("1 2 3 4 5 6 7 8 9\n")[0]
    motion = _read(tmp_path, head + "\n".join(spaced) + "\n")
    assert np.array_equal(motion.frames, np.array([[float(v) for v in ln.split()] for ln in LINES]))


def test_the_fast_path_reads_irregular_spacing_across_slices(monkeypatch, tmp_path):
    import pipeline.bvh as bvh

    monkeypatch.setattr(bvh, "_SLICE_BYTES", 64)  # many slices, some spaced oddly
    head = GOOD.split("1 2 3 4 5 6 7 8 9\n")[0].replace("Frames: 2", "Frames: 40")
    rows = [" ".join(str(k + r) for k in range(9)) for r in range(40)]
    rows[7] = rows[7].replace(" ", "   ") + "  "
    rows[23] = "\t" + rows[23]
    motion = _read(tmp_path, head + "\n".join(rows) + "\n")
    assert np.array_equal(motion.frames, np.array([[k + r for k in range(9)] for r in range(40)]))


def test_a_bad_line_in_an_irregular_file_is_still_named(tmp_path):
    head = GOOD.split("1 2 3 4 5 6 7 8 9\n")[0]
    with pytest.raises(BVHError, match="line 20: motion line has 8 values, expected 9"):
        _read(tmp_path, head + "1  2 3 4 5 6 7 8 9 \n1 2 3 4 5 6 7 8\n1 2 3 4 5 6 7 8 9\n")


def test_irregular_spacing_stays_on_the_fast_path(monkeypatch, real_dir, tmp_path):
    from bench.fixtures import irregular_boxing_file, long_boxing_file

    odd = irregular_boxing_file(tmp_path / "odd.bvh", repeats=2)
    plain = long_boxing_file(tmp_path / "plain.bvh", repeats=2)
    want = read_bvh(plain).frames

    def no_general_reader(*args, **kwargs):
        raise AssertionError("the general reader (loadtxt) was used")

    monkeypatch.setattr(np, "loadtxt", no_general_reader)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BVHWarning)
        got = read_bvh(odd).frames
    assert np.array_equal(got, want)
