"""Reduced multibody rail vehicle in the lateral-vertical-roll plane (dissertation section 4.2).

The dissertation models its double-deck cab car [202] in ADAMS/Rail (nonlinear suspension,
bump stops, FASTSIM wheel-rail contact).  This is a reduced model of the kind crosswind
assessments use for the same purpose (EN 14067-6 is reported to give a multi-mass vehicle
model; its text was not available to this project, so nothing here is taken from it): one car
body and
one running-gear body (both bogie frames lumped), each with lateral ``y``, vertical ``z`` and
roll ``phi`` in the track plane (see :mod:`cw_ros.vehicles.track` for the axes: ``y`` towards
the outer rail, ``z`` up, ``phi`` positive when the top moves to ``+y``), on wheelsets that
follow the track (no wheelset degrees of freedom).  12 states.

Elements (linear unless stated):

- primary suspension between bogie frame and wheelsets: vertical springs and dampers at
  ``+-b_p``, lateral springs and dampers at axle height ``r_0`` (per axlebox in the file; 8
  axleboxes, 4 per side);
- secondary suspension between body and bogie frames at height ``h_s``: vertical air springs
  and dampers at ``+-b_s``, lateral shear stiffness and one lateral damper per bogie, an
  anti-roll bar per bogie (roll stiffness between body and bogie);
- bump stops (nonlinear, piecewise linear): lateral, body to bogie, after a free play; vertical,
  an air spring compressed beyond its clearance meets its emergency spring;
- gravity and the quasi-static track-plane accelerations ``a_y``, ``a_z`` of eq. 4.40-4.41
  act on every mass; the suspension preloads are those of the vehicle at rest on straight,
  level track, so the state is the displacement from that rest position.

Every internal force acts at one point on both of the bodies it joins (the point on the upper
body), so the forces cancel exactly in the moment balance of the whole vehicle about the rail
plane; with the preloads this gives the destabilising "gravity stiffness" of a body that rolls
or shifts on its springs.  Wheel loads follow from the equilibrium of the (massive, track-
following) wheelsets: ``Q_out + Q_in = sum F_pz + m_w a_z`` and
``(Q_out - Q_in) l_t = sum F_pz e + F_wy (r_0 + z_b) + m_w a_y r_0`` with ``e`` the lateral
position of each primary spring's force, ``F_wy`` the primary lateral force on the wheelsets
and ``l_t`` half the contact distance (on irregular track the wheelsets' own inertia adds
to both, see :func:`wheel_loads`).

Aerodynamic loads (``F_S``, ``F_L``, ``M_x`` about the track centreline on the rail plane, see
:mod:`cw_ros.aero.coefficients`) act on the car body at its centre of gravity, with
``M_x - F_S h_c`` about it.  ``wind_side = +1`` is wind from the inner side of the curve
(blowing outwards, the same way as ``a_y > 0``), ``-1`` from the outer side; on straight track
``+1`` is wind from the ``-y`` side.

Unloading (eq. 5.1): ``dQ/Q = 1 - Q_windward / Q_static`` per side, with ``Q_static = m g / 2``
the static load of one side on straight level track.  Eq. 5.1 is applied to a **sliding mean**
of the wheel load, as the dissertation does with irregular track (section 6.2, figure 6.25;
EN 14067-6 is reported to do the same for its criterion); the window (``window``, default 2 s)
is an estimate: the dissertation does not state it and the standard's text was not available
to this project.  The
failure limit is ``dQ/Q = 0.9`` (eq. 5.1, 10 % margin after [70]), reported separately from any
road mode.

Assumptions and validity: small displacements and angles (linearised kinematics; bump stops keep
body-bogie lateral motion within centimetres); the two bogies carry equal shares (the body's
yaw and pitch and the aerodynamic yawing moment are not modelled: the leading bogie of a real
cab car unloads somewhat more than the mean of both, which this model returns); wheelsets stay
on the rails (no flange climb, no wheel lift: results past ``dQ/Q = 1`` are meaningless, the
wheel load is reported as computed, negative included); air springs may pull (their force is
not limited to compression: the shipped coach keeps them well in compression up to dQ/Q = 0.9);
no wheel-rail creep forces (lateral
forces go straight into the rail); track irregularity, where given
(:mod:`cw_ros.vehicles.track_irregularity`), moves the wheelsets rigidly with the rails (the
same irregularity under all four wheelsets at the same time: no wheelbase filtering, which
overstates short wavelengths); the track-plane accelerations are quasi-static
(``cw_ros.vehicles.track``).  All suspension data are estimates (``config/vehicles/train.yaml``).

Numerics: :func:`simulate` integrates a batch of samples with the classical fixed-step
Runge-Kutta method in a numba kernel (``prange`` over samples).  The default step of 2.5 ms is
justified in ``test/test_rail_vehicle.py`` by a convergence test against
``scipy.integrate.solve_ivp`` (RK45, rtol 1e-8) on :func:`rhs`, the plain-Python right-hand
side of the same equations, which lives here for that purpose: on a 1-cos gust into a canted
curve that reaches the bump stops, the largest error of the inner wheel load relative to its
swing is 1.5e-4 at 10 ms, 1.5e-5 at 5 ms, 9e-6 at 2.5 ms and 4e-7 at 1 ms; the fastest mode
(primary lateral, about 13 Hz) has ``omega dt = 0.2`` at 2.5 ms, far inside the method's
stability limit of 2.8.
"""

