"""Per-video variation of a demonstration, all drawn from one seeded generator.

What varies: the demonstrator's hand (size, skin tone, sleeve), the overall speed and every sub-task's
duration, short pauses (hesitations) between movements, the via-points of each path, the lighting, a slight
jitter of the demo camera's pose and a few static distractor objects on the table. The object layout itself
comes from the task's own :func:`~robosubtask_env.task.sample_layout`. The ranges of all of these are a
:class:`VariationProfile`; :data:`DEFAULT_PROFILE` is the training distribution (named profiles and profile
files: :mod:`~robosubtask_env.demonstrator.profiles`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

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
    table_rgba: tuple[float, float, float, float] | None = None

    def duration(self, label: str, rng: np.random.Generator) -> float:
        """A duration (s) for one sub-task, scaled by the video's speed."""
        low, high = DURATIONS[label]
        return float(rng.uniform(low, high)) / self.speed


#: A union of closed intervals; a draw picks one interval (equal chances), then a uniform value in it.
Bands = tuple[tuple[float, float], ...]
RGB = tuple[float, float, float]


@dataclass(frozen=True)
class VariationProfile:
    """The ranges a :class:`Variation` is drawn from (the defaults are the training distribution).

    Attributes:
        name: the profile's name (``default`` for the training distribution).
        hand_scale: hand size factor.
        skin_tones: skin colours (RGB); ``skin_mode`` ``blend`` draws a point between two neighbouring tones,
            ``pick`` one of the tones.
        sleeve: each sleeve colour channel.
        speed: demonstrator speed; then multiplied by one of ``speed_factors`` (equal chances).
        pause_prob: chance of a short pause between movements.
        key_light, fill_light: diffuse scale of the scene's two lights.
        light_shift: each coordinate of both lights' shift (m).
        ambient: headlight ambient level.
        camera_shift: each coordinate of the demo camera's shift (m), unless ``camera_shift_norm`` is set:
            then a uniformly random direction with a length in that range.
        camera_tilt_deg: each of the camera's x, y, z rotations (degrees), unless ``camera_tilt_norm_deg``
            is set: then a random axis-angle vector with a length in that range.
        distractors: inclusive range of the number of distractor objects.
        table_colours: table-top colours to pick from; empty keeps the scene's own table colour.
    """

    name: str = "default"
    hand_scale: Bands = ((0.88, 1.12),)
    skin_tones: tuple[RGB, ...] = tuple(tuple(float(v) for v in tone) for tone in SKIN_TONES)
    skin_mode: Literal["blend", "pick"] = "blend"
    sleeve: Bands = ((0.1, 0.8),)
    speed: Bands = ((0.85, 1.2),)
    speed_factors: tuple[float, ...] = (1.0,)
    pause_prob: Bands = ((0.1, 0.4),)
    key_light: Bands = ((0.7, 1.2),)
    fill_light: Bands = ((0.6, 1.3),)
    light_shift: Bands = ((-0.15, 0.15),)
    ambient: Bands = ((0.05, 0.25),)
    camera_shift: Bands = ((-0.015, 0.015),)
    camera_shift_norm: tuple[float, float] | None = None
    camera_tilt_deg: Bands = ((-1.2, 1.2),)
    camera_tilt_norm_deg: tuple[float, float] | None = None
    distractors: tuple[int, int] = (0, 3)
    table_colours: tuple[RGB, ...] = ()


DEFAULT_PROFILE = VariationProfile()


def draw_bands(rng: np.random.Generator, bands: Bands, size: int | None = None) -> np.ndarray | float:
    """A uniform draw from a union of intervals (one interval: exactly ``rng.uniform(lo, hi, size)``)."""
    if len(bands) == 1:
        return rng.uniform(bands[0][0], bands[0][1], size=size)
    pick = rng.integers(len(bands), size=size)
    lo, hi = np.asarray(bands, dtype=float).T
    return rng.uniform(lo[pick], hi[pick])


def _draw_vector(
    rng: np.random.Generator, bands: Bands, norm: tuple[float, float] | None
) -> tuple[float, float, float]:
    """Three coordinates from ``bands``, or a random direction of a length drawn from ``norm``."""
    if norm is None:
        return tuple(float(v) for v in draw_bands(rng, bands, size=3))
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    return tuple(float(v) for v in direction * rng.uniform(*norm))


def _draw_skin(rng: np.random.Generator, profile: VariationProfile) -> np.ndarray:
    tones = np.asarray(profile.skin_tones, dtype=float)
    if profile.skin_mode == "pick":
        return tones[rng.integers(len(tones))]
    tone = rng.uniform(0, len(tones) - 1)
    lo = int(np.floor(tone))
    hi = min(lo + 1, len(tones) - 1)
    return tones[lo] + (tone - lo) * (tones[hi] - tones[lo])


def sample_variation(rng: np.random.Generator, profile: VariationProfile = DEFAULT_PROFILE) -> Variation:
    """Draw a :class:`Variation` (hand, speed, pauses, lighting, camera jitter, distractor count).

    The default profile draws exactly what it drew before profiles existed (same calls, same order).
    """
    p = profile
    skin = _draw_skin(rng, p)
    sleeve = draw_bands(rng, p.sleeve, size=3)
    style = HandStyle(
        scale=float(draw_bands(rng, p.hand_scale)),
        skin_rgba=(*map(float, skin), 1.0),
        sleeve_rgba=(*map(float, sleeve), 1.0),
    )
    speed = float(draw_bands(rng, p.speed))
    if p.speed_factors != (1.0,):  # the default draws no factor
        speed *= p.speed_factors[int(rng.integers(len(p.speed_factors)))]
    pause_prob = float(draw_bands(rng, p.pause_prob))
    light_scale = (float(draw_bands(rng, p.key_light)), float(draw_bands(rng, p.fill_light)))
    light_shift = tuple(float(v) for v in draw_bands(rng, p.light_shift, size=3))
    ambient = float(draw_bands(rng, p.ambient))
    camera_shift = _draw_vector(rng, p.camera_shift, p.camera_shift_norm)
    tilt_deg = _draw_vector(rng, p.camera_tilt_deg, p.camera_tilt_norm_deg)
    distractor_count = int(rng.integers(p.distractors[0], p.distractors[1] + 1))
    table = None
    if p.table_colours:
        table = (*map(float, p.table_colours[int(rng.integers(len(p.table_colours)))]), 1.0)
    return Variation(
        style=style,
        speed=speed,
        pause_prob=pause_prob,
        light_scale=light_scale,
        light_shift=light_shift,
        ambient=ambient,
        camera_shift=camera_shift,
        camera_tilt=tuple(float(v) for v in np.deg2rad(tilt_deg)),
        distractor_count=distractor_count,
        table_rgba=table,
    )


def sample_distractors(
    count: int,
    occupied: list[tuple[float, float, float]],
    rng: np.random.Generator,
    max_tries: int = 200,
    colours: np.ndarray = DISTRACTOR_COLOURS,
) -> list[Distractor]:
    """Up to ``count`` distractors on free table spots, keeping ``radius + 0.08`` m from each (x, y, radius),
    each coloured from ``colours`` (RGB rows)."""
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
                colour = colours[rng.integers(len(colours))]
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
