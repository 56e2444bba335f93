"""Car with trailer in gusty crosswind (dissertation section 4.1.5, eq. 4.29-4.36).

The nonlinear double-track model of figure 4.24: car and trailer are planar rigid bodies (each
with four Dugoff tyres, ``cw_ros.vehicles.tyres``, on two axles as eq. 4.32-4.34 write them)
joined at the hitch, ``e_1`` behind the car's rear axle and ``e_2`` ahead of the trailer's front
axle.  The car runs at the speed ``V`` (constant, or with a prescribed acceleration, below) and
is steered by the PID driver of eq. 4.25-4.27 (``cw_ros.vehicles.driver``); the hitch angle is
not small.  Each unit has a roll degree of freedom about the road surface, as the two-axle
model (``cw_ros.vehicles.road_vehicle``), so the wheel loads and with them the tyres' friction
limits follow the wind.

States (13): car lateral position ``y``, yaw ``psi``, lateral velocity ``v`` and yaw rate ``r``;
trailer angle relative to the car ``Delta = psi_t - psi`` (the hitch angle ``theta_e``) and the
trailer's yaw rate ``r_t``; the roll angle and rate of both units; the driver's two integrators
and its derivative filter.

Derived: eq. 4.29-4.36 give the two bodies' balances with the hitch force ``F_h`` as an unknown
but no equation that determines it (eq. 4.30 is garbled, 4.35-4.36 only rotate it between the
frames).  The missing equation is the hitch constraint: both bodies' accelerations at the hitch
agree.  Written in the car's axes at each instant (inertial accelerations, ``c = l_r + e_1``,
``d = l_ft + e_2``)::

    a_car + r' x r_P - r^2 r_P = a_trailer + r_t' x r_h - r_t^2 r_h,  r_P = (-c, 0),
    r_h = d (cos Delta, sin Delta)

Together with the Newton-Euler equations of both bodies (each with its roll coupling
``m_s h phi''``, as in the two-axle model) and an unknown drive force that holds ``V``, this is
a 10 x 10 linear system for ``v', r', a_t, r_t', F_h, F_drive, phi_c'', phi_t''``, solved at
every evaluation (eliminated by hand down to 3 x 3, ``_hitch_solve``).  The hitch carries no
vertical load (each unit's weight on its own axles, lever rule): the nose weight is not in the
tables.

Acceleration and braking (issue 10; ``simulate(acceleration=a_c, onset=t_g)``): the car's
speed is prescribed as in ``road_vehicle`` (*Acceleration and braking*): ``V(t)`` in the relative
wind of both units, the kinematics and the lateral balances; ``u' = a_c`` enters the car's
longitudinal balance (the drive force unknown takes ``m a_c`` more) and the hitch constraint's
``x`` row, so the trailer is pulled or pushed through the hitch force and its longitudinal
acceleration comes out of the 10 x 10 system.  Each unit's wheel loads take the quasi-static
longitudinal transfer ``m h a_c / L`` of its own inertia (the drive, brake and hitch forces at
road level: the hitch height is not in the tables).  The same neglects as there (no friction
ellipse; the driver only steers).  ``a_c = 0`` is bit for bit the constant-speed kernel.

Standing (issue 10; ``simulate(standing=True)``): the combination held in a queue, the car on
its brakes, as ``road_vehicle`` (*Standing vehicle*): ``V = 0``, no driver, the relative wind
the wind itself; both units roll on their springs (each unit's roll balance of eq. 4.7 alone),
nothing moves laterally or in yaw until an axle slides.  The tyres' lateral forces are the
reactions of the four axles (car front and rear, trailer front and rear) and the hitch's
lateral force: four balances (lateral force and yaw moment of each unit; the ball hitch takes
no yaw moment) for five unknowns, so the split is statically indeterminate by one.  It is
closed by the tyres' lateral compliance: each axle's tyres deflect as the two units' rigid
small displacements imply (the units joined at the hitch), with a lateral stiffness in
proportion to the tyre's cornering stiffness (equal relaxation lengths ``sigma = C_alpha /
C_y``, Pacejka, *Tyre and Vehicle Dynamics*, 3rd ed. 2012, section 7.2; an estimate: the
trailer's tyres are smaller).  Only the ratios of the stiffnesses enter; for a single
vehicle the split is the statically determinate one of ``road_vehicle``.  An axle slides
where its force exceeds ``mu`` times its load; ``max_tyre_utilisation`` holds the largest
of the four ratios and the drift column ``STANDING_DRIFT`` times it (eq. 5.2's ``g`` is 0 at
the onset of sliding), and the sample stops there, failed.  The trailer's wheels need no
brakes: they hold laterally as any tyre does; its drag goes through the hitch to the car's
brakes (the longitudinal balance is not modelled).

Vertical model, reduced: no heave, pitch or unsprung masses (their dynamics hardly touch the
unloading, see ``road_vehicle``); the wheel loads are ``F_z0 - lift and pitch shares
+- (k_phi,j phi + c_phi,j phi') / T`` per axle ``j`` with the roll stiffness of suspension and
tyres in series (``failure_modes.axle_roll_stiffness``) and the suspension damping
``c_s T^2 / 2``; in a steady wind they equal ``failure_modes.quasi_static_axle_loads``.

Wind: total wind at the reference height of each unit's coefficients (``cw_ros.aero.
coefficients``: ``car`` for the car, the class's own for the trailer); relative wind from each
unit's own heading and velocity.  Validity: as ``road_vehicle``; small roll; the trailer's
yaw moment of inertia about its centre of gravity as tabulated.

Reference right-hand side: ``reference_rhs`` runs the kernel's own right-hand side as plain
Python (``py_func``, with every numba function it calls rebound to its plain form), for
``scipy.integrate.solve_ivp``: the test compares the fixed-step integration with RK45 on the
same equations (the equations themselves are checked by the steady-state balances).
"""

