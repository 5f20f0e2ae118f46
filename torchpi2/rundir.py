"""A run's directory and files: the run directory, the paths checked before any work, the
resumed config and checkpoint (every field checked against the job) and ``summary.json``."""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
from collections.abc import Collection
from datetime import datetime
from pathlib import Path
from typing import Any

import torch

from torchpi2.checkpoints import PathError, check_output_dir, check_output_file, save_json
from torchpi2.config import OWNERS, config_fields, config_from_dict, flag
from torchpi2.jobs import Job, TrainConfig, TrainingError
from torchpi2.learners import History, Learner
from torchpi2.options import constructor_default

RESUMABLE = (
    "updates",
    "save",
    "save_every",
    "resume",
    "plot_every",
    "progress",
    "threads",
    "verbose",
    "logdir",
    "overwrite",
)
"""Settings a resume may change; every other setting is the checkpoint's. Where files are
written (``logdir``, ``save``) is always the command line's, never the checkpoint's."""


def new_run_dir(config: TrainConfig) -> Path:
    """``{logdir}/{task}__{learner}__{seed}__{time}``, made unique without a race: two runs that
    start in the same second get two directories."""
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    base = Path(config.logdir) / f"{config.task}__{config.learner}__{config.seed}__{stamp}"
    try:
        base.parent.mkdir(parents=True, exist_ok=True)
        for n in itertools.count():
            path = base if n == 0 else base.with_name(f"{base.name}-{n}")
            try:
                path.mkdir()
            except FileExistsError:
                continue
            return path
    except OSError as err:
        raise TrainingError(
            f"--logdir {config.logdir!r}: cannot make the run directory: {err.strerror}"
        ) from None
    raise AssertionError("unreachable")


def check_paths(config: TrainConfig) -> None:
    """Every path of ``config`` usable, before any work: one :class:`TrainingError` naming the
    path and the reason otherwise. An existing ``--save`` file is replaced only when it is the
    ``--resume`` file or with ``--overwrite``; an input of the run (``--urdf``) never."""
    urdf = config.task_options.get("urdf")
    inputs = {"--urdf": str(urdf)} if urdf else {}
    try:
        if config.save is not None:
            save = check_output_file(config.save, "--save", inputs)
            resumed = config.resume is not None and _same_file(save, config.resume)
            if save.exists() and not resumed and not config.overwrite:
                raise PathError(
                    f"--save {config.save!r} exists; --resume {config.save} continues its run, "
                    "--overwrite replaces it"
                )
        check_output_dir(config.logdir, "--logdir")
    except PathError as err:
        raise TrainingError(str(err)) from None


def _same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def resumed_config(
    config: TrainConfig, checkpoint: dict[str, Any], given: Collection[str] | None = None
) -> TrainConfig:
    """The checkpoint's config with the settings a resume may change taken from ``config``;
    the checkpoint goes on being written to the resumed file unless ``config.save`` says
    otherwise.

    ``given``: the names of the settings and task or learner options the command line gave
    (``None``: the settings that differ from their default and every option of ``config``).
    Raises :class:`TrainingError` listing the given ones that contradict the checkpoint (where
    the checkpoint's options lack one, its class's default counts), or naming a checkpoint
    config that is not one.
    """
    try:
        saved = config_from_dict(checkpoint["config"])
    except ValueError as err:
        raise TrainingError(f"checkpoint {config.resume!r}: {err}") from None
    default = TrainConfig()
    options = {**config.task_options, **config.learner_options}
    if given is None:
        given = {
            f.name for f in config_fields() if getattr(config, f.name) != getattr(default, f.name)
        } | set(options)
    pairs = [(f.name, getattr(config, f.name), getattr(saved, f.name)) for f in config_fields()]
    pairs += [(name, value, _saved_option(saved, name)) for name, value in options.items()]
    clashes = [
        f"{flag(name)} {value} (checkpoint: {was})"
        for name, value, was in pairs
        if name not in RESUMABLE and name in given and value != was
    ]
    if clashes:
        allowed = ", ".join(flag(name) for name in RESUMABLE if name != "progress")
        raise TrainingError(
            f"--resume {config.resume} continues the checkpoint's run and cannot change "
            f"{'; '.join(clashes)}; only {allowed} and --no-progress may change"
        )
    return dataclasses.replace(
        saved,
        updates=config.updates if config.updates is not None else saved.updates,
        save=config.save if config.save is not None else config.resume,
        save_every=config.save_every,
        resume=config.resume,
        plot_every=config.plot_every if config.plot_every is not None else saved.plot_every,
        progress=config.progress,
        logdir=config.logdir,
        overwrite=config.overwrite,
    )


