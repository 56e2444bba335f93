"""Site configuration: one road or rail crossing, its anemometers and its vehicle classes.

A site file (``config/sites/*.yaml``, read with ``yaml.safe_load``) says where the wind is
measured, which traffic crosses, and how the decision engine acts.  Every key is validated at
load time and an unknown key is an error (a typo must not silently fall back to a default);
errors name the key path, e.g. ``classes.truck.reference_speed_kmh``.  Units: SI, except the
keys that say otherwise (``bearing_deg``, ``*_kmh``).  Surface paths are relative to the site
file; a class without one uses ``../surfaces/<class>.npz`` beside the site folder.  A key
given twice in one mapping is refused too (YAML would silently keep the last).

Optional ``sections`` describe the crossing as consecutive sections (length, bearing, height
of the running surface above the terrain, roughness length, shelter over a fraction of the
length, the one or two anemometers that represent it; the anemometers then need their
``position`` along the crossing), with ``section_decision``, ``max_cover_distance`` and
``cover_factor``; see :mod:`cw_ros.warning.sections` and
``config/sites/demo_viaduct_sections.yaml``.  Without them ``Site.sections`` is ``()``.
"""

import math
import pathlib
import re
from dataclasses import dataclass

import yaml

from cw_ros.files import FileLimitError, load_yaml, read_text, short
from cw_ros.messages import LEVEL_NAMES
from cw_ros.warning.policies import POLICY_NAMES, VEHICLE_CLASSES

DEFAULT_ROAD_CONDITIONS = ("dry", "wet", "icy")
_TOPIC = re.compile(r"^/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$")
_ID = re.compile(r"^[A-Za-z0-9_.-]+$")


class SiteConfigError(ValueError):
    """A site file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class Anemometer:
    """One anemometer: id (``header.frame_id`` of its samples), topic, mounting, staleness.

    ``height`` and ``roughness_length`` (m) define its mean speed for the log law (eq. 2.4);
    ``stale_after`` (s) is how long it may stay silent (longer for 10-min stations).
    """

    id: str
    topic: str
    height: float
    roughness_length: float
    stale_after: float
    position: float = math.nan  # m along the crossing from the start of its first section


@dataclass(frozen=True)
class Section:
    """One section of a crossing (see ``cw_ros.warning.sections`` for the model).

    ``start``/``length`` (m) along the crossing; ``bearing`` (rad) of travel on it; ``height``
    (m) of its running surface above the terrain; ``roughness_length`` (m) of its own terrain,
    or None to keep each anemometer's; ``shelter_factor`` over ``shelter_fraction`` of its
    length (a wind fence over part of it), the rest open (factor 1); ``anemometers``: the one
    (nearest) or two (distance-weighted by position) ids that represent it.
    """

    id: str
    start: float
    length: float
    bearing: float
    height: float
    roughness_length: object
    shelter_factor: float
    shelter_fraction: float
    anemometers: tuple

    @property
    def end(self):
        """Position of the section's end, m."""
        return self.start + self.length


@dataclass(frozen=True)
class VehicleClassConfig:
    """A vehicle class on this site: its reference speed (m/s) and its surface file."""

    name: str
    reference_speed: float
    surface: pathlib.Path


@dataclass(frozen=True)
class Thresholds:
    """Probability thresholds of the risk policy (P_G per gust) and the slowest useful limit."""

    advisory: float
    restricted: float
    min_speed: float  # m/s


