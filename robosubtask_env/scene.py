"""Scene composition: table + Gen3 + a task's objects, markers, particles and human hand, built with MjSpec.

:func:`compose_scene` turns a :class:`~robosubtask_env.task.TaskSpec` into an ``MjSpec``; :class:`SceneIndex`
resolves every id the env, the predicates and the skills need from the compiled model, once; its task part,
:class:`TaskIds`, is shared with the robot-free demonstration scene.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import mujoco
import numpy as np

from robosubtask_env import gen3
from robosubtask_env.catalog import get_kind
from robosubtask_env.human import add_human_hand
from robosubtask_env.parts import add_flat_marker, add_particles, add_table
from robosubtask_env.scene_variation import add_clutter_slots
from robosubtask_env.task import HUMAN_GRASP_WELD, TaskSpec

TABLE_HALF = (0.55, 0.7)
TABLE_CENTRE = (0.45, 0.0)
TABLE_HEIGHT = 0.75
#: The arm's base sits on the table top, at the world origin, facing +x.
ARM_BASE_POS = (0.0, 0.0, 0.0)
PARTICLE_RADIUS = 0.0065
PARTICLE_MASS = 0.0025
DIRT_RADIUS = 0.012
#: The fixed demonstration camera: mounted beside the robot's base, looking over its shoulder at the workspace.
DEMO_CAMERA_POS = (-0.12, 0.42, 0.78)
DEMO_CAMERA_TARGET = (0.5, -0.05, 0.02)
#: The fixed camera of the robot's videos (``render_mode``): front right of the table, framing the whole arm
#: and table. The ``demo`` camera (the demonstrations', hence the shipped segmenter's view) stays as it is.
OVERVIEW_CAMERA_POS = (2.3, 1.4, 1.5)
OVERVIEW_CAMERA_TARGET = (0.42, 0.0, 0.05)
PLACE_RGBA = (0.95, 0.95, 0.95, 0.8)  # white: no object shares its colour
DIRT_RGBA = (0.35, 0.22, 0.1, 1.0)
__all__ = ["HUMAN_GRASP_WELD", "SceneIndex", "TaskIds", "compile_scene", "compose_scene"]


def _look_at_quat(pos: np.ndarray, target: np.ndarray) -> list[float]:
    """Quaternion of a camera at ``pos`` looking at ``target`` with world z up (MuJoCo cameras look along -z)."""
    forward = target - pos
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    mat = np.column_stack([right, up, -forward])
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, mat.flatten())
    return quat.tolist()


def compose_scene(spec: TaskSpec, with_robot: bool = True, clutter_slots: int = 0) -> mujoco.MjSpec:
    """Build the MjSpec of ``spec``'s scene. Poses of free objects and markers are set later, at reset.

    ``with_robot=False`` leaves the arm out (human demonstrations), keeping the same physics options.
    ``clutter_slots`` parked visual-only clutter slots are added last (see :mod:`robosubtask_env.scene_variation`).
    """
    scene = mujoco.MjSpec()
    scene.modelname = f"robosubtask_{spec.name}"
    # Physics options come from the arm model (2 ms, Euler, elliptic cones, impratio 10; assets/kinova_gen3/README.md); resting
    # objects and particles are put to sleep so that a quiet scene costs little.
    if with_robot:
        gen3.attach_gen3(scene, pos=ARM_BASE_POS)
        overview = np.asarray(OVERVIEW_CAMERA_POS, dtype=float)
        quat = _look_at_quat(overview, np.asarray(OVERVIEW_CAMERA_TARGET))
        scene.worldbody.add_camera(name="overview", pos=overview.tolist(), quat=quat, fovy=36)
    else:
        gen3.copy_physics_option(gen3.load_gen3_spec(), scene)
    scene.option.enableflags |= mujoco.mjtEnableBit.mjENBL_SLEEP
    scene.visual.global_.offwidth = 640
    scene.visual.global_.offheight = 480
    # Software OpenGL: no multisampling and coarser curved surfaces make a 128x128 frame 3-10x cheaper
    # (measured with Mesa llvmpipe: 6.3 -> 0.6 ms for the pick & place scene) at little cost to perception.
    scene.visual.quality.offsamples = 0
    scene.visual.quality.numslices = 12
    scene.visual.quality.numstacks = 8
    scene.stat.center = [0.4, 0.0, 0.2]
    scene.stat.extent = 1.2

    world = scene.worldbody
    world.add_light(name="key", pos=[0.4, -0.6, 1.6], dir=[0, 0.4, -1], diffuse=[0.7, 0.7, 0.7])
    world.add_light(name="fill", pos=[-0.4, 0.6, 1.4], dir=[0.5, -0.3, -1], diffuse=[0.35, 0.35, 0.35])
    add_table(world, TABLE_HALF, TABLE_CENTRE, TABLE_HEIGHT)
    cam_pos = np.asarray(DEMO_CAMERA_POS, dtype=float)
    world.add_camera(
        name="demo",
        pos=cam_pos.tolist(),
        quat=_look_at_quat(cam_pos, np.asarray(DEMO_CAMERA_TARGET)),
        fovy=58,
    )

    for role, kind in spec.objects.items():
        get_kind(kind).build(world, role)
    patches = {p.role for p in spec.dirt_sets()}
    for role, radius in spec.markers.items():
        if role not in spec.observed_markers:
            continue
        if role in patches:  # a patch's centre: a bare mocap body, observed like any marker
            world.add_body(name=role, mocap=True, pos=[0, 0, 0])
            continue
        add_flat_marker(world, role, radius, spec.marker_rgba.get(role, PLACE_RGBA))
    for patch in spec.dirt_sets():
        for i in range(patch.count):
            add_flat_marker(world, f"{patch.prefix}{i}", DIRT_RADIUS, DIRT_RGBA)
    for liquid in spec.particle_sets():
        add_particles(world, liquid.prefix, liquid.count, PARTICLE_RADIUS, PARTICLE_MASS)
    if spec.hand_region is not None:
        add_human_hand(world)
        # The (initially off) welds by which the human takes an object the robot hands over, one per givable
        # object; the receiver switches on the one of the object it takes.
        for role, weld in spec.hand_welds().items():
            scene.add_equality(
                name=weld,
                type=mujoco.mjtEq.mjEQ_WELD,
                name1="human_hand",
                name2=role,
                objtype=mujoco.mjtObj.mjOBJ_BODY,
                active=False,
                solref=[0.02, 1.0],
            )
    if clutter_slots:
        add_clutter_slots(world, clutter_slots)
    scene.nuserdata = max(spec.dirt_total, 1)
    return scene


def compile_scene(spec: TaskSpec, with_robot: bool = True, clutter_slots: int = 0) -> mujoco.MjModel:
    """Compose and compile ``spec``'s scene.

    The arm is attached without a name prefix (its names are part of the public contract: ``joint_1`` ...),
    which MuJoCo warns may hinder saving the model to XML; that warning is silenced here.
    """
    previous = mujoco.get_mju_user_warning()

    def forward(message: str) -> None:
        if "empty prefix" in message:
            return
        if previous is not None:
            previous(message)
        else:
            print(f"WARNING: {message}")

    mujoco.set_mju_user_warning(forward)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Attaching a spec with an empty prefix")
            return compose_scene(spec, with_robot=with_robot, clutter_slots=clutter_slots).compile()
    finally:
        mujoco.set_mju_user_warning(previous)


@dataclass
class TaskIds:
    """Ids of a task's objects, markers, particles, dirt and human hand in a compiled scene, with or without
    the arm (the env's :class:`SceneIndex` and the demonstrator's world both start from these)."""

    bodies: dict[str, int] = field(default_factory=dict)
    geoms: dict[str, np.ndarray] = field(default_factory=dict)
    free_qpos: dict[str, int] = field(default_factory=dict)
    markers: dict[str, int] = field(default_factory=dict)
    particles: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    particle_qpos: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    dirt_mocap: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    hand_mocap: int = -1
    hand_grasp_site: int = -1
    weld_eq: int = -1
    #: Per instance: container role -> its particle bodies; givable role -> its hand-over weld.
    particle_sets: dict[str, np.ndarray] = field(default_factory=dict)
    hand_welds: dict[str, int] = field(default_factory=dict)

    @staticmethod
    def resolve(model: mujoco.MjModel, spec: TaskSpec) -> dict[str, object]:
        """Every id of ``spec``'s roles looked up by name in ``model`` (KeyError for a missing name), as keyword
        arguments of this class or a subclass."""
        ids = TaskIds()
        for role in spec.objects:
            bid = model.body(role).id
            ids.bodies[role] = bid
            ids.geoms[role] = np.arange(
                model.body_geomadr[bid], model.body_geomadr[bid] + model.body_geomnum[bid]
            )
            ids.free_qpos[role] = int(model.jnt_qposadr[model.body_jntadr[bid]])
        for role in spec.observed_markers:
            ids.markers[role] = int(model.body_mocapid[model.body(role).id])
        for liquid in spec.particle_sets():
            ids.particle_sets[liquid.role] = np.asarray(
                [model.body(f"{liquid.prefix}{i}").id for i in range(liquid.count)], dtype=int
            )
        if ids.particle_sets:
            ids.particles = np.concatenate(list(ids.particle_sets.values()))
            ids.particle_qpos = model.jnt_qposadr[model.body_jntadr[ids.particles]].copy()
        spots = [f"{p.prefix}{i}" for p in spec.dirt_sets() for i in range(p.count)]
        if spots:
            ids.dirt_mocap = np.asarray([model.body_mocapid[model.body(name).id] for name in spots])
        if spec.hand_region is not None:
            ids.hand_mocap = int(model.body_mocapid[model.body("human_hand").id])
            ids.hand_grasp_site = model.site("human_hand_grasp").id
            ids.hand_welds = {role: model.equality(w).id for role, w in spec.hand_welds().items()}
            ids.weld_eq = next(iter(ids.hand_welds.values()))
        return {name: getattr(ids, name) for name in TaskIds.__dataclass_fields__}


@dataclass(kw_only=True)
class SceneIndex(TaskIds):
    """Ids into one compiled scene model, resolved by name once: the arm's and, inherited, the task's."""

    spec: TaskSpec
    arm_qpos: np.ndarray
    arm_dof: np.ndarray
    arm_actuators: np.ndarray
    gripper_actuator: int
    finger_qpos: np.ndarray
    pinch_site: int
    base_body: int
    left_pad: int
    right_pad: int
    robot_geoms: np.ndarray
    gripper_geoms: np.ndarray
    table_geom: int
    ready_q: np.ndarray = field(default_factory=lambda: np.zeros(7))
    retract_q: np.ndarray = field(default_factory=lambda: np.zeros(7))
    ready_pinch_pos: np.ndarray = field(default_factory=lambda: np.zeros(3))
    ready_pinch_mat: np.ndarray = field(default_factory=lambda: np.eye(3))

    @classmethod
    def build(cls, model: mujoco.MjModel, spec: TaskSpec) -> SceneIndex:
        def body(name: str) -> int:
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)

        def geoms_of_subtree(root: int) -> np.ndarray:
            ids = [g for g in range(model.ngeom) if _is_descendant(model, model.geom_bodyid[g], root)]
            return np.asarray(ids, dtype=int)

        joint_ids = [model.joint(n).id for n in gen3.JOINT_NAMES]
        fingers = [model.joint(n).id for n in gen3.FINGER_JOINTS]
        base = body(gen3.BASE_BODY)
        left_pad = model.geom(gen3.PAD_GEOMS[0]).id
        index = cls(
            spec=spec,
            arm_qpos=model.jnt_qposadr[joint_ids].copy(),
            arm_dof=model.jnt_dofadr[joint_ids].copy(),
            arm_actuators=np.asarray([model.actuator(n).id for n in gen3.ACTUATOR_NAMES]),
            gripper_actuator=model.actuator(gen3.GRIPPER_ACTUATOR).id,
            finger_qpos=model.jnt_qposadr[fingers].copy(),
            pinch_site=model.site(gen3.PINCH_SITE).id,
            base_body=base,
            left_pad=left_pad,
            right_pad=model.geom(gen3.PAD_GEOMS[1]).id,
            robot_geoms=geoms_of_subtree(base),
            gripper_geoms=geoms_of_subtree(model.body(gen3.GRIPPER_BODY).id),
            table_geom=model.geom("table_top").id,
            **TaskIds.resolve(model, spec),
        )
        index.ready_q = model.key("ready").qpos[index.arm_qpos].copy()
        index.retract_q = model.key("retract").qpos[index.arm_qpos].copy()
        scratch = mujoco.MjData(model)
        scratch.qpos[:] = model.key("ready").qpos
        mujoco.mj_kinematics(model, scratch)
        index.ready_pinch_pos = scratch.site_xpos[index.pinch_site].copy()
        index.ready_pinch_mat = scratch.site_xmat[index.pinch_site].reshape(3, 3).copy()
        return index


def _is_descendant(model: mujoco.MjModel, body_id: int, root: int) -> bool:
    while body_id > 0:
        if body_id == root:
            return True
        body_id = model.body_parentid[body_id]
    return root == 0
