"""Shared fixtures: small standard fibers and models."""

from __future__ import annotations

import numpy as np
import pytest

from fibersim.params import FiberParams, FlowParams, ModelParams, WallParams


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


def model_params(beads=15, kb=20.0, flow="shear", wall=False, hydro=True, shift=0.0,
                 height=25.0, **fiber) -> ModelParams:
    return ModelParams(fiber=FiberParams(beads=beads, bending_stiffness=kb, **fiber),
                       flow=FlowParams(kind=flow, channel_height=height),
                       wall=WallParams(enabled=wall, hydrodynamics=hydro, shift=shift))


def random_state(fiber: FiberParams, rng: np.random.Generator, spread: float = 0.3,
                 r_cm=(0.0, 0.0, 0.0)) -> np.ndarray:
    """A random, bent and twisted (but not folded) chain."""
    from fibersim.model.geometry import frame_with_axis, quat_from_axis_angle, quat_multiply

    q = [frame_with_axis(rng.standard_normal(3))]
    for _ in range(fiber.beads - 1):
        axis = rng.standard_normal(3)
        q.append(quat_multiply(quat_from_axis_angle(axis, spread * rng.random()), q[-1]))
    return np.concatenate([np.asarray(r_cm, float), np.concatenate(q)])
