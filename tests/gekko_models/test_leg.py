"""The minimum-energy leg problem (gekko_models/leg_model.py and leg.py, eq. 1-13): energy models, the model
builders one equation at a time, GEKKO solves of single legs, their physical sanity, symmetry, discretisation and
the eq. 12 feasibility check."""
from __future__ import annotations

import contextlib
import re
import tempfile
from dataclasses import replace
from pathlib import Path

import gekko
import numpy as np
import pytest

import gekko_models as gm
from gekko_models import (MORBIDI, PAPER, InputError, LegSettings, Vehicle, energy_model, hover_power, solve_leg,
                          trapezoid_duration)

A = (0.0, 0.0, 5.0)


def test_trapezoid_duration():
    assert trapezoid_duration(7.0, 1.0, 0.3) == pytest.approx(10.0)
    assert trapezoid_duration(92.0, 1.0, 0.3) == pytest.approx(131.428571, abs=1e-6)


def test_paper_rotor_power_is_eq_9(params):
    w, wd = 900.0, 35.0
    expected = (params.J * wd + params.k_tau * w**2 + params.D_f * w) * w / params.f_r
    assert PAPER.rotor_power_function(params)(w, wd) == pytest.approx(expected, rel=1e-14)


def test_morbidi_polynomial_is_the_motor_electrical_power(params):
    # reference [8]: J wd = K_T I - T_f - D_f w - k_tau w^2 and V = R I + K_E w, so P = V I
    rng = np.random.default_rng(0)
    w, wd = rng.uniform(0, 1500, 20), rng.uniform(-500, 500, 20)
    current = (params.J * wd + params.T_f + params.D_f * w + params.k_tau * w**2) / params.K_E
    voltage = params.R_winding * current + params.K_E * w
    np.testing.assert_allclose(MORBIDI.rotor_power_function(params)(w, wd), voltage * current, rtol=1e-12)


def test_hover_power_levels(params):
    # modelling notes section 2: about 734 W mechanical (eq. 9, f_r = 1) and 1312 W electrical
    assert round(hover_power(params, PAPER)) == 734
    assert round(hover_power(params, MORBIDI)) == 1312


def _apm(m) -> str:
    """The model file GEKKO writes for ``m`` (written now unless a solve already wrote it), with the intermediates
    renumbered per model: GEKKO numbers them across all the models of a process."""
    path = Path(m._path) / f"{m._model_name}.apm"
    if not path.exists():
        m._build_model()
    names = {str(v): f"i{k}" for k, v in enumerate(m._intermediates)}
    return re.sub(r"\bi\d+\b", lambda hit: names[hit.group()], path.read_text())


@pytest.fixture
def gekko_spy(monkeypatch, tmp_path):
    """Record every GEKKO model that solve_leg builds (``apm`` holds its model file, read at the solve), with its
    temp folders redirected under tmp_path."""
    models = []

    class Spy(gekko.GEKKO):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            models.append(self)

        def solve(self, *args, **kwargs):
            try:
                return super().solve(*args, **kwargs)
            finally:
                self.apm = _apm(self)

    temp = tmp_path / "gekko-temp"
    temp.mkdir()
    monkeypatch.setattr(gekko, "GEKKO", Spy)
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    return models, temp


