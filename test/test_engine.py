"""Tests of cw_ros.warning.engine with the risk policy.

The surfaces here are built from a closed form that is log-linear in each axis,
``ln P_G = (u0 - c) / s + b (v0 - 20) + g alpha_w (+ w on a wet road)``, so multilinear
interpolation in log P (the surface contract) reproduces it exactly and every expected value
below is computed from the formula and the log law (eq. 2.4) directly, not by the engine.
"""

import dataclasses
import math
import pathlib

import numpy as np
import pytest

from cw_ros.surfaces import Surface
from cw_ros.warning.engine import DecisionEngine
from cw_ros.messages import ADVISORY, CLOSED, NONE, RESTRICTED
from cw_ros.warning.site import load_site, load_site_surfaces, site_from_dict
from cw_ros.wind.statistics import QUALITY_DEGRADED, QUALITY_OK, QUALITY_STALE, WindSnapshot

S, B, G, WET = 2.0, 0.05, 0.3, 1.0  # e-folding speed, per m/s of v0, per rad, wet shift
U_AXIS = np.arange(0.0, 42.0, 2.0)
V_AXIS = np.arange(0.0, 45.0, 5.0)
A_AXIS = np.linspace(-np.pi / 2, np.pi / 2, 5)
Z0 = 0.05


def log_p(u0, v0, alpha, c, wet=False):
    return (u0 - c) / S + B * (v0 - 20.0) + G * alpha + (WET if wet else 0.0)


def make_surface(name, c, upper_factor=1.5):
    uu, vv, aa = np.meshgrid(U_AXIS, V_AXIS, A_AXIS, indexing="ij")
    dry = np.minimum(np.exp(log_p(uu, vv, aa, c)), 1.0)
    wet = np.minimum(np.exp(log_p(uu, vv, aa, c, wet=True)), 1.0)
    p = np.stack([dry, wet], axis=-1)
    return Surface(name, U_AXIS, V_AXIS, A_AXIS, ("dry", "wet"), p,
                   np.minimum(p * upper_factor, 1.0),
                   {"model": "closed-form test", "model_version": "1",
                    "reference_height": 10.0, "roughness_length": Z0})


# critical offsets c: the light, high-sided classes reach a given P_G at lower wind
C = {"car_light_trailer": 24.0, "van": 26.0, "truck": 28.0, "car": 34.0}


def site_dict(**over):
    d = {
        "site_id": "test_site", "bearing_deg": 0.0, "two_way": False, "exposed_length": 500.0,
        "anemometers": [
            {"id": "a10", "topic": "/w/a10", "height": 10.0, "roughness_length": Z0},
            {"id": "a6", "topic": "/w/a6", "height": 6.0, "roughness_length": Z0},
        ],
        "classes": {name: {"reference_speed_kmh": 72.0} for name in C},  # 20 m/s
        "road_conditions": ["dry", "wet", "icy"], "stale_after": 10.0, "hold_time": 600.0,
        "fail_safe_level": "restricted",
    }
    d.update(over)
    return d


def make_engine(surfaces=None, **over):
    site = site_from_dict(site_dict(**over), "/tmp/test_site.yaml")
    if surfaces is None:
        surfaces = {name: make_surface(name, c) for name, c in C.items()}
    return DecisionEngine(site, surfaces)


def snap(mean, stamp, direction=math.pi / 2, gust=math.nan, quality=QUALITY_OK, ti=math.nan,
         gust_rate=0.4):
    return WindSnapshot(quality=quality, window=600.0, sample_count=6000, rejected_count=0,
                        mean_speed=mean, std_speed=math.nan, turbulence_intensity=ti,
                        max_gust=gust, gust_factor=gust / mean if mean else math.nan,
                        mean_direction=direction, wind_angle=math.nan, weibull_shape=math.nan,
                        weibull_scale=math.nan, gust_rate=gust_rate,
                        mean_gust_duration=1 / (2 * gust_rate), mean_gust_amplitude=math.nan,
                        stamp=stamp)