import math
import types
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from cw_ros.aero.coefficients import coefficients_for
from cw_ros.vehicles.driver import DERIVATIVE_FILTER, STEER_LIMIT, PIDDriver
from cw_ros.vehicles.failure_modes import axle_roll_stiffness
from cw_ros.vehicles.road_vehicle import (AIR_DENSITY, GRAVITY, OFFSET_VALID, ROLL_VALID,
                                          STANDING_DRIFT, YAW_VALID, _interp, _speed_at,
                                          check_acceleration, check_case, check_wind_batch,
                                          driver_for, sample_steps, slowest_speed)
from cw_ros.vehicles.integration_step import stable_step
from cw_ros.vehicles.tyres import dugoff_lateral_tan

N_STATES = 13
(X_Y, X_PSI, X_V, X_R, X_D, X_RT, X_PHC, X_PHCD, X_PHT, X_PHTD, X_IY, X_IPSI, X_PSIF) = range(13)
# unit block of the parameter vector
(U_M, U_MS, U_LF, U_LR, U_T, U_H, U_IX, U_IZ, U_KPF, U_KPR, U_CPF, U_CPR, U_CAF, U_CAR, U_KR,
 U_AREA, U_HREF, U_LREF, U_CS90, U_CSB, U_CL0, U_CL90, U_CMX90, U_CMXB, U_CMY0, U_CMY90,
 U_CMZ45, U_CD0, U_FS, U_FL, U_FMX, U_FMY, U_FMZ, U_FD) = range(34)
UNIT = 34
(G_E1, G_E2, G_RHO, G_V, G_MU, G_ALPHA, G_AC, G_TA, G_STAND, G_SIN_ALPHA,
 G_COS_ALPHA) = range(2 * UNIT, 2 * UNIT + 11)
N_PARAMS = 2 * UNIT + 11
N_REC = 11      # _rhs's record: u, trailer side, steer, y_trailer, sums, V, four axle forces
PERFORMANCE = ("min_load_ratio_front", "min_load_ratio_rear", "max_abs_y", "max_abs_psi",
               "max_tyre_utilisation", "car_min_load_ratio_front", "car_min_load_ratio_rear")
HISTORY = ("t", "u", "trailer_side_force", "y", "psi", "hitch_angle", "steer", "y_trailer",
           "fz_lf", "fz_rf", "fz_lr", "fz_rr", "fz_lf_t", "fz_rf_t", "fz_lr_t", "fz_rr_t",
           "speed")


@dataclass(frozen=True)
class Unit:
    """One unit (car or trailer) with the attributes ``failure_modes`` uses."""

    vehicle_class: str
    mass: float
    sprung_mass: float
    cg_to_front_axle: float
    cg_to_rear_axle: float
    track_width: float
    cg_height: float
    roll_inertia: float
    yaw_inertia: float
    spring_front: float
    spring_rear: float
    damping_front: float
    damping_rear: float
    cornering_front: float
    cornering_rear: float
    tyre_front: float
    tyre_rear: float
    adhesion_reduction: float
    coefficients: object

    @property
    def wheelbase(self):
        """``l_f + l_r`` in m."""
        return self.cg_to_front_axle + self.cg_to_rear_axle

    def static_wheel_loads(self):
        """``F_z0`` (lf, rf, lr, rr) in N, the unit's whole weight by the lever rule."""
        w = 0.5 * self.mass * GRAVITY / self.wheelbase
        return np.array([w * self.cg_to_rear_axle] * 2 + [w * self.cg_to_front_axle] * 2)

    def block(self, factors):
        """The unit's block of the kernel parameter vector."""
        c = self.coefficients
        k = axle_roll_stiffness(self)
        t2 = 0.5 * self.track_width ** 2
        return np.array([
            self.mass, self.sprung_mass, self.cg_to_front_axle, self.cg_to_rear_axle,
            self.track_width, self.cg_height, self.roll_inertia, self.yaw_inertia, k[0], k[1],
            self.damping_front * t2, self.damping_rear * t2, self.cornering_front,
            self.cornering_rear, self.adhesion_reduction, c.reference_area, c.reference_height,
            c.reference_length, c.side_force.at_90, c.side_force.shape, c.lift.shape,
            c.lift.at_90, c.rolling_moment.at_90, c.rolling_moment.shape,
            c.pitching_moment.shape, c.pitching_moment.at_90, c.yawing_moment.at_90,
            c.drag.at_90, *factors])


@dataclass(frozen=True)
class CarTrailer:
    """Car, trailer and hitch geometry, from ``from_catalogue``.

    ``e1`` lies behind the car's rear axle, ``e2`` ahead of the trailer's front axle.
    """

    vehicle_class: str
    car: Unit
    trailer: Unit
    e1: float
    e2: float

    @classmethod
    def from_catalogue(cls, vehicle):
        """From a catalogue ``Vehicle`` with ``exposed_unit: trailer``."""
        if vehicle.kind != "road" or vehicle.exposed_unit != "trailer":
            raise ValueError(f"{vehicle.vehicle_class}: the car-trailer model needs a road "
                             "vehicle with exposed_unit trailer")
        missing = vehicle.missing_dynamic_parameters()
        if missing:
            raise ValueError(f"{vehicle.path}: parameters {', '.join(missing)} missing for the "
                             "car-trailer model")
        p = vehicle.parameters

        def unit(prefix, coefficients):
            g = lambda k: p[prefix + k]  # noqa: E731
            return Unit(prefix + "unit", g("mass"), g("sprung_mass"), g("cg_to_front_axle"),
                        g("cg_to_rear_axle"), g("track_width"), g("cg_height"),
                        g("sprung_roll_inertia"), g("yaw_inertia"),
                        g("spring_stiffness_front"), g("spring_stiffness_rear"),
                        g("damping_front"), g("damping_rear"), g("cornering_stiffness_front"),
                        g("cornering_stiffness_rear"), g("tyre_vertical_stiffness_front"),
                        g("tyre_vertical_stiffness_rear"), g("dugoff_adhesion_reduction"),
                        coefficients)
        return cls(vehicle.vehicle_class, unit("", coefficients_for("car")),
                   unit("trailer_", coefficients_for(vehicle.vehicle_class)),
                   p["hitch_to_rear_axle"], p["trailer_hitch_to_front_axle"])

    def as_array(self, speed, friction, alpha_w, car_factors=(1.0,) * 6,
                 trailer_factors=(1.0,) * 6, air_density=AIR_DENSITY, acceleration=0.0,
                 onset=0.0, standing=False):
        """Kernel parameter vector; factors multiply ``(C_S, C_L, C_Mx, C_My, C_Mz, C_D)``.

        ``speed`` is ``v0``, ``acceleration`` ``a_c`` from ``onset`` s
        (``road_vehicle.speed_history``); ``standing``: held in a queue (module notes;
        ``speed`` and ``acceleration`` must then be 0).
        """
        speed, friction, alpha_w = check_case(speed, friction, alpha_w, standing, acceleration)
        acceleration, onset = check_acceleration(acceleration, onset)
        for name, f in (("car_factors", car_factors), ("trailer_factors", trailer_factors)):
            f = np.asarray(f, dtype=float)
            if f.shape != (6,) or np.any(~np.isfinite(f)) or np.any(f < 0.0):
                raise ValueError(f"{name} must be 6 finite values >= 0, got {f!r}")
        return np.concatenate([self.car.block(car_factors), self.trailer.block(trailer_factors),
                               [self.e1, self.e2, air_density, speed, friction, alpha_w,
                                acceleration, onset, 1.0 if standing else 0.0,
                                math.sin(alpha_w), math.cos(alpha_w)]])


