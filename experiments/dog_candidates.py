"""What stops PI² on the robot-dog jump: every candidate fix, measured one change at a time.

    python experiments/dog_candidates.py              # all candidates -> candidates.md
    python experiments/dog_candidates.py --only seed  # the candidates whose label contains "seed"
    python experiments/dog_candidates.py --keyframes  # CMA-ES on the seed keyframes -> keyframes.md
    python experiments/dog_candidates.py --push       # stronger pushes, model variants -> push.md

Each candidate is PI² on the ``dog`` task, 10 runs × 100 trials (10 roll-outs, then the best 5
kept and 5 new), seed 0 (the chosen one also seed 1), and changes one thing against the old
default: noise 75 on the most active basis function of all 12 joints at every step. The table
gives the jump distance (nose x displacement after the 1 s hold) of the noiseless θ after
learning, its gain over the candidate's own seed jump, how many runs beat the seed, how many end
with the front feet across and the torso out of the gap, how many with all four feet across, how
many with a foot left below the platform tops (hanging in the gap), and
the fraction of the cost decrease reached after 30 trials.

``--keyframes`` asks how far this robot can jump at all with the seed's kind of movement: CMA-ES
(``cma``) over the 30 numbers of the seed keyframes (time, x, z of the five keyframes after the
stand, front and hind), each candidate fitted by the same IK + DMP fit and simulated.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from torchpi2.dmp import Trajectory
from torchpi2.robots import physics
from torchpi2.robots import quadruped as qd
from torchpi2.study.arguments import add_out, positive_int
from torchpi2.study.dog import learn, outcome
from torchpi2.tasks import dog as dg
from torchpi2.tasks import dog_seed
from torchpi2.tasks.dog import Dog, jump_cost
from torchpi2.tasks.dog_seed import Keyframes, seed_behaviour, seed_dmp

OLD_NOISE = 75.0
"""The previous default: noise on the most active basis function, every joint and step."""


class Candidate(Dog):
    """The dog task with one change: exploration profile, cost term, model or seed.

    Args:
        window: explored time window [s] (``None``: the whole movement).
        joints: joint suffixes explored (``None``: all 12 joints).
        inverse_phase: scale the noise by 1 / x (phase), so that it enters the forcing term with
            the same size at every step.
        hind_weight: weight of a φ-like term Σ_hind (gap + 2 cm − x_foot)₊² on the last step
            that makes the hind feet crossing pay (feet from the pytorch-kinematics chain).
        hang_weight: weight [1/m] of Σ_feet (−z_foot)₊ on the last step: feet left hanging
            below the platform tops pay for their depth.
        model: keyword arguments of :func:`torchpi2.robots.physics.build_model` (servo gains, ...).
        keyframes: ``(front, hind)`` seed keyframes.
        **kw: of :class:`~torchpi2.tasks.dog.Dog`.
    """

    def __init__(
        self,
        window: tuple[float, float] | None = None,
        joints: tuple[str, ...] | None = None,
        inverse_phase: bool = False,
        hind_weight: float = 0.0,
        hang_weight: float = 0.0,
        model: dict | None = None,
        keyframes: tuple[Keyframes, Keyframes] | None = None,
        **kw,
    ) -> None:
        super().__init__(**kw)
        self.window, self.joints, self.inverse_phase = window, joints, inverse_phase
        self.hind_weight, self.hang_weight = hind_weight, hang_weight
        if model:
            self.sim.close()
            self.sim = physics.QuadrupedSim(physics.build_model(gap=self.gap, **model))
            self.nose_start = float(self.sim.initial_nose_pos[0])
        if keyframes:
            d = self.dmp
            self.seed_jump = seed_behaviour(d.duration, d.dt, d.n_basis, *keyframes)
            self.dmp = seed_dmp(self.seed_jump.joint_positions[-1], d.duration, d.dt, d.n_basis)

    def exploration_std(self, noise: float) -> float | torch.Tensor:
        if self.window is None and self.joints is None and not self.inverse_phase:
            return noise  # the paper's: every joint, every step
        times = self.dmp.times
        steps = torch.ones_like(times)
        if self.window is not None:
            steps = ((times >= self.window[0] - 1e-9) & (times < self.window[1] - 1e-9)).double()
        if self.inverse_phase:
            steps = steps / self.dmp.phase
        joints = [self.joints is None or n.endswith(self.joints) for n in qd.JOINT_NAMES]
        return noise * steps[:, None] * torch.tensor(joints, dtype=torch.float64)

    def cost(self, rollout: Trajectory) -> torch.Tensor:
        if not (self.hind_weight or self.hang_weight):
            return super().cost(rollout)
        out = self.simulate(rollout.position)
        q = jump_cost(
            out["torso_rpy"], out["nose_pos"][..., -1, 0], rollout.acceleration, self.goal
        )
        final = {k: out[k][..., -1, :] for k in ("joint_pos", "torso_pos", "torso_quat")}
        feet = self.world_points(final, qd.FOOT_LINKS)  # [..., 4, 3]
        short = (self.gap + 0.02 - feet[..., 2:, 0]).clamp(min=0).square().sum(-1)
        depth = (-feet[..., 2]).clamp(min=0).sum(-1)
        extra = self.hind_weight * short + self.hang_weight * depth
        return torch.cat([q[..., :-1], (q[..., -1] + extra)[..., None]], -1)


def shifted(keyframes: Keyframes, after: float, by: float) -> Keyframes:
    """``keyframes`` with every keyframe later than ``after`` [s] moved by ``by`` [s]."""
    return tuple((t + by if t > after else t, xz) for t, xz in keyframes)


NEW = {"window": dg.EXPLORED_WINDOW, "joints": dg.EXPLORED_JOINTS}
"""The new default exploration (:meth:`torchpi2.tasks.dog.Dog.exploration_std`)."""
PUSH_LATER = (
    shifted(dog_seed.FRONT_KEYFRAMES, 0.3, 0.03),
    shifted(dog_seed.HIND_KEYFRAMES, 0.3, 0.03),
)
CANDIDATES: list[tuple[str, str, dict, float, dict]] = [
    # (group, label, Candidate kwargs, noise, TrainConfig kwargs)
    ("exploration", "old default (most active basis function, all joints, all steps)", {}, 75, {}),
    ("exploration", "old default, noise 200", {}, 200, {}),
    ("exploration", "all basis functions (constant), 80", {}, 80, {"exploration": "constant"}),
    ("exploration", "per-phase: noise × 1/x, 20", {"inverse_phase": True}, 20, {}),
    ("exploration", "hip flexion and knee only, 100", {"joints": dg.EXPLORED_JOINTS}, 100, {}),
    ("exploration", "0.3–0.8 s only, all joints, 300", {"window": (0.3, 0.8)}, 300, {}),
    ("exploration", "0.3–0.8 s, hip flexion and knee, 200", NEW, 200, {}),
    ("exploration", "**0.3–0.8 s, hip flexion and knee, 300 (new default)**", NEW, 300, {}),
    ("exploration", "0.3–0.8 s, hip flexion and knee, 300, seed 1", NEW, 300, {"seed": 1}),
    ("exploration", "0.3–0.8 s, hip flexion and knee, 400", NEW, 400, {}),
    (
        "cost",
        "feet in the gap pay 4e4 Σ depth, new exploration",
        {"hang_weight": 4e4, **NEW},
        300,
        {},
    ),
    ("cost", "roll/yaw weight 1000 (paper: 100)", {"angle_weight": 1000.0}, 75, {}),
    ("cost", "φ at the end of the movement (hold 0)", {"hold": 0.0}, 75, {}),
    ("model", "foot friction 1.5 (was 1.0)", {"model": {"friction": 1.5}}, 75, {}),
    ("model", "torque limit 5 N·m (was 3)", {"model": {"torque_limit": 5.0}}, 75, {}),
    (
        "model",
        "no back-EMF damping (was 0.12 N·m·s/rad)",
        {"model": {"motor_damping": 0.0}},
        75,
        {},
    ),
    ("seed", "seed: push, tuck and landing 30 ms later", {"keyframes": PUSH_LATER}, 75, {}),
    ("seed", "seed 30 ms later, new exploration", {"keyframes": PUSH_LATER, **NEW}, 300, {}),
]


def rank(row: str) -> int:
    """Position of a table row's candidate in :data:`CANDIDATES`."""
    keys = (f"| {c[0]} | {c[1]} |" for c in CANDIDATES)
    return next((i for i, key in enumerate(keys) if row.startswith(key)), len(CANDIDATES))


