"""Sweeps of many job settings, on this machine or on Ray Tune (``pip install 'torchpi2[sweep]'``).

A *trial* is one :class:`~torchpi2.jobs.TrainConfig`: one setting of one learner on one task,
its R seeded runs learned as one batch (batching inside a trial is faster than one seed per
trial). :func:`run_trials` runs a list of them and returns one :class:`TrialResult` each, in the
same order, whichever engine ran them:

- locally (the default): one after the other in this process;
- on Ray Tune (``ray=True``): each trial is a Ray Tune trial that reports its learning curve
  after every update (``tune.report``: the noiseless cost, its log10 and the roll-outs so far,
  and the cost of every run), so Ray's result table and TensorBoard logs work, and an ASHA or
  median-stopping scheduler can end hopeless settings early (off by default, so that tables stay
  exact). ``address`` joins an existing cluster (``ray start --head`` / ``ray start --address``);
  without it Ray starts locally on every core of this machine. An interrupted sweep continues
  with ``resume=True`` (Ray Tune's restore) in the same ``storage``.

A trial is short (a few hundred updates of well under a second in all), so what Ray costs per
trial and per report decides whether a sweep on it pays off. Two settings cut that cost: a
worker (a Ray actor, which imports torch and torchpi2 once) runs trial after trial
(``reuse_actors``), and a worker sends its reports in bundles of up to :data:`RESULT_BUFFER`
(:data:`SCHEDULER_BUFFER` under a scheduler) instead of one remote call each (Ray Tune's result
buffering). Every report still reaches Ray's loggers and the scheduler, in order; a scheduler's
decision takes effect at the end of a bundle, and the reports after it are dropped, so a stopped
trial's curve ends where it was stopped.

A trial whose update fails (a NaN cost, a diverging learning rate) or whose settings cannot run
is recorded as diverged; it does not stop the sweep. A fault of the machine, not of the learner
(a killed Ray worker or node, an ``OSError``, memory), is not a divergence: Ray Tune retries
the trial up to :data:`MAX_FAILURES` times (``FailureConfig``), and one that still fails is
recorded with the status ``"fault: ..."`` (tables show it as a fault, selection skips it).
Ctrl-C during a Ray sweep stops it with :class:`SweepInterrupted`; ``resume=True`` then finishes
its unfinished and faulted trials. Results of both engines go through the same reporting
(:mod:`torchpi2.report`), so the tables are the same.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from torch import Tensor

from torchpi2.jobs import TrainConfig, TrainingError, build, fill_defaults
from torchpi2.learners import Callback, History, Learner

SCHEDULERS = ("none", "asha", "median")
METRIC = "log10_cost"
"""What a scheduler compares: log10 of the mean noiseless cost (lower is better)."""
LOG10_LIMIT = 308.0
"""|log10| of the largest double: the finite :data:`METRIC` of a non-finite or zero cost."""
RESULT_BUFFER = 100
"""Reports a Ray worker bundles into one remote call (and the most seconds it waits to)."""
SCHEDULER_BUFFER = 10
"""The same under a scheduler: its grace period, so that it decides about as early as without."""
MAX_FAILURES = 2
"""Retries of a Ray trial whose worker or node failed, before it is recorded as a fault: Ray
Tune's own (``FailureConfig``), then as many restarts of the trials it gave up on (Ray 2.61 gives
up on a trial whose dead worker reports its failure twice, once while the trial waits for its
retry)."""
FAULTS = (OSError, MemoryError)
"""Exceptions of a trial that are the machine's, not the learner's: recorded as faults."""


class SweepInterrupted(KeyboardInterrupt):
    """A Ray sweep stopped by Ctrl-C before every trial finished; ``resume=True`` continues it."""


@dataclass
class TrialResult:
    """One trial's learning curve and how it ended.

    Attributes:
        config: the trial's settings (as given, before the defaults are filled in).
        total_rollouts: ``[U + 1]`` roll-outs per run after each update (0 first).
        costs: ``[U + 1, R]`` noiseless cost per update and run, initial first.
        wall_time_s: seconds spent in updates.
        status: ``"ok"``, ``"diverged: ..."`` (a failed update or an error) or ``"stopped early"``
            (by a scheduler).
        theta: ``[R, d, p]`` the runs' θ at the end (``None`` if the trial could not start).
    """

    config: TrainConfig
    total_rollouts: np.ndarray
    costs: np.ndarray
    wall_time_s: float
    status: str
    theta: np.ndarray | None = None

    @property
    def ok(self) -> bool:
        return self.status == "ok"


Report = Callable[[int, int, Tensor], None]
"""``report(update, total_rollouts, cost [R])``: one point of a learning curve."""


class _Reporter(Callback):
    def __init__(self, report: Report) -> None:
        self.report = report

    def after_update(self, learner: Learner, metrics: dict[str, Any], history: History) -> None:
        self.report(learner.updates, learner.total_rollouts, metrics["cost"])


def run_trial(config: TrainConfig, report: Report | None = None) -> TrialResult:
    """Learn one trial in this process; ``report`` receives the initial point and every update."""
    try:
        job = build(config)
        history = job.learner.start_history(job.task)
        callbacks = []
        if report is not None:
            report(0, 0, history.noiseless[0])
            callbacks.append(_Reporter(report))
        history = job.learn(callbacks=callbacks, history=history)
    except Exception as err:  # a trial that cannot run is a result, not the end of a sweep
        empty = np.zeros((0, max(config.runs, 1)))
        kind = "fault" if isinstance(err, FAULTS) else "diverged"
        return TrialResult(config, np.zeros(0), empty, 0.0, f"{kind}: {err}")
    status = "ok" if history.failure is None else f"diverged: {history.failure}"
    costs = history.costs.cpu().numpy()
    if status == "ok" and not np.isfinite(costs).all():
        status = "diverged: non-finite cost"
    return TrialResult(
        config,
        np.asarray(history.total_rollouts),
        costs,
        history.wall_time_s,
        status,
        job.learner.theta.detach().cpu().numpy(),
    )


def run_trials(
    configs: Sequence[TrainConfig],
    *,
    ray: bool = False,
    address: str | None = None,
    scheduler: str = "none",
    storage: str | Path = "ray_results",
    name: str = "sweep",
    resume: bool = False,
) -> list[TrialResult]:
    """Run every trial; one result per config, in order (see the module docstring)."""
    if scheduler not in SCHEDULERS:
        raise ValueError(f"unknown scheduler {scheduler!r}; choose from {', '.join(SCHEDULERS)}")
    if not ray:
        if address is not None or scheduler != "none" or resume:
            raise ValueError("address, scheduler and resume need ray=True (--ray)")
        return [run_trial(config) for config in configs]
    if not configs:  # nothing to run (Ray Tune refuses an empty grid)
        return []
    return _run_on_ray(list(configs), address, scheduler, Path(storage), name, resume)


# ------------------------------------------------------------------------ Ray Tune


def _tune_report(update: int, total_rollouts: int, cost: Tensor) -> None:
    """``tune.report`` of one curve point: the mean cost, its log10 and each run's cost."""
    from ray import tune

    cost = cost.detach().cpu().double()
    mean = float(cost.mean())
    values = {
        "update": update,
        "total_rollouts": total_rollouts,
        "noiseless_cost": mean,
        METRIC: _log10(mean),
    }
    values.update({f"cost_run_{r}": float(c) for r, c in enumerate(cost.tolist())})
    tune.report(values)


