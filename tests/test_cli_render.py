"""The README's main job: ``robosubtask render`` writes a start frame and the executed motion per task."""

from __future__ import annotations

import imageio.v2 as imageio

from robosubtask_cli.main import main


def test_render_writes_start_png_and_motion_mp4(tmp_path, capsys) -> None:
    assert main(["render", "--task", "cleaning", "--out", str(tmp_path), "--size", "96", "72"]) == 0
    start = imageio.imread(tmp_path / "cleaning_start.png")
    assert start.shape == (72, 96, 3) and start.std() > 5  # a real picture, not a blank frame
    frames = [f for f in imageio.get_reader(tmp_path / "cleaning_motion.mp4")]
    assert len(frames) > 50
    # the arm moved: some frame of the motion differs clearly from the start (the end is close to it again)
    assert max(abs(f.astype(float) - frames[0].astype(float)).mean() for f in frames) > 1.0
    assert "success=True" in capsys.readouterr().out
    assert not list(tmp_path.glob("*.tmp.*")) and not list(tmp_path.glob(".*partial*"))
