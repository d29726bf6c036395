"""Fringes of one object read as another in the chain scene (:func:`skills.instance_candidates.fringes_dropped`,
:func:`~skills.instance_candidates.hand_skin_dropped`): views of the from-video benchmark's execution layouts in
which the servo chased a ghost ("lost sight of X while servoing") or the camera refused to guess between a syrup
bottle and the human hand's skin. Each view is set without physics (the arm posed by IK, an object moved) as it
was when the episode failed."""

from __future__ import annotations

import mujoco
import numpy as np

from skills.pixel_detector import ColourDepthDetector
from skills.primitives.goals import SURVEY_POSES
from skills.wrist_frames import pose_tool_down

#: Execution layout 47 of `benchmark --chain 3` (474811825): from the second survey view the mop's head, cut by
#: the gripper's finger rows, read as a cut-off teal bottle 39 cm from the real one.
MOP_GHOST = (474811825, SURVEY_POSES[1])
#: Layout 31 (1338218241) once the teal bottle stands on the pink coaster: the pixels at its edge, blended in
#: colour and depth, read as a cut-off box 4 cm beside it.
BOX_GHOST = (1338218241, SURVEY_POSES[3])
#: Layout 41 (3254438724): the human hand's lower edge, its depth smeared by the sensor, read as a second syrup
#: bottle beside the real one (the view where the servo on the syrup stopped; the sensor's noise decides in which
#: frames the edge stands clear of the image border).
HAND_SKIN = (3254438724, (0.2888, -0.3018, 0.4020))
NOISE_SEEDS = range(6)
#: The length-1 benchmark's execution layout of seed 20 (981449939): the pick's view right above the syrup, the
#: hand held low beside it (none of it above the hand threshold): its skin read as a second syrup.
LOW_HAND = (981449939, (0.317, -0.416, 0.146))


def _view(chain_world, seed: int, pose, moved: dict[str, np.ndarray] | None = None, noise: int | None = None):
    """The frame from ``pose`` after ``reset(seed)`` with ``moved`` objects set at new x, y; exact depth, or the
    depth sensor's model seeded with ``noise``."""
    env, camera, kinematics = chain_world
    env.reset(seed=seed)
    for role, xy in (moved or {}).items():
        adr = env.model.jnt_qposadr[env.model.body_jntadr[env.index.bodies[role]]]
        env.data.qpos[adr : adr + 2] = xy
    mujoco.mj_forward(env.model, env.data)
    assert pose_tool_down(env, pose)
    rng = None if noise is None else np.random.default_rng(noise)
    frame = camera.capture_rgbd(env.data, kinematics.in_world(env.data.qpos[env.index.arm_qpos]), rng)
    return env, ColourDepthDetector(env.spec_task), frame, (kinematics.base_pos, kinematics.base_rot)


def _world_xy(base, det) -> np.ndarray:
    return (base[1] @ det.position + base[0])[:2]


def _truth(env, role: str) -> np.ndarray:
    return env.data.xpos[env.index.bodies[role]][:2].copy()


def test_a_mop_head_cut_by_the_fingers_is_no_teal_bottle(chain_world) -> None:
    env, detector, frame, base = _view(chain_world, *MOP_GHOST)
    mop = detector.detect(frame, "mop", base)
    teal = detector.detect(frame, "teal_bottle", base)
    assert mop is None or np.linalg.norm(_world_xy(base, mop) - _truth(env, "mop")) < 0.1
    assert teal is None or np.linalg.norm(_world_xy(base, teal) - _truth(env, "teal_bottle")) < 0.05


def test_the_blended_edge_of_a_bottle_on_a_coaster_is_no_box(chain_world) -> None:
    obs, _ = chain_world[0].reset(seed=BOX_GHOST[0])
    coaster = obs["objects"]["pink_coaster"][:2].copy()
    env, detector, frame, base = _view(chain_world, *BOX_GHOST, {"teal_bottle": coaster})
    teal = detector.detect(frame, "teal_bottle", base)  # cut off by the finger rows, seen obliquely
    assert teal is not None and np.linalg.norm(_world_xy(base, teal) - coaster) < 0.05
    box = detector.detect(frame, "box", base)
    assert box is None or np.linalg.norm(_world_xy(base, box) - _truth(env, "box")) < 0.05


def test_the_hands_skin_is_no_second_syrup_bottle(chain_world) -> None:
    for noise in NOISE_SEEDS:
        env, detector, frame, base = _view(chain_world, *HAND_SKIN, noise=noise)
        assert detector.detect(frame, "hand", base) is not None
        syrup = detector.detect(frame, "syrup", base)  # raised AmbiguousDetection before (noise seed 2)
        assert syrup is not None and np.linalg.norm(_world_xy(base, syrup) - _truth(env, "syrup")) < 0.03


def test_a_hand_held_low_is_no_second_syrup_bottle(chain_world) -> None:
    for noise in range(3):
        env, detector, frame, base = _view(chain_world, *LOW_HAND, noise=noise)
        syrup = detector.detect(frame, "syrup", base)  # raised AmbiguousDetection before (every noise seed)
        assert syrup is not None and np.linalg.norm(_world_xy(base, syrup) - _truth(env, "syrup")) < 0.03
