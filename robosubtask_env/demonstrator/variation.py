"""Per-video variation of a demonstration, all drawn from one seeded generator.

What varies: the demonstrator's hand (size, skin tone, sleeve), the overall speed and every sub-task's
duration, short pauses (hesitations) between movements, the via-points of each path, the lighting, a slight
jitter of the demo camera's pose and a few static distractor objects on the table. The object layout itself
comes from the task's own :func:`~robosubtask_env.task.sample_layout`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robosubtask_env.demonstrator.hand import HandStyle

#: Sub-task -> duration range (s) at speed 1, from the durations measured in the authors' held-out samples.
DURATIONS: dict[str, tuple[float, float]] = {
    "reach": (2.5, 5.5),
    "pick": (1.0, 4.0),
    "move": (2.0, 4.0),
    "pour": (3.5, 4.5),
    "place": (1.3, 2.2),
    "give": (4.0, 6.0),
    "wipe": (3.5, 5.0),
    "retract": (2.4, 5.0),
}
#: Skin tones from light to dark (RGB); a video draws a point between two neighbours.
SKIN_TONES = np.array(
    [
        [0.96, 0.80, 0.69],
        [0.90, 0.70, 0.56],
        [0.78, 0.57, 0.42],
        [0.62, 0.43, 0.30],
        [0.45, 0.30, 0.20],
        [0.32, 0.21, 0.14],
    ]
)
DISTRACTOR_COLOURS = np.array(
    [[0.9, 0.9, 0.9], [0.2, 0.2, 0.25], [0.3, 0.6, 0.9], [0.9, 0.8, 0.6], [0.5, 0.8, 0.5], [0.8, 0.4, 0.6]]
)


@dataclass(frozen=True)
class Distractor:
    """A static, non-colliding object on the table: ``box`` or ``cylinder``, half sizes (m), colour."""

    shape: str
    xy: tuple[float, float]
    half: tuple[float, float, float]
    yaw: float
    rgba: tuple[float, float, float, float]


@dataclass(frozen=True)
class Variation:
    """Everything about one video that is not the task or the layout."""

    style: HandStyle
    speed: float
    pause_prob: float
    light_scale: tuple[float, float]
    light_shift: tuple[float, float, float]
    ambient: float
    camera_shift: tuple[float, float, float]
    camera_tilt: tuple[float, float, float]
    distractor_count: int

    def duration(self, label: str, rng: np.random.Generator) -> float:
        """A duration (s) for one sub-task, scaled by the video's speed."""
        low, high = DURATIONS[label]
        return float(rng.uniform(low, high)) / self.speed


def sample_variation(rng: np.random.Generator) -> Variation:
    """Draw a :class:`Variation` (hand, speed, pauses, lighting, camera jitter, distractor count)."""
    tone = rng.uniform(0, len(SKIN_TONES) - 1)
    lo = int(np.floor(tone))
    hi = min(lo + 1, len(SKIN_TONES) - 1)
    skin = SKIN_TONES[lo] + (tone - lo) * (SKIN_TONES[hi] - SKIN_TONES[lo])
    sleeve = rng.uniform(0.1, 0.8, size=3)
    style = HandStyle(
        scale=float(rng.uniform(0.88, 1.12)),
        skin_rgba=(*map(float, skin), 1.0),
        sleeve_rgba=(*map(float, sleeve), 1.0),
    )
    return Variation(
        style=style,
        speed=float(rng.uniform(0.85, 1.2)),
        pause_prob=float(rng.uniform(0.1, 0.4)),
        light_scale=(float(rng.uniform(0.7, 1.2)), float(rng.uniform(0.6, 1.3))),
        light_shift=tuple(float(v) for v in rng.uniform(-0.15, 0.15, size=3)),
        ambient=float(rng.uniform(0.05, 0.25)),
        camera_shift=tuple(float(v) for v in rng.uniform(-0.015, 0.015, size=3)),
        camera_tilt=tuple(float(v) for v in np.deg2rad(rng.uniform(-1.2, 1.2, size=3))),
        distractor_count=int(rng.integers(0, 4)),
    )


def sample_distractors(
    count: int, occupied: list[tuple[float, float, float]], rng: np.random.Generator, max_tries: int = 200
) -> list[Distractor]:
    """Up to ``count`` distractors on free table spots, keeping ``radius + 0.08`` m from each (x, y, radius)."""
    out: list[Distractor] = []
    taken = list(occupied)
    for _ in range(count):
        for _ in range(max_tries):
            x, y = float(rng.uniform(0.25, 0.8)), float(rng.uniform(-0.45, 0.45))
            half = (
                float(rng.uniform(0.015, 0.04)),
                float(rng.uniform(0.015, 0.04)),
                float(rng.uniform(0.02, 0.07)),
            )
            r = float(np.hypot(half[0], half[1]))
            if all(np.hypot(x - ox, y - oy) >= r + orad + 0.08 for ox, oy, orad in taken):
                colour = DISTRACTOR_COLOURS[rng.integers(len(DISTRACTOR_COLOURS))]
                out.append(
                    Distractor(
                        shape="box" if rng.random() < 0.5 else "cylinder",
                        xy=(x, y),
                        half=half,
                        yaw=float(rng.uniform(-np.pi, np.pi)),
                        rgba=(*map(float, colour), 1.0),
                    )
                )
                taken.append((x, y, r))
                break
    return out
