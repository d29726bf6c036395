"""``bench-mjcf``: scene composition with MuJoCo's MjSpec (what the project uses) against dm_control.mjcf.

Prints a table of median milliseconds:

- ``compile_scene`` (MjSpec): each task's whole scene, composed and compiled as the env does;
- the arm's attachment alone, both ways: MjSpec ``attach_gen3`` + compile; mjcf ``from_path`` + ``attach`` +
  XML round trip + compile (mjcf hands MuJoCo an XML string);

then three behaviours of mjcf's ``attach`` that a switch would have to live with (checked, not assumed).
Needs the ``dm`` extra (dm-control).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from robosubtask_io import check_parent_folder, write_json


def register(sub: argparse._SubParsersAction) -> None:
    bench = sub.add_parser(
        "bench-mjcf",
        help="scene composition and compile time, MjSpec against dm_control.mjcf, and mjcf's limits",
    )
    bench.add_argument("--repeats", type=int, default=20, help="timed builds per row (median)")
    bench.add_argument("--json", type=Path, default=None, help="write the results here")
    bench.set_defaults(func=_bench_mjcf)


def _median_ms(build: Callable[[], object], repeats: int) -> float:
    build()  # warm caches (file reads, imports)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        build()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def _mjspec_arm() -> Any:
    import mujoco

    from robosubtask_env import gen3

    scene = mujoco.MjSpec()
    gen3.attach_gen3(scene, prefix="gen3/")
    return scene.compile()


def _mjcf_arm() -> Any:
    import mujoco
    from dm_control import mjcf

    from robosubtask_env import gen3

    root = mjcf.RootElement(model="scene")
    root.attach(mjcf.from_path(str(gen3.GEN3_XML)))
    return mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())


def probe_mjcf() -> dict[str, str]:
    """What mjcf's attach does with the project's needs: plain names, mocap markers, keyframes."""
    import mujoco
    import numpy as np
    from dm_control import mjcf

    from robosubtask_env import gen3
    from robosubtask_env.scene import compose_scene
    from robosubtask_env.tasks import TASKS

    facts: dict[str, str] = {}
    arm = mjcf.from_path(str(gen3.GEN3_XML))
    facts["attached joint name"] = _mjcf_arm().joint(0).name
    arm.model = ""
    root = mjcf.RootElement(model="scene")
    try:
        root.attach(arm)
        mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())
        facts["attach without a name prefix"] = "works"
    except ValueError as err:
        facts["attach without a name prefix"] = f"fails: {str(err).splitlines()[0]}"
    scene_xml = compose_scene(TASKS["pick_place"], with_robot=False).to_xml()
    root = mjcf.RootElement(model="scene")
    root.attach(mjcf.from_xml_string(scene_xml))
    try:
        mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())
        facts["attach a scene part with mocap markers"] = "works"
    except ValueError as err:
        facts["attach a scene part with mocap markers"] = f"fails: {str(err).splitlines()[0]}"
    # The arm attached after the task's free objects: is its `ready` keyframe still the arm's ready posture?
    objects = mjcf.from_xml_string(scene_xml)
    objects.attach(mjcf.from_path(str(gen3.GEN3_XML)))
    model = mujoco.MjModel.from_xml_string(objects.to_xml_string(), objects.get_assets())
    arm_q = model.key(0).qpos[gen3.arm_qpos_indices(model, prefix="kinova_gen3/")]
    ready = gen3.load_gen3_model().key("ready").qpos[:7]
    facts["arm keyframe when attached after free objects"] = (
        "correct" if np.allclose(arm_q, ready) else f"wrong (arm joints get {np.round(arm_q, 2).tolist()})"
    )
    return facts


def _bench_mjcf(args: argparse.Namespace) -> int:
    if args.repeats < 1:
        raise ValueError(f"--repeats must be at least 1, got {args.repeats}")
    if args.json is not None:
        check_parent_folder(args.json, "--json")
    try:
        import dm_control.mjcf  # noqa: F401
    except ImportError:
        raise ValueError("bench-mjcf needs dm-control: pip install 'robosubtask[dm]'") from None
    from robosubtask_env.scene import compile_scene
    from robosubtask_env.tasks import TASKS

    rows = {}
    for name, spec in TASKS.items():
        rows[f"compile_scene {name} (MjSpec)"] = _median_ms(lambda s=spec: compile_scene(s), args.repeats)
    rows["arm attach + compile (MjSpec)"] = _median_ms(_mjspec_arm, args.repeats)
    rows["arm attach + XML round trip + compile (mjcf)"] = _median_ms(_mjcf_arm, args.repeats)
    print(f"{'what':<52} {'median ms':>10}")
    for name, ms in rows.items():
        print(f"{name:<52} {ms:>10.2f}")
    facts = probe_mjcf()
    for name, value in facts.items():
        print(f"{name}: {value}")
    if args.json is not None:
        write_json(args.json, {"repeats": args.repeats, "median_ms": rows, "mjcf_behaviour": facts})
    return 0
