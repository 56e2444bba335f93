"""Replay in lockstep with the chain, per anemometer (no ROS): may the clock advance now.

``replay --lockstep TOPIC`` publishes a bag's samples and ``/clock`` while it listens to the
chain's ``WindStatistics`` on TOPIC.  Before each message it asks :class:`Lockstep` whether the
chain has kept up.  One newest stamp over all statistics was not enough: it let the clock
advance as soon as ANY anemometer's statistics reached it, while another anemometer's could
still lag, and ``wind_warning`` then saw that one STALE (a false fail-safe in a replay on a
busy machine).  The rule here, per anemometer ``a`` (its ``header.frame_id``):

    statistics(a) >= min(clock, fed(a)) - lag

for every anemometer that is *known*: the player has published samples of it (``fed(a)``,
the newest ``header.stamp`` among them) AND the chain has reported on it (statistics seen on
TOPIC).  Why each part:

- ``min(clock, fed(a))``: the chain cannot report on samples it was never given.  An anemometer
  that falls silent in the bag is waited for up to its last sample only; ``wind_stats`` then
  turns it STALE at its own pace (after its ``stale_after`` of node clock), which needs the
  clock to advance -- waiting for it to reach the clock would stall until the timeout at every
  message.  The newest stamp is a running maximum, so ``--loop`` (the recorded stamps again,
  which ``wind_stats`` rejects as not newer) does not wait for statistics that cannot come.
- *reported on*: a topic of the bag the chain does not subscribe to, or samples whose
  ``frame_id`` names no anemometer of the site, would otherwise be waited for at every message.
  ``wind_stats`` reports every anemometer of its site within its first publication period of
  samples or clock (STALE while it has no samples), so they are known from the first seconds.
- Until any anemometer is known, the rule is the old one (the newest statistics of any
  anemometer within ``lag`` of the clock), so the start of a replay still waits for the chain.

``lag`` is the bag time the clock may lead the statistics: at least the statistics period
(one stamp per period; default 1 s, lag 2 s) and below every ``stale_after`` of the site.

An anemometer whose statistics did not move at all during a wait that timed out (e.g. its
samples are rejected: stamps in the future of the clock) is *excused*: not waited for again
until its statistics reach its target once more.  A chain that is merely slow moves and is
never excused; the timeout stays the guard against a dead chain, per message.
"""

import math


class Lockstep:
    """The per-anemometer lockstep rule of ``replay`` (see the module docstring).

    Parameters
    ----------
    lag : float
        Bag seconds the clock may lead each known anemometer's statistics (>= 0).

    Times are seconds (the same time base as the statistics' stamps).
    """

    def __init__(self, lag):
        if not (isinstance(lag, (int, float)) and math.isfinite(lag) and lag >= 0):
            raise ValueError(f"lockstep lag: must be a finite number >= 0 s, got {lag!r}")
        self.lag = float(lag)
        self.fed = {}          # frame_id -> newest header stamp of the samples published, s
        self.processed = {}    # frame_id -> newest stamp of the chain's statistics, s
        self.excused = set()   # frame_ids not waited for (see module docstring)
        self.timeouts = 0      # waits that ended by the timeout

    def on_sample(self, frame_id, stamp):
        """A sample of ``frame_id`` stamped ``stamp`` was published to the chain."""
        if math.isfinite(stamp) and stamp > self.fed.get(frame_id, -math.inf):
            self.fed[frame_id] = stamp

    def on_statistics(self, frame_id, stamp):
        """The chain reported statistics of ``frame_id`` stamped ``stamp``."""
        if math.isfinite(stamp) and stamp > self.processed.get(frame_id, -math.inf):
            self.processed[frame_id] = stamp

    def known(self):
        """The anemometers the rule waits for: fed and reported on (sorted)."""
        return sorted(set(self.fed) & set(self.processed))

    def target(self, frame_id, clock):
        """The stamp the statistics of ``frame_id`` must reach before ``clock`` advances."""
        return min(clock, self.fed.get(frame_id, clock)) - self.lag

    def behind(self, clock):
        """Anemometers the clock must wait for now (empty: it may advance).

        ``["*"]`` before any anemometer is known while no statistics are within ``lag``.
        An excused anemometer whose statistics reached its target is waited for again.
        """
        known = self.known()
        if not known:
            newest = max(self.processed.values(), default=-math.inf)
            return [] if newest >= clock - self.lag else ["*"]
        late = []
        for a in known:
            if self.processed[a] >= self.target(a, clock):
                self.excused.discard(a)
            elif a not in self.excused:
                late.append(a)
        return late

    def timed_out(self, late, before):
        """A wait for ``late`` ended by the timeout; ``before``: ``processed`` at its start.

        Excuses the anemometers whose statistics did not move during the wait; returns them.
        """
        self.timeouts += 1
        still = [a for a in late if a != "*" and self.processed.get(a) == before.get(a)]
        self.excused.update(still)
        return still