@njit(cache=True)
def _unit_aero(p, o, c, s, vxb, vyb, u, rho, out):
    """Six loads of one unit (offset ``o`` in ``p``).

    From the cosine and sine of its heading and its CG velocity in its own axes: ``out`` =
    drag, side, lift, M_x, M_y and M_z about the CG.
    """
    ax = -u * p[G_SIN_ALPHA] - (vxb * c - vyb * s)        # the wind from alpha_w
    ay = u * p[G_COS_ALPHA] - (vxb * s + vyb * c)
    a_long = ax * c + ay * s
    a_lat = -ax * s + ay * c
    a2 = a_long * a_long + a_lat * a_lat
    qa = 0.5 * rho * a2 * p[o + U_AREA]
    if a2 == 0.0:
        for j in range(6):
            out[j] = 0.0
        return
    # beta = atan2(a_lat, -a_long), the relative wind angle beta_w of eq. 3.5, and its folded
    # angle pf in [0, pi/2] by their sines and cosines: no angle is needed
    a_abs = math.sqrt(a2)
    sin_pf = abs(a_lat) / a_abs           # sin(pf) = |sin beta|
    cos_pf = abs(a_long) / a_abs          # cos(pf) = |cos beta|
    cos_b = -a_long / a_abs               # cos |beta|
    sin2pf = 2.0 * sin_pf * cos_pf
    sp2 = sin_pf * sin_pf
    sgn = 1.0 if a_lat >= 0.0 else -1.0
    side = sgn * p[o + U_FS] * qa * p[o + U_CS90] * sin_pf * (1.0 + p[o + U_CSB] * sin2pf)
    out[0] = p[o + U_FD] * qa * p[o + U_CD0] * cos_b
    out[1] = side
    out[2] = p[o + U_FL] * qa * (p[o + U_CL0] + (p[o + U_CL90] - p[o + U_CL0]) * sp2)
    out[3] = (sgn * p[o + U_FMX] * qa * p[o + U_HREF] * p[o + U_CMX90] * sin_pf
              * (1.0 + p[o + U_CMXB] * sin2pf))
    out[4] = p[o + U_FMY] * qa * p[o + U_HREF] * (p[o + U_CMY0]
                                                  + (p[o + U_CMY90] - p[o + U_CMY0]) * sp2)
    mz = sgn * p[o + U_FMZ] * qa * p[o + U_LREF] * p[o + U_CMZ45] * 2.0 * sin_pf * cos_b
    out[5] = mz - 0.5 * (p[o + U_LR] - p[o + U_LF]) * side


@njit(cache=True)
def _unit_loads(p, o, phi, phid, aero, fz, a_x):
    """Wheel loads ``fz`` (lf, rf, lr, rr) of one unit; returns its suspension's roll moment.

    ``a_x``: the prescribed longitudinal acceleration (module notes), 0 at constant speed.
    """
    lf, lr, T = p[o + U_LF], p[o + U_LR], p[o + U_T]
    L = lf + lr
    m = p[o + U_M]
    lift, m_y = aero[2], aero[4]
    front = 0.5 * m * GRAVITY * lr / L - 0.5 * lift * lr / L + 0.5 * m_y / L
    rear = 0.5 * m * GRAVITY * lf / L - 0.5 * lift * lf / L - 0.5 * m_y / L
    if a_x != 0.0:
        # quasi-static longitudinal load transfer of the unit's own inertia, the drive, brake
        # and hitch forces at road level (the hitch height is not in the tables)
        shift = 0.5 * m * p[o + U_H] * a_x / L
        front -= shift
        rear += shift
    m_f = p[o + U_KPF] * phi + p[o + U_CPF] * phid
    m_r = p[o + U_KPR] * phi + p[o + U_CPR] * phid
    fz[0] = max(front + m_f / T, 0.0)
    fz[1] = max(front - m_f / T, 0.0)
    fz[2] = max(rear + m_r / T, 0.0)
    fz[3] = max(rear - m_r / T, 0.0)
    return m_f + m_r


