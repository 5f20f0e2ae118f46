"""The robot-dog gap jump of Section 5.4: 12 joint DMPs drive the MuJoCo quadruped across a gap.

One DMP per joint (:data:`~torchpi2.quadruped.JOINT_NAMES` order), 50 basis functions each, 1.0 s
at dt = 0.01 s. The DMP positions are the desired joint angles of the quadruped's position servos
(:class:`~torchpi2.physics.QuadrupedSim`): desired position ``i`` (the DMP state at ``(i+1) dt``)
is held during the control interval ``[i dt, (i+1) dt)``, and every simulated output ``i`` is the
state at ``(i+1) dt``, the same time grid as the DMP.

Cost, exactly Section 5.4, per time step t (no dt factor, like every task here):

    r_t = r_roll + r_yaw + Σ_i (a₁ f_i,t² + ½ a₂ θ̃_iᵀθ̃_i),   a₁ = 1e-6, a₂ = 1e-8,
    r_roll = 100 (|roll_t| − 0.3)² if |roll_t| > 0.3 else 0,
    r_yaw  = 100 (|yaw_t| − 0.1)²  if |yaw_t| > 0.1 else 0,
    φ = 50000 (goal − x_nose)²  on the last step,

with f the DMP acceleration ÿ (as in the other tasks) and θ̃ = θ / THETA_SCALE; the θ̃ term is the
learner's control cost (:attr:`Dog.control_weight`).

When x_nose is measured the paper does not say. Here it is after the movement and a ``hold``
(1 s) of its last desired pose, and the roll and yaw costs of the hold are added to the last step
(the authors' tutorial likewise runs roll-outs for twice the movement). Measured at the end of the
movement, PI² learned lunges that end still moving and then slide back into the gap (9 of 10
runs after 60 updates at noise 150; on average their nose was 5 cm ahead of the seed's at 1.0 s
and 3 cm behind it by 2.0 s).

``goal`` = 0.6 m lies beyond the longest jump found while building the physics (nose at 0.48 m,
all four feet across), so φ rewards forward progress over the whole reachable range. Falling into
the gap needs no extra term: the nose then stays behind the far wall (x ≤ gap) and a fall
tumbles, which the roll and yaw terms charge (the seed on a 20 cm gap: cost 8.2e4 against 9.2e3
for its landing across 14 cm). The landed seed's nose is only 3 cm past the far edge, though: on
a gap much wider than that a fallen robot's nose can end as far forward as a landed one's, and
only the roll and yaw terms tell them apart.

The DMP amplitude (the scale of each DOF's forcing term, eq. 31's g − y₀) is 1 rad for every joint:
the abduction joints start and end at 0 (g − y₀ = 0 would switch them off) and g − y₀ ranges over
0–0.5 rad on the others, so with 1 rad θ has the same meaning on every joint and so has the one
exploration std.

Exploration (:meth:`Dog.noise_std`, not the paper's): the noise is confined to the hip-flexion and
knee joints during 0.3–0.8 s; noise earlier is integrated by the DMPs into every later step and
tips the robot over, noise on the abduction joints only rolls it. Measured against the paper's
exploration in ``experiments/results/dog/candidates.md``.

The seed ("learning from demonstration"): a crouch–push–tuck–land movement of the feet, designed as
cosine-eased keyframes (x, z) of each foot relative to its hip-flexion axis (left = right,
abduction 0), converted to joint angles by :func:`~torchpi2.kinematics.inverse_kinematics` on the
four-foot chain and fitted by the DMPs (:func:`seed_behaviour`, computed once per process).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import torch
from torch import Tensor

from torchpi2 import quadruped as qd
from torchpi2.dmp import DMP, Rollout
from torchpi2.tasks.base import Task, theta_weight

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from torchpi2.kinematics import KinematicChain

# MuJoCo, yourdfpy and pytorch-kinematics are imported when a Dog is built, not with torchpi2
# (they add about 1.5 s to the import, and MUJOCO_GL must be set before mujoco is imported).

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

GOAL = 0.6
"""Default nose-x target [m] of φ (beyond any jump found)."""
ROLL_THRESHOLD, YAW_THRESHOLD, ANGLE_WEIGHT = 0.3, 0.1, 100.0
TERMINAL_WEIGHT = 50000.0
A1, A2 = 1e-6, 1e-8
EXPLORED_WINDOW = (0.3, 0.8)
"""Time window [s] in which θ is explored (:meth:`Dog.noise_std`): from the crouch through push,
flight and landing; the measurements that chose it: ``experiments/results/dog/candidates.md``."""
EXPLORED_JOINTS = ("hip_flex", "knee")
"""Joints explored (:meth:`Dog.noise_std`); the abduction joints keep the seed's θ (zero)."""
CAMERA = {"lookat": (0.03, 0.0, 0.05), "distance": 0.7, "azimuth": 90.0, "elevation": -5.0}
"""MuJoCo camera of :meth:`Dog.frames`: from the robot's right side, level with the gap."""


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
    fit: Rollout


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
    from torchpi2 import physics
    from torchpi2.kinematics import KinematicChain, inverse_kinematics

    chain = KinematicChain(physics.URDF_PATH, qd.FOOT_LINKS, dtype=torch.float64)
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
    theta = dmp.fit(Rollout(q[1:], vel[1:], acc[1:]))
    return Seed(all_times[1:], targets[1:], q[1:], err[1:], theta, dmp.rollout(theta[None]))


