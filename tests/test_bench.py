"""scripts/bench (``make bench``): every step its targets name is a module, and the targets are well formed. Cheap:
imports and data only, no solve."""
from __future__ import annotations

import importlib
import numbers
import sys

import pytest

from paper_repro import config

SCRIPTS = str(config.REPO_ROOT / "scripts")
sys.path.insert(0, SCRIPTS)
try:
    targets = importlib.import_module("bench.targets")
    main = importlib.import_module("bench.__main__")
finally:
    sys.path.remove(SCRIPTS)        # the package is imported: its step modules no longer need the path


@pytest.mark.parametrize("step", list(targets.STEPS))
def test_every_step_is_a_module_with_full_and_quick_inputs(step):
    module = main.step_module(step)
    assert callable(module.run) and callable(module.section)
    modes = targets.STEPS[step]
    assert set(modes) == {"full", "quick"}
    assert modes["full"].keys() == modes["quick"].keys(), step


def test_route_sizes_are_consistent():
    for quick in (False, True):
        t = targets.inputs("route", quick)
        assert set(t["brute_force_plots"]) <= set(t["exhaustive_plots"])
        if t["ratio_at_plots"] in t["exhaustive_plots"]:
            assert t["ratio_at_plots"] in t["brute_force_plots"]
        assert t["time_limit_s"] is None or t["time_limit_s"] > 0


def test_measures_and_thresholds_are_well_formed():
    for name, (step, *path) in targets.MEASURES.items():
        assert step in targets.STEPS and path, name
    for t in targets.THRESHOLDS:
        assert t["measure"] in targets.MEASURES and t["op"] in main.OPS and t["unit"] in main.UNITS, t
        assert isinstance(t["bound"], numbers.Real) and t["label"].count("{}") == 1, t
        assert "aside" not in t or t["aside"][1] in targets.MEASURES, t
    rows = main.targets({name: None for name in targets.MEASURES})       # a run where every step failed
    assert [met for _, _, met in rows] == [None] * len(targets.THRESHOLDS)
    assert rows[0][0] == "(a) >= 5x fewer solves" and rows[3][0] == "(c) ortools within 1 % where the optimum is known"


# --- the load of a shared machine (scripts/bench/common.py, __main__.measure_with_repeat) -----------------------

common = importlib.import_module("bench.common")
scaling = importlib.import_module("bench.scaling")


@pytest.mark.parametrize("load, high", [(0.5, False), (common.CORES, False), (common.CORES + 0.5, True)])
def test_a_step_is_flagged_when_its_load_exceeds_the_cores(monkeypatch, load, high):
    monkeypatch.setattr(common, "load_now", lambda: load)
    with common.LoadMonitor(sample_s=0.01) as m:
        sum(range(10000))
    r = m.record()
    assert r["load_before"] == r["load_after"] == r["load_peak"] == load and r["cores"] == common.CORES
    assert r["load_high"] is high
    assert r["others_cpu_cores"] is None or r["others_cpu_cores"] >= 0


def _fake_step(loads):
    """measure_step stand-in: each call returns the next run, its load and a wall time."""
    runs = iter(loads)

    def measure(argv, out_file):
        load = next(runs)
        if load is None:
            return {"error": "boom", "load_before": 0.0, "load_after": 0.0, "load_high": False}
        return {"step_wall_s": 10 * load, "load_before": load, "load_after": load, "cores": common.CORES,
                "load_high": common.load_is_high(load)}
    return measure


def test_a_ratio_step_under_high_load_is_run_again_and_both_runs_are_kept(monkeypatch, tmp_path):
    high, quiet = common.CORES + 3.0, common.CORES - 0.5
    monkeypatch.setattr(main, "measure_step", _fake_step([high, quiet]))
    got = main.measure_with_repeat("dask", [], tmp_path / "x.json")
    assert got["repeated"] and got["load_before"] == quiet and got["other_run"]["load_before"] == high
    assert "dask" in targets.RATIO_STEPS
    # the second run was the busier one: the first is reported, the second kept beside it
    monkeypatch.setattr(main, "measure_step", _fake_step([high, high + 1]))
    got = main.measure_with_repeat("matrix", [], tmp_path / "x.json")
    assert got["load_before"] == high and got["other_run"]["load_before"] == high + 1 and got["load_high"]
    # a failed repeat leaves the first run, marked
    monkeypatch.setattr(main, "measure_step", _fake_step([high, None]))
    got = main.measure_with_repeat("route", [], tmp_path / "x.json")
    assert got["load_before"] == high and got["other_run"]["error"] == "boom"


