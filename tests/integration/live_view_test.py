#!/usr/bin/env python3
"""The live view seen by a browser: `leader --view 0` during a run, the page
loaded in headless Chromium.

For each of three runs (a `--local` replay, a lockstep piconet and a realtime
piconet through scripts/piconet), the test reads the view's address from the
leader's output, loads the page in headless Chromium, and checks from the DOM
the page wrote (--dump-dom) that it received states (#messages > 0, a
simulation time past 0), drew every robot (data-robots-drawn) and, for the
piconets, shows every follower connected. It saves a screenshot of each run
and checks that the robots' colours are on it.

    live_view_test.py --bin BUILD_DIR --source SOURCE_DIR --work DIR

Exit 77 (skipped) when Chromium is not installed.
"""

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from html.parser import HTMLParser
from pathlib import Path

SKIP = 77
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--window-size=1280,800"]
# The page's robot colours, in scene order (view/live_view_page.cpp).
COLOURS = [(0x1f, 0x4e, 0x9c), (0xd1, 0x48, 0x1a), (0x2a, 0x9d, 0x3a), (0x8e, 0x3b, 0xb5)]


class Failure(Exception):
    pass


def find_chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


class DomValues(HTMLParser):
    """The text of the elements with the ids we look for, and <body>'s attributes."""

    def __init__(self):
        super().__init__()
        self.values, self.body, self._id = {}, {}, None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "body":
            self.body = a
        self._id = a.get("id")
        if self._id:
            self.values.setdefault(self._id, "")

    def handle_data(self, data):
        if self._id:
            self.values[self._id] += data

    def handle_endtag(self, tag):
        self._id = None


def chromium(browser, url, work, extra, budget_ms):
    profile = tempfile.mkdtemp(prefix="chromium-", dir=work)
    try:
        cmd = [browser, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
               f"--virtual-time-budget={budget_ms}", *extra, url]
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=120,
                           check=False)
        if r.returncode != 0:
            raise Failure(f"chromium exited {r.returncode}: {r.stderr.decode(errors='replace')[-800:]}")
        return r.stdout.decode("utf-8", "replace")
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def wait_for_view(proc, log_path, timeout=60.0):
    """The view URL from the process's stderr log or stdout (read line by line)."""
    deadline = time.monotonic() + timeout
    pattern = re.compile(r"(?:^view |live view on )(http://127\.0\.0\.1:\d+/)")
    while time.monotonic() < deadline:
        if log_path.exists():
            for line in log_path.read_text(errors="replace").splitlines():
                m = pattern.search(line)
                if m:
                    return m.group(1)
        if proc.poll() is not None:
            raise Failure(f"{proc.args[0]} exited {proc.returncode} before serving the view; "
                          f"see {log_path}")
        time.sleep(0.05)
    raise Failure(f"no view address within {timeout} s; see {log_path}")


def colour_pixels(png, colour, tol=40):
    """Pixels of `png` within `tol` of `colour` (None when matplotlib is missing)."""
    try:
        import matplotlib.image as mpimg  # Debian's python3-matplotlib
    except ImportError:
        return None
    img = mpimg.imread(str(png))
    rgb = (img[..., :3] * 255.0) if img.dtype.kind == "f" else img[..., :3].astype(float)
    d = abs(rgb - [float(c) for c in colour]).max(axis=-1)
    return int((d <= tol).sum())


def check_page(browser, url, work, label, robots, followers_connected):
    """Loads the page twice: the DOM it wrote, then a screenshot."""
    # Headless Chromium's virtual time can run out before the WebSocket has
    # delivered anything (or before the page has drawn it) on a loaded
    # machine: up to three loads, longer each.
    for attempt, budget in enumerate((3000, 6000, 12000), start=1):
        dom = chromium(browser, url, work, ["--dump-dom"], budget)
        v = DomValues()
        v.feed(dom)
        messages = int(v.values.get("messages", "0").strip() or 0)
        drawn = int(v.body.get("data-robots-drawn", "0"))
        if messages > 0 and drawn == robots:
            break
        print(f"{label}: load {attempt} ({budget} ms of virtual time) saw {messages} states, "
              f"{drawn} robots drawn")
    sim_time = float(v.values.get("sim-time", "0").strip() or 0)
    print(f"{label}: {messages} states received, t = {sim_time} s, {drawn} robots drawn, "
          f"followers {v.values.get('followers', '?')}, phase {v.values.get('phase', '?')}, "
          f"scene {v.values.get('scenario', '?')}, socket {v.values.get('conn', '?')}")
    if messages < 1:
        raise Failure(f"{label}: the page received no state (#messages = {messages})")
    if sim_time <= 0.0:
        raise Failure(f"{label}: the page shows no simulation time past 0 (#sim-time = {sim_time})")
    if drawn != robots:
        raise Failure(f"{label}: {drawn} robots drawn, expected {robots}")
    if followers_connected is not None:
        want = f"{followers_connected} / {robots - 1}"
        if v.values.get("followers", "").strip() != want:
            raise Failure(f"{label}: followers connected '{v.values.get('followers')}', "
                          f"expected '{want}'")
    png = work / f"live_view_{label}.png"
    # The screenshot is a load of its own: its states can be late as the
    # DOM's were, so it gets the same retries, starting from the budget that
    # worked for the DOM.
    budgets = [b for b in (3000, 6000, 12000) if b >= budget] or [12000]
    for attempt, shot_budget in enumerate(budgets, start=1):
        png.unlink(missing_ok=True)
        chromium(browser, url, work, [f"--screenshot={png}"], shot_budget)
        if not png.exists() or png.stat().st_size < 5000:
            raise Failure(f"{label}: no screenshot (or an empty one) at {png}")
        missing = [(i, n) for i, colour in enumerate(COLOURS[:robots])
                   if (n := colour_pixels(png, colour)) is not None and n < 30]
        if not missing:
            break
        print(f"{label}: screenshot {attempt} ({shot_budget} ms of virtual time) lacks robots "
              f"{[i for i, _ in missing]}")
    if missing:
        i, n = missing[0]
        raise Failure(f"{label}: robot {i}'s colour has {n} pixels on {png}: not drawn")
    print(f"{label}: screenshot {png}")


