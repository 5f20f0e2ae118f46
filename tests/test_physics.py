"""The quadruped URDF and its MuJoCo roll-outs."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
import pytorch_kinematics as pk
import torch
import yourdfpy
from stand import stand_controls, stand_foot_positions

from torchpi2.robots import physics, quadruped

URDF = quadruped.URDF_PATH


@pytest.fixture(scope="module")
def sim():
    with physics.QuadrupedSim(physics.build_model(), settle_time=0.5) as s:
        yield s


def test_checked_in_urdf_is_generated():
    assert URDF.read_text(encoding="utf-8") == quadruped.quadruped_urdf()


def test_urdf_validates_in_yourdfpy():
    robot = yourdfpy.URDF.load(str(URDF), build_scene_graph=True, load_meshes=False)
    assert robot.validate(), robot.errors
    assert tuple(robot.actuated_joint_names) == quadruped.JOINT_NAMES
    for name in quadruped.JOINT_NAMES:
        joint = robot.joint_map[name]
        assert joint.axis is not None
        assert joint.limit.effort > 0 and joint.limit.velocity > 0
    for link in (*quadruped.FOOT_LINKS, quadruped.NOSE_LINK):
        assert link in robot.link_map
    mass = sum(link.inertial.mass for link in robot.link_map.values() if link.inertial is not None)
    assert mass == pytest.approx(quadruped.TOTAL_MASS)
    assert 2.5 <= mass <= 3.0


def test_stand_pose_fk_puts_feet_below_hips():
    chain = pk.build_chain_from_urdf(URDF.read_bytes()).to(dtype=torch.float64)
    assert chain.get_joint_parameter_names() == list(quadruped.JOINT_NAMES)
    th = torch.tensor([quadruped.STAND_POSE], dtype=torch.float64)
    frames = chain.forward_kinematics(th)
    feet = torch.stack([frames[f].get_matrix()[0, :3, 3] for f in quadruped.FOOT_LINKS])
    expected = torch.tensor(stand_foot_positions(), dtype=torch.float64)
    torch.testing.assert_close(feet, expected, atol=1e-6, rtol=0)
    # Symmetric: left/right mirror in y, front/hind mirror in x, all at one height.
    torch.testing.assert_close(feet[0, 1], -feet[1, 1])
    torch.testing.assert_close(feet[0, 0], -feet[2, 0])
    assert torch.allclose(
        feet[:, 2], torch.full((4,), -quadruped.STAND_FOOT_DEPTH, dtype=torch.float64), atol=1e-6
    )
    nose = frames[quadruped.NOSE_LINK].get_matrix()[0, :3, 3]
    torch.testing.assert_close(
        nose, torch.tensor([quadruped.NOSE_X, 0.0, 0.0], dtype=torch.float64)
    )


def test_model_compiles_with_actuators_and_terrain():
    model = physics.build_model(gap=0.2, kp=15.0, kv=0.2, torque_limit=2.0)
    assert model.nu == 12 and model.nq == 7 + 12
    assert [model.actuator(i).name for i in range(model.nu)] == list(quadruped.JOINT_NAMES)
    np.testing.assert_allclose(model.actuator_gainprm[:, 0], 15.0)
    np.testing.assert_allclose(model.actuator_biasprm[:, 1:3], [[-15.0, -0.2]] * 12)
    np.testing.assert_allclose(model.actuator_forcerange, [[-2.0, 2.0]] * 12)
    assert model.body_mass.sum() == pytest.approx(quadruped.TOTAL_MASS)
    landing = model.geom("landing_platform")
    assert landing.pos[0] - landing.size[0] == pytest.approx(0.2)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    x_front = -physics.DEFAULT_SETBACK
    np.testing.assert_allclose(
        data.site("nose").xpos[0], x_front - quadruped.HIP_X + quadruped.NOSE_X
    )
    for foot in quadruped.FOOT_LINKS:
        x, _, z = data.geom(foot).xpos
        assert z == pytest.approx(quadruped.FOOT_RADIUS, abs=1e-9)
        assert x == pytest.approx(
            x_front if foot.startswith("front") else x_front - 2 * quadruped.HIP_X
        )


def test_stand_rollout_keeps_standing(sim):
    z0 = sim.initial_state[1 + 2]
    out = sim.rollout(stand_controls(T=50, batch=2), control_dt=0.01)
    z = out["torso_pos"][..., 2]
    assert (z - z0).abs().max() < 0.01
    assert (z - quadruped.STAND_HEIGHT).abs().max() < 0.03
    assert out["torso_rpy"].abs().max() < 0.05
    torch.testing.assert_close(out["joint_pos"], stand_controls(50, 2), atol=0.05, rtol=0)
    # Front feet rest a few cm behind the gap edge at x = 0: nose just behind it.
    assert -0.1 < out["nose_pos"][0, -1, 0] < 0.0


def test_outputs_shapes_and_determinism(sim):
    gen = torch.Generator().manual_seed(0)
    B, T = 3, 20
    q = stand_controls(T, B) + 0.2 * torch.randn(B, T, 12, generator=gen, dtype=torch.float64)
    a = sim.rollout(q, control_dt=0.01)
    c = sim.rollout(q, control_dt=0.01)
    shapes = {
        "time": (T,),
        "torso_pos": (B, T, 3),
        "torso_quat": (B, T, 4),
        "torso_rpy": (B, T, 3),
        "torso_vel": (B, T, 3),
        "nose_pos": (B, T, 3),
        "joint_pos": (B, T, 12),
        "joint_vel": (B, T, 12),
        "joint_torque": (B, T, 12),
        "qpos": (B, T, sim.model.nq),
    }
    assert {k: tuple(v.shape) for k, v in a.items()} == shapes
    assert all(v.dtype == torch.float64 for v in a.values())
    assert all(torch.equal(a[k], c[k]) for k in a)
    single = sim.rollout(q[1:2], control_dt=0.01)  # batch composition does not matter
    assert all(torch.equal(single[k][0], a[k][1]) for k in shapes if k != "time")
    torch.testing.assert_close(a["time"][-1], torch.tensor(T * 0.01, dtype=torch.float64))
    assert a["joint_torque"].abs().max() <= 3.0


def test_nose_matches_mujoco_site(sim):
    q = stand_controls(10, 1)
    q[:, :, 1::3] += 0.3
    out = sim.rollout(q, control_dt=0.01)
    data = mujoco.MjData(sim.model)
    data.qpos[:] = out["qpos"][0, -1].numpy()
    mujoco.mj_kinematics(sim.model, data)
    np.testing.assert_allclose(out["nose_pos"][0, -1].numpy(), data.site("nose").xpos, atol=1e-12)
    quat = out["torso_quat"][0, -1]
    rpy = out["torso_rpy"][0, -1]
    assert math.isclose(float(rpy[1]), float(2 * torch.asin(quat[2])), abs_tol=1e-3)


@pytest.mark.parametrize("shape", [(10, 12), (1, 10, 11), (0, 10, 12), (1, 0, 12), (1, 10, 12, 1)])
def test_bad_input_shape_raises(sim, shape):
    with pytest.raises(ValueError, match=r"\[B, T, 12\]"):
        sim.rollout(torch.zeros(shape), control_dt=0.01)


def test_bad_control_dt_and_values_raise(sim):
    q = stand_controls(5, 1)
    with pytest.raises(ValueError, match="multiple"):
        sim.rollout(q, control_dt=0.003)
    q[0, 2, 3] = float("nan")
    with pytest.raises(ValueError, match="NaN"):
        sim.rollout(q, control_dt=0.01)
    with pytest.raises(TypeError):
        sim.rollout(np.zeros((1, 5, 12)), control_dt=0.01)


def test_robot_collides_only_with_terrain_and_falls_into_the_gap():
    model = physics.build_model(gap=0.6, front_foot_setback=-0.4)  # all feet above the gap
    robot = model.geom_bodyid > 0
    assert (model.geom_contype[robot] == 1).all() and (model.geom_conaffinity[robot] == 0).all()
    assert (model.geom_contype[~robot] == 0).all() and (model.geom_conaffinity[~robot] == 1).all()
    with physics.QuadrupedSim(model, settle_time=0.0, nthread=1) as s:
        out = s.rollout(stand_controls(T=50), control_dt=0.01)
    assert out["torso_pos"][0, -1, 2] < -0.1


def test_initial_state_is_at_rest_in_the_stand_pose(sim):
    torch.testing.assert_close(
        torch.from_numpy(sim.initial_state[sim._qpos0 + sim._joint_qpos]),
        torch.tensor(quadruped.STAND_POSE, dtype=torch.float64),
        atol=0.02,
        rtol=0,
    )
    out = sim.rollout(stand_controls(T=1), control_dt=0.01)
    assert (out["nose_pos"][0, 0] - sim.initial_nose_pos).abs().max() < 1e-3


def test_bad_model_options_raise():
    with pytest.raises(ValueError, match="kp"):
        physics.build_model(kp=0.0)
    with pytest.raises(ValueError, match="gap"):
        physics.build_model(gap=-0.1)


def test_render_frames_headless(tmp_path):
    pytest.importorskip("mujoco.egl")
    script = (
        "import os; os.environ['MUJOCO_GL'] = 'egl'\n"
        "from torchpi2.robots import physics, render\n"
        "m = physics.build_model()\n"
        "f = render.render_frames(m, [m.key('stand').qpos] * 2, height=48, width=64)\n"
        "assert f.shape == (2, 48, 64, 3) and f.std() > 5, f.std()\n"
    )
    root = Path(__file__).resolve().parents[1]
    subprocess.run([sys.executable, "-c", script], check=True, cwd=root)
