"""Site gust model calibrated from a measured wind record (section 7.2, figures 7.1-7.4).

A record is cut into blocks (default 10 min); each block's mean ``u0`` and standard deviation
``sigma_u'`` are taken (eq. 2.5-2.6) and its gusts detected as the positive excursions of
``u' = u - u0`` between zero crossings (section 2.4, :mod:`cw_ros.wind.gust_detection`).  The
gusts are pooled per mean-wind bin; in each bin the gust amplitudes get a two-parameter Weibull
fit (maximum likelihood, as figures 7.1-7.3) and are compared with the default model, the
half-Gaussian of eq. 2.74 for ``A / sigma_u'`` (figure 7.4).

The result is a *site gust model* file (JSON, see :data:`FORMAT`) that surface builds use in
place of eq. 2.74 for this site.  Its fields, per bin (speeds in m/s, times in s):

``mean_speed_low``, ``mean_speed_high``
    The bin ``[low, high)`` of block mean speeds.
``n_blocks``, ``n_gusts``
    Blocks whose mean fell in the bin, and gusts they held.
``weibull_shape``, ``weibull_scale``
    Weibull ``k`` and ``b`` of the gust amplitude ``A`` in m/s.
``weibull_shape_relative``, ``weibull_scale_relative``
    Weibull fit of ``A / u0`` (used to carry a bin to a nearby mean speed, assuming
    ``sigma_u' ~ u0`` as eq. 2.76 does).
``sigma_u``
    Root mean square of the blocks' ``sigma_u'`` in m/s.
``halfnormal_scale``
    Maximum-likelihood half-Gaussian scale of ``A / sigma_u'`` (eq. 2.74 says 1).
``ks_weibull``, ``ks_halfnormal``
    Kolmogorov-Smirnov distances of the amplitudes from the fitted Weibull and from eq. 2.74
    (with each block's own ``sigma_u'``); the smaller is the better description.
``mean_duration``, ``gust_rate``
    Mean gust duration ``T_bar`` and gusts per second in the bin.

Top level: ``format`` (= :data:`FORMAT`), ``version`` (= :data:`VERSION`), ``bins`` (sorted,
non-overlapping), ``block_s``, ``bin_width``, ``source`` (file name, sha256, samples used and
dropped, duration) and ``site`` (free metadata such as name, height ``z`` and roughness
``z0``; never read by the code).

Assumptions: the record is stationary within a block; the anemometer resolves gusts (1-20 Hz
samples; 1-min means do not); the blocks are long enough for a mean (>= 10 min) and short
enough not to mix weather systems.  The Weibull fit describes the measured bins only:
extrapolating to stronger winds than were measured is a choice the caller must make.
"""

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from scipy import stats

from cw_ros.files import write_atomic
from cw_ros.wind.gust_detection import detect_gusts
from cw_ros.wind.weibull import weibull_fit

FORMAT = "cw_ros.site_gust_model"
VERSION = 1
MIN_BLOCK_COVERAGE = 0.9   # a block needs 90 % of its expected samples to count


@dataclass(frozen=True)
class GustBin:
    """Gust statistics of one mean-wind bin of a site (fields: see the module docstring)."""

    mean_speed_low: float
    mean_speed_high: float
    n_blocks: int
    n_gusts: int
    weibull_shape: float
    weibull_scale: float
    weibull_shape_relative: float
    weibull_scale_relative: float
    sigma_u: float
    halfnormal_scale: float
    ks_weibull: float
    ks_halfnormal: float
    mean_duration: float
    gust_rate: float

    def amplitude_distribution(self):
        """Gust amplitude in m/s as a frozen ``scipy.stats.weibull_min``."""
        return stats.weibull_min(self.weibull_shape, scale=self.weibull_scale)


