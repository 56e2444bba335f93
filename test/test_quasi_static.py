"""Tests of cw_ros.vehicles.quasi_static: closed forms, plain Monte Carlo, dissertation figures."""

import numpy as np
import pytest
from scipy import optimize, stats

from cw_ros.aero.coefficients import CoefficientCurve, CoefficientSet
from cw_ros.vehicles.catalogue import default_vehicle_directory, load_catalogue
from cw_ros.vehicles.quasi_static import (AIR_DENSITY, FRICTION, GRAVITY, QuasiStaticModel,
                                          conditional_failure_probability, critical_total_wind,
                                          failure_probability, gust_loads, utilisation)
from cw_ros.wind.profile import turbulence_std

KMH = 1 / 3.6


def _box(c_side=1.0, c_lift=0.4, c_roll=0.6, b=0.0, cov=0.1, mass=7500.0, lever=2.0,
         unloading_limit=1.0, sideslip=True):
    """A box vehicle with constant-in-shape coefficients (b = 0: pure sin form, flat lift)."""
    coeffs = CoefficientSet(
        "box", reference_area=20.0, reference_height=4.0,
        side_force=CoefficientCurve(c_side, b, cov, "test"),
        lift=CoefficientCurve(c_lift, c_lift, cov, "test"),
        rolling_moment=CoefficientCurve(c_roll, b, cov, "test"))
    return QuasiStaticModel(mass, lever, coeffs, unloading_limit, sideslip)


def test_loads_on_a_standing_vehicle_in_a_pure_crosswind_are_eq_3_9_by_hand():
    # psi = 90 deg: F = 1/2 rho u^2 A C90, M_x = 1/2 rho u^2 A h C_Mx90
    side, lift, roll = gust_loads(30.0, 0.0, 0.0, _box(b=0.3))
    q = 0.5 * AIR_DENSITY * 900.0
    assert side == pytest.approx(q * 20.0 * 1.0)
    assert lift == pytest.approx(q * 20.0 * 0.4)
    assert roll == pytest.approx(q * 20.0 * 4.0 * 0.6)


def test_overturning_wind_of_a_standing_box_equals_the_closed_form():
    # Standing vehicle, wind at 90 deg: psi = 90 deg, all coefficients constant.  Windward
    # wheel load (m g - L)/2 - M/T = 0  <=>  q A (C_L + 2 h C_Mx / T) = m g  (Baker 1986).
    m = _box()
    q = 7500 * GRAVITY / (20.0 * (0.4 + 2 * 4.0 * 0.6 / 2.0))
    expected = np.sqrt(2 * q / AIR_DENSITY)
    assert critical_total_wind(0.0, 0.0, m, friction=5.0) == pytest.approx(expected, rel=1e-9)


def test_rail_unloading_limit_scales_the_critical_dynamic_pressure():
    # eq. 5.1: dQ >= 0.9 instead of 1 -> q_crit scales by 0.9, u_crit by sqrt(0.9)
    road = critical_total_wind(0.0, 0.0, _box(sideslip=False), None)
    rail = critical_total_wind(0.0, 0.0, _box(sideslip=False, unloading_limit=0.9), None)
    assert rail / road == pytest.approx(np.sqrt(0.9), rel=1e-9)


def test_sideslip_of_a_moving_vehicle_equals_the_closed_form():
    # No lift, pure sin form: F_S = q A C_S sin(psi) = rho/2 A C_S V u (V sin psi = u cos 0).
    # Sideslip when rho/2 A C_S V u = mu m g; with V^2 = u^2 + v0^2:
    #   u^4 + v0^2 u^2 - K^2 = 0,  K = 2 mu m g / (rho A C_S).
    m = _box(c_lift=0.0, c_roll=0.0)
    v0, mu = 25.0, 0.5
    k = 2 * mu * 7500 * GRAVITY / (AIR_DENSITY * 20.0 * 1.0)
    expected = np.sqrt((-v0 ** 2 + np.sqrt(v0 ** 4 + 4 * k ** 2)) / 2)
    assert critical_total_wind(v0, 0.0, m, friction=mu) == pytest.approx(expected, rel=1e-9)


