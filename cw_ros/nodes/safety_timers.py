"""Timers that a flood of messages cannot hold back: the heartbeat reaches the signs.

rclpy's ``EventsExecutor`` (``rclpy.experimental``, C++), which the live chain spins on in real
time (:func:`cw_ros.nodes.common.make_executor`), serves one first-in-first-out queue of
events without a bound (rclcpp issues #2771 and #3213 describe the same design).  A timer's
event waits behind every message event queued before it.  When samples arrive faster than the
chain takes them (a sensor babbling tens of thousands of samples per second, a replay at a
rate the chain cannot follow), the queue only grows, and ``wind_warning``'s 1-Hz heartbeat
waited for the whole flood and then for the queue to drain: 1 warning in 30 s reached a subscriber,
where 30 were due (session 29, reproduced in session 30).  A stale warning topic is what a sign
controller must treat as a failed chain, but the warning's own fail-safe (statistics gone
silent) runs in that heartbeat too, so the chain could not say it had failed.

A :class:`SafetyTimer` is an rclpy timer plus a check the spin loop makes between events
(:func:`cw_ros.nodes.common.spin_until_stopped` calls :func:`catch_up` after every
``spin_once``): a run more than :data:`LATE_FRACTION` of a period overdue is made there and
then.  Under a flood the heartbeat thus comes every 1.1 periods instead of never.  The timer's
own event, when it finally comes out of the queue, is skipped if a run was made less than half
a period before (no burst of stale heartbeats after a flood).

Assumptions and validity: only processes whose nodes all run on real time are checked (the
overdue test is on the monotonic clock; under ``use_sim_time`` a timer's period is simulated
time and replays keep the single-threaded executor, which serves ready timers first).  An
executor that keeps up never meets the check: its timer runs within the queue's latency, far
below a tenth of a period.  A callback that itself takes longer than a period is not sped up.
"""

import time

#: A run is overdue this fraction of a period after the previous one's period has passed.
LATE_FRACTION = 0.1


class SafetyTimer:
    """``node.create_timer(period, callback)`` that :func:`catch_up` keeps on time.

    Registers itself in ``node.safety_timers``.  ``caught_up`` counts the runs made by the spin
    loop instead of the executor (the nodes report it in their diagnostics).
    """

    def __init__(self, node, period, callback):
        self.node, self.period, self.callback = node, float(period), callback
        self.caught_up = 0
        self._overdue_after = (1.0 + LATE_FRACTION) * self.period
        self._last_wall = time.monotonic()
        self._last_clock = _clock(node)
        self.timer = node.create_timer(self.period, self._on_timer)
        if not hasattr(node, "safety_timers"):
            node.safety_timers = []
        node.safety_timers.append(self)

    def _on_timer(self):
        # the node's clock, not the wall's: under sim time (a replay at rate 400) the runs are
        # 1/400 of a period apart on the wall and none may be skipped
        if _clock(self.node) - self._last_clock < 0.5 * self.period:
            return      # made by catch_up moments ago, or a held-back event of the same period
        self._run()

    def run_if_overdue(self, wall):
        """Run the callback if its run is overdue at monotonic time ``wall``; False if gone."""
        if wall - self._last_wall < self._overdue_after:
            return True
        if not any(t is self.timer for t in self.node.timers):
            return False     # destroyed (lifecycle deactivate or cleanup): never run again
        self.caught_up += 1
        self._run()
        return True

    def _run(self):
        self._last_wall = time.monotonic()
        self._last_clock = _clock(self.node)
        self.callback()


def catch_up(nodes, wall=None):
    """Make every overdue run of the nodes' safety timers; forget the destroyed ones.

    ``wall``: the monotonic time to judge at (default now).
    """
    wall = time.monotonic() if wall is None else wall
    for node in nodes:
        timers = getattr(node, "safety_timers", ())
        alive = [t.run_if_overdue(wall) for t in timers]
        if not all(alive):
            timers[:] = [t for t, keep in zip(timers, alive) if keep]


def _clock(node):
    return node.get_clock().now().nanoseconds * 1e-9
