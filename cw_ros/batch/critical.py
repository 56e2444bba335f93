"""Critical mean wind speeds per class, vehicle speed and road condition (section 7.4.2).

The table an operator sets a warning scheme from: for each surface (vehicle class), each
vehicle speed and each road condition, the mean wind ``u0`` at which the single-gust failure
probability P_G reaches given levels (the dissertation's "critical wind speed" for a chosen
safety level, e.g. 2e-2 and the conservative 5e-3 of figure 7.19), and beside it the wind at
which each published threshold scheme (``cw_ros.warning.policies.SCHEMES``) acts for that class.

Inversion: P_G(u0) is non-decreasing along the surface's own ``u0`` axis (the ``Surface``
enforces it) and the surface interpolates ``log P_G`` linearly between nodes, so the critical
wind is exact for that interpolant: the first node at or above the level, then the log-linear
segment before it (``Surface.critical_wind_speed``).  Where the grid never reaches the level
the table says so (``above`` = True, printed ">u_max"), instead of the surface's conservative
"largest u0" answer; where the smallest ``u0`` already reaches it, ``below`` = True ("<=u_min").

Scheme thresholds: a scheme's rule is on its own statistic at the operator's anemometer (10-min
mean or 3-s gust).  To set them beside ``u0`` (the 10-min mean at the surface's reference height
over its roughness length) a gust threshold is also given as the equivalent mean
``u_gust / (1 + g I)`` with ``I`` of eq. 2.76 at the surface's reference height and ``g =
policies.PEAK_FACTOR`` (3.0, an estimate stated there): the anemometer is assumed at the
surface's reference height over the same terrain.  That conversion is an estimate, marked in
the table; the scheme's own number is printed beside it.
"""

import csv
import io
import math
import os
from dataclasses import dataclass

import numpy as np

from cw_ros.files import write_atomic
from cw_ros.messages import LEVEL_NAMES
from cw_ros.warning.policies import PEAK_FACTOR, SCHEMES
from cw_ros.wind.profile import turbulence_intensity

DEFAULT_LEVELS = (1e-3, 5e-3, 1e-2, 2e-2)   # 5e-3 and 2e-2: the safety levels of section 7.4.2
DEFAULT_SPEEDS_KMH = (30.0, 60.0, 80.0, 100.0)


@dataclass(frozen=True)
class CriticalWind:
    """One critical mean wind (m/s) at one probability level.

    ``value`` is NaN when ``above`` (the grid never reaches the level below its largest u0);
    ``below``: the smallest u0 of the grid already reaches it (``value`` is that u0).
    """

    level: float
    value: float
    above: bool = False
    below: bool = False

    def text(self, u_min, u_max):
        """``"23.4"``, ``">50"`` or ``"<=2"``."""
        if self.above:
            return f">{u_max:g}"
        if self.below:
            return f"<={u_min:g}"
        return f"{self.value:.1f}"


@dataclass(frozen=True)
class SchemeAction:
    """Where one published scheme acts for one class and road condition.

    ``thresholds`` maps a level name (ADVISORY, RESTRICTED, CLOSED) to the scheme's own value
    (m/s, its ``statistic``) from which the class is at least at that level; ``equivalent_mean``
    the same as a 10-min mean at the surface's reference height (equal for mean-wind schemes;
    an estimate for gust schemes, module notes).
    """

    scheme: str
    statistic: str
    table: str          # "dry" or "icy" (which of the scheme's tables applies), or "all"
    thresholds: dict
    equivalent_mean: dict


