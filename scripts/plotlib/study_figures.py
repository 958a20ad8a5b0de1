"""Figures of scripts/link-study: formation error against each swept axis,
the data age the followers used, and (bluetooth-br) the piconet's cost
against `ideal`. Reads the study's aggregated table (one dict per point and
follower, as link-study builds it)."""

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import margins  # noqa: E402
from .figures import DPI, colour  # noqa: E402

AXIS_TITLES = {
    "loss": "loss probability (each way)",
    "delay": "one-way delay [s]",
    "per": "packet error rate",
    "slaves": "slaves in the piconet",
    "packets": "packet types allowed",
    "dt": "step dt [s]",
}
FLOOR = 1e-5  # [m] errors drawn on a log axis are clipped to this


def _axes_of(table):
    return [a for a in ("loss", "delay", "per", "slaves", "packets", "dt")
            if any(r["axis"] == a for r in table)]


def _series(table, axis, follower):
    pts = sorted((r for r in table if r["axis"] == axis and r["follower"] == follower),
                 key=lambda r: r["value"])
    return pts


def _x(axis, pts):
    return np.arange(len(pts)) if axis == "packets" else np.array([r["value"] for r in pts])


def _style_x(ax, axis, pts, dt):
    if axis == "packets":
        ax.set_xticks(np.arange(len(pts)))
        ax.set_xticklabels([r["label"] for r in pts], rotation=30, ha="right", fontsize=7)
    elif axis == "delay":
        _delay_scale(ax, pts, dt)
    elif axis == "dt":
        ax.set_xscale("log")
    ax.set_xlabel(AXIS_TITLES[axis] + (" (linear below dt)" if axis == "delay" else ""))
    ax.grid(True, lw=0.4, alpha=0.6, which="both")


def _delay_scale(ax, pts, dt):
    """Delays from 0: linear up to dt, logarithmic above."""
    ax.set_xscale("symlog", linthresh=dt, linscale=0.5)
    top = max([r["value"] for r in pts] + [dt]) * 1.3
    ax.set_xlim(0.0, top)
    decades = [10.0 ** e for e in range(-6, 4) if 2 * dt <= 10.0 ** e <= top]
    ax.set_xticks([0.0] + decades)
    ax.set_xticklabels(["0"] + [f"{d:g}" for d in decades])


def _followers(table, scenario):
    laws = {r["follower"]: r["law"].upper() for r in table}
    return [(f["name"], laws.get(f["name"], "")) for f in scenario["followers"]]


def _first_failure(pts):
    for r in pts:
        if not r["converged"]:
            return r
    return None


