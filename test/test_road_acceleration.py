"""Road vehicles accelerating and braking (issue 10; eq. 3.6-3.8 in the road kernels).

References: eq. 3.6-3.8 evaluated directly (``cw_ros.aero.relative_wind``) on a speed history
written out here; the steady pitch balance of a braking vehicle (closed form, ``m_s h a / L``);
scipy's RK45 on the plain-numpy right-hand side with the same prescribed speed; the
constant-speed kernel of commit ea5e359 (the values below, taken from it before the change).
"""

import numpy as np
import pytest
from scipy import integrate

from cw_ros.aero.relative_wind import relative_wind, relative_wind_accelerating
from cw_ros.surfaces import dynamic
from cw_ros.surfaces.limit_state import GUST_START, GustLimitState
from cw_ros.vehicles import car_trailer
from cw_ros.vehicles.driver import PIDDriver
from cw_ros.vehicles.ranking import load_model
from cw_ros.vehicles.road_vehicle import (GRAVITY, HISTORY, N_STATES, RoadVehicle,
                                          reference_rhs, reference_wheel_loads, simulate)
from cw_ros.wind.gusts import one_minus_cosine

COL = {name: i for i, name in enumerate(HISTORY)}
FZ = slice(COL["fz_lf"], COL["fz_rr"] + 1)


@pytest.fixture(scope="module")
def car(catalogue):
    return RoadVehicle.from_catalogue(catalogue["car"])


def _gust_wind(t):
    return np.minimum(t, 1.0) * 14.0 + np.where(
        (t >= 3.0) & (t <= 6.0), 4.0 * (1.0 - np.cos(2.0 * np.pi * (t - 3.0) / 3.0)), 0.0)


def test_zero_acceleration_is_the_constant_speed_kernel_of_before(car):
    # performance values of the car in a 1-cos gust from the kernel before acceleration was
    # added (commit ea5e359, float.hex); bit for bit on the development machine (the two
    # kernels side by side, issue 10's report), 1e-12 here for other libm builds
    before = [float.fromhex(h) for h in (
        "0x1.5d63946020611p-1", "0x1.38f14f783aabep-1", "0x1.184fbc72364dcp-5",
        "0x1.4e2c2b969f65cp-9", "0x1.f7c31087d4156p-2")]
    t = np.arange(801) * 0.01
    wind = _gust_wind(t)[None]
    default, _ = simulate(car, 25.0, 0.5, 0.2, wind, 0.01, 8.0)
    zero, _ = simulate(car, 25.0, 0.5, 0.2, wind, 0.01, 8.0, acceleration=0.0, onset=3.0)
    np.testing.assert_allclose(default[0], before, rtol=1e-12, atol=0.0)
    assert np.array_equal(zero, default)


@pytest.mark.parametrize("a", [1.0, -1.0, -2.5])
def test_relative_wind_and_yaw_follow_eq_3_6_to_3_8(car, a):
    # no aerodynamic loads (factors 0): the vehicle keeps its line (psi = v = 0), so the body's
    # relative wind is eq. 3.6-3.8's with v(t) = v0 + a (t - t_g), written out here; -2.5 m/s^2
    # from 12 m/s reaches the 1 m/s floor at t = 6.4 s and is held there
    v0, onset, alpha_w = 12.0, 2.0, 0.3
    t_in = np.arange(1001) * 0.01
    wind = 10.0 + 3.0 * np.sin(0.9 * t_in)
    _, hist = simulate(car, v0, 0.9, alpha_w, wind[None], 0.01, 10.0, factors=np.zeros((1, 6)),
                       record_every=25, acceleration=a, onset=onset)
    h = hist[0]
    t = h[:, 0]
    assert np.all(h[:, COL["psi"]] == 0.0) and np.all(h[:, COL["y"]] == 0.0)
    v = np.where(t <= onset, v0, np.clip(v0 + a * (t - onset), 1.0, 70.0))
    np.testing.assert_allclose(h[:, COL["speed"]], v, rtol=1e-14)
    u = np.interp(t, t_in, wind)
    moving = (t > onset) & (v0 + a * (t - onset) > 1.0)
    v_res, beta = relative_wind_accelerating(t[moving] - onset, u[moving], v0, a, alpha_w)
    np.testing.assert_allclose(h[moving, COL["v_res"]], v_res, rtol=1e-12)
    np.testing.assert_allclose(h[moving, COL["beta_w"]], beta, rtol=1e-12)
    v_res, beta = relative_wind(u[~moving], v[~moving], alpha_w)
    np.testing.assert_allclose(h[~moving, COL["v_res"]], v_res, rtol=1e-12)
    np.testing.assert_allclose(h[~moving, COL["beta_w"]], beta, rtol=1e-12)
    if a == -2.5:
        assert h[-1, COL["speed"]] == 1.0


