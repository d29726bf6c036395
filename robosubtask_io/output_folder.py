"""One writer per dataset folder: a lock on the folder, unique temporary names, and stale ones removed.

Every file of a dataset is written under a temporary name and renamed into place
(:mod:`robosubtask_io.atomic`). The temporary name is unique per write (:func:`~robosubtask_io.atomic.partial_name`),
so two writers never share one; :func:`folder_lock` makes a second ``generate`` or ``features`` run into a folder
that one is still writing refuse with a clear error (``fcntl.flock`` on ``DIR/.lock``: released by the kernel when
the holder exits, even by ``kill -9``; it also holds across the nodes of a cluster on NFS, which maps flock onto its own locks). Temporary files
that a killed run left behind are removed when the next run takes the lock (:func:`remove_partials`).
"""

from __future__ import annotations

import os
import socket
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from robosubtask_io.atomic import PARTIAL_GLOB

try:
    import fcntl
except ImportError:  # Windows: no flock; the folder is then not locked
    fcntl = None

#: Name of the lock file inside the dataset folder.
LOCK_NAME = ".lock"


class FolderInUseError(ValueError):
    """Another process holds the folder's lock (a ValueError, so the CLI reports it as bad input)."""


def remove_partials(folders: Sequence[Path]) -> list[Path]:
    """Delete the temporary files left in ``folders`` (not their sub-folders); returns what was removed."""
    removed = []
    for folder in folders:
        for path in Path(folder).glob(PARTIAL_GLOB):
            if path.is_file():
                path.unlink(missing_ok=True)
                removed.append(path)
    return removed


@contextmanager
def folder_lock(folder: Path) -> Iterator[None]:
    """Hold ``folder/.lock`` exclusively for the ``with`` block.

    Raises:
        FolderInUseError: if another process holds it (its host and pid are in the message).
    """
    if fcntl is None:
        yield
        return
    with open(Path(folder) / LOCK_NAME, "a+") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "another process"
            raise FolderInUseError(
                f"{folder} is being written by {holder} (it holds {folder / LOCK_NAME}); wait for that run to "
                "finish or use another folder"
            ) from None
        fh.truncate(0)
        fh.write(f"{socket.gethostname()} pid {os.getpid()}\n")
        fh.flush()
        try:
            yield
        finally:
            fh.truncate(0)
