"""The settings of one training job: :class:`TrainConfig`, whose every field is a ``train.py`` flag.

A field's type, default, help text and check are declared once, on the field (:func:`option`);
:mod:`torchpi2.cli` derives the parser from them (:func:`config_fields`, :func:`flag`) and a
checkpoint's config is read back with :func:`config_from_dict`. :mod:`torchpi2.jobs` fills in the
defaults and builds the job.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import torch

from torchpi2.learners import LEARNERS
from torchpi2.learners.enac import FISHER
from torchpi2.learners.exploration import MODES
from torchpi2.tasks import TASKS
from torchpi2.tasks.base import EVALUATION_ROLLOUTS

DTYPES = {"float64": torch.float64, "float32": torch.float32}
SEED_LIMIT = 2**63
"""Seeds are integers in [0, 2^63) (what a torch generator accepts as a non-negative seed)."""


# ------------------------------------------------------------------------ checks


@dataclass(frozen=True)
class Check:
    """A requirement on a value, e.g. "a positive integer"; calling it raises ``ValueError``."""

    test: Callable[[Any], bool]
    requirement: str

    def __call__(self, value: Any) -> Any:
        if not self.test(value):
            raise ValueError(f"must be {self.requirement}, got {value}")
        return value


def _finite(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def _integer(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


POSITIVE_INT = Check(lambda x: _integer(x) and x >= 1, "a positive integer")
NON_NEGATIVE_INT = Check(lambda x: _integer(x) and x >= 0, "zero or a positive integer")
AT_LEAST_TWO = Check(lambda x: _integer(x) and x >= 2, "at least 2")
POSITIVE = Check(lambda x: _finite(x) and x > 0, "a positive number")
NON_NEGATIVE = Check(lambda x: _finite(x) and x >= 0, "zero or a positive number")
SEED = Check(lambda x: _integer(x) and 0 <= x < SEED_LIMIT, "an integer in [0, 2^63)")


@dataclass(frozen=True)
class Numbers:
    """Command-line text → comma-separated finite numbers, as many as one of ``lengths`` (any
    number if empty): a float where one number is allowed and given, else a tuple. Raises
    ``ValueError`` with a one-line message."""

    lengths: tuple[int, ...] = ()

    def __call__(self, text: str) -> float | tuple[float, ...]:
        try:
            values = tuple(float(part) for part in text.split(","))
        except ValueError:
            raise ValueError(f"expected comma-separated numbers, got {text!r}") from None
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"must be finite numbers, got {text!r}")
        if self.lengths and len(values) not in self.lengths:
            want = ", ".join(map(str, self.lengths[:-1])) + " or " * (len(self.lengths) > 1)
            raise ValueError(
                f"expected {want}{self.lengths[-1]} numbers, got {len(values)}: {text!r}"
            )
        return values[0] if len(values) == 1 and 1 in self.lengths else values


def option(
    default: Any,
    help: str,
    *,
    check: Check | None = None,
    choices: Sequence[str] | None = None,
    metavar: str | None = None,
    target: str = "job",
    parse: Callable[[str], Any] | None = None,
) -> Any:
    """A :class:`TrainConfig` field: its default, ``--help`` text, check and choices.

    ``target`` says who receives the value: ``"job"``, or ``"task"`` / ``"learner"`` for a
    constructor keyword of the task or learner (passed only when not ``None``; a task or learner
    that does not take it refuses it by name). ``parse`` turns the flag's text into the value
    (e.g. :class:`Numbers`) where the field's type cannot.
    """
    meta = {"help": help, "check": check, "choices": choices, "metavar": metavar, "target": target}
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
    dof: int | None = option(
        None,
        "arm: joints of the planar arm urdf/planar_arm_{D}.urdf (2, 10 and 50 ship; default 2)",
        check=POSITIVE_INT,
        metavar="D",
        target="task",
    )
    urdf: str | None = option(
        None,
        "arm: the robot, any serial-chain URDF, planar or in 3-D: a path, or the name of a "
        "shipped one (--list-robots)",
        metavar="PATH|NAME",
        target="task",
    )
    ee: str | None = option(
        None,
        "arm: the end-effector link of the URDF; its movable joints from the root are the DOFs "
        "(default: the link 'ee')",
        metavar="LINK",
        target="task",
    )
    via: float | tuple[float, ...] | None = option(
        None,
        "via-point G: X for viapoint; X,Y,Z in the robot's root frame for arm (X,Y for an arm in "
        "the x-y plane); default: the task's",
        parse=Numbers((1, 2, 3)),
        metavar="X[,Y[,Z]]",
        target="task",
    )
    via_time: float | None = option(
        None,
        "arm, viapoint: when to pass through G, seconds; default: the task's (0.3)",
        check=POSITIVE,
        metavar="SECONDS",
        target="task",
    )
    start_joints: tuple[float, ...] | None = option(
        None,
        "arm: start posture, within the joint limits; default: zeros clamped into them",
        parse=Numbers(),
        metavar="Q1,...,Qd",
        target="task",
    )
    goal_joints: tuple[float, ...] | None = option(
        None,
        "arm: goal posture, within the joint limits",
        parse=Numbers(),
        metavar="Q1,...,Qd",
        target="task",
    )
    goal_xyz: tuple[float, ...] | None = option(
        None,
        "arm: end-effector goal, solved by inverse kinematics from the start posture and 19 "
        "random ones within the joint limits, the solution nearest the start; default: the "
        "planar semicircle clamped into the limits",
        parse=Numbers((3,)),
        metavar="X,Y,Z",
        target="task",
    )
    limit_weight: float | None = option(
        None,
        "arm: weight of the squared excursion outside the URDF's joint limits per time step "
        "(penalised, not clamped; continuous joints have none), 0 off; default: 1e8 with --urdf, "
        "0 for the paper's arms of --dof",
        check=NON_NEGATIVE,
        metavar="W",
        target="task",
    )
    env: str | None = option(
        None,
        "gym: the Gymnasium id of a MuJoCo env with joint actuators, e.g. Reacher-v5",
        metavar="ID",
        target="task",
    )
    env_seed: int | None = option(
        None,
        "gym: run r resets the env with seed ENV_SEED + r, for all its roll-outs (default 0)",
        check=NON_NEGATIVE_INT,
        target="task",
    )
    workers: int | None = option(
        None,
        "gym: envs stepped at once, each in its own process when more than one (default 1)",
        check=POSITIVE_INT,
        metavar="N",
        target="task",
    )
    fisher: str | None = option(
        None,
        "enac: Fisher matrix per DOF (needs p + 1 roll-outs) or full (d·p + 1); default block",
        choices=FISHER,
        target="learner",
    )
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
    """Extra keyword arguments of the task's constructor (Python only)."""
    learner_options: dict[str, Any] = field(default_factory=dict)
    """Extra keyword arguments of the learner's constructor (Python only)."""