def test_braking_moves_load_to_the_front_axle_by_the_pitch_balance(car):
    # no wind, -1 m/s^2 from 30 m/s: at t = 8 s (22 m/s) against a car at a constant 22 m/s
    # (the same lift and pitching moment of its own headwind) the front axle carries
    # m_s h |a| / L more and the rear that much less (moments about the road-level axis under
    # the centre of gravity: the brake forces act at the road, the inertia m_s a at h)
    a = -1.0
    _, braking = simulate(car, 30.0, 0.9, 0.0, np.zeros((1, 2)), 1.0, 8.0, record_every=500,
                          acceleration=a)
    _, steady = simulate(car, 22.0, 0.9, 0.0, np.zeros((1, 2)), 1.0, 8.0, record_every=500)
    assert braking[0, -1, COL["speed"]] == 22.0
    d = braking[0, -1, FZ] - steady[0, -1, FZ]
    shift = car.sprung_mass * car.cg_height * abs(a) / car.wheelbase
    assert d[0] + d[1] == pytest.approx(shift, rel=1e-3)
    assert d[2] + d[3] == pytest.approx(-shift, rel=1e-3)
    assert shift > 0.02 * car.mass * GRAVITY / 2.0     # a visible share of an axle load


@pytest.mark.parametrize("a", [1.0, -1.0])
def test_accelerating_kernel_agrees_with_solve_ivp_rk45(catalogue, a):
    truck = RoadVehicle.from_catalogue(catalogue["truck"])
    dt_in, duration, v0, onset = 0.01, 6.0, 60.0 / 3.6, 1.5
    t = np.arange(int(duration / dt_in) + 1) * dt_in
    wind = np.minimum(t, 1.0) * 15.0 + one_minus_cosine(t, 8.0, 3.5, 2.0)
    _, hist = simulate(truck, v0, 0.9, 0.0, wind[None], dt_in, duration, record_every=100,
                       acceleration=a, onset=onset)
    h = hist[0]
    rhs = reference_rhs(truck, v0, 0.9, 0.0, PIDDriver(), lambda tk: np.interp(tk, t, wind),
                        acceleration=a, onset=onset)
    sol = integrate.solve_ivp(rhs, (0.0, duration), np.zeros(N_STATES), method="RK45",
                              rtol=1e-8, atol=1e-10, t_eval=h[:, 0], max_step=0.01)
    assert sol.success
    np.testing.assert_allclose(h[:, FZ], reference_wheel_loads(truck, sol.y).T, rtol=0.005)
    for col, row in (("y", 0), ("psi", 1)):
        scale = np.abs(sol.y[row]).max()
        assert np.abs(h[:, COL[col]] - sol.y[row]).max() < 0.005 * scale


