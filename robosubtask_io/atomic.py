"""Atomic file writes: the data goes to a temporary file beside the target, which is then renamed into place.

A reader sees either the old file or the complete new one, never a half-written file, and a write that fails
leaves no temporary file behind (the old content, if any, stays). The temporary name is hidden and unique to
the write (:func:`partial_name`: process id and a random token), so two writers never share one, and it keeps
the target's suffix for writers that choose the format by it (ffmpeg, matplotlib). Files get the permissions a
plain ``open(path, "w")`` gives (``0o666`` less the umask), not ``tempfile.mkstemp``'s owner-only ``0o600``.
"""

from __future__ import annotations

import json
import os
import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

#: Glob matching every name :func:`partial_name` makes (what :func:`~robosubtask_io.remove_partials` deletes).
PARTIAL_GLOB = ".*.partial*"


def partial_name(path: str | os.PathLike[str]) -> Path:
    """A hidden temporary name beside ``path``, unique to this write, with the same suffix."""
    path = Path(path)
    return path.with_name(f".{path.stem}.partial-{os.getpid()}-{secrets.token_hex(4)}{path.suffix}")


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary path beside ``path`` for a writer that needs a file name (``torch.save``, ``savefig``).

    The ``with`` block writes the temporary file; on leaving it normally the file is renamed to ``path``,
    and on any error (also ``KeyboardInterrupt``) it is removed and the error goes on.
    """
    tmp = partial_name(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp, open(tmp, "xb") as fh:
        fh.write(data)
    return Path(path)


def write_text(path: str | os.PathLike[str], text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp, open(tmp, "x", encoding=encoding) as fh:
        fh.write(text)
    return Path(path)


def write_json(
    path: str | os.PathLike[str],
    data: object,
    make_parents: bool = True,
    indent: int | None = 2,
    **dumps: Any,
) -> Path:
    """Write ``data`` as JSON (``json.dumps(data, indent=indent, **dumps)``) to ``path`` atomically.

    Args:
        make_parents: create a missing parent folder; if False a missing folder is an error (for commands
            that check ``--json`` before a long run, so a typo does not cost the run).

    Raises:
        FileNotFoundError: if the parent folder is missing and ``make_parents`` is False.
        TypeError, ValueError: if ``data`` is not JSON-serialisable (nothing is written then).
    """
    path = Path(path)
    if make_parents:
        path.parent.mkdir(parents=True, exist_ok=True)
    else:
        check_parent_folder(path, "the JSON file")
    return write_text(path, json.dumps(data, indent=indent, **dumps))


def check_parent_folder(path: str | os.PathLike[str], what: str) -> None:
    """Fail early, before a long run, if the folder that is to hold ``path`` does not exist.

    Raises:
        FileNotFoundError: ``folder for WHAT does not exist: FOLDER``.
    """
    folder = Path(path).resolve().parent
    if not folder.is_dir():
        raise FileNotFoundError(f"folder for {what} does not exist: {folder}")


def save_npy(path: str | os.PathLike[str], array: np.ndarray) -> Path:
    """Write ``array`` in NumPy's ``.npy`` format to ``path`` atomically (``np.save`` layout)."""
    with atomic_path(path) as tmp, open(tmp, "xb") as fh:
        np.save(fh, array)
    return Path(path)
