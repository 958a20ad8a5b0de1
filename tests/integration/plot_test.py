#!/usr/bin/python3
"""Integration test of scripts/plot and scripts/report, run the way a user runs them.

The run directories are synthesised here in the fixed trace format: poses
that converge onto a reference (Eq. (44) for tracking, a goal for posture,
an SBC formation point for followers), with every error and statistic
recomputed here from the poses. scripts/report is run against a stand-in
leader executable that writes such a run directory for each scenario.

Run directly (python3 tests/integration/plot_test.py) or through CTest.
"""

import json
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import unittest
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.realpath(__file__))
SOURCE = os.environ.get("PICONET_SOURCE_DIR", os.path.normpath(os.path.join(HERE, "..", "..")))
PLOT = os.path.join(SOURCE, "scripts", "plot")
REPORT = os.path.join(SOURCE, "scripts", "report")
PYTHON = sys.executable

HEADER = ("k,t,x,y,theta,v,omega,xi,ref_x,ref_y,position_error,formation_error,"
          "sep_1,bearing_1,sep_2,bearing_2,v_cmd,omega_cmd")
# Traces written before the commanded-input columns existed.
HEADER_BEFORE_LIMITS = HEADER.rsplit(",", 2)[0]


# --- synthetic run directories ------------------------------------------------

def num(v):
    """Shortest round-trip text of a double ('' for a field that does not apply)."""
    return "" if v is None else repr(float(v))


def stats(errors):
    n = len(errors)
    mean = sum(errors) / n
    var = sum((e - mean) ** 2 for e in errors) / n
    return {"mean": mean, "std": math.sqrt(var), "var": var, "max": max(errors),
            "final": errors[-1]}


def eq44(t):
    return 10 * math.sin(t / 20), 10 * math.sin(t / 40)


def eq44_heading(t):
    return math.atan2(math.cos(t / 40) / 4, math.cos(t / 20) / 2)


def write_trace(directory, name, rows, header=HEADER):
    with open(os.path.join(directory, f"trace_{name}.csv"), "w", encoding="utf-8") as f:
        f.write(header + "\n")
        for r in rows:
            f.write(",".join(num(r.get(c)) if c != "k" else str(r["k"])
                             for c in header.split(",")) + "\n")


