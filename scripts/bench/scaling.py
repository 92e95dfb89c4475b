"""(i) Scaling: ``paper-repro plan`` on trials of 50 to 2000 plots (``scripts/make_trial_field.py``), its legs solved
on a two-worker Dask ``LocalCluster`` on loopback through ``--scheduler``, on the sparse candidate legs of
``--neighbours``, each size from an empty cache with a ``.plan`` export.

Per size: the wall time of the command, the peak summed RSS of the whole process tree (this step, the command, the
cluster's scheduler, nannies and workers, and the solver processes they start: :class:`common.TreeMemory`), the
candidate, distinct and solved legs, the per-leg throughput of the solves, the sorties and energy, the load
average before and after (:class:`common.LoadMonitor`), and the route's gap to a lower bound: the Held-Karp
1-tree bound (subgradient ascent) of the closed tour on the same sparse leg costs, so ``gap <= (tour - bound) /
bound`` (no optimum is known for these fields; the bound is valid for tours on the candidate legs, the graph the
route solver searches). A size that fails or runs past ``timeout_s`` is recorded as such and the larger sizes
are not tried.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np


from . import targets
from .common import LoadMonitor, TreeMemory, fmt, trial_field_path

GIB = 1024.0                      # MB per GiB


def one_tree_bound(n: int, edges: list[tuple[int, int, float]], iterations: int = 300) -> float:
    """The Held-Karp lower bound of a closed tour over nodes 0..n-1 on the undirected ``edges`` (i, j, cost; the
    cheaper direction when both are given), by subgradient ascent on node penalties pi: for each pi, the minimum
    1-tree (a spanning tree of nodes 1..n-1 plus the two cheapest edges at node 0) costs at most any tour plus
    2 sum(pi), so ``L(pi) = 1-tree(c_ij + pi_i + pi_j) - 2 sum(pi)`` is a bound; the best over the iterations is
    returned. -inf when nodes 1..n-1 are not connected or node 0 has fewer than two edges (no tour exists then)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components, minimum_spanning_tree

    best: dict[tuple[int, int], float] = {}
    for i, j, c in edges:
        if i != j:
            k = (min(i, j), max(i, j))
            best[k] = min(best.get(k, math.inf), float(c))
    ij = np.array(list(best), int).reshape(-1, 2)
    cost = np.array(list(best.values()), float)
    at0 = (ij[:, 0] == 0)
    rest = ~at0
    ri, rj, rc = ij[rest, 0] - 1, ij[rest, 1] - 1, cost[rest]
    z0 = ij[at0, 1]
    c0 = cost[at0]
    m = n - 1
    if len(z0) < 2 or connected_components(coo_matrix((np.ones(len(rc)), (ri, rj)), shape=(m, m)),
                                            directed=False)[0] != 1:
        return -math.inf
    pi = np.zeros(n)
    bound, step = -math.inf, None
    scale = float(np.median(cost))
    for it in range(iterations):
        w = rc + pi[ri + 1] + pi[rj + 1]
        # a zero weight would be dropped by the sparse matrix: shift all weights (a constant per edge of the tree)
        shift = 1.0 - min(0.0, float(w.min()))
        tree = minimum_spanning_tree(coo_matrix((w + shift, (ri, rj)), shape=(m, m)).tocsr()).tocoo()
        deg = np.zeros(n)
        np.add.at(deg, tree.row + 1, 1)
        np.add.at(deg, tree.col + 1, 1)
        w0 = c0 + pi[0] + pi[z0]
        two = np.argsort(w0)[:2]
        deg[0] = 2
        deg[z0[two]] += 1
        value = float(tree.data.sum() - shift * (m - 1) + w0[two].sum() - 2 * pi.sum())
        bound = max(bound, value)
        g = deg - 2
        if not g.any():
            break                                   # the 1-tree is a tour: the bound is the optimum
        if step is None:
            step = 0.01 * scale
        pi += step * g
        step *= 0.985
    return bound


