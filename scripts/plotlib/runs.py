"""Reading a run directory: the per-robot traces and summary.json.

A run directory holds one trace_<name>.csv (or, written with --trace-format
binary, trace_<name>.npy: plotlib/tracefile.py) per robot and one summary.json
(formats fixed in the project's trace contract). Everything here is plain
Python plus numpy; nothing draws.

Bad input raises RunError whose message names the file, the line (for a CSV),
the column, the value and the rule it broke, e.g.
    trace_f1.csv:17: column 'x' = 'abc': must be a number
"""

import csv
import io
import json
import math
import os
import re

import numpy as np

from . import tracefile

# The one CSV schema every robot's trace uses (empty field: does not apply).
# v_cmd, omega_cmd: robots with input limits, the law's input before them.
COLUMNS = (
    "k", "t", "x", "y", "theta", "v", "omega", "xi", "ref_x", "ref_y",
    "position_error", "formation_error", "sep_1", "bearing_1", "sep_2", "bearing_2",
    "v_cmd", "omega_cmd",
)
# Traces written before v_cmd and omega_cmd existed are read too (the two
# columns are then empty).
COLUMNS_BEFORE_LIMITS = COLUMNS[:-2]
# A follower's trace under a link model has two more columns at the end: the
# age of the oldest state its input used [s] and what it did (fresh, hold,
# brake, extrapolate, waiting). stale_action is text and is not kept.
COLUMNS_WITH_LINK = COLUMNS + ("data_age", "stale_action")
# A run with leadership that moves: every trace has the link columns and the
# master at t_k ("-": none), text, not kept.
COLUMNS_WITH_MASTER = COLUMNS_WITH_LINK + ("master",)
# Columns that must hold a number on every row.
REQUIRED = ("k", "t", "x", "y", "theta")

# Controller names as summary.json writes them -> how figures and tables name them.
CONTROLLER_LABELS = {
    "feedforward": "feedforward",
    "approximate_linearization": "approximate linearization",
    "cascaded": "cascaded systems",
    "error_model_linearization": "linearization of error model",
    "error_model": "linearization of error model",
    "dynamic_feedback": "dynamic feedback linearization",
    "smooth_time_varying": "smooth time-varying",
    "polar": "polar coordinates",
    "dynamic_feedback_posture": "dynamic feedback linearization",
    "sbc": "SBC",
    "ssc": "SSC",
}
# Leader controllers that only stabilise a posture (drive to a goal), and those
# that only track a trajectory. "dynamic_feedback" names both a tracking and a
# posture law; for it (and any name not listed) the reference decides: a
# posture run has one fixed reference, the goal.
POSTURE_CONTROLLERS = {"smooth_time_varying", "polar", "dynamic_feedback_posture"}
TRACKING_CONTROLLERS = {"approximate_linearization", "cascaded", "error_model",
                        "error_model_linearization"}


# Collisions shallower than this are numerically at the limit (Eq. (47) and
# (49) ask for l_d = 2d exactly): counted, not marked in figures.
MARKED_COLLISION_DEPTH = 1e-3  # [m]
EPISODE_GAP = 1.0  # [s] collisions of one pair closer in time than this are one episode


class RunError(Exception):
    """A run directory, trace or summary that breaks the format."""


def controller_label(name):
    """Readable name of a controller as written in summary.json."""
    if not name:
        return "controller unknown"
    return CONTROLLER_LABELS.get(name, name.replace("_", " "))


class Trace:
    """One robot's trace: a numpy array per column, NaN where a field is empty."""

    def __init__(self, name, path, columns):
        self.name = name
        self.path = path
        self.columns = columns

    def __getitem__(self, column):
        return self.columns[column]

    def __len__(self):
        return len(self.columns["t"])

    def until(self, t_end):
        """The part of the trace with t <= t_end."""
        keep = self.columns["t"] <= t_end
        return Trace(self.name, self.path, {c: v[keep] for c, v in self.columns.items()})

    def has(self, column):
        """True if the column holds at least one number."""
        return bool(np.any(np.isfinite(self.columns[column])))