@njit(cache=True)
def _unit_tyres(p, o, vxb, vyb, ru, delta, phi, phid, aero, mu, fz, out, a_x):
    """Wheel loads ``fz`` (lf, rf, lr, rr) and tyre forces of one unit.

    ``out`` = sum F_x, sum F_y, yaw moment about the CG, roll moment of the suspension.
    """
    lf, lr, T = p[o + U_LF], p[o + U_LR], p[o + U_T]
    m_susp = _unit_loads(p, o, phi, phid, aero, fz, a_x)
    cs, sn = (math.cos(delta), math.sin(delta)) if delta != 0.0 else (1.0, 0.0)
    sfx = 0.0
    sfy = 0.0
    mz = 0.0
    for i in range(4):
        is_front = i < 2
        xw = lf if is_front else -lr
        yw = 0.5 * T if i % 2 == 0 else -0.5 * T
        c_st, s_st = (cs, sn) if is_front else (1.0, 0.0)
        ux = vxb - yw * ru
        uy = vyb + xw * ru
        u_wx = ux * c_st + uy * s_st
        if u_wx > 0.0:
            # tan(steer - atan2(uy, ux)) without the angles: the wheel's velocity in its plane
            tan_a = (ux * s_st - uy * c_st) / u_wx
        else:
            tan_a = math.tan((delta if is_front else 0.0) - math.atan2(uy, ux))
        ca = p[o + U_CAF] if is_front else p[o + U_CAR]
        fyw = dugoff_lateral_tan(tan_a, fz[i], mu, ca, u_wx, p[o + U_KR])
        fx = -fyw * s_st
        fy = fyw * c_st
        sfx += fx
        sfy += fy
        mz += xw * fy - yw * fx
    out[0] = sfx
    out[1] = sfy
    out[2] = mz
    out[3] = m_susp


@njit(cache=True)
def _solve_in_place(a, b):
    """Solve ``a x = b`` by Gaussian elimination with partial pivoting; ``x`` into ``b``.

    The held combination's 4 x 4 system (``_held_axles``), without allocating
    (``numpy.linalg.solve`` would allocate and call LAPACK at every evaluation).
    """
    n = b.shape[0]
    for k in range(n):
        piv = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                piv = i
        if piv != k:
            for j in range(n):
                a[k, j], a[piv, j] = a[piv, j], a[k, j]
            b[k], b[piv] = b[piv], b[k]
        for i in range(k + 1, n):
            f = a[i, k] / a[k, k]
            if f != 0.0:
                for j in range(k, n):
                    a[i, j] -= f * a[k, j]
                b[i] -= f * b[k]
    for k in range(n - 1, -1, -1):
        acc = b[k]
        for j in range(k + 1, n):
            acc -= a[k, j] * b[j]
        b[k] = acc / a[k, k]


@njit(cache=True)
def _hitch_solve(m, kc, jc, iz, c, mt, kt, jt, izt, d, sd, cd, b0, b1, b2, b3, b4, b5, b6, b7,
                 b8, b9, sol):
    """The 10 x 10 system of the moving combination (module notes), eliminated by hand.

    Unknowns ``v', r', a_tx, a_ty, r_t', H_x, H_y, F_drive, phi_c'', phi_t''`` into
    ``sol[0:10]``; the rows, with ``kc = m_s h`` and ``jc = I_x + m_s h^2`` of the car
    (``kt``, ``jt`` the trailer's)::

        0  m v' - H_y + kc phi_c''                     = b0   car, lateral
        1  -H_x - F_drive                              = b1   car, longitudinal
        2  I_z r' + c H_y                              = b2   car, yaw
        3  kc v' + jc phi_c''                          = b3   car, roll
        4  mt a_tx + H_x - kt sin(D) phi_t''           = b4   trailer, x of the car's axes
        5  mt a_ty + H_y + kt cos(D) phi_t''           = b5   trailer, y
        6  -kt sin(D) a_tx + kt cos(D) a_ty + jt phi_t'' = b6 trailer, roll
        7  I_zt r_t' - d sin(D) H_x + d cos(D) H_y     = b7   trailer, yaw
        8  a_tx - d sin(D) r_t'                        = b8   hitch constraint, x
        9  -v' + c r' + a_ty + d cos(D) r_t'           = b9   hitch constraint, y

    Rows 3, 0, 2, 7, 8 and 9 give ``phi_c'', v', r', r_t', a_tx, a_ty`` as affine functions
    of ``H_x, H_y``; rows 4-6 are then 3 x 3 in ``H_x, H_y, phi_t''`` (Cramer's rule: the
    matrix is the units' inertia seen at the hitch, well conditioned).  ``F_drive`` (row 1)
    enters nothing else.  It replaced a partial-pivoting elimination of the full system
    (``_solve_in_place``): the right-hand side 36 % faster, the histories equal to 3e-10;
    ``test_car_trailer`` checks it against ``numpy.linalg.solve`` of the full system.
    """
    mm = m - kc * kc / jc                      # car's lateral mass with its roll eliminated
    v0, v2 = (b0 - kc * b3 / jc) / mm, 1.0 / mm        # v' = v0 + v2 H_y
    q0, q2 = b2 / iz, -c / iz                          # r' = q0 + q2 H_y
    r0, r1, r2 = b7 / izt, d * sd / izt, -d * cd / izt   # r_t' = r0 + r1 H_x + r2 H_y
    x0, x1, x2 = b8 + d * sd * r0, d * sd * r1, d * sd * r2      # a_tx
    y0 = b9 + v0 - c * q0 - d * cd * r0                          # a_ty
    y1 = -d * cd * r1
    y2 = v2 - c * q2 - d * cd * r2
    a11, a12, a13 = mt * x1 + 1.0, mt * x2, -kt * sd
    a21, a22, a23 = mt * y1, mt * y2 + 1.0, kt * cd
    a31, a32, a33 = -kt * sd * x1 + kt * cd * y1, -kt * sd * x2 + kt * cd * y2, jt
    r_4 = b4 - mt * x0
    r_5 = b5 - mt * y0
    r_6 = b6 + kt * sd * x0 - kt * cd * y0
    c11 = a22 * a33 - a23 * a32
    c12 = a23 * a31 - a21 * a33
    c13 = a21 * a32 - a22 * a31
    det = a11 * c11 + a12 * c12 + a13 * c13
    hx = (r_4 * c11 + a12 * (a23 * r_6 - r_5 * a33) + a13 * (r_5 * a32 - a22 * r_6)) / det
    hy = (a11 * (r_5 * a33 - a23 * r_6) + r_4 * c12 + a13 * (a21 * r_6 - r_5 * a31)) / det
    phit = (a11 * (a22 * r_6 - r_5 * a32) + a12 * (r_5 * a31 - a21 * r_6) + r_4 * c13) / det
    vd = v0 + v2 * hy
    rtd = r0 + r1 * hx + r2 * hy
    sol[0] = vd
    sol[1] = q0 + q2 * hy
    sol[2] = x0 + x1 * hx + x2 * hy
    sol[3] = y0 + y1 * hx + y2 * hy
    sol[4] = rtd
    sol[5] = hx
    sol[6] = hy
    sol[7] = -b1 - hx
    sol[8] = (b3 - kc * vd) / jc
    sol[9] = phit


