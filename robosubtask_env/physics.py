"""Physics health: detect a simulation that has blown up, so the env can truncate instead of crashing."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

#: MuJoCo warnings that mean the state can no longer be trusted.
FATAL_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
)
#: Any joint speed above this (rad/s or m/s) is treated as a blow-up.
MAX_SPEED = 100.0


@dataclass(frozen=True)
class PhysicsHealth:
    ok: bool
    message: str
    ncon: int
    max_speed: float

    def as_dict(self) -> dict[str, object]:
        return {"ok": self.ok, "message": self.message, "ncon": self.ncon, "max_speed": self.max_speed}


def check_health(model: mujoco.MjModel, data: mujoco.MjData) -> PhysicsHealth:
    """Inspect ``data`` for NaN/inf, MuJoCo's instability warnings and runaway speeds."""
    finite = bool(np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel)))
    speed = float(np.max(np.abs(data.qvel))) if finite and model.nv else float("inf")
    problems = []
    if not finite:
        problems.append("non-finite qpos/qvel")
    for warning in FATAL_WARNINGS:
        if data.warning[warning].number > 0:
            problems.append(f"MuJoCo warning {warning.name} (x{data.warning[warning].number})")
    if finite and speed > MAX_SPEED:
        problems.append(f"joint speed {speed:.1f} exceeds {MAX_SPEED}")
    return PhysicsHealth(ok=not problems, message="; ".join(problems), ncon=int(data.ncon), max_speed=speed)
