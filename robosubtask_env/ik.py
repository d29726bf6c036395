"""Differential IK for the Gen3 with mink: Cartesian pinch-site targets -> joint position targets.

The solver works on the arm alone (:func:`robosubtask_env.gen3.load_gen3_model`, base at its origin), so the
scene's free objects never enter the QP. Targets are given in the arm's base frame. Each call to
:meth:`ArmIK.solve` takes one step of length ``dt`` from the current reference configuration with a
:class:`mink.FrameTask` on the pinch site, a low-weight :class:`mink.PostureTask` towards the ``ready`` posture
(it settles the redundant elbow), and joint position and velocity limits, so the joint targets it returns
never move faster than the Gen3's published joint speeds.
"""

from __future__ import annotations

import mink
import mujoco
import numpy as np

from robosubtask_env import gen3

#: Task weights and solver settings (see module docstring).
POSITION_COST = 1.0
ORIENTATION_COST = 1.0
POSTURE_COST = 2e-3
DAMPING = 1e-4
SOLVER = "daqp"


class ArmIK:
    """Stateful IK solver; keep one per env.

    Args:
        dt: the control period (s) the velocity limits are enforced over.
        velocity_scale: fraction of the published joint speed limits the solver may use.
    """

    def __init__(self, dt: float, velocity_scale: float = 1.0) -> None:
        if not dt > 0:
            raise ValueError(f"dt must be positive, got {dt}")
        self.model = gen3.load_gen3_model()
        self.dt = float(dt)
        self.configuration = mink.Configuration(self.model)
        self.configuration.update_from_keyframe("ready")
        self.arm_qpos = gen3.arm_qpos_indices(self.model)
        self.frame_task = mink.FrameTask(
            frame_name=gen3.PINCH_SITE,
            frame_type="site",
            position_cost=POSITION_COST,
            orientation_cost=ORIENTATION_COST,
            lm_damping=1e-3,
        )
        self.posture_task = mink.PostureTask(self.model, cost=POSTURE_COST)
        self.posture_task.set_target_from_configuration(self.configuration)
        velocities = {
            name: float(limit * velocity_scale) for name, limit in zip(gen3.JOINT_NAMES, gen3.VELOCITY_LIMITS)
        }
        self.limits = [mink.ConfigurationLimit(self.model), mink.VelocityLimit(self.model, velocities)]
        self.tasks = [self.frame_task, self.posture_task]
        self._site_id = self.model.site(gen3.PINCH_SITE).id
        margin = 1e-4
        self._q_low = gen3.POSITION_LIMITS[:, 0] + margin
        self._q_high = gen3.POSITION_LIMITS[:, 1] - margin
        #: How many solves fell back because the QP had no solution (see :meth:`solve`).
        self.fallbacks = 0

    def reset(self, q_arm: np.ndarray) -> None:
        """Set the reference configuration to the arm joint angles ``q_arm`` (7,), clamped into the joint limits
        (a reference outside them would make the limit constraints infeasible)."""
        q = self.configuration.q.copy()
        q[self.arm_qpos] = np.clip(q_arm, self._q_low, self._q_high)
        self.configuration.update(q)

    @property
    def q_arm(self) -> np.ndarray:
        """The current reference joint angles (7,)."""
        return self.configuration.q[self.arm_qpos].copy()

    def pinch_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Pinch-site position and quaternion (w, x, y, z) of the reference configuration, base frame."""
        data = self.configuration.data
        pos = data.site_xpos[self._site_id].copy()
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, data.site_xmat[self._site_id])
        return pos, quat

    def solve(self, target_pos: np.ndarray, target_quat: np.ndarray) -> np.ndarray:
        """Advance the reference configuration one control period towards the target; return joint targets.

        Args:
            target_pos: pinch-site position in the base frame (3,).
            target_quat: pinch-site orientation (w, x, y, z) in the base frame (4,), unit norm.
        """
        target = mink.SE3.from_rotation_and_translation(
            mink.SO3(np.asarray(target_quat)), np.asarray(target_pos)
        )
        self.frame_task.set_target(target)
        try:
            velocity = mink.solve_ik(
                self.configuration, self.tasks, self.dt, SOLVER, damping=DAMPING, limits=self.limits
            )
        except mink.NoSolutionFound:
            # Rare: numerical infeasibility at a limit. Keep the speed limits only; failing that, hold still.
            self.fallbacks += 1
            try:
                velocity = mink.solve_ik(
                    self.configuration, self.tasks, self.dt, SOLVER, damping=DAMPING, limits=self.limits[1:]
                )
            except mink.NoSolutionFound:
                velocity = np.zeros(self.model.nv)
        self.configuration.integrate_inplace(velocity, self.dt)
        return self.q_arm
