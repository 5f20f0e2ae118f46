"""The via-point task on a serial-chain URDF in 3-D: end-effector by name, branches left out,
Cartesian via-point and IK goal, joint limits, figure, learning, and CLI errors."""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib.pyplot as plt
import pytest
import torch
from conftest import pi2_for

from torchpi2.dmp import Trajectory
from torchpi2.plots import figure_panels
from torchpi2.robots import KinematicChain, URDFError
from torchpi2.tasks import Arm

ROOT = Path(__file__).resolve().parents[1]
SPATIAL = ROOT / "urdf" / "spatial_arm_6.urdf"
VIA = (0.4, 0.2, 0.9)
GOAL = (0.5, -0.3, 0.6)
F64 = torch.float64

# A Gazebo-style two-link arm in the x-z plane (axes y) whose tip is `camera_link`; the
# shoulder's lower limit is above 0, so the default start is clamped to it.
XZ_ARM = """<?xml version="1.0"?>
<robot name="xz_arm">
  <link name="world"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="camera_link"/>
  <joint name="fixed" type="fixed">
    <parent link="world"/><child link="link1"/><origin xyz="0 0 0.5" rpy="0 0 0"/>
  </joint>
  <joint name="joint1" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="0 0.1 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="0.25" upper="2" effort="10" velocity="1"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link2"/><child link="camera_link"/><origin xyz="0 0.1 0.5" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="1"/>
  </joint>
</robot>
"""


@pytest.fixture(scope="module")
def arm() -> Arm:
    return Arm(urdf=SPATIAL, ee="tool", via=VIA, goal_xyz=GOAL)


def rot(axis: str, q: torch.Tensor) -> torch.Tensor:
    """``[..., 4, 4]`` rotation by ``q [...]`` about the x, y or z axis."""
    c, s = torch.cos(q), torch.sin(q)
    one, zero = torch.ones_like(q), torch.zeros_like(q)
    rows = {
        "x": [[one, zero, zero], [zero, c, -s], [zero, s, c]],
        "y": [[c, zero, s], [zero, one, zero], [-s, zero, c]],
        "z": [[c, -s, zero], [s, c, zero], [zero, zero, one]],
    }[axis]
    m = torch.zeros(*q.shape, 4, 4, dtype=q.dtype)
    m[..., :3, :3] = torch.stack([torch.stack(r, -1) for r in rows], -2)
    m[..., 3, 3] = 1.0
    return m


def shift(x: float, y: float, z: float, batch: torch.Size) -> torch.Tensor:
    m = torch.eye(4, dtype=F64).expand(*batch, 4, 4).clone()
    m[..., :3, 3] = torch.tensor([x, y, z], dtype=F64)
    return m


def hand_fk(q: torch.Tensor, finger: torch.Tensor | None = None) -> torch.Tensor:
    """The tool (or, with ``finger``, the left fingertip) of urdf/spatial_arm_6.urdf, by hand."""
    b = q.shape[:-1]
    m = shift(0, 0, 0.25, b) @ rot("z", q[..., 0]) @ shift(0, 0, 0.125, b) @ rot("y", q[..., 1])
    m = m @ shift(0, 0, 0.5, b) @ rot("y", q[..., 2]) @ shift(0, 0, 0.375, b)
    m = m @ rot("z", q[..., 3]) @ shift(0, 0, 0.0625, b) @ rot("y", q[..., 4])
    m = m @ shift(0, 0, 0.0625, b) @ rot("x", q[..., 5])
    if finger is None:
        tip = torch.tensor([0, 0, 0.125, 1.0], dtype=F64).expand(*b, 4)
    else:
        tip = torch.stack([0 * finger, 0.015625 + finger, 0 * finger + 0.0625, 1 + 0 * finger], -1)
    return (m @ tip.unsqueeze(-1))[..., :3, 0]


# ------------------------------------------------------------------- kinematics