def test_utilisation_is_linear_in_the_coefficient_factors():
    m = _box(b=0.3)
    base = utilisation(30.0, 20.0, 0.4, m, 0.9)
    doubled = utilisation(30.0, 20.0, 0.4, m, 0.9, factors=(2.0, 2.0, 2.0))
    np.testing.assert_allclose(doubled, np.array(base) * 2.0, rtol=1e-12)


def test_conditional_probability_equals_half_normal_tail_beyond_critical_gust():
    # Slow, obvious version: for each factor sample, brentq the first failing total wind above
    # u0 and take scipy's half-normal survival function at (u_c - u0) / sigma_u' (eq. 2.74-2.76)
    m = _box(b=0.3)
    rng = np.random.default_rng(11)
    factors = m.coefficients.sample_factors(12, rng)
    u0s = np.array([10.0, 18.0, 26.0])
    v0, alpha = 60 * KMH, np.deg2rad(30)
    fast = conditional_failure_probability(u0s, v0, alpha, m, [0.5], factors, 4.0, 0.05)[0]
    for iu, u0 in enumerate(u0s):
        sigma = turbulence_std(u0, 4.0, 0.05)
        for s, f in enumerate(factors):
            uc = critical_total_wind(v0, alpha, m, 0.5, factors=f, u_start=u0, u_max=200)
            slow = stats.halfnorm(scale=sigma).sf(uc - u0)
            assert fast[iu, s] == pytest.approx(slow, rel=1e-3, abs=1e-14)


def test_conditional_monte_carlo_agrees_with_plain_monte_carlo():
    # Plain MC: draw A ~ half-normal per coefficient sample and count failures anywhere on the
    # gust's rise [u0, u0 + A].  Same factor samples, so the difference is only the A draws:
    # its SD is sqrt(E[p(1-p)]/N) <= 0.5/sqrt(N); 5 SD -> false failure < 1e-6.
    m = _box(b=0.3, mass=4000.0)
    u0, v0, alpha, mu = 20.0, 80 * KMH, 0.0, 0.5
    rng = np.random.default_rng(2024)
    n = 40_000
    factors = m.coefficients.sample_factors(n, rng)
    cond = conditional_failure_probability([u0], v0, alpha, m, [mu], factors, 4.0, 0.05)[0, 0]
    sigma = turbulence_std(u0, 4.0, 0.05)
    amplitude = stats.halfnorm(scale=sigma).rvs(n, random_state=rng)
    rise = np.linspace(0.0, 1.0, 41)
    u = u0 + amplitude[:, None] * rise[None, :]
    over, slip = utilisation(u, v0, alpha, m, mu, factors=tuple(factors.T[:, :, None]))
    plain = (np.maximum(over, slip) >= 1.0).any(axis=1)
    sd = np.sqrt(np.mean(cond * (1 - cond)) / n)
    assert 0.02 < plain.mean() < 0.98   # a case where both estimators are informative
    assert abs(plain.mean() - cond.mean()) < 5 * sd + 1e-3   # 1e-3: rise discretisation


def test_confidence_bound_is_above_the_estimate_and_clipped():
    m = _box(b=0.3)
    r = failure_probability(22.0, 60 * KMH, 0.0, m, 0.5, n_samples=500, rng=3)
    assert 0.0 < r.estimate < r.upper <= 1.0
    assert r.upper == pytest.approx(r.estimate + stats.norm.ppf(0.95) * r.std_error)
    sure = failure_probability(45.0, 100 * KMH, 0.0, _box(mass=300.0), 0.5, 200, 3)
    assert sure.estimate == pytest.approx(1.0) and sure.upper == 1.0


