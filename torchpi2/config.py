"""The settings of one training job: :class:`TrainConfig`, whose every field is a ``train.py`` flag,
and the options of its task and learner, declared beside their classes (:mod:`torchpi2.options`).

A field's type, default, help text and check are declared once, on the field (:func:`option`); a
task's or learner's options once, in its class's ``options``. :mod:`torchpi2.cli` derives the
parser from both (:func:`job_options`, :func:`declarations`); a config's task and learner options
are checked against the declarations by :func:`check_options`, and a checkpoint's config is read
back with :func:`config_from_dict`. :mod:`torchpi2.jobs` fills in the defaults and builds the job.
"""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import torch

from torchpi2.learners import LEARNERS
from torchpi2.learners.noise import MODES
from torchpi2.options import (
    AT_LEAST_TWO,
    NON_NEGATIVE,
    NON_NEGATIVE_INT,
    POSITIVE,
    POSITIVE_INT,
    SEED,
    Check,
    Option,
    accepted_options,
    declared,
    flag,
    of_type,
)
from torchpi2.tasks import TASKS
from torchpi2.tasks.base import EVALUATION_ROLLOUTS

DTYPES = {"float64": torch.float64, "float32": torch.float32}
OWNERS: dict[str, Mapping[str, type]] = {"task": TASKS, "learner": LEARNERS}
"""The classes that declare options, by kind and name."""


def option(
    default: Any,
    help: str,
    *,
    check: Check | None = None,
    choices: Sequence[str] | None = None,
    metavar: str | None = None,
    parse: Callable[[str], Any] | None = None,
) -> Any:
    """A :class:`TrainConfig` field: its default, ``--help`` text, check and choices, as the
    keywords of an :class:`~torchpi2.options.Option` (:func:`job_options`)."""
    meta = {"help": help, "check": check, "choices": choices, "metavar": metavar}
    return field(default=default, metadata={**meta, "parse": parse})


TUNED_DEFAULT = "default: the tuned settings (torchpi2/settings.json) of the learner and task"


@dataclass
class TrainConfig:
    """Settings of one training job; every field except the two dicts is a ``train.py`` flag."""

    task: str = option("viapoint", "task of Section 5", choices=TASKS)
    learner: str = option("pi2", "learning algorithm", choices=LEARNERS)
    updates: int | None = option(
        None,
        f"parameter updates, the total when resuming; {TUNED_DEFAULT} (the protocol's roll-out "
        "budget), else the task's",
        check=POSITIVE_INT,
    )
    rollouts: int | None = option(
        None, "roll-outs per update; default: the task's", check=AT_LEAST_TWO
    )
    noise_std: float | None = option(
        None,
        f"exploration noise std in θ units; {TUNED_DEFAULT}, else the learner's initial std "
        "(pi2cma, pibb, cmaes, pycma: 300 for every task), else the task's",
        check=POSITIVE,
        metavar="SIGMA",
    )
    learning_rate: float | None = option(
        None,
        "step size of the gradient learners (reinforce, gpomdp, enac), Adam's step in θ units "
        f"of backprop; {TUNED_DEFAULT}",
        check=POSITIVE,
        metavar="ALPHA",
    )
    reuse: int | None = option(
        None,
        "keep the best this many roll-outs of the previous update (Section 5.4); "
        f"{TUNED_DEFAULT}, else the task's for learners that can reuse (PI², PoWER)",
        check=NON_NEGATIVE_INT,
        metavar="K",
    )
    exploration: str | None = option(
        None,
        "active: noise on the most active basis function, held while it stays most active "
        "(the paper's); constant: noise on all basis functions, held for the roll-out; "
        "default: the learner's (active; constant for pi2cma, pibb, cmaes, pycma)",
        choices=MODES,
    )
    anneal: bool | None = option(
        None,
        "anneal the noise std as σ·max(0.1, (U − u)/U) over the U updates (the authors' "
        f"schedule: 10% from 90% of the updates on), or not (--no-anneal); {TUNED_DEFAULT}, "
        "else not",
    )
    dynamics_noise: float = option(
        0.0,
        "viapoint, reach, arm: the stochastic system dẏ = ÿ dt + S dW (Brownian noise of std S "
        "per √s on every DOF's acceleration, fresh in every roll-out); the learning curve's "
        f"cost is then the mean of {EVALUATION_ROLLOUTS} noisy roll-outs with fixed noise",
        check=NON_NEGATIVE,
        metavar="S",
    )
    init_std: float = option(
        0.1,
        "std of the Gaussian perturbation of the initial θ of each run (Section 5.1)",
        check=NON_NEGATIVE,
        metavar="SIGMA",
    )
    seed: int = option(0, "seed of the job's one random generator", check=SEED)
    runs: int = option(1, "independent runs learned at once as one batch", check=POSITIVE_INT)
    device: str = option("cpu", "torch device, e.g. cpu, cuda, cuda:1")
    dtype: str = option("float64", "floating-point type", choices=tuple(DTYPES))
    logdir: str = option("runs", "parent folder of the run directory", metavar="DIR")
    plot_every: int | None = option(
        None,
        "updates between trajectory figures (drawn after the last update), 0 for none; default: "
        "a fifth of the updates",
        check=NON_NEGATIVE_INT,
        metavar="N",
    )
    save: str | None = option(
        None,
        "checkpoint written during the run (--save-every), at the end, on Ctrl-C or SIGTERM and "
        "on a failed update; always replaced atomically, locked by PATH.lock while the run "
        "writes it; default with --resume: the resumed file",
        metavar="PATH",
    )
    save_every: int | None = option(
        None,
        "updates between checkpoints; default: every 30 s of learning",
        check=POSITIVE_INT,
        metavar="N",
    )
    resume: str | None = option(
        None,
        "continue from a checkpoint with its settings, in a new run directory under --logdir; "
        "only --updates (the new total), --save, --save-every, --plot-every, --logdir, "
        "--overwrite, --threads, --verbose and --no-progress may change",
        metavar="PATH",
    )
    overwrite: bool = option(
        False,
        "replace an existing --save file (without it, only --resume of that file continues it)",
    )
    progress: bool = option(True, "show a progress bar")
    threads: int | None = option(
        None,
        "torch's intra-op threads; default: 1 for an update smaller than torchpi2.threads."
        "CROSSOVER values, else the cores left idle",
        check=POSITIVE_INT,
        metavar="N",
    )
    verbose: bool = option(False, "print the settings chosen for the machine (threads)")
    task_options: dict[str, Any] = field(default_factory=dict)
    """The task's options: those its class declares (the flags of :func:`declarations`), and
    other keyword arguments of its constructor (Python only)."""
    learner_options: dict[str, Any] = field(default_factory=dict)
    """The learner's options, as ``task_options`` are the task's."""