from dataclasses import dataclass

import numpy as np
from numba import njit, prange
from scipy import optimize

from cw_ros.aero.relative_wind import relative_wind
from cw_ros.vehicles.track import GRAVITY

#: catalogue keys of the multibody model, in their file units (checked by the catalogue)
FILE_KEYS = (
    "mass", "body_mass", "body_roll_inertia", "body_cg_height", "bogie_mass",
    "bogie_roll_inertia", "bogie_cg_height", "wheelset_mass", "wheel_radius",
    "contact_distance", "primary_vertical_stiffness", "primary_vertical_damping",
    "primary_lateral_stiffness", "primary_lateral_damping", "primary_spring_half_spacing",
    "secondary_vertical_stiffness", "secondary_vertical_damping", "secondary_lateral_stiffness",
    "secondary_lateral_damping", "secondary_spring_half_spacing", "secondary_height",
    "anti_roll_stiffness", "lateral_bump_stop_clearance", "lateral_bump_stop_stiffness",
    "vertical_bump_stop_clearance", "vertical_bump_stop_stiffness", "wheel_unloading_limit",
    "wheelset_roll_inertia",
)
BOGIES = 2
WHEELSETS_PER_BOGIE = 2

#: order of the model's parameter vector (lumped values, SI)
PARAMETERS = (
    "m_c", "i_c", "h_c", "m_b", "i_b", "h_b", "m_w", "r0", "l_t",
    "k_pz", "c_pz", "k_py", "c_py", "b_p",
    "k_sz", "c_sz", "k_sy", "c_sy", "b_s", "h_s", "k_r",
    "gap_y", "k_stop_y", "gap_z", "k_stop_z", "g0", "i_w",
)
_P = {name: i for i, name in enumerate(PARAMETERS)}
N_PARAMETERS = len(PARAMETERS)
#: channels of the excitation array
EXCITATION = ("side_force", "lift", "roll_moment", "a_y", "a_z")
#: optional further channels: track irregularity as the wheelsets' lateral, vertical and roll
#: displacement (m, m, rad) about the rail-plane centre, their rates and accelerations
IRREGULARITY = ("y_w", "z_w", "phi_w", "vy_w", "vz_w", "vphi_w", "ay_w", "az_w", "aphi_w")
#: channels of the recorded histories
HISTORY = ("y_c", "z_c", "phi_c", "y_b", "z_b", "phi_b", "q_out", "q_in")
N_STATES = 12


class RailVehicleError(ValueError):
    """Bad rail vehicle data or inputs; the message names the field and the value."""


@dataclass(frozen=True)
class RailVehicle:
    """The lumped parameters of the reduced model (SI units), see ``PARAMETERS``.

    Build with :meth:`from_vehicle` from the catalogue; ``values`` is the vector the kernel
    takes, ``unloading_limit`` the admissible ``dQ/Q`` (0.9, eq. 5.1).
    """

    values: tuple
    unloading_limit: float = 0.9
    source: str = ""

    def __post_init__(self):
        v = np.asarray(self.values, dtype=float)
        if v.shape != (N_PARAMETERS,):
            raise RailVehicleError(f"values: need {N_PARAMETERS} numbers, got shape {v.shape}")
        check_parameters(v)
        if not 0.0 < self.unloading_limit <= 1.0:
            raise RailVehicleError(
                f"unloading_limit must be in (0, 1], got {self.unloading_limit!r}")

    def __getitem__(self, name):
        return float(self.values[_P[name]])

    @property
    def mass(self):
        """Total mass in kg."""
        return self["m_c"] + self["m_b"] + self["m_w"]

    @property
    def cg_height(self):
        """Height of the whole vehicle's centre of gravity above the rail plane, in m."""
        return (self["m_c"] * self["h_c"] + self["m_b"] * self["h_b"]
                + self["m_w"] * self["r0"]) / self.mass

    @property
    def static_wheel_load(self):
        """``Q_static`` of one side (all its wheels) on straight level track, in N."""
        return 0.5 * self.mass * self["g0"]

    def array(self):
        """The parameter vector as a float64 array."""
        return np.asarray(self.values, dtype=float)

    def replace(self, **changes):
        """A copy with some lumped parameters changed (names of ``PARAMETERS``)."""
        v = list(self.values)
        for k, x in changes.items():
            if k not in _P:
                raise RailVehicleError(f"{k}: unknown parameter; known: {', '.join(PARAMETERS)}")
            v[_P[k]] = float(x)
        return RailVehicle(tuple(v), self.unloading_limit, self.source)

    @classmethod
    def from_vehicle(cls, vehicle, gravity=GRAVITY):
        """Lump a catalogue ``Vehicle`` (kind ``rail``) into the model's parameters.

        Raises ``RailVehicleError`` naming the file and every missing or inconsistent field.
        """
        where = getattr(vehicle, "path", "") or "vehicle"
        if getattr(vehicle, "kind", None) != "rail":
            raise RailVehicleError(f"{where}: kind: the rail model needs kind 'rail', got "
                                   f"{getattr(vehicle, 'kind', None)!r}")
        p = vehicle.parameters
        missing = [k for k in FILE_KEYS if k not in p]
        if missing:
            raise RailVehicleError(f"{where}: parameters: missing for the rail multibody model: "
                                   f"{', '.join('parameters.' + k for k in missing)}")
        n_axle = BOGIES * WHEELSETS_PER_BOGIE       # axleboxes per side
        lumped = {
            "m_c": p["body_mass"], "i_c": p["body_roll_inertia"], "h_c": p["body_cg_height"],
            "m_b": BOGIES * p["bogie_mass"], "i_b": BOGIES * p["bogie_roll_inertia"],
            "h_b": p["bogie_cg_height"], "m_w": n_axle * p["wheelset_mass"],
            "r0": p["wheel_radius"], "l_t": 0.5 * p["contact_distance"],
            # per side: one axlebox spring per wheelset and side
            "k_pz": n_axle * p["primary_vertical_stiffness"],
            "c_pz": n_axle * p["primary_vertical_damping"],
            # lateral: both sides of every wheelset
            "k_py": 2 * n_axle * p["primary_lateral_stiffness"],
            "c_py": 2 * n_axle * p["primary_lateral_damping"],
            "b_p": p["primary_spring_half_spacing"],
            # per side: one air spring per bogie and side
            "k_sz": BOGIES * p["secondary_vertical_stiffness"],
            "c_sz": BOGIES * p["secondary_vertical_damping"],
            "k_sy": 2 * BOGIES * p["secondary_lateral_stiffness"],
            "c_sy": BOGIES * p["secondary_lateral_damping"],
            "b_s": p["secondary_spring_half_spacing"], "h_s": p["secondary_height"],
            "k_r": BOGIES * p["anti_roll_stiffness"],
            "gap_y": p["lateral_bump_stop_clearance"],
            "k_stop_y": BOGIES * p["lateral_bump_stop_stiffness"],
            "gap_z": p["vertical_bump_stop_clearance"],
            "k_stop_z": BOGIES * p["vertical_bump_stop_stiffness"],
            "g0": gravity, "i_w": n_axle * p["wheelset_roll_inertia"],
        }
        total = lumped["m_c"] + lumped["m_b"] + lumped["m_w"]
        if abs(total - p["mass"]) > 0.01 * p["mass"]:
            raise RailVehicleError(
                f"{where}: parameters.mass.value: {p['mass']!r} kg differs by more than 1 % "
                f"from body_mass + {BOGIES} bogie_mass + {n_axle} wheelset_mass = {total!r} kg")
        try:
            return cls(tuple(float(lumped[k]) for k in PARAMETERS),
                       float(p["wheel_unloading_limit"]), where)
        except RailVehicleError as exc:
            raise RailVehicleError(f"{where}: {exc}") from None


