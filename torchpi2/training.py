"""One training job: build task and learner, learn, log, write the summary and a checkpoint.

``train.py`` is a thin command line over :func:`train`; the experiment scripts call it too.
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import torch

from torchpi2.defaults import tuned
from torchpi2.learners import LEARNERS, GradientLearner, Learner, UpdateError
from torchpi2.logging import Logger, MultiLogger, TensorBoardLogger, hparams_markdown
from torchpi2.tasks import TASKS, Task

DTYPES = {"float64": torch.float64, "float32": torch.float32}


class TrainingError(RuntimeError):
    """A run stopped on bad input or a failed update; the message says what and what was kept."""


@dataclass
class TrainConfig:
    """Settings of one training job (every field is a ``train.py`` flag)."""

    task: str = "viapoint"
    """Task: one of the keys of ``torchpi2.tasks.TASKS``."""
    learner: str = "pi2"
    """Learner: one of the keys of ``torchpi2.learners.LEARNERS``."""
    updates: int | None = None
    """Parameter updates (total, also when resuming); default: the task's."""
    rollouts: int | None = None
    """Roll-outs per update; default: the task's."""
    noise: float | None = None
    """Exploration std in θ units; default: the tuned table (torchpi2.defaults), else the
    learner's initial std (pi2cma, pibb, cmaes), else the task's."""
    seed: int = 0
    """Seed of the one random generator of the job."""
    runs: int = 1
    """Independent runs learned at once as a batch (each from its own perturbed start)."""
    logdir: str = "runs"
    """Parent folder of the run directory."""
    device: str = "cpu"
    """Torch device, e.g. cpu, cuda, cuda:1."""
    dtype: str = "float64"
    """Floating-point type: float64 or float32."""
    exploration: str | None = None
    """active: noise on the most active basis function only; constant: all, held per roll-out;
    default: the learner's (active; constant for pi2cma, pibb, cmaes)."""
    anneal: bool = False
    """Anneal the noise std linearly to 10% over the updates."""
    learning_rate: float | None = None
    """Step size of the gradient learners; default: the tuned table (torchpi2.defaults)."""
    reuse: int | None = None
    """Keep the best this many roll-outs of the previous update (Section 5.4); default: task's."""
    init_std: float = 0.1
    """Std of the N(0, σ²) perturbation of the initial θ per run (Section 5.1)."""
    plot_every: int | None = None
    """Updates between trajectory figures in TensorBoard; default: a tenth of the updates."""
    save: str | None = None
    """Checkpoint file written at the end, on Ctrl-C and on a failed update."""
    resume: str | None = None
    """Checkpoint to continue from (its settings are used; --updates sets the new total)."""
    progress: bool = True
    """Show a progress bar."""
    task_options: dict[str, Any] = field(default_factory=dict)
    """Extra keyword arguments of the task's constructor."""
    learner_options: dict[str, Any] = field(default_factory=dict)
    """Extra keyword arguments of the learner's constructor."""


def build_task(config: TrainConfig) -> Task:
    """The task of ``config`` on its device and dtype."""
    if config.task not in TASKS:
        raise TrainingError(f"unknown task {config.task!r}; choose from {', '.join(TASKS)}")
    if config.dtype not in DTYPES:
        raise TrainingError(f"unknown dtype {config.dtype!r}; choose from {', '.join(DTYPES)}")
    device = resolve_device(config.device)
    task_cls = TASKS[config.task]
    check_options(f"task {config.task!r}", task_cls, config.task_options)
    try:
        return task_cls(**config.task_options, dtype=DTYPES[config.dtype], device=device)
    except (TypeError, ValueError, OSError) as err:
        raise TrainingError(f"task {config.task!r}: {err}") from err


def check_options(what: str, cls: type, options: dict[str, Any]) -> None:
    """Refuse options ``cls(...)`` does not accept, naming them as the flags that set them."""
    unknown = set(options) - accepted_options(cls)
    if unknown:
        flags = ", ".join("--" + name.replace("_", "-") for name in sorted(unknown))
        raise TrainingError(f"{what} does not take {flags}")


def accepted_options(cls: type) -> set[str]:
    """Keyword arguments ``cls(...)`` accepts, following ``**kwargs`` up the base classes."""
    names: set[str] = set()
    for klass in cls.__mro__:
        if "__init__" not in vars(klass):
            continue
        params = inspect.signature(klass.__init__).parameters.values()
        names |= {p.name for p in params if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)}
        if not any(p.kind is p.VAR_KEYWORD for p in params):
            break
    return names - {"self"}


