"""Dugoff tyre model (dissertation eq. 4.21-4.24, after Dugoff, Fancher and Segel 1970 [28]).

Longitudinal and lateral force of one tyre from its longitudinal slip ``S``, slip angle
``alpha``, normal load ``F_z`` and the road friction ``mu``::

    F_x = C_s S / (1 - S) f(zeta),       F_y = C_alpha tan(alpha) / (1 - S) f(zeta)   (4.21-4.22)
    f(zeta) = (2 - zeta) zeta  for zeta < 1,   1 otherwise                            (4.23)
    zeta = mu F_z (1 - S) (1 - kappa_r u_wx sqrt(S^2 + tan^2 alpha))
           / (2 sqrt((C_s S)^2 + (C_alpha tan alpha)^2))                              (4.24)

Assumptions and validity: steady-state tyre (no relaxation length), no self-aligning moment, no
camber; ``0 <= S < 1``; ``|alpha| < pi/2``; the force vector is limited to ``mu F_z`` times the
speed reduction factor ``1 - kappa_r u_wx sqrt(S^2 + tan^2 alpha)`` (clipped at zero), so the
friction limit of the force is reached smoothly as the slip grows.  A tyre that has lifted off
(``F_z <= 0``) transmits nothing.  The force's sign follows the slip: ``F_y`` has the sign of
``alpha``, with ``alpha`` the angle from the wheel's velocity to its heading (positive where
the wheel points to the left of where it travels, so the force pushes it to the left).
"""

import math

import numpy as np
from numba import njit


def dugoff_forces(slip, alpha, normal_load, friction, longitudinal_stiffness,
                  cornering_stiffness, wheel_speed, adhesion_reduction):
    """Tyre forces ``(F_x, F_y)`` in N of eq. 4.21-4.24 (numpy, any broadcastable shapes).

    Parameters
    ----------
    slip : array_like
        Longitudinal slip ``S`` in [0, 1).
    alpha : array_like
        Slip angle in rad, ``|alpha| < pi/2``.
    normal_load : array_like
        ``F_z`` in N (<= 0: lifted off, no force).
    friction : float or array_like
        ``mu`` (0.9 dry, 0.5 wet in the dissertation, after [48]).
    longitudinal_stiffness, cornering_stiffness : float or array_like
        ``C_s`` in N and ``C_alpha`` in N/rad.
    wheel_speed : array_like
        ``u_wx`` in m/s, the wheel centre's speed in the wheel plane.
    adhesion_reduction : float
        ``kappa_r`` in s/m.
    """
    slip = np.asarray(slip, dtype=float)
    alpha = np.asarray(alpha, dtype=float)
    if np.any((slip < 0.0) | (slip >= 1.0)):
        raise ValueError(f"slip must be in [0, 1), got {slip!r}")
    if np.any(np.abs(alpha) >= 0.5 * np.pi):
        raise ValueError(f"slip angle must be inside (-pi/2, pi/2), got {alpha!r}")
    tan_a = np.tan(alpha)
    c_s = np.asarray(longitudinal_stiffness, dtype=float)
    c_a = np.asarray(cornering_stiffness, dtype=float)
    fz = np.maximum(np.asarray(normal_load, dtype=float), 0.0)
    demand = np.sqrt((c_s * slip) ** 2 + (c_a * tan_a) ** 2)
    reduction = np.maximum(
        1.0 - adhesion_reduction * np.asarray(wheel_speed) * np.sqrt(slip ** 2 + tan_a ** 2), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        zeta = np.where(demand > 0.0,
                        friction * fz * (1.0 - slip) * reduction / (2.0 * demand), np.inf)
    f = np.where(zeta < 1.0, (2.0 - zeta) * zeta, 1.0)
    return c_s * slip / (1.0 - slip) * f, c_a * tan_a / (1.0 - slip) * f


@njit(cache=True)
def dugoff_lateral(alpha, normal_load, friction, cornering_stiffness, wheel_speed,
                   adhesion_reduction):
    """Lateral force of a free-rolling tyre (``S = 0`` in eq. 4.22-4.24), numba scalar form."""
    return dugoff_lateral_tan(math.tan(alpha), normal_load, friction, cornering_stiffness,
                              wheel_speed, adhesion_reduction)


@njit(cache=True)
def dugoff_lateral_tan(tan_a, normal_load, friction, cornering_stiffness, wheel_speed,
                       adhesion_reduction):
    """``dugoff_lateral`` from ``tan(alpha)`` (a kernel that has it without the angle)."""
    if normal_load <= 0.0:
        return 0.0
    demand = cornering_stiffness * abs(tan_a)
    if demand == 0.0:
        return 0.0
    reduction = 1.0 - adhesion_reduction * wheel_speed * abs(tan_a)
    if reduction < 0.0:
        reduction = 0.0
    zeta = friction * normal_load * reduction / (2.0 * demand)
    f = (2.0 - zeta) * zeta if zeta < 1.0 else 1.0
    return cornering_stiffness * tan_a * f
