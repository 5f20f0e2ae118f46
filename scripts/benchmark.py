#!/usr/bin/env python
"""Cost of a learner's update against the work no update can avoid, and against peer libraries.

    python scripts/benchmark.py                       # everything below (a few minutes)
    python scripts/benchmark.py --arm-updates 0 --no-peers --threads 1

1. For d DOFs, R runs and K = 15 roll-outs per run, one full ``Learner.update`` (ask → roll-out →
   cost → tell → noiseless evaluation) of PI² and each comparison learner, against the
   *unavoidable* work: rolling out and costing the same K·R (+ R noiseless) parameter sets held
   constant in time (``[R, K, 1, d, p]``). The task is a d-DOF via-point (:class:`ViaPoints`:
   every DOF from 0 to 1 through 0.25 at 300 ms, PoWER's reward exp(-q / 1e5)), whose cost is
   cheap, so the ratio shows the learner's own overhead. Median of ``--repeat`` calls of each,
   interleaved (update, unavoidable, update, ...) so that both see the same machine load, float64,
   one process, for each ``--threads``. Then the cost per run of R = 10 batched against R = 1.
2. Peers: 15 DMP roll-outs of ``movement_primitives`` (``pip install torchpi2[bench]``;
   ``DMP.open_loop`` with Euler steps of dt = 0.01 s, the integration torchpi2 does, one roll-out
   per call as its API takes them) against one batched ``DMP.rollout`` of 15 roll-outs of the
   same size (T = 50 steps, p = 10, with the paper's active exploration). And pycma's CMA-ES
   ask/tell against torchpi2's ``cmaes`` learner (one run, n = d·p, λ = 15, the same
   precomputed costs every generation, so only the strategy's own work is timed).
3. The 50-DOF arm, 10 runs × ``--arm-updates`` PI² updates through ``train.py`` with TensorBoard
   logging (wall time of the command).
4. With ``--dog``: the dog's default job, 10 runs × 100 trials, with MuJoCo's roll-outs on one
   thread and on every core (``Dog(nthread=...)``; the default is every core).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import ClassVar

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:  # run from a checkout without installing the package
    sys.path.insert(0, str(REPO_ROOT))

import torch  # noqa: E402
from torch import Tensor  # noqa: E402

from torchpi2.dmp import DMP, Trajectory  # noqa: E402
from torchpi2.learners import LEARNERS, Learner  # noqa: E402
from torchpi2.tasks.base import Task, theta_weight  # noqa: E402

LEARNER_NAMES = [n for n, c in LEARNERS.items() if not c.differentiates]
"""Every learner that explores (backprop rolls out one noiseless θ per update)."""


class ViaPoints(Task):
    """d DOFs, each from 0 to 1 in 0.5 s through 0.25 at 300 ms: q = 1e8 |G - y_300ms|²."""

    name: ClassVar[str] = "viapoints"
    default_noise_std: ClassVar[float] = 20.0

    def __init__(self, dof: int) -> None:
        self.dmp = DMP(torch.zeros(dof), torch.ones(dof))
        self.control_weight = theta_weight(1.0, dof, self.dmp.dtype, self.dmp.device)
        self.via_index = self.time_index(0.3)

    def cost(self, trajectory: Trajectory) -> Tensor:
        q = torch.zeros(trajectory.position.shape[:-1], dtype=self.dmp.dtype)
        miss = (trajectory.position[..., self.via_index, :] - 0.25).square().sum(-1)
        q[..., self.via_index] = 1e8 * miss
        return q

    def log_reward(self, costs: Tensor) -> Tensor:
        return -costs / 1e5


def paired_median_s(fns: list[Callable[[], object]], repeat: int) -> list[float]:
    """Median seconds of each ``fn()``, the calls interleaved so that all see the same load."""
    for fn in fns:
        fn()
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeat):
        for fn, out in zip(fns, times, strict=True):
            start = time.perf_counter()
            fn()
            out.append(time.perf_counter() - start)
    return [statistics.median(t) for t in times]


def make_learner(name: str, task: ViaPoints, runs: int, rollouts: int) -> Learner:
    """``name`` on ``task`` with R runs; a tiny learning rate keeps every update finite."""
    cls = LEARNERS[name]
    theta = task.initial_theta().expand(runs, -1, -1)
    kwargs = {"rollouts": rollouts, "noise_std": 1.0, "control_weight": task.control_weight}
    if cls.uses_log_reward:
        kwargs["log_reward"] = task.log_reward
    if "learning_rate" in cls.__init__.__code__.co_varnames:
        kwargs["learning_rate"] = 1e-9
    return cls(task.dmp, theta, **kwargs)


def update_ratio(name: str, dof: int, runs: int, rollouts: int, repeat: int) -> tuple[float, float]:
    """(seconds of one update, its ratio to rolling out and costing K·R + R constant θ)."""
    task = ViaPoints(dof)
    learner = make_learner(name, task, runs, rollouts)
    gen = torch.Generator().manual_seed(0)
    constant = learner.theta[:, None, None].expand(runs, rollouts + 1, 1, dof, -1).clone()
    t_update, t_floor = paired_median_s(
        [lambda: learner.update(task, gen), lambda: task(constant)], repeat
    )
    return t_update, t_update / t_floor


def update_table(args: argparse.Namespace) -> None:
    print(
        f"\n1. Full Learner.update / rolling out and costing the same K·R + R parameter sets "
        f"held constant in time (K = {args.rollouts}, T = 50, p = 10, median of {args.repeat})"
    )
    header = " | ".join(f"R={r} {n}" for n in LEARNER_NAMES for r in args.runs)
    for threads in args.threads:
        torch.set_num_threads(threads)
        print(f"\n{threads} thread(s): update ms (ratio)\n| d | {header} |")
        print("|---" * (1 + len(LEARNER_NAMES) * len(args.runs)) + "|")
        per_run: dict[tuple[str, int], dict[int, float]] = {}
        for d in args.dofs:
            cells = []
            for name in LEARNER_NAMES:
                for r in args.runs:
                    t, ratio = update_ratio(name, d, r, args.rollouts, args.repeat)
                    per_run.setdefault((name, d), {})[r] = t / r
                    cells.append(f"{1e3 * t:.2f} ({ratio:.1f}×)")
            print(f"| {d} | " + " | ".join(cells) + " |", flush=True)
        if 1 in args.runs and len(args.runs) > 1:
            big = max(args.runs)
            print(f"\n{threads} thread(s): per-run cost of R = 1 / per-run cost of R = {big}")
            print("| d | " + " | ".join(LEARNER_NAMES) + " |")
            print("|---" * (1 + len(LEARNER_NAMES)) + "|")
            for d in args.dofs:
                cells = [f"{per_run[(n, d)][1] / per_run[(n, d)][big]:.1f}×" for n in LEARNER_NAMES]
                print(f"| {d} | " + " | ".join(cells) + " |", flush=True)


def peers(args: argparse.Namespace) -> None:
    print("\n2. Peers (ratio = peer time / torchpi2 time; above 1: torchpi2 is faster)")
    try:
        import movement_primitives.dmp as peer_dmp
    except ImportError:
        print("movement_primitives not installed (pip install torchpi2[bench]): skipped")
    else:
        torch.set_num_threads(1)
        K = 15
        for d in (10, 50):
            dmp = DMP(torch.zeros(d), torch.ones(d))
            task = ViaPoints(d)
            learner = make_learner("pi2", task, 1, K)
            params = learner.ask(torch.Generator().manual_seed(0)).held_params
            weights = params.dense()[0, :, 0].reshape(K, -1).numpy()  # θ at the first step
            peer = peer_dmp.DMP(
                n_dims=d, execution_time=0.5, dt=0.01, n_weights_per_dim=10, int_dt=0.01
            )
            peer.configure(start_y=[0.0] * d, goal_y=[1.0] * d)

            def peer_rollouts(peer=peer, weights=weights) -> None:
                for w in weights:
                    peer.set_weights(w)
                    peer.open_loop(step_function="euler")

            t_peer, t_ours = paired_median_s(
                [peer_rollouts, lambda dmp=dmp, params=params: dmp.rollout(params)],
                max(3, args.repeat // 4),
            )
            print(
                f"15 DMP roll-outs, d = {d}: movement_primitives {1e3 * t_peer:.1f} ms, "
                f"torchpi2 {1e3 * t_ours:.2f} ms (1 thread): {t_peer / t_ours:.0f}×",
                flush=True,
            )
    if "cmaes" not in LEARNERS:
        print("torchpi2 has no cmaes learner here: pycma comparison skipped")
        return
    try:
        import cma
    except ImportError:
        print("cma not installed (pip install torchpi2[bench]): pycma comparison skipped")
        return
    torch.set_num_threads(1)
    for d in (10, 50):
        n, lam = d * 10, 15
        task = ViaPoints(d)
        learner = make_learner("cmaes", task, 1, lam)
        gen = torch.Generator().manual_seed(0)
        q = torch.rand(1, lam, task.dmp.n_steps, dtype=torch.float64, generator=gen)
        f = q.sum(-1)[0].tolist()

        def ours(learner=learner, q=q, gen=gen) -> None:
            learner.tell(learner.ask(gen), q)

        es = cma.CMAEvolutionStrategy([0.0] * n, 1.0, {"popsize": lam, "verbose": -9, "seed": 1})

        def peer(es=es, f=f) -> None:
            es.tell(es.ask(), f)

        t_peer, t_ours = paired_median_s([peer, ours], args.repeat)
        print(
            f"CMA-ES ask + tell, n = {n} (d = {d} × p = 10), λ = {lam}, same precomputed costs: "
            f"pycma {cma.__version__.split()[0]} {1e3 * t_peer:.2f} ms, torchpi2 cmaes "
            f"{1e3 * t_ours:.2f} ms (1 thread): {t_peer / t_ours:.1f}×",
            flush=True,
        )


def arm_job(args: argparse.Namespace) -> None:
    if args.arm_updates <= 0:
        return
    with tempfile.TemporaryDirectory() as logdir:
        cmd = [
            sys.executable,
            str(REPO_ROOT / "train.py"),
            *("--task", "arm", "--dof", "50", "--runs", "10"),
            *("--updates", str(args.arm_updates), "--logdir", logdir, "--no-progress"),
        ]
        start = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, cwd=REPO_ROOT)
        elapsed = time.perf_counter() - start
    print(
        f"\n3. python train.py --task arm --dof 50 --runs 10 --updates {args.arm_updates}: "
        f"{elapsed:.1f} s (whole command: start-up, learning, TensorBoard logging and figures)"
    )


def dog(args: argparse.Namespace) -> None:
    """The dog's default job (10 runs × 100 trials) with MuJoCo on 1 thread and on all cores."""
    if not args.dog:
        return
    import os

    from torchpi2.jobs import TrainConfig, build
    from torchpi2.tasks import Dog

    print("\n4. Dog, 10 runs × 100 trials (19 PI² updates, 100 roll-outs of 2 s per run)")
    for nthread in sorted({1, os.cpu_count() or 1}):
        task = Dog(nthread=nthread)
        try:
            history = build(TrainConfig(task="dog", runs=10, progress=False), task=task).learn()
        finally:
            task.close()
        rollouts = 10 * history.total_rollouts[-1]
        print(
            f"MuJoCo on {nthread} thread(s): {history.wall_time_s:.1f} s of learning, "
            f"{rollouts / history.wall_time_s:.0f} roll-outs/s",
            flush=True,
        )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--dofs", type=int, nargs="+", default=[1, 10, 50], help="DOFs d")
    p.add_argument("--runs", type=int, nargs="+", default=[1, 10], help="runs R per learner")
    p.add_argument("--rollouts", type=int, default=15, help="roll-outs per update K")
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2], help="torch threads")
    p.add_argument("--repeat", type=int, default=20, help="timed repetitions (median)")
    p.add_argument("--no-peers", action="store_true", help="skip the peer libraries")
    p.add_argument("--arm-updates", type=int, default=1000, help="50-DOF arm job; 0 skips it")
    p.add_argument("--dog", action="store_true", help="also time the dog's MuJoCo threads")
    args = p.parse_args()
    print(f"torch {torch.__version__}, float64, CPU")
    update_table(args)
    if not args.no_peers:
        peers(args)
    arm_job(args)
    dog(args)


if __name__ == "__main__":
    main()
