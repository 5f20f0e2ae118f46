"""PI² on a robot of our own: the via-point task in 3-D on the 6-DOF arm urdf/spatial_arm_6.urdf.

    python experiments/own_robot.py                 # 10 runs × 1000 updates, about 15 s
    python experiments/own_robot.py --updates 600 --runs 5 --noise-std 20 --out /tmp/sweep

The same job as ``python train.py --task arm --urdf urdf/spatial_arm_6.urdf --ee tool
--via 0.4,0.2,0.9 --goal-xyz 0.5,-0.3,0.6 --runs 10`` (README "Your own robot"): the arm starts
stretched upwards (all joints 0), its tool frame must pass G = (0.4, 0.2, 0.9) m at 300 ms and
end at (0.5, -0.3, 0.6) m, a goal posture solved by inverse kinematics. Prints the costs, the
miss at G and the joint-limit excursions, and writes the end-effector paths of run 0 (initial and
learned, three projections) to ``experiments/results/own_robot_paths.png``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt
import torch

from torchpi2.cli import add_job_flags
from torchpi2.jobs import TrainConfig, build
from torchpi2.study.arguments import add_out

ROOT = Path(__file__).resolve().parents[1]
OPTIONS = {
    "urdf": str(ROOT / "urdf" / "spatial_arm_6.urdf"),
    "ee": "tool",
    "via": (0.4, 0.2, 0.9),
    "goal_xyz": (0.5, -0.3, 0.6),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_job_flags(parser, {"updates": 1000, "runs": 10, "seed": 0})
    parser.add_argument("--noise-std", type=float, help="exploration std (default: the task's)")
    add_out(parser, ROOT / "experiments" / "results")
    args = parser.parse_args()

    job = build(
        TrainConfig(
            task="arm",
            updates=args.updates,
            runs=args.runs,
            seed=args.seed,
            noise_std=args.noise_std,
            progress=False,
            task_options=OPTIONS,
        )
    )
    config, task, learner = job.config, job.task, job.learner
    history = job.learn()
    costs, wall = history.costs, history.wall_time_s  # [U + 1, R]

    with torch.no_grad():
        initial = task.rollout(task.initial_theta()[None])
        learned = task.rollout(learner.theta[:, None])  # [R, T, d]
        miss = (task.end_effector(learned.position[:, task.via_index]) - task.via).norm(dim=-1)
        excess = task.limit_excess(learned.position).amax(dim=(-1, -2))
    print(f"{task.dmp.dof}-DOF arm, end-effector {task.end_effector_name!r}, G {OPTIONS['via']}")
    print(f"goal posture by IK: residual {task.goal_residual:.2e} m")
    print(
        f"PI², {config.runs} runs × {config.updates} updates × {config.rollouts} roll-outs, "
        f"noise std {config.noise_std:g}: cost {costs[0].mean():.4g} → {costs[-1].mean():.4g} ± "
        f"{costs[-1].std():.3g} ({costs[0].mean() / costs[-1].mean():.0f}×) in {wall:.1f} s"
    )
    ratio = costs[0] / costs
    tenfold = [int((r > 10).nonzero()[0]) if bool((r > 10).any()) else None for r in ratio.T]
    print(f"updates to 10× below the start, per run: {tenfold}")
    print(f"miss at G: {1000 * miss.mean():.2f} mm mean, {1000 * miss.max():.2f} mm worst")
    print(f"outside the joint limits: {excess.max():.3g} (rad or m), worst run")

    fig = task.figure(
        {"initial": initial, f"PI², {config.updates} updates": task.rollout(learner.theta[0][None])}
    )
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "own_robot_paths.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")


if __name__ == "__main__":
    main()
