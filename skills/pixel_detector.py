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

The classes come from the catalogue and the scene's spec (:mod:`skills.detector_classes`): in the chain scene
the two bottles are two classes by hue (green, teal), the coloured coasters are flat classes of their own colour
(flat pixels near the marker's hue), the standing mop is found by its blue head (the catalogue's ``colour_top``),
and the hand threshold rises above the mop's handle. A scene naming instances keeps every candidate of a class:
parts of one object are joined by their world positions, and more candidates than the scene has objects of the
class is an :class:`AmbiguousDetection`; a candidate that is the fringe of another object (or of the hand) is none.

It never reads the simulator's segmentation. Its cost on a 128 x 128 frame is a few milliseconds
(``robosubtask bench-perception``).
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from robosubtask_env.task import TaskSpec
from skills.detector_classes import (
    HUE_TOL,
    MIN_PIXELS,
    TOP_PERCENTILE,
    TOP_TOL,
    AmbiguousDetection,
    Blob,
    KindAppearance,
    SceneClasses,
    hsv_of,
    hue_distance,
)
from skills.instance_candidates import (
    by_hue,
    fringes_dropped,
    hand_skin_dropped,
    liquid_sized,
    merge_parts,
    one_per_family,
    top_matches,
    variant_candidates,
)
from skills.perception import Detection, Frame, locate_in_frame

__all__ = ["AmbiguousDetection", "Blob", "ColourDepthDetector", "KindAppearance"]

#: The table top's height in the world (m): the fixed set-up (the arm's base sits on it).
TABLE_Z = 0.0
#: Pixels higher than this above the table are raised (m), lower than ON_TABLE on it (markers are 1.6 mm).
RAISED = 0.008
ON_TABLE = 0.005
#: A component clear of the image border must cover at least this part of the area its kind's footprint
#: (the place disc's radius) would cover at its distance.
MIN_AREA_FRACTION = 0.15
#: A component this close to the image border (pixels), or reaching into the bottom rows the gripper's fingers
#: hide (a fraction of the image height), may be cut off: its top may be out of view, its area smaller.
BORDER = 1
FINGER_ROWS = 0.08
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
#: Nominal dirt spot radius (m).
DIRT_RADIUS = 0.012
#: Spots of the patch stand apart; a component covering more than this many spots' area is not dirt.
MAX_MERGED_SPOTS = 2
DIRT_MIN_PIXELS = 5
#: Catalogue colours of what is not a catalogue object: the place disc, dirt (RGB).
DIRT_RGB = (0.35, 0.22, 0.1)
#: A scene naming instances (many objects standing near the patches): a dirt component within this many pixels
#: of raised pixels is an object's shadow or dark edge, not a spot.
DIRT_CLEAR_PX = 2


