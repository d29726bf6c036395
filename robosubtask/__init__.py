"""RoboSubtask's product layer: from a demonstration video to a judged robot execution.

It joins the world (:mod:`robosubtask_env`), the skills (:mod:`skills`) and the segmenter (:mod:`segmenter`);
the command line (:mod:`robosubtask_cli`) only parses and prints on top of it. ``Pipeline(segmenter).run(...)``
runs one episode (see :mod:`robosubtask.pipeline`).
"""

from robosubtask.pipeline import (
    STAGES,
    EpisodeReport,
    Pipeline,
    StageFailure,
    dataset_truth,
    demo_seed,
    execution_seed,
)

__all__ = [
    "STAGES",
    "EpisodeReport",
    "Pipeline",
    "StageFailure",
    "dataset_truth",
    "demo_seed",
    "execution_seed",
]
