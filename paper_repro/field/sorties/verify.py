"""Verification by the full simulation (``simulate_mission``: the closed-loop 6-DOF flight and the battery):
every sortie a plan reports is flown, and so is every plot that the cheap estimate rejects alone, before the
plot is reported unreachable."""
from __future__ import annotations

from typing import Iterable

import networkx as nx

from gekko_models.validation import InputError

from paper_repro.field.sorties.estimate import estimate_end_soc, tour_legs
from paper_repro.field.sorties.types import FlightSpec
from paper_repro.pipeline.map import MissionMap
from paper_repro.pipeline.simulation import MissionResult
from paper_repro.timing import stage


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
