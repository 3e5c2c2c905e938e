"""Property tests (hypothesis): random damage to the real captures, random take.yaml
documents and random annotation-store commands raise nothing but the project's own error
(or a warning), and never hang (issue #15)."""

from __future__ import annotations

import math
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pipeline.bvh import BVHError, BVHWarning, parse_bvh
from pipeline.label_store import Edit, LabelStore, LabelStoreError, LabelStoreWarning
from pipeline.take import TakeError, load_take
from tests.conftest import REAL

FAST = settings(max_examples=40, deadline=2000, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
_RAW: dict[str, bytes] = {}


def _real(name: str) -> bytes:
    if name not in _RAW:
        _RAW[name] = (REAL / name).read_bytes()
    return _RAW[name]


TOKENS = [b"{", b"}", b"ROOT", b"JOINT", b"End", b"Site", b"OFFSET", b"CHANNELS", b"MOTION",
          b"Frames:", b"Frame Time:", b"Xrotation", b"Yposition", b"nan", b"-inf", b"1e308",
          b"-", b"0", b"3", b"\x00", b"\xff\xfe", b"\xef\xbb\xbf", b"\t", b"\r", b"\r\n", b" ",
          b"\n", b"   ", b"x"]


@st.composite
def damaged(draw, names: tuple[str, ...]) -> bytes:
    """A real capture with a few of its tokens dropped, doubled or replaced, its spacing and
    line ends changed here and there, or cut short."""
    raw = _real(draw(st.sampled_from(names)))
    lines = raw.split(b"\n")
    for _ in range(draw(st.integers(1, 5))):
        kind = draw(st.sampled_from(["drop", "double", "replace", "insert", "space", "ending",
                                     "truncate", "line"]))
        # Most damage lands in the header, where a token's meaning changes most.
        k = draw(st.one_of(st.integers(0, min(200, len(lines) - 1)),
                           st.integers(0, len(lines) - 1)))
        words = lines[k].split(b" ")
        i = draw(st.integers(0, max(0, len(words) - 1)))
        if kind == "drop" and words:
            del words[i]
        elif kind == "double" and words:
            words.insert(i, words[i])
        elif kind == "replace" and words:
            words[i] = draw(st.sampled_from(TOKENS))
        elif kind == "insert":
            words.insert(i, draw(st.sampled_from(TOKENS)))
        elif kind == "space":
            words = [draw(st.sampled_from([b"", b" ", b"\t", b"  "])) + w for w in words]
        elif kind == "ending":
            lines[k] = lines[k] + draw(st.sampled_from([b"\r", b" \r", b"\t"]))
            continue
        elif kind == "line":
            del lines[k]
            continue
        else:
            cut = draw(st.integers(0, len(raw)))
            return b"\n".join(lines)[:cut]
        lines[k] = b" ".join(words)
    if draw(st.booleans()):
        return b"\n".join(lines)
    return b"\r".join(lines) if draw(st.booleans()) else b"\r\n".join(lines)


def _read_or_error(data: bytes) -> None:
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BVHWarning)  # warnings are allowed; nothing else
        try:
            motion = parse_bvh(data, source="damaged.bvh")
        except BVHError as exc:
            assert str(exc).startswith("damaged.bvh: ") and "\n" not in str(exc)
            return
        positions = motion.positions()
    assert np.isfinite(positions).all()
    assert np.abs(motion.frames).max(initial=0) <= 1e7
    assert time.perf_counter() - t0 < 5.0


@FAST
@given(data=damaged(("dataset-1_punch_normal_001.bvh", "dataset-1_kick_normal_001.bvh")))
def test_damaged_bandai_files_read_or_raise_bvh_error(data):
    _read_or_error(data)