@pytest.mark.slow
def test_level_leg_reaches_target_at_rest_with_ipopt(params, gekko_spy):
    models, temp = gekko_spy
    end = (10.0, 0.0, 5.0)
    sol = solve_leg(Vehicle(params, PAPER), A, end)
    assert sol.status == "optimal" and sol.solver == "IPOPT" and not sol.retried
    assert len(models) == 1
    m = models[0]
    assert m.options.SOLVER == 3 and m.options.APPSTATUS == 1          # IPOPT ran and succeeded
    assert str(temp) in m._path
    assert not list(temp.iterdir()), "GEKKO temp folder left behind"

    n = len(sol.t)
    assert sol.position.shape == (3, n) and sol.attitude.shape == (3, n) and sol.omega.shape == (4, n)
    assert sol.t[0] == 0.0 and sol.t[-1] == pytest.approx(sol.duration_s)
    assert sol.duration_s == pytest.approx(trapezoid_duration(10.0, 1.0, 0.3))
    np.testing.assert_allclose(sol.position[:, 0], A, atol=1e-9)
    assert np.linalg.norm(sol.position[:, -1] - end) < 1e-3
    np.testing.assert_allclose(sol.attitude[:, [0, -1]], 0.0, atol=1e-6)
    np.testing.assert_allclose(sol.omega[:, [0, -1]], params.hover_omega, rtol=1e-6)
    # departure 2: the altitude stays within the band around the waypoints' height
    assert np.all(np.abs(sol.position[2] - 5.0) <= LegSettings().altitude_band + 1e-6)
    assert sol.power_W.shape == (n,) and np.all(sol.power_W > 0)


@pytest.mark.slow
@pytest.mark.parametrize("model, settings", [(PAPER, LegSettings()), (MORBIDI, LegSettings(free_time=True, nodes=11))])
def test_solve_leg_solves_the_model_of_build_leg_model(params, gekko_spy, model, settings):
    models, temp = gekko_spy
    end = (6.0, 8.0, 6.0)
    solve_leg(Vehicle(params, model), A, end, settings)
    T = trapezoid_duration(np.linalg.norm(np.subtract(end, A)), settings.speed, settings.pt)
    m, x, power = gm.build_leg_model(Vehicle(params, model), np.asarray(A), np.asarray(end), T, settings)
    try:
        assert _apm(m) == models[0].apm          # same variables, bounds, equations, order and end conditions
        assert isinstance(x, gm.LegVariables)
        for option in ("IMODE", "SOLVER", "NODES", "MAX_ITER", "OTOL", "RTOL"):
            assert getattr(m.options, option) == getattr(models[0].options, option), option
    finally:
        gm.remove_model(m)
    assert not list(temp.iterdir())


def _counts(m) -> dict[str, int]:
    return {"parameters": len(m._parameters), "variables": len(m._variables), "intermediates": len(m._intermediates),
            "equations": len(m._equations), "connections": len(m._connections), "objectives": len(m._objectives)}


@contextlib.contextmanager
def _adds(m, **expected: int):
    """Assert that the block adds exactly ``expected`` objects of each kind to model ``m``, nothing else."""
    before = _counts(m)
    yield
    assert {k: n - before[k] for k, n in _counts(m).items() if n != before[k]} == expected


def _first(v) -> float:
    """A GEKKO variable's value at t = 0, its initial condition (scalar or array value)."""
    return float(np.ravel(v.value.value)[0])