def test_fk_of_the_tool_and_a_finger_against_a_hand_computation(arm: Arm) -> None:
    gen = torch.Generator().manual_seed(0)
    q = (torch.rand(20, 6, generator=gen, dtype=F64) * 2 - 1) * 2.5
    torch.testing.assert_close(arm.position(q), hand_fk(q), atol=1e-12, rtol=0)
    torch.testing.assert_close(arm.end_effector(q), hand_fk(q), atol=1e-12, rtol=0)
    finger = Arm(urdf=SPATIAL, ee="finger_left", via=VIA)
    q7 = torch.cat([q, torch.rand(20, 1, generator=gen, dtype=F64) * 0.04], -1)
    torch.testing.assert_close(
        finger.position(q7), hand_fk(q, q7[:, 6]), atol=1e-9, rtol=0
    )  # 0.04 and 0.015625 + q: not float32-exact offsets


def test_dofs_are_the_movable_joints_to_the_end_effector(arm: Arm) -> None:
    assert arm.chain.joint_names == tuple(f"joint_{i}" for i in range(1, 7))
    assert arm.dmp.dof == 6 and arm.control_weight.shape == (6,)
    assert arm.links == [
        "base_link",
        *(f"link_{i}" for i in range(1, 6)),
        "flange",
        "tool",
    ]  # the fixed tool frame is the last link; the fingers are not on the path
    finger = Arm(urdf=SPATIAL, ee="finger_right", via=VIA)
    assert finger.chain.joint_names[-1] == "finger_right_joint" and finger.dmp.dof == 7
    # joint 4 is continuous: no limits
    assert math.isinf(arm.chain.lower[3]) and math.isinf(arm.chain.upper[3])
    assert not arm.planar and Arm(dof=2).planar


def test_kinematic_chain_tip_keeps_only_the_path() -> None:
    full = KinematicChain(SPATIAL, ["link_3", "tool"])
    path = KinematicChain(SPATIAL, ["link_3", "tool"], tip="tool")
    assert full.dof == 8 and path.joint_names == full.joint_names[:6]
    q = torch.linspace(-1, 1, 18, dtype=F64).reshape(3, 6)
    fingers = torch.full((3, 2), 0.02, dtype=F64)
    torch.testing.assert_close(path.positions(q), full.positions(torch.cat([q, fingers], -1)))
    positions, jac = path.jacobian(q)
    torch.testing.assert_close(positions, path.positions(q))
    assert jac.shape == (3, 2, 3, 6)
    assert bool((jac[:, 0, :, 2:] == 0).all())  # link_3 sits on joint 3: only joints 1, 2 move it
    with pytest.raises(URDFError, match=r"'finger_left' are not on the path to tip 'tool'"):
        KinematicChain(SPATIAL, ["finger_left"], tip="tool")
    with pytest.raises(URDFError, match=r"tip 'base_link' is not below root 'link_3'"):
        KinematicChain(SPATIAL, ["tool"], root="link_3", tip="base_link")


def test_mesh_files_absent_and_a_stray_element_are_fine(tmp_path: Path, arm: Arm) -> None:
    text = SPATIAL.read_text().replace(
        '<link name="link_4"/>',
        '<link name="link_4"><visual><geometry>'
        '<mesh filename="package://absent_description/meshes/link4.dae"/>'
        "</geometry></visual></link>",
    )
    text = text.replace(
        '<link name="link_5"/>',
        '<link name="link_5"/><inertial><mass value="1.0"/></inertial>',
    )
    messy = tmp_path / "messy.urdf"
    messy.write_text(text)
    task = Arm(urdf=messy, ee="tool", via=VIA, goal_xyz=GOAL)
    q = torch.linspace(-1, 1, 12, dtype=F64).reshape(2, 6)
    torch.testing.assert_close(task.position(q), arm.position(q), atol=0, rtol=0)


def test_end_effector_errors_name_the_candidates(tmp_path: Path) -> None:
    leaves = r"the leaf links that joints move are 'tool', 'finger_left', 'finger_right'"
    with pytest.raises(
        URDFError, match=r"spatial_arm_6\.urdf: no link 'ee'; .*--ee LINK.*" + leaves
    ):
        Arm(urdf=SPATIAL, via=VIA)
    with pytest.raises(URDFError, match=r"requested frame\(s\) 'hand' not a link.*" + leaves):
        Arm(urdf=SPATIAL, ee="hand", via=VIA)
    with pytest.raises(URDFError, match=r"not a serial chain to 'base_link': no movable joint"):
        Arm(urdf=SPATIAL, ee="base_link", via=VIA)