def plot_errors(path, table, scenario, model, converged, dt, stale_after):
    axes = _axes_of(table)
    followers = _followers(table, scenario)
    fig, grid = plt.subplots(3, len(axes), figsize=(4.6 * len(axes) + 1.5, 9.5), squeeze=False,
                             sharey="row")
    for col, axis in enumerate(axes):
        for row, (key, what) in enumerate((("mean", "mean"), ("max", "max"),
                                           ("final", "final (mean over seeds)"))):
            ax = grid[row][col]
            for i, (name, law) in enumerate(followers):
                pts = _series(table, axis, name)
                if not pts:
                    continue
                x = _x(axis, pts)
                y = np.maximum([r[key] for r in pts], FLOOR)
                ax.plot(x, y, "-", color=colour(i), lw=1.2, label=f"{name} ({law})")
                ok = np.array([r["converged"] for r in pts])
                ax.plot(x[ok], y[ok], "o", color=colour(i), ms=4)
                ax.plot(x[~ok], y[~ok], "x", color=colour(i), ms=6, mew=1.5)
                if key == "final" and max(r["runs"] for r in pts) > 1:
                    lo = np.maximum([r["final_max"] for r in pts], FLOOR)
                    ax.vlines(x, y, lo, color=colour(i), lw=0.8, alpha=0.6)
                bad = _first_failure(pts)
                if bad is not None and axis in ("loss", "delay", "per", "slaves"):
                    ax.axvline(bad["value"], ls="--", color=colour(i), lw=0.9, alpha=0.8)
                cut = margins.stale_margin(stale_after, dt, pts[0]["hops"])
                if (axis == "delay" and model == "faults" and row == 0
                        and cut <= max(r["value"] for r in pts)):
                    ax.axvline(cut, ls=":", color=colour(i), lw=1.4)
                if axis == "delay" and key == "final":
                    lag = [(xx, r["predicted_lag_final"]) for xx, r in zip(x, pts)
                           if r.get("predicted_lag_final", "") != ""]
                    if lag:
                        lx, ly = zip(*lag)
                        ax.plot(lx, np.maximum(ly, FLOOR), "+", color="black", ms=8,
                                label=f"{name}: predicted final lag |p(t) - p(t - age)|")
            if key == "final":
                ax.axhline(converged, color="0.3", lw=0.8, ls="-.")
            ax.set_yscale("log")
            if col == 0:
                ax.set_ylabel(f"formation error, {what} [m]")
            if row == 2:
                _style_x(ax, axis, _series(table, axis, followers[0][0]), dt)
            else:
                ax.grid(True, lw=0.4, alpha=0.6, which="both")
                if axis == "packets":
                    ax.set_xticks(np.arange(len(_series(table, axis, followers[0][0]))))
                    ax.set_xticklabels([])
                elif axis == "delay":
                    _delay_scale(ax, _series(table, axis, followers[0][0]), dt)
                elif axis == "dt":
                    ax.set_xscale("log")
    handles, labels = grid[2][0].get_legend_handles_labels()
    for c in range(len(axes)):
        h, lab = grid[2][c].get_legend_handles_labels()
        for hh, ll in zip(h, lab):
            if ll not in labels:
                handles.append(hh)
                labels.append(ll)
    from matplotlib.lines import Line2D
    handles += [Line2D([], [], ls="none", marker="o", color="0.3", label="converged"),
                Line2D([], [], ls="none", marker="x", color="0.3", mew=1.5,
                       label="not converged (some seed)"),
                Line2D([], [], ls="--", color="0.3", label="first point not converged"),
                Line2D([], [], ls="-.", color="0.3", label=f"{converged:g} m: bound above the ideal run's final error")]
    if model == "faults" and "delay" in axes:
        handles.append(Line2D([], [], ls=":", color="0.3", lw=1.4,
                              label="predicted stale cut-off floor(stale_after/dt) dt / hops"))
    fig.legend(handles=handles, loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=8)
    fig.suptitle(f"{scenario.get('name', '')} under {model}: formation error "
                 f"(dt = {dt:g} s, stale_after = {stale_after:g} s, "
                 f"{scenario.get('stale_policy', 'brake')})")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, bbox_inches="tight", pad_inches=0.15)
    plt.close(fig)
    return path


def plot_age(path, table, scenario, model, dt):
    axes = _axes_of(table)
    followers = _followers(table, scenario)
    fig, grid = plt.subplots(1, len(axes), figsize=(4.6 * len(axes) + 1.5, 4.0), squeeze=False)
    for col, axis in enumerate(axes):
        ax = grid[0][col]
        for i, (name, law) in enumerate(followers):
            pts = _series(table, axis, name)
            if not pts:
                continue
            x = _x(axis, pts)
            ax.plot(x, np.maximum([r["age_mean"] for r in pts], FLOOR * dt), "o-",
                    color=colour(i), ms=3.5, lw=1.2, label=f"{name} ({law}), measured mean")
            pred = [(xx, r["predicted_age"]) for xx, r in zip(x, pts)
                    if r.get("predicted_age", "") != ""]
            if pred:
                px, py = zip(*pred)
                ax.plot(px, np.maximum(py, FLOOR * dt), "--", color=colour(i), lw=1.0,
                        label=f"{name}, predicted")
        ax.set_yscale("log")
        _style_x(ax, axis, _series(table, axis, followers[0][0]), dt)
        if col == 0:
            ax.set_ylabel("data age, mean [s]")
    h, lab = grid[0][0].get_legend_handles_labels()
    fig.legend(h, lab, loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=8)
    fig.suptitle(f"{scenario.get('name', '')} under {model}: age of the states the inputs used"
                 f" (zero drawn at {FLOOR * dt:g} s)")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, bbox_inches="tight", pad_inches=0.15)
    plt.close(fig)
    return path


