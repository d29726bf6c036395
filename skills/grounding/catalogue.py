"""What grounding knows of a scene without its simulator: each instance's colour and what it can be in a task.

A :class:`Catalogue` is plain data (JSON), so grounding runs on a user's video without MuJoCo. The chain scene's
(:data:`CHAIN_SCENE_FILE`) is written from the scene spec and the kinds' catalogue by
:func:`skills.scene_catalogue.catalogue_of` (a test keeps the file equal to it).

Each instance has an RGB colour and a ``form``: ``standing`` (an object or a container), ``flat`` (a coaster)
or ``patch`` (a dirt patch: dark spots of the dirt colour; two patches look alike, so a patch has a ``side``,
its rank from the image's left among the patches: the demonstration camera stands on the robot's side of the
table looking the way the robot does, so the robot's left is the image's left).
"""

from __future__ import annotations

import colorsys
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["CHAIN_SCENE_FILE", "Appearance", "Catalogue", "default_catalogue", "hsv_of"]

CHAIN_SCENE_FILE = Path(__file__).with_name("chain_scene.json")
FORMS = ("standing", "flat", "patch")


def hsv_of(rgb: tuple[float, ...] | list[float]) -> tuple[float, float, float]:
    """OpenCV hue (0-180), saturation and value (0-255) of an RGB colour in [0, 1]."""
    h, s, v = colorsys.rgb_to_hsv(*rgb[:3])
    return 180.0 * h, 255.0 * s, 255.0 * v


@dataclass(frozen=True)
class Appearance:
    """One instance: its catalogue ``kind``, ``family`` (colour variants share one: ``bottle``), RGB colour,
    ``form`` (see the module docstring) and, for a patch, ``side`` (0: leftmost in the image)."""

    name: str
    kind: str
    family: str
    rgb: tuple[float, float, float]
    form: str
    side: int | None = None

    @property
    def hsv(self) -> tuple[float, float, float]:
        return hsv_of(self.rgb)


@dataclass(frozen=True)
class Catalogue:
    """A scene's instances (:class:`Appearance`), which of them each task argument may name (``allowed``:
    ``"task.arg"`` -> instances), the liquid's and the dirt's colours."""

    instances: tuple[Appearance, ...]
    allowed: dict[str, tuple[str, ...]]
    liquid_rgb: tuple[float, float, float]
    dirt_rgb: tuple[float, float, float]
    #: Arguments per task, in order.
    task_args: dict[str, tuple[str, ...]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        names = [a.name for a in self.instances]
        if len(set(names)) != len(names):
            raise ValueError(f"catalogue names an instance twice: {names}")
        for a in self.instances:
            if a.form not in FORMS:
                raise ValueError(f"instance {a.name}: form {a.form!r} is none of {FORMS}")
        for key, options in self.allowed.items():
            unknown = [o for o in options if o not in names]
            if unknown:
                raise ValueError(f"catalogue: {key} allows unknown instance(s) {unknown}")

    def of(self, name: str) -> Appearance:
        for a in self.instances:
            if a.name == name:
                return a
        raise KeyError(f"unknown instance {name!r}; the catalogue has {', '.join(self.names)}")

    @property
    def names(self) -> list[str]:
        return [a.name for a in self.instances]

    def options(self, task: str, arg: str) -> tuple[str, ...]:
        key = f"{task}.{arg}"
        if key not in self.allowed:
            raise ValueError(
                f"the catalogue has no argument {arg!r} of task {task!r}; known: {sorted(self.allowed)}"
            )
        return self.allowed[key]

    def args_of(self, task: str) -> tuple[str, ...]:
        if task not in self.task_args:
            raise ValueError(f"unknown task {task!r}; the catalogue knows {', '.join(self.task_args)}")
        return self.task_args[task]

    def to_dict(self) -> dict[str, Any]:
        return {
            "instances": [asdict(a) for a in self.instances],
            "allowed": {k: list(v) for k, v in self.allowed.items()},
            "liquid_rgb": list(self.liquid_rgb),
            "dirt_rgb": list(self.dirt_rgb),
            "task_args": {k: list(v) for k, v in self.task_args.items()},
        }

    @staticmethod
    def from_dict(data: dict[str, Any]) -> Catalogue:
        try:
            return Catalogue(
                instances=tuple(
                    Appearance(**{**a, "rgb": tuple(float(v) for v in a["rgb"])}) for a in data["instances"]
                ),
                allowed={k: tuple(v) for k, v in data["allowed"].items()},
                liquid_rgb=tuple(float(v) for v in data["liquid_rgb"]),  # type: ignore[arg-type]
                dirt_rgb=tuple(float(v) for v in data["dirt_rgb"]),  # type: ignore[arg-type]
                task_args={k: tuple(v) for k, v in data.get("task_args", {}).items()},
            )
        except (KeyError, TypeError) as exc:
            raise ValueError(f"not a grounding catalogue: {exc}") from None


def default_catalogue() -> Catalogue:
    """The chain scene's catalogue (:data:`CHAIN_SCENE_FILE`)."""
    return Catalogue.from_dict(json.loads(CHAIN_SCENE_FILE.read_text()))
