"""Any Gymnasium MuJoCo environment as a task: ``--task gym --env Reacher-v5``.

One DMP per actuated joint (:class:`~torchpi2.tasks.gym_env.JointLayout` order), 10 basis
functions each, as long as an episode: ``T = max_episode_steps`` steps of ``env.dt``. The DMPs
start at the model's initial posture, their goal too (the resting seed, θ = 0, holds it), with
amplitude 1 rad (or 1 m) on every joint, so the forcing term reaches every joint although start
and goal coincide. The forcing term is not gated by the phase x (``phase_gated=False``): with
eq. 31's gate it fades to 1.6 % by the end of the episode and the arm returns to its start, so a
reach could hold its target only for the middle of the episode (measured with PI² in
``experiments/results/gym_noise.md``). θ_j / (α_z β_z) is then the posture offset [rad] basis
function j holds, whenever it is active.

Run ``r`` adds its own reset posture, so joint ``j`` is driven to
``q*_j(t) = q_reset,j + y_j(t) - y₀,j`` with velocity ``ẏ_j(t)``, tracked by the servo of
:mod:`torchpi2.tasks.gym_env` (a computed-torque PD law on the env's torque actions; its gains
and why there).
DMP state ``i`` (time ``(i + 1) dt``) is the target during env step ``i``.

Cost: the env's own per-step reward, negated, ``q_t = -r_t``; no terminal cost and no θ control
cost (an env's reward carries its own, e.g. Reacher's ‖a‖²), so the noiseless cost of a run is
minus its episode return.

Runs: run ``r`` of a batch (the first dimension of the parameters) resets with seed
``env_seed + r`` for every roll-out of the whole learning: the same target for every roll-out of a
run, another target for each run.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
import torch
from torch import Tensor

from torchpi2.dmp import DMP, Trajectory
from torchpi2.options import NON_NEGATIVE_INT, POSITIVE_INT, Option
from torchpi2.tasks.base import Task

N_BASIS = 10
FRAMES = 4
"""MuJoCo frames logged per roll-out (evenly over the episode)."""


def _gym_env() -> Any:
    """:mod:`torchpi2.tasks.gym_env`, or a one-line error naming the extra to install."""
    try:
        return importlib.import_module("torchpi2.tasks.gym_env")
    except ImportError as err:
        raise ValueError(
            f"task 'gym' needs Gymnasium with MuJoCo ({err}): pip install 'torchpi2[gym]'"
        ) from None


class GymTask(Task):
    """A Gymnasium MuJoCo env's episode as the cost of joint DMPs (module docstring).

    Args:
        env: a registered Gymnasium id of an env built on ``MujocoEnv`` whose actuators drive
            hinge or slide joints (``"Reacher-v5"``, ``"Pusher-v5"``, your own).
        env_seed: run ``r`` resets the env with seed ``env_seed + r``.
        workers: envs stepped at once; more than one runs each in its own process.
        n_basis: basis functions per joint.
        env_kwargs: keyword arguments of ``gymnasium.make`` (Python only).
        phase_gated: fade the forcing term with the phase as eq. 31 does (Python only; see the
            module docstring for why not by default).
        dtype, device: of the DMPs and the costs (the env runs in NumPy on the CPU).
    """

    supports_dynamics_noise: ClassVar[bool] = False
    name: ClassVar[str] = "gym"
    default_noise_std: ClassVar[float] = 20.0
    """Chosen for PI² on Reacher-v5 on env seeds 100-109, not the reported 0-9
    (``experiments/gym_table.py --only noise``, ``experiments/results/gym_noise.md``)."""
    default_updates: ClassVar[int] = 100
    default_rollouts: ClassVar[int] = 10
    default_reuse: ClassVar[int] = 5
    differentiable: ClassVar[bool] = False  # the env's physics and reward are not torch
    options: ClassVar[tuple[Option, ...]] = (
        Option(
            "env",
            str,
            "the Gymnasium id of a MuJoCo env with joint actuators, e.g. Reacher-v5",
            metavar="ID",
        ),
        Option(
            "env_seed",
            int,
            "run r resets the env with seed ENV_SEED + r, for all its roll-outs",
            check=NON_NEGATIVE_INT,
        ),
        Option(
            "workers",
            int,
            "envs stepped at once, each in its own process when more than one",
            check=POSITIVE_INT,
            metavar="N",
        ),
    )

    def __init__(
        self,
        env: str | None = None,
        env_seed: int = 0,
        workers: int = 1,
        n_basis: int = N_BASIS,
        env_kwargs: Mapping[str, Any] | None = None,
        phase_gated: bool = False,
        dtype: torch.dtype = torch.float64,
        device: torch.device | str = "cpu",
    ) -> None:
        if env is None:
            raise ValueError("task 'gym' needs --env ID, a Gymnasium env id such as Reacher-v5")
        if not (isinstance(workers, int) and workers >= 1):
            raise ValueError(f"workers must be a positive integer, got {workers}")
        if not (isinstance(env_seed, int) and env_seed >= 0):
            raise ValueError(f"env_seed must be a non-negative integer, got {env_seed}")
        ge = _gym_env()
        self.env_id, self.env_seed, self.workers = env, env_seed, workers
        self.env_kwargs = dict(env_kwargs or {})
        self.local = ge.make_env(env, **self.env_kwargs)
        self.layout = ge.JointLayout(self.local, env)
        spec = self.local.spec
        steps = None if spec is None else spec.max_episode_steps
        if not steps:
            self.local.close()
            raise ValueError(f"Gymnasium env {env!r} has no max_episode_steps (no episode length)")
        dt = float(self.local.unwrapped.dt)
        y0 = self.local.unwrapped.init_qpos[self.layout.qpos]
        kw = {"dtype": dtype, "device": device}
        self.dmp = DMP(
            torch.as_tensor(y0, **kw),
            torch.as_tensor(y0, **kw),
            duration=steps * dt,
            dt=dt,
            n_basis=n_basis,
            amplitude=torch.ones(len(y0), **kw),
            phase_gated=phase_gated,
            **kw,
        )
        self.control_weight = torch.zeros(self.dmp.dof, **kw)
        self.runner = ge.EpisodeRunner(env, self.env_kwargs, workers, self.dmp.n_steps)
        self._postures: dict[int, np.ndarray] = {}
        self.renderer = ge.FrameRenderer(env, self.env_kwargs)

    def initial_theta(self) -> Tensor:
        """``[d, p]`` zeros: the resting seed, which holds the initial posture."""
        dmp = self.dmp
        return torch.zeros(dmp.dof, dmp.n_basis, dtype=dmp.dtype, device=dmp.device)

    def close(self) -> None:
        """Stop the worker processes (the task cannot run episodes afterwards)."""
        self.runner.close()
        self.renderer.close()
        self.local.close()

    def joint_names(self) -> list[str]:
        return list(self.layout.names)

    def reset_postures(self, runs: int) -> Tensor:
        """``[runs, d]`` actuated joint positions after the reset of each run."""
        ge = _gym_env()
        rows = []
        for r in range(runs):
            seed = self.env_seed + r
            if seed not in self._postures:
                self._postures[seed] = ge.reset_posture(self.local, self.layout, seed)
            rows.append(self._postures[seed])
        return torch.as_tensor(np.stack(rows), dtype=self.dmp.dtype, device=self.dmp.device)

    def targets(self, trajectory: Trajectory) -> tuple[list[int], np.ndarray]:
        """Reset seeds ``[B]`` and joint targets ``[B, T, 2 d]`` (q*, q̇*) of roll-outs
        ``[R, ..., T, d]`` (run first; ``[T, d]`` is run 0), flattened in row-major order."""
        position, velocity = trajectory.position.detach(), trajectory.velocity.detach()
        if position.dim() == 2:
            position, velocity = position[None], velocity[None]
        lead = position.shape[:-2]
        offset = self.reset_postures(lead[0]) - self.dmp.y0  # [R, d]
        offset = offset.reshape(lead[0], *[1] * (len(lead) - 1), 1, self.dmp.dof)
        target = torch.cat([position + offset, velocity], dim=-1)
        target = target.reshape(-1, self.dmp.n_steps, 2 * self.dmp.dof)
        per_run = math.prod(lead[1:])
        seeds = [self.env_seed + r for r in range(lead[0]) for _ in range(per_run)]
        return seeds, target.cpu().numpy()

    def cost(self, trajectory: Trajectory) -> Tensor:
        """``[..., T]`` minus the env's reward at each step (``[R, ..., T, d]``, run first)."""
        seeds, target = self.targets(trajectory)
        rewards = self.runner.run(seeds, target)
        shape = trajectory.position.shape[:-1]
        kw = {"dtype": self.dmp.dtype, "device": self.dmp.device}
        return -torch.as_tensor(rewards, **kw).reshape(shape)

    def joint_trajectory(self, theta: Tensor) -> Trajectory:
        """Noiseless joint trajectories ``[R, T, d]`` of ``theta [R, d, p]`` from each run's
        reset posture (what the servo is asked to track)."""
        out = self.rollout(theta[:, None])
        offset = (self.reset_postures(theta.shape[0]) - self.dmp.y0)[:, None]
        return Trajectory(out.position + offset, out.velocity, out.acceleration)

    def log_reward(self, costs: Tensor) -> Tensor:
        """PoWER's probability-like reward: log r̃ = -h (q - min) / (max - min) over each run's
        roll-outs and steps ``[R, K, T]``, h = 10 (PI²'s constant, Section 5); an env's reward
        has no scale torchpi2 could know."""
        lo = costs.amin(dim=(-2, -1), keepdim=True)
        span = (costs.amax(dim=(-2, -1), keepdim=True) - lo).clamp_min(1e-12)
        return -10.0 * (costs - lo) / span

    def scalars(self, cost: Tensor) -> dict[str, float]:
        """The episode return (minus the noiseless cost, the task has no θ cost)."""
        return {"charts/episode_return": float(-cost.mean())}

    def views(self, trajectories: Mapping[str, Trajectory]) -> dict[str, np.ndarray]:
        """MuJoCo frames of run 0 per label: one ``[H, FRAMES·W, 3]`` strip at evenly spaced
        steps (none, after a one-line warning, where OpenGL is missing)."""
        T = self.dmp.n_steps
        at = sorted({round(i * (T - 1) / (FRAMES - 1)) for i in range(FRAMES)})
        images = {}
        for label, trajectory in trajectories.items():
            seeds, target = self.targets(trajectory)
            frames = self.renderer(seeds[0], target[0], at)
            if frames is None:
                return {}
            images[label] = np.concatenate(list(frames), axis=1)
        return images

    def describe(self) -> dict[str, float | int | str]:
        return {
            **super().describe(),
            "env": self.env_id,
            "env_seed": self.env_seed,
            "workers": self.workers,
            "servo": "native" if self.layout.native else "pd",
        }