def synth_run(directory, kind="tracking", followers=0, steps=400, dt=0.25,
              leader_controller=None, offset=1.0, v_max=None, header=HEADER):
    """Writes a run directory; returns its summary.

    kind: "tracking" (leader on Eq. (44)) or "posture" (leader from (-10, -10)
    to the goal (0, 0)). followers: 0, 1 (SBC) or 2 (the second SSC).
    offset scales the leader's initial error, so runs of different
    controllers differ. v_max: the leader has that input limit; its law
    commands more than it in the first seconds (v_cmd, omega_cmd).
    """
    os.makedirs(directory, exist_ok=True)
    leader_controller = leader_controller or (
        "dynamic_feedback" if kind == "tracking" else "smooth_time_varying")
    d, l_d, phi_d = 1.0, 2.0, math.pi / 3
    leader_rows, follower_rows = [], [[] for _ in range(followers)]
    for k in range(steps + 1):
        t = k * dt
        decay = math.exp(-t / 8)
        if kind == "tracking":
            rx, ry = eq44(t)
            heading = eq44_heading(t)
            x, y = rx - offset * decay, ry + 0.5 * offset * decay
        else:
            rx, ry = 0.0, 0.0
            x, y = -10 * decay, -10 * decay + 3 * math.sin(t / 10) * decay
            heading = math.pi / 4
        leader_rows.append({"k": k, "t": t, "x": x, "y": y, "theta": heading, "v": 0.5,
                            "omega": 0.0, "ref_x": rx, "ref_y": ry,
                            "position_error": math.hypot(x - rx, y - ry)})
        if v_max is not None:
            # The law asks 0.5 + 4 decay; above v_max the robot applies v_max.
            v_cmd, omega_cmd = 0.5 + 4 * decay, 0.2 * decay
            s = min(1.0, v_max / v_cmd)
            leader_rows[-1].update({"v": s * v_cmd, "omega": s * omega_cmd,
                                    "v_cmd": v_cmd, "omega_cmd": omega_cmd})
        pose = (x, y, heading)
        ref_pose = (rx, ry, heading)
        for j in range(followers):
            def point(p):
                # SBC formation point behind robot p at separation l_d, bearing phi_d.
                return (p[0] - l_d * math.cos(p[2] + phi_d), p[1] - l_d * math.sin(p[2] + phi_d))
            fx, fy = point(pose)
            gx, gy = point(ref_pose)
            cx, cy = fx + 1.5 * decay, fy - 1.0 * decay  # castor point, converging
            theta_f = heading + 0.3 * decay
            follower_rows[j].append({
                "k": k, "t": t, "x": cx - d * math.cos(theta_f), "y": cy - d * math.sin(theta_f),
                "theta": theta_f, "v": 0.5, "omega": 0.0, "ref_x": fx, "ref_y": fy,
                "position_error": math.hypot(cx - gx, cy - gy),
                "formation_error": math.hypot(cx - fx, cy - fy),
                "sep_1": math.hypot(cx - pose[0], cy - pose[1]), "bearing_1": phi_d,
                "sep_2": math.hypot(cx - pose[0], cy - pose[1]) if j == 1 else None,
                "bearing_2": phi_d if j == 1 else None})
            pose = (cx - d * math.cos(theta_f), cy - d * math.sin(theta_f), theta_f)
            ref_pose = (gx - d * math.cos(heading), gy - d * math.sin(heading), heading)
    robots = {"leader": {"controller": leader_controller,
                         "position_error": stats([r["position_error"] for r in leader_rows])}}
    if v_max is not None:
        robots["leader"]["limits"] = {"v_max": v_max}
        robots["leader"]["steps_at_limit"] = sum(r["v_cmd"] > v_max for r in leader_rows)
    write_trace(directory, "leader", leader_rows, header)
    for j, rows in enumerate(follower_rows):
        name = f"f{j + 1}"
        write_trace(directory, name, rows, header)
        robots[name] = {"controller": "sbc" if j == 0 else "ssc",
                        "formation_error": stats([r["formation_error"] for r in rows]),
                        "position_error": stats([r["position_error"] for r in rows])}
    summary = {"scenario": os.path.basename(os.path.normpath(directory)), "dt": dt,
               "duration": steps * dt, "steps": steps, "clock": "lockstep", "robots": robots,
               "collisions": [], "collision_count": 0}
    with open(os.path.join(directory, "summary.json"), "w", encoding="utf-8") as f:
        json.dump(summary, f)
    return summary


def fake_leader_main(argv):
    """Stand-in for `leader --scenario F --out DIR --local`: writes a synthetic run."""
    scenario = argv[argv.index("--scenario") + 1]
    out = argv[argv.index("--out") + 1]
    if "--local" not in argv:
        print("fake leader: --local missing", file=sys.stderr)
        return 2
    with open(scenario, encoding="utf-8") as f:
        spec = json.load(f)
    if spec.get("fail"):
        print("fake leader: scenario asks to fail", file=sys.stderr)
        return 3
    synth_run(out, kind=spec["kind"], followers=spec.get("followers", 0), steps=120, dt=0.5,
              leader_controller=spec["controller"], offset=spec.get("offset", 1.0))
    return 0


def read_text(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def write_text(path, text):
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


# --- checks -------------------------------------------------------------------

def png_size(path):
    """(width, height) from a PNG's IHDR chunk; raises if it is not a PNG."""
    with open(path, "rb") as f:
        head = f.read(24)
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        raise AssertionError(f"{path}: not a PNG file")
    return struct.unpack(">II", head[16:24])


def colour_pixels(path, rgb, tol=0.08):
    """Number of pixels of a PNG within tol of an RGB colour (components 0..1)."""
    import matplotlib.image as mpimg
    import numpy as np
    img = mpimg.imread(path)[..., :3]
    return int(np.sum(np.all(np.abs(img - np.asarray(rgb)) < tol, axis=-1)))


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=240)


