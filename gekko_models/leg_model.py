"""The GEKKO model of one leg's minimum-energy problem (the paper's eq. 1-4 and 9-13), one builder per equation.

Each ``add_*``/``set_*`` function adds one piece of the problem and names its equation, so the code reads against
the paper line by line; :func:`build_leg_model` calls them in order and is what :func:`gekko_models.leg.solve_leg`
solves. :class:`LegSettings` holds the problem's numbers (bounds, discretisation, tolerances).

* time is normalised to s = t / t_f in [0, 1] and every derivative is multiplied by t_f, one code path for a
  fixed and a free final time (:func:`new_leg_model`, :func:`add_states`);
* states: position x, y, z; velocity; Euler angles phi, theta, psi and their rates; the four rotor speeds
  omega_j; the consumed energy E. Manipulated variables: the rotor accelerations omega_dot_j, so the
  J omega_dot term of eq. 9 is a real, optimised quantity (:func:`add_states`, :func:`add_rotor_dynamics`).
  They are linear between time points (GEKKO ``MV_TYPE = 1``, :func:`set_solver_options`): with GEKKO's default
  zero-order hold an interval's interior nodes see its left value and its end node the right one, the quadrature
  of ``J omega_dot omega`` no longer sums to ``J (w_f^2 - w_0^2) / 2 = 0``, and for NODES 4 and 6 the optimiser
  books the difference as recovered energy (a 6 m leg at 1 m/s came out at 4739 J, hovering costs 6294 J);
* thrusts of eq. 3-4 and torques of eq. 2 (:func:`add_thrust_and_torques`); eq. 2 gives the yaw torque as
  ``S_cm (T3 + T4 - T1 - T2)``, which would make yaw a lever-arm effect; yaw comes from rotor drag, so
  ``tau_z = k_tau (w3^2 + w4^2 - w1^2 - w2^2)``;
* dynamics: eq. 1 / eq. 11 (:func:`add_rigid_body_dynamics`). Eq. 11 as printed reads ``(I_y - I_z) theta_dot psi``
  in the roll equation: a dropped dot, implemented as ``(I_y - I_z) theta_dot psi_dot``;
* energy: eq. 9 of the chosen energy model as an integral state (:func:`add_rotor_energy`);
* bounds (eq. 12, :func:`add_bounds`): |phi|, |theta| <= pi/2, |psi_dot| <= ``yaw_rate_max`` (the paper leaves
  its value unstated), 0 <= omega <= 3000 rad/s, 0 <= T_b <= 16 N, |tau_k| <= 5 N m (added only when the thrust
  and speed bounds do not already imply it, which they do for reference [8]'s quadrotor);
* boundary conditions (eq. 13, :func:`add_states` at t = 0, :func:`add_boundary_conditions` at t_f): at rest and
  level at both ends, yaw zero. GEKKO's ``fix_final`` also pins the derivative at the last node
  (BYU-PRISM/GEKKO#59), so "at rest" includes zero final acceleration; that is consistent with ending in hover;
* objective (eq. 10, :func:`set_objective`): the energy state weighted at the final point only by a mask
  (GEKKO sums an objective over every time point).

Two deliberate departures from eq. 9-13 as printed close traps that make the printed problem unphysical
(modelling notes section 2):

1. *Every leg ends at the hover rotor speed* (:func:`add_boundary_conditions`). Eq. 9 counts ``J omega_dot omega``
   with its sign and eq. 13 leaves the final rotor speeds free, so the optimiser spins the rotors down at the end
   and books their kinetic energy as recovered, giving less than the hover power. Ending at hover (where every
   leg also starts, the paper's 912.32 rad/s computed from the parameters) makes the J-term integrate to zero and
   lets legs chain.
2. *The altitude is held within a band* of ``altitude_band`` metres around the waypoints' heights
   (:func:`add_bounds`; the paper's introduction holds altitude constant). Unbounded, the optimiser dives and
   climbs back, once below ground.

With the realistic energy model (the vehicle's, :class:`gekko_models.vehicle.Vehicle`, modelling notes section 10;
the paper's models build
exactly the problem above, file for file) the same builders add what it needs: the flight state of every time
point (:func:`add_flight_state`: disc normal, air velocity ``v - wind``, motor currents, the induced
velocities unknowns of the problem), the body drag of eq. 1 relative to the air (:func:`add_body_drag`), the
vehicle's power in flight as E_dot (:func:`add_rotor_energy`), and in :func:`add_bounds` the vehicle's motor-speed
and lean limits, currents >= 0 behind a plain ESC, and

3. *the corridor*: the leg stays within ``altitude_band`` of its straight line, across the track and along it,
   and never flies back along it. Hovering is the cheapest state of the paper's models, so their optimum keeps to
   the line unbidden; with the realistic model, flying at the minimum-power speed costs less than hovering, and a
   slow leg's optimum loiters off the line, or back and forth along it, instead of flying the leg.

Legs then start and end holding position in the wind (:func:`rest_at_leg_ends`), leaning into it.

GEKKO numbers variables, parameters and intermediates in the order they are created, so the order of the calls
in :func:`build_leg_model` fixes the model files GEKKO writes for IPOPT; build a leg in that order
(``tests/gekko_models/test_leg.py`` checks that ``solve_leg`` solves exactly this model).
"""
from __future__ import annotations

