#!/usr/bin/env python3
"""Integration tests of the piconet: the real leader and follower executables,
started through scripts/piconet the way a user starts them, or by hand where a
test needs a peer that misbehaves.

    piconet_integration.py --bin DIR --launcher FILE --source DIR --work DIR TEST [ARGS]

TEST is one of the functions named test_* below (without the prefix). Exit
status 0: passed, 1: failed, 77: skipped (CTest SKIP_RETURN_CODE). Lockstep
tests make no timing assertion; every wait has a generous timeout so that a
loaded machine slows a test down without failing it.
"""

import argparse
import contextlib
import csv
import json
import math
import os
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

SKIP = 77
ARGS = None  # filled in by main()


class TestFailure(Exception):
    pass


def check(condition, message):
    if not condition:
        raise TestFailure(message)


def log(message):
    print(f"[{time.strftime('%H:%M:%S')}] {message}", flush=True)


# --------------------------------------------------------------------------
# Helpers: binaries, scenarios, runs


def leader_bin():
    return str(Path(ARGS.bin) / "leader" / "leader")


def follower_bin():
    return str(Path(ARGS.bin) / "follower" / "follower")


def work_dir(name):
    d = Path(ARGS.work) / name
    if d.exists():
        shutil.rmtree(d)
    d.mkdir(parents=True)
    return d