def read_trace(path):
    """Reads and validates one trace_<name>.csv or trace_<name>.npy."""
    base = os.path.basename(path)
    if base.endswith(tracefile.NPY_SUFFIX):
        return _read_binary_trace(path)
    name = re.fullmatch(r"trace_(.+)\.csv", base)
    if not name:
        raise RunError(f"{base}: file name must be trace_<robot>.csv or trace_<robot>.npy")
    values = {c: [] for c in COLUMNS}
    try:
        with open(path, newline="", encoding="utf-8") as f:
            text = f.read()
        # A process killed while it wrote leaves a last line without its
        # newline: that row is incomplete and is cut (the rows before it are
        # whole: traces are written in whole lines).
        if text and not text.endswith("\n"):
            text = text[:text.rfind("\n") + 1]
        reader = csv.reader(io.StringIO(text, newline=""))
        header = next(reader, None)
        if header is None:
            raise RunError(f"{base}:1: file is empty: expected the header "
                           f"{','.join(COLUMNS)}")
        if tuple(header) == COLUMNS_BEFORE_LIMITS:
            schema = COLUMNS_BEFORE_LIMITS
        elif tuple(header) == COLUMNS:
            schema = COLUMNS
        elif tuple(header) == COLUMNS_WITH_LINK:
            schema = COLUMNS_WITH_LINK
            values["data_age"] = []
        elif tuple(header) == COLUMNS_WITH_MASTER:
            schema = COLUMNS_WITH_MASTER
            values["data_age"] = []
        else:
            raise RunError(f"{base}:1: header '{','.join(header)}' "
                           f"must be '{','.join(COLUMNS)}'")
        last_k = None
        for row in reader:
            line = reader.line_num
            if not row:
                raise RunError(f"{base}:{line}: empty line: every row must "
                               f"have {len(schema)} fields")
            if len(row) != len(schema):
                raise RunError(f"{base}:{line}: {len(row)} fields: "
                               f"must be {len(schema)} ({','.join(schema)})")
            for column, text in zip(schema, row):
                if column not in ("stale_action", "master"):
                    values[column].append(_number(base, line, column, text))
            for column in COLUMNS[min(len(schema), len(COLUMNS)):]:
                values[column].append(math.nan)
            k = values["k"][-1]
            if k != math.floor(k) or k < 0:
                raise RunError(f"{base}:{line}: column 'k' = '{row[0]}': "
                               f"must be a step number (integer >= 0)")
            if last_k is not None and k <= last_k:
                raise RunError(f"{base}:{line}: column 'k' = '{row[0]}': "
                               f"must be greater than the previous step {last_k:g}")
            last_k = k
    except OSError as e:
        raise RunError(f"{base}: cannot read: {e.strerror}") from e
    except (UnicodeDecodeError, csv.Error) as e:
        raise RunError(f"{base}: not a CSV text file: {e}") from e
    if not values["t"]:
        raise RunError(f"{base}:2: no data rows after the header")
    columns = {c: np.asarray(v, dtype=float) for c, v in values.items()}
    return Trace(name.group(1), path, columns)


def _read_binary_trace(path):
    """A binary trace (plotlib/tracefile.py), checked by the CSV's rules: the
    columns of a trace, a number in every REQUIRED column, k increasing."""
    base = os.path.basename(path)
    name = re.fullmatch(r"trace_(.+)\.npy", base)
    if not name:
        raise RunError(f"{base}: file name must be trace_<robot>.npy")
    try:
        t = tracefile.read_npy(path)
    except tracefile.TraceFileError as e:
        raise RunError(str(e)) from None
    if tuple(t.columns) not in (COLUMNS, COLUMNS_WITH_LINK, COLUMNS_WITH_MASTER):
        raise RunError(f"{base}: fields '{','.join(t.columns)}' must be '{','.join(COLUMNS)}' "
                       f"(or with ,data_age,stale_action, or with ,data_age,stale_action,master)")
    if not t.records:
        raise RunError(f"{base}: no rows after the header")
    # The text fields (stale_action, master) are the last ones, and not kept.
    schema = [c for c in t.columns if c not in ("stale_action", "master")]
    data = np.array([r[:len(schema)] for r in t.records], dtype=float)
    columns = {c: data[:, i] for i, c in enumerate(schema)}
    for column in REQUIRED:
        bad = np.flatnonzero(~np.isfinite(columns[column]))
        if bad.size:
            raise RunError(f"{base}: row {bad[0]}: column '{column}' = {columns[column][bad[0]]}: "
                           f"must be a number on every row")
    k = columns["k"]
    if k[0] < 0:
        raise RunError(f"{base}: row 0: column 'k' = {k[0]:g}: must be a step number >= 0")
    back = np.flatnonzero(np.diff(k) <= 0)
    if back.size:
        i = back[0] + 1
        raise RunError(f"{base}: row {i}: column 'k' = {k[i]:g}: must be greater than the "
                       f"previous step {k[i - 1]:g}")
    return Trace(name.group(1), path, columns)