@dataclass(frozen=True)
class Site:
    """A validated site file (see the module docstring and ``config/sites/demo_viaduct.yaml``)."""

    path: pathlib.Path
    site_id: str
    description: str
    bearing: float            # rad, direction of travel of the first carriageway
    two_way: bool
    exposed_length: float     # m
    anemometers: tuple
    classes: tuple
    road_conditions: tuple
    road_condition: str
    shelter_factor: float
    stale_after: float
    hold_time: float          # s
    fail_safe_recovery: float  # s of valid, full statistics before a fail-safe raise is lifted
    fail_safe_level: int
    policy: str
    use_upper_bound: bool
    fallback_gust_rate: float  # 1/s
    thresholds: Thresholds
    # sections of the crossing (empty: the crossing is one point, the worst anemometer decides)
    sections: tuple = ()
    section_decision: str = "worst_section"   # or "journey" (eq. 5.20 over the sections)
    max_cover_distance: float = 1000.0        # m, see cw_ros.warning.sections
    cover_factor: float = 1.2                 # estimate, see cw_ros.warning.sections

    @property
    def anemometer_ids(self):
        """Ids of the anemometers, in file order."""
        return tuple(a.id for a in self.anemometers)

    @property
    def class_names(self):
        """Names of the vehicle classes, in file order."""
        return tuple(c.name for c in self.classes)


_TOP_KEYS = {
    "site_id": True, "description": False, "bearing_deg": True, "two_way": True,
    "exposed_length": True, "anemometers": True, "classes": True, "road_conditions": False,
    "road_condition": False, "shelter_factor": False, "stale_after": False, "hold_time": False,
    "fail_safe_recovery": False,
    "fail_safe_level": False, "policy": False, "use_upper_bound": False,
    "fallback_gust_rate": False, "thresholds": False,
    "sections": False, "section_decision": False, "max_cover_distance": False,
    "cover_factor": False,
}
_ANEMOMETER_KEYS = {"id": True, "topic": True, "height": True, "roughness_length": True,
                    "stale_after": False, "position": False}
_SECTION_KEYS = {"id": True, "length": True, "bearing_deg": False, "height": False,
                 "roughness_length": False, "shelter_factor": False, "shelter_fraction": False,
                 "anemometers": True}
SECTION_DECISIONS = ("worst_section", "journey")
_CLASS_KEYS = {"reference_speed_kmh": True, "surface": False}
_THRESHOLD_KEYS = {"advisory": False, "restricted": False, "min_speed_kmh": False}


class _Reader:
    def __init__(self, path):
        self.path = path

    def fail(self, key, problem):
        key = str(key) if len(str(key)) <= 120 else short(str(key), 120)
        raise SiteConfigError(f"{self.path}: {key}: {problem}")

    def mapping(self, value, key, spec):
        if not isinstance(value, dict):
            self.fail(key or "(top level)", f"must be a mapping, got {type(value).__name__}")
        for k in value:
            if k not in spec:
                self.fail(f"{key}.{k}" if key else str(k),
                          f"unknown key (known: {', '.join(sorted(spec))})")
        for k, required in spec.items():
            if required and k not in value:
                self.fail(f"{key}.{k}" if key else k, "missing required key")
        return value

    def number(self, value, key, lo=-math.inf, hi=math.inf, lo_open=False):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"must be a number, got {short(value)}")
        value = float(value)
        if not math.isfinite(value):
            self.fail(key, f"must be finite, got {short(value)}")
        if value < lo or value > hi or (lo_open and value == lo):
            low = f"({lo:g}" if lo_open else f"[{lo:g}"
            self.fail(key, f"must be in {low}, {hi:g}], got {short(value)}")
        return value

    def string(self, value, key, pattern=None):
        if not isinstance(value, str) or not value.strip():
            self.fail(key, f"must be a non-empty string, got {short(value)}")
        if pattern is not None and not pattern.match(value):
            self.fail(key, f"invalid value {short(value)}")
        return value

    def boolean(self, value, key):
        if not isinstance(value, bool):
            self.fail(key, f"must be true or false, got {short(value)}")
        return value

    def choice(self, value, key, choices):
        if value not in choices:
            self.fail(key, f"must be one of {', '.join(map(str, choices))}, got {short(value)}")
        return value


