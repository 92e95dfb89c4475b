"""The leg problem of :mod:`gekko_models.leg_model` transcribed with CasADi: a compiled parametric NLP, built once
per (vehicle, settings) and re-solved per leg by IPOPT (MUMPS), the leg's start, end and trapezoid duration its
parameters (:class:`CasadiLegSolver`). GEKKO stays the reference (``tests/gekko_models/test_casadi_leg.py`` holds
this backend to it).

**The same equations.** The body axis and the Euler moments are :mod:`gekko_models.rigid_body`'s (eq. 1 / eq.
11); the thrusts and torques (eq. 2-4) and the translational accelerations are the leg model's arrangement,
written again here (``_thrust_and_torques``, the lines after it); the power the
vehicle's energy model's (``rotor_power_function``; with the flight state ``motor_currents_function``,
``flight_power_function`` and ``body_drag`` on :func:`casadi_ops`), the rest state at the leg's ends
``leg_model.rest_at_leg_ends``; the bounds (eq. 12), the boundary conditions (eq. 13), the altitude band and the
corridor are :func:`gekko_models.leg_model.add_bounds`'s and :func:`~gekko_models.leg_model.add_boundary_conditions`'s.
Every formula is evaluated on rows of CasADi symbols, one column per collocation node, so one call builds the
whole horizon.

**The same discretisation** as GEKKO's (measured on its ``results_all.csv``, ``CSV_WRITE = 2``):

* the graded time points of :func:`~gekko_models.leg_model.leg_time_grid` in normalised time s = t / t_f, every
  derivative multiplied by t_f;
* on each interval the ``collocation`` Gauss-Lobatto points (both ends included); a state is the polynomial
  through its values at them, and its derivative meets the dynamics at every point of the interval except the
  first (APM's collocation, :func:`collocation_matrix`), so a state's first value is its initial condition only;
* the rotor accelerations linear between time points (``MV_TYPE = 1``), zero at t = 0 (GEKKO does not move an
  MV's first value) and at t_f (``fix_final`` pins the rotor speed's derivative at the last node,
  BYU-PRISM/GEKKO#59; the other pinned derivatives hold already at the rest state the leg ends in);
* the states fixed at t_f by eq. 13 are constants of the problem, not constrained variables; the free final time
  is ``tau T`` with ``tau`` within ``tf_bounds``, the trapezoid duration ``T`` a parameter.

Parameters of the compiled problem: the leg's start and end (m) and the trapezoid duration T (s). A leg with no
horizontal track (the realistic model's corridor then has no direction, ``add_bounds``) is a second problem of
the same solver, built when first needed.
"""
from __future__ import annotations

import functools
import math
import os
import time
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from .energy_models import hover_power
from .leg_checks import LegSolution, check_feasible, off_end_or_bounds, unphysical_energy
from .leg_model import BACKWARD_MPS, LegSettings, leg_time_grid, rest_at_leg_ends
from .realistic import MathOps, RotorFlightState
from .realistic.ops import smooth_floor
from .rigid_body import body_z_axis, euler_moments
from .validation import InputError, LegSolveError
from .vehicle import Vehicle

SOLVER_NAME = "CasADi/IPOPT"
# The retry's barrier strategy: fixed-time realistic legs of about 100 m at 2 m/s in a 5 m/s wind converge to
# within 2e-4 at iteration 100 under IPOPT's monotone strategy, then diverge when the barrier parameter drops to
# its last value and stop at the cap (2 of 7 such legs measured; 1600 iterations did not help); the adaptive
# strategy solves both in 44 and 149 iterations (and fails one the monotone one solves: hence a retry, not a default).
RETRY_OPTIONS = {"mu_strategy": "adaptive"}
STATES = 17   # x, y, z, velocity, phi, theta, psi, their rates, omega_1..4, E


def lobatto_points(k: int) -> np.ndarray:
    """The ``k`` Gauss-Lobatto points on [0, 1]: both ends and the roots of P'_{k-1} (GEKKO's collocation points)."""
    from numpy.polynomial import legendre

    interior = legendre.legroots(legendre.legder([0.0] * (k - 1) + [1.0]))
    return np.concatenate([[0.0], (np.sort(interior) + 1.0) / 2.0, [1.0]])


