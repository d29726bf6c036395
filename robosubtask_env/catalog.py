"""The catalogue of objects a task may put on the table: their shapes, builders and what skills need to know.

Sizes follow everyday objects that fit the 85 mm stroke of the 2F-85-like gripper.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import mujoco

from robosubtask_env.parts import (
    ContainerShape,
    MopShape,
    add_box_object,
    add_container,
    add_mop,
    add_solid_cylinder,
)

Builder = Callable[[mujoco.MjsBody, str], mujoco.MjsBody]


@dataclass(frozen=True)
class ObjectKind:
    """One kind of free object.

    Attributes:
        kind: catalogue key, e.g. ``"cup"``.
        footprint_radius: radius of the disc it occupies on the table (layout spacing), m.
        height: overall height, m.
        grasp_height: height above the object's base of the point the gripper closes on, m.
        grasp_width: object width between the pads at the grasp point, m.
        build: adds the object's body (with a free joint) under a parent body and returns it.
        container: inner shape when the object is hollow (cups, bottles, bowls).
        rgba: main colour, which camera-based perception keys on.
        grasp: how the gripper takes it: ``"top"`` (tool pointing down, closing across the object) or
            ``"side"`` (tool horizontal, pointing at the object: the bottle, whose mouth must stay free for a
            pour, which is then a roll of the wrist about the tool axis). ``""`` for objects no task grasps.
        family: the kind it is a colour variant of (``"bottle"`` for ``"teal_bottle"``); ``""``: itself.
        colour_top: height of the top of the part in the main colour when that is not the object's top (the
            mop's blue head, below its pale handle), m; ``None``: the object's top (``height``).
    """

    kind: str
    footprint_radius: float
    height: float
    grasp_height: float
    grasp_width: float
    build: Builder
    rgba: tuple[float, float, float, float]
    container: ContainerShape | None = None
    grasp: str = "top"
    family: str = ""
    colour_top: float | None = None

    @property
    def seen_top(self) -> float:
        """Height above its base of the top of what a camera sees in the object's main colour, m."""
        return self.height if self.colour_top is None else self.colour_top

    @property
    def base_kind(self) -> str:
        """What the object is, whatever its colour (``bottle`` for both bottles)."""
        return self.family or self.kind


CUP_SHAPE = ContainerShape(radius=0.042, height=0.085, mass=0.12, n_walls=12)
BOTTLE_SHAPE = ContainerShape(radius=0.027, height=0.15, mass=0.18, n_walls=10, wall=0.004)
BOWL_SHAPE = ContainerShape(radius=0.07, height=0.045, mass=0.2, n_walls=14)
MOP_SHAPE = MopShape()

CUP_RGBA = (0.85, 0.2, 0.2, 1.0)
BOTTLE_RGBA = (0.2, 0.75, 0.3, 0.55)
BOWL_RGBA = (0.95, 0.85, 0.3, 1.0)
BOX_RGBA = (0.55, 0.3, 0.75, 1.0)
SYRUP_RGBA = (0.95, 0.5, 0.1, 1.0)
#: The chain scene's second bottle: teal (OpenCV hue 88), the free hue between the green bottle (62) and the
#: blue mop (107).
TEAL_BOTTLE_RGBA = (0.1, 0.75, 0.7, 0.55)


def _container(shape: ContainerShape, rgba: tuple[float, float, float, float]) -> Builder:
    return lambda parent, name: add_container(parent, name, shape, rgba)


CATALOG: dict[str, ObjectKind] = {
    "cup": ObjectKind(
        kind="cup",
        footprint_radius=CUP_SHAPE.outer_radius,
        height=CUP_SHAPE.total_height,
        grasp_height=0.055,
        grasp_width=2 * CUP_SHAPE.outer_radius,
        build=_container(CUP_SHAPE, CUP_RGBA),
        rgba=CUP_RGBA,
        container=CUP_SHAPE,
        grasp="",
    ),
    "bottle": ObjectKind(
        kind="bottle",
        footprint_radius=BOTTLE_SHAPE.outer_radius,
        height=BOTTLE_SHAPE.total_height,
        grasp_height=0.075,
        grasp_width=2 * BOTTLE_SHAPE.outer_radius,
        build=_container(BOTTLE_SHAPE, BOTTLE_RGBA),
        rgba=BOTTLE_RGBA,
        container=BOTTLE_SHAPE,
        grasp="side",
    ),
    "bowl": ObjectKind(
        kind="bowl",
        footprint_radius=BOWL_SHAPE.outer_radius,
        height=BOWL_SHAPE.total_height,
        grasp_height=0.03,
        grasp_width=2 * BOWL_SHAPE.outer_radius,
        build=_container(BOWL_SHAPE, BOWL_RGBA),
        rgba=BOWL_RGBA,
        container=BOWL_SHAPE,
        grasp="",
    ),
    "box": ObjectKind(
        kind="box",
        footprint_radius=0.045,
        height=0.10,
        grasp_height=0.07,
        grasp_width=0.05,
        build=lambda parent, name: add_box_object(parent, name, (0.025, 0.035, 0.05), 0.15, BOX_RGBA),
        rgba=BOX_RGBA,
    ),
    "syrup": ObjectKind(
        kind="syrup",
        footprint_radius=0.025,
        height=0.11,
        grasp_height=0.07,
        grasp_width=0.046,
        build=lambda parent, name: add_solid_cylinder(
            parent, name, 0.023, 0.11, 0.16, SYRUP_RGBA, cap_rgba=(0.95, 0.95, 0.95, 1.0)
        ),
        rgba=SYRUP_RGBA,
    ),
    "mop": ObjectKind(
        kind="mop",
        footprint_radius=0.07,
        height=2 * MOP_SHAPE.head_half[2] + MOP_SHAPE.handle_length,
        # Close near the top of the handle, leaving it clear of the palm (which starts 45 mm above the pads).
        grasp_height=2 * MOP_SHAPE.head_half[2] + MOP_SHAPE.handle_length + MOP_SHAPE.handle_radius - 0.035,
        grasp_width=2 * MOP_SHAPE.handle_radius,
        build=lambda parent, name: add_mop(parent, name, MOP_SHAPE),
        rgba=(0.15, 0.45, 0.85, 1.0),
        colour_top=2 * MOP_SHAPE.head_half[2],
    ),
}


CATALOG["teal_bottle"] = replace(
    CATALOG["bottle"],
    kind="teal_bottle",
    build=_container(BOTTLE_SHAPE, TEAL_BOTTLE_RGBA),
    rgba=TEAL_BOTTLE_RGBA,
    family="bottle",
)


def get_kind(kind: str) -> ObjectKind:
    """Look up a catalogue entry, with a clear error for an unknown kind."""
    try:
        return CATALOG[kind]
    except KeyError:
        raise ValueError(f"unknown object kind {kind!r}; known: {', '.join(CATALOG)}") from None