# ------------------------------------------------------------------ start, goal


def test_ik_goal_reaches_its_target(arm: Arm) -> None:
    torch.testing.assert_close(arm.dmp.y0, torch.zeros(6, dtype=F64))
    target = torch.tensor(GOAL, dtype=F64)
    assert (arm.position(arm.dmp.goal) - target).norm().item() < 1e-6
    assert arm.goal_residual is not None and arm.goal_residual < 1e-6
    assert arm.describe()["goal_ik_residual"] == arm.goal_residual
    assert bool(((arm.dmp.goal >= arm.chain.lower) & (arm.dmp.goal <= arm.chain.upper)).all())
    # the minimum-jerk start ends at the goal
    end = arm.rollout(arm.initial_theta()[None]).position[-1]
    assert (arm.position(end) - target).norm().item() < 0.01


def test_unreachable_goal_gives_the_residual_and_the_reach() -> None:
    with pytest.raises(
        ValueError,
        match=r"goal_xyz \(3\.0, 0\.0, 0\.0\) is unreachable: no IK solve from the start and 19 "
        r"random postures within the joint limits got closer than 1\.\d+ m; the chain "
        r"reaches at most 1\.25 m from its first joint at \(0\.0, 0\.0, 0\.25\), the goal is "
        r"3\.01 m from it",
    ):
        Arm(urdf=SPATIAL, ee="tool", via=VIA, goal_xyz=(3.0, 0.0, 0.0))


def test_postures_are_checked_and_the_default_start_is_clamped(tmp_path: Path) -> None:
    start, goal = (0.1, 0.2, -0.3, 0.4, 0.5, 0.6), (1.0, -1.0, 1.5, 3.5, -1.0, 0.5)
    task = Arm(urdf=SPATIAL, ee="tool", via=VIA, start_joints=start, goal_joints=goal)
    torch.testing.assert_close(task.dmp.y0, torch.tensor(start, dtype=F64))
    torch.testing.assert_close(task.dmp.goal, torch.tensor(goal, dtype=F64))  # 3.5: continuous
    assert task.goal_residual is None and "goal_ik_residual" not in task.describe()
    kw = {"urdf": SPATIAL, "ee": "tool", "via": VIA}
    with pytest.raises(ValueError, match=r"start_joints outside the joint limits: joint_3=3 "):
        Arm(**kw, start_joints=(0, 0, 3, 0, 0, 0))
    with pytest.raises(ValueError, match=r"goal_joints must have 6 values, got 2"):
        Arm(**kw, goal_joints=(0.0, 0.0))
    with pytest.raises(ValueError, match=r"goal_joints must be finite"):
        Arm(**kw, goal_joints=(0, 0, math.nan, 0, 0, 0))
    with pytest.raises(ValueError, match=r"not both"):
        Arm(**kw, goal_joints=goal, goal_xyz=GOAL)
    path = tmp_path / "xz.urdf"
    path.write_text(XZ_ARM)
    xz = Arm(urdf=path, ee="camera_link", via=(0.5, 0.1, 0.9))
    torch.testing.assert_close(xz.dmp.y0, torch.tensor([0.25, 0.0], dtype=F64))


def test_a_joint_that_does_not_move_gets_amplitude_one() -> None:
    goal = (0.5, 0.5, 0.5, 0.0, 0.5, 0.5)
    task = Arm(urdf=SPATIAL, ee="tool", via=VIA, goal_joints=goal)
    torch.testing.assert_close(
        task.dmp.amplitude, torch.tensor(goal, dtype=F64) + (torch.arange(6) == 3).to(F64)
    )


# ------------------------------------------------------------------------- cost


