"""Tests of the critical-wind table (``cw_ros.batch.critical``, ``crosswind surfaces critical``).

References: an independent inversion with numpy (``np.interp`` of ``log P`` along the surface's
own ``u0`` axis, on the stored table, not through the ``Surface`` methods), and the published
threshold values of the dissertation's section 7.4.1 as literals.
"""

import math

import numpy as np
import pytest

from cw_ros.batch import critical
from cw_ros.commands import main
from cw_ros.commands.surfaces import default_surface_files
from cw_ros.surfaces import load_surface

SHIPPED = {p.stem: p for p in default_surface_files()}


def _numpy_inversion(surface, level, iv, ia, ic):
    """u0 where the stored column first reaches ``level``, log-linear between nodes."""
    col = np.maximum(surface.probability_table[:, iv, ia, ic].astype(float), 1e-12)
    if col[-1] < level:
        return math.nan
    j = int(np.argmax(col >= level))
    if j == 0:
        return float(surface.mean_speed[0])
    seg_u = surface.mean_speed[j - 1:j + 1]
    seg_l = np.log(col[j - 1:j + 1])
    return float(np.interp(math.log(level), seg_l, seg_u))


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_critical_wind_equals_an_independent_numpy_inversion_at_random_grid_points(name):
    s = load_surface(SHIPPED[name])
    rng = np.random.default_rng(sum(map(ord, name)))
    checked = 0
    for _ in range(25):
        iv = int(rng.integers(s.vehicle_speed.size))
        ia = int(rng.integers(s.wind_angle.size))
        ic = int(rng.integers(len(s.conditions)))
        level = float(10.0 ** rng.uniform(-4, -0.5))
        (cw,) = critical.critical_winds(s, [level], float(s.vehicle_speed[iv]),
                                        float(s.wind_angle[ia]), s.conditions[ic])
        expected = _numpy_inversion(s, level, iv, ia, ic)
        if math.isnan(expected):
            assert cw.above and math.isnan(cw.value)
        else:
            assert not cw.above
            assert cw.value == pytest.approx(expected, abs=1e-6)
            checked += 1
    assert checked > 5


def test_a_level_never_reached_is_above_the_grid_not_its_top():
    s = load_surface(SHIPPED["bus"])
    v, a = 60 / 3.6, math.radians(90.0)        # headwind: the bus never fails on the grid
    top = s.probability(s.mean_speed[-1], v, a, "dry")[0]
    assert top < 0.5
    (cw,) = critical.critical_winds(s, [0.5], v, a, "dry")
    assert cw.above and math.isnan(cw.value)
    assert cw.text(s.mean_speed[0], s.mean_speed[-1]) == ">50"


def test_the_us_scheme_closes_trailers_at_its_published_gusts_dry_and_icy():
    # dissertation section 7.4.1, ref. [143]: closed to cars with trailers above a gust of
    # 20.1 m/s dry and 17.9 m/s icy; fully closed at 31.3 / 24.6 m/s
    s = load_surface(SHIPPED["car_light_trailer"])
    by = {c: {a.scheme: a for a in critical.scheme_actions("car_light_trailer", c, s)}
          for c in ("dry", "wet")}
    assert by["dry"]["us_three_level"].thresholds["CLOSED"] == 20.1
    assert by["wet"]["us_three_level"].thresholds["CLOSED"] == 17.9
    assert by["wet"]["us_three_level"].table == "icy"
    car = {a.scheme: a for a in critical.scheme_actions("car", "dry", s)}
    assert car["us_three_level"].thresholds["CLOSED"] == 31.3
    assert car["us_three_level"].thresholds["ADVISORY"] == 15.6
    # Wyoming (refs. [215], [61]) is on the mean wind: no conversion
    wy = by["dry"]["wyoming"]
    assert wy.thresholds["CLOSED"] == 17.9 and wy.equivalent_mean["CLOSED"] == 17.9
    # a gust threshold's equivalent mean is u / (1 + 3 I) with I of eq. 2.76 (closed form)
    z, z0 = s.metadata["reference_height"], s.metadata["roughness_length"]
    i = (1.0 - 5e-5 * (math.log10(z0 / 0.05) + 2.0) ** 7) / math.log(z / z0)
    assert by["dry"]["us_three_level"].equivalent_mean["CLOSED"] == pytest.approx(
        20.1 / (1.0 + 3.0 * i))


def test_rail_is_covered_by_the_rail_rule_only():
    s = load_surface(SHIPPED["train"])
    names = [a.scheme for a in critical.scheme_actions("train", "straight", s)]
    assert names == ["jr_east"]


def test_command_prints_the_table_and_writes_csv_and_markdown(tmp_path, capsys):
    csv_path, md_path = tmp_path / "t.csv", tmp_path / "t.md"
    rc = main(["surfaces", "critical", str(SHIPPED["car"]), "--probabilities", "1e-2", "5e-3",
               "--vehicle-speeds-kmh", "60", "--csv", str(csv_path), "--markdown",
               str(md_path)])
    assert rc == 0
    out = capsys.readouterr().out
    s = load_surface(SHIPPED["car"])
    iv = int(np.argmin(abs(s.vehicle_speed - 60 / 3.6)))
    ia = int(np.argmin(abs(s.wind_angle)))
    dry = _numpy_inversion(s, 1e-2, iv, ia, s.conditions.index("dry"))
    assert f"{dry:.1f}" in out
    lines = csv_path.read_text().splitlines()
    header = lines[0].split(",")
    rows = [dict(zip(header, line.split(","))) for line in lines[1:]]
    dry_rows = [r for r in rows if r["condition"] == "dry"]
    assert float(dry_rows[0]["u0_at_0.01"]) == pytest.approx(dry, abs=1e-4)
    assert {r["scheme"] for r in dry_rows} == {"baker", "us_three_level", "wyoming",
                                              "great_belt"}
    md = md_path.read_text()
    assert md.startswith("| class | condition |") and "us_three_level" in md


def test_command_rejects_a_probability_outside_0_1(capsys):
    with pytest.raises(SystemExit):
        main(["surfaces", "critical", "--probabilities", "1.5"])
    assert "P_G level must be in (0, 1], got '1.5'" in capsys.readouterr().err