import dataclasses
import math
import os
import shutil
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, NamedTuple, Sequence

import numpy as np

from .energy_models import hover_power
from .params import QuadrotorParams
from .profile import FlightLimits, FlightProfile, trapezoid_duration
from .realistic import MATH, MathOps, RestState, RotorFlightState, gekko_ops, realistic_constants, rest_state
from .rigid_body import body_z_axis, euler_moments
from .validation import InputError
from .vehicle import Vehicle

if TYPE_CHECKING:   # gekko is imported when a model is built, not with the package
    from gekko import GEKKO
    from gekko.gk_operators import GK_Intermediate
    from gekko.gk_parameter import GK_FV, GK_MV, GKParameter
    from gekko.gk_variable import GKVariable


LEG_SOLVERS = ("gekko", "casadi")   # GEKKO (the reference) and the compiled transcription of gekko_models.casadi_leg


@dataclass(frozen=True)
class LegSettings:
    """The leg problem's numerics (bounds, discretisation, tolerances) and its flight profile; every field changes
    the answer (cache key). The energy model and the wind are the vehicle's (:class:`gekko_models.vehicle.Vehicle`)."""

    speed: float = 1.0                 # V_k, m/s (Tables 2, 5, 8)
    pt: float = 0.3                    # acceleration fraction of the leg duration (Tables 2, 5, 8)
    nodes: int = 31                    # time points of the horizon (graded, :func:`new_leg_model`)
    collocation: int = 5               # GEKKO NODES: collocation points per interval, 4..6
    free_time: bool = False
    tf_bounds: tuple[float, float] = (0.5, 3.0)   # free final time, as multiples of the trapezoid duration
    altitude_band: float = 0.5         # m, |z - z_leg| bound (departure 2 in the module docstring)
    yaw_rate_max: float = math.pi / 2  # rad/s, eq. 12's unstated psi_dot bound
    omega_bound: float = 3000.0        # rad/s, eq. 12
    thrust_max: float = 16.0           # N, eq. 12
    torque_max: float = 5.0            # N m, eq. 12
    angle_max: float = math.pi / 2     # rad, eq. 12
    max_iter: int = 400
    tol: float = 1e-6
    # the optimal profile: the final time free from the shortest leg these limits fly (tf_bounds (1, high) as
    # multiples of it, :meth:`base_duration_s`); None: the trapezoid duration at V_k
    limits: FlightLimits | None = None
    solver: str = "gekko"              # the backend solving the problem: LEG_SOLVERS

    def __post_init__(self) -> None:
        FlightProfile(self.speed, self.pt)
        if self.solver not in LEG_SOLVERS:
            raise InputError(f"leg solver must be one of {', '.join(LEG_SOLVERS)}, got {self.solver!r}")
        if self.limits is not None and not (self.free_time and self.tf_bounds[0] == 1.0):
            raise InputError("flight limits bound a free final time from the shortest leg they fly: they need "
                             f"free_time and tf_bounds starting at 1, got {self.free_time}, {self.tf_bounds!r}")
        if not isinstance(self.nodes, int) or self.nodes < 5:
            raise InputError(f"nodes must be a whole number >= 5, got {self.nodes!r}")
        lo, hi = self.tf_bounds
        if not (0 < lo <= 1 <= hi and math.isfinite(hi)):
            raise InputError(f"tf_bounds must satisfy 0 < low <= 1 <= high, got {self.tf_bounds!r}")
        if self.max_iter < 1 or not (0 < self.tol < 1):
            raise InputError(f"max_iter must be >= 1 and tol in (0, 1), got {self.max_iter!r}, {self.tol!r}")
        if self.collocation not in (4, 5, 6):   # 3 mis-integrates eq. 9 on a graded mesh, 2 is first order
            raise InputError(f"collocation must be 4, 5 or 6, got {self.collocation}")
        if self.altitude_band <= 0:
            raise InputError(f"altitude_band must be > 0, got {self.altitude_band}")

    @property
    def profile(self) -> FlightProfile:
        """The flight profile (V_k, pt) these settings fly."""
        return FlightProfile(self.speed, self.pt)

    def finer(self) -> "LegSettings":
        """The same problem on a discretisation twice as fine (used to check convergence)."""
        return replace(self, nodes=2 * self.nodes - 1)

    def base_duration_s(self, start: Sequence[float], end: Sequence[float]) -> float:
        """The duration T (s) the leg's final time is fixed at or scaled from: the trapezoid duration at V_k
        (eq. 16-19), or with ``limits`` the shortest leg they fly (``FlightLimits.shortest_duration_s``)."""
        p0, p1 = np.asarray(start, float), np.asarray(end, float)
        if self.limits is None:
            return trapezoid_duration(float(np.linalg.norm(p1 - p0)), self.speed, self.pt)
        return self.limits.shortest_duration_s(float(np.hypot(*(p1[:2] - p0[:2]))), float(p1[2] - p0[2]), self.pt)

    def as_dict(self) -> dict:
        """The settings as a mapping (for cache keys); ``limits`` and ``solver`` only when they are not the
        defaults, so the keys of the paper's problems keep their form."""
        d = dataclasses.asdict(self)
        if self.limits is None:
            del d["limits"]
        if self.solver == "gekko":
            del d["solver"]
        return d


