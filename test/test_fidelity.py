"""The fidelity report's quick run (``crosswind surfaces fidelity --quick``).

Checks the report's structure (every item of issue 10, item 7, with its dissertation source and
a project value or an explicit "not computed"), that every number an item records is printed in
the Markdown, and recomputes some of them independently: a critical wind from the shipped
surface with numpy, the rail FORM value against the closed-form conditional Monte Carlo of the
same model, the published numbers against the dissertation's text.
"""

import math
import re
from pathlib import Path

import numpy as np
import pytest

from cw_ros.batch import fidelity
from cw_ros.surfaces import load_surface

ROOT = Path(__file__).resolve().parents[1]
# ../shared beside the checkout (a git worktree under wt/ has it one level further up)
DISSERTATION = next((base / "shared" / "reference" /
                     "zhang-2015-crosswind-stability-dissertation.txt"
                     for base in (ROOT.parent, ROOT.parent.parent)
                     if (base / "shared" / "reference").is_dir()), ROOT / "missing")
KEYS = ("car_60", "clt_wet_60", "ordering", "storm_order", "truck_angle", "mass_height",
        "rail_form_ls", "rail_accel", "rail_sides", "table61", "morris")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("fidelity") / "fidelity.md"
    rep = fidelity.build_report(quick=True, figures=out.parent / "figures", out=out)
    return rep, out


def _numpy_critical(surface, level, v_kmh, condition):
    iv = int(np.argmin(abs(surface.vehicle_speed * 3.6 - v_kmh)))
    ia = int(np.argmin(abs(surface.wind_angle)))
    col = np.maximum(surface.probability_table[:, iv, ia,
                                               surface.conditions.index(condition)], 1e-12)
    j = int(np.argmax(col >= level))
    return float(np.interp(np.log(level), np.log(col[j - 1:j + 1]),
                           surface.mean_speed[j - 1:j + 1]))


def test_report_has_every_item_with_its_source_and_a_value(report):
    rep, out = report
    md = out.read_text()
    assert [it.key for it in rep.items] == list(KEYS)
    assert md.startswith("# Fidelity report") and "--quick run" in md
    for it in rep.items:
        assert f'<a id="{it.key}"></a>' in md
        assert re.search(r"(figures?|table) \d\.\d+", it.source) and "line" in it.source, it.source
        assert f"*Dissertation* ({it.source})" in md
        assert it.numbers or "not computed" in "\n".join(it.lines).lower(), it.key
    # the summary table has a row per item
    summary = md.split("## Summary")[1].split("<a id=")[0]
    assert sum(line.startswith("| [") for line in summary.splitlines()) == len(KEYS)
    for it in rep.items:
        for fig in it.figures:
            assert Path(fig).read_bytes().startswith(b"\x89PNG")


def test_every_recorded_number_is_printed(report):
    rep, out = report
    md = out.read_text()
    for it in rep.items:
        for label, value in it.numbers.items():
            assert fidelity.fmt(value) in md, (it.key, label, value)


def test_car_critical_wind_is_recomputed_from_the_shipped_surface(report):
    rep, out = report
    car = load_surface(ROOT / "config" / "surfaces" / "quasi_static" / "car.npz")
    item = rep.items[0]
    for cond in ("dry", "wet"):
        expected = _numpy_critical(car, 1e-2, 60.0, cond)
        assert item.numbers[f"qs {cond} 0.01"] == pytest.approx(expected, abs=1e-6)
        row = [line for line in item.lines if line.startswith(f"| {cond} | 0.01 |")][0]
        assert f"| {expected:.1f} |" in row
    # u0 converted to 10 m by the log law (eq. 2.4), over z0 = 0.05 m
    z = car.metadata["reference_height"]
    dry = item.numbers["qs dry 0.01"]
    assert item.numbers["qs dry 0.01 at 10 m"] == pytest.approx(
        dry * math.log(10 / 0.05) / math.log(z / 0.05), rel=1e-9)


def test_the_shipped_surfaces_built_by_simulation_are_read_beside(report):
    """The default files (built by simulation): the car's and the light trailer's critical
    u0 recomputed in numpy, and the class order's statements checked on them too."""
    rep, out = report
    md = out.read_text()
    car = load_surface(ROOT / "config" / "surfaces" / "car.npz")
    clt = load_surface(ROOT / "config" / "surfaces" / "car_light_trailer.npz")
    assert car.metadata["model"] == clt.metadata["model"] == "dynamic"
    for cond in ("dry", "wet"):
        assert rep.items[0].numbers[f"surface {cond} 0.01"] == pytest.approx(
            _numpy_critical(car, 1e-2, 60.0, cond), abs=1e-6)
    for level in (2e-2, 5e-3):
        assert rep.items[1].numbers[f"surface {level:g}"] == pytest.approx(
            _numpy_critical(clt, level, 60.0, "wet"), abs=1e-6)
    assert "The same statements on the shipped surfaces' order, at the reference heights" in md
    assert "shipped surface worst at" in md


