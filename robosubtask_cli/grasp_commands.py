"""``bench-grasp``: slip of each graspable object under the standard motion, squeeze on a fixed box (table + JSON).

The measurements live in :mod:`robosubtask_cli.grasp_bench`; this module parses arguments, prints the table and
writes the report.
"""

from __future__ import annotations

import argparse
import os
import platform
from pathlib import Path

from robosubtask_io import check_parent_folder, write_json

#: The issue's goals: slip (mm) after the standard motion, creep (mm/s), fixed-box force band (%), finger
#: motion (mm) on a fixed box.
GOALS = {"slip_mm": 0.5, "creep_mm_per_s": 0.2, "force_dev_pct": 10.0, "finger_motion_mm": 0.2}


def register(sub: argparse._SubParsersAction) -> None:
    bench = sub.add_parser(
        "bench-grasp",
        help="grasp slip per object under lift, 0.5 m/s transport and pour roll; pad force on a fixed box",
    )
    bench.add_argument("--seeds", type=parse_seeds, default="0-9", help="e.g. 0-9 (default) or 0,3,7")
    bench.add_argument(
        "--objects", nargs="*", default=None, help="graspable kinds (default: syrup box bottle)"
    )
    bench.add_argument("--json", type=Path, default=None, help="write the results here")
    bench.set_defaults(func=_bench_grasp)


def parse_seeds(text: str) -> list[int]:
    """``"0-9"`` -> 0..9, ``"0,3,7"`` -> [0, 3, 7]; a clear error for anything else."""
    seeds: list[int] = []
    try:
        for part in text.split(","):
            lo, sep, hi = part.strip().partition("-")
            seeds.extend(range(int(lo), int(hi) + 1) if sep else [int(lo)])
    except ValueError:
        raise argparse.ArgumentTypeError(f"seeds must look like 0-9 or 0,3,7, got {text!r}") from None
    if not seeds or min(seeds) < 0:
        raise argparse.ArgumentTypeError(f"seeds must be non-negative and at least one, got {text!r}")
    return sorted(set(seeds))


def _bench_grasp(args: argparse.Namespace) -> int:
    from robosubtask_cli import grasp_bench as gb

    kinds = args.objects or list(gb.GRASP_OBJECTS)
    for kind in kinds:
        if kind not in gb.GRASP_OBJECTS:
            raise ValueError(
                f"unknown graspable object {kind!r}; expected one of {', '.join(gb.GRASP_OBJECTS)}"
            )
    if args.json is not None:
        check_parent_folder(args.json, "--json")
    slips = [gb.measure_slip(kind, seed).as_dict() for kind in kinds for seed in args.seeds]
    fixed = [gb.squeeze_fixed_box(width).as_dict() for width in gb.FIXED_WIDTHS]
    close_s = gb.close_time()

    print(
        f"seeds {args.seeds[0]}-{args.seeds[-1]} ({len(args.seeds)}); slip = grasp point in the pinch frame (mm)"
    )
    print(
        f"{'object':<8} {'grasped':>8} {'lift':>6} {'transport':>10} {'roll':>6} {'worst':>6} {'creep mm/s':>11}"
    )
    summary = {}
    for kind in kinds:
        rows = [r for r in slips if r["kind"] == kind]
        worst = {key: max(r[key] for r in rows) for key in rows[0] if key.endswith(("_mm", "_s"))}
        summary[kind] = {**worst, "grasped": sum(r["grasped"] for r in rows), "runs": len(rows)}
        print(
            f"{kind:<8} {summary[kind]['grasped']:>4}/{len(rows):<3} {worst['after_lift_mm']:>6.2f} "
            f"{worst['after_transport_mm']:>10.2f} {worst['after_roll_mm']:>6.2f} {worst['max_mm']:>6.2f} "
            f"{worst['creep_mm_per_s']:>11.3f}"
        )
    print("(largest over the seeds; 'roll' = after the whole motion)")
    print(
        f"{'fixed box':<10} {'touch s':>8} {'mean N':>7} {'min N':>6} {'max N':>6} {'dev %':>6} {'finger mm':>10}"
    )
    for r in fixed:
        print(
            f"{r['width_mm']:>7.0f} mm {r['touch_s']:>8.3f} {r['force_mean_n']:>7.1f} {r['force_min_n']:>6.1f} "
            f"{r['force_max_n']:>6.1f} {r['force_dev_pct']:>6.1f} {r['finger_motion_mm']:>10.3f}"
        )
    print(f"close from 85 mm to 1 mm on nothing: {close_s:.3f} s")
    met = {
        "slip": all(s["after_roll_mm"] <= GOALS["slip_mm"] and s["grasped"] for s in slips),
        "creep": all(s["creep_mm_per_s"] <= GOALS["creep_mm_per_s"] for s in slips),
        "fixed_box_force": all(r["force_dev_pct"] <= GOALS["force_dev_pct"] for r in fixed),
        "fixed_box_finger": all(r["finger_motion_mm"] < GOALS["finger_motion_mm"] for r in fixed),
    }
    print("goals: " + ", ".join(f"{name} {'met' if ok else 'NOT met'}" for name, ok in met.items()))
    if args.json is not None:
        machine = {
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
        }
        report = {
            "seeds": args.seeds,
            "slip": slips,
            "summary": summary,
            "fixed_box": fixed,
            "close_s": close_s,
            "goals": GOALS,
            "met": met,
            "machine": machine,
        }
        write_json(args.json, report)
    return 0
