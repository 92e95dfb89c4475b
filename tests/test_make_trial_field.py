"""scripts/make_trial_field.py: the irregular N-plot trial used for the 200-plot timing and the scaling runs."""
from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from paper_repro.config import FIELDS_DIR, REPO_ROOT
from paper_repro.field.sources import read_field

SCRIPT = REPO_ROOT / "scripts" / "make_trial_field.py"
TRIAL = FIELDS_DIR / "trial_200.geojson"


def _module():
    spec = importlib.util.spec_from_file_location("make_trial_field", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _row_angle_deg(m, field, row: int) -> float:
    """Direction of a row's line of plot centres (least squares), degrees in [0, 180)."""
    pts = np.array([(m.point(i).x, m.point(i).y) for i in m.plot_ids if field.properties[i]["row"] == row])
    centred = pts - pts.mean(axis=0)
    _, _, vt = np.linalg.svd(centred)
    return math.degrees(math.atan2(vt[0][1], vt[0][0])) % 180.0


def test_shipped_trial_loads_with_200_distinct_plots_in_rotated_rows():
    field = read_field(TRIAL)
    m = field.mission
    assert len(m.waypoints) == 200 and len(set(m.plot_ids)) == 200
    assert m.start.id == "S" and (m.start.x, m.start.y) == (0.0, 0.0)
    xy = np.array([(w.x, w.y) for w in m.waypoints])
    # distinct positions, no two plot centres closer than the 4.5 m pitch along a row (no overlapping plots)
    d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    np.fill_diagonal(d, np.inf)
    assert d.min() == pytest.approx(4.5, abs=0.01)
    # rows are straight lines far from the axes, all at the bearing in the file's description
    bearing = float(json.loads(TRIAL.read_text(encoding="utf-8"))["description"].split("rows at ")[1].split()[0])
    assert 25 <= bearing < 40
    for row in (1, 5, 10):
        assert _row_angle_deg(m, field, row) == pytest.approx(bearing, abs=0.05)
    # irregular: rows of different lengths, some slots empty
    rows = {}
    for i in m.plot_ids:
        rows.setdefault(field.properties[i]["row"], []).append(field.properties[i]["slot"])
    assert len({len(s) for s in rows.values()}) > 3
    assert any(max(s) - min(s) + 1 > len(s) for s in rows.values())
    # the take-off point on the track in the middle: no plot within 4.5 m, every plot within 70 m (a Phantom 2
    # pack's reach there and back with the RTL climb, 20 % reserve)
    r = np.hypot(xy[:, 0], xy[:, 1])
    assert r.min() >= 4.5 and r.max() < 70


def test_shipped_trial_is_regenerated_byte_for_byte(tmp_path):
    out = tmp_path / "trial.geojson"
    subprocess.run([sys.executable, str(SCRIPT), "--plots", "200", "--seed", "0", "--out", str(out)],
                   check=True, capture_output=True)
    assert out.read_bytes() == TRIAL.read_bytes()


def test_trial_field_is_deterministic_and_seeded():
    mod = _module()
    a, b, c = mod.trial_field(57, seed=3), mod.trial_field(57, seed=3), mod.trial_field(57, seed=4)
    assert a == b and a != c
    plots = [f for f in a["features"] if f["properties"].get("role") != "takeoff"]
    assert len(plots) == 57 and len({f["properties"]["id"] for f in plots}) == 57
    with pytest.raises(ValueError):
        mod.trial_field(0)


def test_bad_plot_count_is_one_line_and_exit_2(tmp_path):
    r = subprocess.run([sys.executable, str(SCRIPT), "--plots", "0", "--out", str(tmp_path / "x.geojson")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and not (tmp_path / "x.geojson").exists()