def collocation_matrix(k: int) -> np.ndarray:
    """``M`` ((k-1) x (k-1)) with ``x(tau_j) - x(0) = h sum_l M_jl x'(tau_l)`` for j, l = 1..k-1 on an interval of
    length ``h`` (:func:`lobatto_points`): the polynomial of degree k - 1 through the state's values whose derivative
    is given at every point but the first."""
    tau = lobatto_points(k)[1:]
    powers = np.arange(1, k)
    values = tau[:, None] ** powers                       # x(tau_j) - x(0) = sum_q a_q tau_j^q
    slopes = powers * tau[:, None] ** (powers - 1)        # x'(tau_j) = sum_q q a_q tau_j^(q-1)
    return values @ np.linalg.inv(slopes)


@dataclass(frozen=True)
class Grid:
    """The collocation nodes of the normalised horizon and the constant matrices of the transcription."""

    s: np.ndarray            # (n,) time points
    nodes: np.ndarray        # (N,) all nodes, N = (n - 1)(k - 1) + 1
    points: np.ndarray       # (n,) index of each time point among the nodes
    differences: np.ndarray  # (N, C): X @ differences = x(tau_j) - x(0) of every interval and point j >= 1
    quadrature: np.ndarray   # (N, C): dX @ quadrature = h sum_l M_jl x'(tau_l), the same columns
    hold: np.ndarray         # (n, N): time-point values @ hold = values linear between time points (MV_TYPE 1)


def leg_grid(settings: LegSettings) -> Grid:
    """The grid of ``settings``: ``nodes`` time points (:func:`leg_time_grid`), ``collocation`` points each."""
    s, k = leg_time_grid(settings.nodes), settings.collocation
    tau, M = lobatto_points(k), collocation_matrix(k)
    n, per = len(s), k - 1
    N = (n - 1) * per + 1
    nodes = np.concatenate([[s[0]]] + [s[i] + (s[i + 1] - s[i]) * tau[1:] for i in range(n - 1)])
    differences, quadrature, hold = np.zeros((N, N - 1)), np.zeros((N, N - 1)), np.zeros((n, N))
    hold[0, 0] = 1.0
    for i in range(n - 1):
        h, first = s[i + 1] - s[i], i * per
        for j in range(1, k):
            col = first + j - 1
            differences[first + j, col], differences[first, col] = 1.0, -1.0
            quadrature[first + 1:first + k, col] = h * M[j - 1]
            hold[i, first + j], hold[i + 1, first + j] = 1.0 - tau[j], tau[j]
    return Grid(s, nodes, np.arange(n) * per, differences, quadrature, hold)


def casadi_ops(root: Callable[[Callable[[Any], Any]], Any] | None, floor_width: float = 0.01) -> MathOps:
    """The realistic model's operations on CasADi expressions (rows of nodes): ``sqrt``, the floor smoothed as in
    ``realistic.gekko_ops`` with the same ``floor_width``, and ``root`` (the induced velocities as unknowns of the
    problem, as the GEKKO leg has them)."""
    import casadi as ca

    return MathOps(ca.sqrt, smooth_floor(ca.sqrt, floor_width), lambda x: x, root)


