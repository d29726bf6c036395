"""A classical RGB-D detector for the wrist camera: colour, height above the table and nominal size.

It knows what a user knows: the catalogue's kinds with their colours and nominal heights, that the place disc
is white and flat, that dirt spots are small dark stains on the table, that the human holds a hand out high
above the table, and where the table top is (the fixed set-up: the plane z = 0 of the robot's world). Per
frame (HSV image, measured depth, camera pose from kinematics):

1. Every valid depth pixel is lifted into the world; its height above the table splits the image into
   raised pixels and pixels on the table.
2. Raised pixels take the catalogue kind of the task whose hue is nearest theirs (the saturation must be a fair
   part of the catalogue colour's, so washed-out clutter does not count); on the table, pixels far less
   saturated than the table are the place disc, and brownish ones locally darker (OpenCV's black-hat) or more
   saturated than the table are dirt. Pixels raised higher than any object on the table stands are the hand.
3. Connected components of each class are boxes; an object's box is kept only if the height of its top
   matches the kind's nominal height (or lies below it when the object is cut off by the image border) and it
   is not far smaller than its footprint; a class keeps at most as many boxes as the task has objects of it;
   dirt components the size of two spots are split with k-means.

It never reads the simulator's segmentation. Its cost on a 128 x 128 frame is a few milliseconds
(``robosubtask bench-perception``).
"""

from __future__ import annotations

import colorsys
from collections import Counter
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from robosubtask_env.catalog import get_kind
from robosubtask_env.task import TaskSpec
from skills.perception import Detection, Frame, locate_in_frame

__all__ = ["Blob", "ColourDepthDetector", "KindAppearance"]

#: The table top's height in the world (m): the fixed set-up (the arm's base sits on it).
TABLE_Z = 0.0
#: Pixels higher than this above the table are raised (m), lower than ON_TABLE on it (markers are 1.6 mm).
RAISED = 0.008
ON_TABLE = 0.005
#: Hue tolerance (OpenCV hue units, 0-180) and the part of the catalogue colour's saturation a pixel needs.
HUE_TOL = 18.0
SAT_FRACTION = 0.4
#: An object's measured top must be within this of its nominal height (m).
TOP_TOL = 0.02
#: A component clear of the image border must cover at least this part of the area its kind's footprint
#: (the place disc's radius) would cover at its distance.
MIN_AREA_FRACTION = 0.15
#: A component this close to the image border (pixels), or reaching into the bottom rows the gripper's fingers
#: hide (a fraction of the image height), may be cut off: its top may be out of view, its area smaller.
BORDER = 1
FINGER_ROWS = 0.08
#: Percentile of a component's heights taken as its top (robust to a few stray pixels).
TOP_PERCENTILE = 95.0
#: Nothing on the table stands this high (the tallest catalogue object on the table is 0.156 m); the human's
#: hand is held out above it.
HAND_ELEVATION = 0.17
#: The place disc: saturation below WHITE_SAT and below WHITE_SAT_RATIO times the table's median
#: saturation, brightness at least the table's median minus WHITE_BELOW_TABLE (0-255).
WHITE_SAT = 7
WHITE_SAT_RATIO = 0.5
WHITE_BELOW_TABLE = 5
#: Dirt: a black-hat response (local darkening, 0-255) above DIRT_DARK, with a kernel DIRT_KERNEL_SPOTS spot
#: diameters wide at the table's median distance, or a saturation DIRT_SAT_ABOVE over the table's median, and a
#: brownish hue within DIRT_HUE_TOL of the dirt colour's.
DIRT_DARK = 18
DIRT_KERNEL_SPOTS = 2.5
DIRT_SAT_ABOVE = 22
DIRT_HUE_TOL = 14.0
#: Nominal dirt spot radius (m) and the smallest component kept (pixels).
DIRT_RADIUS = 0.012
MIN_PIXELS = 12
#: Spots of the patch stand apart; a component covering more than this many spots' area is not dirt.
MAX_MERGED_SPOTS = 2
DIRT_MIN_PIXELS = 5
#: Catalogue colours of what is not a catalogue object: the place disc, dirt (RGB).
DIRT_RGB = (0.35, 0.22, 0.1)