def level_of(p, advisory=5e-3, restricted=2e-2):
    return NONE if p < advisory else ADVISORY if p < restricted else RESTRICTED


def by_class(decision):
    return {v.vehicle_class: v for v in decision.vehicles}


def test_probability_and_level_follow_the_surface_at_the_reference_height():
    engine = make_engine()
    u6 = 15.0  # at 6 m; the surfaces' u0 is at 10 m over the same terrain (eq. 2.4)
    u10 = u6 * math.log(10.0 / Z0) / math.log(6.0 / Z0)
    d = engine.update(100.0, {"a6": snap(u6, 100.0)})  # wind from the east, northbound: alpha 0
    for name, c in C.items():
        v = by_class(d)[name]
        p = math.exp(log_p(u10, 20.0, 0.0, c))
        assert v.failure_probability == pytest.approx(p, rel=1e-9)
        assert v.failure_probability_upper == pytest.approx(1.5 * p, rel=1e-9)
        assert v.failure_rate == pytest.approx(0.4 * 1.5 * p, rel=1e-9)  # eq. 5.18, upper bound
        expected = level_of(1.5 * p)
        if expected == RESTRICTED:
            # the closed form fixes which: the highest speed whose upper bound stays at the
            # safety level, 1.5 exp((u - c)/S + B (v - 20)) = 2e-2, against min_speed 30 km/h
            v_star = 20.0 + (math.log(2e-2 / 1.5) - (u10 - c) / S) / B
            expected = RESTRICTED if v_star >= 30.0 / 3.6 else CLOSED
            if expected == RESTRICTED:
                assert v.speed_limit == pytest.approx(v_star, abs=0.05)
        assert v.level == expected, (name, v.level, expected)
    assert not d.fail_safe and d.policy == "risk"
    assert d.mean_speed == u6


def test_crossing_probability_of_eq_5_20_is_reported():
    engine = make_engine()
    d = engine.update(0.0, {"a10": snap(18.0, 0.0)})
    truck = by_class(d)["truck"]
    lam = 0.4 * 1.5 * math.exp(log_p(18.0, 20.0, 0.0, C["truck"]))
    crossing = 1 - math.exp(-lam * 500.0 / 20.0)  # exposed 500 m at 20 m/s
    assert f"P per crossing {crossing:.2e}" in truck.reason


def test_estimate_instead_of_upper_bound_when_configured():
    engine = make_engine(use_upper_bound=False)
    # P_G estimate between the thresholds while the upper bound is above 2e-2
    c = C["truck"]
    u = c + S * (math.log(0.015))  # estimate 1.5e-2 at alpha 0, v0 20 m/s
    assert by_class(engine.update(0.0, {"a10": snap(u, 0.0)}))["truck"].level == ADVISORY
    engine_up = make_engine()
    assert by_class(engine_up.update(0.0, {"a10": snap(u, 0.0)}))["truck"].level >= RESTRICTED


def test_speed_limit_keeps_p_g_at_the_safety_level():
    engine = make_engine(use_upper_bound=False)
    c = C["truck"]
    u = c + S * math.log(0.03)  # P_G 3e-2 at 20 m/s: above the safety level
    truck = by_class(engine.update(0.0, {"a10": snap(u, 0.0)}))["truck"]
    assert truck.level == RESTRICTED
    # ln 0.02 = (u - c)/S + B (v - 20)  ->  v*
    v_star = 20.0 + (math.log(0.02) - (u - c) / S) / B
    assert v_star - 0.25 - 1e-9 <= truck.speed_limit <= v_star + 1e-9
    assert "km/h" in truck.reason


def test_closed_when_no_practicable_speed_keeps_the_safety_level():
    engine = make_engine(use_upper_bound=False)
    c = C["truck"]
    # at the minimum speed of 30 km/h P_G is still above 2e-2
    u = c + S * (math.log(0.02) - B * (30 / 3.6 - 20.0)) + 0.5
    assert by_class(engine.update(0.0, {"a10": snap(u, 0.0)}))["truck"].level == CLOSED