def test_car_trailer_speed_follows_v_t_and_zero_is_unchanged(catalogue):
    model = car_trailer.CarTrailer.from_catalogue(catalogue["car_trailer"])
    t = np.arange(801) * 0.01
    wind = (np.minimum(t, 1.0) * 10.0 + one_minus_cosine(t, 3.0, 6.0, 3.0))[None]
    base, _ = car_trailer.simulate(model, 20.0, 0.9, 0.0, wind, 0.01, 8.0)
    zero, _ = car_trailer.simulate(model, 20.0, 0.9, 0.0, wind, 0.01, 8.0, acceleration=0.0,
                                   onset=3.0)
    assert np.array_equal(base, zero)
    perf, side = {}, {}
    for a in (1.0, -1.0):
        perf[a], hist = car_trailer.simulate(model, 20.0, 0.9, 0.0, wind, 0.01, 8.0,
                                             record_every=50, acceleration=a, onset=3.0)
        h = hist[0]
        np.testing.assert_allclose(h[:, -1], np.where(h[:, 0] <= 3.0, 20.0,
                                                      20.0 + a * (h[:, 0] - 3.0)), rtol=1e-14)
        side[a] = np.abs(h[:, 2]).max()
    # the faster car-trailer sees the higher relative wind: the larger side force on the
    # trailer; the load transfer of a_c (m h a_c / L per unit) unloads the trailer's front axle
    # under acceleration and its rear axle under braking, more than the side force changes
    _, hist = car_trailer.simulate(model, 20.0, 0.9, 0.0, wind, 0.01, 8.0, record_every=50)
    side[0.0] = np.abs(hist[0, :, 2]).max()
    assert side[1.0] > side[0.0] > side[-1.0]
    assert perf[1.0][0, 0] < base[0, 0] < perf[-1.0][0, 0]
    assert perf[-1.0][0, 1] < base[0, 1] < perf[1.0][0, 1]


@pytest.mark.parametrize("kwargs,field", [(dict(acceleration=6.0), "acceleration"),
                                          (dict(acceleration=np.nan), "acceleration"),
                                          (dict(onset=-1.0), "onset")])
def test_bad_acceleration_is_refused_naming_the_field(car, kwargs, field):
    with pytest.raises(ValueError, match=field):
        simulate(car, 20.0, 0.9, 0.0, np.ones((1, 3)), 0.1, 0.2, **kwargs)


@pytest.mark.slow
def test_car_failure_probability_acceleration_over_constant_over_braking(catalogue):
    # the road analogue of figure 6.3 (rail): the dissertation shows no road result with a
    # speed change (its road runs keep v0, section 7.3).  Expected: the faster car sees the
    # higher relative wind (eq. 3.7) and drifts further on the same heading error, so
    # P_G(+1) > P_G(0) > P_G(-1).  Braking also moves load off the rear axle (the pitch
    # balance above), which works against the ordering for the rear wheels' lift; here the
    # relative wind wins.  The car at 60 km/h, u0 = 24 m/s, dry; the same lines for the
    # three (common random numbers).
    model = load_model(catalogue["car"])
    pf = {}
    for a in (1.0, 0.0, -1.0):
        ls = GustLimitState(model, 24.0, 60 / 3.6, 0.0, 0.9, acceleration=a)
        assert ls.acceleration == a
        pf[a] = dynamic.estimate_point(ls, np.random.default_rng(8), dynamic.Settings(
            lines=10, max_lines=10, check_points=3))["pf"]
    assert pf[1.0] > pf[0.0] > pf[-1.0] > 0.0, pf


@pytest.mark.slow
def test_road_surface_build_takes_an_acceleration(catalogue, tmp_path):
    # Settings.acceleration is no longer rail only: a one-point build of the car records it
    settings = dynamic.Settings(lines=3, max_lines=3, target_cov=0.99, check_points=2,
                                subset_samples=20, acceleration=-1.0)
    s = dynamic.build_dynamic_surface(catalogue["car"], tmp_path / "car.npz", [26.0, 34.0],
                                      [60 / 3.6, 100 / 3.6], [0.0, 0.5], ("dry",), settings,
                                      seed=2)
    assert s.metadata["parameters"]["acceleration"] == -1.0
    assert s.metadata["samples"]["settings"]["acceleration"] == -1.0
    assert GUST_START > 0.0
