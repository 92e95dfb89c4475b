"""Module 3: straight legs (eq. 15) flown with the trapezoidal velocity profile of eq. 16-19.

Each leg of length d starts and ends at rest; it lasts T = d / (V_k (1 - pt)), accelerates for tau = pt T at
a = V_k / tau, cruises at V_k and brakes symmetrically (modelling notes section 4). V_k is one speed for every
leg, or each leg's own (a plan of per-leg optimal profiles): the same trapezoid at the leg's V.

Eq. 17-19 as printed do not give a continuous position: eq. 17 omits the offset P(0); eq. 18 multiplies V_k
by the absolute time t instead of the time since tau, so at t = tau it jumps from P(0) + a tau^2/2 to
P(tau) + V_k tau; eq. 19 adds (a t^2 / 2 + V_k t) where the vehicle brakes, so it overshoots P(T). The correct
kinematics used here, with the arc length s(t) along the unit vector u = (P1 - P0) / d of eq. 15:

    s(t) = a t^2 / 2                               0 <= t <= tau          (eq. 17, + P(0))
    s(t) = a tau^2 / 2 + V_k (t - tau)             tau <= t <= T - tau    (eq. 18, local time t - tau)
    s(t) = d - a (T - t)^2 / 2                     T - tau <= t <= T      (eq. 19, decelerating)

and position P0 + s(t) u (eq. 15 with lambda(t) = s(t) / d).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pandas as pd

from gekko_models import FlightProfile, trapezoid_duration

from paper_repro.config import available_memory_bytes, gigabytes
from paper_repro.errors import InputError
from paper_repro.pipeline.map import MissionMap

PAPER_TM = 0.166e-3   # s, the sampling time tm of Tables 2, 5, 8
# Peak memory per sample, from sampling to the written CSV (256 B measured with tracemalloc); the number of
# samples is bounded by the memory available (the paper's tm gives under 1e6 per test).
BYTES_PER_SAMPLE = 300
SAMPLE_COLUMNS = ["t", "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az", "leg"]


@dataclass(frozen=True)
class TrajectorySample:
    t: np.ndarray
    position: np.ndarray       # (n, 3)
    velocity: np.ndarray       # (n, 3)
    acceleration: np.ndarray   # (n, 3)
    leg: np.ndarray            # (n,) leg index, 0-based

    def to_frame(self) -> pd.DataFrame:
        data = np.column_stack([self.t, self.position, self.velocity, self.acceleration])
        df = pd.DataFrame(data, columns=SAMPLE_COLUMNS[:-1])
        df["leg"] = self.leg
        return df


@dataclass(frozen=True)
class Trajectory:
    """A route flown leg by leg with the trapezoidal profile; times in seconds, positions in metres."""

    ids: tuple[str, ...]          # waypoints in flight order, start first
    points: np.ndarray            # (k + 1, 3)
    speed: float | tuple[float, ...]   # V_k, or each of the k legs' own
    pt: float

    def __post_init__(self) -> None:
        if np.ndim(self.speed) and len(self.speed) != len(self.points) - 1:
            raise InputError(f"trajectory: {len(self.speed)} leg speeds for {len(self.points) - 1} legs")

    @property
    def speeds(self) -> np.ndarray:
        """V of every leg (one V_k repeated: the same numbers, so the same trajectory)."""
        return np.broadcast_to(np.asarray(self.speed, float), (len(self.points) - 1,))

    @property
    def lengths(self) -> np.ndarray:
        return np.linalg.norm(np.diff(self.points, axis=0), axis=1)

    @property
    def durations(self) -> np.ndarray:
        """T of every leg (eq. 16-19)."""
        return trapezoid_duration(self.lengths, self.speeds, self.pt)

    @property
    def leg_starts(self) -> np.ndarray:
        """Arrival time at every waypoint (k + 1 values; the last is the mission time)."""
        return np.concatenate([[0.0], np.cumsum(self.durations)])

    @property
    def duration(self) -> float:
        return float(self.leg_starts[-1])

    @property
    def length(self) -> float:
        return float(self.lengths.sum())

    def evaluate(self, t: Sequence[float] | np.ndarray | float) -> TrajectorySample:
        """Exact position, velocity and acceleration at arbitrary times in [0, duration] (eq. 15-19)."""
        t = np.atleast_1d(np.asarray(t, float))
        if np.any(t < 0) or np.any(t > self.duration * (1 + 1e-12)):
            raise InputError(f"trajectory time outside [0, {self.duration:.6g}] s")
        starts, T, d = self.leg_starts, self.durations, self.lengths
        leg = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(T) - 1)
        tl = np.clip(t - starts[leg], 0.0, T[leg])
        Tl, dl, V = T[leg], d[leg], self.speeds[leg]
        tau = self.pt * Tl
        a = V / tau
        accel_phase, decel_phase = tl < tau, tl > Tl - tau
        s = np.where(accel_phase, 0.5 * a * tl**2,
                     np.where(decel_phase, dl - 0.5 * a * (Tl - tl) ** 2, 0.5 * a * tau**2 + V * (tl - tau)))
        v = np.where(accel_phase, a * tl, np.where(decel_phase, a * (Tl - tl), V))
        acc = np.where(accel_phase, a, np.where(decel_phase, -a, 0.0))
        u = (self.points[1:] - self.points[:-1]) / d[:, None]
        p0 = self.points[:-1][leg]
        return TrajectorySample(t, p0 + s[:, None] * u[leg], v[:, None] * u[leg], acc[:, None] * u[leg], leg)

    def sample_times(self, dt: float) -> np.ndarray:
        """Multiples of ``dt`` up to the mission time, which is always included as the last sample."""
        check_samples(self.duration, dt)
        shortest = float(self.durations.min())
        if dt > shortest:
            raise InputError(f"dt = {dt} s is longer than the shortest leg ({shortest:.4g} s)")
        n = int(np.floor(self.duration / dt + 1e-9))
        t = np.arange(n + 1) * dt
        return t if abs(t[-1] - self.duration) < 1e-12 else np.append(t, self.duration)

    def sample(self, dt: float = PAPER_TM) -> TrajectorySample:
        """The trajectory sampled every ``dt`` seconds (default: the paper's tm)."""
        return self.evaluate(self.sample_times(dt))


def max_samples() -> int:
    """The most samples of a trajectory: as many as the memory available now holds."""
    return int(available_memory_bytes() // BYTES_PER_SAMPLE)


def check_samples(duration_s: float, dt: float, where: str = "dt") -> None:
    """Refuse sampling ``duration_s`` every ``dt`` seconds into more than :func:`max_samples` samples, before
    they are allocated; ``where`` names the step (the option of the command)."""
    if not (np.isfinite(dt) and dt > 0):
        raise InputError(f"{where} must be > 0 s, got {dt!r}")
    n, limit = duration_s / dt + 1, max_samples()
    if n > limit:
        raise InputError(f"{where} {dt:g} s: {duration_s:.4g} s of flight would be {n:.3g} samples, about "
                         f"{gigabytes(n * BYTES_PER_SAMPLE)} of memory; {gigabytes(limit * BYTES_PER_SAMPLE)} is "
                         f"available, enough for {limit:.3g} samples (a step of at least {duration_s / limit:.2g} s)")


def shortest_route_s(mission: MissionMap, speed: float, pt: float, closed: bool = True) -> float:
    """A lower bound (s) on the flight time of any route through every plot of ``mission`` (a closed tour when
    ``closed``) at the profile (``speed``, ``pt``): each plot is entered once, by a leg at least as long as the
    shortest allowed leg into it, and a tour enters the start once more (eq. 16-19). Known before any leg is
    solved, it bounds the simulation and the samples of a plan early."""
    points = (mission.start, *mission.waypoints)
    pos = np.array([w.position for w in points])
    allowed = np.ones((len(points), len(points)), dtype=bool)
    if mission.edges is not None:
        index = {w.id: k for k, w in enumerate(points)}
        allowed[:] = False
        for a, b in mission.edges:
            allowed[index[a], index[b]] = True
    np.fill_diagonal(allowed, False)
    into = np.empty(len(points))
    for lo in range(0, len(points), 1024):     # blocks of targets: no n x n x 3 array for a large field
        d = np.linalg.norm(pos[:, None, :] - pos[None, lo:lo + 1024, :], axis=2)
        into[lo:lo + 1024] = np.where(allowed[:, lo:lo + 1024], d, np.inf).min(axis=0, initial=np.inf)
    into[~np.isfinite(into)] = 0.0                # no leg into it: the route search reports that
    return float(trapezoid_duration(into[1:].sum() + (into[0] if closed else 0.0), speed, pt))


def plan_trajectory(mission: MissionMap, order: Sequence[str], speed: float | Sequence[float],
                    pt: float = 0.3) -> Trajectory:
    """Trapezoidal trajectory from the map's start through the plots in ``order`` (ids; the start may lead, and
    a closed tour may end at the start) at ``speed``: V_k, or one speed per leg in flight order."""
    per_leg = np.ndim(speed) > 0
    for v in (speed if per_leg else (speed,)):
        FlightProfile(v, pt)
    order = list(order)
    closed = len(order) > 1 and order[-1] == mission.start.id
    plots = mission.validate_order(order[:-1] if closed else order)
    if not plots:
        raise InputError("order names no plot")
    ids = (mission.start.id, *plots, *((mission.start.id,) if closed else ()))
    for a, b in zip(ids[:-1], ids[1:]):
        if not mission.allowed(a, b):
            raise InputError(f"order: leg {a}->{b} is not allowed by the map's edges")
    points = np.array([mission.point(i).position for i in ids])
    return Trajectory(ids=ids, points=points, speed=tuple(map(float, speed)) if per_leg else float(speed),
                      pt=float(pt))
