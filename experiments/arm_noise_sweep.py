"""The noise sweep behind the arm task's one exploration std for every d (Section 5.3).

    python experiments/arm_noise_sweep.py                       # d = 2, 10, 50; noise 5 … 80
    python experiments/arm_noise_sweep.py --dofs 10 --noises 10 20 --updates 300

PI² on the d-DOF arm with ``--runs`` seeded runs per noise std as one batch; prints the noiseless
cost (mean ± std over runs) after a third of the updates and at the end, and the largest distance
of a run's end-effector from G at the via-point time. ``Arm.default_noise_std`` (10) is the std
with the lowest cost after 900 updates for 2, 10 and 50 DOFs.
"""

from __future__ import annotations

import argparse

from torchpi2.cli import add_job_flags
from torchpi2.jobs import TrainConfig, build
from torchpi2.study.arguments import positive_float, positive_int


def sweep(
    dofs: list[int], noises: list[float], runs: int, rollouts: int, updates: int, seed: int
) -> None:
    checkpoints = sorted({updates // 3, updates})
    print(
        f"PI² noise sweep: K = {rollouts} roll-outs, {runs} runs (batched, seed {seed}); "
        f"noiseless cost mean ± std over runs after {' and '.join(map(str, checkpoints))} "
        "updates, via-point miss at the end"
    )
    print("| d | noise std | " + " | ".join(f"cost @ {u}" for u in checkpoints) + " | miss mm |")
    print("|---" * (3 + len(checkpoints)) + "|")
    for d in dofs:
        task = None
        for noise_std in noises:
            config = TrainConfig(
                task="arm",
                task_options={"dof": d},
                runs=runs,
                rollouts=rollouts,
                seed=seed,
                noise_std=noise_std,
            )
            job = build(config, task)
            task = job.task
            costs = job.learn(updates).costs
            cells = [f"{costs[u].mean():.4g} ± {costs[u].std():.2g}" for u in checkpoints]
            q = task.rollout(job.learner.theta[:, None]).position[:, task.via_index]
            miss = (task.end_effector(q) - task.via).norm(dim=-1)
            print(
                f"| {d} | {noise_std:g} | " + " | ".join(cells) + f" | {1e3 * miss.max():.1f} |",
                flush=True,
            )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--dofs", type=positive_int, nargs="+", default=[2, 10, 50], help="arm DOFs d to sweep"
    )
    p.add_argument(
        "--noises",
        type=positive_float,
        nargs="+",
        default=[5, 10, 20, 40, 80],
        help="PI²'s exploration std σ values to compare",
    )
    add_job_flags(p, {"runs": 3, "rollouts": 15, "updates": 900, "seed": 0})
    args = p.parse_args()
    sweep(args.dofs, args.noises, args.runs, args.rollouts, args.updates, args.seed)


if __name__ == "__main__":
    main()
