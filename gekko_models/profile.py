"""The flight profile of the paper's Module 3: cruise speed V_k and acceleration fraction pt (Tables 2, 5, 8); and
the autopilot's limits that bound a leg flown at its own optimal duration (:class:`FlightLimits`)."""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from .validation import InputError

# Fastest V_k accepted (m/s): beyond any multirotor (racing quadrotors reach about 50 m/s); a larger number is a
# typo or a wrong unit, whose legs would last microseconds and fail in the solver.
MAX_SPEED_MPS = 100.0


@dataclass(frozen=True)
class FlightProfile:
    """Cruise speed ``speed_mps`` (V_k) and acceleration fraction ``pt`` of the trapezoid (eq. 15-19), validated
    here and nowhere else."""

    speed_mps: float
    pt: float = 0.3

    def __post_init__(self) -> None:
        if not (_real(self.speed_mps) and 0 < self.speed_mps <= MAX_SPEED_MPS):
            raise InputError(f"speed must be > 0 m/s and at most {MAX_SPEED_MPS:g} m/s, got {self.speed_mps!r}")
        if not (_real(self.pt) and 0 < self.pt <= 0.5):
            raise InputError(f"pt must be in (0, 0.5] (a fraction of the leg duration), got {self.pt!r}")

    def leg_duration_s(self, distance_m):
        """Leg duration T = d / (V_k (1 - pt)) of the trapezoidal profile (eq. 16-19); works on arrays."""
        return trapezoid_duration(distance_m, self.speed_mps, self.pt)


def _real(x) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, bool) and math.isfinite(x)


def trapezoid_duration(distance: float, speed: float, pt: float) -> float:
    """Leg duration T = d / (V_k (1 - pt)) of the trapezoidal profile (eq. 16-19)."""
    return distance / (speed * (1.0 - pt))


@dataclass(frozen=True)
class FlightLimits:
    """What the autopilot will fly of a leg's trapezoid (eq. 15-19 at the leg's own duration): the most horizontal
    speed ``speed_max_mps`` (PX4 ``MPC_XY_VEL_MAX``, ArduCopter ``WPNAV_SPEED``) and acceleration
    ``accel_max_mps2`` (PX4 ``MPC_ACC_HOR``, ArduCopter ``WPNAV_ACCEL``), and the most vertical speed up and down
    (PX4 ``MPC_Z_V_AUTO_UP/DN``, ArduCopter ``WPNAV_SPEED_UP/DN``). A leg is flown no faster than
    :meth:`shortest_duration_s`; the leg problem's free final time starts there (``LegSettings.limits``)."""

    speed_max_mps: float
    accel_max_mps2: float
    climb_max_mps: float
    descent_max_mps: float

    def __post_init__(self) -> None:
        for name, value in (("horizontal speed limit", self.speed_max_mps),
                            ("horizontal acceleration limit", self.accel_max_mps2),
                            ("climb speed limit", self.climb_max_mps), ("descent speed limit", self.descent_max_mps)):
            if not (_real(value) and 0 < value <= MAX_SPEED_MPS):
                raise InputError(f"{name} must be > 0 and at most {MAX_SPEED_MPS:g}, got {value!r}")

    def shortest_duration_s(self, horizontal_m: float, climb_m: float, pt: float) -> float:
        """The shortest trapezoid (acceleration fraction ``pt``) of a straight leg ``horizontal_m`` across and
        ``climb_m`` up (< 0: down) within every limit: T >= d_h / (V_max (1 - pt)) and |dz| / (V_z (1 - pt)) for
        the cruise speed, and T >= sqrt(d_h / (A_max pt (1 - pt))) for the acceleration d_h / (pt (1 - pt) T^2)."""
        vz = self.climb_max_mps if climb_m > 0 else self.descent_max_mps
        return max(horizontal_m / (self.speed_max_mps * (1.0 - pt)), abs(climb_m) / (vz * (1.0 - pt)),
                   math.sqrt(horizontal_m / (self.accel_max_mps2 * pt * (1.0 - pt))))
