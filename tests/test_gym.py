"""GymTask: Gymnasium MuJoCo envs as tasks (Reacher-v5 and a tiny arm registered here)."""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest
import torch

pytest.importorskip("gymnasium")
pytest.importorskip("mujoco")

from gym_envs import STEPS, register

from torchpi2 import LEARNERS, TrainConfig, build
from torchpi2.cli import main
from torchpi2.jobs import TrainingError
from torchpi2.logging import MemoryLogger
from torchpi2.tasks import TASKS
from torchpi2.tasks import gym_env as ge
from torchpi2.training import train

register()
GymTask = TASKS["gym"]


@pytest.fixture(scope="module")
def tiny() -> GymTask:
    task = GymTask("TinyArm-v0")
    yield task
    task.close()


def tiny_config(**kw) -> TrainConfig:
    options = {"task": "gym", "progress": False, "task_options": {"env": "TinyArm-v0"}}
    return TrainConfig(**{**options, **kw})


def test_import_does_not_need_gymnasium() -> None:
    code = "import sys, torchpi2; sys.exit('gymnasium' in sys.modules or 'mujoco' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_dmps_from_the_env(tiny: GymTask) -> None:
    assert tiny.joint_names() == ["shoulder", "elbow"]
    assert tiny.dmp.n_steps == STEPS and tiny.dmp.dt == pytest.approx(0.02)
    assert torch.equal(tiny.dmp.amplitude, torch.ones(2, dtype=torch.float64))
    assert float(tiny.control_weight.abs().sum()) == 0.0
    theta = tiny.initial_theta()
    assert not theta.any()
    # the forcing term moves both joints although start and goal coincide
    moved = tiny.rollout(torch.ones(1, 2, tiny.dmp.n_basis, dtype=torch.float64) * 50)
    assert bool((moved.position - tiny.dmp.y0).abs().amax(0).gt(0.05).all())


def test_cost_is_minus_the_env_reward(tiny: GymTask) -> None:
    """The per-step cost equals minus the reward of stepping the env by hand with the servo."""
    theta = torch.randn(3, 2, tiny.dmp.n_basis, generator=torch.Generator().manual_seed(1)) * 80
    trajectory = tiny.rollout(theta[:, None, None].double())  # [R=3, K=1, T, d]
    q = tiny.cost(trajectory)
    assert q.shape == (3, 1, STEPS)
    seeds, targets = tiny.targets(trajectory)
    assert seeds == [0, 1, 2]
    env = ge.JointTargets(ge.make_env("TinyArm-v0"), "TinyArm-v0")
    for r in range(3):
        env.reset(seed=r)
        rewards = [env.step(targets[r, t])[1] for t in range(STEPS)]
        np.testing.assert_allclose(q[r, 0].numpy(), -np.array(rewards), rtol=0, atol=1e-12)
    env.close()


def test_same_target_within_a_run_another_across(tiny: GymTask) -> None:
    postures = tiny.reset_postures(2)
    env = ge.make_env("TinyArm-v0")
    goals = []
    for seed in (0, 0, 1):
        env.reset(seed=seed)
        goals.append(env.unwrapped.goal.copy())
    env.close()
    np.testing.assert_array_equal(goals[0], goals[1])
    assert not np.allclose(goals[0], goals[2])
    assert postures.shape == (2, 2)


def test_servo_tracks_a_target(tiny: GymTask) -> None:
    """The PD servo brings the joints to a held target within a few hundredths of a radian."""
    env = ge.JointTargets(ge.make_env("TinyArm-v0"), "TinyArm-v0")
    env.reset(seed=0)
    target = np.array([0.2, -0.15, 0.0, 0.0])
    for _ in range(STEPS):
        env.step(target)
    q = env.unwrapped.data.qpos[:2]
    env.close()
    np.testing.assert_allclose(q, target[:2], atol=0.03)


def test_two_workers_give_the_same_costs() -> None:
    one, two = GymTask("TinyArm-v0"), GymTask("TinyArm-v0", workers=2)
    try:
        theta = torch.randn(2, 3, 2, 10, generator=torch.Generator().manual_seed(2)).double() * 60
        trajectory = one.rollout(theta[:, :, None])
        assert torch.equal(one.cost(trajectory), two.cost(trajectory))
    finally:
        one.close()
        two.close()


def test_pi2_learns_the_tiny_arm() -> None:
    job = build(tiny_config(runs=2, updates=15, seed=3))
    history = job.learn()
    costs = history.costs
    assert bool((costs[-1] < 0.5 * costs[0]).all()), costs[[0, -1]]
    job.task.close()


def test_pi2_learns_reacher() -> None:
    """A short run on Gymnasium's Reacher-v5 with the task's defaults."""
    config = TrainConfig(task="gym", updates=15, progress=False, task_options={"env": "Reacher-v5"})
    job = build(config)
    history = job.learn()
    assert job.task.joint_names() == ["joint0", "joint1"]
    assert job.task.dmp.n_steps == 50
    assert float(history.costs[-1, 0]) < 0.9 * float(history.costs[0, 0])
    job.task.close()