def rest_at_leg_ends(vehicle: Vehicle) -> RestState:
    """The state every leg starts and ends in (eq. 13 and departure 1): level at the hover rotor speed; with the
    flight state, holding position in the vehicle's wind (:func:`gekko_models.realistic.rest_state`: leaning into
    the wind, the rotors holding weight and drag)."""
    if vehicle.flight_state:
        return rest_state(vehicle)
    return RestState(0.0, 0.0, vehicle.params.hover_omega)


@dataclass(frozen=True)
class LegVariables:
    """The leg's GEKKO variables: final time, states and manipulated rotor accelerations."""

    tf: GK_FV                          # t_f (s): fixed at the trapezoid duration, or free within tf_bounds
    pos: tuple[GKVariable, ...]        # x, y, z (m)
    vel: tuple[GKVariable, ...]        # velocity (m/s)
    ang: tuple[GKVariable, ...]        # phi, theta, psi (rad)
    rates: tuple[GKVariable, ...]      # phi_dot, theta_dot, psi_dot (rad/s)
    w: tuple[GKVariable, ...]          # rotor speeds omega_1..4 (rad/s)
    wd: tuple[GK_MV, ...]              # rotor accelerations omega_dot_1..4 (rad/s^2), chosen by the optimiser
    E: GKVariable                      # consumed energy (J), the integral of eq. 9


class ThrustAndTorques(NamedTuple):
    """Total thrust (N, eq. 4) and body torques (N m, eq. 2) as GEKKO expressions."""

    Tb: GKVariable
    tau_x: GK_Intermediate
    tau_y: GK_Intermediate
    tau_z: GK_Intermediate


class FlightState(NamedTuple):
    """What the realistic energy model needs of the leg at each time point, as GEKKO intermediates
    (:func:`add_flight_state`): the rotor state with the disc normal and the air velocity, and each motor's
    current."""

    rotors: RotorFlightState
    currents: tuple[GK_Intermediate, ...]