def test_via_point_in_3d_and_the_limit_penalty(arm: Arm) -> None:
    T = arm.dmp.n_steps
    gen = torch.Generator().manual_seed(1)
    position = (torch.rand(3, T, 6, generator=gen, dtype=F64) * 2 - 1) * 1.5  # within limits
    acc = torch.randn(3, T, 6, generator=gen, dtype=F64)
    q = arm.cost(Trajectory(position, position, acc))
    rank = torch.arange(6, 0, -1, dtype=F64)
    expected = (0.1 * rank * acc.square()).sum(-1) / rank.sum()
    miss = (hand_fk(position[:, 29]) - torch.tensor(VIA, dtype=F64)).square().sum(-1)
    expected[:, 29] += 1e8 * miss
    torch.testing.assert_close(q, expected, rtol=1e-10, atol=1e-6)
    # joint 2 (limit 1.8) 0.1 beyond, joint 4 (continuous) anywhere: only the first costs
    outside = position.clone()
    outside[..., 1] = 1.9
    outside[..., 3] = 10.0
    extra = arm.cost(Trajectory(outside, position, acc)) - arm.cost(
        Trajectory(outside.clone().index_fill_(-1, torch.tensor([1]), 1.8), position, acc)
    )
    off = torch.arange(T) != 29  # at 300 ms joint 2 moves the end-effector too
    torch.testing.assert_close(extra[:, off], torch.full((3, T - 1), 1e8 * 0.1**2, dtype=F64))
    assert arm.limit_excess(outside)[..., 1].max().item() == pytest.approx(0.1)
    assert arm.limit_excess(outside)[..., 3].max().item() == 0.0
    # the paper's arms (Section 5.3) have no joint limits unless asked for
    planar = Arm(dof=2)
    beyond = torch.full((1, T, 2), 4.0, dtype=F64)
    assert planar.limit_weight == 0.0 and arm.limit_weight == 1e8
    off = planar.cost(Trajectory(beyond, beyond, beyond))
    on = Arm(dof=2, limit_weight=1.0).cost(Trajectory(beyond, beyond, beyond))
    torch.testing.assert_close(on - off, torch.full((1, T), 2 * (4 - math.pi) ** 2, dtype=F64))


def test_via_needs_three_values_off_the_plane(tmp_path: Path) -> None:
    with pytest.raises(
        ValueError, match=r"via \(0\.5, 0\.5\) has 2 values, but .* give \(x, y, z\)"
    ):
        Arm(urdf=SPATIAL, ee="tool")
    path = tmp_path / "xz.urdf"
    path.write_text(XZ_ARM)
    with pytest.raises(ValueError, match=r"camera_link' does not stay in a plane z = const"):
        Arm(urdf=path, ee="camera_link", via=(0.5, 0.9))
    for bad in [(1.0,), (1.0, 2.0, 3.0, 4.0)]:
        with pytest.raises(ValueError, match=r"via must have 2 or 3 values"):
            Arm(urdf=SPATIAL, ee="tool", via=bad)
    with pytest.raises(ValueError, match=r"via must be finite"):
        Arm(urdf=SPATIAL, ee="tool", via=(0.1, math.inf, 0.3))


# ------------------------------------------------------------------------ figure


def test_figure_in_three_projections(arm: Arm) -> None:
    theta = arm.initial_theta()
    rollouts = {"initial": arm.rollout(theta[None]), "now": arm.rollout(1.1 * theta[None])}
    fig = arm.figure(rollouts)
    try:
        assert len(fig.axes) == 3
        for ax, (i, j) in zip(fig.axes, ((0, 1), (0, 2), (1, 2)), strict=True):
            labels = [line.get_label() for line in ax.get_lines()]
            assert "initial" in labels and "now" in labels and "goal" in labels
            assert any(t.get_text() == "G" for t in ax.texts)
            path = next(line for line in ax.get_lines() if line.get_label() == "initial")
            x, y = path.get_data()
            assert len(x) == arm.dmp.n_steps + 1
            assert (x[0], y[0]) == pytest.approx(((0, 0, 1.5)[i], (0, 0, 1.5)[j]))
            goal = next(line for line in ax.get_lines() if line.get_label() == "goal")
            assert goal.get_xydata()[0] == pytest.approx((GOAL[i], GOAL[j]), abs=1e-6)
            n_links = len(arm.links)  # base_link, link_1..link_5, flange, tool
            assert sum(len(line.get_xdata()) == n_links for line in ax.get_lines()) >= 10
        image, panels = figure_panels(fig, dpi=50)  # TensorBoard's tags trajectories/<name>
        assert [name for name, _ in panels] == ["0_x_y", "1_x_z", "2_y_z"]
        widths = [panel.shape[1] for _, panel in panels]
        assert abs(sum(widths) - image.shape[1]) <= 3 and min(widths) > image.shape[1] / 4
    finally:
        plt.close(fig)


