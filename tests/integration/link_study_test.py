#!/usr/bin/python3
"""scripts/link-study end to end on a tiny sweep through GNU parallel: the job
list's format (one `leader --local --summary-only` command line per run), the
job log (every run went through parallel and exited 0), the run folders
(summary.json alone but for the ideal reference) and the table's content,
recomputed here from the summaries it gathered. Also the --jobs-only mode and
a bluetooth-br sweep over slaves and packet types.

usage: link_study_test.py --bin BUILD_DIR --source SOURCE_DIR --work DIR
"""
import argparse
import csv
import json
import math
import os
import shlex
import shutil
import subprocess
import sys

failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL: " + what, flush=True)


def close(a, b):
    return math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=1e-15)


def study(source, args, out):
    cmd = [os.path.join(source, "scripts", "link-study")] + args + ["--out", out]
    print("+ " + " ".join(shlex.quote(c) for c in cmd), flush=True)
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    print(r.stderr[-2000:], flush=True)
    check(r.returncode == 0, f"link-study exits 0 (got {r.returncode})")
    return r


def check_jobs(out, leader, expected_ids):
    with open(os.path.join(out, "jobs.txt")) as f:
        lines = f.read().splitlines()
    check(len(lines) == len(expected_ids), f"jobs.txt has {len(expected_ids)} lines: {len(lines)}")
    ids = []
    for line in lines:
        words = shlex.split(line)
        check(words[0] == leader, f"job runs the leader {leader}: {words[0]}")
        check(words[1] == "--scenario" and words[2].startswith("scenarios/")
              and words[2].endswith(".json"), f"job names its scenario: {line}")
        run_id = words[2][len("scenarios/"):-len(".json")]
        ids.append(run_id)
        tail = ["--out", f"runs/{run_id}", "--local"]
        tail += [] if run_id == "ideal" else ["--summary-only"]
        tail += ["--log-level", "off"]
        check(words[3:] == tail, f"job {run_id}: options {words[3:]} != {tail}")
        check(os.path.exists(os.path.join(out, words[2])), f"{words[2]} written")
    check(sorted(ids) == sorted(expected_ids), f"job ids {sorted(ids)} != {sorted(expected_ids)}")
    return ids


def check_joblog(out, n):
    with open(os.path.join(out, "joblog.tsv")) as f:
        rows = list(csv.DictReader(f, delimiter="\t"))
    check(len(rows) == n, f"GNU parallel's job log has {n} runs: {len(rows)}")
    check(all(r["Exitval"] == "0" and r["Signal"] == "0" for r in rows), "every run exited 0")
    with open(os.path.join(out, "jobs.txt")) as f:
        jobs = set(f.read().splitlines())
    check({r["Command"] for r in rows} == jobs, "the job log ran exactly jobs.txt's lines")


def recompute(out, ids, followers, converged):
    """Per (axis, value label, follower) from the run folders alone."""
    with open(os.path.join(out, "points.json")) as f:
        points = {p["id"]: p for p in json.load(f)}
    check(sorted(points) == sorted(ids), "points.json lists the runs of jobs.txt")
    groups = {}
    for run_id in ids:
        folder = os.path.join(out, "runs", run_id)
        files = sorted(os.listdir(folder))
        if run_id == "ideal":
            check("trace_f1.csv" in files, "the ideal reference writes traces")
        else:
            check(files == ["summary.json"], f"{run_id}: summary.json alone: {files}")
        with open(os.path.join(folder, "summary.json")) as f:
            summary = json.load(f)
        p = points[run_id]
        for name in followers:
            e = summary["robots"][name]["formation_error"]
            age = summary.get("links", {}).get(name, {}).get("data_age", {"mean": 0.0, "max": 0.0})
            groups.setdefault((p["axis"], p["label"], name), []).append((e, age, summary))
    ideal = {name: groups[("ideal", "ideal", name)][0][0] for name in followers}
    expected = {}
    for (axis, label, name), rs in groups.items():
        finals = [e["final"] for e, _, _ in rs]
        expected[(axis, label, name)] = {
            "runs": len(rs),
            "mean": sum(e["mean"] for e, _, _ in rs) / len(rs),
            "max": max(e["max"] for e, _, _ in rs),
            "final": sum(finals) / len(rs), "final_max": max(finals),
            "age_mean": sum(a["mean"] for _, a, _ in rs) / len(rs),
            "age_max": max(a["max"] for _, a, _ in rs),
            "converged": all(e["final"] < ideal[name]["final"] + converged
                             and e["max"] < ideal[name]["max"] + converged for e, _, _ in rs),
        }
    return expected