def test_probability_rises_with_mean_wind_and_falls_with_mass():
    u0 = np.arange(4.0, 40.0, 2.0)
    factors = _box().coefficients.sample_factors(200, 1)
    light = conditional_failure_probability(u0, 20.0, 0.0, _box(mass=3000), [0.9], factors,
                                            4.0, 0.05)[0].mean(axis=1)
    heavy = conditional_failure_probability(u0, 20.0, 0.0, _box(mass=9000), [0.9], factors,
                                            4.0, 0.05)[0].mean(axis=1)
    assert np.all(np.diff(light) >= 0.0) and np.all(heavy <= light) and heavy[-1] < light[-1]


def test_wet_road_is_never_safer_than_dry(catalogue):
    for name in ("car", "van", "truck", "car_trailer", "car_light_trailer", "bus"):
        m = QuasiStaticModel.from_vehicle(catalogue[name])
        dry = failure_probability(20.0, 60 * KMH, 0.0, m, FRICTION["dry"], 300, 5).estimate
        wet = failure_probability(20.0, 60 * KMH, 0.0, m, FRICTION["wet"], 300, 5).estimate
        assert wet >= dry, name


def test_rail_vehicle_ignores_friction(catalogue):
    m = QuasiStaticModel.from_vehicle(catalogue["train"])
    assert not m.sideslip and m.unloading_limit == 0.9
    # the rail model has no sideslip mode: the friction coefficient cannot change anything,
    # so the same seed must give the very same estimate whatever friction is passed
    a = failure_probability(25.0, 160 * KMH, 0.0, m, None, 200, 1)
    for mu in (FRICTION["dry"], FRICTION["wet"], 0.05):
        b = failure_probability(25.0, 160 * KMH, 0.0, m, mu, 200, 1)
        assert (b.estimate, b.std_error, b.upper) == (a.estimate, a.std_error, a.upper)
    assert 0.0 < a.estimate < 1.0


def _critical_mean_wind(model, p, v0, alpha, mu, n=2000, seed=9):
    """u0 at which the model's P_G reaches p (brentq on log P, independent of surfaces)."""
    def f(u0):
        est = failure_probability(u0, v0, alpha, model, mu, n, seed).estimate
        return np.log(max(est, 1e-300)) - np.log(p)
    return optimize.brentq(f, 5.0, 60.0, xtol=0.01)


def test_car_critical_wind_speeds_match_the_dissertation_figures(catalogue):
    # Dissertation section 7.3 (figures 7.8, 7.11): car at 60 km/h, alpha_w = 0, P_G = 1e-2:
    # about 28 m/s dry and 21 m/s wet; section 7.4.2: P_G = 5e-3 wet: about 20.5 m/s.  The
    # dissertation used a dynamic model with a driver; the quasi-static model must agree on the
    # magnitude (tolerance 15 %), not exactly.  Chapter 7 does not say at which height its u0
    # is; here u0 is at the class's reference height (1.5 m for the car).
    car = QuasiStaticModel.from_vehicle(catalogue["car"])
    v0 = 60 * KMH
    assert _critical_mean_wind(car, 1e-2, v0, 0.0, 0.9) == pytest.approx(28.0, rel=0.15)
    assert _critical_mean_wind(car, 1e-2, v0, 0.0, 0.5) == pytest.approx(21.0, rel=0.15)
    assert _critical_mean_wind(car, 5e-3, v0, 0.0, 0.5) == pytest.approx(20.5, rel=0.15)


def test_light_trailer_critical_wind_speeds_match_figure_7_19(catalogue):
    # Figure 7.19 (wet, alpha_w = 0, 60 km/h): car with light trailer, P_G = 2e-2 at
    # u0 = 15 m/s and 5e-3 at 13.5 m/s; tolerance 20 % (different model, see above).
    trailer = QuasiStaticModel.from_vehicle(catalogue["car_light_trailer"])
    v0 = 60 * KMH
    assert _critical_mean_wind(trailer, 2e-2, v0, 0.0, 0.5) == pytest.approx(15.0, rel=0.2)
    assert _critical_mean_wind(trailer, 5e-3, v0, 0.0, 0.5) == pytest.approx(13.5, rel=0.2)