def _saved_option(saved: TrainConfig, name: str) -> Any:
    """The value of the task or learner option ``name`` in the checkpoint's config ``saved``:
    its own, else its task's or learner's default."""
    for kind in OWNERS:
        options = getattr(saved, f"{kind}_options")
        if name in options:
            return options[name]
    for kind in OWNERS:
        default = constructor_default(OWNERS[kind][getattr(saved, kind)], name)
        if default is not None:
            return default
    return None


def restore(job: Job, checkpoint: dict[str, Any], name: str) -> History:
    """Load a checkpoint's learner, generator and history into ``job``, every field checked
    against the job before it is used; returns the history. Raises :class:`TrainingError`."""
    learner = job.learner
    try:
        learner.load_state_dict(checkpoint["learner"])
        state = checkpoint["generator"]
        want = job.generator.get_state()
        if not isinstance(state, torch.Tensor) or state.dtype != want.dtype:
            raise ValueError("its generator state is not a byte tensor")
        if state.shape != want.shape:
            raise ValueError(f"its generator state is {list(state.shape)}, not {list(want.shape)}")
        history = checked_history(checkpoint["history"], learner)
        job.generator.set_state(state)
    except (KeyError, TypeError, ValueError, RuntimeError, IndexError) as err:
        raise TrainingError(f"checkpoint {name!r} does not fit: {err}") from None
    return history


def checked_history(state: Any, learner: Learner) -> History:
    """The :class:`History` of a checkpoint, its fields' types and shapes checked against
    ``learner``'s updates and runs (``ValueError``); its failure cleared (a resume retries)."""
    if not isinstance(state, dict):
        raise ValueError("its history is not a dict")
    entries = learner.updates + 1
    cost, rollouts = state.get("cost"), state.get("total_rollouts")
    if not isinstance(cost, torch.Tensor) or tuple(cost.shape) != (entries, learner.runs):
        shape = list(cost.shape) if isinstance(cost, torch.Tensor) else type(cost).__name__
        raise ValueError(f"its history costs are {shape}, not [{entries}, {learner.runs}]")
    if not isinstance(rollouts, list) or len(rollouts) != entries:
        raise ValueError(f"its history roll-outs are not a list of {entries} counts")
    if not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in rollouts):
        raise ValueError("its history roll-outs are not counts")
    seconds = state.get("wall_time_s")
    if isinstance(seconds, bool) or not isinstance(seconds, int | float) or not seconds >= 0:
        raise ValueError(f"its history wall_time_s must be a number >= 0, got {seconds!r}")
    if not math.isfinite(seconds):
        raise ValueError(f"its history wall_time_s is {seconds}")
    history = History.from_state_dict(
        {**state, "cost": cost.to(learner.theta.dtype), "failure": None}, learner.theta.device
    )
    return history


def summary(job: Job, history: History, run_dir: Path, write: bool = True) -> dict[str, Any]:
    """The run's results (also written to ``summary.json`` in the run directory with
    ``write``)."""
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
        "threads": torch.get_num_threads(),
        "run_dir": str(run_dir),
        "config": dataclasses.asdict(job.config),
    }
    if write:
        save_json(run_dir / "summary.json", result)
    return result
