"""Tests of the two-axle road vehicle (cw_ros.vehicles.road_vehicle) and its failure modes.

References: the static lever rule and the steady moment balance (closed forms in
``failure_modes.quasi_static_axle_loads``, checked here against the rigid balance of
``cw_ros.vehicles.quasi_static``), the friction limit of the front axle, scipy's RK45 on the
plain-Python right-hand side, and the behaviour figures 4.10-4.15 of the dissertation describe.
"""

import numpy as np
import pytest
from scipy import integrate, optimize

from cw_ros.aero.relative_wind import relative_wind
from cw_ros.vehicles.driver import PIDDriver
from cw_ros.vehicles.failure_modes import (LATERAL_LIMIT, quasi_static_axle_loads,
                                           road_performance)
from cw_ros.vehicles.quasi_static import QuasiStaticModel, axle_load_ratios, utilisation
from cw_ros.vehicles.tyres import dugoff_forces
from cw_ros.vehicles.road_vehicle import (GRAVITY, HISTORY, N_STATES, RoadVehicle,
                                          ramped_wind, reference_rhs, reference_wheel_loads,
                                          simulate)
from cw_ros.wind.gusts import one_minus_cosine

V60 = 60.0 / 3.6
COL = {name: i for i, name in enumerate(HISTORY)}
FZ = slice(COL["fz_lf"], COL["fz_rr"] + 1)


@pytest.fixture(scope="module")
def truck(catalogue):
    return RoadVehicle.from_catalogue(catalogue["truck"])


@pytest.fixture(scope="module")
def car(catalogue):
    return RoadVehicle.from_catalogue(catalogue["car"])


def test_static_loads_follow_the_lever_rule_and_sum_to_the_weight(truck):
    fz = truck.static_wheel_loads()
    unsprung = 2.0 * (truck.unsprung_front + truck.unsprung_rear)
    assert fz.sum() == pytest.approx((truck.sprung_mass + unsprung) * GRAVITY, rel=1e-12)
    # moments about the front axle: sprung weight at l_f, rear reaction at L (table 4.1)
    rear_sprung = 2.0 * fz[2] - 2.0 * truck.unsprung_rear * GRAVITY
    assert rear_sprung * 5.0 == pytest.approx(6000.0 * GRAVITY * 1.8, rel=1e-12)


@pytest.mark.parametrize("name", ["car", "van", "bus", "truck"])
def test_no_wind_keeps_static_loads_and_the_line_for_60_s(catalogue, name):
    veh = RoadVehicle.from_catalogue(catalogue[name])
    perf, hist = simulate(veh, V60, 0.9, 0.0, np.zeros((1, 2)), 1.0, 60.0, record_every=500)
    h = hist[0]
    # at t = 0 the state is the static equilibrium of the geometry
    np.testing.assert_allclose(h[0, FZ], veh.static_wheel_loads(), rtol=1e-12)
    # moving through still air the only loads are the head-on lift and pitching moment:
    # left and right stay equal and the wheel loads settle on the static balance with them
    _, side, lift, m_x, m_y, _ = veh.coefficients.loads(V60, 0.0)
    assert side == 0.0 and m_x == 0.0
    np.testing.assert_allclose(h[:, COL["fz_lf"]], h[:, COL["fz_rf"]], rtol=1e-12)
    np.testing.assert_allclose(h[:, COL["fz_lr"]], h[:, COL["fz_rr"]], rtol=1e-12)
    np.testing.assert_allclose(h[-1, FZ], quasi_static_axle_loads(veh, 0.0, lift, 0.0, m_y),
                               rtol=1e-9)
    assert np.abs(h[:, COL["y"]]).max() < 1e-9        # holds its line: no drift in 60 s
    assert np.abs(h[:, COL["psi"]]).max() < 1e-9
    assert np.abs(h[:, COL["steer"]]).max() < 1e-9


def test_driver_brings_an_initial_offset_back(truck):
    # not trivial equilibrium: a steady 10 m/s crosswind from rest; the driver returns to y = 0
    w = ramped_wind(10.0, 0.01, 60.0)[None]
    _, hist = simulate(truck, V60, 0.9, 0.0, w, 0.01, 60.0, record_every=100)
    y = hist[0][:, COL["y"]]
    assert np.abs(y).max() > 1e-3
    assert abs(y[-1]) < 0.01 * np.abs(y).max()


@pytest.mark.parametrize("name,u0", [("truck", 20.0), ("car", 25.0), ("bus", 25.0),
                                     ("van", 12.0)])