def test_critical_wind_speed_is_the_anemometer_mean_of_the_next_level():
    engine = make_engine(use_upper_bound=False)
    d = engine.update(0.0, {"a6": snap(5.0, 0.0)})
    for name, c in C.items():
        v = by_class(d)[name]
        assert v.level == NONE
        u10 = c + S * math.log(5e-3)  # ln 5e-3 = (u - c)/S at v0 20 m/s, alpha 0
        u6 = u10 * math.log(6.0 / Z0) / math.log(10.0 / Z0)
        assert v.critical_wind_speed == pytest.approx(u6, rel=1e-9)


def test_levels_rise_at_once_in_class_order_and_fall_only_after_the_hold_time():
    engine = make_engine()
    first_raised = {}
    t = 0.0
    for u in np.arange(5.0, 30.0, 0.25):  # a rising storm, one decision per 10 s
        d = engine.update(t, {"a10": snap(float(u), t)})
        for v in d.vehicles:
            if v.level >= ADVISORY and v.vehicle_class not in first_raised:
                first_raised[v.vehicle_class] = u
        t += 10.0
    order = sorted(first_raised, key=first_raised.get)
    assert order == sorted(C, key=C.get)  # lightest, high-sided ones first
    assert all(v.level == CLOSED for v in d.vehicles if v.vehicle_class != "car")
    # the wind drops to calm: nothing falls before 600 s of hold ...
    t_drop = t
    for k in range(59):
        d = engine.update(t, {"a10": snap(5.0, t)})
        assert by_class(d)["truck"].level == CLOSED, k
        assert "held at CLOSED" in by_class(d)["truck"].reason
        t += 10.0
    assert t - 10.0 - t_drop < 600.0
    d = engine.update(t_drop + 600.0, {"a10": snap(5.0, t_drop + 600.0)})
    assert by_class(d)["truck"].level == NONE and d.changed


def test_hold_falls_to_the_highest_level_seen_during_the_hold():
    engine = make_engine(use_upper_bound=False)
    c = C["truck"]
    u_closed, u_adv = 40.0, c + S * math.log(0.01)  # P_G 1e-2: ADVISORY
    engine.update(0.0, {"a10": snap(u_closed, 0.0)})
    engine.update(100.0, {"a10": snap(5.0, 100.0)})
    engine.update(300.0, {"a10": snap(u_adv, 300.0)})   # an advisory-level gusty spell
    d = engine.update(700.0, {"a10": snap(5.0, 700.0)})  # 600 s after the fall began
    assert by_class(d)["truck"].level == ADVISORY
    d = engine.update(1299.0, {"a10": snap(5.0, 1299.0)})
    assert by_class(d)["truck"].level == ADVISORY
    d = engine.update(1300.0, {"a10": snap(5.0, 1300.0)})
    assert by_class(d)["truck"].level == NONE


def test_a_level_that_returns_during_the_hold_restarts_it():
    engine = make_engine(use_upper_bound=False)
    engine.update(0.0, {"a10": snap(40.0, 0.0)})
    engine.update(100.0, {"a10": snap(5.0, 100.0)})
    engine.update(500.0, {"a10": snap(40.0, 500.0)})  # back to CLOSED
    d = engine.update(800.0, {"a10": snap(5.0, 800.0)})
    assert by_class(d)["truck"].level == CLOSED
    d = engine.update(1400.0, {"a10": snap(5.0, 1400.0)})
    assert by_class(d)["truck"].level == NONE


