"""Tests of cw_ros.vehicles.catalogue against the dissertation's tables and bad files."""

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from cw_ros.vehicles.catalogue import (CLASS_NAMES, VehicleConfigError, default_vehicle_directory,
                                       load_catalogue, load_vehicle)

# Values typed from X. Zhang, dissertation KIT 2015: table 4.1 (truck), A.1 (bus), A.2 (van),
# A.3 (car), A.4 (car with trailer), A.5 (car with light trailer).
TABLES = {
    "truck": dict(mass=7500, sprung_mass=6000, cg_to_front_axle=1.8, cg_to_rear_axle=3.2,
                  length=7, height=4, roll_inertia=1352, pitch_inertia=5483,
                  yaw_inertia=50000, spring_stiffness_front=400000, damping_rear=20000,
                  cornering_stiffness_front=65682, cornering_stiffness_rear=131365),
    "bus": dict(mass=12000, sprung_mass=11000, cg_to_front_axle=6.0, cg_to_rear_axle=3.0,
                length=12, height=3, yaw_inertia=60000),
    "van": dict(mass=1900, sprung_mass=1800, cg_to_front_axle=1.5, cg_to_rear_axle=3.0,
                length=7, height=3, yaw_inertia=20000),
    "car": dict(mass=1500, sprung_mass=1300, cg_to_front_axle=1.07, cg_to_rear_axle=1.47,
                length=5, height=1.5, roll_inertia=498.9, pitch_inertia=500, yaw_inertia=2700,
                spring_stiffness_front=66185.8, damping_front=3511.6),
    "car_trailer": dict(mass=1500, yaw_inertia=6784, trailer_mass=1500,
                        trailer_sprung_mass=1300, trailer_cg_to_front_axle=1.25,
                        trailer_cg_to_rear_axle=1.55, trailer_length=5, trailer_height=2,
                        trailer_yaw_inertia=3441),
    "car_light_trailer": dict(mass=1500, trailer_mass=150, trailer_sprung_mass=130,
                              trailer_cg_to_front_axle=0.4, trailer_length=1.45,
                              trailer_height=1.2, trailer_roll_inertia=49.89,
                              trailer_yaw_inertia=582.36),
}


def test_all_seven_classes_are_shipped(catalogue):
    assert tuple(catalogue) == CLASS_NAMES


@pytest.mark.parametrize("name", sorted(TABLES))
def test_values_equal_the_dissertation_tables(catalogue, name):
    params = catalogue[name].parameters
    for key, value in TABLES[name].items():
        assert params[key] == pytest.approx(value, rel=1e-12), key
        assert "source" in catalogue[name].provenance[key], key


def test_rail_vehicle_has_the_dissertations_gauge_and_unloading_limit(catalogue):
    train = catalogue["train"]
    assert train.kind == "rail"
    assert train.exposed_track_width == pytest.approx(1.5)   # 2 l_t = 1500 mm, section 4.2
    assert train.wheel_unloading_limit == pytest.approx(0.9)  # eq. 5.1, 10 % margin
    assert set(train.estimates()) >= {"mass"}


def test_every_value_has_a_source_or_a_reasoned_estimate(catalogue):
    for vehicle in catalogue.values():
        assert set(vehicle.provenance) == set(vehicle.parameters)
        for key, prov in vehicle.provenance.items():
            assert prov.get("source", "").strip() or prov.get("reason", "").strip(), key


def test_trailer_classes_expose_the_trailer(catalogue):
    assert catalogue["car_light_trailer"].exposed_mass == 150
    assert catalogue["car_trailer"].exposed_mass == 1500
    assert catalogue["truck"].exposed_mass == 7500
    assert catalogue["truck"].wheel_unloading_limit == 1.0    # eq. 5.3: wheel load reaches 0


def _write(tmp_path, doc, name="truck"):
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc) if not isinstance(doc, str) else doc)
    return path


def _truck_doc():
    return yaml.safe_load((default_vehicle_directory() / "truck.yaml").read_text())


@pytest.mark.parametrize("edit, match", [
    (lambda d: d["parameters"].pop("track_width"), r"parameters\.track_width: required"),
    (lambda d: d["parameters"]["mass"].update(unit="t"), r"parameters\.mass\.unit"),
    (lambda d: d["parameters"]["mass"].update(value=-1.0), r"parameters\.mass\.value"),
    (lambda d: d["parameters"]["mass"].update(value="heavy"), r"parameters\.mass\.value"),
    (lambda d: d["parameters"]["mass"].update(value=True), r"parameters\.mass\.value"),
    (lambda d: d["parameters"]["mass"].pop("source"), r"parameters\.mass: needs a source"),
    (lambda d: d["parameters"]["track_width"].pop("reason"), r"track_width\.reason"),
    (lambda d: d["parameters"].update(wingspan={"value": 1, "unit": "m", "source": "x"}),
     r"parameters\.wingspan: unknown parameter"),
    (lambda d: d.update(colour="red"), r"colour: unknown key"),
    (lambda d: d.update(kind="boat"), r"kind: 'boat'"),
    (lambda d: d.update(vehicle_class="bus"), r"does not match the file name"),
    (lambda d: d.update(exposed_unit="trailer"), r"parameters\.trailer_mass: required"),
])
def test_bad_files_are_refused_naming_file_and_key(tmp_path, edit, match):
    doc = _truck_doc()
    edit(doc)
    path = _write(tmp_path, doc)
    with pytest.raises(VehicleConfigError, match=match) as info:
        load_vehicle(path)
    assert str(path) in str(info.value)


