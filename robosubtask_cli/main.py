"""Entry point of the ``robosubtask`` console script.

Each command group lives in its own module exposing ``register(subparsers)``; modules import their heavy
dependencies (MuJoCo, torch) inside the command functions so that ``robosubtask --help`` stays fast.
"""

from __future__ import annotations

import argparse
import copy
import ctypes
import importlib
import sys
from collections.abc import Sequence
from importlib.metadata import PackageNotFoundError, version

#: Modules that contribute sub-commands. A module that fails to import (missing optional extra) is skipped.
COMMAND_MODULES: tuple[str, ...] = (
    "robosubtask_cli.env_commands",
    "robosubtask_cli.grasp_commands",
    "robosubtask_cli.segmenter_commands",
    "robosubtask_cli.segmenter_bench_commands",
    "robosubtask_cli.skill_commands",
    "robosubtask_cli.rollout_commands",
    "robosubtask_cli.perception_commands",
    "robosubtask_cli.data_commands",
    "robosubtask_cli.encoder_commands",
    "robosubtask_cli.imitate_commands",
    "robosubtask_cli.shift_commands",
    "robosubtask_cli.recipe",
    "robosubtask_cli.run_commands",
    "robosubtask_cli.benchmark_commands",
    "robosubtask_cli.mjcf_commands",
    "robosubtask_cli.reachability_commands",
    "robosubtask_cli.scale_out_commands",
    "robosubtask_cli.collect_commands",
    "robosubtask_cli.video_bench_commands",
    "robosubtask_cli.grounding_bench",
    "robosubtask_cli.chain_decode_bench",
)


#: What ``robosubtask --help`` says the tool is.
DESCRIPTION = (
    "RoboSubtask: human demonstration video -> sub-task plan -> Kinova Gen3 execution, in MuJoCo. "
    "`robosubtask run` is the whole system (a demonstration, the shipped segmenter, the plan, the judged "
    "execution, per task); the other commands render and benchmark the task envs, generate demonstration "
    "datasets, train and apply the sub-task segmenter, and plan and execute with the skill library. "
    "`robosubtask COMMAND --help` for one command."
)
#: Exit status of a command ended by Ctrl-C (128 + SIGINT, as shells report it).
EXIT_INTERRUPTED = 130


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's help ends with its default, unless the help states one or there is none to state.

    Options written without a help text get one ("default: ..."), so that no default stays hidden.
    """

    @staticmethod
    def _has_default(action: argparse.Action) -> bool:
        default = action.default
        return not (default is None or default is False or default == argparse.SUPPRESS or default == [])

    def _format_action(self, action: argparse.Action) -> str:
        if action.help is None and action.option_strings and self._has_default(action):
            action = copy.copy(action)
            action.help = "default: %(default)s"
        return super()._format_action(action)

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "default" in text.lower() or not self._has_default(action):
            return text
        return super()._get_help_string(action)


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose help shows the defaults; ``add_subparsers`` makes its children of this
    class too, so every command's ``--help`` does. A command that asks for another formatter (e.g.
    ``RawDescriptionHelpFormatter``) gets that formatter with the defaults shown."""

    def __init__(self, *args, **kwargs) -> None:
        given = kwargs.get("formatter_class")
        if given is None or issubclass(given, HelpFormatter):
            kwargs["formatter_class"] = given or HelpFormatter
        else:
            kwargs["formatter_class"] = type(f"Defaults{given.__name__}", (HelpFormatter, given), {})
        super().__init__(*args, **kwargs)


def package_version() -> str:
    """The installed ``robosubtask`` distribution's version (``unknown`` when run from a bare checkout)."""
    try:
        return version("robosubtask")
    except PackageNotFoundError:
        return "unknown"


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="robosubtask", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue
            raise
        module.register(sub)
    return parser


def _is_interrupt(exc: BaseException) -> bool:
    """Ctrl-C, also when it lands while ctypes converts a call's argument (e.g. an EGL call while rendering):
    ctypes then reports it as an ``ArgumentError`` whose text names ``KeyboardInterrupt``."""
    if isinstance(exc, KeyboardInterrupt):
        return True
    return isinstance(exc, ctypes.ArgumentError) and "KeyboardInterrupt" in str(exc)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = args.func(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ctypes.ArgumentError) as exc:
        if not _is_interrupt(exc):
            raise
        print(f"\ninterrupted: robosubtask {args.command} stopped by Ctrl-C", file=sys.stderr)
        return EXIT_INTERRUPTED
    return int(code or 0)


if __name__ == "__main__":
    sys.exit(main())
