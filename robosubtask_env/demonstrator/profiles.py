"""Named variation profiles (``default``, ``heldout``) and profiles read from JSON files.

``heldout`` re-renders demonstrations outside the training ranges of
:data:`~robosubtask_env.demonstrator.variation.DEFAULT_PROFILE`: the demo camera moved 2-5 cm (training: up to
1.5 cm per axis) and turned 2-4 degrees (training: up to 1.2 degrees per axis), lights dimmer or brighter than
any training scale, 3-6 distractors (training 0-3), the demonstrator x0.7 or x1.4 as fast, skin tones off the
training palette, sleeves with every channel outside the training cube, another table colour and hand sizes
outside the training range.

A profile file is a JSON object whose keys are :class:`VariationProfile` fields (a ``base`` key names the
profile it starts from, default ``default``)::

    {"name": "far_camera", "base": "heldout", "camera_shift_norm": [0.05, 0.08], "distractors": [0, 0]}

Ranges are ``[lo, hi]`` or a list of such intervals; colours are lists of ``[r, g, b]`` in 0..1.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

from robosubtask_env.demonstrator.variation import DEFAULT_PROFILE, VariationProfile

HELDOUT_PROFILE = VariationProfile(
    name="heldout",
    hand_scale=((0.78, 0.86), (1.14, 1.22)),
    # Off the training tones' polyline: paler than its lightest, darker than its darkest, olive, rosy.
    skin_tones=((1.0, 0.9, 0.84), (0.2, 0.13, 0.09), (0.8, 0.7, 0.38), (0.93, 0.62, 0.62)),
    skin_mode="pick",
    sleeve=((0.0, 0.07), (0.85, 1.0)),
    speed_factors=(0.7, 1.4),
    key_light=((0.35, 0.55), (1.35, 1.6)),
    fill_light=((0.3, 0.5), (1.45, 1.7)),
    light_shift=((-0.3, -0.15), (0.15, 0.3)),
    ambient=((0.0, 0.03), (0.3, 0.4)),
    camera_shift_norm=(0.02, 0.05),
    camera_tilt_norm_deg=(2.0, 4.0),
    distractors=(3, 6),
    # The training table is (0.62, 0.52, 0.42): a grey-blue, a pale laminate, a dark walnut, a green.
    table_colours=((0.45, 0.5, 0.58), (0.85, 0.83, 0.78), (0.3, 0.22, 0.17), (0.42, 0.55, 0.4)),
)

PROFILES: dict[str, VariationProfile] = {"default": DEFAULT_PROFILE, "heldout": HELDOUT_PROFILE}

_BANDS = {
    "hand_scale": (1e-3, 10.0),
    "sleeve": (0.0, 1.0),
    "speed": (1e-3, 10.0),
    "pause_prob": (0.0, 1.0),
    "key_light": (0.0, 10.0),
    "fill_light": (0.0, 10.0),
    "light_shift": (-2.0, 2.0),
    "ambient": (0.0, 1.0),
    "camera_shift": (-0.5, 0.5),
    "camera_tilt_deg": (-45.0, 45.0),
}
_NORMS = {"camera_shift_norm": 0.5, "camera_tilt_norm_deg": 45.0}
_COLOURS = ("skin_tones", "table_colours")


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{where}: {value!r} is not a finite number")
    return float(value)


def _interval(value: Any, where: str, low: float, high: float) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ValueError(f"{where}: expected [lo, hi], got {value!r}")
    lo, hi = (_number(v, where) for v in value)
    if not low <= lo <= hi <= high:
        raise ValueError(f"{where}: [lo, hi] = [{lo}, {hi}] must satisfy {low} <= lo <= hi <= {high}")
    return lo, hi


def _field(key: str, value: Any, where: str) -> Any:
    """One profile field from its JSON value, checked."""
    at = f"{where}: {key}"
    if key == "name":
        if not isinstance(value, str) or not value.isidentifier():
            raise ValueError(f"{at}: a profile name is a word of letters, digits and _, got {value!r}")
        return value
    if key in _BANDS:
        low, high = _BANDS[key]
        if not isinstance(value, (list, tuple)) or not value:
            raise ValueError(f"{at}: expected [lo, hi] or a list of [lo, hi], got {value!r}")
        items = value if isinstance(value[0], (list, tuple)) else [value]
        return tuple(_interval(v, at, low, high) for v in items)
    if key in _NORMS:
        return None if value is None else _interval(value, at, 0.0, _NORMS[key])
    if key in _COLOURS:
        if not isinstance(value, list) or (key == "skin_tones" and not value):
            raise ValueError(f"{at}: expected a list of [r, g, b] colours, got {value!r}")
        out = []
        for c in value:
            if not isinstance(c, list) or len(c) != 3:
                raise ValueError(f"{at}: a colour is [r, g, b], got {c!r}")
            out.append(tuple(_interval([v, v], at, 0.0, 1.0)[0] for v in c))
        return tuple(out)
    if key == "skin_mode":
        if value not in ("blend", "pick"):
            raise ValueError(f"{at}: 'blend' or 'pick', got {value!r}")
        return value
    if key == "speed_factors":
        if not isinstance(value, list) or not value:
            raise ValueError(f"{at}: expected a non-empty list of factors, got {value!r}")
        return tuple(_interval([v, v], at, 1e-3, 10.0)[0] for v in value)
    if key == "distractors":
        lo, hi = _interval(value, at, 0, 8)
        if lo != int(lo) or hi != int(hi):
            raise ValueError(f"{at}: whole numbers of distractors, got {value!r}")
        return int(lo), int(hi)
    known = sorted({f.name for f in dataclasses.fields(VariationProfile)} | {"base"})
    raise ValueError(f"{where}: unknown profile key {key!r}; known: {', '.join(known)}")


def profile_from_dict(spec: dict[str, Any], where: str = "profile") -> VariationProfile:
    """A profile from a JSON-style dict: ``base`` (a named profile) overridden by the given fields.

    Raises:
        ValueError: naming the first unknown key or bad value.
    """
    if not isinstance(spec, dict):
        raise ValueError(f"{where}: a profile is a JSON object, got {type(spec).__name__}")
    base_name = spec.get("base", "default")
    if base_name not in PROFILES:
        raise ValueError(f"{where}: unknown base profile {base_name!r}; known: {', '.join(PROFILES)}")
    fields = {k: _field(k, v, where) for k, v in spec.items() if k != "base"}
    return dataclasses.replace(PROFILES[base_name], **fields)


def load_variation_profile(name_or_file: str | Path | VariationProfile) -> VariationProfile:
    """The profile called ``name_or_file`` (``default``, ``heldout``), or the one in that JSON file.

    A file profile without a ``name`` is named after the file's stem.

    Raises:
        ValueError: for an unknown name that is no file, a file that is not JSON, or a bad profile.
    """
    if isinstance(name_or_file, VariationProfile):
        return name_or_file
    key = str(name_or_file)
    if key in PROFILES:
        return PROFILES[key]
    path = Path(key)
    if not path.is_file():
        raise ValueError(f"unknown variation profile {key!r}: not one of {', '.join(PROFILES)} nor a file")
    try:
        spec = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"variation profile {path} is not valid JSON: {exc}") from None
    if isinstance(spec, dict) and "name" not in spec:
        spec = {**spec, "name": path.stem if path.stem.isidentifier() else "custom"}
    return profile_from_dict(spec, str(path))