def site_from_dict(data, path="<site>"):
    """Validate a parsed site mapping; ``path`` locates relative surface paths and errors.

    Raises
    ------
    SiteConfigError
        Naming the file and the key.
    """
    path = pathlib.Path(path)
    r = _Reader(path)
    r.mapping(data, "", _TOP_KEYS)
    site_id = r.string(data["site_id"], "site_id", _ID)
    description = data.get("description", "")
    if not isinstance(description, str):
        r.fail("description", f"must be a string, got {short(description)}")
    bearing_deg = r.number(data["bearing_deg"], "bearing_deg", 0.0, 360.0)
    if bearing_deg == 360.0:
        r.fail("bearing_deg", "must be in [0, 360), got 360.0")
    two_way = r.boolean(data["two_way"], "two_way")
    exposed_length = r.number(data["exposed_length"], "exposed_length", 0.0, 1e5, lo_open=True)
    stale_after = r.number(data.get("stale_after", 10.0), "stale_after", 0.0, 86400.0,
                           lo_open=True)

    anemometers = data["anemometers"]
    if not isinstance(anemometers, list) or not anemometers:
        r.fail("anemometers", "must be a non-empty list")
    parsed = []
    for i, a in enumerate(anemometers):
        key = f"anemometers[{i}]"
        r.mapping(a, key, _ANEMOMETER_KEYS)
        aid = r.string(a["id"], f"{key}.id", _ID)
        topic = r.string(a["topic"], f"{key}.topic", _TOPIC)
        height = r.number(a["height"], f"{key}.height", 0.0, 300.0, lo_open=True)
        z0 = r.number(a["roughness_length"], f"{key}.roughness_length", 0.0, 2.5, lo_open=True)
        if height <= z0:
            r.fail(f"{key}.height", f"{height} m must exceed roughness_length {z0} m (eq. 2.4)")
        a_stale = r.number(a.get("stale_after", stale_after), f"{key}.stale_after", 0.0,
                           86400.0, lo_open=True)
        position = math.nan
        if "position" in a:
            position = r.number(a["position"], f"{key}.position", -1e5, 2e5)
        parsed.append(Anemometer(aid, topic, height, z0, a_stale, position))
    for attr in ("id", "topic"):
        seen = [getattr(a, attr) for a in parsed]
        for i, v in enumerate(seen):
            if v in seen[:i]:
                r.fail(f"anemometers[{i}].{attr}", f"duplicate {attr} {short(v)}")

    classes = data["classes"]
    if not isinstance(classes, dict) or not classes:
        r.fail("classes", "must be a non-empty mapping of class name -> settings")
    parsed_classes = []
    for name, c in classes.items():
        key = f"classes.{name}"
        r.choice(name, key, VEHICLE_CLASSES)
        r.mapping(c, key, _CLASS_KEYS)
        v_kmh = r.number(c["reference_speed_kmh"], f"{key}.reference_speed_kmh", 0.0, 400.0,
                         lo_open=True)
        surface = c.get("surface", f"../surfaces/{name}.npz")
        r.string(surface, f"{key}.surface")
        if "\x00" in surface:       # no file system takes it (pathlib raises ValueError)
            r.fail(f"{key}.surface", f"must be a file path, got {short(surface)} (a NUL "
                   "character)")
        parsed_classes.append(VehicleClassConfig(name, v_kmh / 3.6,
                                                 (path.parent / surface).resolve()))

    conditions = data.get("road_conditions", list(DEFAULT_ROAD_CONDITIONS))
    if not isinstance(conditions, list) or not conditions:
        r.fail("road_conditions", "must be a non-empty list of names")
    for i, c in enumerate(conditions):
        r.string(c, f"road_conditions[{i}]", _ID)
    if len(set(conditions)) != len(conditions):
        r.fail("road_conditions", f"duplicate names in {short(conditions)}")
    road_condition = r.choice(data.get("road_condition", conditions[0]), "road_condition",
                              conditions)

    th = data.get("thresholds", {})
    r.mapping(th, "thresholds", _THRESHOLD_KEYS)
    advisory = r.number(th.get("advisory", 5e-3), "thresholds.advisory", 0.0, 1.0, lo_open=True)
    restricted = r.number(th.get("restricted", 2e-2), "thresholds.restricted", 0.0, 1.0,
                          lo_open=True)
    if restricted < advisory:
        r.fail("thresholds.restricted", f"{restricted} must be >= thresholds.advisory "
                                        f"{advisory}")
    min_kmh = r.number(th.get("min_speed_kmh", 30.0), "thresholds.min_speed_kmh", 0.0, 400.0)

    shelter_factor = r.number(data.get("shelter_factor", 1.0), "shelter_factor", 0.0, 1.0,
                              lo_open=True)
    sections = _sections(r, data, parsed, bearing_deg, exposed_length, shelter_factor)
    for k in ("section_decision", "max_cover_distance", "cover_factor"):
        if k in data and not sections:
            r.fail(k, "only valid with sections")
    section_decision = r.choice(data.get("section_decision", "worst_section"),
                                "section_decision", SECTION_DECISIONS)
    max_cover = r.number(data.get("max_cover_distance", 1000.0), "max_cover_distance", 0.0,
                         1e5)
    cover_factor = r.number(data.get("cover_factor", 1.2), "cover_factor", 1.0, 10.0)

    fs_names = [n.lower() for n in LEVEL_NAMES]
    fail_safe = r.choice(data.get("fail_safe_level", "restricted"), "fail_safe_level",
                         fs_names[1:])
    return Site(
        path=path, site_id=site_id, description=description,
        bearing=math.radians(bearing_deg), two_way=two_way, exposed_length=exposed_length,
        anemometers=tuple(parsed), classes=tuple(parsed_classes),
        road_conditions=tuple(conditions), road_condition=road_condition,
        shelter_factor=shelter_factor,
        stale_after=stale_after,
        hold_time=r.number(data.get("hold_time", 1800.0), "hold_time", 0.0, 86400.0),
        fail_safe_recovery=r.number(data.get("fail_safe_recovery", 600.0),
                                    "fail_safe_recovery", 0.0, 86400.0),
        fail_safe_level=fs_names.index(fail_safe),
        policy=r.choice(data.get("policy", "risk"), "policy", POLICY_NAMES),
        use_upper_bound=r.boolean(data.get("use_upper_bound", True), "use_upper_bound"),
        fallback_gust_rate=r.number(data.get("fallback_gust_rate", 0.25), "fallback_gust_rate",
                                    0.0, 100.0, lo_open=True),
        thresholds=Thresholds(advisory, restricted, min_kmh / 3.6),
        sections=sections, section_decision=section_decision, max_cover_distance=max_cover,
        cover_factor=cover_factor,
    )