def test_two_way_road_takes_the_worse_carriageway():
    # wind from the north-east, road bearing north: alpha +45 deg northbound (headwind part),
    # -45 deg southbound; the closed form is worse for positive alpha (G > 0)
    for two_way, alpha in ((False, math.pi / 4), (True, math.pi / 4)):
        engine = make_engine(two_way=two_way, use_upper_bound=False, bearing_deg=0.0)
        v = by_class(engine.update(0.0, {"a10": snap(15.0, 0.0, direction=math.pi / 4)}))
        assert v["car"].failure_probability == pytest.approx(
            math.exp(log_p(15.0, 20.0, alpha, C["car"])), rel=1e-9)
    # southbound-only worst case: bearing 180, wind from the NE is a tailwind part (-45 deg);
    # with two_way the northbound carriageway's +45 deg decides
    one = make_engine(two_way=False, use_upper_bound=False, bearing_deg=180.0)
    two = make_engine(two_way=True, use_upper_bound=False, bearing_deg=180.0)
    s = {"a10": snap(15.0, 0.0, direction=math.pi / 4)}
    p_one = by_class(one.update(0.0, s))["car"].failure_probability
    p_two = by_class(two.update(0.0, s))["car"].failure_probability
    assert p_one == pytest.approx(math.exp(log_p(15.0, 20.0, -math.pi / 4, C["car"])), rel=1e-9)
    assert p_two == pytest.approx(math.exp(log_p(15.0, 20.0, math.pi / 4, C["car"])), rel=1e-9)


def test_wind_from_the_left_folds_onto_wind_from_the_right():
    engine = make_engine(use_upper_bound=False)
    left = by_class(engine.update(0.0, {"a10": snap(15.0, 0.0, direction=1.5 * math.pi)}))
    assert left["car"].failure_probability == pytest.approx(
        math.exp(log_p(15.0, 20.0, 0.0, C["car"])), rel=1e-9)


def test_unknown_direction_takes_the_worst_angle_of_the_grid():
    engine = make_engine(use_upper_bound=False)
    v = by_class(engine.update(0.0, {"a10": snap(15.0, 0.0, direction=math.nan)}))["car"]
    assert v.failure_probability == pytest.approx(
        math.exp(log_p(15.0, 20.0, math.pi / 2, C["car"])), rel=1e-9)
    assert "direction unknown" in v.reason


def test_wet_road_uses_the_wet_surface_and_icy_is_fail_safe():
    engine = make_engine(use_upper_bound=False)
    engine.set_road_condition("wet")
    v = by_class(engine.update(0.0, {"a10": snap(15.0, 0.0)}))["car"]
    assert v.failure_probability == pytest.approx(
        math.exp(log_p(15.0, 20.0, 0.0, C["car"], wet=True)), rel=1e-9)
    engine.set_road_condition("icy")  # a site condition that no surface has
    d = engine.update(10.0, {"a10": snap(5.0, 10.0)})
    assert d.fail_safe and all(v.level == RESTRICTED for v in d.vehicles)
    assert "icy" in d.vehicles[0].reason
    with pytest.raises(ValueError, match="road_condition.*snow"):
        engine.set_road_condition("snow")


def test_shelter_factor_reduces_the_wind_seen_by_vehicles():
    engine = make_engine(shelter_factor=0.7, use_upper_bound=False)
    v = by_class(engine.update(0.0, {"a10": snap(20.0, 0.0)}))["car"]
    assert v.failure_probability == pytest.approx(math.exp(log_p(14.0, 20.0, 0.0, C["car"])),
                                                  rel=1e-9)


def test_site_rougher_than_the_surface_raises_u0_never_lowers_it():
    # measured turbulence intensity 0.25 at 10 m against eq. 2.76's 0.178 over z0 = 0.05 m
    engine = make_engine(use_upper_bound=False)
    v = by_class(engine.update(0.0, {"a10": snap(20.0, 0.0, ti=0.25)}))["car"]
    i_model = (1 - 5e-5 * (math.log10(Z0 / 0.05) + 2) ** 7) / math.log(10.0 / Z0)
    u_eq = 20.0 * (1 + 3.0 * 0.25) / (1 + 3.0 * i_model)
    assert v.failure_probability == pytest.approx(math.exp(log_p(u_eq, 20.0, 0.0, C["car"])),
                                                  rel=1e-9)
    calm = by_class(engine.update(10.0, {"a10": snap(20.0, 10.0, ti=0.05)}))["car"]
    assert calm.failure_probability == pytest.approx(
        math.exp(log_p(20.0, 20.0, 0.0, C["car"])), rel=1e-9)


