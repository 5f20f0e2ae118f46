"""The robot-dog gap jump of Section 5.4: 12 joint DMPs drive the MuJoCo quadruped across a gap.

One DMP per joint (:data:`~torchpi2.robots.quadruped.JOINT_NAMES` order), 50 basis functions
each, 1.0 s at dt = 0.01 s. The DMP positions are the desired joint angles of the quadruped's
position servos (:class:`~torchpi2.robots.physics.QuadrupedSim`): desired position ``i`` (the DMP
state at ``(i+1) dt``) is held during the control interval ``[i dt, (i+1) dt)``, and every
simulated output ``i`` is the state at ``(i+1) dt``, the same time grid as the DMP.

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

Exploration (:meth:`Dog.exploration_std`, not the paper's): the noise is confined to the
hip-flexion and knee joints during 0.3–0.8 s; noise earlier is integrated by the DMPs into every
later step and tips the robot over, noise on the abduction joints only rolls it. Measured against
the paper's exploration in ``experiments/results/dog/candidates.md``.

The seed movement is :mod:`torchpi2.tasks.dog_seed`; figures and frames are
:mod:`torchpi2.tasks.dog_views`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import torch
from torch import Tensor

from torchpi2.dmp import Trajectory
from torchpi2.robots import quadruped as qd
from torchpi2.robots.kinematics import KinematicChain, quat_rotate
from torchpi2.tasks import dog_views
from torchpi2.tasks.base import Task, theta_weight
from torchpi2.tasks.dog_seed import seed_behaviour, seed_dmp

if TYPE_CHECKING:
    from matplotlib.figure import Figure

GOAL = 0.6
"""Default nose-x target [m] of φ (beyond any jump found)."""
ROLL_THRESHOLD, YAW_THRESHOLD, ANGLE_WEIGHT = 0.3, 0.1, 100.0
TERMINAL_WEIGHT = 50000.0
A1, A2 = 1e-6, 1e-8
EXPLORED_WINDOW = (0.3, 0.8)
"""Time window [s] in which θ is explored (:meth:`Dog.exploration_std`): crouch, push, flight and
landing; the measurements that chose it: ``experiments/results/dog/candidates.md``."""
EXPLORED_JOINTS = ("hip_flex", "knee")
"""Joints explored (:meth:`Dog.exploration_std`); the abduction joints keep the seed's θ (zero)."""