def keeps_up(table, axis, value):
    """Whether the piconet served every follower each step at this point:
    every follower's data age at most two steps."""
    rows = [r for r in table if r["axis"] == axis and r["value"] == value]
    dt = value if axis == "dt" else None
    return bool(rows) and dt is not None and all(r["age_max"] <= 2 * dt + 1e-9 for r in rows)


def plot_cost(path, table, scenario, model, dt):
    """Per follower: formation error mean and max under `ideal`, under the
    model with every follower a slave at the scenario's dt (the base point),
    and at the smallest dt of the dt axis at which the piconet keeps up."""
    followers = _followers(table, scenario)
    n = len(followers)
    base = [r for r in table if r["axis"] == "slaves" and int(r["value"]) == n]
    if not base:
        base = [r for r in table if r["axis"] == "per" and r["value"] == 0]
    series = [("ideal", {r["follower"]: r for r in table if r["axis"] == "ideal"}, "0.6"),
              (f"{model}, {n} slaves, dt = {dt:g} s", {r["follower"]: r for r in base},
               colour(3))]
    up = sorted(r["value"] for r in table if r["axis"] == "dt" and r["follower"] == followers[0][0]
                and keeps_up(table, "dt", r["value"]))
    if up:
        series.append((f"{model}, {n} slaves, dt = {up[0]:g} s (the smallest dt swept "
                       f"that the schedule serves)",
                       {r["follower"]: r for r in table if r["axis"] == "dt"
                        and r["value"] == up[0]}, colour(0)))
    fig, axes = plt.subplots(1, 2, figsize=(12.0, 4.6))
    x = np.arange(n)
    width = 0.8 / len(series)
    for ax, key in zip(axes, ("mean", "max")):
        for j, (label, by, c) in enumerate(series):
            ax.bar(x - 0.4 + width * (j + 0.5),
                   [max(by[f][key], FLOOR) if f in by else np.nan for f, _ in followers], width,
                   label=label, color=c)
        ax.set_xticks(x)
        ax.set_xticklabels([f"{f}\n{law}" for f, law in followers])
        ax.set_yscale("log")
        ax.set_ylabel(f"formation error, {key} [m]")
        ax.grid(True, axis="y", lw=0.4, alpha=0.6, which="both")
    h, lab = axes[0].get_legend_handles_labels()
    fig.legend(h, lab, fontsize=8, loc="lower center", ncol=len(series), frameon=False)
    fig.suptitle(f"{scenario.get('name', '')}: what the {n}-slave schedule costs against ideal "
                 f"(stale_after = {scenario.get('stale_after', 'as the scenario says')} s)")
    fig.tight_layout(rect=(0.0, 0.07, 1.0, 1.0))
    fig.savefig(path, dpi=DPI, bbox_inches="tight", pad_inches=0.15)
    plt.close(fig)
    return path


def plot_study(out, table, scenario, model, converged, dt, stale_after):
    written = [plot_errors(os.path.join(out, "errors.png"), table, scenario, model, converged,
                           dt, stale_after),
               plot_age(os.path.join(out, "age.png"), table, scenario, model, dt)]
    if model == "bluetooth-br":
        written.append(plot_cost(os.path.join(out, "cost.png"), table, scenario, model, dt))
    return written
