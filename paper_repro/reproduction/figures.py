"""Figures of the reproduction (PNG; matplotlib picks its Agg backend by itself on a machine without a screen): the
map (the paper's Fig. 3), the two routes (Figs. 4-5), a leg's trapezoidal velocity profile (eq. 16-19), the flight
histories and a 3D view of the two flights (our stand-in for the V-REP scene).

The two routes are told apart by colour and line style (:data:`STYLES`), so that curves which lie on top of each
other (the SoC and the voltage of two flights at the same power) stay readable; titles are wrapped to the figure.
"""
from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Mapping

import matplotlib.pyplot as plt
import numpy as np

from paper_repro.pipeline.map import MissionMap
from paper_repro.pipeline.simulation import MissionResult
from paper_repro.pipeline.trajectory import Trajectory

COLORS = {"not_optimal": "tab:red", "optimal": "tab:green"}
LABELS = {"not_optimal": "not optimal (listed order)", "optimal": "optimal (Module 2)"}
# The listed route is drawn first, wide and solid; the optimal one over it, narrower and dashed.
STYLES = {"not_optimal": dict(color="tab:red", ls="-", lw=2.2), "optimal": dict(color="tab:green", ls="--", lw=1.4)}


def _style(label: str) -> dict:
    return dict(STYLES.get(label, dict(color=COLORS.get(label), ls="-", lw=1.5)), label=LABELS.get(label, label))


