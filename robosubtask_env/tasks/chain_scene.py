"""The chain scene: one tabletop holding every task's objects, several of a kind told apart by colour, on which
a chain of 1-4 tasks (:mod:`robosubtask_env.chain`) runs.

Instances (stable names; ``objects`` of the observation and ``info`` use them):

- ``green_bottle`` and ``teal_bottle``, each with its own particle set (``{bottle}_particle{i}``);
- pour targets ``red_cup`` and ``yellow_bowl``; ``syrup`` and ``box``;
- the ``mop``, standing on its head like any other object (cleaning picks it up and puts it back);
- coasters ``white_coaster``, ``pink_coaster``, ``blue_coaster``: flat, non-colliding discs. Their colours are
  apart from every object's hue (OpenCV hues: red cup 0, syrup 14, bowl 26, green bottle 62, teal bottle 88,
  mop 107, box 137; pink 159, blue 121, white unsaturated), and they lie flat, which the detector's height
  split tells from anything standing;
- dirt patches ``dirt_left`` (on the robot's left, y > 0) and ``dirt_right`` (y < 0), 8 spots each: two patches
  look alike, so their names say where they are and the sampler keeps them on their sides;
- the human hand (``hand``), which takes any of ``box``, ``syrup`` and the bottles: one weld per givable object
  (``human_grasp_{instance}``, all off at reset; the receiver switches on the one of the object it takes), so the
  model is fixed and the state alone says who holds what.

Everything else is placed anywhere on the table (random position and yaw) where it does not overlap, lies in
the arm's reach band and passes :func:`chain_reach_check`: the Gen3 reaches its grasp and approach poses (the
Pinocchio IK of :mod:`robosubtask_env.reachability`), standing objects keep clear of the hand-over zone, and
coasters and patches keep clear of where the hand holds a taken object after drawing it back.
"""

from __future__ import annotations

from dataclasses import replace
from functools import cache
from typing import Any

import mujoco
import numpy as np

from robosubtask_env.catalog import get_kind
from robosubtask_env.chain import ChainError, chain_bindings, parse_chain, random_chain
from robosubtask_env.human import GRASP_SITE_OFFSET, PALM_QUAT, WITHDRAW_DIRECTION, WITHDRAW_DISTANCE
from robosubtask_env.scene import PLACE_RGBA, SceneIndex
from robosubtask_env.task import Region, TaskSpec
from robosubtask_env.tasks.chain_judge import ChainJudge
from robosubtask_env.tasks.chain_rewards import chain_rewards
from robosubtask_env.tasks.cleaning import CLEANING, DIRT_PATCH_HALF
from robosubtask_env.tasks.common import PLACE_RADIUS
from robosubtask_env.tasks.pick_give import PICK_GIVE
from robosubtask_env.tasks.pick_place import PICK_PLACE
from robosubtask_env.tasks.pick_pour import PICK_POUR

#: The single-task specs whose bindings a chain's steps reuse.
SINGLE_TASKS = {spec.name: spec for spec in (PICK_PLACE, PICK_POUR, PICK_GIVE, CLEANING)}
#: Where instances may stand: the table in front of the arm (the reach band and the reach check cut it down),
#: x >= 0.25 so the demonstration camera beside the base sees everything.
TABLE_REGION = Region(x=(0.25, 0.72), y=(-0.5, 0.5))
COASTER_REGION = replace(TABLE_REGION, yaw=(0.0, 0.0))
DIRT_PATCH_RADIUS = 0.09
DIRT_SPOTS = 8
DEFAULT_CHAIN_LENGTH = 3
#: A task in a chain gets this multiple of its single task's time limit: its instances stand anywhere on a
#: crowded table, so the camera's survey of them costs more moves than in the single task's fixed regions.
CHAIN_TIME_FACTOR = 1.5
#: The longest chain's time limit: four of the longest single task (pick & pour).
CHAIN_MAX_STEPS = int(CHAIN_TIME_FACTOR * 4 * PICK_POUR.max_episode_steps)
#: Reach check: the pinch site's approach height above a grasp or place pose (m), the height at which a carried
#: object is put down over a coaster (the tallest grasp point) and poured over a container's rim.
APPROACH = 0.10
PLACE_HEIGHT = max(get_kind(k).grasp_height for k in ("bottle", "syrup", "box"))
POUR_ABOVE_RIM = 0.08
#: Standing objects keep this gap (m) from the hand-over zone's footprint, so nothing stands under a hand-over
#: (flat coasters and dirt patches may lie there: a carried object passes well above them).
HAND_CLEARANCE = 0.05
#: Flat markers (coasters, patches) keep this gap (m) beyond their own footprint from where a taken object hangs
#: once the hand has drawn it back (:func:`withdrawn_zone`, grown by the widest givable object): a later task
#: puts something down on the coaster or wipes the patch, and the arm and what it carries must pass beside it
#: (under it, the transport stopped 8-120 mm short in trials).
WITHDRAWN_CLEARANCE = 0.06
#: How far (m) the hand draws a taken object back in this scene: beyond the table's edge (y -0.5), out of the
#: arm's way, as a person steps back with it; the single tasks' 12 cm left a handed-over bottle hanging where a
#: later task's camera survey came down beside it (the gripper knocked it over in the hand and spilled it).
#: The layout rule above keeps to the first 12 cm of that way (:func:`withdrawn_zone`).
HAND_WITHDRAW = 0.3

