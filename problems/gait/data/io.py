"""Readers and writers of gait-lab files into pandas DataFrames in SI units.

Every reader returns a DataFrame with a first column ``time`` (s) and validates its input: a missing
header, a wrong column count, non-numeric values, non-monotonic time, unknown units and NaN gaps
longer than ``max_gap`` seconds raise :class:`problems.errors.DataError` naming the file, column and
time; shorter gaps are interpolated and reported (header ``"gaps"`` and a ``GapWarning``).

Formats: OpenSim ``.sto``/``.mot`` (angles converted to radians when the header says degrees),
``.trc`` markers (converted to metres), plain CSV, and C3D via ezc3d (markers and force plates).
The gait-cycle table lives in :mod:`problems.gait.data.gait_table` and is re-exported here.
"""
import re
import struct
from dataclasses import dataclass, field
from io import StringIO
from pathlib import Path

import numpy as np
import pandas as pd

from collocation.files import write_atomic
from problems.errors import DataError
from problems.gait.data.validation import DEFAULT_MAX_GAP_S, check_time, fill_gaps, read_text

LENGTH_TO_METRES = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}
MOMENT_TO_NM = {"nmm": 1e-3, "n.mm": 1e-3, "nm": 1.0, "n.m": 1.0}
_NOT_ROTATIONAL = re.compile(r"(^time$|_t[xyz]$|_v[xyz]$|_p[xyz]$|force|torque|moment|"
                             r"activation|excitation|length|tendon|_com_|^ground_)", re.IGNORECASE)


def coordinate_name(label: str) -> str | None:
    """The coordinate of a column label: a plain name, or a state path
    ``/jointset/<joint>/<coordinate>/value`` (speeds and other states: None)."""
    parts = label.strip("/").split("/")
    if len(parts) == 1:
        return label
    return parts[-2] if parts[-1] == "value" and parts[0] == "jointset" else None


def is_rotational(column):
    """True if an OpenSim column holds an angle or angular speed (converted with inDegrees).

    Translations (``*_tx``), forces, points, torques, muscle quantities and ``time`` are not;
    for state paths ``/jointset/hip_r/hip_flexion_r/value`` the coordinate name decides.
    """
    name = column.strip("/")
    parts = name.split("/")
    if len(parts) >= 2 and parts[-1] in ("value", "speed", "acceleration"):
        name = parts[-2]
        if parts[0] != "jointset":
            return False
    return not _NOT_ROTATIONAL.search(name)


def _read_lines(path, expected="a text file"):
    return read_text(path, expected).splitlines()


def _tab_fields(line, n_columns):
    """Tab-separated fields, a blank one (a missing marker in a .trc file) as 'nan'; trailing
    blank fields beyond the labels are dropped."""
    fields = [v.strip() or "nan" for v in line.rstrip("\r\n").split("\t")]
    while len(fields) > n_columns and fields[-1] == "nan":
        fields.pop()
    return fields


def _numeric_rows(lines, first_line, n_columns, labels, source, blank_is_missing=False):
    """Parse whitespace-separated numeric rows; raise on a wrong count or a non-number.
    blank_is_missing: rows are tab-separated and an empty field is a missing sample (NaN)."""
    rows = []
    for offset, line in enumerate(lines):
        if not line.strip():
            continue
        fields = _tab_fields(line, n_columns) if blank_is_missing and "\t" in line else line.split()
        if len(fields) != n_columns:
            raise DataError(f"{source}: line {first_line + offset} has {len(fields)} values, "
                            f"expected {n_columns} (one per column label)")
        try:
            rows.append([float(v) for v in fields])
        except ValueError:
            for label, v in zip(labels, fields):
                try:
                    float(v)
                except ValueError:
                    raise DataError(f"{source}: line {first_line + offset}, column '{label}': "
                                    f"'{v}' is not a number") from None
    return np.array(rows, dtype=float).reshape(-1, n_columns)


def _unique_labels(labels, source):
    """Repeated labels (older OpenSim files repeat ground_force_* per plate) get suffixes _1, _2, ..."""
    seen, unique, renamed = {}, [], {}
    for label in labels:
        count = seen.get(label, 0)
        seen[label] = count + 1
        new = label if count == 0 else f"{label}_{count}"
        if count:
            renamed[new] = label
        unique.append(new)
    if len(set(unique)) != len(unique):
        raise DataError(f"{source}: duplicated column labels "
                        f"{sorted(set(label for label in unique if unique.count(label) > 1))}")
    return unique, renamed


