"""The success rule of a chain episode: every task's effect holds at the end, and nothing else changed.

:class:`ChainJudge` is the episode spec's ``evaluate``; it is made at reset from the chain and the settled
start state (:meth:`ChainJudge.start`) and reads only the live MuJoCo state and those start positions. Effects,
per task, with the single-task thresholds:

- ``pick_place(object, target)``: the object rests upright on the coaster, released;
- ``pick_pour(source, target, place)``: at least :data:`POUR_MIN_IN_TARGET` of the bottle's own particles in
  the container, at most :data:`POUR_MAX_SPILLED` elsewhere, and the bottle back, released, on ``place``;
- ``pick_give(object)``: the human holds the object (its weld is on) and the robot no longer touches it;
- ``cleaning(patch)``: at least :data:`MIN_CLEARED` of the patch's spots cleared and the mop back where it
  stood (upright, released, within the place radius of its start).

Side effects (each reported in ``side_effects`` with the instance and how much): an object no task carries
ends more than :data:`SIDE_EFFECT_DISTANCE` from its start or not upright; a patch no task cleans has more
than ``1 - MIN_CLEARED`` of its spots cleared (with 8 spots: any); ``value`` is the distance (m), the tilt
(deg) or the fraction; a bottle no task pours has more than
:data:`POUR_MAX_SPILLED` of its particles outside it. Success: every effect, no side effect, the arm
retracted.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from robosubtask_env import predicates as P
from robosubtask_env.catalog import get_kind
from robosubtask_env.chain import Chain, ChainTask, SceneInstances
from robosubtask_env.scene import SceneIndex
from robosubtask_env.tasks.cleaning import MIN_CLEARED
from robosubtask_env.tasks.common import PLACE_RADIUS, REST_SPEED, grasped, placed, retracted
from robosubtask_env.tasks.pick_pour import POUR_MAX_SPILLED, POUR_MIN_IN_TARGET

#: An instance no task carries may end at most this far (m) from where it stood at the start.
SIDE_EFFECT_DISTANCE = 0.02
#: A patch no task cleans stays dirty: at most this fraction of its spots cleared.
MAX_CLEARED_UNTOUCHED = 1.0 - MIN_CLEARED


def bottle_fractions(
    index: SceneIndex, data: mujoco.MjData, bottle: str, target: str
) -> tuple[float, float, float]:
    """(in ``target``, in the bottle, elsewhere) of the bottle's own particles."""
    source_shape = get_kind(index.spec.objects[bottle]).container
    target_shape = get_kind(index.spec.objects[target]).container
    assert source_shape is not None and target_shape is not None
    return P.particle_fractions(
        data,
        index.particle_sets[bottle],
        index.bodies[bottle],
        source_shape.radius,
        source_shape.total_height,
        index.bodies[target],
        target_shape.radius,
        target_shape.total_height,
    )


