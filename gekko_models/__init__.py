"""GEKKO models of the paper's Module 1: quadrotor parameters, energy models and the minimum-energy leg problem
(eq. 1-13), built equation by equation in :mod:`gekko_models.leg_model`."""
from .energy_models import ENERGY_MODELS, MORBIDI, PAPER, energy_model, hover_power
from .leg import LegSettings, solve_leg
from .leg_checks import LegSolution, unphysical_energy
from .leg_model import (LegVariables, ThrustAndTorques, add_boundary_conditions, add_bounds, add_rigid_body_dynamics,
                        add_rotor_dynamics, add_rotor_energy, add_states, add_thrust_and_torques, build_leg_model,
                        final_point_mask, new_leg_model, remove_model, set_objective, set_solver_options)
from .params import QuadrotorParams, load_params, params_from_dict
from .profile import FlightLimits, FlightProfile, trapezoid_duration
from .validation import InputError, LegSolveError
from .vehicle import EnergyModel, Vehicle
from .wind import Wind, course_vector

__all__ = ["ENERGY_MODELS", "EnergyModel", "FlightLimits", "FlightProfile", "InputError", "LegSettings", "LegSolution",
           "LegSolveError", "LegVariables", "MORBIDI", "PAPER", "QuadrotorParams", "ThrustAndTorques", "Vehicle",
           "Wind", "add_boundary_conditions", "add_bounds", "add_rigid_body_dynamics", "add_rotor_dynamics",
           "add_rotor_energy", "add_states", "add_thrust_and_torques", "build_leg_model", "course_vector",
           "energy_model", "final_point_mask", "hover_power", "load_params", "new_leg_model", "params_from_dict",
           "remove_model", "set_objective", "set_solver_options", "solve_leg", "trapezoid_duration",
           "unphysical_energy"]
