"""Figures of a run, in the manner of the paper's section 7.

- leader tracking (Fig. 5-8): desired and actual path; error norm against time;
- formation (Figs. 9-13, 20): every robot's path with the robots drawn as
  oriented triangles at regular times; formation error against time;
- posture (Figs. 14-19): path to the goal with the goal marked.

Axes are in metres with equal aspect (unless one side of the path is many
times the other, as for Eq. (45), where the axes say so).
"""

import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after choosing the backend)
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from .runs import MARKED_COLLISION_DEPTH, collision_episodes, controller_label  # noqa: E402

FORMATS = ("png", "svg")
DPI = 120
SNAPSHOTS = 8  # robot outlines drawn per path
MAX_EQUAL_ASPECT = 6.0  # beyond this width/height ratio, x and y get their own scales

_COLOURS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def colour(i):
    return _COLOURS[i % len(_COLOURS)]


def _finite(a):
    return a[np.isfinite(a)]


def _extent(traces, with_refs):
    xs, ys = [], []
    for tr in traces:
        xs.append(_finite(tr["x"]))
        ys.append(_finite(tr["y"]))
        if with_refs:
            xs.append(_finite(tr["ref_x"]))
            ys.append(_finite(tr["ref_y"]))
    x = np.concatenate(xs)
    y = np.concatenate(ys)
    if x.size == 0:
        return 0.0, 0.0, 1.0, 1.0
    return float(x.min()), float(x.max()), float(y.min()), float(y.max())


def snapshot_times(run, n):
    """Times at which the robots are drawn: n regular times from the first to the
    last step; for posture runs, n points evenly spaced along the leader's path
    (the robot reaches its goal early and would otherwise be drawn there n times)."""
    tr = run.leader
    t = tr["t"]
    if len(t) <= n:
        return t.copy()
    if run.kind == "posture":
        step = np.hypot(np.diff(tr["x"]), np.diff(tr["y"]))
        s = np.concatenate([[0.0], np.cumsum(np.nan_to_num(step))])
        if s[-1] > 0:
            idx = np.searchsorted(s, np.linspace(0.0, s[-1], n)).clip(0, len(t) - 1)
            return np.unique(t[idx])
    return np.linspace(t[0], t[-1], n)


def _index_at(tr, t):
    return min(int(np.searchsorted(tr["t"], t)), len(tr) - 1)


def snapshot_text(run, n):
    if run.kind == "posture":
        return f"pose at {n} points along\nthe leader's path"
    return f"pose at {n} regular times"


def _triangle(x, y, theta, size):
    """A robot outline: an isosceles triangle pointing along theta."""
    pts = np.array([[1.0, 0.0], [-0.6, 0.55], [-0.35, 0.0], [-0.6, -0.55]]) * size
    c, s = math.cos(theta), math.sin(theta)
    rot = np.array([[c, -s], [s, c]])
    return pts @ rot.T + np.array([x, y])


def _draw_links(ax, run, snapshots):
    """Thin lines joining the robots at each snapshot time: the formation's shape."""
    for t in snapshot_times(run, snapshots):
        pts = []
        for tr in run.traces:
            i = _index_at(tr, t)
            if np.isfinite(tr["x"][i]) and np.isfinite(tr["y"][i]):
                pts.append((tr["x"][i], tr["y"][i]))
        for a in range(len(pts)):
            for b in range(a + 1, len(pts)):
                ax.plot([pts[a][0], pts[b][0]], [pts[a][1], pts[b][1]], ":", color="0.45",
                        lw=0.8, zorder=4)


def is_elongated(run):
    """True when the paths are too long and thin to draw at equal aspect."""
    x0, x1, y0, y1 = _extent(run.traces + [run.leader], with_refs=True)
    w, h = max(x1 - x0, 1e-9), max(y1 - y0, 1e-9)
    return max(w, h) / min(w, h) > MAX_EQUAL_ASPECT


