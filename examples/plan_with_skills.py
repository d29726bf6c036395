"""A sub-task plan through the skill library: frame labels -> validated plan -> the Gen3 executes it.

Run:  MUJOCO_GL=egl python examples/plan_with_skills.py [OUT_DIR]

The frame labels here are typed in (as a segmenter would output them, one per video frame, one of them wrong);
the dispatcher smooths and checks them against the task grammar, then the skill library executes the plan in
the task's env with wrist-camera perception. Writes OUT_DIR/execution.mp4 (the fixed overview camera) and
OUT_DIR/result.json (each step's outcome and the env's predicates). About 20 s on a 2-core CPU.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from robosubtask_env.demonstrator import write_video  # noqa: E402
from robosubtask_env.env import RoboSubtaskEnv  # noqa: E402
from skills.executor import execute_plan  # noqa: E402
from skills.library import default_library  # noqa: E402
from skills.plan import PlanError, make_plan  # noqa: E402


def main(out: Path) -> int:
    out.mkdir(parents=True, exist_ok=True)

    # 1. Frame labels, any case, aliases accepted (Withdraw = retract, grasp = pick). Frame 12 is a glitch.
    frames = ["Reach"] * 6 + ["grasp"] * 4 + ["move"] * 6 + ["place"] * 4 + ["Withdraw"] * 5
    frames[12] = "pick"
    try:
        make_plan(frames)
    except PlanError as exc:  # the raw labels break the grammar at the glitch
        print(f"raw labels rejected: {exc}")
    plan = make_plan(frames, median=3)  # a width-3 median filter repairs the single wrong frame
    print(f"plan: {plan.task}: {' -> '.join(plan.steps)} (task inferred from the steps)")

    # 2. The env of the plan's task, in ee_abs action mode (what the skills command). Skills act only
    #    through env.step; perception="camera" finds the objects with the wrist RGB-D camera.
    env = RoboSubtaskEnv(plan.task, action_mode="ee_abs", render_mode="rgb_array")
    video: list[np.ndarray] = []
    result = execute_plan(
        env,
        plan,
        seed=3,  # the layout of this episode
        library=default_library(),  # the eight built-in skills (the default when library is omitted)
        perception="camera",
        on_step=lambda e: video.append(e.render()),  # called after every control step
    )
    env.close()

    # 3. The verdict is the env's own predicate; every step reports its outcome.
    for step in result.outcomes:
        print(f"  {step.skill:<8} ok={step.ok}  {step.duration_s:4.1f} s simulated  {step.reason}")
    print(f"success: {result.success}  ({result.control_steps} control steps, {result.wall_s:.1f} s wall)")
    write_video(out / "execution.mp4", np.stack(video), env.metadata["render_fps"])
    (out / "result.json").write_text(json.dumps(result.to_dict(), indent=1))
    print(f"wrote {out / 'execution.mp4'} and {out / 'result.json'}")
    return 0 if result.success else 1


if __name__ == "__main__":
    sys.exit(
        main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="plan_with_skills-")))
    )
