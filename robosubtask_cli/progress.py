"""Progress on a terminal for the long commands: a tqdm bar on stderr, shown only when stderr is a terminal.

Piped or redirected output (CI logs, ``> log.txt``) and ``--quiet`` get no bar, so logs stay clean; the
commands' own result lines go to stdout either way.
"""

from __future__ import annotations

import sys
from typing import Any

__all__ = ["add_quiet_option", "progress_bar", "show_progress"]


def show_progress(quiet: bool) -> bool:
    """Whether to draw a bar: not ``quiet`` and stderr is a terminal."""
    return not quiet and sys.stderr.isatty()


def progress_bar(total: int | None, desc: str, quiet: bool = False, unit: str = "it") -> Any:
    """A tqdm bar on stderr (disabled when :func:`show_progress` says no); use it as a context manager."""
    from tqdm import tqdm

    return tqdm(
        total=total, desc=desc, unit=unit, file=sys.stderr, leave=False, disable=not show_progress(quiet)
    )


def add_quiet_option(parser: Any) -> None:
    """The ``--quiet`` flag shared by the commands that show progress."""
    parser.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
