"""(l) The leg problem on its two backends, GEKKO (the reference) and the compiled CasADi problem
(``gekko_models.casadi_leg``), side by side in one run on the same legs: each leg's CPU seconds (GEKKO's own and
its solver subprocess's; CasADi's in process, its one build per problem counted apart), IPOPT iterations and the
energy difference. Legs: the paper's vehicle at a fixed 2 m/s, and the IRIS with the realistic model and a free
final time in still air and in a 5 m/s wind, and with the plan's default optimal profile (each leg's duration
free between the shortest PX4 flies and 4 times it) in that wind."""
from __future__ import annotations

import contextlib
import io
import os
import re
import resource
import time
from pathlib import Path

import numpy as np

from gekko_models import PAPER, LegSettings, Vehicle, load_params, solve_leg
from gekko_models.casadi_leg import CasadiLegSolver
from gekko_models.realistic import REALISTIC
from gekko_models.wind import Wind
from paper_repro import config
from paper_repro.field.autopilot import MissionOptions
from paper_repro.field.defaults import PLAN_DEFAULTS

from . import targets
from .common import fmt_pct

START = (0.0, 0.0, 5.0)


def _cpu_s() -> float:
    """CPU seconds of this process and its finished children (GEKKO's solver runs in a subprocess)."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _gekko(vehicle: Vehicle, end: tuple, settings: LegSettings) -> dict:
    """One GEKKO solve with its IPOPT iterations, read from the log that ``GEKKO_DISP=1`` makes it print (GEKKO's
    ``options.ITERATIONS`` stays 0 with IPOPT)."""
    log, before = io.StringIO(), os.environ.get("GEKKO_DISP")
    os.environ["GEKKO_DISP"] = "1"
    try:
        tic = _cpu_s()
        with contextlib.redirect_stdout(log):
            sol = solve_leg(vehicle, START, end, settings, name=str(end))
        cpu = _cpu_s() - tic
    finally:
        os.environ.pop("GEKKO_DISP") if before is None else os.environ.update(GEKKO_DISP=before)
    its = [int(n) for n in re.findall(r"Number of Iterations\.*:\s*(\d+)", log.getvalue())]
    return {"energy_J": sol.energy_J, "duration_s": sol.duration_s, "cpu_s": cpu, "iterations": sum(its),
            "retried": sol.retried}


def run(quick: bool, work: Path) -> dict:
    t = targets.inputs("casadi_leg", quick)
    paper = Vehicle(load_params(config.REFERENCE_VEHICLE), PAPER)
    iris = load_params(config.IRIS_VEHICLE)
    cases = [("paper, fixed 2 m/s", paper, LegSettings(speed=2.0), t["paper_legs"])]
    cases += [(f"IRIS realistic, free time, {name}", Vehicle(iris, REALISTIC, wind),
               LegSettings(speed=t["free_time_speed_mps"], free_time=True), t["realistic_legs"])
              for name, wind in (("still air", Wind()), ("wind 5 m/s from 270", Wind(5.0, 270.0)))]
    limits = MissionOptions().limits        # the plan's default profile: PX4's limits, durations T0 to 4 T0
    optimal = LegSettings(speed=limits.speed_max_mps, free_time=True, tf_bounds=(1.0, PLAN_DEFAULTS.leg_time_max),
                          limits=limits)
    cases += [("IRIS realistic, the plan's optimal profile, wind 5 m/s from 270", Vehicle(iris, REALISTIC,
               Wind(5.0, 270.0)), optimal, t["optimal_legs"])]
    rows, builds = [], []
    for label, vehicle, settings, legs in cases:
        backend = CasadiLegSolver(vehicle, settings)
        tic = time.process_time()
        backend.problem(True)
        builds.append({"case": label, "build_cpu_s": time.process_time() - tic})
        for end in legs:
            end = tuple(map(float, end))
            ref = _gekko(vehicle, end, settings)
            tic = time.process_time()
            sol = backend.solve(START, end, name=str(end))
            fast = {"energy_J": sol.energy_J, "duration_s": sol.duration_s, "cpu_s": time.process_time() - tic,
                    "iterations": backend.iterations, "retried": sol.retried}
            rows.append({"case": label, "end": end, "gekko": ref, "casadi": fast,
                         "energy_rel_diff": (fast["energy_J"] - ref["energy_J"]) / ref["energy_J"],
                         "load": os.getloadavg()[0]})
    diffs = np.abs([r["energy_rel_diff"] for r in rows])
    return {"legs": rows, "builds": builds, "max_abs_energy_rel_diff": float(diffs.max()),
            "median_cpu_s": {k: float(np.median([r[k]["cpu_s"] for r in rows])) for k in ("gekko", "casadi")}}


def section(res: dict) -> list[str]:
    b = res["casadi_leg"]
    lines = ["", "## (l) Leg backends: GEKKO against the compiled CasADi problem (same legs, one run)", "",
             f"Start {START}; CPU seconds per leg (GEKKO: Python and its solver subprocess; CasADi: in process, "
             "its build per problem apart); energy difference (CasADi - GEKKO) / GEKKO.", "",
             "| case | end (m) | GEKKO CPU s | GEKKO its | CasADi CPU s | CasADi its | GEKKO J | CasADi J | diff | load |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in b["legs"]:
        g, c = r["gekko"], r["casadi"]
        lines.append(f"| {r['case']} | {r['end']} | {g['cpu_s']:.2f} | {g['iterations']} | {c['cpu_s']:.2f} | "
                     f"{c['iterations']} | {g['energy_J']:.2f} | {c['energy_J']:.2f} | "
                     f"{fmt_pct(r['energy_rel_diff'])} | {r['load']:.1f} |")
    builds = ", ".join(f"{d['case']}: {d['build_cpu_s']:.2f} s" for d in b["builds"])
    lines += ["", f"Median CPU per leg: GEKKO {b['median_cpu_s']['gekko']:.2f} s, CasADi "
              f"{b['median_cpu_s']['casadi']:.2f} s; largest energy difference {fmt_pct(b['max_abs_energy_rel_diff'])}. "
              f"CasADi builds (once per vehicle and settings): {builds}."]
    return lines
