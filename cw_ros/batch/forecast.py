"""Forecasts over a bag (the live ``warning_forecast`` node's numbers) and their backtest.

``forecasts_from_analysis`` takes what :func:`cw_ros.batch.analyze.analyze` wrote and found --
the ``wind_statistics`` of its ``analysis/`` bag (the float32 messages the live nodes exchange)
and the published level of every class over time -- and feeds them to the same
:class:`~cw_ros.warning.forecast.ForecastScheduler` the node runs, in stamp order: so the
forecasts equal the live node's on a replay of the same bag (tested across processes).

``backtest`` scores those forecasts against what the levels did afterwards:

- **Event** at forecast time ``T``, class ``c``, horizon ``h``: the published level of ``c``
  rises above its level at ``T`` within ``(T, T + h]``.  Only forecasts whose horizon ends
  within the record are scored (no event is assumed after the end).
- **Brier score** ``BS = mean (p - o)^2`` (Brier 1950), pooled over classes; **skill**
  ``BSS = 1 - BS / BS_ref`` against *persistence* (the level stays: ``p = 0``, so ``BS_ref``
  is the event frequency) and against *climatology* (``p`` = the event frequency of the
  same record and horizon: in-sample, which favours the reference).
- **Reliability diagram**: forecasts in ten bins of ``p``; per bin the mean ``p``, the
  observed frequency and its 95 % Wilson interval.  *Calibrated* means every bin with at least
  ``MIN_BIN`` forecasts has its mean ``p`` inside the Wilson interval widened by ``BAND``
  (a stated band: forecasts of one storm are strongly correlated in time, so the binomial
  interval alone is too narrow).
- **Lead time** of each rise at ``t_r``: ``t_r - T`` for the earliest forecast time ``T``
  since the previous change of the class's level from which on every forecast gave
  ``P(rise within 60 min) >= 0.5``; 0 when none did.
- **PIT** (probability integral transform, Dawid 1984; Gneiting, Balabdaoui & Raftery 2007,
  J. R. Stat. Soc. B 69:243-268) of the modelled quantity itself, the margin
  ``ln u0 - ln u_reach`` to the next level at each anemometer: the fraction of the forecast's
  paths below the margin the grid later held at ``T + h``, and the same for the maximum over
  ``(T, T + h]`` (what a rise depends on).  A model whose predictive distribution is right
  gives a flat histogram; a U shape means too narrow, a hump too wide, a slope a bias.
- **Lifting time error**: for each forecast at a level above NONE whose level was lifted later
  in the record, the predicted median minus the actual time until the lift.
"""

import dataclasses
import math
import pathlib

import numpy as np

from cw_ros.bags.reader import read_messages
from cw_ros.messages import CLOSED, snapshot_from_statistics
from cw_ros.warning.forecast import ForecastScheduler, ForecastSettings, WarningForecaster
from cw_ros.warning.forecast_pool import add_losses, make_forecaster, read_losses, write_losses
from cw_ros.warning.site import load_site, load_site_surfaces
from cw_ros.wind.statistics import WindSnapshot

BAND = 0.1          # stated calibration band, added to the Wilson interval (module docstring)
MIN_BIN = 20        # forecasts a bin needs to be judged
LEAD_PROBABILITY = 0.5


def statistics_of_analysis(out):
    """``(anemometer id, snapshot)`` of every ``wind_statistics`` message ``analyze`` wrote."""
    bag = pathlib.Path(out) / "analysis"
    return [(m.message.header.frame_id, snapshot_from_statistics(m.message, WindSnapshot))
            for m in read_messages(bag, topics=["/wind_statistics"])]


def forecasts_from_analysis(site, result, statistics, policy=None,
                            settings=ForecastSettings(), surfaces=None, forecaster=None):
    """The forecasts the live node makes for the statistics and levels of an analysis.

    Parameters
    ----------
    site : Site
    result : cw_ros.batch.analyze.AnalysisResult
        Its ``states`` give the published levels over time.
    statistics : list of (anemometer id, snapshot)
        In received order (:func:`statistics_of_analysis`).
    policy : str, optional
        A policy of ``result`` (default: its first).
    forecaster : optional
        The forecaster to feed (default: a new one of ``settings``), e.g. a pool that starts
        from a losses file and whose losses the caller reads afterwards.
    """
    policy = result.policies[0] if policy is None else policy
    if surfaces is None:
        surfaces = load_site_surfaces(site, missing_ok=True)
    if forecaster is None:
        forecaster = make_forecaster(site, surfaces, policy=policy, settings=settings)
    return _feed(ForecastScheduler(forecaster), result, statistics, policy)