def quiet(stderr):
    """stderr without matplotlib's one-time font-cache notice."""
    return "\n".join(line for line in stderr.splitlines() if "font cache" not in line)


class PlotTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="plot_test_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def plot(self, *args):
        return run([PYTHON, PLOT, *args])

    def assert_png(self, path, min_w=500, min_h=300):
        self.assertTrue(os.path.isfile(path), f"{path} missing")
        w, h = png_size(path)
        self.assertGreaterEqual(w, min_w, path)
        self.assertGreaterEqual(h, min_h, path)
        self.assertLess(w * h, 4000 * 4000, path)
        self.assertGreater(os.path.getsize(path), 10_000, f"{path}: too small to hold a plot")

    def test_tracking_run_draws_path_and_error(self):
        d = os.path.join(self.tmp, "eq44")
        synth_run(d)
        r = self.plot(d)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stdout, "")
        self.assertEqual(quiet(r.stderr), "")
        self.assert_png(os.path.join(d, "path.png"))
        self.assert_png(os.path.join(d, "error.png"))
        # The leader's line is drawn in the first colour of the cycle (#1f77b4).
        self.assertGreater(colour_pixels(os.path.join(d, "path.png"), (0.12, 0.47, 0.71)), 500)
        self.assertGreater(colour_pixels(os.path.join(d, "error.png"), (0.12, 0.47, 0.71)), 200)
        # No robot has input limits: no inputs figure.
        self.assertFalse(os.path.exists(os.path.join(d, "inputs.png")))

    def test_limited_robot_gets_an_inputs_figure(self):
        d = os.path.join(self.tmp, "limited")
        synth_run(d, followers=1, v_max=1.0)
        r = self.plot(d)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(quiet(r.stderr), "")
        path = os.path.join(d, "inputs.png")
        self.assert_png(path)
        # The leader's applied and commanded inputs and its limit lines, in
        # its colour; the follower (no limits) is not drawn there.
        self.assertGreater(colour_pixels(path, (0.12, 0.47, 0.71)), 300)
        self.assertEqual(colour_pixels(path, (1.0, 0.5, 0.05), 0.05), 0)

    def test_traces_before_the_commanded_columns_are_read(self):
        d = os.path.join(self.tmp, "old")
        synth_run(d, followers=1, header=HEADER_BEFORE_LIMITS)
        r = self.plot(d)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assert_png(os.path.join(d, "path.png"))
        self.assertFalse(os.path.exists(os.path.join(d, "inputs.png")))

    def test_formation_run_draws_every_robot(self):
        d = os.path.join(self.tmp, "sbc")
        synth_run(d, followers=2)
        r = self.plot(d)
        self.assertEqual(r.returncode, 0, r.stderr)
        path = os.path.join(d, "path.png")
        self.assert_png(path)
        self.assert_png(os.path.join(d, "error.png"), min_h=500)
        # Leader, f1 and f2 in the first three colours (#1f77b4, #ff7f0e, #2ca02c).
        for rgb in ((0.12, 0.47, 0.71), (1.0, 0.50, 0.05), (0.17, 0.63, 0.17)):
            self.assertGreater(colour_pixels(path, rgb), 300, rgb)

    def test_posture_run_marks_goal(self):
        d = os.path.join(self.tmp, "posture")
        synth_run(d, kind="posture")
        r = self.plot(d)
        self.assertEqual(r.returncode, 0, r.stderr)
        path = os.path.join(d, "path.png")
        self.assert_png(path)
        # The goal is a gold star (#ffd700).
        self.assertGreater(colour_pixels(path, (1.0, 0.84, 0.0)), 40)

    def test_posture_told_from_tracking_by_the_reference(self):
        # "dynamic_feedback" names a tracking and a posture law, and a new law
        # has no known name: the fixed reference (the goal) marks a posture run.
        sys.path.insert(0, os.path.join(SOURCE, "scripts"))
        from plotlib.runs import load_run
        for kind, controller in (("posture", "dynamic_feedback"), ("posture", "some_new_law"),
                                 ("tracking", "dynamic_feedback"), ("tracking", "some_new_law"),
                                 ("posture", "polar"), ("tracking", "cascaded")):
            d = os.path.join(self.tmp, f"{kind}_{controller}")
            synth_run(d, kind=kind, leader_controller=controller, steps=50)
            self.assertEqual(load_run(d).kind, kind, controller)
        # And the figure shows it: a goal star for posture, none for tracking.
        for kind, goal_drawn in (("posture", True), ("tracking", False)):
            d = os.path.join(self.tmp, f"{kind}_dynamic_feedback")
            r = self.plot(d)
            self.assertEqual(r.returncode, 0, r.stderr)
            gold = colour_pixels(os.path.join(d, "path.png"), (1.0, 0.84, 0.0))
            if goal_drawn:
                self.assertGreater(gold, 40)
            else:
                self.assertEqual(gold, 0)

    def test_svg_into_other_directory(self):
        d = os.path.join(self.tmp, "run")
        out = os.path.join(self.tmp, "figures")
        synth_run(d, followers=1)
        r = self.plot(d, "--format", "svg", "--out", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        for stem in ("path", "error"):
            root = ET.parse(os.path.join(out, f"{stem}.svg")).getroot()
            self.assertTrue(root.tag.endswith("svg"), root.tag)
            text = read_text(os.path.join(out, f"{stem}.svg"))
            self.assertIn("f1 (SBC)", text)  # legend names robot and controller
        self.assertFalse(os.path.exists(os.path.join(d, "path.png")))

    def test_legend_names_controller(self):
        d = os.path.join(self.tmp, "run")
        synth_run(d, leader_controller="cascaded")
        r = self.plot(d, "--format", "svg")
        self.assertEqual(r.returncode, 0, r.stderr)
        text = read_text(os.path.join(d, "path.svg"))
        self.assertIn("leader (cascaded systems)", text)
        self.assertIn("x [m]", text)

    def test_leadership_run_names_each_master_and_its_time(self):
        # summary.json's leadership.masters (a run with handovers): the
        # legend says when each robot led, the desired path is the masters'.
        d = os.path.join(self.tmp, "run")
        summary = synth_run(d, followers=1, steps=400, dt=0.25)
        summary["leadership"] = {"masters": [
            {"robot": "leader", "from": 0.0, "to": 49.75, "steps": 200},
            {"robot": "f1", "from": 50.0, "to": 100.0, "steps": 201}]}
        write_text(os.path.join(d, "summary.json"), json.dumps(summary))
        r = self.plot(d, "--format", "svg")
        self.assertEqual(r.returncode, 0, r.stderr)
        text = read_text(os.path.join(d, "path.svg"))
        self.assertIn("leader (dynamic feedback linearization; master 0-49.75 s)", text)
        self.assertIn("f1 (SBC; master 50-100 s)", text)
        self.assertIn("desired path (each master", text)
        self.assertNotIn("desired path (leader)", text)

    def test_malformed_csv_names_file_line_and_value(self):
        d = os.path.join(self.tmp, "bad")
        synth_run(d, followers=1, steps=20)
        p = os.path.join(d, "trace_f1.csv")
        lines = read_text(p).splitlines()
        fields = lines[4].split(",")
        fields[2] = "abc"  # x of the row on line 5
        lines[4] = ",".join(fields)
        write_text(p, "\n".join(lines) + "\n")
        r = self.plot(d)
        self.assertEqual(r.returncode, 1)
        self.assertIn("trace_f1.csv:5: column 'x' = 'abc': must be a number", r.stderr)
        self.assertFalse(os.path.exists(os.path.join(d, "path.png")))

    def test_wrong_field_count(self):
        d = os.path.join(self.tmp, "bad")
        synth_run(d, steps=20)
        p = os.path.join(d, "trace_leader.csv")
        with open(p, "a", encoding="utf-8") as f:
            f.write("21,5.25,1,2\n")
        r = self.plot(d)
        self.assertEqual(r.returncode, 1)
        self.assertIn("trace_leader.csv:23: 4 fields: must be 18", r.stderr)

    def test_wrong_header(self):
        d = os.path.join(self.tmp, "bad")
        synth_run(d, steps=20)
        p = os.path.join(d, "trace_leader.csv")
        text = read_text(p).replace("theta", "heading", 1)
        write_text(p, text)
        r = self.plot(d)
        self.assertEqual(r.returncode, 1)
        self.assertIn("trace_leader.csv:1: header 'k,t,x,y,heading,", r.stderr)
        self.assertIn("must be 'k,t,x,y,theta,", r.stderr)

    def test_missing_required_value_and_step_order(self):
        d = os.path.join(self.tmp, "bad")
        synth_run(d, steps=20)
        p = os.path.join(d, "trace_leader.csv")
        lines = read_text(p).splitlines()
        lines[3] = ",".join(["2", "", *lines[3].split(",")[2:]])
        write_text(p, "\n".join(lines) + "\n")
        r = self.plot(d)
        self.assertEqual(r.returncode, 1)
        self.assertIn("trace_leader.csv:4: column 't' is empty: must be a number", r.stderr)
        lines[3] = ",".join(["0", "0.5", *lines[3].split(",")[2:]])
        write_text(p, "\n".join(lines) + "\n")
        r = self.plot(d)
        self.assertEqual(r.returncode, 1)
        self.assertIn("trace_leader.csv:4: column 'k' = '0': must be greater than the "
                      "previous step 1", r.stderr)

    def test_header_only(self):
        d = os.path.join(self.tmp, "bad")
        os.makedirs(d)
        write_text(os.path.join(d, "trace_leader.csv"), HEADER + "\n")
        r = self.plot(d)
        self.assertEqual(r.returncode, 1)
        self.assertIn("trace_leader.csv:2: no data rows after the header", r.stderr)

    def test_bad_summary(self):
        d = os.path.join(self.tmp, "bad")
        synth_run(d, steps=20)
        write_text(os.path.join(d, "summary.json"), '{"robots": {"leader": ')
        r = self.plot(d)
        self.assertEqual(r.returncode, 1)
        self.assertIn("summary.json: not valid JSON", r.stderr)
        write_text(os.path.join(d, "summary.json"),
            '{"robots": {"leader": {"position_error": {"mean": "big"}}}}')
        r = self.plot(d)
        self.assertEqual(r.returncode, 1)
        self.assertIn('summary.json: robots.leader.position_error.mean = "big": must be a number',
                      r.stderr)

    def test_collisions_marked(self):
        d = os.path.join(self.tmp, "close")
        summary = synth_run(d, followers=2, steps=100)
        r = self.plot(d)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(colour_pixels(os.path.join(d, "path.png"), (1.0, 0.0, 0.0), 0.1), 0)
        summary["collisions"] = [{"t": 5.0, "robots": ["f1", "f2"], "l": 1.5, "limit": 2.0,
                                  "by": 0.5}]
        summary["collision_count"] = 1
        write_text(os.path.join(d, "summary.json"), json.dumps(summary))
        r = self.plot(d)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertGreater(colour_pixels(os.path.join(d, "path.png"), (1.0, 0.0, 0.0), 0.1), 30)
        summary["collisions"] = [{"t": 5.0, "robots": ["f1"]}]
        write_text(os.path.join(d, "summary.json"), json.dumps(summary))
        r = self.plot(d)
        self.assertEqual(r.returncode, 1)
        self.assertIn('summary.json: collisions[0].robots = ["f1"]: must be two robot names',
                      r.stderr)

    def test_no_traces(self):
        r = self.plot(self.tmp)
        self.assertEqual(r.returncode, 1)
        self.assertIn("no trace_*.csv or trace_*.npy files", r.stderr)
        r = self.plot(os.path.join(self.tmp, "absent"))
        self.assertEqual(r.returncode, 1)
        self.assertIn("not a directory", r.stderr)


class PlotlibTest(unittest.TestCase):
    """The functions behind the figures, called in-process."""

    @classmethod
    def setUpClass(cls):
        sys.path.insert(0, os.path.join(SOURCE, "scripts"))

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="plotlib_test_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_collision_episodes(self):
        from plotlib.figures import collision_episodes
        c = [{"t": round(1.0 + 0.01 * i, 2), "robots": ["a", "b"], "by": 0.001 * i}
             for i in range(6)]
        c += [{"t": 5.0, "robots": ["a", "b"], "by": 0.5}, {"t": 1.02, "robots": ["a", "c"],
                                                            "by": 0.2}]
        episodes = collision_episodes({"dt": 0.01, "collisions": c})
        self.assertEqual([(e[0], e[1], e[2]) for e in episodes],
                         [(1.0, ("a", "b"), 6), (1.02, ("a", "c"), 1), (5.0, ("a", "b"), 1)])
        self.assertAlmostEqual(episodes[0][3], 0.005, places=12)

    def test_posture_snapshots_evenly_spaced_along_path(self):
        import numpy as np
        from plotlib.figures import snapshot_times
        from plotlib.runs import load_run
        d = os.path.join(self.tmp, "posture")
        synth_run(d, kind="posture", steps=400)
        run = load_run(d)
        self.assertEqual(run.kind, "posture")
        times = snapshot_times(run, 6)
        tr = run.leader
        idx = [int(np.searchsorted(tr["t"], t)) for t in times]
        s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(tr["x"]), np.diff(tr["y"])))])
        gaps = np.diff(s[idx])
        # Equal arc length between outlines, to within one step of the path.
        self.assertLess(float(gaps.max() - gaps.min()), 2 * float(np.max(np.diff(s))))
        self.assertEqual(times[0], 0.0)
        # Regular times for a tracking run.
        synth_run(os.path.join(self.tmp, "track"), steps=400)
        run = load_run(os.path.join(self.tmp, "track"))
        np.testing.assert_allclose(np.diff(snapshot_times(run, 5)), 25.0, rtol=1e-12)

    def test_long_thin_path_gets_to_scale_part(self):
        import numpy as np
        from plotlib.figures import is_elongated, to_scale_prefix
        from plotlib.runs import load_run
        d = os.path.join(self.tmp, "eq45")
        os.makedirs(d)
        rows = [{"k": k, "t": 0.1 * k, "x": 0.1 * k, "y": 10 * math.sin(0.1 * k), "theta": 0.0,
                 "ref_x": 0.1 * k, "ref_y": 10 * math.sin(0.1 * k), "position_error": 0.0}
                for k in range(5001)]
        write_trace(d, "leader", rows)
        run = load_run(d)
        self.assertTrue(is_elongated(run))
        part = to_scale_prefix(run, ratio=3.0)
        w = np.ptp(part.leader["x"])
        h = np.ptp(part.leader["y"])
        self.assertLessEqual(w, 3.0 * h + 1e-9)
        self.assertGreater(w, 3.0 * h - 0.2)  # the longest such start, to within one step
        self.assertFalse(is_elongated(part))