def write_scenario(source, name, work, **changes):
    s = json.loads((source / "scenarios" / name).read_text())
    for k, val in changes.items():
        s[k] = val
    path = work / f"view_{Path(name).stem}.json"
    path.write_text(json.dumps(s))
    return path, 1 + len(s.get("followers", []))


def stop(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def run_local(args, browser, work):
    scenario, robots = write_scenario(args.source, "examples/formation_four_robots.json", work)
    log = work / "local.log"
    leader = args.bin / "leader" / "leader"
    with open(log, "wb") as out:
        proc = subprocess.Popen([str(leader), "--scenario", str(scenario), "--out",
                                 str(work / "run_local"), "--local", "--view", "0",
                                 "--view-speed", "4", "--log-level", "warn"],
                                stdout=out, stderr=subprocess.STDOUT)
    try:
        url = wait_for_view(proc, log)
        check_page(browser, url, work, "local", robots, None)
        proc.wait(timeout=120)
        if proc.returncode != 0:
            raise Failure(f"local: leader exited {proc.returncode}; see {log}")
    finally:
        stop(proc)


def run_piconet(args, browser, work, label, name, **changes):
    scenario, robots = write_scenario(args.source, name, work, **changes)
    log = work / f"{label}.log"
    with open(log, "wb") as out:
        proc = subprocess.Popen([sys.executable, str(args.source / "scripts" / "piconet"), "run",
                                 str(scenario), "--out", str(work / f"run_{label}"),
                                 "--bin", str(args.bin),
                                 "--follower-bin", str(args.follower_bin or args.bin),
                                 "--view", "0", "--no-progress",
                                 "--log-level", "info"],
                                stdout=out, stderr=subprocess.STDOUT)
    try:
        url = wait_for_view(proc, log)
        # The page is loaded once every follower has joined and the run goes.
        deadline = time.monotonic() + 60
        while True:
            if proc.poll() is not None:
                raise Failure(f"{label}: the run ended before it could be watched; see {log}")
            try:
                with open(work / f"run_{label}" / "logs" / "leader.log", errors="replace") as f:
                    if "run started" in f.read():
                        break
            except OSError:
                pass
            if time.monotonic() > deadline:
                raise Failure(f"{label}: the run did not start within 60 s; see {log}")
            time.sleep(0.05)
        check_page(browser, url, work, label, robots, robots - 1)
    finally:
        stop(proc)
    sanitizer_reports(work / f"run_{label}" / "logs", label)


# What a sanitizer build's processes write when they find something (the
# piconet run is stopped by SIGTERM, so its exit codes say nothing of it).
SANITIZER_REPORTS = ("WARNING: ThreadSanitizer", "ERROR: AddressSanitizer", "runtime error:",
                     "ERROR: LeakSanitizer")


def sanitizer_reports(logs, label):
    for f in sorted(logs.glob("*.log")):
        text = f.read_text(errors="replace")
        for marker in SANITIZER_REPORTS:
            if marker in text:
                at = text.index(marker)
                raise Failure(f"{label}: {f.name} holds a sanitizer report:\n{text[at:at + 3000]}")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--bin", type=Path, required=True, help="build tree (leader/leader)")
    p.add_argument("--follower-bin", type=Path,
                   help="build tree of the followers (default --bin): the ThreadSanitizer "
                        "tree builds only the targets that start a thread")
    p.add_argument("--source", type=Path, required=True)
    p.add_argument("--work", type=Path, required=True)
    args = p.parse_args()
    browser = find_chromium()
    if not browser:
        print("chromium is not installed (scripts/setup installs it); skipping")
        return SKIP
    work = args.work.resolve()
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    try:
        if not os.environ.get("LIVE_VIEW_ONLY_REALTIME"):
            run_local(args, browser, work)
            # Long enough to be still running while the browser watches; stopped after.
            run_piconet(args, browser, work, "lockstep", "integration/long_lockstep.json")
        run_piconet(args, browser, work, "realtime", "integration/realtime_three.json",
                    duration=60.0)
    except Failure as e:
        print(f"FAIL: {e}", file=sys.stderr)
        return 1
    print("live view: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
