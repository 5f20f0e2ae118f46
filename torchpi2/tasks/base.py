"""The task interface: a DMP set-up plus a cost on roll-outs.

A task owns its DMPs (start, goal, duration, basis functions) and turns roll-outs into the
state-dependent cost of every time step ``q [..., T]``, with the terminal cost φ added on the last
step. The control cost ½ Σ_d r_d θ_dᵀθ_d per step is declared by :attr:`Task.control_weight` and
added by the learners (it depends on θ, not on the roll-out).

Units. θ is in the units of the forcing term (rad/s² before the speed factor). A DMP fitted to a
minimum-jerk movement has θ of a few hundred, because the forcing term must cancel the spring's
initial pull α_z β_z (g - y₀). Costs on θ are therefore written on θ / α_z β_z, the forcing term as
a fraction of that pull (:data:`THETA_SCALE`); this keeps the paper's weights (e.g. 5000 θᵀθ)
with costs of the paper's order. The paper does not say how it scaled θ.

Costs are summed over time steps without a dt factor ("dt was absorbed as a constant multiplier in
the cost terms", Table 2).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import torch
from torch import Tensor

from torchpi2.dmp import ALPHA_Z, BETA_Z, DMP, Trajectory
from torchpi2.held import HeldParams
from torchpi2.options import Option

if TYPE_CHECKING:
    from matplotlib.figure import Figure

THETA_SCALE = ALPHA_Z * BETA_Z
"""θ is divided by this (the spring gain, 156.25) wherever a cost penalises θ."""
EVALUATION_ROLLOUTS = 10
"""Noisy roll-outs whose mean cost is a θ's cost on a task with dynamics noise."""
EVALUATION_SEED = 20100101
"""Seed of the fixed noise of those roll-outs: every θ is measured on the same draws (common
random numbers), so the learning curve is a function of θ, not of the evaluation's luck."""


