"""The benchmark's inputs and pass marks, as data.

``STEPS``: each step's inputs (sizes, node counts, time limits), a full and a ``--quick`` set, in run order (the
later steps reuse the ``matrix`` step's leg cache). ``MEASURES``: the headline numbers, each a path into one step's
result. ``THRESHOLDS``: what those numbers are held to; a label's ``{}`` is filled with the bound in its unit.
"""
from __future__ import annotations

POOL = 2                      # worker processes of every parallel run (the machine has 2 cores)
# steps whose headline is a ratio of two timings: run once more when their load was above the core count (both
# runs kept, the quieter reported; scripts/bench/__main__.py)
RATIO_STEPS = ("matrix", "route", "dask")
ROUTE_SOLVERS = ("hgs", "hgs-quarter", "ortools", "ortools-christofides", "ortools-path-lns", "pyvrp", "vroom")

# paper_plots: the paper map's start and first n plots (None: the whole map); nodes: LegSettings.nodes (None:
# its default); "default" / "finer" in a node grid: LegSettings().nodes and LegSettings().finer().nodes.
STEPS: dict[str, dict[str, dict]] = {
    "matrix": {"full": {"paper_plots": None, "nodes": None},
               "quick": {"paper_plots": 4, "nodes": 11}},
    "leg": {"full": {"paper_plots": None, "node_grid": (11, 15, "default", "finer")},
            "quick": {"paper_plots": 2, "node_grid": ("default", "finer")}},
    # seeded random instances of n plots (seed = seed_base + n): exhaustive, held-karp and ortools on the
    # exhaustive sizes, held-karp and ortools on the held-karp sizes, ortools at 1x and long_factor x its time
    # limit on the large ones; time_limit_s None: paper_repro.pipeline.route.default_time_limit(n)
    "route": {"full": {"exhaustive_plots": (6, 7, 8, 9, 10, 11, 12), "held_karp_plots": (15, 20),
                       "large_plots": (50, 100, 200), "brute_force_plots": (8, 9, 10), "ratio_at_plots": 10,
                       "time_limit_s": None, "long_factor": 3, "seed_base": 1000},
              "quick": {"exhaustive_plots": (6, 7, 8), "held_karp_plots": (15,), "large_plots": (50,),
                        "brute_force_plots": (8,), "ratio_at_plots": 10, "time_limit_s": 0.5, "long_factor": 3,
                        "seed_base": 1000}},
    # TSPLIB instances (paper_repro.tsplib, node 1 the depot): every compared solver (route_quality.COMPARED) on the
    # closed tour and the open path; time_limit_s None: default_time_limit(n); optima re-proven up to prove_up_to nodes
    "route_quality": {"full": {"instances": ("berlin52", "st70", "eil76", "kroA100", "ch130", "kroA200"),
                               "solvers": ROUTE_SOLVERS, "time_limit_s": None, "prove_up_to": 76},
                      "quick": {"instances": ("berlin52",), "solvers": ROUTE_SOLVERS, "time_limit_s": 0.5,
                                "prove_up_to": 52}},
    # the leg problem on GEKKO and on the compiled CasADi problem, the same legs (from (0, 0, 5) m) side by side:
    # the paper's vehicle at a fixed 2 m/s; the IRIS, realistic, free final time, in still air and a 5 m/s wind;
    # the plan's optimal profile in that wind
    "casadi_leg": {"full": {"paper_legs": ((6, 0, 5), (20, 0, 5), (0, -40, 5), (8, 6, 6)),
                            "realistic_legs": ((10, 0, 5), (20, 0, 5), (0, 40, 5), (-30, 30, 6)),
                            "optimal_legs": ((6, 0, 5), (20, 0, 5), (0, 60, 5), (-90, -90, 5), (30, 0, 7)),
                            "free_time_speed_mps": 5.0},
                   "quick": {"paper_legs": ((20, 0, 5),), "realistic_legs": ((20, 0, 5),),
                             "optimal_legs": ((20, 0, 5),), "free_time_speed_mps": 5.0}},
    "simulation": {"full": {"paper_plots": None, "nodes": None},
                   "quick": {"paper_plots": 1, "nodes": 11}},
    "reproduce": {"full": {"tests": "1,2,3"},
                  "quick": {"tests": "1"}},
    # an irregular field (paper_repro.testing.irregular_field) on 1 and 2 workers; the paper-map part runs on the
    # matrix step's inputs (its exact costs are in that step's cache)
    "dask": {"full": {"plots": 30, "seed": 2024, "nodes": None},
             "quick": {"plots": 6, "seed": 2024, "nodes": 11}},
    # paper-repro plan on scripts/make_trial_field.py's trial (seed 0 at 200 plots: data/fields/trial_200.geojson)
    # from an empty cache with a .plan export, against --leg-costs exact on one worker (legs within merge_m share a
    # solve; its cache kept in results/reference_cache); fast_args: the timed run's options beyond the defaults;
    # common_args: both runs'; seeds: the VRP searches of the spread (field200.separate)
    # (the paper's model, --energy-model paper: the plan's default before issue 21; its exact reference would take
    # hours with the realistic model's 899 distinct legs)
    "field200": {"full": {"plots": 200, "seed": 0, "fast_args": (), "merge_m": 0.001,
                          "reference_cache": "cache-field200-exact", "seeds": (0, 1, 2, 3, 4),
                          "common_args": ("--energy-model", "paper")},
                 "quick": {"plots": 12, "seed": 0, "fast_args": ("--leg-costs", "surrogate"), "merge_m": 0.001,
                           "reference_cache": "cache-field12-exact", "seeds": (0, 1),
                           "common_args": ("--energy-model", "paper", "--capacity", "2")}},   # a small pack: sorties
    # paper-repro plan on make_trial_field.py's trials of each size, legs on a LocalCluster of `workers` Dask workers
    # (--scheduler), --neighbours candidate legs; a size past timeout_s (or failing) stops the larger ones; the
    # route's gap to the 1-tree bound up to gap_up_to plots; the take-off is the generator's, at the field's corner
    # (in the middle it can fall within a metre of a plot, below the surrogate's design legs' reach); extra_args:
    # options beyond the defaults, the same at every size so that the sizes differ only in size: the surrogate, and a
    # pack of twice the Phantom 2's 5.2 Ah (the 2000-plot field spans about 250 x
    # 280 m: from the corner its far plots, 510 m away, are out of one 5.2 Ah pack's reach there and back at 2 m/s)
    "scaling": {"full": {"plots": (50, 100, 200, 500, 1000, 2000), "seed": 0, "workers": 2, "neighbours": 6,
                         "timeout_s": 3600, "gap_up_to": 2000,
                         "extra_args": ("--energy-model", "paper", "--leg-costs", "surrogate", "--capacity", "10.4")},
                "quick": {"plots": (50,), "seed": 0, "workers": 2, "neighbours": 6,
                          "timeout_s": 600, "gap_up_to": 50,
                          "extra_args": ("--energy-model", "paper", "--leg-costs", "surrogate", "--capacity", "10.4")}},
    # paper-repro plan --sorties split vs vrp on each field (data/fields/NAME.geojson; trial_N not shipped: written by
    # make_trial_field.py), legs shared through the default cache (or results/<cache>); args: beyond the defaults
    "sorties": {"full": {"fields": ("rice_trial_60", "trial_200"), "methods": ("split", "vrp"),
                         "args": ("--energy-model", "paper"), "workers": POOL, "cache": None},
                "quick": {"fields": ("trial_24",), "methods": ("split", "vrp"),
                          "args": ("--energy-model", "paper", "--capacity", "2.6", "--leg-costs", "surrogate"),
                          "workers": POOL, "cache": None}},
    # paper-repro plan with its defaults (issue 21: realistic, optimal profile): the small field cold and warm, the
    # large one cold in a wind; args: beyond the defaults
    "realistic": {"full": {"small": "rice_trial_60", "large": "trial_200", "wind": "5,270", "args": ()},
                  "quick": {"small": "rice_trial_60", "large": "rice_trial_60", "wind": "5,270",
                            "args": ("--capacity", "2.6")}},
}

