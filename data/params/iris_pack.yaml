# Field-planning pack of `paper-repro plan` with the realistic energy model (its default vehicle, the 3DR IRIS of
# data/params/iris.yaml): the paper's Module 4 battery model (the shape, open-circuit fit and cut-off of
# battery_3s.yaml, which explains each value) with the capacity of the IRIS+'s own pack.
# Tremblay & Dessaint (2009) model (the paper's reference [7]): modelling notes section 3 (docs/modelling-notes.md).
# E0 and K are NOT typed here: battery.py fits them in closed form to the two published open-circuit points
# below, given the exponential-zone shape (A, B*Q) of a LiPo cell.
name: iris-5100mAh-tremblay
cells: 3                     # 3S pack (the IRIS's motors are sized for 11.1 V: iris.yaml's omega_max)
capacity_Ah: 5.1             # Q: ArduPilot's Tools/Frame_params/3DR_Iris+.param, BATT_CAPACITY 5100 (mAh)
                             # (docs/autopilot-parameters.md section 5)
ocv_points:                  # fit targets [SoC fraction, pack voltage at rest (V)]: the paper's pack shape
  - [1.00, 11.0]             # paper Table 2 (and Table 8): initial battery voltage 11 V at SoC 100 %
  - [0.44, 9.873]            # paper Table 5: initial battery voltage 9.873 V at SoC 44 %
A_cell_V: 0.20               # V per cell, exponential-zone amplitude: iff-gsc/LADAC battery_params_default.m
B_times_Q: 14.4              # LADAC's B = 14.4 is per unit depth of discharge (its model is normalised by the
                             # capacity), so B = 14.4/Q in 1/Ah: the exponential zone spans the first ~20 % of Q
R_ohm: 0.0121                # pack internal resistance, ASSUMPTION from LADAC batteryCreate.m's LiPo rule
                             # R_cell * Q * C_rating = 0.5128 V: 3 * 0.5128 / (5.1 Ah * 25 /h) = 0.0121 ohm
                             # (a 25C pack assumed, as for phantom2_pack.yaml; the IRIS+'s rating is not sourced)
filter_s: 30                 # s, time constant of the filtered current i*: LADAC (bat.tc = 30), Simulink default
cutoff_fraction_of_full: 0.6443  # cut-off = 0.75 V_nom with full charge = 1.164 V_nom: the MATLAB/Simulink
                             # Battery block's Li-ion defaults, the model the paper used (reference [7])
polarization_time_base_s: 1  # SI charge, as in battery_3s.yaml
