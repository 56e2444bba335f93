"""Tests of cw_ros.warning.site: the site file, its validation and the shipped examples."""

import copy
import math
import pathlib

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from cw_ros.messages import RESTRICTED
from cw_ros.warning.site import SiteConfigError, load_site, load_site_surfaces, site_from_dict

SITES = pathlib.Path(__file__).resolve().parents[1] / "config" / "sites"

BASE = {
    "site_id": "s1", "bearing_deg": 90.0, "two_way": True, "exposed_length": 400.0,
    "anemometers": [{"id": "m1", "topic": "/wind/m1", "height": 10.0,
                     "roughness_length": 0.03}],
    "classes": {"truck": {"reference_speed_kmh": 80.0}},
}


def with_(path, value):
    """A copy of BASE with the key at ``path`` (dotted, [i] for lists) set or deleted."""
    d = copy.deepcopy(BASE)
    node = d
    parts = path.replace("[", ".").replace("]", "").split(".")
    for p in parts[:-1]:
        node = node[int(p)] if p.isdigit() else node.setdefault(p, {})
    last = parts[-1]
    if value is DELETE:
        del node[int(last) if last.isdigit() else last]
    elif last.isdigit():
        node[int(last)] = value
    else:
        node[last] = value
    return d


DELETE = object()


def test_demo_viaduct_loads_with_all_six_road_classes_and_a_dry_road():
    site = load_site(SITES / "demo_viaduct.yaml")
    assert site.site_id == "demo_viaduct"
    assert set(site.class_names) == {"car", "van", "bus", "truck", "car_trailer",
                                     "car_light_trailer"}
    assert site.road_condition == "dry" and site.two_way
    assert 1 <= len(site.anemometers) <= 2
    assert site.bearing == pytest.approx(math.radians(62.0))
    for c in site.classes:  # surfaces relative to the site file, in config/surfaces/
        assert c.surface == (SITES.parent / "surfaces" / f"{c.name}.npz").resolve()
    assert site.thresholds.advisory == 5e-3 and site.thresholds.restricted == 2e-2
    assert site.anemometer_ids == ("pier4_mast", "abutment_west")
    assert site.anemometers[1].stale_after == 15.0 and site.anemometers[0].stale_after == 10.0


def test_every_shipped_site_file_is_valid():
    files = sorted(SITES.glob("*.yaml"))
    assert files
    for f in files:
        load_site(f)


def test_defaults_and_units():
    site = site_from_dict(BASE, "/x/sites/s1.yaml")
    assert site.classes[0].reference_speed == pytest.approx(80 / 3.6)
    assert site.classes[0].surface == pathlib.Path("/x/surfaces/truck.npz")
    assert site.hold_time == 1800.0 and site.fail_safe_level == RESTRICTED
    assert site.policy == "risk" and site.use_upper_bound and site.shelter_factor == 1.0
    assert site.road_conditions == ("dry", "wet", "icy") and site.road_condition == "dry"
    assert site.thresholds.min_speed == pytest.approx(30 / 3.6)


@pytest.mark.parametrize("path, value, key", [
    ("bearing_degs", 3.0, "bearing_degs"),                       # typo at the top level
    ("classes.truck.reference_speed", 80.0, "classes.truck.reference_speed"),
    ("anemometers[0].hieght", 10.0, "anemometers[0].hieght"),
    ("thresholds.advisary", 1e-3, "thresholds.advisary"),
])
def test_unknown_keys_are_rejected(path, value, key):
    with pytest.raises(SiteConfigError, match=f"{key.replace('[', '.').replace(']', '')}"
                       .replace(".", r"[.\[\]]+") + ".*unknown key"):
        site_from_dict(with_(path, value))


@pytest.mark.parametrize("path, value, key", [
    ("classes.truck.reference_speed_kmh", -5.0, "classes.truck.reference_speed_kmh"),
    ("classes.truck.reference_speed_kmh", "fast", "classes.truck.reference_speed_kmh"),
    ("classes.truck.reference_speed_kmh", DELETE, "classes.truck.reference_speed_kmh"),
    ("classes.lorry", {"reference_speed_kmh": 80.0}, "classes.lorry"),
    ("bearing_deg", 360.0, "bearing_deg"),
    ("bearing_deg", float("nan"), "bearing_deg"),
    ("two_way", "yes", "two_way"),
    ("exposed_length", 0.0, "exposed_length"),
    ("site_id", "", "site_id"),
    ("site_id", DELETE, "site_id"),
    ("anemometers", [], "anemometers"),
    ("anemometers[0].height", 0.01, "anemometers[0].height"),   # below z0: eq. 2.4 undefined
    ("anemometers[0].roughness_length", -1.0, "anemometers[0].roughness_length"),
    ("anemometers[0].topic", "not a topic", "anemometers[0].topic"),
    ("road_condition", "slushy", "road_condition"),
    ("shelter_factor", 1.2, "shelter_factor"),
    ("shelter_factor", 0.0, "shelter_factor"),
    ("hold_time", -1.0, "hold_time"),
    ("fail_safe_level", "none", "fail_safe_level"),             # fail-safe must act
    ("policy", "bakre", "policy"),
    ("use_upper_bound", 1, "use_upper_bound"),
    ("thresholds.restricted", 1e-3, "thresholds.restricted"),   # below advisory
    ("thresholds.advisory", 0.0, "thresholds.advisory"),
    ("stale_after", 0, "stale_after"),
])
def test_invalid_values_raise_naming_the_key(path, value, key):
    with pytest.raises(SiteConfigError) as err:
        site_from_dict(with_(path, value), "/etc/site.yaml")
    assert f"/etc/site.yaml: {key}" in str(err.value)