def jump_cost(
    torso_rpy: Tensor,
    nose_x: Tensor,
    acceleration: Tensor,
    goal: float = GOAL,
    a1: float = A1,
    terminal_weight: float = TERMINAL_WEIGHT,
) -> Tensor:
    """State cost of Section 5.4 per DMP time step, ``[..., T]`` (the θ term is the control cost).

    Args:
        torso_rpy: ``[..., T + H, 3]`` roll, pitch, yaw of the torso [rad] during the movement's
            ``T`` steps and the ``H ≥ 0`` steps of the hold after it.
        nose_x: ``[...]`` forward position of the nose at the end of the hold [m].
        acceleration: ``[..., T, d]`` DMP accelerations f [rad/s²].
        goal, a1, terminal_weight: of r_t and φ (module docstring).

    Returns:
        r_roll + r_yaw + a₁ Σ_i f_i² per step; the roll and yaw costs of the hold and φ are added
        to the last step.
    """
    T = acceleration.shape[-2]
    if torso_rpy.shape[-2] < T:
        raise ValueError(f"torso_rpy has {torso_rpy.shape[-2]} steps, fewer than the {T} of f")
    roll, yaw = torso_rpy[..., 0].abs(), torso_rpy[..., 2].abs()
    angles = ANGLE_WEIGHT * (
        (roll - ROLL_THRESHOLD).clamp(min=0).square() + (yaw - YAW_THRESHOLD).clamp(min=0).square()
    )
    q = angles[..., :T] + a1 * acceleration.square().sum(-1)
    last = q[..., -1] + angles[..., T:].sum(-1) + terminal_weight * (goal - nose_x).square()
    return torch.cat([q[..., :-1], last[..., None]], dim=-1)


