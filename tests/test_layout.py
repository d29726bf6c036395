"""Seeded layouts: deterministic, non-overlapping, inside the table regions, and reachable by the Gen3 (IK)."""

from __future__ import annotations

import numpy as np
import pytest

from robosubtask_env import gen3
from robosubtask_env.catalog import get_kind
from robosubtask_env.ik import ArmIK
from robosubtask_env.scripted import side, top_down
from robosubtask_env.task import sample_layout
from robosubtask_env.tasks import TASKS


@pytest.mark.parametrize("name", list(TASKS))
def test_layouts_are_seeded_and_never_overlap(name: str) -> None:
    spec = TASKS[name]
    a = sample_layout(spec, np.random.default_rng(5))
    b = sample_layout(spec, np.random.default_rng(5))
    assert a == b
    assert sample_layout(spec, np.random.default_rng(6)) != a
    for seed in range(200):
        layout = sample_layout(spec, np.random.default_rng(seed))
        roles = list(layout.poses)
        for i, r1 in enumerate(roles):
            x, y, yaw = layout.poses[r1]
            region = spec.regions[r1]
            assert region.x[0] <= x <= region.x[1] and region.y[0] <= y <= region.y[1]
            for r2 in roles[i + 1 :]:
                x2, y2, _ = layout.poses[r2]
                gap = np.hypot(x - x2, y - y2) - spec.footprint(r1) - spec.footprint(r2)
                assert gap >= spec.clearance - 1e-9, (seed, r1, r2, gap)


def solve(ik: ArmIK, pos: np.ndarray, quat: np.ndarray, steps: int = 80) -> float:
    ik.reset(gen3.load_gen3_model().key("ready").qpos[:7])
    for _ in range(steps):
        ik.solve(pos, quat)
    reached, _ = ik.pinch_pose()
    return float(np.linalg.norm(reached - pos))


@pytest.mark.parametrize("name", ["pick_place", "pick_pour", "pick_give"])
def test_every_grasp_pose_is_reachable(name: str) -> None:
    spec = TASKS[name]
    ik = ArmIK(dt=0.05)
    rng = np.random.default_rng(0)
    for _ in range(12):
        layout = sample_layout(spec, rng)
        for role, (x, y, yaw) in layout.poses.items():
            if role not in spec.objects or get_kind(spec.objects[role]).grasp == "":
                continue
            kind = get_kind(spec.objects[role])
            pos = np.array([x, y, kind.grasp_height])
            quat = side(0.0) if kind.grasp == "side" else top_down(yaw)
            assert solve(ik, pos, quat) < 0.003, (name, role, pos)
        if layout.hand is not None:
            assert solve(ik, np.asarray(layout.hand), top_down(0.0)) < 0.003


def test_dirt_patch_is_reachable_for_wiping() -> None:
    ik = ArmIK(dt=0.05)
    rng = np.random.default_rng(1)
    height = get_kind("mop").grasp_height
    for _ in range(12):
        x, y, _ = sample_layout(TASKS["cleaning"], rng).poses["dirt"]
        for dx, dy in [(-0.1, -0.12), (0.1, 0.12), (-0.1, 0.12), (0.1, -0.12)]:
            assert solve(ik, np.array([x + dx, y + dy, height]), top_down(0.0)) < 0.003
