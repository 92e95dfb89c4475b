"""The CasADi backend of the leg problem (gekko_models/casadi_leg.py) held to the GEKKO model: GEKKO's collocation
(measured on GEKKO itself), the same energies on a set of legs (the paper's model at a fixed 2 m/s, the IRIS with
the realistic model and a free final time in still air and in a 5 m/s wind) within 0.1 %, answers that hold up in
the re-integration check, the same energy on identical runs, a leg it cannot solve handed to GEKKO and, failing
there too, named in a LegSolveError.
Solves are marked slow."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gekko_models import FlightLimits, InputError, LegSettings, LegSolveError, Vehicle, solve_leg
from gekko_models.casadi_leg import (SOLVER_NAME, CasadiLegSolver, casadi_ops, collocation_matrix, leg_grid,
                                     lobatto_points)
from gekko_models.realistic import REALISTIC, gekko_ops
from gekko_models.verify import reintegrate_leg
from gekko_models.wind import Wind

START = (0.0, 0.0, 5.0)
PAPER_LEGS = ((20.0, 0.0, 5.0), (0.0, -12.0, 5.0), (8.0, 6.0, 6.0))   # east, south, a climb on a diagonal
REALISTIC_LEGS = ((20.0, 0.0, 5.0), (0.0, 40.0, 5.0))
WINDS = {"still": Wind(), "west 5 m/s": Wind(5.0, 270.0)}
ENERGY_RTOL = 1e-3                                                   # issue 21: within 0.1 % of GEKKO


# ------------------------------------------------------------------------------------------ the discretisation
def test_the_collocation_is_gekkos():
    # x' = exp(5 t) over one interval [0, 1]: GEKKO (IMODE 4, CSV_WRITE 2) gave these node values, from the
    # polynomial through Lobatto points whose derivative meets the equation at every point but the first
    gekko = {4: [9.1822440382, 11.653925337, 35.720115025],
             5: [-1.8500745850, 1.1469626952, 10.554838804, 27.970580766]}
    for k, values in gekko.items():
        tau = lobatto_points(k)
        assert tau[0] == 0.0 and tau[-1] == 1.0 and len(tau) == k
        assert collocation_matrix(k) @ np.exp(5 * tau[1:]) == pytest.approx(values, rel=2e-6)   # GEKKO solves to 1e-6
    assert lobatto_points(5)[1] == pytest.approx(0.5 - math.sqrt(21) / 14)


def test_the_grid_has_gekkos_nodes_and_holds_the_rotor_accelerations_linear():
    s = LegSettings()
    grid = leg_grid(s)
    assert len(grid.nodes) == (s.nodes - 1) * (s.collocation - 1) + 1 == 121
    assert np.array_equal(grid.nodes[grid.points], grid.s)
    # a linear function of time at the time points is that function at every node
    assert np.allclose((3.0 * grid.s + 1.0) @ grid.hold, 3.0 * grid.nodes + 1.0)
    # a state that is a quadratic in s satisfies every collocation equation exactly
    x, dx = grid.nodes**2, 2 * grid.nodes
    assert np.allclose(x @ grid.differences, dx @ grid.quadrature, atol=1e-14)


def test_the_casadi_floor_is_gekkos_smoothed_floor():
    import casadi as ca

    class FakeGekko:   # gekko_ops needs m.sqrt and m.Intermediate only, for the floor
        sqrt = staticmethod(math.sqrt)
        Intermediate = staticmethod(lambda x: x)

    for x in (-2.0, -0.003, 0.0, 0.004, 1.5):
        assert float(casadi_ops(None).positive_part(ca.DM(x))) == pytest.approx(
            gekko_ops(FakeGekko()).positive_part(x), rel=1e-15)


# ------------------------------------------------------------------------------------------------- against GEKKO
def _both(vehicle, settings, legs):
    """(GEKKO's, CasADi's) solution of each leg from START; one CasADi solver for all of them."""
    backend = CasadiLegSolver(vehicle, settings)
    return {end: (solve_leg(vehicle, START, end, settings, name=str(end)), backend.solve(START, end, name=str(end)))
            for end in legs}


@pytest.fixture(scope="module")
def paper_solutions(paper_vehicle):
    return _both(paper_vehicle, LegSettings(speed=2.0), PAPER_LEGS)


@pytest.fixture(scope="module")
def realistic_solutions(iris):
    settings = LegSettings(speed=5.0, free_time=True)
    return {wind: _both(Vehicle(iris, REALISTIC, WINDS[wind]), settings, REALISTIC_LEGS) for wind in WINDS}


@pytest.mark.slow
def test_paper_legs_at_2_mps_cost_what_gekko_says(paper_vehicle, paper_solutions):
    for end, (gekko, casadi) in paper_solutions.items():
        assert casadi.solver == SOLVER_NAME and not casadi.retried
        assert casadi.energy_J == pytest.approx(gekko.energy_J, rel=ENERGY_RTOL), end
        assert casadi.duration_s == gekko.duration_s
        assert np.allclose(casadi.t, gekko.t) and np.allclose(casadi.position[:, -1], end)
        again = reintegrate_leg(paper_vehicle, casadi, START, end)
        assert again.position_error_m < 0.5 and abs(again.energy_rel_error) < 5e-3


@pytest.mark.slow
def test_realistic_free_time_legs_cost_what_gekko_says_in_still_air_and_in_wind(iris, realistic_solutions):
    for wind, solutions in realistic_solutions.items():
        for end, (gekko, casadi) in solutions.items():
            assert casadi.energy_J == pytest.approx(gekko.energy_J, rel=ENERGY_RTOL), (wind, end)
            assert casadi.duration_s == pytest.approx(gekko.duration_s, rel=ENERGY_RTOL), (wind, end)
            again = reintegrate_leg(Vehicle(iris, REALISTIC, WINDS[wind]), casadi, START, end)
            assert again.position_error_m < 0.5 and again.velocity_error_mps < 0.3, (wind, end)
            assert abs(again.energy_rel_error) < 5e-3, (wind, end)
    # the wind shows: the eastern leg downwind costs another energy than in still air
    assert realistic_solutions["west 5 m/s"][(20.0, 0.0, 5.0)][1].energy_J != pytest.approx(
        realistic_solutions["still"][(20.0, 0.0, 5.0)][1].energy_J, rel=1e-3)


@pytest.mark.slow
def test_the_optimal_profile_costs_what_gekko_says_and_solve_leg_dispatches_by_name(iris):
    # the plan's default: free final time from the shortest leg PX4's limits fly (LegSettings.limits), on CasADi
    # through solve_leg (settings.solver); GEKKO on the same settings but its own solver
    limits = FlightLimits(12.0, 3.0, 3.0, 1.0)
    casadi = LegSettings(speed=12.0, free_time=True, tf_bounds=(1.0, 4.0), limits=limits, solver="casadi")
    gekko = dataclasses.replace(casadi, solver="gekko")
    vehicle = Vehicle(iris, REALISTIC, Wind(5.0, 300.0))
    for end in ((6.0, 0.0, 5.0), (-60.0, 90.0, 5.0)):
        ours, reference = solve_leg(vehicle, START, end, casadi), solve_leg(vehicle, START, end, gekko)
        assert ours.solver == SOLVER_NAME and reference.solver == "IPOPT"
        assert ours.energy_J == pytest.approx(reference.energy_J, rel=ENERGY_RTOL), end
        assert ours.duration_s == pytest.approx(reference.duration_s, rel=ENERGY_RTOL), end
        shortest = casadi.base_duration_s(START, end)
        assert ours.duration_s >= shortest * (1 - 1e-7)     # no faster than the autopilot flies


@pytest.mark.slow
def test_identical_runs_give_the_same_energy(paper_vehicle, paper_solutions):
    end = PAPER_LEGS[1]
    fresh = CasadiLegSolver(paper_vehicle, LegSettings(speed=2.0))
    fresh.solve(START, PAPER_LEGS[0])            # whatever was solved before
    assert fresh.solve(START, end).energy_J == paper_solutions[end][1].energy_J


@pytest.mark.slow
def test_a_leg_it_cannot_solve_raises_a_leg_solve_error_like_gekko(paper_vehicle):
    settings = LegSettings(speed=2.0, max_iter=2)     # no attempt converges in 2 (and then 8) iterations
    for solve in (lambda: solve_leg(paper_vehicle, START, PAPER_LEGS[0], settings, name="A->B"),
                  lambda: CasadiLegSolver(paper_vehicle, settings).solve(START, PAPER_LEGS[0], name="A->B")):
        with pytest.raises(LegSolveError, match="leg A->B: solver failed twice"):
            solve()


@pytest.mark.slow
def test_a_leg_the_first_attempt_cannot_solve_is_solved_by_the_adaptive_barrier_retry(iris):
    # measured: IPOPT's monotone barrier diverges on this fixed-time 100 m leg at 2 m/s in a 5 m/s east wind
    # (400 and 1600 iterations, GEKKO too); the retry's adaptive barrier solves it
    # (the answer held up against a leg as long that the first attempt solves: open-loop re-integration of a 72 s
    # leg drifts by tens of metres either way, its energy and attitude do not)
    vehicle, end, plain = Vehicle(iris, REALISTIC, Wind(5.0, 90.0)), (92.847036979, 38.458501943, 5.0), (100.5, 0, 5)
    solver = CasadiLegSolver(vehicle, LegSettings(speed=2.0, solver="casadi"))
    sol, ref = solver.solve(START, end), solver.solve(START, plain)
    assert sol.retried and not ref.retried
    again, ref_again = reintegrate_leg(vehicle, sol, START, end), reintegrate_leg(vehicle, ref, START, plain)
    assert again.position_error_m <= ref_again.position_error_m and again.attitude_error_rad < 0.02
    assert abs(again.energy_rel_error) < 5e-3 and sol.energy_J == pytest.approx(ref.energy_J, rel=0.01)


@pytest.mark.slow
def test_a_leg_casadi_cannot_solve_goes_to_gekko_before_it_is_called_unsolvable(paper_vehicle, monkeypatch):
    settings = LegSettings(speed=2.0, solver="casadi")

    class Stuck:
        def solve(self, start, end, name):
            raise LegSolveError(name, "solver failed twice (IPOPT: Maximum_Iterations_Exceeded)")

    monkeypatch.setattr("gekko_models.casadi_leg.compiled_solver", lambda vehicle, s: Stuck())
    sol = solve_leg(paper_vehicle, START, PAPER_LEGS[0], settings, name="A->B")
    reference = solve_leg(paper_vehicle, START, PAPER_LEGS[0], dataclasses.replace(settings, solver="gekko"))
    assert sol.retried and sol.solver == reference.solver == "IPOPT" and sol.energy_J == reference.energy_J
    with pytest.raises(LegSolveError, match=r"leg A->B: CasADi: solver failed twice .*; GEKKO: solver failed twice"):
        solve_leg(paper_vehicle, START, PAPER_LEGS[0], dataclasses.replace(settings, max_iter=2), name="A->B")


def test_an_infeasible_leg_is_refused_before_any_build(paper_vehicle):
    backend = CasadiLegSolver(paper_vehicle, LegSettings(speed=2.0))
    with pytest.raises(InputError, match="climb of"):
        backend.solve(START, (0.0, 0.0, 6.0), name="A->B")   # 1 m up in 0.71 s
    with pytest.raises(InputError, match="coincide"):
        backend.solve(START, START)
    assert not backend._compiled      # nothing was transcribed for either refusal
