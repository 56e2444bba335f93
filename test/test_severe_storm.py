"""The severe storm, ``data/severe_storm`` (what ``make demo`` replays): the bag is what the
command in the engineer's guide makes, and over the demo viaduct every road class rises in it,
in an order that keeps the dissertation's statements (section 7.3) where the shipped surfaces
keep them.

The storm's parameters (955 hPa, 50 km, a track heading 152 degrees, across the deck's axis,
so that the strongest wind is near the deck's perpendicular) were chosen so that all six
classes rise; they were chosen by running ``crosswind bags analyze`` on candidates, so the
*set* of classes that rises is not a finding.  What is asserted about the order is only what
the text states and the surfaces' own order at 10 m (``test_engine.py``) keeps.
"""

import pathlib
import re
import shlex

import pytest

from cw_ros.bags.reader import read_messages
from cw_ros.batch.analyze import analyze
from cw_ros.commands import main as crosswind
from cw_ros.warning.policies import ADVISORY, NONE, RESTRICTED

ROOT = pathlib.Path(__file__).resolve().parents[1]
BAG = ROOT / "data" / "severe_storm"
SITE = ROOT / "config" / "sites" / "demo_viaduct.yaml"
GUIDE = ROOT / "docs" / "engineer.md"


def _documented_command():
    text = GUIDE.read_text()
    section = text[text.index("### The severe storm"):]
    block = re.search(r"```\n(crosswind bags synth-storm data/severe_storm.*?)```", section,
                      re.S).group(1)
    return shlex.split(block.replace("\\\n", " "))


def _messages(path):
    return [(m.topic, m.log_time, bytes(m.message))
            for m in read_messages(path, deserialize=False)]


def test_the_severe_storm_is_what_its_documented_command_makes(tmp_path):
    argv = _documented_command()
    assert argv[:3] == ["crosswind", "bags", "synth-storm"]
    out = tmp_path / "severe_storm"
    assert crosswind(["bags", "synth-storm", str(out)] + argv[4:]) == 0
    assert _messages(out) == _messages(BAG)


@pytest.fixture(scope="module")
def first_rises():
    """Class -> the time (s) it first reaches ADVISORY and RESTRICTED once the start-up
    fail-safe is over, from the batch analysis (live equals batch: test_live_equals_batch)."""
    result = analyze(BAG, SITE)
    assert not result.error and result.rejected == 0
    policy = result.policies[0]
    lifted, rises = {}, {}
    for c in result.changes[policy]:
        if c.fail_safe:
            continue
        if c.vehicle_class not in lifted:        # the fail-safe's end
            lifted[c.vehicle_class] = c.time
            assert c.level_to == NONE, c         # every class starts the storm at NONE
            continue
        for level in (ADVISORY, RESTRICTED):
            if c.level_from < level <= c.level_to:
                rises.setdefault(c.vehicle_class, {})[level] = c.time
    return result, rises


def test_every_road_class_of_the_demo_viaduct_rises_to_a_restriction(first_rises):
    result, rises = first_rises
    assert set(rises) == set(result.classes)
    for vehicle_class, times in rises.items():
        assert set(times) == {ADVISORY, RESTRICTED}, vehicle_class
        assert times[ADVISORY] <= times[RESTRICTED]


def test_first_reached_gives_the_times_read_from_the_changes(first_rises):
    """``AnalysisResult.first_reached`` (what the fidelity report's storm item uses) against
    the times read here from the level changes."""
    result, rises = first_rises
    for level in (ADVISORY, RESTRICTED):
        assert result.first_reached(level) == {c: t[level] for c, t in rises.items()}


def test_the_classes_rise_in_an_order_that_keeps_the_texts_statements(first_rises):
    """Section 7.3, line 2656 (dry, figure 7.9): the truck and the car with a light trailer
    are the most easily influenced; the van more than the bus and the car with a large
    trailer.  Not asserted, as in ``test_engine.py``: the van before the truck and the light
    trailer (the shipped surfaces put it first, against the text: docs/fidelity.md) and the
    car last (line 2773; here the car drives 100 km/h, the trailers 80)."""
    _, rises = first_rises
    first = {c: times[ADVISORY] for c, times in rises.items()}
    order = sorted(first, key=first.get)
    for sensitive in ("truck", "car_light_trailer", "van"):
        for other in ("bus", "car_trailer", "car"):
            assert first[sensitive] < first[other], (sensitive, other, order)
