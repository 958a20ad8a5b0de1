#!/usr/bin/env python3
"""Holds acl/PROTOCOL.md to the code: doc_follower.py, a follower written
from the document alone, joins runs of the real `leader` over TCP loopback.

    doc_follower_test.py --bin DIR --source DIR --work DIR [--steps N] CASE

Lockstep cases: the scenario, cut to N steps, runs once with `leader --local`
and once distributed, with some followers played by doc_follower.py and the
others by piconet's `follower`. Every follower's own trace must equal
`leader --local`'s trace of that robot byte for byte with position_error
emptied (PROTOCOL.md section 6.9), and the leader's traces of every robot
must equal `leader --local`'s (so the states doc_follower.py sent were the
bits piconet's follower would have sent). Under a link model (case `links`,
PROTOCOL.md section 11) a follower's own trace is compared on its pose and
inputs only; the leader's traces still byte for byte. The realtime case checks only that
the run completes and that the traces parse. No timing assertion; generous
timeouts. Exit status 0 passed, 1 failed.
"""

import argparse
import csv
import json
import math
import os
import re
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ARGS = None

# case: (scenario under scenarios/, followers played by doc_follower.py (None: all), clock)
CASES = {
    # SBC (f1) and SSC (f2 on the leader and f1, phi_1d and phi_2d given).
    "sbc_ssc": ("paper/fig12_ssc_eq44.json", None, "lockstep"),
    # A bearing schedule (Eq. 48: phi_d switches by pi), moved inside the cut.
    "bearing_schedule": ("paper/fig11_sbc_eq46_bearing_switch.json", None, "lockstep"),
    # Input limits on an SBC follower behind a saturated posture leader.
    "input_limits": ("examples/posture_with_limits.json", None, "lockstep"),
    # Seven followers three levels deep, limits on an SSC and an SBC follower;
    # piconet's follower plays f2 and f4 (f4 follows doc_follower's f1, doc_follower's
    # f5 follows piconet's f2).
    "deep_mixed": ("integration/deep_formation.json", ["f1", "f3", "f5", "f6", "f7"], "lockstep"),
    # The same under a faults link model (loss, delay, jitter, a disconnect;
    # brake, hold and extrapolate): PROTOCOL.md section 11.
    "links": ("integration/deep_links.json", ["f1", "f3", "f4", "f6", "f7"], "lockstep"),
    # Realtime at 50 Hz with three followers: completes, traces parse.
    "realtime": ("integration/realtime_three.json", None, "realtime"),
    # As sbc_ssc, authenticated (PROTOCOL.md "Authentication"): the scenario
    # names a key file; doc_follower.py plays f1, piconet's follower f2.
    "sbc_ssc_authenticated": ("paper/fig12_ssc_eq44.json", ["f1"], "lockstep"),
    # The document's test vectors, recomputed by doc_follower.py.
    "vectors": (None, None, "vectors"),
}
KEYED = {"sbc_ssc_authenticated"}


class TestFailure(Exception):
    pass


def check(condition, message):
    if not condition:
        raise TestFailure(message)


def log(message):
    print(f"[{time.strftime('%H:%M:%S')}] {message}", flush=True)


def real(value):
    """A scenario real: a number or an expression such as "2*pi*40"."""
    if isinstance(value, (int, float)):
        return float(value)
    text = str(value)
    check(re.fullmatch(r"[0-9.eE+\-*/() pi]*", text) is not None, f"cannot read {text!r}")
    return float(eval(text, {"__builtins__": {}}, {"pi": math.pi}))  # checked characters only


def shortened(source, steps, out_dir):
    """A copy of the scenario cut to at most `steps` steps; schedule entries
    after the cut move inside it (to its half, in order) so that it still switches."""
    scenario = json.loads(Path(source).read_text())
    dt = real(scenario.get("dt", 0.01))
    duration = real(scenario["duration"])
    if steps and duration > steps * dt:
        duration = steps * dt
        scenario["duration"] = duration
    for f in scenario.get("followers", []):
        moved = 0
        for entry in f.get("schedule", []):
            if real(entry["t"]) >= duration:
                entry["t"] = duration / 2 + moved * dt
                moved += 1
    scenario.setdefault("name", Path(source).stem)
    # Seven Python followers start slowly on a loaded machine: wait for them.
    scenario.setdefault("transport", {})["join_timeout"] = 120.0
    path = Path(out_dir) / Path(source).name
    path.write_text(json.dumps(scenario, indent=1))
    return path, scenario