def load_json(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def real(value):
    """A scenario real: a number or an expression such as "2*pi*40"."""
    if isinstance(value, (int, float)):
        return float(value)
    text = str(value)
    if not re.fullmatch(r"[0-9.eE+\-*/() pi]*", text):
        raise TestFailure(f"cannot read the real {text!r}")
    return float(eval(text, {"__builtins__": {}}, {"pi": math.pi}))  # checked characters only


def shortened(scenario_path, steps, out_dir, **changes):
    """A copy of a scenario cut to at most `steps` steps, with top-level
    changes. Schedule entries later than the cut are moved inside it (to
    half of it, in their order), so that the copy still switches."""
    scenario = load_json(scenario_path)
    dt = real(scenario.get("dt", 0.01))
    duration = real(scenario["duration"])
    if steps is not None and duration > steps * dt:
        duration = steps * dt
        scenario["duration"] = duration
    for f in scenario.get("followers", []):
        moved = 0
        for entry in f.get("schedule", []):
            if real(entry["t"]) >= duration:
                entry["t"] = duration / 2 + moved * dt
                moved += 1
    scenario.setdefault("name", Path(scenario_path).stem)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(scenario.get(key), dict):
            scenario[key].update(value)
        else:
            scenario[key] = value
    path = Path(out_dir) / Path(scenario_path).name
    path.write_text(json.dumps(scenario, indent=1))
    return path


def run_local(scenario, out, timeout=600):
    result = subprocess.run([leader_bin(), "--scenario", str(scenario), "--out", str(out),
                             "--local", "--log-level", "warn"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=timeout)
    check(result.returncode == 0,
          f"leader --local {scenario} failed ({result.returncode}):\n{result.stdout.decode()}")


def launcher(scenario, out, *extra, timeout=600, expect=0):
    argv = [sys.executable, ARGS.launcher, "run", str(scenario), "--out", str(out),
            "--bin", ARGS.bin, "--no-progress", "--no-plot", *extra]
    started = time.monotonic()
    result = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            timeout=timeout)
    elapsed = time.monotonic() - started
    text = result.stdout.decode(errors="replace")
    if expect is not None:
        check(result.returncode == expect,
              f"scripts/piconet exited {result.returncode}, expected {expect}:\n{text}\n"
              + logs_of(out))
    return result.returncode, text, elapsed


def logs_of(out):
    text = []
    for f in sorted((Path(out) / "logs").glob("*.log")):
        body = f.read_text(errors="replace")
        text.append(f"--- {f.name}\n{body[-3000:]}")
    return "\n".join(text)


def follower_names(scenario):
    return [f["name"] for f in load_json(scenario)["followers"]]


def compare_traces(local, network, names, what="network run"):
    """Every robot's trace of the network run equals the local one byte for byte."""
    for name in names:
        a = Path(local) / f"trace_{name}.csv"
        b = Path(network) / f"trace_{name}.csv"
        check(a.is_file(), f"{a} missing")
        check(b.is_file(), f"{b} missing")
        ta, tb = a.read_bytes(), b.read_bytes()
        if ta != tb:
            la, lb = ta.splitlines(), tb.splitlines()
            for i, (x, y) in enumerate(zip(la, lb)):
                if x != y:
                    raise TestFailure(f"{what}: trace_{name}.csv differs from simulate() at "
                                      f"line {i + 1}:\n  local:   {x.decode()}\n"
                                      f"  network: {y.decode()}")
            raise TestFailure(f"{what}: trace_{name}.csv has {len(lb)} lines, simulate() "
                              f"{len(la)}")


# The columns of a follower's own trace that equal simulate()'s under a link
# model: the rest it computes from the states it acted on, which may be old
# (PROTOCOL.md section 11).
OWN_LINK_COLUMNS = ["k", "t", "x", "y", "theta", "v", "omega", "v_cmd", "omega_cmd"]


def compare_follower_own_traces(local, network, names, only=None):
    """Each follower's own trace (written by the follower process) equals the
    local trace on every column the follower writes (a column it leaves empty
    throughout is one it cannot know), or on the columns `only`."""
    for name in names:
        own = Path(network) / "followers" / name / f"trace_{name}.csv"
        check(own.is_file(), f"{own} missing")
        ref = read_csv(Path(local) / f"trace_{name}.csv")
        got = read_csv(own)
        check(len(ref) == len(got),
              f"follower {name}'s own trace has {len(got)} rows, simulate() {len(ref)}")
        columns = [c for c in got[0].keys() if any(row[c] != "" for row in got)]
        if only is not None:
            columns = [c for c in columns if c in only]
        check({"x", "y", "theta", "v", "omega"} <= set(columns),
              f"follower {name}'s own trace lacks pose or inputs: {columns}")
        for i, (r, g) in enumerate(zip(ref, got)):
            for c in columns:
                if r[c] != g[c]:
                    raise TestFailure(f"follower {name}'s own trace differs from simulate() at "
                                      f"row {i}, column {c}: {r[c]} vs {g[c]}")


def read_csv(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def compare_summaries(local, network):
    """summary.json of a lockstep network run equals leader --local's in every
    field but the ones only a network run has (its "network" section)."""
    a = load_json(Path(local) / "summary.json")
    b = load_json(Path(network) / "summary.json")
    check("network" in b, f"the network run's summary.json has no network section: {b}")
    b.pop("network")
    for key in sorted(set(a) | set(b)):
        check(a.get(key) == b.get(key),
              f"summary.json field {key!r} differs:\n  local:   {a.get(key)}\n"
              f"  network: {b.get(key)}")
    return a


def lockstep_equals_local(scenario, name, hosts=None, own_columns=None, extra=(), key=None):
    work = work_dir(name)
    local, network = work / "local", work / "network"
    run_local(scenario, local)
    extra = (["--hosts", str(hosts)] if hosts else []) + list(extra)
    if key:
        extra += ["--key", str(key)]
    _, _, elapsed = launcher(scenario, network, *extra)
    names = ["leader"] + follower_names(scenario)
    compare_traces(local, network, names)
    compare_follower_own_traces(local, network, follower_names(scenario), only=own_columns)
    summary = compare_summaries(local, network)
    steps = len(read_csv(Path(network) / "trace_leader.csv"))
    log(f"{scenario.name}: {len(names)} robots, {steps} rows, equal to simulate() bit for bit, "
        f"summary.json equal ({summary['collision_count']} collision episodes; "
        f"network run {elapsed:.2f} s)")
    return work, summary


class Leader:
    """A leader started by hand (for tests that need a misbehaving peer)."""

    def __init__(self, scenario, out, *extra, preexec_fn=None):
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.log_path = self.out / "leader.log"
        self.stdout_path = self.out / "leader.stdout"
        self.log = open(self.log_path, "wb")
        self.proc = subprocess.Popen(
            [leader_bin(), "--scenario", str(scenario), "--out", str(out),
             "--listen", "tcp://127.0.0.1:0", "--log-level", "debug", *extra],
            stdout=subprocess.PIPE, stderr=self.log, preexec_fn=preexec_fn)
        said = []
        while True:  # the first line is the bound address
            line = self.proc.stdout.readline().decode().strip()
            if not line or line.startswith("listening "):
                break
            said.append(line)
        check(line.startswith("listening tcp://"),
              f"leader said {said + [line]!r}\n{self.log_path.read_text(errors='replace')}")
        self.uri = line.split()[1]
        host, port = self.uri[len("tcp://"):].rsplit(":", 1)
        self.address = (host, int(port))
        # Drain stdout (progress lines) so that the leader never blocks on a full pipe.
        self.pump = threading.Thread(target=self._drain, daemon=True)
        self.pump.start()

    def _drain(self):
        with open(self.stdout_path, "wb") as f:
            for line in self.proc.stdout:
                f.write(line)
                f.flush()

    def text(self):
        """The leader's log (stderr) and stdout so far."""
        self.log.flush()
        text = self.log_path.read_text(errors="replace")
        if self.stdout_path.exists():
            text += self.stdout_path.read_text(errors="replace")
        return text

    def wait(self, timeout=300):
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            raise TestFailure(f"leader did not finish within {timeout} s\n{self.text()}")
        return self.proc.returncode

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def start_follower(name, uri, out, *extra):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    log_file = open(out / f"{name}.log", "wb")
    return subprocess.Popen([follower_bin(), "--name", name, "--connect", uri,
                             "--out", str(out / name), "--log-level", "debug", *extra],
                            stdout=log_file, stderr=subprocess.STDOUT)


def wait_for(predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise TestFailure(f"timed out after {timeout} s waiting for {what}")


def scenario_file(*parts):
    return Path(ARGS.source) / "scenarios" / Path(*parts)


# --------------------------------------------------------------------------
# Frames and messages for hand-made peers


def frame(body):
    if isinstance(body, str):
        body = body.encode()
    return struct.pack(">I", len(body)) + body


def read_frame(sock, timeout):
    """One frame body, or None when the peer closed the connection."""
    sock.settimeout(timeout)
    header = recv_exact(sock, 4)
    if header is None:
        return None
    (n,) = struct.unpack(">I", header)
    return recv_exact(sock, n)


def recv_exact(sock, n):
    data = b""
    while len(data) < n:
        try:
            chunk = sock.recv(n - len(data))
        except ConnectionResetError:
            return None
        if not chunk:
            return None
        data += chunk
    return data


def closed_by_peer(sock, timeout):
    """True when the peer closes the connection within timeout (data is read and dropped)."""
    sock.settimeout(timeout)
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            chunk = sock.recv(4096)
            if not chunk:
                return True
    except ConnectionResetError:
        return True
    except socket.timeout:
        return False
    return False


# --------------------------------------------------------------------------
# The tests (issue 4, "Integration tests")


def test_paper_lockstep(scenario):
    """1. A paper formation scenario over localhost TCP in lockstep, cut to a
    few hundred steps: every trace equals simulate()'s bit for bit."""
    work = work_dir("paper_" + Path(scenario).stem)
    short = shortened(scenario, ARGS.steps, work)
    lockstep_equals_local(short, "paper_" + Path(scenario).stem + "/run")


def test_deep_formation():
    """2. 1 leader + 7 followers three levels deep (SBC on the leader, SSC on
    two robots one of which is a follower), lockstep, equal to simulate()."""
    scenario = scenario_file("integration", "deep_formation.json")
    work = work_dir("deep_formation_short")
    short = shortened(scenario, ARGS.steps, work)
    run, _ = lockstep_equals_local(short, "deep_formation")
    # scripts/bench reads the run's time and CPU from these log lines.
    logs = run / "network" / "logs"
    leader_log = (logs / "leader.log").read_text(errors="replace")
    check(re.search(r"run complete: \d+ steps in [0-9.]+ s, CPU [0-9.]+ s", leader_log),
          f"the leader's log has no 'run complete: K steps in S s, CPU C s' line:\n{leader_log[-2000:]}")
    for name in follower_names(short):
        text = (logs / f"{name}.log").read_text(errors="replace")
        check(re.search(r"the leader ended the run \(run-complete.* steps, CPU [0-9.]+ s", text),
              f"{name}'s log has no CPU line at the run's end:\n{text[-2000:]}")


def test_spawn_modes():
    """2c. The launcher's two ways of starting the followers of its host
    (--spawn fork: forked from one `follower --spawner`, sharing its address
    layout; --spawn exec: each its own program), the seven-follower formation
    in lockstep: both equal to simulate() bit for bit; with fork every
    follower is its own process of one spawner, signalled by --kill like an
    exec'd one and reported so; the spawner's bad requests are named."""
    scenario = scenario_file("integration", "deep_formation.json")
    work = work_dir("spawn_modes")
    short = shortened(scenario, ARGS.steps, work)
    names = follower_names(short)
    for mode in ("fork", "exec"):
        run, _ = lockstep_equals_local(short, f"spawn_modes_{mode}", extra=["--spawn", mode])
        records = load_json(run / "network" / "processes.json")
        pids = {records[n]["pid"] for n in names}
        check(len(pids) == len(names), f"{mode}: followers share a pid: {records}")
        spawners = {records[n].get("spawner_pid") for n in names}
        if mode == "fork":
            check(len(spawners) == 1 and None not in spawners,
                  f"fork: the followers do not come from one spawner: {spawners}")
            check(spawners.isdisjoint(pids) and records["leader"]["pid"] not in spawners,
                  f"fork: the spawner is one of the robots: {records}")
        else:
            check(spawners == {None}, f"exec: followers name a spawner: {spawners}")
        for n in names:
            check(records[n]["exit_code"] == 0, f"{mode}: {n}: {records[n]}")
            text = (run / "network" / "logs" / f"{n}.log").read_text(errors="replace")
            check(re.search(r"the leader ended the run \(run-complete.* steps, CPU [0-9.]+ s",
                            text), f"{mode}: {n}'s log has no CPU line:\n{text[-2000:]}")
    # --kill reaches a forked follower through its own process group, and
    # its end is reported with the signal.
    long = shortened(scenario_file("integration", "long_lockstep.json"), 100000, work)
    victim = follower_names(long)[-1]
    out = work / "killed"
    _, err, _ = launcher(long, out, "--spawn", "fork", "--kill", f"{victim}@1.5", expect=1)
    records = load_json(out / "processes.json")
    check(records[victim]["exit_code"] == -signal.SIGKILL,
          f"the killed follower's end: {records[victim]}")
    check(re.search(rf"follower +{victim} .*killed by signal 9", err),
          f"the launcher does not report {victim} killed by signal 9:\n{err}")
    # The spawner itself, on bad requests: named, nothing started.
    p = subprocess.run([follower_bin(), "--spawner"], input=(
        'not json\n{"argv": ["--name"], "log": "/nonexistent/dir/f.log"}\n'
        '{"argv": ["--help"], "log": "' + str(work / "help.log") + '"}\n').encode(),
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=60)
    lines = [json.loads(l) for l in p.stdout.decode().splitlines()]
    check(p.returncode == 0 and lines[0] == {"error": "request 1: not a JSON object"} and
          lines[1] == {"error": "request 2: log /nonexistent/dir/f.log: No such file or "
                                "directory"} and "started" in lines[2] and
          lines[3] == {"exited": lines[2]["started"], "code": 0},
          f"spawner: exit {p.returncode}, {lines}")
    check("follower --spawner" in (work / "help.log").read_text(),
          "the spawned follower's --help was not written to its log")
    p = subprocess.run([follower_bin(), "--spawner", "--name", "f1"], stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE, timeout=60)
    check(p.returncode != 0 and b"--spawner takes no other argument" in p.stderr,
          f"follower --spawner --name f1: exit {p.returncode}, {p.stderr!r}")
    log(f"fork and exec equal to simulate(); {victim} forked and killed with -9 as asked")


# The link of each model's test of scenarios/integration/deep_links.json
# (None: the scenario's own, faults with loss, delay, jitter, a bandwidth cap
# and a disconnect interval).
LINK_MODELS = {
    "ideal": {"model": "ideal"},
    "faults": None,
    "bluetooth-br": {"model": "bluetooth-br", "seed": 3, "packet_error_rate": 0.05},
}


def test_link_lockstep(model):
    """2b. The seven-follower, three-level formation under a link model, a
    piconet of processes in lockstep: every trace of the leader equals
    leader --local's byte for byte (link columns included), summary.json
    equals it but for "network" (its "links" too), and each follower's own
    trace equals it on the pose and inputs."""
    scenario = load_json(scenario_file("integration", "deep_links.json"))
    if LINK_MODELS[model] is not None:
        scenario["link"] = LINK_MODELS[model]
    scenario["name"] = f"deep_links_{model}"
    work = work_dir(f"link_{model}_scenario")
    source = work / "deep_links.json"
    source.write_text(json.dumps(scenario, indent=1))
    short = shortened(source, ARGS.steps, work)
    _, summary = lockstep_equals_local(short, f"link_{model}", own_columns=OWN_LINK_COLUMNS)
    links = summary.get("links")
    if model == "ideal":
        check(links is None, f"an ideal run has no links section: {links}")
        return 0
    check(links is not None and set(links) == set(follower_names(short)),
          f"summary.json links: {links}")
    stale = sum(v["steps_stale"] for v in links.values())
    age = max(v["data_age"]["max"] for v in links.values())
    if model == "faults":
        lost = sum(v["lost"] for v in links.values())
        check(lost > 0 and stale > 0, f"faults: lost {lost}, stale steps {stale}: {links}")
        log(f"faults: {lost} messages lost, {stale} stale steps, data age max {age:.3f} s")
    else:
        resent = sum(v["resent"] for v in links.values())
        busy = sum(v["busy_time"] for v in links.values())
        check(resent > 0 and busy > 0, f"bluetooth-br: resent {resent}, busy {busy}: {links}")
        log(f"bluetooth-br: {resent} packets resent, busy {busy:.3f} s, {stale} stale steps, "
            f"data age max {age:.3f} s")
    return 0


# The sensing of each follower of deep_links.json in test_sensing_lockstep:
# every mode, a sensor at every step and one at 20 Hz with the heading measured.
SENSING = [
    {"mode": "observed"},
    {"mode": "fused", "rate_hz": 20, "heading_sigma": 0.05, "seed": 5},
    {"mode": "observed", "seed": 9},
    {"mode": "communicated"},
    {"mode": "fused"},
    {"mode": "observed", "rate_hz": 50, "range_sigma": 0.05},
    {"mode": "fused", "seed": 2},
]


def test_sensing_lockstep(model):
    """Followers that sense (observed, fused, communicated; SBC and SSC, at
    every level) in the seven-follower formation under a link model, a piconet
    of processes in lockstep: every trace and summary.json of the leader equal
    leader --local's byte for byte, and each follower's own trace equals it on
    the pose and inputs. The sensor's noise is drawn by each follower process
    from its agree's seed, the same numbers simulate() draws."""
    scenario = load_json(scenario_file("integration", "deep_links.json"))
    if LINK_MODELS[model] is not None:
        scenario["link"] = LINK_MODELS[model]
    for follower, sensing in zip(scenario["followers"], SENSING):
        follower["sensing"] = sensing
    scenario["name"] = f"sensing_{model}"
    work = work_dir(f"sensing_{model}_scenario")
    source = work / "sensing.json"
    source.write_text(json.dumps(scenario, indent=1))
    short = shortened(source, ARGS.steps, work)
    lockstep_equals_local(short, f"sensing_{model}", own_columns=OWN_LINK_COLUMNS)
    # The run differs from the communicated one: the estimates were used.
    plain = load_json(source)
    for follower in plain["followers"]:
        del follower["sensing"]
    plain["name"] = f"sensing_{model}"
    plain_source = work / "plain.json"
    plain_source.write_text(json.dumps(plain, indent=1))
    (work / "plain").mkdir(parents=True, exist_ok=True)
    plain_short = shortened(plain_source, ARGS.steps, work / "plain")
    sensed, communicated = work / "local_sensed", work / "local_plain"
    run_local(short, sensed)
    run_local(plain_short, communicated)

    def trace(run, name):
        return (run / f"trace_{name}.csv").read_bytes()

    changed = [name for name in follower_names(short)
               if trace(sensed, name) != trace(communicated, name)]
    # The observed followers' traces change; under the ideal link the fused f2
    # (which follows the leader) is always fresh, so it acts as communicated.
    check(set(changed) >= {"f1", "f3", "f6"} and (model != "ideal" or "f2" not in changed),
          f"followers whose traces sensing changed: {changed}")
    log(f"{model}: sensing changed the traces of {', '.join(changed)}")
    return 0


def test_bit_efficient():
    """The deep formation (7 followers, SBC and SSC, three levels) with every
    follower asking for the bit-efficient representation at join
    (acl/PROTOCOL.md section 12): each joins with it, and the lockstep traces
    and summary equal leader --local's byte for byte."""
    scenario = scenario_file("integration", "deep_formation.json")
    work = work_dir("bit_efficient_short")
    short = shortened(scenario, ARGS.steps, work)
    run, _ = lockstep_equals_local(short, "bit_efficient", extra=["--encoding", "bit-efficient"])
    logs = Path(run) / "network" / "logs"
    leader_log = (logs / "leader.log").read_text(errors="replace")
    names = follower_names(short)
    for name in names:
        check(re.search(rf"leader: {re.escape(name)} joined from .*, bit-efficient\)", leader_log),
              f"the leader did not take {name} in the bit-efficient form:\n{leader_log[-3000:]}")
        own = (logs / f"{name}.log").read_text(errors="replace")
        check("the leader picked the bit-efficient representation" in own,
              f"{name} did not switch to the bit-efficient form:\n{own[-3000:]}")
    log(f"{len(names)} followers joined in the bit-efficient representation")


def test_collisions():
    """A formation that starts inside the collision limit: the lockstep run's
    summary.json, with its collision episodes, equals leader --local's."""
    scenario = scenario_file("integration", "collisions.json")
    _, summary = lockstep_equals_local(scenario, "collisions")
    check(summary["collision_count"] >= 2,
          f"the scenario should break l > 2d on both links: {summary['collisions']}")


def test_realtime():
    """3. Realtime at 50 Hz for 5 s with 3 followers: the formation error stays
    bounded and summary.json reports latency and deadline misses."""
    scenario = scenario_file("integration", "realtime_three.json")
    work = work_dir("realtime")
    _, _, elapsed = launcher(scenario, work / "run", timeout=120)
    summary = load_json(work / "run" / "summary.json")
    check(summary["clock"] == "realtime", f"clock = {summary['clock']}")
    rt = summary.get("realtime")
    check(isinstance(rt, dict), f"summary.json has no realtime section: {summary}")
    for key in ("rate_hz", "ticks", "deadline_misses", "latency"):
        check(key in rt, f"summary.json realtime lacks {key}: {rt}")
    for key in ("p50", "p99", "max", "count"):
        check(key in rt["latency"], f"summary.json realtime.latency lacks {key}: {rt}")
    lat = rt["latency"]
    check(lat["count"] > 0, f"no latency samples: {rt}")
    check(0 <= lat["p50"] <= lat["p99"] <= lat["max"], f"latency percentiles disordered: {lat}")
    check(rt["ticks"] >= 0.9 * 250, f"only {rt['ticks']} ticks of 250: {rt}")
    bound = 0.5  # m: the scenario starts within 0.3 m of formation
    for name in follower_names(scenario):
        rows = read_csv(work / "run" / f"trace_{name}.csv")
        check(len(rows) > 100, f"{name}: only {len(rows)} rows")
        worst = max(float(r["formation_error"]) for r in rows)
        check(worst < bound, f"{name}: formation error reached {worst} m (bound {bound} m)")
        stats = summary["robots"][name]["formation_error"]
        log(f"{name}: formation error max {stats['max']:.4g} m, final {stats['final']:.4g} m")
    log(f"realtime: {rt['ticks']} ticks, deadline misses {rt['deadline_misses']}, latency "
        f"p50 {lat['p50'] * 1e3:.3f} ms p99 {lat['p99'] * 1e3:.3f} ms max "
        f"{lat['max'] * 1e3:.3f} ms (run {elapsed:.2f} s)")


REALTIME_LINKS = {
    # 5 % loss each way, 10 ms + up to 10 ms jitter, 100 kB/s, and a 0.4 s
    # disconnect (shorter than the leader's reply timeout: the run rides
    # through it, the followers brake after stale_after).
    "faults": {"model": "faults", "seed": 3, "loss_down": 0.05, "loss_up": 0.05,
               "delay": 0.010, "jitter": 0.010, "bandwidth": 100000.0,
               "disconnects": [{"from": 2.0, "to": 2.4}]},
    # Three slaves of one piconet, 5 % packet errors (ARQ). At 50 Hz the three
    # steps and states of a period (about 16 slots each slave) would not fit
    # in its 32 slots, so this run ticks at 25 Hz.
    "bluetooth-br": {"model": "bluetooth-br", "seed": 3, "packet_error_rate": 0.05},
}


def test_realtime_link(model, keyed=None):
    """3b. Realtime under a link model, through scripts/piconet: the leader
    runs both directions of every link on the wall clock (net/realtime_link.hpp).
    Every frame's measured added latency is at least the model's (a timer never
    fires early), and not much more (generous: a loaded machine); the faults
    disconnect loses frames both ways and the followers brake in it; the
    bluetooth-br piconet resends lost packets; the run completes. `keyed`:
    every frame authenticated, so a frame the model loses must not break the
    sequence numbers (the model sits before the seal)."""
    work = work_dir(f"realtime_link_{model}{'_keyed' if keyed else ''}")
    changes = {"name": f"realtime_link_{model}", "link": REALTIME_LINKS[model]}
    if model == "bluetooth-br":
        changes.update(dt=0.04, clock={"rate_hz": 25.0})
    if keyed:
        key = work / "piconet.key"
        key.write_text("piconet " + "5a" * 32 + "\n")
        changes["transport"] = {"key_file": str(key)}
    scenario = shortened(scenario_file("integration", "realtime_three.json"), None, work,
                         **changes)
    _, _, elapsed = launcher(scenario, work / "run", timeout=120)
    summary = load_json(work / "run" / "summary.json")
    check(summary["clock"] == "realtime", f"clock = {summary['clock']}")
    if keyed:
        leader_log = (work / "run" / "logs" / "leader.log").read_text()
        check("every frame authenticated" in leader_log, "the keyed run is not authenticated")
        check("not authenticated" not in leader_log, "a frame failed its check:\n" + leader_log)
    links = summary.get("links")
    check(isinstance(links, dict), f"summary.json has no links section: {list(summary)}")
    rt = summary["realtime"]
    slot = 625e-6
    for name in follower_names(scenario):
        link = links.get(name)
        check(isinstance(link, dict) and link["model"] == model, f"{name}: links = {link}")
        for way in ("down", "up"):
            w = link[way]
            what = f"{name} {way}"
            check(w["offered"] > 50, f"{what}: only {w['offered']} frames offered: {w}")
            check(w["delivered"] + w["lost"] + w["discarded"] == w["offered"],
                  f"{what}: delivered + lost + discarded != offered: {w}")
            mod, meas = w["model_latency"], w["measured_latency"]
            # Lower bounds strict (each frame's measured >= its model's), upper
            # ones generous: 50 ms on the mean, 250 ms on the p99.
            check(meas["mean"] >= mod["mean"] - 1e-9, f"{what}: measured below the model: {w}")
            check(meas["max"] >= mod["max"] - 1e-9, f"{what}: measured max below the model: {w}")
            check(meas["mean"] <= mod["mean"] + 0.050, f"{what}: 50 ms over the model: {w}")
            check(meas["p99"] <= mod["p99"] + 0.250, f"{what}: p99 250 ms over the model: {w}")
            if model == "faults":
                spec = REALTIME_LINKS["faults"]
                check(mod["mean"] >= spec["delay"], f"{what}: model mean under the delay: {w}")
                # On the mean: delay + jitter / 2 + a frame's 5 to 6 ms at 100 kB/s,
                # and a little queueing. Not on the max: a tick the loaded
                # machine delays is followed by ticks in a row, whose frames
                # queue behind each other at the bandwidth cap, as modelled.
                check(mod["mean"] <= spec["delay"] + spec["jitter"] + 0.015,
                      f"{what}: model mean too large: {w}")
            else:
                check(mod["mean"] >= 2 * slot, f"{what}: model mean under 2 slots: {w}")
            log(f"{what}: {w['delivered']} of {w['offered']} delivered, {w['lost']} lost; added "
                f"latency mean {meas['mean'] * 1e3:.3f} ms p99 {meas['p99'] * 1e3:.3f} ms "
                f"(model {mod['mean'] * 1e3:.3f} ms, {mod['p99'] * 1e3:.3f} ms)")
        if model == "faults":
            # The 0.4 s disconnect alone loses 20 steps and their replies.
            check(link["down"]["lost"] >= 15, f"{name}: only {link['down']['lost']} lost down")
            check(link["up"]["lost"] > 0, f"{name}: nothing lost up")
            text = (work / "run" / "logs" / f"{name}.log").read_text()
            braked = re.findall(r"no command for [0-9.]+ s after step (\d+): braking", text)
            check(any(95 <= int(k) <= 120 for k in braked),
                  f"{name} did not brake in the disconnect (steps {braked})")
            again = re.findall(r"commands again at step (\d+)", text)
            check(any(115 <= int(k) <= 140 for k in again),
                  f"{name} did not track again after the disconnect (steps {again})")
        else:
            check(link["resent"] > 0, f"{name}: no packet resent at 5 % errors: {link}")
            check(link["busy_time"] > 0, f"{name}: no busy time: {link}")
        rows = read_csv(work / "run" / f"trace_{name}.csv")
        check(len(rows) > 100, f"{name}: only {len(rows)} rows")
        # Realtime traces carry data_age and stale_action (what a step said
        # while a robot the follower follows was away for a rejoin); the link
        # model itself acts on the frames, so no step here says so.
        check("stale_action" in rows[0], f"{name}: a realtime trace lacks the link columns")
        worst = max(float(r["formation_error"]) for r in rows)
        check(worst < 1.0, f"{name}: formation error reached {worst} m (bound 1 m)")
    # The end-to-end one-way latency the leader measures includes the model's.
    floor = REALTIME_LINKS["faults"]["delay"] if model == "faults" else 2 * slot
    check(rt["latency"]["p50"] >= floor, f"realtime latency p50 under the model: {rt['latency']}")
    log(f"realtime under {model}: {rt['ticks']} ticks, latency p50 "
        f"{rt['latency']['p50'] * 1e3:.3f} ms p99 {rt['latency']['p99'] * 1e3:.3f} ms "
        f"(run {elapsed:.2f} s)")


def test_piconet_limit():
    """4. With the limit at 7, an eighth follower gets refuse with the reason,
    and the seven carry on (their run equals simulate()). The eighth knocks
    while the run is held: one of the seven is stopped (SIGSTOP) after it
    joined, so the lockstep leader waits for it; it resumes afterwards."""
    work = work_dir("piconet_limit")
    scenario = shortened(scenario_file("integration", "deep_formation.json"), 1000, work,
                         name="piconet_limit", transport={"max_followers": 7})
    local = work / "local"
    run_local(scenario, local)
    names = follower_names(scenario)
    check(len(names) == 7, "the scenario must have 7 followers")
    leader = Leader(scenario, work / "network")
    procs = []
    held = None
    try:
        procs = [start_follower(n, leader.uri, work / "network" / "followers") for n in names]
        held = procs[-1]
        held_log = work / "network" / "followers" / f"{names[-1]}.log"
        wait_for(lambda: held_log.exists() and "joined:" in held_log.read_text(), 120,
                 f"{names[-1]} to join")
        held.send_signal(signal.SIGSTOP)
        wait_for(lambda: leader.text().count(" joined from ") >= 7, 120,
                 "the leader to count seven followers")
        check("run complete" not in leader.text(), "the run ended before the eighth knocked")
        eighth = subprocess.run([follower_bin(), "--name", "intruder", "--connect", leader.uri,
                                 "--out", str(work / "intruder")],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=60)
        said = eighth.stdout.decode(errors="replace")
        check(eighth.returncode == 3, f"the eighth follower exited {eighth.returncode}, "
                                      f"expected 3 (refused):\n{said}")
        check("refuse" in said.lower() and "piconet-full" in said,
              f"the eighth follower does not say it was refused for a full piconet:\n{said}")
        log(f"eighth follower: {said.strip().splitlines()[-1]}")
        held.send_signal(signal.SIGCONT)
        held = None
        code = leader.wait()
        check(code == 0, f"leader exited {code}\n{leader.text()}")
        for p, n in zip(procs, names):
            check(p.wait(60) == 0, f"follower {n} exited {p.returncode}")
    finally:
        if held is not None:
            held.send_signal(signal.SIGCONT)
        for p in procs:
            if p.poll() is None:
                p.kill()
        leader.kill()
    compare_traces(local, work / "network", ["leader"] + names, "the seven followers' run")
    log("the seven followers' run equals simulate() bit for bit")


def test_join_timeout():
    """4b. A follower that never comes: the leader fails after the join
    timeout naming it, and tells the followers that joined."""
    scenario = scenario_file("integration", "realtime_three.json")
    work = work_dir("join_timeout")
    short = shortened(scenario, None, work, transport={"join_timeout": 2.0})
    names = follower_names(short)
    leader = Leader(short, work / "network")
    procs = []
    try:
        procs = [start_follower(n, leader.uri, work / "network" / "followers")
                 for n in names[:-1]]
        code = leader.wait(120)
        text = leader.text()
        check(code != 0, f"leader exited 0 without {names[-1]}\n{text}")
        last = [l for l in text.splitlines() if "join timeout" in l]
        check(last and f"missing: {names[-1]}" in last[0],
              f"the leader's error does not name {names[-1]}:\n{text}")
        for p, n in zip(procs, names):
            check(p.wait(60) == 0, f"follower {n} exited {p.returncode} after the cancel")
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
        leader.kill()
    log(f"leader: {last[0].split('leader: ', 1)[1]}")


def test_netns(variant="formation"):
    """5. Three network namespaces joined by veth links (198.51.100.0/24): the
    leader in one, followers in the other two through --hosts; the run equals
    simulate(). Variant `leadership`: the three-robot handover run
    (scheduled_lost) with f1 on h2 and f2 on h3, each a candidate listening
    on its namespace's address (the hosts file's "candidates"), h1 routing
    between h2 and h3: the handovers cross hosts and the merged run equals
    simulate() byte for byte. The namespaces are removed whatever happens."""
    if os.geteuid() != 0:
        print("SKIP: network namespaces need root (run as root to include this test)")
        return SKIP
    if shutil.which("ip") is None:
        print("SKIP: the ip command (iproute2) is not installed")
        return SKIP
    tag = f"pn{os.getpid() % 100000}"
    ns = [f"{tag}h1", f"{tag}h2", f"{tag}h3"]
    work = work_dir("netns")

    def ip(*args, check_rc=True):
        r = subprocess.run(["ip", *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        if check_rc and r.returncode != 0:
            raise TestFailure(f"ip {' '.join(args)}: {r.stdout.decode().strip()}")
        return r

    def cleanup():
        for n in ns:
            ip("netns", "del", n, check_rc=False)

    old = {s: signal.signal(s, lambda *_: sys.exit(1)) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        for n in ns:
            r = ip("netns", "add", n, check_rc=False)
            if r.returncode != 0:
                print(f"SKIP: cannot create network namespaces here: {r.stdout.decode().strip()}")
                return SKIP
        # Entering a namespace remounts /sys, which fails where / is no mount point
        # (a chroot): then the hosts of this test cannot be made here.
        r = ip("-n", ns[0], "link", "show", "lo", check_rc=False)
        if r.returncode != 0:
            print(f"SKIP: cannot enter network namespaces here: {r.stdout.decode().strip()}")
            return SKIP
        # h1 <-> h2 on 198.51.100.0/30, h1 <-> h3 on 198.51.100.4/30
        links = [(ns[1], "198.51.100.1", "198.51.100.2"), (ns[2], "198.51.100.5", "198.51.100.6")]
        for i, (peer, a, b) in enumerate(links):
            left, right = f"{tag}a{i}", f"{tag}b{i}"
            ip("link", "add", left, "netns", ns[0], "type", "veth", "peer", "name", right,
               "netns", peer)
            ip("-n", ns[0], "addr", "add", f"{a}/30", "dev", left)
            ip("-n", peer, "addr", "add", f"{b}/30", "dev", right)
            ip("-n", ns[0], "link", "set", left, "up")
            ip("-n", peer, "link", "set", right, "up")
        for n in ns:
            ip("-n", n, "link", "set", "lo", "up")
        if variant == "leadership":
            # After a handover the robots on h3 go to the master on h2: h1 routes.
            r = subprocess.run(["ip", "netns", "exec", ns[0], "sysctl", "-qw",
                                "net.ipv4.ip_forward=1"], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT)
            if r.returncode != 0:
                raise TestFailure(f"ip_forward in {ns[0]}: {r.stdout.decode().strip()}")
            ip("-n", ns[1], "route", "add", "198.51.100.4/30", "via", links[0][1])
            ip("-n", ns[2], "route", "add", "198.51.100.0/30", "via", links[1][1])
            scenario = leadership_scenario(work, "scheduled_lost")
            hosts = {
                "leader": {"host": "h1", "listen": "tcp://0.0.0.0:0"},
                "hosts": {
                    "h1": {"prefix": ["ip", "netns", "exec", ns[0]],
                           "leader_address": "127.0.0.1"},
                    "h2": {"prefix": ["ip", "netns", "exec", ns[1]],
                           "leader_address": links[0][1]},
                    "h3": {"prefix": ["ip", "netns", "exec", ns[2]],
                           "leader_address": links[1][1]},
                },
                "robots": {"f1": "h2", "f2": "h3"},
                "candidates": {"f1": f"tcp://{links[0][2]}:0", "f2": f"tcp://{links[1][2]}:0"},
            }
            hosts_file = work / "hosts.json"
            hosts_file.write_text(json.dumps(hosts, indent=1))
            key = work / "piconet.key"
            key.write_text(os.urandom(32).hex() + "\n")
            local, network = work / "local", work / "network"
            run_local(scenario, local)
            launcher(scenario, network, "--hosts", str(hosts_file), "--key", str(key))
            compare_traces(local, network, ["leader", "f1", "f2"], what="leadership across hosts")
            summary = compare_summaries(local, network)
            periods = load_json(network / "summary.json")["network"]["periods"]
            endpoints = [p["network"].get("listen") for p in periods]
            check([p["master"] for p in periods] == ["leader", "f1", "f2"],
                  f"periods {periods}")
            check(endpoints[1].startswith(f"tcp://{links[0][2]}:") and
                  endpoints[2].startswith(f"tcp://{links[1][2]}:"),
                  f"the masters listened on {endpoints}")
            got = [(h["from"], h["to"], h["why"]) for h in summary["leadership"]["handovers"]]
            log(f"handovers {got} across namespaces, masters listening on {endpoints}; equal to "
                "simulate() bit for bit")
            return 0
        scenario = scenario_file("integration", "deep_formation.json")
        short = shortened(scenario, ARGS.steps, work)
        names = follower_names(short)
        hosts = {
            "leader": {"host": "h1", "listen": "tcp://0.0.0.0:0"},
            "hosts": {
                "h1": {"prefix": ["ip", "netns", "exec", ns[0]], "leader_address": "127.0.0.1"},
                "h2": {"prefix": ["ip", "netns", "exec", ns[1]], "leader_address": links[0][1]},
                "h3": {"prefix": ["ip", "netns", "exec", ns[2]], "leader_address": links[1][1]},
            },
            "robots": {n: ("h2" if i % 2 == 0 else "h3") for i, n in enumerate(names)},
        }
        hosts_file = work / "hosts.json"
        hosts_file.write_text(json.dumps(hosts, indent=1))
        # Beyond loopback the leader wants a key (or --insecure-listen).
        key = work / "piconet.key"
        key.write_text(os.urandom(32).hex() + "\n")
        run_dir, _ = lockstep_equals_local(short, "netns/run", hosts=hosts_file, key=key)
        records = load_json(run_dir / "network" / "processes.json")
        for n in names:
            check(records[n]["argv"][:3] == ["ip", "netns", "exec"],
                  f"{n} did not run in a namespace: {records[n]['argv']}")
        log("namespaces: " + ", ".join(f"{n} on {hosts['robots'][n]}" for n in names))
    finally:
        cleanup()
        for s, h in old.items():
            signal.signal(s, h)
        left = [n for n in ns if n in ip("netns", "list", check_rc=False).stdout.decode()]
        check(not left, f"namespaces left behind: {left}")
    return 0


def test_follower_killed_lockstep():
    """6a. A follower killed mid-run: the lockstep leader ends with an error
    naming it and a complete trace up to that step."""
    work = work_dir("follower_killed_lockstep")
    scenario = shortened(scenario_file("integration", "long_lockstep.json"), 5000, work)
    local = work / "local"
    run_local(scenario, local)
    names = follower_names(scenario)
    victim = names[-1]
    leader = Leader(scenario, work / "network", "--progress")
    procs = {}
    try:
        procs = {n: start_follower(n, leader.uri, work / "network" / "followers") for n in names}
        wait_for(lambda: progress_k(leader) > 50, 120, "the run to start")
        procs[victim].kill()
        code = leader.wait(120)
        text = leader.text()
        check(code != 0, f"leader exited 0 after {victim} was killed\n{text}")
        check(victim in text.splitlines()[-1] or any(
            victim in l and ("lost" in l or "left" in l) for l in text.splitlines()),
              f"leader's error does not name {victim}:\n{text}")
        for n in names[:-1]:
            rc = procs[n].wait(60)
            check(rc == 0, f"follower {n} exited {rc} after the leader's cancel")
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
        leader.kill()
    # Complete trace up to that step: every robot has the same rows 0..K-1,
    # each equal to simulate()'s.
    rows = {n: (work / "network" / f"trace_{n}.csv").read_bytes().splitlines()
            for n in ["leader"] + names}
    counts = {n: len(r) for n, r in rows.items()}
    check(len(set(counts.values())) == 1, f"traces of unequal length: {counts}")
    k = counts["leader"] - 1
    check(0 < k < len(read_csv(local / "trace_leader.csv")), f"{k} rows recorded")
    for n, r in rows.items():
        ref = (local / f"trace_{n}.csv").read_bytes().splitlines()[:len(r)]
        check(r == ref, f"trace_{n}.csv up to the failure differs from simulate()")
    log(f"leader stopped at step {k} naming {victim}; traces complete up to it: "
        + [l for l in leader.text().splitlines() if victim in l][-1])


def progress_k(leader):
    """The newest step the leader reported on a progress line (-1: none yet)."""
    k = -1
    for line in leader.text().splitlines():
        if line.startswith("progress "):
            fields = dict(kv.split("=", 1) for kv in line.split()[1:] if "=" in kv)
            with contextlib.suppress(KeyError, ValueError):
                k = max(k, int(fields["k"]))
    return k


def test_follower_killed_realtime():
    """6b. A follower killed mid-run: the realtime leader carries on without it."""
    scenario = scenario_file("integration", "realtime_three.json")
    work = work_dir("follower_killed_realtime")
    names = follower_names(scenario)
    victim = names[0]
    leader = Leader(scenario, work / "network")
    procs = {}
    try:
        procs = {n: start_follower(n, leader.uri, work / "network" / "followers") for n in names}
        wait_for(lambda: "run started" in leader.text(), 60, "the run to start")
        time.sleep(1.0)
        procs[victim].kill()
        code = leader.wait(120)
        check(code == 0, f"realtime leader exited {code} after losing {victim}\n{leader.text()}")
        check(any(victim in l and ("lost" in l or "left" in l) for l in leader.text().splitlines()),
              f"the leader did not log the loss of {victim}:\n{leader.text()}")
        for n in names[1:]:
            check(procs[n].wait(60) == 0, f"follower {n} exited {procs[n].returncode}")
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
        leader.kill()
    leader_rows = len(read_csv(work / "network" / "trace_leader.csv"))
    victim_rows = len(read_csv(work / "network" / f"trace_{victim}.csv"))
    other_rows = len(read_csv(work / "network" / f"trace_{names[1]}.csv"))
    check(victim_rows < other_rows, f"{victim}: {victim_rows} rows, others {other_rows}")
    check(other_rows > 0.8 * leader_rows, f"{names[1]}: {other_rows} of {leader_rows} rows")
    log(f"realtime leader carried on: {leader_rows} ticks, {victim} {victim_rows} rows, "
        f"{names[1]} {other_rows} rows")


def test_follower_silent_realtime():
    """6b'. A follower that falls silent with its connection open (stopped; a
    radio link out of range looks the same until its supervision timeout):
    the realtime leader with --reply-timeout 1 names it lost and carries on."""
    scenario = scenario_file("integration", "realtime_three.json")
    work = work_dir("follower_silent_realtime")
    names = follower_names(scenario)
    victim = names[2]
    leader = Leader(scenario, work / "network", "--reply-timeout", "1")
    procs = {}
    try:
        procs = {n: start_follower(n, leader.uri, work / "network" / "followers") for n in names}
        wait_for(lambda: "run started" in leader.text(), 60, "the run to start")
        time.sleep(1.0)
        procs[victim].send_signal(signal.SIGSTOP)
        code = leader.wait(120)
        check(code == 0, f"realtime leader exited {code} after {victim} fell silent\n"
                         f"{leader.text()}")
        check(re.search(rf"{victim} lost at step \d+ \(no reply for 1 s\); carrying on",
                        leader.text()) is not None,
              f"the leader did not name {victim} lost after 1 s of silence:\n{leader.text()}")
        summary = load_json(work / "network" / "summary.json")
        check(summary["network"]["lost"] == [victim],
              f"summary.json network.lost = {summary['network']['lost']}")
        for n in names[:2]:
            check(procs[n].wait(60) == 0, f"follower {n} exited {procs[n].returncode}")
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGCONT)
                p.kill()
        leader.kill()
    log(f"realtime leader dropped the silent {victim} and carried on")


def rejoin_scenario(work, seconds=8.0):
    """realtime_three (f3 follows the leader and f1) run for `seconds`."""
    return shortened(scenario_file("integration", "realtime_three.json"), None, work,
                     duration=seconds, transport={"join_timeout": 60.0, "rejoin_within": 30.0})


def check_rejoined(work, victim, pose_from):
    """The run completed with no robot lost: its summary records one gap of
    `victim` and its rejoin; the leader's traces hold every step of the
    leader; f3 (which follows the victim) braked while the victim was away
    (its stale policy, the default) and tracked again after."""
    summary = load_json(work / "network" / "summary.json")
    network = summary["network"]
    check(network["lost"] == [] and network["released"] == [],
          f"lost {network['lost']}, released {network['released']}")
    gaps = [g for g in network["rejoins"] if g["robot"] == victim]
    check(len(gaps) == 1 and gaps[0]["rejoined_at"] is not None,
          f"summary.json network.rejoins = {network['rejoins']}")
    gap = gaps[0]
    check(gap["pose_from"] == pose_from, f"pose_from {gap['pose_from']}, expected {pose_from}")
    lost_k, back_k = gap["lost_at"]["k"], gap["rejoined_at"]["k"]
    steps = network["completed_steps"]
    leader_rows = read_csv(work / "network" / "trace_leader.csv")
    check([int(r["k"]) for r in leader_rows] == list(range(steps)),
          f"trace_leader.csv lacks rows: {len(leader_rows)} of {steps}")
    f3 = read_csv(work / "network" / "trace_f3.csv")
    braked = [r for r in f3 if r["stale_action"] == "brake"]
    check(braked, f"f3 never braked while {victim} was away (steps {lost_k}..{back_k})")
    for r in braked:
        check(lost_k < int(r["k"]) <= back_k + 1 and float(r["v"]) == 0.0
              and float(r["omega"]) == 0.0, f"f3 braked outside the gap or moved: {r}")
        check(float(r["data_age"]) > 0.2, f"f3 braked on data {r['data_age']} s old: {r}")
    after = [r for r in f3 if int(r["k"]) > back_k + 1]
    check(after and all(r["stale_action"] == "fresh" for r in after),
          f"f3 after the rejoin: {[r['stale_action'] for r in after][:10]}")
    back = [r for r in read_csv(work / "network" / f"trace_{victim}.csv")
            if int(r["k"]) >= back_k]
    check(len(back) > 0.5 * (steps - back_k), f"{victim}: {len(back)} rows after its rejoin")
    log(f"{victim} lost at step {lost_k}, back at step {back_k} after {gap['gap']:.3f} s "
        f"(pose from {pose_from}); f3 braked on {len(braked)} steps; "
        f"deadline misses {summary['realtime']['deadline_misses']}")


def test_rejoin_killed_realtime():
    """Rejoin: a follower killed (SIGKILL) mid-run and started again with the
    same name is taken back from the leader's last state of it."""
    work = work_dir("rejoin_killed_realtime")
    scenario = rejoin_scenario(work)
    names = follower_names(scenario)
    victim = "f1"
    leader = Leader(scenario, work / "network", "--progress")
    procs = {}
    try:
        procs = {n: start_follower(n, leader.uri, work / "network" / "followers") for n in names}
        wait_for(lambda: "run started" in leader.text(), 60, "the run to start")
        wait_for(lambda: progress_k(leader) >= 100 or "run complete" in leader.text(), 60,
                 "step 100")
        procs[victim].kill()
        procs[victim].wait(30)
        wait_for(lambda: f"{victim} lost at step" in leader.text(), 30, "the leader to lose f1")
        time.sleep(1.5)
        again = start_follower(victim, leader.uri, work / "network" / "followers_again")
        code = leader.wait(120)
        check(code == 0, f"leader exited {code}\n{leader.text()}")
        check(again.wait(60) == 0, f"the restarted {victim} exited {again.returncode}")
        for n in names[1:]:
            check(procs[n].wait(60) == 0, f"follower {n} exited {procs[n].returncode}")
    finally:
        for p in list(procs.values()) + ([again] if "again" in locals() else []):
            if p.poll() is None:
                p.kill()
        leader.kill()
    check_rejoined(work, victim, "leader")


class CuttingProxy:
    """A TCP relay between one follower and the leader whose link can be cut:
    cut() closes the relayed connections and refuses new ones for a while."""

    def __init__(self, target):
        self.target = target
        self.server = socket.create_server(("127.0.0.1", 0))
        self.uri = f"tcp://127.0.0.1:{self.server.getsockname()[1]}"
        self.pairs = []
        self.blocked_until = 0.0
        self.lock = threading.Lock()
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while True:
            try:
                client, _ = self.server.accept()
            except OSError:
                return
            if time.monotonic() < self.blocked_until:
                client.close()
                continue
            upstream = socket.create_connection(self.target, timeout=10)
            upstream.settimeout(None)
            with self.lock:
                self.pairs.append((client, upstream))
            for a, b in ((client, upstream), (upstream, client)):
                threading.Thread(target=self._pump, args=(a, b), daemon=True).start()

    @staticmethod
    def _pump(a, b):
        try:
            while True:
                data = a.recv(65536)
                if not data:
                    break
                b.sendall(data)
        except OSError:
            pass
        for s in (a, b):
            with contextlib.suppress(OSError):
                s.shutdown(socket.SHUT_RDWR)

    def cut(self, seconds):
        self.blocked_until = time.monotonic() + seconds
        with self.lock:
            pairs, self.pairs = self.pairs, []
        for pair in pairs:
            for s in pair:
                with contextlib.suppress(OSError):
                    s.shutdown(socket.SHUT_RDWR)

    def close(self):
        self.server.close()


def test_rejoin_link_lost_realtime():
    """Rejoin: f1's link is lost (its connections closed, new ones refused
    for 1.5 s) while its process runs on; it connects again, authenticates
    like a new robot (a keyed piconet), joins with its pose and is taken
    back from there."""
    work = work_dir("rejoin_link_lost_realtime")
    key = work / "piconet.key"
    key.write_text(os.urandom(32).hex() + "\n")
    scenario = rejoin_scenario(work)
    names = follower_names(scenario)
    victim = "f1"
    leader = Leader(scenario, work / "network", "--key", str(key), "--progress")
    proxy = CuttingProxy(leader.address)
    procs = {}
    try:
        procs = {n: start_follower(n, proxy.uri if n == victim else leader.uri,
                                   work / "network" / "followers", "--key", str(key))
                 for n in names}
        wait_for(lambda: "run started" in leader.text(), 60, "the run to start")
        wait_for(lambda: progress_k(leader) >= 100 or "run complete" in leader.text(), 60,
                 "step 100")
        proxy.cut(1.5)
        wait_for(lambda: f"{victim} rejoined" in leader.text(), 60, "f1 to rejoin")
        code = leader.wait(120)
        check(code == 0, f"leader exited {code}\n{leader.text()}")
        for n in names:
            check(procs[n].wait(60) == 0, f"follower {n} exited {procs[n].returncode}")
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
        leader.kill()
        proxy.close()
    own_log = (work / "network" / "followers" / f"{victim}.log").read_text(errors="replace")
    check("joined again" in own_log, f"{victim}'s log does not say it joined again:\n{own_log}")
    check_rejoined(work, victim, "subscribe")


def test_rejoin_disconnect_realtime():
    """Rejoin under a link model: f1's `faults` link is down over [2, 4) s of
    the run (both ways, in the leader, on the wall clock). The leader hears
    nothing from f1 for its reply timeout (1 s here), closes f1's session and
    keeps its place; f1 drives on under its stale policy, connects again and
    is taken back from the pose it sends (its new agree goes unmodelled, as
    the first join did; the rest of the run over the link's model again,
    which loses everything until 4 s, so f1 may be away more than once). The
    run completes with f1 back; f3 (which follows f1) braked while f1 was
    away."""
    work = work_dir("rejoin_disconnect_realtime")
    scenario = rejoin_scenario(work)
    data = load_json(scenario)
    data["name"] = "rejoin_disconnect_realtime"
    f1 = next(f for f in data["followers"] if f["name"] == "f1")
    f1["link"] = {"model": "faults", "seed": 5, "disconnects": [{"from": 2.0, "to": 4.0}]}
    scenario.write_text(json.dumps(data, indent=2))
    names = follower_names(scenario)
    leader = Leader(scenario, work / "network", "--progress", "--reply-timeout", "1")
    procs = {}
    try:
        procs = {n: start_follower(n, leader.uri, work / "network" / "followers")
                 for n in names}
        code = leader.wait(120)
        check(code == 0, f"leader exited {code}\n{leader.text()[-3000:]}")
        for n in names:
            check(procs[n].wait(60) == 0, f"follower {n} exited {procs[n].returncode}")
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
        leader.kill()
    summary = load_json(work / "network" / "summary.json")
    network = summary["network"]
    check(network["lost"] == [] and network["released"] == [],
          f"lost {network['lost']}, released {network['released']}")
    gaps = [g for g in network["rejoins"] if g["robot"] == "f1"]
    check(gaps and all(g["rejoined_at"] is not None for g in gaps),
          f"summary.json network.rejoins = {network['rejoins']}")
    first_lost = gaps[0]["lost_at"]["t"]
    last_back = gaps[-1]["rejoined_at"]["t"]
    check(2.0 < first_lost < 4.0 + 1.0, f"f1 first lost at t = {first_lost} s")
    check(last_back > 2.0, f"f1 last back at t = {last_back} s")
    link = summary["links"]["f1"]
    check(link["down"]["lost"] > 0 and link["up"]["lost"] >= 0, f"f1's link lost nothing: {link}")
    own_log = (work / "network" / "followers" / "f1.log").read_text(errors="replace")
    check("joined again" in own_log, f"f1's log does not say it joined again:\n{own_log[-2000:]}")
    f3 = read_csv(work / "network" / "trace_f3.csv")
    check(any(r["stale_action"] == "brake" for r in f3), "f3 never braked while f1 was away")
    check(f3[-1]["stale_action"] == "fresh", f"f3 at the end: {f3[-1]['stale_action']}")
    log(f"f1 away {len(gaps)} time(s): " + ", ".join(
        f"t {g['lost_at']['t']:.2f} -> {g['rejoined_at']['t']:.2f} s" for g in gaps)
        + f"; f1 down {link['down']['lost']} frames lost, up {link['up']['lost']}")


def test_leader_killed():
    """6c. A leader killed mid-run (lockstep and realtime): every follower
    stops within stale_after and exits non-zero with a clear message (in
    realtime after trying to connect again for its --leader-timeout, here 3 s:
    PROTOCOL.md section 5, "Rejoining")."""
    for scenario in (scenario_file("integration", "long_lockstep.json"),
                     scenario_file("integration", "realtime_three.json")):
        work = work_dir("leader_killed_" + scenario.stem)
        names = follower_names(scenario)
        stale_after = float(load_json(scenario).get("clock", {}).get("stale_after", 0.2))
        leader = Leader(scenario, work / "network")
        realtime = load_json(scenario).get("clock", {}).get("mode") == "realtime"
        extra = ("--leader-timeout", "3") if realtime else ()
        procs = {}
        try:
            procs = {n: start_follower(n, leader.uri, work / "network" / "followers", *extra)
                     for n in names}
            wait_for(lambda: "run started" in leader.text(), 60, "the run to start")
            time.sleep(0.5)
            if realtime:
                # A leader that hangs (no FIN): every follower brakes after stale_after.
                leader.proc.send_signal(signal.SIGSTOP)
                logs = [work / "network" / "followers" / f"{n}.log" for n in names]
                try:
                    wait_for(lambda: all("braking" in f.read_text(errors="replace")
                                         for f in logs), 60, "every follower to brake")
                finally:
                    leader.proc.send_signal(signal.SIGCONT)
                log(f"{scenario.stem}: leader stopped (SIGSTOP): every follower braked: "
                    + [l for l in logs[0].read_text().splitlines() if "braking" in l][0])
                time.sleep(0.3)
            leader.proc.kill()
            killed = time.monotonic()
            for n, p in procs.items():
                rc = p.wait(60)
                took = time.monotonic() - killed
                said = (work / "network" / "followers" / f"{n}.log").read_text(errors="replace")
                check(rc != 0, f"follower {n} exited 0 after the leader was killed:\n{said}")
                check("leader" in said.splitlines()[-1].lower(),
                      f"follower {n}'s last words do not mention the leader:\n{said}")
                log(f"{scenario.stem}: {n} exited {rc} {took:.3f} s after the kill "
                    f"(stale_after {stale_after} s): {said.splitlines()[-1]}")
                trace = work / "network" / "followers" / n / f"trace_{n}.csv"
                check(trace.is_file() and len(read_csv(trace)) > 0,
                      f"follower {n} left no trace")
        finally:
            for p in procs.values():
                if p.poll() is None:
                    p.kill()
            leader.kill()


def test_leader_killed_traces():
    """6d. Traces survive kill -9 of the leader: they are written while the
    run goes and flushed at least once a second, so every trace file is a
    valid CSV of whole rows k = 0..m, equal to leader --local's first rows
    byte for byte."""
    scenario = scenario_file("integration", "long_lockstep.json")
    work = work_dir("leader_killed_traces")
    run_local(scenario, work / "local")
    names = follower_names(scenario)
    leader = Leader(scenario, work / "network", "--progress")
    procs = {}
    try:
        procs = {n: start_follower(n, leader.uri, work / "network" / "followers")
                 for n in names}
        wait_for(lambda: "run started" in leader.text(), 60, "the run to start")
        time.sleep(1.5)  # at least one flush of the running traces
        leader.proc.kill()  # SIGKILL: no exit path runs
        leader.proc.wait()
    finally:
        for p in procs.values():
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.wait(60)
            if p.poll() is None:
                p.kill()
        leader.kill()
    rows = {}
    for robot in ["leader"] + names:
        got = (work / "network" / f"trace_{robot}.csv").read_bytes()
        local = (work / "local" / f"trace_{robot}.csv").read_bytes()
        check(got.endswith(b"\n"), f"trace_{robot}.csv ends in a partial row")
        lines = got.decode().splitlines()
        check(len(lines) >= 2, f"trace_{robot}.csv has no row after a kill -9 "
              f"({len(got)} bytes)")
        with open(work / "network" / f"trace_{robot}.csv", newline="") as f:
            table = list(csv.reader(f))
        check(all(len(r) == len(table[0]) for r in table),
              f"trace_{robot}.csv: a row with a wrong number of fields")
        ks = [int(r[0]) for r in table[1:]]
        check(ks == list(range(len(ks))), f"trace_{robot}.csv: k is not 0..m: {ks[:5]}...")
        check(local.startswith(got),
              f"trace_{robot}.csv differs from leader --local's first {len(ks)} rows")
        rows[robot] = len(ks)
    log(f"kill -9 after 1.5 s of running: rows kept per trace {rows} "
        f"(local: {len(read_csv(work / 'local' / 'trace_leader.csv'))})")


def subscribe_text(name, ontology="piconet-formation"):
    return (f'(subscribe :sender (agent-identifier :name {name}) '
            f':receiver (set (agent-identifier :name leader)) '
            f':content "(join :robot {name} :version 1)" :language fipa-sl '
            f':ontology {ontology} :protocol fipa-subscribe '
            f':conversation-id formation-{name} :reply-with join-{name})')


def expect_reply(sock, head, reason, what):
    reply = read_frame(sock, 30)
    check(reply is not None, f"{what}: the leader closed without answering")
    text = reply.decode(errors="replace")
    check(text.lower().startswith("(" + head) and reason in text,
          f"{what}: expected {head} with {reason}, got {text}")
    said = re.search(r":reason ([^ )]+)", text)
    log(f"{what}: {head} {said.group(1) if said else text[:120]}")
    return text


def test_interrupt():
    """6d. Ctrl-C on scripts/piconet stops every process it started; the
    leader ends the run cleanly (cancel to every follower) and writes every
    completed step; the launcher exits non-zero."""
    scenario = scenario_file("integration", "long_lockstep.json")
    work = work_dir("interrupt")
    out = work / "run"
    argv = [sys.executable, ARGS.launcher, "run", str(scenario), "--out", str(out),
            "--bin", ARGS.bin, "--no-progress"]
    launcher_log = open(work / "launcher.log", "wb")
    proc = subprocess.Popen(argv, stdout=launcher_log, stderr=subprocess.STDOUT)
    try:
        progress = out / "logs" / "leader.stdout"
        def steps_done():
            if not progress.exists():
                return -1
            k = -1
            for line in progress.read_text(errors="replace").splitlines():
                m = re.search(r" k=(\d+)", line)
                if m:
                    k = int(m.group(1))
            return k
        wait_for(lambda: steps_done() > 100, 120, "the run to pass step 100")
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(120)
    finally:
        if proc.poll() is None:
            proc.kill()
    said = (work / "launcher.log").read_text(errors="replace")
    check(rc != 0, f"scripts/piconet exited 0 after SIGINT:\n{said}")
    records = load_json(out / "processes.json")
    for name, r in records.items():
        check(r["exit_code"] is not None, f"{name} still running: {r}")
        with contextlib.suppress(ProcessLookupError):
            os.kill(r["pid"], 0)
            raise TestFailure(f"{name} (pid {r['pid']}) is still alive")
    leader_log = (out / "logs" / "leader.log").read_text(errors="replace")
    check("SIGTERM received" in leader_log, f"the leader did not end on the signal:\n{leader_log}")
    summary = load_json(out / "summary.json")
    done = summary["network"]["completed_steps"]
    for n in ["leader"] + follower_names(scenario):
        rows = read_csv(out / f"trace_{n}.csv")
        check(len(rows) == done, f"trace_{n}.csv has {len(rows)} rows, {done} steps completed")
    for n in follower_names(scenario):
        flog = (out / "logs" / f"{n}.log").read_text(errors="replace")
        check("the leader ended the run early (shutdown" in flog,
              f"follower {n} did not get the leader's cancel:\n{flog}")
    log(f"interrupted at step {done}: every process ended ("
        + ", ".join(f"{n} {r['exit_code']}" for n, r in records.items())
        + f"), launcher {rc}, traces complete up to the last step")


def test_bad_peers():
    """7. Bad peers get the right answer (not-understood, refuse, a closed
    session, a timeout) while the real followers' run completes unchanged."""
    scenario = scenario_file("integration", "deep_formation.json")
    work = work_dir("bad_peers")
    short = shortened(scenario, ARGS.steps, work)
    local = work / "local"
    run_local(short, local)
    names = follower_names(short)
    leader = Leader(short, work / "network", "--handshake-timeout", "2")
    procs = []
    try:
        # Connects and says nothing: closed after the handshake timeout.
        started = time.monotonic()
        with socket.create_connection(leader.address, timeout=10) as s:
            check(closed_by_peer(s, 60), "silent client: session not closed")
        check("has not joined within" in leader.text(),
              f"silent client: closed, but not by the handshake timeout:\n{leader.text()}")
        log(f"silent client: closed after {time.monotonic() - started:.2f} s "
            f"(handshake timeout 2 s)")
        # Garbage that is not a frame: its first 4 bytes announce 1.2 GB.
        with socket.create_connection(leader.address, timeout=10) as s:
            s.sendall(b"GET / HTTP/1.1\r\nHost: x\r\n\r\n")
            check(closed_by_peer(s, 30), "garbage: session not closed")
        log("garbage bytes (HTTP request): session closed")
        # An oversized frame header: refused before its body is sent.
        with socket.create_connection(leader.address, timeout=10) as s:
            s.sendall(struct.pack(">I", 64 * 1024 + 1))
            check(closed_by_peer(s, 30), "oversized frame: session not closed")
        log("oversized frame header (65537 bytes): session closed")
        # Each answered not-understood, then closed: a connection that has
        # not joined is closed after its first bad frame.
        for text, reason, what in [
                # A frame whose body is not a message.
                ("(this is not : a message", "bad-message", "garbage frame"),
                # A valid frame with an unknown performative.
                ('(frobnicate :sender (agent-identifier :name x) :content "hi")', "bad-message",
                 "unknown performative"),
                # A well-formed message with a performative the conversation does not use.
                (subscribe_text("x").replace("(subscribe", "(propose", 1), "unexpected", "propose"),
                # A step before joining.
                (subscribe_text("x").replace("(subscribe", "(inform", 1), "unexpected",
                 "inform before joining")]:
            with socket.create_connection(leader.address, timeout=10) as s:
                s.sendall(frame(text))
                expect_reply(s, "not-understood", reason, what)
                check(closed_by_peer(s, 30), f"{what}: not closed after its first bad frame")
        # Subscribes that are refused (each closes its session).
        for text, reason, what in [
                (subscribe_text("f1", ontology="weather"), "bad-ontology", "wrong ontology"),
                (subscribe_text("f1").replace("fipa-subscribe", "fipa-request"), "bad-protocol",
                 "wrong protocol"),
                (subscribe_text("nobody"), "unknown-robot", "unknown robot")]:
            with socket.create_connection(leader.address, timeout=10) as s:
                s.sendall(frame(text))
                expect_reply(s, "refuse", reason, what)
                check(closed_by_peer(s, 30), f"{what}: session not closed after the refuse")
        # A duplicate name: a hand-made f1 joins, a second f1 is refused, the
        # hand-made one leaves before the run and frees its place.
        with socket.create_connection(leader.address, timeout=10) as first:
            first.sendall(frame(subscribe_text("f1")))
            expect_reply(first, "agree", "assignment", "hand-made f1")
            with socket.create_connection(leader.address, timeout=10) as second:
                second.sendall(frame(subscribe_text("f1")))
                expect_reply(second, "refuse", "duplicate-robot", "second f1")
        wait_for(lambda: "left before the run started" in leader.text(), 30,
                 "the leader to free f1's place")
        # The real followers: their run is the one simulate() computes.
        procs = [start_follower(n, leader.uri, work / "network" / "followers") for n in names]
        code = leader.wait()
        check(code == 0, f"leader exited {code}\n{leader.text()}")
        for p, n in zip(procs, names):
            check(p.wait(60) == 0, f"follower {n} exited {p.returncode}")
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
        leader.kill()
    compare_traces(local, work / "network", ["leader"] + names, "the run with bad peers")
    log("the real followers' run equals simulate() bit for bit")


def test_rfcomm():
    """8. The RFCOMM backend is built in; opening it here gives the clear error."""
    work = work_dir("rfcomm")
    scenario = scenario_file("integration", "realtime_three.json")
    r = subprocess.run([follower_bin(), "--name", "f1", "--connect", "rfcomm://00:1A:7D:DA:71:13/1",
                        "--out", str(work / "f1")],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=60)
    said = r.stdout.decode(errors="replace")
    check(r.returncode != 0, f"follower over rfcomm exited 0: {said}")
    check("bluetooth" in said.lower(), f"the follower's error does not name Bluetooth: {said}")
    log(f"follower --connect rfcomm://...: {said.strip().splitlines()[-1]}")
    r = subprocess.run([leader_bin(), "--scenario", str(scenario), "--listen", "rfcomm://any/1",
                        "--insecure-listen", "--out", str(work / "leader")],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=60)
    said = r.stdout.decode(errors="replace")
    check(r.returncode != 0, f"leader over rfcomm exited 0: {said}")
    check("bluetooth" in said.lower(), f"the leader's error does not name Bluetooth: {said}")
    log(f"leader --listen rfcomm://any/1: {said.strip().splitlines()[-1]}")
    r = subprocess.run([follower_bin(), "--name", "f1", "--connect", "rfcomm://00:1A:7D/1"],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=60)
    said = r.stdout.decode(errors="replace")
    check(r.returncode != 0 and "00:1A:7D" in said, f"bad address not named: {said}")
    log(f"follower --connect rfcomm://00:1A:7D/1: {said.strip().splitlines()[-1]}")


# --------------------------------------------------------------------------
# Hostile peers against an authenticated piconet (issue 12, label hostile).
# Each runs the real leader and followers with a key, lets a peer without
# it (or with a recorded session) attack, and compares the formation's
# result with `leader --local`: the attack changes nothing.

sys.path.insert(0, str(Path(__file__).resolve().parent))
import doc_follower as auth  # noqa: E402 (session_key and frame_tag, from PROTOCOL.md)


def keyed_run(name, steps):
    """A work folder, a key file, the four-robot formation cut to `steps`
    steps and its `leader --local` result."""
    work = work_dir(name)
    key = work / "piconet.key"
    key.write_text(os.urandom(32).hex() + "\n")
    short = shortened(scenario_file("examples", "formation_four_robots.json"), steps, work,
                      transport={"join_timeout": 60.0})
    run_local(short, work / "local")
    return work, key, short


def finish_keyed_run(work, leader, procs, names, what):
    """Waits for the real run; its traces and summary equal leader --local's."""
    code = leader.wait()
    check(code == 0, f"leader exited {code}\n{leader.text()}")
    for p, n in zip(procs, names):
        check(p.wait(60) == 0, f"follower {n} exited {p.returncode}")
    compare_traces(work / "local", work / "network", ["leader"] + names, what)
    summary = load_json(work / "network" / "summary.json")
    check(summary["network"].get("lost", []) == [], f"{what}: lost {summary['network']}")
    compare_summaries(work / "local", work / "network")


def hello_exchange(sock, robot):
    """Our hello, the leader's; returns (our nonce, the leader's)."""
    nonce = os.urandom(16)
    sock.sendall(frame(f"piconet-auth 1 follower {robot} {nonce.hex()}"))
    reply = read_frame(sock, 30)
    check(reply is not None and reply.startswith(b"piconet-auth 1 leader "),
          f"the leader did not answer the hello: {reply!r}")
    return nonce, bytes.fromhex(reply.split()[-1].decode())


def test_hostile_fake_f1():
    """A peer without the key tries to join as f1 before the real f1: a bare
    subscribe, then a hello and a subscribe with a made-up MAC. Both are
    closed unanswered; the real formation joins and its result equals
    `leader --local`."""
    work, key, short = keyed_run("hostile_fake_f1", ARGS.steps)
    names = follower_names(short)
    leader = Leader(short, work / "network", "--key", str(key))
    procs = []
    try:
        with socket.create_connection(leader.address, timeout=10) as s:
            started = time.monotonic()
            s.sendall(frame(subscribe_text("f1")))
            check(read_frame(s, 30) is None, "bare subscribe: answered, or not closed")
            log(f"bare subscribe as f1: closed unanswered in "
                f"{(time.monotonic() - started) * 1e3:.0f} ms")
        time.sleep(1.1)  # the leader logs a stranger's refusal once a second at most
        with socket.create_connection(leader.address, timeout=10) as s:
            hello_exchange(s, "f1")
            s.sendall(frame(subscribe_text("f1").encode() + bytes(8) + os.urandom(32)))
            check(read_frame(s, 30) is None, "made-up MAC: answered, or not closed")
        wait_for(lambda: leader.text().count("not authenticated") >= 2, 30,
                 "the leader to log both refusals")
        refusals = [l for l in leader.text().splitlines() if "not authenticated" in l]
        log("leader: " + refusals[0].split(" ", 2)[-1])
        log("leader: " + refusals[1].split(" ", 2)[-1])
        procs = [start_follower(n, leader.uri, work / "network" / "followers", "--key", str(key))
                 for n in names]
        finish_keyed_run(work, leader, procs, names, "the run after a fake f1")
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
        leader.kill()
    log("the real f1 joined; the run equals leader --local bit for bit, lost: []")


def test_hostile_replayed_join():
    """A recorded join (the bytes a key holder sent: its hello and its sealed
    subscribe) sent again on a new connection: the leader's fresh nonce makes
    the recorded MAC wrong, so the replay is closed without an agree; the
    real formation's result equals `leader --local`."""
    work, key, short = keyed_run("hostile_replayed_join", ARGS.steps)
    names = follower_names(short)
    secret = bytes.fromhex(key.read_text().split()[0])
    leader = Leader(short, work / "network", "--key", str(key))
    procs = []
    try:
        # The recording: a holder of the key joins as f1, then leaves
        # before the run (its place is freed).
        with socket.create_connection(leader.address, timeout=10) as s:
            nonce = os.urandom(16)
            hello = frame(f"piconet-auth 1 follower f1 {nonce.hex()}")
            s.sendall(hello)
            reply = read_frame(s, 30)
            ks = auth.session_key(secret, bytes.fromhex(reply.split()[-1].decode()), nonce, "f1")
            body = subscribe_text("f1").encode()
            sealed = frame(body + bytes(8) + auth.frame_tag(ks, b"F", 0, body))
            s.sendall(sealed)
            agree = read_frame(s, 30)
            check(agree is not None and agree.startswith(b"(agree"),
                  f"the recorded join was not agreed: {agree!r}")
            recorded = hello + sealed
        wait_for(lambda: "left before the run started" in leader.text(), 30,
                 "the leader to free f1's place")
        with socket.create_connection(leader.address, timeout=10) as s:
            s.sendall(recorded)
            first = read_frame(s, 30)
            check(first is not None and first.startswith(b"piconet-auth 1 leader "),
                  f"replay: expected the leader's hello, got {first!r}")
            check(closed_by_peer(s, 30), "replay: the session was not closed")
        wait_for(lambda: "wrong MAC" in leader.text(), 30, "the leader to refuse the replay")
        log("replayed join: " + [l for l in leader.text().splitlines()
                                 if "wrong MAC" in l][0].split(" ", 2)[-1])
        procs = [start_follower(n, leader.uri, work / "network" / "followers", "--key", str(key))
                 for n in names]
        finish_keyed_run(work, leader, procs, names, "the run after a replayed join")
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
        leader.kill()
    log("the real formation's run equals leader --local bit for bit, lost: []")


def test_hostile_cancel():
    """While an authenticated run goes, peers without the key send `cancel`
    as f1 (bare, and after a hello with a made-up MAC): not acted on, the run
    completes equal to `leader --local`. Then a fake leader without the key
    sends a follower with --key a bare agree and a bare cancel: the follower
    acts on neither (exit 4, naming the check, no trace)."""
    work, key, short = keyed_run("hostile_cancel", 10 * ARGS.steps)
    names = follower_names(short)
    leader = Leader(short, work / "network", "--key", str(key), "--progress")
    procs = []
    cancel = ('(cancel :sender (agent-identifier :name f1) :receiver (set (agent-identifier '
              ':name leader)) :content "(end :reason shutdown)" :language fipa-sl :ontology '
              'piconet-formation :protocol fipa-subscribe :conversation-id formation-f1)')
    try:
        procs = [start_follower(n, leader.uri, work / "network" / "followers", "--key", str(key))
                 for n in names]
        wait_for(lambda: progress_k(leader) >= 0, 120, "the run to start")
        sent_at = progress_k(leader)
        with socket.create_connection(leader.address, timeout=10) as s:
            s.sendall(frame(cancel))
            check(closed_by_peer(s, 30), "bare cancel: the session was not closed")
        with socket.create_connection(leader.address, timeout=10) as s:
            hello_exchange(s, "f1")
            s.sendall(frame(cancel.encode() + bytes(8) + os.urandom(32)))
            check(closed_by_peer(s, 30), "cancel with a made-up MAC: the session was not closed")
        log(f"two unauthenticated cancels as f1 sent from step {sent_at}")
        finish_keyed_run(work, leader, procs, names, "the run with unauthenticated cancels")
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
        leader.kill()
    log("the run completed equal to leader --local bit for bit, lost: []")

    # A fake leader without the key, against a real follower with it.
    with socket.create_server(("127.0.0.1", 0)) as server:
        port = server.getsockname()[1]
        follower = start_follower("f1", f"tcp://127.0.0.1:{port}", work / "fake_leader",
                                  "--key", str(key))
        try:
            server.settimeout(30)
            conn, _ = server.accept()
            with conn:
                hello = read_frame(conn, 30)
                check(hello is not None and hello.startswith(b"piconet-auth 1 follower f1 "),
                      f"the follower did not send its hello: {hello!r}")
                conn.sendall(frame(f"piconet-auth 1 leader {os.urandom(16).hex()}"))
                conn.sendall(frame(cancel.replace("name f1) :receiver (set (agent-identifier "
                                                  ":name leader))", "name leader) :receiver "
                                                  "(set (agent-identifier :name f1))")))
                rc = follower.wait(60)
        finally:
            if follower.poll() is None:
                follower.kill()
    said = (work / "fake_leader" / "f1.log").read_text(errors="replace")
    check(rc == 4, f"the follower exited {rc} on an unauthenticated cancel (4 expected):\n{said}")
    check("not authenticated" in said and "wrong MAC" in said,
          f"the follower did not name the check:\n{said}")
    log("fake leader's bare cancel: follower exit 4: "
        + [l for l in said.splitlines() if "wrong MAC" in l][0].split(" ", 2)[-1][:160])


def test_hostile_idle_connections():
    """300 idle connections, far over the cap on unjoined connections (64):
    those over the cap are closed at once (the leader logs it rate-limited,
    with a count) and the leader keeps its descriptors; once the flood ends
    the real followers join and the result equals `leader --local`. (While
    64 idle connections hold the cap, a real follower is closed too: the
    handshake timeout frees the places.)"""
    work = work_dir("hostile_idle_connections")
    short = shortened(scenario_file("examples", "formation_four_robots.json"), ARGS.steps, work,
                      transport={"join_timeout": 60.0})
    run_local(short, work / "local")
    names = follower_names(short)
    leader = Leader(short, work / "network", "--handshake-timeout", "30")
    idle, procs = [], []
    try:
        for _ in range(300):
            idle.append(socket.create_connection(leader.address, timeout=10))
        wait_for(lambda: "closing a new one" in leader.text(), 30, "the cap to be logged")
        closed = sum(1 for s in idle if closed_by_peer(s, 0.05))
        check(closed >= 300 - 64, f"{closed} of 300 idle connections closed, expected >= 236")
        log(f"300 idle connections: {closed} closed at once (cap 64); leader: "
            + [l for l in leader.text().splitlines() if "closing a new one" in l][-1]
            .split(" ", 2)[-1])
        for s in idle:
            s.close()
        procs = [start_follower(n, leader.uri, work / "network" / "followers") for n in names]
        code = leader.wait()
        check(code == 0, f"leader exited {code}\n{leader.text()}")
        for p, n in zip(procs, names):
            check(p.wait(60) == 0, f"follower {n} exited {p.returncode}")
    finally:
        for s in idle:
            s.close()
        for p in procs:
            if p.poll() is None:
                p.kill()
        leader.kill()
    compare_traces(work / "local", work / "network", ["leader"] + names, "the run after a flood")
    lines = [l for l in leader.text().splitlines() if "closing a new one" in l]
    check(len(lines) <= 5, f"the cap was logged {len(lines)} times, not rate-limited")
    log(f"the run equals leader --local bit for bit; the cap logged {len(lines)} time(s)")


def test_insecure_listen():
    """Without a key the leader listens on loopback only: tcp://0.0.0.0 is
    refused (exit 2, naming the rule and the way out); with --insecure-listen
    it listens and warns once that anyone can join."""
    work = work_dir("insecure_listen")
    scenario = scenario_file("examples", "formation_four_robots.json")
    r = subprocess.run([leader_bin(), "--scenario", str(scenario), "--listen", "tcp://0.0.0.0:0",
                        "--out", str(work / "refused")],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=60)
    said = r.stdout.decode(errors="replace")
    check(r.returncode == 2 and "loopback only" in said and "--insecure-listen" in said,
          f"leader on 0.0.0.0 without a key: exit {r.returncode}: {said}")
    log(f"no key, --listen tcp://0.0.0.0:0: exit 2: {said.strip()[:150]}...")
    proc = subprocess.Popen([leader_bin(), "--scenario", str(scenario), "--listen",
                             "tcp://0.0.0.0:0", "--insecure-listen", "--out", str(work / "open")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        line = proc.stdout.readline().decode()
        check(line.startswith("listening tcp://0.0.0.0:"), f"--insecure-listen: {line!r}")
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=60)
    warnings = [l for l in err.decode(errors="replace").splitlines() if "without a key" in l]
    check(len(warnings) == 1, f"--insecure-listen: expected one warning, got {warnings}")
    log("--insecure-listen: " + warnings[0].split(" ", 2)[-1])
    r = subprocess.run([leader_bin(), "--scenario", str(scenario), "--key", str(work / "none"),
                        "--out", str(work / "nokey")],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=60)
    said = r.stdout.decode(errors="replace")
    check(r.returncode == 2 and "cannot be read" in said, f"--key of no file: {said}")
    (work / "short.key").write_text("00112233\n")
    r = subprocess.run([leader_bin(), "--scenario", str(scenario), "--key",
                        str(work / "short.key"), "--out", str(work / "short")],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=60)
    said = r.stdout.decode(errors="replace")
    check(r.returncode == 2 and "4 bytes: must be 16 to 64 bytes" in said,
          f"--key of a 4-byte key: exit {r.returncode}: {said}")
    log(f"a 4-byte key: exit 2: {said.strip()}")



# --------------------------------------------------------------------------
# Attacks by a joined peer (issue 12): code shared with scripts/attack-study.


def padded(body, size):
    """A message body grown to `size` bytes by a user parameter the leader
    ignores (` :X-pad #N"xx...`, a byte-length string, before its last ')'):
    still a valid state."""
    overhead = len(b' :X-pad #"')
    n = size - len(body) - overhead
    n -= len(str(n))
    return body[:-1] + b" :X-pad #%d\"%s)" % (n, b"x" * n)


class MemberProxy:
    """A hostile member of the formation: a peer between a real follower and
    the leader that relays every frame both ways and changes what the
    follower says. `rewrite(k, body)` gets each state (k = its :k) and
    returns the bytes to send instead, or None to relay it as it is. From
    the first state with k >= `flood_from` on, it sends nothing of the
    follower's any more but 1-byte frames as fast as it can, and stops
    reading the leader's (the attack "1-byte frames, never reading"). With
    `key` (the piconet key: a key holder in the middle) it answers the
    follower's hello as a leader would and says its own to the leader
    (PROTOCOL.md section 13), checking nothing and sealing every frame it
    sends afresh. `changed` counts the states it changed or the frames it
    flooded; `first_change_at` is the monotonic time of the first."""

    STATE_K = re.compile(rb'\(state :k (\d+) ')

    STEP_K = re.compile(rb'\(step :k (\d+) ')

    def __init__(self, leader_address, rewrite=None, flood_from=None, key=None, inject=None):
        self.leader_address = leader_address
        self.rewrite = rewrite
        self.flood_from = flood_from
        self.key = key
        # (k0, body): before the leader's first step with k >= k0 reaches
        # the follower, `body` does (sealed with the proxy's own session key
        # when it has the key, bare otherwise).
        self.inject = inject
        self.changed = 0
        self.first_change_at = None
        self.flooding = False
        self.server = socket.create_server(("127.0.0.1", 0))
        self.uri = f"tcp://127.0.0.1:{self.server.getsockname()[1]}"
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _changed(self):
        if self.first_change_at is None:
            self.first_change_at = time.monotonic()
        self.changed += 1

    def _serve(self):
        self.server.settimeout(120)
        try:
            follower, _ = self.server.accept()
        except OSError:
            return
        leader = socket.create_connection(self.leader_address, timeout=30)
        self.seal_up = self.seal_down = None
        if self.key is not None:
            hello = read_frame(follower, 30)  # piconet-auth 1 follower ROBOT NONCE
            _, _, _, robot, follower_nonce = hello.decode().split()
            ours = os.urandom(16)
            follower.sendall(frame(f"piconet-auth 1 leader {ours.hex()}"))
            down_key = auth.session_key(self.key, ours, bytes.fromhex(follower_nonce), robot)
            theirs = os.urandom(16)
            leader.sendall(frame(f"piconet-auth 1 follower {robot} {theirs.hex()}"))
            reply = read_frame(leader, 30)
            up_key = auth.session_key(self.key, bytes.fromhex(reply.split()[-1].decode()),
                                      theirs, robot)
            self.seal_up = [up_key, b"F", 0]
            self.seal_down = [down_key, b"L", 0]
        up = threading.Thread(target=self._up, args=(follower, leader), daemon=True)
        up.start()
        try:
            while not self.flooding:
                body = read_frame(leader, None)
                if body is None:
                    break
                if self.seal_down is not None:
                    body = body[:-40]
                m = self.STEP_K.search(body)
                if self.inject is not None and m and int(m.group(1)) >= self.inject[0]:
                    follower.sendall(self._frame(self.seal_down, self.inject[1]))
                    self._changed()
                    self.inject = None
                follower.sendall(self._frame(self.seal_down, body))
        except OSError:
            pass
        if not self.flooding:
            with contextlib.suppress(OSError):
                follower.shutdown(socket.SHUT_WR)
        up.join(120)
        follower.close()
        leader.close()

    def _frame(self, seal, body):
        """A frame of `body` (a received sealed body loses its trailer first)."""
        if seal is None:
            return frame(body)
        return frame(self._sealed(seal, body))

    @staticmethod
    def _sealed(seal, message):
        ks, direction, seq = seal
        seal[2] += 1
        return message + seq.to_bytes(8, "big") + auth.frame_tag(ks, direction, seq, message)

    def _up(self, follower, leader):
        try:
            while True:
                body = read_frame(follower, None)
                if body is None:
                    break
                if self.seal_up is not None:
                    body = body[:-40]
                m = self.STATE_K.search(body)
                k = int(m.group(1)) if body.startswith(b"(inform") and m else None
                if k is not None and self.flood_from is not None and k >= self.flood_from:
                    self.flooding = True
                    while True:
                        leader.sendall(self._frame(self.seal_up, b"x"))
                        self._changed()
                if k is not None and self.rewrite is not None:
                    changed = self.rewrite(k, body)
                    if changed is not None:
                        body = changed
                        self._changed()
                leader.sendall(self._frame(self.seal_up, body))
        except OSError:
            pass
        with contextlib.suppress(OSError):
            leader.shutdown(socket.SHUT_WR)

    def close(self):
        self.server.close()


def padding_from(k0, size=65536):
    """A MemberProxy rewrite: states from step k0 on padded to `size` bytes."""
    return lambda k, body: padded(body, size) if k >= k0 else None


def rows_equal_local_prefix(work, names, what, local=None):
    """Every robot's trace of the network run (work/network) holds the same
    number of rows, each equal to leader --local's (in `local`, by default
    work/local); returns that number."""
    local = Path(local) if local is not None else work / "local"
    rows = {n: (work / "network" / f"trace_{n}.csv").read_bytes().splitlines() for n in names}
    counts = {n: len(r) - 1 for n, r in rows.items()}
    check(len(set(counts.values())) == 1, f"{what}: traces of unequal length: {counts}")
    for n, r in rows.items():
        ref = (local / f"trace_{n}.csv").read_bytes().splitlines()[:len(r)]
        check(r == ref, f"{what}: trace_{n}.csv up to the end differs from leader --local")
    return counts[names[0]]


def out_of_bounds_from(k0):
    """A MemberProxy rewrite: states from step k0 on report x = v = 1.7e308
    (finite: a number the codec reads, out of the bounds of every state)."""
    def rewrite(k, body):
        if k < k0:
            return None
        body = re.sub(rb"(\(robot :name \S+ :x )\S+", rb"\g<1>1.7e308", body)
        return re.sub(rb"( :v )[^ )]+", rb"\g<1>1.7e308", body, count=1)
    return rewrite


def member_attack(name, attack_from, reason, victim_told, **proxy):
    """A hostile member: f3 of the four-robot formation reaches the leader
    through a MemberProxy(**proxy) that attacks from step `attack_from` on.
    The leader must drop f3 with summary.json's network.dropped reason
    starting with `reason` (formatted with the step), end the lockstep run
    (peer-lost, exit 1) with every robot's trace complete up to the step
    before the attack and equal to `leader --local`'s, and cancel the other
    followers (exit 0); f3 exits 4, its log containing `victim_told` (what
    the leader said) unless None. Returns (proxy, rows, reason, ms from the
    first attack to the leader's end)."""
    work = work_dir(name)
    short = shortened(scenario_file("examples", "formation_four_robots.json"), ARGS.steps, work,
                      transport={"join_timeout": 60.0})
    run_local(short, work / "local")
    names = follower_names(short)
    victim = "f3"
    leader = Leader(short, work / "network")
    attacker = MemberProxy(leader.address, **proxy)
    procs = {}
    try:
        procs = {n: start_follower(n, attacker.uri if n == victim else leader.uri,
                                   work / "network" / "followers") for n in names}
        code = leader.wait(120)
        ended_at = time.monotonic()
        text = leader.text()
        check(code == 1, f"leader exited {code}, expected 1\n{text}")
        for n in names:
            rc = procs[n].wait(60)
            if n == victim:
                check(rc == 4, f"{victim} (not understood, then closed) exited {rc}, expected 4")
            else:
                check(rc == 0, f"follower {n} exited {rc} after the leader's cancel")
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
        leader.kill()
        attacker.close()
    check(attacker.changed >= 1, f"{name}: the attack never started")
    summary = load_json(work / "network" / "summary.json")
    dropped = summary["network"]["dropped"]
    expected = reason.format(k=attack_from)
    check(len(dropped) == 1 and dropped[0]["robot"] == victim
          and dropped[0]["reason"].startswith(expected),
          f"summary.json's network.dropped: {dropped}, expected f3 for '{expected}...'")
    check(summary["network"]["lost"] == [victim], f"lost: {summary['network']['lost']}")
    if victim_told is not None:
        said = (work / "network" / "followers" / f"{victim}.log").read_text(errors="replace")
        check(victim_told in said, f"{victim} was not told '{victim_told}':\n{said[-2000:]}")
    rows = rows_equal_local_prefix(work, ["leader"] + names, name)
    check(rows == attack_from,
          f"{rows} rows recorded, expected {attack_from} (steps 0..{attack_from - 1})")
    # The bad value reached no other robot: every trace is leader --local's
    # up to the step before the attack, and nothing was recorded after it.
    ms = (ended_at - attacker.first_change_at) * 1e3
    log(f"{attacker.changed} frame(s) changed or flooded; the leader ended {ms:.0f} ms after "
        f"the first; dropped: {dropped[0]['reason'][:160]}")
    log(f"every trace complete up to step {rows - 1} and equal to leader --local's; "
        "the other followers exited 0")
    return attacker, rows, dropped[0]["reason"], ms


def test_hostile_padded_replies():
    """A peer relaying f3's states padded to 64 KiB (a user parameter the
    leader ignores: valid states, 100 times what a state needs) from step 50
    on. The leader refuses the first padded frame unread (over f3's reply
    budget, PROTOCOL.md section 9), answers not-understood naming the budget
    and drops f3; the lockstep run ends (peer-lost) with summary.json naming
    f3 in network.dropped, every robot's trace complete up to step 49 and
    equal to `leader --local`'s, and the other followers exit 0."""
    member_attack("hostile_padded_replies", 50,
                  "over budget: reply budget: a frame of 65540 bytes after step-{k}",
                  "reply budget", rewrite=padding_from(50))


def test_hostile_bad_values():
    """A peer between f3 and the leader reports f3 at x = v = 1.7e308 from
    step 50 on (finite, so the codec reads it; out of the bounds of every
    state, PROTOCOL.md section 7). The leader refuses the state with
    not-understood naming the field, drops f3 and relays the value to nobody:
    f3's dependents never see it, every trace is `leader --local`'s up to
    step 49, and the other followers exit 0."""
    member_attack("hostile_bad_values", 50, "bad value: state.robot.x = 1.7e+308: must be finite",
                  "state.robot.x = 1.7e+308", rewrite=out_of_bounds_from(50))


def test_hostile_one_byte_frames():
    """A joined peer (f3's connection) that from step 50 on sends nothing but
    1-byte frames as fast as it can and stops reading the leader's: the
    leader charges every frame to f3's reply budget, drops it once the budget
    of step 50 is spent (it neither grows nor spins), ends the run with every
    trace `leader --local`'s up to step 49, and cancels the others (exit 0)."""
    attacker, _, _, ms = member_attack("hostile_one_byte_frames", 50,
                                       "over budget: reply budget: a frame of ", None,
                                       flood_from=50)
    check(ms < 10_000, f"the leader took {ms:.0f} ms to drop the flooding peer")


def test_stalled_follower_lockstep():
    """A follower stopped (SIGSTOP) in a lockstep run: the leader's reply
    timeout (--reply-timeout 3) fires before the other followers'
    leader-silence timeout (--leader-timeout 15: longer, as by default 90 s
    against 60 s, with a margin for a loaded machine): the leader ends the run with cancel (peer-lost) naming the
    stalled follower, the others exit 0 with their traces complete, and every
    trace of the run equals `leader --local`'s up to the stall."""
    work = work_dir("stalled_follower_lockstep")
    # Long enough that the run cannot end between the progress line and the
    # SIGSTOP on an idle machine (lockstep runs thousands of steps a second);
    # it ends at the stall, so the length costs only leader --local's time.
    short = shortened(scenario_file("examples", "formation_four_robots.json"), 60000, work,
                      transport={"join_timeout": 60.0})
    run_local(short, work / "local")
    names = follower_names(short)
    victim = "f2"
    leader = Leader(short, work / "network", "--progress", "--reply-timeout", "3")
    procs = {}
    try:
        procs = {n: start_follower(n, leader.uri, work / "network" / "followers",
                                   "--leader-timeout", "15") for n in names}
        wait_for(lambda: progress_k(leader) > 50, 120, "the run to start")
        os.kill(procs[victim].pid, signal.SIGSTOP)
        stopped_at = time.monotonic()
        code = leader.wait(120)
        ended_after = time.monotonic() - stopped_at
        text = leader.text()
        check(code == 1, f"leader exited {code}, expected 1\n{text}")
        check(any("no reply to step" in l and f"from {victim}" in l for l in text.splitlines()),
              f"the leader's error does not name {victim}:\n{text[-3000:]}")
        for n in names:
            if n == victim:
                continue
            rc = procs[n].wait(60)
            check(rc == 0, f"follower {n} exited {rc} after the leader's cancel, expected 0\n"
                  + (work / "network" / "followers" / f"{n}.log").read_text(errors="replace")[-2000:])
    finally:
        for p in procs.values():
            if p.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(p.pid, signal.SIGCONT)
                p.kill()
        leader.kill()
    summary = load_json(work / "network" / "summary.json")
    error = summary["network"].get("error", "")
    check(f"from {victim}" in error and "no reply to step" in error,
          f"summary.json's network.error does not name {victim}: {summary['network']}")
    rows = rows_equal_local_prefix(work, ["leader"] + names, "stalled run")
    # The others' own traces: complete up to the step the leader cancelled
    # (they answered it), each row equal to leader --local's.
    for n in names:
        if n == victim:
            continue
        own = (work / "network" / "followers" / n / f"trace_{n}.csv")
        got, ref = read_csv(own), read_csv(work / "local" / f"trace_{n}.csv")
        check(len(got) >= rows, f"{n}'s own trace has {len(got)} rows, the leader's {rows}")
        for i, g in enumerate(got):
            for c in ("k", "t", "x", "y", "theta", "v", "omega"):
                check(g[c] == ref[i][c], f"{n}'s own trace differs at row {i}, column {c}")
    log(f"{victim} stopped at step ~{rows}: the leader ended {ended_after:.1f} s later: {error}")
    log("the other followers exited 0 with their traces complete")


def test_leadership_local():
    """Leadership that moves, the way a user runs it: `leader --local` on the
    shipped example (a scheduled change to f1 at 40 s, f1 lost at 80 s, f2 the
    next in line) writes traces that name the master of every step and a
    summary with both handovers; scripts/handover-study reads them; a piconet
    of processes in realtime refuses the scenario (exit 2): it does not hand
    over yet."""
    scenario = Path(ARGS.source) / "scenarios" / "examples" / "handover_three_robots.json"
    out = work_dir("leadership_local")
    r = subprocess.run([leader_bin(), "--scenario", str(scenario), "--out", str(out / "run"),
                        "--local"], capture_output=True, text=True, timeout=300)
    check(r.returncode == 0, f"leader --local exited {r.returncode}: {r.stderr[-2000:]}")
    expected = {}  # k -> master, at the boundaries
    for k, m in ((0, "leader"), (7999, "leader"), (8000, "f1"), (15999, "f1"), (16000, "-"),
                 (16100, "-"), (16101, "f2"), (24000, "f2")):
        expected[k] = m
    for name in ("leader", "f1", "f2"):
        with open(out / "run" / f"trace_{name}.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        check(len(rows) == 24001, f"trace_{name}.csv has {len(rows)} rows, expected 24001")
        check("master" in rows[0], f"trace_{name}.csv has no master column")
        for k, m in expected.items():
            check(rows[k]["master"] == m,
                  f"trace_{name}.csv row {k}: master {rows[k]['master']!r}, expected {m!r}")
    summary = load_json(out / "run" / "summary.json")
    h = summary["leadership"]["handovers"]
    got = [(e["from"], e["to"], e["why"]) for e in h]
    check(got == [("leader", "f1", "scheduled"), ("f1", "f2", "lost")], f"handovers {got}")
    check(abs(h[1]["gap"] - 0.51) < 1e-9, f"the second gap is {h[1]['gap']}, expected 0.51 s")
    study = subprocess.run([str(Path(ARGS.source) / "scripts" / "handover-study"), "--bin",
                            ARGS.bin, "--lost-after", "0.5", "2", "--", str(scenario)],
                           capture_output=True, text=True, timeout=300)
    check(study.returncode == 0, f"handover-study exited {study.returncode}: {study.stderr}")
    check("| 0.5 | f1 -> f2 at 80.505 s | lost | 0.51 |" in study.stdout, study.stdout)
    check("| 2 | f1 -> f2 at 82.005 s | lost | 2.01 |" in study.stdout, study.stdout)
    realtime = load_json(scenario)
    realtime["clock"] = {"mode": "realtime", "rate_hz": 50}
    (out / "realtime.json").write_text(json.dumps(realtime))
    r = subprocess.run([leader_bin(), "--scenario", str(out / "realtime.json"), "--out",
                        str(out / "net")], capture_output=True, text=True, timeout=60)
    check(r.returncode == 2 and "leadership" in r.stderr,
          f"a realtime piconet run of a leadership scenario: exit {r.returncode}: {r.stderr}")
    log(f"handovers {got}; a realtime piconet run refused: {r.stderr.strip()}")


def test_hostile_claim_leadership():
    """A peer in the middle of f2's link to the master of an authenticated
    lockstep run whose leadership moves (scheduled_lost, the change to f1 due
    at step 100) slips f2, before step 50, a handover naming f1 as the master
    at the peer's own endpoint:
      - without the key the frame has no valid MAC: f2 refuses it unread
        (PROTOCOL.md section 13) and leaves;
      - with the key (a key holder in the middle, sealing afresh) the frame
        is read, but its endpoint is not the one the agree gave for f1: f2
        leaves naming handover.endpoint (section 15: the endpoint is the
        agree's, never one a handover names).
    Either way f2 never connects to the peer's endpoint, the leader ends the
    lockstep run (f2 lost, exit 1) and no one takes over."""
    for keyed in (False, True):
        work = work_dir("hostile_claim_leadership" + ("_keyed" if keyed else ""))
        key = work / "piconet.key"
        key.write_text(os.urandom(32).hex() + "\n")
        scenario = leadership_scenario(work, "scheduled_lost")
        rogue = socket.create_server(("127.0.0.1", 0))
        rogue.settimeout(0)
        port = rogue.getsockname()[1]
        content = (f'(handover :k 50 :to f1 :endpoint "tcp://127.0.0.1:{port}" :why scheduled '
                   f':out () :robots ((robot :name f2 :x 0 :y 0 :theta 0 :v 0 :omega 0)))')
        forged = ("(inform :sender (agent-identifier :name leader) :receiver (set "
                  f"(agent-identifier :name f2)) :content #{len(content)}\"{content} "
                  ":language fipa-sl :ontology piconet-formation :protocol fipa-subscribe "
                  ":conversation-id formation-f2)").encode()
        leader = Leader(scenario, work / "network", "--key", str(key))
        proxy = MemberProxy(leader.address, inject=(50, forged),
                            key=bytes.fromhex(key.read_text().strip()) if keyed else None)
        followers = work / "network" / "followers"
        candidate = ("--key", str(key), "--scenario", str(scenario), "--listen",
                     "tcp://127.0.0.1:0")
        procs = {}
        try:
            procs = {"f1": start_follower("f1", leader.uri, followers, *candidate),
                     "f2": start_follower("f2", proxy.uri, followers, *candidate)}
            code = leader.wait(120)
            check(code == 1, f"leader exited {code}, expected 1\n{leader.text()}")
            rc = {n: p.wait(60) for n, p in procs.items()}
        finally:
            for p in procs.values():
                if p.poll() is None:
                    p.kill()
            leader.kill()
            proxy.close()
        check(proxy.changed == 1, "the forged handover was never sent")
        said = (followers / "f2.log").read_text(errors="replace")
        told = "handover.endpoint" if keyed else "refused what came from the leader"
        check(rc["f2"] == 4 and told in said,
              f"f2 exited {rc['f2']}, expected 4 with '{told}':\n{said[-3000:]}")
        check(rc["f1"] == 0, f"f1 exited {rc['f1']} after the leader's cancel")
        try:
            rogue.accept()
            raise TestFailure("a robot connected to the endpoint the forged handover named")
        except BlockingIOError:
            pass
        finally:
            rogue.close()
        check(not list((followers / "f1").glob("master_from_*")), "f1 took over")
        line = [l for l in said.splitlines() if told in l][0]
        log(f"{'with' if keyed else 'without'} the key: f2 left: {line.split(' ', 3)[-1][:200]}; "
            "no connection to the forged endpoint; the leader ended the run (exit 1)")


def leadership_scenario(work, variant):
    """A short run of the three-robot handover example (400 steps of 5 ms)
    whose handovers fall inside it:
      scheduled_lost: a change to f1 at 0.5 s (the leader follows f1), f1
        lost at 1.2 s, f2 takes over after lost_after = 0.1 s (the leader
        and f2 follow it; f1 stands still);
      silent_paged: faults links whose disconnect from 0.6 s silences the
        leader; f1 takes over after 0.1 s over its own faults link and pages
        its robot (page_time 0.02 s, wait_for_robots), the leader stops."""
    examples = Path(ARGS.source) / "scenarios" / "examples"
    if variant == "scheduled_lost":
        s = load_json(examples / "handover_three_robots.json")
        s["leadership"] = {"succession": ["f1", "f2"], "changes": [{"t": 0.5, "to": "f1"}],
                           "losses": [{"t": 1.2}], "lost_after": 0.1}
    else:
        s = load_json(examples / "handover_leader_silent.json")
        s["link"]["disconnects"] = [{"from": 0.6, "to": 2.0}]
        s["leadership"].update({"lost_after": 0.1, "page_time": 0.02, "wait_for_robots": True,
                                "old_master": "stop"})
    s["name"] = f"handover_{variant}"
    s["duration"] = 2.0
    path = Path(work) / f"{s['name']}.json"
    path.write_text(json.dumps(s, indent=1))
    return path


def test_leadership_lockstep(variant):
    """Leadership that moves among processes (PROTOCOL.md section 15), in
    lockstep through scripts/piconet: the leader process masters the first
    period, each robot of the line of succession runs as a candidate
    (follower --scenario --listen), a handover sends every robot to the new
    master's endpoint, and the periods merged (leader --merge-periods) give
    every trace and summary.json of leader --local byte for byte. Each
    follower's own trace holds its pose and inputs of every step it followed,
    equal to simulate()'s."""
    work = work_dir(f"leadership_lockstep_{variant}")
    scenario = leadership_scenario(work, variant)
    local, network = work / "local", work / "network"
    run_local(scenario, local)
    _, _, elapsed = launcher(scenario, network)
    names = ["leader", "f1", "f2"]
    compare_traces(local, network, names, what=f"leadership run ({variant})")
    summary = compare_summaries(local, network)
    periods = load_json(network / "summary.json")["network"]["periods"]
    masters = [p["master"] for p in periods]
    expected = {"scheduled_lost": ["leader", "f1", "f2"], "silent_paged": ["leader", "f1"]}[variant]
    check(masters == expected, f"the periods' masters {masters}, expected {expected}")
    got = [(h["from"], h["to"], h["why"]) for h in summary["leadership"]["handovers"]]
    local_rows = {n: {int(r["k"]): r for r in read_csv(local / f"trace_{n}.csv")} for n in names}
    own_rows = {}
    for name in names:
        own = sorted(f for f in (network / "followers" / name).rglob(f"trace_{name}.csv")
                     if not any(p.name.startswith("master_from_") for p in f.parents))
        rows = [r for f in own for r in read_csv(f)]
        own_rows[name] = len(rows)
        for r in rows:
            ref = local_rows[name][int(r["k"])]
            for c in OWN_LINK_COLUMNS:
                check(r[c] == ref[c], f"{name}'s own trace at k = {r['k']}, column {c}: "
                                      f"{r[c]} vs simulate()'s {ref[c]}")
    log(f"{variant}: handovers {got}, periods {masters}, traces and summary equal to "
        f"simulate() bit for bit; own rows {own_rows}; network run {elapsed:.2f} s")


def test_leadership_killed_realtime(variant):
    """Leadership that moves in realtime (PROTOCOL.md section 15, "A lost
    master (realtime)"): the three-robot handover example at 50 Hz for 5 s
    through scripts/piconet, the leader's process killed (SIGKILL) 2 s in.
    Every follower hears nothing for lost_after = 0.3 s, goes to the first
    of the line of succession (f1, which gathers its robots before it
    leads), f2 joins it, and the run completes under f1: the merged
    summary.json records the handover (from the leader to f1, lost), its gap
    and who led when, and the traces carry on after it to the last step.
    Variant `successor`: f1 too is killed 1 s after it took over, and f2,
    the next in line, leads alone to the end. Variant `stopped`: the leader
    is not killed but stopped (SIGSTOP) for 1 s: its robots take the role
    over as from a dead one; continued, it runs on alone beside f1, and the
    merge takes f1's rows from f1's first step on."""
    work = work_dir(f"leadership_killed_realtime_{variant}")
    s = load_json(Path(ARGS.source) / "scenarios" / "examples" / "handover_three_robots.json")
    s["name"] = "handover_killed_realtime"
    s["duration"] = 5.0
    s["dt"] = 0.02
    s["clock"] = {"mode": "realtime", "rate_hz": 50, "stale_after": 0.2}
    s["leadership"] = {"succession": ["f1", "f2"], "lost_after": 0.3}
    scenario = work / "handover_killed_realtime.json"
    scenario.write_text(json.dumps(s, indent=1))
    network = work / "network"
    argv = [sys.executable, ARGS.launcher, "run", str(scenario), "--out", str(network), "--bin",
            ARGS.bin, "--no-progress", "--no-plot"]
    launch = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        leader_log = network / "logs" / "leader.log"
        wait_for(lambda: leader_log.is_file() and "run started" in leader_log.read_text(), 60,
                 "the realtime run to start")
        time.sleep(2.0)
        pid = load_json(network / "processes.json")["leader"]["pid"]
        os.kill(pid, signal.SIGSTOP if variant == "stopped" else signal.SIGKILL)
        killed = time.monotonic()
        if variant == "stopped":
            time.sleep(1.0)
            os.kill(pid, signal.SIGCONT)
        if variant == "successor":
            f1_log = network / "logs" / "f1.log"
            wait_for(lambda: "leads from step" in f1_log.read_text(errors="replace"), 60,
                     "f1 to take over")
            time.sleep(1.0)
            os.kill(load_json(network / "processes.json")["f1"]["pid"], signal.SIGKILL)
        out, _ = launch.communicate(timeout=120)
    finally:
        if launch.poll() is None:
            launch.kill()
    text = out.decode(errors="replace")
    summary_path = network / "summary.json"
    check(summary_path.is_file(), f"no merged summary.json:\n{text}\n{logs_of(network)}")
    summary = load_json(summary_path)
    check(summary["clock"] == "realtime", f"clock {summary['clock']}")
    h = summary["leadership"]["handovers"]
    got = [(e["from"], e["to"], e["why"]) for e in h]
    expected = [("leader", "f1", "lost")] + ([("f1", "f2", "lost")] if variant == "successor"
                                             else [])
    check(got == expected, f"handovers {got}, expected {expected}\n{logs_of(network)}")
    for e in h:
        # lost_after (0.3 s) + the gathering of the robots on loopback; the
        # bound leaves room for a loaded machine.
        check(0.3 <= e["gap"] <= 3.0, f"a handover's gap is {e['gap']} s, expected 0.3 to 3 s")
    gap = h[0]["gap"]
    periods = summary["network"]["periods"]
    masters = [p["master"] for p in periods]
    check(masters == [m for _, m, _ in [("", "leader", "")] + expected],
          f"periods {masters}")
    steps = round(s["duration"] / s["dt"])
    check(periods[-1]["end_step"] == steps + 1,
          f"f1's period ends at step {periods[-1]['end_step'] - 1}, the run at {steps}")
    records = load_json(network / "processes.json")
    for name in ("f1", "f2") if variant != "successor" else ("f2",):
        check(records[name]["exit_code"] == 0,
              f"{name} exited {records[name]['exit_code']}:\n{logs_of(network)}")
    f2_log = (network / "logs" / "f2.log").read_text(errors="replace")
    check("joined the new master f1" in f2_log, f"f2 did not join f1:\n{f2_log}")
    last = expected[-1][1]
    rows = read_csv(network / f"trace_{'f2' if last == 'f1' else 'f2'}.csv")
    after = [r for r in rows if r["master"] == last]
    check(after and int(after[-1]["k"]) == steps, f"f2's trace under f1 ends at "
          f"{after[-1]['k'] if after else None}, expected {steps}")
    fe = h[0]["formation_error"]
    log(f"{variant}: leader killed at 2 s; {got}: gap {gap:.3f} s (k {h[0]['k']}), {last} led "
        f"{periods[-1]['end_step'] - periods[-1]['first_step']} steps to the end; formation "
        f"error before {fe['before']}, after {fe['after']}; "
        f"{time.monotonic() - killed:.1f} s from the kill to the launcher's end")


def main():
    global ARGS
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--bin", required=True, help="build tree holding leader/ and follower/")
    parser.add_argument("--launcher", required=True, help="scripts/piconet")
    parser.add_argument("--source", required=True, help="source tree (for scenarios/)")
    parser.add_argument("--work", required=True, help="scratch directory")
    parser.add_argument("--steps", type=int, default=300, help="steps of shortened scenarios")
    parser.add_argument("test")
    parser.add_argument("test_args", nargs="*")
    ARGS = parser.parse_args()
    fn = globals().get("test_" + ARGS.test)
    if fn is None:
        print(f"no test {ARGS.test}", file=sys.stderr)
        return 2
    started = time.monotonic()
    try:
        rc = fn(*ARGS.test_args)
    except TestFailure as e:
        print(f"FAILED: {e}", flush=True)
        return 1
    except subprocess.TimeoutExpired as e:
        print(f"FAILED: timed out: {e}", flush=True)
        return 1
    if rc == SKIP:
        return SKIP
    log(f"PASSED {ARGS.test} in {time.monotonic() - started:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
