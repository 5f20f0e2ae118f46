"""Headless images of MuJoCo models (``MUJOCO_GL=egl`` must be set before mujoco is imported)."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
import torch

__all__ = ["render_frames"]


def render_frames(
    model: mujoco.MjModel,
    qpos: torch.Tensor | np.ndarray,
    *,
    height: int = 240,
    width: int = 320,
    lookat: Sequence[float] = (0.05, 0.0, 0.0),
    distance: float = 0.9,
    azimuth: float = 90.0,
    elevation: float = -15.0,
) -> np.ndarray:
    """Render configurations ``qpos [N, nq]`` to RGB images ``[N, height, width, 3]`` uint8.

    Needs an OpenGL context; headless, set ``MUJOCO_GL=egl`` before importing mujoco. The default
    camera looks at the gap from the robot's right side (``azimuth`` and ``elevation`` in degrees,
    ``distance`` in m).
    """
    qpos = np.asarray(qpos, dtype=np.float64)
    if qpos.ndim != 2 or qpos.shape[1] != model.nq:
        raise ValueError(f"qpos must have shape [N, {model.nq}], got {qpos.shape}")
    data = mujoco.MjData(model)
    camera = mujoco.MjvCamera()
    camera.lookat[:] = lookat
    camera.distance, camera.azimuth, camera.elevation = distance, azimuth, elevation
    frames = np.empty((len(qpos), height, width, 3), dtype=np.uint8)
    with mujoco.Renderer(model, height, width) as renderer:
        for i, q in enumerate(qpos):
            data.qpos[:] = q
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera)
            frames[i] = renderer.render()
    return frames