def test_each_builder_adds_what_it_names(params, gekko_spy):
    _, temp = gekko_spy
    s = LegSettings(nodes=7, torque_max=0.5)          # below the 2.8 N m the thrust bound implies: 6 constraints
    p0, p1 = np.array(A), np.array((6.0, 0.0, 6.0))
    m = gm.new_leg_model(s)
    try:
        assert list(m.time) == pytest.approx(0.5 * (1 - np.cos(np.linspace(0, np.pi, 7))))   # graded mesh
        with _adds(m, parameters=1):
            final = gm.final_point_mask(m)
        assert list(final.value) == [0, 0, 0, 0, 0, 0, 1]
        with _adds(m, parameters=5, variables=17):                        # t_f and 4 omega_dot; 17 states
            x = gm.add_states(m, Vehicle(params, PAPER), p0, p1, 10.0, s, warm=True)
        assert (_first(x.tf), x.tf.STATUS) == (10.0, 0) and [u.STATUS for u in x.wd] == [1] * 4
        assert [_first(v) for v in x.pos + x.vel + x.ang + x.rates + x.w + (x.E,)] == pytest.approx(
            [*A] + [0.0] * 9 + [params.hover_omega] * 4 + [0.0])          # eq. 13 at t = 0
        with _adds(m, variables=1, intermediates=7, equations=1):         # T_b; T_1..4 and 3 torques; eq. 4
            forces = gm.add_thrust_and_torques(m, params, x.w)
        with _adds(m, equations=6):                                        # |tau_k| <= 0.5
            gm.add_bounds(m, Vehicle(params, PAPER), p0, p1, x, forces, s)
        assert (x.pos[2].LOWER, x.pos[2].UPPER) == (4.5, 6.5)
        assert (forces.Tb.LOWER, forces.Tb.UPPER) == (0.0, 16.0)
        assert [(w.LOWER, w.UPPER) for w in x.w] == [(0.0, 3000.0)] * 4
        assert [v.UPPER for v in x.ang + x.rates] == [s.angle_max, s.angle_max, None, None, None, s.yaw_rate_max]
        with _adds(m, equations=12):
            gm.add_rigid_body_dynamics(m, params, x, forces)
        roll = str(m._equations[-3])                                       # I_x phi_ddot = (I_y - I_z) ... + tau_x
        assert f"({x.rates[1]})))*({x.rates[2]})" in roll and f"({x.ang[2]})" not in roll   # psi_dot, not psi
        with _adds(m, equations=4):
            gm.add_rotor_dynamics(m, x)
        with _adds(m, intermediates=1, equations=1):
            gm.add_rotor_energy(m, Vehicle(params, PAPER), x)
        with _adds(m, connections=2 * 16):                                 # value and "fixed" per end condition
            gm.add_boundary_conditions(m, params, x, p1)
        with _adds(m, objectives=1):
            gm.set_objective(m, final, x.E)
        gm.set_solver_options(m, s)
        assert (m.options.IMODE, m.options.SOLVER, m.options.NODES, m.options.MV_TYPE) == (6, 3, s.collocation, 1)
    finally:
        gm.remove_model(m)
    assert not list(temp.iterdir())


def test_torque_bound_implied_by_the_thrust_bound_adds_no_constraint(params, gekko_spy):
    s = LegSettings(nodes=7)
    m, _, _ = gm.build_leg_model(Vehicle(params, PAPER), np.array(A), np.array((6.0, 0.0, 5.0)), 10.0, s)
    try:
        assert max(params.arm_length, params.k_tau / params.k_b) * s.thrust_max <= s.torque_max
        assert len(m._equations) == 1 + 12 + 4 + 1               # eq. 4, eq. 11, rotor speeds, eq. 9
    finally:
        gm.remove_model(m)


def test_a_failed_build_leaves_no_folder(params, gekko_spy):
    class Broken:
        name = "broken"
        flight_state = False

        def rotor_power_function(self, p):
            raise RuntimeError("no power model")

    _, temp = gekko_spy
    with pytest.raises(RuntimeError, match="no power model"):
        gm.build_leg_model(Vehicle(params, Broken()), np.array(A), np.array((6.0, 0.0, 5.0)), 10.0, LegSettings())
    assert not list(temp.iterdir())


@pytest.mark.slow
@pytest.mark.parametrize("model", ["paper", "morbidi"])
def test_energy_at_least_hover_and_close_to_it_on_a_slow_leg(params, model):
    vehicle = Vehicle(params, energy_model(model))
    sol = solve_leg(vehicle, A, (10.0, 0.0, 5.0))
    hover = hover_power(params, vehicle.energy_model) * sol.duration_s
    assert sol.energy_J >= hover
    assert sol.energy_J <= 1.03 * hover           # 1 m/s is slow: within a few percent of hovering
    assert sol.mean_power_W == pytest.approx(sol.energy_J / sol.duration_s)