OBJECTS = {
    "yellow_bowl": "bowl",
    "mop": "mop",
    "red_cup": "cup",
    "box": "box",
    "green_bottle": "bottle",
    "teal_bottle": "teal_bottle",
    "syrup": "syrup",
}
COASTERS = {
    "white_coaster": PLACE_RGBA,
    "pink_coaster": (0.9, 0.2, 0.7, 1.0),
    "blue_coaster": (0.3, 0.25, 0.95, 1.0),
}
PATCHES = {
    "dirt_left": replace(TABLE_REGION, y=(0.12, 0.5), yaw=(-0.4, 0.4)),
    "dirt_right": replace(TABLE_REGION, y=(-0.5, -0.12), yaw=(-0.4, 0.4)),
}


@cache
def _checker_and_down() -> tuple[Any, np.ndarray]:
    """The shared Pinocchio checker (built on first use: ``import robosubtask_env`` stays light) and the
    tool-down orientation of the ``ready`` pose (w, x, y, z)."""
    from robosubtask_env.reachability import ReachabilityChecker

    checker = ReachabilityChecker()
    _, rot = checker.forward(checker.seeds[0])
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, rot.flatten())
    return checker, quat


def reach_goals(spec: TaskSpec, role: str, pose: tuple[float, float, float]) -> list[tuple[np.ndarray, bool]]:
    """Pinch-site goals the arm must reach for ``role`` standing at ``pose``: (position, tool pointing down?).

    Top-grasped objects: the grasp point and above it, tool down; side-grasped bottles: the grasp point and above
    it, any orientation (the side approach's direction is the skill's choice); pour targets: above the rim, any
    orientation; coasters: the put-down height and above it, tool down; dirt patches: the mop's grasp point over
    each corner, tool down. (Joint 1 turns without limit, so the tool's yaw about the vertical never matters.)
    """
    x, y, yaw = pose
    if role in spec.dirt_patches:
        hx, hy = DIRT_PATCH_HALF
        c, s = np.cos(yaw), np.sin(yaw)
        z = get_kind("mop").grasp_height
        corners = [(sx * hx, sy * hy) for sx in (-1, 1) for sy in (-1, 1)]
        return [(np.array([x + c * u - s * v, y + s * u + c * v, z]), True) for u, v in corners]
    if role in spec.markers:
        return [(np.array([x, y, PLACE_HEIGHT]), True), (np.array([x, y, PLACE_HEIGHT + APPROACH]), True)]
    kind = get_kind(spec.objects[role])
    if not kind.grasp:
        return [(np.array([x, y, kind.height + POUR_ABOVE_RIM]), False)]
    down = kind.grasp == "top"
    return [
        (np.array([x, y, kind.grasp_height]), down),
        (np.array([x, y, kind.grasp_height + APPROACH]), down),
    ]


def withdrawn_zone(spec: TaskSpec) -> tuple[tuple[float, float], tuple[float, float]]:
    """The (x, y) ranges in which the palm's grasp point holds a taken object after the hand has drawn it back:
    the hand region moved by the grasp site's offset (the palm turned as a layout turns it) and :data:`~robosubtask_env.human.WITHDRAW_DISTANCE`
    along the withdrawal direction."""
    assert spec.hand_region is not None
    direction = np.asarray(WITHDRAW_DIRECTION) / np.linalg.norm(WITHDRAW_DIRECTION)
    grasp = np.empty(3)
    mujoco.mju_rotVecQuat(grasp, np.asarray(GRASP_SITE_OFFSET), np.asarray(PALM_QUAT))
    shift = grasp[:2] + WITHDRAW_DISTANCE * direction[:2]
    (x0, x1), (y0, y1), _ = spec.hand_region
    return (x0 + shift[0], x1 + shift[0]), (y0 + shift[1], y1 + shift[1])


