"""A chain episode: from a demonstration of 1-4 tasks in a row to the same chain executed and judged.

Per episode (:func:`run_chain_episode` with a :class:`~robosubtask.pipeline.Pipeline`), sharing the pipeline's
stage timing, failure and execution machinery:

1. **demonstration**: without a video, the simulated human performs a chain of ``length`` tasks (drawn from
   :func:`~robosubtask.pipeline.demo_seed` of the episode and :func:`~robosubtask.pipeline.chain_tag`) in the
   chain scene, written as an H.264 mp4;
2. **features** of that video, as for one task;
3. **segmentation**: the segmenter's frame labels decoded under the chain grammar (``segment_chain``);
4. **parse**: the decoded chain of tasks (a video showing no demonstration stops here); a low-confidence
   decoding is flagged in the report, not hidden;
5. **grounding**: each task's instances read from the demonstration's frames (``skills.grounding``); if the
   video settles only the decoder's runner-up chain, that one is taken and the report says so
   (:mod:`robosubtask.chain_grounding`); an argument the video does not settle stops the episode as a
   ``grounding`` failure naming it and why;
6. **plan**: the grounded chain checked against the chain scene (:func:`skills.plan.chain_plan`);
7. **execution** in ``RoboSubtask/Chain-v0`` on the robot's own layout (drawn from
   :func:`~robosubtask.pipeline.execution_seed`: the instances stand elsewhere), the chain given at reset;
   the chain judge's verdict: every task's effect and no side effect.

``reading="oracle"`` replaces stages 2-5 by the demonstration's own chain (its chain file and labels): the
execution side measured alone, never the default.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from robosubtask.pipeline import (
    EpisodeReport,
    Pipeline,
    StageFailure,
    chain_tag,
    check_reading,
    demo_seed,
    execution_seed,
)

__all__ = [
    "CHAIN_STAGES",
    "READINGS",
    "ChainEpisodeReport",
    "ChainTruth",
    "chain_dataset_truth",
    "run_chain_episode",
    "run_video_episode",
]

#: The stages of a chain episode, in order (each has a timing in the report).
CHAIN_STAGES = ("demonstration", "features", "segmentation", "parse", "grounding", "plan", "execution")
#: ``video``: the chain read from the video (the product); ``oracle``: the demonstration's own chain.
READINGS = ("video", "oracle")


@dataclass(frozen=True)
class ChainTruth:
    """What a chain video demonstrates: the chain (``robosubtask_env.chain.Chain``), its tasks' frame spans
    ``[start, end)`` and the frame labels (``None`` when not known)."""

    chain: Any
    spans: list[tuple[int, int]]
    labels: list[str] | None = None


@dataclass
class ChainEpisodeReport(EpisodeReport):
    """:class:`EpisodeReport` of a chain (``task`` is ``"chain"``); :meth:`to_dict` is ``report.json``."""

    reading: str = "video"
    #: The demonstrated chain's length (a simulated demonstration), else the decoded one's.
    chain_length: int | None = None
    #: The chain as read: per task its name and arguments (``None`` for an argument not settled).
    chain: list[dict[str, Any]] | None = None
    #: The decoded tasks' frame spans ``[start, end)`` at the video's frame rate.
    task_spans: list[list[int]] | None = None
    #: The chain decoding's log-likelihood margin over the runner-up chain (also per frame), the runner-up.
    chain_margin: float | None = None
    chain_margin_per_frame: float | None = None
    runner_up: Any = None
    low_confidence: bool | None = None
    #: Per task: the instance of each argument and its evidence (frame, image xy, table xy), or why unsettled.
    grounding: dict[str, Any] | None = None
    #: Per task, the chain judge's verdict (its effect's predicates and ``done``); the side effects found.
    task_verdicts: list[dict[str, Any]] = field(default_factory=list)
    side_effects: list[dict[str, Any]] = field(default_factory=list)
    #: When the decoder's runner-up replaced the best chain (the video settles only the runner-up's arguments):
    #: both chains and why (:mod:`robosubtask.chain_grounding`).
    reading_revised: dict[str, Any] | None = None
    demonstrated_chain: list[dict[str, Any]] | None = None
    demonstrated_spans: list[list[int]] | None = None


def chain_dataset_truth(video: Path) -> ChainTruth | None:
    """The chain of a chain dataset video (``DIR/videos/<id>.mp4`` with ``DIR/chains/<id>.json``; labels from
    ``DIR/groundTruth/<id>.txt`` when present), ``None`` for any other video.

    Raises:
        ValueError: a chain file that does not read or names what the chain scene does not have.
    """
    from robosubtask_env.demonstrator.chain_file import CHAINS_FOLDER, read_chain_file
    from robosubtask_env.tasks import CHAIN_SCENE

    record = video.parent.parent / CHAINS_FOLDER / f"{video.stem}.json"
    if video.parent.name != "videos" or not record.is_file():
        return None
    found = read_chain_file(record, CHAIN_SCENE)
    labels_file = video.parent.parent / "groundTruth" / f"{video.stem}.txt"
    labels = None
    if labels_file.is_file():
        from segmenter.data import read_ground_truth

        labels = list(read_ground_truth(labels_file))
    return ChainTruth(found.chain, [tuple(s) for s in found.spans], labels)


def run_chain_episode(
    pipeline: Pipeline,
    length: int | None,
    seed: int,
    workdir: Path,
    video: Path | None = None,
    record: bool = False,
    truth: ChainTruth | None = None,
    reading: str = "video",
) -> ChainEpisodeReport:
    """Run one chain episode (see the module docstring); files as :meth:`Pipeline.run` writes them.

    Args:
        length: the simulated demonstration's chain length (ignored with a ``video``).
        truth: the demonstrated chain of a given ``video``, when known (:func:`chain_dataset_truth`).
        reading: one of :data:`READINGS`.

    Raises:
        ValueError: an unknown reading, the oracle reading without a known chain, or no length nor video.
    """
    if reading not in READINGS:
        raise ValueError(f"unknown reading {reading!r}; choose from {', '.join(READINGS)}")
    if video is None and length is None:
        raise ValueError("a chain episode needs a chain length or a video")
    if reading == "oracle" and video is not None and truth is None:
        raise ValueError(f"the oracle reading needs the video's own chain file: {video} has none")
    return _episode(pipeline, length, seed, workdir, video, record, truth, reading)[0]


def run_video_episode(
    pipeline: Pipeline, video: Path, seed: int, workdir: Path, record: bool = False, task: str | None = None
) -> EpisodeReport:
    """``run --video``'s decision rule: with ``task`` given, the single-task path (:meth:`Pipeline.run`);
    otherwise the video is read as a chain, and a decoded chain of one task whose first frame does not show
    the chain scene (:func:`robosubtask.scene_check.shows_chain_scene`: its instances' colours, so the grounding
    could name no chain-scene instance) runs the single-task path instead, exactly as before; any other chain
    runs in the chain env. A single-task dataset video (frame labels, no chain file) takes the single-task
    path directly. A chain dataset
    video's chain file (:func:`chain_dataset_truth`) gives the truth; a single-task dataset video's labels
    (:func:`~robosubtask.pipeline.dataset_truth`) give it on the single-task path.

    Raises:
        ValueError: a chain or labels file of a dataset video that does not read.
    """
    from robosubtask.pipeline import dataset_truth

    chain_truth = chain_dataset_truth(video) if task is None else None
    if task is None and (chain_truth is not None or not _single_task_dataset_video(video)):
        fallback = chain_truth is None  # a chain file says it is a chain video
        report, runner = _episode(
            pipeline, None, seed, workdir, video, record, chain_truth, "video", fallback
        )
        if not runner.single_task:
            return report
    return pipeline.run(task, seed, workdir, video=video, record=record, truth=dataset_truth(video))


def _single_task_dataset_video(video: Path) -> bool:
    """A dataset video with frame labels (``DIR/groundTruth/<id>.txt``) and no chain file: read as one task."""
    folder = video.parent.parent
    return video.parent.name == "videos" and (folder / "groundTruth" / f"{video.stem}.txt").is_file()


def _episode(
    pipeline: Pipeline,
    length: int | None,
    seed: int,
    workdir: Path,
    video: Path | None,
    record: bool,
    truth: ChainTruth | None,
    reading: str,
    fallback: bool = False,
) -> tuple[ChainEpisodeReport, _ChainRun]:
    report = ChainEpisodeReport(task="chain", seed=seed, video=str(video) if video else None, reading=reading)
    report.chain_length = None if video is not None else int(length)  # type: ignore[arg-type]
    runner = _ChainRun(pipeline, report, workdir, record, fallback)
    pipeline.guarded(report, lambda: runner.run(video, truth))
    if report.demonstrated_chain is not None:
        report.imitated = bool(report.success and report.chain == report.demonstrated_chain)
    return report, runner


class _ChainRun:
    """The stages of one chain episode on ``report`` (the pipeline's timing and execution shared)."""

    def __init__(
        self, pipeline: Pipeline, report: ChainEpisodeReport, workdir: Path, record: bool, fallback: bool
    ) -> None:
        self.p, self.report, self.workdir, self.record = pipeline, report, workdir, record
        #: Whether a one-task reading that settles no chain-scene instance stops for the single-task path,
        #: and whether it did.
        self.fallback, self.single_task = fallback, False

    def run(self, video: Path | None, truth: ChainTruth | None) -> None:
        from skills.plan import PlanError, chain_plan

        report, p = self.report, self.p
        given = video is not None
        if video is None:
            video, truth = self._demonstrate()
        else:
            report.timings["demonstration"] = 0.0
        if truth is not None:
            report.demonstrated_chain = truth.chain.as_data()
            report.demonstrated_spans = [list(s) for s in truth.spans]
            report.demonstrated_labels = truth.labels
            report.demonstrated_plan = {"task": "chain", "steps": list(truth.chain.labels)}
        if report.reading == "oracle":
            assert truth is not None  # run_chain_episode refuses the oracle reading without a truth
            steps, data = self._oracle(truth)
        else:
            steps, data = self._read(video, given)
        report.chain = data
        report.chain_length = report.chain_length or len(data)

        def plan_step() -> Any:
            try:
                return chain_plan(data, steps=steps)
            except PlanError as exc:
                raise StageFailure("plan", f"no valid chain plan from the reading: {exc}") from exc

        plan = p.timed(report, "plan", plan_step)
        report.plan = {"task": "chain", "steps": list(plan.steps)}
        layout = execution_seed(report.seed, chain_tag(len(plan.chain)))
        p.timed(report, "execution", lambda: self._execute(plan, video, layout))

    def _demonstrate(self) -> tuple[Path, ChainTruth]:
        from robosubtask_env.demonstrator import record_chain_demonstration, write_video
        from robosubtask_env.demonstrator.demonstrate import FPS

        report = self.report
        length = int(report.chain_length)  # type: ignore[arg-type]
        demo = self.p.timed(
            report,
            "demonstration",
            lambda: record_chain_demonstration(
                length, demo_seed(report.seed, chain_tag(length)), profile=self.p.demo_profile
            ),
        )
        video = self.workdir / "demo.mp4"
        write_video(video, demo.frames, FPS)
        return video, ChainTruth(demo.chain, [tuple(s) for s in demo.spans], list(demo.labels))

    def _oracle(self, truth: ChainTruth) -> tuple[list[str], list[dict[str, Any]]]:
        """The demonstration's own chain as the reading (stages features to grounding take no time)."""
        report = self.report
        for stage in ("features", "segmentation", "parse", "grounding"):
            report.timings[stage] = 0.0
        report.labels = list(truth.labels or [])
        report.task_spans = [list(s) for s in truth.spans]
        report.grounding = {"reading": "oracle", "settled": True}
        return list(truth.chain.labels), truth.chain.as_data()

    def _read(self, video: Path, given: bool) -> tuple[list[str], list[dict[str, Any]]]:
        """Stages features, segmentation, parse and grounding: the steps and the chain's data."""
        from robosubtask_env.chain import MAX_TASKS

        report, p = self.report, self.p
        feats = p.timed(report, "features", lambda: p.features(video, report, given))

        def segment() -> Any:
            try:
                return p.chain_segmenter.segment_chain(
                    feats, p.median_window, str(video), max_tasks=MAX_TASKS
                )
            except ValueError as exc:  # e.g. too short for one task at its minimum durations
                raise StageFailure("segmentation", f"no chain can be read: {exc}") from exc

        seg = p.timed(report, "segmentation", segment)
        report.labels = list(seg.frame_labels)
        report.decoding = "chain_grammar"
        report.agreement = round(float(seg.agreement), 4)
        report.chain_margin = _rounded(seg.margin)
        report.chain_margin_per_frame = _rounded(seg.margin_per_frame)
        report.runner_up = _plain(seg.runner_up)
        report.low_confidence = bool(seg.low_confidence)
        report.task_spans = [[int(a), int(b)] for a, b in seg.spans]
        checked = seg.input_check
        if checked is not None:
            report.typicality, report.activity = checked.typicality, checked.activity

        def parse_step() -> list[str]:
            check_reading("parse", checked, report.agreement, "chain", "; ".join(seg.tasks))
            return list(seg.tasks)

        tasks = p.timed(report, "parse", parse_step)
        report.chain = [{"task": t} for t in tasks]
        read = p.timed(report, "grounding", lambda: self._ground(video, feats, seg))
        if read.revised is not None:
            seg = read.segmentation
            report.reading_revised = read.revised
            report.labels = list(seg.frame_labels)
            report.task_spans = [[int(a), int(b)] for a, b in seg.spans]
        return list(seg.sequence), read.grounding.chain_data()

    def _ground(self, video: Path, feats: Any, seg: Any) -> Any:
        from robosubtask.chain_grounding import ground_reading, unsettled_reason
        from robosubtask.label_frames import LabelRateFrames
        from robosubtask.scene_check import shows_chain_scene

        report, p = self.report, self.p
        frames = LabelRateFrames(video, len(seg.frame_labels))  # label k is the frame at k / 30 s
        if self.fallback and len(seg.tasks) == 1 and not shows_chain_scene(frames[0]):
            self.single_task = True  # one task in another scene than the chain scene: today's path
            raise StageFailure("grounding", "a single task outside the chain scene: the single-task path")
        try:
            read = ground_reading(frames, feats, seg, p.chain_segmenter, p.median_window, str(video))
        except ValueError as exc:
            raise StageFailure("grounding", f"the video's instances could not be read: {exc}") from exc
        report.grounding = _plain(read.grounding.to_dict())
        report.chain = [{"task": t.task, **dict(t.args)} for t in read.grounding.tasks]
        why = unsettled_reason(read.grounding)
        if why:
            raise StageFailure("grounding", why)
        return read

    def _execute(self, plan: Any, video: Path, layout: int) -> None:
        report = self.report
        try:
            self.p.execute(report, plan, report.seed, self.workdir, self.record, video, layout_seed=layout)
        except StageFailure as exc:
            raise StageFailure("execution", _execution_reason(report, exc.reason)) from exc
        finally:
            report.task_verdicts = list(report.predicates.get("tasks", []))
            report.side_effects = list(report.predicates.get("side_effects", []))


def _execution_reason(report: ChainEpisodeReport, reason: str) -> str:
    """The executor's reason, with the chain judge's findings once every step ran."""
    if any(not s["ok"] for s in report.steps):
        return reason
    unmet = [
        f"task {i} ({t['task']})" for i, t in enumerate(report.predicates.get("tasks", [])) if not t["done"]
    ]
    side = [f"{s['instance']} {s['effect']}" for s in report.predicates.get("side_effects", [])]
    parts = [
        f"effects unmet: {', '.join(unmet)}" if unmet else "",
        f"side effects: {', '.join(side)}" if side else "",
    ]
    found = "; ".join(x for x in parts if x)
    return f"{reason} ({found})" if found else reason


def _rounded(value: Any) -> float | None:
    return None if value is None else round(float(value), 4)


def _plain(value: Any) -> Any:
    """JSON-able data (NumPy scalars and arrays, tuples) of a reading's report value."""
    import numpy as np

    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value
