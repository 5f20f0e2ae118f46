"""The quadruped's stand pose by hand, for the physics and dog tests (importable with ``tests``
on the path, as pytest puts it)."""

import torch

from torchpi2.robots import quadruped


def stand_foot_positions() -> list[tuple[float, float, float]]:
    """Foot-sphere centres in the torso frame in the stand pose [m], in ``LEG_NAMES`` order."""
    out = []
    for leg in quadruped.LEG_NAMES:
        sx, sy = quadruped.leg_signs(leg)
        y = sy * (quadruped.HIP_Y + quadruped.HIP_LINK_Y)
        out.append((sx * quadruped.HIP_X, y, -quadruped.STAND_FOOT_DEPTH))
    return out


def stand_controls(T: int, batch: int = 1) -> torch.Tensor:
    """The stand pose repeated: ``[batch, T, 12]`` float64 [rad]."""
    return torch.tensor(quadruped.STAND_POSE, dtype=torch.float64).expand(batch, T, -1).clone()
