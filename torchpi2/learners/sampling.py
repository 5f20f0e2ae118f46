"""The sampling learner: ask → roll out → tell (:class:`SamplingLearner`).

Shapes used throughout: ``R`` independent runs (seeds) learned at once, ``K`` roll-outs per update,
``T`` time steps, ``d`` DOFs, ``p`` basis functions per DOF.

A sampling learner sees only the DMP set (for its basis functions), parameter tensors and costs.
The objective it optimises is a callable ``objective(params[R, K, T or 1, d, p]) -> q[R, K, T]``
giving the state-dependent cost of each time step, with the terminal cost φ added to the last
step. The control cost ½ Σ_d r_d θ_dᵀθ_d per time step is added here, from ``control_weight``
``r`` ``[d]``, so every learner sees the same total cost

    J = Σ_t q_t + Σ_t ½ Σ_d r_d θ_dᵀ θ_d .
"""

from __future__ import annotations

import math
import time
import weakref
from abc import abstractmethod
from collections.abc import Sequence
from typing import Any, ClassVar

import torch
from torch import Tensor

from torchpi2.dmp import DMP
from torchpi2.held import HeldParams
from torchpi2.learners.core import (
    Candidates,
    NonFiniteCostError,
    Objective,
    UpdateError,
    _integer,
    check_count,
    check_tensor,
    explored_mean,
)
from torchpi2.learners.learner import Learner, Step, TaskDefaults
from torchpi2.learners.noise import NoiseSampler

NOISES = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0)
"""The protocol's noise std grid of PI² and PoWER (θ units): three decades in 1-2-5 steps."""