@settings(max_examples=15, deadline=5000, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(data=damaged(("Boxing_Toes.bvh",)))
def test_damaged_boxing_file_reads_or_raises_bvh_error(data):
    _read_or_error(data)


# -- take.yaml

FIELDS = ["fighters", "units", "skeleton", "fps", "source", "synthetic", "A", "B", "file",
          "translate", "yaw_deg", "root", "other"]
scalars = st.one_of(st.none(), st.booleans(), st.integers(-5, 5), st.floats(allow_nan=True),
                    st.sampled_from(["A.bvh", "B.bvh", "missing.bvh", "", "auto", "cm", "m",
                                     "furlongs", "../A.bvh", "A"]))
documents = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4),
    st.dictionaries(st.sampled_from(FIELDS), inner, max_size=5)), max_leaves=20)


@st.composite
def take_documents(draw):
    """Mostly near-valid documents (so the checks deep inside are reached), some anything."""
    if draw(st.booleans()):
        return draw(documents)
    fighter = st.fixed_dictionaries({"file": st.sampled_from(["A.bvh", "B.bvh", "nope.bvh", 3])},
                                    optional={"translate": documents, "yaw_deg": scalars,
                                              "root": scalars})
    return draw(st.fixed_dictionaries({"fighters": st.fixed_dictionaries({"A": fighter,
                                                                          "B": fighter})},
                                      optional={"units": scalars, "skeleton": scalars,
                                                "fps": scalars}))


@pytest.fixture(scope="module")
def take_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("take")
    for name in ("A.bvh", "B.bvh"):
        (folder / name).write_bytes(_real("dataset-1_punch_normal_001.bvh"))
    return folder


@FAST
@given(doc=take_documents(), raw_text=st.one_of(st.none(), st.binary(max_size=60)))
def test_random_take_yaml_is_a_take_or_a_take_error(take_folder: Path, doc, raw_text):
    path = take_folder / "take.yaml"
    if raw_text is not None:
        path.write_bytes(raw_text)
    else:
        path.write_text(yaml.safe_dump(doc))
    try:
        take = load_take(take_folder)
    except TakeError as exc:
        assert str(exc).startswith(str(path)) and "\n" not in str(exc)
        return
    assert sorted(take.fighters) == ["A", "B"] and take.units in ("auto", "m", "cm", "mm", "inch")
    for spec in take.fighters.values():
        assert spec.file.is_file() and all(math.isfinite(v) for v in spec.translate)
    assert take.fps is None or 0 < take.fps <= 1000


# -- the annotation store

times = st.one_of(st.floats(-5, 200), st.sampled_from([math.inf, -math.inf, math.nan, 1e300,
                                                      0.0, 90.0]))
edits = st.builds(Edit, st.sampled_from(["t1", "t2", "", " "]),
                  st.sampled_from(["A", "B", "C", ""]), times, times,
                  st.sampled_from(["label", "verify", "undo", "rename"]),
                  st.one_of(st.none(), st.sampled_from(["jab", "  cross ", "", "x" * 70, "1",
                                                        "2", "-3", "abc"])))


@settings(max_examples=25, deadline=4000, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(commands=st.lists(st.tuples(st.lists(edits, min_size=1, max_size=3),
                                   st.sampled_from(["ann", "", "bob"]),
                                   st.integers(-1, 6)), max_size=8))
def test_random_store_commands_save_or_refuse_and_reads_never_fail(tmp_path_factory, commands):
    store = LabelStore(tmp_path_factory.mktemp("store") / "labels.sqlite")
    saved = 0
    for batch, who, base in commands:
        try:
            store.save(batch, annotator=who, base_revision=base, take_seconds=90.0)
            saved += len(batch)
        except LabelStoreError as exc:
            assert "\n" not in str(exc)
    assert len(store.events()) == saved
    with warnings.catch_warnings():
        warnings.simplefilter("error", LabelStoreWarning)  # nothing unusable got in
        current = store.current_labels()
    assert np.isfinite(current[["start_t", "end_t"]].to_numpy(float)).all()
    assert ((current["start_t"] >= 0) & (current["end_t"] <= 90.0)
            & (current["end_t"] > current["start_t"])).all()