def _wrapped(title: str, width: int) -> str:
    """``title`` broken into lines of at most ``width`` characters, so that it fits above the axes."""
    return "\n".join(textwrap.wrap(title, width))


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def _plots(ax, mission: MissionMap, size: float = 3.0) -> None:
    for w in mission.waypoints:
        ax.add_patch(plt.Rectangle((w.x - size / 2, w.y - size / 2), size, size, color="yellowgreen", alpha=0.6))
        ax.annotate(w.id, (w.x, w.y), ha="center", va="center", fontsize=8)
    ax.plot(mission.start.x, mission.start.y, "ks")
    ax.annotate(f"{mission.start.id} (start)", (mission.start.x, mission.start.y), xytext=(4, 6),
                textcoords="offset points", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(alpha=0.3)


def map_figure(mission: MissionMap, path: Path) -> Path:
    """The test map with plot numbers (the paper's Fig. 3; ours is a reconstruction)."""
    fig, ax = plt.subplots(figsize=(5, 5))
    _plots(ax, mission)
    ax.set_title(mission.name + (" (reconstruction)" if mission.reconstruction else ""))
    return _save(fig, path)


def routes_figure(mission: MissionMap, trajectories: Mapping[str, Trajectory], path: Path) -> Path:
    """The non-optimal and optimal routes side by side (the paper's Figs. 4-5)."""
    fig, axes = plt.subplots(1, len(trajectories), figsize=(5 * len(trajectories), 5), squeeze=False)
    for ax, (label, traj) in zip(axes[0], trajectories.items()):
        _plots(ax, mission)
        ax.plot(traj.points[:, 0], traj.points[:, 1], "-o", color=COLORS.get(label), ms=3)
        for a, b in zip(traj.points[:-1], traj.points[1:]):
            ax.annotate("", b[:2], a[:2], arrowprops=dict(arrowstyle="->", color=COLORS.get(label)))
        ax.set_title(f"{LABELS.get(label, label)}: {traj.length:.1f} m")
    return _save(fig, path)


def trapezoid_figure(traj: Trajectory, leg: int, path: Path) -> Path:
    """One leg's distance, speed and acceleration along its direction (eq. 16-19, corrected).

    Everything is projected on the leg's own direction, and the acceleration is drawn on the leg's own phases
    (+a, 0, -a), not sampled: the sample at the arrival time belongs to the next leg, whose acceleration in
    another direction would show as a spike at the end."""
    t0, t1 = traj.leg_starts[leg], traj.leg_starts[leg + 1]
    T, tau = t1 - t0, traj.pt * (t1 - t0)
    p0 = traj.points[leg]
    u = (traj.points[leg + 1] - p0) / traj.lengths[leg]
    s = traj.evaluate(np.linspace(t0, t1, 400))
    tl = s.t - t0
    a = traj.speeds[leg] / tau
    fig, axes = plt.subplots(3, 1, figsize=(6, 6), sharex=True)
    axes[0].plot(tl, (s.position - p0) @ u)
    axes[0].set_ylabel("distance (m)")
    axes[1].plot(tl, s.velocity @ u)
    axes[1].set_ylabel("speed (m/s)")
    axes[2].step([0.0, tau, T - tau, T], [a, 0.0, -a, -a], where="post")
    axes[2].set_ylabel("acceleration (m/s²)")
    axes[2].set_xlabel("time in leg (s)")
    for ax in axes:
        for x in (tau, T - tau):
            ax.axvline(x, color="grey", ls=":")
        ax.grid(alpha=0.3)
    axes[0].set_title(f"Leg {traj.ids[leg]} -> {traj.ids[leg + 1]}: {traj.lengths[leg]:.1f} m at "
                      f"V_k = {traj.speeds[leg]:g} m/s, tau = {tau:.2f} s, T = {T:.2f} s")
    return _save(fig, path)


def _every(t: np.ndarray, step: float) -> slice:
    return slice(None, None, max(1, int(round(step / max(t[1] - t[0], 1e-12)))))


def histories_figure(missions: Mapping[str, MissionResult], title: str, path: Path) -> Path:
    """Speed, electric power, State of Charge and battery voltage against time for both routes; each route's
    final SoC and voltage are written at the end of its curve, and a battery cut-off is a labelled vertical line."""
    fig, axes = plt.subplots(4, 1, figsize=(7, 9.5), sharex=True)
    for k, (label, res) in enumerate(missions.items()):
        f = res.flight
        end = res.end_index + 1
        sl = _every(f.t, 0.05)
        t = f.t[:end][sl]
        kw = _style(label)
        axes[0].plot(t, f.speed[:end][sl], **kw)
        axes[1].plot(t, f.power_W[:end][sl], **{**kw, "lw": 0.9 * kw["lw"]})
        axes[2].plot(t, 100 * res.soc[:end][sl], **kw)
        axes[3].plot(t, res.voltage[:end][sl], **kw)
        for ax, value, text in ((axes[2], 100 * res.final_soc, f"{100 * res.final_soc:.1f} %"),
                                (axes[3], res.final_voltage, f"{res.final_voltage:.2f} V")):
            ax.plot(f.t[res.end_index], value, "o", color=kw["color"], ms=5)
            ax.annotate(text, (f.t[res.end_index], value), xytext=(-8, -14) if k else (8, 6),
                        textcoords="offset points", ha="right" if k else "left", color=kw["color"], fontsize=8)
        if res.cutoff_time_s is not None:
            for ax in axes:
                ax.axvline(res.cutoff_time_s, color=kw["color"], ls=":", lw=1.0,
                           label=f"battery cut-off, {LABELS.get(label, label)}" if ax is axes[2] else None)
    for ax, lab in zip(axes, ("speed (m/s)", "electric power (W)", "SoC (%)", "battery voltage (V)")):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
        ax.margins(x=0.08)
    axes[0].legend(fontsize=8, loc="lower right")
    axes[2].legend(fontsize=8, loc="lower left")
    fig.suptitle(_wrapped(title, 60), fontsize=11)
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    return _save(fig, path)


def flight3d_figure(mission: MissionMap, missions: Mapping[str, MissionResult], path: Path) -> Path:
    """3D view of the flights over the plots, at true scale (equal aspect on all three axes): each flight, its
    ground track, drop lines from the waypoints to their plots, the start, and where a battery cut-off ended a
    flight."""
    fig = plt.figure(figsize=(8.5, 4.6))
    fig.subplots_adjust(left=0.04, right=0.96, bottom=-0.2, top=1.1)   # the flat true-scale box: less margin
    ax = fig.add_subplot(projection="3d", computed_zorder=False)   # drawn in this order: markers on top
    for w in mission.waypoints:
        xs, ys = np.array([-1.5, 1.5, 1.5, -1.5, -1.5]) + w.x, np.array([-1.5, -1.5, 1.5, 1.5, -1.5]) + w.y
        ax.plot(xs, ys, 0 * xs, color="olivedrab")
        ax.text(w.x + 1.8, w.y, 0, w.id, fontsize=7)
    for w in (mission.start, *mission.waypoints):
        ax.plot([w.x, w.x], [w.y, w.y], [0.0, w.z], color="0.55", ls=":", lw=0.8)
    for label, res in missions.items():
        kw = _style(label)
        sl = _every(res.flight.t, 0.1)
        pos = res.flight.position[: res.end_index + 1][sl]
        ax.plot(pos[:, 0], pos[:, 1], 0 * pos[:, 2], color=kw["color"], ls=kw["ls"], lw=0.7, alpha=0.6)
        ax.plot(pos[:, 0], pos[:, 1], pos[:, 2], **kw)
    ax.scatter([mission.start.x], [mission.start.y], [mission.start.z], color="k", marker="s", s=30,
               label=f"start {mission.start.id}", depthshade=False)
    for label, res in missions.items():
        if res.cutoff_time_s is not None:
            x, y, z = res.flight.position[res.end_index]
            ax.scatter([x], [y], [z], color=_style(label)["color"], marker="X", s=70, depthshade=False,
                       label=f"battery cut-off at {res.cutoff_time_s:.1f} s ({label.replace('_', ' ')})")
    points = np.array([w.position for w in (mission.start, *mission.waypoints)])
    lo, hi = points.min(axis=0) - 2.0, points.max(axis=0) + 2.0
    top = 0.5 + max(float(points[:, 2].max()),
                    max(float(m.flight.position[: m.end_index + 1, 2].max()) for m in missions.values()))
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(0.0, top)
    ax.set_box_aspect((hi[0] - lo[0], hi[1] - lo[1], top))     # metres are metres on every axis
    ax.set_zticks([0.0, float(np.round(points[:, 2].max()))])
    ax.view_init(elev=24, azim=-62)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(0.0, 0.92))
    ax.set_title("Flights over the plots, true scale (thin: ground tracks; dotted: drop lines)", fontsize=10)
    return _save(fig, path)
