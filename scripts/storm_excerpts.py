"""The rule that cuts a record's strongest storms, shared by the extraction scripts.

A peak is a 10-min mean with no higher one within ``separation``; the ``count`` strongest are
kept, and each is written as the rows within ``half_window`` of it to
``OUT/storm_YYYY-MM-DD.csv`` (the date of the peak), atomically.  Used by
``scripts/extract_haute_borne.py`` and ``scripts/extract_brightwind_mast.py``.
"""

import csv


def strongest_peaks(speeds, count, separation):
    """The ``count`` strongest ``(stamp, speed)`` of ``{stamp: speed}``, ``separation`` apart."""
    peaks = []
    for stamp, speed in sorted(speeds.items(), key=lambda item: -item[1]):
        if all(abs(stamp - p) >= separation for p, _ in peaks):
            peaks.append((stamp, speed))
        if len(peaks) == count:
            break
    return peaks


def write_excerpts(out, rows, peaks, stamp_of, half_window, columns, row_of):
    """Write each peak's excerpt of ``rows``; print each file written.

    ``stamp_of(row)``: the row's stamp; ``columns``: the header; ``row_of(row)``: the values
    written.
    """
    out.mkdir(parents=True, exist_ok=True)
    for peak, speed in sorted(peaks):
        keep = [r for r in rows if abs(stamp_of(r) - peak) <= half_window]
        path = out / f"storm_{peak.date().isoformat()}.csv"
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "w", newline="") as f:
            writer = csv.writer(f, lineterminator="\n")
            writer.writerow(columns)
            for r in keep:
                writer.writerow(row_of(r))
        tmp.replace(path)
        print(f"{path}: {len(keep)} rows, peak {peak.isoformat()} {speed:.2f} m/s")
