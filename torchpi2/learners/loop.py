"""The one learning loop of torchpi2 (:meth:`LearningLoop.learn`, a base of
:class:`~torchpi2.learners.Learner`) and its hooks (:class:`Callback`)."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import torch

from torchpi2.learners.core import History, MetricsSink, Objective, UpdateError

if TYPE_CHECKING:
    from torchpi2.learners.base import Learner


class Callback:
    """Hooks of :meth:`Learner.learn`; subclasses override what they need."""

    def before_update(self, learner: Learner) -> None:
        """Called before each update."""

    def after_update(
        self, learner: Learner, metrics: dict[str, Any], history: History
    ) -> bool | None:
        """Called after each successful update (``history`` already holds it); ``False`` stops."""
        return None


class LearningLoop:
    """The loop of :class:`~torchpi2.learners.Learner`: one checked update (:meth:`update`) and
    ``updates`` of them with callbacks and a :class:`History` (:meth:`learn`)."""

    def update(
        self,
        objective: Objective,
        generator: torch.Generator,
        logger: MetricsSink | None = None,
    ) -> dict[str, Any]:
        """One update: ask → roll-out and cost → tell → noiseless evaluation → log.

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
            metrics = self._update(objective, generator)
            cost = metrics["cost"]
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
        if logger is not None:
            logger.log_scalars({k: v for k, v in metrics.items() if k != "cost"}, self.updates)
        return metrics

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

    def _update(self, objective: Objective, generator: torch.Generator) -> dict[str, Any]:
        """The update of :meth:`update`, unchecked and not logged."""
        exploration = self.ask(generator)
        start = time.perf_counter()
        costs = objective(exploration.params_for(objective))
        elapsed = max(time.perf_counter() - start, 1e-9)
        metrics: dict[str, Any] = self.tell(exploration, costs)
        cost = self.evaluate(objective)
        runs, rollouts = exploration.held_noise.batch_shape[:2]
        metrics["time/rollouts_per_s"] = runs * rollouts / elapsed
        metrics["charts/noiseless_cost"] = float(cost.mean())
        metrics["cost"] = cost
        return metrics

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
            objective: the task (``params -> q``, see the module docstring).
            updates: how many updates to run (at least 1).
            generator: the source of all exploration noise.
            logger: receives every update's metrics (``log_scalars``).
            callbacks: called before and after every update (progress, figures, checkpoints);
                one returning ``False`` from :meth:`Callback.after_update` stops the loop.
            history: a history to continue (e.g. from a checkpoint); a new one by default, which
                starts with the noiseless cost of the current θ.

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
        history = History() if history is None else history
        if not history.cost:
            history.record(self.evaluate(objective), self.total_rollouts)
        first, entries = self.updates, len(history.cost)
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
            if len(history.cost) < entries + self.updates - first:
                history.record(self.evaluate(objective), self.total_rollouts)
        return history