def without_position_error(text):
    """A trace with its position_error column emptied (what a follower writes)."""
    lines = text.split("\n")
    header = lines[0].split(",")
    check("position_error" in header, "trace without position_error column")
    column = header.index("position_error")
    out = [lines[0]]
    for line in lines[1:]:
        if line:
            fields = line.split(",")
            fields[column] = ""
            line = ",".join(fields)
        out.append(line)
    return "\n".join(out)


OWN_LINK_COLUMNS = ["k", "t", "x", "y", "theta", "v", "omega", "v_cmd", "omega_cmd"]


def own_columns(text):
    """A trace cut to the columns a follower's own trace shares with
    simulate()'s under a link model."""
    lines = [line for line in text.split("\n") if line]
    header = lines[0].split(",")
    index = [header.index(c) for c in OWN_LINK_COLUMNS]
    return "\n".join(",".join(line.split(",")[i] for i in index) for line in lines) + "\n"


def first_difference(a, b):
    la, lb = a.split("\n"), b.split("\n")
    for i, (x, y) in enumerate(zip(la, lb)):
        if x != y:
            return f"line {i + 1}:\n  expected: {x}\n  got:      {y}"
    return f"{len(lb)} lines where {len(la)} were expected"


class Leader:
    def __init__(self, scenario, out):
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.log = open(self.out / "leader.log", "wb")
        self.proc = subprocess.Popen(
            [str(Path(ARGS.bin) / "leader" / "leader"), "--scenario", str(scenario), "--out",
             str(out), "--listen", "tcp://127.0.0.1:0", "--log-level", "info"],
            stdout=subprocess.PIPE, stderr=self.log)
        line = self.proc.stdout.readline().decode().strip()
        while line and not line.startswith("listening "):
            line = self.proc.stdout.readline().decode().strip()
        check(line.startswith("listening tcp://"), f"leader said {line!r}\n{self.text()}")
        self.uri = line.split()[1]
        threading.Thread(target=self.proc.stdout.read, daemon=True).start()

    def text(self):
        self.log.flush()
        return (self.out / "leader.log").read_text(errors="replace")[-4000:]

    def wait(self, timeout):
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            raise TestFailure(f"leader did not finish within {timeout} s\n{self.text()}")


def start_follower(name, uri, out, ours, key=None):
    out.mkdir(parents=True, exist_ok=True)
    log_file = open(out / f"{name}.log", "wb")
    if ours:
        argv = [sys.executable, str(HERE / "doc_follower.py")]
    else:
        argv = [str(Path(ARGS.bin) / "follower" / "follower"), "--log-level", "info"]
    argv += ["--name", name, "--connect", uri, "--out", str(out / name)]
    if key:
        argv += ["--key", str(key)]
    return subprocess.Popen(argv, stdout=log_file, stderr=subprocess.STDOUT)


def run_distributed(scenario, names, ours, out, timeout=600, key=None):
    leader = Leader(scenario, out)
    procs = {}
    try:
        for name in names:
            procs[name] = start_follower(name, leader.uri, out / "followers", name in ours, key)
        code = leader.wait(timeout)
        check(code == 0, f"leader exited {code}\n{leader.text()}")
        for name, p in procs.items():
            try:
                rc = p.wait(120)
            except subprocess.TimeoutExpired:
                raise TestFailure(f"follower {name} did not end after the run")
            log_text = (out / "followers" / f"{name}.log").read_text(errors="replace")
            check(rc == 0, f"follower {name} ({'doc' if name in ours else 'piconet'}) exited "
                           f"{rc}\n{log_text[-3000:]}")
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
        if leader.proc.poll() is None:
            leader.proc.kill()