def check_table(out, expected):
    with open(os.path.join(out, "table.csv")) as f:
        table = list(csv.DictReader(f))
    check(len(table) == len(expected), f"table.csv has {len(expected)} rows: {len(table)}")
    for row in table:
        key = (row["axis"], row["label"], row["follower"])
        want = expected.get(key)
        if want is None:
            check(False, f"table.csv row {key} is not a point of the sweep")
            continue
        check(int(row["runs"]) == want["runs"], f"{key}: runs {row['runs']} != {want['runs']}")
        for field in ("mean", "max", "final", "final_max", "age_mean", "age_max"):
            check(close(row[field], want[field]),
                  f"{key}: {field} {row[field]} != {want[field]} from the summaries")
        check(row["converged"] == str(want["converged"]),
              f"{key}: converged {row['converged']} != {want['converged']}")
    with open(os.path.join(out, "table.md")) as f:
        md = f.read()
    for (axis, label, name), want in expected.items():
        line = f"| {axis} | {label} | {name} |"
        check(line in md, f"table.md has the row {line}")
    return table


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    if shutil.which("parallel") is None:
        print("FAIL: GNU parallel (Debian's `parallel`) is not installed: scripts/setup")
        return 1
    leader = os.path.abspath(os.path.join(a.bin, "leader", "leader"))
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    src = a.source
    fig12 = os.path.join(src, "scenarios", "paper", "fig12_ssc_eq44.json")

    # faults: 2 loss values x 2 seeds (loss 0 runs once), 2 delays; at 90 % loss the
    # seeds differ in every statistic, so the table must aggregate each the right way.
    out = os.path.join(a.work, "faults")
    study(src, [fig12, "--bin", a.bin, "--duration", "3", "--dt", "0.01", "--loss", "0,0.9",
                "--delay", "0,0.15", "--seeds", "2", "--jobs", "2"], out)
    ids = ["ideal", "loss-0", "loss-0.9-s1", "loss-0.9-s2", "delay-0", "delay-0.15"]
    ids = check_jobs(out, leader, ids)
    check_joblog(out, len(ids))
    expected = recompute(out, ids, ["f1", "f2"], 0.25)  # link-study's default --converged
    with open(os.path.join(out, "runs.csv")) as f:
        seeds = [r for r in csv.DictReader(f) if r["axis"] == "loss" and r["value"] == "0.9"
                 and r["follower"] == "f2"]
    check(len(seeds) == 2 and all(seeds[0][k] != seeds[1][k] for k in
                                  ("mean", "max", "final", "age_mean")),
          "the two seeds at 90 % loss differ in mean, max, final and age (the test's premise)")
    table = check_table(out, expected)
    for run_id, loss in (("loss-0.9-s1", 0.9), ("delay-0.15", 0.0)):
        with open(os.path.join(out, "scenarios", run_id + ".json")) as f:
            s = json.load(f)
        check(s["link"]["model"] == "faults" and s["link"]["loss_down"] == loss
              and s["link"]["loss_up"] == loss and s["duration"] in ("3", 3),
              f"{run_id}: its scenario's link {s['link']}")
    for row in table:
        if row["axis"] == "delay":  # the stale steps the model's rounding predicts, exactly
            check(row["predicted_stale"] != "" and close(row["predicted_stale"],
                                                         row["steps_stale"]),
                  f"delay {row['label']} {row['follower']}: predicted stale steps "
                  f"{row['predicted_stale']} == measured {row['steps_stale']}")
    f2 = {r["label"]: r for r in table if r["axis"] == "delay" and r["follower"] == "f2"}
    check(f2["0.15"]["converged"] == "False" and float(f2["0.15"]["steps_stale"]) > 0,
          "SSC f2 brakes at 0.15 s one-way (its leader f1's state is 0.3 s old > 0.2 s)")
    check(f2["0"]["converged"] == "True", "SSC f2 converges without delay")
    for png in ("errors.png", "age.png"):
        path = os.path.join(out, png)
        check(os.path.exists(path) and open(path, "rb").read(8) == b"\x89PNG\r\n\x1a\n",
              f"{png} written")

    # --jobs-only: the job list without running it.
    only = os.path.join(a.work, "jobs-only")
    study(src, [fig12, "--bin", a.bin, "--duration", "3", "--loss", "0.5", "--delay", "",
                "--seeds", "3", "--jobs-only"], only)
    check_jobs(only, leader, ["ideal", "loss-0.5-s1", "loss-0.5-s2", "loss-0.5-s3"])
    check(not os.path.exists(os.path.join(only, "runs")), "--jobs-only runs nothing")

    # bluetooth-br: slaves 1 and 7, two packet sets, packet error rate 0 and 0.2.
    deep = os.path.join(src, "scenarios", "integration", "deep_links.json")
    bt = os.path.join(a.work, "bluetooth")
    study(src, [deep, "--bin", a.bin, "--model", "bluetooth-br", "--duration", "0.5",
                "--slaves", "1,7", "--packets", "DH1;DM1 DM3 DM5", "--loss", "0,0.2",
                "--seeds", "2"], bt)
    ids = ["ideal", "per-0", "per-0.2-s1", "per-0.2-s2", "slaves-1", "slaves-7",
           "packets-DH1", "packets-DM1+DM3+DM5"]
    ids = check_jobs(bt, leader, ids)
    check_joblog(bt, len(ids))
    with open(os.path.join(bt, "scenarios", "slaves-1.json")) as f:
        check(len(json.load(f)["followers"]) == 1, "slaves-1 runs one follower")
    with open(os.path.join(bt, "scenarios", "packets-DM1+DM3+DM5.json")) as f:
        check(json.load(f)["link"]["packets"] == ["DM1", "DM3", "DM5"], "packet set written")
    # recompute() over the followers every run has: f1 (slaves-1 has only it)
    expected = recompute(bt, ids, ["f1"], 0.25)
    with open(os.path.join(bt, "table.csv")) as f:
        rows = [r for r in csv.DictReader(f) if r["follower"] == "f1"]
    check(len(rows) == len(expected), f"bluetooth table has f1 at {len(expected)} points")
    for row in rows:
        want = expected[(row["axis"], row["label"], "f1")]
        for field in ("mean", "max", "final", "age_mean"):
            check(close(row[field], want[field]), f"bluetooth {row['axis']} {row['label']}: "
                  f"{field} {row[field]} != {want[field]}")
    check(os.path.exists(os.path.join(bt, "cost.png")), "cost.png written")

    if failures:
        print(f"{len(failures)} failures")
        return 1
    print("link study ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