@pytest.mark.parametrize("learner", [n for n in LEARNERS if n != "backprop"])
def test_every_learner_runs(learner: str) -> None:
    rate = {"reinforce": 1e-3, "gpomdp": 1e-3, "enac": 0.1}.get(learner)
    job = build(tiny_config(learner=learner, updates=2, rollouts=12, learning_rate=rate))
    history = job.learn()
    assert history.failure is None and len(history.noiseless) == 3
    assert torch.isfinite(history.costs).all()
    job.task.close()


def test_gradient_learner_asks_for_a_learning_rate() -> None:
    with pytest.raises(TrainingError, match="pass --learning-rate"):
        build(tiny_config(learner="reinforce"))


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--learner", "backprop"], "needs a differentiable task"),
        (["--env", "NoSuchEnv-v9"], "Gymnasium env 'NoSuchEnv-v9'"),
        (["--env", "CartPole-v1"], "is not built on MujocoEnv"),
        (["--env", "DiscreteArm-v0"], "Discrete action space"),
        (["--env", "SiteArm-v0"], "needs joint actuators"),
        ([], "needs --env ID"),
    ],
)
def test_bad_input_is_one_line(capsys, argv: list[str], message: str) -> None:
    env = [] if any(a == "--env" for a in argv) else ["--env", "TinyArm-v0"]
    if message == "needs --env ID":
        env = []
    status = main(["--task", "gym", *env, *argv, "--no-progress"])
    err = capsys.readouterr().err
    assert status == 1
    assert message in err and err.count("\n") == 1, err


def test_env_needs_task_gym(capsys) -> None:
    with pytest.raises(SystemExit) as exit:
        main(["--env", "Reacher-v5", "--no-progress"])
    assert exit.value.code == 2
    err = capsys.readouterr().err
    assert "--env: task 'viapoint' has no such option (gym takes it)" in err
    assert err.count("\n") == 1


def test_frames_or_one_warning(tiny: GymTask, monkeypatch) -> None:
    """Frames where OpenGL works; without it, none and a one-line warning."""
    first = tiny.rollout(tiny.initial_theta()[None])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        images = tiny.views({"initial": first})
    if images:
        assert images["initial"].shape[0] == 120 and images["initial"].dtype == np.uint8
        assert images["initial"].shape[1] == 160 * 4
    monkeypatch.setattr(ge, "_WARNED", [])

    def no_gl(*args, **kwargs):
        raise RuntimeError("no EGL display\nsecond line")

    monkeypatch.setattr(ge, "make_env", no_gl)
    renderer = ge.FrameRenderer("TinyArm-v0", {})
    monkeypatch.setattr(tiny, "renderer", renderer)
    with pytest.warns(RuntimeWarning, match="MuJoCo frames skipped") as caught:
        assert tiny.views({"initial": first}) == {}
    frames = [w for w in caught if "MuJoCo frames skipped" in str(w.message)]
    others = [str(w.message)[:80] for w in caught if w not in frames]
    assert len(frames) == 1 and "\n" not in str(frames[0].message), others
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # warned once: the next views are skipped silently
        assert tiny.views({"initial": first}) == {}


def test_train_logs_the_return_and_frames(tmp_path) -> None:
    logger = MemoryLogger()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        result = train(tiny_config(updates=3, plot_every=3, logdir=str(tmp_path)), logger=logger)
    returns = [v for _, v in logger.scalars["charts/episode_return"]]
    costs = [v for _, v in logger.scalars["charts/noiseless_cost"]]
    assert len(returns) == 4 and returns == pytest.approx([-c for c in costs])  # update 0 too
    panels = [tag for tag in logger.figures if tag.startswith("trajectories")]
    assert panels and all(logger.figures[tag] == [0, 3] for tag in panels)
    if "frames/initial" in logger.figures:  # where OpenGL works
        assert logger.figures["frames/current"] == [0, 3]
    assert result["final_cost"] == pytest.approx(-returns[-1])


def test_ungated_dmp_matches_the_euler_loop(tiny: GymTask) -> None:
    """The gym task's DMPs keep their forcing term to the end: batched roll-out = Euler loop,
    and θ = 0.2 α_z β_z on every basis function holds an offset of 0.2 rad at the last step."""
    g = torch.Generator().manual_seed(4)
    params = 100 * torch.randn(3, STEPS, 2, tiny.dmp.n_basis, generator=g, dtype=torch.float64)
    fast, slow = tiny.rollout(params), tiny.dmp.rollout_loop(params)
    torch.testing.assert_close(fast.position, slow.position, rtol=0, atol=1e-10)
    torch.testing.assert_close(fast.acceleration, slow.acceleration, rtol=0, atol=1e-7)
    theta = torch.zeros(1, 2, tiny.dmp.n_basis, dtype=torch.float64)
    theta[:] = 156.25 * 0.2
    end = tiny.rollout(theta).position[-1] - tiny.dmp.y0
    torch.testing.assert_close(end, torch.full_like(end, 0.2), rtol=0, atol=0.02)
