"""Geometric building blocks of the tabletop world, added to a :class:`mujoco.MjSpec` in code.

Every part is made of primitive geoms (boxes, cylinders, capsules, spheres): they collide exactly and render
fast on software OpenGL. Hollow containers are rings of wall boxes on a floor disc, so liquid particles can go
in and come out. Free objects get physical masses and let MuJoCo compute their inertia from the geoms.

Collision bits (``contype``/``conaffinity``): bit 0 is the ordinary world. Particles use bit 1 as their type and
bit 0 as their affinity, so they collide with everything solid; whether they also collide with each other is
chosen per scene (:func:`add_particles`).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

WORLD_BIT = 1
PARTICLE_BIT = 2


@dataclass(frozen=True)
class ContainerShape:
    """An open-topped cylinder approximated by ``n_walls`` boxes.

    Attributes:
        radius: inner radius of the wall ring (m).
        height: wall height above the floor top (m).
        wall: wall thickness (m).
        floor: floor thickness (m).
        n_walls: number of wall boxes in the ring.
        mass: total mass (kg), spread over the geoms by volume.
    """

    radius: float
    height: float
    wall: float = 0.004
    floor: float = 0.006
    n_walls: int = 12
    mass: float = 0.15

    @property
    def outer_radius(self) -> float:
        return self.radius + self.wall

    @property
    def total_height(self) -> float:
        return self.floor + self.height


def _free_body(parent: mujoco.MjsBody, name: str, pos: tuple[float, float, float]) -> mujoco.MjsBody:
    body = parent.add_body(name=name, pos=list(pos))
    body.add_freejoint(name=f"{name}_free")
    return body


def _set_mass_by_volume(geoms: list[mujoco.MjsGeom], volumes: list[float], mass: float) -> None:
    total = float(sum(volumes))
    for geom, vol in zip(geoms, volumes):
        geom.mass = mass * vol / total


def add_container(
    parent: mujoco.MjsBody,
    name: str,
    shape: ContainerShape,
    rgba: tuple[float, float, float, float],
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0),
    friction: float = 1.0,
) -> mujoco.MjsBody:
    """Add a free, hollow, open-topped container whose body origin is the centre of its floor's underside."""
    body = _free_body(parent, name, pos)
    geoms: list[mujoco.MjsGeom] = []
    volumes: list[float] = []
    floor = body.add_geom(
        name=f"{name}_floor",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[shape.outer_radius, shape.floor / 2, 0],
        pos=[0, 0, shape.floor / 2],
        rgba=list(rgba),
        friction=[friction, 0.005, 0.0001],
        condim=4,
    )
    geoms.append(floor)
    volumes.append(np.pi * shape.outer_radius**2 * shape.floor)
    # Wall boxes tangent to the ring, slightly overlapping so particles cannot slip between them.
    mid_r = shape.radius + shape.wall / 2
    half_len = mid_r * np.tan(np.pi / shape.n_walls) * 1.08
    for i in range(shape.n_walls):
        ang = 2 * np.pi * i / shape.n_walls
        quat = [np.cos(ang / 2), 0, 0, np.sin(ang / 2)]
        wall = body.add_geom(
            name=f"{name}_wall{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[shape.wall / 2, half_len, shape.height / 2],
            pos=[mid_r * np.cos(ang), mid_r * np.sin(ang), shape.floor + shape.height / 2],
            quat=quat,
            rgba=list(rgba),
            friction=[friction, 0.005, 0.0001],
            condim=4,
        )
        geoms.append(wall)
        volumes.append(shape.wall * 2 * half_len * shape.height)
    _set_mass_by_volume(geoms, volumes, shape.mass)
    body.add_site(name=f"{name}_top", pos=[0, 0, shape.total_height], size=[0.005, 0, 0], group=4)
    return body


