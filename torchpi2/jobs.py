"""The one job path: a :class:`TrainConfig` → :func:`build` → a :class:`Job` → ``Learner.learn``.

``train.py`` (:mod:`torchpi2.cli`), every experiment, the benchmarks and the tests build their
task, learner and random generator here, so they all start from the same θ and the same random
numbers for the same settings. :func:`train` adds what a command-line run needs: a run directory,
TensorBoard, figures, a progress bar, ``summary.json`` and checkpoints.

Every field of :class:`TrainConfig` is a ``train.py`` flag: its type, default, help text and check
are declared once, on the field (:func:`~torchpi2.config.option`, in :mod:`torchpi2.config`); the
task's and learner's options travel in its ``task_options`` and ``learner_options``, declared
beside their classes (:mod:`torchpi2.options`). :mod:`torchpi2.cli` derives the parser from both.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import psutil
import torch

from torchpi2.config import DTYPES, OWNERS, TrainConfig, check_options, flag, job_options
from torchpi2.defaults import TunedRowWarning, substitution, tuned
from torchpi2.learners import LEARNERS, Callback, History, Learner
from torchpi2.learners.core import MetricsSink
from torchpi2.tasks import TASKS, Task


class TrainingError(RuntimeError):
    """A run stopped on bad input or a failed update; the message says what and what was kept."""


# ----------------------------------------------------------------------- defaults

LEARNER_SETTINGS = ("rollouts", "noise_std", "exploration", "anneal", "reuse", "learning_rate")
"""The job settings a learner takes where its :meth:`~torchpi2.learners.Learner.defaults` names
them (a sampling learner's exploration, a gradient learner's step size)."""


def fill_defaults(config: TrainConfig) -> TrainConfig:
    """A copy of ``config`` with the tuned table's and the task's defaults filled in, every value
    checked. Raises :class:`TrainingError` naming the flag of a bad value."""
    for option, _ in job_options():
        value = getattr(config, option.name)
        if value is None:
            continue
        if option.name in OWNERS and value not in OWNERS[option.name]:
            choices = ", ".join(OWNERS[option.name])
            raise TrainingError(f"unknown {option.name} {value!r}; choose from {choices}")
        try:
            option.validate(value)
        except ValueError as err:
            raise TrainingError(f"{option.flag}: {err}") from None
    check_given_options(config)
    task_cls, learner_cls = TASKS[config.task], LEARNERS[config.learner]
    reason = learner_cls.unsuitable(task_cls)
    if reason is not None:
        raise TrainingError(f"learner {config.learner!r} {reason}")
    dof = task_cls.tuning_dof(config.task_options)
    table = tuned(config.learner, config.task, dof, noise=config.dynamics_noise)
    settings = learner_cls.defaults(task_cls)
    given = [name for name in LEARNER_SETTINGS if getattr(config, name) is not None]
    refused = [flag(name) for name in given if name not in settings]
    if refused:
        raise TrainingError(f"learner {config.learner!r} does not take {', '.join(refused)}")
    filled = {
        name: table.get(name, default) if getattr(config, name) is None else getattr(config, name)
        for name, default in settings.items()
    }
    if "reuse" in filled:
        filled["reuse"] = int(filled["reuse"])
    given_rollouts = config.rollouts is not None and config.reuse is None
    if "reuse" in settings and given_rollouts and filled["reuse"] >= config.rollouts:
        source = "the tuned table's" if "reuse" in table else f"task {config.task!r}'s"
        raise TrainingError(
            f"--rollouts {config.rollouts} is too few for {source} reuse of "
            f"{filled['reuse']} roll-outs; pass --reuse K with K < {config.rollouts} too"
        )
    if "learning_rate" in settings and filled["learning_rate"] is None:
        raise TrainingError(
            f"no tuned learning rate for {config.learner} on {config.task}; "
            f"pass --learning-rate (experiments/tune.py finds one)"
        )
    return dataclasses.replace(
        config,
        **filled,
        updates=table.get("updates", task_cls.default_updates)
        if config.updates is None
        else config.updates,
        task_options={**table.get("task", {}), **config.task_options},
        learner_options={**table.get("learner", {}), **config.learner_options},
    )


def learner_keywords(config: TrainConfig, task: Task) -> dict[str, Any]:
    """The constructor keywords of the filled-in ``config``'s job settings that its learner takes
    (:data:`LEARNER_SETTINGS` named by its :meth:`~torchpi2.learners.Learner.defaults`): the
    noise std as the task's exploration std, annealing over the run's updates."""
    keywords: dict[str, Any] = {}
    for name in LEARNERS[config.learner].defaults(type(task)):
        value = getattr(config, name)
        if name == "anneal":
            keywords["anneal_updates"] = config.updates if value else None
        elif name == "noise_std":
            keywords["noise_std"] = task.exploration_std(value)
        else:
            keywords[name] = value
    return keywords


def check_given_options(config: TrainConfig) -> None:
    """Refuse task and learner options that their classes do not take, or a declared one of the
    wrong type or range (:func:`~torchpi2.config.check_options`), as :class:`TrainingError`."""
    for kind in OWNERS:
        try:
            check_options(kind, getattr(config, kind), getattr(config, f"{kind}_options"))
        except ValueError as err:
            raise TrainingError(str(err)) from None


def resolve_device(name: str) -> torch.device:
    """``torch.device(name)``, checking that it exists on this machine."""
    try:
        device = torch.device(name)
    except RuntimeError as err:
        raise TrainingError(f"bad device {name!r}: {err}") from err
    if device.type not in ("cpu", "cuda"):
        raise TrainingError(f"device {name!r} is not supported; use cpu, cuda or cuda:N")
    if device.type == "cuda" and not torch.cuda.is_available():
        raise TrainingError(f"device {name!r} requested but CUDA is not available here")
    if device.type == "cuda" and (device.index or 0) >= torch.cuda.device_count():
        raise TrainingError(
            f"device {name!r} does not exist; CUDA devices here: {torch.cuda.device_count()}"
        )
    return device


WORKING_COPIES = 3
"""Memory of an update in units of one dense exploration tensor ``[R, K, T, d, p]`` (which the
compact exploration never builds): a margin over the 1.3-2.1 that ``scripts/update_memory.py``
measured for PI² on the via-point, reach and 2-, 10- and 50-DOF arm tasks (growth of the peak
resident memory over three updates, float64)."""


def available_memory(device: torch.device) -> int:
    """Bytes free for tensors on ``device`` (a GPU's free memory, else the available RAM)."""
    if device.type == "cuda":
        return int(torch.cuda.mem_get_info(device)[0])
    return int(psutil.virtual_memory().available)


def update_bytes(config: TrainConfig, task: Task) -> int:
    """Estimated memory of one update of ``config`` on ``task`` in bytes."""
    dmp = task.dmp
    values = config.runs * (config.rollouts or 1) * dmp.n_steps * dmp.dof * dmp.n_basis
    return values * torch.finfo(dmp.dtype).bits // 8 * WORKING_COPIES


def check_memory(config: TrainConfig, task: Task) -> None:
    """Refuse a job whose update would not fit in the free memory, before allocating it."""
    need, free = update_bytes(config, task), available_memory(task.dmp.device)
    if need > free:
        gib = 2.0**30
        raise TrainingError(
            f"--runs {config.runs} × --rollouts {config.rollouts or 1}: one update needs about "
            f"{need / gib:.1f} GiB, more than the {free / gib:.1f} GiB free on "
            f"{task.dmp.device}; use fewer runs or roll-outs"
        )


# ------------------------------------------------------------------------- the job


@dataclass
class Job:
    """A task, a learner and the one random generator of a filled-in config."""

    config: TrainConfig
    task: Task
    learner: Learner
    generator: torch.Generator

    def learn(
        self,
        updates: int | None = None,
        logger: MetricsSink | None = None,
        callbacks: Sequence[Callback] = (),
        history: History | None = None,
    ) -> History:
        """``Learner.learn`` on the job's task and generator; by default up to
        ``config.updates`` updates in all."""
        if updates is None:
            updates = self.config.updates - self.learner.updates
        return self.learner.learn(
            self.task, updates, self.generator, logger, callbacks=callbacks, history=history
        )


def build(config: TrainConfig, task: Task | None = None) -> Job:
    """The job of ``config``: defaults filled in and checked, the task on its device and dtype,
    the generator seeded, and the learner starting from the task's θ plus N(0, init_std²) per
    run (drawn from that generator).

    ``task`` reuses an already built task of the config's kind (e.g. one MuJoCo world for many
    jobs); the config's task options (``dof``, ``urdf``, …), ``dtype`` and ``device`` are then
    unused.
    """
    config = fill_defaults(config)
    task_cls, learner_cls = TASKS[config.task], LEARNERS[config.learner]
    task_options, learner_options = dict(config.task_options), dict(config.learner_options)
    if config.dynamics_noise and not task_cls.supports_dynamics_noise:
        raise TrainingError(
            f"--dynamics-noise: task {config.task!r} does not roll out DMPs (its simulator has "
            "its own dynamics); the viapoint, reach and arm tasks take it"
        )
    if task is None:
        device = resolve_device(config.device)
        try:
            task = task_cls(**task_options, dtype=DTYPES[config.dtype], device=device)
        except (TypeError, ValueError, OSError) as err:
            raise TrainingError(f"task {config.task!r}: {err}") from err
    elif task.name != config.task:
        raise TrainingError(f"the given task is {task.name!r}, the config's {config.task!r}")
    check_memory(config, task)
    generator = torch.Generator(device=task.dmp.device).manual_seed(config.seed)
    if config.dynamics_noise:
        try:
            task.add_dynamics_noise(config.dynamics_noise, generator)
        except ValueError as err:
            raise TrainingError(f"--dynamics-noise: {err}") from err
    theta = task.initial_theta()
    perturbation = torch.randn(
        (config.runs, *theta.shape), generator=generator, dtype=theta.dtype, device=theta.device
    )
    try:
        learner = learner_cls(
            task.dmp,
            theta + config.init_std * perturbation,
            control_weight=task.control_weight,
            **learner_keywords(config, task),
            **learner_cls.task_inputs(task),
            **learner_options,
        )
    except (TypeError, ValueError) as err:
        raise TrainingError(f"learner {config.learner!r}: {err}") from err
    note = substitution(config.learner, config.task, task.dmp.dof)  # the built task's d
    if note is not None:
        warnings.warn(note, TunedRowWarning, stacklevel=2)
    return Job(config, task, learner, generator)