def disc_normal(m: GEKKO, ang: Sequence[Any]) -> tuple[Any, Any, Any]:
    """The body z axis in the world frame, eq. 1's column ``(c phi s theta c psi + s phi s psi,
    c phi s theta s psi - s phi c psi, c phi c theta)``: the direction of the thrust."""
    phi, th, psi = ang
    return body_z_axis(m.cos(phi), m.sin(phi), m.cos(th), m.sin(th), m.cos(psi), m.sin(psi))


def new_leg_model(settings: LegSettings) -> GEKKO:
    """An empty local GEKKO model (``remote=False``: the solver ships with the wheel) on the normalised time grid
    s = t / t_f in [0, 1] with ``settings.nodes`` points, graded as s_i = (1 - cos(pi i / (n - 1))) / 2: the
    rotors and the attitude move most near both ends, where a uniform grid needs four times the points for the
    same energy."""
    from gekko import GEKKO

    m = GEKKO(remote=False, name=f"leg{os.getpid()}")
    m.time = leg_time_grid(settings.nodes)
    return m


def leg_time_grid(nodes: int) -> np.ndarray:
    """The ``nodes`` time points of the normalised horizon, s_i = (1 - cos(pi i / (nodes - 1))) / 2
    (:func:`new_leg_model`)."""
    return 0.5 * (1.0 - np.cos(np.linspace(0.0, math.pi, nodes)))


def final_point_mask(m: GEKKO) -> GKParameter:
    """The parameter that is 1 at the last time point and 0 elsewhere: GEKKO sums an objective over every time
    point, so ``mask * E`` sums to E(t_f) (eq. 10, :func:`set_objective`)."""
    final = np.zeros(len(m.time))
    final[-1] = 1.0
    return m.Param(value=final)


def add_states(m: GEKKO, vehicle: Vehicle, p0: np.ndarray, p1: np.ndarray, T: float, settings: LegSettings,
               *, warm: bool) -> LegVariables:
    """The final time t_f, the states and the manipulated rotor accelerations, from ``p0`` to ``p1`` in ``T``
    seconds.

    A state's first value is its initial condition (GEKKO holds it fixed): eq. 13 at t = 0, at rest and level at
    ``p0``, rotors at hover speed (:func:`rest_at_leg_ends`: in a wind, holding position), E(0) = 0. The rest of
    each value is the initial guess: a warm start guesses a smooth straight-line motion and the hover energy; a
    cold start (the retry) guesses the initial state throughout. The bounds of eq. 12 are set by
    :func:`add_bounds`.
    """
    rest = rest_at_leg_ends(vehicle)
    s = np.asarray(m.time)
    tf = m.FV(value=T, lb=settings.tf_bounds[0] * T, ub=settings.tf_bounds[1] * T)
    tf.STATUS = 1 if settings.free_time else 0          # 1: the optimiser chooses t_f
    shape = (3 * s**2 - 2 * s**3) if warm else np.zeros(len(s))   # 0 -> 1 with zero slope at both ends
    pos = tuple(m.Var(value=p0[k] + (p1[k] - p0[k]) * shape) for k in range(3))
    vel = tuple(m.Var(value=0.0) for _ in range(3))
    ang = tuple(m.Var(value=a) for a in (rest.phi_rad, rest.theta_rad, 0.0))
    rates = tuple(m.Var(value=0.0) for _ in range(3))
    w = tuple(m.Var(value=rest.omega_radps) for _ in range(4))
    wd = tuple(m.MV(value=0.0) for _ in range(4))
    for u in wd:
        u.STATUS = 1   # the optimiser chooses it
        u.DCOST = 0    # no penalty on its moves: the objective is the energy and nothing else
    E = m.Var(value=hover_power(vehicle.params, vehicle.energy_model) * T * s if warm else 0.0)
    return LegVariables(tf=tf, pos=pos, vel=vel, ang=ang, rates=rates, w=w, wd=wd, E=E)