MEASURES: dict[str, tuple[str, ...]] = {
    "sorties_default_regret_max": ("sorties", "default_regret_max"),
    "matrix_solve_ratio": ("matrix", "solve_ratio"),
    "matrix_wall_ratio": ("matrix", "wall_ratio"),
    "heldkarp_vs_exhaustive_10": ("route", "heldkarp_vs_exhaustive_10"),      # at route's ratio_at_plots
    "heldkarp_vs_bruteforce_10": ("route", "heldkarp_vs_bruteforce_10"),
    "ortools_gap_max": ("route", "ortools_gap_max_known"),
    "ortools_gap_max_large_vs_best_known": ("route", "ortools_gap_max_large"),
    "tsplib_default_gap_max": ("route_quality", "default_gap_max"),
    "reproduce_cold_s": ("reproduce", "cold", "wall_s"),
    "reproduce_warm_s": ("reproduce", "warm", "wall_s"),
    "dask_speedup_2w": ("dask", "dask_speedup_2w"),
    "dask_throughput_2w": ("dask", "throughput_ratio_2w"),
    "dask_per_worker_2w": ("dask", "per_worker_ratio_2w"),
    "surrogate_speedup": ("dask", "surrogate", "speedup_cold"),
    "surrogate_speedup_warm": ("dask", "surrogate", "speedup_warm"),
    "surrogate_max_err": ("dask", "surrogate", "max_held_out_error"),
    "field200_wall_s": ("field200", "wall_s"),
    "scaling_max_plots": ("scaling", "max_plots_done"),
    "scaling_peak_rss_gib": ("scaling", "peak_rss_largest_gib"),
    "field200_energy_gap": ("field200", "energy_gap_abs"),
    "realistic_rice_cold_s": ("realistic", "rice_cold_s"),
    "realistic_rice_warm_s": ("realistic", "rice_warm_s"),
    "realistic_large_wind_cold_s": ("realistic", "large_wind_cold_s"),
    "realistic_surrogate_max_err": ("realistic", "surrogate_max_err"),
}

