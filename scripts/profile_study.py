"""What real physics and per-leg optimal profiles change (issue 21, point 5), simulated: on the rice trial and the
200-plot trial, in still air and in a 5 m/s wind from four directions, the IRIS on its own pack (the realistic
model, PX4's limits), three plans, each tour split into verified battery sorties (``sorties.split.plan_sorties``,
every sortie flown by the full simulation):

(a) the shortest closed tour (least length) at one fixed cruise speed (2 m/s, the plan's old default speed);
(b) the same shortest tour, each leg at its own energy-optimal duration (``--profile optimal``);
(c) the energy-optimal tour (least eq. 14 energy of the optimal profile's legs), each leg at its optimal duration.

The leg costs come from the mean-power surrogate (``costs.surrogate.MeanPowerSurrogate``; its worst held-out error
is printed for every fit), on the plan's candidate legs. Written: ``results/profile_study.csv``,
``results/profile_study.png`` (the energies as bars) and a Markdown table on stdout (docs/what-real-physics-changes.md
holds the run quoted there).

    python scripts/profile_study.py [--fields rice_trial_60,trial_200] [--winds 0,5@0,5@90,5@180,5@270]
    python scripts/profile_study.py --report results/profile_study.csv      # the table and figure again
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np
import pandas as pd

from gekko_models import LegSettings, Vehicle, Wind, load_params
from gekko_models.realistic import REALISTIC

from paper_repro import config
from paper_repro.field.autopilot import AutopilotProfile, MissionOptions
from paper_repro.field.candidate_legs import candidate_legs
from paper_repro.field.sorties import FlightSpec
from paper_repro.field.sorties.field_plan import with_leg_speeds
from paper_repro.field.sorties.split import plan_sorties
from paper_repro.field.sources import read_field
from paper_repro.pipeline.battery import load_battery
from paper_repro.pipeline.costs.surrogate import SurrogateEngine
from paper_repro.pipeline.route import build_graph, solve_graph

FIXED_SPEED_MPS = 2.0


def _winds(text: str) -> list[Wind]:
    out = []
    for w in text.split(","):
        speed, _, frm = w.partition("@")
        out.append(Wind(float(speed), float(frm or 0.0)))
    return out


def _edges(order) -> set:
    return set(zip(order[:-1], order[1:]))


def study(field: str, wind: Wind, engine: SurrogateEngine) -> dict:
    mission = read_field(config.FIELDS_DIR / f"{field}.geojson", takeoff=None, height=5.0).mission
    vehicle = Vehicle(load_params(config.IRIS_VEHICLE), REALISTIC, wind)
    battery, options = load_battery(config.IRIS_PACK), MissionOptions()
    limits = options.limits
    fixed = LegSettings(speed=FIXED_SPEED_MPS, solver="casadi")
    optimal = LegSettings(speed=limits.speed_max_mps, solver="casadi", free_time=True, tf_bounds=(1.0, 4.0),
                          limits=limits)
    legs = candidate_legs(mission)
    autopilot = AutopilotProfile.from_mission(options)
    row = {"field": field, "wind": "still" if wind.speed_mps == 0 else f"{wind.speed_mps:g} m/s from {wind.from_deg:g}"}
    tours, plans = {}, {}
    for name, settings in (("fixed", fixed), ("optimal", optimal)):
        tic = time.perf_counter()
        costs = engine.costs(mission, vehicle, settings, legs=legs)
        spec = with_leg_speeds(FlightSpec(vehicle, battery, settings, autopilot=autopilot), costs)
        graph = build_graph(mission, costs.table)
        lengths = build_graph(mission, costs.table.assign(cost_J=costs.table.length_m))
        shortest = solve_graph(lengths, return_to_start=True)
        tours[name] = spec, graph, shortest
        row[f"costs_{name}_s"] = time.perf_counter() - tic
    spec_f, graph_f, shortest = tours["fixed"]
    spec_o, graph_o, _ = tours["optimal"]
    energy_tour = solve_graph(graph_o, return_to_start=True)
    for label, spec, graph, tour in (("a", spec_f, graph_f, shortest), ("b", spec_o, graph_o, shortest),
                                     ("c", spec_o, graph_o, energy_tour)):
        plan = plan_sorties(mission, graph, tour, spec, 1.0)
        plans[label] = plan
        row.update({f"{label}_energy_kJ": plan.energy_J / 1e3, f"{label}_time_s": plan.duration_s,
                    f"{label}_sorties": len(plan.sorties), f"{label}_length_m": tour.length_m})
    row["saving_c_vs_a"] = 1.0 - plans["c"].energy_J / plans["a"].energy_J
    row["saving_c_vs_b"] = 1.0 - plans["c"].energy_J / plans["b"].energy_J
    row["order_differs"] = tuple(energy_tour.order) != tuple(shortest.order)
    row["legs_not_shared"] = len(_edges(energy_tour.order) - _edges(shortest.order))
    row["surrogate_max_err"] = max(m.max_error for m in engine.used_models())
    return row


def markdown(df: pd.DataFrame) -> str:
    head = ("| field | wind | (a) kJ / s / sorties | (b) kJ / s / sorties | (c) kJ / s / sorties | (c) vs (a) | "
            "(c) vs (b) | order differs (legs) | surrogate worst held-out |\n|---|---|---|---|---|---|---|---|---|")
    rows = [f"| {r.field} | {r.wind} | " + " | ".join(
        f"{r[f'{k}_energy_kJ']:.1f} / {r[f'{k}_time_s']:.0f} / {int(r[f'{k}_sorties'])}" for k in "abc")
        + f" | {100 * r.saving_c_vs_a:.1f} % | {100 * r.saving_c_vs_b:.2f} % | "
        f"{'yes' if r.order_differs else 'no'} ({r.legs_not_shared}) | {100 * r.surrogate_max_err:.2f} % |"
        for _, r in df.iterrows()]
    return "\n".join([head, *rows])


def figure(df: pd.DataFrame, path) -> None:
    """Bars of the simulated energy of (a), (b) and (c) per field and wind, each labelled with its sorties."""
    import matplotlib.pyplot as plt

    fields = list(dict.fromkeys(df.field))
    fig, axes = plt.subplots(1, len(fields), figsize=(6.5 * len(fields), 4.2), squeeze=False)
    labels = {"a": "(a) shortest order, 2 m/s", "b": "(b) shortest order, optimal profiles",
              "c": "(c) energy order, optimal profiles"}
    for ax, field in zip(axes[0], fields):
        rows = df[df.field == field].reset_index(drop=True)
        x = np.arange(len(rows))
        for k, (plan, label) in enumerate(labels.items()):
            bars = ax.bar(x + (k - 1) * 0.27, rows[f"{plan}_energy_kJ"], 0.27, label=label)
            ax.bar_label(bars, [f"{int(n)}" for n in rows[f"{plan}_sorties"]], fontsize=7, padding=1)
        ax.set_xticks(x, [w.replace(" m/s from ", " m/s\nfrom ") for w in rows.wind], fontsize=8)
        ax.set_title(f"{field}: simulated energy (bar labels: sorties)", fontsize=10)
        ax.set_ylabel("energy (kJ)")
        ax.set_ylim(0, 1.4 * float(rows[[f"{p}_energy_kJ" for p in labels]].to_numpy().max()))
    axes[0][0].legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fields", default="rice_trial_60,trial_200")
    ap.add_argument("--winds", default="0,5@0,5@90,5@180,5@270", help="SPEED[@FROM],... (m/s, degrees)")
    ap.add_argument("--cache-dir", default=str(config.RESULTS_DIR / "cache"))
    ap.add_argument("--report", metavar="CSV", help="only the table and the figure of a finished run's CSV")
    args = ap.parse_args()
    if args.report:
        df = pd.read_csv(args.report)
        figure(df, config.RESULTS_DIR / "profile_study.png")
        print(markdown(df))
        return 0
    engine = SurrogateEngine(cache_dir=args.cache_dir)
    rows = []
    for field in args.fields.split(","):
        for wind in _winds(args.winds):
            tic = time.perf_counter()
            rows.append(study(field, wind, engine))
            print(f"{field} {rows[-1]['wind']}: {time.perf_counter() - tic:.0f} s", file=sys.stderr, flush=True)
            engine.models.clear()
            config.RESULTS_DIR.mkdir(exist_ok=True)
            df = pd.DataFrame(rows)          # written after every row: a run cut short keeps what it measured
            df.to_csv(config.RESULTS_DIR / "profile_study.csv", index=False)
    figure(df, config.RESULTS_DIR / "profile_study.png")
    print(markdown(df))
    return 0


if __name__ == "__main__":
    sys.exit(main())