def _number(base, line, column, text):
    if text == "":
        if column in REQUIRED:
            raise RunError(f"{base}:{line}: column '{column}' is empty: "
                           f"must be a number on every row")
        return math.nan
    try:
        return float(text)
    except ValueError:
        raise RunError(f"{base}:{line}: column '{column}' = '{text}': "
                       f"must be a number") from None


def read_summary(path):
    """Reads summary.json; checks the keys the plots rely on."""
    base = os.path.basename(path)
    try:
        with open(path, encoding="utf-8") as f:
            summary = json.load(f)
    except OSError as e:
        raise RunError(f"{base}: cannot read: {e.strerror}") from e
    except (ValueError, UnicodeDecodeError) as e:
        raise RunError(f"{base}: not valid JSON: {e}") from e
    if not isinstance(summary, dict):
        raise RunError(f"{base}: top level must be an object")
    robots = summary.get("robots", {})
    if not isinstance(robots, dict):
        raise RunError(f"{base}: robots must be an object keyed by robot name")
    for name, robot in robots.items():
        if not isinstance(robot, dict):
            raise RunError(f"{base}: robots.{name} must be an object")
        for key in ("position_error", "formation_error"):
            stats = robot.get(key)
            if stats is None:
                continue
            if not isinstance(stats, dict):
                raise RunError(f"{base}: robots.{name}.{key} must be an object")
            for stat in ("mean", "std", "var", "max", "final"):
                value = stats.get(stat)
                if value is not None and not isinstance(value, (int, float)):
                    raise RunError(f"{base}: robots.{name}.{key}.{stat} = "
                                   f"{json.dumps(value)}: must be a number")
    collisions = summary.get("collisions", [])
    if not isinstance(collisions, list):
        raise RunError(f"{base}: collisions must be a list")
    for i, c in enumerate(collisions):
        where = f"{base}: collisions[{i}]"
        if not isinstance(c, dict):
            raise RunError(f"{where} must be an object")
        if not isinstance(c.get("t"), (int, float)):
            raise RunError(f"{where}.t = {json.dumps(c.get('t'))}: must be a number")
        pair = c.get("robots")
        if not (isinstance(pair, list) and len(pair) == 2
                and all(isinstance(r, str) for r in pair)):
            raise RunError(f"{where}.robots = {json.dumps(pair)}: must be two robot names")
    return summary


