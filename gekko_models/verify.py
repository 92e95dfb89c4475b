"""Independent check of a leg solution: re-integrate its rotor speeds through the rigid-body dynamics.

The collocation solution of :func:`gekko_models.leg.solve_leg` satisfies the dynamics only at GEKKO's nodes. Here
the optimal rotor speeds omega_j(t) are interpolated between the time points and flown open loop with
``scipy.integrate.solve_ivp`` from rest at the leg's start, through the same model as the leg problem: thrust
``k_b w^2`` per rotor (eq. 3-4), torques ``tau_x = l (T4 - T3)``, ``tau_y = l (T1 - T2)``,
``tau_z = k_tau (w3^2 + w4^2 - w1^2 - w2^2)`` (eq. 2, yaw from rotor drag), translational eq. 1 and rotational
eq. 11 with the dropped dot restored (``(I_y - I_z) theta_dot psi_dot``). The energy is integrated along the same
interpolated speeds (eq. 9 or the chosen energy model), so it is checked against the collocation energy on equal
terms. With the realistic model the flight has eq. 1's body drag relative to the air and the power of the flight
state, from holding position in the wind at the start to holding position at the end.

Interpolation: by default the C1 piecewise quadratic that starts from rest, which is exactly the collocation's
rotor-speed curve when GEKKO holds the rotor acceleration linear between time points (``MV_TYPE = 1``): then the
speeds are quadratic on each interval and w_{i+1} - w_i = h (wd_i + wd_{i+1}) / 2. 'linear' (piecewise-constant
acceleration) matches NODES = 2. A not-a-knot cubic spline through the same points is not offered: it moves the
torque balance between the points and the open-loop flight ends tens of metres off.

Open loop, the attitude is a double integrator driven by small torque differences: a relative error of 1e-5 in
one rotor speed tilts the vehicle by 5e-3 rad and the position error grows like t^3 (0.3 m at the end of a 6 m
leg). The end-state errors therefore measure the discretisation error of the collocation and expose a corrupted
solution; they do not shrink with the integrator tolerance. Measured on the 6 m level leg at 1 m/s (8.6 s): 0.16 m,
0.06 m/s and 1.5e-3 rad for NODES 3 on 21 uniform points, 0.04 m, 0.015 m/s and 4e-4 rad for NODES 5 on 21 graded
points, the energy within 2.5e-5 of the collocation's. :class:`Reintegration` also reports the attitude drift
along the whole leg.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import PPoly

from .leg_model import rest_at_leg_ends
from .params import QuadrotorParams
from .realistic import MATH, RotorFlightState, body_drag_N, realistic_constants
from .rigid_body import RigidBody, body_z_axis, make_rigid_body
from .validation import InputError
from .vehicle import Vehicle

if TYPE_CHECKING:
    from .leg_checks import LegSolution

INTERPOLATIONS = ("quadratic", "linear")


@dataclass(frozen=True)
class Reintegration:
    """End-state errors and energies of a re-integrated leg (position, velocity, Euler angles at t_f)."""

    position_error_m: float        # |r(t_f) - end|
    velocity_error_mps: float      # |v(t_f)| (the leg ends at rest)
    attitude_error_rad: float      # max |phi|, |theta|, |psi| at t_f from the end's (level or leaning into the wind)
    attitude_drift_rad: float      # max over the time points of |attitude - the solution's attitude|
    energy_J: float                # integral of the rotor power along the interpolated rotor speeds
    collocation_energy_J: float    # the solution's own energy

    @property
    def energy_rel_error(self) -> float:
        """(re-integrated - collocation) / collocation energy."""
        return (self.energy_J - self.collocation_energy_J) / self.collocation_energy_J


def reintegrate_leg(vehicle: Vehicle, solution: LegSolution, start: Sequence[float], end: Sequence[float], *,
                    interpolation: str = "quadratic", rtol: float = 1e-10, atol: float = 1e-10) -> Reintegration:
    """Fly ``solution.omega`` (shape (4, n) on ``solution.t``) open loop from rest at ``start`` and compare the
    state at ``solution.t[-1]`` with rest at ``end``, the attitude on the way with ``solution.attitude`` and the
    energy with ``solution.energy_J``; ``vehicle`` must be the one the leg was solved for. With the
    realistic model the flight has eq. 1's body drag relative to the air and the power of the flight state
    (``flight_power_function``), and "rest" is holding position in the wind (``leg_model.rest_at_leg_ends``).

    ``interpolation`` is 'quadratic' (C1, starting from rest: linear rotor acceleration, the collocation's own
    curve) or 'linear' (piecewise-constant rotor acceleration). The interpolant is smooth between time points, so
    each interval is integrated on its own and the state carried over. Raises :class:`InputError` for an unknown
    interpolation or arrays of the wrong shape.
    """
    if interpolation not in INTERPOLATIONS:
        raise InputError(f"interpolation must be one of {', '.join(INTERPOLATIONS)}, got {interpolation!r}")
    t = np.asarray(solution.t, float)
    omega = np.asarray(solution.omega, float)
    if omega.shape != (4, t.size) or t.size < 2 or np.any(np.diff(t) <= 0):
        raise InputError(f"solution: omega must have shape (4, {t.size}) on increasing times, got {omega.shape}")
    rotors = (_quadratic if interpolation == "quadratic" else _linear)(t, omega)
    rates = rotors.derivative()
    p, model = vehicle.params, vehicle.energy_model
    rest = rest_at_leg_ends(vehicle)
    body = make_rigid_body(p)
    if vehicle.flight_state:
        power, c, air = model.flight_power_function(p, MATH), realistic_constants(p), vehicle.wind.vector

        def rhs(time: float, s: np.ndarray) -> np.ndarray:
            w, wd = rotors(time), rates(time)
            v_air = tuple(float(s[3 + k] - air[k]) for k in range(3))
            state = RotorFlightState(tuple(map(float, w)), tuple(map(float, wd)), _disc_normal(s), v_air)
            return np.append(_rigid_body_rhs(p, body, s[:12], w, body_drag_N(c, v_air, MATH)), power(state))
    else:
        power = model.rotor_power_function(p)    # the one place the energy model is evaluated

        def rhs(time: float, s: np.ndarray) -> np.ndarray:
            w, wd = rotors(time), rates(time)
            return np.append(_rigid_body_rhs(p, body, s[:12], w), np.sum(power(w, wd)))

    state = np.concatenate([np.asarray(start, float), np.zeros(3), [rest.phi_rad, rest.theta_rad, 0.0],
                            np.zeros(4)])
    attitudes = [state[6:9].copy()]
    for t0, t1 in zip(t[:-1], t[1:]):
        sol = solve_ivp(rhs, (t0, t1), state, method="DOP853", rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"re-integration failed on [{t0:.3f}, {t1:.3f}] s: {sol.message}")
        state = sol.y[:, -1]
        attitudes.append(state[6:9].copy())
    drift = np.abs(np.array(attitudes).T - np.asarray(solution.attitude, float))
    return Reintegration(
        position_error_m=float(np.linalg.norm(state[0:3] - np.asarray(end, float))),
        velocity_error_mps=float(np.linalg.norm(state[3:6])),
        attitude_error_rad=float(np.max(np.abs(state[6:9] - (rest.phi_rad, rest.theta_rad, 0.0)))),
        attitude_drift_rad=float(drift.max()),
        energy_J=float(state[12]),
        collocation_energy_J=float(solution.energy_J),
    )


def _quadratic(t: np.ndarray, omega: np.ndarray) -> PPoly:
    """The C1 piecewise-quadratic interpolant that starts from rest (zero rotor acceleration at t = 0): the shape
    of the collocation's rotor speeds when the rotor acceleration is piecewise linear (GEKKO ``MV_TYPE = 1``)."""
    h = np.diff(t)
    wd = np.zeros_like(omega)
    for i, hi in enumerate(h):   # w_{i+1} - w_i = h (wd_i + wd_{i+1}) / 2
        wd[:, i + 1] = 2.0 * (omega[:, i + 1] - omega[:, i]) / hi - wd[:, i]
    return PPoly(np.stack([np.diff(wd, axis=1) / (2.0 * h), wd[:, :-1], omega[:, :-1]]).transpose(0, 2, 1), t)


