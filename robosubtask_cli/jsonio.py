"""Atomic JSON reports for every command: a temporary file in the target folder, then a rename."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path


def write_json(path: str | Path, data: object, make_parents: bool = True, indent: int = 2) -> None:
    """Write ``data`` as JSON to ``path`` so that a reader never sees a half-written file.

    Args:
        make_parents: create a missing parent folder; if False a missing folder is an error (for commands
            that check ``--json`` before a long run, so a typo does not cost the run).

    Raises:
        FileNotFoundError: if the parent folder is missing and ``make_parents`` is False.
    """
    path = Path(path)
    if make_parents:
        path.parent.mkdir(parents=True, exist_ok=True)
    elif not path.parent.is_dir():
        raise FileNotFoundError(f"folder for the JSON report does not exist: {path.parent}")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(data, fh, indent=indent)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
