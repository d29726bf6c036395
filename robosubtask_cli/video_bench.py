"""``robosubtask bench-video``: memory and time of reading a user's video, and plans across frame rates.

Three parts, each a row group of one table:

* **memory and time**: ``segment`` (and ``run --video``) on synthetic 1920 x 1080 30 fps H.264 videos of a
  demonstration played back and forth (10 s and 5 min by default), each in a fresh process; its peak resident
  memory and CPU seconds come from ``os.wait4``. Per frame, the CPU of the same command on a one-second
  160 x 120 video (start-up: imports, the checkpoint) is subtracted.
* **frame rates**: one demonstration per task recorded by the simulated human at 15, 24, 25, 30, 50 and 60 fps
  (the same motion, rendered at each rate) and a variable-rate version (the 60 fps frames with irregular gaps
  of 1 to 4 frames, written with their own timestamps); each is segmented and planned; the plan must equal the
  30 fps recording's and the demonstrated task's.

The videos are written with PyAV (libx264) by :func:`write_timed_video`, which the tests also use.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable, Iterator
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

#: Time base of the written videos: every rate benchmarked (15-60 fps) is a whole number of its ticks.
TIME_BASE = Fraction(1, 90000)
#: The synthetic user video's size and rate (a phone's or webcam's 1080p).
HD_SIZE = (1920, 1080)
HD_FPS = 30.0
#: Rates the demonstrations are recorded at (30 is the training rate, the reference).
RATES = (15.0, 24.0, 25.0, 30.0, 50.0, 60.0)
#: The variable-rate version keeps one 60 fps frame, then skips 0 to VFR_MAX_SKIP of the next ones.
VFR_MAX_SKIP = 3


def write_timed_video(
    path: str | Path,
    frames: Iterable[np.ndarray],
    fps: float,
    times: Iterable[float] | None = None,
    rotation: int = 0,
    faststart: bool = False,
    preset: str = "medium",
    crf: int = 20,
) -> None:
    """Write RGB frames as an H.264 mp4 with PyAV, one frame at a time (the frames may be a generator).

    Args:
        fps: the stream's nominal rate; frame ``k`` is stamped ``k / fps`` unless ``times`` (seconds, rising)
            gives its timestamp (a variable frame rate).
        rotation: display rotation in degrees counter-clockwise, stored as the stream's display matrix (a phone
            held upright stores landscape pixels and 90 or 270 here).
        faststart: put the index (moov atom) before the frames, as uploads and streaming copies have it (a file
            cut short then still opens, with fewer frames than it declares).

    Raises:
        ValueError: for odd frame sizes or timestamps that do not rise.
    """
    import av

    options = {"movflags": "faststart"} if faststart else {}
    with av.open(str(path), "w", options=options) as container:
        stream = container.add_stream("libx264", rate=Fraction(fps).limit_denominator(1001))
        stream.time_base = TIME_BASE
        stream.options = {"preset": preset, "crf": str(crf)}
        stream.pix_fmt = "yuv420p"
        if rotation:
            stream.set_display_rotation(rotation)
        stamps: Iterator[float] | None = iter(times) if times is not None else None
        last = -1
        for k, rgb in enumerate(frames):
            if k == 0:
                if rgb.shape[0] % 2 or rgb.shape[1] % 2:
                    raise ValueError(f"H.264 needs even frame sizes, got {rgb.shape[1]}x{rgb.shape[0]}")
                stream.width, stream.height = rgb.shape[1], rgb.shape[0]
            seconds = next(stamps) if stamps is not None else k / fps
            pts = round(seconds / TIME_BASE)
            if pts <= last:
                raise ValueError(f"frame {k}: timestamp {seconds} s does not rise")
            last = pts
            frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(rgb), format="rgb24")
            frame.pts, frame.time_base = pts, TIME_BASE
            for packet in stream.encode(frame):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)


def hd_frames(demo: np.ndarray, count: int, size: tuple[int, int] = HD_SIZE) -> Iterator[np.ndarray]:
    """``count`` frames of ``size``: the demonstration's frames upscaled, played forward and back in a loop."""
    import cv2

    n = len(demo)
    period = max(1, 2 * n - 2)
    for k in range(count):
        i = k % period
        yield cv2.resize(demo[i if i < n else period - i], size, interpolation=cv2.INTER_LINEAR)


