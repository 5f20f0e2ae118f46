"""The backprop learner: exact gradients, differentiable kinematics, learning, checkpoints, errors.

About 10-25 s. The learner's determinism and state_dict round trip on the via-point task, and its
100× cut of the via-point cost within 100 updates, are also in test_learners.py (parametrised
over every learner).
"""

from __future__ import annotations

import pytest
import torch

from torchpi2.jobs import TrainConfig, TrainingError, build, fill_defaults
from torchpi2.learners import Backprop, UpdateError
from torchpi2.robots import KinematicChain, planar_positions
from torchpi2.tasks import TASKS, Arm, Reach, ViaPoint
from torchpi2.tasks.arm import arm_urdf_path

F64 = torch.float64


def backprop_for(task, runs: int = 3, seed: int = 0, **kwargs) -> tuple[Backprop, torch.Generator]:
    """Backprop from θ + N(0, 0.1²) per run, as train.py starts it."""
    gen = torch.Generator().manual_seed(seed)
    theta = task.initial_theta()
    theta = theta + 0.1 * torch.randn(runs, *theta.shape, generator=gen, dtype=theta.dtype)
    return Backprop(task.dmp, theta, control_weight=task.control_weight, **kwargs), gen


@pytest.mark.parametrize(
    "make",
    [Reach, ViaPoint, lambda: Arm(2), lambda: Arm(10)],
    ids=["reach", "viapoint", "arm2", "arm10"],
)
def test_gradient_equals_central_finite_differences(make) -> None:
    # float64; directional derivatives along 4 random directions per run, step 1e-3 θ units
    # (θ is in the hundreds). Measured relative errors at most 3e-9 (seed 0, every task).
    task = make()
    learner, gen = backprop_for(task, runs=2)
    learner.theta = learner.theta + 20.0 * torch.randn(
        learner.theta.shape, generator=gen, dtype=F64
    )  # away from the fitted start, so that every cost term is active
    _, grad = learner.gradient(task)
    h = 1e-3
    for _ in range(4):
        v = torch.randn(learner.theta.shape, generator=gen, dtype=F64)
        plus = learner.noiseless_cost(task, learner.theta + h * v)
        minus = learner.noiseless_cost(task, learner.theta - h * v)
        fd = (plus - minus) / (2 * h)
        exact = (grad * v).flatten(1).sum(1)
        torch.testing.assert_close(exact, fd, rtol=1e-6, atol=1e-6 * float(grad.norm()))


@pytest.mark.parametrize("dtype", [F64, torch.float32])
@pytest.mark.parametrize("dof", [2, 10])
def test_fk_gradients_flow_through_the_urdf_chain(dof: int, dtype: torch.dtype) -> None:
    # d(‖x_ee‖²)/dq through pytorch-kinematics equals the closed form's (float64 reference).
    # pytorch-kinematics parses the 1/d link lengths in float32: hence 1e-6 in float64.
    chain = KinematicChain(arm_urdf_path(dof), ["ee"], dtype=dtype)
    q = torch.linspace(-1.0, 1.0, 3 * dof, dtype=dtype).reshape(3, dof).requires_grad_()
    (grad,) = torch.autograd.grad(chain.positions(q)[..., 0, :2].square().sum(), q)
    q_ref = q.detach().double().requires_grad_()
    (ref,) = torch.autograd.grad(planar_positions(q_ref).square().sum(), q_ref)
    tol = 1e-6 if dtype == F64 else 1e-4
    assert grad.dtype == dtype
    torch.testing.assert_close(grad.double(), ref, rtol=tol, atol=tol)


@pytest.mark.parametrize("dtype", [F64, torch.float32])
def test_arm_cost_gradient_reaches_every_joint_in_both_dtypes(dtype: torch.dtype) -> None:
    # J → FK at 300 ms → DMP roll-out → θ: every joint's θ gets a gradient, float32 agrees.
    ref, _ = backprop_for(Arm(10), runs=1)
    task = Arm(10, dtype=dtype)
    learner = Backprop(task.dmp, ref.theta.to(dtype), control_weight=task.control_weight)
    _, grad = learner.gradient(task)
    _, grad64 = ref.gradient(Arm(10))
    assert grad.dtype == dtype and bool((grad.abs().sum(-1) > 0).all())
    torch.testing.assert_close(grad.double(), grad64, rtol=1e-3, atol=1e-3 * float(grad64.norm()))


