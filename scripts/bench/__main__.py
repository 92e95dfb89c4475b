"""``make bench``: scale and speed measurements, written to results/bench.json and results/bench.md.

Each step runs in its own subprocess (so its peak memory, ``getrusage`` of the step and of its solver / worker
processes, is its own), one after the other on this machine, and every comparison inside a step is measured side
by side in that one run. One module per step; their inputs and the targets are data in ``targets.py``:

  matrix      paper-map eq. 14 matrix: naive (one solve per directed pair, no symmetry, no cache) vs ours
              (deduplicated, cold cache), both on a 2-process pool
  leg         per-leg solve time (serial) and the energy change on a grid twice as fine; a node-count study
  route       exhaustive / brute force / held-karp / ortools on seeded random instances (6 to 200 plots)
  route_quality  every route heuristic (hgs, OR-Tools settings, PyVRP, VROOM) on six TSPLIB instances, closed tours
              and open paths, against their optima at the default budget (wall and CPU seconds, load)
  casadi_leg  the leg problem on GEKKO and on the compiled CasADi problem, the same legs side by side: CPU s,
              iterations, the energy difference (paper model at 2 m/s; IRIS realistic, free time, still air and wind;
              the plan's optimal profile in wind)
  simulation  Module 4 per trajectory at the paper's tm = 0.166 ms integration step and at the default step
  reproduce   ``paper-repro reproduce`` with an empty, then a warm cache (subprocess, temp folders)
  dask        a 30-plot irregular field's exact matrix on 1 vs 2 Dask workers; surrogate vs exact (wall, error,
              route), and the surrogate route on the paper map
  field200    ``paper-repro plan`` on an irregular 200-plot trial from an empty cache with export: wall, per-stage
              breakdown, load, and the energy gap to the plan with exact leg costs everywhere

  scaling     ``paper-repro plan`` on trials of 50 to 2000 plots on a 2-worker Dask LocalCluster (--scheduler,
              --neighbours): wall, peak memory of the process tree, solves, the route's gap to a 1-tree bound
  sorties     ``paper-repro plan --sorties split`` vs ``--sorties vrp`` on the rice trial and a 200-plot trial:
              sorties, battery swaps, simulated energy, wall
  realistic   ``paper-repro plan`` with its defaults (realistic model, per-leg optimal profiles): the rice trial
              cold and warm, the 200-plot trial in a 5 m/s wind cold: wall, CPU, load, solves, held-out error

The plan steps field200, scaling and sorties run the paper's model (``--energy-model paper``), the plan's default
before real physics became it; ``realistic`` measures the default.

Every step records the load average before and after it and the cores other processes kept busy meanwhile; a
step whose load was above the core count is flagged, and a ratio step (targets.RATIO_STEPS) is run once more,
both runs kept in bench.json (the quieter one reported).

``--quick`` runs every step on small inputs (a smoke test, about a minute) and writes bench_quick.{json,md}.
"""
from __future__ import annotations

import argparse
import datetime as dt
import importlib
import json
import operator
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
if not __package__:
    # run as ``python scripts/bench``: Python put this folder first on sys.path, where the step module dask.py
    # would shadow the dask package; import the folder as the package ``bench`` instead
    sys.path[:] = [str(HERE.parent)] + [p for p in sys.path if Path(p).resolve() != HERE]

from bench.common import CORES, LoadMonitor, fmt, fmt_pct, fmt_x, quieter
from bench.targets import MEASURES, POOL, RATIO_STEPS, STEPS, THRESHOLDS
from paper_repro import config
from paper_repro.fileio import atomic_write_text

OPS = {">=": operator.ge, "<=": operator.le, "<": operator.lt}
UNITS = {"x": fmt_x, "%": fmt_pct, "s": lambda v: f"{fmt(v)} s", "plots": lambda v: "n/a" if v is None else f"{v:d}",
         "GiB": lambda v: f"{fmt(v)} GiB"}
BOUNDS = {"x": lambda b: f"{b:g}", "%": lambda b: f"{100 * b:g}", "s": lambda b: f"{b:g}", "plots": lambda b: f"{b:d}",
          "GiB": lambda b: f"{b:g}"}


