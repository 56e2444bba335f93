"""Tests of the car with trailer (cw_ros.vehicles.car_trailer): static loads, the steady
per-axle moment balance of each unit, agreement with scipy's RK45 and step convergence."""

import numpy as np
import pytest
from scipy import integrate

from cw_ros.aero.relative_wind import relative_wind
from cw_ros.vehicles.car_trailer import (HISTORY, N_STATES, CarTrailer, _hitch_solve,
                                         reference_rhs, reference_wheel_loads, simulate)
from cw_ros.vehicles.driver import PIDDriver
from cw_ros.vehicles.failure_modes import quasi_static_axle_loads, road_performance
from cw_ros.vehicles.road_vehicle import ramped_wind
from cw_ros.wind.gusts import one_minus_cosine

V60 = 60.0 / 3.6
COL = {name: i for i, name in enumerate(HISTORY)}
CAR = slice(COL["fz_lf"], COL["fz_rr"] + 1)
TRAILER = slice(COL["fz_lf_t"], COL["fz_rr_t"] + 1)


@pytest.fixture(scope="module", params=["car_trailer", "car_light_trailer"])
def combination(request, catalogue):
    return CarTrailer.from_catalogue(catalogue[request.param])


def test_no_wind_keeps_static_loads_and_the_line(combination):
    perf, hist = simulate(combination, V60, 0.9, 0.0, np.zeros((1, 2)), 1.0, 60.0,
                          record_every=1000)
    h = hist[0]
    for unit, cols in ((combination.car, CAR), (combination.trailer, TRAILER)):
        _, side, lift, m_x, m_y, _ = unit.coefficients.loads(V60, 0.0)
        np.testing.assert_allclose(h[-1, cols], quasi_static_axle_loads(unit, 0.0, lift, 0.0,
                                                                        m_y), rtol=1e-9)
        # weight of each unit on its own axles by the lever rule (no nose load on the hitch)
        assert unit.static_wheel_loads().sum() == pytest.approx(unit.mass * 9.80665)
    for col in ("y", "psi", "hitch_angle", "y_trailer", "steer"):
        assert np.abs(h[:, COL[col]]).max() < 1e-9


def test_steady_crosswind_unloading_equals_each_units_moment_balance(combination):
    u0 = 18.0
    _, hist = simulate(combination, V60, 0.9, 0.0, ramped_wind(u0, 0.01, 30.0)[None], 0.01,
                       30.0, record_every=1000)
    end = hist[0, -1]
    headings = (end[COL["psi"]], end[COL["psi"]] + end[COL["hitch_angle"]])
    for unit, cols, psi in ((combination.car, CAR, headings[0]),
                            (combination.trailer, TRAILER, headings[1])):
        v_res, beta = relative_wind(u0, V60, 0.0)
        beta = beta + psi                             # yawed body, course along the road
        _, side, lift, m_x, m_y, _ = unit.coefficients.loads(v_res, beta)
        expected = quasi_static_axle_loads(unit, side, lift, m_x, m_y)
        static = unit.static_wheel_loads()
        np.testing.assert_allclose(1.0 - end[cols] / static, 1.0 - expected / static,
                                   rtol=0.02)
    # the trailer is the exposed unit: its windward wheels unload more than the car's
    assert (end[TRAILER][[1, 3]] / combination.trailer.static_wheel_loads()[[1, 3]]).min() < (
        end[CAR][[1, 3]] / combination.car.static_wheel_loads()[[1, 3]]).min()


def test_driver_corrects_the_offset_of_the_combination(combination):
    _, hist = simulate(combination, V60, 0.9, 0.0, ramped_wind(15.0, 0.01, 40.0)[None], 0.01,
                       40.0, record_every=10)
    y = hist[0, :, COL["y"]]
    assert np.abs(y).max() > 1e-3 and abs(y[-1]) < 0.05 * np.abs(y).max()
    assert hist[0, -1, COL["steer"]] < 0.0            # steered into the wind


def test_kernel_agrees_with_solve_ivp_rk45(combination):
    dt_in, duration = 0.01, 6.0
    t = np.arange(int(duration / dt_in) + 1) * dt_in
    wind = np.minimum(t, 1.0) * 12.0 + one_minus_cosine(t, 8.0, 3.5, 3.0)
    driver = PIDDriver()
    _, hist = simulate(combination, V60, 0.9, 0.0, wind[None], dt_in, duration,
                       record_every=100)
    h = hist[0]
    rhs = reference_rhs(combination, V60, 0.9, 0.0, driver, wind, dt_in)
    sol = integrate.solve_ivp(rhs, (0.0, duration), np.zeros(N_STATES), method="RK45",
                              rtol=1e-8, atol=1e-10, t_eval=h[:, 0], max_step=0.01)
    assert sol.success
    fz = reference_wheel_loads(combination, V60, 0.9, 0.0, driver, wind, dt_in, sol.t, sol.y)
    np.testing.assert_allclose(h[:, CAR], fz[:4].T, rtol=0.005)
    np.testing.assert_allclose(h[:, TRAILER], fz[4:].T, rtol=0.005)
    for col, row in (("y", 0), ("psi", 1), ("hitch_angle", 4)):
        scale = np.abs(sol.y[row]).max()
        assert np.abs(h[:, COL[col]] - sol.y[row]).max() < 0.005 * scale


