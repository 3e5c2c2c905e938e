"""Foot contacts, foot locking and the skate metric on hand-made clips with known answers."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import build_small_data, numpy_vector_features

from pipeline.contacts import detect_contacts, runs, skate
from pipeline.ik import swings, two_bone
from pipeline.synth.rig import INDEX, Performer, motion_from_channels
from planner.footlock import Leg, lock_feet, lock_weights, pace_steps, pelvis_drop

ROOT = Path(__file__).resolve().parents[1]
PARAMS = yaml.safe_load((ROOT / "params.yaml").read_text())
FEET = PARAMS["export"]["feet"]
FPS = 60.0
LEGS = [Leg(INDEX["LeftHip"], INDEX["LeftKnee"], INDEX["LeftAnkle"], INDEX["LeftToe"]),
        Leg(INDEX["RightHip"], INDEX["RightKnee"], INDEX["RightAnkle"], INDEX["RightToe"])]


def sliding_clip(n: int = 120, speed: float = 0.3, turn_deg: float = 0.0, bend: float = 20.0,
                 toe_out_deg: float = 0.0):
    """A performer in a soft-kneed stance whose whole body glides forward at ``speed`` m/s
    (and turns by ``turn_deg`` over the clip): what a stitching correction does to a foot
    the capture had planted."""
    perf = Performer("A", 1.0)
    t = np.arange(n) / FPS
    root = np.column_stack([np.zeros(n), np.full(n, 0.93), speed * t])
    euler = np.zeros((n, len(INDEX), 3))  # (Z, X, Y) per joint
    euler[:, INDEX["Hips"], 2] = np.linspace(0.0, turn_deg, n)
    for side in ("Left", "Right"):
        euler[:, INDEX[f"{side}Hip"], 1] = -bend  # thigh forward
        euler[:, INDEX[f"{side}Knee"], 1] = 2 * bend  # shin back: the knee bends forward
        euler[:, INDEX[f"{side}Ankle"], 1] = -bend
        euler[:, INDEX[f"{side}Ankle"], 2] = toe_out_deg if side == "Left" else -toe_out_deg
    return motion_from_channels(perf, root, euler, 1.0 / FPS)


def knee_side(motion, leg: Leg) -> np.ndarray:
    """The knee's offset from the hip-ankle line along the body's forward direction."""
    p = motion.positions()
    hip, knee, ankle = p[:, leg.hip], p[:, leg.knee], p[:, leg.ankle]
    axis = (ankle - hip) / np.linalg.norm(ankle - hip, axis=1, keepdims=True)
    off = (knee - hip) - np.sum((knee - hip) * axis, axis=1, keepdims=True) * axis
    forward = p[:, leg.toe] - p[:, leg.ankle]
    forward[:, 1] = 0.0
    return np.sum(off * forward, axis=1)


@pytest.mark.parametrize("turn_deg", [0.0, 25.0])
@pytest.mark.parametrize("where", ["start", "mean"])
def test_a_locked_foot_holds_within_a_millimetre_and_the_knee_does_not_flip(turn_deg, where):
    clip = sliding_clip(speed=0.12, turn_deg=turn_deg)
    contacts = np.zeros((clip.n_frames, 2), dtype=bool)
    contacts[20:100, 0] = True  # the left foot is planted for 80 frames (1.33 s)
    locked = lock_feet(clip, LEGS, contacts, 1, {**FEET, "anchor": where})
    before, after = clip.positions() / 100.0, locked.positions() / 100.0
    toe, ankle = INDEX["LeftToe"], INDEX["LeftAnkle"]
    held = after[20:100, toe][:, [0, 2]]
    assert np.abs(held - held[0]).max() < 1e-3  # metres: the lock holds within 1 mm
    # Where the contact began, or the middle of where the clip had the toe over it.
    place = before[20, toe, [0, 2]] if where == "start" else before[20:100, toe][:, [0, 2]].mean(0)
    assert np.abs(held[0] - place).max() < 1e-6
    # Heights are the clip's own, the foot keeps its heading, the body keeps gliding.
    assert np.abs(after[20:100, [toe, ankle], 1] - before[20:100, [toe, ankle], 1]).max() < 1e-3
    heading = np.arctan2(*(after[20:100, toe] - after[20:100, ankle])[:, [0, 2]].T)
    assert np.ptp(heading) < 1e-3
    assert np.allclose(after[:, INDEX["Head"], [0, 2]], before[:, INDEX["Head"], [0, 2]])
    # The knee stays on the side it bends to (forward, over the toes) at every frame, and
    # never jumps: it moves no more than the leg's ends do, give or take 5 mm.
    def step(j):
        return np.linalg.norm(np.diff(after[:, j], axis=0), axis=1)

    ends = np.maximum(step(INDEX["LeftHip"]), step(ankle))
    assert (step(INDEX["LeftKnee"]) <= ends + 0.005).all()
    side = knee_side(locked, LEGS[0])
    assert (side > 1.0).all() and (knee_side(clip, LEGS[0]) > 0).all()
    # The right foot, never in contact, and frames outside the lock and its blends: untouched.
    blend = round(FEET["blend_s"] * FPS)
    outside = np.r_[0:20 - blend, 100 + blend:clip.n_frames]
    assert np.array_equal(locked.frames[outside], clip.frames[outside])
    assert np.allclose(after[:, INDEX["RightToe"]], before[:, INDEX["RightToe"]])


@pytest.mark.parametrize("bend", [3.0, 10.0])
def test_a_nearly_straight_knee_stays_where_the_clip_has_it(bend):
    # The thigh lies almost along the hip-ankle line; that must not hand the bend direction
    # to the fallback (the toes, turned out here): the knee jumped 8 cm that way once.
    clip = sliding_clip(speed=0.05, bend=bend, toe_out_deg=45.0)
    contacts = np.zeros((clip.n_frames, 2), dtype=bool)
    contacts[20:100, 0] = True
    before = clip.positions() / 100.0
    locked = lock_feet(clip, LEGS, contacts, 1, {**FEET, "anchor": "start"})
    after = locked.positions() / 100.0
    knee = INDEX["LeftKnee"]
    # Where the lock barely acts (its fade-in), the knee is where the clip has it.
    blend = round(FEET["blend_s"] * FPS)
    assert np.abs(after[20 - blend:21, knee] - before[20 - blend:21, knee]).max() < 2e-3
    # No jump (a straightening leg moves its knee fastest: ~1 cm a frame here).
    assert np.linalg.norm(np.diff(after[:, knee], axis=0), axis=1).max() < 0.02
    assert np.abs(after[20:100, INDEX["LeftToe"], 2] - before[20, INDEX["LeftToe"], 2]).max() < 1e-3


def test_the_lock_fades_in_and_out_without_a_jump():
    clip = sliding_clip(speed=0.3)
    contacts = np.zeros((clip.n_frames, 2), dtype=bool)
    contacts[30:80, 0] = True
    after = lock_feet(clip, LEGS, contacts, 1, {**FEET, "anchor": "start"}).positions() / 100.0
    toe_speed = np.linalg.norm(np.diff(after[:, INDEX["LeftToe"], [0, 2]], axis=0), axis=1) * FPS
    # Catching up after the lock (the 5 cm the body glided on) is spread over the blend.
    blend = round(FEET["blend_s"] * FPS)
    # The lock eases in (the toe slows to a stop instead of halting from 0.3 m/s) ...
    assert toe_speed[:30].max() < 0.6 and toe_speed[29] < 0.1 and toe_speed[30:79].max() < 1e-3
    catch_up = 0.3 * 50 / FPS / (blend + 1)  # m per frame if spread evenly
    assert toe_speed[79:].max() < 2.5 * catch_up * FPS
    # Held at the middle of its drift, the foot moves half as far on either side.
    after = lock_feet(clip, LEGS, contacts, 1, FEET).positions() / 100.0
    toe_speed = np.linalg.norm(np.diff(after[:, INDEX["LeftToe"], [0, 2]], axis=0), axis=1) * FPS
    assert toe_speed[30:79].max() < 1e-3
    assert max(toe_speed[:30].max(), toe_speed[79:].max()) < 2.5 * catch_up / 2 * FPS + 0.3


def test_the_pelvis_lowers_only_as_much_as_a_held_foot_needs():
    clip = sliding_clip(n=120, speed=0.2)  # the body glides 0.3 m over a planted foot
    contacts = np.zeros((clip.n_frames, 2), dtype=bool)
    contacts[10:100, 0] = True
    locked = lock_feet(clip, LEGS, contacts, 1, {**FEET, "anchor": "start"})
    before, after = clip.positions() / 100.0, locked.positions() / 100.0
    drop = before[:, 0, 1] - after[:, 0, 1]
    assert drop.min() >= 0 and drop[:20].max() < 1e-9  # no drop while the leg reaches
    assert 0.005 < drop.max() < 0.05  # lowered where the leg would be over-stretched ...
    leg = (np.linalg.norm(before[0, INDEX["LeftKnee"]] - before[0, INDEX["LeftHip"]])
           + np.linalg.norm(before[0, INDEX["LeftAnkle"]] - before[0, INDEX["LeftKnee"]]))
    reach = np.linalg.norm(after[10:100, INDEX["LeftAnkle"]] - after[10:100, INDEX["LeftHip"]],
                           axis=1)
    assert reach.max() <= FEET["max_extension"] * leg + 1e-3  # ... enough to keep the knee soft
    held = after[10:100, INDEX["LeftToe"]][:, [0, 2]]
    assert np.abs(held - held[0]).max() < 1e-3


def test_a_foot_held_at_the_clips_own_reach_lowers_nothing():
    """Where the clip's leg is straighter than ``max_extension`` and the foot is held where
    the clip has it, the hip is exactly at reach: rounding's sign must not lower the body
    (it did on some frames, and the IK that followed gave other bytes on another CPU)."""
    rng = np.random.default_rng(5)
    n = 2000
    hips = rng.normal([0.0, 93.0, 0.0], 5.0, (n, 3))
    down = np.column_stack([rng.normal(0, 10, n), -rng.uniform(80, 90, n), rng.normal(0, 10, n)])
    ankles = hips + down
    natural = np.linalg.norm(down, axis=1)
    legs = natural / 0.995  # nearly straight: the clip reaches further than 0.97 of the leg
    drop = pelvis_drop(hips[None], ankles[None], legs[None], np.ones((1, n)), 0.97, 6,
                       natural[None])
    assert np.array_equal(drop, np.zeros(n))
    farther = ankles - [0.0, 0.5, 0.0]  # half a centimetre lower than the clip reaches
    drop = pelvis_drop(hips[None], farther[None], legs[None], np.ones((1, n)), 0.97, 0,
                       natural[None])
    assert np.all(drop > 0.4) and np.all(drop < 0.6)


def test_the_lowering_is_exactly_nothing_once_its_smoothing_window_has_passed():
    """The smoothing is a running sum: after some lowered stretches it left rounding of
    either sign on every frame that followed, and a positive one sent those frames through
    the IK (which frames did hung on the CPU's vector kernels, so the BVH's bytes did too)."""
    rng = np.random.default_rng(1)
    smooth, starts = 6, np.arange(100, 12_000, 120)
    n = int(starts[-1]) + 200
    hips = np.tile([0.0, 100.0, 0.0], (n, 1))
    short = np.zeros(n)  # how far each held foot is beyond the leg's reach, cm
    for a in starts:  # a hundred stretches of 5-40 frames, 0.1-10 cm out of reach
        length = int(rng.integers(5, 40))
        short[a:a + length] = rng.uniform(0.1, 10.0, length)
    reach = 80.0
    targets = hips - np.column_stack([np.zeros(n), reach + short, np.zeros(n)])
    legs = np.full(n, reach / 0.97)
    drop = pelvis_drop(hips[None], targets[None], legs[None], np.ones((1, n)), 0.97, smooth)
    near = np.convolve(short > 0, np.ones(4 * smooth + 1), mode="same") > 0
    assert np.all(drop[short > 0] >= short[short > 0] - 1e-9)  # never short of the need
    assert np.array_equal(drop[~near], np.zeros((~near).sum()))


def test_swings_reach_the_target_on_any_rig_and_two_bone_is_unchanged():
    rng = np.random.default_rng(3)
    n = 50
    hip = rng.normal(0, 0.1, (n, 3))
    target = hip + np.column_stack([rng.normal(0, 0.1, n), np.full(n, -0.7), rng.normal(0, 0.1, n)])
    pole = np.tile([0.0, 0.0, 1.0], (n, 1))
    knee = hip + np.array([0.0, -0.43, 0.1])
    ankle = knee + np.array([0.0, -0.42, -0.05])
    turn_up, turn_low, new_knee = swings(hip, knee, ankle, target, pole)
    end = new_knee + np.einsum("fij,fj->fi", turn_low @ turn_up, ankle - knee)
    assert np.allclose(end, target, atol=1e-9)
    assert np.allclose(new_knee, hip + np.einsum("fij,fj->fi", turn_up, knee - hip))
    # The generator's solve on the same limb puts the knee at the same place.
    g_thigh, _, _ = two_bone(hip, target, pole, float(np.linalg.norm(knee[0] - hip[0])),
                             float(np.linalg.norm(ankle[0] - knee[0])),
                             np.broadcast_to(np.eye(3), (n, 3, 3)))
    thigh = -g_thigh[:, :, 1] * np.linalg.norm(knee[0] - hip[0])
    assert np.allclose(hip + thigh, new_knee, atol=1e-9)


def test_contacts_need_low_and_still_with_hysteresis_and_a_minimum_length():
    n = 120
    feet = np.zeros((n, 4, 3))
    feet[:, [0, 2], 1] = 0.07  # ankles 7 cm up, toes on the floor
    feet[:, 2:, 0] = 0.3  # the right foot stands still the whole time
    lift = np.zeros(n)
    lift[40:60] = 0.12  # the left foot steps: up ...
    lift[60:64] = 0.0  # ... touches down for 4 frames (shorter than min_contact_s) ...
    lift[64:80] = 0.12  # ... and up again
    lift[90:100] = 0.04  # hovers between the two thresholds: still in contact
    feet[:, :2, 1] += lift[:, None]
    feet[40:80, :2, 2] = np.linspace(0, 0.3, 40)[:, None]
    feet[80:, :2, 2] = 0.3
    c = detect_contacts(feet, 1 / FPS, FEET)
    assert c[:, 1].all()
    assert c[:38, 0].all() and not c[41:80, 0].any() and c[84:, 0].all()
    moving = feet.copy()
    moving[:, :, 0] += np.arange(n)[:, None] * 1.0 / FPS  # 1 m/s along the floor
    assert not detect_contacts(moving, 1 / FPS, FEET).any()


def test_the_skate_metric_weighs_sliding_by_closeness_to_the_floor():
    n = 61
    slide = np.zeros((n, 4, 3))
    slide[:, :, 2] = np.arange(n)[:, None] * 0.5 / FPS  # 0.5 m/s on the floor
    s = skate([slide], 1 / FPS, 0.03)
    assert s.skate_mps == pytest.approx(0.5) and s.contact_speed_p95 == pytest.approx(0.5)
    half = slide.copy()
    half[:, :, 1] = 0.015  # half way to H: weight 2 - sqrt(2)
    assert skate([half], 1 / FPS, 0.03).skate_mps == pytest.approx(0.5 * (2 - 2**0.5))
    high = slide.copy()
    high[:, :, 1] = 0.05
    assert skate([high], 1 / FPS, 0.03).skate_mps == 0.0
    still = np.zeros((n, 4, 3))
    assert skate([still, slide], 1 / FPS, 0.03).skate_mps == pytest.approx(0.25)


def test_lock_weights_fade_over_the_blend_and_cross_between_close_locks():
    c = np.zeros(40, dtype=bool)
    c[5:15] = c[20:30] = True
    total, locks = lock_weights(c, 3, 2)
    assert [(a, b) for a, b, _ in locks] == [(5, 15), (20, 30)]
    (*_, w1), (*_, w2) = locks
    assert (w1[5:15] == 1).all() and (w2[20:30] == 1).all() and total[0] == 0
    assert 0 < w1[15] < 1 and w1[15] > w1[16] > w1[17] and w1[18] == 0 and w2[17] > 0
    assert np.all(total <= 1.0) and np.allclose(total[15:20], np.minimum(w1 + w2, 1)[15:20])
    c[16:18] = True  # a 2-frame contact is shorter than the minimum: no lock
    assert len(lock_weights(c, 3, 3)[1]) == 2
    close = np.zeros(20, dtype=bool)
    close[2:8] = close[10:16] = True  # fades overlap: scaled to sum to one
    total, locks = lock_weights(close, 4, 2)
    assert np.allclose(total[2:16], 1.0) and 0 < locks[0][2][9] < 1


def test_the_foot_crosses_between_two_close_locks_without_a_jump():
    clip = sliding_clip(speed=0.3)
    contacts = np.zeros((clip.n_frames, 2), dtype=bool)
    contacts[20:50, 0] = contacts[54:90, 0] = True  # two contacts 4 frames apart
    after = lock_feet(clip, LEGS, contacts, 1, FEET).positions() / 100.0
    toe_speed = np.linalg.norm(np.diff(after[:, INDEX["LeftToe"], [0, 2]], axis=0), axis=1) * FPS
    # The 15 cm the body glid during the first lock are made up over the crossing (4 frames
    # and the fades: about 2.3 m/s on average), not in one frame (9 m/s).
    assert toe_speed.max() < 3.5


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return build_small_data(tmp_path_factory.mktemp("feet"), takes=1, seconds=30,
                            through="graph")


def test_bouts_hold_their_feet_and_report_skating(data):
    from planner.bouts import BoutSpec, play
    from planner.export import stitch_bout

    bout = play(BoutSpec("feet", "long", "short", 10.0, 3), data / "curated", PARAMS["planner"])
    free = stitch_bout(bout, data / "raw", data / "curated", 0.1, feet={**FEET, "lock": False})
    held = stitch_bout(bout, data / "raw", data / "curated", 0.1, feet=FEET)
    for f in "AB":
        loose, firm = free[f].feet, held[f].feet
        assert loose["source"] == firm["source"] and firm["locked"]
        assert firm["bout"]["skate_mps"] < 0.5 * loose["bout"]["skate_mps"]
        assert firm["bout"]["contact_speed_p95"] <= 1.1 * firm["source"]["contact_speed_p95"]
        assert firm["bout"]["contact_speed_p50"] <= firm["source"]["contact_speed_p50"]
        # Only the legs and the root's height change.
        changed = np.flatnonzero((held[f].motion.frames != free[f].motion.frames).any(axis=0))
        legs = [c for j in ("Hip", "Knee", "Ankle") for side in ("Left", "Right")
                for c in range(held[f].motion.channel_offsets[INDEX[side + j]],
                               held[f].motion.channel_offsets[INDEX[side + j] + 1])]
        assert set(changed.tolist()) <= set(legs) | {1}


def test_a_foot_moving_between_two_contacts_steps_over_the_floor():
    clip = sliding_clip(speed=0.6)
    contacts = np.zeros((clip.n_frames, 2), dtype=bool)
    contacts[20:50, 0] = contacts[56:90, 0] = True  # a 6-frame gap; 30 cm glid meanwhile
    before = clip.positions() / 100.0
    unpaced = {**FEET, "step_speed_mps": 100.0}  # the gap as the contacts leave it
    after = lock_feet(clip, LEGS, contacts, 1, unpaced, 0.01).positions() / 100.0
    toe = INDEX["LeftToe"]
    rise = after[50:56, toe, 1] - before[50:56, toe, 1]
    # Half way through the gap the toe is up by the full lift (the foot travels > 2 x lift).
    assert rise.max() == pytest.approx(FEET["swing_lift_m"] * np.sin(np.pi * 3 / 7), abs=1e-3)
    assert (rise > 0).all() and np.allclose(after[20:50, toe, 1], before[20:50, toe, 1])


def test_the_experiments_report_skating_per_matchup(data):
    from planner.bouts import experiments_frame, run_experiments

    params = {**PARAMS, "experiments": {**PARAMS["experiments"], "bouts": 2, "seconds": 4,
                                        "matchups": {"long_vs_short": ["long", "short"]}}}
    report = run_experiments(data / "curated", params, raw=data / "raw")
    m = report["matchups"]["long_vs_short"]
    assert all(set(b["feet"]) == {"A", "B"} for b in m["per_bout"])
    feet = m["feet"]
    assert feet["bout_contact_speed_p95"] > 0 and feet["source_contact_speed_p95"] > 0
    ratios = [b["feet"][f]["bout"]["contact_speed_p95"] / b["feet"][f]["source"]["contact_speed_p95"]
              for b in m["per_bout"] for f in "AB"]
    assert feet["worst_p95_ratio"] == pytest.approx(max(ratios), abs=2e-3)
    assert "feet" not in experiments_frame(report).columns
    assert "feet" not in run_experiments(data / "curated", params)["matchups"]["long_vs_short"]


def test_a_far_step_between_two_locks_gets_the_time_a_step_takes():
    n = 100
    toe = np.zeros((n, 3))
    toe[50:, 2] = 0.3  # the clip's foot jumps 30 cm between two contacts 2 frames apart
    heading = np.zeros(n)
    contact = np.zeros(n, dtype=bool)
    contact[10:49] = contact[51:90] = True
    paced = pace_steps(contact, toe, heading, 6, 0.0201)  # ~2 cm a frame: 15 frames needed
    held = runs(paced)
    assert len(held) == 2 and held[1][0] - held[0][1] == 15
    assert held[0][0] == 10 and held[1][1] == 90  # only the ends facing the step move
    assert np.array_equal(pace_steps(contact, toe, heading, 6, 0.2), contact)  # time enough
    short = np.zeros(n, dtype=bool)
    short[40:49] = short[51:58] = True  # locks too short to give 13 frames: they give what
    held = runs(pace_steps(short, toe, heading, 6, 0.02))  # they can, never under 6 frames
    assert [b - a for a, b in held] == [6, 6]


def test_two_locks_a_frame_apart_that_hold_the_foot_in_one_place_become_one():
    n = 60
    toe = np.zeros((n, 3))
    toe[30:, 2] = 0.01  # 1 cm apart: no step
    contact = np.zeros(n, dtype=bool)
    contact[5:29] = contact[30:55] = True  # a 1-frame gap, as at a junction of two clips
    assert runs(pace_steps(contact, toe, np.zeros(n), 6, 0.02, merge=0.03)) == [(5, 55)]
    toe[30:, 2] = 0.1  # 10 cm apart: a real step, given its time instead
    held = runs(pace_steps(contact, toe, np.zeros(n), 6, 0.0201, merge=0.03))
    assert len(held) == 2 and held[1][0] - held[0][1] == 5


def test_a_held_toe_never_sinks_below_where_it_was_planted():
    clip = sliding_clip(speed=0.1)
    clip.frames[50:60, 1] -= 2.0  # a junction's blend drops the body 2 cm for a moment
    contacts = np.zeros((clip.n_frames, 2), dtype=bool)
    contacts[20:100, 0] = True
    before = clip.positions() / 100.0
    after = lock_feet(clip, LEGS, contacts, 1, FEET).positions() / 100.0
    toe = INDEX["LeftToe"]
    planted = np.median(before[20:100, toe, 1])
    assert before[50:60, toe, 1].max() < planted - 0.015  # the clip's toe goes through ...
    assert after[20:100, toe, 1].min() >= planted - 1e-6  # ... the held one does not
    assert np.allclose(after[20:50, toe, 1], before[20:50, toe, 1])  # elsewhere: its own


_BVH_BYTES = """
import hashlib, sys, yaml
from pathlib import Path
from planner.bouts import BoutSpec, play, write_bout
params, data, out = yaml.safe_load(open(sys.argv[1])), Path(sys.argv[2]), Path(sys.argv[3])
pairs = [("outboxer", "infighter"), ("long", "short"), ("infighter", "infighter")]
for k, (a, b) in enumerate(pairs):
    bout = play(BoutSpec(f"b{k}", a, b, 30.0, 2 + k), data / "curated", params["planner"])
    write_bout(bout, out / f"b{k}", data / "raw", data / "curated", 0.1)
    for f in ("A.bvh", "B.bvh"):
        print(k, f, hashlib.md5((out / f"b{k}" / f).read_bytes()).hexdigest())
"""


def test_a_bouts_bvh_is_the_same_bytes_with_numpys_vector_kernels_off(data, tmp_path):
    """The feet's IK ran on frames picked by rounding's sign, which numpy's AVX-512, AVX2 and
    baseline kernels leave differently: the default tables' outboxer bout's B.bvh differed.
    (These small tables happen not to hit that case; the pelvis tests above pin it.)"""
    import subprocess
    import sys

    extra = numpy_vector_features()
    if not extra:
        pytest.skip("this CPU has no vector units beyond numpy's baseline to switch off")
    runs = [subprocess.run([sys.executable, "-c", _BVH_BYTES, str(ROOT / "params.yaml"),
                            str(data), str(tmp_path / name)], capture_output=True, text=True,
                           check=True, env={**os.environ, **env}, cwd=ROOT).stdout
            for name, env in (("simd", {}), ("baseline", {"NPY_DISABLE_CPU_FEATURES":
                                                          " ".join(extra)}))]
    assert runs[0].count("\n") == 6 and runs[0] == runs[1]
