"""The skill library: one skill per sub-task name, saved to and loaded from a folder, open to user skills.

On disk a library is a folder with ``library.json`` (format version, and per skill its behaviour key, its
parameters and the file of each DMP) and one JSON file per DMP (written by the DMPs' own ``save``). Every
file is written to a temporary name and renamed. A behaviour is the code of a skill (a :class:`Skill`
subclass); :func:`register_behaviour` makes a user's class loadable, and :meth:`SkillLibrary.add` adds any
skill instance (a new behaviour, or a built-in one under a new name with other DMPs or parameters).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from robosubtask_io import write_text
from skills.dmp import CartesianDMP
from skills.dmp_orientation import OrientationDMP
from skills.primitives import Give, Move, Pick, Place, Pour, Reach, Retract, Skill, Wipe
from skills.primitives.motion import fit_transport_dmp
from skills.primitives.tools import fit_tilt_dmp, fit_wipe_dmp

__all__ = ["BEHAVIOURS", "LIBRARY_FILE", "SkillLibrary", "default_library", "register_behaviour"]

LIBRARY_FILE = "library.json"
FORMAT_VERSION = 1
#: Behaviour key -> skill class.
BEHAVIOURS: dict[str, type[Skill]] = {
    cls.behaviour: cls for cls in (Reach, Pick, Move, Pour, Place, Give, Wipe, Retract)
}
_DMP_TYPES = {cls.kind: cls for cls in (CartesianDMP, OrientationDMP)}


def register_behaviour(cls: type[Skill]) -> type[Skill]:
    """Make a :class:`Skill` subclass loadable by its ``behaviour`` key (usable as a class decorator)."""
    if not (isinstance(cls, type) and issubclass(cls, Skill)) or not cls.behaviour:
        raise ValueError("a behaviour must be a Skill subclass with a non-empty 'behaviour' key")
    existing = BEHAVIOURS.get(cls.behaviour)
    if existing is not None and existing is not cls:
        raise ValueError(f"behaviour {cls.behaviour!r} is already registered by {existing.__name__}")
    BEHAVIOURS[cls.behaviour] = cls
    return cls


class SkillLibrary:
    """Skills by name."""

    def __init__(self, skills: dict[str, Skill] | None = None) -> None:
        self._skills: dict[str, Skill] = {}
        for skill in (skills or {}).values():
            self.add(skill)

    def __contains__(self, name: object) -> bool:
        return name in self._skills

    def __len__(self) -> int:
        return len(self._skills)

    @property
    def names(self) -> list[str]:
        return list(self._skills)

    def get(self, name: str) -> Skill:
        """The skill called ``name``; ``KeyError`` naming the known skills otherwise."""
        try:
            return self._skills[name]
        except KeyError:
            raise KeyError(f"no skill {name!r} in the library; known: {', '.join(self._skills)}") from None

    def add(self, skill: Skill, replace: bool = False) -> None:
        """Add ``skill`` under its name; an existing name needs ``replace=True``."""
        if not isinstance(skill, Skill):
            raise ValueError(f"expected a Skill, got {type(skill).__name__}")
        if skill.name in self._skills and not replace:
            raise ValueError(f"the library already has a skill {skill.name!r} (pass replace=True)")
        self._skills[skill.name] = skill

    # ------------------------------------------------------------------ persistence
    def save(self, folder: str | os.PathLike[str]) -> Path:
        """Write the library into ``folder`` (created if missing); returns the index file's path."""
        root = Path(folder)
        root.mkdir(parents=True, exist_ok=True)
        index: dict[str, Any] = {"version": FORMAT_VERSION, "skills": {}}
        for name, skill in self._skills.items():
            if not skill.behaviour or BEHAVIOURS.get(skill.behaviour) is not type(skill):
                raise ValueError(
                    f"skill {name!r}: register its class with register_behaviour() before saving"
                )
            files = {}
            for key, dmp in skill.dmps.items():
                filename = f"{name}.{key}.json"
                dmp.save(root / filename)
                files[key] = filename
            index["skills"][name] = {"behaviour": skill.behaviour, "params": skill.params, "dmps": files}
        target = root / LIBRARY_FILE
        write_text(target, json.dumps(index, indent=1))
        return target

    @classmethod
    def load(cls, folder: str | os.PathLike[str]) -> SkillLibrary:
        """Read a library written by :meth:`save`; clear errors for a missing file or a bad entry."""
        root = Path(folder)
        index_path = root / LIBRARY_FILE
        if not index_path.is_file():
            raise FileNotFoundError(f"no skill library at {root} ({LIBRARY_FILE} not found)")
        try:
            index = json.loads(index_path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise ValueError(f"{index_path} is not valid JSON: {exc}") from exc
        if not isinstance(index, dict) or index.get("version") != FORMAT_VERSION:
            raise ValueError(f"{index_path}: unsupported library format (version {index.get('version')!r})")
        library = cls()
        for name, entry in index.get("skills", {}).items():
            behaviour = entry.get("behaviour")
            if behaviour not in BEHAVIOURS:
                raise ValueError(f"{index_path}: skill {name!r} has unknown behaviour {behaviour!r}")
            dmps = {}
            for key, filename in entry.get("dmps", {}).items():
                path = root / filename
                if not path.is_file():
                    raise FileNotFoundError(f"skill {name!r}: DMP file not found: {path}")
                kind = json.loads(path.read_text(encoding="utf-8")).get("type")
                if kind not in _DMP_TYPES:
                    raise ValueError(f"skill {name!r}: {path} holds an unknown DMP type {kind!r}")
                dmps[key] = _DMP_TYPES[kind].load(path)
            library.add(BEHAVIOURS[behaviour](dmps=dmps, params=entry.get("params"), name=name))
        return library


def default_library() -> SkillLibrary:
    """The eight built-in skills with DMPs learnt from the programmed demonstrations."""
    straight = fit_transport_dmp(lift=0.0)
    arc = fit_transport_dmp(lift=0.06)
    return SkillLibrary(
        {
            "reach": Reach(dmps={"transport": straight}),
            "pick": Pick(dmps={"transport": straight}),
            "move": Move(dmps={"transport": arc}),
            "pour": Pour(dmps={"tilt": fit_tilt_dmp()}),
            "place": Place(dmps={"transport": straight}),
            "give": Give(dmps={"transport": straight}),
            "wipe": Wipe(dmps={"transport": straight, "sweep": fit_wipe_dmp()}),
            "retract": Retract(dmps={"transport": straight}),
        }
    )
