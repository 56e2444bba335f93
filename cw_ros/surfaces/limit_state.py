"""The limit state of one surface grid point for the dynamic road models (section 5.3).

A grid point is ``(u0, v0, alpha_w, condition)``; its single-gust failure probability
``P_G = P[g(Z) <= 0]`` (eq. 5.6) is over the random inputs ``Z`` of section 5.3 (line 2187:
"8 random variables, the six aerodynamic coefficients, the gust amplitude A and duration T"):

==========  ======================================================================================
``A``       gust amplitude in m/s, half-normal with scale ``sigma_u' = u0 / ln(z/z0)``
            (eq. 2.74-2.76) at the class's reference height ``z`` (the height of ``u0``, see
            ``cw_ros.vehicles.road_vehicle``, *The height of u0*)
``T``       gust duration in s given ``A``: log-normal, median ``0.95 T_bar (A/sigma_u')^1.42``,
            log standard deviation 0.6 (eq. 2.77-2.78); ``T_bar = 1/(2 N+(0))`` (eq. 2.79)
            from the von Karman spectrum (``cw_ros.wind.spectra``) of ``sigma_u'`` at ``z``,
            integrated up to ``SPECTRUM_TOP`` Hz (an estimate: ``N+(0)`` of a von Karman
            spectrum grows without bound with the top frequency; 1 Hz is about where the
            vehicles' roll and yaw modes stop following the wind)
``u_<C>``   one standard normal per non-zero coefficient curve of the exposed unit; the factor
            on the curve is log-normal with mean 1 and the curve's CoV
            (``cw_ros.aero.coefficients``, the documented distributions); side force and rolling
            moment are correlated in log space with the set's ``side_roll_correlation``, built
            here as ``u_Mx' = rho u_S + sqrt(1 - rho^2) u_Mx`` (a linear map of independent
            standard normals, so the methods still see independent inputs)
==========  ======================================================================================

The wind history (deterministic gust shape, the first step the issue asks for): the mean wind
``u0`` ramped in over ``RAMP`` s, then the "1-cos" gust of eq. 2.57 of amplitude ``A`` and
duration ``min(T, T_CAP)`` starting at ``GUST_START``; the record ends ``TAIL`` s after the longest
possible gust, the same for every sample (so ``g`` of a sample never depends on the batch it is
evaluated in).

With ``turbulence=True`` the wind is instead the constrained stochastic gust on NONAR turbulence
(eq. 2.50-2.55, 2.59; ``cw_ros.wind.turbulence.nonar_from_noise``, ``cw_ros.wind.gusts``): the
turbulence is the NONAR recursion of one standard normal per wind sample (``xi_0 ...``, 281 for
the 14-s record: the "several hundred" variables of section 5.3), von Karman along the
vehicle's path in the frozen field (Taylor) at ``sigma_u'`` and ``L_u'x`` (eq. 2.76, 3.41);
the gust of amplitude ``A`` is imposed at ``T_PEAK_TURBULENT`` with zero slope by Gaussian
conditioning with the turbulence's own correlation (Bierbooms' consistent form); the gust's
time scale then comes from that correlation, so ``T`` is not an input.  The fluctuation is
faded in with the mean's ramp (the first ``RAMP`` s) and the wind clipped to [0, 100] m/s.
With every ``xi`` at zero the wind is the mean gust shape ``u0 + A rho(t - t_B)``.
Assumptions: Gaussian turbulence; ``t_B`` is a stationary point of each record, not always its
maximum (no redraw, which would make ``g`` depend on more than ``x``); the record is simulated
in full (the turbulence goes on after the gust).

Loads: quasi-steady, eq. 3.45-3.46, inside the vehicle kernels (no admittance:
conservative for short gusts).  Vehicle: ``road_vehicle`` (car, van, bus, truck) or
``car_trailer`` (both trailers; the factors act on the trailer, the exposed unit, the car's
coefficients stay nominal), with the PID driver of section 4.1.4, at constant speed or, with
``acceleration``, accelerating or braking from the gust's onset (as the rail limit state,
section 6.1.1; ``road_vehicle``, *Acceleration and braking*).

Standing vehicles (issue 10): a grid speed below ``V_MIN`` (the ``v0 = 0`` column: traffic
stopped in a queue on the crossing) is the braked standing vehicle of ``road_vehicle``
(*Standing vehicle*: held by its tyres until an axle slides; no driver), or for the car with a
trailer the held combination of ``car_trailer`` (*Standing*: the four axles' split closed by
the tyres' lateral compliance).  Not with ``acceleration`` (a vehicle accelerating from
standing drives: it is evaluated from ``V_MIN`` with its driver).

Integration step: ``road_vehicle.integration_step`` at the record's slowest speed (the rule of
``cw_ros.vehicles.integration_step``; 2 ms wherever that is stable, shorter below about
40 km/h with the driver on), resolved once per limit state and recorded as ``dt``.

Assumptions and validity: straight flat road (no road irregularity), ``v0`` constant or
``v0 + a_c (t - GUST_START)`` (the kernels need ``v0 >= 1 m/s`` driving; grid speeds below
are standing, as above, or with ``acceleration`` evaluated from ``V_MIN``, where a braking
vehicle is held too), ``alpha_w`` in
``[-pi/2, pi/2]``, wind from the right (the other side is the mirror image).  ``T_CAP`` (estimate):
the 1-cos gust's rise then lasts 4 s, long against the roll and yaw time constants (below 1 s)
and the driver's (1-2 s), so its peak loads are quasi-static; what a longer gust adds (longer
time at the peak for the drift) is left out.  The ramp of ``RAMP`` s is slow against the same
time constants, so its overshoot is small; any failure under the mean wind alone counts (P_G
is then 1, as the dissertation says of extreme winds, section 7.1).
"""

