"""Skill-library commands: ``robosubtask plan`` (validate a sub-task label sequence)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any


def register(subparsers: Any) -> None:
    """Add the skill commands to the ``robosubtask`` parser."""
    parser = subparsers.add_parser(
        "plan",
        help="validate frame-level sub-task labels and print the plan as JSON",
        description=(
            "Read LABELS_FILE (one sub-task label per line, MS-TCN groundTruth style), make the labels "
            "canonical, optionally median-filter them, collapse repetitions and check the steps against the "
            'task grammars. Prints {"task": ..., "steps": [...], "segments": [...]} on stdout; an '
            "invalid plan or a missing file exits with code 2 and the reason on stderr."
        ),
    )
    parser.add_argument("labels_file", metavar="LABELS_FILE", help="file with one label per line")
    parser.add_argument(
        "--task", default=None, help="expected task (pick_place, pick_pour, pick_give, cleaning)"
    )
    parser.add_argument("--median", type=int, default=None, metavar="K", help="odd median-filter width")
    parser.set_defaults(func=run_plan)


def run_plan(args: argparse.Namespace) -> int:
    """Validate the labels file and print the plan; 0 on success, 2 on an invalid plan or missing file."""
    from skills.plan import plan_from_file

    try:
        plan = plan_from_file(args.labels_file, task=args.task, median=args.median)
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(plan.to_dict()))
    return 0
