"""Write ``data/fields/rice_trial_60.geojson``: an ILLUSTRATIVE 60-plot rice variety trial on the Meseta de
Ibague (Tolima, Colombia), the irrigated rice plateau east of Ibague city. The coordinates are made up, placed on
that farmland about 3 km south-south-east of Perales airport; they are not a surveyed trial.

Layout (deterministic, no inputs): a randomized complete block design of 20 entries (T01..T20; T01 and T02 are
checks) in 3 blocks (replicates). Each block is one row of 20 plots, 5 m wide (along the row) by 10 m deep,
separated by 1 m bunds; blocks are 4.5 m apart (alleys), so the trial is 119 m x 39 m. Plots are numbered west to
east within a block, blocks south to north: ids B1-P01 ... B3-P20, in that order in the file. The rows run
20 degrees north of east (the trial is not aligned with the grid). The take-off point (a Point with
``role: takeoff``) is on the access track 6 m beyond the south-west corner of block 1. Ground altitude 900 m
(approximate for the plateau; the whole trial is taken as flat). Entries are assigned to plots in each block by a
seeded shuffle (seed 60), the same on every run.

Run: ``.venv/bin/python scripts/make_rice_trial.py [--out PATH]``."""
from __future__ import annotations

import argparse
import json
import math
import random
import sys
from pathlib import Path


sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from paper_repro.config import FIELDS_DIR  # noqa: E402
from paper_repro.fileio import atomic_write_text, geojson_text  # noqa: E402
from paper_repro.field.geodesy import geodetic_from_local  # noqa: E402
from paper_repro.pipeline.map import Origin  # noqa: E402

ANCHOR = Origin(lat=4.3950, lon=-75.1250, alt=900.0)   # south-west corner of block 1 (illustrative)
BEARING_DEG = 20.0          # rows run this many degrees north of east
BLOCKS, PLOTS = 3, 20
PLOT_W, PLOT_D = 5.0, 10.0  # m along the row, m across it
BUND, ALLEY = 1.0, 4.5      # m between plots in a block, m between blocks
TAKEOFF_UV = (-6.0, -6.0)   # m from the anchor, in row coordinates
SEED = 60
DECIMALS = 8                # 1e-8 deg ~ 1 mm


def _geodetic(u: float, v: float) -> list[float]:
    """Row coordinates (u along the rows, v across them, metres from the anchor) -> GeoJSON [lon, lat]."""
    t = math.radians(BEARING_DEG)
    x, y = u * math.cos(t) - v * math.sin(t), u * math.sin(t) + v * math.cos(t)
    lat, lon, _ = geodetic_from_local(ANCHOR, x, y, 0.0)
    return [round(float(lon), DECIMALS), round(float(lat), DECIMALS)]


def _entries() -> list[list[int]]:
    rng = random.Random(SEED)
    blocks = []
    for _ in range(BLOCKS):
        order = list(range(1, PLOTS + 1))
        rng.shuffle(order)
        blocks.append(order)
    return blocks


def build() -> dict:
    features = []
    to_lon, to_lat = _geodetic(*TAKEOFF_UV)
    features.append({"type": "Feature", "properties": {"id": "S", "role": "takeoff", "name": "access track"},
                     "geometry": {"type": "Point", "coordinates": [to_lon, to_lat, ANCHOR.alt]}})
    for b, entries in enumerate(_entries()):
        v0 = b * (PLOT_D + ALLEY)
        for p, entry in enumerate(entries):
            u0 = p * (PLOT_W + BUND)
            corners = [(u0, v0), (u0 + PLOT_W, v0), (u0 + PLOT_W, v0 + PLOT_D), (u0, v0 + PLOT_D)]
            ring = [_geodetic(u, v) for u, v in corners]
            ring.append(ring[0])
            features.append({
                "type": "Feature",
                "properties": {"id": f"B{b + 1}-P{p + 1:02d}", "block": b + 1, "plot": p + 1,
                               "treatment": f"T{entry:02d}",
                               "variety": {1: "Check A", 2: "Check B"}.get(entry, f"Line {entry:02d}")},
                "geometry": {"type": "Polygon", "coordinates": [ring]}})
    return {"type": "FeatureCollection", "name": "rice-trial-60",
            "description": "ILLUSTRATIVE 60-plot rice trial, Meseta de Ibague (Tolima, Colombia); made-up "
                           "coordinates, see scripts/make_rice_trial.py",
            "features": features}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=FIELDS_DIR / "rice_trial_60.geojson")
    args = ap.parse_args(argv)
    text = geojson_text(build())
    json.loads(text)                       # the hand-joined layout must still be valid JSON
    atomic_write_text(args.out, text)
    print(f"wrote {args.out} ({BLOCKS * PLOTS} plots)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
