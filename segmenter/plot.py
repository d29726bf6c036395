"""Segmentation plot: the ground truth above each model's prediction, one colour per sub-task."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from robosubtask_io import atomic_path


def plot_segmentation(
    path: str | Path,
    ground_truth: Sequence[str],
    predictions: Mapping[str, Sequence[str]],
    classes: Sequence[str],
    title: str = "",
    first_row: str = "ground truth",
    boundaries: Mapping[str, Sequence[int]] | None = None,
) -> Path:
    """Write a PNG with one colour bar per row (ground truth first) and a legend of ``classes``.

    ``first_row`` names the first bar (e.g. "demonstrated", or "prediction" when there is no truth).
    ``boundaries``: per row name, frames drawn as black vertical lines on that bar (a chain's task boundaries).

    Raises:
        ValueError: if a prediction's length differs from the ground truth's.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    index = {c: i for i, c in enumerate(classes)}
    rows = [(first_row, ground_truth), *predictions.items()]
    for name, seq in rows:
        if len(seq) != len(ground_truth):
            raise ValueError(f"prediction {name!r} has {len(seq)} frames, ground truth {len(ground_truth)}")
    base = plt.get_cmap("tab10" if len(classes) <= 10 else "tab20")
    cmap = ListedColormap([base(i % base.N) for i in range(max(1, len(classes)))])
    fig, axes = plt.subplots(len(rows), 1, figsize=(10, 0.6 * len(rows) + 1.0), squeeze=False)
    for ax, (name, seq) in zip(axes[:, 0], rows, strict=True):
        ax.imshow(
            np.array([[index[x] for x in seq]]),
            aspect="auto",
            cmap=cmap,
            vmin=-0.5,
            vmax=len(classes) - 0.5,
            interpolation="nearest",
        )
        for frame in (boundaries or {}).get(name, ()):
            ax.axvline(frame - 0.5, color="black", linewidth=2)
        ax.set_yticks([0], [name])
        ax.set_xticks([])
    axes[-1, 0].set_xticks(np.linspace(0, len(ground_truth) - 1, 6).round())
    axes[-1, 0].set_xlabel("frame")
    handles = [Patch(color=cmap(i), label=c) for i, c in enumerate(classes)]
    fig.legend(handles=handles, loc="lower center", ncol=min(8, len(classes)), fontsize=8, frameon=False)
    if title:
        fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)
    return path