def full_hitch_system(m, kc, jc, iz, c, mt, kt, jt, izt, d, sd, cd):
    """The moving combination's 10 x 10 matrix, row by row as the module notes write it."""
    a = np.zeros((10, 10))
    # unknowns: v', r', a_tx, a_ty, r_t', H_x, H_y, F_drive, phi_c'', phi_t''
    a[0, [0, 6, 8]] = m, -1.0, kc
    a[1, [5, 7]] = -1.0, -1.0
    a[2, [1, 6]] = iz, c
    a[3, [0, 8]] = kc, jc
    a[4, [2, 5, 9]] = mt, 1.0, -kt * sd
    a[5, [3, 6, 9]] = mt, 1.0, kt * cd
    a[6, [2, 3, 9]] = -kt * sd, kt * cd, jt
    a[7, [4, 5, 6]] = izt, -d * sd, d * cd
    a[8, [2, 4]] = 1.0, -d * sd
    a[9, [0, 1, 3, 4]] = -1.0, c, 1.0, d * cd
    return a


def test_hitch_elimination_equals_the_full_systems_solution(combination):
    """``_hitch_solve`` against LAPACK on the full system, the combination's own inertias
    (and perturbed ones) at hitch angles up to 80 degrees."""
    car, trailer = combination.car, combination.trailer
    c = car.cg_to_rear_axle + combination.e1
    d = trailer.cg_to_front_axle + combination.e2
    rng = np.random.default_rng(3)
    for _ in range(200):
        f = rng.uniform(0.5, 1.5, 8)
        kc = car.sprung_mass * car.cg_height * f[0]
        kt = trailer.sprung_mass * trailer.cg_height * f[1]
        coeffs = (car.mass * f[2], kc, car.roll_inertia * f[3] + kc * car.cg_height,
                  car.yaw_inertia * f[4], c, trailer.mass * f[5], kt,
                  trailer.roll_inertia * f[6] + kt * trailer.cg_height,
                  trailer.yaw_inertia * f[7], d)
        hitch = rng.uniform(-1.4, 1.4)
        coeffs += (np.sin(hitch), np.cos(hitch))
        rhs = rng.normal(0.0, 1.0, 10) * np.array([3e3, 3e3, 5e3, 2e3, 2e3, 2e3, 1e3, 3e3, 2.0,
                                                   2.0])
        sol = np.empty(10)
        _hitch_solve(*coeffs, *rhs, sol)
        np.testing.assert_allclose(sol, np.linalg.solve(full_hitch_system(*coeffs), rhs),
                                   rtol=1e-9, atol=1e-9 * np.abs(sol).max())


def test_fixed_step_converges(combination):
    t = np.arange(1001) * 0.01
    wind = (np.minimum(t, 1.0) * 12.0 + one_minus_cosine(t, 6.0, 5.0, 2.0))[None]
    fine, _ = simulate(combination, V60, 0.5, 0.0, wind, 0.01, 10.0, dt=2.5e-4)
    default, _ = simulate(combination, V60, 0.5, 0.0, wind, 0.01, 10.0)
    np.testing.assert_allclose(default, fine, atol=1e-5)


def test_performance_modes_of_the_combination(combination):
    perf, _ = simulate(combination, V60, 0.5, 0.0,
                       np.stack([ramped_wind(u, 0.01, 15.0) for u in (5.0, 40.0)]), 0.01, 15.0)
    g = road_performance(perf)
    assert g["combined"][0] > 0.0 and g["combined"][1] <= 0.0
    assert set(g) >= {"overturning_front", "overturning_rear", "overturning_car", "drift",
                      "yaw", "combined"}


def test_single_vehicles_and_bad_factors_are_refused(catalogue, combination):
    with pytest.raises(ValueError, match="exposed_unit trailer"):
        CarTrailer.from_catalogue(catalogue["truck"])
    with pytest.raises(ValueError, match="trailer_factors"):
        simulate(combination, V60, 0.9, 0.0, np.ones((1, 3)), 0.1, 1.0,
                 trailer_factors=np.ones((1, 5)))
    with pytest.raises(ValueError, match="speed"):
        simulate(combination, 0.0, 0.9, 0.0, np.ones((1, 3)), 0.1, 1.0)
