"""What the liquid particles cost: physics time per MuJoCo step in a pick & pour demonstration and execution.

Every ``mj_step`` of a demonstration (robot-free world) and of a skill execution (the robot's env) is timed in
thread CPU time, with its contact count split into particle-particle, particle-other and other contacts and
the number of awake particles. Every :data:`PROBE_EVERY`-th step is also replayed from a copy of its state on
two copies of the model: one whose particles do not collide with each other, one whose particles collide with
nothing, so the same states give the step's cost with and without the particles' contacts. The replays are
timed separately and do not touch the episode.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np

from robosubtask_env.parts import PARTICLE_BIT

#: One step in this many is replayed on the two probe models (enough samples, little overhead).
PROBE_EVERY = 10
#: Names of the probe variants, in table order.
VARIANTS = ("as is", "no particle-particle", "no particle contacts")


@dataclass
class StepStats:
    """Physics statistics over the ``mj_step`` calls of one phase."""

    steps: int = 0
    cpu_s: float = 0.0
    contacts: float = 0.0
    particle_particle: float = 0.0
    particle_other: float = 0.0
    awake_particles: float = 0.0
    probe_us: dict[str, list[float]] = field(default_factory=lambda: {v: [] for v in VARIANTS})

    def summary(self) -> dict[str, float]:
        n = max(self.steps, 1)
        out = {
            "steps": self.steps,
            "physics_cpu_s": round(self.cpu_s, 3),
            "us_per_step": round(1e6 * self.cpu_s / n, 1),
            "contacts": round(self.contacts / n, 1),
            "particle_particle": round(self.particle_particle / n, 1),
            "particle_other": round(self.particle_other / n, 1),
            "awake_particles": round(self.awake_particles / n, 1),
        }
        for name, samples in self.probe_us.items():
            key = "probe_us " + name
            out[key] = round(float(np.mean(samples)), 1) if samples else float("nan")
        return out


class _Probe:
    """Per-model helpers: which geoms and bodies are particles, and the two probe models."""

    def __init__(self, model: mujoco.MjModel) -> None:
        names = [model.body(int(b)).name for b in model.geom_bodyid]
        self.particle_geom = np.array([n.startswith("particle") for n in names], dtype=bool)
        self.particle_body = np.array([model.body(b).name.startswith("particle") for b in range(model.nbody)])
        self.models = {"as is": model}
        apart = copy.copy(model)  # MjModel's copy is a full copy
        apart.geom_conaffinity[self.particle_geom] &= ~PARTICLE_BIT
        self.models["no particle-particle"] = apart
        ghost = copy.copy(model)
        ghost.geom_contype[self.particle_geom] = 0
        ghost.geom_conaffinity[self.particle_geom] = 0
        self.models["no particle contacts"] = ghost
        self.scratch = mujoco.MjData(model)


@contextmanager
def measure_steps(stats: StepStats) -> Iterator[None]:
    """Time every ``mujoco.mj_step`` call inside the block into ``stats`` (the original is restored after)."""
    original: Callable = mujoco.mj_step
    probes: dict[int, _Probe] = {}
    calls = [0]

    def timed(model: mujoco.MjModel, data: mujoco.MjData, nstep: int = 1) -> None:
        start = time.thread_time()
        original(model, data, nstep)
        stats.cpu_s += time.thread_time() - start
        stats.steps += nstep
        probe = probes.get(id(model))
        if probe is None:
            probe = probes[id(model)] = _Probe(model)
        ncon = data.ncon
        g1, g2 = data.contact.geom1[:ncon], data.contact.geom2[:ncon]
        p1, p2 = probe.particle_geom[g1], probe.particle_geom[g2]
        stats.contacts += nstep * ncon
        stats.particle_particle += nstep * int(np.sum(p1 & p2))
        stats.particle_other += nstep * int(np.sum(p1 ^ p2))
        sleeping = model.opt.enableflags & mujoco.mjtEnableBit.mjENBL_SLEEP
        awake = data.body_awake[probe.particle_body] if sleeping else np.ones(int(probe.particle_body.sum()))
        stats.awake_particles += nstep * int(np.count_nonzero(awake))
        calls[0] += 1
        if calls[0] % PROBE_EVERY == 0:
            for name, variant in probe.models.items():
                mujoco.mj_copyData(probe.scratch, model, data)
                start = time.thread_time()
                original(variant, probe.scratch)
                stats.probe_us[name].append(1e6 * (time.thread_time() - start))

    mujoco.mj_step = timed
    try:
        yield
    finally:
        mujoco.mj_step = original


@dataclass(frozen=True)
class PourEpisode:
    """One pick & pour episode's costs and pour margins."""

    seed: int
    demo_cpu_s: float
    demo: dict[str, float]
    demo_in_target: float
    demo_spilled: float
    execution_cpu_s: float
    execution: dict[str, float]
    success: bool
    in_target: float
    spilled: float

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


