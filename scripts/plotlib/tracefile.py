"""Trace files of either format: trace_<robot>.csv (the default) or
trace_<robot>.npy (`--trace-format binary`).

The binary format is NumPy's .npy, version 1.0: the magic b"\\x93NUMPY", the
version bytes 1 0, a little-endian uint16 header length, a header that is a
Python dict literal ({'descr': [(column, type), ...], 'fortran_order': False,
'shape': (ROWS,), }), then ROWS packed records: k an int64 ('<i8'), every
number a little-endian IEEE-754 float64 ('<f8', NaN where the CSV leaves the
field empty), under a link model stale_action as '|S11' (NUL-padded
text), and in a run with leadership that moves the link columns on every
robot's trace and then master as '|S32' (the master at t_k, "-" while none
is; 32 bytes, the longest robot name). The columns are the CSV header's, in
its order; text fields are read as str, NUL padding stripped. numpy.load reads such a
file as it is; this module reads it without numpy (plain struct), so scripts
and tests that do not have numpy read it too.

A trace is written while the run goes (flushed at least once a second), and
the header's ROWS is rewritten after every write of rows. After a kill -9 the
file may hold more whole records than the header counts (killed between the
two writes) and part of a last record (killed inside a write): the row count
is taken from the file size, a partial last record is cut, and a header that
counts more rows than the file holds is an error (the file was cut later).

Plain Python: no numpy needed.
"""

import ast
import csv
import io
import math
import os
import re
import struct

CSV_SUFFIX = ".csv"
NPY_SUFFIX = ".npy"
SUFFIXES = (CSV_SUFFIX, NPY_SUFFIX)
NPY_MAGIC = b"\x93NUMPY"
_TYPES = {"<i8": "q", "<f8": "d"}


class TraceFileError(Exception):
    """A trace file that cannot be read; the message names the file and what is wrong."""


def trace_name(path):
    """The robot of trace_<robot>.csv / .npy, or None for any other file name."""
    m = re.fullmatch(r"trace_(.+)(\.csv|\.npy)", os.path.basename(path))
    return m.group(1) if m else None


def trace_files(directory):
    """{robot: path} of the traces in a directory, either format. A robot with
    both a .csv and a .npy trace is an error (which of the two runs is it?)."""
    found = {}
    for f in sorted(os.listdir(directory)):
        name = trace_name(f)
        if name is None:
            continue
        if name in found:
            raise TraceFileError(f"{directory}: both trace_{name}.csv and trace_{name}.npy: "
                                 f"remove the one of the other run")
        found[name] = os.path.join(directory, f)
    return found


def trace_path(directory, name):
    """The path of robot `name`'s trace in `directory`, either format."""
    paths = [os.path.join(directory, f"trace_{name}{s}") for s in SUFFIXES]
    there = [p for p in paths if os.path.exists(p)]
    if not there:
        raise TraceFileError(f"{directory}: no trace_{name}.csv or trace_{name}.npy")
    if len(there) > 1:
        raise TraceFileError(f"{directory}: both trace_{name}.csv and trace_{name}.npy")
    return there[0]


class NpyTrace:
    """A binary trace: its columns, records (tuples; stale_action as str) and counts."""

    def __init__(self, columns, records, header_rows, partial):
        self.columns = columns
        self.records = records
        self.header_rows = header_rows
        self.partial = partial


