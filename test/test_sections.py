"""Sections of a crossing (cw_ros.warning.sections): eq. 5.20 along the way, sensor loss.

The journey probability is checked against an independent evaluation written out here: the
log law by hand (eq. 2.4), the distance weights, the shelter, the wind angle of each
section's bearing, P_G read from the class's surface, and the integral of the piecewise
failure rate over the position by scipy's quad (eq. 5.20 as 1 - exp(-int lambda(x) dx / v)).
"""

import math
import pathlib

import numpy as np
import pytest
from scipy.integrate import quad

from cw_ros.messages import ADVISORY, CLOSED, NONE, RESTRICTED
from cw_ros.surfaces import load_surface
from cw_ros.warning.engine import DecisionEngine
from cw_ros.warning.policies import make_policy
from cw_ros.warning.sections import BLENDING_HEIGHT, SectionModel
from cw_ros.warning.site import SiteConfigError, load_site, site_from_dict
from cw_ros.wind.statistics import WindSnapshot

ROOT = pathlib.Path(__file__).resolve().parents[1]
SURFACES = ROOT / "config" / "surfaces"
V_KMH = 90.0


def site_dict(**extra):
    d = {
        "site_id": "three_sections", "bearing_deg": 30.0, "two_way": True,
        "exposed_length": 1000.0, "stale_after": 10.0, "hold_time": 600.0,
        "anemometers": [
            {"id": "a", "topic": "/w/a", "height": 10.0, "roughness_length": 0.05,
             "position": 0.0},
            {"id": "b", "topic": "/w/b", "height": 6.0, "roughness_length": 0.05,
             "position": 600.0},
        ],
        "classes": {"van": {"reference_speed_kmh": V_KMH,
                            "surface": str(SURFACES / "van.npz")}},
        "road_conditions": ["dry", "wet"],
        "sections": [
            {"id": "s1", "length": 300.0, "height": 10.0, "anemometers": ["a"]},
            {"id": "s2", "length": 400.0, "height": 30.0, "shelter_factor": 0.8,
             "shelter_fraction": 0.25, "anemometers": ["a", "b"]},
            {"id": "s3", "length": 300.0, "height": 5.0, "bearing_deg": 75.0,
             "roughness_length": 0.01, "anemometers": ["b"]},
        ],
    }
    d.update(extra)
    return d


def snapshot(mean, stamp, direction=math.radians(300.0), gust_rate=0.3, quality=0):
    return WindSnapshot(quality=quality, window=600.0, sample_count=600, rejected_count=0,
                        mean_speed=mean, std_speed=0.15 * mean,
                        turbulence_intensity=math.nan, max_gust=1.5 * mean, gust_factor=1.5,
                        mean_direction=direction, wind_angle=math.nan, weibull_shape=math.nan,
                        weibull_scale=math.nan, gust_rate=gust_rate,
                        mean_gust_duration=math.nan, mean_gust_amplitude=math.nan,
                        stamp=stamp)


@pytest.fixture(scope="module")
def van():
    return load_surface(SURFACES / "van.npz")


# ------------------------------------------------------------------ independent eq. 5.20
def _alpha(direction, bearing):
    """alpha_w (0: from the right, +pi/2 headwind) folded, both carriageways."""
    delta = direction - bearing
    a = math.atan2(math.cos(delta), math.sin(delta))
    fold = [math.atan2(math.sin(x), abs(math.cos(x))) for x in (a, -a)]
    return fold


def _reference_rate(van, u_ref, bearing, direction, n_plus, v):
    """lambda = N+ P_G (eq. 5.18), P_G the upper bound at the worse carriageway."""
    pg = max(van.probability(u_ref, v, al, "dry")[1] for al in _alpha(direction, bearing))
    return n_plus * pg