class _NLP:
    """The decision variables (with constant bounds and a start guess in the parameters) and the constraints of
    one transcription, collected as they are made."""

    def __init__(self, ca: Any):
        self.ca = ca
        self.x: list[Any] = []
        self.guess: list[Any] = []
        self.lbx: list[np.ndarray] = []
        self.ubx: list[np.ndarray] = []
        self.g: list[Any] = []
        self.lbg: list[np.ndarray] = []
        self.ubg: list[np.ndarray] = []
        self.columns = 0   # nodes of a row of roots

    def variable(self, rows: int, cols: int, guess: Any, lb: Any = -math.inf, ub: Any = math.inf,
                 scale: Any = 1.0) -> Any:
        """A ``rows`` x ``cols`` variable, ``scale`` times what IPOPT sees (rows of ``scale``: one per row); the
        guess and the bounds are in the variable's own units."""
        ca = self.ca
        v = ca.SX.sym(f"v{len(self.x)}", rows, cols)
        k = np.broadcast_to(np.asarray(scale, float).reshape(-1, 1), (rows, cols))
        self.x.append(v)
        self.guess.append(ca.vec((ca.SX(guess) * ca.SX.ones(rows, cols)) / ca.DM(k)))
        self.lbx.append((np.broadcast_to(np.asarray(lb, float), (rows, cols)) / k).ravel(order="F"))
        self.ubx.append((np.broadcast_to(np.asarray(ub, float), (rows, cols)) / k).ravel(order="F"))
        return v * ca.DM(k)

    def constrain(self, expr: Any, lb: float = 0.0, ub: float = 0.0) -> None:
        e = self.ca.vec(expr)
        self.g.append(e)
        self.lbg.append(np.full(e.numel(), lb))
        self.ubg.append(np.full(e.numel(), ub))

    def root(self, guess: float) -> Callable[[Callable[[Any], Any]], Any]:
        """``MathOps.root`` making each root a row of variables >= 0 bound by its residual."""
        def make(residual: Callable[[Any], Any]) -> Any:
            v = self.variable(1, self.columns, guess, lb=0.0)
            self.constrain(residual(v))
            return v
        return make


@dataclass(frozen=True)
class _Compiled:
    """One compiled problem: IPOPT on it (and with four times the iterations, for the retry), the start guess and
    the read-out as functions of the parameters and the solution."""

    solvers: dict[str, Any]               # "first" / "retry" -> nlpsol (RETRY_OPTIONS)
    guess: Any                            # Function p -> x0
    read: Any                             # Function (x, p) -> (E(t_f), t_f, position, attitude, omega, power)
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    build_s: float

    def guess_x(self, params: np.ndarray) -> np.ndarray:
        """The start guess of the leg of ``params``: ``leg_model.add_states``'s, the one GEKKO starts from."""
        return np.asarray(self.guess(params)).ravel()


def _sparse(ca: Any, a: np.ndarray) -> Any:
    """``a`` as a sparse CasADi matrix (its zeros structural, so no product with them is built)."""
    rows, cols = np.nonzero(a)
    return ca.DM.triplet(rows.tolist(), cols.tolist(), ca.DM(a[rows, cols]), a.shape[0], a.shape[1])


def _leg_parameters(ca: Any) -> tuple[Any, Any, Any, Any]:
    p = ca.SX.sym("p", 7)
    return p, p[0:3], p[3:6], p[6]