def pour_episode(seed: int, perception: str = "camera", render: bool = True) -> PourEpisode:
    """Record the pick & pour demonstration of ``seed`` and execute the task's plan on the robot's layout
    ``seed``, measuring both phases' physics."""
    from robosubtask_env.demonstrator.demonstrate import record_demonstration
    from robosubtask_env.env import RoboSubtaskEnv
    from robosubtask_env.subtasks import TASK_SEQUENCES
    from skills.executor import execute_plan

    demo_stats, exec_stats = StepStats(), StepStats()
    cpu0 = time.process_time()
    with measure_steps(demo_stats):
        demo = record_demonstration("pick_pour", seed, render=render)
    demo_cpu = time.process_time() - cpu0
    env = RoboSubtaskEnv("pick_pour", action_mode="ee_abs")
    try:
        cpu0 = time.process_time()
        with measure_steps(exec_stats):
            result = execute_plan(env, TASK_SEQUENCES["pick_pour"], seed=seed, perception=perception)
        exec_cpu = time.process_time() - cpu0
        final = env.spec_task.evaluate(env.index, env.model, env.data)
    finally:
        env.close()
    return PourEpisode(
        seed=seed,
        demo_cpu_s=round(demo_cpu, 3),
        demo=demo_stats.summary(),
        demo_in_target=float(demo.outcome["fraction_in_target"]),
        demo_spilled=float(demo.outcome["fraction_spilled"]),
        execution_cpu_s=round(exec_cpu, 3),
        execution=exec_stats.summary(),
        success=bool(result.success),
        in_target=float(final["fraction_in_target"]),
        spilled=float(final["fraction_spilled"]),
    )


def summarise(episodes: list[dict[str, object]]) -> dict[str, object]:
    """Means per phase and the pour margins (every episode's fractions against the task's thresholds)."""
    from robosubtask_env.tasks.pick_pour import POUR_MAX_SPILLED, POUR_MIN_IN_TARGET

    phases = {}
    for phase, key, cpu in (
        ("demonstration", "demo", "demo_cpu_s"),
        ("execution", "execution", "execution_cpu_s"),
    ):
        rows = [e[key] for e in episodes]
        mean = {k: round(float(np.mean([r[k] for r in rows])), 2) for k in rows[0]}
        phases[phase] = {"cpu_s": round(float(np.mean([e[cpu] for e in episodes])), 3), **mean}
    margins = {}
    for name, f_in, f_out in (
        ("demonstration", "demo_in_target", "demo_spilled"),
        ("execution", "in_target", "spilled"),
    ):
        ins = sorted(float(e[f_in]) for e in episodes)
        outs = sorted(float(e[f_out]) for e in episodes)
        margins[name] = {
            "in_target": ins,
            "spilled": outs,
            "min_in_target": ins[0],
            "max_spilled": outs[-1],
            "needs_in": POUR_MIN_IN_TARGET,
            "needs_spilled": POUR_MAX_SPILLED,
        }
    return {"phases": phases, "margins": margins, "successes": sum(bool(e["success"]) for e in episodes)}
