"""The README's examples run as written (documentation must not rot)."""
from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys

import pytest

from paper_repro import config

README = (config.REPO_ROOT / "README.md").read_text(encoding="utf-8")


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


@pytest.mark.slow
def test_python_api_example_runs(tmp_path):
    (code,) = _blocks("python")
    assert len(code.strip().splitlines()) <= 6
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert out.returncode == 0, out.stderr
    assert "'S', 'P1', 'P2', 'P4', 'P3', 'P5', 'P6', 'P8', 'P7', 'P9', 'P10'" in out.stdout


def _commands() -> list[str]:
    text = "\n".join(_blocks("sh")).replace("\\\n", " ")
    return [line.strip() for line in text.splitlines() if line.strip().startswith(".venv/bin/paper-repro")]


def test_readme_lists_the_cli_examples():
    names = {shlex.split(c)[1] for c in _commands()}
    assert {"costs", "route", "trajectory", "plan"} <= names


@pytest.mark.slow
@pytest.mark.parametrize("command", _commands(), ids=lambda c: shlex.split(c)[1])
def test_cli_example_runs(command, tmp_path, warm_paper_cache):
    """On the paper map, the legs come from the conftest's paper_costs (the examples' claim is their output, not
    a cold cache); the field's legs are solved."""
    exe = os.path.join(os.path.dirname(sys.executable), "paper-repro")
    args = [a.replace("results/", f"{tmp_path}/") for a in shlex.split(command)[1:]]
    env = {**os.environ, config.CACHE_ENV: str(warm_paper_cache)}
    out = subprocess.run([exe, *args], capture_output=True, text=True, cwd=config.REPO_ROOT, env=env, timeout=900)
    assert out.returncode == 0, out.stderr
    if args[0] == "plan":     # the figures the README states for its field example are the ones it prints
        said = re.search(r"flown in one sortie \((\d+) plots, ([\d.]+) kJ simulated, (\d+) s of flight, landing at "
                         r"([\d.]+) % SoC", " ".join(README.split()))
        total = re.search(r"total: (\d+) sorties, \d+ battery swaps, ([\d.]+) kJ simulated .*?, ([\d.]+) s flying",
                          out.stdout)
        row = re.search(r"^\s+1\s+(\d+)\s+[\d.]+ %\s+([\d.]+) %", out.stdout, flags=re.M)
        assert said and total and row, out.stdout
        assert total[1] == "1" and row[1] == said[1]
        assert float(total[2]) == pytest.approx(float(said[2]), abs=0.05)
        assert float(total[3]) == pytest.approx(float(said[3]), abs=0.5)
        assert float(row[2]) == pytest.approx(float(said[4]), abs=0.05)
    for a in args:
        if a.startswith(str(tmp_path)) and a.rsplit(".", 1)[-1] in {"csv", "plan", "waypoints", "kml"}:
            stem, ext = a.rsplit(".", 1)
            written = a if os.path.exists(a) else f"{stem}-sortie1.{ext}"   # plan writes one file per sortie
            assert os.path.getsize(written) > 0, a
