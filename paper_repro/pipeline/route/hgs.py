"""Heuristic route for large maps: HGS-CVRP (Vidal 2022, the hybrid genetic search with the SWAP* neighbourhood;
MIT licence) through its Python wrapper ``hygese`` (MIT), on a single vehicle.

Within the default time limit it found the optimum of every TSPLIB instance of the benchmark (52 to 200 nodes,
tours and open paths; kroA200's open path: the best known, ``make bench``), also within a quarter of that limit,
where OR-Tools' guided local search stayed up to about 3 % and PyVRP up to about 2 % above it. Its 2-opt move
adds the cost of the reversed segment (``cumulatedReversalDistance``), so asymmetric legs (wind) are searched
correctly, and an open path is the tour whose legs back to the start cost nothing (:class:`~.problem.IntegerCosts`).

The time limit counts the solver's CPU seconds (HGS-CVRP reads ``clock()``): on an idle core that is the wall
time; on a machine shared with other jobs the wall time is longer, but the search, and so the route, does not get
worse. The seed is fixed; the route found can still depend on how far the search gets in the time limit.
"""
from __future__ import annotations

from paper_repro.pipeline.route.problem import Problem, default_time_limit, integer_costs

HGS_SEED = 0               # fixed: the same search on the same problem
# HGS-CVRP refuses distances whose largest is outside [0.1, 1e5] ("very small or large scale"), and the wrapper
# then crashes the process; it compares costs to 1e-5 absolute. Scaled so, the costliest entry (the costliest leg,
# or on a sparse graph the dearest missing leg, below twice its penalty: ``integer_costs``) is 1e4: 1e9 times the
# comparison threshold.
HGS_MAX_COST = 1e4


def hgs_order(prob: Problem, time_limit_s: float | None = None, iterations: int | None = None) -> tuple[int, ...]:
    """HGS-CVRP on one vehicle with unlimited capacity: the closed tour of :func:`~.problem.integer_costs` (node
    0 the start). ``time_limit_s`` None: :func:`default_time_limit`; CPU seconds (module docstring).
    ``iterations``: instead of a time limit, stop after that many iterations without improvement: a search that
    does not depend on the machine at all, but has no bound on its time (HGS-CVRP restarts until a time limit
    when it has one), for small problems such as one sortie's order (``field.sorties.vrp``)."""
    import hygese

    if iterations is not None:
        params = hygese.AlgorithmParameters(timeLimit=0.0, nbIter=int(iterations), seed=HGS_SEED)
        who = f"HGS-CVRP in {iterations} iterations"
    else:
        if time_limit_s is None:
            time_limit_s = default_time_limit(prob.n)
        params = hygese.AlgorithmParameters(timeLimit=float(time_limit_s), seed=HGS_SEED)
        who = f"HGS-CVRP in {time_limit_s:g} s"
    costs = integer_costs(prob)
    top = int(costs.matrix.max())
    if prob.n == 1 or top == 0:      # one route, or all free: HGS-CVRP would hang on one client, refuse zeros
        return costs.plot_order(prob, range(1, prob.n + 1), "HGS-CVRP")
    matrix = costs.matrix * (HGS_MAX_COST / top)
    result = hygese.Solver(parameters=params, verbose=False).solve_tsp({"distance_matrix": matrix}, rounding=False)
    nodes = result.routes[0] if len(result.routes) == 1 else []
    return costs.plot_order(prob, nodes, who)
