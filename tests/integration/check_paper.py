#!/usr/bin/env python3
"""Runs `leader --local` on every scenario of scenarios/paper/ and checks the
acceptance numbers of the paper reproduction:

- every run exits 0 and writes summary.json and one trace per robot;
- Table 2, dynamic feedback on Eq. (44): final position error < 1e-3 m;
- polar and dynamic-feedback posture (Figs. 16-19): final error < 1e-2 m;
- smooth time-varying posture (Figs. 14-15): visibly converges (final error
  below 1 % of the initial distance);
- SBC and SSC (Figs. 9-13, 20): every follower's final formation error < 1e-3 m
  (Fig. 11 through the bearing switch of Eq. 48).

Usage: check_paper.py LEADER SCENARIO_DIR [OUT_DIR]. Prints one line per run
(robot, error, mean, std, var, max, final, seconds) and exits 1 on a failure.
"""
import glob
import json
import os
import subprocess
import sys
import tempfile
import time


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    leader, scenario_dir = sys.argv[1], sys.argv[2]
    out_root = sys.argv[3] if len(sys.argv) > 3 else tempfile.mkdtemp(prefix="piconet_paper_")
    failures = []

    def check(ok, what):
        if not ok:
            failures.append(what)
            print("  FAIL: " + what)

    files = sorted(glob.glob(os.path.join(scenario_dir, "*.json")))
    check(len(files) == 24, f"{len(files)} paper scenarios found, expected 24")
    for path in files:
        name = os.path.splitext(os.path.basename(path))[0]
        out = os.path.join(out_root, name)
        start = time.monotonic()
        run = subprocess.run([leader, "--scenario", path, "--out", out, "--local",
                              "--log-level", "warn"], capture_output=True, text=True)
        seconds = time.monotonic() - start
        if run.returncode != 0:
            check(False, f"{name}: exit code {run.returncode}: {run.stderr.strip()}")
            continue
        summary = json.load(open(os.path.join(out, "summary.json")))
        robots = summary["robots"]
        for robot, values in robots.items():
            check(os.path.exists(os.path.join(out, f"trace_{robot}.csv")), f"{name}: trace_{robot}.csv")
            for kind in ("position_error", "formation_error"):
                if kind in values:
                    e = values[kind]
                    print(f"{name:40s} {robot:6s} {kind:16s} mean={e['mean']:.4g} std={e['std']:.4g} "
                          f"var={e['var']:.4g} max={e['max']:.4g} final={e['final']:.3g} ({seconds:.2f} s)")
        leader_error = robots["leader"]["position_error"]
        if name == "table2_eq44_dynamic_feedback":
            check(leader_error["final"] < 1e-3, f"{name}: final error {leader_error['final']} >= 1e-3")
        if "_polar_" in name or ("_dynamic_feedback_goal" in name):
            check(leader_error["final"] < 1e-2, f"{name}: final error {leader_error['final']} >= 1e-2")
        if "_smooth_time_varying_" in name:
            check(leader_error["final"] < 0.01 * leader_error["max"],
                  f"{name}: final error {leader_error['final']} not below 1 % of {leader_error['max']}")
        if name.startswith(("fig09", "fig10", "fig11", "fig12", "fig13", "fig20")):
            followers = [r for r in robots if r != "leader"]
            check(len(followers) >= 1, f"{name}: no follower")
            for f in followers:
                final = robots[f]["formation_error"]["final"]
                check(final < 1e-3, f"{name}: {f} final formation error {final} >= 1e-3")
    print(f"runs in {out_root}")
    if failures:
        print(f"{len(failures)} failures")
        return 1
    print("all paper scenarios pass")
    return 0


if __name__ == "__main__":
    sys.exit(main())
