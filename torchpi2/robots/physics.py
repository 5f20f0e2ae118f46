"""MuJoCo model of the quadruped at the gap, and batched open-loop roll-outs.

The world (x forward towards the goal, z up, metres): a start platform whose far edge is at
x = 0, a gap of ``gap`` metres, and a landing platform from x = ``gap`` on; both platform tops
are at z = 0 and the floor of the gap is :data:`PIT_DEPTH` below them. The robot stands on the
start platform with its front feet ``front_foot_setback`` behind the edge.

Each of the 12 joints is driven by a MuJoCo position actuator (a PD servo,
``tau = clip(kp (q_des - q) - kv qd, ±torque_limit)``), so a roll-out is a sequence of desired
joint positions, which is what the DMPs output.
"""

from __future__ import annotations

import math
import os
from xml.etree import ElementTree

import mujoco
import mujoco.rollout
import numpy as np
import torch

from torchpi2.robots import quadruped as qd
from torchpi2.robots.kinematics import quat_rotate, quat_to_rpy
from torchpi2.robots.quadruped import URDF_PATH

PIT_DEPTH = 0.4
"""Depth of the gap below the platform tops [m]; the gap floor is at z = -PIT_DEPTH."""
PLATFORM_LENGTH = 1.5
"""Length of each platform along x [m]."""
PLATFORM_WIDTH = 1.0
"""Width of the platforms along y [m]."""

DEFAULT_KP = 20.0
"""Position-servo stiffness [N·m/rad]."""
DEFAULT_KV = 0.3
"""Position-servo damping [N·m·s/rad]."""
DEFAULT_ARMATURE = 5e-4
"""Reflected rotor inertia added to every actuated joint [kg·m²] (a small geared motor)."""
DEFAULT_TIMESTEP = 0.002
"""Physics time step [s]."""
DEFAULT_FRICTION = 1.0
"""Sliding friction coefficient of every contact (rubber feet on a board)."""
DEFAULT_SETBACK = 0.03
"""Front-foot centres start this far behind the gap edge [m]."""

_STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


