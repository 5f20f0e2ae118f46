"""The planar-arm via-point task (Section 5.3): cost of eq. 39, goal, learning, and CLI errors."""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib.pyplot as plt
import pytest
import torch
from conftest import pi2_for

from torchpi2 import PI2
from torchpi2.defaults import tuned
from torchpi2.dmp import Trajectory
from torchpi2.robots import URDFError, planar_arm_urdf, planar_positions
from torchpi2.tasks import TASKS, THETA_SCALE, Arm
from torchpi2.tasks.arm import arm_urdf_path, semicircle_goal

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def arms() -> dict[int, Arm]:
    return {d: Arm(dof=d) for d in (2, 10, 50)}


def learn(task: Arm, updates: int, runs: int = 5, seed: int = 0) -> tuple[PI2, torch.Tensor]:
    """PI² with the task's defaults from θ + N(0, 0.1²) per run, as train.py builds it; the
    learner and its noiseless costs ``[updates + 1, runs]``."""
    learner, gen = pi2_for(task, runs, seed)
    return learner, learner.learn(task, updates, gen).costs


def via_miss(task: Arm, learner: PI2) -> torch.Tensor:
    """``[R]`` distance of the noiseless end-effector from G at the via-point's time."""
    q = task.rollout(learner.theta[:, None]).position[:, task.via_index]
    return (task.end_effector(q) - task.via).norm(dim=-1)


# ------------------------------------------------------------------------- the cost


@pytest.mark.parametrize("dof", [2, 10, 50])
def test_cost_is_eq_39(arms: dict[int, Arm], dof: int) -> None:
    task = arms[dof]
    T = task.dmp.n_steps
    gen = torch.Generator().manual_seed(dof)
    kw = {"dtype": torch.float64, "generator": gen}
    position = torch.rand(4, 3, T, dof, **kw) * 2 - 1
    acc = torch.randn(4, 3, T, dof, **kw) * 30
    q = task.cost(Trajectory(position, torch.zeros_like(position), acc))
    assert q.shape == (4, 3, T)

    rank = torch.tensor([dof + 1 - i for i in range(1, dof + 1)], dtype=torch.float64)
    expected = (rank * 0.1 * acc.square()).sum(-1) / rank.sum()
    i = 29  # the state at t = (29 + 1) dt = 300 ms
    assert task.via_index == i and task.dmp.times[i].item() == pytest.approx(0.3)
    xy = planar_positions(position[..., i, :])  # the paper's closed form
    via = 1e8 * ((0.5 - xy[..., 0]).square() + (0.5 - xy[..., 1]).square())
    # only at 300 ms is there a via-point term
    off = torch.ones(T, dtype=torch.bool)
    off[i] = False
    torch.testing.assert_close(q[..., off], expected[..., off], rtol=1e-12, atol=0)
    # FK in float64 differs from the closed form by ~1e-8 m (pytorch-kinematics parses joint
    # origins in float32) except for the float32-exact links of 0.5 m: ≤ 2e-8 · 1e8 · 2‖G - x‖ ≈ 10
    atol = 1e-6 if dof == 2 else 10.0
    torch.testing.assert_close(q[..., i], expected[..., i] + via, rtol=1e-9, atol=atol)


@pytest.mark.parametrize("dof", [2, 10])
def test_total_cost_adds_the_weighted_theta_term(arms: dict[int, Arm], dof: int) -> None:
    task = arms[dof]
    rank = torch.arange(dof, 0, -1, dtype=torch.float64)  # d + 1 - i
    w = rank / rank.sum()
    torch.testing.assert_close(task.control_weight, w / THETA_SCALE**2)
    gen = torch.Generator().manual_seed(3)
    theta = task.initial_theta() + 30 * torch.randn(2, dof, 10, generator=gen, dtype=torch.float64)
    learner = PI2(task.dmp, theta, rollouts=15, noise_std=10.0, control_weight=task.control_weight)
    r = task.rollout(theta[:, None])  # [2, T, d]
    xy = planar_positions(r.position[:, 29])
    theta_tilde = theta / THETA_SCALE
    per_step = w * (0.1 * r.acceleration.square() + 0.5 * theta_tilde.square().sum(-1)[:, None])
    expected = per_step.sum((-1, -2)) + 1e8 * (xy - 0.5).square().sum(-1)
    atol = 1e-3 if dof == 2 else 10.0  # FK vs closed form, as in test_cost_is_eq_39
    torch.testing.assert_close(learner.evaluate(task), expected, rtol=1e-9, atol=atol)