import math

import numpy as np

from cw_ros.reliability.variables import (
    StochasticModel, gust_duration_given_amplitude, half_normal, normal,
)
from cw_ros.vehicles import car_trailer, road_vehicle
from cw_ros.vehicles.driver import PIDDriver
from cw_ros.vehicles.failure_modes import LATERAL_LIMIT, YAW_LIMIT, road_performance
from cw_ros.wind.profile import turbulence_std
from cw_ros.wind.spectra import (
    along_wind_length_scale, mean_gust_duration_from_spectrum, von_karman,
)

RAMP = 3.0          # s, mean wind ramp (estimate, see module notes)
GUST_START = 5.0    # s, gust onset: 2 s after the ramp for the transients to settle (estimate)
T_CAP = 8.0         # s, longest gust simulated (estimate, see module notes)
TAIL = 1.0          # s after the longest gust (the driver's correction after the peak)
SETTLE = 3.0        # s simulated after a sample's own gust with ``fast`` (measured, module notes)
DT_IN = 0.05        # s, wind input sampling (1-cos of T >= 0.3 s resolved by >= 6 samples)
SPECTRUM_TOP = 1.0  # Hz, top of the spectral moments for T_bar (estimate, see module notes)
SEVERITY = 1e-3     # slope of the sign-preserving term in the failure domain (__call__)
V_MIN = 1.0         # m/s, lowest speed the kernels accept
COEFFICIENT_NAMES = ("side_force", "lift", "rolling_moment", "pitching_moment",
                     "yawing_moment", "drag")   # the kernels' factor order
SHORT = {"side_force": "C_S", "lift": "C_L", "rolling_moment": "C_Mx",
         "pitching_moment": "C_My", "yawing_moment": "C_Mz", "drag": "C_D"}


def _amplitude(distribution, sigma_u):
    """The variable ``A``: half-normal of scale ``sigma_u'`` (eq. 2.74) or a site's."""
    if distribution is None:
        return half_normal(sigma_u, name="A")
    from cw_ros.reliability.variables import RandomVariable
    if distribution.support()[0] < 0.0:
        raise ValueError(f"amplitude: a gust amplitude distribution must be on [0, inf), got "
                         f"support {distribution.support()}")
    return RandomVariable(distribution, "A")


