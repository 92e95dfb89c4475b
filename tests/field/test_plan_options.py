"""field.plan.PlanOptions: the plan's options checked in the field room, without a command line, with the defaults
of field.defaults (the CLI's own use of them: tests/cli/test_help_defaults.py)."""
from __future__ import annotations

from pathlib import Path

import pytest

from gekko_models import PAPER, LegSettings, Vehicle, load_params
from paper_repro import config
from paper_repro.errors import InputError
from paper_repro.field.defaults import PLAN_DEFAULTS
from paper_repro.field.export import MissionOptions
from paper_repro.field.plan import Exports, PlanOptions

RICE = config.FIELDS_DIR / "rice_trial_60.geojson"


def test_defaults_name_the_plans_vehicle_and_pack():
    # real physics by default: the IRIS on its own pack, each leg at its optimal duration, on the compiled backend
    assert (PLAN_DEFAULTS.vehicle, PLAN_DEFAULTS.pack) == (config.IRIS_VEHICLE, config.IRIS_PACK)
    options = PlanOptions(RICE)
    assert (options.vehicle_path, options.battery_path) == (config.IRIS_VEHICLE, config.IRIS_PACK)
    assert (options.soc0, options.reserve) == (1.0, PLAN_DEFAULTS.reserve)
    assert options.flight_profile == "optimal" and options.flight_speed_mps == 12.0   # PX4's MPC_XY_VEL_MAX
    settings = options.leg_settings(LegSettings(speed=options.flight_speed_mps))
    assert settings.free_time and settings.limits == options.flight_limits and settings.solver == "casadi"
    assert options.source().height_m == PLAN_DEFAULTS.height_m
    # the paper's models: the plan of before, one flag away
    assert PLAN_DEFAULTS.paper_vehicle == config.CALIBRATED_VEHICLE != config.REFERENCE_VEHICLE
    assert PLAN_DEFAULTS.paper_pack == config.PHANTOM2_PACK != config.PAPER_PACK
    paper = PlanOptions(RICE, energy_model="paper")
    assert (paper.vehicle_path, paper.battery_path) == (PLAN_DEFAULTS.paper_vehicle, PLAN_DEFAULTS.paper_pack)
    assert paper.flight_profile == "fixed" and paper.flight_speed_mps == PLAN_DEFAULTS.speed_mps
    assert paper.leg_settings(LegSettings(speed=2.0)) == LegSettings(speed=2.0)      # GEKKO, fixed time
    assert PlanOptions(RICE, speed_mps=3.0).flight_profile == "fixed"


@pytest.mark.parametrize("kwargs, message", [
    (dict(soc0=0.0), "--battery-soc must be in (0, 1]"),
    (dict(soc0=float("nan")), "--battery-soc must be in (0, 1]"),
    (dict(speed_mps=2.0, pareto_speeds=(1.0, 2.0)), "--speed and --pareto are exclusive"),
    (dict(height_m=0.0), "--height"),
    (dict(neighbours=-1), "--neighbours must be >= 0"),
    (dict(merge_m=1.0), "--merge-legs must be in [0, 0.05] m"),
    (dict(capacity_Ah=-1.0), "--capacity"),
    (dict(sim_dt_s=0.1), "--sim-dt must be in (0, 0.05]"),
    (dict(exports=Exports((Path("m.docx"),))), "unknown mission format '.docx'"),
    (dict(exports=Exports(dt_s=0.0)), "--dt"),
    (dict(objective="fastest"), "fastest"),
    (dict(pareto_speeds=(1.0, -2.0)), "--pareto-speeds"),
    (dict(pareto_speeds=(1.0,), pareto_pts=(0.9,)), "--pareto-pts"),
    (dict(profile="optimal", speed_mps=2.0), "--profile optimal chooses each leg's speed: it excludes --speed"),
    (dict(profile="optimal", pareto_speeds=(1.0, 2.0)), "it excludes --pareto"),
    (dict(profile="fastest"), "--profile must be one of optimal, fixed"),
    (dict(leg_solver="scipy"), "--leg-solver must be one of auto, gekko, casadi"),
    (dict(energy_model="magic"), "energy model must be one of"),
])
def test_bad_options_are_refused_by_their_flag(kwargs, message):
    with pytest.raises(InputError) as exc:
        PlanOptions(RICE, **kwargs)
    assert message in str(exc.value) and "\n" not in str(exc.value)


def test_a_map_takes_no_takeoff_nor_height():
    for kwargs in (dict(takeoff=(45.0, 7.0)), dict(height_m=5.0)):
        with pytest.raises(InputError, match="applies to GeoJSON/CSV fields, not to a YAML map"):
            PlanOptions(config.PAPER_MAP, **kwargs)


def test_reserve_is_checked_by_the_flight_spec_under_its_flag():
    """The reserve's one check is FlightSpec's; the request names the flag, before the field is read."""
    options = PlanOptions(Path("no such field.geojson"), reserve=1.0, exports=Exports(mission=MissionOptions()))
    with pytest.raises(InputError, match=r"^--reserve must be in \[0, 1\)"):
        options.request(Vehicle(load_params(PLAN_DEFAULTS.vehicle), PAPER), LegSettings(speed=options.flight_speed_mps))
