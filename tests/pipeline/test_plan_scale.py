"""What makes ``paper-repro plan`` on a large field quick, checked without a solve: the stage clock
(``paper_repro.timing``), legs within ``merge_m`` sharing one cached solve (``LegCostEngine.merge_m``), the
surrogate's bracket over a whole map, and the plan options that choose them."""
from __future__ import annotations

import dataclasses

import pytest

from gekko_models import PAPER, LegSettings, Vehicle, load_params
from paper_repro import config
from paper_repro.pipeline.costs import LegCostEngine, cache_key, cache_problem, canonical_leg
from paper_repro.pipeline.costs.surrogate import SurrogateEngine, level_length_range
from paper_repro.pipeline.map import map_from_dict
from paper_repro.timing import recording, stage

SETTINGS = LegSettings(speed=2.0)


def test_stages_add_up_once_and_only_while_recording():
    with stage("a"):                       # not recording: nothing kept, nothing raised
        pass
    with recording() as times:
        with stage("a"):
            with stage("a"):               # re-entered: counted once
                with stage("b"):
                    pass
        with stage("a"):
            pass
    assert set(times) == {"a", "b"} and times["a"] >= times["b"] >= 0.0
    with recording() as fresh:
        pass
    assert fresh == {}


def _grid_map(jitter_m: float):
    """A start and 4 plots in a row 4.5 m apart, each moved by ``jitter_m`` (as geodetic rounding moves plots)."""
    pts = [{"id": f"P{k}", "x": 4.5 * (k + 1) + (jitter_m if k % 2 else -jitter_m), "y": 3.0, "z": 5.0}
           for k in range(4)]
    return map_from_dict({"name": "grid", "start": {"id": "S", "x": 0.0, "y": 0.0, "z": 5.0}, "waypoints": pts,
                          "edges": "all"})


def _prefill(cache_dir, vehicle, mission, legs, merge_m):
    """Cache a made-up answer for the first leg of each merge group (the engine then runs no solve)."""
    engine = LegCostEngine(cache_dir=cache_dir, workers=1, progress=False, merge_m=merge_m)
    seen = {}
    for a, b in legs:
        prob = canonical_leg(vehicle, mission.point(a).position, mission.point(b).position)
        group = engine._merge_group(prob)
        if group in seen:
            continue
        seen[group] = prob
        key = cache_key(vehicle, prob, SETTINGS)
        engine.cache.put(key, cache_problem(vehicle, prob, SETTINGS),
                         {"energy_J": 1000.0 + len(seen), "duration_s": 3.0, "status": "optimal", "solver": "fake",
                          "solve_s": 0.0, "retried": False})
    return engine, len(seen)


def test_legs_within_merge_m_share_one_solve(tmp_path):
    vehicle = Vehicle(load_params(config.CALIBRATED_VEHICLE), PAPER)
    mission = _grid_map(2e-4)
    legs = [("P0", "P1"), ("P1", "P2"), ("P2", "P3"), ("P1", "P0"), ("S", "P0")]
    engine, groups = _prefill(tmp_path, vehicle, mission, legs, merge_m=0.001)
    assert groups == 2                                 # the 4.5 m legs (0.4 mm apart) and S -> P0
    costs = engine.costs(mission, vehicle, SETTINGS, legs=legs)
    t = costs.table
    assert costs.distinct_legs == 2 and costs.unique_solves == 0 and costs.cache_hits == 2
    assert t.cost_J.tolist() == [1001.0, 1001.0, 1001.0, 1001.0, 1002.0]
    assert t.source.tolist() == ["cache", "merged", "cache", "cache", "cache"]   # P1->P0: P0->P1 reversed
    assert t.length_m.iloc[1] != t.length_m.iloc[0]      # each leg keeps its own length
    # without merging the same legs are 3 distinct problems (P0-P1 and P2-P3 are the same, P1-P2 is not)
    plain = dataclasses.replace(engine, merge_m=0.0)
    assert len({cache_key(vehicle, canonical_leg(vehicle, mission.point(a).position, mission.point(b).position),
                          SETTINGS) for a, b in legs}) == 3
    assert plain._merge_group(canonical_leg(vehicle, (0, 0, 5), (4.5, 0, 5))) is None


def test_surrogate_engine_brackets_the_whole_map():
    mission = _grid_map(0.0)
    assert level_length_range(mission) == (4.0, 32.0)       # 4.5 m neighbours, S -> P3 at 18.2 m
    engine = SurrogateEngine(cache_dir=None, workers=1, merge_m=0.001)
    assert type(engine.exact()) is LegCostEngine and engine.exact().merge_m == 0.001
    assert engine.used_models() == []


@pytest.mark.parametrize("argv, fragment", [
    (("--merge-legs", "-1"), "--merge-legs must be in [0, 0.05] m"),
    (("--merge-legs", "0.5"), "--merge-legs must be in [0, 0.05] m"),
    # the optimal profile's inputs, refused before any solve (issue 21)
    (("--wind", "25,270"), "--wind 25,270: the iris cannot fly in it: holding position in a wind of 25 m/s"),
    (("--max-speed", "0.05"), "no fresh pack can fly there and back within the flight limits (at most 0.05 m/s"),
    (("--profile", "optimal", "--speed", "3"), "--profile optimal chooses each leg's speed: it excludes --speed"),
    (("--profile", "optimal", "--pareto"), "it excludes --pareto"),
    # a vehicle file without the realistic model's parameters, under the default model
    (("--params", str(config.REFERENCE_VEHICLE)), "morbidi2016.yaml: missing 'drag_area_m2' (m^2), needed by the "
     "realistic energy model (modelling notes section 10); --energy-model paper plans with the paper's model"),
])
def test_plan_refuses_bad_scale_options(cli, assert_input_error, tmp_path, argv, fragment):
    out = tmp_path / "x.plan"
    assert_input_error(cli("plan", config.FIELDS_DIR / "trial_200.geojson", "--export", out, *argv), fragment,
                       absent=[out])
