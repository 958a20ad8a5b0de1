#!/usr/bin/python3
"""Binary traces (--trace-format binary: trace_<robot>.npy) end to end.

1. `leader --local` of a formation with a link model and sensing followers,
   written as CSV and as binary: every number of every row has the same
   64 bits in both (read with plotlib/tracefile.py, which needs no numpy), and
   numpy.load reads the binary file as it is, to the same values.
2. The plots read both: plotlib.runs.load_run gives the same columns for
   both directories, and scripts/plot draws both.
3. A lockstep run of processes through scripts/piconet --trace-format binary:
   the leader's trace_*.npy equal leader --local's byte for byte, and each
   follower's own trace_<name>.npy holds simulate()'s pose and inputs.
4. kill -9 of the leader while it writes binary traces: every file is
   readable, its whole rows are k = 0..m, the header counts no more rows than
   the file holds (numpy.load reads them), and they are leader --local's first
   rows byte for byte.
5. Bad files (wrong magic, truncated header, a header counting rows that are
   not there) make scripts/plot fail with a message naming the file and what
   is wrong.
6. Leadership that moves (scenarios/examples/handover_three_robots.json,
   its handovers in 12 s):
   `leader --local --trace-format binary` writes every robot's trace with
   the link columns and the master field; its numbers have the CSV's bits,
   its master the CSV's text; numpy.load shows the field ('|S32'); the
   master column agrees with summary.json's periods; scripts/plot draws it,
   and the path figure's lines (each master's reference while it led, the
   labels naming the masters) are the same drawn from binary as from CSV.
   A lockstep run of processes through scripts/piconet --trace-format
   binary, its handovers inside 2 s: the merged trace_*.npy equal leader
   --local's byte for byte.

usage: binary_traces_test.py --bin BUILD_DIR --source SOURCE_DIR --work DIR
"""
import argparse
import json
import math
import os
import shutil
import struct
import subprocess
import sys
import time

# deep_links.json's followers with every sensing mode, as sensing_lockstep has them.
from piconet_integration import SENSING  # noqa: E402

failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL: " + what, flush=True)
    return ok


def run(cmd, timeout=600, **kw):
    print("+ " + " ".join(str(c) for c in cmd), flush=True)
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True,
                          timeout=timeout, **kw)


def bits(x):
    return struct.pack("<d", x)


def compare_csv_and_binary(tracefile, csv_dir, bin_dir, names, min_compared=50000,
                           min_actions=3):
    """Every CSV field against the binary record's value, bit for bit (the
    text fields, stale_action and master, as the same text)."""
    compared = empty = 0
    actions = set()
    for name in names:
        rows = tracefile.read_rows(os.path.join(csv_dir, f"trace_{name}.csv"))
        t = tracefile.read_npy(os.path.join(bin_dir, f"trace_{name}.npy"))
        check(not t.partial and t.header_rows == len(t.records),
              f"{name}: the written file is whole and counted ({t.header_rows} of "
              f"{len(t.records)})")
        if not check(list(rows[0].keys()) == t.columns,
                     f"{name}: columns {t.columns} != CSV's {list(rows[0].keys())}"):
            continue
        if not check(len(rows) == len(t.records),
                     f"{name}: {len(t.records)} records, CSV {len(rows)} rows"):
            continue
        for i, (row, record) in enumerate(zip(rows, t.records)):
            for column, value in zip(t.columns, record):
                text = row[column]
                if column == "k":
                    ok = value == int(text)
                elif column == "stale_action":
                    ok = value == text
                    actions.add(value)
                elif column == "master":
                    ok = value == text and text != ""
                elif text == "":
                    ok = math.isnan(value)
                    empty += 1
                else:
                    ok = bits(value) == bits(float(text))
                compared += 1
                if not ok:
                    check(False, f"{name} row {i} column {column}: CSV '{text}', "
                                 f"binary {value!r}")
                    return
    check(compared > min_compared, f"compared {compared} values")
    check(empty > 0 and len(actions) >= min_actions,
          f"empty fields {empty}, stale actions {actions}")
    print(f"{compared} values equal bit for bit ({empty} empty), stale actions "
          f"{sorted(actions)}", flush=True)