_FILE_NAME = {"h_c": "body_cg_height", "h_b": "bogie_cg_height", "h_s": "secondary_height",
              "r0": "wheel_radius", "b_p": "primary_spring_half_spacing",
              "b_s": "secondary_spring_half_spacing", "l_t": "contact_distance / 2"}


def check_parameters(v):
    """Refuse parameters the model cannot use, naming the parameter (or file field) and value.

    ``v`` is one vector or a batch of shape (n, N_PARAMETERS).
    """
    v = np.atleast_2d(np.asarray(v, dtype=float))
    if v.ndim != 2 or v.shape[1] != N_PARAMETERS:
        raise RailVehicleError(f"parameters: need shape (n, {N_PARAMETERS}), got {v.shape}")
    for name, i in _P.items():
        col = v[:, i]
        bad = ~np.isfinite(col) | (col <= 0.0)
        if np.any(bad):
            raise RailVehicleError(f"{name}: must be finite and > 0, got {col[bad][0]!r}")
    h_c, h_b, h_s, r0 = (v[:, _P[k]] for k in ("h_c", "h_b", "h_s", "r0"))
    order = (r0 < h_b) & (h_b < h_s) & (h_s < h_c)
    if not np.all(order):
        k = int(np.argmin(order))
        raise RailVehicleError(
            f"heights: need wheel_radius < bogie_cg_height < secondary_height < body_cg_height,"
            f" got {r0[k]!r} < {h_b[k]!r} < {h_s[k]!r} < {h_c[k]!r}")
    for name in ("b_p", "b_s"):
        wide = v[:, _P[name]] > 2.0 * v[:, _P["l_t"]]
        if np.any(wide):
            raise RailVehicleError(f"{_FILE_NAME[name]}: {v[wide, _P[name]][0]!r} m is more "
                                   f"than twice the half contact distance")


# --------------------------------------------------------------------------------------------
# plain-Python right-hand side (the reference for the tests and the bench)
# --------------------------------------------------------------------------------------------

def _stop(d, gap, k):
    """Restoring force of a symmetric bump stop of free play ``gap`` (piecewise linear)."""
    if d > gap:
        return -k * (d - gap)
    if d < -gap:
        return -k * (d + gap)
    return 0.0