def test_steady_crosswind_unloading_equals_the_quasi_static_balance(catalogue, name, u0):
    veh = RoadVehicle.from_catalogue(catalogue[name])
    w = ramped_wind(u0, 0.01, 30.0)[None]            # figure 4.9: 1 s ramp, then held
    _, hist = simulate(veh, V60, 0.9, 0.0, w, 0.01, 30.0, record_every=1000)
    end = hist[0][-1]
    # loads from the coefficient curves at the steady relative wind (heading psi, no drift)
    v_res, beta = relative_wind(u0, V60, 0.0)
    beta = beta + end[COL["psi"]]                     # the body is yawed, its course is 0
    _, side, lift, m_x, m_y, _ = veh.coefficients.loads(v_res, beta)
    assert end[COL["side_force"]] == pytest.approx(side, rel=0.01)
    expected = quasi_static_axle_loads(veh, side, lift, m_x, m_y)
    static = veh.static_wheel_loads()
    unloading = 1.0 - end[FZ] / static
    np.testing.assert_allclose(unloading, 1.0 - expected / static, rtol=0.02)
    # the quasi-static model's new per-axle output gives the same windward ratios
    ratios = axle_load_ratios(u0, V60, 0.0, veh, heading=end[COL["psi"]])
    np.testing.assert_allclose(ratios, expected[[1, 3]] / static[[1, 3]], rtol=1e-12)
    np.testing.assert_allclose(end[FZ][[1, 3]] / static[[1, 3]], ratios, rtol=0.02)


def test_rigid_axle_balance_is_the_quasi_static_models_balance(truck, catalogue):
    # the windward side's two wheels of the rigid balance give (m g - F_L)/2 - M_x / T
    v_res, beta = relative_wind(22.0, V60, 0.0)
    _, side, lift, m_x, m_y, _ = truck.coefficients.loads(v_res, beta)
    rigid = quasi_static_axle_loads(truck, side, lift, m_x, m_y, compliant=False)
    weight = truck.static_wheel_loads().sum()
    windward = rigid[1] + rigid[3]
    model = QuasiStaticModel.from_vehicle(catalogue["truck"])
    over, _ = utilisation(22.0, V60, 0.0, model, 0.9)
    # the quasi-static model uses the whole mass: its utilisation is (F_L + 2 M_x/T)/(m g)
    assert float(over) == pytest.approx((lift + 2.0 * m_x / truck.track_width)
                                        / (truck.mass * GRAVITY), rel=1e-12)
    assert windward == pytest.approx(0.5 * (weight - lift) - m_x / truck.track_width,
                                     rel=1e-12)
    # roll compliance unloads more than the rigid balance, the rear (lighter) axle first
    compliant = quasi_static_axle_loads(truck, side, lift, m_x, m_y)
    assert compliant[3] < rigid[3] and compliant[1] < rigid[1]
    static = truck.static_wheel_loads()
    assert compliant[3] / static[3] < compliant[1] / static[1]


def _front_axle_friction_limit(veh, friction):
    """Crosswind at which the front axle's steady lateral demand (side force and yawing moment
    shared by the axles) reaches the largest lateral force its two Dugoff tyres can give at
    their steady loads: ``max over alpha`` of eq. 4.22 at ``S = 0``, which is below ``mu F_z``
    by the speed reduction ``1 - kappa_r u tan(alpha)`` of eq. 4.24."""
    c = veh.coefficients
    lf, lr = veh.cg_to_front_axle, veh.cg_to_rear_axle
    alpha = np.linspace(1e-4, 1.2, 24001)

    def margin(u):
        v_res, beta = relative_wind(u, V60, 0.0)
        _, side, lift, m_x, m_y, m_z = c.loads(v_res, beta)
        m_z_cg = m_z - 0.5 * (lr - lf) * side
        demand = (side * lr + m_z_cg) / (lf + lr)
        loads = quasi_static_axle_loads(veh, side, lift, m_x, m_y)
        capacity = 0.0
        for fz in loads[:2]:
            _, fy = dugoff_forces(0.0, alpha, fz, friction, 0.0, veh.cornering_front, V60,
                                  veh.adhesion_reduction)
            capacity += fy.max()
        return capacity - demand
    return optimize.brentq(margin, 5.0, 80.0)