def resolve_device(name: str) -> torch.device:
    """``torch.device(name)``, checking that it exists on this machine."""
    try:
        device = torch.device(name)
    except RuntimeError as err:
        raise TrainingError(f"bad device {name!r}: {err}") from err
    if device.type == "cuda" and not torch.cuda.is_available():
        raise TrainingError(f"device {name!r} requested but CUDA is not available here")
    return device


def build_learner(config: TrainConfig, task: Task, generator: torch.Generator) -> Learner:
    """The learner of a filled-in ``config`` (:func:`fill_defaults`), starting from the task's θ
    plus N(0, init_std²) per run."""
    if config.runs < 1:
        raise TrainingError(f"--runs must be at least 1, got {config.runs}")
    theta = task.initial_theta()
    perturbation = torch.randn(
        (config.runs, *theta.shape), generator=generator, dtype=theta.dtype, device=theta.device
    )
    cls = LEARNERS[config.learner]
    options = dict(config.learner_options)
    if issubclass(cls, GradientLearner):
        options["learning_rate"] = config.learning_rate
    if cls.uses_log_reward:
        options["log_reward"] = task.log_reward
    check_options(f"learner {config.learner!r}", cls, options)
    try:
        return cls(
            task.dmp,
            theta + config.init_std * perturbation,
            rollouts=config.rollouts,
            noise_std=config.noise,
            control_weight=task.control_weight,
            exploration=config.exploration,
            anneal_updates=config.updates if config.anneal else None,
            reuse=config.reuse,
            **options,
        )
    except (TypeError, ValueError) as err:
        raise TrainingError(f"learner {config.learner!r}: {err}") from err


