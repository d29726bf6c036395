"""Add a skill to the library and use it in a plan.

Run:  MUJOCO_GL=egl python examples/custom_skill.py [OUT_DIR]

The plan grammar is closed: a plan's steps are the paper's eight sub-task labels (reach, pick, move, pour,
place, give, wipe, retract) in one of the four task sequences, so a new label such as "wave" is rejected by
``make_plan``. What the library is open to is *how* each label is done: this example

1. writes a new behaviour, ``WavingRetract`` (retract, wave the tool twice, come to rest at the ready pose), registers
   it, and puts it in the library under the label ``retract`` with a slower speed than the built-in one;
2. replaces the DMP of a built-in skill (``move`` with a higher arc) without writing code;
3. saves the library to a folder and loads it back (what ``robosubtask rollout --library DIR`` does), and
   executes a pick & place plan with it.

Writes OUT_DIR/library/ (library.json + one JSON per DMP) and OUT_DIR/execution.mp4. About 20 s on 2 cores.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from robosubtask_env.demonstrator import write_video  # noqa: E402
from robosubtask_env.env import RoboSubtaskEnv  # noqa: E402
from skills.executor import execute_plan  # noqa: E402
from skills.library import SkillLibrary, default_library, register_behaviour  # noqa: E402
from skills.plan import PlanError, make_plan  # noqa: E402
from skills.primitives import Binding, ExecutionContext, Move, Retract, fit_transport_dmp  # noqa: E402


@register_behaviour  # makes the class loadable by its behaviour key when a saved library is read back
class WavingRetract(Retract):
    """Retract to the ready pose, wave the tool sideways, and come to rest there again.

    A skill drives the robot only through ``ctx.act`` (one 20 Hz control step towards a pinch-site target);
    a failure is a ``SkillFailure`` with a reason. The post-condition is the built-in retract's: the tool
    at rest at the ready pose, which the final ``super().run`` checks.
    """

    behaviour = "waving_retract"
    # Every tunable number is a parameter: stored with the library, overridable per instance.
    default_params = {
        **Retract.default_params,
        "amplitude": 0.06,
        "waves": 2.0,
        "wave_s": 1.5,
        "timeout_s": 20.0,
    }

    def run(self, ctx: ExecutionContext, binding: Binding) -> None:
        super().run(ctx, binding)  # ready pose, at rest
        steps = int(round(self.params["waves"] * self.params["wave_s"] / ctx.env.control_dt))
        side = np.array([0.0, 1.0, 0.0])
        for k in range(1, steps + 1):
            phase = 2 * np.pi * self.params["waves"] * k / steps
            ctx.act(ctx.ready_pos + self.params["amplitude"] * np.sin(phase) * side, ctx.ready_quat)
        super().run(ctx, binding)  # back at rest at the ready pose: the retract's post-condition holds


def main(out: Path) -> int:
    out.mkdir(parents=True, exist_ok=True)
    library = default_library()

    # 1. The new behaviour under the existing label, built on the built-in retract's DMP, slower (0.15 m/s).
    dmps = library.get("retract").dmps
    library.add(WavingRetract(dmps=dmps, params={"speed": 0.15}, name="retract"), replace=True)
    # 2. Only a DMP replaced: move along an arc lifted 12 cm instead of 6 cm.
    library.add(Move(dmps={"transport": fit_transport_dmp(lift=0.12)}), replace=True)

    # 3. Saved and loaded back: the behaviour key "waving_retract" is found in the registry.
    library.save(out / "library")
    library = SkillLibrary.load(out / "library")
    print(f"library: {', '.join(f'{n}={type(library.get(n)).__name__}' for n in library.names)}")

    try:  # the grammar does not know a "wave" step
        make_plan(["reach", "pick", "move", "place", "wave"], from_frames=False)
    except PlanError as exc:
        print(f"a new label is not a plan step: {exc}")

    plan = make_plan(["reach", "pick", "move", "place", "retract"], from_frames=False)
    env = RoboSubtaskEnv(plan.task, action_mode="ee_abs", render_mode="rgb_array", render_size=(320, 240))
    frames: list[np.ndarray] = []
    result = execute_plan(
        env, plan, seed=5, library=library, perception="camera", on_step=lambda e: frames.append(e.render())
    )
    env.close()
    for step in result.outcomes:
        print(f"  {step.skill:<8} ok={step.ok}  {step.duration_s:4.1f} s simulated  {step.reason}")
    print(f"success: {result.success}")
    write_video(out / "execution.mp4", np.stack(frames), env.metadata["render_fps"])
    print(f"wrote {out / 'library'} and {out / 'execution.mp4'}")
    return 0 if result.success else 1


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="custom_skill-"))))
