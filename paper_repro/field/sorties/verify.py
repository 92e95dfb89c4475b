"""Verification by the full simulation (``simulate_mission``: the closed-loop 6-DOF flight and the battery):
every sortie a plan reports is flown (once, :class:`SortieFlights`), and so is every plot that the cheap estimate
rejects alone, before the plot is reported unreachable. The single flight of a whole tour (:func:`single_flight`)
is not flown where a bound already shows that no pack can fly it (:func:`single_flight_bound`)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import networkx as nx

from gekko_models import Vehicle, hover_power
from gekko_models.realistic import leg_energy_floor_J

from paper_repro.errors import InputError
from paper_repro.field.sorties.estimate import estimate_end_soc, tour_legs
from paper_repro.field.sorties.types import FlightSpec
from paper_repro.pipeline.map import MissionMap
from paper_repro.pipeline.simulation import MissionResult
from paper_repro.timing import stage


# A closed tour "cannot be flown on one pack" when a lower bound on its eq. 14 energy is this many times what the
# pack can deliver at most (the simulated energy of a flight was within 0.3 % of its eq. 14 energy on the fields
# planned so far; the factor leaves room for any model difference).
SURE_INFEASIBLE_FACTOR = 2.0


@dataclass(frozen=True)
class SingleFlightBound:
    """Whether one pack can fly a closed tour, bounded without a simulation (:func:`single_flight_bound`): any
    tour costs at least ``tour_min_J``; the pack delivers at most ``deliverable_J`` above the reserve."""
    tour_min_J: float
    deliverable_J: float
    factor: float = SURE_INFEASIBLE_FACTOR

    @property
    def infeasible(self) -> bool:
        """True when the tour's least energy exceeds ``factor`` times the most the pack delivers."""
        return self.tour_min_J > self.factor * self.deliverable_J


def single_flight_bound(graph: nx.DiGraph, start: str, plots: Sequence[str], spec: FlightSpec,
                        soc0: float) -> SingleFlightBound | None:
    """Bounds on a closed tour S -> ``plots`` -> S on the first pack (at ``soc0``), with room to spare: every node
    is entered once, by a leg no cheaper than its cheapest in-leg in ``graph`` (eq. 14 ``cost_J``), and every plot
    is held over (hover power), so a tour costs at least the sum of those (the autopilot's climbs left out); a pack
    can deliver at most its charge above the reserve at the highest voltage the model reaches, E0 + A (the
    polarisation, the exponential zone's decay and the ohmic drop only lower it during a discharge). None when a
    node has no in-leg (no tour, nothing to bound)."""
    entering = 0.0
    for v in (start, *plots):
        costs = [d["cost_J"] for _, _, d in graph.in_edges(v, data=True)]
        if not costs:
            return None
        entering += min(costs)
    return SingleFlightBound(entering + len(plots) * spec.hold_leg()[0], deliverable_J(spec, soc0))


def deliverable_J(spec: FlightSpec, soc0: float) -> float:
    """The most a pack at ``soc0`` can deliver above the reserve: its charge above the reserve at the highest voltage
    the model reaches, E0 + A (:func:`single_flight_bound`)."""
    b = spec.battery
    return max(0.0, soc0 - spec.reserve) * b.capacity_Ah * 3600.0 * (b.E0 + b.A)


def check_reachable_at_limits(mission: MissionMap, spec: FlightSpec) -> None:
    """Before any leg is solved, with the optimal profile's limits (``spec.settings.limits``): InputError naming the
    first plot (listed order) that no fresh pack can fly S -> plot -> S for even at the fastest the limits allow
    (the legs' shortest durations at the least power of any steady flight, ``energy_floor_W``, plus the hold)."""
    limits = spec.settings.limits
    if limits is None:
        return
    s, most = mission.start, deliverable_J(spec, 1.0)
    floor = energy_floor_W(spec.vehicle)
    for pid in mission.listed_order:
        p = mission.point(pid)
        t = spec.settings.base_duration_s(s.position, p.position) + spec.settings.base_duration_s(p.position,
                                                                                                   s.position)
        least = floor * t + spec.hold_leg()[0]
        if least > most:
            raise InputError(f"plot {pid}: no fresh pack can fly there and back within the flight limits (at most "
                             f"{limits.speed_max_mps:g} m/s and {limits.accel_max_mps2:g} m/s^2, --max-speed and "
                             f"--max-accel): at least {t:.0f} s of flight and {least / 1e3:.1f} kJ, more than the "
                             f"{most / 1e3:.1f} kJ the pack delivers above the {100 * spec.reserve:g} % reserve")


