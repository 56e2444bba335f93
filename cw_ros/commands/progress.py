"""The progress bar of ``crosswind surfaces build``.

tqdm on stderr (pinned in requirements.txt), or a plain one-line counter where tqdm cannot be
imported.
"""

import math
import sys


class ProgressBar:
    """Show ``cw_ros.batch.generate.Progress`` reports, one bar per class."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self._bar = None
        self._class = None
        try:
            import tqdm
            self._tqdm = tqdm.tqdm
        except ImportError:   # pragma: no cover - tqdm is pinned
            self._tqdm = None

    def update(self, p):
        """Take one report."""
        if p.vehicle_class != self._class:
            self.close()
            self._class = p.vehicle_class
            label = f"{p.vehicle_class} ({p.classes_done + 1}/{p.classes_total})"
            if self._tqdm is not None:
                self._bar = self._tqdm(total=p.points_total, desc=label, unit="point",
                                       file=self.stream, leave=True, dynamic_ncols=True)
        where = "" if math.isnan(p.u0) and math.isnan(p.v0) else (
            f"u0 {p.u0:g} m/s, v0 {p.v0 * 3.6:.0f} km/h, "
            f"alpha_w {math.degrees(p.wind_angle):.0f} deg, {p.condition}")
        if self._bar is not None:
            self._bar.n = p.points_done
            self._bar.set_postfix_str(where, refresh=False)
            self._bar.refresh()
        else:
            eta = "?" if math.isnan(p.eta) else f"{p.eta:.0f} s"
            self.stream.write(f"\r{p.vehicle_class}: {p.points_done}/{p.points_total} points, "
                              f"ETA {eta}  {where}   ")
            self.stream.flush()

    def close(self):
        """End the current class's bar."""
        if self._bar is not None:
            self._bar.close()
        elif self._class is not None:
            self.stream.write("\n")
        self._bar, self._class = None, None
