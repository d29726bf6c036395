"""RoboSubtask's product layer: from a demonstration video to a judged robot execution.

It joins the world (:mod:`robosubtask_env`), the skills (:mod:`skills`) and the segmenter (:mod:`segmenter`);
the command line (:mod:`robosubtask_cli`) only parses and prints on top of it. ``Pipeline(segmenter).run(...)``
runs one episode (see :mod:`robosubtask.pipeline`);
``run_chain_episode(Pipeline(segmenter), ...)`` one chain episode (:mod:`robosubtask.chain_episode`).
"""

from robosubtask.chain_episode import (
    CHAIN_STAGES,
    ChainEpisodeReport,
    ChainTruth,
    chain_dataset_truth,
    run_chain_episode,
    run_video_episode,
)
from robosubtask.pipeline import (
    STAGES,
    EpisodeReport,
    Pipeline,
    StageFailure,
    chain_tag,
    dataset_truth,
    demo_seed,
    execution_seed,
)

__all__ = [
    "CHAIN_STAGES",
    "STAGES",
    "ChainEpisodeReport",
    "ChainTruth",
    "chain_dataset_truth",
    "chain_tag",
    "run_chain_episode",
    "run_video_episode",
    "EpisodeReport",
    "Pipeline",
    "StageFailure",
    "dataset_truth",
    "demo_seed",
    "execution_seed",
]
