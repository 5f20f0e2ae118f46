"""Tests of torchpi2.robots (URDF checks, kinematics, IK, generators) and the make_urdf command."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import torch

from torchpi2.robots import (
    KinematicChain,
    URDFError,
    inverse_kinematics,
    load_urdf,
    planar_arm_urdf,
    planar_positions,
    position_error,
)
from torchpi2.study import make_urdf

REPO = Path(__file__).resolve().parents[1]
ARM_DOFS = (2, 10, 50)

# pytorch-kinematics parses joint origins in float32, and the link lengths 1/10 and 1/50 are not
# float32-exact, so even in float64 its FK differs from the closed form by about 1e-8 (measured
# ≈ 8e-9 here); 1e-6 leaves a wide margin while still catching any geometric mistake.
FK_TOL = 1e-6


def arm_path(dof: int) -> Path:
    return REPO / "urdf" / f"planar_arm_{dof}.urdf"


def write(tmp_path: Path, text: str, name: str = "robot.urdf") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def revolute(name: str, parent: str, child: str, xyz: str = "0 0 0", axis: str = "0 0 1") -> str:
    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}"/><axis xyz="{axis}"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
    )


ONE_JOINT = '<link name="a"/><link name="b"/>' + revolute("j", "a", "b")


def robot(body: str, attrs: str = "") -> str:
    return f'<?xml version="1.0"?>\n<robot name="r"{attrs}>{body}</robot>\n'


# A small tree: two branches from "base", with revolute, prismatic and continuous joints and
# rotated origins, to test the Jacobian and IK beyond the planar arms.
TREE = robot(
    '<link name="base"/><link name="a1"/><link name="a2"/><link name="foot_a"/>'
    '<link name="b1"/><link name="b2"/><link name="foot_b"/>'
    + revolute("ja1", "base", "a1", "0.1 0.2 0", "0 0 1")
    + revolute("ja2", "a1", "a2", "0.5 0 0", "0 1 0")
    + '<joint name="fa" type="fixed"><parent link="a2"/><child link="foot_a"/>'
    '<origin xyz="0.4 0 -0.1" rpy="0.3 0 0"/></joint>'
    '<joint name="jb1" type="prismatic"><parent link="base"/><child link="b1"/>'
    '<origin xyz="0 -0.2 0" rpy="0 0 0.5"/><axis xyz="1 0 0"/>'
    '<limit lower="-0.3" upper="0.3" effort="1" velocity="1"/></joint>'
    '<joint name="jb2" type="continuous"><parent link="b1"/><child link="b2"/>'
    '<origin xyz="0.3 0 0" rpy="0.2 0.1 0"/><axis xyz="0 0.6 0.8"/>'
    '<limit effort="1" velocity="1"/></joint>'
    '<joint name="fb" type="fixed"><parent link="b2"/><child link="foot_b"/>'
    '<origin xyz="0.25 0.05 0"/></joint>'
)


@pytest.fixture(scope="module")
def arms() -> dict[int, KinematicChain]:
    return {d: KinematicChain(arm_path(d), ["ee"]) for d in ARM_DOFS}


# ---------------------------------------------------------------- generator and checked-in files


@pytest.mark.parametrize("dof", ARM_DOFS)
def test_checked_in_arm_matches_generator(dof: int) -> None:
    assert arm_path(dof).read_text(encoding="utf-8") == planar_arm_urdf(dof), (
        f"{arm_path(dof)} is stale: run python scripts/make_urdf.py planar-arm --dof {dof}"
    )


@pytest.mark.parametrize("dof", [0, -1, 2.5, True, "3"])
def test_generator_rejects_bad_dof(dof: object) -> None:
    with pytest.raises(ValueError, match="dof"):
        planar_arm_urdf(dof)  # type: ignore[arg-type]


def test_generator_rejects_bad_length() -> None:
    with pytest.raises(ValueError, match="total_length"):
        planar_arm_urdf(3, total_length=0.0)


def test_generated_arm_structure() -> None:
    urdf = load_urdf(arm_path(10))
    joints = urdf.robot.joints
    assert [j.name for j in joints] == [f"joint_{i}" for i in range(1, 11)] + ["ee_joint"]
    assert {link.name for link in urdf.robot.links} == {"base", "ee"} | {
        f"link_{i}" for i in range(1, 11)
    }
    for i, j in enumerate(joints[:-1], start=1):
        assert j.type == "revolute"
        assert j.parent == ("base" if i == 1 else f"link_{i - 1}")
        assert j.axis.tolist() == [0.0, 0.0, 1.0]
        assert j.limit.lower == -math.pi and j.limit.upper == math.pi
        assert j.limit.effort > 0 and j.limit.velocity > 0
        assert j.origin[0, 3] == (0.0 if i == 1 else 0.1)
    assert joints[-1].type == "fixed" and joints[-1].child == "ee"
    assert all(link.visuals for link in urdf.robot.links)
    assert all(urdf.link_map[f"link_{i}"].inertial.mass > 0 for i in range(1, 11))
    raw = arm_path(10).read_text(encoding="utf-8")
    assert raw.count('<axis xyz="0.0 0.0 1.0" />') == 10


def test_make_urdf_script(tmp_path: Path) -> None:
    out = tmp_path / "sub" / "arm.urdf"
    assert make_urdf.main(["planar-arm", "--dof", "3", "--out", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == planar_arm_urdf(3)
    with pytest.raises(SystemExit):
        make_urdf.main(["planar-arm", "--dof", "0", "--out", str(out)])


# ---------------------------------------------------------------- forward kinematics


@pytest.mark.parametrize("dof", ARM_DOFS)
def test_fk_matches_closed_form(arms: dict[int, KinematicChain], dof: int) -> None:
    chain = arms[dof]
    assert chain.joint_names == tuple(f"joint_{i}" for i in range(1, dof + 1))
    assert chain.dof == dof
    torch.testing.assert_close(chain.lower, torch.full((dof,), -math.pi, dtype=torch.float64))
    torch.testing.assert_close(chain.upper, torch.full((dof,), math.pi, dtype=torch.float64))
    gen = torch.Generator().manual_seed(dof)
    q = (torch.rand(4, 16, dof, generator=gen, dtype=torch.float64) * 2 - 1) * math.pi
    p = chain.positions(q)
    assert p.shape == (4, 16, 1, 3) and p.dtype == torch.float64
    err = (p[..., 0, :2] - planar_positions(q)).abs().max().item()
    assert err < FK_TOL, f"{dof}-DOF arm: FK differs from the closed form by {err:.2e}"
    assert p[..., 0, 2].abs().max().item() < 1e-12


def test_positions_batch_shapes(arms: dict[int, KinematicChain]) -> None:
    chain = arms[2]
    q = torch.tensor([0.3, -0.7], dtype=torch.float64)
    single = chain.positions(q)
    assert single.shape == (1, 3)
    assert chain.positions(q.expand(2, 3, 5, 2)).shape == (2, 3, 5, 1, 3)
    torch.testing.assert_close(chain.positions(q.expand(2, 3, 5, 2))[1, 2, 4], single)
    assert chain.positions(torch.zeros(0, 2, dtype=torch.float64)).shape == (0, 1, 3)


def test_planar_positions_closed_form() -> None:
    q = torch.tensor([[0.0, 0.0], [math.pi / 2, 0.0], [0.0, math.pi / 2]], dtype=torch.float64)
    expected = torch.tensor([[2.0, 0.0], [0.0, 2.0], [1.0, 1.0]], dtype=torch.float64)
    torch.testing.assert_close(planar_positions(q, total_length=2.0), expected)
    with pytest.raises(ValueError):
        planar_positions(torch.zeros(3, 0))


def test_wrong_last_dim_raises(arms: dict[int, KinematicChain]) -> None:
    with pytest.raises(ValueError, match=r"\[\.\.\., 10\]"):
        arms[10].positions(torch.zeros(5, 9, dtype=torch.float64))
    with pytest.raises(ValueError):
        arms[10].positions(torch.tensor(0.0, dtype=torch.float64))
    with pytest.raises(TypeError, match="float32"):
        arms[10].positions(torch.zeros(5, 10, dtype=torch.float32))


def test_positions_are_differentiable(arms: dict[int, KinematicChain]) -> None:
    chain = arms[2]
    q = torch.tensor([[0.3, -0.7], [1.2, 0.4]], dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(chain.positions, (q,))
    # the gradient of a cost through FK equals that through the closed form
    chain10 = arms[10]
    q10 = torch.linspace(-1, 1, 30, dtype=torch.float64).reshape(3, 10).requires_grad_()
    (grad_fk,) = torch.autograd.grad(chain10.positions(q10)[..., 0, :2].square().sum(), q10)
    (grad_ref,) = torch.autograd.grad(planar_positions(q10).square().sum(), q10)
    torch.testing.assert_close(grad_fk, grad_ref, atol=1e-6, rtol=1e-6)


def test_tree_jacobian_matches_autograd(tmp_path: Path) -> None:
    chain = KinematicChain(write(tmp_path, TREE), ["foot_a", "foot_b", "a2"])
    assert set(chain.joint_names) == {"ja1", "ja2", "jb1", "jb2"}
    assert chain.lower[chain.joint_names.index("jb2")] == -math.inf  # continuous
    q = torch.tensor([[0.3, -0.2, 0.1, 2.0], [-0.5, 0.7, -0.2, -1.0]], dtype=torch.float64)
    p, jac = chain.jacobian(q)
    assert p.shape == (2, 3, 3) and jac.shape == (2, 3, 3, 4)
    torch.testing.assert_close(p, chain.positions(q))
    auto = torch.autograd.functional.jacobian(lambda x: chain.positions(x).sum(0), q)
    torch.testing.assert_close(jac, auto.permute(2, 0, 1, 3))
    # foot_a depends only on its branch's joints
    cols_b = [chain.joint_names.index(n) for n in ("jb1", "jb2")]
    assert jac[:, 0, :, cols_b].abs().max() == 0


def test_root_option(tmp_path: Path) -> None:
    path = write(tmp_path, TREE)
    sub = KinematicChain(path, ["foot_b"], root="b1")
    assert sub.joint_names == ("jb2",) and sub.root == "b1"
    # foot_b in b1's frame must equal the base-frame difference foot_b - b1 rotated into b1
    p = sub.positions(torch.zeros(1, dtype=torch.float64))
    full = KinematicChain(path, ["foot_b", "b1"])
    both = full.positions(torch.zeros(4, dtype=torch.float64))
    # b1's frame is rotated by yaw 0.5 about z: express the difference in it
    c, s = math.cos(0.5), math.sin(0.5)
    d = both[0] - both[1]
    in_b1 = torch.stack([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])
    torch.testing.assert_close(p[0], in_b1, atol=1e-7, rtol=0)
    with pytest.raises(URDFError, match="not below root"):
        KinematicChain(path, ["foot_a"], root="b1")
    with pytest.raises(URDFError, match="'nowhere'"):
        KinematicChain(path, ["foot_a"], root="nowhere")


# ---------------------------------------------------------------- inverse kinematics


@pytest.mark.parametrize("dof", [2, 10])
def test_ik_reaches_reachable_targets(arms: dict[int, KinematicChain], dof: int) -> None:
    chain = arms[dof]
    gen = torch.Generator().manual_seed(100 + dof)
    q_true = (torch.rand(32, dof, generator=gen, dtype=torch.float64) * 2 - 1) * 1.2
    targets = chain.positions(q_true)
    q0 = q_true + 0.3 * torch.randn(32, dof, generator=gen, dtype=torch.float64)
    q, err = inverse_kinematics(chain, targets, q0, tol=1e-7, return_error=True)
    assert q.shape == (32, dof)
    reached = position_error(chain, q, targets)
    torch.testing.assert_close(err, reached)
    assert reached.max().item() < 1e-5, f"IK residual {reached.max().item():.2e}"
    assert (q >= chain.lower).all() and (q <= chain.upper).all()


def test_ik_from_stretched_arm_and_broadcasting(arms: dict[int, KinematicChain]) -> None:
    chain = arms[2]
    targets = torch.tensor(
        [[[0.6, 0.3, 0.0]], [[-0.2, 0.7, 0.0]], [[0.1, -0.5, 0.0]]], dtype=torch.float64
    )
    q0 = torch.tensor([0.1, 0.1], dtype=torch.float64)  # broadcast against targets' batch
    q = inverse_kinematics(chain, targets, q0)
    assert q.shape == (3, 2)
    assert position_error(chain, q, targets).max().item() < 1e-5


def test_ik_respects_limits_on_unreachable_target(arms: dict[int, KinematicChain]) -> None:
    chain = arms[10]
    targets = torch.tensor([[[3.0, 0.5, 0.0]]], dtype=torch.float64)  # beyond reach
    q, err = inverse_kinematics(
        chain, targets, torch.zeros(1, 10, dtype=torch.float64), 30, return_error=True
    )
    assert (q >= chain.lower).all() and (q <= chain.upper).all()
    assert err.item() == pytest.approx(math.hypot(3.0, 0.5) - 1.0, abs=1e-3)


def test_ik_on_tree(tmp_path: Path) -> None:
    chain = KinematicChain(write(tmp_path, TREE), ["foot_a", "foot_b"])
    q_true = torch.tensor([[0.4, -0.3, 0.2, 1.0], [-0.6, 0.5, -0.1, -2.0]], dtype=torch.float64)
    targets = chain.positions(q_true)
    q = inverse_kinematics(chain, targets, torch.zeros(2, 4, dtype=torch.float64))
    assert position_error(chain, q, targets).max().item() < 1e-5


def test_ik_rejects_bad_shapes(arms: dict[int, KinematicChain]) -> None:
    with pytest.raises(ValueError, match="targets"):
        inverse_kinematics(
            arms[2], torch.zeros(4, 3, dtype=torch.float64), torch.zeros(4, 2, dtype=torch.float64)
        )
    with pytest.raises(ValueError):
        inverse_kinematics(
            arms[2],
            torch.zeros(4, 1, 3, dtype=torch.float64),
            torch.zeros(4, 3, dtype=torch.float64),
        )


# ---------------------------------------------------------------- URDF errors


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nope.urdf"
    with pytest.raises(URDFError, match=r"nope\.urdf: file not found"):
        load_urdf(path)
    with pytest.raises(URDFError, match="file not found"):
        KinematicChain(path, ["ee"])


def test_not_xml(tmp_path: Path) -> None:
    path = write(tmp_path, "this is <not xml", "bad.urdf")
    with pytest.raises(URDFError, match=r"bad\.urdf: not a well-formed XML"):
        load_urdf(path)


def test_wrong_root_element(tmp_path: Path) -> None:
    path = write(tmp_path, "<mujoco/>")
    with pytest.raises(URDFError, match="<mujoco>, expected <robot>"):
        load_urdf(path)


def test_namespaced_robot(tmp_path: Path) -> None:
    path = write(tmp_path, robot(ONE_JOINT, ' xmlns="http://www.ros.org"'), "ns.urdf")
    with pytest.raises(URDFError, match=r"ns\.urdf: .*namespace.*zero joints"):
        load_urdf(path)


def test_no_joints(tmp_path: Path) -> None:
    path = write(tmp_path, robot('<link name="a"/>'))
    with pytest.raises(URDFError, match=r"robot\.urdf: the URDF has no <joint>"):
        load_urdf(path)


def test_unsupported_joint_type(tmp_path: Path) -> None:
    body = (
        '<link name="a"/><link name="b"/>'
        '<joint name="free" type="floating"><parent link="a"/><child link="b"/></joint>'
    )
    with pytest.raises(
        URDFError, match=r"robot\.urdf: unsupported joint type.*'free' \(floating\)"
    ):
        load_urdf(write(tmp_path, robot(body)))


def test_missing_axis(tmp_path: Path) -> None:
    body = ONE_JOINT.replace('<axis xyz="0 0 1"/>', "")
    with pytest.raises(URDFError, match="'j' have no <axis>"):
        load_urdf(write(tmp_path, robot(body)))


def test_incomplete_limit(tmp_path: Path) -> None:
    body = ONE_JOINT.replace(' effort="1"', "")
    with pytest.raises(URDFError, match=r"robot\.urdf: the <limit> of 'j' misses effort"):
        load_urdf(write(tmp_path, robot(body)))
    body = ONE_JOINT.replace('<limit lower="-1" upper="1" effort="1" velocity="1"/>', "")
    with pytest.raises(URDFError, match="'j' \\(revolute\\) has no <limit>"):
        load_urdf(write(tmp_path, robot(body)))


def test_validate_failure(tmp_path: Path) -> None:
    # an empty robot name passes the checks above; yourdfpy's validate() reports it
    text = robot(ONE_JOINT).replace('name="r"', 'name=""')
    with pytest.raises(URDFError, match=r"robot\.urdf: yourdfpy validate\(\) failed: .*'name'"):
        load_urdf(write(tmp_path, text))


def test_unnamed_link(tmp_path: Path) -> None:
    body = ONE_JOINT.replace('<link name="a"/>', "<link/>")
    with pytest.raises(URDFError, match="without a name attribute: <link> #1"):
        load_urdf(write(tmp_path, robot(body)))


def test_broken_link_reference(tmp_path: Path) -> None:
    body = '<link name="a"/>' + revolute("j", "a", "ghost")
    with pytest.raises(URDFError, match="ghost"):
        load_urdf(write(tmp_path, robot(body)))


def test_missing_frame() -> None:
    with pytest.raises(URDFError, match=r"planar_arm_2\.urdf: requested frame\(s\) 'hand'"):
        KinematicChain(arm_path(2), ["ee", "hand"])
    with pytest.raises(ValueError, match="at least one frame"):
        KinematicChain(arm_path(2), [])