def test_via_point_and_time_are_parameters() -> None:
    task = Arm(dof=2, via=(0.2, 0.6), via_time=0.25)
    assert task.via_index == 24
    q = torch.zeros(1, task.dmp.n_steps, 2, dtype=torch.float64)
    cost = task.cost(Trajectory(q, q, q))
    assert cost.nonzero().tolist() == [[0, 24]]
    assert cost[0, 24].item() == pytest.approx(1e8 * ((1 - 0.2) ** 2 + 0.6**2))
    assert task.describe()["via"] == "(0.2, 0.6)" and task.describe()["via_time"] == 0.25
    with pytest.raises(ValueError, match="outside the movement"):
        Arm(dof=2, via_time=0.7)


# ------------------------------------------------------------------------ set-up


@pytest.mark.parametrize("dof", [2, 10, 50])
def test_goal_is_a_semicircle_touching_the_y_axis(arms: dict[int, Arm], dof: int) -> None:
    task = arms[dof]
    goal = task.dmp.goal
    torch.testing.assert_close(goal, torch.tensor(semicircle_goal(dof), dtype=torch.float64))
    assert goal[0].item() == pytest.approx(math.pi / (2 * dof))
    assert bool((goal[1:] == math.pi / dof).all())
    torch.testing.assert_close(task.dmp.y0, torch.zeros(dof, dtype=torch.float64))
    ee = task.end_effector(goal)
    height = 1 / (dof * math.sin(math.pi / (2 * dof)))
    assert abs(ee[0].item()) < 1e-6  # on the y-axis
    assert ee[1].item() == pytest.approx(height, abs=1e-6)
    # every joint lies on the circle through the base and the end-effector, to the right of it
    links = task.link_positions(goal)
    assert links.shape == (dof + 2, 2)  # base, link_1..link_d, ee
    radius = (links - torch.tensor([0.0, height / 2], dtype=torch.float64)).norm(dim=-1)
    torch.testing.assert_close(radius, torch.full_like(radius, height / 2), atol=1e-6, rtol=0)
    assert bool((links[1:-1, 0] > -1e-7).all())
    # and the movement starts stretched along x, 10 basis functions, 0.5 s, dt 0.01
    d = task.describe()
    assert (d["dof"], d["n_basis"], d["duration"], d["dt"]) == (dof, 10, 0.5, 0.01)
    assert d["urdf"] == str(arm_urdf_path(dof))
    torch.testing.assert_close(
        task.end_effector(task.dmp.y0), torch.tensor([1.0, 0.0], dtype=torch.float64)
    )


def test_registered_with_two_dofs_by_default() -> None:
    assert TASKS["arm"] is Arm
    assert Arm().dmp.dof == 2


def test_any_planar_urdf(tmp_path: Path) -> None:
    path = tmp_path / "arm3.urdf"
    path.write_text(planar_arm_urdf(3, total_length=2.0))
    task = Arm(urdf=path)
    assert task.dmp.dof == 3 and Arm(dof=3, urdf=str(path)).dmp.dof == 3
    q = torch.tensor([[0.3, -0.2, 0.9], [1.0, 0.5, -0.4]], dtype=torch.float64)
    torch.testing.assert_close(task.end_effector(q), planar_positions(q, 2.0), atol=1e-6, rtol=0)
    with pytest.raises(ValueError, match=r"dof=4 .*arm3\.urdf has 3 movable joints"):
        Arm(dof=4, urdf=path)
    with pytest.raises(URDFError, match=r"arm3\.urdf: requested frame\(s\) 'hand'"):
        Arm(urdf=path, ee="hand")
    with pytest.raises(URDFError, match=r"quadruped\.urdf: not a serial chain to 'nose'"):
        Arm(urdf=ROOT / "urdf" / "quadruped.urdf", ee="nose")


def test_float32(arms: dict[int, Arm]) -> None:
    task = Arm(dof=10, dtype=torch.float32)
    theta = task.initial_theta()
    assert theta.dtype == torch.float32
    q = task(theta[None, None])
    ref = arms[10](arms[10].initial_theta()[None, None])
    torch.testing.assert_close(q.double(), ref, rtol=1e-3, atol=1.0)