def _reference_journey(van, ua, ub, direction, na, nb, v):
    """Eq. 5.20 for the site of ``site_dict`` written out: (P, integral of lambda dx)."""
    ln = math.log
    z_ref = float(van.metadata["reference_height"])  # 3 m, over z0 0.05 m
    to_ref = ln(z_ref / 0.05) / ln(10.0 / 0.05)        # the virtual anemometer of s1, s2: a's
    b1, b3 = math.radians(30.0), math.radians(75.0)
    # s1: a stands 10 m above s1's running surface (10 m above terrain): no transfer
    u1 = ua * to_ref
    lam1 = _reference_rate(van, u1, b1, direction, na, v)
    # s2 at 30 m: a from 20 m, b (on s2) from 36 m, both to 30 + 10 m above the terrain
    ua2 = ua * ln(40.0 / 0.05) / ln(20.0 / 0.05)
    ub2 = ub * ln(40.0 / 0.05) / ln(36.0 / 0.05)

    def s2(x_mid, shelter):
        w = (600.0 - x_mid) / 600.0
        return _reference_rate(van, (w * ua2 + (1 - w) * ub2) * to_ref * shelter, b1,
                               direction, max(na, nb), v)
    lam2f, lam2o = s2(350.0, 0.8), s2(550.0, 1.0)
    # s3 at 5 m over its own z0 0.01: b from 36 m up to the blending height over 0.05 and
    # down over 0.01 to 5 + 6 m; then the policy's 6 m -> 3 m over 0.01 (turbulence below
    # the surface's: no adjustment)
    u3 = ub * ln(BLENDING_HEIGHT / 0.05) / ln(36.0 / 0.05) \
        * ln(11.0 / 0.01) / ln(BLENDING_HEIGHT / 0.01) * ln(z_ref / 0.01) / ln(6.0 / 0.01)
    lam3 = _reference_rate(van, u3, b3, direction, nb, v)

    def rate(x):
        if x < 300:
            return lam1
        if x < 400:
            return lam2f
        if x < 700:
            return lam2o
        return lam3
    integral = quad(rate, 0.0, 1000.0, points=[300.0, 400.0, 700.0], limit=200,
                    epsabs=0.0, epsrel=1e-12)[0]
    return -math.expm1(-integral / v), integral


@pytest.mark.parametrize("ua, ub", [(26.0, 24.0), (22.0, 30.0), (30.0, 17.0)])
def test_journey_probability_equals_eq_5_20_integrated_over_the_crossing(van, ua, ub):
    site = site_from_dict(site_dict(), ROOT / "config" / "sites" / "x.yaml")
    model = SectionModel(site, make_policy("risk", site))
    direction = math.radians(300.0)
    valid = {"a": snapshot(ua, 0.0, direction, 0.3), "b": snapshot(ub, 0.0, direction, 0.22)}
    r = model.evaluate(site.classes[0], van, "dry", valid)
    v = V_KMH / 3.6
    expected, integral = _reference_journey(van, ua, ub, direction, 0.3, 0.22, v)
    assert expected > 1e-6          # a probability the comparison can tell apart
    assert r.journey_probability == pytest.approx(expected, rel=1e-9)
    assert r.failure_rate == pytest.approx(integral / 1000.0, rel=1e-9)
    assert [p[0] for p in r.parts] == ["s1", "s2/fenced", "s2/open", "s3"]
    # the engine reports the same journey
    engine = DecisionEngine(site, {"van": van})
    d = engine.update(0.0, valid)
    assert f"P {expected:.2e} (eq. 5.20)" in d.vehicles[0].reason
    assert d.vehicles[0].failure_rate == pytest.approx(integral / 1000.0, rel=1e-9)


def test_journey_decision_maps_the_journey_onto_the_thresholds_with_a_speed_limit(van):
    site = site_from_dict(site_dict(section_decision="journey"), ROOT / "x.yaml")
    th = site.thresholds
    seen = set()
    for u in np.arange(4.0, 24.0, 0.5):       # through every level of the shipped van
        valid = {"a": snapshot(u, 0.0), "b": snapshot(u, 0.0)}
        r = SectionModel(site, make_policy("risk", site)).evaluate(site.classes[0], van,
                                                                   "dry", valid)
        pj = r.journey_probability
        expected = NONE if pj < th.advisory else ADVISORY if pj < th.restricted else None
        if expected is not None:
            assert r.level == expected
        elif r.level == RESTRICTED:
            kmh = round(r.speed_limit * 3.6)
            assert abs(kmh - r.speed_limit * 3.6) < 1e-9 and kmh * 1.0 >= 30.0
            at = _reference_journey(van, u, u, math.radians(300.0), 0.3, 0.3, kmh / 3.6)[0]
            assert at < th.restricted                      # the limit keeps P_J below it
            if kmh < V_KMH:
                above = _reference_journey(van, u, u, math.radians(300.0), 0.3, 0.3,
                                           (kmh + 1) / 3.6)[0]
                assert above >= th.restricted              # and is the highest whole km/h
            assert "set by section" in r.reason
        else:
            assert r.level == CLOSED
        seen.add(r.level)
    assert seen == {NONE, ADVISORY, RESTRICTED, CLOSED}


