"""What a grid point's reliability estimate evaluated, kept for the build log.

:class:`SampleRecorder` wraps a limit state (``GustLimitState``) and keeps the first
``MAX_ROWS`` physical points it is called on with their ``g`` values, in call order.  It only
observes: every attribute is the wrapped limit state's and every value returned is the wrapped
call's, so an estimate made through it is the estimate made without it (tested by building the
same surface both ways in ``test_surface_generator``).  The rows are what the MCAP build log
(``cw_ros.batch.build_log``) records as the point's samples and where it looks for the first
failing samples and the design point.
"""

import numpy as np

#: rows kept per grid point: the first evaluations (line sampling: the first lines' secant
#: steps).  A cap, because the default settings evaluate up to several thousand rows a point
#: and the progress files carry the rows (JSON).
MAX_ROWS = 200


class SampleRecorder:
    """A limit state that records the first ``max_rows`` ``(x, g)`` of its calls."""

    def __init__(self, limit_state, max_rows=MAX_ROWS):
        self._inner = limit_state
        self._max_rows = int(max_rows)
        self._x, self._g = [], []

    def __getattr__(self, name):
        return getattr(self._inner, name)

    def __call__(self, x):
        """The wrapped limit state's ``g(x)``; the first rows are kept."""
        g = self._inner(x)
        room = self._max_rows - len(self._g)
        if room > 0:
            rows = np.asarray(x, dtype=float).reshape(-1, self._inner.variables.dim)[:room]
            self._x.extend(rows.tolist())
            self._g.extend(np.asarray(g, dtype=float)[:room].tolist())
        return g

    def record(self):
        """JSON-ready ``{"x": [[...], ...], "g": [...]}`` (finite values only; NaN -> None)."""
        def clean(v):
            return v if np.isfinite(v) else None
        return {"x": [[clean(v) for v in row] for row in self._x],
                "g": [clean(v) for v in self._g]}
