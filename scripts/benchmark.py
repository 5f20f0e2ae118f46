#!/usr/bin/env python
"""Cost of a learner's update against the work no update can avoid, and against peer libraries.

    python scripts/benchmark.py                       # everything below (a few minutes)
    python scripts/benchmark.py --arm-updates 0 --no-peers --threads 1

1. For d DOFs, R runs and K = 15 roll-outs per run, one full ``Learner.update`` (ask → roll-out →
   cost → tell → noiseless evaluation) of PI² and each comparison learner, against the
   *unavoidable* work: rolling out and costing K·R parameter sets held constant in time
   (``[R, K, 1, d, p]``), then the R noiseless ones (``[R, 1, 1, d, p]``) in a second call, as
   an update must (the new θ it evaluates depends on the first call's costs); and against the
   same K·R + R sets in one call, a bound no update reaches. The task is a d-DOF via-point
   (:class:`ViaPoints`: every DOF from 0 to 1 through 0.25 at 300 ms, PoWER's reward
   exp(-q / 1e5)), whose cost is cheap, so the ratio shows the learner's own overhead. Median of
   ``--repeat`` calls of each, interleaved (update, unavoidable, update, ...) so that all see the
   same machine load, float64, one process, for each ``--threads``. Then the cost per run of
   R = 10 batched against R = 1.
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

With ``--out FILE`` (``experiments/results/benchmark.md``) it also measures, and writes as
Markdown tables for the documentation, each in ``FILE_{threads,wall,pi2,ik}`` beside FILE and
all of them, as they then are, in FILE:

5. Threads: seconds per update of the default jobs and of larger ones with 1 and 2 intra-op
   threads (interleaved, median), the threads :mod:`torchpi2.threads` chooses for each here in a
   user's run (without ``OMP_NUM_THREADS``, whatever this process has), and the chosen threads'
   time over the best of 1 and 2 (the goal: at most 1.1).
6. ``python train.py`` (the default job, with its figures): the whole command's wall time over
   ``import torch`` plus its learning time (the goal: at most 2), each a fresh process without
   ``OMP_NUM_THREADS`` (as a user runs it), median of ``--wall-repeat`` interleaved runs.
7. The PI² update with R = 1 over the unavoidable work at d = 1, 10, 50 (section 1's ratios; the
   goal: at most 3 over the two calls an update needs), with 1 thread.
8. Inverse kinematics: 20 random reachable goals (FK of postures uniform within the limits) of
   the shipped 6-DOF arm and the Panda-like 7-DOF arm, from the start posture alone and with
   :func:`~torchpi2.robots.ik.reach_goal`'s restarts (the goal: every residual at most 1e-6 m).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import ClassVar

import torch
from torch import Tensor

from torchpi2.dmp import DMP, Trajectory
from torchpi2.learners import EXPLORING, LEARNERS, Learner
from torchpi2.tasks.base import Task, theta_weight

REPO_ROOT = Path(__file__).resolve().parents[1]

LEARNER_NAMES = EXPLORING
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
    kwargs.update(cls.task_inputs(task))
    if "learning_rate" in cls.defaults(task):
        kwargs["learning_rate"] = 1e-9
    return cls(task.dmp, theta, **kwargs)


def unavoidable(task: ViaPoints, theta: Tensor, rollouts: int) -> dict[str, Callable[[], object]]:
    """The work no update of ``theta`` ``[R, d, p]`` with K = ``rollouts`` can avoid, as calls of
    ``task`` on parameters held constant in time: ``"two calls"``, K·R sets and then the R
    noiseless ones (the order an update needs: the θ it evaluates depends on the first call's
    costs), and ``"one call"``, all K·R + R at once (a bound no update reaches)."""
    runs = theta.shape[0]
    batch = theta[:, None, None].expand(runs, rollouts, 1, *theta.shape[1:]).clone()
    single = theta[:, None, None].clone()
    both = torch.cat([batch, single], dim=1)
    return {
        "two calls": lambda: (task(batch), task(single)),
        "one call": lambda: task(both),
    }


def update_ratio(
    name: str, dof: int, runs: int, rollouts: int, repeat: int
) -> tuple[float, float, float]:
    """(seconds of one update, its ratio to the two calls and to the one call of
    :func:`unavoidable`)."""
    task = ViaPoints(dof)
    learner = make_learner(name, task, runs, rollouts)
    gen = torch.Generator().manual_seed(0)
    floors = unavoidable(task, learner.theta, rollouts)
    t_update, t_two, t_one = paired_median_s(
        [lambda: learner.update(task, gen), floors["two calls"], floors["one call"]], repeat
    )
    return t_update, t_update / t_two, t_update / t_one


def update_table(args: argparse.Namespace) -> None:
    print(
        f"\n1. Full Learner.update / rolling out and costing K·R, then R parameter sets held "
        f"constant in time (the two calls an update needs; in brackets: / all K·R + R in one "
        f"call) (K = {args.rollouts}, T = 50, p = 10, median of {args.repeat})"
    )
    header = " | ".join(f"R={r} {n}" for n in LEARNER_NAMES for r in args.runs)
    for threads in args.threads:
        torch.set_num_threads(threads)
        print(f"\n{threads} thread(s): update ms (ratio) [ratio to one call]\n| d | {header} |")
        print("|---" * (1 + len(LEARNER_NAMES) * len(args.runs)) + "|")
        per_run: dict[tuple[str, int], dict[int, float]] = {}
        for d in args.dofs:
            cells = []
            for name in LEARNER_NAMES:
                for r in args.runs:
                    t, two, one = update_ratio(name, d, r, args.rollouts, args.repeat)
                    per_run.setdefault((name, d), {})[r] = t / r
                    cells.append(f"{1e3 * t:.2f} ({two:.1f}×) [{one:.1f}×]")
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


THREAD_CASES = (
    ("viapoint", None, 1),
    ("reach", None, 1),
    ("arm", 2, 1),
    ("arm", 10, 1),
    ("arm", 50, 1),
    ("viapoint", None, 100),
    ("arm", 10, 10),
    ("arm", 50, 10),
)
"""(task, dof, runs) of the thread table: the default jobs first (PI², the tuned settings)."""


def threads_table(repeat: int) -> list[str]:
    """Section 5 as Markdown lines."""
    from torchpi2.jobs import TrainConfig, build
    from torchpi2.threads import job_threads, update_values

    lines = [
        "| job | values per update | 1 thread, ms | 2 threads, ms | 2 / 1 | chosen "
        "| chosen / best |",
        "|---|---|---|---|---|---|---|",
    ]
    # The choice a user's run makes: at most torch's default without OMP_NUM_THREADS, which a
    # caller of this script may have set for itself.
    probe = "import torch; print(torch.get_num_threads())"
    found = subprocess.run(
        [sys.executable, "-c", probe], env=user_env(), capture_output=True, text=True, check=True
    )
    user_default = int(found.stdout)
    for task, dof, runs in THREAD_CASES:
        job = build(
            TrainConfig(
                task=task,
                task_options={} if dof is None else {"dof": dof},
                runs=runs,
                progress=False,
            )
        )
        learner, dmp = job.learner, job.task.dmp
        values = update_values(runs, learner.rollouts, dmp.n_steps, dmp.dof)

        def update(threads: int, learner=learner, job=job) -> None:
            torch.set_num_threads(threads)
            learner.update(job.task, job.generator)

        one, two = paired_median_s([lambda: update(1), lambda: update(2)], repeat)
        chosen = job_threads(values, user_default)
        best = min(one, two)
        ratio = (one if chosen == 1 else two) / best
        name = f"{task}" + (f" d={dof}" if dof else "") + f" R={runs}"
        lines.append(
            f"| {name} | {values} | {1e3 * one:.2f} | {1e3 * two:.2f} | {two / one:.2f} | "
            f"{chosen} | {ratio:.2f} |"
        )
        print(lines[-1], flush=True)
    torch.set_num_threads(1)
    return lines


def user_env() -> dict[str, str]:
    """This process's environment without ``OMP_NUM_THREADS``: a user's default threads."""
    return {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}


def wall_table(repeat: int) -> list[str]:
    """Section 6 as Markdown lines."""
    env = user_env()
    imports, walls, learning = [], [], []
    with tempfile.TemporaryDirectory() as logdir:
        for _ in range(repeat):
            start = time.perf_counter()
            subprocess.run([sys.executable, "-c", "import torch"], check=True, env=env)
            imports.append(time.perf_counter() - start)
            cmd = [sys.executable, str(REPO_ROOT / "train.py"), "--logdir", logdir, "--no-progress"]
            start = time.perf_counter()
            out = subprocess.run(
                cmd, check=True, capture_output=True, text=True, cwd=REPO_ROOT, env=env
            )
            walls.append(time.perf_counter() - start)
            run_dir = out.stdout.split("logs: ")[1].split()[0]
            summary = json.loads((Path(run_dir) / "summary.json").read_text())
            learning.append(summary["wall_time_s"])
    t_import, t_wall, t_learn = (statistics.median(x) for x in (imports, walls, learning))
    ratio = t_wall / (t_import + t_learn)
    lines = [
        "| `import torch`, s | learning, s | `python train.py` wall, s "
        "| wall / (import + learning) |",
        "|---|---|---|---|",
        f"| {t_import:.2f} | {t_learn:.2f} | {t_wall:.2f} | {ratio:.2f} |",
    ]
    print(lines[-1], flush=True)
    return lines


def operator_calls(fn: Callable[[], object]) -> int:
    """torch operator calls (ATen dispatches) of one ``fn()``."""
    from torch.utils._python_dispatch import TorchDispatchMode

    class Count(TorchDispatchMode):
        calls = 0

        def __torch_dispatch__(self, func, types, args=(), kwargs=None):
            Count.calls += 1
            return func(*args, **(kwargs or {}))

    with Count():
        fn()
    return Count.calls


def pi2_overhead_table(repeat: int) -> list[str]:
    """Section 7 as Markdown lines."""
    torch.set_num_threads(1)
    lines = [
        "| d | PI² update, ms | unavoidable: two calls, ms | ratio | bound: one call, ms | ratio "
        "| operator calls: update, two calls |",
        "|---|---|---|---|---|---|---|",
    ]
    for d in (1, 10, 50):
        t, two, one = update_ratio("pi2", d, 1, 15, repeat)
        task = ViaPoints(d)
        learner = make_learner("pi2", task, 1, 15)
        gen = torch.Generator().manual_seed(0)
        learner.update(task, gen)  # the kept roll-outs exist from the second update on
        calls = operator_calls(
            lambda learner=learner, task=task, gen=gen: learner.update(task, gen)
        )
        floor = operator_calls(unavoidable(task, learner.theta, 15)["two calls"])
        lines.append(
            f"| {d} | {1e3 * t:.2f} | {1e3 * t / two:.2f} | {two:.1f}× | {1e3 * t / one:.2f} "
            f"| {one:.1f}× | {calls}, {floor} |"
        )
        print(lines[-1], flush=True)
    return lines


def pseudo_inverse_ik(urdf, ee, chain, goals, limits) -> tuple[torch.Tensor, float]:
    """pytorch-kinematics' own batched ``PseudoInverseIK`` on the same goals, for comparison:
    20 random restarts within the limits, its default step, 300 iterations, position only
    (``orientation_weight=0``); the best residual of each goal [m] and the seconds per goal."""
    import pytorch_kinematics as pk

    from torchpi2.robots.urdf import urdf_file

    serial = pk.SerialChain(pk.build_chain_from_urdf(urdf_file(urdf).read_bytes()), ee)
    serial = serial.to(dtype=torch.float64)
    torch.manual_seed(0)  # its restarts come from torch's global generator
    solver = pk.PseudoInverseIK(
        serial,
        max_iterations=300,
        num_retries=20,
        joint_limits=limits,
        early_stopping_any_converged=True,
        early_stopping_no_improvement=None,
        pos_tolerance=1e-7,
        rot_tolerance=1e9,
        orientation_weight=0.0,
    )
    began = time.perf_counter()
    solution = solver.solve(pk.Transform3d(pos=goals.reshape(-1, 3), dtype=torch.float64))
    seconds = (time.perf_counter() - began) / len(goals)
    q = solution.solutions.reshape(-1, chain.dof)
    reached = chain.positions(q).reshape(len(goals), -1, 3)
    return (reached - goals.reshape(-1, 1, 3)).norm(dim=-1).min(1).values, seconds


def ik_table() -> list[str]:
    """Section 8 as Markdown lines."""
    from torchpi2.robots.ik import inverse_kinematics, reach_goal
    from torchpi2.robots.kinematics import KinematicChain
    from torchpi2.robots.urdf import urdf_file

    torch.set_num_threads(1)
    lines = [
        "| robot | goals | one start: reached, worst residual m | restarts: reached, worst "
        "residual m | ms per goal | pytorch-kinematics `PseudoInverseIK`: reached, worst "
        "residual m | ms per goal |",
        "|---|---|---|---|---|---|---|",
    ]
    for urdf, ee in (("spatial_arm_6.urdf", "tool"), ("panda_like_7.urdf", "panda_hand")):
        chain = KinematicChain(urdf_file(urdf), [ee], tip=ee, dtype=torch.float64)
        lower = torch.where(chain.lower.isfinite(), chain.lower, -math.pi)
        upper = torch.where(chain.upper.isfinite(), chain.upper, math.pi)
        u = torch.rand(
            20, chain.dof, generator=torch.Generator().manual_seed(1), dtype=torch.float64
        )
        goals = chain.positions(lower + u * (upper - lower))
        start = chain.clamp(torch.zeros(chain.dof, dtype=torch.float64))
        _, alone = inverse_kinematics(
            chain, goals, start, iterations=300, tol=1e-7, return_error=True
        )
        began = time.perf_counter()
        residuals = torch.stack([reach_goal(chain, goal, start)[1] for goal in goals])
        per_goal = (time.perf_counter() - began) / len(goals)
        pk_res, pk_time = pseudo_inverse_ik(urdf, ee, chain, goals, torch.stack([lower, upper], 1))
        lines.append(
            f"| {urdf} (`--ee {ee}`) | 20 | {int((alone <= 1e-6).sum())}, {float(alone.max()):.2g} "
            f"| {int((residuals <= 1e-6).sum())}, {float(residuals.max()):.2g} | "
            f"{1e3 * per_goal:.0f} | {int((pk_res <= 1e-6).sum())}, {float(pk_res.max()):.2g} | "
            f"{1e3 * pk_time:.0f} |"
        )
        print(lines[-1], flush=True)
    return lines


SECTIONS = ("threads", "wall", "pi2", "ik")
"""The names of sections 5-8 (``--sections``)."""


def write_results(args: argparse.Namespace) -> None:
    """Sections 5-8, printed and written to ``args.out`` as Markdown."""
    header = (
        f"torch {torch.__version__}, float64, CPU, {os.cpu_count()} cores; load average "
        f"{load_average()} at the start"
    )
    print(f"\n{header}")
    sections = [
        (
            "threads",
            "Milliseconds per update with 1 and 2 threads (PI², the tuned settings; median of "
            f"{args.repeat}, interleaved); chosen: the threads a run of torchpi2 picks here and "
            "now (without OMP_NUM_THREADS)",
            threads_table,
            (args.repeat,),
        ),
        (
            "wall",
            f"The default job as a whole command (median of {args.wall_repeat} fresh processes)",
            wall_table,
            (args.wall_repeat,),
        ),
        (
            "pi2",
            "A PI² update with R = 1 run and K = 15 roll-outs against rolling out and costing the "
            "15 parameter sets and then the noiseless one, held constant (the two calls an update "
            f"needs), and all 16 in one call (1 thread, median of {args.repeat})",
            pi2_overhead_table,
            (args.repeat,),
        ),
        (
            "ik",
            "Inverse kinematics of 20 random reachable end-effector goals, tolerance 1e-7 m",
            ik_table,
            (),
        ),
    ]
    out = Path(args.out)
    stamp = f"<!-- written by scripts/benchmark.py --out {out} -->"
    sections = [s for s in sections if s[0] in args.sections]
    for name, title, table, table_args in sections:
        print(f"\n{title}")
        lines = [f"**{title}**", "", *table(*table_args), ""]
        section_file(out, name).write_text("\n".join([stamp, "", *lines, f"_{header}._", ""]))
    # The whole file is the sections' files as they now are (a section measured in an earlier
    # run keeps that run's numbers and machine load, in both).
    parts = [
        section_file(out, name).read_text().split("\n", 2)[2]
        for name in SECTIONS
        if section_file(out, name).is_file()
    ]
    out.write_text("\n".join([stamp, "", *parts]))
    print(f"\nwrote {out} and its sections")


def section_file(out: Path, name: str) -> Path:
    """The file of one of sections 5-8 beside ``out`` (``FILE_{name}``), for other pages."""
    return out.with_name(f"{out.stem}_{name}{out.suffix}")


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
    p.add_argument("--out", help="also measure sections 5-8 and write them to this Markdown file")
    p.add_argument("--only-out", action="store_true", help="with --out: skip sections 1-4")
    p.add_argument("--wall-repeat", type=int, default=3, help="train.py runs of section 6")
    p.add_argument(
        "--sections",
        nargs="+",
        choices=SECTIONS,
        default=list(SECTIONS),
        help="with --out: measure only these of sections 5-8 (their FILE_{name} files)",
    )
    args = p.parse_args()
    if args.out and not Path(args.out).parent.is_dir():  # before minutes of measuring
        p.error(f"--out {args.out}: folder {Path(args.out).parent} does not exist")
    if args.out:
        write_results(args)
        if args.only_out:
            return
    print(f"torch {torch.__version__}, float64, CPU; load average {load_average()} at the start")
    update_table(args)
    if not args.no_peers:
        peers(args)
    arm_job(args)
    dog(args)
    print(f"\n(load average at the end: {load_average()})")


def load_average() -> str:
    """The machine's load average over 1, 5 and 15 minutes, as printed beside a time."""
    return " / ".join(f"{x:.2f}" for x in os.getloadavg()) + " (1 / 5 / 15 min)"


if __name__ == "__main__":
    main()