def add_thrust_and_torques(m: GEKKO, p: QuadrotorParams, w: Sequence[GKVariable]) -> ThrustAndTorques:
    """Rotor thrusts ``T_i = k_b w_i^2`` (eq. 3), total thrust ``T_b = T_1 + T_2 + T_3 + T_4`` (eq. 4) and the
    torques of eq. 2: ``tau_x = l (T_4 - T_3)``, ``tau_y = l (T_1 - T_2)`` and, from rotor drag rather than eq. 2's
    lever arm, ``tau_z = k_tau (w_3^2 + w_4^2 - w_1^2 - w_2^2)``."""
    kb, l, kt = p.k_b, p.arm_length, p.k_tau
    thrust = [m.Intermediate(kb * wj**2) for wj in w]                                        # eq. 3
    Tb = m.Var(value=p.mass * p.gravity)                                                    # bounded by eq. 12
    m.Equation(Tb == thrust[0] + thrust[1] + thrust[2] + thrust[3])                          # eq. 4
    tau_x = m.Intermediate(l * (thrust[3] - thrust[2]))                                      # eq. 2
    tau_y = m.Intermediate(l * (thrust[0] - thrust[1]))
    tau_z = m.Intermediate(kt * (w[2]**2 + w[3]**2 - w[0]**2 - w[1]**2))
    return ThrustAndTorques(Tb, tau_x, tau_y, tau_z)


def add_flight_state(m: GEKKO, vehicle: Vehicle, x: LegVariables) -> FlightState:
    """The realistic model's view of the leg (modelling notes section 10): the disc normal of eq. 1
    (:func:`disc_normal`), the velocity relative to the air ``v - wind`` (the vehicle's wind), and each motor's
    current ``(Q + J omega_dot + T_f + D_f omega) / K_T`` with the momentum-theory torque ``Q`` in that air
    (``gekko_models.realistic.motor_currents_A``), computed once per time point. The normal's vertical part (the
    cosine of the tilt) and the currents are variables bound to their expressions, so that :func:`add_bounds`
    bounds them as variables, which IPOPT handles directly (as inequality constraints they took three times the
    iterations on a leg of the corrected [8] vehicle); the rest are intermediates. Initial guess: holding
    position."""
    p, model = vehicle.params, vehicle.energy_model
    ops = leg_ops(m, vehicle)
    rest = rest_at_leg_ends(vehicle)
    wind = vehicle.wind.vector
    rest_normal = (math.cos(rest.phi_rad) * math.sin(rest.theta_rad), -math.sin(rest.phi_rad),
                   math.cos(rest.phi_rad) * math.cos(rest.theta_rad))
    n = disc_normal(m, x.ang)
    normal = (m.Intermediate(n[0]), m.Intermediate(n[1]), _variable_for(m, n[2], rest_normal[2]))
    air = tuple(m.Intermediate(x.vel[k] - wind[k]) for k in range(3))
    rotors = RotorFlightState(omega=x.w, omega_dot=x.wd, disc_normal=normal, air_velocity=air)
    hold = RotorFlightState((rest.omega_radps,) * 4, (0.0,) * 4, rest_normal, tuple(-w for w in wind))
    guesses = model.motor_currents_function(p, MATH)(hold)
    currents = tuple(_variable_for(m, i, guess) for i, guess in zip(model.motor_currents_function(p, ops)(rotors),
                                                                   guesses))
    return FlightState(rotors, currents)


#: How fast (m/s) a realistic leg may drift back along its line. Zero would make the bound active where the leg
#: starts and ends at rest, which IPOPT handles badly (a 30 m leg at 5 m/s went from 44 iterations to past 400).
BACKWARD_MPS = 0.1


def _variable_for(m: GEKKO, expression: Any, guess: float) -> GKVariable:
    """A variable equal to ``expression`` at every time point, starting at ``guess``: a quantity to be bounded."""
    v = m.Var(value=guess)
    m.Equation(v == expression)
    return v


def leg_ops(m: GEKKO, vehicle: Vehicle) -> MathOps:
    """The realistic model's operations on the leg's GEKKO expressions (``gekko_models.realistic.gekko_ops``), the
    induced velocities unknowns of the problem starting at the hover value ``sqrt(T / (2 rho A))`` of holding
    position."""
    p, omega = vehicle.params, rest_at_leg_ends(vehicle).omega_radps
    return gekko_ops(m, inflow_guess_mps=omega * math.sqrt(p.k_b / (2.0 * p.air_density * p.rotor_area)))