def _linear(t: np.ndarray, omega: np.ndarray) -> PPoly:
    """Piecewise-linear interpolant of the rotor speeds as a PPoly (so it has a derivative)."""
    slopes = np.diff(omega, axis=1) / np.diff(t)
    return PPoly(np.stack([slopes, omega[:, :-1]]).transpose(0, 2, 1), t)


def _disc_normal(s: np.ndarray) -> tuple[float, float, float]:
    """The body z axis in the world frame at the Euler angles of state ``s`` (eq. 1's thrust direction)."""
    phi, th, psi = (float(a) for a in s[6:9])
    return body_z_axis(math.cos(phi), math.sin(phi), math.cos(th), math.sin(th), math.cos(psi), math.sin(psi))


def _rigid_body_rhs(p: QuadrotorParams, body: RigidBody, s: np.ndarray, w: np.ndarray,
                    drag_N: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """d/dt of (position, velocity, Euler angles, Euler rates) at rotor speeds ``w``: eq. 1-4 and eq. 11, as in
    the leg problem (yaw torque from rotor drag, ``(I_y - I_z) theta_dot psi_dot`` in the roll equation), with
    the body drag force ``drag_N`` (N, world frame; zero in the paper's eq. 1). ``body``: :func:`make_rigid_body`
    of ``p``."""
    _, _, _, vx, vy, vz, _, _, _, dphi, dth, dpsi = s
    T1, T2, T3, T4 = p.k_b * w * w                                   # eq. 3
    Tb = T1 + T2 + T3 + T4                                           # eq. 4
    tau_x, tau_y = p.arm_length * (T4 - T3), p.arm_length * (T1 - T2)   # eq. 2
    tau_z = p.k_tau * (w[2]**2 + w[3]**2 - w[0]**2 - w[1]**2)
    ax, ay, az, aph, ath, aps = body(_disc_normal(s), Tb, (tau_x, tau_y, tau_z), (dphi, dth, dpsi), drag_N)
    return np.array([vx, vy, vz, ax, ay, az, dphi, dth, dpsi, aph, ath, aps])   # eq. 1 (with drag) and eq. 11