def _suspension_forces(x, p, irr=(0.0,) * 9):
    """Primary and secondary forces of state ``x`` (see the module docstring for the points)."""
    P = dict(zip(PARAMETERS, p))
    y_w, z_w, p_w, vy_w, vz_w, vp_w = irr[:6]
    yc, zc, pc, yb, zb, pb = x[:6]
    vyc, vzc, vpc, vyb, vzb, vpb = x[6:]
    zeta_sc = P["h_s"] - P["h_c"]     # secondary points below the body's centre of gravity
    zeta_sb = P["h_s"] - P["h_b"]     # ... above the bogie's
    zeta_pb = P["r0"] - P["h_b"]      # primary points relative to the bogie's
    # secondary: relative motion of the body point over the bogie point
    dy_s = (yc + zeta_sc * pc) - (yb + zeta_sb * pb)
    vy_s = (vyc + zeta_sc * vpc) - (vyb + zeta_sb * vpb)
    f_sy = -P["k_sy"] * dy_s - P["c_sy"] * vy_s + _stop(dy_s, P["gap_y"], P["k_stop_y"])
    f_sz = []
    for side in (1.0, -1.0):          # + : outer (+y) side, - : inner
        dz = (zc - side * P["b_s"] * pc) - (zb - side * P["b_s"] * pb)
        vz = (vzc - side * P["b_s"] * vpc) - (vzb - side * P["b_s"] * vpb)
        stop = P["k_stop_z"] * (-dz - P["gap_z"]) if dz < -P["gap_z"] else 0.0
        f_sz.append(0.5 * P["m_c"] * P["g0"] - P["k_sz"] * dz - P["c_sz"] * vz + stop)
    # primary: relative motion of the bogie point over the wheelset point, the wheelset
    # following the (irregular) track: its point (+-b_p, r0) moves by
    # (y_w + r0 phi_w, z_w -+ b_p phi_w)
    dy_p = yb + zeta_pb * pb - (y_w + P["r0"] * p_w)
    vy_p = vyb + zeta_pb * vpb - (vy_w + P["r0"] * vp_w)
    f_py = -P["k_py"] * dy_p - P["c_py"] * vy_p
    f_pz = []
    for side in (1.0, -1.0):
        dz = zb - side * P["b_p"] * pb - (z_w - side * P["b_p"] * p_w)
        vz = vzb - side * P["b_p"] * vpb - (vz_w - side * P["b_p"] * vp_w)
        f_pz.append(0.5 * (P["m_c"] + P["m_b"]) * P["g0"] - P["k_pz"] * dz - P["c_pz"] * vz)
    return P, dy_s, f_sy, f_sz, dy_p, f_py, f_pz, (zeta_sc, zeta_sb, zeta_pb)


def rhs(t, x, p, excitation_at):
    """Time derivative of the state, in plain Python (for ``scipy.integrate.solve_ivp``).

    Parameters
    ----------
    t : float
        Time in s.
    x : array_like, shape (12,)
        ``y_c, z_c, phi_c, y_b, z_b, phi_b`` and their rates (m, rad, m/s, rad/s).
    p : array_like, shape (N_PARAMETERS,)
        ``RailVehicle.array()``.
    excitation_at : callable
        ``t -> (F_S, F_L, M_x, a_y, a_z)`` (N, N, N m, m/s^2, m/s^2), signs as in the module
        docstring, optionally followed by the nine ``IRREGULARITY`` values.
    """
    e = excitation_at(t)
    fs, fl, mx, a_y, a_z = e[:5]
    irr = tuple(e[5:14]) if len(e) > 5 else (0.0,) * 9
    P, dy_s, f_sy, f_sz, dy_p, f_py, f_pz, zeta = _suspension_forces(x, p, irr)
    zeta_sc, zeta_sb, zeta_pb = zeta
    yc, zc, pc, yb, zb, pb = x[:6]
    f_out, f_in = f_sz
    g_out, g_in = f_pz
    roll_bar = P["k_r"] * (pc - pb)
    # car body: forces at its secondary points, lever from its centre of gravity
    acc_yc = (f_sy + P["m_c"] * a_y + fs) / P["m_c"]
    acc_zc = (f_out + f_in - P["m_c"] * a_z + fl) / P["m_c"]
    mom_c = (f_sy * zeta_sc
             - f_out * (P["b_s"] + zeta_sc * pc) - f_in * (-P["b_s"] + zeta_sc * pc)
             - roll_bar + mx - fs * P["h_c"])
    # bogies: the reactions at the same (body) points, and the primary forces
    acc_yb = (-f_sy + f_py + P["m_b"] * a_y) / P["m_b"]
    acc_zb = (-(f_out + f_in) + g_out + g_in - P["m_b"] * a_z) / P["m_b"]
    mom_b = (-f_sy * (zeta_sb + zc - zb)
             + f_out * (P["b_s"] + zeta_sb * pb + dy_s) + f_in * (-P["b_s"] + zeta_sb * pb + dy_s)
             + roll_bar + f_py * zeta_pb
             - g_out * (P["b_p"] + zeta_pb * pb) - g_in * (-P["b_p"] + zeta_pb * pb))
    return np.array([x[6], x[7], x[8], x[9], x[10], x[11],
                     acc_yc, acc_zc, mom_c / P["i_c"], acc_yb, acc_zb, mom_b / P["i_b"]])


def wheel_loads(x, p, a_y, a_z, irr=(0.0,) * 9):
    """``(Q_out, Q_in)`` in N, all wheels of one side, from the wheelsets' equations.

    With track irregularity ``irr`` (the nine ``IRREGULARITY`` values) the wheelsets move with
    the rails: their inertia ``m_w`` (at the axle height ``r0``) and roll inertia ``i_w`` enter
    the balance about the rail-plane centre of the wheelsets.
    """
    P, dy_s, f_sy, f_sz, dy_p, f_py, f_pz, zeta = _suspension_forces(x, p, irr)
    y_w, z_w, p_w, _, _, _, ay_w, az_w, ap_w = irr
    g_out, g_in = f_pz
    zb = x[4]
    e = dy_p + P["r0"] * p_w                   # lateral offset of the primary forces' line
    q_sum = g_out + g_in + P["m_w"] * (a_z + az_w)
    moment = (g_out * (P["b_p"] + e) - g_in * (P["b_p"] - e)
              - f_py * (P["r0"] + zb - z_w) + P["m_w"] * a_y * P["r0"]
              + P["m_w"] * a_z * P["r0"] * p_w
              - P["i_w"] * ap_w - P["m_w"] * P["r0"] * (ay_w + P["r0"] * ap_w))
    dq = moment / P["l_t"]
    return 0.5 * (q_sum + dq), 0.5 * (q_sum - dq)


