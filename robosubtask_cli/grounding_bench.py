"""``robosubtask bench-grounding``: grounding accuracy per argument and CPU time per video, on a folder of chain
demonstrations (``generate --chains``: videos/, groundTruth/, chains/), with the truth spans and labels."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from robosubtask_io import write_json

#: Argument -> the column it counts in (the pour's target and the place's target differ in kind).
COLUMNS = {
    ("pick_place", "object"): "object",
    ("pick_pour", "source"): "object",
    ("pick_give", "object"): "object",
    ("pick_place", "target"): "target",
    ("pick_pour", "target"): "pour_target",
    ("pick_pour", "place"): "place",
    ("cleaning", "patch"): "patch",
}


def register(sub: Any) -> None:
    p = sub.add_parser(
        "bench-grounding", help="grounding accuracy per argument on chain demonstration videos"
    )
    p.add_argument(
        "--data", type=Path, nargs="+", required=True, help="dataset folder(s) of generate --chains"
    )
    p.add_argument("--json", type=Path, default=None, help="write the results here")
    p.add_argument("--limit", type=int, default=None, help="at most this many videos per folder")
    p.set_defaults(func=_bench)


def bench_folder(folder: Path, limit: int | None = None) -> dict[str, Any]:
    """Ground every chain video of ``folder`` with its truth spans and labels; per-argument counts."""
    from skills.grounding import VideoFrames, ground_chain

    files = sorted((folder / "chains").glob("*.json"))[:limit]
    if not files:
        raise FileNotFoundError(f"no chain files under {folder / 'chains'}")
    counts: dict[str, dict[str, int]] = {}
    videos = []
    for path in files:
        record = json.loads(path.read_text())
        vid = record["id"]
        labels = (folder / "groundTruth" / f"{vid}.txt").read_text().split()
        tasks = [t["task"] for t in record["tasks"]]
        spans = [tuple(t["span"]) for t in record["tasks"]]
        t0 = time.process_time()
        frames = VideoFrames(folder / "videos" / f"{vid}.mp4")
        got = ground_chain(frames, tasks, spans, labels)
        cpu = time.process_time() - t0
        wrong = []
        for truth, g in zip(record["tasks"], got.tasks, strict=True):
            for arg, want in truth["args"].items():
                col = COLUMNS[(truth["task"], arg)]
                c = counts.setdefault(col, {"right": 0, "wrong": 0, "unsettled": 0})
                have = g.args.get(arg)
                key = "unsettled" if have is None else ("right" if have == want else "wrong")
                c[key] += 1
                if key != "right":
                    wrong.append(
                        f"{truth['task']}.{arg}: {want} -> {have} {g.unsettled.get(arg, '')}".strip()
                    )
        videos.append({"id": vid, "cpu_s": round(cpu, 4), "ground_s": round(got.seconds, 4), "errors": wrong})
    return {"folder": str(folder), "counts": counts, "videos": videos}


def table(result: dict[str, Any]) -> str:
    lines = [
        f"{result['folder']}: {len(result['videos'])} videos",
        f"{'argument':<12} {'right':>6} {'wrong':>6} {'unsettled':>9} {'acc':>7}",
    ]
    for col, c in sorted(result["counts"].items()):
        n = sum(c.values())
        lines.append(
            f"{col:<12} {c['right']:>6} {c['wrong']:>6} {c['unsettled']:>9} {100 * c['right'] / n:>6.1f}%"
        )
    cpu = [v["cpu_s"] for v in result["videos"]]
    ground = [v["ground_s"] for v in result["videos"]]
    lines.append(
        f"CPU ms per video: decode+ground mean {1000 * sum(cpu) / len(cpu):.0f}, ground only mean {1000 * sum(ground) / len(ground):.0f}, max {1000 * max(ground):.0f}"
    )
    for v in result["videos"]:
        for e in v["errors"]:
            lines.append(f"  {v['id']}: {e}")
    return "\n".join(lines)


def _bench(args: argparse.Namespace) -> int:
    results = [bench_folder(folder, args.limit) for folder in args.data]
    for r in results:
        print(table(r))
    if args.json:
        write_json(args.json, {"folders": results})
    return 0
