#!/usr/bin/env python
"""Timing of PI² on the planar-arm via-point task (Section 5.3).

    python scripts/benchmark_arm.py                       # update table, 10-DOF 10 × 1000
    python scripts/benchmark_arm.py --learn-updates 100   # extrapolate the 1000 updates from 100

The update table times one full PI² update (ask → roll-out → cost → tell → noiseless
evaluation, i.e. ``Learner.step``) with K roll-outs × R runs, median over repeats, and its parts;
forward kinematics is timed separately on the same inputs (the K·R roll-outs' joint angles at the
via-point's time step, and the R noiseless ones), and its share is FK time / update time. "FK all
T" is FK of every time step of the K·R roll-outs, which the cost avoids.
"""

from __future__ import annotations

import argparse

import torch

from torchpi2.jobs import TrainConfig, build
from torchpi2.study.timing import median_ms


def make_job(dof: int, runs: int, rollouts: int):
    """PI² on the ``dof``-DOF arm with the task's noise, built as ``train.py`` builds it."""
    return build(
        TrainConfig(
            task="arm", task_options={"dof": dof}, runs=runs, rollouts=rollouts, progress=False
        )
    )


def time_update(dof: int, runs: int, rollouts: int, repeats: int) -> dict[str, float]:
    """Median milliseconds of one PI² update and of its parts on the ``dof``-DOF arm."""
    job = make_job(dof, runs, rollouts)
    task, learner, gen = job.task, job.learner, job.generator
    for _ in range(3):  # warm-up, and a θ away from the start
        learner.update(task, gen)
    row = {"update": median_ms(lambda: learner.update(task, gen), repeats)}
    candidates = learner.ask(gen)
    rollout = task.rollout(candidates.held_params)
    costs = task.cost(rollout)
    row["ask"] = median_ms(lambda: learner.ask(gen), repeats)
    row["roll-out"] = median_ms(lambda: task.rollout(candidates.held_params), repeats)
    row["cost"] = median_ms(lambda: task.cost(rollout), repeats)
    state = learner.state_dict()

    def tell() -> None:
        learner.load_state_dict(state)
        learner.tell(candidates, costs)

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
    job = make_job(dof, runs, rollouts)
    history = job.learn(updates)
    elapsed, costs = history.wall_time_s, history.costs
    what = f"{updates} updates: {elapsed:.1f} s"
    if updates != total:
        what += f", extrapolated to {total} updates: {elapsed * total / updates:.0f} s"
    print(
        f"PI² {dof}-DOF arm, R = {runs} runs × K = {rollouts} roll-outs, {what} "
        f"(cost {float(costs[0].mean()):.4g} → {float(costs[-1].mean()):.4g})"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--dofs", type=int, nargs="+", default=[2, 10, 50], help="arm DOFs d to time")
    p.add_argument("--runs", type=int, default=10, help="R, runs batched in one learner")
    p.add_argument("--rollouts", type=int, default=15, help="K, roll-outs per update")
    p.add_argument("--repeats", type=int, default=20, help="repeats per timing (median)")
    p.add_argument("--learn-dof", type=int, default=10, help="the arm DOFs d of the timed learning")
    p.add_argument(
        "--learn-updates", type=int, default=1000, help="updates to time (extrapolated to 1000)"
    )
    p.add_argument("--threads", type=int, default=1, help="torch threads (1)")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {args.threads} thread(s), float64, CPU")
    update_table(args.dofs, args.runs, args.rollouts, args.repeats)
    learning_time(args.learn_dof, args.runs, args.rollouts, args.learn_updates, 1000)


if __name__ == "__main__":
    main()