def _transcribe(vehicle: Vehicle, settings: LegSettings, horizontal: bool) -> _Compiled:
    """Build and compile the leg problem of ``vehicle`` on ``settings`` (the module docstring); ``horizontal``:
    the leg has a horizontal track (the corridor's direction and its no-flying-back bound)."""
    import casadi as ca

    tic = time.process_time()
    s, p = settings, vehicle.params
    grid = leg_grid(s)
    N, n = len(grid.nodes), len(grid.s)
    P, p0, p1, T = _leg_parameters(ca)
    nlp = _NLP(ca)
    nlp.columns = N
    rest = rest_at_leg_ends(vehicle)
    realistic = vehicle.flight_state
    omega_max = vehicle.rotor_speed_limit(s.omega_bound)
    thrust_max = vehicle.thrust_limit(s.thrust_max, s.omega_bound)

    # decision variables: the states at the nodes after the first (the last: only E), the rotor accelerations at
    # the inner time points, the free final time's factor
    shape = lambda x: 3 * x**2 - 2 * x**3          # 0 -> 1 with zero slope at both ends, as add_states guesses
    inner = grid.nodes[1:-1]
    path = ca.horzcat(*[p0 + (p1 - p0) * shape(x) for x in inner])
    ang_lo, ang_hi = [-s.angle_max, -s.angle_max, -math.inf], [s.angle_max, s.angle_max, math.inf]
    rate_lo, rate_hi = [-math.inf, -math.inf, -s.yaw_rate_max], [math.inf, math.inf, s.yaw_rate_max]
    lo = np.array([-math.inf] * 6 + ang_lo + rate_lo + [0.0] * 4 + [-math.inf])
    hi = np.array([math.inf] * 6 + ang_hi + rate_hi + [omega_max] * 4 + [math.inf])
    rest_guess = ca.vertcat(ca.DM.zeros(3), rest.phi_rad, rest.theta_rad, 0.0, ca.DM.zeros(3),
                            ca.DM.ones(4) * rest.omega_radps)
    hover_W = hover_power(p, vehicle.energy_model)
    mid_guess = ca.vertcat(path, ca.repmat(rest_guess, 1, N - 2), hover_W * T * ca.DM(inner).T)
    # scaled near APM's scaling by start values: the rotor speeds by the hover speed, E by the hover power x 1 s
    scale = np.array([1.0] * 12 + [rest.omega_radps] * 4 + [hover_W])
    X_mid = nlp.variable(STATES, N - 2, mid_guess, lo[:, None], hi[:, None], scale)
    E_end = nlp.variable(1, 1, hover_W * T, scale=scale[-1])
    U_inner = nlp.variable(4, n - 2, 0.0)
    tf = nlp.variable(1, 1, 1.0, *s.tf_bounds) * T if s.free_time else T

    ends = ca.vertcat(ca.DM.zeros(3), rest.phi_rad, rest.theta_rad, 0.0, ca.DM.zeros(3),
                      ca.DM.ones(4) * rest.omega_radps)
    X = ca.horzcat(ca.vertcat(p0, ends, 0.0), X_mid, ca.vertcat(p1, ends, E_end))    # eq. 13 at 0 and t_f
    U = ca.horzcat(ca.DM.zeros(4, 1), U_inner, ca.DM.zeros(4, 1))                    # time points
    pos, vel = [X[k, :] for k in range(3)], [X[3 + k, :] for k in range(3)]
    ang, rates = [X[6 + k, :] for k in range(3)], [X[9 + k, :] for k in range(3)]
    w = [X[12 + j, :] for j in range(4)]
    wd_rows = ca.mtimes(U, _sparse(ca, grid.hold))
    wd = [wd_rows[j, :] for j in range(4)]

    _, Tb, torques = _thrust_and_torques(p, w)
    normal = body_z_axis(ca.cos(ang[0]), ca.sin(ang[0]), ca.cos(ang[1]), ca.sin(ang[1]), ca.cos(ang[2]),
                         ca.sin(ang[2]))
    model = vehicle.energy_model
    if realistic:
        inflow = rest.omega_radps * math.sqrt(p.k_b / (2.0 * p.air_density * p.rotor_area))
        ops = casadi_ops(nlp.root(inflow))
        wind = vehicle.wind.vector
        air = tuple(vel[k] - wind[k] for k in range(3))
        rotors = RotorFlightState(omega=tuple(w), omega_dot=tuple(wd), disc_normal=normal, air_velocity=air)
        currents = model.motor_currents_function(p, ops)(rotors)
        power = model.flight_power_function(p, ops)(rotors, currents)
        drag = model.body_drag(p, air, ops)
    else:
        rotor = model.rotor_power_function(p)
        power = sum(rotor(w[j], wd[j]) for j in range(4))                              # eq. 9
        drag = (0.0, 0.0, 0.0)
    mass, g = p.mass, p.gravity
    accel = ((normal[0] * Tb + drag[0]) / mass, (normal[1] * Tb + drag[1]) / mass,
             (normal[2] * Tb - mass * g + drag[2]) / mass)                            # eq. 1 (with drag)
    moments = euler_moments(p.Ix, p.Iy, p.Iz, rates, torques)                         # eq. 11
    ang_accel = (moments[0] / p.Ix, moments[1] / p.Iy, moments[2] / p.Iz)
    dX = tf * ca.vertcat(*vel, *accel, *rates, *ang_accel, *wd, power)
    nlp.constrain(ca.mtimes(X, _sparse(ca, grid.differences)) - ca.mtimes(dX, _sparse(ca, grid.quadrature)))

    # eq. 12 and departures 2-3 at every node after the first (the states' own bounds are the variables')
    after = slice(1, N)
    nlp.constrain(pos[2][after] - ca.fmin(p0[2], p1[2]), -s.altitude_band, math.inf)   # the altitude band
    nlp.constrain(pos[2][after] - ca.fmax(p0[2], p1[2]), -math.inf, s.altitude_band)
    nlp.constrain(Tb[after], 0.0, thrust_max)
    if max(p.arm_length * thrust_max, p.k_tau / p.k_b * thrust_max) > s.torque_max:
        for tau in torques:
            nlp.constrain(tau[after], -s.torque_max, s.torque_max)
    if realistic:
        nlp.constrain(normal[2][after], math.cos(math.radians(p.max_tilt_deg)), math.inf)
        if not p.regenerative_esc:
            for i in currents:
                nlp.constrain(i[after], 0.0, math.inf)
        track = p1[0:2] - p0[0:2]
        length = ca.sqrt(ca.sumsqr(track)) if horizontal else 0.0
        ux, uy = (track[0] / length, track[1] / length) if horizontal else (1.0, 0.0)
        dx, dy = pos[0] - p0[0], pos[1] - p0[1]
        nlp.constrain((ux * dx + uy * dy)[after] + s.altitude_band, 0.0, math.inf)       # the corridor
        nlp.constrain((ux * dx + uy * dy)[after] - length, -math.inf, s.altitude_band)
        nlp.constrain((uy * dx - ux * dy)[after], -s.altitude_band, s.altitude_band)
        if horizontal:
            nlp.constrain((ux * vel[0] + uy * vel[1])[after], -BACKWARD_MPS, math.inf)

    x = ca.vertcat(*[ca.vec(v) for v in nlp.x])
    # IPOPT's MUMPS runs on CasADi's own OpenBLAS, read when the plugin first loads: a second thread doubled the
    # CPU time of a leg at the same wall time (1.0 against 2.0 CPU-s, 2625 variables); a user's setting is kept
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    options = {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes", "tol": s.tol,
                                              "linear_solver": "mumps",
                                              "mumps_scaling": 8}}   # MUMPS' default scaling stalled a 6 m leg
    problem = {"x": x, "p": P, "f": E_end, "g": ca.vertcat(*nlp.g)}
    solvers = {attempt: ca.nlpsol("leg", "ipopt", problem, {**options, "ipopt": {**options["ipopt"], **extra}})
               for attempt, extra in (("first", {"max_iter": s.max_iter}),
                                      ("retry", {"max_iter": 4 * s.max_iter, **RETRY_OPTIONS}))}
    at = grid.points
    read = ca.Function("read", [x, P], [E_end, tf, X[0:3, at], X[6:9, at], X[12:16, at], power[at]])
    return _Compiled(solvers=solvers, guess=ca.Function("guess", [P], [ca.vertcat(*nlp.guess)]),
                     read=read,
                     lbx=np.concatenate(nlp.lbx), ubx=np.concatenate(nlp.ubx), lbg=np.concatenate(nlp.lbg),
                     ubg=np.concatenate(nlp.ubg), build_s=time.process_time() - tic)