def _sections(r, data, anemometers, bearing_deg, exposed_length, shelter_factor):
    """Validate ``sections`` (consecutive, from position 0): a tuple of :class:`Section`."""
    if "sections" not in data:
        for i, a in enumerate(anemometers):
            if math.isfinite(a.position):
                r.fail(f"anemometers[{i}].position", "only valid with sections")
        return ()
    raw = data["sections"]
    if not isinstance(raw, list) or not raw:
        r.fail("sections", "must be a non-empty list")
    by_id = {a.id: a for a in anemometers}
    for i, a in enumerate(anemometers):
        if not math.isfinite(a.position):
            r.fail(f"anemometers[{i}].position", "missing required key (the site has sections)")
    out, start = [], 0.0
    for i, sec in enumerate(raw):
        key = f"sections[{i}]"
        r.mapping(sec, key, _SECTION_KEYS)
        sid = r.string(sec["id"], f"{key}.id", _ID)
        if sid in [s.id for s in out]:
            r.fail(f"{key}.id", f"duplicate id {short(sid)}")
        length = r.number(sec["length"], f"{key}.length", 0.0, 1e5, lo_open=True)
        b = r.number(sec.get("bearing_deg", bearing_deg), f"{key}.bearing_deg", 0.0, 360.0)
        if b == 360.0:
            r.fail(f"{key}.bearing_deg", "must be in [0, 360), got 360.0")
        height = r.number(sec.get("height", 0.0), f"{key}.height", 0.0, 300.0)
        z0 = None
        if "roughness_length" in sec:
            z0 = r.number(sec["roughness_length"], f"{key}.roughness_length", 0.0, 2.5,
                          lo_open=True)
        sf = r.number(sec.get("shelter_factor", shelter_factor), f"{key}.shelter_factor",
                      0.0, 1.0, lo_open=True)
        frac = r.number(sec.get("shelter_fraction", 1.0), f"{key}.shelter_fraction", 0.0, 1.0)
        ids = sec["anemometers"]
        if not isinstance(ids, list) or not 1 <= len(ids) <= 2:
            r.fail(f"{key}.anemometers", f"must be a list of one (nearest) or two "
                                         f"(distance-weighted) anemometer ids, got {short(ids)}")
        for j, aid in enumerate(ids):
            if aid not in by_id:
                r.fail(f"{key}.anemometers[{j}]", f"unknown anemometer {short(aid)} (known: "
                                                  f"{', '.join(by_id)})")
        if len(ids) == 2:
            if ids[0] == ids[1]:
                r.fail(f"{key}.anemometers", f"the same anemometer twice: {short(ids)}")
            if by_id[ids[0]].position == by_id[ids[1]].position:
                r.fail(f"{key}.anemometers", f"{ids[0]} and {ids[1]} are at the same position "
                                             f"{by_id[ids[0]].position:g} m: nothing to weight")
        for a in anemometers:   # any of them may cover the section when its own are lost
            if z0 is not None and a.height <= z0:
                r.fail(f"{key}.roughness_length", f"{z0} m must be below the height "
                                                  f"{a.height} m of {a.id} (eq. 2.4)")
        out.append(Section(sid, start, length, math.radians(b), height, z0, sf, frac,
                           tuple(ids)))
        start += length
    if abs(start - exposed_length) > 0.5:
        r.fail("sections", f"lengths add up to {start:g} m, not exposed_length "
                           f"{exposed_length:g} m")
    return tuple(out)