class ReportTest(unittest.TestCase):
    """scripts/report with a stand-in leader: tables beside the paper's, figures, failures."""

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="report_test_")
        self.bin = os.path.join(self.tmp, "bin")
        self.scenarios = os.path.join(self.tmp, "scenarios")
        os.makedirs(self.bin)
        os.makedirs(self.scenarios)
        leader = os.path.join(self.bin, "leader")
        with open(leader, "w", encoding="utf-8") as f:
            f.write(f"#!{PYTHON}\nimport sys\nsys.path.insert(0, {HERE!r})\n"
                    "import plot_test\nsys.exit(plot_test.fake_leader_main(sys.argv[1:]))\n")
        os.chmod(leader, 0o755)

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def scenario(self, name, **spec):
        with open(os.path.join(self.scenarios, f"{name}.json"), "w", encoding="utf-8") as f:
            json.dump(spec, f)

    def report(self, out, *extra):
        return run([PYTHON, REPORT, "--out", out, "--bin", self.bin, "--scenarios",
                    self.scenarios, *extra])

    def test_tables_next_to_paper(self):
        offsets = {"approximate_linearization": 2.0, "cascaded": 3.0,
                   "error_model_linearization": 4.0, "dynamic_feedback": 0.5}
        for controller, offset in offsets.items():
            self.scenario(f"table2_eq44_{controller}", kind="tracking", controller=controller,
                          offset=offset)
        self.scenario("fig09_sbc_eq44", kind="tracking", controller="dynamic_feedback",
                      followers=1)
        self.scenario("fig14_stv_goal1", kind="posture", controller="smooth_time_varying")
        out = os.path.join(self.tmp, "out")
        figures = os.path.join(self.tmp, "figures")
        r = self.report(out, "--figures", figures)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        # README selection: Fig. 5 (the dynamic feedback run of Table 2), Fig. 9, the grid.
        self.assertEqual(sorted(os.listdir(figures)), [
            "fig09_sbc_eq44_error.png", "fig09_sbc_eq44_path.png", "formations.png",
            "table2_eq44_dynamic_feedback_error.png", "table2_eq44_dynamic_feedback_path.png"])

        with open(os.path.join(out, "tables.json"), encoding="utf-8") as f:
            tables = json.load(f)
        rows = {row["controller"]: row for row in tables["tables"]["table2"]["rows"]}
        self.assertEqual(len(rows), 4)
        for controller in offsets:
            key = "error_model" if controller.startswith("error") else controller
            with open(os.path.join(out, f"table2_eq44_{controller}", "summary.json")) as f:
                ours = json.load(f)["robots"]["leader"]["position_error"]
            for stat in ("mean", "std", "var"):
                self.assertAlmostEqual(rows[key]["ours"][stat], ours[stat], places=12)
        self.assertEqual(rows["dynamic_feedback"]["paper"], {"mean": 0.0192, "std": 0.0410,
                                                             "var": 0.00017})
        # Table 3 and 4 scenarios are absent: their rows say so instead of inventing numbers.
        self.assertTrue(all(row["ours"] is None for row in tables["tables"]["table3"]["rows"]))

        md = read_text(os.path.join(out, "tables.md"))
        self.assertIn("Table 2", md)
        self.assertIn("| Full state linearized via dynamic feedback | 0.0192 |", md)
        mean = rows["cascaded"]["ours"]["mean"]
        self.assertIn(f"| {mean:.4f} |", md)
        self.assertIn("paper", md.lower())
        self.assertIn("fig09_sbc_eq44", md)
        self.assertIn("fig14_stv_goal1", md)
        for name in ("table2_eq44_cascaded", "fig09_sbc_eq44", "fig14_stv_goal1"):
            png_size(os.path.join(out, name, "path.png"))
            png_size(os.path.join(out, name, "error.png"))
        formation = {row["scenario"]: row for row in tables["posture_formation"]}
        self.assertIn("fig09_sbc_eq44", formation)

    def test_failed_scenario_is_reported(self):
        self.scenario("table2_eq44_cascaded", kind="tracking", controller="cascaded")
        self.scenario("table2_eq44_polar_typo", fail=True)
        out = os.path.join(self.tmp, "out")
        r = self.report(out)
        self.assertEqual(r.returncode, 1)
        self.assertIn("table2_eq44_polar_typo", r.stderr)
        self.assertIn("exit code 3", r.stderr)
        md = read_text(os.path.join(out, "tables.md"))
        self.assertIn("table2_eq44_polar_typo", md)
        self.assertTrue(os.path.isfile(os.path.join(out, "table2_eq44_cascaded", "path.png")))

    def test_missing_leader_binary(self):
        self.scenario("table2_eq44_cascaded", kind="tracking", controller="cascaded")
        r = run([PYTHON, REPORT, "--out", os.path.join(self.tmp, "out"), "--bin",
                 os.path.join(self.tmp, "nowhere"), "--scenarios", self.scenarios])
        self.assertEqual(r.returncode, 1)
        self.assertIn("leader executable", r.stderr)
        self.assertIn("nowhere", r.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=1)