def test_wet_sideslip_onset_is_at_the_friction_limit(car):
    u_c = _front_axle_friction_limit(car, 0.5)
    u = np.array([0.97, 1.03]) * u_c
    w = np.stack([ramped_wind(x, 0.01, 20.0) for x in u])
    perf, _ = simulate(car, V60, 0.5, 0.0, w, 0.01, 20.0)
    g = road_performance(perf)
    assert g["drift"][0] > 0.0 and perf[0, 2] < 0.2     # holds its line below the limit
    assert g["drift"][1] < 0.0                            # slides off above it
    assert g["overturning"][1] > 0.0                      # by sideslip, not overturning
    # dry road: the same winds are held
    perf_dry, _ = simulate(car, V60, 0.9, 0.0, w, 0.01, 20.0)
    assert np.all(road_performance(perf_dry)["drift"] > 0.0)


def test_truck_responses_behave_as_figures_4_10_to_4_15(truck):
    speeds = np.array([15.0, 20.0, 25.0])
    w = np.stack([ramped_wind(u, 0.01, 30.0) for u in speeds])
    perf, hist = simulate(truck, V60, 0.9, 0.0, w, 0.01, 30.0, record_every=10)
    y = hist[:, :, COL["y"]]
    steer = hist[:, :, COL["steer"]]
    # figure 4.10: the offset grows, then the driver corrects it back towards zero
    peak = np.abs(y).max(axis=1)
    assert np.all(np.diff(peak) > 0.0)
    assert np.all(np.abs(y[:, -1]) < 0.05 * peak)
    # figure 4.15: larger wind, larger steering (into the wind: to the right, negative)
    assert np.all(np.diff(np.abs(steer).max(axis=1)) > 0.0)
    assert np.all(steer[:, -1] < 0.0)
    # figure 4.13: leeward (left) loads rise, windward (right) loads fall; rear right lightest
    static = truck.static_wheel_loads()
    end = hist[:, -1, FZ]
    assert np.all(end[:, [0, 2]] > static[[0, 2]]) and np.all(end[:, [1, 3]] < static[[1, 3]])
    ratio = end / static
    assert np.all(ratio[:, 3] < ratio[:, 1])
    assert np.all(np.diff(perf[:, 1]) < 0.0)


def _solve_reference(veh, wind_samples, dt_in, duration, driver, t_eval):
    t_in = np.arange(wind_samples.size) * dt_in
    rhs = reference_rhs(veh, V60, 0.9, 0.0, driver, lambda t: np.interp(t, t_in, wind_samples))
    return integrate.solve_ivp(rhs, (0.0, duration), np.zeros(N_STATES), method="RK45",
                               rtol=1e-8, atol=1e-10, t_eval=t_eval, max_step=0.01)


@pytest.mark.parametrize("driver", [PIDDriver(), PIDDriver(enabled=False)],
                         ids=["driver", "no_driver"])
def test_kernel_agrees_with_solve_ivp_rk45(truck, driver):
    dt_in, duration = 0.01, 6.0
    t = np.arange(int(duration / dt_in) + 1) * dt_in
    wind = np.minimum(t, 1.0) * 15.0 + one_minus_cosine(t, 8.0, 3.5, 3.0)
    perf, hist = simulate(truck, V60, 0.9, 0.0, wind[None], dt_in, duration, driver=driver,
                          record_every=100)
    h = hist[0]
    sol = _solve_reference(truck, wind, dt_in, duration, driver, h[:, 0])
    assert sol.success
    fz_ref = reference_wheel_loads(truck, sol.y).T
    np.testing.assert_allclose(h[:, FZ], fz_ref, rtol=0.005)
    for col, row in (("y", 0), ("psi", 1)):
        scale = np.abs(sol.y[row]).max()
        assert np.abs(h[:, COL[col]] - sol.y[row]).max() < 0.005 * scale


@pytest.mark.parametrize("name", ["car", "van", "bus", "truck"])
def test_fixed_step_converges(catalogue, name):
    # the default 2 ms step against 0.25 ms: performance values within 1e-5 (absolute, they
    # are ratios, metres and radians of order 0.01-1)
    veh = RoadVehicle.from_catalogue(catalogue[name])
    t = np.arange(1001) * 0.01
    u = 6.0 if name == "van" else 12.0
    wind = (np.minimum(t, 1.0) * u + one_minus_cosine(t, 6.0, 5.0, 2.0))[None]
    fine, _ = simulate(veh, V60, 0.5, 0.0, wind, 0.01, 10.0, dt=2.5e-4)
    default, _ = simulate(veh, V60, 0.5, 0.0, wind, 0.01, 10.0)
    np.testing.assert_allclose(default, fine, atol=1e-5)
    coarse, _ = simulate(veh, V60, 0.5, 0.0, wind, 0.01, 10.0, dt=3e-3)
    assert np.abs(coarse - fine).max() > np.abs(default - fine).max()


