#!/usr/bin/python3
"""scripts/bench --realtime end to end on short runs: the paced baseline
(raw_round_baseline --rate) and the realtime piconet at the same rate, and a
link model at its own rate with its own paced baseline; the JSON holds every
figure the table prints, and the table has a row per run. Then the lockstep
bench with --pin 0 (both sides on one CPU): the rows, and the CPUs used in the
JSON and the table. Asserts nothing on time (the machine may be loaded): only
that the runs happened and were read.

usage: bench_realtime_test.py --bin BUILD_DIR --source SOURCE_DIR --work DIR
"""
import argparse
import json
import os
import shutil
import subprocess
import sys

failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL: " + what, flush=True)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--bin", required=True)
    p.add_argument("--source", required=True)
    p.add_argument("--work", required=True)
    args = p.parse_args()
    shutil.rmtree(args.work, ignore_errors=True)
    cmd = [sys.executable, os.path.join(args.source, "scripts", "bench"), "--realtime",
           "--followers", "3", "--rate", "50", "--seconds", "2",
           "--links", "ideal,bluetooth-br@10", "--bin", args.bin, "--out", args.work]
    print("+ " + " ".join(cmd), flush=True)
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    print(r.stderr[-3000:], flush=True)
    check(r.returncode == 0, f"scripts/bench --realtime exits 0 (got {r.returncode})")
    if r.returncode != 0:
        return 1
    result = json.load(open(os.path.join(args.work, "bench_realtime.json")))
    check(result["followers"] == 3, f"followers {result['followers']}")
    rep = result["repeats"][0]
    rates = sorted(b["rate"] for b in rep["baselines"])
    check(rates == [10.0, 50.0], f"a paced baseline at each rate: {rates}")
    for b in rep["baselines"]:
        check(b["ticks"] == int(b["rate"] * 2) + 1, f"baseline rounds at {b['rate']}: {b['ticks']}")
        rt = b["round_trip"]
        check(0 < rt["p50"] <= rt["p99"] <= rt["max"], f"baseline percentiles ordered: {rt}")
        check(0 < b["reply"]["p50"] <= b["reply"]["p99"], f"baseline reply percentiles: {b}")
    runs = {(x["link"], x["rate"]): x for x in rep["piconet"]}
    check(set(runs) == {("ideal", 50.0), ("bluetooth-br", 10.0)}, f"runs {sorted(runs)}")
    for (link, rate), x in runs.items():
        check(x["ticks"] == int(rate * 2) + 1, f"{link}: {x['ticks']} ticks")
        check(x["failed"] is None, f"{link}: {x['failed']}")
        rt = x["round_trip"]
        check(0 < rt["p50"] <= rt["p99"] <= rt["max"], f"{link}: round trip {rt}")
        check(x["deadline_misses"] == x["leader_overruns"] + x["late_replies"],
              f"{link}: misses add up: {x}")
    bt = runs.get(("bluetooth-br", 10.0), {})
    model = bt.get("model_latency", {})
    check(set(model) == {"down", "up"} and model["up"]["p99"] > 0.01,
          f"bluetooth-br: the model's own latency per direction: {model}")
    check(bt.get("round_trip", {}).get("p50", 0) > model.get("up", {}).get("p99", 1),
          "bluetooth-br: the round trip carries the model's latency")
    table = open(os.path.join(args.work, "bench_realtime.md")).read()
    check(table.count("\n| baseline") == 2 and table.count("\n| piconet") == 2,
          f"a table row per run:\n{table}")
    check("load average" in table, "the table states the load")
    check("CPUs used: all" in table, "the table says where the processes ran")

    lockstep = os.path.join(args.work, "lockstep")
    cmd = [sys.executable, os.path.join(args.source, "scripts", "bench"), "--followers", "1,3",
           "--steps", "200", "--repeats", "1", "--pin", "0", "--bin", args.bin, "--out", lockstep]
    print("+ " + " ".join(cmd), flush=True)
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    print(r.stderr[-3000:], flush=True)
    check(r.returncode == 0, f"scripts/bench --pin 0 exits 0 (got {r.returncode})")
    if r.returncode == 0:
        result = json.load(open(os.path.join(lockstep, "bench.json")))
        check(result["cpus"] == "0", f"bench.json cpus {result['cpus']}")
        check([row["followers"] for row in result["rows"]] == [1, 3], f"rows {result['rows']}")
        for row in result["rows"]:
            check(row["piconet"]["runs"][0]["steps"] == 201 and row["baseline"]["median"] > 0,
                  f"N = {row['followers']}: {row}")
        table = open(os.path.join(lockstep, "bench.md")).read()
        check("(used: 0)" in table, f"the table says the processes ran on CPU 0:\n{table}")
    if failures:
        print(f"{len(failures)} failures", flush=True)
        return 1
    print("bench --realtime: all checks passed", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
