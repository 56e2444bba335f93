"""Two-axle, four-wheel road vehicle in gusty crosswind (dissertation section 4.1.1-4.1.4).

Degrees of freedom (21 states): lateral position ``y`` on the road and yaw angle ``psi``; body
lateral velocity ``v`` and yaw rate ``r`` (eq. 4.10, 4.12, 4.16); sprung-mass roll ``phi``,
heave ``z_s`` and pitch ``theta`` with their rates (eq. 4.1-4.8); four unsprung heaves ``z_u``
with their rates (eq. 4.5); the driver's two integrators and its derivative filter (eq.
4.25-4.27, ``cw_ros.vehicles.driver``).  Tyres: Dugoff (eq. 4.21-4.24,
``cw_ros.vehicles.tyres``) on the four wheels with the normal loads of the vertical model, so
the friction limit falls on the unloaded windward wheels first.

Axes and signs: ``x`` forward, ``y`` to the left, ``z`` up.  The wind blows from the right
(windward: right wheels ``rf``, ``rr``; lee: left), so side force, rolling moment, ``y``, ``phi``
(body leaning to the left) and the yawing moment (nose to the left) are positive towards the
lee, as in figure 4.13 (leeward left, windward right).  ``theta`` is positive front down, as in
eq. 4.4.  Vertical coordinates are deviations from the static equilibrium; the wheel loads are
``F_z = F_z0 + K_t (z_r - z_u)``, clipped at zero (a lifted wheel).

Derived where the dissertation's equations are garbled or leave out a term:

- Roll (eq. 4.7 prints only the suspension forces and ``M_wx``): the sprung mass rolls about an
  axis on the road surface (the roll centre at road level, an assumption), with the inertial
  coupling to the lateral motion and the overturning moment of the displaced centre of gravity::

      m (v' + r V) + m_s h phi''                 = sum F_y + F_S                  (4.12)
      m_s h (v' + r V) + (I_xx + m_s h^2) phi''  = M_x + m_s g h phi - M_susp      (4.7, derived)

  ``M_x`` is the aerodynamic rolling moment about the road-surface centreline (the axis of
  ``cw_ros.aero.coefficients``, so the lift's lever is not added twice), ``h`` the sprung
  centre of gravity's height, ``M_susp = T/2 (F_s,lf - F_s,rf + F_s,lr - F_s,rr)``.  In a steady
  crosswind the windward wheel load is therefore ``(m g - F_L)/2 - (M_x + m_s g h phi)/T`` per
  side: the rigid quasi-static balance plus the roll-compliance term
  (``cw_ros.vehicles.failure_modes.quasi_static_axle_loads`` gives both).
- Pitch (eq. 4.8) uses the aerodynamic pitching moment about the road-level transverse axis
  under the centre of gravity; at constant speed the drive force at the road balances the drag,
  so the drag's lever is exactly that axis's.
- Longitudinal motion and wheel spin (eq. 4.9, 4.11, 4.17, 4.20) are *left out*: the speed
  ``V`` is prescribed, constant by default (the driver holds the throttle; the dissertation's
  road runs keep ``v0``) or with a constant acceleration (below), the tyres roll freely
  (``S = 0`` in eq. 4.21-4.24) and carry lateral force only.  This removes the stiff
  wheel-spin mode; it leaves out the small loss of lateral grip under traction or braking.
- The unsprung masses' own lateral inertia and the tyre lateral relaxation are neglected.
- The yawing moment of the side force about the centre of gravity uses the mid-length over the
  middle of the wheelbase (no overhangs in the tables): ``M_z,cg = M_z,mid - (l_r - l_f)/2 F_S``.
- Eq. 4.16's yaw moment is written with each wheel's position ``(x_i, y_i)``:
  ``I_zz r' = sum (x_i F_y,i - y_i F_x,i) + M_z`` (the printed matrix has sign slips).

Acceleration and braking (issue 10; section 3.1.1, eq. 3.6-3.8)
----------------------------------------------------------------
``simulate(acceleration=a_c, onset=t_g)`` prescribes ``V(t) = v0`` up to ``t_g`` and
``v0 + a_c (t - t_g)`` from it (eq. 3.6 with its time origin at ``t_g``; the limit state puts it
at the gust's onset, as the rail one does), held at 1 or 70 m/s (the model's range) once it
gets there.  Everything that uses ``V`` follows ``V(t)``: the relative wind and so the six loads
(eq. 3.6-3.8 into 3.45-3.46, recorded as ``v_res``, ``beta_w``), the kinematics ``y'`` and the
lateral balance ``m (v' + r V(t))``, the tyres' slip angles.  Added for ``a_c != 0``: the sprung
mass's inertia ``- m_s h a_c`` in the pitch balance (eq. 4.8; the drive or brake forces act at
road level, the pitch axis here), which moves load to the front axle under braking and to the
rear under acceleration, about ``m_s h |a_c| / L`` in all.  Left out (assumptions): the tyres'
longitudinal force ``m a_c`` + drag does not take friction from the lateral force (no friction
ellipse; at ``|a_c| = 1 m/s^2`` it is about ``0.1 g`` of the ``mu g`` = 0.9 g dry, 0.5 g wet
available, so sideslip in the wet is somewhat understated under braking and acceleration
alike), no drive-line or brake dynamics.  The driver (eq. 4.25-4.27) keeps the gains of
section 4.1.4 at every speed and steers only: it neither brakes nor lifts in a gust (as the
dissertation's road runs, section 7.3: "no braking"); its course error ``psi + atan(v / V)``
uses ``V(t)``.  ``a_c = 0`` takes exactly the constant-speed path (``_speed_at`` returns
``v0`` and a zero rate), bit for bit the results of before.

Standing vehicle (issue 10; not in the dissertation, whose road runs all drive)
-------------------------------------------------------------------------------
``simulate(standing=True)`` is a vehicle held on its brakes (traffic stopped in a queue on a
crossing): ``V = 0``, no driver, the relative wind the wind itself (eq. 3.1-3.5 with
``V = 0``: the yaw angle of the wind is ``pi/2 - alpha_w``, the side force's largest at
``alpha_w = 0``).  The braked tyres hold the body laterally and in yaw until they slide, so
``v`` and ``r`` stay 0 (``y`` and ``psi`` too); the body rolls, heaves and pitches on its
springs as when driving, with the roll balance of eq. 4.7 alone (no lateral acceleration
term).  The tyres' lateral forces are then the reactions of eq. 4.12 and 4.16:
``F_f + F_r = m_s h phi'' - F_S`` and ``l_f F_f - l_r F_r + M_z = 0``.  Sliding starts where
an axle's share exceeds its friction, ``|F_axle| > mu (F_z,l + F_z,r)`` on that axle: the
performance column ``max_tyre_utilisation`` holds the larger of the two axles' ratios, and the
drift column holds ``STANDING_DRIFT`` times it, so eq. 5.2's ``g`` (``failure_modes``) is 0
exactly at the onset of sliding.  The sample stops there, failed: once it slides the held
model no longer applies, and a sliding vehicle is not safe whatever distance it then
travels.  Overturning is eq. 5.3 on the wheel loads, as when driving.  Assumptions: brakes on
all four wheels, the friction coefficient the same for sliding as for rolling (``mu``), no
tyre lateral compliance (the tyres' sideways deflection of a few mm is neglected); the onset of
sliding taken as failure (conservative for a short gust, which may move the vehicle less than
0.5 m).  Why not the driving model at a crawl: its driver's course-angle loop gain grows as
``1 / V`` (``cw_ros.vehicles.integration_step``), so at 1 m/s it steers against a gust within
milliseconds, as no driver does; without the driver a creeping vehicle weathercocks and
drifts off its lane (0.89 of the car's samples at alpha_w = 60 deg, dry, u0 = 30 m/s), which a
braked one does not.

Wind input (``u`` at the reference height, see *The height of u0* below) enters through the
relative wind of eq. 3.1-3.5 with the vehicle's own heading and lateral velocity, and the six
quasi-steady loads of eq. 3.45-3.46 (no admittance: conservative for short gusts).

The height of u0 (issue 9, item 8)
----------------------------------
The dissertation never states the height of its ``u0`` ("a referent height", section 2.1.1;
"a reference height z", section 6.1 eq. 6.6, no value).  Its only quantitative anchors are
read off figures 7.8-7.12 (e.g. the car at 60 km/h, ``P_G = 1e-2``: 28 m/s dry, 21 m/s wet) and
those come from a vehicle model whose loads are ``1/2 rho A C V_res^2`` with ``V_res`` built from
``u0`` directly (eq. 3.1-3.5, 3.45): the model applies ``u0`` *as the wind at the vehicle*,
with no profile between.  The reading consistent with the equations is therefore: ``u0`` is
the wind at the height where the vehicle's loads are referred, the class's reference height
``h_ref`` (car 1.5 m ... truck 4.0 m), the convention this module and the surfaces use.  A
10-m anemometer's mean must then be brought down by the log law before the look-up: over open
country (``z0 = 0.05 m``) ``u(1.5 m)/u(10 m) = ln(30)/ln(200) = 0.64`` and
``u(4 m)/u(10 m) = ln(80)/ln(200) = 0.83``, which is why the live thresholds read at 10 m are
about 1/0.64 = 1.56 (car) to 1.2 (truck) times the dissertation's figures.  Eq. 6.6 supports
this reading: chapter 6 converts the 10-m wind "to a reference height z" by the log law before
it enters the model, and eq. 2.76's ``sigma_u' = u0 / ln(z/z0)`` is the turbulence at the height
of ``u0``.  The anchors under this convention (``python -m cw_ros.vehicles.ranking`` machinery:
single 1-cos gust of 4 s, half-normal amplitude of eq. 2.74-2.76 at 1.5 m, driver on, nominal
coefficients): the car at 60 km/h reaches ``P_G = 1e-2`` at ``u0`` = 23.8 m/s dry and 18.4 m/s
wet at 1.5 m, against 28 and 21 m/s in the text on figure 7.11 (15 % and 13 % below, the
dry/wet ratio 1.30 against 1.33).  Read as 10-m means the same results would be 37.0 and
28.6 m/s, 32 % and 36 % above the dissertation: the reference-height reading is the closer.
Recommendation: keep ``u0`` at the class reference height everywhere, say so in the surface
metadata, and convert the 10-m mean with the site's roughness (the engine does this today).

Validity: straight, flat road; ``V >= 1 m/s`` driving, or standing (above); small roll and
pitch; wind angle ``alpha_w`` in ``[-pi/2, pi/2]`` with ``u >= 0``; steady tyres; no braking
by the driver, no stability control (as the dissertation, section 7.3); a prescribed constant
acceleration or deceleration where asked (above).
"""

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from cw_ros.aero.coefficients import coefficients_for
from cw_ros.vehicles.driver import DERIVATIVE_FILTER, STEER_LIMIT, PIDDriver
from cw_ros.vehicles.integration_step import stable_step
from cw_ros.vehicles.tyres import dugoff_forces, dugoff_lateral_tan