def measure(group: str, label: str, kwargs: dict, noise: float, config: dict) -> str:
    """One table row: learn the candidate and measure the outcome after the 1 s hold."""
    kwargs = dict(kwargs)
    angle_weight = kwargs.pop("angle_weight", None)
    if angle_weight is not None:
        dg.ANGLE_WEIGHT = angle_weight  # read by jump_cost at call time
    start = time.perf_counter()
    task = Candidate(**kwargs)
    exploration = config.get("exploration", "active")
    res = learn(task, 10, config.get("seed", 0), noise, track=False, exploration=exploration)
    judge = task if task.hold_steps == 100 else Candidate(**{**kwargs, "hold": 1.0})
    seed_d = outcome(judge, task.initial_theta()[None])["distance"][0]
    o = outcome(judge, res["learner"].theta)
    dg.ANGLE_WEIGHT = 100.0
    d, mean, trials = np.asarray(o["distance"]), res["costs"].mean(1), res["trials"]
    at30 = int(np.nonzero(trials >= 30)[0][0])
    frac = (mean[0] - mean[at30]) / (mean[0] - mean[-1])
    for t in {task, judge}:
        t.close()
    row = (
        f"| {group} | {label} | {seed_d:.3f} | {d.mean():.3f} ± {d.std():.3f} | "
        f"{100 * (d.mean() - seed_d):+.1f} ± {100 * d.std():.1f} | {int((d > seed_d).sum())}/10 | "
        f"{sum(o['success'])}/10 | {sum(o['all_across'])}/10 | "
        f"{sum(1 for k in o['feet_in_gap'] if k)}/10 | {frac:.0%} |"
    )
    print(row, f"({time.perf_counter() - start:.0f} s)", flush=True)
    return row