def _gap_to(zone: tuple[tuple[float, float], tuple[float, float]], x: float, y: float) -> float:
    (x0, x1), (y0, y1) = zone
    return float(np.hypot(max(x0 - x, 0.0, x - x1), max(y0 - y, 0.0, y - y1)))


def _clear_of_hand(spec: TaskSpec, role: str, x: float, y: float) -> bool:
    """A standing object clear of the hand-over zone; a flat marker clear of the withdrawn hand's object."""
    assert spec.hand_region is not None
    if role in spec.markers:
        widest = max(get_kind(spec.objects[g]).footprint_radius for g in spec.givable)
        return _gap_to(withdrawn_zone(spec), x, y) >= spec.footprint(role) + widest + WITHDRAWN_CLEARANCE
    (x0, x1), (y0, y1), _ = spec.hand_region
    return _gap_to(((x0, x1), (y0, y1)), x, y) >= spec.footprint(role) + HAND_CLEARANCE


def chain_reach_check(spec: TaskSpec, role: str, pose: tuple[float, float, float]) -> bool:
    """``sample_layout``'s extra test: a standing object clear of the hand-over zone, and every goal of
    :func:`reach_goals` reachable within the joint limits."""
    if not _clear_of_hand(spec, role, pose[0], pose[1]):
        return False
    checker, down = _checker_and_down()
    return all(
        checker.reachable(p, down if tool_down else None).reachable
        for p, tool_down in reach_goals(spec, role, pose)
    )


#: Reset options of the chain env.
EPISODE_OPTIONS = ("chain", "chain_length", "variation")


def start_chain_episode(
    spec: TaskSpec,
    index: SceneIndex,
    model: mujoco.MjModel,
    data: mujoco.MjData,
    rng: np.random.Generator,
    options: dict[str, Any],
) -> TaskSpec:
    """The episode's spec: the chain given in ``options["chain"]`` or drawn from ``rng`` with
    ``options["chain_length"]`` tasks (default :data:`DEFAULT_CHAIN_LENGTH`), its labels, bindings, judge and
    reward stages (:mod:`~robosubtask_env.tasks.chain_rewards`).

    Raises:
        ValueError: an unknown option, a bad length, or a chain :func:`~robosubtask_env.chain.parse_chain`
            refuses (a :class:`~robosubtask_env.chain.ChainError`).
    """
    unknown = sorted(set(options) - set(EPISODE_OPTIONS))
    if unknown:
        raise ValueError(
            f"unknown reset option(s) {unknown} of the chain env; known: {', '.join(EPISODE_OPTIONS)}"
        )
    if options.get("chain") is not None:
        chain = parse_chain(options["chain"], spec)
    else:
        length = options.get("chain_length", DEFAULT_CHAIN_LENGTH)
        if isinstance(length, bool) or not isinstance(length, int | np.integer):
            raise ChainError(f"chain_length must be an integer, got {length!r}")
        chain = random_chain(spec, int(length), rng)
    return replace(
        spec,
        name="chain",
        sequence=chain.labels,
        bindings=chain_bindings(chain, spec, SINGLE_TASKS),
        evaluate=ChainJudge.start_of(chain, index, data),
        max_episode_steps=int(
            CHAIN_TIME_FACTOR * sum(SINGLE_TASKS[t.task].max_episode_steps for t in chain.tasks)
        ),
        start_episode=None,
        rewards=chain_rewards(chain, index, model, SINGLE_TASKS),
    )


def _no_chain(index: SceneIndex, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, Any]:
    """The scene before any episode has started: nothing to judge."""
    return {"success": False}


CHAIN_SCENE = TaskSpec(
    name="chain",
    objects=dict(OBJECTS),
    markers={**dict.fromkeys(PATCHES, DIRT_PATCH_RADIUS), **dict.fromkeys(COASTERS, PLACE_RADIUS)},
    marker_rgba=dict(COASTERS),
    # Placed biggest first, so the crowded table still finds room for the last ones.
    regions={
        **PATCHES,
        **{role: TABLE_REGION for role in OBJECTS},
        **dict.fromkeys(COASTERS, COASTER_REGION),
    },
    evaluate=_no_chain,
    bindings=(),
    liquids={"green_bottle": PICK_POUR.particles, "teal_bottle": PICK_POUR.particles},
    dirt_patches=dict.fromkeys(PATCHES, DIRT_SPOTS),
    hand_region=PICK_GIVE.hand_region,
    hand_withdraw=HAND_WITHDRAW,
    givable=("box", "syrup", "green_bottle", "teal_bottle"),
    reach_check=chain_reach_check,
    start_episode=start_chain_episode,
    max_episode_steps=CHAIN_MAX_STEPS,
)