def critical_winds(surface, levels, v0, alpha_w, condition, upper=False):
    """The ``CriticalWind`` per level for one (v0, alpha_w, condition) of a surface.

    Parameters
    ----------
    surface : cw_ros.surfaces.Surface
    levels : sequence of float
        P_G levels in (0, 1].
    v0, alpha_w : float
        Vehicle speed (m/s) and wind angle (rad).
    condition : str
    upper : bool
        Invert the upper confidence bound instead of the estimate.
    """
    surface.condition_index(condition)
    pick = 1 if upper else 0
    top = surface.probability(surface.mean_speed[-1], v0, alpha_w, condition)[pick]
    bottom = surface.probability(surface.mean_speed[0], v0, alpha_w, condition)[pick]
    out = []
    for level in levels:
        level = float(level)
        if not 0.0 < level <= 1.0:
            raise ValueError(f"probability level must be in (0, 1], got {level!r}")
        if top < level:
            out.append(CriticalWind(level, math.nan, above=True))
        elif bottom >= level:
            out.append(CriticalWind(level, float(surface.mean_speed[0]), below=True))
        else:
            out.append(CriticalWind(level, float(surface.critical_wind_speed(
                level, v0, alpha_w, condition, upper=upper))))
    return out


def gust_to_mean_factor(surface):
    """``1 / (1 + g I)``: a 3-s gust threshold as a 10-min mean at the surface's height."""
    i = turbulence_intensity(float(surface.metadata["reference_height"]),
                             float(surface.metadata["roughness_length"]))
    return 1.0 / (1.0 + PEAK_FACTOR * i)


def scheme_actions(vehicle_class, condition, surface=None):
    """The ``SchemeAction`` of every published scheme that covers ``vehicle_class``.

    The thresholds are read from ``policies.SCHEMES`` exactly as ``ThresholdPolicy`` applies
    them: a condition other than ``dry`` uses a scheme's icy table where it has one; the value
    for a level is the smallest threshold of any step that sets the class to that level or
    higher.  ``surface`` (optional) gives the height for the gust-to-mean conversion.
    """
    out = []
    factor = gust_to_mean_factor(surface) if surface is not None else math.nan
    for name, scheme in SCHEMES.items():
        if vehicle_class not in scheme.covers:
            continue
        icy = bool(scheme.steps_icy) and condition != "dry"
        steps = [s for s in (scheme.steps_icy if icy else scheme.steps)
                 if vehicle_class in s.classes]
        thresholds, mean = {}, {}
        for level in (1, 2, 3):
            values = [s.value for s in steps if s.level >= level]
            if not values:
                continue
            value = min(values)
            thresholds[LEVEL_NAMES[level]] = value
            mean[LEVEL_NAMES[level]] = value * factor if scheme.statistic == "max_gust" \
                else value
        table = ("icy" if icy else "dry") if scheme.steps_icy else "all"
        out.append(SchemeAction(name, scheme.statistic, table, thresholds, mean))
    return out


@dataclass(frozen=True)
class Row:
    """One line of the critical-wind table."""

    vehicle_class: str
    condition: str
    vehicle_speed: float      # m/s
    wind_angle: float         # rad
    critical: tuple           # CriticalWind per level
    schemes: tuple            # SchemeAction per covering scheme
    u_min: float
    u_max: float


def critical_table(surfaces, levels=DEFAULT_LEVELS, speeds=None, alpha_w=0.0,
                   conditions=None, upper=False):
    """Rows of the critical-wind table for several surfaces.

    Parameters
    ----------
    surfaces : sequence of Surface
    levels : sequence of float
    speeds : sequence of float, optional
        Vehicle speeds in m/s; default those of ``DEFAULT_SPEEDS_KMH`` inside each surface's
        speed axis (rail surfaces: their own axis nodes from 80 km/h in steps of the axis).
    alpha_w : float
        Wind angle, rad.
    conditions : sequence of str, optional
        Default: every condition of each surface; a named condition a surface lacks is skipped.
    upper : bool
        Invert the upper confidence bound.
    """
    rows = []
    for s in surfaces:
        if speeds is None:
            vs = [v / 3.6 for v in DEFAULT_SPEEDS_KMH
                  if s.vehicle_speed[0] <= v / 3.6 <= s.vehicle_speed[-1] + 1e-9]
            if s.vehicle_speed[-1] > 200.0 / 3.6:     # rail: 120, 160, 200 km/h too
                vs += [v / 3.6 for v in (120.0, 160.0, 200.0) if v / 3.6 <= s.vehicle_speed[-1]]
        else:
            vs = [float(v) for v in speeds]
        conds = s.conditions if conditions is None else [c for c in conditions
                                                         if c in s.conditions]
        for c in conds:
            actions = tuple(scheme_actions(s.vehicle_class, c, s))
            for v in vs:
                rows.append(Row(s.vehicle_class, c, float(v), float(alpha_w),
                                tuple(critical_winds(s, levels, v, alpha_w, c, upper=upper)),
                                actions, float(s.mean_speed[0]), float(s.mean_speed[-1])))
    return rows


