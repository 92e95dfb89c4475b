"""Surrogate leg costs: the eq. 14 energy of level legs from a smooth fit to a few exact solves (Module 1).

For one speed V_k, pt and parameter set, a level leg of length d has the fixed duration T = d / (V_k (1 - pt))
(eq. 16-19) and the optimal energy E = P_hover T + R(d, heading): hovering for T, plus a small manoeuvre part R
(accelerating, tilting and braking; under 0.1 % of E beyond ~8 m at 1 m/s). At a fixed mean speed R falls
roughly as 1 / d, so the model fits ``d R`` (nearly constant) rather than E:

* lengths: Chebyshev-Lobatto nodes in log d over [lo, hi], the powers of two bracketing the map's level legs
  (so maps of a similar scale share one model);
* headings: Chebyshev-Lobatto nodes in v = cos 4 theta, theta in [0, 45 deg], the fundamental sector of the
  square rotor layout's symmetries used by :func:`paper_repro.pipeline.costs.legs.canonical_leg` (v = cos 2 theta
  on [0, 90 deg] when Ix != Iy leaves only the reflections);
* the tensor Chebyshev polynomial through those points;
* held out: exact solves at every midpoint (in log d and in v) between design nodes. Their worst relative error
  in E is stored with the model and must be shown on every use (:meth:`LegSurrogate.describe`).

The design solves run on the caller's :class:`~paper_repro.pipeline.costs.engine.LegCostEngine` and go through
its leg cache like any exact solve; the fitted model is one JSON file in the same cache, ``surrogate/<key>.json``
(:meth:`~paper_repro.pipeline.costs.cache.LegCache.fit_path`), keyed like a leg (parameters, settings, package
version) plus the height, length range and design. The model assumes the leg problem does not depend on the
absolute height (eq. 1-4 have no altitude term; the altitude band of ``gekko_models.leg`` is relative): it is
fitted at the lowest level-leg height. Non-level legs, and free-time legs, are solved exactly.
Exact solves remain the default, except ``paper-repro plan`` with the optimal profile (its default: the surrogate
from the first plot) or on fields above ``field.plan.AUTO_SURROGATE_MIN_PLOTS`` plots (``--leg-costs auto``);
elsewhere this module is used only when asked (``--surrogate``, ``--costs surrogate``, ``plan --leg-costs
surrogate``).

The form above, hover power times the duration plus a small manoeuvre part, and its heading sector hold for the
energy models whose power depends on the rotor speeds alone (the paper's and [8]'s) in still air at V_k. The
realistic model's energy is not close to hover power, a wind makes a leg depend on its course over the full
circle, and the optimal profile's legs have durations of their own: those are fitted by
:class:`MeanPowerSurrogate` (the mean power and the duration over the leg's base duration, over the field's own
range of legs, its held-out error measured and shown the same way). Only free-time legs without the optimal
profile's limits are refused (:func:`check_settings`).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

import numpy as np
import pandas as pd
from numpy.polynomial import chebyshev as C

from gekko_models import FlightLimits, LegSettings, QuadrotorParams, Vehicle, Wind, hover_power, trapezoid_duration

from paper_repro import __version__
from paper_repro.errors import InputError
from paper_repro.fileio import atomic_write_text
from paper_repro.pipeline.costs.cache import cache_key, model_revision, problem_settings
from paper_repro.pipeline.costs.engine import LegCostEngine
from paper_repro.pipeline.costs.legs import LegProblem, canonical_leg
from paper_repro.pipeline.costs.matrix import COLUMNS, CostMatrix
from paper_repro.pipeline.map import MissionMap
from paper_repro.timing import stage

TARGET_ERROR = 0.005   # worst held-out relative error in E the surrogate is meant to stay under (0.5 %)


@dataclass(frozen=True)
class SurrogateDesign:
    """Numbers of Chebyshev-Lobatto nodes in log-length and in heading (the fit interpolates through them); in a
    wind (the optimal profile's fit, :class:`MeanPowerSurrogate`) ``circle_headings`` equally spaced courses over
    the full circle instead."""
    lengths: int = 6
    headings: int = 2
    circle_headings: int = 8

    def __post_init__(self) -> None:
        if self.lengths < 2 or self.headings < 2:
            raise InputError(f"surrogate design needs >= 2 lengths and >= 2 headings, got {self}")
        if self.circle_headings < 4 or self.circle_headings % 2:
            raise InputError(f"surrogate design needs an even number >= 4 of circle headings, got {self}")


@dataclass(frozen=True)
class LegSurrogate:
    """A fitted model of the level-leg energy at one (parameters, settings, height)."""
    key: str
    length_range: tuple[float, float]        # m, the bracket the fit covers
    height: float                            # m, where the design legs were solved
    symmetric_xy: bool                       # Ix == Iy: heading folded into [0, 45 deg], else [0, 90 deg]
    speed: float
    pt: float
    hover_power_W: float
    coefficients: tuple[tuple[float, ...], ...]   # Chebyshev coefficients of d R in (log-length, heading)
    fit_points: tuple[tuple[float, float, float], ...]          # (length m, heading deg, exact E J)
    held_out: tuple[tuple[float, float, float, float], ...]     # (length m, heading deg, exact E J, predicted J)

    @property
    def max_error(self) -> float:
        """Worst relative error in E over the held-out exact solves."""
        return max(abs(pred - e) / e for _, _, e, pred in self.held_out)

    @property
    def max_residual_error(self) -> float:
        """Worst held-out error relative to the manoeuvre part R = E - P_hover T (a far stricter measure)."""
        return max(abs(pred - e) / abs(e - self.hover_power_W * trapezoid_duration(d, self.speed, self.pt))
                   for d, _, e, pred in self.held_out)

    def energy(self, length_m, heading_rad) -> np.ndarray:
        """Predicted leg energy E = P_hover T + R (J) for lengths (m) and headings (rad) in the fitted sector."""
        d = np.asarray(length_m, float)
        lo, hi = self.length_range
        if np.any(d < lo * (1 - 1e-12)) or np.any(d > hi * (1 + 1e-12)):
            raise InputError(f"surrogate covers legs of {lo:g}-{hi:g} m, asked for "
                             f"{float(np.min(d)):g}-{float(np.max(d)):g} m")
        u, v = _coords(self.length_range, self.symmetric_xy, d, heading_rad)
        return (self.hover_power_W * trapezoid_duration(d, self.speed, self.pt)
                + C.chebval2d(u, v, np.array(self.coefficients)) / d)

    def duration(self, length_m, heading_rad) -> np.ndarray:
        """The legs' duration (s): the trapezoid's at V_k (eq. 16-19), fixed."""
        return trapezoid_duration(np.asarray(length_m, float), self.speed, self.pt)

    def leg_heading(self, leg: LegProblem) -> float:
        """The heading (rad) of a canonical leg in this model's sector (:func:`heading`)."""
        return (math.atan2(min(leg.a, leg.b), max(leg.a, leg.b)) if self.symmetric_xy
                else math.atan2(leg.b, leg.a))

    def describe(self) -> str:
        """The one line every use prints: what the model is and its worst held-out error."""
        lo, hi = self.length_range
        line = (f"surrogate leg costs fitted to {len(self.fit_points)} exact solves ({lo:g}-{hi:g} m, "
                f"{self.speed:g} m/s, pt {self.pt:g}): worst held-out error {100 * self.max_error:.2g} % of the leg "
                f"energy over {len(self.held_out)} held-out solves ({100 * self.max_residual_error:.2g} % of the "
                f"manoeuvre part E - P_hover T)")
        if self.max_error > TARGET_ERROR:
            line += f"; ABOVE the {100 * TARGET_ERROR:g} % target, prefer exact costs"
        return line


def heading(p: QuadrotorParams, leg: LegProblem) -> float:
    """Heading (rad) of a canonical leg in the fundamental sector of the vehicle's planar symmetries."""
    return math.atan2(min(leg.a, leg.b), max(leg.a, leg.b)) if p.Ix == p.Iy else math.atan2(leg.b, leg.a)


def length_bracket(lengths) -> tuple[float, float]:
    """Powers of two around the given leg lengths (a factor of two at least)."""
    lo = 2.0 ** math.floor(math.log2(min(lengths)))
    hi = 2.0 ** math.ceil(math.log2(max(lengths)))
    return lo, max(hi, 2 * lo)


def _coords(bracket: tuple[float, float], symmetric_xy: bool, d, heading_rad) -> tuple[np.ndarray, np.ndarray]:
    """Fit coordinates in [-1, 1]: u, affine in log-length over the bracket; v = cos 4 theta (cos 2 theta)."""
    lo, hi = bracket
    u = 2.0 * (np.log(d) - math.log(lo)) / (math.log(hi) - math.log(lo)) - 1.0
    return u, np.cos((4.0 if symmetric_xy else 2.0) * np.asarray(heading_rad, float))


def _lobatto(n: int) -> np.ndarray:
    return np.cos(np.pi * np.arange(n) / (n - 1))[::-1]          # -1 ... 1


def _design(lo: float, hi: float, symmetric_xy: bool, design: SurrogateDesign):
    """(fit points, held-out points) as (length m, heading rad): Lobatto nodes and the midpoints between them."""
    def length(u):
        return float(math.exp(math.log(lo) + (u + 1.0) / 2.0 * (math.log(hi) - math.log(lo))))

    def angle(v):
        return float(math.acos(v) / (4.0 if symmetric_xy else 2.0))

    u, v = _lobatto(design.lengths), _lobatto(design.headings)
    um, vm = (u[1:] + u[:-1]) / 2.0, (v[1:] + v[:-1]) / 2.0
    fit = [(length(a), angle(b)) for a in u for b in v]
    held = [(length(a), angle(b)) for a in um for b in vm]
    return fit, held


def _model_key(vehicle: Vehicle, settings: LegSettings, height: float, bracket, design: SurrogateDesign,
               form: str | None = None) -> str:
    """The cache key of a fit; ``form`` (the mean-power form's design revision) only where given, so that the
    paper form's keys stay what they were."""
    fields = {"kind": "leg-surrogate", "params": vehicle.params.as_dict(),
              "settings": problem_settings(vehicle, settings),
              "height": height, "length_range": list(bracket), "design": dataclasses.asdict(design),
              "version": __version__, "model": model_revision()}
    if form is not None:
        fields["form"] = form
    blob = json.dumps(fields, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()


def _load(path: Path, key: str) -> LegSurrogate | None:
    try:
        raw = json.loads(path.read_text(encoding="utf-8"))
        if raw.get("key") != key:
            raise ValueError("key mismatch")
        return LegSurrogate(key=key, length_range=tuple(raw["length_range"]), height=float(raw["height"]),
                            symmetric_xy=bool(raw["symmetric_xy"]), speed=float(raw["speed"]), pt=float(raw["pt"]),
                            hover_power_W=float(raw["hover_power_W"]),
                            coefficients=tuple(tuple(map(float, r)) for r in raw["coefficients"]),
                            fit_points=tuple(tuple(map(float, r)) for r in raw["fit_points"]),
                            held_out=tuple(tuple(map(float, r)) for r in raw["held_out"]))
    except FileNotFoundError:
        return None
    except (ValueError, KeyError, TypeError, AttributeError, OSError):
        path.unlink(missing_ok=True)   # corrupt: refit (the design solves are in the leg cache)
        return None


def _save(path: Path, model: LegSurrogate) -> None:
    d = dataclasses.asdict(model)
    d.update(max_held_out_error=model.max_error, max_held_out_residual_error=model.max_residual_error)
    atomic_write_text(path, json.dumps(d, indent=1))


def mean_power_form(vehicle: Vehicle, settings: LegSettings) -> bool:
    """Whether legs of ``vehicle`` on ``settings`` are fitted by :class:`MeanPowerSurrogate` (the optimal profile,
    the realistic model, a wind) rather than by :class:`LegSurrogate` (the paper's models in still air at V_k)."""
    return settings.limits is not None or vehicle.flight_state or vehicle.wind != Wind()


def check_settings(vehicle: Vehicle, settings: LegSettings) -> None:
    """An InputError when the surrogate does not apply to ``vehicle`` and ``settings``: free-time legs without the
    optimal profile's limits (their duration is not known without a solve)."""
    if settings.free_time and settings.limits is None:
        raise InputError("surrogate leg costs need fixed-duration legs or the optimal profile (free_time with "
                         "limits): the duration of a free-time leg is not known without a solve")


def _fit(vehicle: Vehicle, settings: LegSettings, bracket: tuple[float, float], height: float,
         design: SurrogateDesign, engine: LegCostEngine,
         memo: dict[str, LegSurrogate] | None = None,
         extremes: tuple[float, float] | None = None) -> tuple[LegSurrogate, int, int]:
    """The model, the exact solves run and the cache hits (both 0 when the model itself was cached, or fitted
    before in this run: ``memo``, model key -> model)."""
    check_settings(vehicle, settings)
    if mean_power_form(vehicle, settings):
        return _fit_mean_power(vehicle, settings, height, design, engine, memo, extremes or bracket)
    key = _model_key(vehicle, settings, height, bracket, design)
    if memo is not None and key in memo:
        return memo[key], 0, 0
    path = engine.cache.fit_path("surrogate", key)
    if path is not None:
        cached = _load(path, key)
        if cached is not None:
            if memo is not None:
                memo[key] = cached
            return cached, 0, 0
    p = vehicle.params
    symmetric_xy = p.Ix == p.Iy
    fit_pts, held_pts = _design(*bracket, symmetric_xy, design)
    problems, keys = {}, []
    for d, th in fit_pts + held_pts:
        prob = canonical_leg(vehicle, (0.0, 0.0, height), (d * math.cos(th), d * math.sin(th), height))
        k = cache_key(vehicle, prob, settings)
        problems[k] = (prob, f"surrogate design leg {d:.4g} m at {math.degrees(th):.4g} deg")
        keys.append(k)
    results, hits = engine.solve(vehicle, settings, problems)
    energy = np.array([results[k]["energy_J"] for k in keys])
    pts = np.array(fit_pts + held_pts)
    d, th = pts[:, 0], pts[:, 1]
    u, v = _coords(bracket, symmetric_xy, d, th)
    hp = hover_power(p, vehicle.energy_model)
    hover = hp * trapezoid_duration(d, settings.speed, settings.pt)
    n = len(fit_pts)
    vander = C.chebvander2d(u[:n], v[:n], [design.lengths - 1, design.headings - 1])
    coef = np.linalg.lstsq(vander, d[:n] * (energy[:n] - hover[:n]), rcond=None)[0]   # d R at the fit points
    coef = coef.reshape(design.lengths, design.headings)
    predicted = hover[n:] + C.chebval2d(u[n:], v[n:], coef) / d[n:]
    model = LegSurrogate(
        key=key, length_range=bracket, height=height, symmetric_xy=symmetric_xy, speed=settings.speed,
        pt=settings.pt, hover_power_W=hp, coefficients=tuple(tuple(map(float, r)) for r in coef),
        fit_points=tuple((float(a), math.degrees(b), float(e)) for a, b, e in zip(d[:n], th[:n], energy[:n])),
        held_out=tuple((float(a), math.degrees(b), float(e), float(q))
                       for a, b, e, q in zip(d[n:], th[n:], energy[n:], predicted)))
    if path is not None:
        _save(path, model)
    if memo is not None:
        memo[key] = model
    return model, len(problems) - hits, hits


# --- the realistic model, a wind, the optimal profile: the mean power over the base duration -------------------

MEAN_POWER_FORM = "mean-power-2"   # the design's revision (2: the range's ends held out), in the fit's cache key
RANGE_PAD = 1e-6   # relative: the optimal fit's range is the field's own shortest to longest level leg, padded


@dataclass(frozen=True)
class MeanPowerPiece:
    """One length interval of :class:`MeanPowerSurrogate` and its coefficients (of E / T_0 and of T / T_0)."""
    length_range: tuple[float, float]
    length_nodes: int
    energy_coefficients: tuple[float, ...]
    duration_coefficients: tuple[float, ...]


@dataclass(frozen=True)
class MeanPowerSurrogate:
    """A fitted model of the level legs of one (parameters, energy model, wind, settings, height): the leg's mean
    power over its base duration T_0(d) (``LegSettings.base_duration_s``: with the optimal profile's
    ``settings.limits`` the shortest leg they fly, else the trapezoid's at V_k), E / T_0, and its duration ratio
    T / T_0 (>= 1 at the optimal durations, 1 at a fixed one), each a tensor
    interpolant in log-length (Chebyshev-Lobatto) and heading: in still air the sector of the vehicle's planar
    symmetries (cos 4 theta or cos 2 theta, as :class:`LegSurrogate`), in a wind the full circle (a trigonometric
    interpolant through ``circle_headings`` equally spaced courses).

    Over the field's own range of level legs, in pieces split where T_0 turns from acceleration-limited to
    speed-limited (a kink in every leg's energy: one polynomial across it was 2.2 % off at 102 m on the rice
    trial). It serves the realistic energy model, a wind and the optimal profile, where :class:`LegSurrogate`'s
    form (hover power times the duration plus a small manoeuvre part) does not hold. Held out: the midpoints
    between each piece's lengths, and the range's two ends (the field's shortest and longest level legs), at
    midpoints between its headings (every other one on the circle); :attr:`max_error` is the worst of them in E,
    every use shows it (:meth:`describe`)."""
    key: str
    length_range: tuple[float, float]
    height: float
    symmetric_xy: bool
    circle: bool                             # in a wind: headings over the full circle
    limits: tuple[float, float, float, float] | None   # the optimal profile's (FlightLimits), None: fixed at V_k
    speed: float
    pt: float
    heading_nodes: int
    pieces: tuple[MeanPowerPiece, ...]
    fit_points: tuple[tuple[float, float, float, float], ...]   # (length m, heading deg, exact E J, exact T s)
    held_out: tuple[tuple[float, float, float, float, float, float], ...]   # (+ predicted E J, predicted T s)
    unsolved_held_out: tuple[str, ...] = ()  # held-out legs neither solver could solve: left out, named

    def shortest_s(self, d: np.ndarray) -> np.ndarray:
        """T_0 (s) of level legs of lengths ``d`` (m)."""
        if self.limits is None:
            return trapezoid_duration(d, self.speed, self.pt)
        limits = FlightLimits(*self.limits)
        return np.array([limits.shortest_duration_s(float(x), 0.0, self.pt) for x in np.ravel(d)]).reshape(d.shape)

    def _evaluate(self, length_m, heading_rad, which: str) -> tuple[np.ndarray, np.ndarray]:
        d = np.atleast_1d(np.asarray(length_m, float))
        th = np.broadcast_to(np.asarray(heading_rad, float), d.shape)
        lo, hi = self.length_range
        if np.any(d < lo) or np.any(d > hi):
            raise InputError(f"surrogate covers legs of {lo:g}-{hi:g} m, asked for "
                             f"{float(np.min(d)):g}-{float(np.max(d)):g} m")
        out = np.empty_like(d)
        for k, piece in enumerate(self.pieces):
            a, b = piece.length_range
            mask = (d >= a) & (d <= b) if k == 0 else (d > a) & (d <= b)
            if mask.any():
                out[mask] = piece_basis(piece, self, d[mask], th[mask]) @ np.array(getattr(piece, which))
        return d, out

    def energy(self, length_m, heading_rad) -> np.ndarray:
        """Predicted optimal leg energy (J) for lengths (m) and headings (rad, :meth:`leg_heading`)."""
        d, y = self._evaluate(length_m, heading_rad, "energy_coefficients")
        return self.shortest_s(d) * y

    def duration(self, length_m, heading_rad) -> np.ndarray:
        """Predicted optimal leg duration (s), never below the shortest flyable one."""
        d, y = self._evaluate(length_m, heading_rad, "duration_coefficients")
        return self.shortest_s(d) * np.maximum(y, 1.0)

    def leg_heading(self, leg: LegProblem) -> float:
        """The heading (rad) of a canonical leg: in the symmetric sector in still air, its course in a wind."""
        if self.circle or not self.symmetric_xy:
            return math.atan2(leg.b, leg.a)
        return math.atan2(min(leg.a, leg.b), max(leg.a, leg.b))

    @property
    def max_error(self) -> float:
        """Worst relative error in E over the held-out exact solves."""
        return max(abs(pe - e) / e for _, _, e, _, pe, _ in self.held_out)

    @property
    def max_duration_error(self) -> float:
        """Worst relative error in the duration over the held-out exact solves."""
        return max(abs(pt - t) / t for _, _, _, t, _, pt in self.held_out)

    def describe(self) -> str:
        """The one line every use prints: what the model is and its worst held-out errors."""
        lo, hi = self.length_range
        where = f"{self.heading_nodes} courses round the circle (wind)" if self.circle else (
            f"{self.heading_nodes} headings")
        profile = "optimal profile" if self.limits else f"{self.speed:g} m/s"
        line = (f"surrogate leg costs ({profile}) fitted to {len(self.fit_points)} exact solves ({lo:.4g}-"
                f"{hi:.4g} m in {len(self.pieces)} piece{'s' if len(self.pieces) > 1 else ''}, {where}): worst "
                f"held-out error {100 * self.max_error:.2g} % of the leg energy and "
                f"{100 * self.max_duration_error:.2g} % of its duration over {len(self.held_out)} held-out solves")
        if self.unsolved_held_out:
            line += (f" ({len(self.unsolved_held_out)} more held out that no solver could solve, not counted: "
                     f"{'; '.join(self.unsolved_held_out)})")
        if self.max_error > TARGET_ERROR:
            line += f"; ABOVE the {100 * TARGET_ERROR:g} % target, prefer exact costs"
        return line


def _trig(theta: np.ndarray, m: int) -> np.ndarray:
    """(len(theta), m): 1, cos k theta, sin k theta (k < m / 2), cos (m / 2) theta: the interpolation basis of m
    equally spaced angles."""
    cols = [np.ones_like(theta)]
    for k in range(1, m // 2):
        cols += [np.cos(k * theta), np.sin(k * theta)]
    cols.append(np.cos(m // 2 * theta))
    return np.column_stack(cols)


def piece_basis(piece: MeanPowerPiece, model: MeanPowerSurrogate, d: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """The tensor basis (rows: points) of a piece: Chebyshev polynomials in log-length over its range and, in
    heading, Chebyshev polynomials in cos 4 theta / cos 2 theta (sector) or :func:`_trig` (circle)."""
    lo, hi = piece.length_range
    u = 2.0 * (np.log(d) - math.log(lo)) / (math.log(hi) - math.log(lo)) - 1.0
    lengths = C.chebvander(u, piece.length_nodes - 1)
    headings = (_trig(theta, model.heading_nodes) if model.circle else
                C.chebvander(np.cos((4.0 if model.symmetric_xy else 2.0) * theta), model.heading_nodes - 1))
    return (lengths[:, :, None] * headings[:, None, :]).reshape(len(d), -1)


def _pieces(lo: float, hi: float, limits: FlightLimits | None, pt: float,
            nodes: int) -> list[tuple[float, float, int]]:
    """The length pieces of the range [lo, hi]: with ``limits``, split where the shortest level leg turns
    speed-limited, d = V_max^2 (1 - pt) / (A_max pt); each with nodes in proportion to its span in log-length (at
    least 3)."""
    split = math.inf if limits is None else limits.speed_max_mps**2 * (1.0 - pt) / (limits.accel_max_mps2 * pt)
    bounds = [lo, split, hi] if lo * (1 + 1e-3) < split < hi * (1 - 1e-3) else [lo, hi]
    span = math.log(hi / lo)
    return [(a, b, max(3, round(nodes * math.log(b / a) / span))) for a, b in zip(bounds[:-1], bounds[1:])]


def _mean_power_design(pieces: list[tuple[float, float, int]], circle: bool, symmetric_xy: bool,
                    design: SurrogateDesign) -> tuple[list[list], list]:
    """Per piece its fit points, and all held-out points, as (length m, heading rad)."""
    if circle:
        m = design.circle_headings
        th = 2.0 * math.pi * np.arange(m) / m
        mid = (th + math.pi / m)[::2]
    else:
        k = 4.0 if symmetric_xy else 2.0
        v = _lobatto(design.headings)
        th, mid = np.arccos(v) / k, np.arccos((v[1:] + v[:-1]) / 2.0) / k
    fits, held = [], []
    for lo, hi, n in pieces:
        u = _lobatto(n)
        length = lambda x: float(math.exp(math.log(lo) + (x + 1.0) / 2.0 * math.log(hi / lo)))  # noqa: E731
        fits.append([(length(a), float(b)) for a in u for b in th])
        held += [(length(a), float(b)) for a in (u[1:] + u[:-1]) / 2.0 for b in mid]
    # the field's shortest and longest legs between the fitted headings: the ends of the range, held out too
    held += [(float(x), float(b)) for x in (pieces[0][0], pieces[-1][1]) for b in mid]
    return fits, held


def _fit_mean_power(vehicle: Vehicle, settings: LegSettings, height: float, design: SurrogateDesign,
                 engine: LegCostEngine, memo: dict | None,
                 extremes: tuple[float, float]) -> tuple[MeanPowerSurrogate, int, int]:
    """:func:`_fit` of :class:`MeanPowerSurrogate` over the level legs of lengths ``extremes`` (shortest,
    longest)."""
    lo, hi = extremes[0] * (1 - RANGE_PAD), extremes[1] * (1 + RANGE_PAD)
    key = _model_key(vehicle, settings, height, (lo, hi), design, MEAN_POWER_FORM)
    if memo is not None and key in memo:
        return memo[key], 0, 0
    path = engine.cache.fit_path("surrogate", key)
    cached = None if path is None else _load_mean_power(path, key)
    if cached is not None:
        if memo is not None:
            memo[key] = cached
        return cached, 0, 0
    p, limits = vehicle.params, settings.limits
    symmetric_xy, circle = p.Ix == p.Iy, vehicle.wind != Wind()
    spans = _pieces(lo, hi, limits, settings.pt, design.lengths)
    fits, held_pts = _mean_power_design(spans, circle, symmetric_xy, design)
    problems, keys = {}, {}
    for d, th in [pt for fit in fits for pt in fit] + held_pts:
        prob = canonical_leg(vehicle, (0.0, 0.0, height), (d * math.cos(th), d * math.sin(th), height))
        k = cache_key(vehicle, prob, settings)
        problems[k] = (prob, f"surrogate design leg {d:.4g} m at {math.degrees(th):.4g} deg")
        keys[(d, th)] = k
    # a fit point the solvers cannot solve stops the fit; a held-out one is left out of the check, and said
    failures: dict = {}
    results, hits = engine.solve(vehicle, settings, problems, failures=failures)
    fit_keys = {keys[pt] for fit in fits for pt in fit}
    failed_fit = [e for k, e in failures.items() if k in fit_keys]
    if failed_fit:
        raise failed_fit[0]
    unsolved = tuple(sorted(problems[k][1] for k in failures))
    held_pts = [pt for pt in held_pts if keys[pt] not in failures]
    if not held_pts:
        raise next(iter(failures.values()))
    exact = {pt: (results[keys[pt]]["energy_J"], results[keys[pt]]["duration_s"])
             for pt in [pt for fit in fits for pt in fit] + held_pts}
    model = MeanPowerSurrogate(
        key=key, length_range=(lo, hi), height=height, symmetric_xy=symmetric_xy, circle=circle,
        limits=None if limits is None else (limits.speed_max_mps, limits.accel_max_mps2, limits.climb_max_mps,
                                            limits.descent_max_mps),
        speed=settings.speed, pt=settings.pt, heading_nodes=design.circle_headings if circle else design.headings,
        pieces=(), fit_points=(), held_out=())
    pieces = []
    for (a, b, n), fit in zip(spans, fits):
        d, th = np.array([x for x, _ in fit]), np.array([y for _, y in fit])
        shortest = model.shortest_s(d)
        e, t = (np.array([exact[pt][i] for pt in fit]) for i in (0, 1))
        piece = MeanPowerPiece((a, b), n, (), ())
        basis = piece_basis(piece, model, d, th)
        pieces.append(dataclasses.replace(piece, energy_coefficients=tuple(map(float, np.linalg.solve(basis, e / shortest))),
                                          duration_coefficients=tuple(map(float, np.linalg.solve(basis, t / shortest)))))
    model = dataclasses.replace(model, pieces=tuple(pieces))
    hd, hth = np.array([x for x, _ in held_pts]), np.array([y for _, y in held_pts])
    pe, pt_ = model.energy(hd, hth), model.duration(hd, hth)
    model = dataclasses.replace(
        model, fit_points=tuple((x, math.degrees(y), *map(float, exact[(x, y)])) for fit in fits for x, y in fit),
        held_out=tuple((x, math.degrees(y), *map(float, exact[(x, y)]), float(q), float(r))
                       for (x, y), q, r in zip(held_pts, pe, pt_)), unsolved_held_out=unsolved)
    if path is not None:
        raw = dataclasses.asdict(model)
        raw.update(max_held_out_error=model.max_error, max_held_out_duration_error=model.max_duration_error)
        atomic_write_text(path, json.dumps(raw, indent=1))
    if memo is not None:
        memo[key] = model
    return model, len(problems) - hits, hits


def _load_mean_power(path: Path, key: str) -> MeanPowerSurrogate | None:
    try:
        raw = json.loads(path.read_text(encoding="utf-8"))
        if raw.get("key") != key:
            raise ValueError("key mismatch")
        vals = {f.name: raw[f.name] for f in dataclasses.fields(MeanPowerSurrogate)}
        vals["length_range"] = tuple(map(float, vals["length_range"]))
        vals["limits"] = None if vals["limits"] is None else tuple(map(float, vals["limits"]))
        vals["pieces"] = tuple(MeanPowerPiece(tuple(map(float, q["length_range"])), int(q["length_nodes"]),
                                            tuple(map(float, q["energy_coefficients"])),
                                            tuple(map(float, q["duration_coefficients"]))) for q in vals["pieces"])
        for k in ("fit_points", "held_out"):
            vals[k] = tuple(tuple(map(float, r)) for r in vals[k])
        vals["unsolved_held_out"] = tuple(map(str, vals["unsolved_held_out"]))
        return MeanPowerSurrogate(**vals)
    except FileNotFoundError:
        return None
    except (ValueError, KeyError, TypeError, AttributeError, OSError):
        path.unlink(missing_ok=True)   # corrupt: refit (the design solves are in the leg cache)
        return None


def fit_surrogate(vehicle: Vehicle, settings: LegSettings, length_range: tuple[float, float], height: float, *,
                  design: SurrogateDesign = SurrogateDesign(),
                  engine: LegCostEngine = LegCostEngine()) -> LegSurrogate:
    """The level-leg surrogate for legs of ``length_range`` m at ``height`` m: loaded from the engine's cache when
    fitted before, else fitted to exact solves run by ``engine``."""
    return _fit(vehicle, settings, tuple(map(float, length_range)), float(height), design, engine)[0]


def surrogate_costs(mission: MissionMap, vehicle: Vehicle, settings: LegSettings, *,
                    return_to_start: bool = False, legs=None, design: SurrogateDesign = SurrogateDesign(),
                    engine: LegCostEngine = LegCostEngine(), length_range: tuple[float, float] | None = None,
                    exact_below_m: float = 0.0, memo: dict[str, LegSurrogate] | None = None,
                    extremes: tuple[float, float] | None = None) -> tuple[CostMatrix, LegSurrogate | None]:
    """The eq. 14 matrix of ``mission`` with level legs from the surrogate (fitted to ``length_range``, default
    the bracket of the legs' lengths, or loaded) and any other leg solved exactly, both by ``engine``; also the
    model (None: no leg came from it). Level legs shorter than ``exact_below_m`` are solved exactly too.
    ``extremes``: the shortest and longest level legs the model must serve (default: these legs'), held out by
    the optimal profile's fit."""
    tic = time.perf_counter()
    check_settings(vehicle, settings)
    legs = list(legs) if legs is not None else mission.candidate_legs(return_to_start)
    if not legs:
        raise InputError(f"{mission.source or mission.name}: the map allows no leg")
    probs = [canonical_leg(vehicle, mission.point(a).position, mission.point(b).position) for a, b in legs]
    level = [i for i, q in enumerate(probs) if q.z0 == q.z1 and math.hypot(q.a, q.b) >= exact_below_m]
    fitted = set(level)
    other = [i for i in range(len(legs)) if i not in fitted]
    rows: list[dict | None] = [None] * len(legs)
    model, solved, hits = None, 0, 0
    if level:
        lengths = np.array([math.hypot(probs[i].a, probs[i].b) for i in level])
        bracket = length_bracket(lengths) if length_range is None else tuple(map(float, length_range))
        extremes = (float(lengths.min()), float(lengths.max())) if extremes is None else extremes
        model, solved, hits = _fit(vehicle, settings, bracket, min(probs[i].z0 for i in level), design, engine, memo,
                                   extremes)
        headings = [model.leg_heading(probs[i]) for i in level]
        energy, duration = model.energy(lengths, headings), model.duration(lengths, headings)
        for i, e, d, t in zip(level, energy, lengths, duration):
            a, b = legs[i]
            rows[i] = {"waypoint_i": a, "cost_J": float(e), "waypoint_f": b, "length_m": mission.leg_length(a, b),
                       "duration_s": float(t), "status": "surrogate", "solve_s": 0.0, "source": "surrogate"}
    solver = "surrogate"
    if other:
        exact = engine.costs(mission, vehicle, settings, legs=[legs[i] for i in other])
        for i, row in zip(other, exact.table.to_dict("records")):
            rows[i] = row
        solved, hits = solved + exact.unique_solves, hits + exact.cache_hits
        solver += f",{exact.solver}"
    distinct = len({cache_key(vehicle, q, settings) for q in probs})
    return CostMatrix(table=pd.DataFrame(rows, columns=COLUMNS), distinct_legs=distinct, unique_solves=solved,
                      cache_hits=hits, wall_s=time.perf_counter() - tic, solver=solver, settings=settings), model


def level_length_range(mission: MissionMap) -> tuple[float, float]:
    """The bracket (:func:`length_bracket`) of every level leg between two of the map's points (start included),
    whichever of them are candidates: one surrogate then serves every subset of the map's legs."""
    return length_bracket(level_lengths(mission))


def level_lengths(mission: MissionMap) -> tuple[float, float]:
    """The shortest and longest level leg between two of the map's points (start included)."""
    pts = np.array([mission.start.position] + [mission.point(i).position for i in mission.plot_ids], float)
    lo, hi = math.inf, 0.0
    for z in np.unique(pts[:, 2]):
        xy = pts[pts[:, 2] == z, :2]
        if len(xy) < 2:
            continue
        for k in range(0, len(xy), 512):            # blocks of rows: memory linear in the number of points
            d = np.hypot(*(xy[k:k + 512, None, :] - xy[None, :, :]).transpose(2, 0, 1))
            d = d[d > 0]
            if d.size:
                lo, hi = min(lo, float(d.min())), max(hi, float(d.max()))
    if hi == 0.0:
        raise InputError(f"{mission.source or mission.name}: no level leg to fit a surrogate to")
    return lo, hi


@dataclass(frozen=True)
class SurrogateEngine(LegCostEngine):
    """A :class:`LegCostEngine` whose :meth:`costs` takes level legs at least ``exact_below_m`` long from the
    surrogate, fitted once per (parameters, settings, height) over the whole map's level-leg bracket
    (:func:`level_length_range`, so that every call on one map shares one fit), and solves every other leg exactly
    on the same cache, pool and ``merge_m``. ``models``: the fits used, for :meth:`LegSurrogate.describe`.

    It changes answers (by the fit's held-out error, which every use must show): it is chosen, never a default
    of an engine."""
    design: SurrogateDesign = SurrogateDesign()
    exact_below_m: float = 0.0
    models: dict = field(default_factory=dict, compare=False, hash=False)

    def exact(self) -> LegCostEngine:
        """The plain engine of the same cache, pool and merging."""
        return LegCostEngine(cache_dir=self.cache_dir, workers=self.workers, executor=self.executor,
                             progress=self.progress, merge_m=self.merge_m)

    def costs(self, mission: MissionMap, vehicle: Vehicle, settings: LegSettings, *,
              return_to_start: bool = False, legs: Iterable[tuple[str, str]] | None = None) -> CostMatrix:
        with stage("leg costs"):
            extremes = level_lengths(mission)
            matrix, _ = surrogate_costs(mission, vehicle, settings, return_to_start=return_to_start, legs=legs,
                                        design=self.design, engine=self.exact(),
                                        length_range=length_bracket(extremes), exact_below_m=self.exact_below_m,
                                        memo=self.models, extremes=extremes)
        return matrix

    def used_models(self) -> list[LegSurrogate]:
        return list(self.models.values())
