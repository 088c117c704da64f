"""The specular lobe in the plane of incidence: S as the view direction sweeps the plane.

Frame: n = +z, the plane of incidence is xz. The light is at theta_l on the -x side,
l = (-sin theta_l, 0, cos theta_l); the view is v = (sin theta_v, 0, cos theta_v) with
theta_v signed, so the mirror direction of l is at theta_v = +theta_l and negative
angles lie on the light's side (theta_v = -theta_l is retro-reflection).
"""
from __future__ import annotations

import math

import numpy as np

from .factor import material_params, s_many

__all__ = ["lobe", "lobe_curves", "theta_v_signed_grid", "DEFAULT_THETA_L"]

DEFAULT_THETA_L = 45.0  # degrees: the light when no probe says otherwise


def theta_v_signed_grid(step: float = 0.5) -> np.ndarray:
    """-90, -90 + step, ..., 90 degrees."""
    n = int(round(180.0 / step))
    return np.linspace(-90.0, 90.0, n + 1)


def lobe(material, theta_l_deg: float, theta_v_deg) -> np.ndarray:
    """S at each signed view angle (degrees) for the light at theta_l_deg."""
    tl = math.radians(theta_l_deg)
    tv = np.radians(np.asarray(theta_v_deg, dtype=np.float64))
    v = np.stack([np.sin(tv), np.zeros_like(tv), np.cos(tv)], axis=1)
    l = np.tile([-math.sin(tl), 0.0, math.cos(tl)], (tv.size, 1))
    return s_many(material_params(material), l, v, material)


def lobe_curves(materials: dict, theta_l_deg: float, theta_v_deg) -> dict[str, list[float]]:
    """{label: S at each angle} for labelled resolved materials."""
    return {label: lobe(m, theta_l_deg, theta_v_deg).tolist() for label, m in materials.items()}