@pytest.mark.slow
def test_faster_leg_costs_more_power(params):
    slow = solve_leg(Vehicle(params, PAPER), A, (10.0, 0.0, 5.0), LegSettings(speed=1.0))
    fast = solve_leg(Vehicle(params, PAPER), A, (10.0, 0.0, 5.0), LegSettings(speed=3.0))
    assert fast.mean_power_W > slow.mean_power_W >= hover_power(params)
    assert fast.energy_J < slow.energy_J     # but the shorter flight uses less energy overall


@pytest.mark.slow
def test_energy_grows_with_distance(params):
    energies = [solve_leg(Vehicle(params, PAPER), A, (d, 0.0, 5.0)).energy_J for d in (3.0, 6.0, 10.0, 20.0)]
    assert all(e1 < e2 for e1, e2 in zip(energies, energies[1:]))


@pytest.mark.slow
def test_mirror_images_cost_the_same(params):
    # what licenses the symmetry reuse in paper_repro/pipeline/costs/legs.py: each image is solved on its own
    ends = [(6.0, 8.0), (-6.0, 8.0), (6.0, -8.0), (8.0, 6.0)]
    energies = [solve_leg(Vehicle(params, PAPER), A, (x, y, 5.0), name=f"mirror{x},{y}").energy_J for x, y in ends]
    assert max(energies) - min(energies) <= 1e-3 * min(energies)


@pytest.mark.slow
@pytest.mark.parametrize("distance", [10.0, 30.0])
def test_default_discretisation_is_converged(params, distance):
    s = LegSettings()
    coarse = solve_leg(Vehicle(params, PAPER), A, (distance, 0.0, 5.0), s)
    fine = solve_leg(Vehicle(params, PAPER), A, (distance, 0.0, 5.0), s.finer())
    assert s.finer().nodes > s.nodes
    assert coarse.energy_J == pytest.approx(fine.energy_J, rel=0.01)


@pytest.mark.slow
def test_free_time_solves_within_bounds(params):
    fixed_s = LegSettings()
    free_s = replace(fixed_s, free_time=True)
    fixed = solve_leg(Vehicle(params, PAPER), A, (10.0, 0.0, 5.0), fixed_s)
    free = solve_leg(Vehicle(params, PAPER), A, (10.0, 0.0, 5.0), free_s)
    T = trapezoid_duration(10.0, 1.0, 0.3)
    lo, hi = free_s.tf_bounds
    assert lo * T * (1 - 1e-6) <= free.duration_s <= hi * T * (1 + 1e-6)
    assert free.t[-1] == pytest.approx(free.duration_s)
    assert np.linalg.norm(free.position[:, -1] - (10.0, 0.0, 5.0)) < 1e-3
    # the fixed duration is one of the free problem's candidates, so the free optimum is no worse
    assert free.energy_J <= fixed.energy_J * (1 + 1e-6)


def test_infeasible_climb_is_an_input_error_naming_the_leg(params):
    with pytest.raises(InputError, match=r"^S->P1: climb of 20\.00 m .* infeasible under eq\. 12"):
        solve_leg(Vehicle(params, PAPER), A, (1.0, 0.0, 25.0), LegSettings(speed=10.0), name="S->P1")


@pytest.mark.slow
def test_free_time_allows_a_climb_the_fixed_time_cannot(params):
    # the eq. 12 check must use the longest allowed duration when the final time is free
    s = LegSettings(speed=10.0, free_time=True)
    sol = solve_leg(Vehicle(params, PAPER), A, (1.0, 0.0, 25.0), s)
    T = trapezoid_duration(np.hypot(1.0, 20.0), 10.0, 0.3)
    assert T < sol.duration_s <= s.tf_bounds[1] * T * (1 + 1e-6)
    assert np.linalg.norm(sol.position[:, -1] - (1.0, 0.0, 25.0)) < 1e-3


def test_degenerate_legs_are_input_errors(params):
    with pytest.raises(InputError, match="start and end coincide"):
        solve_leg(Vehicle(params, PAPER), A, A, name="x")
    with pytest.raises(InputError, match="altitude band reaches the ground"):
        solve_leg(Vehicle(params, PAPER), (0, 0, 0.3), (5, 0, 0.3), name="low")
    with pytest.raises(InputError, match="hover thrust"):
        solve_leg(Vehicle(params.with_values(mass=2.0), PAPER), A, (5, 0, 5), name="heavy")


