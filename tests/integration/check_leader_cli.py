#!/usr/bin/env python3
"""The `leader` command line as a user meets it: --help lists every option, a
bad scenario exits 2 with the JSON path on stderr, a good one exits 0 and
writes one trace per robot and summary.json.

Usage: check_leader_cli.py LEADER EXAMPLE_SCENARIO
"""
import json
import os
import subprocess
import sys
import tempfile


def main():
    leader, example = sys.argv[1], sys.argv[2]
    failures = []

    def check(ok, what):
        if not ok:
            failures.append(what)
            print("FAIL: " + what)

    help_run = subprocess.run([leader, "--help"], capture_output=True, text=True)
    check(help_run.returncode == 0, "--help exits 0")
    for option in ("--scenario", "--out", "--local", "--summary-only", "--log-level", "--adapter"):
        check(option in help_run.stdout, f"--help lists {option}")

    with tempfile.TemporaryDirectory() as tmp:
        bad = json.load(open(example))
        bad["followers"][1]["controller"]["leader"] = "f9"
        bad_file = os.path.join(tmp, "bad.json")
        json.dump(bad, open(bad_file, "w"))
        run = subprocess.run([leader, "--scenario", bad_file, "--out", os.path.join(tmp, "x"),
                              "--local"], capture_output=True, text=True)
        check(run.returncode == 2, f"bad scenario exits 2 (got {run.returncode})")
        check('followers[1].controller.leader = "f9": no such robot' in run.stderr,
              "bad scenario message names the path: " + run.stderr.strip())

        bad["followers"][1]["controller"]["leader"] = "leader"
        bad["dt"] = 0
        json.dump(bad, open(bad_file, "w"))
        run = subprocess.run([leader, "--scenario", bad_file, "--local"], capture_output=True,
                             text=True)
        check(run.returncode == 2 and "dt = 0: must be > 0" in run.stderr, "dt = 0 exits 2")

        # --adapter picks the listening adapter: rfcomm only, hciN only.
        run = subprocess.run([leader, "--scenario", example, "--adapter", "hci0",
                              "--listen", "tcp://127.0.0.1:0"], capture_output=True, text=True)
        check(run.returncode == 2 and
              "--adapter hci0: only for rfcomm:// endpoints, not tcp://127.0.0.1:0" in run.stderr,
              f"--adapter with tcp:// exits 2 naming both (got {run.returncode}: "
              f"{run.stderr.strip()})")
        run = subprocess.run([leader, "--scenario", example, "--adapter", "hcix",
                              "--listen", "rfcomm://any/1"], capture_output=True, text=True)
        check(run.returncode == 2 and "--adapter hcix: rfcomm://hcix/1" in run.stderr and
              "must be hciN" in run.stderr,
              f"--adapter hcix exits 2 naming the rule (got {run.returncode}: "
              f"{run.stderr.strip()})")

        # The scenario's key file: the field path named, its rule or its error.
        keyed = json.load(open(example))
        keyed["transport"]["key_file"] = 5
        keyed_file = os.path.join(tmp, "keyed.json")
        json.dump(keyed, open(keyed_file, "w"))
        run = subprocess.run([leader, "--scenario", keyed_file], capture_output=True, text=True)
        check(run.returncode == 2 and "transport.key_file" in run.stderr and
              "must be the path of a key file" in run.stderr,
              f"transport.key_file = 5 exits 2 naming the field (got {run.returncode}: "
              f"{run.stderr.strip()})")
        keyed["transport"]["key_file"] = "absent.key"
        json.dump(keyed, open(keyed_file, "w"))
        run = subprocess.run([leader, "--scenario", keyed_file], capture_output=True, text=True,
                             timeout=60)
        check(run.returncode == 2 and 'transport.key_file = "' in run.stderr and
              "absent.key: cannot be read" in run.stderr,
              f"a missing transport.key_file exits 2 naming it (got {run.returncode}: "
              f"{run.stderr.strip()})")

        # A leader that follows its successor after a handover authenticates
        # as itself: a key file without its line (or a piconet key) is named.
        handover = os.path.join(os.path.dirname(example), "handover_three_robots.json")
        robot_keys = os.path.join(tmp, "robots.key")
        with open(robot_keys, "w") as f:
            f.write("f1 " + os.urandom(32).hex() + "\nf2 " + os.urandom(32).hex() + "\n")
        run = subprocess.run([leader, "--scenario", handover, "--key", robot_keys, "--out",
                              os.path.join(tmp, "handover")], capture_output=True, text=True,
                             timeout=60)
        check(run.returncode == 2 and "no key for 'leader' and no piconet key" in run.stderr,
              f"a leadership run's key file without the leader's key exits 2 (got "
              f"{run.returncode}: {run.stderr.strip()})")

        # A realtime piconet takes a link model (net/realtime_link.hpp): it
        # listens and waits for its followers (here: none come).
        linked = json.load(open(example))
        linked["followers"][2]["link"] = {"model": "faults", "seed": 1, "delay": 0.002}
        linked["clock"] = {"mode": "realtime", "rate_hz": 50}
        linked["transport"]["join_timeout"] = 0.5
        linked_file = os.path.join(tmp, "linked.json")
        json.dump(linked, open(linked_file, "w"))
        run = subprocess.run([leader, "--scenario", linked_file, "--listen", "tcp://127.0.0.1:0"],
                             capture_output=True, text=True, timeout=60)
        check(run.returncode == 1 and "join timeout" in run.stderr and
              run.stdout.startswith("listening tcp://127.0.0.1:"),
              f"a link model in realtime listens and waits for its followers (got "
              f"{run.returncode}: {run.stderr.strip()})")

        out = os.path.join(tmp, "run")
        run = subprocess.run([leader, "--scenario", example, "--out", out, "--local",
                              "--log-level", "warn"], capture_output=True, text=True)
        check(run.returncode == 0, f"example exits 0: {run.stderr.strip()}")
        summary = json.load(open(os.path.join(out, "summary.json")))
        for robot in ("leader", "f1", "f2", "f3"):
            check(os.path.exists(os.path.join(out, f"trace_{robot}.csv")), f"trace_{robot}.csv")
            check(robot in summary["robots"], f"summary has {robot}")
            check(robot in run.stdout, f"error table lists {robot}")
        for key in ("scenario", "dt", "duration", "steps", "clock", "robots", "collisions",
                    "collision_count"):
            check(key in summary, f"summary has {key}")

        # --summary-only: summary.json alone, byte for byte the one written with
        # the traces; also under a link model (its "links" block).
        faulty = json.load(open(example))
        faulty["link"] = {"model": "faults", "seed": 3, "loss_down": 0.2, "loss_up": 0.1,
                          "delay": 0.012, "jitter": 0.01}
        faulty_file = os.path.join(tmp, "faulty.json")
        json.dump(faulty, open(faulty_file, "w"))
        for scenario, name in ((example, "example"), (faulty_file, "faults link")):
            full, alone = os.path.join(tmp, "full"), os.path.join(tmp, "alone")
            for d, extra in ((full, []), (alone, ["--summary-only"])):
                run = subprocess.run([leader, "--scenario", scenario, "--out", d, "--local",
                                      "--log-level", "warn"] + extra,
                                     capture_output=True, text=True)
                check(run.returncode == 0, f"{name} {extra} exits 0: {run.stderr.strip()}")
            check(sorted(os.listdir(alone)) == ["summary.json"],
                  f"{name}: --summary-only writes summary.json alone: {sorted(os.listdir(alone))}")
            check(len(os.listdir(full)) > 1, f"{name}: without it the traces are written")
            with open(os.path.join(full, "summary.json"), "rb") as a, \
                    open(os.path.join(alone, "summary.json"), "rb") as b:
                check(a.read() == b.read(), f"{name}: --summary-only's summary.json is the same")
            if scenario == faulty_file:
                check("links" in json.load(open(os.path.join(alone, "summary.json"))),
                      "faults link: the summary has its links block")
            for d in (full, alone):
                for f in os.listdir(d):
                    os.remove(os.path.join(d, f))
        run = subprocess.run([leader, "--scenario", example, "--summary-only"],
                             capture_output=True, text=True, timeout=60)
        check(run.returncode != 0 and "--local" in run.stderr + run.stdout,
              f"--summary-only without --local is refused naming --local (got {run.returncode}: "
              f"{run.stderr.strip()})")
    if failures:
        return 1
    print("leader command line ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