GRAVITY = 9.80665       # m/s^2, standard gravity
AIR_DENSITY = 1.225     # kg/m^3, ISA sea level
FRICTION = {"dry": 0.9, "wet": 0.5}   # section 4.1, after [48]
SPEED_MIN, SPEED_MAX = 1.0, 70.0      # m/s, the speeds the model is valid for (_check_case)
N_STATES = 21
WHEELS = ("lf", "rf", "lr", "rr")
# wheel order lf, rf, lr, rr: longitudinal sign (+1 front, -1 rear) and lateral sign (+1 left)
_FRONT = np.array([1.0, 1.0, 0.0, 0.0])
_LEFT = np.array([1.0, -1.0, 1.0, -1.0])

# indices of the parameter vector the kernels take
(P_M, P_MS, P_LF, P_LR, P_T, P_H, P_IX, P_IY, P_IZ, P_KSF, P_KSR, P_CSF, P_CSR, P_CAF, P_CAR,
 P_MUF, P_MUR, P_KTF, P_KTR, P_KR, P_AREA, P_HREF, P_LREF, P_CS90, P_CSB, P_CL0, P_CL90,
 P_CMX90, P_CMXB, P_CMY0, P_CMY90, P_CMZ45, P_CD0, P_RHO, P_V, P_MU, P_ALPHA, P_FS, P_FL,
 P_FMX, P_FMY, P_FMZ, P_FD, P_AC, P_TA, P_STAND, P_SIN_ALPHA, P_COS_ALPHA) = range(48)
N_PARAMS = 48
# state indices
(S_Y, S_PSI, S_V, S_R, S_PHI, S_PHID, S_ZS, S_ZSD, S_TH, S_THD) = range(10)
S_ZU, S_ZUD, S_IY, S_IPSI, S_PSIF = 10, 14, 18, 19, 20