def _parse_header(header_lines):
    """OpenSim (key=value) and SIMM (key value) header lines -> dict of strings."""
    header = {}
    for line in header_lines:
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        if "=" in text:
            key, value = text.split("=", 1)
        else:
            parts = text.split(None, 1)
            key, value = parts[0], parts[1] if len(parts) > 1 else ""
        header.setdefault(key.strip(), value.strip())
    return header


def _header_int(header, keys, source):
    for key in keys:
        if key in header:
            try:
                return int(header[key].split()[0])
            except (ValueError, IndexError):
                raise DataError(f"{source}: header '{key}={header[key]}' is not an integer") from None
    return None


def _file_in_degrees(header, header_lines, in_degrees, source):
    """Angle units from the argument, else the header's inDegrees, else the SIMM convention."""
    if in_degrees is not None:
        return bool(in_degrees)
    if "inDegrees" in header:
        value = header["inDegrees"].strip().lower()
        if value not in ("yes", "no"):
            raise DataError(f"{source}: unknown units 'inDegrees={header['inDegrees']}', "
                            "expected inDegrees=yes or inDegrees=no")
        return value == "yes"
    if any("SIMM" in line for line in header_lines):
        return True  # SIMM motion files store angles in degrees (SIMM/OpenSim legacy .mot format)
    return None


def read_sto(path, max_gap=DEFAULT_MAX_GAP_S, in_degrees=None):
    """Read an OpenSim .sto/.mot file -> (DataFrame in SI, header dict).

    Rotational columns (see :func:`is_rotational`) are converted to radians when the file is in
    degrees. `in_degrees` overrides the header; a file with angle columns and no unit
    information raises DataError. The header dict holds the raw header entries plus
    ``in_degrees`` (units of the file), ``rotational`` (converted columns), ``gaps`` and
    ``renamed`` (repeated labels, suffixed ``_1``, ``_2``: new name -> label in the file).
    """
    source = str(path)
    lines = _read_lines(path, "an OpenSim .sto/.mot file")
    ends = [i for i, line in enumerate(lines) if line.strip().lower() == "endheader"]
    if not ends:
        raise DataError(f"{source}: missing header: no 'endheader' line (OpenSim .sto/.mot format)")
    end = ends[0]
    header = _parse_header(lines[:end])
    label_index = next((i for i in range(end + 1, len(lines)) if lines[i].strip()), None)
    if label_index is None:
        raise DataError(f"{source}: no column labels after 'endheader'")
    label_line = lines[label_index]
    labels = [s.strip() for s in (label_line.split("\t") if "\t" in label_line else label_line.split())]
    labels = [s for s in labels if s]
    if not labels or labels[0].lower() != "time":
        raise DataError(f"{source}: first column label is '{labels[0] if labels else ''}', expected 'time'")
    labels, renamed = _unique_labels(labels, source)
    declared = _header_int(header, ("nColumns", "datacolumns"), source)
    # OpenSim 4 writes an OpenSimVersion line and reads the columns from the label line; its
    # nColumns can be stale (Moco's 3-D coordinates.sto declares 40 for 32 columns). The label
    # line and every row must still agree (_numeric_rows).
    if declared is not None and declared != len(labels) and "OpenSimVersion" not in header:
        raise DataError(f"{source}: header declares {declared} columns but the label line has "
                        f"{len(labels)}")
    values = _numeric_rows(lines[label_index + 1:], label_index + 2, len(labels), labels, source)
    declared_rows = _header_int(header, ("nRows", "datarows"), source)
    if declared_rows is not None and declared_rows != len(values):
        raise DataError(f"{source}: header declares {declared_rows} rows but the file has {len(values)}")
    df = pd.DataFrame(values, columns=["time"] + labels[1:])
    check_time(df["time"], source)
    df, gaps = fill_gaps(df, source, max_gap)
    rotational = [c for c in df.columns if is_rotational(c)]
    degrees = _file_in_degrees(header, lines[:end], in_degrees, source)
    if degrees is None and rotational:
        raise DataError(f"{source}: unknown units: the header has no 'inDegrees' line and columns "
                        f"such as '{rotational[0]}' look like angles; pass in_degrees=True or False")
    if degrees:
        df[rotational] = np.deg2rad(df[rotational])
    header.update(in_degrees=bool(degrees), rotational=rotational if degrees else [], gaps=gaps,
                  renamed=renamed)
    return df, header