def check_numpy_reads(np, csv_dir, bin_dir, names):
    for name in names:
        a = np.load(os.path.join(bin_dir, f"trace_{name}.npy"))
        with open(os.path.join(csv_dir, f"trace_{name}.csv")) as f:
            header = f.readline().rstrip("\n").split(",")
        check(list(a.dtype.names) == header, f"{name}: np.load field names {a.dtype.names}")
        numbers = [c for c in header if c not in ("stale_action", "master")]
        table = np.genfromtxt(os.path.join(csv_dir, f"trace_{name}.csv"), delimiter=",",
                              skip_header=1, usecols=range(len(numbers)))
        for i, c in enumerate(numbers):
            got = np.asarray(a[c], dtype=float)
            if not check(np.array_equal(got, table[:, i], equal_nan=True),
                         f"{name}: np.load column {c} differs from the CSV"):
                break


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--bin", required=True)
    p.add_argument("--source", required=True)
    p.add_argument("--work", required=True)
    args = p.parse_args()
    sys.path.insert(0, os.path.join(args.source, "scripts"))
    from plotlib import tracefile  # noqa: E402
    leader = os.path.join(args.bin, "leader", "leader")
    work = args.work
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)

    # 1. leader --local both ways.
    with open(os.path.join(args.source, "scenarios", "integration", "deep_links.json")) as f:
        scenario = json.load(f)
    scenario["duration"] = 4.0
    scenario["name"] = "binary_traces"
    for follower, sensing in zip(scenario["followers"], SENSING):
        follower["sensing"] = sensing
    path = os.path.join(work, "scenario.json")
    with open(path, "w") as f:
        json.dump(scenario, f)
    names = ["leader"] + [f["name"] for f in scenario["followers"]]
    dirs = {}
    for fmt in ("csv", "binary"):
        dirs[fmt] = os.path.join(work, "local_" + fmt)
        r = run([leader, "--scenario", path, "--out", dirs[fmt], "--local",
                 "--trace-format", fmt])
        check(r.returncode == 0, f"leader --local --trace-format {fmt}: {r.stderr[-2000:]}")
    suffix = {"csv": ".csv", "binary": ".npy"}
    for fmt, d in dirs.items():
        files = sorted(os.listdir(d))
        check(files == sorted(["summary.json"] + [f"trace_{n}{suffix[fmt]}" for n in names]),
              f"{fmt}: files {files}")
    with open(os.path.join(dirs["csv"], "summary.json"), "rb") as a, \
            open(os.path.join(dirs["binary"], "summary.json"), "rb") as b:
        check(a.read() == b.read(), "summary.json is the same bytes in both formats")
    compare_csv_and_binary(tracefile, dirs["csv"], dirs["binary"], names)
    import numpy as np
    check_numpy_reads(np, dirs["csv"], dirs["binary"], names)

    # 2. The plots read both.
    from plotlib.runs import load_run  # noqa: E402
    a, b = load_run(dirs["csv"]), load_run(dirs["binary"])
    check([t.name for t in a.traces] == [t.name for t in b.traces], "the same robots")
    check(a.kind == b.kind and a.leader.name == b.leader.name, "the same kind and leader")
    for ta, tb in zip(a.traces, b.traces):
        check(sorted(ta.columns) == sorted(tb.columns), f"{ta.name}: the same columns")
        for c in ta.columns:
            check(np.array_equal(ta[c], tb[c], equal_nan=True), f"{ta.name}: column {c}")
    for fmt, d in dirs.items():
        r = run([os.path.join(args.source, "scripts", "plot"), d])
        check(r.returncode == 0, f"scripts/plot of the {fmt} run: {r.stderr[-2000:]}")
        for stem in ("path", "error"):
            check(os.path.getsize(os.path.join(d, f"{stem}.png")) > 1000,
                  f"scripts/plot drew {stem}.png of the {fmt} run")

    # 3. A lockstep run of processes, binary traces on every process.
    with open(os.path.join(args.source, "scenarios", "integration", "deep_links.json")) as f:
        short = json.load(f)
    short["duration"] = 3.0
    short["name"] = "binary_lockstep"
    spath = os.path.join(work, "lockstep.json")
    with open(spath, "w") as f:
        json.dump(short, f)
    local = os.path.join(work, "lockstep_local")
    network = os.path.join(work, "lockstep_network")
    r = run([leader, "--scenario", spath, "--out", local, "--local", "--trace-format", "binary"])
    check(r.returncode == 0, f"leader --local: {r.stderr[-2000:]}")
    r = run([sys.executable, os.path.join(args.source, "scripts", "piconet"), "run", spath,
             "--out", network, "--bin", args.bin, "--no-progress", "--no-plot",
             "--trace-format", "binary"])
    check(r.returncode == 0, f"scripts/piconet --trace-format binary: {r.stdout[-3000:]}")
    snames = ["leader"] + [f["name"] for f in short["followers"]]
    for name in snames:
        with open(os.path.join(local, f"trace_{name}.npy"), "rb") as f:
            want = f.read()
        got_path = os.path.join(network, f"trace_{name}.npy")
        if not check(os.path.exists(got_path), f"{got_path} written"):
            continue
        with open(got_path, "rb") as f:
            check(f.read() == want, f"the network run's trace_{name}.npy equals leader --local's "
                                    f"byte for byte")
    for name in snames[1:]:
        own = os.path.join(network, "followers", name, f"trace_{name}.npy")
        if not check(os.path.exists(own), f"{own} written"):
            continue
        ref = tracefile.read_npy(os.path.join(local, f"trace_{name}.npy"))
        got = tracefile.read_npy(own)
        check(len(got.records) == len(ref.records),
              f"{name}'s own trace: {len(got.records)} rows, simulate() {len(ref.records)}")
        for c in ("k", "t", "x", "y", "theta", "v", "omega"):
            i, j = ref.columns.index(c), got.columns.index(c)
            check([bits(float(r[i])) for r in ref.records] ==
                  [bits(float(g[j])) for g in got.records], f"{name}'s own trace: column {c}")

    # 4. kill -9 of the leader while it writes.
    long_path = os.path.join(args.source, "scenarios", "integration", "long_lockstep.json")
    with open(long_path) as f:
        long_s = json.load(f)
    killed_local = os.path.join(work, "killed_local")
    killed = os.path.join(work, "killed")
    r = run([leader, "--scenario", long_path, "--out", killed_local, "--local",
             "--trace-format", "binary"])
    check(r.returncode == 0, f"leader --local: {r.stderr[-2000:]}")
    os.makedirs(killed)
    log = open(os.path.join(killed, "leader.log"), "wb")
    proc = subprocess.Popen([leader, "--scenario", long_path, "--out", killed, "--listen",
                             "tcp://127.0.0.1:0", "--trace-format", "binary"],
                            stdout=subprocess.PIPE, stderr=log)
    line = proc.stdout.readline().decode().strip()
    followers = []
    try:
        check(line.startswith("listening tcp://"), f"leader said {line!r}")
        uri = line.split()[1]
        for f in long_s["followers"]:
            followers.append(subprocess.Popen(
                [os.path.join(args.bin, "follower", "follower"), "--name", f["name"],
                 "--connect", uri, "--trace-format", "binary",
                 "--out", os.path.join(killed, "followers", f["name"])],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            with open(os.path.join(killed, "leader.log"), errors="replace") as f:
                if "run started" in f.read():
                    break
            time.sleep(0.05)
        time.sleep(1.5)  # at least one flush of the running traces
        proc.kill()  # SIGKILL: no exit path runs
        proc.wait()
    finally:
        for f in followers:
            try:
                f.wait(60)
            except subprocess.TimeoutExpired:
                f.kill()
        if proc.poll() is None:
            proc.kill()
    kept = {}
    for name in ["leader"] + [f["name"] for f in long_s["followers"]]:
        path = os.path.join(killed, f"trace_{name}.npy")
        t = tracefile.read_npy(path)
        ks = [r[0] for r in t.records]
        check(len(ks) >= 1, f"{name}: rows after a kill -9")
        check(ks == list(range(len(ks))), f"{name}: k is 0..m: {ks[:5]}")
        check(t.header_rows <= len(ks), f"{name}: header counts {t.header_rows} of {len(ks)}")
        with open(path, "rb") as f:
            got = f.read()
        with open(os.path.join(killed_local, f"trace_{name}.npy"), "rb") as f:
            want = f.read()
        header = len(tracefile_header(got))
        record = (len(got) - header) // max(len(ks), 1) if ks else 0
        check(got[header:header + record * len(ks)] == want[header:header + record * len(ks)],
              f"{name}: the kept rows equal leader --local's first {len(ks)} byte for byte")
        a = np.load(path)
        check(len(a) == t.header_rows, f"{name}: np.load reads the {t.header_rows} counted rows")
        kept[name] = (len(ks), t.header_rows, t.partial)
    print(f"kill -9 after 1.5 s: (whole rows, counted in the header, partial last) {kept}",
          flush=True)

    # 4b. The Python reader after a kill: a partial last record is cut, a
    # whole record past the header's count (killed between the rows' write
    # and the header's rewrite) is read, numpy.load reads the counted ones.
    victim = os.path.join(work, "partial.npy")
    with open(os.path.join(dirs["binary"], "trace_f1.npy"), "rb") as f:
        whole = f.read()
    t = tracefile.read_npy(os.path.join(dirs["binary"], "trace_f1.npy"))
    record = (len(whole) - len(tracefile_header(whole))) // len(t.records)
    with open(victim, "wb") as f:
        f.write(whole + whole[-record:][:record // 2])
    cut = tracefile.read_npy(victim)
    check(cut.partial and len(cut.records) == len(t.records),
          f"a partial last record is cut: {len(cut.records)} of {len(t.records)}, "
          f"partial {cut.partial}")
    with open(victim, "wb") as f:
        f.write(whole + whole[-record:])
    more = tracefile.read_npy(victim)
    check(not more.partial and len(more.records) == len(t.records) + 1
          and more.header_rows == len(t.records),
          f"a whole record past the header's count is read: {len(more.records)}")
    check(len(np.load(victim)) == len(t.records), "numpy.load reads the counted rows")

    # 5. Bad files.
    bad = os.path.join(work, "bad")
    for case, mutate, expect in [
        ("magic", lambda b: b"k,t,x" + b[5:], "not a binary trace: wrong magic"),
        ("header", lambda b: b[:60], "truncated header: 60 bytes, the header says it has"),
        ("rows", lambda b: b[:len(b) - 3 * 144], "truncated after it was written"),
    ]:
        shutil.rmtree(bad, ignore_errors=True)
        shutil.copytree(dirs["binary"], bad)
        for png in (f for f in os.listdir(bad) if f.endswith(".png")):
            os.remove(os.path.join(bad, png))
        victim = os.path.join(bad, "trace_leader.npy")
        with open(victim, "rb") as f:
            data = f.read()
        with open(victim, "wb") as f:
            f.write(mutate(data))
        r = run([os.path.join(args.source, "scripts", "plot"), bad])
        check(r.returncode == 1 and "trace_leader.npy: " in r.stderr and expect in r.stderr,
              f"bad file ({case}): scripts/plot exits 1 naming the file and '{expect}': "
              f"{r.returncode} {r.stderr.strip()}")

    check_leadership(args, leader, tracefile, np, work)

    if failures:
        print(f"{len(failures)} failures", flush=True)
        return 1
    print("binary traces: all checks passed", flush=True)
    return 0


def path_lines(run):
    """The path figure's lines (label, style, points) as scripts/plot draws them."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from plotlib import figures  # noqa: E402
    fig, ax = plt.subplots()
    figures.draw_paths(ax, run)
    lines = [(line.get_label(), line.get_linestyle(), line.get_xydata().tolist())
             for line in ax.lines]
    plt.close(fig)
    return lines


def check_leadership(args, leader, tracefile, np, work):
    """6. Leadership that moves, in binary."""
    from plotlib.runs import load_run  # noqa: E402
    example = os.path.join(args.source, "scenarios", "examples", "handover_three_robots.json")
    # The example's handovers (a change to f1, f1 lost, nobody leading for
    # lost_after, f2 taking over) in 12 s instead of 120 s: the same periods,
    # a tenth of the rows to compare and to plot.
    with open(example) as f:
        cut = json.load(f)
    cut["duration"] = 12
    cut["leadership"]["changes"] = [{"t": 4, "to": "f1"}]
    cut["leadership"]["losses"] = [{"t": 8}]
    example = os.path.join(work, "handover_12s.json")
    with open(example, "w") as f:
        json.dump(cut, f)
    rows = round(12 / cut["dt"]) + 1
    names = ["leader", "f1", "f2"]
    dirs = {}
    for fmt in ("csv", "binary"):
        dirs[fmt] = os.path.join(work, "handover_" + fmt)
        r = run([leader, "--scenario", example, "--out", dirs[fmt], "--local",
                 "--trace-format", fmt])
        check(r.returncode == 0,
              f"leader --local --trace-format {fmt} of a leadership scenario: {r.stderr[-2000:]}")
    if failures:
        return
    with open(os.path.join(dirs["csv"], "summary.json"), "rb") as a, \
            open(os.path.join(dirs["binary"], "summary.json"), "rb") as b:
        check(a.read() == b.read(), "leadership: summary.json is the same bytes in both formats")
    # Ideal links: the followers are "fresh", the masters' own rows empty.
    compare_csv_and_binary(tracefile, dirs["csv"], dirs["binary"], names,
                           min_compared=3 * rows * 20, min_actions=2)
    check_numpy_reads(np, dirs["csv"], dirs["binary"], names)
    with open(os.path.join(dirs["binary"], "summary.json")) as f:
        periods = json.load(f)["leadership"]["masters"]
    seen = set()
    for name in names:
        a = np.load(os.path.join(dirs["binary"], f"trace_{name}.npy"))
        check(a.dtype.names[-1] == "master" and a.dtype["master"] == np.dtype("S32"),
              f"{name}: numpy.load shows the master field: {a.dtype.descr[-3:]}")
        csv_masters = [r["master"] for r in
                       tracefile.read_rows(os.path.join(dirs["csv"], f"trace_{name}.csv"))]
        got = [m.decode() for m in a["master"]]
        check(got == csv_masters, f"{name}: numpy's master column equals the CSV's")
        seen |= set(got)
        # Each period of summary.json: its rows name its master, or "-"
        # once it is lost and until the next takes over (that is in its
        # period too); its first row names it.
        for p in periods:
            keep = (a["t"] >= p["from"] - 1e-9) & (a["t"] <= p["to"] + 1e-9)
            inside = [m.decode() for m in a["master"][keep]]
            check(set(inside) - {"-"} == {p["robot"]} and inside[0] == p["robot"],
                  f"{name}: rows {p['from']}-{p['to']} s name {sorted(set(inside))}, "
                  f"summary {p['robot']}")
        # A master's rows have empty link fields.
        own = a["master"] == name.encode()
        check(own.any() and bool(np.all(np.isnan(a["data_age"][own])))
              and bool(np.all(a["stale_action"][own] == b"")),
              f"{name}: its rows as master have empty link fields")
    check(seen == {"leader", "f1", "f2", "-"}, f"the masters of the run: {sorted(seen)}")
    print(f"leadership: masters {[(p['robot'], p['from'], p['to']) for p in periods]}",
          flush=True)

    runs = {fmt: load_run(d) for fmt, d in dirs.items()}
    a, b = runs["csv"], runs["binary"]
    check(a.masters() == b.masters() and len(b.masters()) == 3,
          f"the same masters: {a.masters()} / {b.masters()}")
    check([a.label(t.name) for t in a.traces] == [b.label(t.name) for t in b.traces]
          and all("master" in b.label(t.name) for t in b.traces),
          f"labels name the masters: {[b.label(t.name) for t in b.traces]}")
    for ta, tb in zip(a.traces, b.traces):
        check(sorted(ta.columns) == sorted(tb.columns), f"{ta.name}: the same columns")
        for c in ta.columns:
            check(np.array_equal(ta[c], tb[c], equal_nan=True), f"{ta.name}: column {c}")
    lines = {fmt: path_lines(r) for fmt, r in runs.items()}
    refs = [ln for ln in lines["binary"] if ln[1] == "--"]
    check(len(refs) == 3 and refs[0][0] == "desired path (each master's while it led)",
          f"the path figure draws each master's reference: {[(ln[0], len(ln[2])) for ln in refs]}")
    check(lines["csv"] == lines["binary"],
          "the path figure's lines are the same drawn from binary as from CSV")
    for fmt, d in dirs.items():
        r = run([os.path.join(args.source, "scripts", "plot"), d])
        check(r.returncode == 0, f"scripts/plot of the {fmt} leadership run: {r.stderr[-2000:]}")
        for stem in ("path", "error"):
            check(os.path.getsize(os.path.join(d, f"{stem}.png")) > 1000,
                  f"scripts/plot drew {stem}.png of the {fmt} leadership run")

    # A lockstep run of processes (its periods written and merged in binary).
    with open(example) as f:
        short = json.load(f)
    short["leadership"] = {"succession": ["f1", "f2"], "changes": [{"t": 0.5, "to": "f1"}],
                           "losses": [{"t": 1.2}], "lost_after": 0.1}
    short["name"] = "handover_binary"
    short["duration"] = 2.0
    spath = os.path.join(work, "handover_binary.json")
    with open(spath, "w") as f:
        json.dump(short, f)
    local = os.path.join(work, "handover_binary_local")
    network = os.path.join(work, "handover_binary_network")
    r = run([leader, "--scenario", spath, "--out", local, "--local", "--trace-format", "binary"])
    check(r.returncode == 0, f"leader --local: {r.stderr[-2000:]}")
    r = run([sys.executable, os.path.join(args.source, "scripts", "piconet"), "run", spath,
             "--out", network, "--bin", args.bin, "--no-progress", "--no-plot",
             "--trace-format", "binary"])
    check(r.returncode == 0,
          f"scripts/piconet --trace-format binary (leadership): {r.stdout[-3000:]}"
          f"{r.stderr[-3000:]}")
    for name in names:
        got_path = os.path.join(network, f"trace_{name}.npy")
        if not check(os.path.exists(got_path), f"{got_path} written (merged)"):
            continue
        with open(got_path, "rb") as f, \
                open(os.path.join(local, f"trace_{name}.npy"), "rb") as g:
            check(f.read() == g.read(), f"the leadership network run's trace_{name}.npy equals "
                                        f"leader --local's byte for byte")
    with open(os.path.join(network, "summary.json")) as f:
        merged = json.load(f)
    with open(os.path.join(local, "summary.json")) as f:
        want = json.load(f)
    masters = [p["master"] for p in merged.get("network", {}).get("periods", [])]
    check(masters == ["leader", "f1", "f2"], f"the network run's periods' masters {masters}")
    merged.pop("network", None)
    check(merged == want, "the leadership network run's summary.json is leader --local's "
                          "(but for its network section)")

    # leader --merge-periods refuses periods of two formats, naming the file.
    csv_network = os.path.join(work, "handover_csv_network")
    r = run([sys.executable, os.path.join(args.source, "scripts", "piconet"), "run", spath,
             "--out", csv_network, "--bin", args.bin, "--no-progress", "--no-plot"])
    check(r.returncode == 0, f"scripts/piconet (leadership, csv): {r.stdout[-3000:]}")
    first = os.path.join(network, "master_from_0")
    for name in names:
        shutil.copy(os.path.join(csv_network, "master_from_0", f"trace_{name}.csv"), first)
    merge = [leader, "--scenario", spath, "--out", network, "--merge-periods"]
    r = run(merge)
    check(r.returncode == 1 and "master_from_0: both trace_leader.npy and trace_leader.csv: "
          "a period is written in one format" in r.stderr,
          f"a period in both formats is refused: {r.returncode} {r.stderr.strip()}")
    for name in names:
        os.remove(os.path.join(first, f"trace_{name}.npy"))
    r = run(merge)
    check(r.returncode == 1 and "trace_leader.npy: a binary trace, the periods before are csv"
          in r.stderr, f"periods of two formats are refused: {r.returncode} {r.stderr.strip()}")


def tracefile_header(data):
    return data[:10 + struct.unpack_from("<H", data, 8)[0]]


if __name__ == "__main__":
    sys.exit(main())