def build_model(
    urdf_path: str | os.PathLike[str] = URDF_PATH,
    *,
    gap: float = 0.14,
    kp: float = DEFAULT_KP,
    kv: float = DEFAULT_KV,
    torque_limit: float | None = None,
    armature: float = DEFAULT_ARMATURE,
    timestep: float = DEFAULT_TIMESTEP,
    friction: float = DEFAULT_FRICTION,
    front_foot_setback: float = DEFAULT_SETBACK,
    motor_damping: float | None = None,
) -> mujoco.MjModel:
    """Compile the free-floating quadruped, its 12 position actuators and the gap terrain.

    Args:
        urdf_path: quadruped URDF (joints named as in
            :data:`torchpi2.robots.quadruped.JOINT_NAMES`).
        gap: gap width along x [m].
        kp: servo stiffness [N·m/rad]; kv: servo damping [N·m·s/rad].
        torque_limit: actuator force limit [N·m]; ``None`` keeps each joint's URDF effort.
        armature: rotor inertia added to each actuated joint [kg·m²].
        timestep: physics time step [s] (implicit-fast integrator).
        friction: sliding friction of robot–terrain contacts.
        front_foot_setback: distance of the front-foot centres behind the gap edge [m].
        motor_damping: back-EMF damping added to each actuated joint [N·m·s/rad]; ``None``
            uses ``effort / velocity`` from the URDF, so the net torque available falls linearly
            from the effort at stall to zero at the velocity limit (a DC motor's torque–speed
            line; MuJoCo itself ignores URDF velocity limits).

    Returns:
        The compiled model. The robot's geoms collide only with the terrain (no self-collision).
        Actuator ``i`` drives joint :data:`~torchpi2.robots.quadruped.JOINT_NAMES` ``[i]``; desired
        positions are clamped to the joint range. Keyframe ``"stand"`` holds the stand pose with
        the feet just touching the platform. Site ``"nose"`` marks the nose frame; the foot
        spheres are geoms named as :data:`~torchpi2.robots.quadruped.FOOT_LINKS` (MuJoCo merges the
        fixed foot links into the shanks).
    """
    for label, value, lowest in (
        ("gap", gap, 0.0),
        ("kv", kv, 0.0),
        ("armature", armature, 0.0),
        ("motor_damping", 0.0 if motor_damping is None else motor_damping, 0.0),
    ):
        if not value >= lowest:
            raise ValueError(f"{label} must be >= 0, got {value}")
    for label, value in (("timestep", timestep), ("kp", kp), ("friction", friction)):
        if not value > 0:
            raise ValueError(f"{label} must be > 0, got {value}")
    if torque_limit is not None and not torque_limit > 0:
        raise ValueError(f"torque_limit must be > 0, got {torque_limit}")
    spec = mujoco.MjSpec.from_file(str(urdf_path))
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    torso = spec.worldbody.first_body()
    if torso.name != qd.TORSO_LINK:
        raise ValueError(f"expected root link {qd.TORSO_LINK!r}, got {torso.name!r}")
    torso.add_freejoint(name="root")
    x0 = -front_foot_setback - qd.HIP_X
    torso.pos = [x0, 0.0, qd.STAND_HEIGHT]
    torso.add_site(name="nose", pos=[qd.NOSE_X, 0.0, 0.0], size=[0.01, 0, 0])

    for geom in spec.geoms:  # robot geoms: touch the terrain, never each other
        if geom.type == mujoco.mjtGeom.mjGEOM_SPHERE:  # body {leg}_foot, fused at compile
            geom.name = geom.parent.name
        geom.contype, geom.conaffinity = 1, 0
        geom.friction = [friction, 0.005, 0.0001]
        geom.condim = 3

    joints = {j.name: j for j in spec.joints}
    velocity = _urdf_velocity_limits(urdf_path)
    for name in qd.JOINT_NAMES:
        if name not in joints or name not in velocity:
            raise ValueError(f"URDF {urdf_path} lacks joint {name!r} or its <limit velocity>")
        joint = joints[name]
        joint.armature = armature
        effort = float(joint.actfrcrange[1]) if torque_limit is None else torque_limit
        damping = np.array(joint.damping, dtype=np.float64)  # [linear, higher-order terms]
        damping[0] += effort / velocity[name] if motor_damping is None else motor_damping
        joint.damping = damping
        joint.actfrcrange = [-effort, effort]
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=kp, kv=kv)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-effort, effort]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = list(joint.range)
        spec.add_sensor(
            name=f"{name}_torque",
            type=mujoco.mjtSensor.mjSENS_ACTUATORFRC,
            objtype=mujoco.mjtObj.mjOBJ_ACTUATOR,
            objname=name,
        )

    world = spec.worldbody
    half = PLATFORM_LENGTH / 2
    for name, cx in (("start_platform", -half), ("landing_platform", gap + half)):
        world.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[half, PLATFORM_WIDTH / 2, PIT_DEPTH / 2],
            pos=[cx, 0.0, -PIT_DEPTH / 2],
            contype=0,
            conaffinity=1,
            friction=[friction, 0.005, 0.0001],
            rgba=[0.55, 0.5, 0.45, 1],
        )
    world.add_geom(
        name="pit_floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[5, 5, 0.1],
        pos=[0, 0, -PIT_DEPTH],
        contype=0,
        conaffinity=1,
        rgba=[0.2, 0.2, 0.25, 1],
    )
    world.add_light(pos=[0, -1, 2], dir=[0, 0.4, -1], diffuse=[0.8, 0.8, 0.8])
    stand_qpos = [x0, 0.0, qd.STAND_HEIGHT, 1.0, 0.0, 0.0, 0.0]
    model = spec.compile()
    joint_qpos = np.zeros(model.nq - 7)
    for name, q in zip(qd.JOINT_NAMES, qd.STAND_POSE, strict=True):
        joint_qpos[model.joint(name).qposadr[0] - 7] = q
    spec.add_key(name="stand", qpos=stand_qpos + joint_qpos.tolist(), ctrl=list(qd.STAND_POSE))
    return spec.compile()


