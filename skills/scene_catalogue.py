"""The grounding catalogue of a scene spec (:class:`skills.grounding.Catalogue`): the simulator side's one
writer of what :mod:`skills.grounding` knows without MuJoCo (each instance's colour from the kinds' catalogue
and the spec's markers, what each task argument may name from :mod:`robosubtask_env.chain`)."""

from __future__ import annotations

from robosubtask_env.catalog import get_kind
from robosubtask_env.chain import TASK_ARGS, SceneInstances
from robosubtask_env.scene import DIRT_RGBA, PLACE_RGBA
from robosubtask_env.task import TaskSpec
from skills.grounding.catalogue import Appearance, Catalogue
from skills.instance_candidates import LIQUID_RGB

__all__ = ["catalogue_of"]


def catalogue_of(spec: TaskSpec) -> Catalogue:
    """The catalogue of ``spec`` (a scene naming instances, such as the chain scene).

    Patches are ranked by their placement region's y, highest first (the robot's left, y > 0, is the
    demonstration camera's image left).
    """
    scene = SceneInstances.of(spec)
    out = []
    for role, kind in spec.objects.items():
        entry = get_kind(kind)
        out.append(
            Appearance(role, kind, entry.base_kind, tuple(float(v) for v in entry.rgba[:3]), "standing")
        )
    for marker in scene.coasters:
        rgb = spec.marker_rgba.get(marker, PLACE_RGBA)
        out.append(Appearance(marker, "coaster", "coaster", tuple(float(v) for v in rgb[:3]), "flat"))
    ranked = sorted(scene.patches, key=lambda p: -sum(spec.regions[p].y) if p in spec.regions else 0.0)
    for patch in scene.patches:
        out.append(
            Appearance(
                patch, "dirt", "dirt", tuple(float(v) for v in DIRT_RGBA[:3]), "patch", ranked.index(patch)
            )
        )
    allowed = {f"{t}.{a}": scene.allowed(t, a)[1] for t, args in TASK_ARGS.items() for a in args}
    return Catalogue(
        tuple(out),
        allowed,
        tuple(float(v) for v in LIQUID_RGB),
        tuple(float(v) for v in DIRT_RGBA[:3]),
        {t: tuple(a) for t, a in TASK_ARGS.items()},
    )