def _thrust_and_torques(p: Any, w: Sequence[Any]) -> tuple[list[Any], Any, tuple[Any, Any, Any]]:
    """Rotor thrusts ``k_b w_i^2`` (eq. 3), total thrust (eq. 4) and torques ``tau_x = l (T_4 - T_3)``,
    ``tau_y = l (T_1 - T_2)``, ``tau_z = k_tau (w_3^2 + w_4^2 - w_1^2 - w_2^2)`` (eq. 2, yaw from rotor drag), as
    ``leg_model.add_thrust_and_torques`` has them."""
    thrust = [p.k_b * wj**2 for wj in w]
    torques = (p.arm_length * (thrust[3] - thrust[2]), p.arm_length * (thrust[0] - thrust[1]),
               p.k_tau * (w[2]**2 + w[3]**2 - w[0]**2 - w[1]**2))
    return thrust, thrust[0] + thrust[1] + thrust[2] + thrust[3], torques


class CasadiLegSolver:
    """The leg problem of ``vehicle`` on ``settings`` compiled once (:func:`_transcribe`) and solved per leg by
    :meth:`solve`, every leg from ``leg_model.add_states``'s guess (a smooth straight-line motion at the hover
    power), so a leg's answer does not depend on what was solved before. (Starting from the solution of the
    previous leg in the same direction, as it was or stretched to the new length, took 70-190 IPOPT iterations
    where this guess takes 23-49: IPOPT, started at its default barrier parameter, leaves a warm start at once.)
    ``speed`` and ``pt`` of ``settings`` give the trapezoid duration that fixes the final time or scales its free
    bounds."""

    def __init__(self, vehicle: Vehicle, settings: LegSettings = LegSettings()):
        self.vehicle, self.settings = vehicle, settings
        self._compiled: dict[bool, _Compiled] = {}
        self._iterations = 0

    @property
    def iterations(self) -> int:
        """IPOPT iterations of the last :meth:`solve`, both attempts counted."""
        return self._iterations

    def problem(self, horizontal: bool) -> _Compiled:
        """The compiled problem of legs with (True) or without a horizontal track, built when first asked."""
        if horizontal not in self._compiled:
            self._compiled[horizontal] = _transcribe(self.vehicle, self.settings, horizontal)
        return self._compiled[horizontal]

    def solve(self, start: Sequence[float], end: Sequence[float], *, name: str = "leg") -> LegSolution:
        """Solve the leg from rest at ``start`` to rest at ``end`` as :func:`gekko_models.leg.solve_leg` does: the
        feasibility check of eq. 12 before any solve (:class:`InputError`), one retry from the same start guess with
        four times the iterations and IPOPT's adaptive barrier (:data:`RETRY_OPTIONS`; GEKKO retries from a cold
        start), and the physical checks of the answer (the hover bound or energy floor, eq. 13's end position,
        eq. 12's rotor bounds); :class:`LegSolveError` names the leg when both attempts fail."""
        s = self.settings
        p0, p1 = np.asarray(start, float), np.asarray(end, float)
        d = float(np.linalg.norm(p1 - p0))
        if d <= 0:
            raise InputError(f"{name}: start and end coincide")
        T = s.base_duration_s(p0, p1)
        check_feasible(self.vehicle, p0, p1, T, s, name)
        horizontal = not self.vehicle.flight_state or float(np.hypot(*(p1[:2] - p0[:2]))) > 0
        problem = self.problem(horizontal)
        params = np.concatenate([p0, p1, [T]])
        tic = time.perf_counter()
        self._iterations = 0
        try:
            sol = self._attempt(problem, params, "first", p1)
            retried = False
        except _Failed as first:
            try:
                sol = self._attempt(problem, params, "retry", p1)
            except _Failed as second:
                raise LegSolveError(name, f"solver failed twice ({first}; retry with {4 * s.max_iter} "
                                          f"iterations and the adaptive barrier: {second})") from None
            retried = True
        return LegSolution(**sol, solver=SOLVER_NAME, status="optimal", solve_s=time.perf_counter() - tic,
                           retried=retried)

    def _attempt(self, problem: _Compiled, params: np.ndarray, attempt: str, p1: np.ndarray) -> dict:
        solver = problem.solvers[attempt]
        r = solver(x0=problem.guess_x(params), p=params, lbx=problem.lbx, ubx=problem.ubx, lbg=problem.lbg, ubg=problem.ubg)
        stats = solver.stats()
        self._iterations += int(stats["iter_count"])
        if not stats["success"]:
            raise _Failed(f"IPOPT: {stats['return_status']} after {stats['iter_count']} iterations")
        x = np.asarray(r["x"]).ravel()
        energy, tf, position, attitude, omega, power = (np.asarray(v) for v in problem.read(x, params))
        energy_J, duration_s = float(energy.item()), float(tf.item())
        why = unphysical_energy(self.vehicle, energy_J, duration_s, climb_m=float(p1[2] - params[2]))
        why = why or off_end_or_bounds(position[:, -1], p1, omega, self.settings)
        if why is not None:
            raise _Failed(why)
        return dict(energy_J=energy_J, duration_s=duration_s, t=leg_time_grid(self.settings.nodes) * duration_s,
                    position=position, attitude=attitude, omega=omega, power_W=power.ravel())


class _Failed(Exception):
    pass


@functools.lru_cache(maxsize=4)
def compiled_solver(vehicle: Vehicle, settings: LegSettings) -> CasadiLegSolver:
    """This process's solver of ``vehicle`` on ``settings``, compiled on first use (``solve_leg`` with
    ``settings.solver`` 'casadi': a pool worker or a Dask worker compiles once and solves all its legs)."""
    return CasadiLegSolver(vehicle, settings)