def load_site(path):
    """Read and validate a site file.

    Parameters
    ----------
    path : str or os.PathLike
        A YAML site file.

    Returns
    -------
    Site

    Raises
    ------
    SiteConfigError
        The file is not valid YAML or a key is missing, unknown or invalid (the message names
        the file and the key).
    OSError
        The file cannot be read.
    """
    path = pathlib.Path(path)
    try:
        text = read_text(path, what="site file")
        data = load_yaml(text)  # SafeLoader semantics, no aliases, no repeated keys
    except FileLimitError as exc:
        raise SiteConfigError(str(exc)) from None
    except UnicodeDecodeError as exc:
        raise SiteConfigError(f"{path}: not UTF-8 text: {exc}") from None
    except yaml.YAMLError as exc:
        raise SiteConfigError(f"{path}: not valid YAML: {exc}") from None
    return site_from_dict(data, path)


def load_site_surfaces(site, missing_ok=False):
    """Load the surface file of every class of ``site``: dict class name -> Surface.

    A file that exists but is bad raises ``cw_ros.surfaces.SurfaceError`` (naming the file).
    A missing file raises ``SiteConfigError`` unless ``missing_ok``, in which case the class is
    left out (the engine then treats it as fail-safe).  A surface of another class than the
    one it is listed under is an error.
    """
    from cw_ros.surfaces import load_surface

    surfaces = {}
    for c in site.classes:
        if not c.surface.exists():
            if missing_ok:
                continue
            raise SiteConfigError(f"{site.path}: classes.{c.name}.surface: no such file "
                                  f"{c.surface}")
        surface = load_surface(c.surface)
        if surface.vehicle_class != c.name:
            raise SiteConfigError(f"{site.path}: classes.{c.name}.surface: {c.surface} is a "
                                  f"surface of class {surface.vehicle_class!r}")
        surfaces[c.name] = surface
    return surfaces