def test_unreadable_and_non_yaml_files_are_refused(tmp_path):
    with pytest.raises(VehicleConfigError, match="cannot read"):
        load_vehicle(tmp_path / "car.yaml")
    with pytest.raises(VehicleConfigError, match="not valid YAML"):
        load_vehicle(_write(tmp_path, "mass: [1, 2"))
    with pytest.raises(VehicleConfigError, match="must be a mapping"):
        load_vehicle(_write(tmp_path, "- 1\n- 2\n"))


def test_unknown_class_in_a_catalogue_request_is_refused():
    with pytest.raises(ValueError, match="unknown vehicle class 'tram'"):
        load_catalogue(default_vehicle_directory(), ["tram"])


@settings(max_examples=60, deadline=None)
@given(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(),
                 st.just(10 ** 400), st.text(),
                 st.booleans(), st.none()))
def test_any_mass_either_loads_as_given_or_is_refused_naming_it(tmp_path_factory, value):
    doc = _truck_doc()
    doc["parameters"]["mass"]["value"] = value
    path = _write(tmp_path_factory.mktemp("v"), doc)
    ok = (not isinstance(value, bool) and isinstance(value, (int, float))
          and value > 0 and abs(value) < 1e300    # 10**400 overflows a float: refused
          and value > doc["parameters"]["sprung_mass"]["value"])   # the sprung part is less
    if ok:
        assert load_vehicle(path).parameters["mass"] == float(value)
    else:
        with pytest.raises(VehicleConfigError, match=r"parameters\.mass\.value"):
            load_vehicle(path)


def test_single_body_road_classes_have_every_dynamic_parameter(catalogue):
    for name in ("car", "van", "bus", "truck"):
        assert catalogue[name].missing_dynamic_parameters() == ()


def test_roll_inertia_of_truck_and_bus_is_checked_against_a_box_estimate(catalogue):
    # tables 4.1, A.1, A.2 print 1352 kg m^2 for truck, bus and van alike.  A uniform box
    # m (w^2 + h^2) / 12 reproduces the car's table value (A.3) within 2 % and the van's within
    # 20 %, but gives 6 and 9 times the printed value for the truck and the bus: the dynamic
    # model uses the box estimate there, marked as an estimate; the printed value stays.
    def box(m, w, h):
        return m * (w * w + h * h) / 12.0
    assert box(1300, 1.8, 1.2) == pytest.approx(catalogue["car"].parameters["roll_inertia"],
                                                rel=0.02)
    assert box(1800, 2.0, 2.6) == pytest.approx(catalogue["van"].parameters["roll_inertia"],
                                                rel=0.2)
    for name, w, h in (("truck", 2.5, 3.2), ("bus", 2.55, 2.7)):
        v = catalogue[name]
        assert v.parameters["roll_inertia"] == 1352.0
        assert v.parameters["sprung_roll_inertia"] == pytest.approx(
            box(v.parameters["sprung_mass"], w, h), rel=1e-3)
        assert "sprung_roll_inertia" in v.estimates()


def test_bad_dynamic_parameter_is_refused_naming_it(tmp_path):
    src = (default_vehicle_directory() / "truck.yaml").read_text()
    bad = src.replace("cg_height:\n    value: 1.2\n    unit: m",
                      "cg_height:\n    value: -1.2\n    unit: m")
    assert bad != src
    path = tmp_path / "truck.yaml"
    path.write_text(bad)
    with pytest.raises(VehicleConfigError, match="parameters.cg_height.value"):
        load_vehicle(path)
    path.write_text(src.replace("unit: s/m", "unit: m/s"))
    with pytest.raises(VehicleConfigError, match="dugoff_adhesion_reduction.unit"):
        load_vehicle(path)


def test_centre_of_gravity_above_the_roof_is_refused(tmp_path):
    src = (default_vehicle_directory() / "car.yaml").read_text()
    path = tmp_path / "car.yaml"
    path.write_text(src.replace("cg_height:\n    value: 0.55", "cg_height:\n    value: 1.6"))
    with pytest.raises(VehicleConfigError, match="cg_height.value.*below parameters.height"):
        load_vehicle(path)


def test_a_vehicle_file_with_yaml_aliases_is_refused(tmp_path):
    """Issue 15 item 3, for the vehicle files too: aliases are refused, not expanded."""
    from test_site import alias_bomb
    good = (default_vehicle_directory() / "car.yaml").read_text()
    bad = tmp_path / "car.yaml"
    bad.write_text(good.replace("description:", "bomb:\n" + alias_bomb() + "description:", 1))
    with pytest.raises(VehicleConfigError, match="alias"):
        load_vehicle(bad)