T_PEAK_TURBULENT = GUST_START + 0.5 * T_CAP   # s, t_B of the constrained gust (turbulence)


def _coefficient_factors(ls, x, names):
    """Log-normal factors (n, len(names)) on the coefficient curves ``names`` of ``ls``.

    Factors of mean 1, ``exp(s u - s^2 / 2)``, ``s^2 = ln(1 + cov^2)``, from
    the standard normals of the active curves; the rolling moment's (index 2) is correlated
    with the side force's (index 0) by ``side_roll_correlation`` (module notes).
    """
    x = np.atleast_2d(np.asarray(x, dtype=float))
    out = np.ones((x.shape[0], len(names)))
    u = {k: x[:, ls.first_factor + i] for i, k in enumerate(ls.active)}
    rho = ls.coefficients.side_roll_correlation
    if 0 in u and 2 in u:
        u[2] = rho * u[0] + math.sqrt(1.0 - rho * rho) * u[2]
    for k, uk in u.items():
        cov = getattr(ls.coefficients, names[k]).cov
        s = math.sqrt(math.log1p(cov * cov))
        out[:, k] = np.exp(s * uk - 0.5 * s * s)
    return out


def _variables(ls, amplitude, names, turbulence, speed, roughness_length):
    """The random inputs of a grid point, set up on the limit state ``ls``.

    ``A``, ``T`` (not with turbulence), the coefficient factors' normals and, with
    ``turbulence``, one standard normal per wind sample (the NONAR noise).
    """
    from cw_ros.wind.gusts import frozen_turbulence_correlation, gust_columns
    from cw_ros.wind.turbulence import frozen_path

    ls.turbulence = bool(turbulence)
    variables = [_amplitude(amplitude, ls.sigma_u)]
    if not ls.turbulence:
        variables.append(gust_duration_given_amplitude(0, ls.sigma_u, ls.mean_duration, "T"))
    ls.first_factor = len(variables)
    variables += [normal(0.0, 1.0, name="u_" + SHORT[names[k]]) for k in ls.active]
    if ls.turbulence:
        ls.first_noise = len(variables)
        variables += [normal(0.0, 1.0, name=f"xi_{i}") for i in range(ls.t.size)]
        z = ls.coefficients.reference_height
        ls.length_scale = float(along_wind_length_scale(z, roughness_length))
        # the turbulence at the full mean wind along the vehicle's path (Taylor), its own
        # correlation as the gust characteristic (Bierbooms' consistent form, cw_ros.wind.gusts)
        ls.path = frozen_path(np.full(ls.t.size, ls.u0), DT_IN, speed, ls.alpha_w)
        ls.i_peak = int(round(T_PEAK_TURBULENT / DT_IN))
        ls.columns = gust_columns(ls.t.size, ls.i_peak,
                                  frozen_turbulence_correlation(ls.path, ls.length_scale))
    return StochasticModel(variables)


def _constrained_winds(ls, x):
    """Wind histories (n, n_t) with turbulence (module notes).

    The mean ramp plus the constrained gust of amplitude ``A`` at ``T_PEAK_TURBULENT`` on the
    NONAR turbulence of the noise in ``x`` (eq. 2.50-2.55, 2.59), faded in over the ramp.
    """
    from cw_ros.wind.gusts import constrained_gust
    from cw_ros.wind.turbulence import nonar_from_noise

    noise = x[:, ls.first_noise:ls.first_noise + ls.t.size]
    turb = nonar_from_noise(ls.path, ls.sigma_u, ls.length_scale, noise)
    fluct = constrained_gust(turb, ls.i_peak, np.maximum(x[:, 0], 0.0), ls.columns)
    ramp = np.minimum(ls.t / RAMP, 1.0)
    return np.clip(ramp * ls.u0 + ramp * fluct, 0.0, 100.0)