def test_duplicate_anemometer_ids_are_rejected():
    d = copy.deepcopy(BASE)
    d["anemometers"].append(dict(d["anemometers"][0], topic="/wind/other"))
    with pytest.raises(SiteConfigError, match=r"anemometers\[1\]\.id: duplicate"):
        site_from_dict(d)


def test_bad_yaml_and_a_missing_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("site_id: [unclosed\n")
    with pytest.raises(SiteConfigError, match="bad.yaml: not valid YAML"):
        load_site(bad)
    with pytest.raises(OSError):
        load_site(tmp_path / "absent.yaml")
    top = tmp_path / "list.yaml"
    top.write_text("- 1\n- 2\n")
    with pytest.raises(SiteConfigError, match="must be a mapping"):
        load_site(top)


def test_missing_surface_file_is_an_error_unless_allowed(tmp_path):
    path = tmp_path / "sites" / "s1.yaml"
    path.parent.mkdir()
    path.write_text(yaml.safe_dump(BASE))
    site = load_site(path)
    with pytest.raises(SiteConfigError, match=r"classes\.truck\.surface: no such file"):
        load_site_surfaces(site)
    assert load_site_surfaces(site, missing_ok=True) == {}


def test_demo_viaduct_surfaces_load_when_shipped():
    site = load_site(SITES / "demo_viaduct.yaml")
    if not all(c.surface.exists() for c in site.classes):
        pytest.skip("shipped surfaces not built yet (config/surfaces/*.npz)")
    surfaces = load_site_surfaces(site)
    assert set(surfaces) == set(site.class_names)


_scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                     st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
                     st.lists(st.integers(), max_size=2), st.dictionaries(st.text(max_size=3),
                                                                         st.integers(),
                                                                         max_size=2))


@settings(max_examples=200, deadline=None)
@given(key=st.sampled_from(["site_id", "bearing_deg", "two_way", "exposed_length",
                            "anemometers", "classes", "road_condition", "shelter_factor",
                            "hold_time", "fail_safe_level", "policy", "thresholds",
                            "stale_after", "anemometers[0].height", "anemometers[0].topic",
                            "classes.truck.reference_speed_kmh", "classes.truck.surface"]),
       value=_scalars)
def test_any_junk_value_is_accepted_or_refused_with_a_site_error(key, value):
    try:
        site_from_dict(with_(key, value))
    except SiteConfigError:
        pass


def test_a_surface_path_with_a_nul_character_is_refused_naming_the_key():
    # found by the test above (Hypothesis drew '\x00'): pathlib raised a bare ValueError
    with pytest.raises(SiteConfigError, match=r"classes\.truck\.surface: must be a file path"):
        site_from_dict(with_("classes.truck.surface", "trucks\x00.npz"))


def test_a_key_given_twice_is_refused(tmp_path):
    path = tmp_path / "dup.yaml"
    path.write_text(yaml.safe_dump(BASE) + "hold_time: 600\nhold_time: 60\n")
    with pytest.raises(SiteConfigError, match="duplicate key 'hold_time'"):
        load_site(path)


def alias_bomb(levels=9):
    """A nested alias ("billion laughs") value: 9 levels of 9 expand to 9**9 strings."""
    lines = ['  - &l0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for i in range(1, levels):
        refs = ",".join([f"*l{i - 1}"] * 9)
        lines.append(f"  - &l{i} [{refs}]")
    return "\n".join(lines) + "\n"


def test_a_yaml_alias_bomb_is_refused_at_once_naming_the_alias(tmp_path):
    """Issue 15 item 3: a 6.5 kB file of nested aliases took 48 s and 3.5 GB, then MemoryError
    (the error message embedded the expanded value).  Aliases are refused while parsing, so
    nothing is ever expanded."""
    data = yaml.safe_load((SITES / "demo_viaduct.yaml").read_text())
    del data["description"]
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(yaml.safe_dump(data) + "description:\n" + alias_bomb())
    assert len(bomb.read_bytes()) < 8000
    with pytest.raises(SiteConfigError, match=r"not valid YAML.*alias \*l0 refused"):
        load_site(bomb)


def test_an_oversized_site_file_is_refused_before_it_is_read(tmp_path):
    big = tmp_path / "big.yaml"
    big.write_text("site_id: x\n" + "# padding\n" * 200_000)
    with pytest.raises(SiteConfigError, match=r"site file of \d+ bytes is larger than the limit"):
        load_site(big)


def test_a_huge_value_is_cut_in_the_error_message(tmp_path):
    data = yaml.safe_load((SITES / "demo_viaduct.yaml").read_text())
    data["description"] = ["x" * 1000] * 500       # 500 kB, not a string
    with pytest.raises(SiteConfigError) as err:
        site_from_dict(data, "/tmp/huge.yaml")
    assert "description" in str(err.value) and len(str(err.value)) < 300