def write_sto(path, df, in_degrees=False, name=None):
    """Write a DataFrame with a ``time`` column (SI units) as an OpenSim .sto/.mot file.

    With ``in_degrees=True`` rotational columns (see :func:`is_rotational`) are written in
    degrees and the header says ``inDegrees=yes``. The file is written atomically.
    """
    if "time" not in df.columns:
        raise DataError(f"write_sto({path}): the DataFrame needs a 'time' column")
    data = df[["time"] + [c for c in df.columns if c != "time"]].astype(float).copy()
    check_time(data["time"], f"write_sto({path})")
    if in_degrees:
        rotational = [c for c in data.columns if is_rotational(c)]
        data[rotational] = np.rad2deg(data[rotational])
    lines = [name or Path(path).stem, "version=1", f"nRows={len(data)}", f"nColumns={data.shape[1]}",
             f"inDegrees={'yes' if in_degrees else 'no'}", "endheader", "\t".join(data.columns)]
    lines += ["\t".join(f"{v:.10g}" for v in row) for row in data.to_numpy()]
    write_atomic(path, "\n".join(lines) + "\n")


def read_trc(path, max_gap=DEFAULT_MAX_GAP_S):
    """Read a .trc marker file -> (DataFrame with ``time`` and ``<marker>_x/_y/_z`` in m, header).

    The header dict has the TRC keys (DataRate, Units, ...) plus ``markers`` and ``gaps``.
    Blank fields (how a marker missing from a frame is written) are missing samples, filled or
    refused by the ``max_gap`` rule like NaN.
    """
    source = str(path)
    lines = _read_lines(path, "a .trc marker file")
    if len(lines) < 5 or not lines[0].startswith("PathFileType"):
        raise DataError(f"{source}: missing header: a .trc file starts with 'PathFileType' and has "
                        "5 header lines (keys, values, marker names, X/Y/Z labels)")
    keys, values = lines[1].split("\t"), lines[2].split("\t")
    keys = [k.strip() for k in keys if k.strip()]
    values = [v.strip() for v in values if v.strip()]
    if len(keys) != len(values):
        raise DataError(f"{source}: header line 2 has {len(keys)} keys but line 3 has {len(values)} values")
    header = dict(zip(keys, values))
    for key in ("DataRate", "NumFrames", "NumMarkers", "Units"):
        if key not in header:
            raise DataError(f"{source}: missing header entry '{key}'")
    units = header["Units"].lower()
    if units not in LENGTH_TO_METRES:
        raise DataError(f"{source}: unknown units 'Units={header['Units']}', expected one of "
                        f"{sorted(LENGTH_TO_METRES)}")
    names = lines[3].split("\t")
    if len(names) < 2 or names[0].strip() != "Frame#" or names[1].strip().lower() != "time":
        raise DataError(f"{source}: line 4 must start with 'Frame#' and 'Time'")
    markers = [n.strip() for n in names[2:] if n.strip()]
    n_markers = _header_int(header, ("NumMarkers",), source)
    if n_markers != len(markers):
        raise DataError(f"{source}: header NumMarkers={n_markers} but line 4 names {len(markers)} markers")
    labels = ["frame", "time"] + [f"{m}_{axis}" for m in markers for axis in "xyz"]
    rows = _numeric_rows(lines[5:], 6, len(labels), labels, source, blank_is_missing=True)
    n_frames = _header_int(header, ("NumFrames",), source)
    if n_frames != len(rows):
        raise DataError(f"{source}: header NumFrames={n_frames} but the file has {len(rows)} rows")
    df = pd.DataFrame(rows[:, 1:], columns=labels[1:])
    df.iloc[:, 1:] *= LENGTH_TO_METRES[units]
    check_time(df["time"], source)
    df, gaps = fill_gaps(df, source, max_gap)
    header.update(markers=markers, gaps=gaps)
    return df, header