def static_equilibrium(vehicle, side_force, lift, roll_moment, a_y=0.0, a_z=None):
    """Rest position under constant loads: root of :func:`rhs` with zero rates (scipy ``root``).

    The loads are applied in up to 20 increments from the rest position (each solved from the
    last) where the direct solve does not converge, as the bump stops' kinks can stall it.
    Returns ``(x, q_out, q_in)``; independent of the time integration, for the tests.
    """
    p = vehicle.array() if isinstance(vehicle, RailVehicle) else np.asarray(vehicle, float)
    g0 = p[_P["g0"]]
    a_z = g0 if a_z is None else a_z
    scale = np.array([p[_P["m_c"]], p[_P["m_c"]], p[_P["i_c"]],
                      p[_P["m_b"]], p[_P["m_b"]], p[_P["i_b"]]])

    def solve(frac, start):
        exc = (frac * side_force, frac * lift, frac * roll_moment, frac * a_y,
               g0 + frac * (a_z - g0))

        def f(q):
            x = np.concatenate([q, np.zeros(6)])
            return rhs(0.0, x, p, lambda t: exc)[6:] * scale

        return optimize.root(f, start, method="hybr", options={"xtol": 1e-13})

    sol = solve(1.0, np.zeros(6))
    for n in (5, 20):
        if sol.success:
            break
        q = np.zeros(6)
        for k in range(1, n + 1):
            sol = solve(k / n, q)
            if not sol.success:
                break
            q = sol.x
    if not sol.success:
        raise RuntimeError(f"static equilibrium not found: {sol.message}")
    x = np.concatenate([sol.x, np.zeros(6)])
    q_out, q_in = wheel_loads(x, p, a_y, a_z)
    return x, q_out, q_in


# --------------------------------------------------------------------------------------------
# numba kernel
# --------------------------------------------------------------------------------------------

@njit(cache=True, inline="always")
def _stop_nb(d, gap, k):
    if d > gap:
        return -k * (d - gap)
    if d < -gap:
        return -k * (d + gap)
    return 0.0


@njit(cache=True)
def _deriv(x, p, f, out, loads):
    """Same equations as :func:`rhs` and :func:`wheel_loads`; ``loads`` gets (Q_out, Q_in).

    ``f``: the 14 excitation values (loads, accelerations, irregularity; zeros if none).
    """
    fs, fl, mx, a_y, a_z = f[0], f[1], f[2], f[3], f[4]
    y_w, z_w, p_w, vy_w, vz_w, vp_w, ay_w, az_w, ap_w = f[5], f[6], f[7], f[8], f[9], \
        f[10], f[11], f[12], f[13]
    m_c, i_c, h_c, m_b, i_b, h_b, m_w, r0, l_t = p[0], p[1], p[2], p[3], p[4], p[5], p[6], \
        p[7], p[8]
    k_pz, c_pz, k_py, c_py, b_p = p[9], p[10], p[11], p[12], p[13]
    k_sz, c_sz, k_sy, c_sy, b_s, h_s, k_r = p[14], p[15], p[16], p[17], p[18], p[19], p[20]
    gap_y, k_stop_y, gap_z, k_stop_z, g0, i_w = p[21], p[22], p[23], p[24], p[25], p[26]
    yc, zc, pc, yb, zb, pb = x[0], x[1], x[2], x[3], x[4], x[5]
    vyc, vzc, vpc, vyb, vzb, vpb = x[6], x[7], x[8], x[9], x[10], x[11]
    zsc = h_s - h_c
    zsb = h_s - h_b
    zpb = r0 - h_b
    dy_s = (yc + zsc * pc) - (yb + zsb * pb)
    vy_s = (vyc + zsc * vpc) - (vyb + zsb * vpb)
    f_sy = -k_sy * dy_s - c_sy * vy_s + _stop_nb(dy_s, gap_y, k_stop_y)
    pre_s = 0.5 * m_c * g0
    dz_o = (zc - b_s * pc) - (zb - b_s * pb)        # outer air spring, eq. as in rhs()
    vz_o = (vzc - b_s * vpc) - (vzb - b_s * vpb)
    dz_i = (zc + b_s * pc) - (zb + b_s * pb)
    vz_i = (vzc + b_s * vpc) - (vzb + b_s * vpb)
    f_o = pre_s - k_sz * dz_o - c_sz * vz_o
    if dz_o < -gap_z:
        f_o += k_stop_z * (-dz_o - gap_z)
    f_i = pre_s - k_sz * dz_i - c_sz * vz_i
    if dz_i < -gap_z:
        f_i += k_stop_z * (-dz_i - gap_z)
    dy_p = yb + zpb * pb - (y_w + r0 * p_w)
    f_py = -k_py * dy_p - c_py * (vyb + zpb * vpb - (vy_w + r0 * vp_w))
    pre_p = 0.5 * (m_c + m_b) * g0
    g_o = pre_p - k_pz * (zb - b_p * pb - (z_w - b_p * p_w)) \
        - c_pz * (vzb - b_p * vpb - (vz_w - b_p * vp_w))
    g_i = pre_p - k_pz * (zb + b_p * pb - (z_w + b_p * p_w)) \
        - c_pz * (vzb + b_p * vpb - (vz_w + b_p * vp_w))
    bar = k_r * (pc - pb)
    out[0] = vyc
    out[1] = vzc
    out[2] = vpc
    out[3] = vyb
    out[4] = vzb
    out[5] = vpb
    out[6] = (f_sy + m_c * a_y + fs) / m_c
    out[7] = (f_o + f_i - m_c * a_z + fl) / m_c
    out[8] = (f_sy * zsc - f_o * (b_s + zsc * pc) - f_i * (-b_s + zsc * pc) - bar
              + mx - fs * h_c) / i_c
    out[9] = (-f_sy + f_py + m_b * a_y) / m_b
    out[10] = (-(f_o + f_i) + g_o + g_i - m_b * a_z) / m_b
    out[11] = (-f_sy * (zsb + zc - zb) + f_o * (b_s + zsb * pb + dy_s)
               + f_i * (-b_s + zsb * pb + dy_s) + bar + f_py * zpb
               - g_o * (b_p + zpb * pb) - g_i * (-b_p + zpb * pb)) / i_b
    e = dy_p + r0 * p_w
    q_sum = g_o + g_i + m_w * (a_z + az_w)
    dq = (g_o * (b_p + e) - g_i * (b_p - e) - f_py * (r0 + zb - z_w) + m_w * a_y * r0
          + m_w * a_z * r0 * p_w - i_w * ap_w - m_w * r0 * (ay_w + r0 * ap_w)) / l_t
    loads[0] = 0.5 * (q_sum + dq)
    loads[1] = 0.5 * (q_sum - dq)