def test_learns_the_viapoint_to_a_threshold() -> None:
    # Measured: 1.85e7 → 0.18-0.28 (3 runs, seed 0) within 100 updates with the default α = 10.
    task = ViaPoint()
    learner, gen = backprop_for(task)
    costs = learner.learn(task, 100, gen).costs
    assert bool((costs[-1] < 10.0).all()), costs[-1]
    y = task.rollout(learner.theta[:, None, None]).position[:, 0, task.via_index, 0]
    assert bool(((y - task.via).abs() < 1e-3).all())


def test_learns_the_10_dof_arm_below_pi2s_final_cost() -> None:
    # PI² reaches 2515 ± 152 after 1000 updates (README); backprop with the tuned α = 30 gets
    # below 2400 within 300 updates (measured 2.09e3 for every run, seed 0).
    job = build(TrainConfig(task="arm", learner="backprop", runs=3, task_options={"dof": 10}))
    assert job.learner.learning_rate == 30.0 and job.config.rollouts is None
    costs = job.learn(300).costs
    assert bool((costs[-1] < 2400).all()), costs[-1]
    assert job.learner.total_rollouts == 300


def test_runs_in_a_batch_are_independent_searches() -> None:
    # Changing run 1's cost changes run 1's update and nothing else, bit for bit.
    task = ViaPoint()
    a, gen = backprop_for(task)
    b, _ = backprop_for(task)
    scale = torch.tensor([1.0, 3.0, 1.0], dtype=F64)[:, None, None]

    def changed(params: torch.Tensor) -> torch.Tensor:
        return task(params) * scale

    a.update(task, gen)
    b.update(changed, gen)
    assert torch.equal(a.theta[[0, 2]], b.theta[[0, 2]])
    assert not torch.equal(a.theta[1], b.theta[1])


def test_resume_is_bit_identical_including_adam_state(tmp_path) -> None:
    from torchpi2.training import train

    common = {"task": "reach", "learner": "backprop", "runs": 2, "progress": False}
    full = train(TrainConfig(**common, updates=20, logdir=str(tmp_path / "a")))
    ck = str(tmp_path / "ck.pt")
    train(TrainConfig(**common, updates=8, logdir=str(tmp_path / "b"), save=ck))
    resumed = train(TrainConfig(updates=20, resume=ck, logdir=str(tmp_path), progress=False))
    assert resumed["costs_per_run"] == full["costs_per_run"]
    assert resumed["total_rollouts"] == full["total_rollouts"] == list(range(21))
    state = torch.load(ck, weights_only=False)["learner"]
    assert state["adam_moments"].shape == (2, 2, 1, 10) and state["updates"] == 20


def test_no_exploration_options_and_no_nondifferentiable_task() -> None:
    task = ViaPoint()
    with pytest.raises(TypeError, match="unexpected keyword argument 'noise_std'"):
        Backprop(task.dmp, task.initial_theta(), noise_std=5.0)
    with pytest.raises(
        TrainingError, match="learner 'backprop' does not take --rollouts, --noise-std"
    ):
        fill_defaults(TrainConfig(learner="backprop", rollouts=15, noise_std=3.0))
    assert TASKS["dog"].differentiable is False
    assert all(TASKS[name].differentiable for name in ("reach", "viapoint", "arm"))
    learner = Backprop(task.dmp, task.initial_theta())

    def detached(params: torch.Tensor) -> torch.Tensor:
        return task(params.detach())

    with pytest.raises(UpdateError, match="does not depend differentiably on theta"):
        learner.update(detached, torch.Generator())
    assert learner.updates == 0


def test_cli_backprop_on_the_dog_is_one_clear_line(tmp_path, train_cli) -> None:
    out = train_cli("--task", "dog", "--learner", "backprop", "--logdir", str(tmp_path))
    assert out.returncode == 1
    assert out.stderr.strip().splitlines() == [
        "error: learner 'backprop' needs a differentiable task; task 'dog' is not "
        "(its cost is not a torch function of θ)"
    ]
    out = train_cli(
        "--learner", "backprop", "--updates", "3", "--no-progress", "--logdir", str(tmp_path)
    )
    assert out.returncode == 0, out.stderr
    assert "backprop on viapoint: cost" in out.stdout and "(3 roll-outs per run" in out.stdout