def config_from_dict(data: Any) -> TrainConfig:
    """The :class:`TrainConfig` of a dict (a checkpoint's ``config``), every key known and every
    value of its field's type (lists become tuples where a field holds numbers); ``ValueError``
    naming the first that is not. The values' ranges are checked by :func:`fill_defaults`."""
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
        if not _of_type(value, hints[name]):
            raise ValueError(f"config {name} must be {hints[name]}, got {value!r}"[:200])
        values[name] = value
    return TrainConfig(**values)


def _of_type(value: Any, hint: Any) -> bool:
    """Whether ``value`` is of the type ``hint`` of a :class:`TrainConfig` field (an ``int`` is
    a ``float``, a ``bool`` is neither)."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        return any(_of_type(value, arg) for arg in args)
    if origin is tuple:
        return isinstance(value, tuple) and all(_of_type(v, args[0]) for v in value)
    if origin is dict:
        return isinstance(value, dict) and all(isinstance(k, str) for k in value)
    if hint is type(None):
        return value is None
    if hint is float:
        return isinstance(value, int | float) and not isinstance(value, bool)
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, hint)


def config_fields() -> list[dataclasses.Field]:
    """The fields of :class:`TrainConfig` that are flags, in ``--help`` order."""
    return [f for f in dataclasses.fields(TrainConfig) if "help" in f.metadata]


def flag(name: str) -> str:
    """``--learning-rate`` for the field ``learning_rate``."""
    return "--" + name.replace("_", "-")
