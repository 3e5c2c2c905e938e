"""take.yaml validation, compose on the real captures, and ingest to Parquet."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

from pipeline.bvh import BVHError, BVHWarning, read_bvh, write_bvh
from pipeline.compose import compose
from pipeline.ingest import ingest, load_fighters
from pipeline.schemas import FRAMES_SCHEMA
from pipeline.skeleton import CANONICAL_JOINTS
from pipeline.take import TakeError, load_take

PUNCH = "dataset-1_punch_normal_001.bvh"
KICK = "dataset-1_kick_normal_001.bvh"


@pytest.fixture()
def composed(real_dir, tmp_path):
    raw = tmp_path / "raw"
    compose(real_dir / KICK, real_dir / PUNCH, raw / "kick_punch", distance=2.2)
    return raw


def _take_yaml(folder, doc):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "take.yaml").write_text(yaml.safe_dump(doc))
    return folder


@pytest.mark.parametrize(("doc", "field"), [
    ({"fighters": {"A": {"file": "A.bvh"}}}, "fighters"),
    ({"fighters": {"A": {"file": "A.bvh"}, "B": {"file": "missing.bvh"}}}, "fighters.B.file"),
    ({"fighters": {"A": {"file": "A.bvh", "translate": [0, 1]}, "B": {"file": "A.bvh"}}},
     "fighters.A.translate"),
    ({"fighters": {"A": {"file": "A.bvh", "yaw_deg": "left"}, "B": {"file": "A.bvh"}}},
     "fighters.A.yaw_deg"),
    ({"fighters": {"A": {"file": "A.bvh"}, "B": {"file": "A.bvh"}}, "units": "furlong"}, "units"),
    ({"fighters": {"A": {"file": "A.bvh"}, "B": {"file": "A.bvh"}}, "fps": -3}, "fps"),
    ({"fighters": {"A": {"file": "A.bvh", "colour": 1}, "B": {"file": "A.bvh"}}}, "fighters.A"),
])
def test_take_yaml_errors_name_file_and_field(tmp_path, real_dir, doc, field):
    folder = _take_yaml(tmp_path / "t1", doc)
    (folder / "A.bvh").write_bytes((real_dir / PUNCH).read_bytes())
    with pytest.raises(TakeError) as info:
        load_take(folder)
    assert str(folder / "take.yaml") in str(info.value)
    assert f"'{field}'" in str(info.value)


def test_invalid_yaml_names_the_line(tmp_path):
    folder = tmp_path / "t2"
    folder.mkdir()
    (folder / "take.yaml").write_text("fighters:\n  A: {file: A.bvh\n")
    with pytest.raises(TakeError, match=r"take.yaml: line \d+: not valid YAML"):
        load_take(folder)


def test_compose_places_pelvises_apart_and_facing(composed):
    take = load_take(composed / "kick_punch")
    fighters = load_fighters(take)
    pelvis = CANONICAL_JOINTS.index("pelvis")
    a, b = fighters["A"].positions[0, pelvis], fighters["B"].positions[0, pelvis]
    assert np.hypot(a[0] - b[0], a[2] - b[2]) == pytest.approx(2.2, abs=1e-4)
    yaw_a, yaw_b = fighters["A"].yaw_deg[0], fighters["B"].yaw_deg[0]
    assert yaw_a == pytest.approx(0.0, abs=1e-3)  # A faces +z, towards B
    assert abs((yaw_b - yaw_a) % 360 - 180) < 1e-3


def test_ingest_composed_real_pair(composed, tmp_path):
    report = ingest(composed, tmp_path / "interim")
    assert report.takes_read == 1 and not report.failed
    table = pq.read_table(tmp_path / "interim" / "frames" / "kick_punch.parquet")
    assert table.schema.names == FRAMES_SCHEMA.names
    assert table.schema.metadata[b"schema_version"] == b"1"
    df = table.to_pandas()
    # kick lasts 358 frames, punch 224 at 30 fps: both are cut to the shorter one.
    assert (df.groupby("fighter").size() == 224).all()
    assert df["t"].max() == pytest.approx(223 / 30, rel=1e-5)
    # metres, floor at y = 0, heads at a human height
    feet = df[[f"{j}_y" for j in ("l_ankle", "l_toe", "r_ankle", "r_toe")]].min(axis=1)
    lowest = feet.groupby(df["fighter"]).min()  # the floor is set over each whole capture
    assert (lowest >= -1e-9).all() and (lowest < 0.01).all()
    assert 1.1 < df["head_y"].median() < 2.0
    saved = json.loads((tmp_path / "interim" / "ingest_report.json").read_text())
    assert saved["takes_read"] == 1 and saved["frames"] == len(df)
    assert any("units guessed as cm" in w for w in saved["warnings"])


def test_ingest_resamples_to_a_common_rate(real_dir, tmp_path):
    raw = tmp_path / "raw"
    compose(real_dir / "Boxing_Toes.bvh", real_dir / PUNCH, raw / "box")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BVHWarning)
        report = ingest(raw, tmp_path / "interim")
    df = pq.read_table(tmp_path / "interim" / "frames" / "box.parquet").to_pandas()
    assert (df.groupby("fighter")["t"].apply(lambda t: np.diff(t).max()) < 0.0101).all()
    assert any("resampled" in w for w in report.warnings)
    assert any("3069" in w for w in report.warnings)  # the reader's warning reaches the report


def test_bad_take_is_reported_and_the_rest_written(composed, tmp_path):
    bad = _take_yaml(composed / "broken", {"fighters": {"A": {"file": "A.bvh"},
                                                        "B": {"file": "A.bvh"}}})
    (bad / "A.bvh").write_text("HIERARCHY\nROOT Hips\n{\n")
    out = tmp_path / "interim"
    report = ingest(composed, out)
    assert report.takes_read == 1
    assert [f["take"] for f in report.failed] == ["broken"]
    assert "cut short" in report.failed[0]["error"]
    assert (out / "frames" / "kick_punch.parquet").exists()
    assert not (out / "frames" / "broken.parquet").exists()
    with pytest.raises(BVHError):
        ingest(composed, out, strict=True)
    assert not list((out / "frames").glob(".*tmp"))  # no half-written files left behind


def test_failed_reingest_keeps_nothing_stale(composed, tmp_path):
    out = tmp_path / "interim"
    ingest(composed, out)
    (composed / "kick_punch" / "B.bvh").write_text("garbage")
    report = ingest(composed, out)
    assert report.takes_read == 0 and report.failed
    assert not (out / "frames" / "kick_punch.parquet").exists()


def test_one_file_with_two_roots_is_both_fighters(real_dir, tmp_path):
    one = read_bvh(real_dir / PUNCH)
    n = one.n_joints
    pair = type(one)(
        [f"A_{j}" for j in one.joint_names] + [f"B_{j}" for j in one.joint_names],
        np.concatenate([one.parents, np.where(one.parents < 0, -1, one.parents + n)]),
        np.concatenate([one.offsets, one.offsets]), one.channels + one.channels,
        np.concatenate([one.frames, one.frames], axis=1), one.frame_time,
        {**one.end_sites, **{k + n: v for k, v in one.end_sites.items()}})
    folder = tmp_path / "raw" / "pair"
    folder.mkdir(parents=True)
    write_bvh(pair, folder / "pair.bvh")
    _take_yaml(folder, {"fighters": {"A": {"file": "pair.bvh"},
                                     "B": {"file": "pair.bvh", "translate": [0, 0, 3],
                                           "yaw_deg": 180}}})
    fighters = load_fighters(load_take(folder))
    head = CANONICAL_JOINTS.index("head")
    a, b = fighters["A"].positions[:, head], fighters["B"].positions[:, head]
    assert np.allclose(a[:, 1], b[:, 1])  # same performer data, same heights
    assert np.allclose(b[:, [0, 2]], a[:, [0, 2]] * -1 + [0, 3], atol=1e-9)


def test_no_takes_is_a_clear_error(tmp_path):
    with pytest.raises(TakeError, match="no take folders"):
        ingest(tmp_path / "empty", tmp_path / "out")
