"""A command-line training run: :func:`train` runs one :class:`~torchpi2.jobs.Job` with a run
directory, TensorBoard, trajectory figures, a progress bar, ``summary.json`` and checkpoints.

The loop is ``Learner.learn``; the run's callbacks around it (:class:`~torchpi2.learners.Callback`)
are in :mod:`torchpi2.callbacks`, its directory and files (paths, resume, ``summary.json``) in
:mod:`torchpi2.rundir`.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from typing import Any

import torch

from torchpi2.callbacks import Checkpointer, Figures, ProgressBar, _reason, log_band
from torchpi2.checkpoints import (
    PathError,
    RunLock,
    load_checkpoint,
)
from torchpi2.config import config_fields
from torchpi2.jobs import Job, TrainConfig, TrainingError, build
from torchpi2.learners import Callback
from torchpi2.logging import (
    BAND_LAYOUT,
    Logger,
    MultiLogger,
    TensorBoardLogger,
    hparams_markdown,
)
from torchpi2.options import declared
from torchpi2.rundir import _same_file, check_paths, new_run_dir, restore, resumed_config
from torchpi2.threads import CROSSOVER, DEFAULT_THREADS, job_threads, update_values

FIGURES = 5
"""Figures of a run after the initial one when ``--plot-every`` is not given (drawing and PNG
encoding them is the largest cost of a short run after importing torch)."""


def train(
    config: TrainConfig,
    logger: Logger | None = None,
    callbacks: Sequence[Callback] = (),
    given: Collection[str] | None = None,
) -> dict[str, Any]:
    """Run one job; returns the summary (also written to ``summary.json`` in the run directory).

    Every path is checked, the ``save`` file locked (``{save}.lock`` with the PID) and the job
    built before the first roll-out. During the run the checkpoint (with ``save``) and the
    summary are written every ``save_every`` updates (default: every 30 s of learning),
    atomically. On a failed update (e.g. a NaN cost), a failed write or an interrupt
    (``KeyboardInterrupt``, which SIGTERM raises under :mod:`torchpi2.cli`) they are written with
    everything learned up to the last good update, then :class:`TrainingError` or the interrupt is
    raised; the interrupt carries ``saved_to``, the checkpoint written (else ``None``), and
    ``write_error``. ``callbacks`` run after the run's own (e.g. to stop on a signal). ``given``:
    the settings the command line gave, for ``resume`` (see
    :func:`~torchpi2.rundir.resumed_config`).
    """
    checkpoint = None
    if config.resume is not None:
        try:
            checkpoint = load_checkpoint(config.resume)
        except PathError as err:
            raise TrainingError(str(err)) from None
        config = resumed_config(config, checkpoint, given)
    check_paths(config)
    lock = None if config.save is None else RunLock(config.save, "--save")
    try:
        if lock is not None:
            try:
                lock.acquire()
            except PathError as err:
                raise TrainingError(str(err)) from None
            except OSError as err:
                raise TrainingError(
                    f"--save {config.save!r}: no lock file: {_reason(err)}"
                ) from None
        return _run(config, checkpoint, logger, callbacks)
    finally:
        if lock is not None:
            lock.release()


def _run(
    config: TrainConfig,
    checkpoint: dict[str, Any] | None,
    logger: Logger | None,
    callbacks: Sequence[Callback],
) -> dict[str, Any]:
    """:func:`train` once its paths are checked and its checkpoint file locked; the task's
    resources (simulator worker processes) are released at the end, whatever happens."""
    job = build(config)
    try:
        return _learn(job, checkpoint, logger, callbacks)
    finally:
        close = getattr(job.task, "close", None)
        if callable(close):
            close()


def _learn(
    job: Job,
    checkpoint: dict[str, Any] | None,
    logger: Logger | None,
    callbacks: Sequence[Callback],
) -> dict[str, Any]:
    """The run of a built job: its run directory, logs, figures, checkpoints and summary."""
    config, learner = job.config, job.learner
    saved_updates = None
    if checkpoint is not None:
        history = restore(job, checkpoint, str(config.resume))
        if learner.updates >= config.updates:
            raise TrainingError(
                f"checkpoint {config.resume!r} already has {learner.updates} updates; "
                f"ask for more with --updates"
            )
        if config.save is not None and _same_file(config.save, str(config.resume)):
            saved_updates = learner.updates
    else:
        history = learner.start_history(job.task)
    run_dir = new_run_dir(config)
    values = update_values(
        config.runs, config.rollouts or 1, job.task.dmp.n_steps, job.task.dmp.dof
    )
    threads = config.threads or job_threads(values)
    if config.verbose:
        why = (
            "--threads" if config.threads else f"{values} values per update, crossover {CROSSOVER}"
        )
        print(f"threads: {threads} ({why}; torch's default {DEFAULT_THREADS})", flush=True)
    board = TensorBoardLogger(run_dir)
    log: Logger = board if logger is None else MultiLogger(board, logger)
    settings = {f.name: getattr(config, f.name) for f in config_fields()}
    flags = {**declared(type(job.task)), **declared(type(learner))}
    options = {**config.task_options, **config.learner_options}
    flagged = {name: value for name, value in options.items() if name in flags}
    hparams = {**settings, **flagged, **job.task.describe(), **learner.hparams()}
    every = -(-config.updates // FIGURES) if config.plot_every is None else config.plot_every
    figures = Figures(job, log, every)
    checkpointer = Checkpointer(job, run_dir, history, saved_updates)
    run_callbacks: list[Callback] = [checkpointer, figures, *callbacks]
    bar = ProgressBar(job) if config.progress else None
    if bar is not None:
        run_callbacks.append(bar)
    previous_threads = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        if checkpoint is None:
            log.log_text("hyperparameters", hparams_markdown(hparams))
            initial = history.costs[0]
            log.log_scalars(
                {"charts/noiseless_cost": float(initial.mean()), **job.task.scalars(initial)}, 0
            )
            log.log_layout(BAND_LAYOUT)
            log_band(log, initial, 0, 0)
            figures.keep(0)
        job.learn(logger=log, callbacks=run_callbacks, history=history)
    except KeyboardInterrupt as err:
        _finish(bar, checkpointer, figures, log, hparams, previous_threads)
        err.saved_to = config.save if checkpointer.error is None else None  # type: ignore[attr-defined]
        err.write_error = checkpointer.error  # type: ignore[attr-defined]
        raise
    except BaseException:
        _finish(bar, checkpointer, figures, log, hparams, previous_threads)
        raise
    result = _finish(bar, checkpointer, figures, log, hparams, previous_threads)
    if checkpointer.error is not None:
        raise TrainingError(checkpointer.error)
    if history.failure is not None:
        kept = f"; checkpoint {config.save} keeps the last good theta" if config.save else ""
        raise TrainingError(history.failure + kept)
    return result


def _finish(
    bar: ProgressBar | None,
    checkpointer: Checkpointer,
    figures: Figures,
    log: Logger,
    hparams: dict[str, Any],
    threads: int,
) -> dict[str, Any]:
    """End a run: close the bar, write the checkpoint and summary, draw the figures, write the
    hparams, close the log and give torch back its ``threads``."""
    if bar is not None:
        bar.close()
    result = checkpointer.save()
    try:
        figures.render()
    finally:
        log.log_hparams(hparams, {"hparam/final_cost": result["final_cost"]})
        log.close()
        torch.set_num_threads(threads)
    return result