# unit: "x" a ratio, "%" a fraction shown in per cent, "s" seconds; aside: (text, measure) shown after the value
THRESHOLDS: tuple[dict, ...] = (
    {"label": "(a) >= {}x fewer solves", "measure": "matrix_solve_ratio", "op": ">=", "bound": 5, "unit": "x"},
    {"label": "(a) >= {}x less wall", "measure": "matrix_wall_ratio", "op": ">=", "bound": 4, "unit": "x"},
    {"label": "(c) held-karp >= {}x faster than exhaustive at 10 plots", "measure": "heldkarp_vs_exhaustive_10",
     "op": ">=", "bound": 100, "unit": "x",
     "aside": ("vs brute force over all permutations", "heldkarp_vs_bruteforce_10")},
    {"label": "(c) ortools within {} % where the optimum is known", "measure": "ortools_gap_max", "op": "<=",
     "bound": 0.01, "unit": "%"},
    {"label": "(c2) default heuristic within {} % of the TSPLIB optima (tours and open paths)",
     "measure": "tsplib_default_gap_max", "op": "<=", "bound": 0.005, "unit": "%"},
    {"label": "(e) reproduce cold < {} s", "measure": "reproduce_cold_s", "op": "<", "bound": 90, "unit": "s"},
    {"label": "(e) reproduce warm < {} s", "measure": "reproduce_warm_s", "op": "<", "bound": 15, "unit": "s"},
    {"label": "(f) >= {}x from 1 to 2 Dask workers", "measure": "dask_speedup_2w", "op": ">=", "bound": 1.7,
     "unit": "x", "aside": ("in legs/s", "dask_throughput_2w")},
    {"label": "(f) surrogate >= {}x faster than exact (cold: fit included)", "measure": "surrogate_speedup",
     "op": ">=", "bound": 20, "unit": "x", "aside": ("model cached", "surrogate_speedup_warm")},
    {"label": "(f) surrogate worst held-out error < {} %", "measure": "surrogate_max_err", "op": "<",
     "bound": 0.005, "unit": "%"},
    {"label": "(h) 200-plot plan from an empty cache, with export, < {} s", "measure": "field200_wall_s", "op": "<",
     "bound": 60, "unit": "s"},
    {"label": "(h) its energy within {} % of the plan with exact leg costs", "measure": "field200_energy_gap",
     "op": "<=", "bound": 0.005, "unit": "%"},
    {"label": "(i) plan on Dask (2 workers) up to >= {} plots", "measure": "scaling_max_plots", "op": ">=",
     "bound": 2000, "unit": "plots"},
    {"label": "(i) within {} GiB of memory (process tree, largest size done)", "measure": "scaling_peak_rss_gib",
     "op": "<=", "bound": 4, "unit": "GiB"},
    {"label": "(j) default sorties within {} % of the better method's energy on every field",
     "measure": "sorties_default_regret_max", "op": "<=", "bound": 0.0, "unit": "%"},
    {"label": "(k) rice trial, realistic defaults, cold < {} s", "measure": "realistic_rice_cold_s", "op": "<",
     "bound": 60, "unit": "s"},
    {"label": "(k) rice trial, realistic defaults, warm < {} s", "measure": "realistic_rice_warm_s", "op": "<",
     "bound": 10, "unit": "s"},
    {"label": "(k) 200-plot trial in a 5 m/s wind, cold < {} s", "measure": "realistic_large_wind_cold_s",
     "op": "<", "bound": 120, "unit": "s"},
    {"label": "(k) the surrogate's worst held-out error <= {} %", "measure": "realistic_surrogate_max_err",
     "op": "<=", "bound": 0.005, "unit": "%"},
)


def inputs(step: str, quick: bool) -> dict:
    """The inputs of ``step`` for a full or a ``--quick`` run."""
    return STEPS[step]["quick" if quick else "full"]