def _hsv_of(rgb: tuple[float, ...]) -> tuple[float, float]:
    """OpenCV hue (0-180) and saturation (0-255) of an RGB colour in [0, 1]."""
    h, s, _ = colorsys.rgb_to_hsv(*rgb[:3])
    return 180.0 * h, 255.0 * s


def _hue_distance(h: NDArray, centre: float) -> NDArray:
    d = np.abs(h - centre)
    return np.minimum(d, 180.0 - d)


@dataclass(frozen=True)
class KindAppearance:
    """What the detector knows of a catalogue kind: its hue, saturation and nominal top height (m)."""

    kind: str
    hue: float
    min_sat: float
    top: float | None  # None: no height or size check (a tool held in the gripper)
    radius: float

    @staticmethod
    def of(kind: str, held: bool = False) -> KindAppearance:
        entry = get_kind(kind)
        hue, sat = _hsv_of(entry.rgba)
        return KindAppearance(
            kind, hue, SAT_FRACTION * sat, None if held else entry.height, entry.footprint_radius
        )


@dataclass(frozen=True)
class Blob:
    """One detected component: its class (a kind, ``place``, ``dirt`` or ``hand``), mask and box."""

    cls: str
    mask: NDArray[np.bool_]
    bbox: tuple[int, int, int, int]
    n_pixels: int