@dataclass(frozen=True)
class SiteGustModel:
    """A calibrated site gust model: bins of mean wind speed with their gust statistics."""

    bins: tuple
    block_s: float
    bin_width: float
    source: dict = field(default_factory=dict)
    site: dict = field(default_factory=dict)

    @property
    def speed_range(self):
        """``(lowest, highest)`` calibrated mean speed in m/s."""
        return self.bins[0].mean_speed_low, self.bins[-1].mean_speed_high

    def bin_for(self, mean_speed):
        """The bin holding ``mean_speed``, or ``None`` where the site has no calibration."""
        for b in self.bins:
            if b.mean_speed_low <= mean_speed < b.mean_speed_high:
                return b
        return None

    def amplitude_distribution(self, mean_speed, extrapolate=False):
        """Distribution of the gust amplitude in m/s at a mean speed ``u0``.

        Inside a calibrated bin: that bin's Weibull fit.  Elsewhere a ``ValueError``, unless
        ``extrapolate`` is set: then the nearest bin's fit of ``A / u0`` is scaled by
        ``mean_speed`` (``sigma_u' ~ u0``, eq. 2.76) -- an assumption, flagged by the caller.
        """
        if not (np.isfinite(mean_speed) and mean_speed > 0):
            raise ValueError(f"mean_speed must be > 0 m/s, got {mean_speed!r}")
        b = self.bin_for(mean_speed)
        if b is not None:
            return b.amplitude_distribution()
        if not extrapolate:
            low, high = self.speed_range
            raise ValueError(f"mean_speed {mean_speed!r} m/s is outside the calibrated range "
                             f"[{low}, {high}) m/s of this site gust model")
        nearest = min(self.bins, key=lambda b: min(abs(mean_speed - b.mean_speed_low),
                                                   abs(mean_speed - b.mean_speed_high)))
        return stats.weibull_min(nearest.weibull_shape_relative,
                                 scale=nearest.weibull_scale_relative * mean_speed)

    def to_json(self):
        """The JSON document of the model (a dict)."""
        return {"format": FORMAT, "version": VERSION, "block_s": self.block_s,
                "bin_width": self.bin_width, "source": dict(self.source),
                "site": dict(self.site), "bins": [asdict(b) for b in self.bins]}


def _blocks(t, block_s):
    """Start and stop indices of consecutive blocks of ``block_s`` seconds with enough data."""
    dt = float(np.median(np.diff(t)))
    n_blocks = int(np.floor((t[-1] - t[0] + dt) / block_s + 1e-9))
    idx = np.searchsorted(t, t[0] + block_s * np.arange(n_blocks + 1) - 0.5 * dt)
    out = []
    for i0, i1 in zip(idx[:-1], idx[1:]):
        if i1 - i0 >= MIN_BLOCK_COVERAGE * block_s / dt and i1 - i0 >= 10:
            out.append((int(i0), int(i1)))
    return out, dt


