"""Speed benchmark of the task envs: control steps per second with and without a camera, IK time per step."""

from __future__ import annotations

import copy
import time
from dataclasses import asdict, dataclass

import numpy as np

from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.ik import ArmIK


@dataclass(frozen=True)
class EnvSpeed:
    task: str
    steps_per_s: float
    steps_per_s_camera: float
    camera: str
    physics_ms: float
    #: Control steps per second of CPU time (process time, one thread): fair on a shared machine.
    steps_per_cpu_s: float = 0.0
    #: Mean CPU time (ms) of the staged/dense reward per control step: its measures and tracker (0: sparse).
    reward_ms: float = 0.0

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


def _wiggle(step: int) -> np.ndarray:
    """A smooth ee_delta action sweeping the pinch site around a 10 cm loop with the gripper cycling."""
    phase = 2 * np.pi * step / 80
    return np.array(
        [
            0.3 * np.cos(phase),
            0.3 * np.sin(phase),
            0.2 * np.sin(2 * phase),
            0,
            0,
            0.1 * np.cos(phase),
            float(step // 40 % 2),
        ],
        dtype=np.float32,
    )


def steps_per_second(env: RoboSubtaskEnv, steps: int, seed: int = 0) -> float:
    """Control steps per second over ``steps`` steps after a reset (the reset is not timed)."""
    return _rates(env, steps, seed)[0]


def _rates(env: RoboSubtaskEnv, steps: int, seed: int) -> tuple[float, float]:
    """(steps per wall second, steps per CPU second) over ``steps`` steps after a reset (not timed)."""
    env.reset(seed=seed)
    start, cpu = time.perf_counter(), time.process_time()
    for i in range(steps):
        _, _, terminated, truncated, _ = env.step(_wiggle(i))
        if terminated or truncated:
            env.reset(seed=seed + i + 1)
    return steps / (time.perf_counter() - start), steps / (time.process_time() - cpu)


def bench_task(
    task: str,
    steps: int = 300,
    camera_size: tuple[int, int] = (128, 128),
    seed: int = 0,
    reward_type: str = "sparse",
) -> EnvSpeed:
    """Measure one task: without camera, and with one RGB wrist camera at ``camera_size``, both computing the
    ``reward_type`` reward."""
    plain = RoboSubtaskEnv(task, reward_type=reward_type)
    rate, cpu_rate = _rates(plain, steps, seed)
    physics = _physics_ms(plain, steps)
    reward = reward_ms(plain, steps)
    with_cam = RoboSubtaskEnv(
        task, obs_mode="rgb", cameras=("wrist",), camera_size=camera_size, reward_type=reward_type
    )
    rate_cam = steps_per_second(with_cam, max(steps // 3, 20), seed)
    with_cam.close()
    camera = f"wrist rgb {camera_size[0]}x{camera_size[1]}"
    return EnvSpeed(task, rate, rate_cam, camera, physics, cpu_rate, reward)


def reward_ms(env: RoboSubtaskEnv, steps: int) -> float:
    """Mean CPU time (ms) of the reward alone for one control step (what :meth:`RoboSubtaskEnv.step` adds to
    the sparse reward: the measures and the tracker's step, on a copy so the episode's own is untouched), on the
    same motion; 0 for ``sparse``."""
    if env.reward_type == "sparse":
        return 0.0
    env.reset(seed=0)
    total = 0.0
    for i in range(steps):
        _, _, terminated, truncated, info = env.step(_wiggle(i))
        tracker = copy.copy(env._reward)
        start = time.process_time()
        tracker.step(env._measures(info), info["success"])
        total += time.process_time() - start
        if terminated or truncated:
            env.reset(seed=i + 1)
    return 1000.0 * total / steps


def _physics_ms(env: RoboSubtaskEnv, steps: int) -> float:
    """Mean wall time (ms) of the physics alone for one control step (its sub-steps), on the same motion."""
    import mujoco

    env.reset(seed=0)
    total = 0.0
    for i in range(steps):
        env.step(_wiggle(i))
        start = time.perf_counter()
        mujoco.mj_step(env.model, env.data, env.n_substeps)
        total += time.perf_counter() - start
    return 1000.0 * total / steps


def bench_ik(samples: int = 2000, seed: int = 0) -> dict[str, float]:
    """Median and 95th-percentile time (ms) of one IK step towards random nearby targets."""
    rng = np.random.default_rng(seed)
    ik = ArmIK(dt=0.05)
    pos0, quat0 = ik.pinch_pose()
    times = []
    for _ in range(samples):
        target = pos0 + rng.uniform(-0.1, 0.1, 3)
        start = time.perf_counter()
        ik.solve(target, quat0)
        times.append(time.perf_counter() - start)
    ms = 1000.0 * np.asarray(times)
    return {"ik_median_ms": float(np.median(ms)), "ik_p95_ms": float(np.percentile(ms, 95))}