def write_trc(path, df, data_rate=None):
    """Write markers (``time`` and ``<marker>_x/_y/_z`` in m) as a .trc file in metres, atomically."""
    markers = [c[:-2] for c in df.columns if c.endswith("_x")]
    if "time" not in df.columns or not markers:
        raise DataError(f"write_trc({path}): expected columns 'time' and '<marker>_x/_y/_z'")
    time = df["time"].to_numpy(dtype=float)
    check_time(time, f"write_trc({path})")
    rate = data_rate or (len(time) - 1) / (time[-1] - time[0])
    lines = [f"PathFileType\t4\t(X/Y/Z)\t{Path(path).name}",
             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
             f"{rate:g}\t{rate:g}\t{len(df)}\t{len(markers)}\tm\t{rate:g}\t1\t{len(df)}",
             "Frame#\tTime\t" + "\t".join(f"{m}\t\t" for m in markers),
             "\t\t" + "\t".join(f"X{i}\tY{i}\tZ{i}" for i in range(1, len(markers) + 1)), ""]
    columns = [f"{m}_{axis}" for m in markers for axis in "xyz"]
    for frame, (t, row) in enumerate(zip(time, df[columns].to_numpy(dtype=float)), start=1):
        lines.append(f"{frame}\t{t:.10g}\t" + "\t".join(f"{v:.10g}" for v in row))
    write_atomic(path, "\n".join(lines) + "\n")


def read_csv(path, max_gap=DEFAULT_MAX_GAP_S, time_column="time"):
    """Read a numeric CSV with a time column (``#`` lines are comments) -> DataFrame."""
    source = str(path)
    text = read_text(path, "a CSV table")
    try:
        df = pd.read_csv(StringIO(text), comment="#")
    except (pd.errors.ParserError, pd.errors.EmptyDataError) as error:
        raise DataError(f"{source}: not a valid CSV table ({error})") from None
    if time_column not in df.columns:
        raise DataError(f"{source}: missing column '{time_column}' (columns: {list(df.columns)})")
    for column in df.columns:
        converted = pd.to_numeric(df[column], errors="coerce")
        bad = converted.isna() & df[column].notna()
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise DataError(f"{source}: column '{column}', data row {row + 1}: "
                            f"'{df[column].iloc[row]}' is not a number")
        df[column] = converted.astype(float)
    df = df.rename(columns={time_column: "time"})
    check_time(df["time"], source)
    df, _ = fill_gaps(df, source, max_gap)
    return df


@dataclass
class C3DData:
    """Contents of a C3D file in SI units, in the file's laboratory frame."""
    markers: pd.DataFrame            # time, <label>_x/_y/_z (m) at the point rate
    analogs: pd.DataFrame            # time, one column per analog channel (ezc3d-scaled, meta["analog_units"])
    force_plates: list = field(default_factory=list)   # DataFrames: time, force_*, moment_*, cop_* (N, N m, m)
    meta: dict = field(default_factory=dict)           # point_rate, analog_rate, units, gaps


