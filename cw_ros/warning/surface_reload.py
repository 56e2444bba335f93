"""Swap a regenerated surface into a running decision engine, or keep the old one and say why.

``surface_generator`` announces every surface it writes (class, path, sha256, model);
``wind_warning`` hands each announcement to :meth:`SurfaceReloader.apply`, which

1. checks the class is one of the site's classes;
2. checks the file's sha256 against the announced one (a file replaced again since the
   announcement, or while it is read, is refused: the later announcement follows), and loads
   it with the same validation as at start-up (``cw_ros.surfaces.load_surface``: format, axes
   strictly increasing, probabilities in [0, 1], bound above estimate; monotonicity in u0
   enforced as there);
3. checks the surface is of the announced class, and covers every road condition of the site
   that the current surface covers (a reload must never make a working class fail-safe);
4. swaps it into the engine (``DecisionEngine.surfaces``; the engine's per-snapshot cache keys
   on the surface object, so the next evaluation uses the new one) and has the monitor
   re-evaluate at once with the snapshots it holds, so the warning published at the next
   heartbeat at the latest already rests on the new surface.

A refused announcement changes nothing; its reason is kept (``last_refusal``) and counted
(``refused``).  An announcement of the file already in use (same sha256) is ignored.  No ROS
here: the node wires it (``cw_ros.nodes.wind_warning``).
"""

import dataclasses
import hashlib
import os

from cw_ros.surfaces import SurfaceError, load_surface


def file_sha256(path):
    """Hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@dataclasses.dataclass(frozen=True)
class Reload:
    """The outcome of one announcement."""

    vehicle_class: str
    accepted: bool
    message: str           # what was done, or why not (for the log)
    decision: object = None   # the monitor's decision after the swap (None: not re-evaluated)
    changed: bool = False     # whether that decision differs from the one before
    refused: bool = False     # False with accepted False: the file already in use (ignored)


class SurfaceReloader:
    """Validates announced surfaces and swaps them into ``monitor``'s engine (module notes).

    Parameters
    ----------
    site : cw_ros.warning.site.Site
    monitor : cw_ros.warning.monitor.WarningMonitor
    """

    def __init__(self, site, monitor):
        self.site = site
        self.monitor = monitor
        self.classes = {c.name: c for c in site.classes}
        self.accepted = 0
        self.refused = 0
        self.last_refusal = ""
        #: class -> (sha256, model) of the surface in use ("" for a class without one)
        self.current = {}
        for c in site.classes:
            surface = monitor.engine.surfaces.get(c.name)
            if surface is None:
                self.current[c.name] = ("", "")
                continue
            try:
                sha = file_sha256(c.surface)
            except OSError:
                sha = "unknown"
            self.current[c.name] = (sha, str(surface.metadata.get("model", "")))

    def apply(self, vehicle_class, path, sha256=""):
        """Handle one announcement; return a :class:`Reload` (never raises on bad input)."""
        name = str(vehicle_class)
        if name not in self.classes:
            return self._refuse(name, f"class {name!r} is not one of the site's classes "
                                      f"({', '.join(self.classes)})")
        path = os.fspath(path)
        try:
            with open(path, "rb") as fh:
                data = fh.read()
        except OSError as exc:
            return self._refuse(name, f"{path}: cannot read: {exc.strerror or exc}")
        sha = hashlib.sha256(data).hexdigest()
        if sha256 and sha != sha256:
            return self._refuse(name, f"{path}: sha256 {sha[:12]} is not the announced "
                                      f"{str(sha256)[:12]} (file replaced since)")
        old_sha, old_model = self.current[name]
        if sha == old_sha:
            return Reload(name, False, f"class {name}: {path} already in use (sha256 "
                                       f"{sha[:12]})")
        try:
            surface = load_surface(path)
            replaced = file_sha256(path) != sha
        except (SurfaceError, OSError) as exc:
            return self._refuse(name, str(exc))
        if replaced:   # the sha256 must be of what was loaded
            return self._refuse(name, f"{path}: replaced while being loaded")
        if surface.vehicle_class != name:
            return self._refuse(name, f"{path}: a surface of class {surface.vehicle_class!r}, "
                                      f"announced for {name!r}")
        old = self.monitor.engine.surfaces.get(name)
        lost = [c for c in self.site.road_conditions
                if old is not None and c in old.conditions and c not in surface.conditions]
        if lost:
            return self._refuse(name, f"{path}: lacks road condition(s) {', '.join(lost)} of "
                                      f"the site that the current surface covers")
        self.monitor.engine.surfaces[name] = surface
        self.monitor.missing_surfaces.pop(name, None)
        model = str(surface.metadata.get("model", ""))
        self.current[name] = (sha, model)
        self.accepted += 1
        decision, changed = self.monitor.reevaluate()
        return Reload(name, True, f"class {name}: surface reloaded from {path}: sha256 "
                                  f"{old_sha[:12] or 'none'} -> {sha[:12]}, model "
                                  f"{old_model or 'none'} -> {model}", decision, changed)

    def _refuse(self, name, reason):
        self.refused += 1
        self.last_refusal = f"class {name}: new surface refused, old one kept: {reason}"
        return Reload(name, False, self.last_refusal, refused=True)