def _urdf_velocity_limits(urdf_path: str | os.PathLike[str]) -> dict[str, float]:
    """``{joint name: <limit velocity>}`` [rad/s] of the URDF's joints that have a limit."""
    root = ElementTree.parse(urdf_path).getroot()
    out = {}
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if limit is not None and float(limit.get("velocity", 0)) > 0:
            out[joint.get("name", "")] = float(limit.get("velocity"))
    return out


class QuadrupedSim:
    """Batched, deterministic open-loop roll-outs of the quadruped from one rest state.

    Holds the model, ``nthread`` MjData objects and a persistent MuJoCo roll-out thread pool.
    On construction the robot is settled: it starts in the ``"stand"`` keyframe, holds the
    stand pose for ``settle_time`` seconds, and the resulting pose (velocities zeroed, time 0)
    becomes :attr:`initial_state`. Call :meth:`close` (or use ``with``) to stop the threads.
    """

    def __init__(
        self,
        model: mujoco.MjModel | None = None,
        *,
        nthread: int | None = None,
        settle_time: float = 1.0,
    ) -> None:
        self.model = build_model() if model is None else model
        m = self.model
        if m.nu != len(qd.JOINT_NAMES):
            raise ValueError(f"model has {m.nu} actuators, expected {len(qd.JOINT_NAMES)}")
        self.nthread = max(1, os.cpu_count() or 1) if nthread is None else nthread
        self._datas = [mujoco.MjData(m) for _ in range(self.nthread)]
        self._pool = mujoco.rollout.Rollout(nthread=self.nthread if self.nthread > 1 else 0)
        self._nstate = mujoco.mj_stateSize(m, _STATE_SPEC)
        self._qpos0 = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_TIME)
        self._joint_qpos = np.array([m.joint(n).qposadr[0] for n in qd.JOINT_NAMES])
        self._joint_dof = np.array([m.joint(n).dofadr[0] for n in qd.JOINT_NAMES])
        self._torque_adr = np.array(
            [m.sensor(f"{n}_torque").adr[0] for n in qd.JOINT_NAMES], dtype=np.int64
        )
        self.initial_state = self.settle(settle_time)
        """Initial full-physics state vector ``[nstate]`` (float64) shared by every roll-out."""

    def __enter__(self) -> QuadrupedSim:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop the roll-out thread pool (idempotent)."""
        self._pool.close()

    @property
    def timestep(self) -> float:
        """Physics time step [s]."""
        return float(self.model.opt.timestep)

    def settle(self, duration: float) -> np.ndarray:
        """Hold the stand pose for ``duration`` s from the ``"stand"`` keyframe.

        Returns the final full-physics state ``[nstate]`` with velocities set to zero and time 0.
        """
        m = self.model
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, m.key("stand").id)
        nstep = round(duration / m.opt.timestep)
        if nstep > 0:
            mujoco.mj_step(m, d, nstep=nstep)
        d.qvel[:] = 0.0
        d.time = 0.0
        state = np.empty(self._nstate)
        mujoco.mj_getState(m, d, state, _STATE_SPEC)
        return state

    def substeps(self, control_dt: float) -> int:
        """Physics steps per control step; ``control_dt`` must be a multiple of the time step."""
        n = round(control_dt / self.timestep)
        if n < 1 or not math.isclose(n * self.timestep, control_dt, rel_tol=1e-9, abs_tol=1e-12):
            raise ValueError(
                f"control_dt={control_dt} s must be a positive multiple of the physics time step "
                f"{self.timestep} s"
            )
        return n

    def rollout(self, q_des: torch.Tensor, control_dt: float = 0.01) -> dict[str, torch.Tensor]:
        """Run ``B`` roll-outs of desired joint positions from :attr:`initial_state`.

        Control ``q_des[:, t]`` is held for the ``control_dt / timestep`` physics steps of the
        interval ``[t, t+1) · control_dt``; every output at index ``t`` is taken at the end of
        that interval, time ``(t + 1) · control_dt``.

        Args:
            q_des: desired joint positions ``[B, T, 12]`` [rad] in
                :data:`~torchpi2.robots.quadruped.JOINT_NAMES` order (any float dtype, CPU).
            control_dt: control period [s], a multiple of the physics time step.

        Returns:
            float64 CPU tensors:
            ``time [T]`` [s]; ``torso_pos [B, T, 3]`` [m] (world frame);
            ``torso_quat [B, T, 4]`` ``(w, x, y, z)``; ``torso_rpy [B, T, 3]`` roll, pitch,
            yaw [rad]; ``torso_vel [B, T, 3]`` [m/s] (world frame); ``nose_pos [B, T, 3]`` [m];
            ``joint_pos [B, T, 12]`` [rad]; ``joint_vel [B, T, 12]`` [rad/s];
            ``joint_torque [B, T, 12]`` [N·m], the servo (actuator) force averaged over the
            interval (the net motor torque is this minus the back-EMF damping times the joint
            velocity);
            ``qpos [B, T, nq]`` (for rendering).
        """
        if not isinstance(q_des, torch.Tensor):
            raise TypeError(f"q_des must be a torch.Tensor, got {type(q_des).__name__}")
        nj = len(qd.JOINT_NAMES)
        if q_des.ndim != 3 or q_des.shape[2] != nj or q_des.shape[0] < 1 or q_des.shape[1] < 1:
            raise ValueError(
                f"q_des must have shape [B, T, {nj}] with B, T >= 1, got {tuple(q_des.shape)}"
            )
        if not torch.isfinite(q_des).all():
            raise ValueError("q_des contains NaN or inf")
        nsub = self.substeps(control_dt)
        B, T, _ = q_des.shape
        ctrl = q_des.detach().to("cpu", torch.float64).numpy()
        ctrl = np.ascontiguousarray(np.repeat(ctrl, nsub, axis=1))
        m = self.model
        state, sensor = self._pool.rollout(
            m,
            self._datas,
            np.tile(self.initial_state, (B, 1)),
            ctrl,
            initial_warmstart=np.zeros((B, m.nv)),
        )
        ends = np.arange(1, T + 1) * nsub - 1
        qpos = torch.from_numpy(state[:, ends, self._qpos0 : self._qpos0 + m.nq].copy())
        qvel_start = self._qpos0 + m.nq
        qvel = torch.from_numpy(state[:, ends, qvel_start : qvel_start + m.nv].copy())
        torque = sensor[:, :, self._torque_adr].reshape(B, T, nsub, nj).mean(axis=2)
        torso_pos = qpos[..., 0:3]
        torso_quat = qpos[..., 3:7]
        nose_local = torch.tensor([qd.NOSE_X, 0.0, 0.0], dtype=torch.float64)
        return {
            "time": torch.arange(1, T + 1, dtype=torch.float64) * (nsub * self.timestep),
            "torso_pos": torso_pos,
            "torso_quat": torso_quat,
            "torso_rpy": quat_to_rpy(torso_quat),
            "torso_vel": qvel[..., 0:3],
            "nose_pos": torso_pos + quat_rotate(torso_quat, nose_local),
            "joint_pos": qpos[..., self._joint_qpos],
            "joint_vel": qvel[..., self._joint_dof],
            "joint_torque": torch.from_numpy(np.ascontiguousarray(torque)),
            "qpos": qpos,
        }

    @property
    def initial_nose_pos(self) -> torch.Tensor:
        """World position of the nose in :attr:`initial_state`, ``[3]`` [m], float64."""
        qpos = torch.from_numpy(self.initial_state[self._qpos0 : self._qpos0 + 7].copy())
        nose_local = torch.tensor([qd.NOSE_X, 0.0, 0.0], dtype=torch.float64)
        return qpos[:3] + quat_rotate(qpos[3:7], nose_local)