def mean_gust_duration(u0, z, z0):
    """``T_bar`` in s (eq. 2.79) from the von Karman spectrum at height ``z`` (module notes)."""
    sigma = float(turbulence_std(u0, z, z0))
    length = float(along_wind_length_scale(z, z0))
    f = np.linspace(1e-4, SPECTRUM_TOP, 4001)
    return float(mean_gust_duration_from_spectrum(f, von_karman(f, u0, sigma, length)))


class GustLimitState:
    """``g(x)`` of one grid point, vectorised over a batch of physical points (n, d).

    Parameters
    ----------
    model : RoadVehicle or CarTrailer
        The dynamic model (``cw_ros.vehicles.ranking.load_model``).
    u0, v0, alpha_w : float
        Mean wind at the class's reference height (m/s), vehicle speed (m/s), wind angle (rad).
    friction : float
        Road friction coefficient (0.9 dry, 0.5 wet, section 4.1).
    roughness_length : float
        ``z0`` in m of the terrain defining ``u0`` (eq. 2.76).
    mode : str
        Performance function returned by ``__call__``: one of
        ``failure_modes.ROAD_MODES`` (default ``combined``, eq. 5.6).
    fast : bool
        With ``mode="combined"``, ``__call__`` simulates each sample only until ``SETTLE`` s
        after its gust or its first failure (``simulate(fast=True)``).
    t_cap : float
        Longest gust simulated in s (default ``T_CAP``; longer for comparisons with the
        quasi-static model).
    amplitude : scipy.stats frozen distribution, optional
        The gust amplitude ``A`` in m/s instead of eq. 2.74-2.76: a site-calibrated one
        (section 7.2, ``SiteGustModel.amplitude_distribution`` at the site's height; the
        dynamic builder's ``Settings.gust_model``).  ``T`` given ``A`` stays eq. 2.77-2.79.
    turbulence : bool
        The constrained gust on NONAR turbulence (module notes) instead of the 1-cos gust.
    acceleration : float
        ``a_c`` in m/s^2 (> 0 accelerating, < 0 braking, 0 constant speed; |a_c| <= 5): the
        speed is ``v0`` up to the gust's onset ``GUST_START`` and ``v0 + a_c (t - GUST_START)``
        from it (eq. 3.6 with its origin at the onset, an estimate, as
        :class:`RailGustLimitState`), held at 1 or 70 m/s (``road_vehicle.speed_history``);
        with ``turbulence`` the path in the frozen field follows ``v(t)``.

    Attributes set here: ``speed`` (the kernels' ``v0``: 0 standing), ``standing``,
    ``driver`` (off for a standing vehicle, module notes), ``dt`` (the integration step,
    module notes).
    """

    def __init__(self, model, u0, v0, alpha_w, friction, roughness_length=0.05,
                 mode="combined", fast=True, t_cap=T_CAP, amplitude=None, turbulence=False,
                 acceleration=0.0):
        u0 = float(u0)
        if not (math.isfinite(u0) and 0.0 < u0 <= 60.0):
            raise ValueError(f"u0 must be in (0, 60] m/s, got {u0!r}")
        self.model = model
        self.is_trailer = isinstance(model, car_trailer.CarTrailer)
        self.coefficients = model.trailer.coefficients if self.is_trailer else model.coefficients
        self.u0, self.v0, self.alpha_w = u0, float(v0), float(alpha_w)
        self.speed = max(self.v0, V_MIN)
        self.friction = float(friction)
        road_vehicle._check_case(self.speed, self.friction, self.alpha_w)
        self.mode = mode
        self.fast = bool(fast)
        z = self.coefficients.reference_height
        self.sigma_u = float(turbulence_std(u0, z, roughness_length))
        self.mean_duration = mean_gust_duration(u0, z, roughness_length)
        c = self.coefficients
        # curves that are identically zero carry no uncertainty worth a dimension
        self.active = [k for k, name in enumerate(COEFFICIENT_NAMES)
                       if (getattr(c, name).at_90, getattr(c, name).shape) != (0.0, 0.0)]
        self.t_cap = float(t_cap)
        if not (math.isfinite(self.t_cap) and 2.0 * DT_IN <= self.t_cap <= 600.0):
            raise ValueError(f"t_cap must be in [{2 * DT_IN:g}, 600] s, got {t_cap!r}")
        self.t = np.arange(int(round((GUST_START + self.t_cap + TAIL) / DT_IN)) + 1) * DT_IN
        self.acceleration, _ = road_vehicle.check_acceleration(acceleration, GUST_START)
        # v(t) for the frozen turbulence path; the scalar at constant speed (as before)
        path_speed = (road_vehicle.speed_history(self.t, self.speed, self.acceleration,
                                                 GUST_START)
                      if self.acceleration != 0.0 else self.speed)
        self.variables = _variables(self, amplitude, COEFFICIENT_NAMES, turbulence,
                                    path_speed, roughness_length)
        self.standing = self.v0 < V_MIN and self.acceleration == 0.0
        if self.standing:     # (the frozen-turbulence path above stays at V_MIN: nearly a
            self.speed = 0.0  # point's own record, 14 m in all)
        self.driver = PIDDriver(enabled=not self.standing)
        kernel = car_trailer if self.is_trailer else road_vehicle
        slowest = road_vehicle.slowest_speed(self.speed, self.acceleration, GUST_START,
                                             self.t[-1])
        held = {"standing": True} if self.standing else {}
        self.dt = kernel.integration_step(model, slowest, self.friction, self.alpha_w,
                                          self.driver, **held)
        self.n_calls = 0

    def factors(self, x):
        """Coefficient factors (n, 6) from the physical points (module notes)."""
        return _coefficient_factors(self, x, COEFFICIENT_NAMES)

    def winds(self, x):
        """Wind histories (n, n_t) at the reference height, every ``DT_IN`` s."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        if self.turbulence:
            return _constrained_winds(self, x)
        a = np.maximum(x[:, :1], 0.0)
        dur = np.clip(x[:, 1:2], 2.0 * DT_IN, self.t_cap)
        tau = self.t[None, :] - GUST_START
        inside = (tau >= 0.0) & (tau <= dur)
        gust = np.where(inside, 0.5 * a * (1.0 - np.cos(2.0 * np.pi * tau / dur)), 0.0)
        base = np.minimum(self.t / RAMP, 1.0) * self.u0
        return np.minimum(base[None, :] + gust, 100.0)   # the kernels' input range

    def durations(self, x):
        """Simulated time per sample in s: ``SETTLE`` s after its own gust has passed."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        if self.turbulence:      # the turbulence goes on: the whole record
            return np.full(x.shape[0], self.t[-1])
        return np.minimum(GUST_START + np.clip(x[:, 1], 2.0 * DT_IN, self.t_cap) + SETTLE,
                          self.t[-1])

    def simulate(self, x, record_every=0, fast=False):
        """Performance values (n, 5 or 7) and optional histories of the batch ``x``.

        ``fast``: each sample ends ``SETTLE`` s after its gust and at its first failure on
        eq. 5.2-5.4 (the kernels' ``durations`` and ``stop``); only the sign of the combined
        ``g`` (eq. 5.6) and its value where it is positive are then those of the full record
        (``test_fast_records_keep_the_failure_set``).
        """
        winds = self.winds(x)
        f = self.factors(x)
        extra = {}
        if self.acceleration != 0.0:
            extra.update(acceleration=self.acceleration, onset=GUST_START)
        if fast:
            extra.update(durations=self.durations(x), stop=(0.0, LATERAL_LIMIT, YAW_LIMIT))
        extra.update(driver=self.driver, dt=self.dt)
        if self.standing:
            extra.update(standing=True)
        if self.is_trailer:
            return car_trailer.simulate(self.model, self.speed, self.friction, self.alpha_w,
                                        winds, DT_IN, self.t[-1], trailer_factors=f,
                                        record_every=record_every, **extra)
        return road_vehicle.simulate(self.model, self.speed, self.friction, self.alpha_w, winds,
                                     DT_IN, self.t[-1], factors=f, record_every=record_every,
                                     **extra)

    def modes(self, x, fast=False):
        """Performance values per mode (eq. 5.2-5.6), dict of (n,) arrays.

        With ``fast`` (``simulate``) only ``combined`` is meaningful.
        """
        x = np.atleast_2d(np.asarray(x, dtype=float))
        self.n_calls += x.shape[0]
        return road_performance(self.simulate(x, fast=fast)[0])

    def __call__(self, x):
        """The performance value of ``mode``, made strictly negative inside the failure domain.

        A lifted wheel's load is clipped at zero in the kernels, so the overturning value is
        flat (exactly 0) over much of the failure domain: no gradient for FORM and a false
        "root" for the root finders.  Where ``g <= 0`` it is replaced by
        ``g - SEVERITY (1 + A / sigma_u')``: the sign, hence the failure set and P_G, is unchanged,
        and the value keeps falling with the gust amplitude.
        """
        x = np.asarray(x, dtype=float).reshape(-1, self.variables.dim)
        if x.shape[0] == 0:
            return np.empty(0)
        g = self.modes(x, fast=self.fast and self.mode == "combined")[self.mode]
        return np.where(g > 0.0, g, g - SEVERITY * (1.0 + x[:, 0] / self.sigma_u))


