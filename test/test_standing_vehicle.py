"""The braked standing road vehicle and the integration step's rule (issue 10).

References independent of the kernel: the compliant quasi-static wheel loads
(``failure_modes.quasi_static_axle_loads``), the aerodynamic loads of
``AerodynamicCoefficients.loads`` with the axle shares of the lateral and yaw balance written
out here, RK4's stability polynomial scanned on a grid, and the kernel at a quarter of the
rule's step.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from cw_ros.surfaces.limit_state import GustLimitState
from cw_ros.vehicles import car_trailer, integration_step, road_vehicle
from cw_ros.vehicles.catalogue import default_vehicle_directory, load_catalogue
from cw_ros.vehicles.driver import PIDDriver
from cw_ros.vehicles.failure_modes import (LATERAL_LIMIT, quasi_static_axle_loads,
                                           road_performance)
from cw_ros.vehicles.ranking import load_model

CATALOGUE = load_catalogue(default_vehicle_directory(),
                           ["car", "van", "bus", "truck", "car_light_trailer"])
MODELS = {name: load_model(v) for name, v in CATALOGUE.items()}
DT_IN = 0.05


def _steady(u, duration=30.0, ramp=10.0):
    return road_vehicle.ramped_wind(u, DT_IN, duration, ramp=ramp)[None, :]


def _axle_utilisation(veh, u, alpha_w, friction):
    """Held lateral force over friction per axle (front, rear) in a steady wind, by hand."""
    c = veh.coefficients
    beta = 0.5 * np.pi - alpha_w           # the wind's yaw angle on a standing vehicle
    _, side, lift, m_x, m_y, m_z_mid = c.loads(u, beta)
    lf, lr = veh.cg_to_front_axle, veh.cg_to_rear_axle
    m_z = m_z_mid - 0.5 * (lr - lf) * side  # about the centre of gravity
    f_front = (-side * lr - m_z) / (lf + lr)   # l_f F_f - l_r F_r + M_z = 0, F_f + F_r = -F_S
    f_rear = (-side * lf + m_z) / (lf + lr)
    fz = quasi_static_axle_loads(veh, side, lift, m_x, m_y)
    return (abs(f_front) / (friction * (fz[0] + fz[1])),
            abs(f_rear) / (friction * (fz[2] + fz[3]))), fz


@pytest.mark.parametrize("name", ["car", "van", "bus", "truck"])
@pytest.mark.parametrize("alpha_deg", [0.0, 40.0])
def test_standing_vehicle_in_a_steady_wind_is_the_quasi_static_balance(name, alpha_deg):
    veh, alpha = MODELS[name], np.deg2rad(alpha_deg)
    u = 14.0
    # a slow ramp, so that the roll's transient adds little to the record's largest share
    perf, hist = road_vehicle.simulate(veh, 0.0, 0.5, alpha, _steady(u, 50.0, 36.0), DT_IN,
                                       50.0, standing=True, record_every=50)
    cols = {c: i for i, c in enumerate(road_vehicle.HISTORY)}
    last = hist[0, -1]
    fz = last[[cols[c] for c in ("fz_lf", "fz_rf", "fz_lr", "fz_rr")]]
    util, fz_ref = _axle_utilisation(veh, u, alpha, 0.5)
    np.testing.assert_allclose(fz, fz_ref, rtol=1e-5)
    # the record's largest share is the steady one plus the roll's overshoot where the ramp
    # ends (m_s h phi''; 0.2-0.6 % with this ramp, about 3.6 times that with a 10-s one)
    assert max(util) * (1.0 - 1e-9) <= perf[0, 4] <= max(util) * 1.01
    assert last[cols["y"]] == 0.0 and last[cols["psi"]] == 0.0 and last[cols["speed"]] == 0.0
    np.testing.assert_allclose(last[cols["beta_w"]], 0.5 * np.pi - alpha, atol=1e-12)
    # the drift column is the utilisation on eq. 5.2's scale (g = 0 where an axle slides)
    g = road_performance(perf)
    np.testing.assert_allclose(g["drift"], LATERAL_LIMIT * (1.0 - perf[:, 4]), rtol=1e-12)
    assert road_vehicle.STANDING_DRIFT == LATERAL_LIMIT


def test_standing_vehicle_slides_or_tips_at_the_wind_the_balances_give():
    """Wet (mu 0.5), alpha_w 0, steady wind: the car slides before it tips, the truck tips first.

    The sliding wind is the root of the hand-written friction balance; the kernel must hold
    the car below it by 2 % and let it slide 2 % above it.
    """
    friction = 0.5

    def run(veh, u):
        perf, _ = road_vehicle.simulate(veh, 0.0, friction, 0.0, _steady(u, 50.0, 36.0), DT_IN,
                                        50.0, standing=True)
        return road_performance(perf)
    car, truck = MODELS["car"], MODELS["truck"]
    u_car = brentq(lambda u: max(_axle_utilisation(car, u, 0.0, friction)[0]) - 1.0, 5.0, 80.0)
    below, above = run(car, 0.98 * u_car), run(car, 1.02 * u_car)
    assert below["combined"][0] > 0.0 and below["overturning"][0] > 0.0
    assert above["drift"][0] <= 0.0 < above["overturning"][0]
    u_truck = brentq(lambda u: max(_axle_utilisation(truck, u, 0.0, friction)[0]) - 1.0, 5.0,
                     80.0)
    tips = run(truck, 0.98 * u_truck)
    assert tips["overturning"][0] <= 0.0 < tips["drift"][0]


def test_standing_vehicle_is_not_steered_and_has_speed_zero():
    veh = MODELS["car"]
    with pytest.raises(ValueError, match="driver"):
        road_vehicle.simulate(veh, 0.0, 0.9, 0.0, _steady(10.0), DT_IN, 10.0, standing=True,
                              driver=PIDDriver())
    with pytest.raises(ValueError, match="speed 0"):
        road_vehicle.simulate(veh, 5.0, 0.9, 0.0, _steady(10.0), DT_IN, 10.0, standing=True)


def test_standing_grid_point_uses_the_standing_model_for_every_road_class():
    ls = GustLimitState(MODELS["car"], 30.0, 0.0, np.deg2rad(60.0), 0.9)
    assert ls.standing and ls.speed == 0.0 and not ls.driver.enabled
    assert ls.dt == road_vehicle.DEFAULT_STEP
    moving = GustLimitState(MODELS["car"], 30.0, 20 / 3.6, np.deg2rad(60.0), 0.9)
    assert not moving.standing and moving.driver.enabled and moving.dt < road_vehicle.DEFAULT_STEP
    held = GustLimitState(MODELS["car_light_trailer"], 30.0, 0.0, 0.0, 0.9)
    assert held.standing and held.speed == 0.0 and not held.driver.enabled
    assert held.dt == car_trailer.DEFAULT_STEP
    x = held.variables.to_physical(np.zeros((3, held.variables.dim)))   # the median point
    perf, _ = held.simulate(x)
    assert perf.shape == (3, len(car_trailer.PERFORMANCE)) and np.all(perf[:, 3] == 0.0)


def test_default_grid_starts_standing_for_every_road_class_and_versions_are_per_kind():
    from cw_ros.surfaces import dynamic
    road = dynamic.preset_for(CATALOGUE["car"], "default")["vehicle_speed"]
    trailer = dynamic.preset_for(CATALOGUE["car_light_trailer"], "default")["vehicle_speed"]
    assert road[0] == 0.0
    np.testing.assert_array_equal(trailer, road)
    assert dynamic.model_version("road") != dynamic.model_version("rail")


def test_rk4_stability_limit_against_a_scan_of_the_stability_polynomial():
    def scanned(lam):
        h = np.linspace(0.0, 4.0 / abs(lam), 400_001)
        z = lam * h
        r = np.abs(1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24)
        return h[np.argmax(r > 1.0) - 1]
    for lam in (-1.0, -500.0, 300.0 * np.exp(1j * 0.75 * np.pi), -50.0 + 400.0j):
        assert integration_step.rk4_stable_step([lam]) == pytest.approx(scanned(lam), rel=1e-4)
    assert integration_step.rk4_stable_step([-1.0]) == pytest.approx(2.785293563, rel=1e-8)
    assert integration_step.rk4_stable_step([0.0, 3.0, 2.0j]) == np.inf


@pytest.mark.parametrize("name", ["car", "van", "bus", "truck", "car_light_trailer"])
def test_rule_keeps_two_ms_at_80_kmh_and_falls_as_the_speed_with_the_driver(name):
    veh = MODELS[name]
    kernel = car_trailer if name == "car_light_trailer" else road_vehicle
    steps = [kernel.integration_step(veh, v / 3.6, 0.9, 0.0) for v in (3.6, 20.0, 80.0, 130.0)]
    assert steps[2] == steps[3] == kernel.DEFAULT_STEP      # results at speed unchanged
    assert steps[0] < steps[1] <= steps[2]
    assert steps[0] <= 0.7e-3                                # the driver's loop at 1 m/s
    off = kernel.integration_step(veh, 1.0, 0.9, 0.0, PIDDriver(enabled=False))
    assert off == kernel.DEFAULT_STEP
    for dt in steps:                                        # 2 ms / k
        k = kernel.DEFAULT_STEP / dt
        assert abs(k - round(k)) < 1e-9


@pytest.mark.parametrize("name, u0", [("car", 30.0), ("van", 20.0), ("car_light_trailer", 30.0)])
def test_rule_step_agrees_with_a_quarter_of_it_where_two_ms_does_not(name, u0):
    """20 km/h, alpha_w 60 deg, dry, 60 samples of the limit state, full records.

    Compared where the finest run is safe (``g > 0``): inside the failure domain the value
    depends on the step at which the sample stopped, not on the physics.
    """
    ls = GustLimitState(MODELS[name], u0, 20 / 3.6, np.deg2rad(60.0), 0.9)
    x = ls.variables.to_physical(np.random.default_rng(3).standard_normal((60, ls.variables.dim)))
    rule = ls.dt

    def g(dt):
        ls.dt = dt
        return ls.modes(x, fast=False)["combined"]
    fine, at_rule, at_2ms = g(rule / 4), g(rule), g(road_vehicle.DEFAULT_STEP)
    ls.dt = rule
    safe = fine > 0.0
    assert rule < road_vehicle.DEFAULT_STEP and safe.sum() >= 15
    err_rule = np.max(np.abs(at_rule - fine)[safe])
    err_2ms = np.max(np.abs(at_2ms - fine)[safe])
    # on 200 samples at u0 30 m/s: 2e-7 (car), 2e-7 (van), 2e-6 (light trailer) at the rule's
    # step, 8e-3, 2e-2, 6e-3 at 2 ms (the old step's error)
    assert err_rule < 1e-5
    assert err_2ms > 1e-3
    assert np.all((at_rule > 0.0) == safe)