def test_worst_section_decides_and_names_the_limiting_section(van):
    site = site_from_dict(site_dict(), ROOT / "x.yaml")
    model = SectionModel(site, make_policy("risk", site))
    # b much stronger: s3 (b alone) decides
    r = model.evaluate(site.classes[0], van, "dry", {"a": snapshot(12.0, 0.0),
                                                    "b": snapshot(33.0, 0.0)})
    levels = {p[0]: p[1] for p in r.parts}
    assert r.level == max(levels.values())
    worst = max(r.parts, key=lambda p: (p[1], p[2]))[0]
    assert r.reason.startswith(f"section {worst}:")


# ------------------------------------------------------------------ sensor loss
def test_one_stale_anemometer_keeps_the_other_sections_and_flags_the_covered_ones(van):
    site = site_from_dict(site_dict(), ROOT / "x.yaml")
    engine = DecisionEngine(site, {"van": van})
    model = engine._sections
    a, b = snapshot(21.0, 0.0), snapshot(24.0, 0.0)
    before = model.evaluate(site.classes[0], van, "dry", {"a": a, "b": b})
    d0 = engine.update(0.0, {"a": a, "b": b})
    assert d0.degraded == () and "DEGRADED" not in d0.vehicles[0].reason
    b_new = snapshot(24.0, 100.0)
    d1 = engine.update(100.0, {"a": a, "b": b_new})       # a is 100 s old: stale
    after = model.evaluate(site.classes[0], van, "dry", {"b": b_new})
    by_part = {p[0]: p for p in after.parts}
    assert by_part["s3"] == {p[0]: p for p in before.parts}["s3"]   # b's section unchanged
    assert set(d1.degraded) == {"s1", "s2/fenced", "s2/open"}
    assert "DEGRADED s1 covered by b x1.2" in d1.vehicles[0].reason
    assert not d1.fail_safe and not d1.vehicles[0].fail_safe
    assert d1.vehicles[0].level >= d0.vehicles[0].level
    # covered: b's carried-over mean times the cover factor
    ub_s1 = 24.0 * math.log(16.0 / 0.05) / math.log(36.0 / 0.05)  # b (6 m on s2) to 10 + 6 m
    assert by_part["s1"][4] == pytest.approx(1.2 * ub_s1, rel=1e-12)


def test_both_stale_is_fail_safe_as_today(van):
    site = site_from_dict(site_dict(), ROOT / "x.yaml")
    engine = DecisionEngine(site, {"van": van})
    engine.update(0.0, {"a": snapshot(10.0, 0.0), "b": snapshot(10.0, 0.0)})
    d = engine.update(100.0, {"a": snapshot(10.0, 0.0), "b": snapshot(10.0, 0.0)})
    assert d.fail_safe and d.vehicles[0].fail_safe
    assert d.vehicles[0].level == site.fail_safe_level
    assert d.vehicles[0].reason.startswith("FAIL-SAFE (section s1: no valid anemometer")


def test_no_valid_anemometer_within_the_cover_distance_is_fail_safe(van):
    site = site_from_dict(site_dict(max_cover_distance=250.0), ROOT / "x.yaml")
    engine = DecisionEngine(site, {"van": van})
    d = engine.update(100.0, {"a": snapshot(10.0, 0.0), "b": snapshot(10.0, 100.0)})
    # s1 ends at 300 m, b stands at 600 m: 300 m > 250 m
    assert d.vehicles[0].fail_safe
    assert "section s1: no valid anemometer within max_cover_distance 250 m" in \
        d.vehicles[0].reason
    site = site_from_dict(site_dict(max_cover_distance=300.0), ROOT / "x.yaml")
    d = DecisionEngine(site, {"van": van}).update(
        100.0, {"a": snapshot(10.0, 0.0), "b": snapshot(10.0, 100.0)})
    assert not d.vehicles[0].fail_safe and "DEGRADED" in d.vehicles[0].reason


def test_a_dead_sensor_never_lowers_a_level(van):
    site = site_from_dict(site_dict(), ROOT / "x.yaml")
    engine = DecisionEngine(site, {"van": van})
    d = engine.update(0.0, {"a": snapshot(40.0, 0.0), "b": snapshot(8.0, 0.0)})
    assert d.vehicles[0].level == CLOSED
    # a dies; b alone reads calm wind far beyond the hold time: the level stays
    for t in (50.0, 700.0, 1400.0, 3000.0):
        d = engine.update(t, {"a": snapshot(40.0, 0.0), "b": snapshot(8.0, t)})
        assert d.vehicles[0].level == CLOSED, d.vehicles[0].reason
        assert "held at CLOSED while a section is DEGRADED" in d.vehicles[0].reason
    # control: when a returns reading calm wind too, the level falls after the hold time
    for t in (3010.0, 3700.0):
        d = engine.update(t, {"a": snapshot(8.0, t), "b": snapshot(8.0, t)})
    assert d.vehicles[0].level < CLOSED and not d.degraded


