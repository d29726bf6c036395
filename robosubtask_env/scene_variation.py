"""Visual variation of the robot's scene at reset: lighting, table colour and static clutter on the table.

The same kinds of variation the demonstrator draws for its videos (its lighting ranges and its distractor
sampler and palette, :mod:`robosubtask_env.demonstrator.variation`), plus the table's colour, so that the
robot's perception can be benchmarked under variation (``env.reset(options={"variation": True})`` or
``RoboSubtaskEnv(..., variation=True)``). Clutter objects are visual only (no contacts), so the physics of an
episode does not depend on them. They live in a fixed number of slots compiled into the robot's scene (one box
and one cylinder mocap body per slot), parked below the floor when unused; nothing is recompiled at reset.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from robosubtask_env.task import Layout, TaskSpec

__all__ = ["CLUTTER_SLOTS", "ClutterSlots", "SceneVariation", "add_clutter_slots", "sample_scene_variation"]

#: Clutter slots compiled into the robot's scene (the demonstrator draws 0-3 distractors).
CLUTTER_SLOTS = 3
#: Where unused clutter waits (world, m): below the floor, out of every camera's view.
PARKED = (0.0, 0.0, -3.0)
SHAPES = ("box", "cylinder")
#: Table-top finishes (RGB) a variation picks from: the nominal wood, light oak, walnut, cherry, grey laminate
#: and slate; none as pale as the white place disc. The pick is then scaled in brightness by TABLE_BRIGHTNESS.
TABLE_FINISHES = (
    (0.62, 0.52, 0.42),
    (0.72, 0.6, 0.45),
    (0.45, 0.33, 0.24),
    (0.6, 0.4, 0.32),
    (0.5, 0.5, 0.52),
    (0.4, 0.45, 0.5),
)
TABLE_BRIGHTNESS = (0.85, 1.1)


def _slot_name(i: int, shape: str) -> str:
    return f"clutter{i}_{shape}"


def add_clutter_slots(world: mujoco.MjsBody, n: int = CLUTTER_SLOTS) -> None:
    """Add ``n`` parked clutter slots (a box and a cylinder mocap body each, no collisions)."""
    geom_types = {"box": mujoco.mjtGeom.mjGEOM_BOX, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER}
    for i in range(n):
        for shape in SHAPES:
            body = world.add_body(name=_slot_name(i, shape), mocap=True, pos=list(PARKED))
            body.add_geom(type=geom_types[shape], size=[0.02, 0.02, 0.02], contype=0, conaffinity=0, group=1)


@dataclass(frozen=True)
class SceneVariation:
    """One episode's lighting, table colour and clutter (demonstrator :class:`Distractor` records)."""

    light_scale: tuple[float, float]
    light_shift: tuple[float, float, float]
    ambient: float
    table_rgb: tuple[float, float, float]
    clutter: tuple  # of robosubtask_env.demonstrator.variation.Distractor


def sample_scene_variation(
    spec: TaskSpec, layout: Layout, rng: np.random.Generator, slots: int = CLUTTER_SLOTS
) -> SceneVariation:
    """Draw lighting and clutter as the demonstrator does, and a table finish; clutter keeps clear of the layout."""
    from robosubtask_env.demonstrator.variation import sample_distractors, sample_variation  # noqa: PLC0415

    demo = sample_variation(rng)
    occupied = [(x, y, spec.footprint(role)) for role, (x, y, _) in layout.poses.items()]
    if layout.hand is not None:
        occupied.append((layout.hand[0], layout.hand[1], 0.06))
    clutter = sample_distractors(min(demo.distractor_count, slots), occupied, rng)
    finish = np.asarray(TABLE_FINISHES[int(rng.integers(len(TABLE_FINISHES)))])
    tint = np.clip(finish * rng.uniform(*TABLE_BRIGHTNESS), 0.0, 1.0)
    return SceneVariation(
        light_scale=demo.light_scale,
        light_shift=demo.light_shift,
        ambient=demo.ambient,
        table_rgb=tuple(float(c) for c in tint),
        clutter=tuple(clutter),
    )


class ClutterSlots:
    """Applies a :class:`SceneVariation` to a compiled robot scene and restores the nominal look."""

    def __init__(self, model: mujoco.MjModel, table_geom: int, slots: int = CLUTTER_SLOTS) -> None:
        self.table_geom = table_geom
        self.mocap: dict[tuple[int, str], int] = {}
        self.geom: dict[tuple[int, str], int] = {}
        for i in range(slots):
            for shape in SHAPES:
                body = model.body(_slot_name(i, shape)).id
                self.mocap[i, shape] = int(model.body_mocapid[body])
                self.geom[i, shape] = int(model.body_geomadr[body])
        self.slots = slots
        self._light_diffuse = model.light_diffuse.copy()
        self._light_pos = model.light_pos.copy()
        self._ambient = model.vis.headlight.ambient.copy()
        self._table_rgba = model.geom_rgba[table_geom].copy()

    def restore(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Nominal lights and table colour; every clutter slot parked."""
        model.light_diffuse[:] = self._light_diffuse
        model.light_pos[:] = self._light_pos
        model.vis.headlight.ambient[:] = self._ambient
        model.geom_rgba[self.table_geom] = self._table_rgba
        for mocap in self.mocap.values():
            data.mocap_pos[mocap] = PARKED
            data.mocap_quat[mocap] = (1.0, 0.0, 0.0, 0.0)

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData, variation: SceneVariation) -> None:
        """Restore, then set the variation's lights, table colour and clutter."""
        self.restore(model, data)
        for light, scale in zip(range(model.nlight), variation.light_scale, strict=False):
            model.light_diffuse[light] *= scale
            model.light_pos[light] += np.asarray(variation.light_shift)
        model.vis.headlight.ambient[:] = variation.ambient
        model.geom_rgba[self.table_geom, :3] = variation.table_rgb
        for i, item in enumerate(variation.clutter[: self.slots]):
            geom, mocap = self.geom[i, item.shape], self.mocap[i, item.shape]
            half = item.half if item.shape == "box" else (min(item.half[:2]), item.half[2], 0.0)
            model.geom_size[geom] = half
            model.geom_rgba[geom] = item.rgba
            data.mocap_pos[mocap] = (item.xy[0], item.xy[1], item.half[2])
            mujoco.mju_axisAngle2Quat(data.mocap_quat[mocap], np.array([0.0, 0.0, 1.0]), item.yaw)