def _log10(cost: float) -> float:
    """log10 of a cost, kept finite (±:data:`LOG10_LIMIT`; NaN counts as the largest) so that
    Ray's loggers and schedulers see a number."""
    if math.isnan(cost) or cost == math.inf:
        return LOG10_LIMIT
    return min(max(math.log10(cost), -LOG10_LIMIT), LOG10_LIMIT) if cost > 0 else -LOG10_LIMIT


def _trainable(space: dict[str, Any]) -> None:
    """A Ray Tune trial: learn ``space["config"]`` and report every update."""
    from ray import tune

    result = run_trial(TrainConfig(**space["config"]), _tune_report)
    # How it ended, with the last point's metric (the largest if it has none) for Ray's tables.
    last = _log10(float(result.costs[-1].mean())) if len(result.costs) else LOG10_LIMIT
    final = {"update": -1, "status": result.status, METRIC: last}
    if result.theta is not None:
        final["theta"] = result.theta.tolist()
    tune.report(final)


def _run_on_ray(
    configs: list[TrainConfig],
    address: str | None,
    scheduler: str,
    storage: Path,
    name: str,
    resume: bool,
) -> list[TrialResult]:
    try:
        import ray
        from ray import tune
        from ray.tune.logger import CSVLoggerCallback, JsonLoggerCallback

        from torchpi2.ray_board import CurveBoard
    except ImportError as err:
        raise RuntimeError(
            "--ray needs Ray Tune: pip install 'torchpi2[sweep]' (or 'ray[tune]')"
        ) from err
    if not ray.is_initialized():
        kwargs = {"address": address} if address else {}
        ray.init(include_dashboard=False, log_to_driver=False, **kwargs)
    path = storage.resolve() / name
    trainable = tune.with_resources(_trainable, {"cpu": 1})
    if resume:
        if not tune.Tuner.can_restore(str(path)):
            raise RuntimeError(f"no Ray Tune sweep to resume at {path}")
        tuner = tune.Tuner.restore(str(path), trainable, restart_errored=True)
    else:
        stopper = _scheduler(scheduler, configs)
        space = {"config": tune.grid_search([dataclasses.asdict(c) for c in configs])}
        tuner = tune.Tuner(
            trainable,
            param_space=space,
            tune_config=tune.TuneConfig(
                metric=METRIC,
                mode="min",
                scheduler=stopper,
                reuse_actors=True,
            ),
            run_config=tune.RunConfig(
                name=name,
                storage_path=str(storage.resolve()),
                callbacks=[CSVLoggerCallback(), JsonLoggerCallback(), CurveBoard()],
                failure_config=tune.FailureConfig(max_failures=MAX_FAILURES),
                verbose=0,
            ),
        )
    with _result_buffer(RESULT_BUFFER if scheduler == "none" else SCHEDULER_BUFFER):
        grid = tuner.fit()
        for _ in range(MAX_FAILURES):  # trials Ray Tune gave up on: restart them from its state
            if not grid.num_errors or not all(_finished(r, scheduler) for r in grid):
                break
            grid = tune.Tuner.restore(str(path), trainable, restart_errored=True).fit()
    unfinished = sum(not _finished(result, scheduler) for result in grid)
    if unfinished:  # Ray Tune's SIGINT handler ended the fit early and saved its state
        raise SweepInterrupted(
            f"interrupted: {unfinished} of {len(grid)} trials of {path} unfinished; continue "
            "with --ray-resume (resume=True)"
        )
    by_config = {}
    for result in grid:
        if result.config:
            by_config[repr(TrainConfig(**result.config["config"]))] = result
        else:  # failed before its first report: its number in the grid is in its folder's name
            number = re.search(r"_(\d{5})_", Path(str(result.path)).name)
            if number is not None and int(number.group(1)) < len(configs):
                by_config[repr(configs[int(number.group(1))])] = result
    return [_from_ray(config, by_config.get(repr(config))) for config in configs]


