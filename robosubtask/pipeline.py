"""From a demonstration to a judged robot execution: the pipeline behind ``run``, ``benchmark`` and the example.

Per episode (:meth:`Pipeline.run`):

1. **demonstration**: without a video, the simulated human demonstrates the task in a layout drawn from
   :func:`demo_seed` and the frames are written as an H.264 mp4 (so the segmenter reads what a user's
   video would give it, compression included);
2. **features** of that video with the extractor the checkpoint was trained on;
3. **segmentation**: frame labels from the segmenter (model + post-processing);
4. **plan**: the dispatcher's grammar check (against the task when it is known, else the task is inferred);
5. **execution**: the skill library runs the plan on a fresh layout of that task drawn from
   :func:`execution_seed` (another stream than the demonstration's, so the objects stand elsewhere and must
   be perceived), with execution monitoring and one retry per step;
6. the env's predicates give the verdict. ``imitated``: the demonstrated plan, executed successfully.

The report (:class:`EpisodeReport`) names the failed stage: ``segmentation`` (the video could not be
segmented), ``plan`` (no grammatical plan, or another task's), ``execution`` (a step or the final predicates
failed) or ``system`` (anything unexpected, e.g. a crash inside a stage).
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "STAGES",
    "EpisodeReport",
    "Pipeline",
    "chain_tag",
    "dataset_truth",
    "demo_seed",
    "execution_seed",
]

#: The stages an episode goes through, in order (each has a timing in the report).
STAGES = ("demonstration", "features", "segmentation", "plan", "execution")
#: Stream tags that keep the demonstration's layout and the robot's layout independent for one seed.
DEMO_STREAM, EXECUTION_STREAM = 0xD3A0, 0xE7EC
#: Grammar decoding always yields some task's plan; when it has to override the segmenter's own frame
#: labels on more than this share of frames, the reading is too forced to act on. Below every right plan of
#: the shipped checkpoint on the validation splits (lowest 0.71, val_shift; 1.00 on fresh demonstrations);
#: it does not catch non-demonstrations (grey 0.82, noise 0.86): segmenter.typicality does.
MIN_AGREEMENT = 0.6
#: File name of the labelled demonstration-and-execution video in a recorded episode's folder.
SIDE_BY_SIDE = "side_by_side.mp4"


def _stream(seed: int, task: str, tag: int) -> int:
    return int(np.random.SeedSequence([int(seed), sum(map(ord, task)), tag]).generate_state(1)[0])


def demo_seed(seed: int, task: str) -> int:
    """Seed of the simulated demonstration of episode ``seed`` of ``task`` (never a training video's)."""
    return _stream(seed, task, DEMO_STREAM)


def execution_seed(seed: int, task: str) -> int:
    """Seed of the robot's layout of episode ``seed`` of ``task``."""
    return _stream(seed, task, EXECUTION_STREAM)


def chain_tag(length: int) -> str:
    """The stream name of chain episodes of ``length`` tasks (``demo_seed(seed, chain_tag(3))``: the video
    of episode ``seed`` of the length-3 chains; :func:`execution_seed` likewise the robot's layout)."""
    return f"chain{int(length)}"


def check_reading(stage: str, checked: Any, agreement: float | None, grammar: str, guess: str) -> None:
    """Refuse a reading of a video that shows no demonstration (``checked``: the segmenter's input check) or
    that the ``grammar`` (``task`` or ``chain``) had to force onto it (``agreement`` under
    :data:`MIN_AGREEMENT`; ``guess``: its best reading).

    Raises:
        StageFailure: at ``stage``, saying which.
    """
    if checked is not None and checked.problem is not None:
        raise StageFailure(stage, f"the video shows no demonstration: {checked.problem}")
    if agreement is not None and agreement < MIN_AGREEMENT:
        what = "task" if grammar == "task" else "chain of tasks"
        raise StageFailure(
            stage,
            f"the video shows no known {what}: the {grammar} grammar had to override the segmenter on "
            f"{100 * (1 - agreement):.0f} % of the frames (best guess {guess})",
        )


class StageFailure(Exception):
    """An episode stopped at ``stage`` for ``reason`` (an expected failure, reported, not raised)."""

    def __init__(self, stage: str, reason: str) -> None:
        super().__init__(reason)
        self.stage, self.reason = stage, reason


@dataclass
class EpisodeReport:
    """What one episode did; :meth:`to_dict` is the ``report.json`` schema."""

    task: str | None
    seed: int
    video: str | None
    labels: list[str] = field(default_factory=list)
    plan: dict[str, Any] | None = None
    demonstrated_plan: dict[str, Any] | None = None
    demonstrated_labels: list[str] | None = None
    steps: list[dict[str, Any]] = field(default_factory=list)
    success: bool = False
    imitated: bool | None = None
    failure: dict[str, str] | None = None
    timings: dict[str, float] = field(default_factory=dict)
    predicates: dict[str, Any] = field(default_factory=dict)
    execution_seed: int | None = None
    control_steps: int = 0
    decoding: str | None = None
    #: Grammar decoding: the best task's log-likelihood margin over the runner-up (per frame), and the share
    #: of frames where the decoded label is the segmenter's own (median-filtered argmax) label.
    task_margin_per_frame: float | None = None
    agreement: float | None = None
    #: How much the video's features look like a demonstration (segmenter.typicality; None: not checked).
    typicality: float | None = None
    activity: float | None = None
    #: The demonstration and the execution side by side, labelled (file name in the episode's folder; None
    #: when not recorded): robosubtask.side_by_side.
    side_by_side: str | None = None
    #: The given video as read (segmenter.extract.video.VideoInfo: source frame rate, duration, rotation,
    #: frames decoded, ``partial`` when a cut-off video was read with --allow-partial); None for a simulated demo.
    source: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class Pipeline:
    """Demonstration -> features -> segmentation -> plan -> execution -> verdict, for one episode at a time.

    Args:
        segmenter: a loaded :class:`segmenter.inference.Segmenter`.
        library: the skills (default: the built-in library).
        perception: the executor's perception mode (``camera`` or ``ground_truth``).
        retry: execution monitoring's one retry per failed step.
        on_stage: called with ``(task, stage)`` when a stage starts (progress display).
        video_options: ``max_seconds`` / ``allow_partial`` for reading a given video (:func:`video_limits`;
            segmenter.extract.video.load_video's defaults otherwise).
        chain_segmenter: the segmenter that reads chain videos (:mod:`robosubtask.chain_episode`); default
            ``segmenter`` (the CLI's ``--chain-checkpoint``; the shipped checkpoint reads both kinds).
    """

    def __init__(
        self,
        segmenter: Any,
        library: Any = None,
        perception: str = "camera",
        retry: bool = True,
        median_window: int = 3,
        on_stage: Callable[[str, str], None] | None = None,
        demo_variation: str = "default",
        scene_variation: bool = False,
        video_options: dict[str, Any] | None = None,
        chain_segmenter: Any = None,
    ) -> None:
        from robosubtask_env.demonstrator import load_variation_profile
        from skills.library import default_library

        self.segmenter = segmenter
        self.chain_segmenter = segmenter if chain_segmenter is None else chain_segmenter
        self.library = library or default_library()
        self.perception = perception
        self.retry = retry
        self.median_window = median_window
        self.on_stage = on_stage or (lambda task, stage: None)
        #: The simulated human's variation profile (``default``, ``heldout`` or a JSON file's path).
        self.demo_profile = load_variation_profile(demo_variation)
        #: The robot scene's visual variation (light, table finish, clutter) at every execution reset.
        self.scene_variation = scene_variation
        self.video_options = dict(video_options or {})

    def run(
        self,
        task: str | None,
        seed: int,
        workdir: Path,
        video: Path | None = None,
        record: bool = False,
        truth: tuple[str, list[str], list[str]] | None = None,
    ) -> EpisodeReport:
        """Run one episode; files (``demo.mp4``; ``execution.mp4`` and ``side_by_side.mp4`` if ``record``)
        go into ``workdir``.

        ``truth``: (task, steps, frame labels) of a given ``video``, when known (a dataset video).
        """
        report = EpisodeReport(task=task, seed=seed, video=str(video) if video else None)
        self.guarded(report, lambda: self._run(report, task, seed, workdir, video, record, truth))
        if report.demonstrated_plan is not None:
            report.imitated = bool(report.success and report.plan == report.demonstrated_plan)
        return report

    def guarded(self, report: EpisodeReport, body: Callable[[], None]) -> None:
        """Run an episode's ``body``: a :class:`StageFailure` or a crash becomes ``report.failure`` (a crash
        as a ``system`` failure naming the stage it happened in); the total time goes into the timings."""
        self._stage = STAGES[0]
        t_start = time.perf_counter()
        try:
            body()
        except StageFailure as exc:
            report.failure = {"stage": exc.stage, "reason": exc.reason}
        except Exception as exc:  # noqa: BLE001 - an episode's crash is a reported system failure
            report.failure = {
                "stage": "system",
                "reason": f"{type(exc).__name__} in {self._stage}: {exc}",
                "traceback": traceback.format_exc(limit=4),
            }
        report.timings["total"] = time.perf_counter() - t_start
        report.timings = {k: round(v, 3) for k, v in report.timings.items()}

    def timed(self, report: EpisodeReport, stage: str, fn: Callable[[], Any]) -> Any:
        """``fn()``, its seconds recorded as ``stage``'s timing (and the stage shown by ``on_stage``)."""
        self._stage = stage  # named in the report if the stage crashes
        self.on_stage(report.task or "video", stage)
        t0 = time.perf_counter()
        try:
            return fn()
        finally:
            report.timings[stage] = time.perf_counter() - t0

    def _run(self, report, task, seed, workdir, video, record, truth) -> None:
        from robosubtask_env.demonstrator import record_demonstration, write_video
        from robosubtask_env.demonstrator.demonstrate import FPS
        from skills.plan import PlanError, make_plan

        given = video is not None
        if video is None:
            demo = self.timed(
                report,
                "demonstration",
                lambda: record_demonstration(task, demo_seed(seed, task), profile=self.demo_profile),
            )
            video = workdir / "demo.mp4"
            write_video(video, demo.frames, FPS)
            truth = (task, list(make_plan(demo.labels, task=task).steps), list(demo.labels))
        else:
            report.timings["demonstration"] = 0.0
        if truth is not None:
            report.demonstrated_plan = {"task": truth[0], "steps": truth[1]}
            report.demonstrated_labels = list(truth[2])
        feats = self.timed(report, "features", lambda: self.features(video, report, given))
        seg = self.timed(
            report, "segmentation", lambda: self.segmenter.segment(feats, self.median_window, str(video))
        )
        report.labels = list(seg.frame_labels)
        report.decoding = seg.decoding
        if seg.decoding == "grammar":
            report.agreement = round(seg.agreement, 4)
            report.task_margin_per_frame = round(float(seg.margin_per_frame), 4)
        checked = getattr(seg, "input_check", None)  # a stand-in segmenter may not check
        if checked is not None:
            report.typicality, report.activity = checked.typicality, checked.activity

        def plan_step():
            check_reading("plan", checked, report.agreement, "task", str(seg.task))
            try:
                return make_plan(report.labels, task=task)
            except PlanError as exc:
                raise StageFailure("plan", f"no valid plan from the labels: {exc}") from exc

        plan = self.timed(report, "plan", plan_step)
        report.plan = {"task": plan.task, "steps": list(plan.steps)}
        report.task = plan.task
        self.timed(report, "execution", lambda: self.execute(report, plan, seed, workdir, record, video))

    def features(self, video: Path, report: EpisodeReport, given: bool) -> np.ndarray:
        """The video's features for the segmenter (a ``given`` video's source recorded in the report).

        Raises:
            StageFailure: ``segmentation``, for a video that cannot be read.
        """
        from segmenter.extract.pipeline import video_features_and_source

        extractor = getattr(self.segmenter, "extractor", "grid")  # a stand-in may not say
        try:
            feats, source = video_features_and_source(video, extractor, **self.video_options)
        except (ValueError, FileNotFoundError) as exc:
            raise StageFailure("segmentation", str(exc)) from exc
        if given:
            report.source = source.to_dict()
        return feats

    def execute(
        self,
        report: EpisodeReport,
        plan: Any,
        seed: int,
        workdir: Path,
        record: bool,
        video: Path,
        layout_seed: int | None = None,
    ) -> None:
        """Execute ``plan`` (a task's or a chain's) in its env on the layout of ``layout_seed`` (default:
        :func:`execution_seed` of ``seed`` and the plan's task), filling the report's steps, predicates and
        success; files as :meth:`run` says.

        Raises:
            StageFailure: ``execution``, when a step or the final predicates failed.
        """
        from robosubtask_env.env import RoboSubtaskEnv
        from skills.executor import execute_plan

        frames: list[np.ndarray] = []
        env = RoboSubtaskEnv(
            plan.task,
            action_mode="ee_abs",
            render_mode="rgb_array" if record else None,
            variation=self.scene_variation,
        )
        report.execution_seed = execution_seed(seed, plan.task) if layout_seed is None else layout_seed
        try:
            on_step = (lambda e: frames.append(e.render())) if record else None
            result = execute_plan(
                env,
                plan,
                seed=report.execution_seed,
                library=self.library,
                perception=self.perception,
                on_step=on_step,
                retry=self.retry,
            )
            fps = env.metadata["render_fps"]
        finally:
            env.close()
        report.steps = [
            {
                "label": o.skill,
                "ok": o.ok,
                "seconds": round(o.duration_s, 3),
                "retries": r,
                "reason": o.reason,
            }
            for o, r in zip(result.outcomes, result.retries, strict=True)
        ]
        report.predicates = result.to_dict()["predicates"]
        report.success = result.success
        report.control_steps = result.control_steps
        if frames:
            from robosubtask.side_by_side import write_side_by_side
            from robosubtask_env.demonstrator import write_video

            write_video(workdir / "execution.mp4", frames, fps)
            t0 = time.perf_counter()  # a part of the execution stage's time, reported on its own
            write_side_by_side(workdir / SIDE_BY_SIDE, video, report.labels, frames, fps, result.step_trace)
            report.timings["side_by_side"] = time.perf_counter() - t0
            report.side_by_side = SIDE_BY_SIDE
        if not result.success:
            raise StageFailure("execution", result.failure or "the task's predicates are not met")


def dataset_truth(video: Path) -> tuple[str, list[str], list[str]] | None:
    """(task, steps, frame labels) of a dataset video (``DIR/videos/<id>.mp4`` + ``DIR/groundTruth/<id>.txt``).

    Raises:
        ValueError: if its ground-truth labels make no valid plan.
    """
    from segmenter.data import read_ground_truth
    from skills.plan import PlanError, make_plan

    truth = video.parent.parent / "groundTruth" / f"{video.stem}.txt"
    if video.parent.name != "videos" or not truth.is_file():
        return None
    labels = read_ground_truth(truth)
    try:
        plan = make_plan(labels)
    except PlanError as exc:
        raise ValueError(f"{truth}: the ground-truth labels make no valid plan ({exc})") from exc
    return plan.task, list(plan.steps), list(labels)
