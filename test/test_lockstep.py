"""The per-anemometer lockstep rule of ``replay`` (``cw_ros.bags.lockstep``), without ROS: the
clock waits for every anemometer the chain reports on, not for the fastest one; a silent
anemometer, one the chain does not report on, and the repeated stamps of a loop never stall it.
The same rule across processes: ``test_replay_lockstep.py``."""

import math

import pytest

from cw_ros.bags.lockstep import Lockstep

T0 = 1_700_000_000.0


def fed(lockstep, t, names=("a", "b")):
    for name in names:
        lockstep.on_sample(name, t)


def test_one_lagging_anemometer_holds_the_clock_although_another_is_up_to_date():
    # the CI failure: the single newest stamp over all statistics let the clock run on here
    ls = Lockstep(lag=2.0)
    fed(ls, T0 + 10)
    ls.on_statistics("a", T0 + 10)
    ls.on_statistics("b", T0 + 5)
    assert ls.behind(T0 + 10) == ["b"]
    ls.on_statistics("b", T0 + 7.5)
    assert ls.behind(T0 + 10) == ["b"]
    ls.on_statistics("b", T0 + 8)          # exactly clock - lag
    assert ls.behind(T0 + 10) == []


def test_before_any_anemometer_is_known_any_statistics_within_lag_count():
    ls = Lockstep(lag=2.0)
    assert ls.behind(T0) == ["*"]           # nothing from the chain yet: wait (start-up)
    fed(ls, T0)
    assert ls.behind(T0) == ["*"]
    ls.on_statistics("other", T0 - 1)      # reported on, but never fed: not known
    assert ls.known() == [] and ls.behind(T0) == []
    assert ls.behind(T0 + 1.5) == ["*"]


def test_a_silent_anemometer_is_waited_for_up_to_its_last_sample_only():
    ls = Lockstep(lag=2.0)
    fed(ls, T0 + 20, ("a",))
    fed(ls, T0 + 100, ("b",))               # "a" fell silent at 20 s, "b" goes on
    ls.on_statistics("a", T0 + 18)          # last boundary before a's silence
    ls.on_statistics("b", T0 + 99)
    assert ls.target("a", T0 + 100) == T0 + 18
    assert ls.behind(T0 + 100) == []        # no wait for statistics a cannot have
    ls.on_statistics("a", T0 + 17.9)        # older: ignored
    assert ls.processed["a"] == T0 + 18


def test_a_loop_replays_older_stamps_and_does_not_raise_the_target():
    ls = Lockstep(lag=2.0)
    fed(ls, T0 + 60)
    ls.on_statistics("a", T0 + 60)
    ls.on_statistics("b", T0 + 60)
    fed(ls, T0 + 1)                         # the second pass: the recorded stamps again
    assert ls.fed == {"a": T0 + 60, "b": T0 + 60}
    # the clock runs on with the loop offset; wind_stats rejects the repeated samples
    assert ls.behind(T0 + 61 + 30) == []


def test_anemometers_the_chain_does_not_report_on_are_not_waited_for():
    ls = Lockstep(lag=2.0)
    fed(ls, T0 + 50, ("a", "not_in_site"))
    ls.on_statistics("a", T0 + 49)
    assert ls.known() == ["a"] and ls.behind(T0 + 50) == []


def test_a_second_anemometer_reported_later_is_waited_for_from_then_on():
    ls = Lockstep(lag=2.0)
    fed(ls, T0 + 3)
    ls.on_statistics("a", T0 + 3)
    assert ls.behind(T0 + 3) == []
    ls.on_statistics("b", T0 + 0.5)         # its first statistics
    assert ls.behind(T0 + 3) == ["b"]


def test_an_anemometer_that_did_not_move_during_a_timed_out_wait_is_excused_until_it_catches_up():
    ls = Lockstep(lag=2.0)
    fed(ls, T0 + 30)
    ls.on_statistics("a", T0 + 30)
    ls.on_statistics("b", T0 + 10)          # b's samples are rejected by the chain
    late = ls.behind(T0 + 30)
    before = dict(ls.processed)
    ls.on_statistics("a", T0 + 30.5)        # a moved during the wait, b did not
    assert ls.timed_out(late, before) == ["b"] and ls.timeouts == 1
    assert ls.behind(T0 + 30) == [] and ls.excused == {"b"}
    ls.on_statistics("b", T0 + 45)          # b reported again (STALE at the clock)
    fed(ls, T0 + 46)
    ls.on_statistics("a", T0 + 46)
    assert ls.behind(T0 + 46) == [] and ls.excused == set()   # caught up: waited for again
    fed(ls, T0 + 50)
    ls.on_statistics("a", T0 + 50)
    assert ls.behind(T0 + 50) == ["b"]


def test_a_slow_anemometer_that_moves_is_not_excused():
    ls = Lockstep(lag=2.0)
    fed(ls, T0 + 30)
    ls.on_statistics("a", T0 + 30)
    ls.on_statistics("b", T0 + 20)
    before = dict(ls.processed)
    ls.on_statistics("b", T0 + 21)
    assert ls.timed_out(ls.behind(T0 + 30), before) == []
    assert ls.behind(T0 + 30) == ["b"]


@pytest.mark.parametrize("lag", [-1.0, math.nan, math.inf, "2"])
def test_a_bad_lag_is_refused_by_name(lag):
    with pytest.raises(ValueError, match="lockstep lag"):
        Lockstep(lag)


def test_non_finite_stamps_are_ignored():
    ls = Lockstep(lag=2.0)
    ls.on_sample("a", math.nan)
    ls.on_statistics("a", math.inf)
    assert ls.fed == {} and ls.processed == {}