def _route_gap(field_path: Path, cache: Path, neighbours: int, order: list[str], surrogate: bool) -> dict:
    """The closed tour's eq. 14 cost and the 1-tree bound on the leg costs the plan used (recomputed from its cache:
    every exact solve and the surrogate model are there, so nothing is solved again)."""
    from gekko_models import LegSettings
    from paper_repro.field.candidate_legs import candidate_legs
    from paper_repro.field.defaults import PLAN_DEFAULTS
    from paper_repro.field.plan import FieldSource
    from paper_repro.pipeline.costs import LegCostEngine
    from paper_repro.pipeline.costs.surrogate import SurrogateEngine
    from gekko_models import PAPER, Vehicle, load_params

    mission = FieldSource(field_path).load().mission
    vehicle, settings = Vehicle(load_params(PLAN_DEFAULTS.paper_vehicle), PAPER), LegSettings(speed=PLAN_DEFAULTS.speed_mps)
    legs = candidate_legs(mission, neighbours)
    kind = SurrogateEngine if surrogate else LegCostEngine
    tic = time.perf_counter()
    table = kind(cache_dir=cache, workers=1, progress=False).costs(mission, vehicle, settings, legs=legs).table
    index = {pid: k for k, pid in enumerate([mission.start.id, *mission.plot_ids])}
    cost = {(a, b): c for a, b, c in zip(table.waypoint_i, table.waypoint_f, table.cost_J)}
    tour = sum(cost[a, b] for a, b in zip(order[:-1], order[1:]))
    bound = one_tree_bound(len(index), [(index[a], index[b], c) for (a, b), c in cost.items()])
    return {"tour_cost_J": tour, "one_tree_bound_J": bound, "gap_upper_bound": (tour - bound) / bound,
            "resolved_solves": int((table.source == "solved").sum()), "bound_s": time.perf_counter() - tic}


def run(quick: bool, work: Path) -> dict:
    from distributed import LocalCluster       # the optional [dask] extra: only this step needs it

    t = targets.inputs("scaling", quick)
    rows, stopped = [], None
    for n in t["plots"]:
        if stopped:
            rows.append({"plots": n, "skipped": stopped})
            continue
        field = trial_field_path(n, t["seed"], work)
        cache = work / f"scaling-cache-{n}"
        row: dict = {"plots": n}
        with LoadMonitor() as load, TreeMemory() as mem:
            tic = time.perf_counter()
            cluster = LocalCluster(n_workers=t["workers"], threads_per_worker=1, processes=True, host="127.0.0.1",
                                   dashboard_address=None)
            row["cluster_start_s"] = time.perf_counter() - tic
            argv = [str(Path(sys.executable).with_name("paper-repro")), "plan", str(field), "--scheduler",
                    cluster.scheduler_address, "--neighbours", str(t["neighbours"]), "--cache-dir", str(cache),
                    "--export", str(work / f"scaling-{n}.plan"), "--json", *t["extra_args"]]
            tic = time.perf_counter()
            try:
                done = subprocess.run(argv, capture_output=True, text=True, timeout=t["timeout_s"])
                row["wall_s"] = time.perf_counter() - tic
            except subprocess.TimeoutExpired:
                row["wall_s"] = time.perf_counter() - tic
                done = None
            finally:
                cluster.close()
        row.update(load.record())
        row["peak_rss_tree_mb"], row["peak_processes"] = mem.peak_mb, mem.peak_processes
        row["argv"] = [str(a) for a in argv[1:]]
        if done is None:
            row["error"] = f"timed out after {t['timeout_s']:g} s"
            stopped = f"{n} plots timed out"
            rows.append(row)
            continue
        if done.returncode != 0:
            row["error"] = (done.stderr.strip().splitlines() or ["no output"])[-1]
            stopped = f"{n} plots failed"
            rows.append(row)
            continue
        out = json.loads(done.stdout)
        legs, timing = out["legs"], out.get("timing") or {}
        # every exact solve of the run is one leg file in its (initially empty) cache; the summary's legs.solved
        # counts only the matrix's own call, not the legs to and from S solved before it nor the surrogate's fit
        solves = sum(1 for f in cache.glob("*/*.json") if f.parent.name != "surrogate")
        leg_s = timing.get("leg costs")
        row.update({"candidate_legs": legs["candidate"], "distinct_legs": legs["distinct"], "solves": solves,
                    "leg_wall_s": leg_s, "solves_per_s": solves / leg_s if solves and leg_s else None,
                    "sorties": len(out["sorties"]),
                    "battery_swaps": out["battery_swaps"], "energy_J": out["energy_J"], "cost_J": out["cost_J"],
                    "route_method": out["route_method"], "timing": out.get("timing"),
                    "surrogate": out.get("surrogate"), "plan_s": out["wall_s"]})
        if n <= t["gap_up_to"]:
            row["route"] = _route_gap(field, cache, t["neighbours"], out["order"], surrogate=bool(out.get("surrogate")))
        rows.append(row)
    return {"seed": t["seed"], "extra_args": list(t["extra_args"]),
            "neighbours": t["neighbours"], "workers": t["workers"], "timeout_s": t["timeout_s"],
            "sizes": rows,
            "max_plots_done": max([r["plots"] for r in rows if "solves" in r], default=None),
            "peak_rss_largest_gib": max([r["peak_rss_tree_mb"] / GIB for r in rows if "solves" in r], default=None)}