def to_scale_prefix(run, ratio=3.0):
    """The longest start of the run whose leader path (and reference) fits a ratio:1 box."""
    tr = run.leader
    xs = np.where(np.isfinite(tr["ref_x"]), tr["ref_x"], tr["x"])
    ys = np.where(np.isfinite(tr["ref_y"]), tr["ref_y"], tr["y"])
    xs, ys = np.fmin(xs, tr["x"]), np.fmin(ys, tr["y"])  # extent of both, from below
    xu = np.fmax(np.where(np.isfinite(tr["ref_x"]), tr["ref_x"], tr["x"]), tr["x"])
    yu = np.fmax(np.where(np.isfinite(tr["ref_y"]), tr["ref_y"], tr["y"]), tr["y"])
    w = np.fmax.accumulate(xu) - np.fmin.accumulate(xs)
    h = np.fmax.accumulate(yu) - np.fmin.accumulate(ys)
    ok = np.nonzero(np.maximum(w, h) <= ratio * np.maximum(np.minimum(w, h), 1e-9))[0]
    n = int(ok[-1]) if ok.size else min(len(tr) - 1, 10)
    return run.until(tr["t"][max(n, 1)])


def _draw_collisions(ax, run):
    """Red crosses where two robots began to come closer than the limit 2d."""
    traces = {tr.name: tr for tr in run.traces}
    episodes = collision_episodes(run.summary)
    if not episodes:
        return None
    marked = [e for e in episodes if e[3] >= MARKED_COLLISION_DEPTH]
    xs, ys = [], []
    for t, pair, _, _ in marked:
        for name in pair:
            tr = traces.get(name)
            if tr is None or t > tr["t"][-1]:
                continue
            i = min(int(np.searchsorted(tr["t"], t)), len(tr) - 1)
            xs.append(tr["x"][i])
            ys.append(tr["y"][i])
    steps = sum(e[2] for e in episodes)
    shallow = sum(e[2] for e in episodes if e[3] < MARKED_COLLISION_DEPTH)
    def n_steps(n):
        return f"{n} step" + ("" if n == 1 else "s")

    text = f"closer than 2d: {n_steps(steps)}"
    if marked:
        text += (f"\nx: start of {len(marked)} episodes deeper than "
                 f"{MARKED_COLLISION_DEPTH * 1000:g} mm (up to {max(e[3] for e in marked):.2g} m)")
    if shallow:
        text += (f"\n{n_steps(shallow)} within {MARKED_COLLISION_DEPTH * 1000:g} mm of 2d "
                 f"(l_d = 2d): not marked")
    if not xs:
        return Line2D([], [], ls="none", marker="x", mec="red", label=text)
    return ax.scatter(xs, ys, marker="x", s=30, c="red", lw=1.2, zorder=7, label=text)