@dataclass(frozen=True)
class RoadVehicle:
    """The parameters of one road vehicle class for the dynamic model (SI units).

    Build with ``from_catalogue``; ``as_array`` packs them (with the wind and road case) for
    the kernels.  ``coefficients`` is the class's ``CoefficientSet`` (six components).
    """

    vehicle_class: str
    mass: float
    sprung_mass: float
    cg_to_front_axle: float
    cg_to_rear_axle: float
    track_width: float
    cg_height: float
    roll_inertia: float
    pitch_inertia: float
    yaw_inertia: float
    spring_front: float
    spring_rear: float
    damping_front: float
    damping_rear: float
    cornering_front: float
    cornering_rear: float
    unsprung_front: float
    unsprung_rear: float
    tyre_front: float
    tyre_rear: float
    adhesion_reduction: float
    coefficients: object

    @classmethod
    def from_catalogue(cls, vehicle, coefficients=None):
        """From a catalogue ``Vehicle`` of kind road with a single body (not the trailers)."""
        if vehicle.kind != "road" or vehicle.exposed_unit != "body":
            raise ValueError(f"{vehicle.vehicle_class}: the two-axle model needs a single-body "
                             f"road vehicle (kind road, exposed_unit body)")
        missing = vehicle.missing_dynamic_parameters()
        if missing:
            raise ValueError(f"{vehicle.path}: parameters {', '.join(missing)} missing for the "
                             "dynamic road model")
        p = vehicle.parameters
        if coefficients is None:
            coefficients = coefficients_for(vehicle.vehicle_class)
        if not coefficients.has_six_components:
            raise ValueError(f"{vehicle.vehicle_class}: coefficients need all six components")
        return cls(vehicle.vehicle_class, p["mass"], p["sprung_mass"], p["cg_to_front_axle"],
                   p["cg_to_rear_axle"], p["track_width"], p["cg_height"],
                   p["sprung_roll_inertia"], p["pitch_inertia"], p["yaw_inertia"],
                   p["spring_stiffness_front"], p["spring_stiffness_rear"], p["damping_front"],
                   p["damping_rear"], p["cornering_stiffness_front"],
                   p["cornering_stiffness_rear"], p["unsprung_mass_front"],
                   p["unsprung_mass_rear"], p["tyre_vertical_stiffness_front"],
                   p["tyre_vertical_stiffness_rear"], p["dugoff_adhesion_reduction"],
                   coefficients)

    def __post_init__(self):
        unsprung = 2.0 * (self.unsprung_front + self.unsprung_rear)
        if not self.sprung_mass + unsprung <= self.mass * (1.0 + 1e-9):
            raise ValueError(f"{self.vehicle_class}: sprung_mass + unsprung masses "
                             f"{self.sprung_mass + unsprung!r} exceed mass {self.mass!r}")

    @property
    def wheelbase(self):
        """``L = l_f + l_r`` in m."""
        return self.cg_to_front_axle + self.cg_to_rear_axle

    def static_wheel_loads(self):
        """``F_z0`` per wheel (lf, rf, lr, rr) in N.

        Sprung weight by the lever rule, unsprung weight at its wheel (the sprung centre of
        gravity at the tables' ``l_f``, ``l_r``).
        """
        lf, lr, L = self.cg_to_front_axle, self.cg_to_rear_axle, self.wheelbase
        g = GRAVITY
        front = 0.5 * self.sprung_mass * g * lr / L + self.unsprung_front * g
        rear = 0.5 * self.sprung_mass * g * lf / L + self.unsprung_rear * g
        return np.array([front, front, rear, rear])

    def as_array(self, speed, friction, alpha_w, factors=(1.0,) * 6, air_density=AIR_DENSITY,
                 acceleration=0.0, onset=0.0, standing=False):
        """Pack for the kernels; ``factors`` multiply ``(C_S, C_L, C_Mx, C_My, C_Mz, C_D)``.

        ``speed`` is ``v0``; ``acceleration`` ``a_c`` in m/s^2 from ``onset`` s
        (:func:`speed_history`); ``standing``: the braked standing vehicle (module notes;
        ``speed`` and ``acceleration`` must then be 0).
        """
        speed, friction, alpha_w = check_case(speed, friction, alpha_w, standing, acceleration)
        acceleration, onset = check_acceleration(acceleration, onset)
        c = self.coefficients
        out = np.empty(N_PARAMS)
        out[:P_AREA] = (self.mass, self.sprung_mass, self.cg_to_front_axle,
                        self.cg_to_rear_axle, self.track_width, self.cg_height,
                        self.roll_inertia, self.pitch_inertia, self.yaw_inertia,
                        self.spring_front, self.spring_rear, self.damping_front,
                        self.damping_rear, self.cornering_front, self.cornering_rear,
                        self.unsprung_front, self.unsprung_rear, self.tyre_front,
                        self.tyre_rear, self.adhesion_reduction)
        out[P_AREA:P_RHO] = (c.reference_area, c.reference_height, c.reference_length,
                             c.side_force.at_90, c.side_force.shape, c.lift.shape,
                             c.lift.at_90, c.rolling_moment.at_90, c.rolling_moment.shape,
                             c.pitching_moment.shape, c.pitching_moment.at_90,
                             c.yawing_moment.at_90, c.drag.at_90)
        out[P_RHO:P_FS] = (air_density, speed, friction, alpha_w)
        f = np.asarray(factors, dtype=float)
        if f.shape != (6,) or np.any(~np.isfinite(f)) or np.any(f < 0.0):
            raise ValueError(f"factors must be 6 finite values >= 0, got {factors!r}")
        out[P_FS:P_AC] = f
        out[P_AC] = acceleration
        out[P_TA] = onset
        out[P_STAND] = 1.0 if standing else 0.0
        out[P_SIN_ALPHA] = math.sin(alpha_w)        # once per run, not per evaluation
        out[P_COS_ALPHA] = math.cos(alpha_w)
        return out


def _check_case(speed, friction, alpha_w):
    speed, friction, alpha_w = float(speed), float(friction), float(alpha_w)
    if not (math.isfinite(speed) and 1.0 <= speed <= 70.0):
        raise ValueError(f"speed must be in [1, 70] m/s, got {speed!r}")
    if not (math.isfinite(friction) and 0.05 <= friction <= 1.5):
        raise ValueError(f"friction must be in [0.05, 1.5], got {friction!r}")
    if not (math.isfinite(alpha_w) and abs(alpha_w) <= 0.5 * math.pi + 1e-12):
        raise ValueError(f"alpha_w must be in [-pi/2, pi/2] rad, got {alpha_w!r}")
    return speed, friction, alpha_w


def check_case(speed, friction, alpha_w, standing=False, acceleration=0.0):
    """``(speed, friction, alpha_w)`` checked for a kernel, or ValueError.

    Driving: ``speed`` in [1, 70] m/s (``_check_case``).  ``standing`` (the held vehicles of
    both road kernels): ``speed`` and ``acceleration`` must be 0, and the speed returned is 0.
    """
    if not standing:
        return _check_case(speed, friction, alpha_w)
    if float(speed) != 0.0 or float(acceleration) != 0.0:
        raise ValueError(f"a standing vehicle has speed 0 and acceleration 0, got "
                         f"{speed!r} m/s and {acceleration!r} m/s^2")
    _, friction, alpha_w = _check_case(SPEED_MIN, friction, alpha_w)
    return 0.0, friction, alpha_w


def driver_for(driver, standing):
    """The driver of a run: ``driver``, or by default the PID driver (off when ``standing``).

    ValueError for a standing vehicle given an active driver.
    """
    if driver is None:
        driver = PIDDriver(enabled=not standing)
    if standing and driver.enabled:
        raise ValueError("driver: a standing vehicle is not steered; pass none or "
                         "PIDDriver(enabled=False)")
    return driver


def check_acceleration(acceleration, onset):
    """``a_c`` in [-5, 5] m/s^2 and its onset time (s, finite, >= 0), or ValueError."""
    acceleration, onset = float(acceleration), float(onset)
    if not (math.isfinite(acceleration) and abs(acceleration) <= 5.0):
        raise ValueError(f"acceleration must be in [-5, 5] m/s^2, got {acceleration!r}")
    if not (math.isfinite(onset) and onset >= 0.0):
        raise ValueError(f"onset must be finite and >= 0 s, got {onset!r}")
    return acceleration, onset


