"""The human partner of the hand-over task: a mocap hand that takes an object the robot presents and releases.

The human is not under test, so once the robot holds the object inside the hand's zone and commands its
gripper open, the hand takes the object with a weld constraint (set to the current relative pose, so nothing
jumps) and then draws it back. Everything the receiver decides from lives in the MuJoCo state (the object's
pose, the weld's activation, the hand's mocap pose) apart from the model's weld pose, which the env restores on
reset.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

SKIN_RGBA = (0.87, 0.67, 0.53, 1.0)
#: The object must be within this distance of the palm's grasp point to be taken (m).
TAKE_RADIUS = 0.08
#: How far (m) and how fast (m per control step) the hand draws the object back after taking it.
WITHDRAW_DISTANCE = 0.12
WITHDRAW_STEP = 0.006
#: ... and which way: away from the robot (-y) and a little up (normalised where it is used).
WITHDRAW_DIRECTION = (0.0, -1.0, 0.3)
#: Where the palm takes an object, in the hand body's frame (the hand region places the body's origin) ...
GRASP_SITE_OFFSET = (0.0, -0.05, 0.03)
#: ... and the hand's orientation in a layout (w, x, y, z): turned half about z, palm towards the workspace (+y).
PALM_QUAT = (0.0, 0.0, 0.0, 1.0)


def add_human_hand(world: mujoco.MjsBody, name: str = "human_hand") -> mujoco.MjsBody:
    """A visual-only right hand (palm, four fingers, thumb) on a mocap body, palm facing the robot (-y)."""
    hand = world.add_body(name=name, mocap=True, pos=[0.5, -0.45, 0.25])
    visual = dict(contype=0, conaffinity=0, rgba=list(SKIN_RGBA), group=1)
    hand.add_geom(name=f"{name}_palm", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.045, 0.012, 0.05], **visual)
    hand.add_geom(
        name=f"{name}_forearm",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0, 0.01, -0.05, 0, 0.08, -0.28],
        size=[0.03, 0, 0],
        **visual,
    )
    for i, dx in enumerate((-0.03, -0.01, 0.01, 0.03)):
        hand.add_geom(
            name=f"{name}_finger{i}",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[dx, -0.005, 0.05, dx, -0.035, 0.085],
            size=[0.008, 0, 0],
            **visual,
        )
    hand.add_geom(
        name=f"{name}_thumb",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[-0.045, -0.01, 0.0, -0.06, -0.045, 0.03],
        size=[0.009, 0, 0],
        **visual,
    )
    hand.add_site(name=f"{name}_grasp", pos=list(GRASP_SITE_OFFSET), size=[0.01, 0, 0], group=4)
    return hand


@dataclass(frozen=True)
class HumanReceiver:
    """Ids the receiver needs, resolved once per compiled model: the objects it may take, each with its weld
    (``object_bodies[i]`` by ``weld_eqs[i]``). The hand holds one object at a time: while one weld is on, it
    takes no other."""

    hand_mocap: int
    grasp_site: int
    object_bodies: tuple[int, ...]
    weld_eqs: tuple[int, ...]
    withdraw_dir: np.ndarray
    withdraw_distance: float = WITHDRAW_DISTANCE

    def pre_step(
        self, model: mujoco.MjModel, data: mujoco.MjData, gripper_command: float, start_pos: np.ndarray
    ) -> None:
        """Run once per control step before physics: take the object or draw it back.

        Args:
            gripper_command: the robot's gripper command for this step (0 = open, 1 = closed).
            start_pos: where the hand waited at reset (the withdraw reference).
        """
        if any(data.eq_active[eq] for eq in self.weld_eqs):
            moved = float(np.dot(data.mocap_pos[self.hand_mocap] - start_pos, self.withdraw_dir))
            if moved < self.withdraw_distance:
                data.mocap_pos[self.hand_mocap] += WITHDRAW_STEP * self.withdraw_dir
            return
        if gripper_command >= 0.5:
            return
        grasp = data.site_xpos[self.grasp_site]
        distances = [float(np.linalg.norm(data.xpos[body] - grasp)) for body in self.object_bodies]
        nearest = int(np.argmin(distances))
        if distances[nearest] <= TAKE_RADIUS:
            self._weld_at_current_pose(model, data, self.object_bodies[nearest], self.weld_eqs[nearest])

    @staticmethod
    def _weld_at_current_pose(model: mujoco.MjModel, data: mujoco.MjData, body: int, weld_eq: int) -> None:
        hand_body = model.eq_obj1id[weld_eq]
        pos1, quat1 = data.xpos[hand_body], data.xquat[hand_body]
        pos2, quat2 = data.xpos[body], data.xquat[body]
        inv1 = np.empty(4)
        mujoco.mju_negQuat(inv1, quat1)
        rel_pos = np.empty(3)
        mujoco.mju_rotVecQuat(rel_pos, pos2 - pos1, inv1)
        rel_quat = np.empty(4)
        mujoco.mju_mulQuat(rel_quat, inv1, quat2)
        # Weld data: anchor (3), relative pose of body2 in body1 (pos 3, quat 4), torque scale (1).
        model.eq_data[weld_eq, 0:3] = 0.0
        model.eq_data[weld_eq, 3:6] = rel_pos
        model.eq_data[weld_eq, 6:10] = rel_quat
        model.eq_data[weld_eq, 10] = 1.0
        data.eq_active[weld_eq] = 1
