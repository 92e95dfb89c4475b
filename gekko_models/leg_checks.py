"""What every backend of the leg problem shares (:mod:`gekko_models.leg`'s GEKKO, :mod:`gekko_models.casadi_leg`):
the :class:`LegSolution` it returns, the feasibility check of eq. 12 before a solve (:func:`check_feasible`) and the
physical checks of an answer (:func:`unphysical_energy`, :func:`off_end_or_bounds`)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .energy_models import hover_power
from .leg_model import LegSettings
from .realistic import check_leg_flight, leg_energy_floor_J
from .validation import InputError
from .vehicle import Vehicle


@dataclass(frozen=True)
class LegSolution:
    """Result of one leg solve. Arrays are sampled on the solver's time grid (seconds)."""

    energy_J: float
    duration_s: float
    status: str
    solver: str
    solve_s: float
    retried: bool
    t: np.ndarray = field(repr=False)
    position: np.ndarray = field(repr=False)        # (3, n)
    attitude: np.ndarray = field(repr=False)        # (3, n) phi, theta, psi
    omega: np.ndarray = field(repr=False)           # (4, n) rotor speeds
    power_W: np.ndarray = field(repr=False)         # (n,) total power of eq. 9

    @property
    def mean_power_W(self) -> float:
        return self.energy_J / self.duration_s


# A rest-to-rest leg's mean vertical thrust is m g whatever its climb (the vertical momentum is zero at both
# ends), and the rotor power of the paper's models grows with thrust (convexly: eq. 9's k_tau w^3), so no leg can
# cost less than hovering for its duration. The solves of the paper's maps sat 1.3e-5 and more above that bound
# (1744 cached legs, collocation 3); an answer more than this fraction below it is a solver artefact, not a result.
HOVER_BOUND_RTOL = 1e-3

def check_feasible(vehicle: Vehicle, p0: np.ndarray, p1: np.ndarray, T: float, s: LegSettings, name: str) -> None:
    """InputError naming leg ``name`` when eq. 12 makes it infeasible before any solve (hover thrust above the bound,
    a climb or track the limits cannot fly in ``T``); shared by every backend of the leg problem."""
    p, thrust_max = vehicle.params, vehicle.thrust_limit(s.thrust_max, s.omega_bound)
    if p.mass * p.gravity >= thrust_max:
        raise InputError(f"{name}: hover thrust {p.mass * p.gravity:.2f} N exceeds the eq. 12 bound T_b <= {thrust_max} N")
    if min(thrust_max, 4 * p.k_b * vehicle.rotor_speed_limit(s.omega_bound)**2) <= p.mass * p.gravity:
        raise InputError(f"{name}: the eq. 12 rotor-speed bound cannot lift the vehicle")
    # Bang-bang vertical motion bounds the climb reachable in T: accelerate up with (T_max/m - g), brake with g.
    # A free final time may stretch the leg to tf_bounds[1] T.
    horizon = s.tf_bounds[1] * T if s.free_time else T
    if vehicle.flight_state:   # the vehicle's tilt and motor limits, at the slowest mean speed
        check_leg_flight(vehicle, p0, p1, horizon, name)
    a_up, a_dn = thrust_max / p.mass - p.gravity, p.gravity
    reach = 0.5 * horizon**2 * a_up * a_dn / (a_up + a_dn)
    dz = abs(p1[2] - p0[2])
    if dz > reach:
        raise InputError(f"{name}: climb of {dz:.2f} m in {horizon:.2f} s is infeasible under eq. 12 "
                         f"(max {reach:.2f} m)")
    if min(p0[2], p1[2]) - s.altitude_band <= 0:
        raise InputError(f"{name}: altitude band reaches the ground (z = {min(p0[2], p1[2]):.2f} m)")


END_TOL_M = 1e-3        # eq. 13 at t_f holds to the solver's tolerance; more than a millimetre off is a failed solve


def off_end_or_bounds(end: np.ndarray, target: np.ndarray, omega: np.ndarray, s: LegSettings) -> str | None:
    """Why a solution misses eq. 13's end position or leaves eq. 12's rotor-speed bounds, or None."""
    miss = float(np.linalg.norm(end - target))
    if not miss <= END_TOL_M:
        return f"end position {miss:.3g} m from the waypoint (eq. 13 tolerance {END_TOL_M} m)"
    lo, hi = float(np.min(omega)), float(np.max(omega))
    if not (lo >= -1e-6 * s.omega_bound and hi <= s.omega_bound * (1 + 1e-6)):
        return f"rotor speeds {lo:.4g}..{hi:.4g} rad/s leave the eq. 12 bounds [0, {s.omega_bound:g}]"
    return None


def unphysical_energy(vehicle: Vehicle, energy_J: float, duration_s: float,
                      climb_m: float | None = None) -> str | None:
    """Why a leg answer of ``energy_J`` over ``duration_s`` of ``vehicle`` cannot be right, or None: not finite
    or, for the models whose power depends on the rotor speeds only, below the hover bound of
    :data:`HOVER_BOUND_RTOL`. (With the flight state, forward flight can need less power than hover: there a level
    or climbing leg, ``climb_m`` >= 0, must cost at least its duration at the least power of steady level flight,
    ``realistic.leg_energy_floor_J``, within the same tolerance, and any leg of a vehicle that cannot recharge more
    than nothing.)"""
    if not (math.isfinite(energy_J) and math.isfinite(duration_s) and duration_s > 0):
        return f"energy {energy_J!r} J over {duration_s!r} s is not a finite answer"
    p = vehicle.params
    if vehicle.flight_state:
        if energy_J <= 0 and not p.regenerative_esc:
            return f"energy {energy_J:.6g} J is not positive, and the vehicle cannot recharge in flight"
        floor = 0.0 if climb_m is None else leg_energy_floor_J(p, climb_m, duration_s)
        if energy_J < (1.0 - HOVER_BOUND_RTOL) * floor:
            return (f"energy {energy_J:.6g} J is below the least power of steady level flight for the leg's "
                    f"{duration_s:.4g} s ({floor:.6g} J): not a physical answer")
        return None
    power = hover_power(p, vehicle.energy_model)
    if energy_J < (1.0 - HOVER_BOUND_RTOL) * power * duration_s:
        return (f"energy {energy_J:.6g} J is below hovering for the leg's {duration_s:.4g} s "
                f"({power:.1f} W x {duration_s:.4g} s = {power * duration_s:.6g} J): not a physical answer")
    return None