@pytest.mark.parametrize("kwargs, fragment", [
    ({"speed": 0.0}, "speed must be > 0"),
    ({"speed": -1.0}, "speed must be > 0"),
    ({"speed": float("nan")}, "speed must be > 0"),
    ({"pt": 0.0}, "pt must be in (0, 0.5]"),
    ({"pt": 0.51}, "pt must be in (0, 0.5]"),
    ({"nodes": 3}, "nodes must be a whole number >= 5"),
    ({"collocation": 3}, "collocation must be 4, 5 or 6"),   # mis-integrates eq. 9 on the graded mesh
    ({"collocation": 2}, "collocation must be 4, 5 or 6"),   # first order: its trajectory does not fly
])
def test_bad_settings(kwargs, fragment):
    with pytest.raises(InputError) as exc:
        LegSettings(**kwargs)
    assert fragment in str(exc.value)


def test_a_vehicle_needs_an_energy_model_object(params):
    with pytest.raises(InputError, match="energy-model object"):
        Vehicle(params, "paper")


def test_energy_models_are_chosen_by_name():
    assert energy_model("paper") is PAPER and energy_model("morbidi") is MORBIDI
    with pytest.raises(InputError, match="energy model must be one of paper, morbidi, realistic, got 'magic'"):
        energy_model("magic")


def test_leg_solve_error_survives_pickling():
    # Errors raised in a worker process cross back to the parent by pickle; they must stay LegSolveErrors.
    import pickle

    from gekko_models.validation import LegSolveError
    err = pickle.loads(pickle.dumps(LegSolveError("S->P1", "solver failed")))
    assert isinstance(err, LegSolveError) and err.leg == "S->P1" and "S->P1" in str(err)


@pytest.mark.parametrize("change, message", [({"nodes": 20.5}, "nodes must be a whole number"),
                                              ({"tf_bounds": (1.5, 3.0)}, "tf_bounds"),
                                              ({"max_iter": 0}, "max_iter")])
def test_bad_leg_settings_are_rejected(change, message):
    with pytest.raises(InputError, match=message):
        LegSettings(**change)


def test_unphysical_leg_energies_are_named(params):
    """A leg answer below hovering for its duration (the hover bound of gekko_models.leg) or not finite is never
    accepted; one at or above it is."""
    paper = Vehicle(params, PAPER)
    bound = hover_power(params, PAPER) * 10.0
    assert gm.unphysical_energy(paper, bound, 10.0) is None
    assert gm.unphysical_energy(paper, 1.5 * bound, 10.0) is None
    assert "below hovering" in gm.unphysical_energy(paper, 0.99 * bound, 10.0)
    assert "below hovering" in gm.unphysical_energy(paper, -1.0, 10.0)
    assert "not a finite answer" in gm.unphysical_energy(paper, float("nan"), 10.0)
    assert "below hovering" in gm.unphysical_energy(Vehicle(params, MORBIDI),
                                                    0.99 * hover_power(params, MORBIDI) * 10.0, 10.0)


def test_solutions_off_the_end_point_or_past_the_rotor_bound_are_refused():
    from gekko_models.leg_checks import END_TOL_M, off_end_or_bounds
    s, end = LegSettings(), np.array([6.0, 0.0, 5.0])
    ok = np.full((4, 3), 900.0)
    assert off_end_or_bounds(end + END_TOL_M / 2, end, ok, s) is None
    assert "from the waypoint" in off_end_or_bounds(end + [0.01, 0, 0], end, ok, s)
    assert "leave the eq. 12 bounds" in off_end_or_bounds(end, end, ok + s.omega_bound, s)
    assert "leave the eq. 12 bounds" in off_end_or_bounds(end, end, -ok, s)