@njit(cache=True)
def _held_axles(p, lateral_c, yaw_c, lateral_t, yaw_t, a, b):
    """Lateral forces of the four axles of the held combination (module notes, *Standing*).

    The balances, car then trailer: ``F_cf + F_cr + H = lateral_c``, ``l_f F_cf - l_r F_cr -
    c H = yaw_c``, ``F_tf + F_tr - H = lateral_t``, ``l_ft F_tf - l_rt F_tr - d H = yaw_t``
    (``H`` the hitch's lateral force on the car, ``c`` and ``d`` the hitch's distances from the
    two centres of gravity); each axle's force ``-k_j delta_j`` with ``delta_j`` its tyres'
    lateral deflection under the units' small displacements ``(y_c, psi_c, psi_t)`` joined at
    the hitch, ``k_j`` in proportion to the axle's cornering stiffness.  Unknowns
    ``(y_c, psi_c, psi_t, H)`` in the 4 x 4 ``a``, ``b``; the forces into ``b`` (car front,
    car rear, trailer front, trailer rear).
    """
    oc, ot = 0, UNIT
    lf, lr = p[oc + U_LF], p[oc + U_LR]
    lft, lrt = p[ot + U_LF], p[ot + U_LR]
    c = lr + p[G_E1]
    d = lft + p[G_E2]
    k0 = p[oc + U_CAF]
    stiff = (p[oc + U_CAF] / k0, p[oc + U_CAR] / k0, p[ot + U_CAF] / k0, p[ot + U_CAR] / k0)
    # each axle's deflection per unit (y_c, psi_c, psi_t); and its weight in the four balances
    rows = ((1.0, lf, 0.0), (1.0, -lr, 0.0), (1.0, -c, -p[G_E2]), (1.0, -c, -(d + lrt)))
    weights = ((1.0, lf, 0.0, 0.0), (1.0, -lr, 0.0, 0.0), (0.0, 0.0, 1.0, lft),
               (0.0, 0.0, 1.0, -lrt))
    for e in range(4):
        for j in range(3):
            acc = 0.0
            for ax in range(4):
                acc -= weights[ax][e] * stiff[ax] * rows[ax][j]
            a[e, j] = acc
    a[0, 3] = 1.0
    a[1, 3] = -c
    a[2, 3] = -1.0
    a[3, 3] = -d
    b[0] = lateral_c
    b[1] = yaw_c
    b[2] = lateral_t
    b[3] = yaw_t
    _solve_in_place(a, b)
    y_c, psi_c, psi_t = b[0], b[1], b[2]
    for ax in range(4):
        r = rows[ax]
        b[ax] = -stiff[ax] * (r[0] * y_c + r[1] * psi_c + r[2] * psi_t)


@njit(cache=True)
def _standing_rhs(t, x, p, wind, dt_in, dx, fz_c, fz_t, rec, work, a, b):
    """The held combination's right-hand side (module notes, *Standing*).

    Both units roll (the roll balance of eq. 4.7 alone); nothing else moves.  ``rec`` as
    ``_rhs``, with the four axles' held lateral forces in ``rec[7:11]``.
    """
    u = _interp(wind, t, dt_in)
    oc, ot = 0, UNIT
    aero_c = work[0:6]
    aero_t = work[6:12]
    psi_t = x[X_PSI] + x[X_D]
    _unit_aero(p, oc, math.cos(x[X_PSI]), math.sin(x[X_PSI]), 0.0, 0.0, u, p[G_RHO], aero_c)
    _unit_aero(p, ot, math.cos(psi_t), math.sin(psi_t), 0.0, 0.0, u, p[G_RHO], aero_t)
    m_c = _unit_loads(p, oc, x[X_PHC], x[X_PHCD], aero_c, fz_c, 0.0)
    m_t = _unit_loads(p, ot, x[X_PHT], x[X_PHTD], aero_t, fz_t, 0.0)
    msc, hc = p[oc + U_MS], p[oc + U_H]
    mst, ht = p[ot + U_MS], p[ot + U_H]
    phidd_c = (aero_c[3] + msc * GRAVITY * hc * x[X_PHC] - m_c) / (p[oc + U_IX] + msc * hc * hc)
    phidd_t = (aero_t[3] + mst * GRAVITY * ht * x[X_PHT] - m_t) / (p[ot + U_IX] + mst * ht * ht)
    bb = b[0:4]
    _held_axles(p, msc * hc * phidd_c - aero_c[1], -aero_c[5], mst * ht * phidd_t - aero_t[1],
                -aero_t[5], a[0:4, 0:4], bb)
    for j in range(N_STATES):
        dx[j] = 0.0
    dx[X_PHC] = x[X_PHCD]
    dx[X_PHCD] = phidd_c
    dx[X_PHT] = x[X_PHTD]
    dx[X_PHTD] = phidd_t
    rec[0] = u
    rec[1] = aero_t[1]
    rec[2] = 0.0
    rec[3] = 0.0
    rec[4] = abs(aero_c[1]) + abs(aero_t[1])
    rec[5] = fz_c[0] + fz_c[1] + fz_c[2] + fz_c[3] + fz_t[0] + fz_t[1] + fz_t[2] + fz_t[3]
    rec[6] = 0.0
    for ax in range(4):
        rec[7 + ax] = bb[ax]


