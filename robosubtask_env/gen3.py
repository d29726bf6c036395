"""The Kinova Gen3 + 2F-85-like gripper model: where the MJCF lives, how to load or attach it, and its names.

The MJCF (``assets/kinova_gen3/gen3.xml``, installed as ``robosubtask_env.assets``) holds a body tree rooted
at :data:`BASE_BODY` with joints ``joint_1`` ... ``joint_7`` in the Kortex API angle convention (zero = arm
straight up), position actuators ``actuator_1`` ... ``actuator_7``, one gripper actuator ``gripper``
(ctrl 0 = open 85 mm, 1 = closed), the tool centre point site :data:`PINCH_SITE`, the tool interface site
:data:`FLANGE_SITE` and the wrist camera :data:`WRIST_CAMERA`; keyframes ``ready`` and ``retract``.

Composing a scene (MuJoCo 4.0.1 MjSpec)::

    scene = mujoco.MjSpec()
    ...  # table, objects
    attach_gen3(scene, pos=(0, 0, 0.75))  # plain names; or prefix="gen3/"
    # MuJoCo's own call, which attach_gen3 wraps (with a non-empty prefix):
    # scene.worldbody.add_frame(pos=[0, 0, 0.75]).attach_body(load_gen3_spec().body("gen3_base"), "gen3/", "")

Attaching copies the arm's keyframes (``ready``/``retract``, prefixed), padding them with the scene's default
qpos for other bodies. :func:`attach_gen3` also copies the arm's ``<option>`` (timestep, integrator, cone,
impratio) that friction grasps rely on, unless asked not to. Attached by hand with an empty prefix, MuJoCo
4.0.1 warns on every compile and appends to ``MUJOCO_LOG.TXT``; :func:`attach_gen3` avoids that. Its
empty-prefix result matches a prefixed attach exactly, apart from the names (tested).
"""

from __future__ import annotations

import importlib.resources
import pathlib
from collections.abc import Sequence
from typing import Final

import mujoco
import numpy as np

__all__ = [
    "ACTUATOR_NAMES",
    "BASE_BODY",
    "FINGER_JOINTS",
    "FLANGE_SITE",
    "GEN3_XML",
    "GRIPPER_ACTUATOR",
    "GRIPPER_BODY",
    "GRIPPER_STROKE",
    "JOINT_NAMES",
    "KEYFRAMES",
    "PAD_GEOMS",
    "PINCH_SITE",
    "POSITION_LIMITS",
    "TORQUE_LIMITS",
    "VELOCITY_LIMITS",
    "WRIST_CAMERA",
    "apply_keyframe",
    "arm_qpos_indices",
    "attach_gen3",
    "copy_physics_option",
    "gripper_opening",
    "load_gen3_model",
    "load_gen3_spec",
]


def _locate_xml() -> pathlib.Path:
    """Find gen3.xml among the installed package data, else in the source tree."""
    try:
        candidate = importlib.resources.files("robosubtask_env.assets") / "kinova_gen3" / "gen3.xml"
        path = pathlib.Path(str(candidate))
        if path.is_file():
            return path
    except (ModuleNotFoundError, TypeError):
        pass
    return pathlib.Path(__file__).resolve().parent.parent / "assets" / "kinova_gen3" / "gen3.xml"


#: Path of the Gen3 MJCF.
GEN3_XML: Final[pathlib.Path] = _locate_xml()

#: Arm joints, base to wrist (Kortex numbering).
JOINT_NAMES: Final[tuple[str, ...]] = tuple(f"joint_{i}" for i in range(1, 8))
#: Arm position actuators, one per joint, same order.
ACTUATOR_NAMES: Final[tuple[str, ...]] = tuple(f"actuator_{i}" for i in range(1, 8))
#: The single gripper actuator: ctrl in [0, 1], 0 = fully open (85 mm), 1 = fully closed.
GRIPPER_ACTUATOR: Final[str] = "gripper"
#: The two coupled finger slide joints (0 = open, 0.0425 m = closed each).
FINGER_JOINTS: Final[tuple[str, str]] = ("left_finger", "right_finger")
#: Finger pad box geoms (high friction, condim 4).
PAD_GEOMS: Final[tuple[str, str]] = ("left_pad", "right_pad")
#: Tool centre point between the pads, 0.12 m out of the tool interface; z = approach direction.
PINCH_SITE: Final[str] = "pinch_site"
#: Tool interface frame (kortex ``end_effector_link``, 0.061525 m below the bracelet joint frame).
FLANGE_SITE: Final[str] = "flange"
#: RGB-D wrist camera on the bracelet (kortex ``camera_color_frame``), fovy 42 deg, along the tool axis.
WRIST_CAMERA: Final[str] = "wrist"
#: Root body of the arm (attach this one into a scene).
BASE_BODY: Final[str] = "gen3_base"
#: Gripper body; its frame is the tool interface frame.
GRIPPER_BODY: Final[str] = "gripper_base"
#: Keyframes defined in the MJCF.
KEYFRAMES: Final[tuple[str, ...]] = ("ready", "retract")
#: Gripper stroke (m): distance between the pads when fully open.
GRIPPER_STROKE: Final[float] = 0.085

