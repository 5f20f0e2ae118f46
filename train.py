"""Train a DMP policy with PI² (or a comparison learner) on one of the paper's tasks.

    python train.py                                   # PI² on the 1-DOF via-point task
    python train.py --task reach --runs 10 --updates 300
    tensorboard --logdir runs                         # watch the learning curves

Every run writes ``{logdir}/{task}__{learner}__{seed}__{time}/`` with TensorBoard events and
``summary.json``.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import NoReturn

from torchpi2.learners import LEARNERS
from torchpi2.learners.exploration import MODES
from torchpi2.tasks import TASKS
from torchpi2.training import DTYPES, TrainConfig, TrainingError, train


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def non_negative_int(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be zero or a positive integer, got {text}")
    return value


def positive_float(text: str) -> float:
    value = float(text)
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


def non_negative_float(text: str) -> float:
    value = float(text)
    if not (value >= 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be zero or a positive number, got {text}")
    return value


class Parser(argparse.ArgumentParser):
    """Reports a bad flag in one line instead of the whole usage block."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def parser() -> argparse.ArgumentParser:
    p = Parser(
        description="Learn DMP shape parameters with PI² and the comparison learners of "
        "Theodorou, Buchli & Schaal (JMLR 2010).",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--task", choices=sorted(TASKS), default="viapoint", help="task (Section 5)")
    p.add_argument("--learner", choices=sorted(LEARNERS), default="pi2", help="learning algorithm")
    p.add_argument(
        "--updates",
        type=positive_int,
        help="parameter updates (total when resuming); default: the task's",
    )
    p.add_argument(
        "--rollouts",
        type=positive_int,
        help="roll-outs per update (at least 2); default: the task's",
    )
    p.add_argument(
        "--noise", type=positive_float, help="exploration std in θ units; default: the task's"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the random generator")
    p.add_argument(
        "--runs", type=positive_int, default=1, help="independent runs learned at once as a batch"
    )
    p.add_argument("--logdir", default="runs", help="parent folder of the run directory")
    p.add_argument("--device", default="cpu", help="torch device, e.g. cpu or cuda")
    p.add_argument("--dtype", choices=sorted(DTYPES), default="float64", help="floating-point type")
    p.add_argument(
        "--exploration",
        choices=MODES,
        help="active: noise on the most active basis function, held while it stays most "
        "active; constant: noise on all basis functions, held for the roll-out; default: "
        "active (constant for pi2cma, pibb, cmaes)",
    )
    p.add_argument(
        "--anneal", action="store_true", help="anneal the noise linearly to 10%% over the updates"
    )
    p.add_argument(
        "--reuse",
        type=non_negative_int,
        help="keep the best this many roll-outs of the previous update (Section 5.4); "
        "default: the task's",
    )
    p.add_argument(
        "--learning-rate",
        type=positive_float,
        help="step size of reinforce, gpomdp and enac; default: the tuned table",
    )
    p.add_argument(
        "--fisher",
        choices=("block", "full"),
        help="enac: Fisher matrix per DOF (p + 1 roll-outs needed) or full (d·p + 1) (block)",
    )
    p.add_argument(
        "--dof", type=positive_int, help="DOFs of the task's robot, for tasks that have a choice"
    )
    p.add_argument("--urdf", metavar="PATH", help="robot description for tasks that use a URDF")
    p.add_argument(
        "--init-std",
        type=non_negative_float,
        default=0.1,
        help="std of the Gaussian perturbation of the initial θ per run",
    )
    p.add_argument(
        "--plot-every",
        type=positive_int,
        help="updates between trajectory figures; default: a tenth of the updates",
    )
    p.add_argument("--save", metavar="PATH", help="checkpoint written at the end and on Ctrl-C")
    p.add_argument("--resume", metavar="PATH", help="continue from a checkpoint")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    config = TrainConfig(
        task=args.task,
        learner=args.learner,
        updates=args.updates,
        rollouts=args.rollouts,
        noise=args.noise,
        seed=args.seed,
        runs=args.runs,
        logdir=args.logdir,
        device=args.device,
        dtype=args.dtype,
        exploration=args.exploration,
        anneal=args.anneal,
        reuse=args.reuse,
        init_std=args.init_std,
        plot_every=args.plot_every,
        save=args.save,
        resume=args.resume,
        progress=not args.no_progress,
        learning_rate=args.learning_rate,
        learner_options={} if args.fisher is None else {"fisher": args.fisher},
        task_options={
            key: value
            for key, value in (("dof", args.dof), ("urdf", args.urdf))
            if value is not None
        },
    )
    try:
        result = train(config)
    except TrainingError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        saved = f"; checkpoint written to {args.save}" if args.save else ""
        print(f"interrupted{saved}", file=sys.stderr)
        return 130
    runs = len(result["costs_per_run"])
    spread = f" ± {result['final_cost_std']:.4g} over {runs} runs" if runs > 1 else ""
    print(
        f"{result['learner']} on {result['task']}: cost {result['initial_cost']:.4g} → "
        f"{result['final_cost']:.4g}{spread} after {result['updates']} updates "
        f"({result['rollouts'][-1]} roll-outs per run, {result['wall_time_s']:.1f} s)"
    )
    print(f"logs: {result['run_dir']}  (tensorboard --logdir {args.logdir})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