def _feed(scheduler, result, statistics, policy):
    """Feed the statistics and levels of an analysis to ``scheduler``; its forecasts."""
    for anemometer_id, snapshot in statistics:
        scheduler.on_statistics(anemometer_id, snapshot)
    changes = sorted((t, i, c, level) for c, states in result.states[policy].items()
                     for i, (t, level, _) in enumerate(states))
    for t, _, c, level in changes:
        scheduler.push_warning(t, {c: level})
    end = max((float(s.stamp) for _, s in statistics), default=-math.inf)
    return scheduler.advance(end)


@dataclasses.dataclass
class BacktestResult:
    """Scores of a backtest (see the module docstring); times in s."""

    horizons: tuple
    brier: dict                    # horizon -> BS of the forecast
    brier_persistence: dict
    brier_climatology: dict
    skill_persistence: dict        # horizon -> BSS
    skill_climatology: dict
    events: dict                   # horizon -> (events, forecasts)
    reliability: dict              # horizon -> list of (mean p, observed, low, high, n)
    calibrated: dict               # horizon -> bool (module docstring's band)
    lead_times: list               # (class, time of the rise, from, to, lead time)
    lift_errors: list              # (class, forecast time, predicted, actual)

    def summary(self):
        """Plain-text report."""
        lines = [f"{'horizon':>8} {'events':>7} {'n':>6} {'BS':>8} {'BS pers':>8} "
                 f"{'BS clim':>8} {'BSS pers':>9} {'BSS clim':>9} calibrated"]
        for h in self.horizons:
            e, n = self.events[h]
            lines.append(f"{h / 60:6.0f} m {e:7d} {n:6d} {self.brier[h]:8.4f} "
                         f"{self.brier_persistence[h]:8.4f} {self.brier_climatology[h]:8.4f} "
                         f"{self.skill_persistence[h]:9.3f} {self.skill_climatology[h]:9.3f} "
                         f"{'yes' if self.calibrated[h] else 'NO'}")
        for h in self.horizons:
            lines.append(f"reliability at {h / 60:.0f} min (mean p, observed, Wilson 95 %, n; "
                         f"* outside the band +-{BAND:g} with n >= {MIN_BIN}):")
            for mp, obs, lo, hi, n in self.reliability[h]:
                out = n >= MIN_BIN and not (lo - BAND <= mp <= hi + BAND)
                lines.append(f"  {mp:5.3f} {obs:5.3f} [{lo:5.3f}, {hi:5.3f}] {n:5d}"
                             f"{' *' if out else ''}")
        lines.append("lead time per rise (class, time, levels, lead):")
        for c, t, a, b, lead in self.lead_times:
            lines.append(f"  {c:<18} t={t:.0f} {a}->{b} lead {lead / 60:.1f} min")
        if self.lead_times:
            leads = np.array([x[-1] for x in self.lead_times])
            lines.append(f"  {leads.size} rises: median lead {np.median(leads) / 60:.1f} min, "
                         f"{int((leads > 0).sum())} with a lead > 0")
        if self.lift_errors:
            err = np.array([p - a for _, _, p, a in self.lift_errors if math.isfinite(p)])
            if err.size:
                lines.append(f"lifting time error (predicted median - actual) over "
                             f"{err.size} forecasts: mean {err.mean() / 60:.1f} min, "
                             f"median {np.median(err) / 60:.1f} min, mean |e| "
                             f"{np.abs(err).mean() / 60:.1f} min")
        else:
            lines.append("lifting time error: no lift in the record")
        return "\n".join(lines) + "\n"


def _level_at(states, t):
    level = 0
    for time, lv, _ in states:
        if time > t:
            break
        level = lv
    return level