class ColourDepthDetector:
    """Classes of one scene (:class:`~skills.detector_classes.SceneClasses`: its object kinds, white and
    coloured discs, dirt, the hand); see the module docstring.

    Args:
        spec: the scene (which kinds are on the table, which markers, whether a hand takes part).
        instances: keep every candidate of a class and report ambiguities (default: when the scene names
            instances, see :mod:`skills.detector_classes`).
    """

    def __init__(self, spec: TaskSpec, instances: bool | None = None) -> None:
        self.scene = SceneClasses.of(spec, instances)
        self.role_class = self.scene.role_class
        #: Seen top heights (catalogue) of the roles that are objects: the base is that far below the top.
        self.heights = self.scene.heights
        self.kinds: list[KindAppearance] = self.scene.kinds
        #: How many objects of each class the scene has: a single-task frame shows at most that many (the largest
        #: ones); more in a scene naming instances is an ambiguity.
        self.counts = self.scene.counts
        self.instances = self.scene.instances
        self.markers = self.scene.white
        self._place_radius = self.scene.place_radius
        self.dirt = self.scene.dirt
        self.hand = self.scene.hand
        self._dirt_hue, _ = hsv_of(DIRT_RGB)
        self._rays: tuple | None = None  # per-pixel ray directions of the last intrinsics
        self._elev: NDArray = np.zeros((0, 0))
        #: The last frame detected and its components: a view is asked for role after role (the neighbours of
        #: a located object), and the same capture gives the same components.
        self._last: tuple[Frame, list[Blob]] | None = None
        self._variants = {k.kind for group in self.scene.families for k in group}

    @property
    def classes(self) -> list[str]:
        return self.scene.names

    def class_of(self, role: str) -> str:
        return self.scene.class_of(role)

    # ------------------------------------------------------------------------------------------ per frame
    def _lift(self, depth: NDArray, cam_pos: NDArray, cam_rot: NDArray, intr, axes: tuple[int, ...]):
        """World coordinates ``axes`` (0 x, 1 y, 2 z) of every pixel (NaN where the depth is invalid)."""
        if self._rays is None or self._rays[0] != intr:
            v, u = np.mgrid[0 : intr.height, 0 : intr.width]
            self._rays = (intr, (u - intr.cx) / intr.fx, -(v - intr.cy) / intr.fy)
        _, x, y = self._rays
        d = depth.astype(float)
        out = []
        for a in axes:
            # World coordinate a of the camera-frame point d * (x, y, -1): row a of the rotation times it.
            w = (
                cam_pos[a]
                - (TABLE_Z if a == 2 else 0.0)
                + d * (cam_rot[a, 0] * x + cam_rot[a, 1] * y - cam_rot[a, 2])
            )
            w[d <= 0] = np.nan
            out.append(w)
        return out

    def elevation(self, depth: NDArray, cam_pos: NDArray, cam_rot: NDArray, intr) -> NDArray[np.float64]:
        """Height above the table of every pixel (NaN where the depth is invalid)."""
        return self._lift(depth, cam_pos, cam_rot, intr, (2,))[0]

    def detect_all(self, frame) -> list[Blob]:
        """Every component of every class in ``frame`` (a :class:`~skills.perception.Frame` with ``rgb``)."""
        if self._last is not None and self._last[0] is frame:  # the frame is held: its id is not reused
            return list(self._last[1])
        blobs = self._detect_all(frame)
        self._last = (frame, blobs)
        return list(blobs)

    def _detect_all(self, frame) -> list[Blob]:
        if frame.rgb is None:
            raise ValueError("the colour detector needs a frame with an RGB image")
        hsv = cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2HSV)
        hue, sat, val = (hsv[..., i].astype(float) for i in range(3))
        if self.instances:
            wx, wy, elev = self._lift(frame.depth, frame.cam_pos, frame.cam_rot, frame.intrinsics, (0, 1, 2))
        else:
            elev = self.elevation(frame.depth, frame.cam_pos, frame.cam_rot, frame.intrinsics)
        with np.errstate(invalid="ignore"):
            raised, flat = elev > RAISED, np.abs(elev) < ON_TABLE
            # On the table or unmeasured (a marker next to a raised edge loses pixels to the stereo shadow).
            low = flat | np.isnan(elev)
            above_hand = elev > self.scene.hand_elevation
        self._elev = elev  # the last frame's heights, for detect's tie-breaks
        hand_blob = next(iter(self.components(above_hand, "hand", MIN_PIXELS)), None) if self.hand else None
        blobs: list[Blob] = []
        kept: list[tuple[Blob, KindAppearance]] = []
        liquid: list[tuple[Blob, KindAppearance]] = []  # too small to be their object: competitors only
        if self.kinds:
            dist = [hue_distance(hue, k.hue) for k in self.kinds]
            nearest = None if self.instances else np.argmin(np.stack(dist), axis=0)
            for i, kind in enumerate(self.kinds):
                if self.instances and kind.kind in self._variants:
                    continue  # found with its family below
                # A scene naming instances does not split pixels by the nearest hue (a brightly lit orange syrup
                # bottle reads nearly as yellow as the bowl): components of every kind near in hue are kept, and
                # the nominal height, then the median hue decide between overlapping ones.
                mask = raised & (dist[i] <= HUE_TOL) & (sat >= kind.min_sat)
                if not self.instances:
                    mask &= nearest == i
                if self.hand:
                    mask &= ~above_hand
                found = self.components(mask, kind.kind, MIN_PIXELS)
                if self.instances:
                    found = merge_parts(found, wx, wy, kind.radius)
                found = [
                    b
                    for b in found
                    if self.fits_height(b, elev, kind, frame.intrinsics)
                    and self.big_enough(b, frame, kind.radius)
                ]
                if self.instances:
                    for b in found:
                        (liquid if self._liquid(b, frame, kind) else kept).append((b, kind))
                else:
                    blobs += found[: self.counts[kind.kind]]
            if self.instances:
                for group in self.scene.families:
                    kept += variant_candidates(
                        self, group, raised & ~above_hand, hue, sat, elev, wx, wy, frame
                    )
                kept = fringes_dropped(kept, liquid, elev)
                kept = hand_skin_dropped(kept, hand_blob, hue, sat) if self.hand else kept
                blobs += one_per_family(by_hue(kept, hue, elev), wx, wy)
        if self.markers and flat.any():
            table_s, table_v = float(np.median(sat[flat])), float(np.median(val[flat]))
            white = (
                low & (sat < min(WHITE_SAT, WHITE_SAT_RATIO * table_s)) & (val >= table_v - WHITE_BELOW_TABLE)
            )
            found = self.components(white, "place", MIN_PIXELS)
            found = [
                b for b in found if self._on_table(b, elev) and self.big_enough(b, frame, self._place_radius)
            ]
            blobs += found if self.instances else found[: len(self.markers)]
        if self.scene.discs:
            # Flat pixels (measured: a standing object's unmeasured edge is no disc) whose hue is nearest the
            # disc's among the discs' and the objects' hues (the mop's blue head lies 15 hue units from the blue
            # coaster's).
            hues = [d.hue for d in self.scene.discs] + [k.hue for k in self.kinds]
            for i, disc in enumerate(self.scene.discs):
                mask = flat & (sat >= disc.min_sat)
                mask &= hue_distance(hue, disc.hue) <= HUE_TOL
                vs, us = np.nonzero(mask)
                own = hue_distance(hue[vs, us], disc.hue)
                for j, h in enumerate(hues):  # ties go to the first hue, as an argmin would
                    if j != i:
                        other = hue_distance(hue[vs, us], h)
                        lose = (other < own) | ((other == own) & (j < i))
                        mask[vs[lose], us[lose]] = False
                found = self.components(mask, disc.cls, MIN_PIXELS)
                blobs += [
                    b for b in found if self._on_table(b, elev) and self.big_enough(b, frame, disc.radius)
                ]
        if self.dirt and flat.any():
            spot_px = 2 * DIRT_RADIUS * frame.intrinsics.fx / float(np.median(frame.depth[flat]))
            size = 2 * int(DIRT_KERNEL_SPOTS * spot_px / 2) + 1
            kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (size, size))
            dark = cv2.morphologyEx(hsv[..., 2], cv2.MORPH_BLACKHAT, kernel).astype(float)
            darker, richer = dark > DIRT_DARK, sat > float(np.median(sat[flat])) + DIRT_SAT_ABOVE
            # A scene of many standing objects casts shadows on the table that are as dark as a spot, but only a
            # spot is also more saturated than the table.
            stain = (darker & richer) if self.instances else (darker | richer)
            mask = low & stain & (hue_distance(hue, self._dirt_hue) <= DIRT_HUE_TOL)
            if self.instances:
                near = cv2.dilate(raised.astype(np.uint8), np.ones((2 * DIRT_CLEAR_PX + 1,) * 2, np.uint8))
                mask &= near == 0
            for blob in self.components(mask, "dirt", DIRT_MIN_PIXELS):
                if self._on_table(blob, elev):
                    blobs += self._split_spots(blob, frame)
        if self.hand:
            blobs += [hand_blob] if hand_blob is not None else []
        return blobs

    def detect(self, frame: Frame, role: str, base_pose: tuple[NDArray, NDArray]) -> Detection | None:
        """Detect ``role`` (the largest component of its class) and locate it; ``None`` if not in view.

        Raises:
            AmbiguousDetection: (a scene naming instances) more components of the class than the scene has
                objects of it: which is ``role`` is unknown.
        """
        cls = self.class_of(role)
        found = [b for b in self.detect_all(frame) if b.cls == cls]
        if not found:
            return None
        height = self.heights.get(role, 0.0)
        if self.instances:
            # Components cut off by the border (or fitting their kind's height only as such a view may) may be
            # parts of something else: they neither count towards an ambiguity nor win over a whole view.
            kind = next((k for k in self.kinds if k.kind == cls), None)
            whole = [
                b
                for b in found
                if not self._cut_off(b, frame.intrinsics)
                and (kind is None or top_matches(b, self._elev, kind))
            ]
            if cls != "dirt" and len(whole) > self.counts[cls]:
                located = [locate_in_frame(frame, b.mask, role, base_pose, height) for b in whole]
                located = [d for d in located if d is not None]
                if len(located) > self.counts[cls]:
                    raise AmbiguousDetection(role, cls, located)
            found = whole or found
        blob = max(found, key=lambda b: b.n_pixels)
        return locate_in_frame(frame, blob.mask, role, base_pose, height)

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

    # ------------------------------------------------------- parts (also used by skills.instance_candidates)
    @staticmethod
    def components(mask: NDArray[np.bool_], cls: str, min_pixels: int) -> list[Blob]:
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
        bottom = intr.height - max(BORDER, int(FINGER_ROWS * intr.height))
        return ColourDepthDetector._at_border(blob, intr) or blob.bbox[3] >= bottom

    @staticmethod
    def _at_border(blob: Blob, intr) -> bool:
        """The component's box reaches the image border (within :data:`BORDER` pixels)."""
        u0, v0, u1, v1 = blob.bbox
        return u0 < BORDER or v0 < BORDER or u1 >= intr.width - BORDER or v1 >= intr.height - BORDER

    def fits_height(self, blob: Blob, elev: NDArray, kind: KindAppearance, intr) -> bool:
        """The component's top is at the kind's nominal height (if it has one), or below it when it is cut off."""
        if kind.top is None:
            return True
        tops = elev[blob.mask]
        tops = tops[np.isfinite(tops)]
        if tops.size < MIN_PIXELS // 2:
            return False
        error = np.percentile(tops, TOP_PERCENTILE) - kind.top
        return -TOP_TOL <= error <= TOP_TOL or (error < 0 and self._cut_off(blob, intr))

    def big_enough(self, blob: Blob, frame, radius: float) -> bool:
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

    def _liquid(self, blob: Blob, frame, kind: KindAppearance) -> bool:
        """A component of the liquid's hue no bigger than a bottle's liquid (see :func:`liquid_sized`), unless
        the image border cuts it (:meth:`_at_border`; the finger rows do not count: liquid in a cup below the
        gripper lies there): a mop head seen only in part at the edge of a view is still an object (an obstacle
        beside a located one), where liquid in a cup lies whole inside the view that saw it."""
        if self._at_border(blob, frame.intrinsics):
            return False
        return liquid_sized(blob, frame, kind, self.scene.liquid_area)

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
