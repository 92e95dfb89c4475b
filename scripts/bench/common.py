"""What several steps share: the paper map and leg settings a step's inputs name, time quantiles, number formats,
the load average around a measurement (:class:`LoadMonitor`) and the memory of a process tree (:class:`TreeMemory`)."""
from __future__ import annotations

import importlib.util
import json
import os
import resource
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Callable

import numpy as np

from gekko_models import LegSettings
from paper_repro import config
from paper_repro.fileio import geojson_text
from paper_repro.pipeline.map import MissionMap, load_map
from paper_repro.testing import sub_map


def paper_map(plots: int | None) -> MissionMap:
    """The paper map, or its start and first ``plots`` plots."""
    mission = load_map(config.PAPER_MAP)
    return mission if plots is None else sub_map(mission, plots)


def leg_settings(nodes: int | None) -> LegSettings:
    """1 m/s legs on ``nodes`` time points (None: the default grid)."""
    return LegSettings(speed=1.0) if nodes is None else LegSettings(speed=1.0, nodes=nodes)


def trial_field_function() -> Callable[[int, int], dict]:
    """``trial_field(n_plots, seed)`` of ``scripts/make_trial_field.py`` (a script, not a module of the package)."""
    spec = importlib.util.spec_from_file_location("make_trial_field",
                                                  config.REPO_ROOT / "scripts" / "make_trial_field.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.trial_field


def trial_field_path(plots: int, seed: int, work: Path) -> Path:
    """``data/fields/trial_<plots>.geojson`` when it is shipped and ``seed`` is 0; else the trial written to ``work``."""
    shipped = config.FIELDS_DIR / f"trial_{plots}.geojson"
    if seed == 0 and shipped.exists():
        return shipped
    path = work / f"trial_{plots}_{seed}.geojson"
    path.write_text(geojson_text(trial_field_function()(plots, seed)), encoding="utf-8")
    return path


def plan_json(args: list[str]) -> tuple[dict, dict]:
    """``paper-repro plan ARGS --json`` in a subprocess: its JSON, and the run (argv, wall_s, load before and after,
    the last lines of its stderr).
    A failed plan raises with the last line of its stderr."""
    argv = [str(Path(sys.executable).with_name("paper-repro")), "plan", *args, "--json"]
    load0 = os.getloadavg()
    tic = time.perf_counter()
    done = subprocess.run(argv, capture_output=True, text=True)
    wall = time.perf_counter() - tic
    if done.returncode != 0:
        raise RuntimeError(f"plan {' '.join(args)} failed: {done.stderr.strip().splitlines()[-1:]}")
    return json.loads(done.stdout), {"argv": argv[1:], "wall_s": wall, "load_before": list(load0),
                                     "load_after": list(os.getloadavg()),
                                     "stderr_tail": done.stderr.strip().splitlines()[-2:]}


def quantiles(values) -> dict:
    """Count, median, 90th percentile, min and max of a sample of seconds."""
    v = np.asarray(values, float)
    return {"n": int(v.size), "median_s": float(np.median(v)), "p90_s": float(np.percentile(v, 90)),
            "min_s": float(v.min()), "max_s": float(v.max())}


def fmt(x: float | None, digits: int = 3) -> str:
    """``x`` to ``digits`` significant digits; "n/a" for a missing number (a failed step)."""
    return "n/a" if x is None else f"{x:.{digits}g}"


def fmt_x(x: float | None) -> str:
    """A ratio, "2.29x"."""
    return "n/a" if x is None else f"{x:.3g}x"


def fmt_pct(x: float | None) -> str:
    """A fraction in per cent, "0.5 %"."""
    return "n/a" if x is None else f"{100 * x:.3g} %"


# --- the load of a shared machine ------------------------------------------------------------------------------
# A wall-time ratio measured while other jobs compete for the cores is not the ratio of the code (the Dask 1 -> 2
# worker figure was 1.75x on a quiet machine, 1.18x and 1.25x beside other jobs). Every step therefore records the
# 1-minute load average before and after it and the highest value sampled while it ran; a step whose load exceeded
# the core count is flagged, and a step whose headline is a ratio is run once more (both measurements kept).

CORES = os.cpu_count() or 1
LOAD_SAMPLE_S = 2.0       # seconds between load samples while a step runs (the 1-minute average moves slowly)


def load_now() -> float:
    """The 1-minute load average (runnable processes, this step's own included)."""
    return os.getloadavg()[0]


def load_is_high(load: float, cores: int = CORES) -> bool:
    """More runnable processes than cores: something else was competing with the measurement (a step that keeps
    its ``POOL`` = cores workers busy brings the load to about the core count by itself, not above it)."""
    return load > cores


def busy_cpu_s() -> float | None:
    """CPU seconds the whole machine has spent busy since boot (``/proc/stat``: all but idle and iowait); None
    where there is no ``/proc/stat``."""
    try:
        with open("/proc/stat") as f:
            fields = [int(v) for v in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    idle = fields[3] + (fields[4] if len(fields) > 4 else 0)
    return (sum(fields[:8]) - idle) / os.sysconf("SC_CLK_TCK")


def own_cpu_s() -> float:
    """CPU seconds of this process and its finished (reaped) descendants."""
    return sum(getattr(resource.getrusage(who), f) for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)
               for f in ("ru_utime", "ru_stime"))


class _Sampling:
    """A daemon thread calling :meth:`sample` every ``sample_s`` while a ``with`` block runs (between
    :meth:`_start_sampling` and :meth:`_stop_sampling`)."""

    def __init__(self, sample_s: float):
        self.sample_s = sample_s
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def sample(self) -> object:
        raise NotImplementedError

    def _run(self) -> None:
        while not self._stop.wait(self.sample_s):
            self.sample()

    def _start_sampling(self) -> None:
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _stop_sampling(self) -> None:
        self._stop.set()
        self._thread.join()


class LoadMonitor(_Sampling):
    """``with LoadMonitor() as m: ...``: the 1-minute load average before, after and at its highest while the
    block ran (sampled every ``LOAD_SAMPLE_S`` by a daemon thread), and the cores that other processes kept busy
    meanwhile (the machine's busy CPU time less this process tree's, over the wall time: the direct measure of
    competition, valid when the block's descendants have been reaped by its end), as :meth:`record`."""

    def __init__(self, sample_s: float = LOAD_SAMPLE_S):
        super().__init__(sample_s)
        self.before = self.after = self.peak = None
        self.others_cores: float | None = None

    def sample(self) -> float:
        self.peak = max(self.peak, load_now())
        return self.peak

    def __enter__(self) -> "LoadMonitor":
        self.before = self.peak = load_now()
        self._cpu0, self._own0, self._t0 = busy_cpu_s(), own_cpu_s(), time.perf_counter()
        self._start_sampling()
        return self

    def __exit__(self, *exc) -> None:
        self._stop_sampling()
        self.after = load_now()
        self.peak = max(self.peak, self.after)
        cpu1, wall = busy_cpu_s(), time.perf_counter() - self._t0
        if cpu1 is not None and self._cpu0 is not None and wall > 0:
            self.others_cores = max(0.0, (cpu1 - self._cpu0) - (own_cpu_s() - self._own0)) / wall

    def record(self) -> dict:
        """``load_before``, ``load_after``, ``load_peak`` (1-minute averages), ``cores``, ``others_cpu_cores``
        (None without /proc/stat) and ``load_high``:
        whether the load before or after exceeded the core count (the peak is shown, not judged: it includes the
        step's own processes at their busiest)."""
        return {"load_before": self.before, "load_after": self.after, "load_peak": self.peak, "cores": CORES,
                "others_cpu_cores": self.others_cores, "load_high": load_is_high(max(self.before, self.after))}


def quieter(first: dict, second: dict) -> tuple[dict, dict]:
    """(kept, other) of two runs of one step, each with :meth:`LoadMonitor.record`'s keys: the run that other
    processes competed with less (fewer cores busy with them; where that is unknown, the lower of the larger of
    the load before and after) is the one reported; the other is kept beside it. A tie keeps the first."""
    def load(r: dict) -> float:
        if first.get("others_cpu_cores") is not None and second.get("others_cpu_cores") is not None:
            return r["others_cpu_cores"]
        return max(r["load_before"], r["load_after"])

    return (second, first) if load(second) < load(first) else (first, second)


# --- memory of a process tree ----------------------------------------------------------------------------------

class TreeMemory(_Sampling):
    """``with TreeMemory(pid) as m: ...``: the peak, over samples every ``sample_s``, of the summed resident memory
    (RSS) of process ``pid`` (default: this one) and all its descendants (pool workers, solver processes, Dask
    nannies and workers, subprocesses), in MB, as ``m.peak_mb``; ``m.peak_processes``: how many processes there
    were at that peak. A sum of RSS counts pages shared between processes once per process: an upper bound of the
    memory the tree needs. ``extra``: a callable giving more pids to add (a cluster started elsewhere)."""

    def __init__(self, pid: int | None = None, sample_s: float = 0.2, extra=None):
        import psutil

        super().__init__(sample_s)
        self._psutil = psutil
        self.root = psutil.Process(pid or os.getpid())
        self.extra = extra
        self.peak_mb, self.peak_processes = 0.0, 0

    def sample(self) -> float:
        ps = self._psutil
        procs = {self.root.pid: self.root}
        try:
            procs.update({c.pid: c for c in self.root.children(recursive=True)})
        except ps.Error:
            pass
        for pid in (self.extra() if self.extra else ()):
            try:
                procs.setdefault(pid, ps.Process(pid))
            except ps.Error:
                pass
        total = 0
        for proc in procs.values():
            try:
                total += proc.memory_info().rss
            except ps.Error:             # ended between the listing and the read
                pass
        mb = total / 2 ** 20
        if mb > self.peak_mb:
            self.peak_mb, self.peak_processes = mb, len(procs)
        return mb

    def __enter__(self) -> "TreeMemory":
        self.sample()
        self._start_sampling()
        return self

    def __exit__(self, *exc) -> None:
        self._stop_sampling()
