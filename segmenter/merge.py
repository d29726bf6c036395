"""One training folder from several feature datasets: ``merge_datasets`` (``robosubtask merge-data``).

The shipped recipe trains on single-task and chain demonstrations, which are generated into two dataset folders
(one scene each, :mod:`robosubtask_env.demonstrator.dataset`); ``train --data`` reads one folder. The merged
folder holds a copy of every source's ``features/<id>.npy`` and ``groundTruth/<id>.txt``, the sources' common
``mapping.txt`` and ``features.json``, and per split the concatenation of the sources' bundles, so a split is
the union of the sources' splits of that name. Video ids must not repeat across the sources.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from robosubtask_io import folder_lock, remove_partials, write_bytes, write_text

from .data import read_bundle, video_stem
from .extract.pipeline import FEATURES_INFO

__all__ = ["merge_datasets"]

#: The per-video folders a merged dataset holds (``features/`` is what training reads; the two-stream
#: ``features_rgb/`` + ``features_flow/`` halves are not needed beside it).
VIDEO_FOLDERS = ("features", "groundTruth")
#: Suffix of the files each of :data:`VIDEO_FOLDERS` holds per video.
SUFFIXES = {"features": ".npy", "groundTruth": ".txt"}


def _same_file(sources: Sequence[Path], name: str) -> bytes:
    """The bytes of ``name``, which every source must hold with the same content."""
    contents = {}
    for src in sources:
        path = src / name
        if not path.is_file():
            raise FileNotFoundError(f"{src}: no {name} (run `robosubtask features` on it first)")
        contents[src] = path.read_bytes()
    first = next(iter(contents.values()))
    differ = [str(s) for s, c in contents.items() if c != first]
    if differ:
        raise ValueError(
            f"{name} differs between {sources[0]} and {', '.join(differ)}: they cannot be merged"
        )
    return first


def merge_datasets(sources: Sequence[str | Path], out: str | Path) -> dict[str, int]:
    """Write the dataset folder ``out`` joining ``sources`` (see the module docstring); returns videos per split.

    Rerunning rewrites ``out`` from the sources (files of videos no source lists any more are left alone).

    Raises:
        ValueError: for fewer than two sources, ``out`` among them, sources whose ``mapping.txt`` or
            ``features.json`` differ, or a video id listed by two sources.
        FileNotFoundError: for a source without ``mapping.txt``, ``features.json``, ``splits/`` or a listed
            video's files.
    """
    srcs = [Path(s) for s in sources]
    out = Path(out)
    if len(srcs) < 2:
        raise ValueError(f"merging needs at least two dataset folders, got {len(srcs)}")
    if out.resolve() in {s.resolve() for s in srcs}:
        raise ValueError(f"the merged folder {out} must not be one of the sources")
    mapping = _same_file(srcs, "mapping.txt")
    info = _same_file(srcs, FEATURES_INFO)
    bundles: dict[str, list[str]] = {}
    owner: dict[str, Path] = {}
    for src in srcs:
        split_dir = src / "splits"
        if not split_dir.is_dir():
            raise FileNotFoundError(f"{src}: no splits/ folder")
        for bundle in sorted(split_dir.glob("*.bundle")):
            entries = read_bundle(bundle) if bundle.read_text().strip() else []
            for entry in entries:
                stem = video_stem(entry)
                if owner.setdefault(stem, src) != src:
                    raise ValueError(f"video {stem} is in both {owner[stem]} and {src}")
            bundles.setdefault(bundle.name, []).extend(entries)
    for folder in VIDEO_FOLDERS:
        (out / folder).mkdir(parents=True, exist_ok=True)
    with folder_lock(out):
        remove_partials([out, *(out / f for f in VIDEO_FOLDERS), out / "splits"])
        for stem, src in sorted(owner.items()):
            for folder in VIDEO_FOLDERS:
                name = f"{stem}{SUFFIXES[folder]}"
                path = src / folder / name
                if not path.is_file():
                    raise FileNotFoundError(f"{src}: no {folder}/{name} for a video its splits list")
                write_bytes(out / folder / name, path.read_bytes())
        write_bytes(out / "mapping.txt", mapping)
        write_bytes(out / FEATURES_INFO, info)
        (out / "splits").mkdir(exist_ok=True)
        for name, entries in bundles.items():
            write_text(out / "splits" / name, "".join(f"{e}\n" for e in entries))
    return {name.removesuffix(".bundle"): len(e) for name, e in bundles.items()}