class ColourDepthDetector:
    """Classes of one task: its object kinds, ``place`` and ``dirt`` markers, ``hand``; see module docstring.

    Args:
        spec: the task (which kinds are on the table, which markers, whether a hand takes part).
    """

    def __init__(self, spec: TaskSpec) -> None:
        self.role_class: dict[str, str] = {}
        #: Nominal heights (catalogue) of the roles that are objects: the base is that far below the top.
        self.heights = {role: get_kind(kind).height for role, kind in spec.objects.items()}
        self.kinds: list[KindAppearance] = []
        #: How many objects of each class the task has: a frame shows at most that many (the largest ones).
        self.counts: Counter[str] = Counter(spec.objects.values())
        for role, kind in spec.objects.items():
            self.role_class[role] = kind
            if all(k.kind != kind for k in self.kinds):
                self.kinds.append(KindAppearance.of(kind, held=role == spec.start_holding))
        self.markers = [m for m in spec.markers if m != "dirt"]
        self._place_radius = max((spec.markers[m] for m in self.markers), default=0.0)
        for marker in self.markers:
            self.role_class[marker] = "place"
        self.dirt = bool(spec.dirt_count)
        self.hand = spec.hand_region is not None
        if self.hand:
            self.role_class["hand"] = "hand"
        self._dirt_hue, _ = _hsv_of(DIRT_RGB)
        self._rays: tuple | None = None  # per-pixel ray directions of the last intrinsics

    @property
    def classes(self) -> list[str]:
        out = [k.kind for k in self.kinds] + (["place"] if self.markers else [])
        return out + (["dirt"] if self.dirt else []) + (["hand"] if self.hand else [])

    def class_of(self, role: str) -> str:
        if role.startswith("dirt") and self.dirt:
            return "dirt"
        if role not in self.role_class:
            raise ValueError(f"unknown role {role!r}; known: {', '.join(self.role_class)}")
        return self.role_class[role]

    # ------------------------------------------------------------------------------------------ per frame
    def elevation(self, depth: NDArray, cam_pos: NDArray, cam_rot: NDArray, intr) -> NDArray[np.float64]:
        """Height above the table of every pixel (NaN where the depth is invalid)."""
        if self._rays is None or self._rays[0] != intr:
            v, u = np.mgrid[0 : intr.height, 0 : intr.width]
            self._rays = (intr, (u - intr.cx) / intr.fx, -(v - intr.cy) / intr.fy)
        _, x, y = self._rays
        d = depth.astype(float)
        # World z of the camera-frame point d * (x, y, -1): row 2 of the rotation times it.
        z = cam_pos[2] - TABLE_Z + d * (cam_rot[2, 0] * x + cam_rot[2, 1] * y - cam_rot[2, 2])
        z[d <= 0] = np.nan
        return z

    def detect_all(self, frame) -> list[Blob]:
        """Every component of every class in ``frame`` (a :class:`~skills.perception.Frame` with ``rgb``)."""
        if frame.rgb is None:
            raise ValueError("the colour detector needs a frame with an RGB image")
        hsv = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2HSV)
        hue, sat, val = (hsv[..., i].astype(float) for i in range(3))
        elev = self.elevation(frame.depth, frame.cam_pos, frame.cam_rot, frame.intrinsics)
        with np.errstate(invalid="ignore"):
            raised, flat = elev > RAISED, np.abs(elev) < ON_TABLE
            # On the table or unmeasured (a marker next to a raised edge loses pixels to the stereo shadow).
            low = flat | np.isnan(elev)
        blobs: list[Blob] = []
        if self.kinds:
            dist = np.stack([_hue_distance(hue, k.hue) for k in self.kinds])
            nearest = np.argmin(dist, axis=0)
            for i, kind in enumerate(self.kinds):
                mask = raised & (nearest == i) & (dist[i] <= HUE_TOL) & (sat >= kind.min_sat)
                if self.hand:
                    mask &= ~(elev > HAND_ELEVATION)
                found = self._components(mask, kind.kind, MIN_PIXELS)
                found = [
                    b
                    for b in found
                    if self._fits(b, elev, kind, frame.intrinsics) and self._big_enough(b, frame, kind.radius)
                ]
                blobs += found[: self.counts[kind.kind]]
        if self.markers and flat.any():
            table_s, table_v = float(np.median(sat[flat])), float(np.median(val[flat]))
            white = (
                low & (sat < min(WHITE_SAT, WHITE_SAT_RATIO * table_s)) & (val >= table_v - WHITE_BELOW_TABLE)
            )
            found = self._components(white, "place", MIN_PIXELS)
            found = [
                b for b in found if self._on_table(b, elev) and self._big_enough(b, frame, self._place_radius)
            ]
            blobs += found[: len(self.markers)]
        if self.dirt and flat.any():
            spot_px = 2 * DIRT_RADIUS * frame.intrinsics.fx / float(np.median(frame.depth[flat]))
            size = 2 * int(DIRT_KERNEL_SPOTS * spot_px / 2) + 1
            kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (size, size))
            dark = cv2.morphologyEx(hsv[..., 2], cv2.MORPH_BLACKHAT, kernel).astype(float)
            stain = (dark > DIRT_DARK) | (sat > float(np.median(sat[flat])) + DIRT_SAT_ABOVE)
            mask = low & stain & (_hue_distance(hue, self._dirt_hue) <= DIRT_HUE_TOL)
            for blob in self._components(mask, "dirt", DIRT_MIN_PIXELS):
                if self._on_table(blob, elev):
                    blobs += self._split_spots(blob, frame)
        if self.hand:
            with np.errstate(invalid="ignore"):
                blobs += self._components(elev > HAND_ELEVATION, "hand", MIN_PIXELS)[:1]
        return blobs

    def detect(self, frame: Frame, role: str, base_pose: tuple[NDArray, NDArray]) -> Detection | None:
        """Detect ``role`` (the largest component of its class) and locate it; ``None`` if not in view."""
        blob = self.detect_role(frame, role)
        if blob is None:
            return None
        return locate_in_frame(frame, blob.mask, role, base_pose, self.heights.get(role, 0.0))

    def detect_group(self, frame: Frame, prefix: str, base_pose: tuple[NDArray, NDArray]) -> list[Detection]:
        """Every component of the class of ``prefix`` roles (the dirt spots), located."""
        cls = self.class_of(f"{prefix}0")
        blobs = [b for b in self.detect_all(frame) if b.cls == cls]
        found = [
            locate_in_frame(frame, b.mask, f"{prefix}{i}", base_pose, 0.0, 1) for i, b in enumerate(blobs)
        ]
        return [d for d in found if d is not None]

    def detect_role(self, frame, role: str) -> Blob | None:
        """The largest component of ``role``'s class, ``None`` if there is none."""
        cls = self.class_of(role)
        found = [b for b in self.detect_all(frame) if b.cls == cls]
        return max(found, key=lambda b: b.n_pixels) if found else None

    # --------------------------------------------------------------------------------------------- parts
    @staticmethod
    def _components(mask: NDArray[np.bool_], cls: str, min_pixels: int) -> list[Blob]:
        """Connected components (8-neighbour) of ``mask``, largest first."""
        n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
        out = []
        for i in np.argsort(-stats[1:, cv2.CC_STAT_AREA]) + 1:
            area = int(stats[i, cv2.CC_STAT_AREA])
            if area < min_pixels:
                break
            x, y, w, h = (int(stats[i, k]) for k in (0, 1, 2, 3))
            out.append(Blob(cls, labels == i, (x, y, x + w - 1, y + h - 1), area))
        return out

    @staticmethod
    def _on_table(blob: Blob, elev: NDArray) -> bool:
        """Most of the component's measured pixels lie on the table."""
        heights = elev[blob.mask]
        heights = heights[np.isfinite(heights)]
        return heights.size > 0 and abs(float(np.median(heights))) < ON_TABLE

    @staticmethod
    def _cut_off(blob: Blob, intr) -> bool:
        u0, v0, u1, v1 = blob.bbox
        bottom = intr.height - max(BORDER, int(FINGER_ROWS * intr.height))
        return u0 < BORDER or v0 < BORDER or u1 >= intr.width - BORDER or v1 >= bottom

    def _fits(self, blob: Blob, elev: NDArray, kind: KindAppearance, intr) -> bool:
        """The component's top is at the kind's nominal height (if it has one), or below it when it is cut off."""
        if kind.top is None:
            return True
        tops = elev[blob.mask]
        tops = tops[np.isfinite(tops)]
        if tops.size < MIN_PIXELS // 2:
            return False
        error = np.percentile(tops, TOP_PERCENTILE) - kind.top
        return -TOP_TOL <= error <= TOP_TOL or (error < 0 and self._cut_off(blob, intr))

    def _big_enough(self, blob: Blob, frame, radius: float) -> bool:
        """A component not cut off covers a fair part of its footprint's image area."""
        intr = frame.intrinsics
        if self._cut_off(blob, intr):
            return True
        depth = frame.depth[blob.mask]
        depth = depth[depth > 0]
        if depth.size == 0:
            return False
        expected = np.pi * (radius * intr.fx / float(np.median(depth))) ** 2
        return blob.n_pixels >= MIN_AREA_FRACTION * expected

    @staticmethod
    def _split_spots(blob: Blob, frame) -> list[Blob]:
        """Split a dirt component into as many spots as its area holds (k-means on its pixels); none if it holds
        more than :data:`MAX_MERGED_SPOTS`."""
        vs, us = np.nonzero(blob.mask)
        depth = frame.depth[vs, us]
        depth = float(np.median(depth[depth > 0])) if np.any(depth > 0) else 0.0
        if depth <= 0:
            return [blob]
        spot_px = np.pi * (DIRT_RADIUS * frame.intrinsics.fx / depth) ** 2
        k = max(1, round(blob.n_pixels / spot_px))
        if k > MAX_MERGED_SPOTS:  # a stain this big is no dirt spot (a table edge, a shaded strip)
            return []
        if k == 1:
            return [blob]
        pts = np.column_stack([us, vs]).astype(np.float32)
        criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 20, 0.1)
        cv2.setRNGSeed(0)
        _, labels, _ = cv2.kmeans(pts, k, None, criteria, 3, cv2.KMEANS_PP_CENTERS)
        out = []
        for j in range(k):
            sel = labels[:, 0] == j
            mask = np.zeros_like(blob.mask)
            mask[vs[sel], us[sel]] = True
            box = (int(us[sel].min()), int(vs[sel].min()), int(us[sel].max()), int(vs[sel].max()))
            out.append(Blob("dirt", mask, box, int(sel.sum())))
        return out