class Task(ABC):
    """A learning problem on DMP roll-outs.

    Subclasses set :attr:`dmp` and :attr:`control_weight` in ``__init__`` and implement
    :meth:`cost`. Calling the task maps parameters to state costs, which is the ``objective`` a
    :class:`~torchpi2.learners.Learner` expects.
    """

    name: ClassVar[str]
    default_noise_std: ClassVar[float]
    """Exploration std (θ units) used when none is given."""
    default_updates: ClassVar[int] = 100
    default_rollouts: ClassVar[int] = 15
    default_reuse: ClassVar[int] = 0
    differentiable: ClassVar[bool] = True
    """Whether the cost is a differentiable torch function of θ (the ``backprop`` learner needs
    it); False for a task whose roll-outs leave torch, such as a physics simulation."""
    options: ClassVar[tuple[Option, ...]] = ()
    """The constructor keywords that are ``train.py`` flags, each with its type, help and check
    (the default is the constructor's); see :mod:`torchpi2.options`."""

    dmp: DMP
    control_weight: Tensor
    """``[d]`` r_d of the control cost ½ r_d θ_dᵀθ_d per time step."""

    takes_held_params: ClassVar[bool] = True
    """A task rolls out compact :class:`~torchpi2.held.HeldParams` (see ``Objective``)."""

    log_reward: Callable[[Tensor], Tensor] | None = None
    """Tasks whose reward can act as an improper probability (for PoWER) define
    ``log_reward(q [..., T]) -> log r̃ [..., T]``; ``None`` for the others."""

    @classmethod
    def tuning_dof(cls, options: Mapping[str, object]) -> int | None:
        """The d whose tuned settings a task built with ``options`` uses (``None``: the task has
        one set of settings, not one per d)."""
        return None

    def initial_theta(self) -> Tensor:
        """``[d, p]`` θ imitating a minimum-jerk movement from start to goal."""
        return self.dmp.fit_minimum_jerk()

    def rollout(self, params: Tensor | HeldParams, noise: Tensor | None = None) -> Trajectory:
        """Roll out ``[..., T or 1, d, p]`` parameters (or :class:`~torchpi2.held.HeldParams`);
        trajectories ``[..., T, d]``; ``noise`` as :meth:`torchpi2.dmp.DMP.rollout`'s."""
        return self.dmp.rollout(params, noise)

    @abstractmethod
    def cost(self, trajectory: Trajectory) -> Tensor:
        """``[..., T]`` state cost per time step, terminal cost included on the last step.

        For a task with its own simulator (``dog``, ``gym``) ``trajectory`` is the desired joint
        motion, and the cost runs the simulation of it (its outcome is what is costed)."""

    dynamics_noise: float = 0.0
    """S of the stochastic system dẏ = ÿ dt + S dW on every DOF (:meth:`add_dynamics_noise`)."""
    supports_dynamics_noise: ClassVar[bool] = True
    """False for a task whose roll-outs are not the DMP's (a simulator)."""
    _noise_generator: torch.Generator | None = None

    def add_dynamics_noise(self, std: float, generator: torch.Generator) -> None:
        """Make every roll-out of :meth:`__call__` stochastic: Brownian noise of std ``std``
        per √s on each DOF's acceleration, drawn from ``generator`` (the job's, so a checkpoint
        resumes it), fresh for every roll-out. :meth:`expected_cost` then averages
        :data:`EVALUATION_ROLLOUTS` roll-outs on fixed draws.

        Raises:
            ValueError: the task cannot take it, or ``std`` is negative or not finite.
        """
        if not self.supports_dynamics_noise:
            raise ValueError(f"task {self.name!r} does not roll out DMPs; it has no dynamics noise")
        if not math.isfinite(std) or std < 0:
            raise ValueError(f"the noise std must be finite and non-negative, got {std}")
        self.dynamics_noise, self._noise_generator = float(std), generator

    def _noisy_rollout(self, params: Tensor | HeldParams, generator: torch.Generator) -> Trajectory:
        batch = params.batch_shape if isinstance(params, HeldParams) else params.shape[:-3]
        d = self.dmp
        xi = torch.randn(
            (*batch, d.n_steps, d.dof), generator=generator, dtype=d.dtype, device=d.device
        )
        return self.rollout(params, self.dynamics_noise * xi)

    def __call__(self, params: Tensor | HeldParams) -> Tensor:
        if not self.dynamics_noise:
            return self.cost(self.rollout(params))
        return self.cost(self._noisy_rollout(params, self._noise_generator))

    def expected_cost(self, params: Tensor) -> Tensor:
        """``[R, 1, T]`` state costs of ``params [R, 1, 1, d, p]`` (one θ per run): the
        noiseless cost, or with dynamics noise the mean over :data:`EVALUATION_ROLLOUTS`
        roll-outs on the same fixed draws for every call."""
        if not self.dynamics_noise:
            return self(params)
        fixed = torch.Generator(device=self.dmp.device).manual_seed(EVALUATION_SEED)
        many = params.expand(params.shape[0], EVALUATION_ROLLOUTS, *params.shape[2:])
        return self.cost(self._noisy_rollout(many, fixed)).mean(1, keepdim=True)

    def exploration_std(self, noise_std: float) -> float | Tensor:
        """The learners' exploration std for a ``--noise-std`` of ``noise_std``: the number
        itself, or, for a task that explores only where it matters, ``[T, d]`` per time step and
        DOF."""
        return noise_std

    def describe(self) -> dict[str, float | int | str]:
        """The task's parameters, for logging."""
        return {
            "task": self.name,
            "dof": self.dmp.dof,
            "n_basis": self.dmp.n_basis,
            "duration": self.dmp.duration,
            "dt": self.dmp.dt,
        }

    def joint_names(self) -> list[str]:
        """``[d]`` names of the DOFs (``dof0``, ... unless the task knows better)."""
        return [f"dof{i}" for i in range(self.dmp.dof)]

    def joint_trajectory(self, theta: Tensor) -> Trajectory:
        """Noiseless joint trajectories ``[R, T, d]`` of ``theta [R, d, p]``, the movement a
        robot is sent (:mod:`torchpi2.export`)."""
        return self.rollout(theta[:, None])

    def scalars(self, cost: Tensor) -> dict[str, float]:
        """Task-specific scalars to log after an update, from the noiseless cost ``[R]``."""
        return {}

    def views(self, trajectories: Mapping[str, Trajectory]) -> dict[str, np.ndarray]:
        """Images ``[H, W, 3]`` uint8 per label of single roll-outs (e.g. simulator frames);
        none by default."""
        return {}

    def markers(self) -> list[tuple[float, float]]:
        """(time, position) points to draw on trajectory plots, e.g. via-points."""
        return []

    def figure(self, trajectories: Mapping[str, Trajectory], into: Figure | None = None) -> Figure:
        """A figure of single roll-outs (label → trajectories ``[T, d]``), e.g. initial vs now.

        ``into``: the figure of the previous call, which may be redrawn instead of a new one
        (see :func:`~torchpi2.plots.trajectory_figure`); a task whose figure cannot ignores it.
        """
        from torchpi2.plots import trajectory_figure

        return trajectory_figure(self.dmp.times, trajectories, self.markers(), into=into)

    def time_index(self, t: float) -> int:
        """Index of the recorded state at time ``t`` seconds (states are at ``(i + 1) dt``)."""
        if not math.isfinite(t) or not 0 <= t <= self.dmp.duration + self.dmp.dt:
            raise ValueError(f"time {t} s is outside the movement (0, {self.dmp.duration}] s")
        i = round(t / self.dmp.dt) - 1
        if not 0 <= i < self.dmp.n_steps:
            raise ValueError(f"time {t} s is outside the movement (0, {self.dmp.duration}] s")
        return i


def theta_weight(weight: float, dof: int, dtype: torch.dtype, device: torch.device) -> Tensor:
    """Control weight r ``[dof]`` for a penalty ``weight · (θ/THETA_SCALE)ᵀ(θ/THETA_SCALE)``."""
    return torch.full((dof,), 2.0 * weight / THETA_SCALE**2, dtype=dtype, device=device)
