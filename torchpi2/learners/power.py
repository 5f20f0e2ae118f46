"""PoWER, Policy learning by Weighting Exploration with the Returns (Section 4.2.4)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar

import torch
from torch import Tensor

from torchpi2.dmp import DMP
from torchpi2.learners.core import UpdateError, cost_to_go, projection_coefficients
from torchpi2.learners.learner import TaskDefaults
from torchpi2.learners.sampling import SamplingLearner

TEMPERATURES = (1e2, 1e3, 1e4)
"""The protocol's grid of the via-point reward temperature λ in r̃ = exp(-r/λ)."""
LogReward = Callable[[Tensor], Tensor]
"""``state costs q [..., T] -> log r̃ [..., T]``, log of a probability-like reward (-inf for 0)."""


class PoWER(SamplingLearner):
    """δθ = (Σ_k Σ_i R̃_i,k W_i)⁻¹ Σ_k Σ_i R̃_i,k W_i ε_i,k, W_i = g_i g_iᵀ / g_iᵀ g_i.

    R̃_i = Σ_{j≥i} r̃_j is the reward-to-go of the task's transformed reward r̃ (e.g.
    exp(-r / λ)), which must behave like an improper probability: PoWER needs a task that defines
    one (``log_reward``) and refuses others. Importance sampling over the best roll-outs seen so
    far is roll-out reuse: with ``reuse = k`` the k best roll-outs (lowest cost) are kept and
    their noise re-expressed relative to the current θ. The update is invariant to scaling r̃, so
    r̃ is computed as exp(log r̃ - max log r̃) per run, which cannot underflow to all zeros.
    Directions of θ that no weighted basis vector reaches (eigenvalues of the weighted matrix
    below 1e-10 of its largest) get no update: there is no information about them.
    """

    name: ClassVar[str] = "power"

    @classmethod
    def unsuitable(cls, task: TaskDefaults) -> str | None:
        if task.log_reward is None:
            return (
                "needs a task whose reward behaves like an improper probability (a task with "
                f"log_reward, such as viapoint's exp(-r/λ)); task {task.name!r} defines none"
            )
        return None

    @classmethod
    def task_inputs(cls, task: Any) -> dict[str, Any]:
        """The task's ``log_reward``."""
        return {"log_reward": task.log_reward}

    @classmethod
    def search_space(cls, per_update: int) -> list[dict[str, Any]]:
        """The sampling learners' grid, each point at every temperature of :data:`TEMPERATURES`."""
        return [
            {**point, "temperature": temperature}
            for point in super().search_space(per_update)
            for temperature in TEMPERATURES
        ]

    def __init__(
        self,
        dmp: DMP,
        theta: Tensor,
        *,
        log_reward: LogReward | None = None,
        **kwargs: Any,
    ) -> None:
        if log_reward is None:
            raise ValueError(
                "power needs a task whose reward behaves like an improper probability "
                "(a task with log_reward, such as viapoint's exp(-r/λ)); this one defines none"
            )
        super().__init__(dmp, theta, **kwargs)
        self.log_reward = log_reward

    def _delta(
        self, noise: Tensor, costs: Tensor, immediate: Tensor
    ) -> tuple[Tensor, dict[str, float]]:
        basis = self.dmp.basis  # [T, p]
        log_r = self.log_reward(costs)  # [R, K, T]
        top = log_r.flatten(1).max(1).values[:, None, None]
        if not bool(torch.isfinite(top).all()):
            raise UpdateError("power: every transformed reward is zero; theta left unchanged")
        reward_to_go = cost_to_go(torch.exp(log_r - top))  # [R, K, T]
        weight = reward_to_go.sum(1)  # [R, T]
        outer = basis[:, :, None] * basis[:, None, :] / basis.square().sum(-1)[:, None, None]
        A = torch.einsum("rt,tpq->rpq", weight, outer)  # [R, p, p], the same for every DOF
        # Σ_k Σ_i R̃ W_i ε_i = Σ_i g_i Σ_k R̃ c_i with W_i ε_i = c_i g_i.
        c = projection_coefficients(noise, basis)  # [R, K, T, d]
        b = torch.einsum("rktd,tp->rdp", reward_to_go[..., None] * c, basis)
        values, vectors = torch.linalg.eigh(A)
        keep = values > 1e-10 * values[:, -1:]
        inverse = torch.where(keep, 1.0 / torch.where(keep, values, torch.ones_like(values)), 0.0)
        A_inv = (vectors * inverse[:, None, :]) @ vectors.mT  # [R, p, p]
        delta = b @ A_inv  # A is symmetric: (A⁻¹ b_d)ᵀ = b_dᵀ A⁻¹
        return delta, {"learner/supported_directions": float(keep.sum(-1).float().mean())}