def speed_history(t, v0, acceleration=0.0, onset=0.0):
    """``v(t)`` in m/s as the kernels apply it (eq. 3.6 from ``onset``), plain numpy.

    ``v0`` up to ``onset``, then ``v0 + a_c (t - onset)``, held in ``[SPEED_MIN, SPEED_MAX]``
    (the model's validity) once it reaches a bound.  Written apart from the kernel's
    ``_speed_at`` for the tests and for the frozen turbulence path of the limit state.
    """
    t = np.asarray(t, dtype=float)
    v = float(v0) + float(acceleration) * np.maximum(t - float(onset), 0.0)
    return np.clip(v, SPEED_MIN, SPEED_MAX) if acceleration != 0.0 else np.full(t.shape,
                                                                                float(v0))


# ---------------------------------------------------------------------------------------------
# plain-Python reference right-hand side (for scipy.integrate.solve_ivp in the tests)


def reference_rhs(vehicle, speed, friction, alpha_w, driver, wind, road=None,
                  factors=(1.0,) * 6, air_density=AIR_DENSITY, acceleration=0.0, onset=0.0):
    """Right-hand side ``f(t, x)`` of the model in plain numpy, for ``solve_ivp``.

    ``wind(t)`` gives the total wind speed at the reference height in m/s; ``road(t)`` the
    road heights under the four wheels (lf, rf, lr, rr) in m (default flat); ``speed`` is
    ``v0``, ``acceleration`` and ``onset`` as :func:`speed_history`.  Written from the
    equations in the module docstring independently of the numba kernel; slow.
    """
    v0, friction, alpha_w = _check_case(speed, friction, alpha_w)
    acceleration, onset = check_acceleration(acceleration, onset)
    veh = vehicle
    c = veh.coefficients
    gains = driver.as_array()
    f_s, f_l, f_mx, f_my, f_mz, f_d = (float(x) for x in factors)
    lf, lr, T, h = veh.cg_to_front_axle, veh.cg_to_rear_axle, veh.track_width, veh.cg_height
    m, ms = veh.mass, veh.sprung_mass
    x_w = np.array([lf, lf, -lr, -lr])
    y_w = 0.5 * T * _LEFT
    k_s = np.array([veh.spring_front] * 2 + [veh.spring_rear] * 2)
    c_s = np.array([veh.damping_front] * 2 + [veh.damping_rear] * 2)
    k_t = np.array([veh.tyre_front] * 2 + [veh.tyre_rear] * 2)
    m_u = np.array([veh.unsprung_front] * 2 + [veh.unsprung_rear] * 2)
    c_a = np.array([veh.cornering_front] * 2 + [veh.cornering_rear] * 2)
    fz0 = veh.static_wheel_loads()

    def rhs(t, x):
        y, psi, v, r, phi, phid, zs, zsd, th, thd = x[:10]
        zu, zud = x[S_ZU:S_ZU + 4], x[S_ZUD:S_ZUD + 4]
        # prescribed v(t) (eq. 3.6) and its rate, 0 where v(t) is held at a bound
        speed = float(speed_history(t, v0, acceleration, onset))
        a_x = acceleration if (t > onset and SPEED_MIN < speed < SPEED_MAX) else 0.0
        ydot = speed * math.sin(psi) + v * math.cos(psi)
        course = psi + math.atan2(v, speed)
        delta = 0.0
        if gains[6] != 0.0:
            rate = (course - x[S_PSIF]) / DERIVATIVE_FILTER
            d = (gains[0] * y + gains[1] * x[S_IY] + gains[2] * ydot + gains[3] * course
                 + gains[4] * x[S_IPSI] + gains[5] * rate)
            delta = min(max(-d, -STEER_LIMIT), STEER_LIMIT)
        # relative wind in body axes (eq. 3.1-3.5 with the vehicle's heading and drift)
        u = float(wind(t))
        wx, wy = -u * math.sin(alpha_w), u * math.cos(alpha_w)
        vx_g = speed * math.cos(psi) - v * math.sin(psi)
        vy_g = speed * math.sin(psi) + v * math.cos(psi)
        ax, ay = wx - vx_g, wy - vy_g
        a_long = ax * math.cos(psi) + ay * math.sin(psi)
        a_lat = -ax * math.sin(psi) + ay * math.cos(psi)
        beta = math.atan2(a_lat, -a_long)
        v_res = math.hypot(a_long, a_lat)
        drag, side, lift, m_x, m_y, m_z = c.loads(v_res, abs(beta), air_density)
        sgn = 1.0 if beta >= 0.0 else -1.0
        side, m_x, m_z = sgn * f_s * side, sgn * f_mx * m_x, sgn * f_mz * m_z
        lift, m_y = f_l * lift, f_my * m_y
        m_z = m_z - 0.5 * (lr - lf) * side        # about the centre of gravity
        # suspension (eq. 4.2, 4.4 with phi positive leaning left)
        zsc = zs - x_w * th - y_w * phi
        zscd = zsd - x_w * thd - y_w * phid
        fs = k_s * (zu - zsc) + c_s * (zud - zscd)
        zr = np.zeros(4) if road is None else np.asarray(road(t), dtype=float)
        fz = np.maximum(fz0 + k_t * (zr - zu), 0.0)
        # tyres: Dugoff, free rolling
        steer = delta * _FRONT
        ux = speed - y_w * r
        uy = v + x_w * r
        alpha = steer - np.arctan2(uy, ux)
        u_wx = ux * np.cos(steer) + uy * np.sin(steer)
        _, fyw = dugoff_forces(np.zeros(4), alpha, fz, friction, 0.0, c_a, u_wx,
                               veh.adhesion_reduction)
        fx_b = -fyw * np.sin(steer)
        fy_b = fyw * np.cos(steer)
        m_susp = 0.5 * T * (fs[0] - fs[1] + fs[2] - fs[3])
        # lateral and roll (derived form of eq. 4.7, 4.12): 2x2 mass matrix
        a11, a12, a21, a22 = m, ms * h, ms * h, veh.roll_inertia + ms * h * h
        b1 = fy_b.sum() + side - m * r * speed
        b2 = m_x + ms * GRAVITY * h * phi - m_susp - ms * h * r * speed
        det = a11 * a22 - a12 * a21
        vdot = (a22 * b1 - a12 * b2) / det
        phidd = (a11 * b2 - a21 * b1) / det
        rdot = (np.sum(x_w * fy_b - y_w * fx_b) + m_z) / veh.yaw_inertia
        zsdd = (fs.sum() + lift) / ms
        # the inertia of the sprung mass under a_x (longitudinal forces at road level)
        thdd = (m_y - lf * (fs[0] + fs[1]) + lr * (fs[2] + fs[3])
                - ms * h * a_x) / veh.pitch_inertia
        zudd = (-fs + (fz - fz0)) / m_u
        out = np.empty(N_STATES)
        out[:10] = (ydot, r, vdot, rdot, phid, phidd, zsd, zsdd, thd, thdd)
        out[S_ZU:S_ZU + 4] = zud
        out[S_ZUD:S_ZUD + 4] = zudd
        out[S_IY] = y
        out[S_IPSI] = course
        out[S_PSIF] = (course - x[S_PSIF]) / DERIVATIVE_FILTER
        return out

    return rhs