def test_the_worst_anemometer_decides():
    engine = make_engine(use_upper_bound=False)
    d = engine.update(0.0, {"a10": snap(10.0, 0.0), "a6": snap(20.0, 0.0)})
    u10 = 20.0 * math.log(10.0 / Z0) / math.log(6.0 / Z0)
    assert by_class(d)["car"].failure_probability == pytest.approx(
        math.exp(log_p(u10, 20.0, 0.0, C["car"])), rel=1e-9)
    assert d.mean_speed == 20.0 and by_class(d)["car"].reason.startswith("a6:")


def test_all_stale_is_fail_safe_and_never_lowers_a_level():
    engine = make_engine()
    d = engine.update(0.0, {"a10": snap(26.0, 0.0)})
    assert by_class(d)["truck"].level == CLOSED and by_class(d)["car"].level == RESTRICTED
    d = engine.update(30.0, {"a10": snap(26.0, 0.0)})  # 30 s old, stale_after 10 s
    assert d.fail_safe and d.changed
    assert by_class(d)["truck"].level == CLOSED                    # held, not lowered
    assert all(v.level >= RESTRICTED for v in d.vehicles)          # raised to the fail-safe
    assert all(v.reason.startswith("FAIL-SAFE") for v in d.vehicles)
    d = engine.update(40.0, {"a10": snap(5.0, 40.0, quality=QUALITY_STALE)})
    assert d.fail_safe
    d = engine.update(50.0, {})
    assert d.fail_safe and "no statistics" in d.vehicles[0].reason


def test_nan_mean_is_invalid_and_fail_safe():
    engine = make_engine()
    d = engine.update(0.0, {"a10": snap(math.nan, 0.0)})
    assert d.fail_safe and all(v.level == RESTRICTED for v in d.vehicles)
    assert "invalid mean_speed" in d.vehicles[0].reason


def test_some_stale_anemometers_leave_the_rest_to_decide():
    engine = make_engine()
    d = engine.update(100.0, {"a10": snap(5.0, 100.0), "a6": snap(30.0, 50.0)})
    assert not d.fail_safe
    assert all(v.level == NONE for v in d.vehicles)
    assert "a6: stale" in d.vehicles[0].reason


def test_degraded_statistics_are_used_and_reported():
    engine = make_engine()
    d = engine.update(0.0, {"a10": snap(5.0, 0.0, quality=QUALITY_DEGRADED)})
    assert not d.fail_safe and "a10: degraded" in d.vehicles[0].reason


def test_class_without_surface_is_fail_safe_alone():
    surfaces = {name: make_surface(name, c) for name, c in C.items() if name != "van"}
    engine = make_engine(surfaces)
    d = engine.update(0.0, {"a10": snap(5.0, 0.0)})
    assert d.fail_safe
    assert by_class(d)["van"].level == RESTRICTED and "no surface" in by_class(d)["van"].reason
    assert by_class(d)["car"].level == NONE


def test_fail_safe_level_is_configurable_and_recovery_waits_for_full_statistics():
    """A raise caused only by missing data (start-up) ends after fail_safe_recovery of full,
    valid statistics -- not after the wind hold time."""
    engine = make_engine(fail_safe_level="closed")   # fail_safe_recovery default 600 s
    assert engine.site.fail_safe_recovery == 600.0
    d = engine.update(0.0, {})
    assert d.fail_safe and all(v.level == CLOSED for v in d.vehicles)
    d = engine.update(10.0, {"a10": snap(5.0, 10.0)})
    assert d.fail_safe and all(v.level == CLOSED for v in d.vehicles)
    assert "FAIL-SAFE recovering" in d.vehicles[0].reason
    d = engine.update(609.0, {"a10": snap(5.0, 609.0)})
    assert d.fail_safe and all(v.level == CLOSED for v in d.vehicles)
    d = engine.update(610.0, {"a10": snap(5.0, 610.0)})
    assert not d.fail_safe and d.changed and all(v.level == NONE for v in d.vehicles)


