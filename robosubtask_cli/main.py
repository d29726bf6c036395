"""Entry point of the ``robosubtask`` console script.

Each command group lives in its own module exposing ``register(subparsers)``; modules import their heavy
dependencies (MuJoCo, torch) inside the command functions so that ``robosubtask --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

#: Modules that contribute sub-commands. A module that fails to import (missing optional extra) is skipped.
COMMAND_MODULES: tuple[str, ...] = (
    "robosubtask_cli.env_commands",
    "robosubtask_cli.segmenter_commands",
    "robosubtask_cli.skill_commands",
    "robosubtask_cli.rollout_commands",
    "robosubtask_cli.data_commands",
    "robosubtask_cli.imitate_commands",
    "robosubtask_cli.shift_commands",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="robosubtask", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue
            raise
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = args.func(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return int(code or 0)


if __name__ == "__main__":
    sys.exit(main())
