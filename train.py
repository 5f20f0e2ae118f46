"""Train a DMP policy with PI² (or a comparison learner) on one of the paper's tasks.

    python train.py                                   # PI² on the 1-DOF via-point task
    python train.py --task reach --runs 10 --updates 300
    tensorboard --logdir runs                         # watch the learning curves

Every run writes ``{logdir}/{task}__{learner}__{seed}__{time}/`` with TensorBoard events and
``summary.json``. The flags are the fields of ``torchpi2.jobs.TrainConfig`` and the options its
task and learner declare (``--help``); an installed torchpi2 runs the same command line as
``python -m torchpi2``.
"""

import signal
import sys

EARLY: list[int] = []
"""Signals received while torch and torchpi2 import (an interrupt inside an extension module's
import would break it), handled once the import is done."""


def remember(number: int, frame: object) -> None:
    EARLY.append(number)


if __name__ == "__main__":
    for number in (signal.SIGINT, signal.SIGTERM):
        signal.signal(number, remember)
    from torchpi2.cli import main

    if EARLY:
        print("interrupted before anything was learned", file=sys.stderr)
        sys.exit(143 if EARLY[-1] == signal.SIGTERM else 130)
    sys.exit(main(received=EARLY))  # its handlers take over from remember(), keeping EARLY