def test_degraded_statistics_do_not_end_a_fail_safe_raise():
    engine = make_engine(fail_safe_recovery=100.0)
    engine.update(0.0, {})
    for t in range(10, 400, 10):
        d = engine.update(float(t), {"a10": snap(5.0, float(t), quality=QUALITY_DEGRADED)})
        assert d.fail_safe and all(v.level == RESTRICTED for v in d.vehicles)
    d = engine.update(400.0, {"a10": snap(5.0, 400.0)})
    d = engine.update(500.0, {"a10": snap(5.0, 500.0)})
    assert not d.fail_safe and all(v.level == NONE for v in d.vehicles)


def test_a_flapping_sensor_keeps_the_fail_safe_raise():
    engine = make_engine(fail_safe_recovery=100.0)
    engine.update(0.0, {"a10": snap(5.0, 0.0)})
    for cycle in range(5):                      # 60 s valid, then 30 s stale, repeatedly
        t0 = 100.0 * cycle
        for t in (t0 + 30.0, t0 + 60.0, t0 + 90.0):
            d = engine.update(t, {"a10": snap(5.0, t)})
        d = engine.update(t0 + 100.0, {"a10": snap(5.0, t0 + 70.0)})  # 30 s old: stale
        assert d.fail_safe and all(v.level == RESTRICTED for v in d.vehicles)


def test_a_storm_level_still_needs_the_hold_time_after_an_outage():
    """Data lost during a closure: the wind level is frozen, and after recovery it falls only
    after the full hold time of low wind (hold 600 s, recovery 100 s)."""
    engine = make_engine(fail_safe_recovery=100.0)
    d = engine.update(0.0, {"a10": snap(26.0, 0.0)})
    assert by_class(d)["truck"].level == CLOSED
    d = engine.update(60.0, {"a10": snap(26.0, 0.0)})          # the sensor went silent
    assert d.fail_safe and by_class(d)["truck"].level == CLOSED
    for t in range(100, 700, 50):                              # it returns in calm weather
        d = engine.update(float(t), {"a10": snap(5.0, float(t))})
        assert by_class(d)["truck"].level == CLOSED, t         # recovery done at 200 s ...
    assert not d.fail_safe                                     # ... hold until 100 + 600 s
    d = engine.update(700.0, {"a10": snap(5.0, 700.0)})
    assert by_class(d)["truck"].level == NONE


def test_changed_only_when_a_level_or_fail_safe_changes():
    engine = make_engine()
    assert engine.update(0.0, {"a10": snap(5.0, 0.0)}).changed  # the first decision
    assert not engine.update(1.0, {"a10": snap(5.5, 1.0)}).changed
    assert engine.update(2.0, {"a10": snap(40.0, 2.0)}).changed


def test_same_inputs_give_the_same_decisions_also_from_float32_values():
    rng = np.random.default_rng(3)
    seq = [(float(t), {"a10": snap(float(np.float32(u)), float(t),
                                   direction=float(np.float32(d)))})
           for t, u, d in zip(np.arange(0, 3000, 10.0), 5 + 25 * rng.random(300),
                              2 * np.pi * rng.random(300))]
    a, b = make_engine(), make_engine()
    assert [a.update(*x) for x in seq] == [b.update(*x) for x in seq]


def test_unknown_policy_and_mismatched_surface_are_refused():
    with pytest.raises(ValueError, match="policy"):
        make_engine(policy="nonsense")
    with pytest.raises(ValueError, match="truck"):
        make_engine({"car": make_surface("truck", 28.0)})


def test_snapshot_fields_beyond_the_contract_are_not_needed():
    @dataclasses.dataclass(frozen=True)
    class Minimal:
        quality: int
        mean_speed: float
        max_gust: float
        gust_factor: float
        mean_direction: float
        turbulence_intensity: float
        gust_rate: float
        stamp: float

    engine = make_engine()
    d = engine.update(0.0, {"a10": Minimal(0, 10.0, 14.0, 1.4, 1.0, 0.15, 0.3, 0.0)})
    assert not d.fail_safe


