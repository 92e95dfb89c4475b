"""The mean-power surrogate (``costs.surrogate.MeanPowerSurrogate``): the realistic model's legs at their optimal
durations, in still air and in a wind, fitted to a few exact CasADi solves and held to exact solves of legs it did
not see, the field's shortest and longest among them; it refuses a leg outside its range instead of
extrapolating; its durations never undercut what the autopilot flies. Solves are marked slow."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gekko_models import FlightLimits, InputError, LegSettings, Vehicle, Wind
from gekko_models.realistic import REALISTIC

from paper_repro.pipeline.costs import LegCostEngine
from paper_repro.pipeline.costs.surrogate import (TARGET_ERROR, MeanPowerSurrogate, SurrogateDesign,
                                                  SurrogateEngine, _pieces, level_lengths)
from paper_repro.pipeline.map import map_from_dict

PX4 = FlightLimits(12.0, 3.0, 3.0, 1.0)
OPTIMAL = LegSettings(speed=12.0, free_time=True, tf_bounds=(1.0, 4.0), limits=PX4, solver="casadi")


def _field():
    """A start and five plots at one height, legs of 5-150 m in many directions (across the speed-limit kink)."""
    pts = [(5.0, 0.0), (20.0, 15.0), (-40.0, 60.0), (-90.0, -30.0), (60.0, -100.0)]
    return map_from_dict({"name": "spread", "start": {"id": "S", "x": 0.0, "y": 0.0, "z": 10.0},
                          "waypoints": [{"id": f"P{k}", "x": x, "y": y, "z": 10.0} for k, (x, y) in enumerate(pts)],
                          "edges": "all"})


def test_the_pieces_split_at_the_speed_limit_kink():
    split = 12.0**2 * 0.7 / (3.0 * 0.3)                # 112 m: beyond it the shortest level leg cruises at 12 m/s
    assert _pieces(5.0, 150.0, PX4, 0.3, 6) == [(5.0, split, 5), (split, 150.0, 3)]   # nodes by log-span
    assert _pieces(5.0, 100.0, PX4, 0.3, 6) == [(5.0, 100.0, 6)]
    assert _pieces(5.0, 150.0, None, 0.3, 6) == [(5.0, 150.0, 6)]           # a fixed V_k has no kink
    assert PX4.shortest_duration_s(split, 0.0, 0.3) == pytest.approx(split / (12.0 * 0.7))
    assert PX4.shortest_duration_s(split, 0.0, 0.3) == pytest.approx(math.sqrt(split / (3.0 * 0.3 * 0.7)))


@pytest.mark.slow
@pytest.mark.parametrize("wind", [Wind(), Wind(5.0, 300.0)], ids=["still", "wind 5 m/s from 300"])
def test_the_surrogate_matches_exact_solves_of_legs_it_did_not_see(iris, tmp_path, wind):
    vehicle, mission = Vehicle(iris, REALISTIC, wind), _field()
    design = SurrogateDesign(lengths=6, headings=2, circle_headings=8)
    engine = SurrogateEngine(cache_dir=tmp_path, progress=False, design=design)
    legs = [("S", "P0"), ("P0", "P1"), ("P2", "P3"), ("P4", "P3"), ("P1", "S"), ("P3", "P4")]
    fitted = engine.costs(mission, vehicle, OPTIMAL, legs=legs).table
    (model,) = engine.used_models()
    assert isinstance(model, MeanPowerSurrogate) and model.circle == (wind != Wind())
    assert model.max_error <= TARGET_ERROR and "held-out error" in model.describe()
    lo, hi = level_lengths(mission)                                      # 5 m (S-P0) to 188.7 m (P2-P4)
    assert model.length_range[0] <= lo < hi <= model.length_range[1] <= hi * 1.001   # the field's own range
    exact = LegCostEngine(cache_dir=tmp_path, progress=False).costs(mission, vehicle, OPTIMAL, legs=legs).table
    error = np.abs(fitted.cost_J.to_numpy() / exact.cost_J.to_numpy() - 1.0)
    assert error.max() <= TARGET_ERROR, error
    # each leg at least as long as the autopilot's shortest, and as the exact optimum within the held-out error
    shortest = [OPTIMAL.base_duration_s(mission.point(a).position, mission.point(b).position) for a, b in legs]
    assert np.all(fitted.duration_s.to_numpy() >= np.array(shortest) * (1 - 1e-12))
    assert fitted.duration_s.to_numpy() == pytest.approx(exact.duration_s.to_numpy(), rel=1e-3)
    with pytest.raises(InputError, match="surrogate covers legs of"):     # no extrapolation
        model.energy([model.length_range[1] * 1.01], [0.0])


@pytest.mark.slow
def test_a_held_out_leg_no_solver_solves_is_left_out_and_named_a_fit_leg_stops_the_fit(iris, tmp_path, monkeypatch):
    from gekko_models import LegSolveError

    vehicle, mission = Vehicle(iris, REALISTIC), _field()
    design = SurrogateDesign(lengths=3, headings=2)
    lo, hi = level_lengths(mission)
    engine = SurrogateEngine(cache_dir=tmp_path, progress=False, design=design, workers=1)
    exact = engine.exact()
    plain_solve = type(exact).solve

    def failing(self, vehicle, settings, problems, *, failures=None, stuck=""):
        bad = {k for k, (_, name) in problems.items() if stuck in name}
        results, hits = plain_solve(self, vehicle, settings, {k: v for k, v in problems.items() if k not in bad},
                                    failures=failures)
        for k in bad:
            err = LegSolveError(problems[k][1], "solver failed twice")
            if failures is None:
                raise err
            failures[k] = err
        return results, hits

    # the longest leg between the fitted headings (0 and 90 deg) is held out; the shortest at 0 deg is fitted
    monkeypatch.setattr(type(exact), "solve",
                        lambda self, *a, **k: failing(self, *a, **k, stuck=f"{hi * (1 + 1e-6):.4g} m at 45 deg"))
    engine.costs(mission, vehicle, OPTIMAL, legs=[("S", "P0")])
    (model,) = engine.used_models()
    assert model.unsolved_held_out == (f"surrogate design leg {hi * (1 + 1e-6):.4g} m at 45 deg",)
    assert "1 more held out that no solver could solve, not counted" in model.describe()
    monkeypatch.setattr(type(exact), "solve",
                        lambda self, *a, **k: failing(self, *a, **k, stuck=f"{lo * (1 - 1e-6):.4g} m at 0 deg"))
    with pytest.raises(LegSolveError, match="at 0 deg"):
        SurrogateEngine(cache_dir=tmp_path / "b", progress=False, design=design, workers=1).costs(
            mission, vehicle, OPTIMAL, legs=[("S", "P0")])
