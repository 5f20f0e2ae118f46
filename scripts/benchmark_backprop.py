#!/usr/bin/env python
"""The ``backprop`` learner against PI² on the planar arm, in one process.

    python scripts/benchmark_backprop.py                  # both measurements below
    python scripts/benchmark_backprop.py --updates 200    # a quicker learning comparison

1. The 10-DOF arm: backprop and PI², each 10 runs × 1000 updates as one batch, built as
   ``train.py --task arm --dof 10 --runs 10 --learner {backprop,pi2}`` builds them (tuned
   settings, seed 0): final noiseless cost (mean over runs) and wall time of the learning loop,
   and their ratios backprop / PI². The goal: cost ratio ≤ 0.9 in less wall time.
2. The 50-DOF arm, R = 10 runs: one backprop update (forward + backward: the roll-out, FK at
   300 ms and the cost, then autograd; and the whole ``update`` with the Adam step and the
   noiseless evaluation) against one PI² update (``update``: K = 15 roll-outs per run), median of
   ``--repeats``.

Both learners run in the same process on the same threads (``--threads``, default 1).
"""

from __future__ import annotations

import argparse
import time

import torch

from torchpi2.cli import add_job_flags
from torchpi2.jobs import TrainConfig, build
from torchpi2.study.timing import median_ms


def arm_job(learner: str, dof: int, runs: int, seed: int = 0) -> tuple:
    """Task, learner and generator as ``train.py --task arm --dof {dof} --learner {learner}``."""
    job = build(
        TrainConfig(task="arm", learner=learner, runs=runs, seed=seed, task_options={"dof": dof})
    )
    return job.task, job.learner, job.generator


def learning(dof: int, runs: int, updates: int) -> None:
    results = {}
    for name in ("pi2", "backprop"):
        task, learner, gen = arm_job(name, dof, runs)
        start = time.perf_counter()
        costs = learner.learn(task, updates, gen).costs
        seconds = time.perf_counter() - start
        results[name] = (float(costs[-1].mean()), float(costs[-1].std()), seconds)
        print(
            f"{dof}-DOF arm, {name}: {runs} runs × {updates} updates: final cost "
            f"{results[name][0]:.5g} ± {results[name][1]:.3g}, {seconds:.2f} s",
            flush=True,
        )
    cost_ratio = results["backprop"][0] / results["pi2"][0]
    time_ratio = results["backprop"][2] / results["pi2"][2]
    print(
        f"backprop / PI²: final cost ratio {cost_ratio:.3f} (goal ≤ 0.9: "
        f"{'met' if cost_ratio <= 0.9 else 'not met'}), wall-time ratio {time_ratio:.3f} "
        f"(goal < 1: {'met' if time_ratio < 1 else 'not met'})"
    )


def one_update(dof: int, runs: int, repeats: int) -> None:
    task, pi2, gen_pi2 = arm_job("pi2", dof, runs)
    _, backprop, gen_bp = arm_job("backprop", dof, runs)
    for _ in range(3):  # warm-up
        pi2.update(task, gen_pi2)
        backprop.update(task, gen_bp)
    pi2_ms = median_ms(lambda: pi2.update(task, gen_pi2), repeats)
    grad_ms = median_ms(lambda: backprop.gradient(task), repeats)
    step_ms = median_ms(lambda: backprop.update(task, gen_bp), repeats)
    print(
        f"{dof}-DOF arm, R = {runs} runs, median of {repeats}: PI² update (K = {pi2.rollouts}) "
        f"{pi2_ms:.2f} ms; backprop forward + backward {grad_ms:.2f} ms "
        f"({grad_ms / pi2_ms:.2f}× PI²'s update), whole backprop update {step_ms:.2f} ms "
        f"({step_ms / pi2_ms:.2f}×)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_job_flags(parser, {"updates": 1000, "runs": 10})
    parser.add_argument("--repeats", type=int, default=20, help="repeats per timing (median)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads (1)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {args.threads} thread(s), float64")
    learning(10, args.runs, args.updates)
    one_update(50, args.runs, args.repeats)


if __name__ == "__main__":
    main()
