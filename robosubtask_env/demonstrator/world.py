"""The demonstration world: a task's robot-free scene plus the demonstrator's hand, welds and distractors.

:func:`build_demo_world` composes the scene with ``compose_scene(spec, with_robot=False)``, adds the hand
(:mod:`~robosubtask_env.demonstrator.hand`), one disabled weld per graspable object (palm -> object), the
video's distractors, then applies the lighting and camera jitter of the :class:`Variation` and a physics step
that divides a video frame exactly. :class:`DemoWorld` holds the ids the demonstrator needs (the task's part
from :class:`~robosubtask_env.scene.TaskIds`, as the env's ``SceneIndex``; the palm welds and dirt discs on top)
and writes the layout into the state.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from robosubtask_env.catalog import get_kind
from robosubtask_env.demonstrator.hand import PALM_BODY, HandPoser, add_demo_hand
from robosubtask_env.demonstrator.variation import Distractor, Variation
from robosubtask_env.placement import apply_layout, yaw_quat
from robosubtask_env.scene import TaskIds, compose_scene
from robosubtask_env.task import Layout, TaskSpec

#: Largest physics step (s) of the demonstration; the actual step divides a video frame exactly.
MAX_TIMESTEP = 0.002


def weld_name(role: str) -> str:
    return f"demo_grasp_{role}"


def _rotation_quat(angles: tuple[float, float, float]) -> np.ndarray:
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    for axis, angle in zip(np.eye(3), angles):
        step = np.empty(4)
        mujoco.mju_axisAngle2Quat(step, axis, angle)
        mujoco.mju_mulQuat(quat, step, quat.copy())
    return quat


def _add_distractor(world: mujoco.MjsBody, i: int, d: Distractor) -> None:
    kind = mujoco.mjtGeom.mjGEOM_BOX if d.shape == "box" else mujoco.mjtGeom.mjGEOM_CYLINDER
    size = list(d.half) if d.shape == "box" else [min(d.half[:2]), d.half[2], 0]
    world.add_geom(
        name=f"distractor{i}",
        type=kind,
        size=size,
        pos=[d.xy[0], d.xy[1], d.half[2]],
        quat=yaw_quat(d.yaw).tolist(),
        rgba=list(d.rgba),
        contype=0,
        conaffinity=0,
    )


def build_demo_model(
    spec: TaskSpec, variation: Variation, distractors: list[Distractor], rest: np.ndarray, fps: float
) -> mujoco.MjModel:
    """Compile the demonstration scene of ``spec`` for one video."""
    scene = compose_scene(spec, with_robot=False)
    add_demo_hand(scene.worldbody, variation.style, rest)
    for role in spec.objects:
        scene.add_equality(
            name=weld_name(role),
            type=mujoco.mjtEq.mjEQ_WELD,
            name1=PALM_BODY,
            name2=role,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            active=False,
            solref=[0.01, 1.0],
        )
    for i, d in enumerate(distractors):
        _add_distractor(scene.worldbody, i, d)
    model = scene.compile()
    frame = 1.0 / fps
    model.opt.timestep = frame / int(np.ceil(frame / MAX_TIMESTEP - 1e-9))
    # Sleeping stays on (the scene's option): resting objects and the liquid particles in the bottle cost little
    # until the hand takes them; switching a weld on to a moving palm wakes the welded object's tree.
    for light, scale in zip(range(model.nlight), variation.light_scale):
        model.light_diffuse[light] *= scale
        model.light_pos[light] += np.asarray(variation.light_shift)
    model.vis.headlight.ambient[:] = variation.ambient
    if variation.table_rgba is not None:  # profiles other than the training one may recolour the table
        model.geom_rgba[model.geom("table_top").id] = variation.table_rgba
    cam = model.camera("demo").id
    model.cam_pos[cam] += np.asarray(variation.camera_shift)
    quat = np.empty(4)
    mujoco.mju_mulQuat(quat, _rotation_quat(variation.camera_tilt), model.cam_quat[cam].copy())
    model.cam_quat[cam] = quat
    return model


@dataclass(kw_only=True)
class DemoWorld(TaskIds):
    """A compiled demonstration model, its state and the ids the demonstrator uses (the task's, inherited)."""

    spec: TaskSpec
    model: mujoco.MjModel
    data: mujoco.MjData
    hand: HandPoser
    welds: dict[str, int] = field(default_factory=dict)
    dirt_discs: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    mop: str | None = None

    @classmethod
    def create(cls, spec: TaskSpec, model: mujoco.MjModel, variation: Variation) -> DemoWorld:
        world = cls(
            spec=spec,
            model=model,
            data=mujoco.MjData(model),
            hand=HandPoser(model, variation.style),
            welds={role: model.equality(weld_name(role)).id for role in spec.objects},
            **TaskIds.resolve(model, spec),
        )
        spots = [f"{p.prefix}{i}_disc" for p in spec.dirt_sets() for i in range(p.count)]
        if spots:
            world.dirt_discs = np.array([model.geom(name).id for name in spots])
        mops = [role for role, kind in spec.objects.items() if get_kind(kind).base_kind == "mop"]
        world.mop = mops[0] if mops else None
        return world

    def apply_layout(self, layout: Layout, extra: dict[str, tuple[float, float, float]], rng) -> None:
        """Write the layout (plus ``extra`` poses for roles the task holds at reset, e.g. the mop)."""
        apply_layout(self.model, self.data, self, Layout({**layout.poses, **extra}, layout.hand), rng)

    def object_pos(self, role: str) -> np.ndarray:
        return self.data.xpos[self.bodies[role]].copy()

    def activate_weld(self, eq_id: int) -> None:
        """Switch a weld on, holding body 2 at its current pose relative to body 1 (nothing jumps)."""
        model, data = self.model, self.data
        b1, b2 = model.eq_obj1id[eq_id], model.eq_obj2id[eq_id]
        inv1 = np.empty(4)
        mujoco.mju_negQuat(inv1, data.xquat[b1])
        rel_pos = np.empty(3)
        mujoco.mju_rotVecQuat(rel_pos, data.xpos[b2] - data.xpos[b1], inv1)
        rel_quat = np.empty(4)
        mujoco.mju_mulQuat(rel_quat, inv1, data.xquat[b2])
        model.eq_data[eq_id, 0:3] = 0.0
        model.eq_data[eq_id, 3:6] = rel_pos
        model.eq_data[eq_id, 6:10] = rel_quat
        model.eq_data[eq_id, 10] = 1.0
        data.eq_active[eq_id] = 1