def vfr_times(n: int, fps: float, seed: int = 0) -> tuple[list[int], list[float]]:
    """Indices of the frames kept of ``n`` at ``fps`` (irregular gaps, first and last kept) and their times."""
    rng = np.random.default_rng(seed)
    keep, k = [], 0
    while k < n:
        keep.append(k)
        k += 1 + int(rng.integers(0, VFR_MAX_SKIP + 1))
    if keep[-1] != n - 1:
        keep.append(n - 1)
    return keep, [i / fps for i in keep]


#: Runs the CLI in the child and writes that process's own peak resident memory (``VmHWM``, kB) to the file
#: named first: ``wait4``'s ``ru_maxrss`` would not do, as Linux carries the forking parent's resident size
#: over exec into the child's high-water mark (a 2 GB test process made a 30-frame ``segment`` read 2.3 GB).
_PEAK_WRAPPER = """
import sys
from pathlib import Path

from robosubtask_cli.main import main

peak_file = Path(sys.argv[1])
try:
    code = main(sys.argv[2:])
finally:
    status = Path("/proc/self/status").read_text().splitlines()
    peak_file.write_text(next(line.split()[1] for line in status if line.startswith("VmHWM:")))
sys.exit(code)
"""


def measure_command(argv: list[str]) -> dict[str, Any]:
    """Run the ``robosubtask`` command ARGV in a fresh process: exit code, its peak resident memory (MB, the
    child's own ``VmHWM``), CPU seconds (``os.wait4``'s usage of that one process), wall seconds, stdout and
    stderr."""
    with (
        tempfile.TemporaryDirectory() as tmp,
        tempfile.TemporaryFile() as out,
        tempfile.TemporaryFile() as err,
    ):
        peak_file = Path(tmp) / "vmhwm_kb"
        start = time.perf_counter()
        proc = subprocess.Popen(
            [sys.executable, "-c", _PEAK_WRAPPER, str(peak_file), *argv], stdout=out, stderr=err
        )
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here: Popen must not wait for it again
        wall = time.perf_counter() - start
        out.seek(0)
        err.seek(0)
        peak_kb = float(peak_file.read_text()) if peak_file.is_file() else float("nan")
        return {
            "rc": proc.returncode,
            "peak_rss_mb": round(peak_kb / 1024.0, 1),
            "cpu_s": round(usage.ru_utime + usage.ru_stime, 2),
            "wall_s": round(wall, 2),
            "stdout": out.read().decode(errors="replace"),
            "stderr": err.read().decode(errors="replace"),
        }


def _startup_video(path: Path) -> None:
    """One second of a 160 x 120 moving gradient (the start-up cost's reference: almost no frames)."""
    ramp = np.linspace(0, 255, 160, dtype=np.float32)
    frames = []
    for k in range(30):
        row = np.clip(ramp + 8.0 * k, 0, 255).astype(np.uint8)
        frames.append(np.broadcast_to(row[None, :, None], (120, 160, 3)))
    write_timed_video(path, frames, 30.0)


def bench_memory(workdir: Path, demo: np.ndarray, lengths_s: Iterable[float], with_run: bool) -> list[dict]:
    """Rows of peak RSS and CPU per frame of ``segment`` (and ``run --video``) on synthetic 1080p videos."""
    workdir.mkdir(parents=True, exist_ok=True)
    startup = workdir / "startup_1s_160x120.mp4"
    if not startup.is_file():
        _startup_video(startup)
    base = measure_command(["segment", str(startup)])
    if base["rc"] != 0:
        raise RuntimeError(f"segment failed on the start-up video: {base['stderr'][-500:]}")
    rows = []
    for seconds in lengths_s:
        video = workdir / f"hd_{seconds:g}s_{HD_SIZE[0]}x{HD_SIZE[1]}_{HD_FPS:g}fps.mp4"
        if not video.is_file():
            count = int(round(seconds * HD_FPS))
            write_timed_video(video, hd_frames(demo, count), HD_FPS, preset="ultrafast")
        commands = [("segment", ["segment", str(video), "--json", str(workdir / "segment.json")])]
        if with_run:
            out = workdir / "run_out"
            commands.append(("run --video", ["run", "--video", str(video), "--out", str(out), "--quiet"]))
        for name, argv in commands:
            result = measure_command(argv)
            frames = int(round(seconds * HD_FPS))
            if name == "segment" and result["rc"] == 0:
                report = json.loads((workdir / "segment.json").read_text())
                frames = len(next(iter(report.values()))["frame_labels"])
            net = max(0.0, result["cpu_s"] - base["cpu_s"])
            rows.append(
                {
                    "command": name,
                    "video_s": seconds,
                    "size": f"{HD_SIZE[0]}x{HD_SIZE[1]}",
                    "frames": frames,
                    "rc": result["rc"],
                    "peak_rss_mb": result["peak_rss_mb"],
                    "cpu_s": result["cpu_s"],
                    "startup_cpu_s": base["cpu_s"],
                    "cpu_ms_per_frame": round(1000.0 * net / frames, 2),
                    "error": result["stderr"].strip().splitlines()[-1] if result["rc"] == 2 else None,
                }
            )
    return rows