def draw_paths(ax, run, snapshots=SNAPSHOTS, legend=True, title=None, outside=False):
    """Every robot's path, the leader's reference, robot outlines, goal."""
    x0, x1, y0, y1 = _extent(run.traces, with_refs=False)
    lx0, lx1, ly0, ly1 = _extent([run.leader], with_refs=True)
    x0, x1, y0, y1 = min(x0, lx0), max(x1, lx1), min(y0, ly0), max(y1, ly1)
    width, height = max(x1 - x0, 1e-9), max(y1 - y0, 1e-9)
    equal = max(width, height) / max(min(width, height), 1e-9) <= MAX_EQUAL_ASPECT
    size = 0.028 * (max(width, height) if equal else min(max(width, height), 10 * min(width, height)))
    size = max(size, 0.05)

    leader = run.leader
    handles = []
    if run.kind == "tracking" and run.masters():
        # With leadership the mission's reference is on the master's rows:
        # each master's while it led (shifted by its offset at the handover).
        by_name = {tr.name: tr for tr in run.traces}
        for n, (name, t0, t1) in enumerate(run.masters()):
            tr = by_name.get(name)
            if tr is None:
                continue
            keep = (tr["t"] >= t0 - 1e-9) & (tr["t"] <= t1 + 1e-9)
            (h,) = ax.plot(tr["ref_x"][keep], tr["ref_y"][keep], "--", color="0.25", lw=1.2,
                           label="desired path (each master's while it led)" if n == 0 else None,
                           zorder=2)
            if n == 0:
                handles.append(h)
    elif run.kind == "tracking":
        (h,) = ax.plot(leader["ref_x"], leader["ref_y"], "--", color="0.25", lw=1.2,
                       label="desired path (leader)", zorder=2)
        handles.append(h)
    for i, tr in enumerate(run.traces):
        (h,) = ax.plot(tr["x"], tr["y"], "-", color=colour(i), lw=1.4,
                       label=run.label(tr.name), zorder=3)
        handles.append(h)
        ax.plot(tr["x"][0], tr["y"][0], "o", ms=5, mfc="none", mec=colour(i), zorder=4)
        if equal:
            for j in sorted({_index_at(tr, t) for t in snapshot_times(run, snapshots)}):
                if not (np.isfinite(tr["x"][j]) and np.isfinite(tr["y"][j])
                        and np.isfinite(tr["theta"][j])):
                    continue
                ax.add_patch(Polygon(_triangle(tr["x"][j], tr["y"][j], tr["theta"][j], size),
                                     closed=True, fc=colour(i), ec="black", lw=0.6,
                                     alpha=0.85, zorder=5))
    if equal and snapshots and run.formation:
        _draw_links(ax, run, snapshots)
    if equal and snapshots:
        handles.append(Line2D([], [], ls="none", marker=(3, 0, -90), ms=8, mfc="0.6",
                              mec="black", label=snapshot_text(run, snapshots)
                              + ("\n(dotted: robots at that time)" if run.formation else "")))
    handles.append(Line2D([], [], ls="none", marker="o", ms=5, mfc="none", mec="0.3",
                          label="start"))
    if run.kind == "posture":
        gx, gy = _finite(leader["ref_x"]), _finite(leader["ref_y"])
        if gx.size and gy.size:
            (h,) = ax.plot(gx[-1], gy[-1], "*", ms=16, mfc="gold", mec="black", zorder=6,
                           ls="none", label=f"goal ({gx[-1]:g}, {gy[-1]:g})")
            handles.append(h)

    h = _draw_collisions(ax, run)
    if h is not None:
        handles.append(h)

    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if equal:
        ax.set_aspect("equal", adjustable="datalim")
    else:
        ax.set_xlabel("x [m]  (x and y drawn to different scales)")
    pad = 0.06 * max(width, height) if equal else 0.0
    if equal:
        ax.set_xlim(x0 - pad, x1 + pad)
        ax.set_ylim(y0 - pad, y1 + pad)
    ax.grid(True, lw=0.4, alpha=0.6)
    if title is not None:
        ax.set_title(title)
    if legend and outside:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8,
                  borderaxespad=0.0)
    elif legend:
        ax.legend(handles=handles, loc="best", fontsize=8, framealpha=0.85)
    return handles


def draw_goal_zoom(ax, run, fraction=0.06, size=0.36):
    """An inset around the goal of a posture run, in the emptiest corner of ax."""
    gx, gy = _finite(run.leader["ref_x"]), _finite(run.leader["ref_y"])
    if not (gx.size and gy.size):
        return None
    gx, gy = gx[-1], gy[-1]
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    r = max(fraction * max(x1 - x0, y1 - y0), 1e-3)
    # Corner of the axes (in axes coordinates) holding the fewest path points.
    pts = np.concatenate([np.column_stack([(tr["x"] - x0) / (x1 - x0), (tr["y"] - y0) / (y1 - y0)])
                          for tr in run.traces])
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    corners = [(1 - size - 0.02, 0.02), (0.02, 0.02), (1 - size - 0.02, 1 - size - 0.02),
               (0.02, 1 - size - 0.02)]

    def crowd(c):
        inside = ((pts[:, 0] >= c[0] - 0.03) & (pts[:, 0] <= c[0] + size + 0.03)
                  & (pts[:, 1] >= c[1] - 0.03) & (pts[:, 1] <= c[1] + size + 0.03))
        goal_inside = (c[0] <= (gx - x0) / (x1 - x0) <= c[0] + size
                       and c[1] <= (gy - y0) / (y1 - y0) <= c[1] + size)
        return int(inside.sum()) + (len(pts) if goal_inside else 0)

    corner = min(corners, key=crowd)
    inset = ax.inset_axes([corner[0], corner[1], size, size])
    for i, tr in enumerate(run.traces):
        inset.plot(tr["x"], tr["y"], "-", color=colour(i), lw=1.2)
        j = len(tr) - 1
        if np.isfinite(tr["theta"][j]):
            inset.add_patch(Polygon(_triangle(tr["x"][j], tr["y"][j], tr["theta"][j], 0.1 * r),
                                    closed=True, fc=colour(i), ec="black", lw=0.5, zorder=5))
    inset.plot(gx, gy, "*", ms=12, mfc="gold", mec="black", zorder=6)
    inset.set_xlim(gx - r, gx + r)
    inset.set_ylim(gy - r, gy + r)
    inset.set_aspect("equal", adjustable="box")
    inset.tick_params(labelsize=6)
    inset.grid(True, lw=0.3, alpha=0.6)
    inset.set_title(f"near the goal (\u00b1{r:.2g} m), final pose", fontsize=7)
    return inset


