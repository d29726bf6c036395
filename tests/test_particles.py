"""The liquid particles: three translational dofs each (qpos = world position), still pouring by physics, and
asleep in the demonstration while the bottle rests, awake once the hand carries it."""

from __future__ import annotations

import mujoco
import numpy as np

from robosubtask_env.demonstrator import demonstrate
from robosubtask_env.demonstrator.demonstrate import record_demonstration
from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.placement import set_particle_position


def test_a_particle_has_three_slide_dofs_and_its_qpos_is_its_world_position() -> None:
    env = RoboSubtaskEnv("pick_pour")
    env.reset(seed=0)
    model, data, idx = env.model, env.data, env.index
    assert np.all(model.body_dofnum[idx.particles] == 3)
    assert np.all(model.jnt_type[model.body_jntadr[idx.particles]] == mujoco.mjtJoint.mjJNT_SLIDE)
    for body, adr in zip(idx.particles, idx.particle_qpos):
        assert np.allclose(data.xpos[body], data.qpos[adr : adr + 3])
    target = data.xpos[idx.bodies["target"]] + [0.0, 0.0, 0.03]
    set_particle_position(data, int(idx.particle_qpos[0]), target)
    mujoco.mj_forward(model, data)
    assert np.allclose(data.xpos[idx.particles[0]], target)
    # A fresh model parks the particles below the table, apart from each other.
    parked = mujoco.MjData(model)
    mujoco.mj_forward(model, parked)
    z = parked.xpos[idx.particles, 2]
    assert np.all(z < -0.9) and len(np.unique(np.round(z, 3))) == len(z)


def test_demonstration_particles_sleep_in_the_resting_bottle_and_wake_when_it_is_carried(monkeypatch) -> None:
    awake: list[int] = []
    holding: list[bool] = []
    original = mujoco.mj_step
    seen: dict[str, object] = {}

    def step(model, data, nstep=1):
        original(model, data, nstep)
        if "particles" not in seen:
            seen["particles"] = np.array(
                [b for b in range(model.nbody) if model.body(b).name.startswith("particle")]
            )
            seen["welds"] = [e for e in range(model.neq) if model.equality(e).name.startswith("demo_grasp")]
        awake.append(int(np.count_nonzero(data.body_awake[seen["particles"]])))
        holding.append(bool(np.any(data.eq_active[seen["welds"]])))

    monkeypatch.setattr(demonstrate.mujoco, "mj_step", step)
    demo = record_demonstration("pick_pour", 0, render=False)
    awake_arr, holding_arr = np.array(awake), np.array(holding)
    first_hold = int(np.argmax(holding_arr))
    assert first_hold > 0 and awake_arr[first_hold - 50 : first_hold].max() == 0  # asleep before the pick
    assert awake_arr[holding_arr].mean() > 15  # carried and poured: awake
    assert demo.outcome["fraction_in_target"] >= 0.7 and demo.outcome["fraction_spilled"] <= 0.15
