"""(k) Real physics as the planner's default (issue 21): ``paper-repro plan`` with its defaults (the IRIS on its own
pack, the realistic energy model, each leg at its optimal duration, CasADi legs, the mean-power surrogate), each
run a fresh subprocess: the rice trial from an empty cache and again warm, and the 200-plot trial in a 5 m/s wind
from an empty cache. Wall and CPU seconds (the subprocess tree's ``getrusage``), the load before and after, where
the time goes (``timing``), the solves, the surrogate's held-out errors, sorties and energy."""
from __future__ import annotations

import resource
import tempfile
from pathlib import Path

from paper_repro import config

from . import targets
from .common import fmt, plan_json


def _children_cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def plan_run(field: Path, cache: Path, extra: list[str]) -> dict:
    """One ``paper-repro plan FIELD --cache-dir CACHE --json EXTRA`` in a subprocess, with its CPU seconds."""
    cpu0 = _children_cpu_s()
    out, run = plan_json([str(field), "--cache-dir", str(cache), *extra])
    return {**run, "cpu_s": _children_cpu_s() - cpu0, "timing": out["timing"], "energy_J": out["energy_J"],
            "cost_J": out["cost_J"], "duration_s": out["duration_s"], "sorties": len(out["sorties"]),
            "legs": out["legs"], "surrogate": out["surrogate"], "profile": out["profile"],
            "leg_solver": out["leg_solver"], "battery": out["battery"]["name"]}


def run(quick: bool, work: Path) -> dict:
    t = targets.inputs("realistic", quick)
    out = {}
    with tempfile.TemporaryDirectory(dir=work) as tmp:
        rice, cache = config.FIELDS_DIR / f"{t['small']}.geojson", Path(tmp) / "rice"
        out["rice_cold"] = plan_run(rice, cache, list(t["args"]))
        out["rice_warm"] = plan_run(rice, cache, list(t["args"]))
        big = config.FIELDS_DIR / f"{t['large']}.geojson"
        out["large_wind_cold"] = plan_run(big, Path(tmp) / "large", [*t["args"], "--wind", t["wind"]])
    out.update(fields=[t["small"], t["large"]], wind=t["wind"],
               rice_cold_s=out["rice_cold"]["wall_s"], rice_warm_s=out["rice_warm"]["wall_s"],
               large_wind_cold_s=out["large_wind_cold"]["wall_s"],
               surrogate_max_err=max(m["max_held_out_error"] for r in ("rice_cold", "large_wind_cold")
                                     for m in out[r]["surrogate"]))
    return out


def section(res: dict) -> list[str]:
    s = res["realistic"]
    lines = ["", "## (k) Real physics by default: the realistic model, each leg at its optimal speed", "",
             f"`paper-repro plan FIELD --json` with its defaults ({s['rice_cold']['battery']}, "
             f"{s['rice_cold']['leg_solver']} legs), each a subprocess; the large field in a {s['wind']} wind "
             "(m/s, from degrees).", "",
             "| run | wall s | CPU s | load before | solved | surrogate worst held-out | sorties | energy kJ | "
             "leg costs s | route s | verification s |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name in ("rice_cold", "rice_warm", "large_wind_cold"):
        r = s[name]
        err = max((m["max_held_out_error"] for m in r["surrogate"]), default=None)
        lines.append(f"| {name} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} | {r['load_before'][0]:.1f} | "
                     f"{r['legs']['solved']} | {'-' if err is None else f'{100 * err:.3g} %'} | {r['sorties']} | "
                     f"{r['energy_J'] / 1e3:.2f} | {fmt(r['timing']['leg costs'])} | {fmt(r['timing']['route'])} | "
                     f"{fmt(r['timing']['verification flights'])} |")
    return lines
