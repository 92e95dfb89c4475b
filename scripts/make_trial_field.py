"""Write an ILLUSTRATIVE irregular breeding-trial field of N plots (default: ``data/fields/trial_200.geojson``),
for timing and scaling runs on fields larger than the 60-plot rice trial. The coordinates are made up, placed on
the Meseta de Ibague rice plateau (Tolima, Colombia) about 600 m east of ``make_rice_trial.py``'s trial; they are
not a surveyed trial.

Layout (deterministic for a given ``n_plots`` and ``seed``):

* plots are 3 m wide (along the row) by 5 m deep, separated by 1.5 m bunds; rows are 1.5 m apart (alleys), so
  the pitch is 4.5 m along a row and 6.5 m across rows (the shortest legs, 4.5 m, keep the leg solves quick: a
  2 m leg at 2 m/s takes IPOPT about 20 times longer than a 5 m one);
* rows run ``bearing`` degrees north of east, drawn from the seed in [25, 40) degrees (never along the grid);
* the outline is irregular: the west edge of row r is shifted by a seeded ragged slant (up to half a slot per row
  plus 0..2 slots of noise) and each row's length varies by -3..+3 slots around ``ceil(sqrt(1.44 N))`` (a
  roughly square trial);
* an access track, 4 m wide instead of an alley, runs along the rows through the middle of the trial (south of
  row ``ceil(rows / 2) + 1``, rows counted as filled);
* about 7 % of the slots are left empty (missing or discarded plots), drawn from the seed;
* rows are filled south to north, west to east, until N plots are placed; the last row is usually partial.
  Plot ids are ``R<row>-P<slot>`` (slot = position along the row, counting the empty slots), in that order in
  the file; properties carry ``block`` (replicate: groups of 4 rows), ``row``, ``slot`` and ``entry``;
* the take-off point (a Point with ``role: takeoff``, id ``S``) is on that track, in its middle, halfway along
  the rows' extent (so a pack that flies a few minutes reaches every plot and back; the nearest plot centre is
  at least 4.5 m away, as far as the nearest two plots are apart). Ground altitude 900 m, taken as flat.

Python: ``trial_field(n_plots, seed=0) -> dict`` (a GeoJSON FeatureCollection, the schema
``paper_repro.field.sources`` reads). Run: ``.venv/bin/python scripts/make_trial_field.py [--plots N]
[--seed S] [--out PATH]``."""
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

ANCHOR = Origin(lat=4.3950, lon=-75.1195, alt=900.0)   # first slot of row 1 (illustrative)
PLOT_W, PLOT_D = 3.0, 5.0     # m along the row, m across it
BUND, ALLEY = 1.5, 1.5        # m between plots in a row, m between rows
TRACK = 4.0                   # m, the access track through the middle (in place of one alley)
ROWS_PER_BLOCK = 4
MISSING_FRACTION = 0.07       # share of empty slots
BEARING_RANGE_DEG = (25.0, 40.0)
MAX_PLOTS = 20_000            # beyond this the field is kilometres wide: refuse
DECIMALS = 8                  # 1e-8 deg ~ 1 mm
DEFAULT_PLOTS = 200


def _geodetic(u: float, v: float, bearing_deg: float) -> list[float]:
    """Row coordinates (u along the rows, v across them, metres from the anchor) -> GeoJSON [lon, lat]."""
    t = math.radians(bearing_deg)
    x, y = u * math.cos(t) - v * math.sin(t), u * math.sin(t) + v * math.cos(t)
    lat, lon, _ = geodetic_from_local(ANCHOR, x, y, 0.0)
    return [round(float(lon), DECIMALS), round(float(lat), DECIMALS)]