def fill_defaults(config: TrainConfig) -> TrainConfig:
    """A copy of ``config`` with the task's defaults filled in, checked for bad values."""
    if config.task not in TASKS:
        raise TrainingError(f"unknown task {config.task!r}; choose from {', '.join(TASKS)}")
    if config.learner not in LEARNERS:
        raise TrainingError(
            f"unknown learner {config.learner!r}; choose from {', '.join(LEARNERS)}"
        )
    task_cls, learner_cls = TASKS[config.task], LEARNERS[config.learner]
    table = tuned(config.learner, config.task, config.task_options.get("dof"))
    gradient = issubclass(learner_cls, GradientLearner)
    if config.learning_rate is not None and not gradient:
        raise TrainingError(f"learner {config.learner!r} has no learning rate")
    config = dataclasses.replace(
        config,
        updates=task_cls.default_updates if config.updates is None else config.updates,
        rollouts=task_cls.default_rollouts if config.rollouts is None else config.rollouts,
        noise=table.get("noise", learner_cls.default_noise or task_cls.default_noise)
        if config.noise is None
        else config.noise,
        exploration=learner_cls.default_exploration
        if config.exploration is None
        else config.exploration,
        reuse=int(table.get("reuse", task_cls.default_reuse if learner_cls.supports_reuse else 0))
        if config.reuse is None
        else config.reuse,
        learning_rate=table.get("learning_rate")
        if config.learning_rate is None
        else config.learning_rate,
        task_options={**table.get("task", {}), **config.task_options},
    )
    if gradient and config.learning_rate is None:
        raise TrainingError(
            f"no tuned learning rate for {config.learner} on {config.task}; "
            f"pass --learning-rate (experiments/tune.py finds one)"
        )
    if config.learning_rate is not None and not config.learning_rate > 0:
        raise TrainingError(f"--learning-rate must be positive, got {config.learning_rate}")
    if config.updates < 1:
        raise TrainingError(f"--updates must be at least 1, got {config.updates}")
    if config.rollouts < 2:
        raise TrainingError(f"--rollouts must be at least 2, got {config.rollouts}")
    if not config.noise > 0 or config.noise == float("inf"):
        raise TrainingError(f"--noise must be a positive number, got {config.noise}")
    if config.init_std < 0:
        raise TrainingError(f"--init-std must be non-negative, got {config.init_std}")
    if config.plot_every is not None and config.plot_every < 1:
        raise TrainingError(f"--plot-every must be at least 1, got {config.plot_every}")
    return config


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
    config = fill_defaults(config)
    task = build_task(config)
    generator = torch.Generator(device=task.dmp.device).manual_seed(config.seed)
    learner = build_learner(config, task, generator)
    history: list[torch.Tensor] = []
    rollouts: list[int] = []
    wall = 0.0
    if checkpoint is not None:
        learner.load_state_dict(checkpoint["learner"])
        generator.set_state(checkpoint["generator"])
        history = [h.to(task.dmp.device) for h in checkpoint["history"]]
        rollouts = list(checkpoint["rollouts"])
        wall = float(checkpoint["wall_time_s"])
        run_dir = Path(checkpoint["run_dir"])
        run_dir.mkdir(parents=True, exist_ok=True)
        if learner.updates >= config.updates:
            raise TrainingError(
                f"checkpoint {config.resume!r} already has {learner.updates} updates; "
                f"ask for more with --updates"
            )
    else:
        run_dir = new_run_dir(config)
    board = TensorBoardLogger(run_dir)
    log: Logger = board if logger is None else MultiLogger(board, logger)
    hparams = {**dataclasses.asdict(config), **task.describe(), **learner.hparams()}
    hparams = {k: v for k, v in hparams.items() if k not in ("task_options", "learner_options")}
    if checkpoint is None:
        log.log_text("hyperparameters", hparams_markdown(hparams))
        history.append(learner.evaluate(task))
        rollouts.append(0)
    initial_theta = task.initial_theta()
    plot_every = config.plot_every or -(-config.updates // 10)  # about ten figures a run

    # Generator state at the start of the update in progress: an update interrupted before
    # θ changed is redone from the same random numbers on resume.
    pending: dict[str, Any] = {"updates": learner.updates, "state": generator.get_state()}

    def generator_state() -> torch.Tensor:
        if learner.updates == pending["updates"]:
            return pending["state"]
        return generator.get_state()

    def sync() -> None:
        # An interrupt inside an update can leave θ updated but its evaluation unrecorded.
        if len(history) < learner.updates + 1:
            history.append(learner.evaluate(task))
            rollouts.append(learner.rollouts_done)

    def save() -> None:
        if config.save is None:
            return
        Path(config.save).parent.mkdir(parents=True, exist_ok=True)
        torch.save(
            {
                "config": dataclasses.asdict(config),
                "learner": learner.state_dict(),
                "generator": generator_state(),
                "history": [h.cpu() for h in history],
                "rollouts": rollouts,
                "wall_time_s": wall,
                "run_dir": str(run_dir),
            },
            config.save,
        )

    def summary() -> dict[str, Any]:
        costs = torch.stack(history).cpu()  # [U + 1, R]
        result = {
            "task": config.task,
            "learner": config.learner,
            "updates": learner.updates,
            "initial_cost": float(costs[0].mean()),
            "final_cost": float(costs[-1].mean()),
            "final_cost_std": float(costs[-1].std()) if costs.shape[1] > 1 else 0.0,
            "costs": costs.mean(1).tolist(),
            "costs_per_run": costs.T.tolist(),
            "rollouts": rollouts,
            "wall_time_s": wall,
            "run_dir": str(run_dir),
            "config": dataclasses.asdict(config),
        }
        (run_dir / "summary.json").write_text(json.dumps(result, indent=1))
        return result

    def plot(step: int) -> None:
        with torch.no_grad():  # θ [1, d, p] is constant in time: roll-outs are [T, d]
            first = task.rollout(initial_theta[None])
            now = task.rollout(learner.theta[0][None])
        log.log_figure("trajectories", task.figure({"initial": first, f"update {step}": now}), step)

    bar = None
    if config.progress:
        from tqdm import tqdm

        bar = tqdm(
            total=config.updates, initial=learner.updates, desc=f"{config.learner} {config.task}"
        )
    try:
        if checkpoint is None:
            plot(0)
        while learner.updates < config.updates:
            pending.update(updates=learner.updates, state=generator.get_state())
            start = time.perf_counter()
            try:
                metrics = learner.step(task, generator, log)
            except UpdateError as err:
                raise TrainingError(
                    f"update {learner.updates + 1} failed: {err}"
                    + (
                        f"; checkpoint {config.save} keeps the last good theta"
                        if config.save
                        else ""
                    )
                ) from err
            wall += time.perf_counter() - start
            history.append(metrics["cost"])
            rollouts.append(learner.rollouts_done)
            if learner.updates % plot_every == 0 or learner.updates == config.updates:
                plot(learner.updates)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(cost=f"{metrics['charts/noiseless_cost']:.4g}")
    finally:
        if bar is not None:
            bar.close()
        sync()
        save()
        result = summary()
        log.log_hparams(hparams, {"hparam/final_cost": result["final_cost"]})
        log.close()
    return result