def add_body_drag(m: GEKKO, vehicle: Vehicle, flight: FlightState) -> tuple[Any, Any, Any]:
    """The drag term of eq. 1 with the realistic model, ``D = -1/2 rho f |v_air| v_air`` (N, world frame) relative
    to the air (``gekko_models.realistic.body_drag_N``; the paper's eq. 1 has none)."""
    return vehicle.energy_model.body_drag(vehicle.params, flight.rotors.air_velocity, leg_ops(m, vehicle))


def add_bounds(m: GEKKO, vehicle: Vehicle, p0: np.ndarray, p1: np.ndarray, x: LegVariables,
               forces: ThrustAndTorques, settings: LegSettings, flight: FlightState | None = None) -> None:
    """The bounds of eq. 12: |phi|, |theta| <= ``angle_max``, |psi_dot| <= ``yaw_rate_max``,
    0 <= omega_j <= ``omega_bound``, 0 <= T_b <= ``thrust_max`` and |tau_k| <= ``torque_max``; plus departure 2,
    the altitude band |z - z_leg| <= ``altitude_band`` around the heights of ``p0`` and ``p1``.

    The torque bound becomes constraints only when the thrust bound does not already imply it (for each torque
    the largest value is ``l T_max`` or ``k_tau / k_b T_max``).

    With the realistic model (``flight``, :func:`add_flight_state`) the vehicle's limits instead of eq. 12's
    rotor-speed and thrust numbers (``Vehicle.rotor_speed_limit``, ``Vehicle.thrust_limit``: the motor speed limit
    ``omega_max``), and also the autopilot's lean limit ``cos phi cos theta >= cos max_tilt_deg`` (the tilt of
    the disc normal); with a plain ESC motor currents >= 0: no rotor slows down faster than it coasts (the ESC
    cannot brake it), so no braking can be booked as free; and departure 3, the corridor: the leg stays within
    ``altitude_band`` of its straight line across the track (horizontally) and along it (before the start, beyond
    the end), and never flies back along it. The paper's models make hovering the cheapest state and their
    optimum keeps to the line without it; with the realistic model flying at the minimum-power speed is cheaper
    than hovering, and a slow leg's optimum leaves the line to loiter (a 30 m leg at 2 m/s flew a loop 7 m to the
    side at 7 m/s; in the corridor, a 37 m leg at 1 m/s flew back and forth along it, 3.7 % below the leg flown
    forward, and took IPOPT past 400 iterations), which is not the leg the mission flies.
    """
    s, p = settings, vehicle.params
    z = x.pos[2]
    z.LOWER, z.UPPER = min(p0[2], p1[2]) - s.altitude_band, max(p0[2], p1[2]) + s.altitude_band
    for v in x.ang[:2]:
        v.LOWER, v.UPPER = -s.angle_max, s.angle_max
    x.rates[2].LOWER, x.rates[2].UPPER = -s.yaw_rate_max, s.yaw_rate_max
    thrust_max = vehicle.thrust_limit(s.thrust_max, s.omega_bound)
    for wj in x.w:
        wj.LOWER, wj.UPPER = 0.0, vehicle.rotor_speed_limit(s.omega_bound)
    forces.Tb.LOWER, forces.Tb.UPPER = 0.0, thrust_max
    implied = max(p.arm_length * thrust_max, p.k_tau / p.k_b * thrust_max)
    if implied > s.torque_max:
        for tau in (forces.tau_x, forces.tau_y, forces.tau_z):
            m.Equation(tau <= s.torque_max)
            m.Equation(tau >= -s.torque_max)
    if flight is None:
        return
    flight.rotors.disc_normal[2].LOWER = math.cos(math.radians(p.max_tilt_deg))
    if not p.regenerative_esc:
        for i in flight.currents:
            i.LOWER = 0.0
    track = p1[:2] - p0[:2]
    length = float(np.hypot(*track))
    ux, uy = (float(track[0]) / length, float(track[1]) / length) if length > 0 else (1.0, 0.0)   # vertical: a square
    dx, dy = x.pos[0] - float(p0[0]), x.pos[1] - float(p0[1])
    along = _variable_for(m, ux * dx + uy * dy, 0.0)
    across = _variable_for(m, uy * dx - ux * dy, 0.0)
    along.LOWER, along.UPPER = -s.altitude_band, length + s.altitude_band
    across.LOWER, across.UPPER = -s.altitude_band, s.altitude_band
    if length > 0:
        progress = _variable_for(m, ux * x.vel[0] + uy * x.vel[1], 0.0)
        progress.LOWER = -BACKWARD_MPS