def _finished(result: Any, scheduler: str) -> bool:
    """Whether a Ray Tune result is a trial that ended: with its final report, with an error,
    or (under a scheduler) stopped after some reports; a trial that never started or was cut
    by Ctrl-C has not."""
    if result.error is not None:
        return True
    metrics = result.metrics or {}
    if not result.config or not metrics:
        return False
    return metrics.get("update") == -1 or scheduler != "none"


def _scheduler(name: str, configs: Sequence[TrainConfig]) -> Any:
    """Ray Tune's scheduler of :data:`SCHEDULERS` ``name`` (``None`` for ``"none"``)."""
    from ray.tune.schedulers import ASHAScheduler, MedianStoppingRule

    if name == "none":
        return None
    if name == "median":
        return MedianStoppingRule(time_attr="update", grace_period=10)
    # ASHA stops every trial that reaches max_t (100 updates unless told), before its final
    # report: one more than the longest trial's updates lets every trial end by itself.
    longest = 1
    for config in configs:
        with suppress(TrainingError):  # a config that cannot run is recorded as diverged
            longest = max(longest, fill_defaults(config).updates)
    return ASHAScheduler(time_attr="update", max_t=longest + 1, grace_period=10, reduction_factor=3)


_BUFFER_VARIABLES = (
    "TUNE_RESULT_BUFFER_LENGTH",
    "TUNE_RESULT_BUFFER_MIN_TIME_S",
    "TUNE_RESULT_BUFFER_MAX_TIME_S",
)


