"""Bad BVH input gives a BVHError naming the file, the line and what was expected."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pipeline.bvh import BVHError, BVHWarning, parse_bvh, read_bvh

GOOD = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
1 2 3 4 5 6 7 8 9
1 2 3 4 5 6 7 8 9.5
"""


def _read(tmp_path, text: str | bytes):
    path = tmp_path / "bad.bvh"
    path.write_bytes(text.encode() if isinstance(text, str) else text)
    return read_bvh(path), path


def test_good_file_reads(tmp_path):
    motion, _ = _read(tmp_path, GOOD)
    assert motion.n_frames == 2 and motion.frames[1, 8] == 9.5
    assert motion.frame_time == 0.0333333


CASES = [
    ("empty", "", None, "empty"),
    ("binary", b"\x00\x01\x02BVH\xff\xfe", None, "binary"),
    ("cut hierarchy", GOOD.split("  JOINT Spine")[0], None, "cut short"),
    ("no motion", GOOD.split("MOTION")[0], None, "no MOTION"),
    ("unbalanced", GOOD.replace("    }\n  }\n}", "    }\n  }\n", 1), None, "unbalanced|not closed"),
    ("extra brace", GOOD.replace("}\nMOTION", "}\n}\nMOTION"), 16, "unbalanced"),
    ("unnamed joint", GOOD.replace("JOINT Spine", "JOINT"), 6, "without a name"),
    ("short offset", GOOD.replace("OFFSET 0 10 0", "OFFSET 0 10"), 8, "OFFSET .*3 numbers"),
    ("bad offset", GOOD.replace("OFFSET 0 10 0", "OFFSET 0 ten 0"), 8, "numbers"),
    ("unknown channel", GOOD.replace("Zrotation Xrotation Yrotation\n    End",
                                     "Zrotation Xrotation Wrotation\n    End"), 9, "unknown channel"),
    ("channel count", GOOD.replace("CHANNELS 3", "CHANNELS 4"), 9, "declares 4 channels but names 3"),
    ("no frames", GOOD.replace("Frames: 2\n", ""), 17, "Frames:"),
    ("bad frames", GOOD.replace("Frames: 2", "Frames: two"), 17, "whole number"),
    ("no frame time", GOOD.replace("Frame Time: 0.0333333\n", ""), 18, "Frame Time:"),
    ("zero frame time", GOOD.replace("0.0333333", "0"), 18, "positive"),
    ("negative frame time", GOOD.replace("0.0333333", "-0.01"), 18, "positive"),
    ("word in motion", GOOD.replace("7 8 9\n1", "7 x 9\n1"), 19, "'x' is not a number"),
    ("nan in motion", GOOD.replace("7 8 9.5", "7 nan 9.5"), 20, "finite"),
    ("inf in motion", GOOD.replace("1 2 3 4 5 6 7 8 9\n", "1 2 3 4 5 inf 7 8 9\n"), 19, "finite"),
    ("too few values", GOOD.replace("7 8 9\n1", "7 8\n1"), 19, "has 8 values, expected 9"),
    ("too many values", GOOD.replace("7 8 9\n1", "7 8 9 10\n1"), 19, "has 10 values, expected 9"),
    ("last line too long", GOOD.replace("9.5", "9.5 1"), 20, "has 10 values"),
]


@pytest.mark.parametrize(("name", "text", "line", "pattern"), CASES, ids=[c[0] for c in CASES])
def test_bad_input_names_file_line_and_expectation(tmp_path, name, text, line, pattern):
    with pytest.raises(BVHError) as info:
        _read(tmp_path, text)
    message = str(info.value)
    assert str(tmp_path / "bad.bvh") in message
    assert re.search(pattern, message), message
    if line is not None:
        assert f"line {line}:" in message


def test_missing_file_is_a_bvh_error(tmp_path):
    with pytest.raises(BVHError, match="cannot read"):
        read_bvh(tmp_path / "nope.bvh")


def test_frame_count_mismatch_warns_and_keeps_all(tmp_path):
    with pytest.warns(BVHWarning, match="declares 5 frames but 2"):
        motion, _ = _read(tmp_path, GOOD.replace("Frames: 2", "Frames: 5"))
    assert motion.n_frames == 2


def test_cut_last_line_warns_and_is_dropped(tmp_path):
    with pytest.warns(BVHWarning, match="line 20: last motion line is cut short"):
        motion, _ = _read(tmp_path, GOOD.replace("7 8 9.5\n", "7"))
    assert motion.n_frames == 1


def test_crlf_and_tabs_are_read(tmp_path):
    text = GOOD.replace("\n", "\r\n").replace("1 2 3", "1\t2\t3")
    motion, _ = _read(tmp_path, text)
    assert np.allclose(motion.frames[0], np.arange(1, 10))


def test_uneven_spacing_uses_general_reader(tmp_path):
    motion, _ = _read(tmp_path, GOOD.replace("1 2 3 4 5 6 7 8 9\n", "  1 2    3 4 5 6 7 8 9   \n"))
    assert np.allclose(motion.frames[0], np.arange(1, 10))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_random_corruptions_give_bvh_error_or_motion(data):
    raw = bytearray(GOOD.encode())
    for _ in range(data.draw(st.integers(1, 4))):
        kind = data.draw(st.sampled_from(["flip", "delete", "insert", "truncate"]))
        pos = data.draw(st.integers(0, max(0, len(raw) - 1)))
        if kind == "flip" and raw:
            raw[pos] = data.draw(st.integers(0, 255))
        elif kind == "delete" and raw:
            del raw[pos:pos + data.draw(st.integers(1, 8))]
        elif kind == "insert":
            raw[pos:pos] = data.draw(st.sampled_from([b"{", b"}", b" x ", b"\n", b"nan", b"-",
                                                      b"\x00", b"\xff", b"JOINT", b"1e999"]))
        else:
            del raw[pos:]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BVHWarning)
        try:
            motion = parse_bvh(bytes(raw), source="fuzz.bvh")
        except BVHError as exc:
            assert str(exc).startswith("fuzz.bvh: ")
            return
    assert motion.frames.shape[1] == sum(len(c) for c in motion.channels)
    assert np.isfinite(motion.frames).all()
    motion.positions()  # a motion that reads must also pose