def add_rigid_body_dynamics(m: GEKKO, p: QuadrotorParams, x: LegVariables, forces: ThrustAndTorques,
                            flight: FlightState | None = None, drag: Sequence[Any] | None = None) -> None:
    """The Newton-Euler equations of eq. 1 in the form of eq. 11, as first-order equations in normalised time
    (each d/ds = t_f d/dt); the position integrates the velocity and the Euler angles their rates:

    * m x_ddot = (cos phi sin theta cos psi + sin phi sin psi) T_b,
      m y_ddot = (cos phi sin theta sin psi - sin phi cos psi) T_b, m z_ddot = cos phi cos theta T_b - m g
      (:func:`disc_normal`); with the realistic model plus the body ``drag`` of :func:`add_body_drag`, and the
      disc normal taken from ``flight`` (computed once);
    * I_x phi_ddot = (I_y - I_z) theta_dot psi_dot + tau_x (eq. 11 prints ``theta_dot psi``: a dropped dot),
      I_y theta_ddot = (I_z - I_x) phi_dot psi_dot + tau_y, I_z psi_ddot = (I_x - I_y) phi_dot theta_dot + tau_z.
    """
    tf, mass, Tb = x.tf, p.mass, forces.Tb
    m.Equations([x.pos[k].dt() == tf * x.vel[k] for k in range(3)])
    if flight is None:
        n = disc_normal(m, x.ang)
        m.Equation(mass * x.vel[0].dt() == tf * n[0] * Tb)   # eq. 11
        m.Equation(mass * x.vel[1].dt() == tf * n[1] * Tb)
        m.Equation(mass * x.vel[2].dt() == tf * (n[2] * Tb - mass * p.gravity))
    else:
        n = flight.rotors.disc_normal
        m.Equation(mass * x.vel[0].dt() == tf * (n[0] * Tb + drag[0]))   # eq. 1 with body drag
        m.Equation(mass * x.vel[1].dt() == tf * (n[1] * Tb + drag[1]))
        m.Equation(mass * x.vel[2].dt() == tf * (n[2] * Tb - mass * p.gravity + drag[2]))
    m.Equations([x.ang[k].dt() == tf * x.rates[k] for k in range(3)])
    moments = euler_moments(p.Ix, p.Iy, p.Iz, x.rates, (forces.tau_x, forces.tau_y, forces.tau_z))   # eq. 11
    m.Equations([inertia * rate.dt() == tf * moment for inertia, rate, moment in zip((p.Ix, p.Iy, p.Iz), x.rates,
                                                                                     moments)])


def add_rotor_dynamics(m: GEKKO, x: LegVariables) -> None:
    """The rotor speeds integrate the manipulated accelerations, d omega_j / dt = omega_dot_j, so the
    J omega_dot term of eq. 9 is the optimised input itself."""
    m.Equations([x.w[j].dt() == x.tf * x.wd[j] for j in range(4)])


def add_rotor_energy(m: GEKKO, vehicle: Vehicle, x: LegVariables, flight: FlightState | None = None) -> GK_Intermediate:
    """The energy of eq. 9 as the state E with E_dot = sum_j P(omega_j, omega_dot_j), P the rotor power of
    the vehicle's energy model (for PAPER eq. 9's ``(J omega_dot + k_tau omega^2 + D_v omega) omega / f_r``); with
    the realistic model (``flight``) E_dot is the vehicle's battery power in the flight state, from the motor
    currents of :func:`add_flight_state` (``flight_power_function``). Returns the total power (W)."""
    p, model = vehicle.params, vehicle.energy_model
    if flight is None:
        rotor = model.rotor_power_function(p)
        power = m.Intermediate(sum(rotor(x.w[j], x.wd[j]) for j in range(4)))                 # eq. 9
    else:
        vehicle_power = model.flight_power_function(p, leg_ops(m, vehicle))
        power = m.Intermediate(vehicle_power(flight.rotors, flight.currents))
    m.Equation(x.E.dt() == x.tf * power)
    return power


