"""Analytic test geometry (canonical frame: +Y up, meters) as (positions, indices) arrays."""

from __future__ import annotations

import math

import numpy as np


def quad(
    x0: float, x1: float, z0: float, z1: float, y: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """A horizontal rectangle at height y, two triangles facing +Y."""
    p = np.array([[x0, y, z0], [x1, y, z0], [x1, y, z1], [x0, y, z1]], np.float32)
    t = np.array([[0, 2, 1], [0, 3, 2]], np.uint32)
    return p, t


def ramp(
    x0: float, x1: float, z0: float, z1: float, angle_deg: float
) -> tuple[np.ndarray, np.ndarray]:
    """A slope rising along +X from height 0 at x0: y = (x - x0) * tan(angle)."""
    rise = (x1 - x0) * math.tan(math.radians(angle_deg))
    p = np.array([[x0, 0, z0], [x1, rise, z0], [x1, rise, z1], [x0, 0, z1]], np.float32)
    t = np.array([[0, 2, 1], [0, 3, 2]], np.uint32)
    return p, t


def height_grid(n: int, size_m: float, height) -> tuple[np.ndarray, np.ndarray]:
    """An n x n quad grid over [0, size_m]^2 in x and z, vertex heights height(x, z)."""
    s = np.linspace(0.0, size_m, n + 1, dtype=np.float64)
    x, z = np.meshgrid(s, s, indexing="ij")
    p = np.stack([x, height(x, z), z], axis=-1).reshape(-1, 3).astype(np.float32)
    i = np.arange(n)[:, None]
    j = np.arange(n)[None, :]
    v00 = (i * (n + 1) + j).ravel()
    v10 = v00 + (n + 1)
    v01 = v00 + 1
    v11 = v10 + 1
    t = np.concatenate([np.stack([v00, v01, v11], 1), np.stack([v00, v11, v10], 1)]).astype(
        np.uint32
    )
    return p, t