class SamplingLearner(Learner):
    """Ask/tell optimiser of DMP shape parameters θ ``[R, d, p]`` from sampled roll-outs.

    Subclasses implement :meth:`_delta` (one update from noise and costs); those that sample
    from their own distribution also :meth:`_draw`. This class owns exploration, cost
    bookkeeping and roll-out reuse; :class:`~torchpi2.learners.learner.Learner` the loop, the
    noiseless evaluation, metrics and checkpoints.

    Args:
        dmp: the DMP set (its basis functions and time steps).
        theta: initial parameters ``[d, p]`` or ``[R, d, p]`` (R runs).
        rollouts: roll-outs per update ``K``.
        noise_std: exploration standard deviation in θ units, a float, ``[d]``, or ``[T, d]``
            per time step and DOF (``>= 0``, e.g. from a task's
            :meth:`~torchpi2.tasks.Task.exploration_std` that explores only part of the movement).
        control_weight: control-cost weight r_d, a float or ``[d]`` (see module docstring).
        exploration: ``"active"`` (noise on the most active basis function) or ``"constant"``.
        anneal_updates: if set (U), the noise std of update u (0, 1, ...) is
            σ · max(anneal_min, (U - u) / U), the authors' schedule: it reaches ``anneal_min``
            at u = (1 - anneal_min) U and stays there. Checkpointed, so a resume continues it.
        anneal_min: final fraction of the noise std when annealing.
        reuse: keep the best ``reuse`` roll-outs of the previous update (Section 5.4), so after the
            first update only ``rollouts - reuse`` new roll-outs are run per update.
    """

    min_rollouts: ClassVar[int] = 2
    """Fewest roll-outs per update (see :meth:`required_rollouts`)."""
    supports_reuse: ClassVar[bool] = True
    """Whether the update is off-policy, so that reused roll-outs are valid."""
    knobs: ClassVar[tuple[str, ...]] = ("noise_std",)
    """The knobs whose grid the protocol extends past an edge, the robustness curve's first."""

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
        super().__init__(dmp, theta, control_weight=control_weight)
        kw = {"dtype": dmp.dtype, "device": dmp.device}
        rollouts, reuse = _integer("rollouts", rollouts), _integer("reuse", reuse)
        std = torch.as_tensor(noise_std, **kw)
        if std.dim() == 2:
            if std.shape != (dmp.n_steps, dmp.dof):
                raise ValueError(
                    f"a per-step noise std must be [T={dmp.n_steps}, d={dmp.dof}], "
                    f"got {list(std.shape)}"
                )
            if not bool(torch.isfinite(std).all()) or bool((std < 0).any()) or not std.any():
                raise ValueError("per-step noise std must be finite, >= 0 and not all zero")
            std = std.clone()
        else:
            std = std.expand(dmp.dof).clone()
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
        self.rollouts, self.reuse = int(rollouts), int(reuse)
        self.noise_std = std
        self.anneal_updates, self.anneal_min = anneal_updates, float(anneal_min)
        self.sampler = NoiseSampler(dmp, exploration)
        self._kept: tuple[HeldParams, Tensor] | None = None  # (params, q [R, k, T])
        self._last_told: weakref.ref[Candidates] | None = None

    def required_rollouts(self, dmp: DMP) -> tuple[int, str]:
        """Fewest roll-outs per update this learner works with, and why (for the error)."""
        del dmp
        return self.min_rollouts, ""

    # ------------------------------------------------------------ declarations

    @classmethod
    def defaults(cls, task: TaskDefaults) -> dict[str, Any]:
        """The task's roll-outs, noise std and reuse (none if :attr:`supports_reuse` is false),
        the paper's active exploration, no annealing."""
        return {
            "rollouts": task.default_rollouts,
            "noise_std": task.default_noise_std,
            "exploration": "active",
            "anneal": False,
            "reuse": task.default_reuse if cls.supports_reuse else 0,
        }

    @classmethod
    def search_space(cls, per_update: int) -> list[dict[str, Any]]:
        """The noise std on :data:`NOISES`, annealing on/off and, if the learner can reuse,
        k ∈ {0, K/3, K/2} kept roll-outs."""
        reuses = sorted({0, per_update // 3, per_update // 2}) if cls.supports_reuse else [0]
        return [
            {"noise_std": noise, "anneal": anneal, "reuse": reuse}
            for noise in NOISES
            for anneal in (False, True)
            for reuse in reuses
        ]

    # ----------------------------------------------------------------- ask / tell

    def current_std(self) -> Tensor:
        """``[d]`` (or ``[T, d]``) exploration std of the next update (after annealing)."""
        if self.anneal_updates is None:
            return self.noise_std
        frac = max(self.anneal_min, 1.0 - self.updates / self.anneal_updates)
        return self.noise_std * frac

    def ask(self, generator: torch.Generator) -> Candidates:
        """Draw the new roll-outs of the next update: ``K`` at first, ``K - reuse`` after."""
        k = self.rollouts if self._kept is None else self.rollouts - self.reuse
        noise = self._draw(k, generator)
        return Candidates(noise.shift(self.theta[:, None]), noise)

    def _draw(self, rollouts: int, generator: torch.Generator) -> HeldParams:
        """The exploration noise ε of ``rollouts`` new roll-outs per run, compact (dense
        ``[R, K, T, d, p]``): the sampler's, at :meth:`current_std`."""
        return self.sampler.sample((self.runs, rollouts), self.current_std(), generator)

    def _step(self, objective: Objective, generator: torch.Generator) -> Step:
        """ask → roll out and cost → tell."""
        candidates = self.ask(generator)
        start = time.perf_counter()
        costs = objective(candidates.params_for(objective))
        seconds = time.perf_counter() - start
        metrics = self.tell(candidates, costs)
        runs, rollouts = candidates.held_noise.batch_shape[:2]
        return Step(metrics, runs * rollouts, seconds)

    def tell(self, candidates: Candidates, costs: Tensor) -> dict[str, float]:
        """Update θ from the costs of the asked roll-outs.

        Args:
            candidates: what :meth:`ask` returned.
            costs: ``[R, K, T]`` state costs q of each roll-out and time step.

        Returns:
            Metrics of this update (floats, averaged over runs).

        Raises:
            NonFiniteCostError: a cost is NaN or infinite; nothing is changed.
        """
        self._check_candidates(candidates)
        expected = candidates.held_noise.shape[:3]
        if not isinstance(costs, Tensor):
            raise TypeError(f"costs must be a tensor [R, K, T], got {type(costs).__name__}")
        if costs.shape != expected:
            raise ValueError(f"costs must be [R, K, T] = {list(expected)}, got {list(costs.shape)}")
        if not costs.dtype.is_floating_point:
            raise TypeError(f"costs must be floating point, got {costs.dtype}")
        costs = costs.to(self.theta)
        std = self.current_std()
        noise, q = candidates.held_noise, costs
        if self._kept is not None:
            kept_params, kept_q = self._kept
            noise = kept_params.shift(-self.theta[:, None]).cat(noise)
            q = torch.cat([kept_q, q], dim=1)
        immediate = self.immediate_costs(noise, q)  # [R, K, T] of each roll-out as run
        totals = immediate.sum(-1)  # [R, K]
        # One sum checks both: a NaN or infinite cost, or an overflowing total, makes it
        # non-finite (a finite sum that overflows only sends it to the element-wise checks).
        if not math.isfinite(float(totals.sum())):
            bad = ~torch.isfinite(costs)
            if bool(bad.any()):
                r, k, t = (int(i) for i in bad.nonzero()[0])
                raise NonFiniteCostError(
                    f"cost of roll-out {k} (run {r}) is {float(costs[r, k, t])} at time step "
                    f"{t} (t = {float(self.dmp.times[t]):.3f} s); theta left unchanged"
                )
            overflow = ~torch.isfinite(totals)
            if bool(overflow.any()):
                r, k = (int(i) for i in overflow.nonzero()[0])
                raise NonFiniteCostError(
                    f"the total cost of roll-out {k} (run {r}) overflows to "
                    f"{float(totals[r, k])}; theta left unchanged"
                )
        delta, metrics = self._delta(noise, q, immediate)
        theta = self.theta + delta
        if not math.isfinite(float(theta.sum())):
            not_finite = ~torch.isfinite(theta).flatten(1).all(1)
            if bool(not_finite.any()):
                run = int(not_finite.nonzero()[0])
                largest = float(delta[run].abs().nan_to_num(math.inf).max())
                raise UpdateError(
                    f"the update of run {run} is not finite (largest |delta theta| "
                    f"{largest:.3g}); theta left unchanged"
                )
        if self.reuse:
            best = totals.argsort(dim=1)[:, : self.reuse]
            kept_q = q.gather(1, best[..., None].expand(-1, -1, q.shape[-1]))
            self._kept = (noise.select(best).shift(self.theta[:, None]), kept_q)
        self.theta = theta
        self.updates += 1
        self.total_rollouts += candidates.held_noise.batch_shape[1]
        self._last_told = weakref.ref(candidates)
        low, high = torch.aminmax(totals, dim=1)
        scalars = {
            "charts/rollout_cost_mean": totals.mean(),
            "charts/rollout_cost_min": low.mean(),
            "charts/rollout_cost_max": high.mean(),
            "charts/noise_std": explored_mean(std),
            "learner/update_norm": torch.linalg.vector_norm(delta.flatten(1), dim=1).mean(),
        }  # stacked: one conversion to floats
        metrics.update(zip(scalars, torch.stack(list(scalars.values())).tolist(), strict=True))
        return metrics

    def _check_candidates(self, candidates: Candidates) -> None:
        """Refuse candidates this learner cannot tell: not :class:`Candidates`, told
        already, or of another learner's shape."""
        if not isinstance(candidates, Candidates):
            raise TypeError(f"tell needs the Candidates of ask, got {type(candidates).__name__}")
        if self._last_told is not None and self._last_told() is candidates:
            raise ValueError("these candidates were told already; ask for new roll-outs")
        noise = candidates.held_noise
        k = self.rollouts if self._kept is None else self.rollouts - self.reuse
        want = (self.runs, k, self.dmp.n_steps, self.dmp.dof, self.dmp.n_basis)
        if tuple(noise.shape) != want:
            raise ValueError(
                f"the candidates are {list(noise.shape)}, this learner asks for [R, K, T, d, p] "
                f"= {list(want)} (is it another learner's?)"
            )
        if self._kept is not None and (noise.held is None) != (self._kept[0].held is None):
            raise ValueError(
                "the candidates' noise does not have this learner's form (another learner's "
                "or another exploration mode's?)"
            )

    @abstractmethod
    def _delta(
        self, noise: HeldParams, costs: Tensor, immediate: Tensor
    ) -> tuple[Tensor, dict[str, float]]:
        """One parameter update.

        Args:
            noise: ε of every roll-out relative to the current θ, compact (dense
                ``[R, K, T, d, p]``).
            costs: ``[R, K, T]`` their state costs q.
            immediate: ``[R, K, T]`` their immediate costs r = q + control cost of θ + ε
                (:meth:`immediate_costs`, computed once per update).

        Returns:
            ``[R, d, p]`` update δθ and learner-specific metrics.
        """

    # ----------------------------------------------------------- shared pieces

    def immediate_costs(self, noise: HeldParams | Tensor, costs: Tensor) -> Tensor:
        """``[R, K, T]`` immediate cost r_t = q_t + ½ Σ_d r_d |θ_d + ε_t,d|² of each roll-out.

        ``noise`` is compact (:class:`~torchpi2.held.HeldParams`) or ``[R, K, T, d, p]``.
        """
        if not bool(self.control_weight.any()):
            return costs
        if isinstance(noise, Tensor):
            noise = HeldParams.wrap(noise)
        sq = noise.shift(self.theta[:, None]).square_norm()  # [R, K, T or 1, d]
        return costs + 0.5 * (sq * self.control_weight).sum(-1)

    # ------------------------------------------------------------ checkpoints

    def hparams(self) -> dict[str, float | int | str]:
        """The learner's hyper-parameters, for logging."""
        return {
            "learner": self.name,
            "rollouts": self.rollouts,
            "reuse": self.reuse,
            "noise_std": float(explored_mean(self.noise_std)),
            "exploration": self.sampler.mode,
            "anneal_updates": self.anneal_updates or 0,
            "runs": self.runs,
        }

    def state_dict(self) -> dict[str, Any]:
        """The loop base's state, the annealing horizon and the kept roll-outs."""
        return {
            **super().state_dict(),
            "anneal_updates": self.anneal_updates,
            "kept": None if self._kept is None else self._kept_state(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore :meth:`state_dict` (see :meth:`Learner.load_state_dict`); also checks the
        annealing horizon and the kept roll-outs against this learner's reuse."""
        before = self._snapshot()
        super().load_state_dict(state)
        try:
            anneal = state.get("anneal_updates", before["anneal_updates"])
            if anneal is not None and (check_count(anneal, "anneal_updates") < 1):
                raise ValueError(f"checkpoint anneal_updates must be at least 1, got {anneal}")
            kept = state.get("kept")
            if (kept is None) != (self.reuse == 0 or self.updates == 0):
                raise ValueError(
                    f"checkpoint kept roll-outs {'missing' if kept is None else 'given'} for a "
                    f"learner with reuse {self.reuse} after {self.updates} updates"
                )
            self.anneal_updates = anneal
            self._last_told = None  # back in time: candidates told later are new to this state
            try:
                self._kept = None if kept is None else self._load_kept(kept)
            except (TypeError, ValueError, RuntimeError, IndexError) as err:
                raise ValueError(f"checkpoint learner state does not fit: {err}") from None
        except ValueError:
            self._restore(before)
            raise

    def _kept_state(self) -> tuple[Tensor, Tensor | None, Tensor]:
        """The kept roll-outs as tensors: (base, held or ``None``, q) of their parameters."""
        assert self._kept is not None
        params, q = self._kept
        held = None if params.held is None else params.held.clone()
        return params.base.clone(), held, q.clone()

    def _load_kept(self, kept: Sequence[Tensor | None]) -> tuple[HeldParams, Tensor]:
        """The kept roll-outs from :meth:`_kept_state`, their shapes checked."""
        if not isinstance(kept, list | tuple) or len(kept) != 3:
            raise ValueError("checkpoint's kept roll-outs are not (base, held, costs)")
        (R, d, p), k, T = self.theta.shape, self.reuse, self.dmp.n_steps
        base = check_tensor(kept[0], "kept base", (R, k, d, p))
        q = check_tensor(kept[2], "kept costs", (R, k, T))
        held, segment = kept[1], self.sampler.segment
        if held is not None:
            held = check_tensor(held, "kept held noise", (R, k, None, d, None))
            draws = {self.sampler.n_draws: self.sampler.segment, T: self.sampler.steps}
            if held.shape[2] not in draws or held.shape[-1] not in (1, p):
                raise ValueError(f"checkpoint kept held noise is {list(held.shape)}")
            segment = draws[held.shape[2]]  # a per-step std holds one draw per time step
        if not all(
            bool(torch.isfinite(t).all()) for t in (base, q) + ((held,) * (held is not None))
        ):
            raise ValueError("checkpoint kept roll-outs are not finite")
        base, q = base.to(self.theta), q.to(self.theta)
        held = None if held is None else held.to(self.theta)
        return HeldParams(base, held, segment, self.sampler.mask), q