def test_figure_shows_paths_via_point_and_arm(arms: dict[int, Arm]) -> None:
    task = arms[10]
    theta = task.initial_theta()
    rollouts = {"initial": task.rollout(theta[None]), "now": task.rollout(1.1 * theta[None])}
    fig = task.figure(rollouts)
    try:
        (ax,) = fig.axes
        labels = [line.get_label() for line in ax.get_lines()]
        assert "initial" in labels and "now" in labels
        assert any(t.get_text() == "G" for t in ax.texts)
        path = next(line for line in ax.get_lines() if line.get_label() == "initial")
        x, y = path.get_data()
        assert len(x) == task.dmp.n_steps + 1  # the start pose, then every recorded state
        assert (x[0], y[0]) == pytest.approx((1.0, 0.0))
        n_arms = sum(len(line.get_xdata()) == 12 for line in ax.get_lines())
        assert n_arms >= 10  # the stroboscopic sketch: base, 10 links, ee
    finally:
        plt.close(fig)


# ---------------------------------------------------------------------- learning


def test_pi2_two_dof_passes_within_2cm_of_the_via_point(arms: dict[int, Arm]) -> None:
    """Budget: 150 updates × 15 roll-outs = 2250 roll-outs, default noise 10, 5 runs, seed 0.

    Measured (seeds 0-2, worst of 5 runs): 9-16 mm after 100 updates, ≤ 1.6 mm after 150.
    """
    task = arms[2]
    learner, _ = learn(task, 150)
    miss = via_miss(task, learner)
    assert bool((miss < 0.02).all()), miss


def test_pi2_lowers_the_ten_dof_cost_100x(arms: dict[int, Arm]) -> None:
    """Budget: 250 updates × 15 roll-outs = 3750 roll-outs, default noise 10, 5 runs, seed 0.

    Measured (seeds 0-2, worst of 5 runs): 91-150× after 200 updates, ≥ 1830× after 250
    (about 5.9e6 → 3.2e3; the via-point is then passed within a millimetre).
    """
    task = arms[10]
    learner, costs = learn(task, 250)
    assert bool((costs[0] > 5e6).all())  # the minimum-jerk start misses G by about 0.24 m
    assert bool((costs[-1] < costs[0] / 100).all()), costs[-1]
    assert bool((via_miss(task, learner) < 0.01).all())


# --------------------------------------------------------------------------- CLI


def test_cli_arm_run_writes_summary(tmp_path: Path, train_cli) -> None:
    out = train_cli(
        "--task", "arm", "--dof", "2", "--updates", "3", "--no-progress", "--logdir", "tmp",
        cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "pi2 on arm: cost" in out.stdout
    (run_dir,) = (tmp_path / "tmp").iterdir()
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["task"] == "arm" and len(summary["costs"]) == 4
    assert summary["config"]["task_options"]["dof"] == 2
    assert summary["config"]["noise_std"] == tuned("pi2", "arm", 2)["noise_std"]  # the protocol's


@pytest.mark.parametrize(
    ("name", "text", "message"),
    [
        ("missing.urdf", None, "missing.urdf: file not found"),
        ("broken.urdf", "<robot name='r'><link name='a'>", "broken.urdf: not a well-formed XML"),
    ],
)
def test_cli_bad_urdf_is_one_clear_line(
    tmp_path: Path, name: str, text: str | None, message: str, train_cli
) -> None:
    if text is not None:
        (tmp_path / name).write_text(text)
    out = train_cli(
        "--task", "arm", "--urdf", name, "--no-progress", "--logdir", "tmp", cwd=tmp_path
    )
    assert out.returncode == 1
    assert "Traceback" not in out.stderr
    (line,) = out.stderr.strip().splitlines()
    assert line.startswith("error: task 'arm': ") and message in line
    assert not (tmp_path / "tmp").exists()


def test_cli_dof_without_urdf_names_the_file_and_the_fix(tmp_path: Path, train_cli) -> None:
    if arm_urdf_path(3).exists():
        pytest.skip("urdf/planar_arm_3.urdf has been generated")
    out = train_cli("--task", "arm", "--dof", "3", "--no-progress", "--logdir", "tmp", cwd=tmp_path)
    assert out.returncode == 1
    assert "Traceback" not in out.stderr
    (line,) = out.stderr.strip().splitlines()
    assert "planar_arm_3.urdf: file not found" in line
    assert "python scripts/make_urdf.py planar-arm --dof 3" in line
    with pytest.raises(URDFError, match=r"make_urdf\.py planar-arm --dof 3"):
        Arm(dof=3)
    with pytest.raises(ValueError, match="positive integer"):
        Arm(dof=0)
