"""A command-line training run: :func:`train` runs one :class:`~torchpi2.jobs.Job` with a run
directory, TensorBoard, trajectory figures, a progress bar, ``summary.json`` and checkpoints.

The loop is ``Learner.learn``; everything here is a :class:`~torchpi2.learners.Callback` around it.
"""

from __future__ import annotations

import dataclasses
import json
from datetime import datetime
from pathlib import Path
from typing import Any

import torch

from torchpi2.jobs import Job, TrainConfig, TrainingError, build
from torchpi2.learners import Callback, History, Learner
from torchpi2.logging import Logger, MultiLogger, TensorBoardLogger, hparams_markdown


def load_checkpoint(path: str) -> dict[str, Any]:
    """Read a checkpoint written by :func:`train`, with a clear error if it cannot be used."""
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except FileNotFoundError as err:
        raise TrainingError(f"checkpoint {path!r} not found") from err
    except Exception as err:  # torch raises many types for corrupt files
        raise TrainingError(f"checkpoint {path!r} is not readable: {err}") from err
    if not isinstance(state, dict) or not {"config", "learner", "generator"} <= state.keys():
        raise TrainingError(f"checkpoint {path!r} is not a torchpi2 checkpoint")
    return state


def new_run_dir(config: TrainConfig) -> Path:
    """``{logdir}/{task}__{learner}__{seed}__{time}``, made unique."""
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    base = Path(config.logdir) / f"{config.task}__{config.learner}__{config.seed}__{stamp}"
    path, n = base, 1
    while path.exists():
        path, n = base.with_name(f"{base.name}-{n}"), n + 1
    path.mkdir(parents=True)
    return path


class Checkpointer(Callback):
    """Writes the checkpoint of a run (when ``config.save`` is set).

    It remembers the generator state at the start of the update in progress, so that an update
    interrupted before θ changed is redone from the same random numbers on resume.
    """

    def __init__(self, job: Job, run_dir: Path, history: History) -> None:
        self.job, self.run_dir, self.history = job, run_dir, history
        self.pending = (job.learner.updates, job.generator.get_state())

    def before_update(self, learner: Learner) -> None:
        self.pending = (learner.updates, self.job.generator.get_state())

    def generator_state(self) -> torch.Tensor:
        updates, state = self.pending
        return state if self.job.learner.updates == updates else self.job.generator.get_state()

    def save(self) -> None:
        path = self.job.config.save
        if path is None:
            return
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        torch.save(
            {
                "config": dataclasses.asdict(self.job.config),
                "learner": self.job.learner.state_dict(),
                "generator": self.generator_state(),
                "history": self.history.state_dict(),
                "run_dir": str(self.run_dir),
            },
            path,
        )


class Figures(Callback):
    """The ``trajectories`` figure of the task (initial vs now, run 0) every ``every`` updates
    and after the last one."""

    def __init__(self, job: Job, log: Logger, every: int) -> None:
        self.job, self.log, self.every = job, log, every
        self.initial_theta = job.task.initial_theta()

    def plot(self, update: int) -> None:
        task, theta = self.job.task, self.job.learner.theta
        with torch.no_grad():  # θ [1, d, p] is constant in time: trajectories are [T, d]
            first = task.rollout(self.initial_theta[None])
            now = task.rollout(theta[0][None])
        figure = task.figure({"initial": first, f"update {update}": now})
        self.log.log_figure("trajectories", figure, update)

    def after_update(self, learner: Learner, metrics: dict[str, Any], history: History) -> None:
        if learner.updates % self.every == 0 or learner.updates == self.job.config.updates:
            self.plot(learner.updates)