def test_dynamic_points_carry_intervals_that_contain_the_estimate(report):
    rep, _ = report
    item = rep.items[0]
    pts = [k for k in item.numbers if k.startswith("point ") and k.endswith(" pf")]
    assert pts, "the quick run computes the car's dry dynamic points"
    for k in pts:
        stem = k[:-3]
        assert item.numbers[stem + " lo"] <= item.numbers[k] <= item.numbers[stem + " hi"]


def test_rail_form_agrees_with_conditional_monte_carlo_of_the_same_model(report):
    rep, _ = report
    item = rep.items[KEYS.index("rail_form_ls")]
    for u0 in (18.0, 20.0, 22.0):
        form = item.numbers[f"form curve inner {u0:g}"]
        mc, se = item.numbers[f"mc curve inner {u0:g}"], item.numbers[f"mc curve inner {u0:g} se"]
        assert abs(form - mc) < 4.0 * se + 0.05 * mc


def test_not_computed_items_say_why(report):
    rep, _ = report
    table = rep.items[KEYS.index("table61")]
    text = "\n".join(table.lines)
    assert "With track irregularity: **not computed** in this report" in text


def test_table61_with_turbulence_is_computed_on_the_dynamic_rail_limit_state(report):
    rep, _ = report
    table = rep.items[KEYS.index("table61")]
    for key in ("dyn 16", "dyn turb 16"):
        assert 0.0 < table.numbers[key] < 1.0
    assert table.numbers["dyn turb ratio 16"] == pytest.approx(
        table.numbers["dyn turb 16"] / table.numbers["dyn 16"], rel=1e-12)
    assert "(--quick: u0 = 16 m/s only)" in "\n".join(table.lines)


def test_dynamic_rail_form_is_set_beside_line_sampling(report):
    # FORM (first order) against line sampling along its own direction on the same dynamic
    # limit state: they bracket the same small probability within a factor 2 at the quick point
    rep, _ = report
    item = rep.items[KEYS.index("rail_form_ls")]
    form, ls = item.numbers["dyn straight 20 form"], item.numbers["dyn straight 20 ls"]
    assert 0.0 < ls < 1.0 and 0.5 < form / ls < 2.0
    assert item.numbers["dyn genuine second points"] in (0, 1)
    assert abs(math.log(form / ls)) == pytest.approx(
        item.numbers["dyn worst FORM/LS log ratio"], rel=1e-12)


def test_dynamic_height_case_lowers_the_vans_failure_probability(report):
    # figure 7.18's direction: a lower centre of gravity, the same van otherwise
    rep, _ = report
    item = rep.items[KEYS.index("mass_height")]
    nominal, lower = item.numbers["dyn h 1.000 P_G"], item.numbers["dyn h 0.833 P_G"]
    assert lower < nominal
    assert item.numbers["dyn h 0.833 A_c"] >= item.numbers["dyn h 1.000 A_c"]


def test_rail_acceleration_is_computed_for_the_three_cases(report):
    rep, _ = report
    accel = rep.items[KEYS.index("rail_accel")]
    for case in ("accelerating", "constant", "braking"):
        assert 0.0 <= accel.numbers[f"{case} 24"] <= 1.0
    assert accel.numbers["ordered count"] in (0, 1)


@pytest.mark.skipif(not DISSERTATION.exists(), reason="dissertation text not in this checkout")
def test_published_numbers_are_the_dissertations():
    text = DISSERTATION.read_text()
    lines = text.splitlines()
    assert "approximately 28 m/s and 21 m/s" in lines[2657]
    assert "u_0 = 15$ m/s" in lines[2780] and "level of 2×10^{-2}" in lines[2780]
    assert "u_0 = 13.5$ m/s" in lines[2788]
    table = [line for line in lines[2508:2516] if line.startswith("| P_f |")][0]
    for p in fidelity.TABLE61_PF:
        mant, exp = f"{p:.2e}".split("e")
        assert f"{mant}×10^{{{int(exp)}}}" in table


def test_rail_sides_dynamic_inner_worse_at_speed_outer_worse_standing(report):
    # figure 6.21 / figure 4.28: with cant deficiency (160 km/h) wind from the inner side is
    # the worse, with cant excess (standing) the outer side -- on the dynamic limit state,
    # whose outer side read the leeward wheels (never failed) before model 0.2
    rep, _ = report
    it = next(i for i in rep.items if i.key == "rail_sides")
    n = it.numbers
    speed = fidelity.V160
    assert n[f"dynamic inner {speed:g} 20"] > n[f"dynamic outer {speed:g} 20"] > 0.0
    assert n["dynamic outer 0 30"] > n["dynamic inner 0 30"] > 0.0
    assert it.summary[2] == "inner worse at 1 of 1 u0 at 160 km/h"
