"""The ask/tell ``Learner`` base class shared by PI² and the comparison learners.

Shapes used throughout: ``R`` independent runs (seeds) learned at once, ``K`` roll-outs per update,
``T`` time steps, ``d`` DOFs, ``p`` basis functions per DOF.

A learner sees only the DMP set (for its basis functions), parameter tensors and costs. The
objective it optimises is a callable ``objective(params[R, K, T or 1, d, p]) -> q[R, K, T]`` giving
the state-dependent cost of each time step, with the terminal cost φ added to the last step. The
control cost ½ Σ_d r_d θ_dᵀθ_d per time step is added here, from ``control_weight`` ``r`` ``[d]``,
so every learner sees the same total cost

    J = Σ_t q_t + Σ_t ½ Σ_d r_d θ_dᵀ θ_d .
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import torch
from torch import Tensor

from torchpi2.dmp import DMP
from torchpi2.learners.exploration import NoiseSampler

Objective = Callable[[Tensor], Tensor]
"""``params [R, K, T or 1, d, p] -> state costs q [R, K, T]`` (terminal cost on the last step)."""


class MetricsSink(Protocol):
    """Where a learner records its metrics (see :mod:`torchpi2.logging`)."""

    def log_scalars(self, scalars: dict[str, float], step: int) -> None: ...


class UpdateError(ValueError):
    """An update could not be computed from these roll-outs; the learner's state is unchanged."""


class NonFiniteCostError(UpdateError):
    """A roll-out returned a NaN or infinite cost; the learner's state is unchanged."""


@dataclass(frozen=True)
class Exploration:
    """The roll-outs a learner asks for.

    Attributes:
        params: ``[R, K, T, d, p]`` parameters θ + ε_t to roll out.
        noise: ``[R, K, T, d, p]`` their exploration noise ε_t.
    """

    params: Tensor
    noise: Tensor


def control_cost(params: Tensor, weight: Tensor) -> Tensor:
    """Quadratic control cost ½ Σ_d r_d θ_dᵀθ_d.

    Args:
        params: ``[..., d, p]`` parameters.
        weight: ``[d]`` control-cost weight r_d per DOF.

    Returns:
        ``[...]`` cost.
    """
    return 0.5 * (params.square().sum(-1) * weight).sum(-1)


def projection_coefficients(noise: Tensor, basis: Tensor) -> Tensor:
    """c_t = g_tᵀ ε_t / g_tᵀ g_t, so that M_t ε_t = c_t g_t (M_t = g_t g_tᵀ / g_tᵀ g_t, R ∝ I).

    Args:
        noise: ``[..., T, d, p]``.
        basis: ``[T, p]`` basis vectors g_t (their scale per DOF cancels in M_t).

    Returns:
        ``[..., T, d]``.
    """
    return (noise @ basis[:, :, None])[..., 0] / basis.square().sum(-1)[:, None]


def projected_noise(noise: Tensor, basis: Tensor) -> Tensor:
    """M_t ε_t ``[..., T, d, p]`` (see :func:`projection_coefficients`)."""
    return projection_coefficients(noise, basis)[..., None] * basis[:, None, :]


def cost_to_go(costs: Tensor) -> Tensor:
    """S_i = Σ_{j≥i} c_j along the last dimension: ``[..., T] -> [..., T]``."""
    return costs.flip(-1).cumsum(-1).flip(-1)