def candidates(args: argparse.Namespace) -> None:
    rows = [c for c in CANDIDATES if args.only is None or args.only in f"{c[0]} {c[1]}"]
    lines = [
        "### What stops PI² on the dog jump: candidates, one change at a time",
        "",
        "PI², 10 runs × 100 trials, seed 0 unless noted; `python experiments/dog_candidates.py`. "
        "Distance = nose x displacement after the 1 s movement and the 1 s hold (mean ± std over "
        "runs); gain over the candidate's own seed jump. Noise in θ units.",
        "",
        "| group | candidate | seed jump [m] | after 100 trials [m] | gain [cm] | runs better "
        "| front across, torso out | all four across | feet left in the gap | cost decrease at "
        "30 trials |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    path = Path(args.out, "candidates.md")
    old = path.read_text().splitlines() if args.only and path.exists() else []
    old = [line for line in old if rank(line) < len(CANDIDATES)]  # earlier rows (with --only)
    for c in rows:
        old = [line for line in old if not line.startswith(f"| {c[0]} | {c[1]} |")]
        lines.append(measure(*c[:3], float(c[3]), c[4]))
    table = sorted(lines[6:] + old, key=rank)
    path.write_text("\n".join([*lines[:6], *table, ""]))


def keyframe_search(args: argparse.Namespace) -> None:
    """CMA-ES over the seed keyframes: the longest jump of this kind the model allows."""
    import cma

    task = Dog()
    base = (dog_seed.FRONT_KEYFRAMES, dog_seed.HIND_KEYFRAMES)

    def frames(v: np.ndarray) -> tuple[Keyframes, Keyframes]:
        v = np.asarray(v).reshape(2, 5, 3)
        out = []
        for leg, keys in enumerate(base):
            new, last = [keys[0]], 0.0
            for j, (t, (x, z)) in enumerate(keys[1:]):
                t = min(max(t + 0.05 * v[leg, j, 0], last + 0.03), 0.78)
                new.append((t, (x + 0.03 * v[leg, j, 1], min(z + 0.03 * v[leg, j, 2], -0.07))))
                last = t
            out.append(tuple(new))
        return out[0], out[1]

    def seed_theta(v: np.ndarray) -> torch.Tensor:
        return seed_behaviour(1.0, 0.01, 50, *frames(v)).theta[None, None]

    def cost(v: np.ndarray) -> float:
        return float(task(seed_theta(v)).sum())

    es = cma.CMAEvolutionStrategy(np.zeros(30), 0.5, {"seed": 1, "popsize": 16, "verbose": -9})
    for _ in range(args.generations):
        x = es.ask()
        es.tell(x, [cost(v) for v in x])
    best = es.result.xbest
    o = task.outcome(task.simulate(task.rollout(seed_theta(best))))
    d0 = float(task.evaluate_theta(task.initial_theta())["distance"])
    text = "\n".join(
        [
            "### CMA-ES on the seed keyframes",
            "",
            "`python experiments/dog_candidates.py --keyframes` "
            f"({args.generations} generations × 16 = {16 * args.generations} seeds, each "
            "fitted by IK + DMP fit and simulated; cost = the task's). The task's seed: "
            f"{d0:.3f} m. Best found: cost {es.result.fbest:.0f}, distance "
            f"{float(o['distance'][0]):.3f} m, front feet across and torso out: "
            f"{bool(o['success'][0])}, all four across: {bool(o['all_across'][0])}.",
            "",
            "Best keyframes (time [s], (x, z) [m]), front then hind: "
            + "; ".join(
                ", ".join(f"{t:.3f} ({x:.3f}, {z:.3f})" for t, (x, z) in keys)
                for keys in frames(best)
            ),
            "",
        ]
    )
    Path(args.out, "keyframes.md").write_text(text)
    print(text)
    task.close()


PUSH_MODELS: tuple[dict, ...] = (
    {},
    {"kp": 40.0},
    {"kp": 40.0, "torque_limit": 6.0},
    {"kp": 60.0, "torque_limit": 6.0, "motor_damping": 0.0},
)
"""Model variants of ``--push`` (keyword arguments of
:func:`torchpi2.robots.physics.build_model`)."""


def push_probe(args: argparse.Namespace) -> None:
    """The seed's joint angles with the push (0.38–0.55 s) exaggerated ``g`` times, replayed on
    model variants: how far and how high a stronger push carries the robot."""
    seed = seed_behaviour()
    q = seed.joint_positions  # [T, 12]
    window = torch.zeros(len(q), 1, dtype=torch.float64)
    window[37:55] = 1.0  # states at 0.38-0.55 s
    lines = [
        "### Stronger pushes on model variants",
        "",
        "`python experiments/dog_candidates.py --push`: the seed's IK joint angles (not their "
        "DMP fit, so g = 1 is not exactly the seed jump) as desired angles, their change "
        "during the push (0.38–0.55 s, relative to 0.37 s) scaled by g, held for 1 s "
        "after the movement. Distance = nose x displacement at 2 s [m]; apex = highest torso "
        "centre [m]; pitch = largest |pitch| [rad].",
        "",
        "| model | g = 1 | g = 1.3 | g = 1.6 | g = 2 |",
        "|---|---|---|---|---|",
    ]
    for model in PUSH_MODELS:
        sim = physics.QuadrupedSim(physics.build_model(**model))
        cells = []
        for g in (1.0, 1.3, 1.6, 2.0):
            pos = q + (g - 1) * window * (q - q[36])
            out = sim.rollout(torch.cat([pos, pos[-1:].expand(100, -1)])[None])
            d = float(out["nose_pos"][0, -1, 0] - sim.initial_nose_pos[0])
            apex = float(out["torso_pos"][0, :, 2].max())
            pitch = float(out["torso_rpy"][0, :, 1].abs().max())
            cells.append(f"{d:.3f} m, apex {apex:.3f}, pitch {pitch:.2f}")
        sim.close()
        lines.append(f"| {model or 'default'} | " + " | ".join(cells) + " |")
    text = "\n".join([*lines, ""])
    Path(args.out, "push.md").write_text(text)
    print(text)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_out(parser, "experiments/results/dog")
    parser.add_argument("--only", help="run only the candidates whose group/label contains this")
    parser.add_argument("--keyframes", action="store_true", help="CMA-ES on the seed keyframes")
    parser.add_argument(
        "--generations", type=positive_int, default=40, help="CMA-ES generations of --keyframes"
    )
    parser.add_argument("--push", action="store_true", help="stronger pushes on model variants")
    args = parser.parse_args()
    Path(args.out).mkdir(parents=True, exist_ok=True)
    if args.keyframes:
        keyframe_search(args)
    elif args.push:
        push_probe(args)
    else:
        candidates(args)


if __name__ == "__main__":
    main()
