"""What the pixel detector looks for in a scene: its classes, read from the catalogue and the scene's spec.

A class is what one colour (and a height band) picks out of a frame:

- one class per catalogue **kind** of the scene's objects (the kind's colour, its nominal seen top height and
  footprint): ``bottle`` and ``teal_bottle`` are two classes, told apart by hue, although they share a family;
- ``place`` for the white place discs, and one class per **coloured disc** colour (the chain scene's pink and
  blue coasters: the colour the spec gives the marker), named after the first marker of that colour;
- ``dirt`` for the dirt spots of every patch; the spots of a scene with several patches are told apart by where
  they lie (:meth:`SceneClasses.patch_of`: the patch's placement region, grown by its radius);
- ``hand`` for the human hand.

A scene that names **instances** (several objects of one family, or several dirt patches: the chain scene)
keeps every candidate of a class, so that two candidates of one colour where the scene has one instance of it
are reported as an ambiguity instead of one being picked silently (:class:`AmbiguousDetection`). The single-task
scenes keep the largest components up to their count, as before.
"""

from __future__ import annotations

import colorsys
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from robosubtask_env.catalog import get_kind
from robosubtask_env.scene import PARTICLE_RADIUS, PLACE_RGBA
from robosubtask_env.task import Region, TaskSpec

__all__ = ["AmbiguousDetection", "Blob", "DiscAppearance", "KindAppearance", "SceneClasses", "hsv_of"]

#: Hue tolerance (OpenCV hue units, 0-180).
HUE_TOL = 18.0
#: An object's measured top must be within this of its nominal height (m).
TOP_TOL = 0.02
#: Percentile of a component's heights taken as its top (robust to a few stray pixels).
TOP_PERCENTILE = 95.0
#: The smallest component kept (pixels).
MIN_PIXELS = 12

#: The part of a catalogue colour's saturation a pixel needs (washed-out clutter does not count).
SAT_FRACTION = 0.4
#: A marker colour this unsaturated is a white place disc (found by its low saturation against the table).
WHITE_MAX_SAT = 0.15
#: Nothing on the table of a single-task scene stands this high (its tallest object is 0.156 m); the human's
#: hand is held out above it. A scene with a taller standing object (the chain scene's mop, 0.196 m with the
#: handle's cap) raises the threshold to that top plus HAND_MARGIN (the hand is held at 0.22-0.30 m).
HAND_ELEVATION = 0.17
HAND_MARGIN = 0.02
#: Visual top of an object above its catalogue height (a capsule handle's rounded cap, m).
CAP_ALLOWANCE = 0.012


def hsv_of(rgb: tuple[float, ...]) -> tuple[float, float]:
    """OpenCV hue (0-180) and saturation (0-255) of an RGB colour in [0, 1]."""
    h, s, _ = colorsys.rgb_to_hsv(*rgb[:3])
    return 180.0 * h, 255.0 * s


@dataclass(frozen=True)
class KindAppearance:
    """What the detector knows of a catalogue kind: its hue, saturation, nominal seen top height (m) and
    footprint radius (m)."""

    kind: str
    hue: float
    min_sat: float
    top: float | None  # None: no height or size check (a tool held in the gripper)
    radius: float

    @staticmethod
    def of(kind: str, held: bool = False) -> KindAppearance:
        entry = get_kind(kind)
        hue, sat = hsv_of(entry.rgba)
        return KindAppearance(
            kind, hue, SAT_FRACTION * sat, None if held else entry.seen_top, entry.footprint_radius
        )


@dataclass(frozen=True)
class Blob:
    """One detected component: its class (a kind, ``place``, a disc colour, ``dirt`` or ``hand``), mask and
    box."""

    cls: str
    mask: NDArray[np.bool_]
    bbox: tuple[int, int, int, int]
    n_pixels: int


@dataclass(frozen=True)
class DiscAppearance:
    """A coloured flat disc lying on the table: its class name, hue, least saturation and radius (m)."""

    cls: str
    hue: float
    min_sat: float
    radius: float


class AmbiguousDetection(LookupError):
    """More candidates of a role's class than the scene has instances of it: which one is meant is unknown.

    Attributes:
        role: the role (instance) asked for; ``cls`` its class; ``candidates`` the located candidates
            (:class:`~skills.perception.Detection`), one per distinct object seen.
    """

    def __init__(self, role: str, cls: str, candidates: list) -> None:
        where = "; ".join(f"({d.position[0]:.3f}, {d.position[1]:.3f})" for d in candidates)
        super().__init__(
            f"{role}: {len(candidates)} candidates of class {cls!r} in view (base frame x, y: {where}) where the "
            f"scene has fewer objects of that colour; refusing to guess"
        )
        self.role, self.cls, self.candidates = role, cls, candidates


