"""A demonstration video through the shipped segmenter to a judged robot execution, with the Python API.

Run:  MUJOCO_GL=egl python examples/video_to_robot.py [OUT_DIR]

Writes OUT_DIR/demo.mp4 (the simulated human's demonstration) and OUT_DIR/execution.mp4 (the Gen3 doing
what it read from the video), and prints the plan and the env's verdict. About 20 s on a 2-core CPU.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from robosubtask_env.demonstrator import record_demonstration, write_video
from robosubtask_env.env import RoboSubtaskEnv
from segmenter.extract.pipeline import video_features
from segmenter.inference import Segmenter
from skills.executor import execute_plan
from skills.plan import make_plan


def main(out: Path) -> int:
    out.mkdir(parents=True, exist_ok=True)

    # 1. A demonstration video. Here the simulated human picks and places the syrup bottle; any mp4 of a
    #    demonstration from the same camera works the same way.
    demo = record_demonstration("pick_place", seed=2024)
    video = out / "demo.mp4"
    write_video(video, demo.frames)

    # 2. The shipped segmenter (no argument = the checkpoint inside the package) labels every frame, from
    #    features of the extractor it was trained on.
    segmenter = Segmenter.from_checkpoint(None)
    labels = segmenter.segment(video_features(video, segmenter.extractor)).frame_labels

    # 3. The dispatcher: frame labels -> a plan checked against the task grammars (the task is inferred).
    plan = make_plan(labels)
    print(f"read from the video: {plan.task}: {' -> '.join(plan.steps)}")

    # 4. The robot executes the plan on its own layout (seed 7: objects elsewhere than in the video), with
    #    wrist-camera perception; every frame of the fixed camera is kept for a video.
    env = RoboSubtaskEnv(plan.task, action_mode="ee_abs", render_mode="rgb_array")
    frames: list[np.ndarray] = []
    result = execute_plan(env, plan, seed=7, perception="camera", on_step=lambda e: frames.append(e.render()))
    write_video(out / "execution.mp4", np.stack(frames), env.metadata["render_fps"])
    env.close()

    # 5. The env's scene predicates judge the result.
    print(f"success: {result.success}  predicates: {result.to_dict()['predicates']}")
    print(f"videos: {video}  {out / 'execution.mp4'}")
    return 0 if result.success else 1


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="video_to_robot-"))
    sys.exit(main(target))