# Rail (section 6.1): the track cases of the shipped surfaces, name -> (curvature 1/m, cant m,
# wind side).  Curve R = 2000 m with 100 mm cant (the case, after figure 6.21: wind from
# the inner side, +1, or the outer side, -1; cw_ros.vehicles.rail_vehicle for the sign).
RAIL_TRACKS = {"straight": (0.0, 0.0, 1), "curve_inner": (1.0 / 2000.0, 0.1, 1),
               "curve_outer": (1.0 / 2000.0, 0.1, -1)}
RAIL_COEFFICIENTS = ("side_force", "lift", "rolling_moment")   # rail_vehicle's factor order
RAIL_ACCELERATION = 1.0   # m/s^2, |a_c| of section 6.1.1 (line 2333: +-1 m/s^2)


class RailGustLimitState:
    """``g(x)`` of one rail grid point (eq. 5.5), vectorised over a batch of physical points.

    The same random inputs as :class:`GustLimitState` (``A``, ``T`` given ``A``, one standard
    normal per coefficient curve of the train that is given, side force and rolling moment
    correlated), the same wind history (mean ramped in, 1-cos gust), the reduced multibody
    vehicle of ``cw_ros.vehicles.rail_vehicle`` with its sliding-mean unloading ``dQ/Q``
    (eq. 5.1) and ``g = dQ_lim - dQ/Q`` (eq. 5.5, ``dQ_lim = 0.9``).

    Parameters
    ----------
    vehicle : RailVehicle
    u0, v0, alpha_w : float
        Mean wind at the train's reference height (m/s), train speed at the gust's onset
        (m/s), wind angle (rad).
    track : str
        One of ``RAIL_TRACKS``.
    roughness_length : float
        ``z0`` in m (eq. 2.76).
    acceleration : float
        ``a_c`` in m/s^2 (section 6.1.1: +1 accelerating, -1 braking, 0 constant speed).
        The speed is ``v0`` up to the gust's onset and ``v0 + a_c (t - GUST_START)`` from it
        (eq. 3.6 with its time origin at the onset, an estimate: the text does not give the
        origin; a speed change before the onset would only change the mean-wind phase), held
        at 0 once the train has stopped; the track accelerations (eq. 4.40-4.41) follow
        ``v(t)``.
    t_cap, amplitude, turbulence
        As :class:`GustLimitState` (with ``turbulence`` the path in the frozen field follows
        ``v(t)``).

    Assumptions and validity: those of ``rail_vehicle`` (no track irregularity here) and of
    :class:`GustLimitState`'s wind; quasi-steady loads (no admittance); ``T`` capped at
    ``T_CAP``.
    """

    mode = "unloading"

    def __init__(self, vehicle, u0, v0, alpha_w, track="straight", roughness_length=0.05,
                 acceleration=0.0, t_cap=T_CAP, amplitude=None, turbulence=False):
        from cw_ros.aero.coefficients import coefficients_for

        u0 = float(u0)
        if not (math.isfinite(u0) and 0.0 < u0 <= 60.0):
            raise ValueError(f"u0 must be in (0, 60] m/s, got {u0!r}")
        if track not in RAIL_TRACKS:
            raise ValueError(f"track must be one of {', '.join(RAIL_TRACKS)}, got {track!r}")
        self.v0, self.alpha_w, self.acceleration = float(v0), float(alpha_w), float(acceleration)
        for name, value, lo, hi in (("v0", self.v0, 0.0, 100.0),
                                    ("alpha_w", self.alpha_w, -math.pi / 2, math.pi / 2),
                                    ("acceleration", self.acceleration, -5.0, 5.0)):
            if not (math.isfinite(value) and lo <= value <= hi):
                raise ValueError(f"{name} must be in [{lo:g}, {hi:g}], got {value!r}")
        self.model = vehicle
        self.u0, self.track = u0, track
        self.curvature, self.cant, self.wind_side = RAIL_TRACKS[track]
        self.coefficients = coefficients_for("train")
        z = self.coefficients.reference_height
        self.sigma_u = float(turbulence_std(u0, z, roughness_length))
        self.mean_duration = mean_gust_duration(u0, z, roughness_length)
        c = self.coefficients
        self.active = [k for k, name in enumerate(RAIL_COEFFICIENTS)
                       if getattr(c, name) is not None
                       and (getattr(c, name).at_90, getattr(c, name).shape) != (0.0, 0.0)]
        self.t_cap = float(t_cap)
        if not (math.isfinite(self.t_cap) and 2.0 * DT_IN <= self.t_cap <= 600.0):
            raise ValueError(f"t_cap must be in [{2 * DT_IN:g}, 600] s, got {t_cap!r}")
        self.t = np.arange(int(round((GUST_START + self.t_cap + TAIL) / DT_IN)) + 1) * DT_IN
        self.speed = np.maximum(
            self.v0 + self.acceleration * np.maximum(self.t - GUST_START, 0.0), 0.0)
        from cw_ros.vehicles.track import track_plane_accelerations
        self.a_y, self.a_z = track_plane_accelerations(self.speed, self.curvature, self.cant)
        self.variables = _variables(self, amplitude, RAIL_COEFFICIENTS, turbulence,
                                    self.speed, roughness_length)
        self.n_calls = 0

    def factors(self, x):
        """Coefficient factors (n, 3) on side force, lift, rolling moment."""
        return _coefficient_factors(self, x, RAIL_COEFFICIENTS)

    winds = GustLimitState.winds

    def simulate(self, x, record_every=0):
        """``rail_vehicle.RailResult`` of the batch ``x``."""
        from cw_ros.vehicles import rail_vehicle

        winds = self.winds(x)
        f = self.factors(x)
        # v(t) enters the relative wind (eq. 3.6-3.8) through excitation_from_wind's v0
        # the loads for wind from the track case's side (orient), whose windward wheels
        # simulate then reads: both take wind_side
        exc = rail_vehicle.excitation_from_wind(winds, self.speed, self.alpha_w,
                                                self.coefficients, self.a_y, self.a_z,
                                                factors=f, wind_side=self.wind_side)
        return rail_vehicle.simulate(self.model, exc, DT_IN, wind_side=self.wind_side,
                                     record_every=record_every)

    def modes(self, x):
        """``{"unloading": g}`` (eq. 5.5), the one rail mode."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        self.n_calls += x.shape[0]
        return {"unloading": self.simulate(x).performance}

    def __call__(self, x):
        """``g`` of eq. 5.5 (not clipped: the rail wheel loads are reported as computed)."""
        x = np.asarray(x, dtype=float).reshape(-1, self.variables.dim)
        if x.shape[0] == 0:
            return np.empty(0)
        return self.modes(x)["unloading"]