def add_solid_cylinder(
    parent: mujoco.MjsBody,
    name: str,
    radius: float,
    height: float,
    mass: float,
    rgba: tuple[float, float, float, float],
    cap_rgba: tuple[float, float, float, float] | None = None,
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> mujoco.MjsBody:
    """A free closed cylinder standing on its base (body origin at the base centre), e.g. a syrup bottle."""
    body = _free_body(parent, name, pos)
    geom = body.add_geom(
        name=f"{name}_body",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[radius, height / 2, 0],
        pos=[0, 0, height / 2],
        rgba=list(rgba),
        friction=[1.0, 0.005, 0.0001],
        condim=4,
        mass=mass,
    )
    if cap_rgba is not None:  # a thin visual cap, no collision
        body.add_geom(
            name=f"{name}_cap",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[radius * 0.6, 0.006, 0],
            pos=[0, 0, height + 0.006],
            rgba=list(cap_rgba),
            contype=0,
            conaffinity=0,
            mass=0.0,
            density=0.0,
        )
    del geom
    return body


def add_box_object(
    parent: mujoco.MjsBody,
    name: str,
    half_size: tuple[float, float, float],
    mass: float,
    rgba: tuple[float, float, float, float],
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> mujoco.MjsBody:
    """A free solid box resting on its bottom face (body origin at the bottom centre)."""
    body = _free_body(parent, name, pos)
    body.add_geom(
        name=f"{name}_geom",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(half_size),
        pos=[0, 0, half_size[2]],
        rgba=list(rgba),
        friction=[1.0, 0.005, 0.0001],
        condim=4,
        mass=mass,
    )
    return body


@dataclass(frozen=True)
class MopShape:
    """A hand mop: a vertical handle on a flat scrubbing head (body origin at the head's underside)."""

    head_half: tuple[float, float, float] = (0.06, 0.035, 0.012)
    handle_radius: float = 0.012
    handle_length: float = 0.16
    mass_head: float = 0.06
    mass_handle: float = 0.04


def add_mop(
    parent: mujoco.MjsBody,
    name: str,
    shape: MopShape = MopShape(),
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> mujoco.MjsBody:
    """Add a free mop standing on its head; the head geom is named ``{name}_head``."""
    body = _free_body(parent, name, pos)
    hx, hy, hz = shape.head_half
    body.add_geom(
        name=f"{name}_head",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx, hy, hz],
        pos=[0, 0, hz],
        rgba=[0.15, 0.45, 0.85, 1],
        friction=[0.3, 0.005, 0.0001],
        condim=3,
        priority=1,  # the head's low friction (a mop glides on the table) wins over the table's
        mass=shape.mass_head,
    )
    body.add_geom(
        name=f"{name}_handle",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        size=[shape.handle_radius, shape.handle_length / 2, 0],
        pos=[0, 0, 2 * hz + shape.handle_length / 2],
        rgba=[0.85, 0.85, 0.8, 1],
        friction=[1.2, 0.005, 0.0001],
        condim=4,
        mass=shape.mass_handle,
    )
    return body


def add_particles(
    parent: mujoco.MjsBody,
    prefix: str,
    count: int,
    radius: float,
    mass: float,
    rgba: tuple[float, float, float, float] = (0.2, 0.5, 0.95, 1.0),
    self_collide: bool = True,
    damping: float = 0.004,
) -> list[mujoco.MjsBody]:
    """Add ``count`` free spheres standing for liquid; the task places them inside a container at reset."""
    bodies = []
    affinity = WORLD_BIT | (PARTICLE_BIT if self_collide else 0)
    for i in range(count):
        parked = (0.0, 0.0, -1.0 - 0.05 * i)  # below the table until the task places it
        body = parent.add_body(name=f"{prefix}{i}", pos=list(parked))
        # Three slide joints, not a free joint: a frictionless sphere's contacts all push through its centre,
        # so its rotation is never excited and three of a free joint's six dofs would only cost solver time.
        # Each joint's ``ref`` is the parked coordinate (the body's own position), so the particle's three qpos
        # values are its world position (:func:`robosubtask_env.placement.set_particle_position`).
        # Viscous drag on the joints stands in for the liquid's internal friction: frictionless spheres would
        # otherwise never come to rest (and never fall asleep).
        for axis_name, axis, ref in zip("xyz", np.eye(3), parked):
            body.add_joint(
                name=f"{prefix}{i}_{axis_name}",
                type=mujoco.mjtJoint.mjJNT_SLIDE,
                axis=axis.tolist(),
                ref=ref,
                damping=damping,
            )
        body.add_geom(
            name=f"{prefix}{i}_geom",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[radius, 0, 0],
            rgba=list(rgba),
            mass=mass,
            contype=PARTICLE_BIT,
            conaffinity=affinity,
            condim=1,
            priority=1,  # the particle's frictionless contact wins over the container's friction
            solref=[0.01, 1.0],
        )
        bodies.append(body)
    return bodies


def add_table(
    world: mujoco.MjsBody, half_size: tuple[float, float], centre: tuple[float, float], height: float
) -> None:
    """A static table whose top surface is the plane z = 0, plus a floor at z = -height."""
    hx, hy = half_size
    world.add_geom(
        name="table_top",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx, hy, 0.02],
        pos=[centre[0], centre[1], -0.02],
        rgba=[0.62, 0.52, 0.42, 1],
        friction=[0.8, 0.005, 0.0001],
        condim=3,
    )
    for sx in (-1, 1):
        for sy in (-1, 1):
            world.add_geom(
                name=f"table_leg_{'n' if sx < 0 else 'p'}{'n' if sy < 0 else 'p'}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[0.025, 0.025, (height - 0.04) / 2],
                pos=[centre[0] + sx * (hx - 0.05), centre[1] + sy * (hy - 0.05), -0.04 - (height - 0.04) / 2],
                rgba=[0.45, 0.37, 0.3, 1],
                contype=0,
                conaffinity=0,
            )
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[3, 3, 0.1],
        pos=[0, 0, -height],
        rgba=[0.35, 0.36, 0.38, 1],
    )


def add_flat_marker(
    world: mujoco.MjsBody,
    name: str,
    radius: float,
    rgba: tuple[float, float, float, float],
) -> mujoco.MjsBody:
    """A thin disc on the table top with no collision (a target region or a dirt spot).

    It is a mocap body, so its position is part of the simulation state (``data.mocap_pos``) and a task moves it
    at reset without touching the model.
    """
    body = world.add_body(name=name, mocap=True, pos=[0, 0, 0])
    body.add_geom(
        name=f"{name}_disc",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[radius, 0.0008, 0],
        pos=[0, 0, 0.0008],
        rgba=list(rgba),
        contype=0,
        conaffinity=0,
        group=1,
    )
    return body