def step_module(name: str):
    """The module of step ``name``: ``run(quick, work) -> dict`` and ``section(results) -> markdown lines``."""
    return importlib.import_module(f"bench.{name}")


def run_step(name: str, quick: bool, work: Path, out_file: Path) -> None:
    tic = time.perf_counter()
    result = step_module(name).run(quick, work)
    result["step_wall_s"] = time.perf_counter() - tic
    kb = 1024.0  # ru_maxrss is in KiB on Linux
    result["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / kb
    result["peak_rss_children_mb"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / kb
    out_file.write_text(json.dumps(result, indent=1, default=float))


def measure_step(argv: list[str], out_file: Path) -> dict:
    """Run one step's subprocess: its result with the load around it (``common.LoadMonitor.record``), or
    ``{"error": last stderr line, ...load}``."""
    out_file.unlink(missing_ok=True)
    with LoadMonitor() as load:
        done = subprocess.run(argv, capture_output=True, text=True)
    if done.returncode != 0 or not out_file.exists():
        return {"error": (done.stderr.strip().splitlines() or ["no output"])[-1], **load.record()}
    return {**json.loads(out_file.read_text()), **load.record()}


def measure_with_repeat(name: str, argv: list[str], out_file: Path) -> dict:
    """:func:`measure_step`, run once more when the step is one of ``RATIO_STEPS`` and its load was high: then the
    quieter run (``common.quieter``) with ``repeated`` and the other run under ``other_run``."""
    result = measure_step(argv, out_file)
    if "error" in result or not result["load_high"] or name not in RATIO_STEPS:
        return result
    print(f"bench: {name}: load {max(result['load_before'], result['load_after']):.1f} above {CORES} cores, "
          "repeating once", file=sys.stderr, flush=True)
    again = measure_step(argv, out_file)
    if "error" in again:
        return {**result, "repeated": True, "other_run": again}
    kept, other = quieter(result, again)
    return {**kept, "repeated": True, "other_run": other}


def machine() -> dict:
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=config.REPO_ROOT, capture_output=True,
                            text=True).stdout.strip()
    return {"python": platform.python_version(), "platform": platform.platform(), "cpus": os.cpu_count(),
            "commit": commit, "load_average_start": os.getloadavg()}


def ratios(res: dict) -> dict:
    """The headline numbers (``MEASURES``); None where the step failed or did not run."""
    def get(step, *path):
        d = res.get(step, {})
        for k in path:
            if not isinstance(d, dict) or k not in d:
                return None
            d = d[k]
        return d

    return {name: get(*path) for name, path in MEASURES.items()}


def targets(r: dict) -> list[tuple[str, str, bool | None]]:
    """(label, measured, met) of each threshold; met is None when its number is missing."""
    rows = []
    for t in THRESHOLDS:
        value = r[t["measure"]]
        measured = UNITS[t["unit"]](value)
        if "aside" in t:
            text, other = t["aside"]
            measured += f" ({text}: {UNITS[t['unit']](r[other])})"
        met = None if value is None else bool(OPS[t["op"]](value, t["bound"]))
        rows.append((t["label"].format(BOUNDS[t["unit"]](t["bound"])), measured, met))
    return rows


def markdown(bench: dict) -> str:
    res, r = bench["steps"], bench["ratios"]
    m = bench["machine"]
    lines = [f"# Benchmarks{' (--quick smoke run: small inputs, not the real numbers)' if bench['quick'] else ''}",
             "", f"Run {bench['started']} on {m['platform']}, {m['cpus']} CPUs, Python {m['python']}, commit "
             f"{m['commit']}; load average at start {m['load_average_start'][0]:.2f} (the machine is shared, "
             f"so walls include other users' load). Each step ran in its own process, one after the other; "
             f"parallel runs use {POOL} worker processes.", "", "## Targets", "",
             "| target | measured | met |", "|---|---|---|"]
    for t, (name, value, ok) in zip(THRESHOLDS, targets(r)):
        step = res.get(MEASURES[t["measure"]][0], {})
        value += f" (load high: {load_text(step)})" if step.get("load_high") else ""
        lines.append(f"| {name} | {value} | {'yes' if ok else 'no' if ok is not None else 'n/a'} |")
    for name in STEPS:
        if name in res and "error" not in res[name]:
            lines += step_module(name).section(res)
    lines += ["", "## (g) Peak memory and load per step", "", "| step | wall s | peak RSS MB (step) | peak RSS MB "
              "(largest child: pool worker, solver, subprocess) | load before / after (cores busy with other "
              "processes) |", "|---|---|---|---|---|"]
    for name in STEPS:
        d = res.get(name, {})
        if "error" in d:
            lines.append(f"| {name} | failed: {d['error']} | | | {load_text(d)} |")
        elif d:
            other = d.get("other_run", {})
            took = other.get("error") or f"{other.get('step_wall_s', float('nan')):.1f} s"
            rerun = "" if not d.get("repeated") else f"; repeated, the other run: {took} at {load_text(other)}"
            lines.append(f"| {name} | {d['step_wall_s']:.1f} | {d['peak_rss_mb']:.0f} | "
                         f"{d['peak_rss_children_mb']:.0f} | {load_text(d)}{rerun} |")
    lines += ["", f"Load: the 1-minute load average before and after the step, HIGH above the {CORES} cores (a "
              f"step flagged so measured beside other jobs; one whose headline is a ratio, {', '.join(RATIO_STEPS)}, "
              "is run once more and the quieter run reported); cores busy with other processes: the machine's "
              "busy CPU time during the step less the step's own, over its wall time."]
    return "\n".join(lines) + "\n"


def load_text(d: dict) -> str:
    """'1.2 / 2.3 HIGH (0.4)': a step's load before / after, its flag, and the cores other processes kept busy."""
    if "load_before" not in d:
        return "n/a"
    others = d.get("others_cpu_cores")
    return (f"{d['load_before']:.1f} / {d['load_after']:.1f}{' HIGH' if d['load_high'] else ''}"
            + ("" if others is None else f" ({others:.1f})"))


def main() -> int:
    ap = argparse.ArgumentParser(prog="scripts/bench", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small inputs: a smoke run of every step")
    ap.add_argument("--out", default=str(config.RESULTS_DIR), help="folder for bench.json and bench.md")
    ap.add_argument("--steps", default=",".join(STEPS), help=f"comma-separated subset of {', '.join(STEPS)}")
    ap.add_argument("--step", default=None, help=argparse.SUPPRESS)        # internal: run one step
    ap.add_argument("--step-out", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--work", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.step:
        run_step(args.step, args.quick, Path(args.work), Path(args.step_out))
        return 0
    steps = [s.strip() for s in args.steps.split(",") if s.strip()]
    unknown = [s for s in steps if s not in STEPS]
    if unknown:
        ap.error(f"unknown step {unknown[0]!r}")
    bench = {"started": dt.datetime.now().isoformat(timespec="seconds"), "quick": args.quick, "machine": machine(),
             "steps": {}}
    with tempfile.TemporaryDirectory(prefix="paper-repro-bench-") as tmp:
        work = Path(tmp)
        for name in steps:
            print(f"bench: {name} ...", file=sys.stderr, flush=True)
            out_file = work / f"{name}.json"
            argv = [sys.executable, str(HERE), "--step", name, "--step-out", str(out_file), "--work", str(work)]
            result = measure_with_repeat(name, argv + (["--quick"] if args.quick else []), out_file)
            bench["steps"][name] = result
            if "error" in result:
                print(f"bench: {name} FAILED: {result['error']}", file=sys.stderr)
                continue
            print(f"bench: {name} done in {result['step_wall_s']:.1f} s (load {result['load_before']:.1f} -> "
                  f"{result['load_after']:.1f}{', HIGH' if result['load_high'] else ''})", file=sys.stderr)
    bench["machine"]["load_average_end"] = os.getloadavg()
    bench["ratios"] = ratios(bench["steps"])
    bench["targets"] = [{"target": t, "measured": v, "met": ok} for t, v, ok in targets(bench["ratios"])]
    stem = "bench_quick" if args.quick else "bench"
    out = Path(args.out)
    atomic_write_text(out / f"{stem}.json", json.dumps(bench, indent=1, default=float) + "\n")
    atomic_write_text(out / f"{stem}.md", markdown(bench))
    print(f"bench: wrote {out / (stem + '.json')} and {out / (stem + '.md')}", file=sys.stderr)
    return 0 if all("error" not in v for v in bench["steps"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