class Learner(ABC):
    """Ask/tell optimiser of DMP shape parameters θ ``[R, d, p]``.

    Subclasses implement :meth:`_delta` (one update from noise and costs). The base class owns
    exploration, cost bookkeeping, roll-out reuse, the noiseless evaluation, the learning loop,
    metrics and checkpoints.

    Args:
        dmp: the DMP set (its basis functions and time steps).
        theta: initial parameters ``[d, p]`` or ``[R, d, p]`` (R runs).
        rollouts: roll-outs per update ``K``.
        noise_std: exploration standard deviation in θ units, a float or ``[d]``.
        control_weight: control-cost weight r_d, a float or ``[d]`` (see module docstring).
        exploration: ``"active"`` (noise on the most active basis function) or ``"constant"``.
        anneal_updates: if set, the noise std falls linearly to ``anneal_min`` times its initial
            value over this many updates and stays there.
        anneal_min: final fraction of the noise std when annealing.
        reuse: keep the best ``reuse`` roll-outs of the previous update (Section 5.4), so after the
            first update only ``rollouts - reuse`` new roll-outs are run per update.
    """

    name: ClassVar[str] = "learner"
    min_rollouts: ClassVar[int] = 2
    supports_reuse: ClassVar[bool] = True
    uses_log_reward: ClassVar[bool] = False
    """True for learners that need the task's probability-like reward (``log_reward=``)."""
    default_exploration: ClassVar[str] = "active"
    """The exploration mode ``train.py`` uses when none is given."""
    default_noise: ClassVar[float | None] = None
    """Exploration std ``train.py`` uses for every task when none is given and none is tuned
    (None: the task's)."""

    def __init__(
        self,
        dmp: DMP,
        theta: Tensor,
        *,
        rollouts: int = 15,
        noise_std: float | Tensor = 1.0,
        control_weight: float | Tensor = 0.0,
        exploration: str = "active",
        anneal_updates: int | None = None,
        anneal_min: float = 0.1,
        reuse: int = 0,
    ) -> None:
        kw = {"dtype": dmp.dtype, "device": dmp.device}
        theta = torch.as_tensor(theta, **kw)
        if theta.dim() == 2:
            theta = theta.unsqueeze(0)
        if theta.dim() != 3 or theta.shape[1:] != (dmp.dof, dmp.n_basis):
            raise ValueError(
                f"theta must be [d={dmp.dof}, p={dmp.n_basis}] or [R, d, p], "
                f"got {tuple(theta.shape)}"
            )
        std = torch.as_tensor(noise_std, **kw).expand(dmp.dof).clone()
        if not bool(torch.isfinite(std).all()) or bool((std <= 0).any()):
            raise ValueError(f"noise std must be positive and finite, got {noise_std}")
        needed, why = self.required_rollouts(dmp)
        if rollouts < needed:
            raise ValueError(
                f"{self.name} needs at least {needed} roll-outs per update{why}, got {rollouts}"
            )
        if reuse and not self.supports_reuse:
            raise ValueError(
                f"{self.name} does not support roll-out reuse (its updates are on-policy)"
            )
        if not 0 <= reuse < rollouts:
            raise ValueError(
                f"reuse must be in [0, rollouts), got {reuse} with rollouts={rollouts}"
            )
        if anneal_updates is not None and anneal_updates < 1:
            raise ValueError(f"anneal_updates must be at least 1, got {anneal_updates}")
        if not 0 < anneal_min <= 1:
            raise ValueError(f"anneal_min must be in (0, 1], got {anneal_min}")
        weight = torch.as_tensor(control_weight, **kw).expand(dmp.dof).clone()
        if bool((weight < 0).any()):
            raise ValueError(f"control weight must be non-negative, got {control_weight}")
        self.dmp = dmp
        self.theta = theta.clone()
        self.rollouts, self.reuse = int(rollouts), int(reuse)
        self.noise_std, self.control_weight = std, weight
        self.anneal_updates, self.anneal_min = anneal_updates, float(anneal_min)
        self.sampler = NoiseSampler(dmp, exploration)
        self.updates = 0
        self.rollouts_done = 0
        self._kept: tuple[Tensor, Tensor] | None = None  # (params [R,k,T,d,p], q [R,k,T])

    def required_rollouts(self, dmp: DMP) -> tuple[int, str]:
        """Fewest roll-outs per update this learner works with, and why (for the error)."""
        del dmp
        return self.min_rollouts, ""

    # ----------------------------------------------------------------- ask / tell

    @property
    def runs(self) -> int:
        return self.theta.shape[0]

    def current_std(self) -> Tensor:
        """``[d]`` exploration std of the next update (after annealing)."""
        if self.anneal_updates is None:
            return self.noise_std
        frac = max(self.anneal_min, 1.0 - self.updates / self.anneal_updates)
        return self.noise_std * frac

    def ask(self, generator: torch.Generator) -> Exploration:
        """Draw the new roll-outs of the next update: ``K`` at first, ``K - reuse`` after."""
        k = self.rollouts if self._kept is None else self.rollouts - self.reuse
        noise = self.sampler.sample((self.runs, k), self.current_std(), generator)
        return Exploration(self.theta[:, None, None] + noise, noise)

    def tell(self, rollouts: Exploration, costs: Tensor) -> dict[str, float]:
        """Update θ from the costs of the asked roll-outs.

        Args:
            rollouts: what :meth:`ask` returned.
            costs: ``[R, K, T]`` state costs q of each roll-out and time step.

        Returns:
            Metrics of this update (floats, averaged over runs).

        Raises:
            NonFiniteCostError: a cost is NaN or infinite; nothing is changed.
        """
        expected = rollouts.noise.shape[:3]
        if costs.shape != expected:
            raise ValueError(f"costs must be [R, K, T] = {list(expected)}, got {list(costs.shape)}")
        bad = ~torch.isfinite(costs)
        if bool(bad.any()):
            r, k, t = (int(i) for i in bad.nonzero()[0])
            raise NonFiniteCostError(
                f"cost of roll-out {k} (run {r}) is {float(costs[r, k, t])} at time step {t} "
                f"(t = {float(self.dmp.times[t]):.3f} s); theta left unchanged"
            )
        std = self.current_std()
        noise, q = rollouts.noise, costs
        if self._kept is not None:
            kept_params, kept_q = self._kept
            noise = torch.cat([kept_params - self.theta[:, None, None], noise], dim=1)
            q = torch.cat([kept_q, q], dim=1)
        step = self.step_costs(noise, q)  # [R, K, T] immediate cost of each roll-out as run
        totals = step.sum(-1)  # [R, K]
        delta, metrics = self._delta(noise, q, step)
        if self.reuse:
            best = totals.argsort(dim=1)[:, : self.reuse]
            pick = best[:, :, None, None, None].expand(-1, -1, *noise.shape[2:])
            kept_q = q.gather(1, best[..., None].expand(-1, -1, q.shape[-1]))
            self._kept = (self.theta[:, None, None] + noise.gather(1, pick), kept_q)
        self.theta = self.theta + delta
        self.updates += 1
        self.rollouts_done += rollouts.noise.shape[1]
        metrics.update(
            {
                "charts/rollout_cost_mean": float(totals.mean()),
                "charts/rollout_cost_min": float(totals.min(1).values.mean()),
                "charts/rollout_cost_max": float(totals.max(1).values.mean()),
                "charts/noise_std": float(std.mean()),
                "learner/update_norm": float(delta.flatten(1).norm(dim=1).mean()),
            }
        )
        return metrics

    @abstractmethod
    def _delta(
        self, noise: Tensor, costs: Tensor, step_costs: Tensor
    ) -> tuple[Tensor, dict[str, float]]:
        """One parameter update.

        Args:
            noise: ``[R, K, T, d, p]`` ε of every roll-out relative to the current θ.
            costs: ``[R, K, T]`` their state costs q.
            step_costs: ``[R, K, T]`` their immediate costs r = q + control cost of θ + ε
                (:meth:`step_costs`, computed once per update).

        Returns:
            ``[R, d, p]`` update δθ and learner-specific metrics.
        """

    # ----------------------------------------------------------- shared pieces

    def step_costs(self, noise: Tensor, costs: Tensor) -> Tensor:
        """``[R, K, T]`` immediate cost r_t = q_t + ½ Σ_d r_d |θ_d + ε_t,d|² of each roll-out."""
        if not bool(self.control_weight.any()):
            return costs
        sq = torch.linalg.vector_norm(self.theta[:, None, None] + noise, dim=-1).square()
        return costs + 0.5 * (sq * self.control_weight).sum(-1)

    def projected_step_costs(self, coefficients: Tensor, costs: Tensor) -> Tensor:
        """``[R, K, T]`` r_t = q_t + ½ Σ_d r_d |θ_d + M_t ε_t,d|², PI²'s cost-to-go terms (Table 2).

        Args:
            coefficients: ``[R, K, T, d]`` c_t in M_t ε_t = c_t g_t (see projection_coefficients).
            costs: ``[R, K, T]`` state costs q.

        |θ + c g|² = |θ|² + 2 c θᵀg + c² |g|² needs only ``[R, K, T, d]`` tensors.
        """
        if not bool(self.control_weight.any()):
            return costs
        basis = self.dmp.basis
        theta_sq = self.theta.square().sum(-1)[:, None, None]  # [R, 1, 1, d]
        theta_g = torch.einsum("rdp,tp->rtd", self.theta, basis)[:, None]  # [R, 1, T, d]
        c = coefficients
        sq = theta_sq + 2 * c * theta_g + c.square() * basis.square().sum(-1)[:, None]
        return costs + 0.5 * (sq * self.control_weight).sum(-1)

    def scores(self, noise: Tensor) -> Tensor:
        """Log-likelihood gradients ∇_θ ln p of the exploration, ``[R, K, T, d, p]``.

        Each held draw ε ~ N(0, σ²) contributes ε / σ² once, at the step where it is drawn, so
        the sum over time is the score of the whole roll-out. Valid for freshly drawn noise only
        (not for re-expressed, reused roll-outs).
        """
        std = self.current_std()[:, None]  # [d, 1]
        return noise * self.sampler.draw_steps[:, None, None] / std.square()

    def evaluate(self, objective: Objective) -> Tensor:
        """``[R]`` total cost J of the noiseless roll-out of the current θ."""
        q = objective(self.theta[:, None, None])  # [R, 1, T]
        control = control_cost(self.theta, self.control_weight) * self.dmp.n_steps
        return q.sum(-1)[:, 0] + control

    # --------------------------------------------------------------- the loop

    def step(
        self,
        objective: Objective,
        generator: torch.Generator,
        logger: MetricsSink | None = None,
    ) -> dict[str, Any]:
        """One update: ask → roll-out and cost → tell → noiseless evaluation → log.

        Returns the metrics; ``"cost"`` is the noiseless cost per run ``[R]`` after the update.
        """
        exploration = self.ask(generator)
        start = time.perf_counter()
        costs = objective(exploration.params)
        elapsed = max(time.perf_counter() - start, 1e-9)
        metrics: dict[str, Any] = self.tell(exploration, costs)
        cost = self.evaluate(objective)
        metrics["time/rollouts_per_s"] = (
            exploration.noise.shape[0] * exploration.noise.shape[1] / elapsed
        )
        metrics["charts/noiseless_cost"] = float(cost.mean())
        if logger is not None:
            logger.log_scalars(metrics, self.updates)
        metrics["cost"] = cost
        return metrics

    def learn(
        self,
        objective: Objective,
        updates: int,
        generator: torch.Generator,
        logger: MetricsSink | None = None,
        callback: Callable[[Learner, dict[str, Any]], None] | None = None,
    ) -> Tensor:
        """Run ``updates`` updates; returns noiseless costs ``[updates + 1, R]``, initial first."""
        if updates < 1:
            raise ValueError(f"updates must be at least 1, got {updates}")
        history = [self.evaluate(objective)]
        for _ in range(updates):
            metrics = self.step(objective, generator, logger)
            history.append(metrics["cost"])
            if callback is not None:
                callback(self, metrics)
        return torch.stack(history)

    # ------------------------------------------------------------ checkpoints

    def hparams(self) -> dict[str, float | int | str]:
        """The learner's hyper-parameters, for logging."""
        return {
            "learner": self.name,
            "rollouts": self.rollouts,
            "reuse": self.reuse,
            "noise_std": float(self.noise_std.mean()),
            "exploration": self.sampler.mode,
            "anneal_updates": self.anneal_updates or 0,
            "runs": self.runs,
        }

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue learning identically (tensors and numbers)."""
        state: dict[str, Any] = {
            "name": self.name,
            "theta": self.theta.clone(),
            "updates": self.updates,
            "rollouts_done": self.rollouts_done,
            "kept": None if self._kept is None else tuple(t.clone() for t in self._kept),
        }
        state.update(self._extra_state())
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore :meth:`state_dict`; checks learner and shapes before changing anything."""
        if state.get("name") != self.name:
            raise ValueError(f"checkpoint is for learner {state.get('name')!r}, not {self.name!r}")
        theta = torch.as_tensor(state["theta"], dtype=self.theta.dtype, device=self.theta.device)
        if theta.shape != self.theta.shape:
            raise ValueError(
                f"checkpoint theta is {list(theta.shape)}, learner has {list(self.theta.shape)}"
            )
        kept = state.get("kept")
        self.theta = theta.clone()
        self.updates, self.rollouts_done = int(state["updates"]), int(state["rollouts_done"])
        self._kept = None if kept is None else tuple(t.to(self.theta.device) for t in kept)
        self._load_extra_state(state)

    def _extra_state(self) -> dict[str, Any]:
        """Learner-specific state to checkpoint (override with :meth:`_load_extra_state`)."""
        return {}

    def _load_extra_state(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`_extra_state` saved (nothing by default)."""
        del state