def layout(n_plots: int, seed: int = 0) -> tuple[float, list[tuple[int, int, float, float]]]:
    """-> (bearing in degrees, [(row, slot, u0, v0)] for the N plots' south-west corners in row coordinates)."""
    if isinstance(n_plots, bool) or not isinstance(n_plots, int) or not 1 <= n_plots <= MAX_PLOTS:
        raise ValueError(f"n_plots must be a whole number in [1, {MAX_PLOTS}], got {n_plots!r}")
    rng = random.Random(f"trial-field/{seed}")
    bearing = round(rng.uniform(*BEARING_RANGE_DEG), 3)
    base = max(3, math.ceil(math.sqrt(1.44 * n_plots)))
    slant = rng.uniform(-0.5, 0.5)            # slots the west edge moves per row: a skewed outline
    pitch_u, pitch_v = PLOT_W + BUND, PLOT_D + ALLEY
    plots: list[tuple[int, int, float, float]] = []
    row = 0
    while len(plots) < n_plots:
        start = round(slant * row + rng.uniform(0.0, 2.0))
        length = max(2, base + rng.randint(-3, 3))
        for slot in range(length):
            if rng.random() < MISSING_FRACTION or len(plots) >= n_plots:
                continue
            plots.append((row + 1, slot + 1, (start + slot) * pitch_u, row * pitch_v))
        row += 1
    track = track_row(plots)
    return bearing, [(r, s, u, v + (TRACK - ALLEY if r >= track else 0.0)) for r, s, u, v in plots]


def track_row(plots: list[tuple[int, int, float, float]]) -> int:
    """The first row north of the access track."""
    return math.ceil(max(r for r, *_ in plots) / 2) + 1


def takeoff_uv(plots: list[tuple[int, int, float, float]]) -> tuple[float, float]:
    """The take-off point in row coordinates (module docstring): the middle of the track, halfway along."""
    us = [u for *_, u, _ in plots]
    v = (track_row(plots) - 1) * (PLOT_D + ALLEY) - ALLEY + TRACK / 2.0
    return round((min(us) + max(us) + PLOT_W) / 2.0, 3), v


def trial_field(n_plots: int, seed: int = 0) -> dict:
    """An illustrative irregular trial of ``n_plots`` polygon plots plus a take-off Point, as a GeoJSON
    FeatureCollection (see the module docstring for the layout). The same arguments give the same field."""
    bearing, plots = layout(n_plots, seed)
    entry_rng = random.Random(f"trial-field/{seed}/entries")
    rows = max(r for r, *_ in plots)
    width = max(2, len(str(rows)))
    swidth = max(2, len(str(max(s for _, s, *_ in plots))))
    features = []
    to_lon, to_lat = _geodetic(*takeoff_uv(plots), bearing)
    features.append({"type": "Feature", "properties": {"id": "S", "role": "takeoff", "name": "access track"},
                     "geometry": {"type": "Point", "coordinates": [to_lon, to_lat, ANCHOR.alt]}})
    for row, slot, u0, v0 in plots:
        corners = [(u0, v0), (u0 + PLOT_W, v0), (u0 + PLOT_W, v0 + PLOT_D), (u0, v0 + PLOT_D)]
        ring = [_geodetic(u, v, bearing) for u, v in corners]
        ring.append(ring[0])
        features.append({
            "type": "Feature",
            "properties": {"id": f"R{row:0{width}d}-P{slot:0{swidth}d}", "block": (row - 1) // ROWS_PER_BLOCK + 1,
                           "row": row, "slot": slot, "entry": f"E{entry_rng.randint(1, 50):02d}"},
            "geometry": {"type": "Polygon", "coordinates": [ring]}})
    return {"type": "FeatureCollection", "name": f"trial-{n_plots}",
            "description": f"ILLUSTRATIVE irregular {n_plots}-plot breeding trial (seed {seed}, rows at "
                           f"{bearing:g} deg north of east), Meseta de Ibague (Tolima, Colombia); made-up "
                           "coordinates, see scripts/make_trial_field.py",
            "features": features}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--plots", type=int, default=DEFAULT_PLOTS, help="number of plots (default 200)")
    ap.add_argument("--seed", type=int, default=0, help="layout seed (default 0)")
    ap.add_argument("--out", type=Path, default=None,
                    help="output file (default data/fields/trial_<N>.geojson)")
    args = ap.parse_args(argv)
    if not 1 <= args.plots <= MAX_PLOTS:
        print(f"error: --plots must be in [1, {MAX_PLOTS}], got {args.plots}", file=sys.stderr)
        return 2
    out = args.out or FIELDS_DIR / f"trial_{args.plots}.geojson"
    text = geojson_text(trial_field(args.plots, args.seed))
    json.loads(text)                       # the hand-joined layout must still be valid JSON
    atomic_write_text(out, text)
    print(f"wrote {out} ({args.plots} plots, seed {args.seed})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