def draw_errors(fig, run):
    """Error norms against time: formation error (followers) and position error."""
    if run.formation:
        ax_f, ax_p = fig.subplots(2, 1, sharex=True)
        for i, tr in enumerate(run.traces):
            if tr is run.leader or not tr.has("formation_error"):
                continue
            ax_f.plot(tr["t"], tr["formation_error"], color=colour(i), lw=1.2,
                      label=run.label(tr.name))
        ax_f.set_ylabel("formation error [m]")
        ax_f.set_title("(a) distance of each follower from its formation point")
        axes = [ax_f, ax_p]
    else:
        ax_p = fig.subplots(1, 1)
        axes = [ax_p]
    for i, tr in enumerate(run.traces):
        if tr.has("position_error"):
            ax_p.plot(tr["t"], tr["position_error"], color=colour(i), lw=1.2,
                      label=run.label(tr.name))
    what = "distance from the goal" if run.kind == "posture" else "distance from the reference"
    ax_p.set_ylabel("position error [m]")
    ax_p.set_title(("(b) " if run.formation else "") + what)
    ax_p.set_xlabel("t [s]")
    if run.kind == "posture":
        # A posture law that stalls near the goal (the paper's polar controller)
        # differs from one that converges only in the last decades: log scale.
        ax_p.set_yscale("log")
        ax_p.set_title(ax_p.get_title() + " (log scale)")
    for ax in axes:
        ax.grid(True, lw=0.4, alpha=0.6)
        if ax.get_yscale() == "linear":
            ax.set_ylim(bottom=0.0)
        if ax.lines:
            ax.legend(loc="best", fontsize=8, framealpha=0.85)
    return axes


def limited_traces(run):
    """The robots whose traces hold the law's command next to the applied input."""
    return [(i, tr) for i, tr in enumerate(run.traces) if tr.has("v_cmd")]


def draw_inputs(fig, run):
    """v and omega against time for each robot with input limits: what it
    applied (solid), what its law commanded (dashed) and its limits (dotted).
    The axes hold the applied inputs and the limits; a command far beyond
    them (the dynamic-feedback posture law asks ~120 rad/s from rest) is cut
    at the edge, and the title says so."""
    ax_v, ax_w = fig.subplots(2, 1, sharex=True)
    cut = False
    for ax, applied, commanded, limit, unit, name in (
            (ax_v, "v", "v_cmd", "v_max", "m/s", "forward speed v"),
            (ax_w, "omega", "omega_cmd", "omega_max", "rad/s", "turn rate \u03c9")):
        span = 0.0
        for i, tr in limited_traces(run):
            ax.plot(tr["t"], tr[applied], "-", color=colour(i), lw=1.2,
                    label=f"{run.label(tr.name)}, applied")
            ax.plot(tr["t"], tr[commanded], "--", color=colour(i), lw=0.9, alpha=0.75,
                    label=f"{tr.name}, commanded")
            span = max(span, float(np.nanmax(np.abs(tr[applied]))))
            value = ((run.summary or {}).get("robots", {}).get(tr.name, {})
                     .get("limits", {}).get(limit))
            if isinstance(value, (int, float)):
                for sign in (1.0, -1.0):
                    ax.axhline(sign * value, ls=":", color=colour(i), lw=1.0)
                span = max(span, float(value))
            cut = cut or bool(np.nanmax(np.abs(tr[commanded])) > 1.25 * max(span, 1e-9))
        if span > 0.0:
            ax.set_ylim(-1.25 * span, 1.25 * span)
        ax.set_ylabel(f"{applied} [{unit}]")
        ax.set_title(name, fontsize=9)
        ax.grid(True, lw=0.4, alpha=0.6)
    ax_w.set_xlabel("t [s]")
    ax_v.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7, borderaxespad=0.0)
    note = "applied (solid), commanded by the law (dashed), limits (dotted)"
    if cut:
        note += "; commands beyond the axes are cut"
    fig.suptitle(f"{run.name}: inputs of the robots with limits\n{note}", fontsize=10)
    return ax_v, ax_w