# ------------------------------------------------------------------ the site file
def test_no_sections_exposes_an_empty_tuple_and_the_demo_sections_file_loads():
    plain = load_site(ROOT / "config" / "sites" / "demo_viaduct.yaml")
    assert plain.sections == ()
    site = load_site(ROOT / "config" / "sites" / "demo_viaduct_sections.yaml")
    assert [s.id for s in site.sections] == ["west_approach", "main_span", "east_bend"]
    assert sum(s.length for s in site.sections) == site.exposed_length
    assert site.anemometer_ids == plain.anemometer_ids
    assert [(c.name, c.reference_speed) for c in site.classes] == \
        [(c.name, c.reference_speed) for c in plain.classes]


@pytest.mark.parametrize("change, key, words", [
    (lambda d: d["sections"][1].update(length=350.0), "sections",
     "add up to 950 m, not exposed_length 1000 m"),
    (lambda d: d["sections"][0].update(anemometers=["c"]), "sections[0].anemometers[0]",
     "unknown anemometer 'c'"),
    (lambda d: d["sections"][0].update(anemometers=["a", "b", "a"]),
     "sections[0].anemometers", "one (nearest) or two"),
    (lambda d: d["sections"][2].update(shelter_fraction=1.5), "sections[2].shelter_fraction",
     "got 1.5"),
    (lambda d: d["sections"][2].update(roughness_length=7.0 ), "sections[2].roughness_length",
     "got 7.0"),
    (lambda d: d["sections"][0].update(fence=1), "sections[0].fence", "unknown key"),
    (lambda d: (d["anemometers"][1].update(height=1.5),
                d["sections"][0].update(roughness_length=2.0)),
     "sections[0].roughness_length", "2.0 m must be below the height 1.5 m of b"),
    (lambda d: d["anemometers"][1].pop("position"), "anemometers[1].position",
     "missing required key"),
    (lambda d: d.update(section_decision="mean"), "section_decision", "got 'mean'"),
    (lambda d: d.update(cover_factor=0.9), "cover_factor", "got 0.9"),
    (lambda d: d["sections"][1].update(id="s1"), "sections[1].id", "duplicate id 's1'"),
])
def test_bad_sections_name_the_key_and_the_value(change, key, words):
    d = site_dict()
    change(d)
    with pytest.raises(SiteConfigError) as err:
        site_from_dict(d, "site.yaml")
    assert f"site.yaml: {key}: " in str(err.value) and words in str(err.value)


def test_section_keys_without_sections_are_refused():
    d = site_dict()
    del d["sections"]
    with pytest.raises(SiteConfigError, match=r"anemometers\[0\].position: only valid"):
        site_from_dict(d, "site.yaml")
    for a in d["anemometers"]:
        a.pop("position")
    d["section_decision"] = "journey"
    with pytest.raises(SiteConfigError, match="section_decision: only valid with sections"):
        site_from_dict(d, "site.yaml")


def test_threshold_schemes_see_the_sensors_statistics_and_the_worst_section_decides(van):
    # wyoming (mean wind, section 7.4.1): van ADVISORY above 13.4 m/s, CLOSED above 17.9 m/s
    site = site_from_dict(site_dict(policy="wyoming"), ROOT / "x.yaml")
    model = SectionModel(site, make_policy("wyoming", site))
    r = model.evaluate(site.classes[0], van, "dry", {"a": snapshot(18.5, 0.0),
                                                    "b": snapshot(10.0, 0.0)})
    means = {p[0]: p[4] for p in r.parts}
    # no height, roughness or shelter transfer; the weighted mean between a and b on s2
    assert means["s1"] == 18.5 and means["s3"] == 10.0
    assert means["s2/fenced"] == pytest.approx(250 / 600 * 18.5 + 350 / 600 * 10.0, rel=1e-12)
    assert means["s2/open"] == pytest.approx(50 / 600 * 18.5 + 550 / 600 * 10.0, rel=1e-12)
    assert r.level == CLOSED and r.reason.startswith("section s1: wyoming")
    r = model.evaluate(site.classes[0], van, "dry", {"a": snapshot(10.0, 0.0),
                                                    "b": snapshot(15.0, 0.0)})
    assert r.level == ADVISORY and r.reason.startswith("section s3: wyoming")