def test_long_gust_dynamic_unloading_equals_quasi_static(truck):
    # a 20-s 1-cos gust: the dynamic minimum wheel load ratio per axle equals the quasi-static
    # balance at the gust's peak (the driver holds the line, so no lateral acceleration)
    t = np.arange(4001) * 0.01
    wind = 15.0 + one_minus_cosine(t, 10.0, 20.0, 20.0)
    perf, hist = simulate(truck, V60, 0.9, 0.0, wind[None], 0.01, 40.0, record_every=10)
    h = hist[0]
    k = np.argmax(h[:, COL["u"]])
    v_res, beta = relative_wind(25.0, V60, 0.0)
    beta = beta + h[k, COL["psi"]]
    _, side, lift, m_x, m_y, _ = truck.coefficients.loads(v_res, beta)
    qs = quasi_static_axle_loads(truck, side, lift, m_x, m_y) / truck.static_wheel_loads()
    assert perf[0, 0] == pytest.approx(qs[1], rel=0.02)
    assert perf[0, 1] == pytest.approx(qs[3], rel=0.02)


def test_performance_modes_separately_and_combined():
    perf = np.array([[0.3, -0.1, 0.2, 0.05, 0.4],    # rear wheel lifted
                     [0.5, 0.4, 0.7, 0.05, 0.9],      # drifted 0.7 m
                     [0.5, 0.4, 0.1, 0.25, 0.3]])     # rotated 0.25 rad
    g = road_performance(perf)
    np.testing.assert_allclose(g["overturning"], [-0.1, 0.4, 0.4])
    np.testing.assert_allclose(g["drift"], [0.3, -0.2, 0.4])
    np.testing.assert_allclose(g["yaw"], [0.15, 0.15, -0.05])
    np.testing.assert_allclose(g["combined"], [-0.1, -0.2, -0.05])
    assert LATERAL_LIMIT == 0.5


def test_rolled_over_sample_stops_and_reports_failure(catalogue):
    van = RoadVehicle.from_catalogue(catalogue["van"])
    perf, _ = simulate(van, V60, 0.9, 0.0, ramped_wind(35.0, 0.01, 10.0)[None], 0.01, 10.0)
    assert np.all(np.isfinite(perf))
    assert road_performance(perf)["overturning"][0] <= 0.0


@pytest.mark.parametrize("kwargs,field", [
    (dict(speed=0.5), "speed"), (dict(speed=np.nan), "speed"), (dict(friction=0.0), "friction"),
    (dict(alpha_w=2.0), "alpha_w"), (dict(winds=-np.ones((1, 3))), "winds"),
    (dict(winds=np.ones(3)), "winds"), (dict(dt=0.05), "dt"), (dict(duration=-1.0), "duration"),
    (dict(factors=np.ones((2, 6))), "factors"),
])
def test_out_of_range_inputs_are_refused_naming_the_field(truck, kwargs, field):
    args = dict(speed=V60, friction=0.9, alpha_w=0.0, winds=np.ones((1, 3)), dt_in=0.1,
                duration=1.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=field):
        simulate(truck, **args)


def test_trailer_classes_are_refused_by_the_two_axle_model(catalogue):
    with pytest.raises(ValueError, match="single-body"):
        RoadVehicle.from_catalogue(catalogue["car_trailer"])


def test_kernel_agrees_with_solve_ivp_on_a_rough_road(truck):
    from cw_ros.vehicles.road_profile import wheel_profiles
    dt_in, duration = 0.01, 2.0
    t = np.arange(int(duration / dt_in) + 1) * dt_in
    wind = np.minimum(t, 1.0) * 15.0
    roads = wheel_profiles(1, V60, truck.wheelbase, dt_in, duration, rng=5)
    perf, hist = simulate(truck, V60, 0.9, 0.0, wind[None], dt_in, duration, roads=roads,
                          record_every=50)
    h = hist[0]

    def road(tk):
        return np.array([np.interp(tk, t, roads[0, i]) for i in range(4)])
    rhs = reference_rhs(truck, V60, 0.9, 0.0, PIDDriver(), lambda tk: np.interp(tk, t, wind),
                        road)
    sol = integrate.solve_ivp(rhs, (0.0, duration), np.zeros(N_STATES), method="RK45",
                              rtol=1e-8, atol=1e-10, t_eval=h[:, 0], max_step=dt_in)
    assert sol.success
    zr = np.stack([road(tk) for tk in sol.t], axis=1)
    fz_ref = reference_wheel_loads(truck, sol.y, zr).T
    np.testing.assert_allclose(h[:, FZ], fz_ref, rtol=0.005)