def calibrate_site(t, speed, block_s=600.0, bin_width=1.0, min_gusts=50, source=None,
                   site=None):
    """Calibrate a site gust model from a measured record (section 7.2).

    Parameters
    ----------
    t : array_like
        Sample times in s, strictly increasing (gaps allowed).
    speed : array_like
        Wind speed in m/s; non-finite samples are dropped and counted.
    block_s : float
        Block length in s for the mean and ``sigma_u'`` (600 s: the 10-min mean).
    bin_width : float
        Width of the mean-wind bins in m/s.
    min_gusts : int
        Bins with fewer gusts are left out (a Weibull fit of a handful of values means
        nothing).
    source, site : dict, optional
        Metadata stored in the file (file name, checksum; site name, ``z``, ``z0``).

    Returns
    -------
    SiteGustModel

    Raises
    ------
    ValueError
        On bad input, or when no bin reaches ``min_gusts``.
    """
    t = np.asarray(t, dtype=float).ravel()
    u = np.asarray(speed, dtype=float).ravel()
    if t.shape != u.shape:
        raise ValueError(f"t and speed need equal lengths, got {t.size} and {u.size}")
    for name, value in (("block_s", block_s), ("bin_width", bin_width)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be positive, got {value!r}")
    if int(min_gusts) != min_gusts or min_gusts < 10:
        raise ValueError(f"min_gusts must be an integer >= 10, got {min_gusts!r}")
    good = np.isfinite(t) & np.isfinite(u)
    dropped = int(np.sum(~good))
    t, u = t[good], u[good]
    if t.size < 20:
        raise ValueError(f"record has only {t.size} usable samples")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    if np.any(u < 0):
        raise ValueError(f"speed must be >= 0 m/s, got {float(u.min())!r}")
    if t[-1] - t[0] < block_s:
        raise ValueError(f"record spans {t[-1] - t[0]:.1f} s, shorter than one block "
                         f"of {block_s} s")

    blocks, dt = _blocks(t, block_s)
    block_mean = np.full(t.size, np.nan)
    block_of = np.full(t.size, -1)
    for j, (i0, i1) in enumerate(blocks):
        block_mean[i0:i1] = u[i0:i1].mean()
        block_of[i0:i1] = j
    # one detection over the whole record, u' against each sample's own block mean, so that a
    # gust across a block boundary counts once (in the block of its peak); samples outside the
    # valid blocks get a mean only to keep the detector going and their gusts are discarded
    filler = np.where(np.isnan(block_mean), np.nanmean(block_mean) if blocks else u.mean(),
                      block_mean)
    g = detect_gusts(t, u, mean_speed=filler)
    peak = np.searchsorted(t, g.peak_time)
    gap = np.concatenate([[0], np.cumsum(np.diff(t) > 5.0 * dt)])   # gaps of > 5 samples
    start = np.clip(np.searchsorted(t, g.start), 0, t.size - 1)
    stop = np.clip(np.searchsorted(t, g.start + g.duration), 0, t.size - 1)
    ok = (block_of[peak] >= 0) & (gap[start] == gap[stop]) & (g.amplitude > 0)

    per_bin = {}
    for j, (i0, i1) in enumerate(blocks):
        ub = u[i0:i1]
        mean, sigma = float(ub.mean()), float(ub.std())
        if sigma == 0 or mean <= 0:
            continue
        mine = ok & (block_of[peak] == j)
        a, dur = g.amplitude[mine], g.duration[mine]
        key = int(np.floor(mean / bin_width))
        d = per_bin.setdefault(key, {"a": [], "a_norm": [], "a_rel": [], "dur": [],
                                     "sigma2": [], "time": 0.0, "blocks": 0})
        d["a"].append(a)
        d["a_norm"].append(a / sigma)
        d["a_rel"].append(a / mean)
        d["dur"].append(dur)
        d["sigma2"].append(sigma ** 2)
        d["time"] += (i1 - i0) * dt
        d["blocks"] += 1

    bins = []
    for key in sorted(per_bin):
        d = per_bin[key]
        a = np.concatenate(d["a"])
        if a.size < min_gusts:
            continue
        a_norm = np.concatenate(d["a_norm"])
        a_rel = np.concatenate(d["a_rel"])
        k, b = weibull_fit(a)
        k_rel, b_rel = weibull_fit(a_rel)
        bins.append(GustBin(
            mean_speed_low=key * bin_width, mean_speed_high=(key + 1) * bin_width,
            n_blocks=d["blocks"], n_gusts=int(a.size),
            weibull_shape=k, weibull_scale=b,
            weibull_shape_relative=k_rel, weibull_scale_relative=b_rel,
            sigma_u=float(np.sqrt(np.mean(d["sigma2"]))),
            halfnormal_scale=float(np.sqrt(np.mean(a_norm ** 2))),   # MLE of the scale
            ks_weibull=float(stats.kstest(a, stats.weibull_min(k, scale=b).cdf).statistic),
            ks_halfnormal=float(stats.kstest(a_norm, stats.halfnorm.cdf).statistic),
            mean_duration=float(np.mean(np.concatenate(d["dur"]))),
            gust_rate=float(a.size / d["time"])))
    if not bins:
        raise ValueError(f"no mean-wind bin of {bin_width} m/s holds {min_gusts} gusts: the "
                         "record is too short or too coarse for a site gust model")
    src = {"samples_used": int(t.size), "samples_dropped": dropped,
           "duration_s": float(t[-1] - t[0])}
    src.update(source or {})
    return SiteGustModel(tuple(bins), float(block_s), float(bin_width), src, dict(site or {}))


def file_sha256(path):
    """SHA-256 of a file, for the model's provenance."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def save_site_model(model, path):
    """Write the model as JSON atomically (temporary file in the same folder, then rename)."""
    path = Path(path)
    text = json.dumps(model.to_json(), indent=2, allow_nan=False)
    write_atomic(path, lambda f: f.write(text + "\n"), binary=False)


_BIN_FLOATS = ("mean_speed_low", "mean_speed_high", "weibull_shape", "weibull_scale",
               "weibull_shape_relative", "weibull_scale_relative", "sigma_u",
               "halfnormal_scale", "ks_weibull", "ks_halfnormal", "mean_duration", "gust_rate")
_POSITIVE = ("weibull_shape", "weibull_scale", "weibull_shape_relative",
             "weibull_scale_relative", "sigma_u", "halfnormal_scale", "mean_duration",
             "gust_rate")


def _number(where, name, value, positive=False):
    try:
        ok = not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(
            float(value))
    except OverflowError:   # an integer beyond the float range
        ok = False
    if not ok:
        raise ValueError(f"{where}: {name} must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise ValueError(f"{where}: {name} must be > 0, got {value!r}")
    return float(value)


def parse_site_model(doc, where="site gust model"):
    """Validate a decoded JSON document and return the :class:`SiteGustModel`."""
    if not isinstance(doc, dict):
        raise ValueError(f"{where}: top level must be a JSON object")
    if doc.get("format") != FORMAT:
        raise ValueError(f"{where}: format must be {FORMAT!r}, got {doc.get('format')!r}")
    if doc.get("version") != VERSION:
        raise ValueError(f"{where}: version {doc.get('version')!r} is not supported "
                         f"(this code reads version {VERSION})")
    block_s = _number(where, "block_s", doc.get("block_s"), positive=True)
    bin_width = _number(where, "bin_width", doc.get("bin_width"), positive=True)
    for name in ("source", "site"):
        if not isinstance(doc.get(name, {}), dict):
            raise ValueError(f"{where}: {name} must be an object")
    raw = doc.get("bins")
    if not isinstance(raw, list) or not raw:
        raise ValueError(f"{where}: bins must be a non-empty list")
    bins = []
    for i, b in enumerate(raw):
        here = f"{where}: bins[{i}]"
        if not isinstance(b, dict):
            raise ValueError(f"{here} must be an object")
        missing = set(GustBin.__dataclass_fields__) - set(b)
        extra = set(b) - set(GustBin.__dataclass_fields__)
        if missing or extra:
            raise ValueError(f"{here}: missing fields {sorted(missing)}, "
                             f"unknown fields {sorted(extra)}")
        values = {k: _number(here, k, b[k], positive=k in _POSITIVE) for k in _BIN_FLOATS}
        for k in ("n_blocks", "n_gusts"):
            if isinstance(b[k], bool) or not isinstance(b[k], int) or b[k] < 1:
                raise ValueError(f"{here}: {k} must be a positive integer, got {b[k]!r}")
            values[k] = b[k]
        if not 0 <= values["mean_speed_low"] < values["mean_speed_high"]:
            raise ValueError(f"{here}: needs 0 <= mean_speed_low < mean_speed_high, got "
                             f"{values['mean_speed_low']} and {values['mean_speed_high']}")
        if bins and values["mean_speed_low"] < bins[-1].mean_speed_high:
            raise ValueError(f"{here}: bins must be sorted and must not overlap")
        bins.append(GustBin(**values))
    return SiteGustModel(tuple(bins), block_s, bin_width, dict(doc.get("source", {})),
                         dict(doc.get("site", {})))


def load_site_model(path):
    """Read and validate a site gust model file (JSON; errors name the file and field)."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc})") from None
    return parse_site_model(doc, where=str(path))