@contextmanager
def _result_buffer(size: int) -> Iterator[None]:
    """Ray Tune's result buffering for one ``fit``: up to ``size`` reports per remote call,
    waiting at most ``size`` seconds for them.

    The buffer is Ray's environment variables, read when ``fit`` starts; if the caller set
    ``TUNE_RESULT_BUFFER_LENGTH``, all three are left as the caller set them. Ray 2.61 passes
    the length and the time to ``Trainable.train_buffered`` in swapped order, and takes the time
    from the *minimum* time on a small cluster, so all three get the same number, which means
    the same either way round.
    """
    saved = {name: os.environ.get(name) for name in _BUFFER_VARIABLES}
    if saved["TUNE_RESULT_BUFFER_LENGTH"] is None:
        os.environ.update(dict.fromkeys(_BUFFER_VARIABLES, str(size)))
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def _from_ray(config: TrainConfig, result: Any) -> TrialResult:
    """A :class:`TrialResult` from a Ray Tune result (its reports are the curve)."""
    if result is None:
        return TrialResult(config, np.zeros(0), np.zeros((0, config.runs)), 0.0, "diverged: lost")
    frame, metrics = result.metrics_dataframe, result.metrics or {}
    final = metrics if metrics.get("update") == -1 else None
    if frame is None or "update" not in frame or (result.error is not None and final is None):
        # The worker, its node or Ray failed, also on every retry.
        why = " ".join(str(result.error).split())[:200] if result.error is not None else "no data"
        empty = np.zeros((0, config.runs))
        return TrialResult(config, np.zeros(0), empty, 0.0, f"fault: {why}")
    restarts = np.flatnonzero(frame["update"].to_numpy() == 0)
    if len(restarts):  # a retried trial's reports: those of its last attempt
        frame = frame.iloc[restarts[-1] :]
    frame_ok = frame[frame["update"] >= 0]
    columns = [f"cost_run_{r}" for r in range(config.runs)]
    if len(frame_ok) and all(c in frame_ok for c in columns):
        costs = frame_ok[columns].to_numpy()
        rollouts = frame_ok["total_rollouts"].to_numpy().astype(int)
    else:  # the trial could not start (its only report is how it ended)
        costs, rollouts = np.zeros((0, config.runs)), np.zeros(0, dtype=int)
    seconds = float(frame_ok["time_this_iter_s"].sum()) if "time_this_iter_s" in frame else 0.0
    if final is None:  # a scheduler ended it before its last report
        status, theta = "stopped early", None
    else:
        status = str(final["status"])
        theta = np.asarray(final["theta"]) if "theta" in final else None
    return TrialResult(config, rollouts, costs, seconds, status, theta)


@dataclass(frozen=True)
class Engine:
    """Where a sweep's trials run: :func:`run_trials`'s options, one Ray experiment per batch."""

    ray: bool = False
    address: str | None = None
    scheduler: str = "none"
    storage: str = "ray_results"
    name: str = "sweep"
    resume: bool = False

    def run(self, configs: Sequence[TrainConfig], label: str) -> list[TrialResult]:
        """Run one batch of trials (``label`` names its Ray experiment within the sweep).

        On resume, a batch the interrupted sweep never started is run from its beginning, as
        long as some batch of the sweep exists in ``storage``.
        """
        name = f"{self.name}-{label}"
        resume = self.resume
        if resume and not (Path(self.storage) / name).exists():
            resume = not any(Path(self.storage).glob(f"{self.name}-*"))
        return run_trials(
            configs,
            ray=self.ray,
            address=self.address,
            scheduler=self.scheduler,
            storage=self.storage,
            name=name,
            resume=resume,
        )


LOCAL = Engine()
"""Every trial in this process, one after the other."""