def pairs(forecasts, result, policy=None, end=None):
    """``(horizon, p, outcome)`` arrays of every scoreable forecast; see the module docstring."""
    policy = result.policies[0] if policy is None else policy
    end = result.end if end is None else end
    out = {}
    for f in forecasts:
        for c in f.classes:
            states = result.states[policy][c.vehicle_class]
            for h, p in zip(f.horizons, c.rise_probability):
                if not math.isfinite(p) or f.time + h > end:
                    continue
                level = c.level
                rose = any(f.time < t <= f.time + h and lv > level for t, lv, _ in states)
                out.setdefault(h, []).append((p, float(rose)))
    return {h: np.array(v) for h, v in out.items()}


def realised_forecaster(site, surfaces, policy, settings, statistics):
    """A forecaster fed with the whole record, its history long enough to keep all of it.

    Its series hold what the grid later held: the realised margins the PIT compares with.
    """
    span = max((float(s.stamp) for _, s in statistics), default=0.0) - min(
        (float(s.stamp) for _, s in statistics), default=0.0)
    realised = WarningForecaster(site, surfaces, policy=policy, settings=dataclasses.replace(
        settings, history=max(settings.history, span + 2 * settings.step)))
    for anemometer_id, snapshot in statistics:
        realised.add_statistics(anemometer_id, snapshot)
    return realised


def pit(site, result, statistics, policy=None, settings=ForecastSettings(), surfaces=None,
        forecasts=None):
    """PIT values of the forecast margin to the next level: ``{horizon: array (n, 2)}``.

    Columns: the value at ``T + h`` and the maximum over ``(T, T + h]``; one row per forecast,
    class below CLOSED and anemometer with a model and a margin known on the whole horizon
    (module docstring).

    The forecasts are made as :func:`forecasts_from_analysis` makes them (same scheduler,
    same draws); the realised margins come from a second forecaster fed with the whole record.
    ``forecasts``: a list to which the forecasts made are appended (they equal
    :func:`forecasts_from_analysis`'s, so a caller that wants both computes them once).
    """
    if settings.model == "pool":
        raise ValueError("pit: model pool has no margin paths of its own; take the PIT of "
                         "each member (structural, bootstrap)")
    policy = result.policies[0] if policy is None else policy
    if surfaces is None:
        surfaces = load_site_surfaces(site, missing_ok=True)
    realised = realised_forecaster(site, surfaces, policy, settings, statistics)
    steps = [int(round(h / settings.step)) for h in settings.horizons]
    out = {h: [] for h in settings.horizons}

    class Recording(WarningForecaster):
        def forecast(self, now):
            made = super().forecast(now)
            k_now = math.floor(now / settings.step)
            for c in self.site.classes:
                level = self._levels[c.name]
                if level >= CLOSED:
                    continue
                for a, _ in self._valid(now):
                    z = self.margin_paths(a.id, c.name, level + 1, now, max(steps))
                    if z is None:
                        continue
                    for h, n in zip(settings.horizons, steps):
                        real = np.array([realised.grid_margin(a.id, c.name, level + 1, k)
                                         for k in range(k_now + 1, k_now + n + 1)])
                        if real.size and np.all(np.isfinite(real)):
                            out[h].append(((z[:, n - 1] < real[-1]).mean(),
                                           (z[:, :n].max(axis=1) < real.max()).mean()))
            return made

    forecaster = Recording(site, surfaces, policy=policy, settings=settings)
    made = _feed(ForecastScheduler(forecaster), result, statistics, policy)
    if forecasts is not None:
        forecasts.extend(made)
    return {h: np.array(v).reshape(-1, 2) for h, v in out.items()}


def pit_summary(values, bins=10):
    """Plain-text PIT histograms (fraction per bin) of :func:`pit`'s values."""
    lines = []
    for h, v in values.items():
        for j, what in enumerate(("value", "max")):
            hist = np.histogram(v[:, j], bins=bins, range=(0.0, 1.0))[0] / max(len(v), 1)
            lines.append(f"PIT {what:>5} at {h / 60:3.0f} min (n {len(v):5d}): "
                         + " ".join(f"{x:.3f}" for x in hist))
    return "\n".join(lines) + "\n"