@dataclass
class SceneClasses:
    """The classes of one scene spec (see the module docstring); :meth:`of` builds them."""

    role_class: dict[str, str] = field(default_factory=dict)
    #: The seen top height of each object role: a located top point is lowered by it to the object's base.
    heights: dict[str, float] = field(default_factory=dict)
    kinds: list[KindAppearance] = field(default_factory=list)
    #: Objects (or discs) of each class on the table: a frame shows at most that many of it.
    counts: Counter = field(default_factory=Counter)
    white: list[str] = field(default_factory=list)
    discs: list[DiscAppearance] = field(default_factory=list)
    place_radius: float = 0.0
    patches: dict[str, Region] = field(default_factory=dict)
    patch_radius: dict[str, float] = field(default_factory=dict)
    dirt: bool = False
    hand: bool = False
    hand_elevation: float = HAND_ELEVATION
    instances: bool = False
    #: Kinds that are colour variants of one family, grouped (the green and the teal bottle), each group of two
    #: or more.
    families: list[list[KindAppearance]] = field(default_factory=list)
    #: The most table area (m^2) one bottle's liquid can cover: its particles' cross-sections (0: no liquid).
    liquid_area: float = 0.0

    @staticmethod
    def of(spec: TaskSpec, instances: bool | None = None) -> SceneClasses:
        """The classes of ``spec``; ``instances`` (default: whether the scene names instances, see the module
        docstring) keeps every candidate of a class and reports ambiguities."""
        out = SceneClasses()
        families = Counter(get_kind(k).base_kind for k in spec.objects.values())
        patch_roles = [p.role for p in spec.dirt_sets()]
        out.instances = (
            bool(instances)
            if instances is not None
            else (any(n > 1 for n in families.values()) or len(patch_roles) > 1)
        )
        tallest = 0.0
        liquids = [p.count for p in spec.particle_sets()]
        out.liquid_area = max(liquids, default=0) * np.pi * PARTICLE_RADIUS**2
        for role, kind in spec.objects.items():
            entry = get_kind(kind)
            out.role_class[role] = kind
            out.heights[role] = entry.seen_top
            out.counts[kind] += 1
            if all(k.kind != kind for k in out.kinds):
                out.kinds.append(KindAppearance.of(kind, held=role == spec.start_holding))
            if role != spec.start_holding:
                tallest = max(tallest, entry.height + (CAP_ALLOWANCE if entry.colour_top else 0.0))
        by_family: dict[str, list[KindAppearance]] = {}
        for k in out.kinds:
            by_family.setdefault(get_kind(k.kind).base_kind, []).append(k)
        out.families = [group for group in by_family.values() if len(group) > 1]
        for marker, radius in spec.markers.items():
            if marker in patch_roles or marker == "dirt":
                continue
            rgba = spec.marker_rgba.get(marker, PLACE_RGBA)
            hue, sat = hsv_of(rgba)
            if sat <= WHITE_MAX_SAT * 255:
                out.role_class[marker] = "place"
                out.white.append(marker)
                out.place_radius = max(out.place_radius, radius)
                out.counts["place"] += 1
                continue
            same = next((d for d in out.discs if abs(d.hue - hue) < 1e-6), None)
            if same is None:
                same = DiscAppearance(marker, hue, SAT_FRACTION * sat, radius)
                out.discs.append(same)
            out.role_class[marker] = same.cls
            out.counts[same.cls] += 1
        for patch in spec.dirt_sets():
            out.role_class[patch.role] = "dirt"
            if patch.role in spec.regions and len(patch_roles) > 1:
                out.patches[patch.role] = spec.regions[patch.role]
                out.patch_radius[patch.role] = spec.markers.get(patch.role, 0.0)
        out.dirt = bool(spec.dirt_total)
        out.hand = spec.hand_region is not None
        if out.hand:
            out.role_class["hand"] = "hand"
            out.counts["hand"] = 1
            out.hand_elevation = max(HAND_ELEVATION, tallest + HAND_MARGIN)
        return out

    @property
    def names(self) -> list[str]:
        """Every class, in detection order."""
        out = [k.kind for k in self.kinds] + (["place"] if self.white else []) + [d.cls for d in self.discs]
        return out + (["dirt"] if self.dirt else []) + (["hand"] if self.hand else [])

    def class_of(self, role: str) -> str:
        """The class of a role: an object or marker role, a patch, a dirt spot (``dirt3``, ``dirt_left5``) or
        ``hand``."""
        if role in self.role_class:
            return self.role_class[role]
        if role.startswith("dirt") and self.dirt:
            return "dirt"
        raise ValueError(f"unknown role {role!r}; known: {', '.join(self.role_class)}")

    def patch_of(self, xy: NDArray) -> str | None:
        """The patch whose placement region, grown by its radius, holds the point ``xy`` (world, m); ``None``
        when none or several do (or the scene has one patch)."""
        inside = [
            role for role, region in self.patches.items() if _in_region(region, xy, self.patch_radius[role])
        ]
        return inside[0] if len(inside) == 1 else None


def _in_region(region: Region, xy: NDArray, margin: float) -> bool:
    x, y = float(xy[0]), float(xy[1])
    return (
        region.x[0] - margin <= x <= region.x[1] + margin
        and region.y[0] - margin <= y <= region.y[1] + margin
    )


def hue_distance(h: NDArray, centre: float) -> NDArray:
    """Circular distance of OpenCV hues (0-180)."""
    d = np.abs(h - centre)
    return np.minimum(d, 180.0 - d)
