"""Ray Tune's TensorBoard logger, lean enough for trials that report every few milliseconds.

Imported by :mod:`torchpi2.sweep` only on its Ray path (it needs ``ray[tune]``). Ray's default
``TBXLoggerCallback`` writes every number of every report (Ray's own timings too) and flushes the
trial's event file to disk (an ``fsync``) after each one: about 4 ms of the driver's time per
report, which is more than a via-point update takes. :class:`CurveBoard` writes a trial's
learning curve only (the keys its reports have beside Ray's own), with the update as the step,
skips values that are not finite (TensorBoard would warn about each), and leaves flushing to the
writer's timer and the end of the trial. The hyper-parameters are written at the end as before.
"""

from __future__ import annotations

import math
from typing import Any

from ray.tune.logger import TBXLoggerCallback

CURVE_KEYS = ("total_rollouts", "noiseless_cost", "log10_cost")
"""What a report of :func:`torchpi2.sweep._tune_report` has besides ``update`` and the per-run
costs (``cost_run_{r}``)."""


class CurveBoard(TBXLoggerCallback):
    """Each trial's curve under ``ray/tune/{key}`` at step ``update``; the final report (update
    −1, how the trial ended) is not a point of it."""

    def log_trial_result(self, iteration: int, trial: Any, result: dict[str, Any]) -> None:
        step = result.get("update", -1)
        if step < 0:
            return
        if trial not in self._trial_writer:
            self.log_trial_start(trial)
        writer = self._trial_writer[trial]
        scalars = {
            key: float(value)
            for key, value in result.items()
            if key in CURVE_KEYS or key.startswith("cost_run_")
        }
        finite = {f"ray/tune/{k}": v for k, v in scalars.items() if math.isfinite(v)}
        for tag, value in finite.items():
            writer.add_scalar(tag, value, global_step=step)
        self._trial_result[trial] = finite  # the metrics of the hyper-parameters at the end
