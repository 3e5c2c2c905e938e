"""Canonical joint mapping across rigs, units from stature, facing from hips and shoulders."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.bvh import read_bvh
from pipeline.skeleton import (
    CANONICAL_JOINTS,
    SkeletonError,
    auto_joint_map,
    facing_yaw_deg,
    guess_units,
    resolve_joint_map,
)

CMU = ("Hips LHipJoint LeftUpLeg LeftLeg LeftFoot LeftToeBase RHipJoint RightUpLeg RightLeg "
       "RightFoot RightToeBase LowerBack Spine Spine1 Neck Neck1 Head LeftShoulder LeftArm "
       "LeftForeArm LeftHand RightShoulder RightArm RightForeArm RightHand").split()
MIXAMO = ["mixamorig:" + n for n in (
    "Hips Spine Spine1 Spine2 Neck Head LeftShoulder LeftArm LeftForeArm LeftHand RightShoulder "
    "RightArm RightForeArm RightHand LeftUpLeg LeftLeg LeftFoot LeftToeBase RightUpLeg RightLeg "
    "RightFoot RightToeBase").split()]
CC = ["CC_Base_" + n for n in (
    "BoneRoot Hip Pelvis L_Thigh L_Calf L_Foot L_ToeBase R_Thigh R_Calf R_Foot R_ToeBase Waist "
    "Spine01 Spine02 NeckTwist01 NeckTwist02 Head L_Clavicle L_Upperarm L_Forearm L_Hand "
    "R_Clavicle R_Upperarm R_Forearm R_Hand").split()]


@pytest.mark.parametrize(("rig", "expected"), [
    (CMU, {"l_shoulder": "LeftArm", "l_elbow": "LeftForeArm", "l_hip": "LeftUpLeg",
           "l_knee": "LeftLeg", "r_toe": "RightToeBase", "chest": "Spine1"}),
    (MIXAMO, {"pelvis": "mixamorig:Hips", "r_shoulder": "mixamorig:RightArm",
              "chest": "mixamorig:Spine2", "l_wrist": "mixamorig:LeftHand"}),
    (CC, {"l_shoulder": "CC_Base_L_Upperarm", "r_knee": "CC_Base_R_Calf",
          "l_toe": "CC_Base_L_ToeBase", "neck": "CC_Base_NeckTwist01", "spine": "CC_Base_Waist"}),
])
def test_rig_families_map_completely(rig, expected):
    mapping = auto_joint_map(rig)
    assert set(mapping) == set(CANONICAL_JOINTS)
    for canon, name in expected.items():
        assert mapping[canon] == name


@pytest.mark.parametrize(("name", "expected"), [
    ("Boxing_Toes", {"l_shoulder": "LeftShoulder", "l_wrist": "LeftWrist", "spine": "Ab",
                     "l_toe": "LeftToes", "pelvis": "Hips"}),
    ("dataset-1_punch_normal_001", {"pelvis": "Hips", "l_shoulder": "UpperArm_L",
                                    "r_elbow": "LowerArm_R", "l_toe": "Toes_L"}),
])
def test_real_rigs_map(real_dir, name, expected):
    motion = read_bvh(real_dir / f"{name}.bvh")
    mapping = auto_joint_map(motion.joint_names)
    assert set(mapping) == set(CANONICAL_JOINTS)
    for canon, joint in expected.items():
        assert mapping[canon] == joint


def test_unmappable_rig_lists_missing_and_present():
    rig = ["Hips", "Spine", "Head", "Gizmo"]
    with pytest.raises(SkeletonError) as info:
        resolve_joint_map(rig, source="odd.bvh")
    msg = str(info.value)
    assert msg.startswith("odd.bvh:")
    assert "l_wrist" in msg and "r_toe" in msg and "pelvis," not in msg.split("missing")[1][:8]
    assert "Gizmo" in msg


def test_joint_map_override_wins_and_is_checked():
    rig = list(CMU) + ["LeftHandIndex1"]
    index = resolve_joint_map(rig, {"l_wrist": "LeftHandIndex1"})
    assert rig[index["l_wrist"]] == "LeftHandIndex1"
    with pytest.raises(SkeletonError, match="does not have"):
        resolve_joint_map(rig, {"l_wrist": "NoSuchJoint"})
    with pytest.raises(SkeletonError, match="not a canonical joint"):
        resolve_joint_map(rig, {"left_pinky": "LeftHand"})


def _standing(height: float) -> np.ndarray:
    pos = np.zeros((3, len(CANONICAL_JOINTS), 3))
    pos[:, CANONICAL_JOINTS.index("head"), 1] = height
    pos[:, CANONICAL_JOINTS.index("l_hip"), 0] = 0.1 * height
    pos[:, CANONICAL_JOINTS.index("r_hip"), 0] = -0.1 * height
    pos[:, CANONICAL_JOINTS.index("l_shoulder"), 0] = 0.12 * height
    pos[:, CANONICAL_JOINTS.index("r_shoulder"), 0] = -0.12 * height
    return pos


@pytest.mark.parametrize(("height", "units"), [(1.6, "m"), (160.0, "cm"), (63.0, "inch"),
                                               (1700.0, "mm")])
def test_units_from_stature(height, units):
    assert guess_units(_standing(height)).units == units


def test_implausible_stature_is_an_error():
    with pytest.raises(SkeletonError, match="cannot guess the units"):
        guess_units(_standing(9.0))


def test_facing_follows_hips_and_shoulders():
    pos = _standing(1.7)  # left side on +x: facing +z
    assert np.allclose(facing_yaw_deg(pos), 0.0)
    turned = pos[..., [2, 1, 0]] * np.array([1, 1, -1])  # rotate +90 deg about y: left -> -z
    assert np.allclose(facing_yaw_deg(turned), 90.0)