def reference_wheel_loads(vehicle, x, road_heights=None):
    """Wheel loads (lf, rf, lr, rr) in N from states ``x`` (shape (21,) or (21, n))."""
    x = np.asarray(x, dtype=float)
    zu = x[S_ZU:S_ZU + 4]
    k_t = np.array([vehicle.tyre_front] * 2 + [vehicle.tyre_rear] * 2)
    fz0 = vehicle.static_wheel_loads()
    zr = 0.0 if road_heights is None else np.asarray(road_heights)
    shape = (4,) + (1,) * (zu.ndim - 1)
    return np.maximum(fz0.reshape(shape) + k_t.reshape(shape) * (zr - zu), 0.0)


# ---------------------------------------------------------------------------------------------
# numba kernel


@njit(cache=True)
def _interp(series, t, dt):
    """Linear interpolation of a series sampled at ``k dt``; held at the ends."""
    s = t / dt
    if s <= 0.0:
        return series[0]
    k = int(s)
    n = series.shape[0]
    if k >= n - 1:
        return series[n - 1]
    w = s - k
    return (1.0 - w) * series[k] + w * series[k + 1]


@njit(cache=True)
def _speed_at(t, v0, a, onset):
    """``v(t)`` and ``dv/dt`` (eq. 3.6 from ``onset``; ``speed_history``).

    With ``a = 0`` exactly ``v0`` and 0, so a constant-speed run is unchanged bit for bit.
    """
    if a == 0.0 or t <= onset:
        return v0, 0.0
    v = v0 + a * (t - onset)
    if v <= SPEED_MIN:
        return SPEED_MIN, 0.0
    if v >= SPEED_MAX:
        return SPEED_MAX, 0.0
    return v, a


@njit(cache=True)
def _rhs(t, x, p, gains, wind, road, dt_in, out, loads, fz):
    """The model's right-hand side, written into ``out``.

    Also writes the aerodynamic loads (``loads`` = F_S, F_L, M_x, M_y, M_z(cg), u, v(t),
    V_res^2, beta_w) and the wheel loads ``fz`` for the recorder; returns the steering angle.
    """
    speed, a_x = _speed_at(t, p[P_V], p[P_AC], p[P_TA])
    lf, lr, T, h = p[P_LF], p[P_LR], p[P_T], p[P_H]
    m, ms = p[P_M], p[P_MS]
    psi, v, r, phi = x[S_PSI], x[S_V], x[S_R], x[S_PHI]
    cps, sps = math.cos(psi), math.sin(psi)
    ydot = speed * sps + v * cps
    course = psi + math.atan2(v, speed)
    delta = 0.0
    if gains[6] != 0.0:
        rate = (course - x[S_PSIF]) / DERIVATIVE_FILTER
        d = (gains[0] * x[S_Y] + gains[1] * x[S_IY] + gains[2] * ydot + gains[3] * course
             + gains[4] * x[S_IPSI] + gains[5] * rate)
        delta = min(max(-d, -STEER_LIMIT), STEER_LIMIT)
    u = _interp(wind, t, dt_in)
    ax = -u * p[P_SIN_ALPHA] - (speed * cps - v * sps)
    ay = u * p[P_COS_ALPHA] - (speed * sps + v * cps)
    a_long = ax * cps + ay * sps
    a_lat = -ax * sps + ay * cps
    beta = math.atan2(a_lat, -a_long)
    a2 = a_long * a_long + a_lat * a_lat
    qa = 0.5 * p[P_RHO] * a2 * p[P_AREA]
    # the folded angle pf of beta in [0, pi/2] (_fold) by its sine and cosine, from the
    # relative wind's components: sin pf = |sin beta|, cos pf = |cos beta|
    a_abs = math.sqrt(a2)
    sin_pf = abs(a_lat) / a_abs if a2 > 0.0 else 0.0
    cos_pf = abs(a_long) / a_abs if a2 > 0.0 else 1.0
    sin2pf = 2.0 * sin_pf * cos_pf
    sp2 = sin_pf * sin_pf
    sgn = 1.0 if beta >= 0.0 else -1.0
    side = sgn * p[P_FS] * qa * p[P_CS90] * sin_pf * (1.0 + p[P_CSB] * sin2pf)
    lift = p[P_FL] * qa * (p[P_CL0] + (p[P_CL90] - p[P_CL0]) * sp2)
    m_x = sgn * p[P_FMX] * qa * p[P_HREF] * p[P_CMX90] * sin_pf * (1.0 + p[P_CMXB] * sin2pf)
    m_y = p[P_FMY] * qa * p[P_HREF] * (p[P_CMY0] + (p[P_CMY90] - p[P_CMY0]) * sp2)
    # sin(2 |beta|) = 2 sin|beta| cos(beta), cos(beta) = -a_long / |a|
    m_z = (sgn * p[P_FMZ] * qa * p[P_LREF] * p[P_CMZ45] * 2.0 * sin_pf
           * (-a_long / a_abs if a2 > 0.0 else 1.0))
    m_z -= 0.5 * (lr - lf) * side
    standing = p[P_STAND] != 0.0
    c_delta, s_delta = (math.cos(delta), math.sin(delta)) if delta != 0.0 else (1.0, 0.0)
    m_susp = 0.0
    sum_fs_front = 0.0
    sum_fs_rear = 0.0
    sum_fs = 0.0
    sum_fy = 0.0
    yaw_moment = m_z
    for i in range(4):
        front = i < 2
        xw = lf if front else -lr
        yw = 0.5 * T if (i % 2 == 0) else -0.5 * T
        ks = p[P_KSF] if front else p[P_KSR]
        cs = p[P_CSF] if front else p[P_CSR]
        kt = p[P_KTF] if front else p[P_KTR]
        mu_i = p[P_MUF] if front else p[P_MUR]
        ca = p[P_CAF] if front else p[P_CAR]
        fz0 = (0.5 * ms * GRAVITY * (lr if front else lf) / (lf + lr)
               + mu_i * GRAVITY)
        zsc = x[S_ZS] - xw * x[S_TH] - yw * phi
        zscd = x[S_ZSD] - xw * x[S_THD] - yw * x[S_PHID]
        fs = ks * (x[S_ZU + i] - zsc) + cs * (x[S_ZUD + i] - zscd)
        zr = road[i] if road.shape[0] == 4 else 0.0
        load = fz0 + kt * (zr - x[S_ZU + i])
        if load < 0.0:
            load = 0.0
        fz[i] = load
        if not standing:
            c_st, s_st = (c_delta, s_delta) if front else (1.0, 0.0)
            ux = speed - yw * r
            uy = v + xw * r
            u_wx = ux * c_st + uy * s_st
            if u_wx > 0.0:
                # tan(steer - atan2(uy, ux)) from the wheel's velocity in its own plane
                tan_a = (ux * s_st - uy * c_st) / u_wx
            else:
                tan_a = math.tan((delta if front else 0.0) - math.atan2(uy, ux))
            fyw = dugoff_lateral_tan(tan_a, load, p[P_MU], ca, u_wx, p[P_KR])
            fxb = -fyw * s_st
            fyb = fyw * c_st
            sum_fy += fyb
            yaw_moment += xw * fyb - yw * fxb
        sum_fs += fs
        if front:
            sum_fs_front += fs
        else:
            sum_fs_rear += fs
        m_susp += (0.5 * T if i % 2 == 0 else -0.5 * T) * fs
        out[S_ZU + i] = x[S_ZUD + i]
        out[S_ZUD + i] = (-fs + (load - fz0)) / mu_i
    a11, a12, a22 = m, ms * h, p[P_IX] + ms * h * h
    if standing:
        # braked and held by its tyres (module notes, *Standing vehicle*): v' = r' = 0, the
        # roll balance of eq. 4.7 alone, the tyres' lateral forces the reactions of eq. 4.12
        # and 4.16 (the axles' share from the yaw balance about the centre of gravity)
        phidd = (m_x + ms * GRAVITY * h * phi - m_susp) / a22
        held = a12 * phidd - side
        loads[9] = (held * lr - m_z) / (lf + lr)
        loads[10] = (held * lf + m_z) / (lf + lr)
        out[S_Y] = 0.0
        out[S_PSI] = 0.0
        out[S_V] = 0.0
        out[S_R] = 0.0
        out[S_PHI] = x[S_PHID]
        out[S_PHID] = phidd
    else:
        b1 = sum_fy + side - m * r * speed
        b2 = m_x + ms * GRAVITY * h * phi - m_susp - ms * h * r * speed
        det = a11 * a22 - a12 * a12
        out[S_Y] = ydot
        out[S_PSI] = r
        out[S_V] = (a22 * b1 - a12 * b2) / det
        out[S_R] = yaw_moment / p[P_IZ]
        out[S_PHI] = x[S_PHID]
        out[S_PHID] = (a11 * b2 - a12 * b1) / det
    out[S_ZS] = x[S_ZSD]
    out[S_ZSD] = (sum_fs + lift) / ms
    out[S_TH] = x[S_THD]
    # the sprung mass's inertia under a_x: its longitudinal forces act at road level (the
    # pitch axis of eq. 4.8 here), h below its centre of gravity; 0 at constant speed
    out[S_THD] = (m_y - lf * sum_fs_front + lr * sum_fs_rear - ms * h * a_x) / p[P_IY]
    out[S_IY] = x[S_Y]
    out[S_IPSI] = course
    out[S_PSIF] = (course - x[S_PSIF]) / DERIVATIVE_FILTER
    loads[0] = side
    loads[1] = lift
    loads[2] = m_x
    loads[3] = m_y
    loads[4] = m_z
    loads[5] = u
    loads[6] = speed
    loads[7] = a_long * a_long + a_lat * a_lat
    loads[8] = beta
    return delta