def read_c3d(path, max_gap=DEFAULT_MAX_GAP_S):
    """Read markers and force plates of a C3D file through ezc3d -> :class:`C3DData` (SI units).

    Marker gaps follow ``max_gap`` like every reader; ``max_gap=None`` keeps them as NaN (markers
    often leave the capture volume at the start or end of a trial).
    """
    import ezc3d

    source = str(path)
    if not Path(path).is_file():
        raise DataError(f"{source}: file not found")
    try:
        c3d = ezc3d.c3d(str(path), extract_forceplat_data=True)
    except (RuntimeError, ValueError, IndexError, OSError) as error:
        raise DataError(f"{source}: not a readable C3D file ({error})") from None
    params, data = c3d["parameters"], c3d["data"]
    _check_complete(path, params, data["points"].shape[2], source)
    point_rate = float(params["POINT"]["RATE"]["value"][0])
    units = str(params["POINT"]["UNITS"]["value"][0]).strip().lower()
    if units not in LENGTH_TO_METRES:
        raise DataError(f"{source}: unknown point units POINT:UNITS='{units}', expected one of "
                        f"{sorted(LENGTH_TO_METRES)}")
    labels = [s.strip() for s in params["POINT"]["LABELS"]["value"]]
    points = data["points"][:3] * LENGTH_TO_METRES[units]          # (3, markers, frames)
    first = c3d["header"]["points"]["first_frame"]
    time = (first + np.arange(points.shape[2])) / point_rate
    columns = {"time": time}
    for i, label in enumerate(labels):
        for axis, coordinate in zip("xyz", points[:, i, :]):
            columns[f"{label}_{axis}"] = coordinate
    markers = pd.DataFrame(columns)
    markers, gaps = fill_gaps(markers, source, max_gap)

    analog_values = data["analogs"][0]
    analog_rate = float(params["ANALOG"]["RATE"]["value"][0]) if analog_values.size else point_rate
    analog_time = time[0] + np.arange(analog_values.shape[1]) / analog_rate
    analog_labels = [s.strip() for s in params["ANALOG"]["LABELS"]["value"]] if analog_values.size else []
    analogs = pd.DataFrame(analog_values.T, columns=analog_labels)
    analogs.insert(0, "time", analog_time)

    plates = [_force_plate_frame(plate, analog_time, i, source) for i, plate in enumerate(data.get("platform", []))]
    analog_units = list(params["ANALOG"].get("UNITS", {}).get("value", [])) if analog_values.size else []
    meta = dict(point_rate=point_rate, analog_rate=analog_rate, point_units=units, gaps=gaps,
                marker_labels=labels, analog_units=dict(zip(analog_labels, analog_units)))
    return C3DData(markers=markers, analogs=analogs, force_plates=plates, meta=meta)


def _check_complete(path, params, frames_read, source):
    """DataError if the file is shorter than its header says (ezc3d reads what is there and
    rewrites its own header to match). The C3D header (c3d.org, "The C3D File Format User Guide"):
    byte 0 the parameter block, 16-bit words 4-5 (bytes 6-9) the first and last frame; the
    parameter section's 4th byte is the processor type (86: MIPS, big-endian)."""
    with open(path, "rb") as handle:
        header = handle.read(512)
        handle.seek(512 * (header[0] - 1) + 3)
        processor = handle.read(1)
    order = ">" if processor == b"\x56" else "<"
    first, last = struct.unpack(order + "HH", header[6:10])
    declared = last - first + 1
    if last == 0xFFFF or declared <= frames_read:   # longer files keep their count elsewhere
        return
    points = int(params["POINT"]["USED"]["value"][0])
    analog = int(params["ANALOG"]["USED"]["value"][0]) if "ANALOG" in params else 0
    rate_ratio = struct.unpack(order + "H", header[18:20])[0] or 1
    word = 4 if float(params["POINT"]["SCALE"]["value"][0]) < 0 else 2
    start = 512 * (int(params["POINT"]["DATA_START"]["value"][0]) - 1)
    expected = start + declared * word * (4 * points + analog * rate_ratio)
    size = Path(path).stat().st_size
    if size < expected:
        raise DataError(f"{source}: truncated: the header declares {declared} frames "
                        f"({expected} bytes) but the file has {size} bytes ({frames_read} frames)")


def _force_plate_frame(plate, time, index, source):
    """One ezc3d platform dict -> DataFrame in N, N m and m (global frame)."""
    if plate["unit_force"].strip().lower() != "n":
        raise DataError(f"{source}: force plate {index + 1}: unknown force units '{plate['unit_force']}', expected N")
    moment_unit = plate["unit_moment"].strip().lower()
    position_unit = plate["unit_position"].strip().lower()
    if moment_unit not in MOMENT_TO_NM or position_unit not in LENGTH_TO_METRES:
        raise DataError(f"{source}: force plate {index + 1}: unknown units moment='{plate['unit_moment']}', "
                        f"position='{plate['unit_position']}', expected Nmm or Nm and mm, cm or m")
    columns = {"time": time}
    for name, key, scale in (("force", "force", 1.0), ("moment", "moment", MOMENT_TO_NM[moment_unit]),
                             ("cop", "center_of_pressure", LENGTH_TO_METRES[position_unit]),
                             ("free_moment", "Tz", MOMENT_TO_NM[moment_unit])):
        values = np.asarray(plate[key], dtype=float)[:, :len(time)] * scale
        for axis, row in zip("xyz", values):
            columns[f"{name}_{axis}"] = row
    return pd.DataFrame(columns)
