"""The dog task (Section 5.4): seed movement, IK, DMP fit, physics roll-outs, cost and learning."""

import json
import math
from pathlib import Path

import pytest
import torch
from conftest import pi2_for
from stand import stand_foot_positions

from torchpi2 import TASKS
from torchpi2.robots import KinematicChain, inverse_kinematics, quadruped
from torchpi2.robots.quadruped import URDF_PATH
from torchpi2.tasks.base import THETA_SCALE
from torchpi2.tasks.dog import Dog, jump_cost
from torchpi2.tasks.dog_seed import (
    FRONT_KEYFRAMES,
    HIND_KEYFRAMES,
    REACH,
    seed_behaviour,
    seed_foot_targets,
)

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def task():
    dog = Dog()
    yield dog
    dog.close()


@pytest.fixture(scope="module")
def feet_chain():
    return KinematicChain(URDF_PATH, quadruped.FOOT_LINKS, dtype=torch.float64)


def planar_ik(x: torch.Tensor, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Closed-form leg IK, foot (x, z) relative to the flexion axis: (hip_flex, knee)."""
    L = quadruped.THIGH_LENGTH
    r2 = x.square() + z.square()
    knee = -torch.acos(((r2 - 2 * L * L) / (2 * L * L)).clamp(-1, 1))
    return torch.atan2(-x, -z) - knee / 2, knee


def test_dog_is_registered_with_the_papers_budget():
    assert TASKS["dog"] is Dog
    # 10 roll-outs for the first update, then 5 kept + 5 new: 10 + 18 × 5 = 100 trials.
    assert Dog.default_rollouts == 10 and Dog.default_reuse == 5
    assert Dog.default_rollouts + (Dog.default_updates - 1) * 5 == 100


def test_seed_targets_start_in_the_stand_pose_and_stay_reachable():
    times = torch.arange(101, dtype=torch.float64) * 0.01
    feet = seed_foot_targets(times)
    assert feet.shape == (101, 4, 3)
    expected = torch.tensor(stand_foot_positions(), dtype=torch.float64)
    torch.testing.assert_close(feet[0], expected, atol=1e-12, rtol=0)
    # Keyframes hold where they say (front crouch at 0.35 s, hind tuck at 0.58 s), left = right.
    hip_x = quadruped.HIP_X
    torch.testing.assert_close(feet[35, 0, [0, 2]], torch.tensor([hip_x, -0.085]).double())
    torch.testing.assert_close(feet[58, 2, [0, 2]], torch.tensor([-hip_x + 0.015, -0.11]).double())
    torch.testing.assert_close(feet[:, 0, [0, 2]], feet[:, 1, [0, 2]])
    torch.testing.assert_close(feet[:, 2, 1], -feet[:, 3, 1])
    # The hind push (0.188 m from the axis) is pulled in to the reach, nothing beyond it.
    axis = torch.tensor([[hip_x, 0, 0], [-hip_x, 0, 0]], dtype=torch.float64)
    reach = (feet[:, [0, 2], :][..., [0, 2]] - axis[:, [0, 2]]).norm(dim=-1)
    assert reach.max() <= REACH + 1e-12
    assert reach[48, 1] == pytest.approx(REACH)
    assert FRONT_KEYFRAMES[-1][0] < 0.8 and HIND_KEYFRAMES[-1][0] < 0.8


def test_ik_reaches_random_foot_targets(feet_chain):
    gen = torch.Generator().manual_seed(0)
    q = torch.tensor(quadruped.STAND_POSE, dtype=torch.float64).repeat(64, 1)
    q = q + 0.4 * (torch.rand(64, 12, generator=gen, dtype=torch.float64) - 0.5)
    targets = feet_chain.positions(q)
    start = torch.tensor(quadruped.STAND_POSE, dtype=torch.float64).expand(64, 12)
    solved, err = inverse_kinematics(feet_chain, targets, start, tol=1e-8, return_error=True)
    assert err.max() < 1e-7  # metres
    torch.testing.assert_close(feet_chain.positions(solved), targets, atol=1e-7, rtol=0)


def test_seed_ik_matches_targets_and_the_closed_form(feet_chain):
    seed = seed_behaviour()
    assert seed.ik_error.max() < 1e-6  # every foot within 1 µm of its target
    torch.testing.assert_close(
        feet_chain.positions(seed.joint_positions), seed.foot_targets, atol=1e-6, rtol=0
    )
    q = seed.joint_positions
    assert q[:, 0::3].abs().max() < 1e-6  # abduction stays 0
    for leg, name in enumerate(quadruped.LEG_NAMES):
        sx, _ = quadruped.leg_signs(name)
        x = seed.foot_targets[:, leg, 0] - sx * quadruped.HIP_X
        hip, knee = planar_ik(x, seed.foot_targets[:, leg, 2])
        # Agreement limited by pytorch-kinematics' float32 joint origins near the stretched knee.
        torch.testing.assert_close(q[:, 3 * leg + 1], hip, atol=2e-3, rtol=0)
        torch.testing.assert_close(q[:, 3 * leg + 2], knee, atol=2e-3, rtol=0)


def test_dmp_fit_of_the_seed(task):
    seed = task.seed_jump
    assert seed is seed_behaviour()  # computed once per process
    err = (seed.fit.position - seed.joint_positions).abs()
    # Measured: RMS 0.025 rad, worst 0.245 rad (hind knee at the push, where it straightens).
    assert err.square().mean().sqrt() < 0.03
    assert err.max() < 0.3
    torch.testing.assert_close(task.dmp.y0, torch.tensor(quadruped.STAND_POSE).double())
    torch.testing.assert_close(task.dmp.goal, seed.joint_positions[-1])
    assert torch.equal(task.dmp.amplitude, torch.ones(12, dtype=torch.float64))
    assert task.initial_theta().shape == (12, 50)


def test_fitted_seed_jumps_barely_across(task):
    o = task.evaluate_theta(task.initial_theta())
    assert bool(o["success"]) and bool(o["front_across"]) and not bool(o["fell"])
    assert (o["feet"][:2, 0] > task.gap).all()  # front feet past the far edge ...
    assert (o["feet"][2:, 0] < 0.0).all()  # ... hind feet still on the start platform
    assert not bool(o["all_across"]) and int(o["feet_in_gap"]) == 0
    assert task.gap < float(o["distance"]) < 0.25  # measured 0.194 m


def test_physics_rollout_is_deterministic(task):
    gen = torch.Generator().manual_seed(1)
    theta = task.initial_theta() + 100 * torch.randn(3, 12, 50, generator=gen, dtype=torch.float64)
    params = theta.unsqueeze(-3)
    a, b = task(params), task(params)
    assert a.shape == (3, task.dmp.n_steps)
    assert torch.equal(a, b)
    assert torch.equal(task(params[1:2])[0], a[1])  # batch composition does not matter
    single = Dog(nthread=1)  # nor the number of MuJoCo threads
    assert torch.equal(single(params), a)
    single.close()


def test_cost_terms_on_synthetic_inputs():
    T, H, d = 5, 3, 12
    rpy = torch.zeros(2, T + H, 3, dtype=torch.float64)
    acc = torch.zeros(2, T, d, dtype=torch.float64)
    nose = torch.tensor([0.6, 0.2], dtype=torch.float64)
    q = jump_cost(rpy, nose, acc, goal=0.6)
    assert q.shape == (2, T)
    assert torch.equal(q[0], torch.zeros(T, dtype=torch.float64))
    assert q[1, -1] == pytest.approx(50000 * 0.4**2) and bool((q[1, :-1] == 0).all())

    rpy[0, :, 0] = torch.tensor([0.1, -0.3, 0.5, -0.7, 0.29, 0.4, -0.4, 0.2])  # roll
    rpy[0, :, 1] = 1.0  # pitch costs nothing
    rpy[1, :, 2] = torch.tensor([0.05, -0.1, 0.2, -0.3, 0.0, 0.15, 0.0, -0.11])  # yaw
    acc[1, 2, 3] = 1000.0
    q = jump_cost(rpy, nose, acc, goal=0.6)
    roll = 100 * torch.tensor([0.0, 0.0, 0.2**2, 0.4**2, 0.0], dtype=torch.float64)
    roll[-1] += 100 * (0.1**2 + 0.1**2)  # the hold's roll costs go on the last step
    torch.testing.assert_close(q[0], roll)
    yaw = 100 * torch.tensor([0.0, 0.0, 0.1**2, 0.2**2, 0.0], dtype=torch.float64)
    yaw[2] += 1e-6 * 1000.0**2  # a₁ f²
    yaw[-1] += 100 * (0.05**2 + 0.01**2) + 50000 * 0.4**2
    torch.testing.assert_close(q[1], yaw)
    with pytest.raises(ValueError, match="fewer"):
        jump_cost(rpy[:, :2], nose, acc)


def test_control_cost_is_half_a2_theta_tilde_squared(task):
    theta = torch.randn(12, 50, dtype=torch.float64, generator=torch.Generator().manual_seed(2))
    control = 0.5 * (task.control_weight * theta.square().sum(-1)).sum()
    expected = 0.5 * 1e-8 * (theta / THETA_SCALE).square().sum()
    torch.testing.assert_close(control, expected)


def test_falling_into_the_gap_costs_more_than_the_seed(task):
    # The seed jump on a 20 cm gap falls in: the nose stays behind the far wall and the robot
    # tumbles (roll and yaw costs); measured cost 8.2e4 against 9.2e3 across the 14 cm gap.
    wide = Dog(gap=0.2)
    theta = wide.initial_theta()[None]
    out = wide.simulate(wide.rollout(theta).position)
    o = wide.outcome(out)
    assert bool(o["fell"]) and int(o["feet_in_gap"]) == 4 and not bool(o["success"])
    assert out["nose_pos"][-1, 0] < wide.gap
    assert wide(theta).sum() > 5 * task(theta).sum()
    wide.close()


def test_exploration_is_on_hip_flexion_and_knee_from_crouch_to_landing(task):
    std = task.exploration_std(300.0)
    assert std.shape == (task.dmp.n_steps, 12)
    explored = std > 0
    assert bool((std[explored] == 300.0).all())
    times = task.dmp.times[explored.any(-1)]
    assert (float(times.min()), float(times.max())) == pytest.approx((0.3, 0.79))
    assert explored.any(0).tolist() == [False, True, True] * 4  # no abduction noise


def test_pi2_improves_the_jump_by_at_least_2_5_cm_in_100_trials(task):
    learner, gen = pi2_for(task, runs=4)
    before = task.evaluate_theta(learner.theta)["distance"]
    learner.learn(task, Dog.default_updates, gen)
    assert learner.total_rollouts == 100
    after = task.evaluate_theta(learner.theta)
    # Measured on seed 0: +4.0 cm on average (runs -1.1, 5.1, 5.4, 6.7 cm); seeds 1, 2: 3.4, 5.0.
    gain = after["distance"] - before
    assert gain.mean() > 0.025
    assert int((gain > 0).sum()) >= 3 and int(after["success"].sum()) >= 3


def test_figure_frames_and_describe(task):
    from matplotlib.figure import Figure

    r = task.rollout(task.initial_theta()[None])
    fig = task.figure({"initial": r, "again": r})
    assert isinstance(fig, Figure) and len(fig.axes) == 3
    from torchpi2.plots import figure_panels

    _, panels = figure_panels(fig, dpi=40)  # TensorBoard's tags trajectories/<name>
    assert [name for name, _ in panels] == ["0_nose_x", "1_torso_height", "2_final_poses"]
    frames = task.frames(r, [0.5, 2.0], height=60, width=80, renderer="drawn")
    assert frames.shape == (2, 60, 80, 3) and frames.dtype.name == "uint8" and frames.std() > 5
    with pytest.raises(ValueError, match="outside"):
        task.frames(r, [2.5], renderer="drawn")
    info = task.describe()
    assert info["task"] == "dog" and info["dof"] == 12 and info["n_basis"] == 50
    assert (info["goal"], info["gap"], info["duration"], info["hold"]) == (0.6, 0.14, 1.0, 1.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"duration": 0.5}, "duration"),
        ({"dt": 0.003}, "multiple"),
        ({"hold": -1}, "hold"),
        ({"goal": math.inf}, "goal"),
        ({"a1": -1.0}, "a1"),
    ],
)
def test_bad_options_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Dog(**kwargs)


def test_train_cli_runs_the_dog_task(tmp_path, train_cli):
    out = train_cli("--task", "dog", "--updates", "2", "--no-progress", "--logdir", str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert "pi2 on dog: cost" in out.stdout
    (run_dir,) = tmp_path.iterdir()
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["total_rollouts"] == [0, 10, 15]  # 10 first, then 5 new with 5 reused
    assert len(summary["costs"]) == 3 and summary["initial_cost"] > 0
