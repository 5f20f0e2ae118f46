"""The seed jump of the dog task: the "demonstration" PI² starts from (Section 5.4).

A crouch–push–tuck–land movement of the feet, designed as cosine-eased keyframes (x, z) of each
foot relative to its hip-flexion axis (left = right, abduction 0), converted to joint angles by
:func:`~torchpi2.robots.ik.inverse_kinematics` on the four-foot chain and fitted by the DMPs
(:func:`seed_behaviour`, computed once per process).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import torch
from torch import Tensor

from torchpi2.dmp import DMP, Trajectory
from torchpi2.robots import quadruped as qd
from torchpi2.robots.ik import inverse_kinematics
from torchpi2.robots.kinematics import KinematicChain

Keyframes = tuple[tuple[float, tuple[float, float]], ...]

FRONT_KEYFRAMES: Keyframes = (
    (0.00, (0.0, -qd.STAND_FOOT_DEPTH)),  # stand
    (0.30, (0.0, -0.085)),  # crouch ...
    (0.40, (0.0, -0.085)),  # ... held
    (0.51, (-0.04, -0.165)),  # push
    (0.61, (0.09, -0.085)),  # tuck, reaching forward
    (0.76, (0.06, -0.125)),  # land, held to the end
)
"""Front feet: (time [s], (x, z) [m] relative to the hip-flexion axis), cosine-eased in between."""
HIND_KEYFRAMES: Keyframes = (
    (0.00, (0.0, -qd.STAND_FOOT_DEPTH)),
    (0.30, (0.01, -0.11)),
    (0.37, (0.01, -0.11)),
    (0.48, (-0.09, -0.165)),  # 0.188 m from the axis: clamped to the reach below
    (0.58, (0.015, -0.11)),
    (0.73, (-0.025, -0.135)),
)
"""Hind feet keyframes, as :data:`FRONT_KEYFRAMES`."""
REACH = qd.THIGH_LENGTH + qd.SHANK_LENGTH - 5e-4
"""Foot targets are pulled in to this distance from the flexion axis [m] (knee bent ≥ 0.15 rad),
so that every target is reachable away from the straight-knee singularity."""


def ease(keyframes: Keyframes, times: Tensor) -> Tensor:
    """Cosine-eased interpolation ``[T, 2]`` between keyframes, held after the last one."""
    kt = torch.tensor([k[0] for k in keyframes], dtype=times.dtype)
    kp = torch.tensor([k[1] for k in keyframes], dtype=times.dtype)
    j = (torch.searchsorted(kt, times, right=True) - 1).clamp(0, len(kt) - 2)
    u = ((times - kt[j]) / (kt[j + 1] - kt[j])).clamp(0.0, 1.0)
    s = (0.5 * (1.0 - torch.cos(math.pi * u)))[:, None]
    return kp[j] + s * (kp[j + 1] - kp[j])


def seed_foot_targets(
    times: Tensor, front: Keyframes = FRONT_KEYFRAMES, hind: Keyframes = HIND_KEYFRAMES
) -> Tensor:
    """Foot positions ``[T, 4, 3]`` in the torso frame of the seed movement (:data:`LEG_NAMES`)
    planned by the ``front`` and ``hind`` keyframes."""
    feet = []
    for leg in qd.LEG_NAMES:
        sx, sy = qd.leg_signs(leg)
        xz = ease(front if sx > 0 else hind, times)
        r = torch.linalg.vector_norm(xz, dim=-1, keepdim=True)
        xz = xz * (REACH / r).clamp(max=1.0)
        y = torch.full_like(xz[:, :1], sy * (qd.HIP_Y + qd.HIP_LINK_Y))
        feet.append(torch.cat([xz[:, :1] + sx * qd.HIP_X, y, xz[:, 1:]], dim=-1))
    return torch.stack(feet, dim=1)


@dataclass(frozen=True)
class Seed:
    """The demonstration and its DMP fit (CPU, float64).

    Attributes:
        times: ``[T]`` DMP sample times (``(i + 1) dt``) [s].
        foot_targets: ``[T, 4, 3]`` seed foot positions in the torso frame [m].
        joint_positions: ``[T, 12]`` their inverse kinematics [rad].
        ik_error: ``[T, 4]`` distance of each foot from its target after IK [m].
        theta: ``[12, p]`` DMP parameters fitted to ``joint_positions``.
        fit: the noiseless DMP roll-out of ``theta``.
    """

    times: Tensor
    foot_targets: Tensor
    joint_positions: Tensor
    ik_error: Tensor
    theta: Tensor
    fit: Trajectory


def seed_dmp(joint_goal: Tensor, duration: float, dt: float, n_basis: int, **kw) -> DMP:
    """The task's DMP set: stand pose to ``joint_goal``, amplitude 1 rad on every joint."""
    return DMP(
        torch.tensor(qd.STAND_POSE, dtype=torch.float64),
        joint_goal,
        duration,
        dt,
        n_basis,
        amplitude=torch.ones(len(qd.JOINT_NAMES), dtype=torch.float64),
        **kw,
    )


def seed_behaviour(
    duration: float = 1.0,
    dt: float = 0.01,
    n_basis: int = 50,
    front: Keyframes = FRONT_KEYFRAMES,
    hind: Keyframes = HIND_KEYFRAMES,
) -> Seed:
    """Seed jump: keyframed feet → IK on the four-foot chain → DMP fit (cached per process).

    IK starts every time step from the stand pose (a local solution with the knees bent
    backwards). Velocities for the fit are central differences of the IK angles, from the stand
    pose at t = 0. ``front``, ``hind``: the keyframes (default: the task's seed).
    """
    keys = (
        tuple((float(t), (float(x), float(z))) for t, (x, z) in front),
        tuple((float(t), (float(x), float(z))) for t, (x, z) in hind),
    )
    return _seed_behaviour(float(duration), float(dt), int(n_basis), *keys)


@functools.lru_cache(maxsize=8)
def _seed_behaviour(
    duration: float, dt: float, n_basis: int, front: Keyframes, hind: Keyframes
) -> Seed:
    chain = KinematicChain(qd.URDF_PATH, qd.FOOT_LINKS, dtype=torch.float64)
    steps = round(duration / dt)
    all_times = torch.arange(steps + 1, dtype=torch.float64) * dt  # 0, dt, ..., T dt
    targets = seed_foot_targets(all_times, front, hind)
    stand = torch.tensor(qd.STAND_POSE, dtype=torch.float64)
    q, err = inverse_kinematics(
        chain, targets, stand.expand(steps + 1, -1), tol=1e-7, return_error=True
    )
    vel = torch.gradient(q, spacing=dt, dim=0)[0]
    acc = torch.gradient(vel, spacing=dt, dim=0)[0]
    dmp = seed_dmp(q[-1], duration, dt, n_basis)
    theta = dmp.fit(Trajectory(q[1:], vel[1:], acc[1:]))
    return Seed(all_times[1:], targets[1:], q[1:], err[1:], theta, dmp.rollout(theta[None]))
