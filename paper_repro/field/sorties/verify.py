"""Verification by the full simulation (``simulate_mission``: the closed-loop 6-DOF flight and the battery):
every sortie a plan reports is flown, and so is every plot that the cheap estimate rejects alone, before the
plot is reported unreachable. The single flight of a whole tour is not flown where a bound already shows that no
pack can fly it (:func:`single_flight_bound`)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

import networkx as nx

from gekko_models.validation import InputError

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
    b = spec.battery
    deliverable = max(0.0, soc0 - spec.reserve) * b.capacity_Ah * 3600.0 * (b.E0 + b.A)
    return SingleFlightBound(entering + len(plots) * spec.hold_leg()[0], deliverable)


class SortieFlights:
    """Full simulations of the segments [i, j) of one plot sequence, each flown as a whole sortie
    (:meth:`FlightSpec.fly`) once per start SoC; the same segment from another SoC re-runs only the battery on
    the flight already simulated."""

    def __init__(self, mission: MissionMap, spec: FlightSpec, plots: Iterable[str]):
        self.mission, self.spec = mission, spec
        self.start, self.plots = mission.start.id, tuple(plots)
        self.flown: dict[tuple[int, int, float], MissionResult] = {}

    def fly(self, i: int, j: int, s0: float) -> MissionResult:
        key = (i, j, s0)
        if key not in self.flown:
            with stage("verification flights"):
                other = next((r for (a, b, _), r in self.flown.items() if (a, b) == (i, j)), None)
                if other is None:
                    self.flown[key] = self.spec.fly(self.mission, self.plots[i:j], s0)
                else:   # the same flight on another pack: only the battery is re-run
                    self.flown[key] = self.spec.on_pack(other.flight, j - i, s0)
        return self.flown[key]


def unreachable(mission: MissionMap, plot: str, spec: FlightSpec, res: MissionResult) -> InputError:
    """The error for a plot that a fresh pack cannot fly S -> plot -> S for (``res``: that simulated flight)."""
    s = mission.start.id
    return InputError(f"plot {plot}: {s} -> {plot} -> {s} is infeasible even on a full battery "
                      f"({spec.battery.name}, {spec.battery.capacity_Ah:g} Ah): {spec.why_not(res)}")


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