@njit(cache=True, inline="always")
def _interp(exc, i, t, dt_e, n_e, c):
    """Linear interpolation of channel ``c`` of sample ``i`` at time ``t``."""
    u = t / dt_e
    k = int(u)
    if k >= n_e - 1:
        return exc[i, n_e - 1, c]
    w = u - k
    return exc[i, k, c] + w * (exc[i, k + 1, c] - exc[i, k, c])


@njit(cache=True, parallel=True)
def _kernel(params, exc, dt_e, dt, n_steps, sides, window_steps, record_every, hist, perf,
            final):
    n = params.shape[0]
    n_e = exc.shape[1]
    n_c = exc.shape[2]
    for i in prange(n):
        p = params[i]
        x = np.zeros(N_STATES)
        xt = np.zeros(N_STATES)
        k1 = np.zeros(N_STATES)
        k2 = np.zeros(N_STATES)
        k3 = np.zeros(N_STATES)
        k4 = np.zeros(N_STATES)
        loads = np.zeros(2)
        f = np.zeros(14)
        ring = np.zeros(window_steps)
        q_sta = 0.5 * (p[0] + p[3] + p[6]) * p[25]
        side = sides[i]
        run = 0.0
        max_raw = -1e300
        max_mean = -1e300
        max_y = 0.0
        max_phi = 0.0
        min_q = 1e300
        for step in range(n_steps + 1):
            t = step * dt
            if step == 0:                 # later steps: f holds t + dt of the previous step
                for c in range(n_c):
                    f[c] = _interp(exc, i, t, dt_e, n_e, c)
            _deriv(x, p, f, k1, loads)
            # windward side: inner (Q_in) for wind from the inner side (side = +1)
            q_w = loads[1] if side > 0 else loads[0]
            dq = 1.0 - q_w / q_sta                       # eq. 5.1
            j = step % window_steps
            run += dq - ring[j]
            ring[j] = dq
            if dq > max_raw:
                max_raw = dq
            if step + 1 >= window_steps:                 # a full window: sliding mean
                m = run / window_steps
                if m > max_mean:
                    max_mean = m
            if q_w < min_q:
                min_q = q_w
            if abs(x[0]) > max_y:
                max_y = abs(x[0])
            if abs(x[2]) > max_phi:
                max_phi = abs(x[2])
            if record_every > 0 and step % record_every == 0:
                r = step // record_every
                for c in range(6):
                    hist[i, r, c] = x[c]
                hist[i, r, 6] = loads[0]
                hist[i, r, 7] = loads[1]
            if step == n_steps:
                for c in range(6):
                    final[i, c] = x[c]
                final[i, 6] = loads[0]
                final[i, 7] = loads[1]
                break
            # classical Runge-Kutta step; loads interpolated at t + dt/2 and t + dt
            th = t + 0.5 * dt
            for c in range(n_c):
                f[c] = _interp(exc, i, th, dt_e, n_e, c)
            for s in range(N_STATES):
                xt[s] = x[s] + 0.5 * dt * k1[s]
            _deriv(xt, p, f, k2, loads)
            for s in range(N_STATES):
                xt[s] = x[s] + 0.5 * dt * k2[s]
            _deriv(xt, p, f, k3, loads)
            for c in range(n_c):
                f[c] = _interp(exc, i, t + dt, dt_e, n_e, c)
            for s in range(N_STATES):
                xt[s] = x[s] + dt * k3[s]
            _deriv(xt, p, f, k4, loads)
            for s in range(N_STATES):
                x[s] += dt / 6.0 * (k1[s] + 2.0 * k2[s] + 2.0 * k3[s] + k4[s])
        if max_mean == -1e300:        # record shorter than the window: mean of what there is
            max_mean = run / min(n_steps + 1, window_steps)
        perf[i, 0] = max_mean
        perf[i, 1] = max_raw
        perf[i, 2] = min_q
        perf[i, 3] = max_y
        perf[i, 4] = max_phi


