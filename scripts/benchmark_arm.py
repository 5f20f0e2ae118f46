#!/usr/bin/env python
"""Timing of PI² on the planar-arm via-point task (Section 5.3), and the noise sweep behind its
default exploration std.

    python scripts/benchmark_arm.py                       # update-step table, 10-DOF 10 × 1000
    python scripts/benchmark_arm.py --learn-updates 100   # extrapolate the 1000 updates from 100
    python scripts/benchmark_arm.py --sweep               # final cost against the noise std

The update table times one full PI² update (ask → roll-out → cost → tell → noiseless
evaluation, i.e. ``Learner.step``) with K roll-outs × R runs, median over repeats, and its parts;
forward kinematics is timed separately on the same inputs (the K·R roll-outs' joint angles at the
via-point's time step, and the R noiseless ones), and its share is FK time / update time. "FK all
T" is FK of every time step of the K·R roll-outs, which the cost avoids.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:  # run from a checkout without installing the package
    sys.path.insert(0, str(REPO_ROOT))

import torch  # noqa: E402

from torchpi2 import PI2  # noqa: E402
from torchpi2.tasks import Arm  # noqa: E402


def make_learner(task: Arm, runs: int, rollouts: int, noise: float, seed: int) -> tuple:
    """PI² from the task's θ plus N(0, 0.1²) per run, as ``train.py`` builds it."""
    gen = torch.Generator(device=task.dmp.device).manual_seed(seed)
    theta = task.initial_theta()
    theta = theta + 0.1 * torch.randn(
        (runs, *theta.shape), generator=gen, dtype=theta.dtype, device=theta.device
    )
    learner = PI2(
        task.dmp, theta, rollouts=rollouts, noise_std=noise, control_weight=task.control_weight
    )
    return learner, gen


def median_ms(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def time_update(dof: int, runs: int, rollouts: int, repeats: int) -> dict[str, float]:
    """Median milliseconds of one PI² update and of its parts on the ``dof``-DOF arm."""
    task = Arm(dof=dof)
    learner, gen = make_learner(task, runs, rollouts, task.default_noise, 0)
    for _ in range(3):  # warm-up, and a θ away from the start
        learner.step(task, gen)
    row = {"update": median_ms(lambda: learner.step(task, gen), repeats)}
    exploration = learner.ask(gen)
    rollout = task.rollout(exploration.params)
    costs = task.cost(rollout)
    row["ask"] = median_ms(lambda: learner.ask(gen), repeats)
    row["roll-out"] = median_ms(lambda: task.rollout(exploration.params), repeats)
    row["cost"] = median_ms(lambda: task.cost(rollout), repeats)
    state = learner.state_dict()

    def tell() -> None:
        learner.load_state_dict(state)
        learner.tell(exploration, costs)

    row["tell"] = median_ms(tell, repeats)
    learner.load_state_dict(state)
    row["evaluate"] = median_ms(lambda: learner.evaluate(task), repeats)
    # FK on the same inputs as in the update: the K·R roll-outs and the R noiseless ones.
    q_all = rollout.position[..., task.via_index, :]  # [R, K, d]
    q_eval = task.rollout(learner.theta[:, None, None]).position[..., task.via_index, :]
    row["FK K·R"] = median_ms(lambda: task.end_effector(q_all), repeats)
    row["FK R"] = median_ms(lambda: task.end_effector(q_eval), repeats)
    row["FK"] = row["FK K·R"] + row["FK R"]
    # What FK of every time step would cost instead (the cost needs only the via-point's).
    row["FK all T"] = median_ms(lambda: task.end_effector(rollout.position), max(3, repeats // 4))
    return row


def update_table(dofs: list[int], runs: int, rollouts: int, repeats: int) -> None:
    print(f"PI² update step, K = {rollouts} roll-outs × R = {runs} runs, median of {repeats} (ms)")
    columns = ["update", "ask", "roll-out", "cost", "tell", "evaluate", "FK", "FK K·R", "FK R"]
    columns.append("FK all T")
    print("| d | " + " | ".join(columns) + " | FK share |")
    print("|---" * (len(columns) + 2) + "|")
    for d in dofs:
        row = time_update(d, runs, rollouts, repeats)
        cells = " | ".join(f"{row[c]:.2f}" for c in columns)
        print(f"| {d} | {cells} | {100 * row['FK'] / row['update']:.0f} % |", flush=True)


def learning_time(dof: int, runs: int, rollouts: int, updates: int, total: int) -> None:
    task = Arm(dof=dof)
    learner, gen = make_learner(task, runs, rollouts, task.default_noise, 0)
    start = time.perf_counter()
    costs = learner.learn(task, updates, gen)
    elapsed = time.perf_counter() - start
    what = f"{updates} updates: {elapsed:.1f} s"
    if updates != total:
        what += f", extrapolated to {total} updates: {elapsed * total / updates:.0f} s"
    print(
        f"PI² {dof}-DOF arm, R = {runs} runs × K = {rollouts} roll-outs, {what} "
        f"(cost {float(costs[0].mean()):.4g} → {float(costs[-1].mean()):.4g})"
    )


def sweep(
    dofs: list[int], noises: list[float], runs: int, rollouts: int, updates: int, seed: int
) -> None:
    checkpoints = sorted({updates // 3, updates})
    print(
        f"PI² noise sweep: K = {rollouts} roll-outs, {runs} runs (batched, seed {seed}); "
        f"noiseless cost mean ± std over runs after {' and '.join(map(str, checkpoints))} "
        "updates, via-point miss at the end"
    )
    print("| d | noise | " + " | ".join(f"cost @ {u}" for u in checkpoints) + " | miss mm |")
    print("|---" * (3 + len(checkpoints)) + "|")
    for d in dofs:
        task = Arm(dof=d)
        for noise in noises:
            learner, gen = make_learner(task, runs, rollouts, noise, seed)
            costs = learner.learn(task, updates, gen)
            cells = [f"{costs[u].mean():.4g} ± {costs[u].std():.2g}" for u in checkpoints]
            q = task.rollout(learner.theta[:, None]).position[:, task.via_index]
            miss = (task.end_effector(q) - task.via).norm(dim=-1)
            print(
                f"| {d} | {noise:g} | " + " | ".join(cells) + f" | {1e3 * miss.max():.1f} |",
                flush=True,
            )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--dofs", type=int, nargs="+", default=[2, 10, 50])
    p.add_argument("--runs", type=int, default=10, help="R, runs batched in one learner")
    p.add_argument("--rollouts", type=int, default=15, help="K, roll-outs per update")
    p.add_argument("--repeats", type=int, default=20, help="repeats per timing (median)")
    p.add_argument("--learn-dof", type=int, default=10)
    p.add_argument(
        "--learn-updates", type=int, default=1000, help="updates to time (extrapolated to 1000)"
    )
    p.add_argument("--threads", type=int, default=1, help="torch threads (1)")
    p.add_argument("--sweep", action="store_true", help="run the noise sweep instead")
    p.add_argument("--noises", type=float, nargs="+", default=[5, 10, 20, 40, 80])
    p.add_argument("--sweep-runs", type=int, default=3)
    p.add_argument("--sweep-updates", type=int, default=900)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {args.threads} thread(s), float64, CPU")
    if args.sweep:
        sweep(args.dofs, args.noises, args.sweep_runs, args.rollouts, args.sweep_updates, args.seed)
        return
    update_table(args.dofs, args.runs, args.rollouts, args.repeats)
    learning_time(args.learn_dof, args.runs, args.rollouts, args.learn_updates, 1000)


if __name__ == "__main__":
    main()
