# Exhaust path after the turbine: one metre of pipe, the calibration example
# of edl-calibrate (data/examples/exhaust_path/calibrate.yaml).
#
#   turbine outlet (prescribed W_exh [kg/s], T_exh [K], exhaust of lambda 2)
#     -> pipe: 1 m of d = 120 mm steel pipe as one well-mixed volume with a
#        lumped wall (edl.volume.wall): gas-wall conductance hA_gw [W/K],
#        wall heat capacity C_w [J/K]
#     -> tail pipe and silencer as one restriction (edl.orifice) to the ambient
#   wall -> ambient (293.15 K) through the conductance loss.G [W/K]
#   (outer convection and radiation)
#   thermocouple at the pipe end: first-order lag of 2 s (edl.sensor.temperature)
#
# The thermal parameters here are handbook estimates, not calibrated: about
# 50 % off the values the shipped measurement was made with
# (tools/make_exhaust_measurement.py); edl-calibrate recovers them.
#   edl-run data/examples/exhaust_path/exhaust.yaml \
#       --cycle data/examples/exhaust_path/exhaust_measured.csv --out out.csv
name: exhaust_path
medium: nasa7

components:
  turbine_out:                 # gas delivered by the turbine
    plugin: edl.massflow_source
    composition: exhaust
    lambda: 2.0
  pipe:                        # 1 m after the turbine
    plugin: edl.volume.wall
    V: 0.0113                  # pi/4 (0.12 m)^2 * 1 m
    p_init: 1.05e5
    T_init: 600
    composition: exhaust
    lambda: 2.0
    C_w: 6000                  # wall heat capacity [J/K]
    hA_gw: 20                  # gas-wall conductance [W/K]
  loss:                        # wall to ambient
    plugin: edl.heat.conductance
    G: 18                      # [W/K]
  surroundings:
    plugin: edl.heat.fixed_temperature
    T: 293.15
  tail:                        # tail pipe and silencer
    plugin: edl.orifice
    Cd: 0.8
    A: 3.2e-3
  amb:
    plugin: edl.ambient
    p: 101325
    T: 293.15
  thermocouple:
    plugin: edl.sensor.temperature
    tau: 2.0
    T_init: 600

connections:
  - [pipe.port, turbine_out.port, tail.a, thermocouple.port]
  - [tail.b, amb.port]
  - [pipe.wall, loss.a]
  - [loss.b, surroundings.port]

inputs:
  W_exh: turbine_out.W_set     # exhaust mass flow [kg/s]
  T_exh: turbine_out.T_set     # turbine outlet temperature [K]

outputs:
  T_exh_1m: thermocouple.T_meas   # measured exhaust temperature 1 m after the turbine [K]
  T_gas: pipe.T
  T_wall: pipe.T_w
  p_pipe: pipe.p
  W_tail: tail.W
  Q_loss: loss.Q