def energy_floor_W(vehicle: Vehicle) -> float:
    """The least power of any steady flight of ``vehicle``: the realistic model's least level-flight power, the
    paper's models' hover power."""
    p = vehicle.params
    if vehicle.flight_state:
        return leg_energy_floor_J(p, 0.0, 1.0)
    return hover_power(p, vehicle.energy_model)


class SortieFlights:
    """Full simulations of sorties (:meth:`FlightSpec.fly`), once per (plots, start SoC); the same plots from another
    SoC re-run only the battery on the flight already simulated."""

    def __init__(self, mission: MissionMap, spec: FlightSpec):
        self.mission, self.spec = mission, spec
        self.flown: dict[tuple[tuple[str, ...], float], MissionResult] = {}

    def fly(self, plots: Sequence[str], s0: float) -> MissionResult:
        plots = tuple(plots)
        key = (plots, s0)
        if key not in self.flown:
            with stage("verification flights"):
                other = next((r for (p, _), r in self.flown.items() if p == plots), None)
                self.flown[key] = (self.spec.fly(self.mission, plots, s0) if other is None
                                   else self.spec.on_pack(other.flight, len(plots), s0))
        return self.flown[key]


@dataclass(frozen=True)
class SingleFlight:
    """Whether the whole tour flies on the first pack (``SortiePlan``'s ``single_flight_*`` fields): decided by
    :func:`single_flight_bound` (``bound``: its numbers, the rest NaN), by the full simulation (``result``), or by
    the estimate (neither)."""
    feasible: bool
    end_soc: float
    cutoff_s: float | None
    energy_J: float
    bound: tuple[float, float, float] | None = None
    result: MissionResult | None = None

    def plan_fields(self) -> dict:
        """The ``SortiePlan`` fields of the check."""
        return dict(feasible_single_flight=self.feasible, single_flight_end_soc=self.end_soc,
                    single_flight_cutoff_s=self.cutoff_s, single_flight_energy_J=self.energy_J,
                    single_flight_bound=self.bound)


def single_flight(graph: nx.DiGraph, plots: Sequence[str], flights: SortieFlights, soc0: float) -> SingleFlight:
    """The tour over ``plots`` on the first pack (at ``soc0``): not flown where :func:`single_flight_bound` shows no
    tour of them fits one pack, else flown by the full simulation."""
    spec = flights.spec
    bound = single_flight_bound(graph, flights.mission.start.id, plots, spec, soc0)
    if bound is not None and bound.infeasible:
        return SingleFlight(False, math.nan, None, math.nan, (bound.tour_min_J, bound.deliverable_J, bound.factor))
    res = flights.fly(plots, soc0)
    return SingleFlight(spec.within_limits(res), res.final_soc, res.cutoff_time_s, res.flight.electric_energy_J,
                        result=res)


def unreachable(mission: MissionMap, plot: str, spec: FlightSpec, res: MissionResult | None = None) -> InputError:
    """The error for a plot that a fresh pack cannot fly S -> plot -> S for (``res``: that simulated flight; None:
    the estimate said so, nothing was flown)."""
    s = mission.start.id
    pack = f"{spec.battery.name}, {spec.battery.capacity_Ah:g} Ah"
    why = f"({pack}, estimate)" if res is None else f"({pack}): {spec.why_not(res)}"
    return InputError(f"plot {plot}: {s} -> {plot} -> {s} is infeasible even on a full battery {why}")


def check_reachable(mission: MissionMap, graph: nx.DiGraph, spec: FlightSpec) -> None:
    """InputError naming the first plot (listed order) that no fresh pack can fly S -> plot -> S for: rejected by
    the estimate and confirmed by the full simulation. ``graph`` needs the legs to and from the start."""
    s = mission.start.id
    for p in mission.listed_order:
        if estimate_end_soc(spec.battery, tour_legs(graph, s, (p,), mission, spec), 1.0,
                            spec.reserve)[0, 1] >= spec.reserve:
            continue
        with stage("verification flights"):
            res = spec.fly(mission, (p,), 1.0)
        if not spec.within_limits(res):
            raise unreachable(mission, p, spec, res)