@dataclass(frozen=True)
class RailResult:
    """Output of :func:`simulate` (one row per sample).

    Attributes
    ----------
    unloading : ndarray (n,)
        Largest sliding-mean windward unloading ``dQ/Q`` (eq. 5.1).
    unloading_raw : ndarray (n,)
        Largest instantaneous ``dQ/Q``.
    performance : ndarray (n,)
        ``g = dQ_lim - unloading`` (failure where ``g <= 0``; ``dQ_lim = 0.9``).
    min_windward_load : ndarray (n,)
        Smallest windward wheel load (all wheels of the side) in N.
    max_body_lateral, max_body_roll : ndarray (n,)
        Largest ``|y_c|`` (m) and ``|phi_c|`` (rad) relative to the track.
    history : ndarray (n, n_rec, 8) or None
        Channels ``HISTORY`` every ``record_every`` steps.
    final : ndarray (n, 8)
        Channels ``HISTORY`` at the end of the run.
    dt, window, record_dt : float
        Step, sliding-mean window and recording interval in s.
    """

    unloading: np.ndarray
    unloading_raw: np.ndarray
    performance: np.ndarray
    min_windward_load: np.ndarray
    max_body_lateral: np.ndarray
    max_body_roll: np.ndarray
    history: np.ndarray
    final: np.ndarray
    dt: float
    window: float
    record_dt: float


def simulate(vehicle, excitation, dt_excitation, duration=None, dt=2.5e-3, window=2.0,
             wind_side=1, record_every=0, unloading_limit=None):
    """Integrate a batch of samples of the rail vehicle (numba, ``prange`` over samples).

    Parameters
    ----------
    vehicle : RailVehicle or ndarray (n, N_PARAMETERS)
        One vehicle for all samples, or one parameter vector per sample.
    excitation : ndarray (n, n_e, 5) or (n, n_e, 14)
        ``EXCITATION`` channels per sample at ``dt_excitation`` (linear in between):
        aerodynamic side force, lift (N), rolling moment about the track centreline (N m),
        track-plane accelerations ``a_y``, ``a_z`` (m/s^2).  Signs: see the module docstring
        (build it with :func:`excitation_from_wind`).  Optionally followed by the nine
        ``IRREGULARITY`` channels (:func:`with_irregularity`).
    dt_excitation : float
        Sample interval of ``excitation`` in s.
    duration : float, optional
        Simulated time in s; default the excitation's length.
    dt : float
        Runge-Kutta step in s (default 2.5 ms, see the module docstring).
    window : float
        Sliding-mean window of the wheel unloading in s (>= dt).
    wind_side : int or array (n,)
        +1 wind from the inner side (windward wheels: inner), -1 from the outer.
    record_every : int
        Record ``HISTORY`` every so many steps (0: no histories).
    unloading_limit : float, optional
        ``dQ_lim`` for ``performance``; default the vehicle's (0.9).

    Returns
    -------
    RailResult
    """
    if isinstance(vehicle, RailVehicle):
        limit = vehicle.unloading_limit if unloading_limit is None else unloading_limit
        params = None
        base = vehicle.array()
    else:
        limit = 0.9 if unloading_limit is None else unloading_limit
        base = None
        params = np.ascontiguousarray(np.atleast_2d(np.asarray(vehicle, dtype=float)))
        check_parameters(params)
    exc = np.asarray(excitation, dtype=float)
    n_full = len(EXCITATION) + len(IRREGULARITY)
    if exc.ndim != 3 or exc.shape[2] not in (len(EXCITATION), n_full) or exc.shape[1] < 2:
        raise RailVehicleError(f"excitation: need shape (n, n_e >= 2, {len(EXCITATION)} or "
                               f"{n_full}), got {exc.shape}")
    if not np.all(np.isfinite(exc)):
        i = np.argwhere(~np.isfinite(exc))[0]
        raise RailVehicleError(f"excitation: {(EXCITATION + IRREGULARITY)[i[2]]} of sample "
                               f"{i[0]} at index {i[1]} is {exc[tuple(i)]!r}")
    n = exc.shape[0]
    if params is None:
        params = np.ascontiguousarray(np.broadcast_to(base, (n, N_PARAMETERS)))
    elif params.shape[0] != n:
        raise RailVehicleError(f"vehicle: {params.shape[0]} parameter rows for {n} samples")
    for name, value in (("dt_excitation", dt_excitation), ("dt", dt), ("window", window)):
        if not (np.isfinite(value) and value > 0.0):
            raise RailVehicleError(f"{name}: must be finite and > 0, got {value!r}")
    if dt > 0.02:
        raise RailVehicleError(f"dt: {dt!r} s is above 0.02 s, where the primary lateral mode "
                               "(about 13 Hz) is no longer resolved")
    if window < dt:
        raise RailVehicleError(f"window: {window!r} s is shorter than the step {dt!r} s")
    if not 0.0 < limit <= 1.0:
        raise RailVehicleError(f"unloading_limit: must be in (0, 1], got {limit!r}")
    span = dt_excitation * (exc.shape[1] - 1)
    if duration is None:
        duration = span
    if not (np.isfinite(duration) and 0.0 < duration <= span * (1 + 1e-12)):
        raise RailVehicleError(f"duration: must be in (0, {span!r}] s (the excitation), "
                               f"got {duration!r}")
    sides = np.broadcast_to(np.asarray(wind_side, dtype=float), (n,)).copy()
    if not np.all(np.isin(sides, (-1.0, 1.0))):
        raise RailVehicleError(f"wind_side: must be +1 (inner) or -1 (outer), got {wind_side!r}")
    record_every = int(record_every)
    if record_every < 0:
        raise RailVehicleError(f"record_every: must be >= 0, got {record_every!r}")
    n_steps = int(round(duration / dt))
    window_steps = max(1, int(round(window / dt)))
    n_rec = n_steps // record_every + 1 if record_every else 1
    hist = np.zeros((n, n_rec, len(HISTORY)) if record_every else (n, 1, len(HISTORY)))
    perf = np.zeros((n, 5))
    final = np.zeros((n, len(HISTORY)))
    _kernel(params, np.ascontiguousarray(exc), float(dt_excitation), float(dt), n_steps, sides,
            window_steps, record_every, hist, perf, final)
    return RailResult(perf[:, 0], perf[:, 1], limit - perf[:, 0], perf[:, 2], perf[:, 3],
                      perf[:, 4], hist if record_every else None, final, float(dt),
                      window_steps * float(dt), record_every * float(dt))