@njit(cache=True)
def _rhs(t, x, p, gains, wind, dt_in, dx, fz_c, fz_t, rec, work, a, b):
    """Right-hand side into ``dx``.

    Wheel loads into ``fz_c``, ``fz_t``; ``rec`` = u, trailer side force, steering, trailer
    lateral position, sum of side forces, sum of wheel loads, speed (standing: and the four
    axles' held forces, ``_standing_rhs``).
    """
    if p[G_STAND] != 0.0:
        _standing_rhs(t, x, p, wind, dt_in, dx, fz_c, fz_t, rec, work, a, b)
        return
    V, a_x = _speed_at(t, p[G_V], p[G_AC], p[G_TA])
    rho, mu = p[G_RHO], p[G_MU]
    oc, ot = 0, UNIT
    c = p[oc + U_LR] + p[G_E1]
    d = p[ot + U_LF] + p[G_E2]
    psi, v, r, dl, rt = x[X_PSI], x[X_V], x[X_R], x[X_D], x[X_RT]
    cp, sp = math.cos(psi), math.sin(psi)
    ydot = V * sp + v * cp
    course = psi + math.atan2(v, V)
    delta = 0.0
    if gains[6] != 0.0:
        rate = (course - x[X_PSIF]) / DERIVATIVE_FILTER
        s = (gains[0] * x[X_Y] + gains[1] * x[X_IY] + gains[2] * ydot + gains[3] * course
             + gains[4] * x[X_IPSI] + gains[5] * rate)
        delta = min(max(-s, -STEER_LIMIT), STEER_LIMIT)
    u = _interp(wind, t, dt_in)
    cd, sd = math.cos(dl), math.sin(dl)
    # trailer CG velocity: car axes, then trailer axes
    vtx = V + rt * d * sd
    vty = v - c * r - rt * d * cd
    vxt = vtx * cd + vty * sd
    vyt = -vtx * sd + vty * cd
    aero_c = work[0:6]
    aero_t = work[6:12]
    tyre_c = work[12:16]
    tyre_t = work[16:20]
    _unit_aero(p, oc, cp, sp, V, v, u, rho, aero_c)
    _unit_aero(p, ot, cp * cd - sp * sd, sp * cd + cp * sd, vxt, vyt, u, rho, aero_t)
    _unit_tyres(p, oc, V, v, r, delta, x[X_PHC], x[X_PHCD], aero_c, mu, fz_c, tyre_c, a_x)
    _unit_tyres(p, ot, vxt, vyt, rt, 0.0, x[X_PHT], x[X_PHTD], aero_t, mu, fz_t, tyre_t, a_x)
    m, msc, hc = p[oc + U_M], p[oc + U_MS], p[oc + U_H]
    mt, mst, ht = p[ot + U_M], p[ot + U_MS], p[ot + U_H]
    # trailer forces (tyres, drag, side) in trailer axes, then car axes
    ftx = tyre_t[0] - aero_t[0]
    fty = tyre_t[1] + aero_t[1]
    # the Newton-Euler rows of both units and the hitch constraint (module notes), each row's
    # right-hand side; ``_hitch_solve`` eliminates down to a 3 x 3 system
    b0 = tyre_c[1] + aero_c[1] - m * r * V
    b1 = tyre_c[0] - aero_c[0] + m * r * v - m * a_x      # car: m (u' - r v), u' = a_x
    b2 = tyre_c[2] + aero_c[5]
    b3 = aero_c[3] + msc * GRAVITY * hc * x[X_PHC] - tyre_c[3] - msc * hc * r * V
    b4 = ftx * cd - fty * sd
    b5 = ftx * sd + fty * cd
    b6 = aero_t[3] + mst * GRAVITY * ht * x[X_PHT] - tyre_t[3]
    b7 = tyre_t[2] + aero_t[5]
    b8 = -r * v + r * r * c + rt * rt * d * cd
    if a_x != 0.0:       # the car's longitudinal acceleration u' at the hitch
        b8 += a_x
    b9 = r * V + rt * rt * d * sd
    sol = b
    _hitch_solve(m, msc * hc, p[oc + U_IX] + msc * hc * hc, p[oc + U_IZ], c, mt, mst * ht,
                 p[ot + U_IX] + mst * ht * ht, p[ot + U_IZ], d, sd, cd,
                 b0, b1, b2, b3, b4, b5, b6, b7, b8, b9, sol)
    dx[X_Y] = ydot
    dx[X_PSI] = r
    dx[X_V] = sol[0]
    dx[X_R] = sol[1]
    dx[X_D] = rt - r
    dx[X_RT] = sol[4]
    dx[X_PHC] = x[X_PHCD]
    dx[X_PHCD] = sol[8]
    dx[X_PHT] = x[X_PHTD]
    dx[X_PHTD] = sol[9]
    dx[X_IY] = x[X_Y]
    dx[X_IPSI] = course
    dx[X_PSIF] = (course - x[X_PSIF]) / DERIVATIVE_FILTER
    rec[0] = u
    rec[1] = aero_t[1]
    rec[2] = delta
    rec[3] = x[X_Y] - c * math.sin(psi) - d * math.sin(psi + dl)
    rec[4] = abs(aero_c[1]) + abs(aero_t[1])
    rec[5] = fz_c[0] + fz_c[1] + fz_c[2] + fz_c[3] + fz_t[0] + fz_t[1] + fz_t[2] + fz_t[3]
    rec[6] = V


@njit(cache=True)
def _static_loads(p, o, st):
    L = p[o + U_LF] + p[o + U_LR]
    st[0] = 0.5 * p[o + U_M] * GRAVITY * p[o + U_LR] / L
    st[1] = st[0]
    st[2] = 0.5 * p[o + U_M] * GRAVITY * p[o + U_LF] / L
    st[3] = st[2]


