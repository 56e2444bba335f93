"""Tests of the characteristic-curve plots (``cw_ros.batch.curves``, ``surfaces plot``).

The drawn lines are checked against the surface's stored table (the reference: at grid nodes
the interpolant equals the stored value) and the policy's published thresholds as literals.
"""

import math

import numpy as np
import pytest

from cw_ros.batch import curves
from cw_ros.commands import main
from cw_ros.commands.surfaces import default_surface_files
from cw_ros.surfaces import load_surface

SHIPPED = {p.stem: p for p in default_surface_files()}
PNG = b"\x89PNG\r\n\x1a\n"


def _lines(fig):
    return {line.get_gid(): line for line in fig.axes[0].get_lines()}


def test_class_figure_has_a_line_per_class_equal_to_the_stored_table():
    surfaces = [load_surface(SHIPPED[n]) for n in ("car", "truck", "van")]
    fig = curves.class_figure(surfaces, "wet", 60 / 3.6, 0.0, "risk")
    lines = _lines(fig)
    assert {"class:car", "class:truck", "class:van"} <= set(lines)
    assert fig.axes[0].get_yscale() == "log"
    for s in surfaces:
        iv = int(np.argmin(abs(s.vehicle_speed - 60 / 3.6)))
        ia = int(np.argmin(abs(s.wind_angle)))
        stored = s.probability_table[:, iv, ia, s.conditions.index("wet")].astype(float)
        x, y = (np.asarray(d, dtype=float) for d in lines[f"class:{s.vehicle_class}"].get_data())
        np.testing.assert_array_equal(x, s.mean_speed)
        drawn = stored > 1.0000001e-12
        np.testing.assert_allclose(y[drawn], stored[drawn], rtol=1e-6)
        assert np.all(np.isnan(y[~drawn]))
    # the two levels of section 7.4.2 as horizontal lines
    for level in (5e-3, 2e-2):
        y = lines[f"threshold:risk:{level:g}"].get_ydata()
        assert np.allclose(y, level)


def test_per_speed_png_and_a_mean_wind_scheme_draws_its_published_winds(tmp_path, capsys):
    rc = main(["surfaces", "plot", str(SHIPPED["van"]), "--out", str(tmp_path),
               "--per-speed", "--policy", "wyoming"])
    assert rc == 0
    (path,) = capsys.readouterr().out.split()
    data = open(path, "rb").read()
    assert data.startswith(PNG) and len(data) > 10_000
    s = load_surface(SHIPPED["van"])
    fig = curves.speed_figure(s, "dry", [30 / 3.6, 60 / 3.6, 100 / 3.6], 0.0, "wyoming")
    lines = _lines(fig)
    assert {"speed:30", "speed:60", "speed:100"} <= set(lines)
    iv = int(np.argmin(abs(s.vehicle_speed - 100 / 3.6)))
    ia = int(np.argmin(abs(s.wind_angle)))
    stored = s.probability_table[:, iv, ia, 0].astype(float)
    y = np.asarray(lines["speed:100"].get_ydata(), dtype=float)
    ok = stored > 1.0000001e-12
    np.testing.assert_allclose(y[ok], stored[ok], rtol=1e-6)
    # Wyoming (dissertation 7.4.1, refs. [215], [61]): vans warned above a mean of 13.4 m/s,
    # closed above 17.9 m/s; vertical lines at those means
    xs = sorted({float(line.get_xdata()[0]) for gid, line in lines.items()
                 if gid.startswith("threshold:wyoming")})
    assert xs == [13.4, 17.9]


def test_plot_refuses_a_condition_no_surface_has(tmp_path):
    with pytest.raises(ValueError, match="condition 'icy'"):
        curves.plot_curves([load_surface(SHIPPED["car"])], tmp_path, condition="icy")
    assert not list(tmp_path.iterdir())


def test_gust_scheme_lines_are_the_equivalent_mean(tmp_path):
    s = load_surface(SHIPPED["truck"])
    fig = curves.class_figure([s], "dry", 60 / 3.6, math.radians(0.0), "baker")
    xs = sorted({round(float(line.get_xdata()[0]), 6) for gid, line in _lines(fig).items()
                 if gid.startswith("threshold:baker")})
    z, z0 = s.metadata["reference_height"], s.metadata["roughness_length"]
    i = (1.0 - 5e-5 * (math.log10(z0 / 0.05) + 2.0) ** 7) / math.log(z / z0)
    # Baker (1987), section 7.4.1: restricted above a gust of 17.5 m/s, closed above 22.5
    assert xs == pytest.approx([17.5 / (1 + 3 * i), 22.5 / (1 + 3 * i)])