def add_boundary_conditions(m: GEKKO, p: QuadrotorParams, x: LegVariables, p1: np.ndarray,
                            rest: RestState | None = None) -> None:
    """Eq. 13 at t_f: at ``p1``, at rest and level, yaw zero; plus departure 1, the rotors back at the hover speed
    (where every leg starts). ``fix_final`` also pins each derivative at the last node (BYU-PRISM/GEKKO#59).
    ``rest``: the attitude and rotor speed of holding position in a wind (:func:`rest_at_leg_ends`) in place of
    level flight at the hover speed."""
    attitude = (0.0, 0.0, 0.0) if rest is None else (rest.phi_rad, rest.theta_rad, 0.0)
    omega_end = p.hover_omega if rest is None else rest.omega_radps
    ends = ([(x.pos[k], p1[k]) for k in range(3)] + [(v, 0.0) for v in x.vel]
            + [(v, a) for v, a in zip(x.ang, attitude)] + [(v, 0.0) for v in x.rates]
            + [(wj, omega_end) for wj in x.w])
    for v, target in ends:
        m.fix_final(v, target)


def set_objective(m: GEKKO, final: GKParameter, E: GKVariable) -> None:
    """Eq. 10: minimise the energy E(t_f), as ``final * E`` summed over the horizon (:func:`final_point_mask`)."""
    m.Minimize(final * E)


def set_solver_options(m: GEKKO, settings: LegSettings) -> None:
    """Dynamic optimisation (IMODE 6) by orthogonal collocation with ``settings.collocation`` points per interval,
    the rotor accelerations linear between time points (MV_TYPE 1, see the module docstring), solved by IPOPT
    (SOLVER 3) within ``max_iter`` iterations to tolerance ``tol``."""
    m.options.IMODE = 6
    m.options.SOLVER = 3
    m.options.NODES = settings.collocation
    m.options.MV_TYPE = 1
    m.options.MAX_ITER = settings.max_iter
    m.options.OTOL = settings.tol
    m.options.RTOL = settings.tol


def build_leg_model(vehicle: Vehicle, p0: np.ndarray, p1: np.ndarray, T: float, settings: LegSettings,
                    *, warm: bool = True) -> tuple[GEKKO, LegVariables, GK_Intermediate]:
    """The whole leg problem of ``vehicle`` from rest at ``p0`` to rest at ``p1`` in ``T`` seconds (eq. 1-4, 9-13),
    ready to solve: the model, its variables and the total power of eq. 9. The model's folder is removed if
    building fails; after a solve the caller removes it (:func:`remove_model`)."""
    p, realistic = vehicle.params, vehicle.flight_state
    if realistic:
        realistic_constants(p)   # names a parameter the vehicle file lacks, before GEKKO starts
    m = new_leg_model(settings)
    try:
        final = final_point_mask(m)   # first: GEKKO's parameter p1 (the order of the calls fixes the model)
        x = add_states(m, vehicle, p0, p1, T, settings, warm=warm)
        forces = add_thrust_and_torques(m, p, x.w)
        flight = add_flight_state(m, vehicle, x) if realistic else None
        add_bounds(m, vehicle, p0, p1, x, forces, settings, flight)
        drag = add_body_drag(m, vehicle, flight) if realistic else None
        add_rigid_body_dynamics(m, p, x, forces, flight, drag)
        add_rotor_dynamics(m, x)
        power = add_rotor_energy(m, vehicle, x, flight)
        add_boundary_conditions(m, p, x, p1, rest_at_leg_ends(vehicle) if realistic else None)
        set_objective(m, final, x.E)
        set_solver_options(m, settings)
    except BaseException:
        remove_model(m)
        raise
    return m, x, power


def remove_model(m: GEKKO) -> None:
    """Remove a model's temporary folder, also after a failed solve."""
    try:
        m.cleanup()
    except Exception:
        pass
    shutil.rmtree(getattr(m, "_path", ""), ignore_errors=True)