def section(res: dict) -> list[str]:
    s = res["scaling"]
    lines = ["", f"## (i) Scaling: `paper-repro plan` on trials of {s['sizes'][0]['plots']} to "
             f"{s['sizes'][-1]['plots']} plots, Dask LocalCluster of {s['workers']} workers, --neighbours "
             f"{s['neighbours']}, take-off at the field corner, "
             f"empty cache, .plan export{''.join(' ' + a for a in s.get('extra_args', ()))}", "",
             "| plots | wall s | peak RSS GiB (tree) | candidate / distinct legs | solves | solves/s | sorties | "
             "energy kJ | route gap (<= vs 1-tree bound) | load before / after |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in s["sizes"]:
        if "skipped" in r:
            lines.append(f"| {r['plots']} | not run ({r['skipped']}) | | | | | | | | |")
            continue
        flag = " (high)" if r["load_high"] else ""
        others = r.get("others_cpu_cores")
        load = f"{r['load_before']:.1f} / {r['load_after']:.1f}{flag}" + ("" if others is None else
                                                                          f", {others:.1f} cores to other jobs")
        if "error" in r:
            lines.append(f"| {r['plots']} | {r['wall_s']:.0f}: {r['error']} | {r['peak_rss_tree_mb'] / GIB:.2f} | "
                         f"| | | | | | {load} |")
            continue
        gap = r.get("route")
        gap_text = "n/a" if gap is None else f"{100 * gap['gap_upper_bound']:.2f} %"
        lines.append(f"| {r['plots']} | {r['wall_s']:.1f} | {r['peak_rss_tree_mb'] / GIB:.2f} | "
                     f"{r['candidate_legs']} / {r['distinct_legs']} | {r['solves']} | {fmt(r['solves_per_s'])} | "
                     f"{r['sorties']} | {r['energy_J'] / 1e3:.1f} | {gap_text} | {load} |")
    return lines + ["", "Peak RSS: the summed resident memory of every process of the run (this step, the command, "
                    "the cluster's scheduler, nannies, workers and their solvers), sampled every 0.2 s; shared pages "
                    "are counted once per process, so it is an upper bound. Route gap: the closed tour's eq. 14 cost "
                    "against the Held-Karp 1-tree bound on the same candidate legs; the true gap is at most this. "
                    "Load: the 1-minute load average, (high) above the core count, and the cores other processes kept busy "
                    "during the run (the machine's busy CPU time less this run's)."]
