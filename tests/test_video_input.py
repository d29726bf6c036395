"""Reading a user's video: streamed and downscaled, resampled by timestamps, rotated, cut-off and too-long
files refused with FFmpeg's complaints in the message and nothing raw on the terminal."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from robosubtask_cli.main import main
from robosubtask_cli.video_bench import vfr_times, write_timed_video
from robosubtask_env.demonstrator.video_writer import write_video
from segmenter.extract.resample import TRAINING_FPS, Resampler
from segmenter.extract.video import VideoError, load_video, probe_video, read_video

W, H = 96, 48


def _bars(n: int) -> np.ndarray:
    """Frame k: a dark textured background with a bright 4 px bar from column k (its position tells the frame)."""
    rng = np.random.default_rng(0)
    base = rng.integers(20, 60, (H, W, 3), dtype=np.uint8)
    frames = np.repeat(base[None], n, axis=0)
    for k in range(n):
        frames[k, :, k % (W - 4) : k % (W - 4) + 4] = 250
    return frames


def _bar_index(frame: np.ndarray) -> int:
    """Which frame of :func:`_bars` this decoded frame is (the bar's centre, compression blur averaged out)."""
    columns = frame.astype(float).mean(axis=(0, 2))
    bright = np.clip(columns - 140.0, 0.0, None)
    return int(round(float((bright * np.arange(len(columns))).sum() / bright.sum()) - 1.5))


def _opencv_frames(path) -> np.ndarray:
    """Every frame as OpenCV decodes it (how videos were read before streaming)."""
    cap = cv2.VideoCapture(str(path))
    out = []
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        out.append(cv2.cvtColor(frame, cv2.COLOR_BGR2RGB))
    cap.release()
    return np.stack(out)


def test_a_training_size_video_reads_frame_for_frame_as_before(tmp_path):
    frames = np.random.default_rng(1).integers(0, 256, (40, 120, 160, 3), dtype=np.uint8)
    path = tmp_path / "v.mp4"
    write_video(path, frames)  # 30 fps, 160 x 120: the training videos' rate and size
    streamed, info = load_video(path)
    np.testing.assert_array_equal(streamed, _opencv_frames(path))
    assert info.source_fps == TRAINING_FPS and info.frames == info.decoded_frames == 40
    assert not info.partial and info.rotation == 0


def test_a_large_video_is_downscaled_as_it_is_read(tmp_path):
    path = tmp_path / "big.mp4"
    write_timed_video(path, (np.full((360, 640, 3), v, np.uint8) for v in range(0, 200, 10)), 30.0)
    frames, info = load_video(path)
    assert frames.shape == (20, 90, 160, 3) and (info.width, info.height) == (640, 360)
    assert abs(int(frames[5].mean()) - 50) <= 2


def test_15_and_60_fps_copies_of_30_fps_frames_resample_alike(tmp_path):
    frames = _bars(60)  # 2 s at 30 fps
    write_timed_video(tmp_path / "30.mp4", frames, 30.0)
    write_timed_video(tmp_path / "15.mp4", frames[::2], 15.0)
    write_timed_video(tmp_path / "60.mp4", np.repeat(frames, 2, axis=0), 60.0)
    ref = read_video(tmp_path / "30.mp4", fps=TRAINING_FPS)
    slow, fast = (read_video(tmp_path / f"{r}.mp4", fps=TRAINING_FPS) for r in (15, 60))
    assert len(ref) == 60 and abs(len(slow) - 60) <= 1 and abs(len(fast) - 60) <= 1
    assert [_bar_index(f) for f in fast] == [_bar_index(f) for f in ref]
    # 15 fps holds each frame for two output frames: frame k shows what the 30 fps one showed at k // 2 * 2
    assert [_bar_index(f) for f in slow] == [_bar_index(ref[k // 2 * 2]) for k in range(len(slow))]
    assert np.abs(fast.astype(float) - ref).mean() < 3
    assert len(read_video(tmp_path / "60.mp4")) == 120  # read_video without fps: every decoded frame


def test_a_variable_frame_rate_video_is_read_by_its_timestamps(tmp_path):
    frames = _bars(90)  # 1.5 s at 60 fps: the bar sits at column k at k / 60 s
    keep, times = vfr_times(len(frames), 60.0, seed=3)
    assert len(set(np.diff(keep))) > 1, "the gaps must be irregular"
    path = tmp_path / "vfr.mp4"
    write_timed_video(path, frames[keep], 60.0, times=times)
    out, info = load_video(path)
    assert info.decoded_frames == len(keep)
    assert abs(len(out) - 45) <= 1  # 1.5 s at 30 fps (+ the last frame's stored duration), not len(keep)
    for k, frame in enumerate(out):  # output k shows the last kept frame at or before k / 30 s
        shown = max(i for i in keep if i <= 2 * k)  # (past the end: the last frame stays on screen)
        assert _bar_index(frame) == shown, k


def test_resampler_holds_the_frame_on_screen_and_counts_by_duration():
    def run(times, fps=30.0):
        return list(Resampler(fps, lambda x: x).run((t, None, i) for i, t in enumerate(times)))

    out = run([k / 25 for k in range(25)])  # 1 s at 25 fps
    assert len(out) == 30
    assert out == [max(i for i in range(25) if i / 25 <= (k + 0.25) / 30) for k in range(30)]
    assert run([k / 30 for k in range(17)]) == list(range(17))  # the training rate: frame for frame
    assert run([5.0 + k / 60 for k in range(8)]) == [0, 2, 4, 6]  # any time origin
    assert run([]) == [] and run([0.0]) == [0]
    with pytest.raises(ValueError):
        Resampler(0.0, lambda x: x)


@pytest.mark.parametrize("degrees", [90, 270])
def test_a_portrait_phone_video_is_turned_upright(tmp_path, degrees):
    frames = _bars(10)
    frames[:, :6] = 200  # a bright top edge: upside down would show it at the bottom
    stored = np.rot90(frames, -degrees // 90, axes=(1, 2))  # what the sensor stored
    path = tmp_path / "phone.mp4"
    write_timed_video(path, stored, 30.0, rotation=degrees)
    out, info = load_video(path)
    assert info.rotation == degrees and (info.width, info.height) == (W, H)
    assert out.shape == frames.shape
    assert [_bar_index(f) for f in out] == list(range(10))
    assert out[:, :6].mean() > out[:, -6:].mean() + 100


def _cut_off(tmp_path, faststart: bool):
    """A 5 s video with its last quarter of bytes cut away (the index at the start, or the end)."""
    frames = _bars(150)
    frames[:] = frames.mean(axis=(1, 2), keepdims=True).astype(np.uint8) // 2 + frames // 2  # smaller I-frame
    path = tmp_path / "whole.mp4"
    write_timed_video(path, frames, 30.0, faststart=faststart)
    data = path.read_bytes()
    cut = tmp_path / "cut.mp4"
    cut.write_bytes(data[: len(data) * 3 // 4])
    return cut


def test_a_cut_off_video_is_refused_naming_both_counts_and_ffmpeg_stays_quiet(tmp_path, capfd):
    cut = _cut_off(tmp_path, faststart=True)  # index first: opens, then stops short
    with pytest.raises(VideoError, match=r"cut off: (\d+) of the 150 frames") as err:
        load_video(cut)
    assert "stops at" in str(err.value) and "of 5.0 s" in str(err.value) and "FFmpeg:" in str(err.value)
    frames, info = load_video(cut, allow_partial=True)
    assert info.partial and 0 < info.decoded_frames < 150 and len(frames) < 150
    assert f"{info.decoded_frames} of the 150" in str(err.value)
    index_last = _cut_off(tmp_path, faststart=False)  # index at the end: cut away
    with pytest.raises(VideoError, match="moov atom not found"):
        load_video(index_last)
    captured = capfd.readouterr()
    assert captured.err == "" and captured.out == ""


def test_segment_refuses_a_cut_off_video_and_reads_it_with_allow_partial(tmp_path, capfd):
    cut = _cut_off(tmp_path, faststart=True)
    assert main(["segment", str(cut)]) == 2
    err = capfd.readouterr().err
    assert "cut off" in err and "--allow-partial" in err
    assert err.count("\n") == 1 and err.startswith("error:"), "FFmpeg's lines reached the terminal raw"
    report = tmp_path / "seg.json"
    assert main(["segment", str(cut), "--allow-partial", "--json", str(report)]) == 0
    source = json.loads(report.read_text())["cut"]["source"]
    assert source["partial"] and source["declared_frames"] == 150 and source["decoded_frames"] < 150
    assert source["source_fps"] == 30.0 and source["duration_s"] == pytest.approx(5.0, abs=0.05)
    assert "PARTIAL" in capfd.readouterr().out


def test_a_too_long_video_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    path = tmp_path / "long.mp4"
    write_timed_video(path, _bars(90), 30.0)  # 3 s
    with pytest.raises(VideoError, match="over the limit of 2 s"):
        probe_video(path, max_seconds=2.0)
    import segmenter.extract.video as video
    from segmenter.inference import Segmenter

    def no_work(*args, **kwargs):
        raise AssertionError("work started on a video over the limit")

    monkeypatch.setattr(video.VideoReader, "_decoded", no_work)
    monkeypatch.setattr(Segmenter, "from_checkpoint", no_work)
    for argv in (
        ["segment", str(path)],
        ["run", "--video", str(path), "--out", str(tmp_path / "o"), "--quiet"],
    ):
        assert main([*argv, "--max-minutes", str(2.0 / 60)]) == 2
        assert "over the limit" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_the_run_report_records_the_source_video(tmp_path):
    from robosubtask.pipeline import Pipeline
    from segmenter.inference import Segmenter

    path = tmp_path / "grey.mp4"
    write_timed_video(path, np.full((50, 48, 64, 3), 128, np.uint8), 25.0)
    pipeline = Pipeline(Segmenter.from_checkpoint(None), video_options={"allow_partial": True})
    report = pipeline.run(None, 0, tmp_path, video=path)
    assert report.failure is not None  # grey shows no demonstration: no plan, but the video was read
    assert report.to_dict()["source"]["source_fps"] == 25.0
    assert report.source["frames"] == 60 and report.source["decoded_frames"] == 50


def test_bench_video_measures_a_short_video_in_its_own_process(tmp_path, capsys):
    out = tmp_path / "bench.json"
    argv = ["bench-video", "--lengths", "1", "--no-run", "--tasks", "", "--workdir", str(tmp_path / "w")]
    assert main([*argv, "--json", str(out)]) == 0
    (row,) = json.loads(out.read_text())["memory"]
    assert row["command"] == "segment" and row["rc"] == 0 and row["frames"] == 30
    assert 50 < row["peak_rss_mb"] < 1500 and row["cpu_s"] > 0
    assert "peak RSS MB" in capsys.readouterr().out


def test_the_hand_extractor_reads_a_video_as_a_stream_with_the_same_features(tmp_path):
    from segmenter.extract.hand import HandExtractor
    from segmenter.extract.pipeline import extract_video

    frames = _bars(45)
    path = tmp_path / "v.mp4"
    write_timed_video(path, frames, 30.0)
    hand = HandExtractor()
    whole = hand(read_video(path))  # the (T, H, W, 3) array, as before
    streamed = hand.stream(iter(read_video(path)))
    (rgb, flow), _ = extract_video(hand, path, None, 1)  # decoded and extracted frame by frame
    for a, b, c in zip(whole, streamed, (rgb, flow)):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)
    with pytest.raises(ValueError, match="none"):
        hand.stream(iter([]))
    with pytest.raises(ValueError, match="change size"):
        hand.stream(iter([frames[0], frames[1][:, :50]]))


def test_run_refuses_a_cut_off_video_with_or_without_a_task(tmp_path, capfd):
    cut = _cut_off(tmp_path, faststart=True)
    out = tmp_path / "out"
    for extra in ([], ["--task", "pick_place"]):
        assert main(["run", "--video", str(cut), "--out", str(out), "--quiet", *extra]) == 2
        err = capfd.readouterr().err
        assert "is cut off" in err and "of the 150 frames" in err and err.count("\n") == 1
        assert not out.exists() or not any(out.iterdir())