# ---------------------------------------------------------------------- learning


def test_pi2_cuts_the_3d_via_point_cost_10x(arm: Arm) -> None:
    """Budget: 300 updates × 15 roll-outs = 4500 roll-outs, default noise 10, 5 runs, seed 0.

    Measured (seeds 0-2, worst of 5 runs): 6.2-7.2× after 200 updates, 14.9-19.3× after 300
    (2.6e7 → about 1.5e6; after 600 updates 1000×, G passed within 2 mm).
    """
    learner, gen = pi2_for(arm, 5, 0)
    costs = learner.learn(arm, 300, gen).costs
    assert bool((costs[0] > 2e7).all())  # the start misses G by about half a metre
    assert bool((costs[-1] < costs[0] / 10).all()), costs[0] / costs[-1]


# --------------------------------------------------------------------------- CLI


def test_cli_runs_on_the_spatial_arm(tmp_path: Path, train_cli) -> None:
    out = train_cli(
        "--task", "arm", "--urdf", str(SPATIAL), "--ee", "tool", "--via", "0.4,0.2,0.9",
        "--via-time", "0.25", "--goal-xyz", "0.5,-0.3,0.6", "--updates", "2", "--no-progress",
        "--logdir", "tmp", cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    (run_dir,) = (tmp_path / "tmp").iterdir()
    summary = json.loads((run_dir / "summary.json").read_text())
    config = summary["config"]
    options = config["task_options"]
    assert (options["urdf"], options["ee"], options["via"]) == (
        str(SPATIAL),
        "tool",
        [0.4, 0.2, 0.9],
    )
    assert (options["via_time"], options["goal_xyz"]) == (0.25, [0.5, -0.3, 0.6])
    assert summary["costs"][-1] < summary["costs"][0]


@pytest.mark.parametrize(
    ("flags", "status", "message"),
    [
        (["--ee", "hand"], 1, "error: task 'arm': "),
        (["--ee", "base_link"], 1, "not a serial chain to 'base_link': no movable joint"),
        (["--ee", "tool", "--via", "1,1,1", "--goal-xyz", "3,0,0"], 1, "unreachable: no IK solve"),
        (["--ee", "tool", "--via", "1,1"], 1, "via (1.0, 1.0) has 2 values"),
        (["--via", "1,2,3,4"], 2, "argument --via: expected 2 or 3 numbers, got 4"),
        (["--goal-xyz", "0.5,nan,0.2"], 2, "argument --goal-xyz: must be finite numbers"),
    ],
)
def test_cli_bad_values_are_one_line(
    tmp_path: Path, flags: list[str], status: int, message: str, train_cli
) -> None:
    out = train_cli(
        "--task", "arm", "--urdf", str(SPATIAL), *flags, "--no-progress", "--logdir", "tmp",
        cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == status
    assert "Traceback" not in out.stderr
    (line,) = out.stderr.strip().splitlines()
    assert message in line
    assert not (tmp_path / "tmp").exists()


def test_cli_via_flags_on_other_tasks(tmp_path: Path, train_cli) -> None:
    out = train_cli("--task", "reach", "--limit-weight", "0", "--no-progress", cwd=tmp_path)
    assert out.stderr.strip() == (
        "train.py: error: --limit-weight: task 'reach' has no such option (arm takes it) "
        "(see --help)"
    )
    assert out.returncode == 2
    out = train_cli("--task", "viapoint", "--via", "0.2,0.3", "--no-progress", cwd=tmp_path)
    assert out.returncode == 2 and "argument --via: must be a number, got '0.2,0.3'" in out.stderr