@dataclass(frozen=True)
class ChainJudge:
    """``evaluate`` of a chain episode: see the module docstring.

    Attributes:
        chain: the episode's chain.
        start: free object -> its world position once the scene had settled at reset.
        mop: the scene's mop (the tool of cleaning), ``None`` if it has none.
        instances: every instance of the scene -> what it is (its catalogue kind, ``coaster`` or ``dirt_patch``),
            reported in ``info["instances"]``.
    """

    chain: Chain
    start: dict[str, np.ndarray] = field(default_factory=dict)
    mop: str | None = None
    instances: dict[str, str] = field(default_factory=dict)

    @staticmethod
    def start_of(chain: Chain, index: SceneIndex, data: mujoco.MjData) -> ChainJudge:
        """The judge of ``chain`` from the state ``data`` (the settled start of the episode)."""
        start = {role: data.xpos[body].copy() for role, body in index.bodies.items()}
        scene = SceneInstances.of(index.spec)
        instances = {
            **index.spec.objects,
            **dict.fromkeys(scene.coasters, "coaster"),
            **dict.fromkeys(scene.patches, "dirt_patch"),
        }
        return ChainJudge(chain, start, scene.mop, instances)

    @property
    def carried(self) -> set[str]:
        """Objects some task moves (the mop too when the chain cleans)."""
        out = {t.moved for t in self.chain.tasks if t.moved is not None}
        if self.mop is not None and any(t.task == "cleaning" for t in self.chain.tasks):
            out.add(self.mop)
        return out

    def __call__(self, index: SceneIndex, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, Any]:
        tasks = [self._task(t, index, model, data) for t in self.chain.tasks]
        side = self.side_effects(index, data)
        done = all(t["done"] for t in tasks)
        is_retracted = retracted(index, data)
        return {
            "chain": str(self.chain),
            "instances": dict(self.instances),
            "tasks": tasks,
            "side_effects": side,
            "tasks_done": done,
            "no_side_effects": not side,
            "retracted": is_retracted,
            "success": done and not side and is_retracted,
        }

    def _task(self, t: ChainTask, index: SceneIndex, model: mujoco.MjModel, data: mujoco.MjData) -> dict:
        out: dict[str, Any] = {"task": t.task, **dict(t.args)}
        if t.task == "pick_place":
            out["grasped"] = grasped(index, data, t.arg("object"))
            out["placed"] = placed(index, model, data, t.arg("object"), t.arg("target"))
            out["done"] = out["placed"]
        elif t.task == "pick_pour":
            source = t.arg("source")
            f_in, f_src, f_spill = bottle_fractions(index, data, source, t.arg("target"))
            out["grasped"] = grasped(index, data, source)
            out.update(fraction_in_target=f_in, fraction_in_source=f_src, fraction_spilled=f_spill)
            out["poured"] = f_in >= POUR_MIN_IN_TARGET and f_spill <= POUR_MAX_SPILLED
            out["placed"] = placed(index, model, data, source, t.arg("place"))
            out["done"] = out["poured"] and out["placed"]
        elif t.task == "pick_give":
            obj = t.arg("object")
            out["grasped"] = grasped(index, data, obj)
            out["held_by_human"] = P.held_by_human(
                data, index.hand_welds[obj], index.geoms[obj], index.robot_geoms
            )
            out["done"] = out["held_by_human"]
        else:
            patch = next(p for p in index.spec.dirt_sets() if p.role == t.arg("patch"))
            cleared = P.cleared_fraction(data, slice(patch.start, patch.start + patch.count))
            assert self.mop is not None  # parse_chain refuses cleaning without a mop
            out["fraction_cleared"] = cleared
            out["cleaned"] = cleared >= MIN_CLEARED
            out["mop_returned"] = self._back_at_start(index, data, self.mop)
            out["done"] = out["cleaned"] and out["mop_returned"]
        return out

    def _back_at_start(self, index: SceneIndex, data: mujoco.MjData, role: str) -> bool:
        """``role`` rests upright within the place radius of where it stood, released."""
        body = index.bodies[role]
        return (
            P.placed_in_region(data, body, self.start[role], PLACE_RADIUS)
            and P.is_upright(data, body)
            and P.is_released(data, index.geoms[role], index.gripper_geoms)
            and float(np.linalg.norm(data.cvel[body, 3:])) <= REST_SPEED
        )

    def side_effects(self, index: SceneIndex, data: mujoco.MjData) -> list[dict[str, Any]]:
        """Every change the chain did not ask for: ``{"instance", "effect", "value"}`` per finding."""
        out: list[dict[str, Any]] = []
        carried = self.carried
        for role, start in self.start.items():
            if role in carried:
                continue
            body = index.bodies[role]
            moved = float(np.linalg.norm(data.xpos[body] - start))
            if moved > SIDE_EFFECT_DISTANCE:
                out.append({"instance": role, "effect": "moved", "value": moved})
            if not P.is_upright(data, body):
                tilt = float(np.degrees(np.arccos(np.clip(data.xmat[body][8], -1.0, 1.0))))
                out.append({"instance": role, "effect": "knocked_over", "value": tilt})
        cleaned = {t.arg("patch") for t in self.chain.tasks if t.task == "cleaning"}
        for patch in index.spec.dirt_sets():
            if patch.role in cleaned:
                continue
            fraction = P.cleared_fraction(data, slice(patch.start, patch.start + patch.count))
            if fraction > MAX_CLEARED_UNTOUCHED:
                out.append({"instance": patch.role, "effect": "cleaned", "value": fraction})
        poured = {t.arg("source") for t in self.chain.tasks if t.task == "pick_pour"}
        for bottle in index.particle_sets:
            if bottle in poured:
                continue
            shape = get_kind(index.spec.objects[bottle]).container
            assert shape is not None
            pts = data.xpos[index.particle_sets[bottle]]
            inside = P.points_in_container(data, pts, index.bodies[bottle], shape.radius, shape.total_height)
            spilled = 1.0 - float(inside.mean())
            if spilled > POUR_MAX_SPILLED:
                out.append({"instance": bottle, "effect": "spilled", "value": spilled})
        return out