# ------------------------------------------------------------------ the shipped surfaces
SITE = pathlib.Path(__file__).resolve().parents[1] / "config" / "sites" / "demo_viaduct.yaml"


def test_demo_viaduct_with_the_shipped_surfaces_warns_the_sensitive_classes_first():
    site = load_site(SITE)
    missing = [c.surface for c in site.classes if not c.surface.exists()]
    if missing:
        pytest.skip(f"shipped surfaces not built yet: {', '.join(map(str, missing))}")
    engine = DecisionEngine(site, load_site_surfaces(site))
    first, previous = {}, {}
    t = 0.0
    for u in np.arange(2.0, 45.0, 0.5):  # crosswind from the right of the first carriageway
        d = engine.update(t, {"pier4_mast": snap(float(u), t, direction=site.bearing
                                                 + math.pi / 2)})
        assert not d.fail_safe
        for v in d.vehicles:
            assert v.level >= previous.get(v.vehicle_class, NONE)  # a rising wind never lowers
            previous[v.vehicle_class] = v.level
            if v.level >= ADVISORY:
                first.setdefault(v.vehicle_class, u)
        t += 1.0
    assert set(first) == set(site.class_names)
    # section 7.3 (line 2656, dry): the truck and the car with a light trailer are the most
    # easily influenced, the van more than the bus and the car with a large trailer.  On the
    # shipped surfaces (built by simulation) the demo site warns van 12.0, truck 21.5, light
    # trailer 23.5, car with trailer 25.5, car 28.0, bus 30.0 m/s: the van first, against the
    # text (docs/fidelity.md), and the bus after the car, against line 2773 (the strict xfail
    # of test_surface_build.py); those two are not asserted here
    order = sorted(first.items(), key=lambda kv: kv[1])
    for sensitive in ("truck", "car_light_trailer", "van"):
        for other in ("bus", "car"):
            assert first[sensitive] < first[other], (sensitive, other, order)
    assert first["van"] < first["car_trailer"], order


def test_demo_rail_site_restricts_then_suspends_with_the_shipped_train_surface():
    site = load_site(SITE.parent / "demo_rail_embankment.yaml")
    if not site.classes[0].surface.exists():
        pytest.skip("shipped train surface not built yet")
    engine = DecisionEngine(site, load_site_surfaces(site))
    seen = []
    for k, u in enumerate(np.arange(5.0, 45.0, 1.0)):
        v = engine.update(float(k), {"embankment_km12": snap(float(u), float(k),
                                                             direction=site.bearing
                                                             + math.pi / 2)}).vehicles[0]
        if not seen or seen[-1][0] != v.level:
            seen.append((v.level, v.speed_limit))
    assert [s[0] for s in seen] == [NONE, ADVISORY, RESTRICTED, CLOSED]
    limit = seen[2][1]
    assert site.thresholds.min_speed <= limit < site.classes[0].reference_speed


def test_critical_wind_speed_of_a_held_level_is_that_of_the_level_above_it():
    engine = make_engine(use_upper_bound=False)
    c = C["truck"]
    u_restricted = c + S * math.log(0.03)  # P_G 3e-2 at 20 m/s: RESTRICTED
    engine.update(0.0, {"a10": snap(u_restricted, 0.0)})
    truck = by_class(engine.update(10.0, {"a10": snap(5.0, 10.0)}))["truck"]
    assert truck.level == RESTRICTED  # held
    # CLOSED once P_G at the slowest acceptable speed (30 km/h; P_G rises with v0 here)
    # reaches the safety level
    u_closed = c + S * (math.log(0.02) - B * (30 / 3.6 - 20.0))
    assert truck.critical_wind_speed == pytest.approx(u_closed, rel=1e-9)
    assert truck.speed_limit == by_class(engine.update(
        11.0, {"a10": snap(5.0, 11.0)}))["truck"].speed_limit