def _scheme_text(action):
    parts = []
    for level, value in action.thresholds.items():
        if action.statistic == "max_gust":
            parts.append(f"{level[0]} gust {value:g} (~{action.equivalent_mean[level]:.1f})")
        else:
            parts.append(f"{level[0]} mean {value:g}")
    return f"{action.scheme}[{action.table}]: " + ", ".join(parts)


def table_columns(levels):
    """Header of the table (text, CSV and Markdown alike)."""
    return (["class", "condition", "v0 (km/h)", "alpha_w (deg)"]
            + [f"u0 at P_G={lvl:g} (m/s)" for lvl in levels] + ["published schemes"])


def table_cells(row):
    """The cells of one row as text."""
    return ([row.vehicle_class, row.condition, f"{row.vehicle_speed * 3.6:.0f}",
             f"{math.degrees(row.wind_angle):.0f}"]
            + [c.text(row.u_min, row.u_max) for c in row.critical]
            + ["; ".join(_scheme_text(a) for a in row.schemes) or "(none covers the class)"])


def format_text(rows, levels):
    """Fixed-width table for the terminal."""
    header = table_columns(levels)
    cells = [table_cells(r) for r in rows]
    widths = [max(len(h), *(len(c[i]) for c in cells)) if cells else len(h)
              for i, h in enumerate(header[:-1])]
    lines = ["  ".join(h.rjust(w) for h, w in zip(header[:-1], widths)) + "  " + header[-1]]
    for c in cells:
        lines.append("  ".join(x.rjust(w) for x, w in zip(c[:-1], widths)) + "  " + c[-1])
    return "\n".join(lines)


def format_markdown(rows, levels):
    """GitHub Markdown table."""
    header = table_columns(levels)
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    for r in rows:
        lines.append("| " + " | ".join(x.replace("|", "/") for x in table_cells(r)) + " |")
    return "\n".join(lines)


def format_csv(rows, levels):
    """CSV: numbers in m/s (NaN where the grid never reaches the level) plus flags."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    header = ["class", "condition", "v0_kmh", "alpha_w_deg"]
    for lvl in levels:
        header += [f"u0_at_{lvl:g}", f"above_grid_{lvl:g}", f"below_grid_{lvl:g}"]
    header += ["scheme", "statistic", "table", "advisory", "restricted", "closed",
               "advisory_mean_equiv", "restricted_mean_equiv", "closed_mean_equiv"]
    w.writerow(header)
    for r in rows:
        base = [r.vehicle_class, r.condition, f"{r.vehicle_speed * 3.6:.6g}",
                f"{math.degrees(r.wind_angle):.6g}"]
        for c in r.critical:
            base += ["nan" if math.isnan(c.value) else f"{c.value:.6g}", int(c.above),
                     int(c.below)]
        for a in (r.schemes or (None,)):
            if a is None:
                w.writerow(base + [""] * 9)
                continue
            vals = [a.thresholds.get(k) for k in ("ADVISORY", "RESTRICTED", "CLOSED")]
            eq = [a.equivalent_mean.get(k) for k in ("ADVISORY", "RESTRICTED", "CLOSED")]
            w.writerow(base + [a.scheme, a.statistic, a.table]
                       + ["" if v is None else f"{v:.6g}" for v in vals]
                       + ["" if v is None or not np.isfinite(v) else f"{v:.4g}" for v in eq])
    return buf.getvalue()


def write_text_atomic(path, text):
    """Write ``text`` to ``path`` atomically (creating its folder)."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    write_atomic(path, lambda fh: fh.write(text), binary=False)