class ProgressBar(Callback):
    """A tqdm bar with the noiseless cost."""

    def __init__(self, job: Job) -> None:
        from tqdm import tqdm

        config = job.config
        desc = f"{config.learner} {config.task}"
        self.bar = tqdm(total=config.updates, initial=job.learner.updates, desc=desc)

    def after_update(self, learner: Learner, metrics: dict[str, Any], history: History) -> None:
        self.bar.update(1)
        self.bar.set_postfix(cost=f"{metrics['charts/noiseless_cost']:.4g}")

    def close(self) -> None:
        self.bar.close()


def summary(job: Job, history: History, run_dir: Path) -> dict[str, Any]:
    """The run's results (also written to ``summary.json`` in the run directory)."""
    costs = history.costs.cpu()  # [U + 1, R]
    result = {
        "task": job.config.task,
        "learner": job.config.learner,
        "updates": job.learner.updates,
        "initial_cost": float(costs[0].mean()),
        "final_cost": float(costs[-1].mean()),
        "final_cost_std": float(costs[-1].std()) if costs.shape[1] > 1 else 0.0,
        "costs": costs.mean(1).tolist(),
        "costs_per_run": costs.T.tolist(),
        "total_rollouts": history.total_rollouts,
        "wall_time_s": history.wall_time_s,
        "failure": history.failure,
        "run_dir": str(run_dir),
        "config": dataclasses.asdict(job.config),
    }
    (run_dir / "summary.json").write_text(json.dumps(result, indent=1))
    return result


def train(config: TrainConfig, logger: Logger | None = None) -> dict[str, Any]:
    """Run one job; returns the summary (also written to ``summary.json`` in the run directory).

    On a failed update (e.g. a NaN cost) or Ctrl-C, the checkpoint (if ``save`` is set) and the
    summary keep everything learned up to the last good update, then :class:`TrainingError` or
    ``KeyboardInterrupt`` is raised.
    """
    checkpoint = None
    if config.resume is not None:
        checkpoint = load_checkpoint(config.resume)
        saved = TrainConfig(**checkpoint["config"])
        config = dataclasses.replace(
            saved,
            updates=config.updates if config.updates is not None else saved.updates,
            save=config.save,
            resume=config.resume,
            progress=config.progress,
        )
    job = build(config)
    config, learner = job.config, job.learner
    if checkpoint is not None:
        learner.load_state_dict(checkpoint["learner"])
        job.generator.set_state(checkpoint["generator"])
        history = History.from_state_dict(checkpoint["history"], job.task.dmp.device)
        run_dir = Path(checkpoint["run_dir"])
        run_dir.mkdir(parents=True, exist_ok=True)
        if learner.updates >= config.updates:
            raise TrainingError(
                f"checkpoint {config.resume!r} already has {learner.updates} updates; "
                f"ask for more with --updates"
            )
    else:
        history = History()
        history.record(learner.evaluate(job.task), learner.total_rollouts)
        run_dir = new_run_dir(config)
    board = TensorBoardLogger(run_dir)
    log: Logger = board if logger is None else MultiLogger(board, logger)
    hparams = {**dataclasses.asdict(config), **job.task.describe(), **learner.hparams()}
    hparams = {k: v for k, v in hparams.items() if k not in ("task_options", "learner_options")}
    figures = Figures(job, log, config.plot_every or -(-config.updates // 10))  # ~10 a run
    checkpointer = Checkpointer(job, run_dir, history)
    callbacks: list[Callback] = [checkpointer, figures]
    bar = ProgressBar(job) if config.progress else None
    if bar is not None:
        callbacks.append(bar)
    try:
        if checkpoint is None:
            log.log_text("hyperparameters", hparams_markdown(hparams))
            figures.plot(0)
        job.learn(logger=log, callbacks=callbacks, history=history)
    finally:
        if bar is not None:
            bar.close()
        checkpointer.save()
        result = summary(job, history, run_dir)
        log.log_hparams(hparams, {"hparam/final_cost": result["final_cost"]})
        log.close()
    if history.failure is not None:
        kept = f"; checkpoint {config.save} keeps the last good theta" if config.save else ""
        raise TrainingError(history.failure + kept)
    return result
