"""The skill libraries of one process, loaded once per folder (the rollout workers run many episodes each)."""

from __future__ import annotations

from typing import Any

#: Skill libraries by folder (None = the built-in one).
_LIBRARIES: dict[str | None, Any] = {}


def cached_library(folder: str | None) -> Any:
    """The :class:`~skills.library.SkillLibrary` in ``folder`` (``None``: the built-in one), loaded on first use.

    Raises:
        ValueError, FileNotFoundError: a folder that holds no valid library.
    """
    from skills.library import SkillLibrary, default_library

    if folder not in _LIBRARIES:
        _LIBRARIES[folder] = SkillLibrary.load(folder) if folder else default_library()
    return _LIBRARIES[folder]