#: Joint speed limits (rad/s), Kinova Gen3 user guide: 1.3963 on J1-J4, 1.2218 on J5-J7.
VELOCITY_LIMITS: Final[np.ndarray] = np.array([1.3963] * 4 + [1.2218] * 3)
#: Joint torque limits (N m): 39 on J1-J4, 9 on J5-J7 (the actuators' force ranges).
TORQUE_LIMITS: Final[np.ndarray] = np.array([39.0] * 4 + [9.0] * 3)
#: Joint position limits (rad), shape (7, 2); +-inf for the continuous joints J1, J3, J5, J7. (The MJCF stores
#: +-2 pi in ``jnt_range`` for those but marks them unlimited; their actuators accept ctrl in +-2 pi.)
POSITION_LIMITS: Final[np.ndarray] = np.array(
    [
        [-np.inf, np.inf],
        [-2.41, 2.41],
        [-np.inf, np.inf],
        [-2.66, 2.66],
        [-np.inf, np.inf],
        [-2.23, 2.23],
        [-np.inf, np.inf],
    ]
)
for _array in (VELOCITY_LIMITS, TORQUE_LIMITS, POSITION_LIMITS):
    _array.setflags(write=False)


def load_gen3_spec() -> mujoco.MjSpec:
    """Parse the Gen3 MJCF into a fresh, editable spec whose worldbody holds :data:`BASE_BODY`.

    Raises:
        FileNotFoundError: if the MJCF is missing (broken install).
    """
    if not GEN3_XML.is_file():
        raise FileNotFoundError(f"Gen3 MJCF not found at {GEN3_XML}")
    return mujoco.MjSpec.from_file(str(GEN3_XML))


def load_gen3_model() -> mujoco.MjModel:
    """Compile the arm alone in an empty world (base at the origin, gravity on)."""
    return load_gen3_spec().compile()


def copy_physics_option(source: mujoco.MjSpec, scene: mujoco.MjSpec) -> None:
    """Write ``source``'s timestep, integrator, friction cone and impratio (what friction grasps rely on) into
    ``scene.option``; ``source`` is usually :func:`load_gen3_spec`'s."""
    scene.option.timestep = source.option.timestep
    scene.option.integrator = source.option.integrator
    scene.option.cone = source.option.cone
    scene.option.impratio = source.option.impratio


def attach_gen3(
    scene: mujoco.MjSpec,
    pos: Sequence[float] = (0.0, 0.0, 0.0),
    quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
    prefix: str = "",
    copy_option: bool = True,
) -> mujoco.MjsBody:
    """Attach a fresh copy of the arm to ``scene``'s worldbody at ``pos``/``quat`` and return its base body.

    Every name of the arm gets ``prefix`` in front. ``""`` keeps the plain names: the arm is attached under a
    temporary prefix that is then stripped, so MuJoCo's empty-prefix warning never fires. The keyframes come
    along (prefixed). With ``copy_option`` the arm's timestep, integrator, friction cone and impratio are
    written into ``scene.option``.

    Raises:
        ValueError: if ``pos`` or ``quat`` has the wrong length or is not finite.
    """
    pos_arr = np.asarray(pos, dtype=float)
    quat_arr = np.asarray(quat, dtype=float)
    if pos_arr.shape != (3,) or not np.all(np.isfinite(pos_arr)):
        raise ValueError(f"pos must be 3 finite numbers, got {pos!r}")
    if quat_arr.shape != (4,) or not np.all(np.isfinite(quat_arr)) or np.linalg.norm(quat_arr) < 1e-9:
        raise ValueError(f"quat must be 4 finite numbers with non-zero norm, got {quat!r}")
    arm = load_gen3_spec()
    if copy_option:  # before attaching, so MuJoCo sees no option conflict
        copy_physics_option(arm, scene)
    frame = scene.worldbody.add_frame(pos=pos_arr, quat=quat_arr / np.linalg.norm(quat_arr))
    if prefix:
        return frame.attach_body(arm.body(BASE_BODY), prefix, "")
    # MuJoCo warns (and writes MUJOCO_LOG.TXT) on every compile of a spec attached with an empty prefix, so
    # attach under a temporary prefix and strip it again.
    base = frame.attach_body(arm.body(BASE_BODY), _TEMP_PREFIX, "")
    _strip_prefix(scene, _TEMP_PREFIX)
    return base