def jump_cost(
    torso_rpy: Tensor,
    nose_x: Tensor,
    acceleration: Tensor,
    goal: float = GOAL,
    a1: float = A1,
) -> Tensor:
    """State cost of Section 5.4 per DMP time step, ``[..., T]`` (the θ term is the control cost).

    Args:
        torso_rpy: ``[..., T + H, 3]`` roll, pitch, yaw of the torso [rad] during the movement's
            ``T`` steps and the ``H ≥ 0`` steps of the hold after it.
        nose_x: ``[...]`` forward position of the nose at the end of the hold [m].
        acceleration: ``[..., T, d]`` DMP accelerations f [rad/s²].
        goal, a1: of r_t and φ (module docstring); φ's weight is :data:`TERMINAL_WEIGHT`.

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
    last = q[..., -1] + angles[..., T:].sum(-1) + TERMINAL_WEIGHT * (goal - nose_x).square()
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

    supports_dynamics_noise: ClassVar[bool] = False
    name: ClassVar[str] = "dog"
    default_noise_std: ClassVar[float] = 300.0  # experiments/results/dog/candidates.md
    default_updates: ClassVar[int] = 19  # 10 + 18 × 5 = 100 roll-outs
    default_rollouts: ClassVar[int] = 10
    default_reuse: ClassVar[int] = 5
    differentiable: ClassVar[bool] = False  # MuJoCo roll-outs: no gradient through the physics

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
        from torchpi2.robots import physics  # here: MuJoCo loads only for a dog that is built

        self.sim = physics.QuadrupedSim(physics.build_model(gap=gap), nthread=nthread)
        try:
            self.sim.substeps(dt)  # dt must be a multiple of the physics step
        except ValueError:
            self.sim.close()
            raise
        self.hold_steps = round(hold / dt)
        self.seed_jump = seed_behaviour(duration, dt, n_basis)
        self.dmp = seed_dmp(
            self.seed_jump.joint_positions[-1], duration, dt, n_basis, dtype=dtype, device=device
        )
        self.control_weight = theta_weight(0.5 * a2, self.dmp.dof, dtype, self.dmp.device)
        self.nose_start = float(self.sim.initial_nose_pos[0])
        self._chains: dict[str, KinematicChain] = {}

    def initial_theta(self) -> Tensor:
        """``[12, p]`` the DMP fit of the seed jump."""
        return self.seed_jump.theta.to(self.dmp.device, self.dmp.dtype, copy=True)

    def exploration_std(self, noise_std: float) -> Tensor:
        """``[T, 12]`` exploration std: ``noise_std`` on :data:`EXPLORED_JOINTS` during
        :data:`EXPLORED_WINDOW`, zero elsewhere.

        Noise before the crouch is integrated by the DMPs into every later step and tips the
        robot over long before it moves the push; noise on the abduction joints only rolls it.
        """
        start, end = EXPLORED_WINDOW
        kw = {"dtype": self.dmp.dtype, "device": self.dmp.device}
        times = self.dmp.times.to(**kw)
        steps = ((times >= start - 1e-9) & (times < end - 1e-9)).to(**kw)
        joints = torch.tensor([name.endswith(EXPLORED_JOINTS) for name in qd.JOINT_NAMES], **kw)
        return noise_std * steps[:, None] * joints

    def joint_names(self) -> list[str]:
        return list(qd.JOINT_NAMES)

    def close(self) -> None:
        """Stop MuJoCo's roll-out threads (the task cannot simulate afterwards)."""
        self.sim.close()

    def simulate(self, positions: Tensor) -> dict[str, Tensor]:
        """Run the physics on desired joint positions ``[..., T, 12]`` (the DMP positions), then
        hold the last pose.

        Returns the outputs of :meth:`~torchpi2.robots.physics.QuadrupedSim.rollout` over the
        ``T + H`` steps (``H`` = :attr:`hold_steps`) with the leading shape restored: CPU float64,
        ``time`` ``[T + H]``.
        """
        pos = positions.detach()
        lead = pos.shape[:-2]
        pos = pos.reshape(-1, *pos.shape[-2:])
        pos = torch.cat([pos, pos[:, -1:].expand(-1, self.hold_steps, -1)], dim=1)
        out = self.sim.rollout(pos, control_dt=self.dmp.dt)
        return {k: v if k == "time" else v.reshape(*lead, *v.shape[1:]) for k, v in out.items()}

    def cost(self, trajectory: Trajectory) -> Tensor:
        out = self.simulate(trajectory.position)
        kw = {"device": self.dmp.device, "dtype": self.dmp.dtype}
        return jump_cost(
            out["torso_rpy"].to(**kw),
            out["nose_pos"][..., -1, 0].to(**kw),
            trajectory.acceleration,
            self.goal,
            self.a1,
        )

    # ---------------------------------------------------------------- outcome

    def frame_chain(self, frames: Sequence[str]) -> KinematicChain:
        """A float64 CPU chain of the quadruped for ``frames`` (cached)."""
        key = ",".join(frames)
        if key not in self._chains:
            self._chains[key] = KinematicChain(qd.URDF_PATH, frames, dtype=torch.float64)
        return self._chains[key]

    def world_points(self, state: Mapping[str, Tensor], frames: Sequence[str]) -> Tensor:
        """World positions ``[..., F, 3]`` of links for simulated states ``state`` (any
        leading shape ``[...]`` of ``joint_pos``, ``torso_pos`` and ``torso_quat``)."""
        local = self.frame_chain(frames).positions(state["joint_pos"])
        quat = state["torso_quat"][..., None, :].expand(*local.shape[:-1], 4)
        return state["torso_pos"][..., None, :] + quat_rotate(quat, local)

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
            return self.outcome(self.simulate(self.rollout(theta.unsqueeze(-3)).position))

    def describe(self) -> dict[str, float | int | str]:
        return {
            **super().describe(),
            "goal": self.goal,
            "gap": self.gap,
            "hold": self.hold_steps * self.dmp.dt,
        }

    def sim_index(self, t: float) -> int:
        """Index of the simulated state at time ``t`` [s] (movement and hold)."""
        i = round(t / self.dmp.dt) - 1
        if not 0 <= i < self.dmp.n_steps + self.hold_steps:
            raise ValueError(f"time {t} s is outside the roll-out and its hold")
        return i

    # ------------------------------------------------------------- pictures

    def figure(self, trajectories: Mapping[str, Trajectory], into: Figure | None = None) -> Figure:
        """Nose x and torso height against time, and a side view of the final poses (always a
        new figure: ``into`` is ignored)."""
        del into
        return dog_views.jump_figure(self, trajectories)

    def frames(
        self,
        trajectory: Trajectory,
        times: Sequence[float],
        height: int = 240,
        width: int = 320,
        renderer: str = "auto",
    ) -> np.ndarray:
        """Images ``[N, height, width, 3]`` uint8 of one roll-out at ``times`` [s]
        (:func:`torchpi2.tasks.dog_views.frames`)."""
        return dog_views.frames(self, trajectory, times, height, width, renderer)