def config_from_dict(data: Any) -> TrainConfig:
    """The :class:`TrainConfig` of a dict (a checkpoint's ``config``), every key known and every
    value of its field's type (lists become tuples where a field or declared option holds
    numbers), the task and learner options known to their classes and of their declared types
    (:func:`check_options`);
    ``ValueError`` naming the first that is not. The job's values' ranges are checked by
    :func:`~torchpi2.jobs.fill_defaults`."""
    if not isinstance(data, dict):
        raise ValueError(f"config must be a dict, got {type(data).__name__}")
    hints = typing.get_type_hints(TrainConfig)
    unknown = sorted(map(str, set(data) - set(hints)))
    if unknown:
        raise ValueError(f"config has unknown settings {', '.join(unknown)}")
    values = {}
    for name, value in data.items():
        if isinstance(value, list):
            value = tuple(value)
        if not of_type(value, hints[name]):
            raise ValueError(f"config {name} must be {hints[name]}, got {value!r}"[:200])
        values[name] = value
    for kind in OWNERS:
        owner, options = values.get(kind, getattr(TrainConfig, kind)), values.get(f"{kind}_options")
        if owner in OWNERS[kind] and options is not None:
            mine = declared(OWNERS[kind][owner])
            options = {
                k: tuple(v) if k in mine and isinstance(v, list) else v for k, v in options.items()
            }
            try:
                check_options(kind, owner, options)
            except ValueError as err:
                raise ValueError(f"config {kind}_options: {err}") from None
            values[f"{kind}_options"] = options
    return TrainConfig(**values)


def config_fields() -> list[dataclasses.Field]:
    """The fields of :class:`TrainConfig` that are flags, in ``--help`` order."""
    return [f for f in dataclasses.fields(TrainConfig) if "help" in f.metadata]


def job_options() -> list[tuple[Option, Any]]:
    """The :class:`~torchpi2.options.Option` and default of every :class:`TrainConfig` flag, in
    ``--help`` order."""
    hints = typing.get_type_hints(TrainConfig)
    return [(Option(f.name, hints[f.name], **f.metadata), f.default) for f in config_fields()]


def declarations(
    kind: str, names: Iterable[str] | None = None
) -> dict[str, list[tuple[str, Option]]]:
    """Option name → (task or learner name, its declaration) of the ``kind`` (``"task"`` or
    ``"learner"``) classes ``names`` (default: all), in the registry's order."""
    found: dict[str, list[tuple[str, Option]]] = {}
    for owner in OWNERS[kind] if names is None else names:
        for name, declaration in declared(OWNERS[kind][owner]).items():
            found.setdefault(name, []).append((owner, declaration))
    return found


def check_options(kind: str, owner: str, options: Mapping[str, Any]) -> None:
    """Refuse ``options`` of the task or learner ``owner`` (``kind`` ``"task"`` or
    ``"learner"``) that its class neither declares nor takes as a keyword, and a declared one of
    the wrong type or range: ``ValueError`` with a one-line message naming the flag."""
    cls = OWNERS[kind][owner]
    mine = declared(cls)
    for name, value in options.items():
        if name in mine:
            try:
                mine[name].validate(value)
            except ValueError as err:
                raise ValueError(f"{flag(name)}: {err}") from None
        elif name not in accepted_options(cls):
            raise ValueError(no_such_option(kind, owner, name))


def no_such_option(kind: str, owner: str, name: str) -> str:
    """``--dof: task 'reach' has no such option (arm takes it)``: the message of an option that
    the task or learner ``owner`` does not take, naming those that declare it."""
    takers = [taker for taker, _ in declarations(kind).get(name, [])]
    if not takers:
        return f"{kind} {owner!r} has no option {name!r}"
    verb = "takes" if len(takers) == 1 else "take"
    return f"{flag(name)}: {kind} {owner!r} has no such option ({', '.join(takers)} {verb} it)"
