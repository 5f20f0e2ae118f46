"""Train a DMP policy with PI² (or a comparison learner) on one of the paper's tasks.

    python train.py                                   # PI² on the 1-DOF via-point task
    python train.py --task reach --runs 10 --updates 300
    tensorboard --logdir runs                         # watch the learning curves

Every run writes ``{logdir}/{task}__{learner}__{seed}__{time}/`` with TensorBoard events and
``summary.json``. The flags are the fields of ``torchpi2.jobs.TrainConfig`` (``--help``); an
installed torchpi2 runs the same command line as ``python -m torchpi2``.
"""

import sys

if __name__ == "__main__":
    try:
        from torchpi2.cli import main
    except KeyboardInterrupt:  # Ctrl-C while torch imports: nothing was learned yet
        print("interrupted before anything was learned", file=sys.stderr)
        sys.exit(130)
    sys.exit(main())