def lockstep_case(case, source, ours_only):
    work = Path(ARGS.work) / case
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    scenario, spec = shortened(Path(ARGS.source) / "scenarios" / source, ARGS.steps, work)
    names = [f["name"] for f in spec["followers"]]
    ours = set(names if ours_only is None else ours_only)
    key = None
    if case in KEYED:  # the scenario names the key file, relative to its folder
        key = work / "piconet.key"
        key.write_text("# test key\n" + os.urandom(32).hex() + "\n")
        spec["transport"]["key_file"] = "piconet.key"
        scenario.write_text(json.dumps(spec, indent=1))
    local, network = work / "local", work / "network"
    result = subprocess.run([str(Path(ARGS.bin) / "leader" / "leader"), "--scenario",
                             str(scenario), "--out", str(local), "--local", "--log-level",
                             "warn"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            timeout=600)
    check(result.returncode == 0, f"leader --local failed:\n{result.stdout.decode()}")
    started = time.monotonic()
    run_distributed(scenario, names, ours, network, key=key)
    if key:
        leader_log = (network / "leader.log").read_text(errors="replace")
        check("authenticat" in leader_log, f"{case}: the leader did not say it authenticates")
    elapsed = time.monotonic() - started
    linked = "link" in spec and spec["link"].get("model") != "ideal"
    for name in names:
        expected = without_position_error((local / f"trace_{name}.csv").read_text())
        own = network / "followers" / name / f"trace_{name}.csv"
        check(own.is_file(), f"{own} missing")
        got = own.read_text()
        if linked:
            # Under a link model a follower's own trace equals simulate()'s on
            # its pose and inputs; the rest it computes from the states it was
            # given, which may be old (PROTOCOL.md section 11).
            expected, got = own_columns(expected), own_columns(got)
        who = "doc_follower.py" if name in ours else "piconet's follower"
        check(got == expected, f"{case}: {who}'s trace of {name} differs from leader --local's "
                               f"(position_error emptied) at {first_difference(expected, got)}")
    for name in ["leader"] + names:
        expected = (local / f"trace_{name}.csv").read_text()
        got = (network / f"trace_{name}.csv").read_text()
        check(got == expected, f"{case}: the leader's trace of {name} differs from leader "
                               f"--local's at {first_difference(expected, got)}")
    rows = len(expected.split("\n")) - 2
    log(f"{case}: {', '.join(sorted(ours))} by doc_follower.py"
        + (f", {', '.join(n for n in names if n not in ours)} by piconet's follower"
           if len(ours) < len(names) else "")
        + f"; {rows} rows each, equal to leader --local byte for byte (network run "
          f"{elapsed:.1f} s{', every frame authenticated' if key else ''})")


def realtime_case(case, source):
    work = Path(ARGS.work) / case
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    scenario, spec = shortened(Path(ARGS.source) / "scenarios" / source, None, work)
    names = [f["name"] for f in spec["followers"]]
    network = work / "network"
    run_distributed(scenario, names, set(names), network, timeout=300)
    header = None
    for name in names:
        path = network / "followers" / name / f"trace_{name}.csv"
        check(path.is_file(), f"{path} missing")
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
        header, rows = rows[0], rows[1:]
        check(len(header) == 18 and header[0] == "k", f"{path}: header {header}")
        check(rows, f"{path}: no rows")
        previous = -1
        for i, row in enumerate(rows):
            check(len(row) == 18, f"{path} row {i}: {len(row)} fields")
            k = int(row[0])
            check(k > previous, f"{path} row {i}: k {k} after {previous}")
            previous = k
            for value in row[1:]:
                if value:
                    float(value)
        log(f"{case}: {name} by doc_follower.py: {len(rows)} rows, last k {previous}")
    summary = json.loads((network / "summary.json").read_text())
    check(summary.get("clock") == "realtime", f"summary.json clock {summary.get('clock')}")


def main():
    global ARGS
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", required=True)
    parser.add_argument("--source", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("case", choices=sorted(CASES))
    ARGS = parser.parse_args()
    for exe in ("leader/leader", "follower/follower"):
        if not (Path(ARGS.bin) / exe).is_file():
            print(f"FAILED: {Path(ARGS.bin) / exe} is not built")
            return 1
    source, ours, clock = CASES[ARGS.case]
    try:
        if clock == "vectors":
            protocol = Path(ARGS.source) / "acl" / "PROTOCOL.md"
            code = subprocess.run([sys.executable, str(HERE / "doc_follower.py"),
                                   "--check-vectors", str(protocol)]).returncode
            check(code == 0, "doc_follower.py does not reproduce the document's test vectors")
        elif clock == "realtime":
            realtime_case(ARGS.case, source)
        else:
            lockstep_case(ARGS.case, source, ours)
    except TestFailure as e:
        print(f"FAILED: {e}", flush=True)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
