"""The loop base of every learner (:class:`Learner`) and the hooks of its loop (:class:`Callback`).

:class:`Learner` owns what every learner shares: θ ``[R, d, p]`` (R runs learned at once), the
control cost and the noiseless evaluation, the counters, the one learning loop
(:meth:`Learner.update`, :meth:`Learner.learn`), the metrics every update reports, checkpoints,
and the declarations the job layer and the comparison protocol read (:meth:`Learner.defaults`,
:meth:`Learner.search_space`, :meth:`Learner.refine_space`, :meth:`Learner.unsuitable`,
:meth:`Learner.task_inputs`). A subclass writes one step (:meth:`Learner._step`):

- :class:`~torchpi2.learners.sampling.SamplingLearner`: ask → roll out → tell, with one
  ``_delta`` per learner (PI², PoWER, REINFORCE, GPOMDP, eNAC, PI²-CMA, PI^BB, CMA-ES, pycma);
- :class:`~torchpi2.learners.backprop.Backprop`: a gradient step on ``torch.optim.Adam``.
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import torch
from torch import Tensor

from torchpi2.dmp import DMP
from torchpi2.learners.core import (
    History,
    MetricsSink,
    Objective,
    UpdateError,
    check_count,
    check_tensor,
    control_cost,
)


class TaskDefaults(Protocol):
    """What a learner reads from a task class to state its defaults (a
    :class:`~torchpi2.tasks.Task` subclass; learners never import tasks)."""

    default_noise_std: float
    default_rollouts: int
    default_reuse: int
    default_updates: int
    differentiable: bool
    log_reward: Any


@dataclass(frozen=True)
class Step:
    """What one learner step did, for the loop's metrics.

    Attributes:
        metrics: the learner's own metrics (floats).
        new_rollouts: roll-outs run in this step, all runs together (``R × K`` new ones).
        seconds: the time spent rolling them out and costing them.
    """

    metrics: dict[str, float]
    new_rollouts: int
    seconds: float


class Callback:
    """Hooks of :meth:`Learner.learn`; subclasses override what they need."""

    def before_update(self, learner: Learner) -> None:
        """Called before each update."""

    def after_update(
        self, learner: Learner, metrics: dict[str, Any], history: History
    ) -> bool | None:
        """Called after each successful update (``history`` already holds it); ``False`` stops."""
        return None


class Learner(ABC):
    """The loop base: θ, the noiseless evaluation, the learning loop, metrics and checkpoints.

    Args:
        dmp: the DMP set (its basis functions and time steps).
        theta: initial parameters ``[d, p]`` or ``[R, d, p]`` (R runs).
        control_weight: control-cost weight r_d, a float or ``[d]``: every learner sees the total
            cost J = Σ_t q_t + Σ_t ½ Σ_d r_d θ_dᵀθ_d.
    """

    name: ClassVar[str] = "learner"
    knobs: ClassVar[tuple[str, ...]] = ()
    """The knobs of :meth:`search_space` whose grid the protocol extends past an edge, the
    robustness curve's first (none: nothing to search)."""

    def __init__(self, dmp: DMP, theta: Tensor, *, control_weight: float | Tensor = 0.0) -> None:
        kw = {"dtype": dmp.dtype, "device": dmp.device}
        theta = torch.as_tensor(theta, **kw)
        if theta.dim() == 2:
            theta = theta.unsqueeze(0)
        if theta.dim() != 3 or theta.shape[1:] != (dmp.dof, dmp.n_basis) or not len(theta):
            raise ValueError(
                f"theta must be [d={dmp.dof}, p={dmp.n_basis}] or [R, d, p] with R >= 1, "
                f"got {tuple(theta.shape)}"
            )
        if not bool(torch.isfinite(theta).all()):
            raise ValueError("theta must be finite")
        weight = torch.as_tensor(control_weight, **kw).expand(dmp.dof).clone()
        if not bool(torch.isfinite(weight).all()) or bool((weight < 0).any()):
            raise ValueError(f"control weight must be finite and >= 0, got {control_weight}")
        self.dmp = dmp
        self.theta = theta.clone()
        self.control_weight = weight
        self.updates = 0
        self.total_rollouts = 0
        """Roll-outs run per run so far (reused ones are not run again)."""

    # ------------------------------------------------------------ declarations

    @classmethod
    def defaults(cls, task: TaskDefaults) -> dict[str, Any]:
        """The job settings this learner takes besides its own keywords, with its defaults on a
        task of class ``task`` (``rollouts``, ``noise_std``, ``exploration``, ``anneal``,
        ``reuse``, ``learning_rate``; ``None``: no default, it must be tuned or given). A
        setting not in here is refused by the job layer, by flag."""
        del task
        return {}

    @classmethod
    def search_space(cls, per_update: int) -> list[dict[str, Any]]:
        """The comparison protocol's first grid of this learner for ``per_update`` roll-outs per
        update: :class:`~torchpi2.protocol.Setting` keywords, one dict per point. Empty: the
        learner has nothing to search (it does not explore)."""
        del per_update
        return []

    @classmethod
    def refine_space(cls, best: dict[str, Any]) -> list[dict[str, Any]]:
        """Settings to try around the grid's ``best`` (its :class:`~torchpi2.protocol.Setting`
        keywords); none by default."""
        del best
        return []

    @classmethod
    def unsuitable(cls, task: TaskDefaults) -> str | None:
        """Why this learner cannot learn a task of class ``task``, or ``None`` if it can."""
        del task
        return None

    @classmethod
    def task_inputs(cls, task: Any) -> dict[str, Any]:
        """Constructor keywords this learner takes from the built task (none by default)."""
        del task
        return {}

    # ----------------------------------------------------------------- the step

    @property
    def runs(self) -> int:
        return self.theta.shape[0]

    @abstractmethod
    def _step(self, objective: Objective, generator: torch.Generator) -> Step:
        """Move θ by one update (and count it in :attr:`updates` and :attr:`total_rollouts`);
        unchecked: :meth:`update` checks the result and puts everything back on failure."""

    def evaluate(self, objective: Objective) -> Tensor:
        """``[R]`` total cost J of the noiseless roll-out of the current θ."""
        return self.noiseless_cost(objective, self.theta)

    def noiseless_cost(self, objective: Objective, theta: Tensor) -> Tensor:
        """``[R]`` total cost J(θ) = Σ_t q_t + T · ½ Σ_d r_d θ_dᵀθ_d of θ ``[R, d, p]`` (q from
        the objective's ``expected_cost`` where it has one: a task with dynamics noise)."""
        q = getattr(objective, "expected_cost", objective)(theta[:, None, None])  # [R, 1, T]
        control = control_cost(theta, self.control_weight) * self.dmp.n_steps
        return q.sum(-1)[:, 0] + control

    # ------------------------------------------------------------------ the loop

    def update(
        self,
        objective: Objective,
        generator: torch.Generator,
        logger: MetricsSink | None = None,
    ) -> dict[str, Any]:
        """One update: the learner's step → noiseless evaluation → metrics → log.

        The new θ and its noiseless cost are checked: if either is not finite, or the update
        fails or is interrupted, the learner's state (θ, counters, kept roll-outs and the
        learner's own state) is put back as it was before the update.

        Returns the metrics; ``"cost"`` is the noiseless cost per run ``[R]`` after the update.

        Raises:
            UpdateError: the update could not be computed (e.g. a NaN cost) or diverged; θ is
                unchanged.
        """
        before = self._snapshot()
        try:
            step = self._step(objective, generator)
            cost = self.evaluate(objective)
            # One sum first: non-finite if any cost or θ is (a finite one that overflows only
            # sends it to the element-wise check).
            if not math.isfinite(float(cost.sum() + self.theta.sum())):
                bad = ~(torch.isfinite(cost) & torch.isfinite(self.theta).flatten(1).all(1))
                if bool(bad.any()):
                    run = int(bad.nonzero()[0])
                    largest = float(self.theta[run].abs().nan_to_num(math.inf).max())
                    raise UpdateError(
                        f"theta of run {run} diverged (noiseless cost {float(cost[run])}, "
                        f"largest |theta| {largest:.3g}); theta left unchanged"
                    )
        except BaseException:
            self._restore(before)
            raise
        metrics: dict[str, Any] = {
            **step.metrics,
            "time/rollouts_per_s": step.new_rollouts / max(step.seconds, 1e-9),
            "charts/noiseless_cost": float(cost.mean()),
        }
        if logger is not None:
            logger.log_scalars(metrics, self.updates)
        metrics["cost"] = cost
        return metrics

    def start_history(self, objective: Objective) -> History:
        """A new :class:`History` whose first entry is the noiseless cost of the current θ."""
        history = History()
        history.record(self.evaluate(objective), self.total_rollouts)
        return history

    def learn(
        self,
        objective: Objective,
        updates: int,
        generator: torch.Generator,
        logger: MetricsSink | None = None,
        callbacks: Sequence[Callback] = (),
        history: History | None = None,
    ) -> History:
        """Run ``updates`` more updates: the one learning loop of torchpi2.

        Args:
            objective: the task (``params -> q``, see :data:`~torchpi2.learners.core.Objective`).
            updates: how many updates to run (at least 1).
            generator: the source of all exploration noise.
            logger: receives every update's metrics (``log_scalars``).
            callbacks: called before and after every update (progress, figures, checkpoints);
                one returning ``False`` from :meth:`Callback.after_update` stops the loop.
            history: a history to continue (e.g. from a checkpoint); by default
                :meth:`start_history`.

        Returns:
            The history: noiseless cost per run after every update, roll-outs so far, the time
            spent in updates, and the failure if one ended the loop.

        A failed update (:class:`UpdateError`, e.g. a NaN cost) leaves θ unchanged, ends the loop
        and is recorded in :attr:`History.failure`; ``learn`` then returns normally, so that
        nothing learned before it is lost. Any other exception (e.g. ``KeyboardInterrupt``)
        propagates after the history is brought up to date with θ.
        """
        if updates < 1:
            raise ValueError(f"updates must be at least 1, got {updates}")
        if history is None or not history.noiseless:
            history = self.start_history(objective)
        first, entries = self.updates, len(history.noiseless)
        try:
            for _ in range(updates):
                for callback in callbacks:
                    callback.before_update(self)
                start = time.perf_counter()
                try:
                    metrics = self.update(objective, generator, logger)
                except UpdateError as err:
                    history.failure = f"update {self.updates + 1} failed: {err}"
                    break
                history.wall_time_s += time.perf_counter() - start
                history.record(metrics["cost"], self.total_rollouts)
                answers = [c.after_update(self, metrics, history) for c in callbacks]
                if any(answer is False for answer in answers):
                    break
        finally:
            # An interrupt inside an update can leave θ updated but its evaluation unrecorded.
            if len(history.noiseless) < entries + self.updates - first:
                history.record(self.evaluate(objective), self.total_rollouts)
        return history

    def _snapshot(self) -> dict[str, Any]:
        """The learner's attributes, by reference: an update replaces its tensors (θ, kept
        roll-outs, a learner's covariance or moments) and never modifies one in place, so this
        is the whole state before it, at no cost (``tests/test_faults_numeric.py`` checks it
        for every learner; backprop adds a copy of its ``torch.optim.Adam`` state, which a step
        changes in place)."""
        return dict(vars(self))

    def _restore(self, snapshot: dict[str, Any]) -> None:
        """Put back a :meth:`_snapshot`."""
        vars(self).clear()
        vars(self).update(snapshot)

    # ------------------------------------------------------------ checkpoints

    def hparams(self) -> dict[str, float | int | str]:
        """The learner's hyper-parameters, for logging."""
        return {"learner": self.name, "runs": self.runs}

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue learning identically (tensors and numbers)."""
        state: dict[str, Any] = {
            "name": self.name,
            "theta": self.theta.clone(),
            "updates": self.updates,
            "total_rollouts": self.total_rollouts,
        }
        state.update(self._extra_state())
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore :meth:`state_dict`; checks the learner, every field's type, every tensor's
        shape and θ's finiteness, and changes nothing if one does not fit (``ValueError``)."""
        if not isinstance(state, dict):
            raise ValueError(f"learner state must be a dict, got {type(state).__name__}")
        if state.get("name") != self.name:
            raise ValueError(f"checkpoint is for learner {state.get('name')!r}, not {self.name!r}")
        theta = check_tensor(state.get("theta"), "theta", tuple(self.theta.shape))
        if not bool(torch.isfinite(theta).all()):
            raise ValueError("checkpoint theta is not finite")
        updates, rollouts = (
            check_count(state.get(key), key) for key in ("updates", "total_rollouts")
        )
        before = self._snapshot()
        try:
            self.theta = theta.to(self.theta).clone()
            self.updates, self.total_rollouts = updates, rollouts
            self._load_extra_state(state)
        except (KeyError, TypeError, ValueError, RuntimeError, IndexError) as err:
            self._restore(before)
            raise ValueError(f"checkpoint learner state does not fit: {err}") from None

    def _extra_state(self) -> dict[str, Any]:
        """Learner-specific state to checkpoint (override with :meth:`_load_extra_state`)."""
        return {}

    def _load_extra_state(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`_extra_state` saved (nothing by default)."""
        del state