def test_order_of_classes_follows_the_dissertation_where_the_models_agree(catalogue):
    # Figure 7.9 (dry, 60 km/h, alpha_w = 0): the car is the least sensitive of car, van,
    # truck and car with light trailer; figure 7.12 (wet): the car with large trailer fails
    # more often than truck and bus (sideslip of the light trailer unit).
    def p(name, mu, u0=22.0):
        m = QuasiStaticModel.from_vehicle(catalogue[name])
        return failure_probability(u0, 60 * KMH, 0.0, m, mu, 500, 4).estimate

    dry = {n: p(n, 0.9) for n in ("car", "van", "truck", "car_light_trailer")}
    assert min(dry, key=dry.get) == "car"
    wet = {n: p(n, 0.5) for n in ("car_trailer", "truck", "bus")}
    assert max(wet, key=wet.get) == "car_trailer"


def test_invalid_inputs_are_refused():
    m = _box()
    with pytest.raises(ValueError, match="friction"):
        utilisation(10.0, 0.0, 0.0, m, None)
    with pytest.raises(ValueError, match="mean_speeds"):
        conditional_failure_probability([0.0], 0.0, 0.0, m, [0.9], np.ones((2, 3)), 4.0, 0.05)
    with pytest.raises(ValueError, match="factors"):
        conditional_failure_probability([5.0], 0.0, 0.0, m, [0.9], np.ones((2, 2)), 4.0, 0.05)
    with pytest.raises(ValueError, match="mass"):
        QuasiStaticModel(-1.0, 2.0, m.coefficients)
    with pytest.raises(ValueError, match="unloading_limit"):
        QuasiStaticModel(1.0, 2.0, m.coefficients, unloading_limit=1.5)


def test_truck_wind_angle_effect_follows_figures_7_14_and_7_15(catalogue):
    # Figure 7.14 (truck, 60 km/h, dry): P_G is highest at alpha_w = 30 deg, above 0 deg, and
    # much lower at 60 deg (figure 7.15).  Same samples at every angle (common random numbers).
    truck = QuasiStaticModel.from_vehicle(catalogue["truck"])

    def p(deg):
        return failure_probability(24.0, 60 * KMH, np.deg2rad(deg), truck, 0.9, 1000, 8).estimate

    p0, p30, p60 = p(0), p(30), p(60)
    assert p30 > p0 > 10 * p60


def test_per_axle_ratios_are_new_outputs_beside_the_whole_vehicle_balance():
    # the existing utilisation is unchanged; the per-axle ratios of the rigid balance average
    # to the whole-vehicle windward load (m g - F_L)/2 - M_x/T when the axles share equally
    from cw_ros.vehicles.quasi_static import axle_load_ratios
    from cw_ros.vehicles.road_vehicle import RoadVehicle
    truck = RoadVehicle.from_catalogue(load_catalogue(default_vehicle_directory())["truck"])
    rigid = axle_load_ratios(25.0, 60 / 3.6, 0.0, truck, compliant=False)
    compliant = axle_load_ratios(25.0, 60 / 3.6, 0.0, truck)
    assert np.all(compliant < rigid) and rigid[1] < rigid[0]    # the lighter rear lifts first
    static = truck.static_wheel_loads()
    windward = rigid[0] * static[1] + rigid[1] * static[3]
    c = truck.coefficients
    from cw_ros.aero.relative_wind import relative_wind
    v, b = relative_wind(25.0, 60 / 3.6, 0.0)
    _, side, lift, m_x, _, _ = c.loads(v, b)
    assert windward == pytest.approx(0.5 * (static.sum() - lift) - m_x / truck.track_width)