_TEMP_PREFIX: Final[str] = "__gen3_attach__/"
_TENDON_FIELDS: Final[tuple[str, ...]] = (
    "actfrclimited", "actfrcrange", "armature", "damping", "frictionloss", "group", "limited", "margin",
    "range", "rgba", "solimp_friction", "solimp_limit", "solref_friction", "solref_limit", "springlength",
    "springyield", "stiffness", "width",
)  # fmt: skip


def _strip_prefix(scene: mujoco.MjSpec, prefix: str) -> None:
    """Remove ``prefix`` from the names of the attached arm's elements and from the references between them.

    Fixed tendons are rebuilt, since the Python spec API cannot rename a tendon's joint references. Default
    classes keep the temporary prefix (they never reach the compiled model, and it keeps them clash-free).
    """

    def strip(name: str | None) -> str | None:
        return name[len(prefix) :] if isinstance(name, str) and name.startswith(prefix) else name

    arm_model = load_gen3_model()
    for tendon_id in range(arm_model.ntendon):
        old = scene.tendon(prefix + arm_model.tendon(tendon_id).name)
        fields = {field: getattr(old, field) for field in _TENDON_FIELDS}
        fields = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in fields.items()}
        scene.delete(old)
        new = scene.add_tendon(name=arm_model.tendon(tendon_id).name)
        for field, value in fields.items():
            setattr(new, field, value)
        first, count = arm_model.tendon_adr[tendon_id], arm_model.tendon_num[tendon_id]
        for wrap in range(first, first + count):
            if arm_model.wrap_type[wrap] != mujoco.mjtWrap.mjWRAP_JOINT:
                raise ValueError("only fixed (joint) tendons can be re-created after attaching")
            new.wrap_joint(arm_model.joint(arm_model.wrap_objid[wrap]).name, arm_model.wrap_prm[wrap])
    groups = (
        scene.bodies, scene.joints, scene.geoms, scene.sites, scene.cameras, scene.lights, scene.actuators,
        scene.tendons, scene.equalities, scene.excludes, scene.keys, scene.frames, scene.sensors,
    )  # fmt: skip
    for group in groups:
        for element in group:
            element.name = strip(element.name)
    for actuator in scene.actuators:
        actuator.target = strip(actuator.target)
    for equality in scene.equalities:
        equality.name1, equality.name2 = strip(equality.name1), strip(equality.name2)
    for exclude in scene.excludes:
        exclude.bodyname1, exclude.bodyname2 = strip(exclude.bodyname1), strip(exclude.bodyname2)


def arm_qpos_indices(model: mujoco.MjModel, prefix: str = "") -> np.ndarray:
    """qpos addresses of ``joint_1`` ... ``joint_7`` (with ``prefix``) in ``model``."""
    return np.array([model.jnt_qposadr[model.joint(prefix + name).id] for name in JOINT_NAMES])


def apply_keyframe(model: mujoco.MjModel, data: mujoco.MjData, name: str, prefix: str = "") -> None:
    """Put the arm and gripper of ``data`` in the Gen3 keyframe ``name``, leaving the rest of the scene.

    Sets the arm and finger joint positions, zeroes their velocities and sets the arm/gripper ctrl so the
    actuators hold the pose, then runs ``mj_forward``. Works in any scene the arm was attached to.

    Raises:
        ValueError: if ``name`` is not one of :data:`KEYFRAMES` or the model lacks that keyframe.
    """
    if name not in KEYFRAMES:
        raise ValueError(f"unknown Gen3 keyframe {name!r}; expected one of {KEYFRAMES}")
    key_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, prefix + name)
    if key_id < 0:
        raise ValueError(f"model has no keyframe named {prefix + name!r}")
    joints = [*JOINT_NAMES, *FINGER_JOINTS]
    for joint_name in joints:
        joint = model.joint(prefix + joint_name)
        data.qpos[joint.qposadr[0]] = model.key_qpos[key_id, joint.qposadr[0]]
        data.qvel[joint.dofadr[0]] = 0.0
    for act_name in [*ACTUATOR_NAMES, GRIPPER_ACTUATOR]:
        act_id = model.actuator(prefix + act_name).id
        data.ctrl[act_id] = model.key_ctrl[key_id, act_id]
    mujoco.mj_forward(model, data)


def gripper_opening(model: mujoco.MjModel, data: mujoco.MjData, prefix: str = "") -> float:
    """Distance (m) between the inner faces of the two finger pads, from ``data``'s current kinematics.

    0.085 when fully open, about 0 when closed on nothing (negative if the pads interpenetrate). Needs
    ``mj_kinematics`` (or a step) to be current.
    """
    left = model.geom(prefix + PAD_GEOMS[0]).id
    right = model.geom(prefix + PAD_GEOMS[1]).id
    closing_axis = data.xmat[model.body(prefix + GRIPPER_BODY).id].reshape(3, 3)[:, 0]
    centre_gap = float(np.dot(data.geom_xpos[left] - data.geom_xpos[right], closing_axis))
    return centre_gap - float(model.geom_size[left, 0] + model.geom_size[right, 0])
