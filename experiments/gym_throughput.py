"""Roll-outs per second of ``GymTask`` at 1 and 2 workers (docs/gym.md).

    OMP_NUM_THREADS=1 python experiments/gym_throughput.py [--env Reacher-v5] [--repeats 5]

One update's worth of episodes (R = 10 runs × K = 10 roll-outs of random θ) through
:meth:`GymTask.cost`, the median of ``--repeats`` timings per worker count, in one process; the
ratio is against 1 worker measured in the same process. Writes
``experiments/results/gym_throughput.md`` with the machine's load beside every time.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

import torch

from torchpi2.report import markdown_table
from torchpi2.study.arguments import positive_int
from torchpi2.tasks import TASKS

RESULTS = Path(__file__).parent / "results"


def load() -> str:
    """The machine's load averages (1, 5, 15 min)."""
    return ", ".join(f"{x:.1f}" for x in os.getloadavg())


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--env", default="Reacher-v5", help="the Gymnasium id (default: %(default)s)")
    p.add_argument(
        "--repeats", type=positive_int, default=5, help="timings per worker count (median)"
    )
    p.add_argument(
        "--workers", type=positive_int, nargs="+", default=[1, 2], help="worker counts to time"
    )
    args = p.parse_args()
    rows, base = [], None
    for workers in args.workers:
        task = TASKS["gym"](args.env, workers=workers)
        g = torch.Generator().manual_seed(0)
        theta = 50 * torch.randn(10, 10, 1, task.dmp.dof, task.dmp.n_basis, generator=g)
        trajectory = task.rollout(theta.double())
        task.cost(trajectory)  # warm-up: worker start, first resets
        times = []
        for _ in range(args.repeats):
            start = time.perf_counter()
            task.cost(trajectory)
            times.append(time.perf_counter() - start)
        task.close()
        rate = 100 / statistics.median(times)
        base = rate if base is None else base
        steps = rate * task.dmp.n_steps
        rows.append([workers, f"{rate:.0f}", f"{steps:.0f}", f"{rate / base:.2f}", load()])
        print(rows[-1], flush=True)
    text = [
        f"{args.env}: 100 episodes of {task.dmp.n_steps} steps per timing, median of "
        f"{args.repeats}; {os.cpu_count()} CPUs, shared.",
        "",
        *markdown_table(
            ["workers", "roll-outs/s", "env steps/s", "÷ 1 worker", "load (1, 5, 15 min)"], rows
        ),
    ]
    name = args.env.lower().replace("-", "_")
    (RESULTS / f"gym_throughput_{name}.md").write_text("\n".join(text) + "\n")
    print("\n".join(text))


if __name__ == "__main__":
    main()