def _kind_text(run):
    if run.formation:
        laws = sorted({controller_label(run.controller(f.name)) for f in run.followers})
        return f"formation ({', '.join(laws)}), leader {run.kind}"
    return f"leader {run.kind}"


def plot_run(run, out_dir=None, fmt="png"):
    """Draws path.<fmt> and error.<fmt> of a run, and inputs.<fmt> when some
    robot has input limits; returns the files written."""
    if fmt not in FORMATS:
        raise ValueError(f"format '{fmt}': must be one of {', '.join(FORMATS)}")
    out_dir = out_dir or run.directory
    os.makedirs(out_dir, exist_ok=True)
    written = []

    if is_elongated(run):
        # Long thin paths (Eq. (45)): the whole run at two scales, then its start to scale.
        part = to_scale_prefix(run)
        fig, (ax_all, ax_part) = plt.subplots(2, 1, figsize=(11.0, 8.0),
                                              gridspec_kw={"height_ratios": [1, 1.6]})
        draw_paths(ax_all, run, title=f"{run.name}: {_kind_text(run)}", outside=True)
        draw_paths(ax_part, part, title=f"the first {part.leader['t'][-1]:g} s, to scale",
                   outside=True)
    else:
        fig, ax = plt.subplots(figsize=(10.0, 6.5))
        draw_paths(ax, run, title=f"{run.name}: {_kind_text(run)}", outside=True)
        if run.kind == "posture":
            ax.apply_aspect()  # settle the limits the inset's corner is chosen from
            draw_goal_zoom(ax, run)
    fig.tight_layout()
    written.append(_save(fig, out_dir, "path", fmt))

    fig = plt.figure(figsize=(8.0, 6.0 if run.formation else 3.8))
    draw_errors(fig, run)
    fig.suptitle(f"{run.name}: error norm", fontsize=11)
    fig.tight_layout()
    written.append(_save(fig, out_dir, "error", fmt))

    if limited_traces(run):
        fig = plt.figure(figsize=(9.5, 6.0))
        draw_inputs(fig, run)
        fig.tight_layout()
        written.append(_save(fig, out_dir, "inputs", fmt))
    return written


def plot_overlay(runs, path, title):
    """Leader paths of several runs on one axes (the paper's Figs. 7 and 8)."""
    fig, ax = plt.subplots(figsize=(9.5, 6.5))
    ref = runs[0].leader
    ax.plot(ref["ref_x"], ref["ref_y"], "--", color="0.25", lw=1.2, label="desired path")
    for i, run in enumerate(runs):
        tr = run.leader
        ax.plot(tr["x"], tr["y"], "-", color=colour(i), lw=1.4,
                label=f"{tr.name} ({controller_label(run.controller(tr.name))})")
        ax.plot(tr["x"][0], tr["y"][0], "o", ms=5, mfc="none", mec=colour(i))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, lw=0.4, alpha=0.6)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, borderaxespad=0.0)
    ax.set_title(title)
    fig.tight_layout()
    return _save_path(fig, path)


def plot_grid(runs, path, title):
    """Paths of several runs side by side (the formation figures at a glance)."""
    n = len(runs)
    cols = min(3, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 6.4 * rows), squeeze=False)
    for ax, run in zip(axes.flat, runs):
        handles = draw_paths(ax, run, legend=False, title=run.name)
        ax.legend(handles=handles, fontsize=6.5, loc="upper center", ncol=2,
                  bbox_to_anchor=(0.5, -0.12), frameon=False)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.suptitle(title)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.97))
    return _save_path(fig, path)


def _save(fig, out_dir, stem, fmt):
    return _save_path(fig, os.path.join(out_dir, f"{stem}.{fmt}"))


def _save_path(fig, path):
    fig.savefig(path, dpi=DPI, bbox_inches="tight", pad_inches=0.15)
    plt.close(fig)
    return path
