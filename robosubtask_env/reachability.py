"""Reachability of Cartesian pinch-site goals for the Gen3 (pure kinematics, Pinocchio's FK and Jacobians): the
skills' plan-stage check of every goal, and the chain scene's layout sampler.

The arm model is Pinocchio's reading of the project's own MJCF (``assets/kinova_gen3/gen3.xml``), the fingers
locked open, so its kinematics are MuJoCo's (tested to < 1 mm). A goal is a pinch-site position in the world,
optionally with an orientation (quaternion w, x, y, z). :meth:`ReachabilityChecker.reachable` decides, in order:

1. below the work surface (the table top, z = 0 in the task scenes), or, with an orientation, the tool flange
   below it: unreachable, no IK needed;
2. farther from the shoulder (joint 2's height on joint 1's axis) than the chain's length to the pinch site:
   unreachable, no IK needed;
3. otherwise damped least-squares IK from the ``ready`` posture and a few seeded random postures inside the
   joint limits (each step projected back into them). The goal is reachable if one run ends within the
   tolerances with the wrist and flange above the work surface; the result carries the residual and the joints.

Use in the executor (one call before a skill moves, on the goals it is about to send)::

    unreachable = REACH.check([Pose(goal, quat)])  # REACH = ReachabilityChecker(), built once
    if unreachable:
        raise SkillFailure(unreachable[0].reason)

It is kinematics only: no collision checking beyond the work-surface plane, no joint speeds or path.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from typing import Final

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from robosubtask_env import gen3
from robosubtask_env.scene import ARM_BASE_POS

__all__ = ["TABLE_TOP_Z", "Pose", "ReachResult", "ReachabilityChecker", "Unreachable", "reachable"]

#: World height of the task scenes' table top (robosubtask_env.parts.add_table puts it at z = 0).
TABLE_TOP_Z: Final[float] = 0.0
#: A goal counts as reached within these residuals (m, rad).
POSITION_TOLERANCE: Final[float] = 1e-3
ORIENTATION_TOLERANCE: Final[float] = 1e-2
#: IK: random seeds besides ``ready``, iterations per seed, damping, and the largest joint step (rad) per iteration.
N_RANDOM_SEEDS: Final[int] = 8
MAX_ITERATIONS: Final[int] = 100
DAMPING: Final[float] = 1e-4
MAX_JOINT_STEP: Final[float] = 0.4
#: A seed is abandoned when its error has shrunk by less than 2 % over the last 10 iterations.
STALL_WINDOW: Final[int] = 10
STALL_RATIO: Final[float] = 0.98
#: Joints whose frames must stay above the work surface in a solution (the forearm onwards; the shoulder sits on
#: the table).
CLEARANCE_JOINTS: Final[tuple[str, ...]] = ("joint_4", "joint_5", "joint_6", "joint_7")


@dataclass(frozen=True)
class Pose:
    """A pinch-site goal in the world frame: ``position`` (3,) and optionally ``quat`` (w, x, y, z)."""

    position: NDArray[np.float64]
    quat: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        pos = np.asarray(self.position, dtype=float)
        if pos.shape != (3,) or not np.isfinite(pos).all():
            raise ValueError(f"position must be 3 finite numbers, got {self.position!r}")
        object.__setattr__(self, "position", pos)
        if self.quat is not None:
            quat = np.asarray(self.quat, dtype=float)
            if quat.shape != (4,) or not np.isfinite(quat).all() or np.linalg.norm(quat) < 1e-9:
                raise ValueError(
                    f"quat must be 4 finite numbers (w, x, y, z) with non-zero norm, got {self.quat!r}"
                )
            object.__setattr__(self, "quat", quat / np.linalg.norm(quat))


@dataclass(frozen=True)
class ReachResult:
    """The verdict on one goal.

    Attributes:
        reachable: a joint configuration within the limits reaches the goal within the tolerances.
        position_residual: distance (m) between the goal and the best pinch-site position found (for the
            no-IK verdicts: how far outside the bound the goal lies).
        orientation_residual: angle (rad) between the goal and the best orientation found (0 without ``quat``).
        q: the best joint angles found (7,), ``None`` for the no-IK verdicts.
        iterations: IK iterations spent, all seeds together.
        reason: why it is unreachable (empty when reachable).
    """

    reachable: bool
    position_residual: float
    orientation_residual: float
    q: NDArray[np.float64] | None
    iterations: int
    reason: str = ""


@dataclass(frozen=True)
class Unreachable:
    """A goal of a checked sequence that the arm cannot reach: its index, the goal and the verdict."""

    index: int
    pose: Pose
    result: ReachResult

    @property
    def reason(self) -> str:
        return f"goal {self.index} at {np.round(self.pose.position, 3).tolist()} is unreachable: {self.result.reason}"


def _quat_matrix(quat: NDArray[np.float64]) -> NDArray[np.float64]:
    return pin.Quaternion(*quat).toRotationMatrix()  # Pinocchio's four-scalar constructor is (w, x, y, z)


class ReachabilityChecker:
    """Reachability of pinch-site goals for one Gen3 mounted at ``base_pos``/``base_quat`` (world frame).

    Args:
        base_pos, base_quat: the arm's base pose in the world (default: the task scenes').
        surface_z: world height of the work surface (goals and the wrist must stay above it); ``None``: none.
        n_random_seeds: random IK seeds besides ``ready``; ``seed`` makes them reproducible.
    """

    def __init__(
        self,
        base_pos: ArrayLike = ARM_BASE_POS,
        base_quat: ArrayLike = (1.0, 0.0, 0.0, 0.0),
        surface_z: float | None = TABLE_TOP_Z,
        n_random_seeds: int = N_RANDOM_SEEDS,
        seed: int = 0,
    ) -> None:
        full = pin.buildModelFromMJCF(str(gen3.GEN3_XML))
        fingers = [full.getJointId(name) for name in gen3.FINGER_JOINTS]
        self.model = pin.buildReducedModel(full, fingers, pin.neutral(full))
        self.data = self.model.createData()
        if [self.model.names[i] for i in range(1, self.model.njoints)] != list(gen3.JOINT_NAMES):
            raise RuntimeError("the Pinocchio model's joints are not joint_1 ... joint_7 in order")
        self.pinch = self.model.getFrameId(gen3.PINCH_SITE)
        self.flange = self.model.getFrameId(gen3.FLANGE_SITE)
        self._clearance = [self.model.getJointId(name) for name in CLEARANCE_JOINTS]
        self.lower = self.model.lowerPositionLimit.copy()
        self.upper = self.model.upperPositionLimit.copy()
        self.base_pos = np.asarray(base_pos, dtype=float)
        self.base_rot = _quat_matrix(Pose(np.zeros(3), np.asarray(base_quat, dtype=float)).quat)
        self.surface_z = surface_z
        ready = full.referenceConfigurations["ready"][
            [full.idx_qs[full.getJointId(n)] for n in gen3.JOINT_NAMES]
        ]
        rng = np.random.default_rng(seed)
        self.seeds = [ready, *rng.uniform(self.lower, self.upper, size=(n_random_seeds, self.model.nq))]
        self.shoulder, self.reach = self._shoulder_and_reach()
        #: The pinch site in the flange frame (both on the last link: constant).
        self._pinch_in_flange = self.data.oMf[self.flange].actInv(self.data.oMf[self.pinch])

    def _shoulder_and_reach(self) -> tuple[NDArray[np.float64], float]:
        """A fixed point of the shoulder (joint 2's origin projected on joint 1's axis, base frame) and an upper
        bound on its distance to the pinch site: the sum of the rigid segments from it through every joint origin
        (triangle inequality; joint 1 only turns joint 2's origin about that point)."""
        pin.framesForwardKinematics(self.model, self.data, pin.neutral(self.model))
        points = [self.data.oMi[j].translation.copy() for j in range(2, self.model.njoints)]
        points.append(self.data.oMf[self.pinch].translation.copy())
        first = self.data.oMi[1]
        axis = first.rotation[:, 2]  # MJCF hinge axes of the Gen3 are the joint frames' z
        centre = first.translation + axis * float(axis @ (points[0] - first.translation))
        points.insert(0, centre)
        return centre, float(sum(np.linalg.norm(b - a) for a, b in zip(points, points[1:])))

    # ------------------------------------------------------------------------------------------ kinematics
    def forward(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Pinch-site world position (3,) and rotation matrix (3, 3) at joint angles ``q`` (7,)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        placement = self.data.oMf[self.pinch]
        return self.base_rot @ placement.translation + self.base_pos, self.base_rot @ placement.rotation

    def _clear_of_surface(self) -> bool:
        """After FK: the wrist joints and the flange lie above the work surface (world frame)."""
        if self.surface_z is None:
            return True
        points = [self.data.oMi[j].translation for j in self._clearance]
        points.append(pin.updateFramePlacement(self.model, self.data, self.flange).translation)
        heights = [float(self.base_rot[2] @ p + self.base_pos[2]) for p in points]
        return min(heights) >= self.surface_z

    def _solve(self, target: pin.SE3, with_orientation: bool, q: NDArray[np.float64]) -> tuple:
        """Damped least squares from ``q``: returns (q, position residual, orientation residual, iterations)."""
        history: list[float] = []
        for it in range(1, MAX_ITERATIONS + 1):
            pin.forwardKinematics(self.model, self.data, q)
            current = pin.updateFramePlacement(self.model, self.data, self.pinch)
            if with_orientation:
                error_se3 = current.actInv(target)  # the goal seen from the current pinch frame
                error = pin.log6(error_se3).vector
                # d(error)/dq up to its sign (the step below follows Pinocchio's own IK example).
                local_jac = pin.computeFrameJacobian(self.model, self.data, q, self.pinch)
                jac = pin.Jlog6(error_se3.inverse()) @ local_jac
                pos_res = float(np.linalg.norm(target.translation - current.translation))
                rot_res = float(np.linalg.norm(error[3:]))
            else:
                error = target.translation - current.translation
                jac = pin.computeFrameJacobian(
                    self.model, self.data, q, self.pinch, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
                )[:3]
                pos_res, rot_res = float(np.linalg.norm(error)), 0.0
            if pos_res <= POSITION_TOLERANCE and rot_res <= ORIENTATION_TOLERANCE:
                return q, pos_res, rot_res, it
            history.append(float(np.linalg.norm(error)))
            if it > STALL_WINDOW and history[-1] > STALL_RATIO * history[-1 - STALL_WINDOW]:
                return q, pos_res, rot_res, it  # stuck at a limit or a reach boundary: next seed
            step = jac.T @ np.linalg.solve(jac @ jac.T + DAMPING * np.eye(jac.shape[0]), error)
            largest = float(np.max(np.abs(step)))
            if largest > MAX_JOINT_STEP:
                step *= MAX_JOINT_STEP / largest
            q = np.clip(pin.integrate(self.model, q, step), self.lower, self.upper)
        return q, pos_res, rot_res, it

    # ------------------------------------------------------------------------------------------ verdicts
    def reachable(self, position: ArrayLike, quat: ArrayLike | None = None) -> ReachResult:
        """Whether the pinch site can reach ``position`` (world, m) with orientation ``quat`` (w, x, y, z;
        ``None``: any orientation) within the joint limits; see the module docstring for the order of tests."""
        goal = Pose(
            np.asarray(position, dtype=float), None if quat is None else np.asarray(quat, dtype=float)
        )
        if self.surface_z is not None and goal.position[2] < self.surface_z:
            depth = self.surface_z - float(goal.position[2])
            return ReachResult(False, depth, 0.0, None, 0, f"{depth * 1e3:.0f} mm below the work surface")
        local = self.base_rot.T @ (goal.position - self.base_pos)
        distance = float(np.linalg.norm(local - self.shoulder))
        if distance > self.reach:
            return ReachResult(
                False,
                distance - self.reach,
                0.0,
                None,
                0,
                f"{distance:.3f} m from the shoulder, beyond the arm's {self.reach:.3f} m reach",
            )
        rotation = np.eye(3) if goal.quat is None else self.base_rot.T @ _quat_matrix(goal.quat)
        target = pin.SE3(rotation, local)
        if goal.quat is not None and self.surface_z is not None:
            flange = (target * self._pinch_in_flange.inverse()).translation  # fixed by the goal's orientation
            depth = self.surface_z - float(self.base_rot[2] @ flange + self.base_pos[2])
            if depth > 0:
                return ReachResult(
                    False,
                    depth,
                    0.0,
                    None,
                    0,
                    f"the tool flange would be {depth * 1e3:.0f} mm below the work surface",
                )
        best: tuple | None = None
        total = 0
        for start in self.seeds:
            q, pos_res, rot_res, its = self._solve(target, goal.quat is not None, start.copy())
            total += its
            converged = pos_res <= POSITION_TOLERANCE and rot_res <= ORIENTATION_TOLERANCE
            if converged and self._clear_of_surface():
                return ReachResult(True, pos_res, rot_res, q, total)
            if best is None or pos_res + rot_res < best[1] + best[2]:
                best = (q, pos_res, rot_res, converged)
        assert best is not None
        q, pos_res, rot_res, converged = best
        why = (
            "every solution found puts the wrist below the work surface"
            if converged
            else f"no joint configuration within the limits reaches it (best: {pos_res * 1e3:.1f} mm, "
            f"{np.degrees(rot_res):.1f} deg off after {len(self.seeds)} IK seeds)"
        )
        return ReachResult(False, pos_res, rot_res, q, total, why)

    def check(self, goals: Sequence[Pose]) -> list[Unreachable]:
        """The goals of ``goals`` the arm cannot reach (empty: all reachable), in order."""
        out = []
        for i, goal in enumerate(goals):
            result = self.reachable(goal.position, goal.quat)
            if not result.reachable:
                out.append(Unreachable(i, goal, result))
        return out


@cache
def _default_checker() -> ReachabilityChecker:
    return ReachabilityChecker()


def reachable(position: ArrayLike, quat: ArrayLike | None = None) -> ReachResult:
    """:meth:`ReachabilityChecker.reachable` of a shared checker for the task scenes' arm (built on first use)."""
    return _default_checker().reachable(position, quat)
