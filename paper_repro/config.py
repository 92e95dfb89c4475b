"""Paths and settings in one place. Raw inputs live in ``data/`` and are never written by a run; the one generated
file there, ``data/params/paper_calibrated.yaml``, is written only by ``scripts/calibrate.py``. Generated output
goes to ``results/`` (git-ignored)."""
from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
DATA_DIR = REPO_ROOT / "data"
PARAMS_DIR = DATA_DIR / "params"
MAPS_DIR = DATA_DIR / "maps"
SCENARIOS_DIR = DATA_DIR / "scenarios"
PUBLISHED_DIR = DATA_DIR / "published"
FIELDS_DIR = DATA_DIR / "fields"
RESULTS_DIR = REPO_ROOT / "results"

# The vehicles and packs the commands default to, one name each (docs/vehicles-and-batteries.md says which uses which).
REFERENCE_VEHICLE = PARAMS_DIR / "morbidi2016.yaml"    # reference [8]'s quadrotor as published: the reproduction's
CALIBRATED_VEHICLE = PARAMS_DIR / "paper_calibrated.yaml"  # the same, damped to the paper's energies: the plan's
                                                       # with the paper's energy models
IRIS_VEHICLE = PARAMS_DIR / "iris.yaml"                # the 3DR IRIS of the realistic energy model: power's and
                                                       # the plan's
PAPER_PACK = PARAMS_DIR / "battery_3s.yaml"            # the 3S pack of the paper's Module 4: the reproduction's
PHANTOM2_PACK = PARAMS_DIR / "phantom2_pack.yaml"      # the same model at a Phantom 2 pack's capacity: the plan's
                                                       # with the paper's energy models
IRIS_PACK = PARAMS_DIR / "iris_pack.yaml"              # the same model at the IRIS+ pack's capacity: the plan's
PAPER_MAP = MAPS_DIR / "paper_fig3.yaml"

CACHE_ENV = "PAPER_REPRO_CACHE"
SCHEDULER_ENV = "PAPER_REPRO_SCHEDULER"


def cache_dir(override: str | os.PathLike | None = None) -> Path:
    """Leg-cost cache folder: ``override``, else $PAPER_REPRO_CACHE, else ``results/cache``."""
    if override:
        return Path(override)
    env = os.environ.get(CACHE_ENV)
    return Path(env) if env else RESULTS_DIR / "cache"


def available_memory_bytes() -> int:
    """Memory this machine can give a run now (bytes): Linux's MemAvailable, else the physical memory, else
    4 GB. The bounds on sizes of ``--help`` (leg nodes, workers, simulation steps, samples) are derived from it."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        return 4 * 10**9


def gigabytes(n_bytes: float) -> str:
    """``n_bytes`` for a message, to 3 digits: '0.525 MB', '310 MB', '2.5 GB', '1.89 TB'."""
    for unit, size in (("TB", 1e12), ("GB", 1e9)):
        if n_bytes >= size:
            return f"{n_bytes / size:.3g} {unit}"
    return f"{n_bytes / 1e6:.3g} MB"