# a standing vehicle's drift column: this times its largest axle utilisation, so that eq. 5.2's
# g = LATERAL_LIMIT - max|y| (failure_modes, 0.5 m) is 0 exactly where an axle starts to slide
STANDING_DRIFT = 0.5
# validity of the small-angle model; a sample beyond it has failed and is stopped there
ROLL_VALID = 0.3      # rad body roll (both windward wheels long lifted)
YAW_VALID = 1.0       # rad (eq. 5.4's limit is 0.2)
OFFSET_VALID = 20.0   # m (eq. 5.2's limit is 0.5)

# columns of the recorded history
HISTORY = ("t", "u", "side_force", "lift", "rolling_moment", "y", "psi", "steer",
           "fz_lf", "fz_rf", "fz_lr", "fz_rr", "speed", "v_res", "beta_w")
# performance values per sample
PERFORMANCE = ("min_load_ratio_front", "min_load_ratio_rear", "max_abs_y", "max_abs_psi",
               "max_tyre_utilisation")


@njit(cache=True)
def _simulate_one(p, gains, wind, road, dt_in, dt, n_steps, stop, record_every, hist, perf):
    x = np.zeros(N_STATES)
    k1 = np.empty(N_STATES)
    k2 = np.empty(N_STATES)
    k3 = np.empty(N_STATES)
    k4 = np.empty(N_STATES)
    xt = np.empty(N_STATES)
    loads = np.zeros(11)
    fz = np.empty(4)
    zr = np.zeros(4)
    has_road = road.shape[0] == 4
    standing = p[P_STAND] != 0.0
    lf, lr, ms = p[P_LF], p[P_LR], p[P_MS]
    fz0f = 0.5 * ms * GRAVITY * lr / (lf + lr) + p[P_MUF] * GRAVITY
    fz0r = 0.5 * ms * GRAVITY * lf / (lf + lr) + p[P_MUR] * GRAVITY
    min_f = 1e300
    min_r = 1e300
    max_y = 0.0
    max_psi = 0.0
    max_util = 0.0
    n_rec = 0
    for k in range(n_steps + 1):
        t = k * dt
        # performance values and record at the step's start (loads of the current state)
        if has_road:
            for i in range(4):
                zr[i] = _interp(road[i], t, dt_in)
        delta = _rhs(t, x, p, gains, wind, zr, dt_in, k1, loads, fz)
        rf = min(fz[0], fz[1]) / fz0f
        rr = min(fz[2], fz[3]) / fz0r
        if rf < min_f:
            min_f = rf
        if rr < min_r:
            min_r = rr
        if abs(x[S_Y]) > max_y:
            max_y = abs(x[S_Y])
        if abs(x[S_PSI]) > max_psi:
            max_psi = abs(x[S_PSI])
        util = _lateral_demand(x, p, loads, fz)
        if util > max_util:
            max_util = util
        if standing:
            # sliding (an axle's tyres past friction) is the standing vehicle's drift: the
            # drift column holds LATERAL_LIMIT times the utilisation (module notes)
            max_y = max_util * STANDING_DRIFT
        if record_every > 0 and k % record_every == 0 and n_rec < hist.shape[0]:
            hist[n_rec, 0] = t
            hist[n_rec, 1] = loads[5]
            hist[n_rec, 2] = loads[0]
            hist[n_rec, 3] = loads[1]
            hist[n_rec, 4] = loads[2]
            hist[n_rec, 5] = x[S_Y]
            hist[n_rec, 6] = x[S_PSI]
            hist[n_rec, 7] = delta
            for i in range(4):
                hist[n_rec, 8 + i] = fz[i]
            hist[n_rec, 12] = loads[6]
            hist[n_rec, 13] = math.sqrt(loads[7])
            hist[n_rec, 14] = loads[8]
            n_rec += 1
        if k == n_steps:
            break
        # failed on eq. 5.2-5.4 already (``stop``): the rest cannot undo it
        if min(min_f, min_r) <= stop[0] or max_y >= stop[1] or max_psi >= stop[2]:
            break
        if standing and max_util >= 1.0:
            break      # it slides: the held model ends there, failed (drift)
        # classical RK4 step
        for j in range(N_STATES):
            xt[j] = x[j] + 0.5 * dt * k1[j]
        if has_road:
            for i in range(4):
                zr[i] = _interp(road[i], t + 0.5 * dt, dt_in)
        _rhs(t + 0.5 * dt, xt, p, gains, wind, zr, dt_in, k2, loads, fz)
        for j in range(N_STATES):
            xt[j] = x[j] + 0.5 * dt * k2[j]
        _rhs(t + 0.5 * dt, xt, p, gains, wind, zr, dt_in, k3, loads, fz)
        for j in range(N_STATES):
            xt[j] = x[j] + dt * k3[j]
        if has_road:
            for i in range(4):
                zr[i] = _interp(road[i], t + dt, dt_in)
        _rhs(t + dt, xt, p, gains, wind, zr, dt_in, k4, loads, fz)
        for j in range(N_STATES):
            x[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        # past the model's validity the vehicle has failed already: stop this sample
        if not (abs(x[S_PHI]) < ROLL_VALID and abs(x[S_PSI]) < YAW_VALID
                and abs(x[S_Y]) < OFFSET_VALID):
            if abs(x[S_Y]) > max_y or not math.isfinite(x[S_Y]):
                max_y = abs(x[S_Y]) if math.isfinite(x[S_Y]) else 1e300
            if abs(x[S_PSI]) > max_psi or not math.isfinite(x[S_PSI]):
                max_psi = abs(x[S_PSI]) if math.isfinite(x[S_PSI]) else 1e300
            if abs(x[S_PHI]) >= ROLL_VALID or not math.isfinite(x[S_PHI]):
                min_f = min(min_f, 0.0)     # rolled over: both windward wheels are off
                min_r = min(min_r, 0.0)
            break
    perf[0] = min_f
    perf[1] = min_r
    perf[2] = max_y
    perf[3] = max_psi
    perf[4] = max_util


@njit(cache=True)
def _lateral_demand(x, p, loads, fz):
    """Side force over the friction available on all four wheels, ``|F_S| / (mu sum F_z)``.

    The quasi-static sideslip utilisation (>= 1: the tyres cannot hold the vehicle).  For a
    standing vehicle the larger of its axles' held lateral force over their friction
    (``loads[9]``, ``loads[10]``, front and rear): >= 1, that axle slides.
    """
    if p[P_STAND] != 0.0:
        front = fz[0] + fz[1]
        rear = fz[2] + fz[3]
        if front <= 0.0 or rear <= 0.0:
            return 1e300
        return max(abs(loads[9]) / (p[P_MU] * front), abs(loads[10]) / (p[P_MU] * rear))
    total = fz[0] + fz[1] + fz[2] + fz[3]
    if total <= 0.0:
        return 1e300
    return abs(loads[0]) / (p[P_MU] * total)


@njit(cache=True, parallel=True)
def _simulate_batch(params, gains, winds, roads, dt_in, dt, n_steps, stop, record_every, hist,
                    perf):
    for s in prange(params.shape[0]):
        _simulate_one(params[s], gains, winds[s], roads[s], dt_in, dt, n_steps[s], stop,
                      record_every, hist[s], perf[s])


# Fixed RK4 step, the cap of the rule (integration_step).  Without the driver, or driving at
# 80 km/h and above, the stiffest mode is the damper on the light unsprung mass, eigenvalue
# about -C_s / m_u (van: 20000 / 25 = -800 1/s), so RK4 is stable below 2.78 / 800 = 3.5 ms;
# 2 ms keeps a margin and test_fixed_step_converges finds the performance values within 1e-5
# of a 0.25-ms run for every class (at 3 ms the van is off by 1e-3, at 4 ms unstable).  At
# low speed the driver's course-angle loop is stiffer (cw_ros.vehicles.integration_step).
DEFAULT_STEP = 2e-3   # s, the cap of integration_step's rule


def slowest_speed(v0, acceleration, onset, duration):
    """The lowest speed of a record of ``duration`` s (``speed_history``), in m/s."""
    return float(np.min(speed_history(np.array([0.0, max(onset, 0.0), duration]), v0,
                                      acceleration, onset)))


def rest_rhs(vehicle, speed, friction, alpha_w, driver=None, air_density=AIR_DENSITY,
             standing=False):
    """The kernel's own right-hand side ``f(x)`` at ``t = 0`` with no wind (for its Jacobian).

    ``driver`` and ``standing`` as ``simulate``; ``speed`` in m/s.
    """
    driver = PIDDriver() if driver is None else driver
    p = vehicle.as_array(speed, friction, alpha_w, air_density=air_density, standing=standing)
    gains = driver.as_array()
    wind = np.zeros(2)
    road = np.zeros(0)          # flat road (the kernel's per-step road heights)
    out, loads, fz = np.empty(N_STATES), np.zeros(11), np.empty(4)

    def rhs(x):
        _rhs(0.0, np.ascontiguousarray(x), p, gains, wind, road, 1.0, out, loads, fz)
        return out.copy()
    return rhs


def integration_step(vehicle, speed, friction, alpha_w, driver=None, air_density=AIR_DENSITY,
                     dt_max=DEFAULT_STEP, standing=False):
    """The RK4 step in s for this case by the rule of ``cw_ros.vehicles.integration_step``.

    The kernel's own right-hand side linearised at rest at ``speed`` (m/s; the record's
    slowest); ``driver`` and ``standing`` as ``simulate``.
    """
    rhs = rest_rhs(vehicle, speed, friction, alpha_w, driver, air_density, standing)
    return stable_step(rhs, N_STATES, dt_max)


def check_wind_batch(winds, dt_in, duration, dt, dt_max, why=""):
    """The wind histories of a batch as a C-contiguous float array, checked, or ValueError.

    ``winds`` has shape ``(n_samples, n_t >= 2)`` with every speed finite in [0, 100] m/s;
    ``dt_in``, ``duration`` and ``dt`` (s) finite and > 0, ``dt`` at most ``dt_max`` (the
    stable step of the model, ``why`` says which mode limits it).  Shared by the kernels'
    wrappers (road vehicle, car with trailer).
    """
    winds = np.ascontiguousarray(winds, dtype=float)
    if winds.ndim != 2 or winds.shape[1] < 2:
        raise ValueError(f"winds must have shape (n_samples, n_t >= 2), got {winds.shape}")
    if np.any(~np.isfinite(winds)) or np.any(winds < 0.0) or np.any(winds > 100.0):
        raise ValueError("winds: every wind speed must be finite and in [0, 100] m/s")
    for name, value in (("dt_in", dt_in), ("duration", duration), ("dt", dt)):
        if not (np.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    if dt > dt_max:
        raise ValueError(f"dt must be <= {dt_max:g} s{why}, got {dt!r}")
    return winds


def sample_steps(n, duration, dt, durations=None, stop=None):
    """Per-sample step counts (n,) and the stop limits (3,) of the kernels, checked.

    Shared by the road and car-trailer wrappers (``simulate``'s ``durations`` and ``stop``).
    """
    n_steps = int(round(duration / dt))
    if durations is None:
        steps = np.full(n, n_steps, dtype=np.int64)
    else:
        d = np.asarray(durations, dtype=float)
        if d.shape != (n,) or np.any(~np.isfinite(d)) or np.any(d <= 0.0) \
                or np.any(d > duration + 0.5 * dt):
            raise ValueError(f"durations must be {n} finite values in (0, duration = "
                             f"{duration:g}] s")
        steps = np.minimum(np.ceil(d / dt - 1e-9).astype(np.int64), n_steps)
    if stop is None:
        stop = np.array([-np.inf, np.inf, np.inf])
    stop = np.asarray(stop, dtype=float)
    if stop.shape != (3,) or np.any(np.isnan(stop)):
        raise ValueError(f"stop must be 3 limits (load ratio, |y|, |psi|), got {stop!r}")
    return steps, stop


def simulate(vehicle, speed, friction, alpha_w, winds, dt_in, duration, driver=None,
             factors=None, roads=None, dt=None, record_every=0,
             air_density=AIR_DENSITY, durations=None, stop=None, acceleration=0.0, onset=0.0,
             standing=False):
    """Integrate a batch of samples in parallel (numba, fixed-step RK4).

    Parameters
    ----------
    vehicle : RoadVehicle
    speed, friction, alpha_w : float
        Vehicle speed ``v0`` in m/s (1-70; 0 with ``standing``), road friction (0.9 dry, 0.5
        wet), wind angle in rad.
    winds : array_like, shape (n, n_t)
        Total wind speed at the class's reference height in m/s, sampled every ``dt_in`` s
        from ``t = 0`` (linear interpolation between, held after the end).
    dt_in : float
        Input sample interval in s.
    duration : float
        Simulated time in s.
    driver : PIDDriver, optional
        Default: the gains of section 4.1.4.  ``PIDDriver(enabled=False)`` for no driver.
    factors : array_like, shape (n, 6), optional
        Coefficient factors ``(C_S, C_L, C_Mx, C_My, C_Mz, C_D)`` per sample (default ones).
    roads : array_like, shape (n, 4, n_t), optional
        Road heights under lf, rf, lr, rr in m at the input samples (``road_profile``).
    dt : float, optional
        Integration step in s; default ``integration_step`` at the record's slowest speed
        (``DEFAULT_STEP`` wherever that is stable, shorter at low speed with the driver on).
    record_every : int
        Record the history every that many steps (0: none).
    durations : array_like, shape (n,), optional
        Simulated time per sample in s, each in ``(0, duration]`` (default: ``duration``);
        a sample's performance values are then those of ``[0, durations[i]]``.
    stop : (3,) array_like, optional
        Stop a sample at the first step where ``min`` of its load ratios ``<= stop[0]``, its
        ``max |y| >= stop[1]`` or its ``max |psi| >= stop[2]`` (the limits of eq. 5.2-5.4:
        once failed on the combined criterion eq. 5.6 the sample stays failed); its
        performance values are those reached by then.  Default: never.
    acceleration, onset : float
        ``a_c`` in m/s^2 (|a_c| <= 5; > 0 accelerating, < 0 braking) from ``onset`` s: the
        speed is ``v0`` up to ``onset``, then ``v0 + a_c (t - onset)`` (eq. 3.6), held at 1
        or 70 m/s once it gets there (``speed_history``; module notes, *Acceleration and
        braking*).  Default: constant speed, bit for bit the constant-speed kernel.
    standing : bool
        The braked standing vehicle (module notes, *Standing vehicle*): ``speed`` 0, no
        acceleration, no driver (``driver`` must be None or disabled).

    Returns
    -------
    performance : ndarray, shape (n, 5)
        Columns ``PERFORMANCE``: minimum windward-or-lee wheel load ratio ``Q_dyn/Q_sta`` on
        the front and on the rear axle (eq. 5.3 per axle), ``max |y|`` (eq. 5.2), ``max |psi|``
        (eq. 5.4) and the largest side force over the friction available.  Standing: the
        largest axle's held force over its friction, and ``STANDING_DRIFT`` times it in place
        of ``max |y|`` (module notes).
    history : ndarray, shape (n, n_rec, 15) or None
        Columns ``HISTORY`` (``speed`` is ``v(t)``, ``v_res`` and ``beta_w`` the relative
        wind speed and yaw angle in the body's axes, eq. 3.1-3.8); rows after a sample
        stopped stay zero.

    Notes
    -----
    A sample stops at the first step where ``|phi| >= ROLL_VALID``, ``|psi| >= YAW_VALID`` or
    ``|y| >= OFFSET_VALID`` (or a state is not finite): beyond those the small-angle model is
    invalid and the vehicle has failed on a criterion of eq. 5.2-5.4 long before; its
    performance values are those reached by then (a roll-over sets both load ratios to 0).
    """
    driver = driver_for(driver, standing)
    if dt is None:
        check_acceleration(acceleration, onset)
        dt = integration_step(vehicle, slowest_speed(speed, acceleration, onset, duration),
                              friction, alpha_w, driver, air_density, standing=standing)
    winds = check_wind_batch(winds, dt_in, duration, dt, 0.01, " (the unsprung modes)")
    n = winds.shape[0]
    if factors is None:
        factors = np.ones((n, 6))
    factors = np.asarray(factors, dtype=float)
    if factors.shape != (n, 6):
        raise ValueError(f"factors must have shape ({n}, 6), got {factors.shape}")
    params = np.stack([vehicle.as_array(speed, friction, alpha_w, f, air_density,
                                        acceleration, onset, standing) for f in factors])
    if roads is None:
        roads = np.zeros((n, 0, 1))
    else:
        roads = np.ascontiguousarray(roads, dtype=float)
        if roads.shape[:2] != (n, 4) or np.any(~np.isfinite(roads)):
            raise ValueError(f"roads must be finite with shape ({n}, 4, n_t), got "
                             f"{roads.shape}")
    n_steps = int(round(duration / dt))
    steps, stop = sample_steps(n, duration, dt, durations, stop)
    record_every = int(record_every)
    n_rec = n_steps // record_every + 1 if record_every > 0 else 0
    hist = np.zeros((n, n_rec, len(HISTORY)))
    perf = np.zeros((n, len(PERFORMANCE)))
    _simulate_batch(params, driver.as_array(), winds, roads, float(dt_in), float(dt), steps,
                    stop, record_every, hist, perf)
    return perf, (hist if record_every > 0 else None)


def ramped_wind(u0, dt_in, duration, ramp=1.0):
    """The wind of figure 4.9: 0 at ``t = 0``, linear to ``u0`` over ``ramp`` s, then held."""
    t = np.arange(int(round(duration / dt_in)) + 1) * dt_in
    return np.minimum(t / ramp, 1.0) * float(u0)
