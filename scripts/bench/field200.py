"""(h) ``paper-repro plan`` end to end on an irregular trial field (``scripts/make_trial_field.py``): from an empty
cache, with a mission export, each run a fresh subprocess; the wall time, where it goes (the plan's ``--json``
``timing``: load, leg costs, route, sortie split, verification flights, export), the load average before and
after, and the energy gap to the plan made with exact leg costs everywhere.

The exact reference is the same command with ``--leg-costs exact`` on one worker (the machine's other core is left
to whoever else runs) and legs equal within ``merge_m`` sharing one solve (the trial's plots are on a rotated
grid: its 899 distinct neighbour and take-off legs are 239 problems to within a millimetre); its cache is kept in
``results/`` (``reference_cache``) so that it is solved once, not on every ``make bench``. The gap is the planned
(simulated) energy of the timed run over the reference's, minus one: both plans are flown by the same
simulation, so it measures only what the leg costs changed in the route and the split."""
from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from paper_repro import config

from . import targets

SCRIPT = config.REPO_ROOT / "scripts" / "make_trial_field.py"


def _field(plots: int, seed: int, work: Path) -> Path:
    shipped = config.FIELDS_DIR / f"trial_{plots}.geojson"
    if seed == 0 and shipped.exists():
        return shipped
    spec = importlib.util.spec_from_file_location("make_trial_field", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    path = work / f"trial_{plots}_{seed}.geojson"
    path.write_text(mod.render(mod.trial_field(plots, seed)), encoding="utf-8")
    return path


def plan_run(field: Path, cache: Path, export: Path, extra: list[str]) -> dict:
    """One ``paper-repro plan --json`` in a subprocess: wall, timing, load before/after, energy, sorties."""
    exe = Path(sys.executable).with_name("paper-repro")
    argv = [str(exe), "plan", str(field), "--export", str(export), "--cache-dir", str(cache), "--json", *extra]
    load0 = os.getloadavg()
    tic = time.perf_counter()
    done = subprocess.run(argv, capture_output=True, text=True)
    wall = time.perf_counter() - tic
    if done.returncode != 0:
        raise RuntimeError(f"plan failed: {done.stderr.strip().splitlines()[-1:]}")
    out = json.loads(done.stdout)
    return {"argv": argv[1:], "wall_s": wall, "load_before": list(load0), "load_after": list(os.getloadavg()),
            "timing": out["timing"], "energy_J": out["energy_J"], "cost_J": out["cost_J"],
            "sorties": len(out["sorties"]), "battery_swaps": out["battery_swaps"], "legs": out["legs"],
            "surrogate": out.get("surrogate", []), "exports": len(out["exports"]),
            "stderr_tail": done.stderr.strip().splitlines()[-2:]}


def run(quick: bool, work: Path) -> dict:
    t = targets.inputs("field200", quick)
    field = _field(t["plots"], t["seed"], work)
    cold = work / "field200-cold-cache"
    shutil.rmtree(cold, ignore_errors=True)
    timed = plan_run(field, cold, work / "field200" / "x.plan", list(t["fast_args"]))
    ref_cache = config.RESULTS_DIR / t["reference_cache"]
    reference = plan_run(field, ref_cache, work / "field200-ref" / "x.plan",
                         ["--leg-costs", "exact", "--workers", "1", "--merge-legs", f"{t['merge_m']:g}"])
    return {"plots": t["plots"], "seed": t["seed"], "field": str(field), "timed": timed, "reference": reference,
            "energy_gap": timed["energy_J"] / reference["energy_J"] - 1.0,
            "energy_gap_abs": abs(timed["energy_J"] / reference["energy_J"] - 1.0), "wall_s": timed["wall_s"]}


def section(res: dict) -> list[str]:
    f = res["field200"]
    tm, ref = f["timed"], f["reference"]
    stages = [k for k in tm["timing"] if k != "wall"]
    sur = tm["surrogate"][0] if tm["surrogate"] else None
    lines = ["", f"## (h) paper-repro plan on an irregular {f['plots']}-plot trial, empty cache, with export", "",
             f"Field {Path(f['field']).name}; `{' '.join(tm['argv'][:2])} ...` in a subprocess. Load average "
             f"(1 min) {tm['load_before'][0]:.1f} before, {tm['load_after'][0]:.1f} after (other jobs share the "
             "machine).", "", "| " + " | ".join(["wall s", *stages]) + " |", "|" + "---|" * (len(stages) + 1),
             "| " + " | ".join([f"{tm['wall_s']:.1f}", *(f"{tm['timing'][k]:.1f}" for k in stages)]) + " |", "",
             f"Leg costs: {tm['legs']['candidate']} candidate legs, {tm['legs']['solved']} exact solves besides "
             "the surrogate's"
             + (f" (surrogate: {sur['fit_solves']} fit + {sur['held_out_solves']} held-out, worst held-out error "
                f"{100 * sur['max_held_out_error']:.2g} %)" if sur else "") + ".",
             f"Energy {tm['energy_J'] / 1e3:.2f} kJ in {tm['sorties']} sorties against {ref['energy_J'] / 1e3:.2f} "
             f"kJ in {ref['sorties']} with exact leg costs everywhere ({ref['legs']['solved']} solves this run, "
             f"{ref['legs']['cache_hits']} from its kept cache; {ref['wall_s']:.0f} s): gap "
             f"{100 * f['energy_gap']:+.3f} %."]
    return lines