class Dog(Task):
    """Jump the quadruped across a gap (Section 5.4); see the module docstring for the cost.

    Args:
        goal: nose-x target of φ [m].
        gap: gap width [m] (the landing platform starts at x = gap).
        duration: DMP duration [s]; the seed's keyframes are in seconds and its landing pose is
            held after 0.76 s, so it must be at least 0.8 s.
        hold: time [s] the last DMP pose is held after the movement before φ is measured.
        dt: DMP step and control period [s], a multiple of the physics step (0.002 s).
        n_basis: basis functions per joint.
        a1, a2: weights of the squared accelerations and of ½ θ̃ᵀθ̃ per step.
        nthread: MuJoCo roll-out threads (default: one per CPU; results do not depend on it).
        dtype, device: of the DMPs and the costs (MuJoCo runs on the CPU in float64).
    """

    name: ClassVar[str] = "dog"
    default_noise: ClassVar[float] = 300.0  # experiments/results/dog/candidates.md
    default_updates: ClassVar[int] = 19  # 10 + 18 × 5 = 100 roll-outs
    default_rollouts: ClassVar[int] = 10
    default_reuse: ClassVar[int] = 5

    def __init__(
        self,
        goal: float = GOAL,
        gap: float = 0.14,
        duration: float = 1.0,
        hold: float = 1.0,
        dt: float = 0.01,
        n_basis: int = 50,
        a1: float = A1,
        a2: float = A2,
        nthread: int | None = None,
        dtype: torch.dtype = torch.float64,
        device: torch.device | str = "cpu",
    ) -> None:
        from torchpi2 import physics

        if not math.isfinite(goal):
            raise ValueError(f"goal must be finite, got {goal}")
        if not duration >= 0.8:
            raise ValueError(
                f"duration must be at least 0.8 s (the seed lands at 0.76 s), got {duration}"
            )
        if not hold >= 0:
            raise ValueError(f"hold must be >= 0 s, got {hold}")
        if not (a1 >= 0 and a2 >= 0):
            raise ValueError(f"a1 and a2 must be >= 0, got {a1}, {a2}")
        self.goal, self.gap, self.a1, self.a2 = float(goal), float(gap), float(a1), float(a2)
        self.sim = physics.QuadrupedSim(physics.build_model(gap=gap), nthread=nthread)
        try:
            self.sim.substeps(dt)  # dt must be a multiple of the physics step
        except ValueError:
            self.sim.close()
            raise
        self.hold_steps = round(hold / dt)
        self.seed = seed_behaviour(duration, dt, n_basis)
        self.dmp = seed_dmp(
            self.seed.joint_positions[-1], duration, dt, n_basis, dtype=dtype, device=device
        )
        self.control_weight = theta_weight(0.5 * a2, self.dmp.dof, dtype, self.dmp.device)
        self.nose_start = float(self.sim.initial_nose_pos[0])
        self._chains: dict[str, KinematicChain] = {}

    def initial_theta(self) -> Tensor:
        """``[12, p]`` the DMP fit of the seed jump."""
        return self.seed.theta.to(self.dmp.device, self.dmp.dtype, copy=True)

    def noise_std(self, noise: float) -> Tensor:
        """``[T, 12]`` exploration std: ``noise`` on :data:`EXPLORED_JOINTS` during
        :data:`EXPLORED_WINDOW`, zero elsewhere.

        Noise before the crouch is integrated by the DMPs into every later step and tips the
        robot over long before it moves the push; noise on the abduction joints only rolls it.
        """
        start, end = EXPLORED_WINDOW
        kw = {"dtype": self.dmp.dtype, "device": self.dmp.device}
        times = self.dmp.times.to(**kw)
        steps = ((times >= start - 1e-9) & (times < end - 1e-9)).to(**kw)
        joints = torch.tensor([name.endswith(EXPLORED_JOINTS) for name in qd.JOINT_NAMES], **kw)
        return noise * steps[:, None] * joints

    def close(self) -> None:
        """Stop MuJoCo's roll-out threads (the task cannot simulate afterwards)."""
        self.sim.close()

    def simulate(self, rollout: Rollout) -> dict[str, Tensor]:
        """Run the physics on DMP positions ``[..., T, 12]``, then hold the last pose.

        Returns the outputs of :meth:`~torchpi2.physics.QuadrupedSim.rollout` over the ``T +
        H`` steps (``H`` = :attr:`hold_steps`) with the leading shape restored: CPU float64,
        ``time`` ``[T + H]``.
        """
        pos = rollout.position.detach()
        lead = pos.shape[:-2]
        pos = pos.reshape(-1, *pos.shape[-2:])
        pos = torch.cat([pos, pos[:, -1:].expand(-1, self.hold_steps, -1)], dim=1)
        out = self.sim.rollout(pos, control_dt=self.dmp.dt)
        return {k: v if k == "time" else v.reshape(*lead, *v.shape[1:]) for k, v in out.items()}

    def cost(self, rollout: Rollout) -> Tensor:
        out = self.simulate(rollout)
        kw = {"device": self.dmp.device, "dtype": self.dmp.dtype}
        return jump_cost(
            out["torso_rpy"].to(**kw),
            out["nose_pos"][..., -1, 0].to(**kw),
            rollout.acceleration,
            self.goal,
            self.a1,
        )

    # ---------------------------------------------------------------- outcome

    def chain(self, frames: Sequence[str]) -> KinematicChain:
        """A float64 CPU chain of the quadruped for ``frames`` (cached)."""
        from torchpi2 import physics
        from torchpi2.kinematics import KinematicChain

        key = ",".join(frames)
        if key not in self._chains:
            self._chains[key] = KinematicChain(physics.URDF_PATH, frames, dtype=torch.float64)
        return self._chains[key]

    def world_points(self, state: Mapping[str, Tensor], frames: Sequence[str]) -> Tensor:
        """World positions ``[..., F, 3]`` of links for simulated states ``state`` (any
        leading shape ``[...]`` of ``joint_pos``, ``torso_pos`` and ``torso_quat``)."""
        from torchpi2 import physics

        local = self.chain(frames).positions(state["joint_pos"])
        quat = state["torso_quat"][..., None, :].expand(*local.shape[:-1], 4)
        return state["torso_pos"][..., None, :] + physics.quat_rotate(quat, local)

    def outcome(self, out: Mapping[str, Tensor]) -> dict[str, Tensor]:
        """Where simulated jumps ended (at the end of the hold), shapes ``[...]``.

        ``distance``: final minus initial nose x [m]; ``feet``: final foot positions
        ``[..., 4, 3]`` [m]; ``front_across`` / ``all_across``: the front / all four feet rest on
        the landing platform (x > gap, above its top); ``feet_in_gap``: how many feet ended below
        the platform tops; ``fell``: the torso centre ended below them; ``success``: front feet
        across and the torso not in the gap.
        """
        final = {k: out[k][..., -1, :] for k in ("joint_pos", "torso_pos", "torso_quat")}
        feet = self.world_points(final, qd.FOOT_LINKS)
        across = (feet[..., 0] > self.gap) & (feet[..., 2] > 0.0)
        fell = final["torso_pos"][..., 2] < 0.0
        front = across[..., :2].all(-1)
        return {
            "distance": out["nose_pos"][..., -1, 0] - self.nose_start,
            "feet": feet,
            "front_across": front,
            "all_across": across.all(-1),
            "feet_in_gap": (feet[..., 2] < 0.0).sum(-1),
            "fell": fell,
            "success": front & ~fell,
        }

    def evaluate_theta(self, theta: Tensor) -> dict[str, Tensor]:
        """:meth:`outcome` of the noiseless roll-outs of ``theta [..., 12, p]``."""
        with torch.no_grad():
            return self.outcome(self.simulate(self.rollout(theta.unsqueeze(-3))))

    def describe(self) -> dict[str, float | int | str]:
        return {
            **super().describe(),
            "goal": self.goal,
            "gap": self.gap,
            "hold": self.hold_steps * self.dmp.dt,
        }

    # ------------------------------------------------------------- pictures

    def figure(self, rollouts: Mapping[str, Rollout]) -> Figure:
        """Nose x and torso height against time, and a side view of the final poses."""
        import matplotlib.pyplot as plt

        labels = list(rollouts)
        pos = torch.stack([rollouts[k].position.detach().cpu() for k in labels])
        out = self.simulate(Rollout(pos, pos, pos))
        t = out["time"].numpy()
        fig, axes = plt.subplots(1, 3, figsize=(13, 3.4), constrained_layout=True)
        for i, label in enumerate(labels):
            axes[0].plot(t, out["nose_pos"][i, :, 0].numpy(), label=label)
            axes[1].plot(t, out["torso_pos"][i, :, 2].numpy(), label=label)
        for edge in (0.0, self.gap):
            axes[0].axhline(edge, color="0.6", lw=0.8, ls="--")
        for ax in axes[:2]:
            ax.axvline(self.dmp.duration, color="0.6", lw=0.8, ls=":")
        axes[0].set(xlabel="Time [s]", ylabel="Nose x [m]", title="forward progress (gap dashed)")
        axes[1].set(xlabel="Time [s]", ylabel="Torso height [m]", title="end of movement dotted")
        axes[0].legend()
        final = {k: out[k][:, -1] for k in ("joint_pos", "torso_pos", "torso_quat")}
        self.draw_side_view(axes[2], final, labels)
        axes[2].set_title(f"final poses, left legs (t = {t[-1]:.1f} s)")
        return fig

    def draw_side_view(
        self, ax: Axes, state: Mapping[str, Tensor], labels: Sequence[str] = ()
    ) -> None:
        """Stick drawing in the x–z plane of ``N`` poses ``state`` (``joint_pos [N, 12]``,
        ``torso_pos [N, 3]``, ``torso_quat [N, 4]``): terrain, torso outline and left legs."""
        from torchpi2 import physics

        ground = {"color": "0.75", "lw": 0}
        ax.fill_between([-0.5, 0.0], [-0.3, -0.3], [0.0, 0.0], **ground)
        ax.fill_between([self.gap, self.gap + 0.7], [-0.3, -0.3], [0.0, 0.0], **ground)
        legs = [leg for leg in qd.LEG_NAMES if leg.endswith("left")]
        frames = [f"{leg}_{part}" for leg in legs for part in ("thigh", "shank", "foot")]
        points = self.world_points(state, frames)  # [N, 3 per leg, 3]
        hx, hz = qd.TORSO_SIZE[0] / 2, qd.TORSO_SIZE[2] / 2
        corners = torch.tensor(
            [[hx, 0, hz], [hx, 0, -hz], [-hx, 0, -hz], [-hx, 0, hz], [hx, 0, hz]],
            dtype=torch.float64,
        )
        quat = state["torso_quat"][:, None].expand(-1, len(corners), 4)
        box = state["torso_pos"][:, None] + physics.quat_rotate(quat, corners)
        for n in range(len(box)):
            color = f"C{n}"
            label = labels[n] if n < len(labels) else None
            ax.plot(box[n, :, 0], box[n, :, 2], color=color, lw=2, label=label)
            for leg in range(len(legs)):
                p = points[n, 3 * leg : 3 * leg + 3]
                ax.plot(p[:, 0], p[:, 2], "-o", color=color, ms=2, lw=1.5)
        ax.set(xlim=(-0.35, 0.6), ylim=(-0.15, 0.35), xlabel="x [m]", ylabel="z [m]")
        ax.set_aspect("equal")

    def sim_index(self, t: float) -> int:
        """Index of the simulated state at time ``t`` [s] (movement and hold)."""
        i = round(t / self.dmp.dt) - 1
        if not 0 <= i < self.dmp.n_steps + self.hold_steps:
            raise ValueError(f"time {t} s is outside the roll-out and its hold")
        return i

    def frames(
        self,
        rollout: Rollout,
        times: Sequence[float],
        height: int = 240,
        width: int = 320,
        renderer: str = "auto",
    ) -> np.ndarray:
        """Images ``[N, height, width, 3]`` uint8 of one roll-out (``[T, 12]``) at ``times`` [s].

        ``renderer``: ``"mujoco"`` (MuJoCo's renderer from the side, :data:`CAMERA`; needs an
        OpenGL context, headless ``MUJOCO_GL=egl`` set before mujoco is first imported),
        ``"drawn"`` (a matplotlib side view from the kinematics) or ``"auto"`` (MuJoCo where it
        works, else drawn).
        """
        from torchpi2 import physics

        if renderer not in ("auto", "mujoco", "drawn"):
            raise ValueError(f"renderer must be auto, mujoco or drawn, got {renderer!r}")
        pos = rollout.position.detach().cpu()[None]
        out = self.simulate(Rollout(pos, pos, pos))
        index = [self.sim_index(t) for t in times]
        if renderer != "drawn":
            try:
                return physics.render_frames(
                    self.sim.model, out["qpos"][0, index], height=height, width=width, **CAMERA
                )
            except Exception:  # no OpenGL context (mujoco.FatalError) or no EGL library
                if renderer == "mujoco":
                    raise
        return self.drawn_frames(out, index, height, width)

    def drawn_frames(
        self, out: Mapping[str, Tensor], index: Sequence[int], height: int, width: int
    ) -> np.ndarray:
        """The matplotlib fallback of :meth:`frames`: side views of roll-out 0 of ``out``."""
        import matplotlib.pyplot as plt

        images = []
        for i in index:
            fig, ax = plt.subplots(figsize=(width / 80, height / 80), dpi=80)
            state = {k: out[k][0, i][None] for k in ("joint_pos", "torso_pos", "torso_quat")}
            self.draw_side_view(ax, state)
            ax.set_title(f"t = {float(out['time'][i]):.2f} s", fontsize=8)
            fig.canvas.draw()
            images.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
            plt.close(fig)
        return np.stack(images)