@pytest.mark.parametrize("name, load", [("dask", common.CORES - 0.5), ("reproduce", common.CORES + 3.0)])
def test_a_quiet_step_or_a_step_without_a_ratio_runs_once(monkeypatch, tmp_path, name, load):
    monkeypatch.setattr(main, "measure_step", _fake_step([load]))         # a second call would raise
    got = main.measure_with_repeat(name, [], tmp_path / "x.json")
    assert "repeated" not in got and got["load_before"] == load


def test_load_shown_in_the_report():
    d = {"load_before": 1.25, "load_after": 3.5, "load_high": True, "others_cpu_cores": 1.04}
    assert main.load_text(d) == "1.2 / 3.5 HIGH (1.0)" and main.load_text({"error": "x"}) == "n/a"


def test_tree_memory_counts_a_child_process():
    import subprocess

    with common.TreeMemory(sample_s=0.02) as alone:
        pass
    code = "b = bytearray(200 * 2 ** 20); import time; time.sleep(1.0)"
    with common.TreeMemory(sample_s=0.02) as m:
        subprocess.run([sys.executable, "-c", code], check=True)
    assert m.peak_processes >= 2 and m.peak_mb >= alone.peak_mb + 150


# --- the scaling step's route bound --------------------------------------------------------------------------

def _tour_optimum(dist) -> float:
    import itertools

    n = len(dist)
    return min(sum(dist[a][b] for a, b in zip((0, *perm), (*perm, 0)))
               for perm in itertools.permutations(range(1, n)))


def _edges(dist):
    return [(i, j, dist[i][j]) for i in range(len(dist)) for j in range(len(dist)) if i != j]


def test_the_one_tree_bound_is_a_lower_bound_and_tight_on_a_circle():
    import numpy as np

    rng = np.random.default_rng(7)
    for _ in range(3):
        pts = rng.uniform(0, 100, (8, 2))
        dist = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
        opt = _tour_optimum(dist)
        bound = scaling.one_tree_bound(8, _edges(dist))
        assert bound <= opt * (1 + 1e-9) and bound >= 0.9 * opt
    theta = np.linspace(0, 2 * np.pi, 9)[:-1]
    ring = np.c_[np.cos(theta), np.sin(theta)] * 50
    dist = np.hypot(*(ring[:, None, :] - ring[None, :, :]).transpose(2, 0, 1))
    assert scaling.one_tree_bound(8, _edges(dist)) == pytest.approx(_tour_optimum(dist), rel=1e-9)


def test_the_one_tree_bound_of_a_graph_without_a_tour_is_minus_infinity():
    # node 0 has one edge only; then the rest disconnected
    assert scaling.one_tree_bound(4, [(0, 1, 1.0), (1, 2, 1.0), (2, 3, 1.0), (3, 1, 1.0)]) == -float("inf")
    assert scaling.one_tree_bound(5, [(0, 1, 1.0), (0, 2, 1.0), (1, 2, 1.0), (3, 4, 1.0), (0, 3, 1.0)]) \
        == -float("inf")


def test_the_quieter_run_is_judged_by_the_cores_other_jobs_took_when_known():
    a = {"load_before": 3.0, "load_after": 3.0, "others_cpu_cores": 0.2}
    b = {"load_before": 2.5, "load_after": 2.5, "others_cpu_cores": 1.5}
    assert common.quieter(a, b) == (a, b) and common.quieter(b, a) == (a, b)
    a2, b2 = ({k: v for k, v in r.items() if k != "others_cpu_cores"} for r in (a, b))
    assert common.quieter(a2, b2) == (b2, a2)