def bench_rates(workdir: Path, tasks: Iterable[str], seed: int) -> list[dict]:
    """Rows of the plan read from one demonstration per task recorded at each of :data:`RATES` and at a
    variable rate, against the 30 fps recording's plan and the demonstrated task."""
    from robosubtask_env.demonstrator import record_demonstration
    from segmenter.extract.pipeline import frame_width, get_extractor, video_features_and_source
    from segmenter.extract.video import load_video
    from segmenter.inference import Segmenter
    from skills.plan import PlanError, make_plan

    segmenter = Segmenter.from_checkpoint(None)
    extractor = get_extractor(segmenter.extractor)

    def read_task(feats: np.ndarray) -> tuple[str | None, list[str] | None]:
        try:
            plan = make_plan(segmenter.segment(feats).frame_labels)
        except PlanError:
            return None, None
        return plan.task, list(plan.steps)

    workdir.mkdir(parents=True, exist_ok=True)
    rows = []
    for task in tasks:
        versions: list[tuple[str, Path]] = []
        for rate in RATES:
            demo = record_demonstration(task, seed, fps=rate)
            path = workdir / f"{task}_{rate:g}fps.mp4"
            write_timed_video(path, demo.frames, rate)
            versions.append((f"{rate:g}", path))
            if rate == max(RATES):
                keep, times = vfr_times(len(demo.frames), rate, seed=seed)
                path = workdir / f"{task}_vfr.mp4"
                write_timed_video(path, demo.frames[keep], rate, times=times)
                versions.append((f"vfr {len(keep) / (times[-1] + 1 / rate):.0f} avg", path))
        reference = None
        for name, path in versions:
            feats, source = video_features_and_source(path, segmenter.extractor)
            task_read, steps = read_task(feats)
            # as videos were read before: every decoded frame taken as one training-rate frame
            frames, _ = load_video(path, frame_width(extractor), fps=None)
            task_unresampled, _ = read_task(np.concatenate(extractor(frames)))
            if name == "30":
                reference = steps
            rows.append(
                {
                    "task": task,
                    "recording": name,
                    "source_frames": source.decoded_frames,
                    "frames": source.frames,
                    "read_task": task_read,
                    "right_task": task_read == task,
                    "read_task_unresampled": task_unresampled,
                    "plan": steps,
                    "same_plan_as_30fps": None,  # filled below, once the 30 fps plan is known
                }
            )
        for row in rows:
            if row["task"] == task:
                row["same_plan_as_30fps"] = row["plan"] == reference and reference is not None
    return rows


def memory_table(rows: list[dict]) -> str:
    lines = [
        f"{'command':<12} {'video':>6} {'frames':>6} {'rc':>3} {'peak RSS MB':>11} {'CPU s':>7} "
        f"{'CPU ms/frame':>12}"
    ]
    for r in rows:
        lines.append(
            f"{r['command']:<12} {r['video_s']:>5g}s {r['frames']:>6} {r['rc']:>3} {r['peak_rss_mb']:>11.0f} "
            f"{r['cpu_s']:>7.1f} {r['cpu_ms_per_frame']:>12.2f}"
        )
    return "\n".join(lines)


def rates_table(rows: list[dict]) -> str:
    lines = [
        f"{'task':<11} {'recording':<12} {'decoded':>7} {'at 30':>6} {'task read':<11} {'same plan':>9}  "
        "task read frame by frame (not resampled)"
    ]
    for r in rows:
        lines.append(
            f"{r['task']:<11} {r['recording']:<12} {r['source_frames']:>7} {r['frames']:>6} "
            f"{r['read_task'] or '-':<11} {str(r['same_plan_as_30fps']):>9}  {r['read_task_unresampled'] or '-'}"
        )
    same = sum(r["same_plan_as_30fps"] for r in rows)
    right = sum(r["right_task"] for r in rows)
    lines.append(f"same plan as at 30 fps: {same}/{len(rows)}; right task: {right}/{len(rows)}")
    return "\n".join(lines)