def wilson(k, n, z=1.959964):
    """95 % Wilson score interval of a binomial proportion ``k / n`` (Wilson 1927)."""
    if n == 0:
        return math.nan, math.nan
    phat = k / n
    centre = (phat + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(phat * (1 - phat) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def score(scored, horizons=(600.0, 1800.0, 3600.0)):
    """Brier scores, skills and reliability of ``{horizon: array (n, 2) of (p, o)}``."""
    brier, bp, bc, sp, sc, events, rel, cal = {}, {}, {}, {}, {}, {}, {}, {}
    for h in horizons:
        a = scored.get(h, np.empty((0, 2)))
        p, o = a[:, 0], a[:, 1]
        n = p.size
        base = float(o.mean()) if n else math.nan
        brier[h] = float(np.mean((p - o) ** 2)) if n else math.nan
        bp[h] = float(np.mean(o ** 2)) if n else math.nan           # persistence: p = 0
        bc[h] = float(np.mean((base - o) ** 2)) if n else math.nan  # climatology
        sp[h] = 1 - brier[h] / bp[h] if n and bp[h] > 0 else math.nan
        sc[h] = 1 - brier[h] / bc[h] if n and bc[h] > 0 else math.nan
        events[h] = (int(o.sum()), n)
        bins, ok = [], True
        index = np.minimum((p * 10).astype(int), 9) if n else np.array([], int)
        for b in range(10):
            sel = index == b
            m = int(sel.sum())
            if m == 0:
                continue
            k = int(o[sel].sum())
            low, high = wilson(k, m)
            mean_p = float(p[sel].mean())
            bins.append((mean_p, k / m, low, high, m))
            if m >= MIN_BIN and not (low - BAND <= mean_p <= high + BAND):
                ok = False
        rel[h], cal[h] = bins, ok
    return brier, bp, bc, sp, sc, events, rel, cal


def lead_times(forecasts, result, policy=None, horizon=3600.0):
    """Lead time gained for each rise (module docstring)."""
    policy = result.policies[0] if policy is None else policy
    out = []
    for c, states in result.states[policy].items():
        if not states:
            continue
        previous_t, previous_level = states[0][0], states[0][1]   # the first state: no rise
        for t, level, _ in states[1:]:
            if level > previous_level:
                lead = 0.0
                series = [(f.time, next(x for x in f.classes if x.vehicle_class == c))
                          for f in forecasts if previous_t <= f.time < t]
                hi = dict(zip(forecasts[0].horizons, range(3))) if forecasts else {}
                first = None
                for T, x in series:
                    p = x.rise_probability[hi.get(horizon, -1)] if hi else math.nan
                    if math.isfinite(p) and p >= LEAD_PROBABILITY:
                        first = T if first is None else first
                    else:
                        first = None
                if first is not None:
                    lead = t - first
                out.append((c, t, previous_level, level, lead))
            previous_t, previous_level = t, level
    return out


def lift_errors(forecasts, result, policy=None):
    """``(class, T, predicted median, actual)`` for forecasts whose level was lifted later."""
    policy = result.policies[0] if policy is None else policy
    out = []
    for f in forecasts:
        for x in f.classes:
            if x.level == 0 or not math.isfinite(x.lift_time):
                continue
            states = result.states[policy][x.vehicle_class]
            lifted = next((t for t, lv, _ in states if t > f.time and lv < x.level), None)
            if lifted is not None:
                out.append((x.vehicle_class, f.time, x.lift_time, lifted - f.time))
    return out


def pooled_pairs(forecasts_by_record):
    """:func:`pairs` of several records ``[(forecasts, analysis result), ...]``, stacked."""
    scored = {}
    for forecasts, result in forecasts_by_record:
        for h, a in pairs(forecasts, result).items():
            scored[h] = np.vstack([scored[h], a]) if h in scored else a
    return scored


def backtest(forecasts_by_record, horizons=(600.0, 1800.0, 3600.0)):
    """Score forecasts of one or more records: ``[(forecasts, analysis result), ...]``."""
    scored, leads, lifts = pooled_pairs(forecasts_by_record), [], []
    for forecasts, result in forecasts_by_record:
        leads += lead_times(forecasts, result)
        lifts += lift_errors(forecasts, result)
    brier, bp, bc, sp, sc, events, rel, cal = score(scored, horizons)
    return BacktestResult(tuple(horizons), brier, bp, bc, sp, sc, events, rel, cal, leads,
                          lifts)


def plot_reliability(result, path):
    """Write the reliability diagram of a :class:`BacktestResult` as a PNG, atomically."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    path = pathlib.Path(path)
    fig, ax = plt.subplots(figsize=(5.5, 5.0), dpi=110)
    ax.plot([0, 1], [0, 1], color="0.6", lw=1, label="perfect")
    ax.fill_between([0, 1], [-BAND, 1 - BAND], [BAND, 1 + BAND], color="0.9",
                    label=f"band +-{BAND:g} (plus Wilson 95 %)")
    for h in result.horizons:
        bins = result.reliability[h]
        if not bins:
            continue
        mp, obs, lo, hi, n = (np.array(v) for v in zip(*bins))
        err = [np.maximum(obs - lo, 0), np.maximum(hi - obs, 0)]
        ax.errorbar(mp, obs, yerr=err, marker="o", capsize=2,
                    label=f"{h / 60:.0f} min (BSS pers {result.skill_persistence[h]:.2f})")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_xlabel("forecast probability of a rise")
    ax.set_ylabel("observed frequency")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title("reliability of the level-rise forecast")
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(path)
    return path


def run_backtest(bags, site_file, out, policy=None, settings=ForecastSettings(),
                 pool_losses=None):
    """Analyse each bag, forecast, backtest; write ``reliability.png`` and ``backtest.txt``.

    With ``settings.model == "pool"`` each record's pool starts from ``pool_losses`` (a
    losses file, :func:`cw_ros.warning.forecast_pool.read_losses`; None: equal weights), and
    ``pool_losses.json`` gets that plus what every record taught (the records are scored
    independently, their lessons add up).
    """
    from cw_ros.batch.analyze import analyze
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    site = site_file if hasattr(site_file, "anemometers") else load_site(site_file)
    surfaces = load_site_surfaces(site, missing_ok=True)
    pooled = settings.model == "pool"
    start = read_losses(pool_losses, site, settings.horizons) if pooled and pool_losses else {}
    learnt = start
    records = []
    for i, bag in enumerate(bags):
        work = out / f"analysis_{i}"
        result = analyze(bag, site, policies=(policy,), out=work, plot=False)
        forecaster = make_forecaster(site, surfaces, settings=settings, losses=start,
                                     policy=result.policies[0] if policy is None else policy)
        forecasts = forecasts_from_analysis(site, result, statistics_of_analysis(work),
                                            settings=settings, surfaces=surfaces,
                                            forecaster=forecaster)
        records.append((forecasts, result))
        if pooled:
            taught = {key: {m: v - start.get(key, {}).get(m, 0.0) for m, v in row.items()}
                      for key, row in forecaster.losses.items()}
            learnt = add_losses(learnt, taught)
    if pooled:
        write_losses(out / "pool_losses.json", learnt, site.site_id, settings.period)
    scores = backtest(records, settings.horizons)
    plot_reliability(scores, out / "reliability.png")
    text = scores.summary() + "per record (BSS against persistence / climatology):\n"
    for bag, record in zip(bags, records):
        alone = backtest([record], settings.horizons)
        text += f"  {bag}: " + "; ".join(
            f"{h / 60:.0f} min {alone.skill_persistence[h]:.3f} / "
            f"{alone.skill_climatology[h]:.3f} ({alone.events[h][0]} of {alone.events[h][1]})"
            for h in settings.horizons) + "\n"
    text += (f"settings: model {settings.model}, a forecast every {settings.period:g} s, "
             f"{settings.n_paths} paths, seed {settings.seed}; recalibration: "
             + (", ".join(f"{h / 60:g} min a {a:g} b {b:g}" for h, a, b in settings.calibration)
                or "none") + "\n")
    tmp = out / ".backtest.txt.tmp"
    tmp.write_text(text)
    tmp.replace(out / "backtest.txt")
    return scores, records
