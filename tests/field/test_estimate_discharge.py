"""The battery estimate's constant-power discharge (``sorties.estimate.discharge_pieces``) gives the numbers of
``battery.simulate_discharge`` on the same time grid, to the last bit, over ordinary, near-cut-off and
undeliverable pieces. Cheap: no flight, no solve."""
from __future__ import annotations

import math
import random

import numpy as np
import pytest

from paper_repro import config
from paper_repro.field.sorties.estimate import ESTIMATE_DT, discharge_pieces
from paper_repro.pipeline.battery import load_battery, simulate_discharge

PACK = load_battery(config.PARAMS_DIR / "phantom2_pack.yaml")


def _reference(battery, pieces, soc, i_filt, dt):
    """The estimate's discharge as it was written: one ``simulate_discharge`` call per piece."""
    ok = True
    for energy_J, duration_s in pieces:
        if duration_s <= 0.0:
            continue
        if not (ok and soc > 0.0):
            return math.nan, math.nan, False
        steps = max(1, math.ceil(duration_s / dt - 1e-9))
        run = simulate_discharge(battery, np.linspace(0.0, duration_s, steps + 1), energy_J / duration_s, soc,
                                 i_filt)
        soc, i_filt = float(run.soc[-1]), float(run.i_filt[-1])
        ok = run.cutoff_index is None and math.isfinite(soc)
    return soc, i_filt, ok


def _same(a, b):
    return all((x == y) or (isinstance(x, float) and math.isnan(x) and math.isnan(y)) for x, y in zip(a, b))


@pytest.mark.parametrize("seed", range(4))
def test_inline_discharge_is_bitwise_simulate_discharge(seed):
    rng = random.Random(seed)
    outcomes = set()
    for _ in range(150):
        pieces = [(rng.uniform(0, 900) * d, d) for d in (rng.choice([0.0, 0.37, 1.0, 2.5, rng.uniform(0.1, 90)])
                                                         for _ in range(rng.randint(1, 6)))]
        soc, filt = rng.uniform(0.05, 1.0), rng.choice([0.0, rng.uniform(0, 60)])
        dt = rng.choice([ESTIMATE_DT, 0.3, 2.0])
        got, want = discharge_pieces(PACK, pieces, soc, filt, dt), _reference(PACK, pieces, soc, filt, dt)
        assert _same(got, want), (pieces, soc, filt, dt, got, want)
        outcomes.add(want[2] if math.isfinite(want[0]) else "nan")
    assert {True, False} <= outcomes          # both feasible and cut-off pieces were compared


def test_undeliverable_power_and_empty_pack():
    for pieces, soc in (([(1e7 * 5.0, 5.0)], 0.9), ([(400.0 * 600, 600.0)], 0.06), ([(400.0, 1.0)], 0.0001)):
        assert _same(discharge_pieces(PACK, pieces, soc, 0.0, ESTIMATE_DT),
                     _reference(PACK, pieces, soc, 0.0, ESTIMATE_DT))