@njit(cache=True)
def _simulate_one(p, gains, wind, dt_in, dt, n_steps, stop, record_every, hist, perf):
    x = np.zeros(N_STATES)
    k1 = np.empty(N_STATES)
    k2 = np.empty(N_STATES)
    k3 = np.empty(N_STATES)
    k4 = np.empty(N_STATES)
    xt = np.empty(N_STATES)
    fz_c = np.empty(4)
    fz_t = np.empty(4)
    rec = np.zeros(N_REC)
    work = np.empty(20)
    a = np.empty((10, 10))
    b = np.empty(10)
    standing = p[G_STAND] != 0.0
    st_c = np.empty(4)
    st_t = np.empty(4)
    _static_loads(p, 0, st_c)
    _static_loads(p, UNIT, st_t)
    best = np.array([1e300, 1e300, 0.0, 0.0, 0.0, 1e300, 1e300])
    n_rec = 0
    for k in range(n_steps + 1):
        t = k * dt
        _rhs(t, x, p, gains, wind, dt_in, k1, fz_c, fz_t, rec, work, a, b)
        best[0] = min(best[0], min(fz_t[0], fz_t[1]) / st_t[0])
        best[1] = min(best[1], min(fz_t[2], fz_t[3]) / st_t[2])
        best[2] = max(best[2], max(abs(x[X_Y]), abs(rec[3])))
        best[3] = max(best[3], max(abs(x[X_PSI]), abs(x[X_PSI] + x[X_D])))
        if standing:
            # an axle's held force over its friction; sliding is the drift (module notes)
            best[4] = max(best[4], _held_utilisation(p[G_MU], rec, fz_c, fz_t))
            best[2] = best[4] * STANDING_DRIFT
        else:
            best[4] = max(best[4], rec[4] / (p[G_MU] * rec[5]) if rec[5] > 0.0 else 1e300)
        best[5] = min(best[5], min(fz_c[0], fz_c[1]) / st_c[0])
        best[6] = min(best[6], min(fz_c[2], fz_c[3]) / st_c[2])
        if record_every > 0 and k % record_every == 0 and n_rec < hist.shape[0]:
            hist[n_rec, 0] = t
            hist[n_rec, 1] = rec[0]
            hist[n_rec, 2] = rec[1]
            hist[n_rec, 3] = x[X_Y]
            hist[n_rec, 4] = x[X_PSI]
            hist[n_rec, 5] = x[X_D]
            hist[n_rec, 6] = rec[2]
            hist[n_rec, 7] = rec[3]
            for i in range(4):
                hist[n_rec, 8 + i] = fz_c[i]
                hist[n_rec, 12 + i] = fz_t[i]
            hist[n_rec, 16] = rec[6]
            n_rec += 1
        if k == n_steps:
            break
        # failed on eq. 5.2-5.4 already (``stop``, road_vehicle.simulate): stays failed
        if (min(min(best[0], best[1]), min(best[5], best[6])) <= stop[0]
                or best[2] >= stop[1] or best[3] >= stop[2]):
            break
        if standing and best[4] >= 1.0:
            break      # an axle slides: the held model ends there, failed (drift)
        for j in range(N_STATES):
            xt[j] = x[j] + 0.5 * dt * k1[j]
        _rhs(t + 0.5 * dt, xt, p, gains, wind, dt_in, k2, fz_c, fz_t, rec, work, a, b)
        for j in range(N_STATES):
            xt[j] = x[j] + 0.5 * dt * k2[j]
        _rhs(t + 0.5 * dt, xt, p, gains, wind, dt_in, k3, fz_c, fz_t, rec, work, a, b)
        for j in range(N_STATES):
            xt[j] = x[j] + dt * k3[j]
        _rhs(t + dt, xt, p, gains, wind, dt_in, k4, fz_c, fz_t, rec, work, a, b)
        for j in range(N_STATES):
            x[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        if not (abs(x[X_PHT]) < ROLL_VALID and abs(x[X_PHC]) < ROLL_VALID
                and abs(x[X_PSI]) < YAW_VALID and abs(x[X_D]) < YAW_VALID
                and abs(x[X_Y]) < OFFSET_VALID):
            best[2] = max(best[2], abs(x[X_Y]) if math.isfinite(x[X_Y]) else 1e300)
            best[3] = max(best[3], abs(x[X_D]) if math.isfinite(x[X_D]) else 1e300)
            if not abs(x[X_PHT]) < ROLL_VALID:
                best[0] = min(best[0], 0.0)
                best[1] = min(best[1], 0.0)
            if not abs(x[X_PHC]) < ROLL_VALID:
                best[5] = min(best[5], 0.0)
                best[6] = min(best[6], 0.0)
            break
    for i in range(7):
        perf[i] = best[i]


@njit(cache=True)
def _held_utilisation(mu, rec, fz_c, fz_t):
    """The largest of the four axles' held lateral force over ``mu`` times the axle's load."""
    worst = 0.0
    for ax in range(4):
        fz = fz_c if ax < 2 else fz_t
        k = 2 * (ax % 2)
        load = fz[k] + fz[k + 1]
        if load <= 0.0:
            return 1e300
        worst = max(worst, abs(rec[7 + ax]) / (mu * load))
    return worst


@njit(cache=True, parallel=True)
def _simulate_batch(params, gains, winds, dt_in, dt, n_steps, stop, record_every, hist, perf):
    for s in prange(params.shape[0]):
        _simulate_one(params[s], gains, winds[s], dt_in, dt, n_steps[s], stop, record_every,
                      hist[s], perf[s])


DEFAULT_STEP = 2e-3   # s; test_car_trailer's convergence test; the cap of integration_step


def rest_rhs(vehicle, speed, friction, alpha_w, driver=None, air_density=AIR_DENSITY,
             standing=False):
    """The kernel's own right-hand side ``f(x)`` at ``t = 0`` with no wind (for its Jacobian)."""
    driver = PIDDriver() if driver is None else driver
    p = vehicle.as_array(speed, friction, alpha_w, air_density=air_density, standing=standing)
    gains = driver.as_array()
    wind = np.zeros(2)
    dx, fz_c, fz_t, rec, work = (np.empty(N_STATES), np.empty(4), np.empty(4),
                                 np.empty(N_REC), np.empty(20))
    a, b = np.empty((10, 10)), np.empty(10)

    def rhs(x):
        _rhs(0.0, np.ascontiguousarray(x), p, gains, wind, 1.0, dx, fz_c, fz_t, rec, work, a, b)
        return dx.copy()
    return rhs


def integration_step(vehicle, speed, friction, alpha_w, driver=None, air_density=AIR_DENSITY,
                     dt_max=DEFAULT_STEP, standing=False):
    """The RK4 step in s by the rule of ``cw_ros.vehicles.integration_step``.

    As ``road_vehicle.integration_step``: the kernel's right-hand side linearised at rest.
    """
    rhs = rest_rhs(vehicle, speed, friction, alpha_w, driver, air_density, standing)
    return stable_step(rhs, N_STATES, dt_max)


def simulate(vehicle, speed, friction, alpha_w, winds, dt_in, duration, driver=None,
             car_factors=None, trailer_factors=None, dt=None, record_every=0,
             air_density=AIR_DENSITY, durations=None, stop=None, acceleration=0.0, onset=0.0,
             standing=False):
    """Integrate a batch of samples in parallel (numba, fixed-step RK4).

    Parameters as ``road_vehicle.simulate`` (no road irregularity: the reduced vertical
    model has no unsprung masses; ``acceleration``, ``onset`` and ``standing`` likewise,
    module notes); factors per sample for car and trailer, shape (n, 6); ``dt`` default
    ``integration_step`` at the record's slowest speed.

    Returns
    -------
    performance : ndarray, shape (n, 7)
        Columns ``PERFORMANCE``: the trailer's front and rear axle minimum load ratios, the
        larger of car's and trailer's ``max |y|`` and of their ``max |heading|``, the side
        forces over the friction available, then the car's two axle load ratios.  Standing:
        the largest axle's held force over its friction, and ``STANDING_DRIFT`` times it in
        place of ``max |y|``.
    history : ndarray (n, n_rec, 17) or None
        Columns ``HISTORY`` (``speed``: the car's ``v(t)``).
    """
    driver = driver_for(driver, standing)
    if dt is None:
        check_acceleration(acceleration, onset)
        dt = integration_step(vehicle, slowest_speed(speed, acceleration, onset, duration),
                              friction, alpha_w, driver, air_density, standing=standing)
    winds = check_wind_batch(winds, dt_in, duration, dt, 0.005)
    n = winds.shape[0]
    cf = np.ones((n, 6)) if car_factors is None else np.asarray(car_factors, dtype=float)
    tf = np.ones((n, 6)) if trailer_factors is None else np.asarray(trailer_factors,
                                                                    dtype=float)
    for name, f in (("car_factors", cf), ("trailer_factors", tf)):
        if f.shape != (n, 6):
            raise ValueError(f"{name} must have shape ({n}, 6), got {f.shape}")
    params = np.stack([vehicle.as_array(speed, friction, alpha_w, cf[i], tf[i], air_density,
                                        acceleration, onset, standing) for i in range(n)])
    n_steps = int(round(duration / dt))
    steps, stop = sample_steps(n, duration, dt, durations, stop)
    record_every = int(record_every)
    n_rec = n_steps // record_every + 1 if record_every > 0 else 0
    hist = np.zeros((n, n_rec, len(HISTORY)))
    perf = np.zeros((n, len(PERFORMANCE)))
    _simulate_batch(params, driver.as_array(), winds, float(dt_in), float(dt), steps, stop,
                    record_every, hist, perf)
    return perf, (hist if record_every > 0 else None)


def _plain_python(dispatcher):
    """A numba dispatcher's function as plain Python, its numba callees rebound likewise.

    So that nothing of the reference right-hand side runs compiled.
    """
    from cw_ros.vehicles import tyres
    names = {"_unit_aero": _unit_aero, "_unit_tyres": _unit_tyres, "_unit_loads": _unit_loads,
             "_standing_rhs": _standing_rhs, "_held_axles": _held_axles, "_interp": _interp,
             "dugoff_lateral_tan": tyres.dugoff_lateral_tan,
             "_speed_at": _speed_at, "_solve_in_place": _solve_in_place,
             "_hitch_solve": _hitch_solve}
    namespace = dict(globals())
    for name, f in names.items():
        namespace[name] = types.FunctionType(f.py_func.__code__, namespace, name)
    return types.FunctionType(dispatcher.py_func.__code__, namespace, "_rhs_python")


def _python_call(p, gains, wind, dt_in):
    rhs = _plain_python(_rhs)
    fz_c, fz_t, rec, work = np.empty(4), np.empty(4), np.empty(N_REC), np.empty(20)
    a, b = np.empty((10, 10)), np.empty(10)

    def call(t, x):
        dx = np.empty(N_STATES)
        rhs(t, np.asarray(x, dtype=float), p, gains, wind, dt_in, dx, fz_c, fz_t, rec, work,
            a, b)
        return dx, fz_c.copy(), fz_t.copy()
    return call


def reference_rhs(vehicle, speed, friction, alpha_w, driver, wind_samples, dt_in,
                  air_density=AIR_DENSITY, acceleration=0.0, onset=0.0):
    """``f(t, x)`` for ``solve_ivp``: the kernel's right-hand side run as plain Python.

    Every numba function it calls is rebound to its plain-Python form, so this is the same
    equations with nothing compiled (slow; for the tests and the benchmark's baseline).
    """
    p = vehicle.as_array(speed, friction, alpha_w, air_density=air_density,
                         acceleration=acceleration, onset=onset)
    call = _python_call(p, driver.as_array(), np.asarray(wind_samples, dtype=float), dt_in)
    return lambda t, x: call(t, x)[0]


def reference_wheel_loads(vehicle, speed, friction, alpha_w, driver, wind_samples, dt_in, t,
                          x):
    """Wheel loads (8, n) of car then trailer at times ``t`` and states ``x`` (13, n)."""
    p = vehicle.as_array(speed, friction, alpha_w)
    call = _python_call(p, driver.as_array(), np.asarray(wind_samples, dtype=float), dt_in)
    out = np.empty((8, len(t)))
    for k, tk in enumerate(t):
        _, out[:4, k], out[4:, k] = call(tk, x[:, k])
    return out
