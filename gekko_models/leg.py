"""Solving the minimum-energy optimal-control problem of one leg between two waypoints (the paper's eq. 10-13).

The GEKKO model itself and its settings (:class:`LegSettings`) are in :mod:`gekko_models.leg_model`, equation by
equation; its docstring lists the two departures from the printed problem. Here: :func:`solve_leg` with the
feasibility check of eq. 12 before any solve, one retry from a cold start when IPOPT fails, the checks that IPOPT
really ran and succeeded, and the :class:`LegSolution` read out of the solved model.

Leg duration: by default fixed to the trapezoid duration ``d / (V_k (1 - pt))`` (eq. 16-19), so that Modules 1
and 4 fly the same time; with ``free_time`` the final time is a decision variable within ``tf_bounds`` (as
multiples of that duration).
"""
from __future__ import annotations

import os
import time
from dataclasses import replace
from typing import Sequence

import numpy as np

from .leg_checks import LegSolution, check_feasible, off_end_or_bounds, unphysical_energy
from .leg_model import LegSettings, build_leg_model, remove_model
from .validation import InputError, LegSolveError
from .vehicle import Vehicle


_SOLVER_NAMES = {1: "APOPT", 2: "BPOPT", 3: "IPOPT"}

# Size of the leg problem, measured with GEKKO 1.3 / IPOPT on this model: 34.4 variables per time point and
# collocation point (5128 at 31 nodes x 5, 10288 at 61 x 5), and a peak solver memory of 40 MB plus 3.1 kB per
# variable (198 MB at 321 nodes, 363 MB at 641, collocation 5; 220 MB at 641, 433 MB at 1281, collocation 3).
VARIABLES_PER_NODE_POINT = 34.4
SOLVER_BASE_BYTES = 40e6
SOLVER_BYTES_PER_VARIABLE = 3.1e3


def problem_size(settings: LegSettings) -> tuple[int, float]:
    """(variables, peak solver memory in bytes) of one leg problem on ``settings``' grid: the estimate above."""
    variables = int(VARIABLES_PER_NODE_POINT * settings.nodes * settings.collocation)
    return variables, SOLVER_BASE_BYTES + SOLVER_BYTES_PER_VARIABLE * variables


def solver_bytes_per_node(collocation: int) -> float:
    """Peak solver memory per time point of the leg grid with ``collocation`` points per interval."""
    return SOLVER_BYTES_PER_VARIABLE * VARIABLES_PER_NODE_POINT * collocation


def max_nodes(memory_bytes: float, collocation: int) -> int:
    """The most time points whose leg problem (:func:`problem_size`) fits in ``memory_bytes``."""
    return int((memory_bytes - SOLVER_BASE_BYTES) / solver_bytes_per_node(collocation))


def solve_leg(vehicle: Vehicle, start: Sequence[float], end: Sequence[float],
              settings: LegSettings = LegSettings(), *, name: str = "leg") -> LegSolution:
    """Solve the minimum-energy problem of one leg of ``vehicle`` from rest at ``start`` to rest at ``end``
    (eq. 10-13), by GEKKO or, with ``settings.solver`` 'casadi', by the compiled transcription of
    :mod:`gekko_models.casadi_leg` (one per process and (vehicle, settings)).

    On failure the solve is retried once from a cold start with four times the iterations (CasADi: from the same
    start, then by GEKKO as above); if that fails too, :class:`LegSolveError` names the leg and the solver status.
    Infeasible geometry (a climb the thrust bound of
    eq. 12 cannot deliver in the fixed time; with the realistic model, holding position or the leg's mean speed beyond
    the vehicle's tilt or motor limit, ``realistic.check_leg_flight``) raises :class:`InputError` naming the leg
    before any solve.
    """
    if settings.solver == "casadi":
        from .casadi_leg import compiled_solver
        try:
            return compiled_solver(vehicle, settings).solve(start, end, name=name)
        except LegSolveError as compiled:
            # the reference, from its own start guess, before a leg is called unsolvable (fixed-time legs of about
            # 100 m at 2 m/s in a 5 m/s wind are IPOPT's hard case; a tiny change of the end point turns 311
            # iterations into more than 400)
            try:
                sol = solve_leg(vehicle, start, end, replace(settings, solver="gekko"), name=name)
            except LegSolveError as reference:
                raise LegSolveError(name, f"CasADi: {compiled.status}; GEKKO: {reference.status}") from None
            return replace(sol, retried=True)
    p0, p1 = np.asarray(start, float), np.asarray(end, float)
    d = float(np.linalg.norm(p1 - p0))
    if d <= 0:
        raise InputError(f"{name}: start and end coincide")
    T = settings.base_duration_s(p0, p1)
    check_feasible(vehicle, p0, p1, T, settings, name)
    try:
        return _solve(vehicle, p0, p1, T, settings, warm=True)
    except _Failed as first:
        try:
            sol = _solve(vehicle, p0, p1, T, replace(settings, max_iter=4 * settings.max_iter), warm=False)
        except _Failed as second:
            raise LegSolveError(name, f"solver failed twice ({first}; retry with cold start: {second})") from None
        return replace(sol, retried=True)


class _Failed(Exception):
    pass


def _solve(vehicle: Vehicle, p0: np.ndarray, p1: np.ndarray, T: float, s: LegSettings, *,
           warm: bool) -> LegSolution:
    tic = time.perf_counter()
    m, x, power = build_leg_model(vehicle, p0, p1, T, s, warm=warm)
    try:
        try:
            m.solve(disp=bool(os.environ.get("GEKKO_DISP")), debug=0)   # GEKKO_DISP=1 prints the IPOPT log
        except Exception as exc:  # GEKKO raises a bare Exception on solver errors and time-outs
            raise _Failed(str(exc).strip().splitlines()[-1] if str(exc).strip() else exc.__class__.__name__) from None
        if m.options.APPSTATUS != 1 or m.options.SOLVESTATUS != 1:
            raise _Failed(f"APPSTATUS={m.options.APPSTATUS}, APPINFO={m.options.APPINFO}")
        solver = _SOLVER_NAMES.get(int(m.options.SOLVER), str(m.options.SOLVER))
        if solver != "IPOPT":
            raise _Failed(f"solver {solver} ran instead of IPOPT")
        duration = float(x.tf.NEWVAL) if s.free_time else T
        t = np.asarray(m.time) * duration
        energy = float(x.E.value[-1])
        why = unphysical_energy(vehicle, energy, duration, climb_m=float(p1[2] - p0[2]))
        position = np.array([list(v.value) for v in x.pos])
        omega = np.array([list(v.value) for v in x.w])
        why = why or off_end_or_bounds(position[:, -1], p1, omega, s)
        if why is not None:
            raise _Failed(why)
        return LegSolution(
            energy_J=energy, duration_s=duration, status="optimal", solver=solver,
            solve_s=time.perf_counter() - tic, retried=False, t=t,
            position=position, attitude=np.array([list(v.value) for v in x.ang]),
            omega=omega, power_W=np.array(list(power.value), dtype=float))
    finally:
        remove_model(m)


