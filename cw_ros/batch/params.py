"""The live configuration for a batch run: settings from a ROS 2 parameter file or the CLI.

``crosswind bags analyze --params config/bringup.yaml`` reads the same parameter file that
``bringup`` runs with (``wind_stats`` and ``wind_warning`` under ``ros__parameters``), so a batch
analysis uses exactly the live configuration; single flags (``--window 300``) override it.
Only the parameters that change decisions are read; the others (topics, diagnostics, audit log)
are accepted and ignored.  An unknown parameter of either node is an error naming it, so a typo
is not silently dropped.
"""

import dataclasses
import math
import pathlib

import yaml

from cw_ros.files import load_yaml, read_text, short
from cw_ros.warning.chain import StatisticsSettings

#: wind_stats parameters -> StatisticsSettings fields (the same names)
STATISTICS_PARAMETERS = tuple(f.name for f in dataclasses.fields(StatisticsSettings))
# autostart, exit_on_error: how a lifecycle node starts (cw_ros.nodes.lifecycle), not a decision
_STATS_IGNORED = ("site_file", "statistics_topic", "diagnostics_period", "use_sim_time",
                  "autostart", "exit_on_error")
_WARNING_USED = ("site_file", "policy", "surfaces_dir", "heartbeat_period")
_WARNING_IGNORED = ("statistics_topic", "warning_topic", "road_condition_topic",
                    "audit_log_dir", "audit_log_max_bytes", "use_sim_time", "autostart",
                    "exit_on_error")


@dataclasses.dataclass(frozen=True)
class BatchConfig:
    """What a batch run takes from the live configuration (None: not given)."""

    statistics: StatisticsSettings = StatisticsSettings()
    site_file: pathlib.Path = None
    policy: str = None
    surfaces_dir: pathlib.Path = None
    heartbeat_period: float = 1.0


def read_params(path):
    """Read a ``bringup`` parameter file into a :class:`BatchConfig`.

    Relative ``site_file`` and ``surfaces_dir`` are taken as given (from the working
    directory, like the nodes), and else beside the parameter file's folder's parent (the
    repository root for ``config/bringup.yaml``).

    Raises
    ------
    ValueError
        The file is not valid YAML, lacks the node sections or has an unknown or invalid
        parameter (the message names the file and the parameter).
    """
    path = pathlib.Path(path)
    try:
        doc = load_yaml(read_text(path, what="parameter file"))
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not valid YAML: {exc}") from None
    if not isinstance(doc, dict):
        raise ValueError(f"{path}: expected the sections wind_stats and wind_warning")

    def section(node):
        params = (doc.get(node) or {}).get("ros__parameters", {}) if isinstance(
            doc.get(node), dict) else {}
        if not isinstance(params, dict):
            raise ValueError(f"{path}: {node}.ros__parameters must be a mapping")
        return params

    stats, warning = section("wind_stats"), section("wind_warning")
    values = {}
    for name, value in stats.items():
        if name in STATISTICS_PARAMETERS:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not math.isfinite(value):
                raise ValueError(f"{path}: wind_stats.{name}: must be a number, got "
                                 f"{short(value)}")
            values[name] = float(value)
        elif name not in _STATS_IGNORED:
            raise ValueError(f"{path}: wind_stats.{name}: unknown parameter")
    for name in warning:
        if name not in _WARNING_USED + _WARNING_IGNORED:
            raise ValueError(f"{path}: wind_warning.{name}: unknown parameter")
    site = warning.get("site_file") or stats.get("site_file") or None
    if stats.get("site_file") and warning.get("site_file") and \
            stats["site_file"] != warning["site_file"]:
        raise ValueError(f"{path}: wind_stats.site_file and wind_warning.site_file differ")
    heartbeat = warning.get("heartbeat_period", 1.0)
    if isinstance(heartbeat, bool) or not isinstance(heartbeat, (int, float)) or \
            not heartbeat > 0:
        raise ValueError(f"{path}: wind_warning.heartbeat_period: must be a number > 0, got "
                         f"{short(heartbeat)}")
    return BatchConfig(
        statistics=StatisticsSettings(**values),
        site_file=_resolve(site, path), policy=warning.get("policy") or None,
        surfaces_dir=_resolve(warning.get("surfaces_dir") or None, path),
        heartbeat_period=float(heartbeat))


def _resolve(value, params_path):
    if value is None:
        return None
    given = pathlib.Path(str(value))
    if given.is_absolute() or given.exists():
        return given
    beside = params_path.resolve().parent.parent / given
    return beside if beside.exists() else given
