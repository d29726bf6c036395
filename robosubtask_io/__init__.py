"""Atomic file writes and the one-writer-per-folder lock, shared by every layer (stdlib and NumPy only)."""

from robosubtask_io.atomic import (
    PARTIAL_GLOB,
    atomic_path,
    check_parent_folder,
    partial_name,
    save_npy,
    write_bytes,
    write_json,
    write_text,
)
from robosubtask_io.output_folder import LOCK_NAME, FolderInUseError, folder_lock, remove_partials

__all__ = [
    "LOCK_NAME",
    "PARTIAL_GLOB",
    "FolderInUseError",
    "atomic_path",
    "check_parent_folder",
    "folder_lock",
    "partial_name",
    "remove_partials",
    "save_npy",
    "write_bytes",
    "write_json",
    "write_text",
]
