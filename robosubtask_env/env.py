"""The generic task env: one class, parameterised by a :class:`~robosubtask_env.task.TaskSpec`.

Control runs at ``control_hz`` (20 Hz by default) over MuJoCo steps of 2 ms. Each control step decodes the
action into a pinch-site target (see :mod:`robosubtask_env.actions`), runs one mink IK step on the arm model
(joint position and speed limits included), and feeds the resulting joint targets to the position actuators,
interpolated over the step so the commanded joint speeds stay within the Gen3's limits. Grasps hold by friction:
no robot weld anywhere. ``info`` carries ``success``, every predicate of the task and ``physics`` health.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from robosubtask_env import gen3
from robosubtask_env.actions import ACTION_MODES, action_space, decode, validate_and_clip
from robosubtask_env.cameras import CameraRig
from robosubtask_env.dirt import DirtTracker
from robosubtask_env.env_state import env_state, restore_env
from robosubtask_env.human import WITHDRAW_DIRECTION, WITHDRAW_DISTANCE, HumanReceiver
from robosubtask_env.joint_reference import JointReference, base_from_world, world_from_base
from robosubtask_env.observations import OBS_MODES, build_observation, observation_space
from robosubtask_env.physics import PhysicsHealth, check_health
from robosubtask_env.placement import apply_layout, place_in_gripper
from robosubtask_env.rewards import check_reward_type, make_tracker
from robosubtask_env.scene import SceneIndex, compile_scene
from robosubtask_env.scene_variation import (
    CLUTTER_SLOTS,
    ClutterSlots,
    SceneVariation,
    sample_scene_variation,
)
from robosubtask_env.task import TaskSpec, sample_layout
from robosubtask_env.tasks import get_task

#: Physics sub-steps are grouped in this many chunks per control step; the joint targets are interpolated
#: between chunks.
CTRL_CHUNKS = 5
#: Simulated seconds of settling at reset (objects come to rest, particles settle, a held tool is gripped).
SETTLE_TIME = 0.3
GRIP_TIME = 0.6


class RoboSubtaskEnv(gym.Env):
    """Gen3 tabletop task env.

    Args:
        task: a task name (``pick_place``, ``pick_pour``, ``pick_give``, ``cleaning``) or a :class:`TaskSpec`.
        action_mode: ``ee_delta`` (default), ``ee_abs`` or ``joint`` (see :mod:`robosubtask_env.actions`).
        obs_mode: ``state`` (default), ``rgb`` or ``rgbd`` (adds camera images, see
            :mod:`robosubtask_env.observations`).
        render_mode: ``None``, ``rgb_array`` or ``depth_array``.
        control_hz: control rate (Hz); the physics step is 2 ms.
        cameras: cameras rendered into observations.
        camera_size: (width, height) of observation images.
        render_camera, render_size: camera and (width, height) used by :meth:`render` (default: the fixed
            ``overview`` camera, which frames the whole arm and table; ``demo`` is the demonstrations' view).
        variation: draw a visual variation at every reset (lighting, table colour, 0-3 visual-only clutter
            objects; see :mod:`robosubtask_env.scene_variation`), for testing perception. A reset's
            ``options={"variation": bool}`` overrides it for that episode. The layout and the physics are the
            same with and without it.
        task_options: default reset options of a scene whose episodes differ (the chain scene:
            ``{"chain_length": 2}``); a reset's ``options`` override them.
        reward_type: ``sparse`` (default: 1.0 on the step of success), ``staged`` (each sub-task pays once, in
            order, 1 in all) or ``dense`` (staged plus shaping); see :mod:`robosubtask_env.rewards`. Then
            ``info["stages_done"]`` counts the stages paid so far.

    ``spec_task`` is the running episode's spec: the task's own, or, for a scene with a ``start_episode`` hook
    (the chain scene), the spec that hook made at the last reset (the chain's sequence, bindings and judge);
    ``scene_spec`` is the one the scene was built from.
    """

    metadata = {"render_modes": ["rgb_array", "depth_array"], "render_fps": 20}

    def __init__(
        self,
        task: str | TaskSpec = "pick_place",
        action_mode: str = "ee_delta",
        obs_mode: str = "state",
        render_mode: str | None = None,
        control_hz: float = 20.0,
        cameras: tuple[str, ...] = ("wrist",),
        camera_size: tuple[int, int] = (128, 128),
        render_camera: str = "overview",
        render_size: tuple[int, int] = (480, 360),
        variation: bool = False,
        task_options: dict[str, Any] | None = None,
        reward_type: str = "sparse",
    ) -> None:
        self._init_kwargs = dict(
            task=task,
            action_mode=action_mode,
            obs_mode=obs_mode,
            render_mode=render_mode,
            control_hz=control_hz,
            cameras=cameras,
            camera_size=camera_size,
            render_camera=render_camera,
            render_size=render_size,
            variation=variation,
            task_options=task_options,
            reward_type=reward_type,
        )
        self.spec_task = get_task(task) if isinstance(task, str) else task
        self.scene_spec = self.spec_task
        self.task_options = dict(task_options or {})
        self.reward_type = reward_type
        #: The staged/dense reward's progress (``None`` for ``sparse``, whose reward is the success flag). A scene
        #: whose episodes differ (the chain scene) gets it at reset, from the episode's spec.
        check_reward_type(reward_type)
        self._reward = None
        if self.spec_task.start_episode is None:
            self._reward = make_tracker(self.spec_task.rewards, reward_type, self.spec_task.name)
        if action_mode not in ACTION_MODES:
            raise ValueError(f"unknown action_mode {action_mode!r}; expected one of {ACTION_MODES}")
        if obs_mode not in OBS_MODES:
            raise ValueError(f"unknown obs_mode {obs_mode!r}; expected one of {OBS_MODES}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"unknown render_mode {render_mode!r}; expected one of {self.metadata['render_modes']}"
            )
        self.action_mode = action_mode
        self.obs_mode = obs_mode
        self.render_mode = render_mode
        self.cameras = tuple(cameras)
        self.camera_size = tuple(camera_size)
        self.render_camera = render_camera
        self.render_size = tuple(render_size)

        self.variation = bool(variation)
        self.model = compile_scene(self.spec_task, clutter_slots=CLUTTER_SLOTS)
        self.data = mujoco.MjData(self.model)
        self.index = SceneIndex.build(self.model, self.spec_task)
        self._clutter = ClutterSlots(self.model, self.index.table_geom)
        self.scene_variation: SceneVariation | None = None
        for cam in (*self.cameras, render_camera):
            if mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, cam) < 0:
                raise ValueError(f"unknown camera {cam!r}")
        steps = 1.0 / (control_hz * self.model.opt.timestep)
        if steps < CTRL_CHUNKS or abs(steps - round(steps)) > 1e-6 or round(steps) % CTRL_CHUNKS:
            raise ValueError(
                f"control_hz={control_hz} must give a whole multiple of {CTRL_CHUNKS} physics steps of "
                f"{self.model.opt.timestep} s"
            )
        self.n_substeps = int(round(steps))
        self.control_dt = self.n_substeps * self.model.opt.timestep
        self.metadata = {**self.metadata, "render_fps": int(round(control_hz))}
        self.reference = JointReference(self.control_dt)
        self._eq_data0 = self.model.eq_data.copy()
        self._ready_ctrl = self.model.key("ready").ctrl.copy()
        self._receiver = self._make_receiver()
        self._dirt = self._make_dirt_tracker()
        self._dirt_discs = np.array(
            [
                self.model.geom(f"{p.prefix}{i}_disc").id
                for p in self.spec_task.dirt_sets()
                for i in range(p.count)
            ],
            dtype=int,
        )
        self._rig = CameraRig(self.model) if obs_mode != "state" or render_mode is not None else None

        self.action_space = action_space(action_mode, gen3.POSITION_LIMITS)
        self.observation_space = observation_space(self.spec_task, obs_mode, self.cameras, self.camera_size)
        self._target_pos = np.zeros(3)
        self._target_quat = np.array([1.0, 0, 0, 0])
        self._gripper_cmd = 0.0
        self._hand_start = np.zeros(3)
        self._layout = None

    # ----------------------------------------------------------------------------------------- helpers
    def _make_receiver(self) -> HumanReceiver | None:
        if self.spec_task.hand_region is None:
            return None
        direction = np.array(WITHDRAW_DIRECTION)
        welds = self.index.hand_welds
        return HumanReceiver(
            hand_mocap=self.index.hand_mocap,
            grasp_site=self.index.hand_grasp_site,
            object_bodies=tuple(self.index.bodies[role] for role in welds),
            weld_eqs=tuple(welds.values()),
            withdraw_dir=direction / np.linalg.norm(direction),
            withdraw_distance=(
                WITHDRAW_DISTANCE if self.spec_task.hand_withdraw is None else self.spec_task.hand_withdraw
            ),
        )

    def _make_dirt_tracker(self) -> DirtTracker | None:
        if not self.spec_task.dirt_total:
            return None
        head = self.model.geom(f"{self.spec_task.start_holding or 'mop'}_head").id
        return DirtTracker(head_geom=head, table_geom=self.index.table_geom, dirt_mocap=self.index.dirt_mocap)

    def _base_pose(self) -> tuple[np.ndarray, np.ndarray]:
        body = self.index.base_body
        return self.data.xpos[body].copy(), self.data.xmat[body].reshape(3, 3).copy()

    def _ee_world(self) -> tuple[np.ndarray, np.ndarray]:
        site = self.index.pinch_site
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, self.data.site_xmat[site])
        return self.data.site_xpos[site].copy(), quat

    def _run_physics(self, q_from: np.ndarray, q_to: np.ndarray, gripper: float, n_steps: int) -> None:
        """Advance ``n_steps`` physics steps, ramping the arm's joint targets from ``q_from`` to ``q_to``."""
        chunk = n_steps // CTRL_CHUNKS
        acts = self.index.arm_actuators
        self.data.ctrl[self.index.gripper_actuator] = gripper
        for k in range(1, CTRL_CHUNKS + 1):
            self.data.ctrl[acts] = q_from + (q_to - q_from) * (k / CTRL_CHUNKS)
            mujoco.mj_step(self.model, self.data, chunk)
            if self._dirt is not None:
                self._dirt.update(self.model, self.data)

    def _settle(self, seconds: float, hold_role: str | None = None) -> None:
        n = int(round(seconds / self.model.opt.timestep))
        if hold_role is None:
            mujoco.mj_step(self.model, self.data, n)
            return
        adr = self.index.free_qpos[hold_role]
        dof = self.model.jnt_dofadr[self.model.body_jntadr[self.index.bodies[hold_role]]]
        pose = self.data.qpos[adr : adr + 7].copy()
        for _ in range(n):  # keep the tool in place while the fingers close on it
            self.data.qpos[adr : adr + 7] = pose
            self.data.qvel[dof : dof + 6] = 0.0
            mujoco.mj_step(self.model, self.data)

    # ------------------------------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self.spec_task = self.scene_spec
        self.model.eq_data[:] = self._eq_data0
        mujoco.mj_resetData(self.model, self.data)
        gen3.apply_keyframe(self.model, self.data, "ready")
        self._layout = sample_layout(self.spec_task, self.np_random)
        apply_layout(self.model, self.data, self.index, self._layout, self.np_random)
        # A scene with episodes of its own (chains) draws them from a stream split off here, so that they do
        # not depend on the visual variation either (single tasks draw nothing).
        episode_rng = None
        if self.scene_spec.start_episode is not None:
            episode_rng = np.random.default_rng(int(self.np_random.integers(2**63)))
        self._apply_variation(options)
        hold = self.spec_task.start_holding
        self._gripper_cmd = 0.0
        if hold is not None:
            place_in_gripper(self.model, self.data, self.index, hold)
            self._gripper_cmd = 1.0
            self.data.ctrl[self.index.gripper_actuator] = 1.0
            self._settle(GRIP_TIME, hold_role=hold)
        self._settle(SETTLE_TIME)
        self.data.time = 0.0
        mujoco.mj_forward(self.model, self.data)
        self.reference.reset(self.data.qpos[self.index.arm_qpos])
        self._target_pos, self._target_quat = self._ee_world()
        if self._receiver is not None:
            self._hand_start = self.data.mocap_pos[self.index.hand_mocap].copy()
        self._start_episode(options, episode_rng)
        if self.spec_task is not self.scene_spec:  # this episode's own spec: its own reward stages
            self._reward = make_tracker(self.spec_task.rewards, self.reward_type, self.spec_task.name)
        info = self._info(check_health(self.model, self.data))
        if self._reward is not None:
            self._reward.reset(self._measures(info))
            info["stages_done"] = self._reward.paid
        return self._observation(), info

    def _start_episode(self, options: dict[str, Any] | None, rng: np.random.Generator | None) -> None:
        """A scene with a ``start_episode`` hook makes this episode's spec from ``rng`` once the scene has
        settled (the layout and the settled state do not depend on it)."""
        hook = self.scene_spec.start_episode
        if hook is None and options and "chain" in options:
            raise ValueError(
                f"reset option 'chain' needs the chain env; task {self.scene_spec.name} is one task"
            )
        if hook is not None:
            merged = {**self.task_options, **(options or {})}
            self.spec_task = hook(self.scene_spec, self.index, self.model, self.data, rng, merged)

    def _apply_variation(self, options: dict[str, Any] | None) -> None:
        """Draw (after the layout, so the layout does not depend on it) and apply this episode's variation."""
        wanted = self.variation if not options or "variation" not in options else options["variation"]
        if not isinstance(wanted, bool | np.bool_):
            raise ValueError(f"reset option 'variation' must be a bool, got {wanted!r}")
        self.scene_variation = None
        if wanted:
            self.scene_variation = sample_scene_variation(self.spec_task, self._layout, self.np_random)
            self._clutter.apply(self.model, self.data, self.scene_variation)
        else:
            self._clutter.restore(self.model, self.data)

    def step(self, action):
        act = validate_and_clip(action, self.action_space)
        command = decode(self.action_mode, act, self._target_pos, self._target_quat)
        self.reference.resync_if_lagging(self.data.qpos[self.index.arm_qpos])
        if command.joints is not None:
            q_to = command.joints
        else:
            self._target_pos, self._target_quat = command.position, command.quaternion
            q_to = self.reference.solve(
                *base_from_world(self._target_pos, self._target_quat, *self._base_pose())
            )
        q_from, q_to = self.reference.step(q_to)
        if command.joints is not None:
            self._target_pos, self._target_quat = world_from_base(
                *self.reference.pinch_pose(), *self._base_pose()
            )
        self._gripper_cmd = command.gripper
        if self._receiver is not None:
            self._receiver.pre_step(self.model, self.data, command.gripper, self._hand_start)
        self._run_physics(q_from, q_to, command.gripper, self.n_substeps)
        health = check_health(self.model, self.data)
        if not health.ok:
            # Restore a consistent state so observations stay finite; the episode is over.
            mujoco.mj_resetData(self.model, self.data)
            gen3.apply_keyframe(self.model, self.data, "ready")
        info = self._info(health)
        terminated = bool(info["success"]) and health.ok
        reward = float(info["success"])
        if self._reward is not None:
            # After a blow-up the state was reset to the keyframe: nothing in it is the robot's doing.
            reward = self._reward.step(self._measures(info), info["success"]) if health.ok else 0.0
            info["stages_done"] = self._reward.paid
        return self._observation(), reward, terminated, not health.ok, info

    def render(self):
        if self.render_mode is None or self._rig is None:
            return None
        width, height = self.render_size
        # Cleared dirt vanishes from the video, as in the demonstrations; the model is restored after the
        # frame, so the wrist camera (perception) and the predicates see the scene unchanged.
        cleared = self._dirt_discs[self.data.userdata[: len(self._dirt_discs)] > 0.5]
        alpha = self.model.geom_rgba[cleared, 3].copy()
        self.model.geom_rgba[cleared, 3] = 0.0
        try:
            if self.render_mode == "depth_array":
                return self._rig.depth(self.data, self.render_camera, width, height)
            return self._rig.rgb(self.data, self.render_camera, width, height)
        finally:
            self.model.geom_rgba[cleared, 3] = alpha

    def close(self) -> None:
        if self._rig is not None:
            self._rig.close()

    # -------------------------------------------------------------------------------------------- info
    def _observation(self) -> dict[str, Any]:
        return build_observation(
            self.model,
            self.data,
            self.index,
            self._ee_world(),
            self.obs_mode,
            self.cameras,
            self.camera_size,
            self._rig,
        )

    def _info(self, health: PhysicsHealth) -> dict[str, Any]:
        predicates = self.spec_task.evaluate(self.index, self.model, self.data)
        info: dict[str, Any] = dict(predicates)
        info["success"] = bool(predicates["success"])
        info["physics"] = health.as_dict()
        if not health.ok:
            info["physics_error"] = health.message
        return info

    def _measures(self, info: dict[str, Any]) -> dict[str, Any]:
        """What the reward stages read: the task's predicates plus its stage measures."""
        return self.spec_task.rewards.measures(info, self.index, self.model, self.data)

    @property
    def target_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The current pinch-site target (world position, quaternion w, x, y, z)."""
        return self._target_pos.copy(), self._target_quat.copy()

    @property
    def gripper_command(self) -> float:
        return self._gripper_cmd

    # ------------------------------------------------------------------------------------------ pickling
    def __getstate__(self) -> dict[str, Any]:
        return env_state(self)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(**state["kwargs"])
        restore_env(self, state)


__all__ = ["RoboSubtaskEnv", "spaces"]