class Run:
    """A whole run directory: summary, traces (leader first), and its kind.

    kind is "tracking" (the leader follows a trajectory) or "posture" (the
    leader drives to a goal); formation is True when there are followers.
    """

    def __init__(self, directory, summary, traces):
        self.directory = directory
        self.summary = summary
        robots = summary.get("robots", {}) if summary else {}
        self.leader = _find_leader(traces, robots)
        order = list(robots)
        traces.sort(key=lambda tr: (tr.name != self.leader.name,
                                    order.index(tr.name) if tr.name in order else len(order),
                                    tr.name))
        self.traces = traces
        self.followers = [tr for tr in traces if tr is not self.leader]
        self.formation = bool(self.followers)
        self.kind = "posture" if _is_posture(self.leader, robots) else "tracking"

    def until(self, t_end):
        """The run cut at time t_end (every trace), with the same summary and kind."""
        part = Run.__new__(Run)
        part.__dict__.update(self.__dict__)
        part.traces = [tr.until(t_end) for tr in self.traces]
        part.leader = part.traces[self.traces.index(self.leader)]
        part.followers = [tr for tr in part.traces if tr is not part.leader]
        return part

    @property
    def name(self):
        name = self.summary.get("scenario") if self.summary else None
        return name if isinstance(name, str) and name else \
            os.path.basename(os.path.normpath(self.directory))

    def controller(self, robot):
        """Controller name of a robot as summary.json gives it ('' if unknown)."""
        entry = (self.summary or {}).get("robots", {}).get(robot, {})
        name = entry.get("controller", "")
        return name if isinstance(name, str) else ""

    def masters(self):
        """Who led when in a run with leadership (summary.json's
        leadership.masters: robot, from, to [s]); [] without it."""
        leadership = (self.summary or {}).get("leadership")
        masters = leadership.get("masters", []) if isinstance(leadership, dict) else []
        out = []
        for m in masters if isinstance(masters, list) else []:
            if (isinstance(m, dict) and isinstance(m.get("robot"), str)
                    and all(isinstance(m.get(k), (int, float)) for k in ("from", "to"))):
                out.append((m["robot"], float(m["from"]), float(m["to"])))
        return out

    def label(self, robot):
        """Legend text: robot name and its controller; in a run with
        leadership also when it led (its law then was the mission's)."""
        text = controller_label(self.controller(robot))
        led = [f"{t0:g}-{t1:g} s" for name, t0, t1 in self.masters() if name == robot]
        if led:
            text += "; master " + ", ".join(led)
        return f"{robot} ({text})"


def _find_leader(traces, robots):
    # The leader is the robot without a formation error: in summary.json, or
    # failing that, the trace whose formation_error column is empty throughout.
    names = {tr.name: tr for tr in traces}
    for name, entry in robots.items():
        if name in names and "formation_error" not in entry:
            return names[name]
    for tr in traces:
        if not tr.has("formation_error"):
            return tr
    if "leader" in names:
        return names["leader"]
    raise RunError("no leader: every trace has a formation_error column "
                   "(the leader's must be empty)")


def _is_posture(leader, robots):
    controller = robots.get(leader.name, {}).get("controller", "")
    if controller in POSTURE_CONTROLLERS:
        return True
    if controller in TRACKING_CONTROLLERS:
        return False
    ref_x, ref_y = leader["ref_x"], leader["ref_y"]
    if len(leader) < 2 or not (np.all(np.isfinite(ref_x)) and np.all(np.isfinite(ref_y))):
        return False
    return bool(np.ptp(ref_x) == 0.0 and np.ptp(ref_y) == 0.0)


def load_run(directory):
    """Reads a run directory. Raises RunError naming what is wrong."""
    if not os.path.isdir(directory):
        raise RunError(f"{directory}: not a directory")
    try:
        files = tracefile.trace_files(directory)
    except tracefile.TraceFileError as e:
        raise RunError(str(e)) from None
    if not files:
        raise RunError(f"{directory}: no trace_*.csv or trace_*.npy files: not a run directory "
                       f"(expected one trace_<robot>.csv per robot and summary.json)")
    traces = [read_trace(path) for path in files.values()]
    summary_path = os.path.join(directory, "summary.json")
    summary = read_summary(summary_path) if os.path.exists(summary_path) else {}
    return Run(directory, summary, traces)


def collision_episodes(summary):
    """summary.json collisions grouped into episodes: consecutive steps of one pair.

    Returns [(t_first, (robot_a, robot_b), steps, deepest "by" [m])].
    """
    collisions = (summary or {}).get("collisions", [])
    dt = (summary or {}).get("dt")
    dt = dt if isinstance(dt, (int, float)) else None
    episodes = []
    last = {}
    for c in sorted(collisions, key=lambda c: (tuple(c["robots"]), c["t"])):
        pair = tuple(c["robots"])
        by = c.get("by") if isinstance(c.get("by"), (int, float)) else float("nan")
        prev = last.get(pair)
        gap = max(EPISODE_GAP, 1.5 * dt if dt else 0.0)
        if prev is not None and c["t"] - prev[0] <= gap:
            e = episodes[prev[1]]
            episodes[prev[1]] = (e[0], pair, e[2] + 1, max(e[3], by))
            last[pair] = (c["t"], prev[1])
        else:
            episodes.append((c["t"], pair, 1, by))
            last[pair] = (c["t"], len(episodes) - 1)
    return sorted(episodes)