def excitation_from_wind(wind, v0, alpha_w, coefficients, a_y=0.0, a_z=GRAVITY,
                         air_density=1.225, factors=None, wind_side=1):
    """Excitation channels from wind histories (eq. 3.1-3.5, 3.9) and track accelerations.

    Parameters
    ----------
    wind : ndarray (n, n_e)
        Total wind speed ``u0 + u'(t)`` at the reference height (m/s, >= 0).
    v0, alpha_w : float
        Train speed (m/s) and wind angle (rad, eq. 3.1; 0 perpendicular to the track).
    coefficients : CoefficientSet
        ``cw_ros.aero.coefficients.coefficients_for("train")``; its rolling moment is about
        the track centreline (the lee-rail source converted once).
    a_y, a_z : float or ndarray (n_e,) or (n, n_e)
        Track-plane accelerations (``CurvedTrack.accelerations``).
    factors : ndarray (n, 3), optional
        Multiplicative factors on side force, lift and rolling moment.
    wind_side : int or array (n,)
        +1 wind from the inner side (loads towards ``+y``, outwards), -1 from the outer side
        (:func:`orient`); pass the same value to :func:`simulate`, which takes it to choose
        the windward wheels.

    Returns
    -------
    ndarray (n, n_e, 5)
        Loads in the track axes for wind from ``wind_side``.
    """
    u = np.atleast_2d(np.asarray(wind, dtype=float))
    if not np.all(np.isfinite(u)) or np.any(u < 0.0):
        raise RailVehicleError("wind: must be finite and >= 0 everywhere")
    if not np.all(np.isin(np.asarray(wind_side, dtype=float), (-1.0, 1.0))):
        raise RailVehicleError(f"wind_side: must be +1 (inner) or -1 (outer), got {wind_side!r}")
    v_res, psi = relative_wind(u, v0, alpha_w)
    qa = 0.5 * air_density * v_res * v_res * coefficients.reference_area
    out = np.empty(u.shape + (5,))
    out[..., 0] = qa * coefficients.side_force_coefficient(psi)
    out[..., 1] = qa * coefficients.lift_coefficient(psi)
    out[..., 2] = qa * coefficients.reference_height * coefficients.rolling_moment_coefficient(psi)
    if factors is not None:
        f = np.asarray(factors, dtype=float)
        if f.shape != (u.shape[0], 3):
            raise RailVehicleError(f"factors: need shape ({u.shape[0]}, 3), got {f.shape}")
        out[..., :3] *= f[:, None, :]
    out[..., 3] = a_y
    out[..., 4] = a_z
    return orient(out, wind_side) if np.any(np.asarray(wind_side) != 1) else out


def with_irregularity(excitation, irregularity):
    """Append the nine ``IRREGULARITY`` channels (n, n_e, 9) to an excitation (n, n_e, 5)."""
    exc = np.asarray(excitation, dtype=float)
    irr = np.asarray(irregularity, dtype=float)
    if irr.ndim == 2:
        irr = np.broadcast_to(irr, (exc.shape[0],) + irr.shape)
    if exc.shape[2:] != (len(EXCITATION),) or irr.shape != exc.shape[:2] + (len(IRREGULARITY),):
        raise RailVehicleError(f"irregularity: need shape {exc.shape[:2] + (9,)} beside an "
                               f"excitation of {exc.shape[:2] + (5,)}, got {irr.shape} and "
                               f"{exc.shape}")
    return np.concatenate([exc, irr], axis=2)


def orient(excitation, wind_side):
    """Excitation for wind from ``wind_side`` (+1 inner, -1 outer).

    Side force and rolling moment flip sign for wind from the outer side; lift does not.
    """
    exc = np.array(excitation, dtype=float, copy=True)
    s = np.broadcast_to(np.asarray(wind_side, dtype=float), (exc.shape[0],))
    exc[..., 0] *= s[:, None]
    exc[..., 2] *= s[:, None]
    return exc