def read_npy(path):
    """Reads a binary trace (.npy records as TraceStream writes them)."""
    base = os.path.basename(path)
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise TraceFileError(f"{base}: cannot read: {e.strerror}") from e
    if not data.startswith(NPY_MAGIC):
        raise TraceFileError(f"{base}: not a binary trace: wrong magic "
                             f"(a .npy file starts with \\x93NUMPY)")
    if len(data) < 10:
        raise TraceFileError(f"{base}: truncated header: {len(data)} bytes, "
                             f"the preamble alone is 10")
    if data[6:8] != b"\x01\x00":
        raise TraceFileError(f"{base}: npy version {data[6]}.{data[7]}: "
                             f"binary traces are version 1.0")
    total = 10 + struct.unpack_from("<H", data, 8)[0]
    if len(data) < total:
        raise TraceFileError(f"{base}: truncated header: {len(data)} bytes, "
                             f"the header says it has {total}")
    try:
        header = ast.literal_eval(data[10:total].decode("latin-1"))
    except (ValueError, SyntaxError) as e:
        raise TraceFileError(f"{base}: header is not a Python dict literal: {e}") from None
    if not (isinstance(header, dict)
            and sorted(header) == ["descr", "fortran_order", "shape"]
            and header["fortran_order"] is False
            and isinstance(header["shape"], tuple) and len(header["shape"]) == 1
            and isinstance(header["shape"][0], int) and header["shape"][0] >= 0
            and isinstance(header["descr"], list)):
        raise TraceFileError(f"{base}: header {header!r}: must be a one-dimensional array "
                             f"of records ('descr' a list of fields, 'shape': (ROWS,))")
    layout = "<"
    columns = []
    text_fields = set()
    for field in header["descr"]:
        if not (isinstance(field, tuple) and len(field) == 2
                and all(isinstance(x, str) for x in field)):
            raise TraceFileError(f"{base}: field {field!r}: must be (name, type)")
        name, kind = field
        m = re.fullmatch(r"\|S(\d+)", kind)
        if kind in _TYPES:
            layout += _TYPES[kind]
        elif m:
            layout += f"{m.group(1)}s"
            text_fields.add(len(columns))
        else:
            raise TraceFileError(f"{base}: field '{name}' of type '{kind}': a binary trace "
                                 f"holds '<i8', '<f8' and '|S<n>' fields only")
        columns.append(name)
    record = struct.Struct(layout)
    if record.size == 0:
        raise TraceFileError(f"{base}: no fields")
    body = len(data) - total
    whole, rest = divmod(body, record.size)
    header_rows = header["shape"][0]
    if header_rows > whole:
        raise TraceFileError(f"{base}: the header counts {header_rows} rows, the file holds "
                             f"{whole}: truncated after it was written")
    records = []
    for values in record.iter_unpack(data[total:total + whole * record.size]):
        if text_fields:
            values = tuple(v.rstrip(b"\0").decode("ascii", "replace")
                           if i in text_fields else v for i, v in enumerate(values))
        records.append(values)
    return NpyTrace(columns, records, header_rows, rest != 0)


def _text(value):
    """A record's value as the CSV has it: '' for NaN (empty), the shortest
    round-trip digits otherwise (read back with float(), the same double)."""
    if isinstance(value, str):
        return value
    if isinstance(value, int):
        return str(value)
    return "" if math.isnan(value) else repr(value)


def read_rows(path):
    """Every whole row of a trace as {column: text}, as csv.DictReader gives a
    CSV's (a binary trace's numbers in repr(), NaN as ''). A CSV's last line
    without '\\n' (a write cut by a kill) is cut."""
    if path.endswith(NPY_SUFFIX):
        t = read_npy(path)
        return [dict(zip(t.columns, map(_text, r))) for r in t.records]
    base = os.path.basename(path)
    try:
        with open(path, newline="", encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise TraceFileError(f"{base}: cannot read: {e.strerror}") from e
    if text and not text.endswith("\n"):
        text = text[:text.rfind("\n") + 1]
    return list(csv.DictReader(io.StringIO(text, newline="")))


def read_columns(path, columns):
    """Lists of floats of the given columns (NaN where empty), either format."""
    if path.endswith(NPY_SUFFIX):
        t = read_npy(path)
        missing = [c for c in columns if c not in t.columns]
        if missing:
            raise TraceFileError(f"{os.path.basename(path)}: no column {missing[0]}")
        index = [t.columns.index(c) for c in columns]
        return {c: [float(r[i]) for r in t.records] for c, i in zip(columns, index)}
    rows = read_rows(path)
    if rows and any(c not in rows[0] for c in columns):
        missing = [c for c in columns if c not in rows[0]]
        raise TraceFileError(f"{os.path.basename(path)}: no column {missing[0]}")
    return {c: [float(r[c]) if r[c] != "" else math.nan for r in rows] for c in columns}
