# Calibration of the exhaust path's thermal parameters (gas-wall conductance,
# wall heat capacity, wall-ambient conductance) so that the temperature
# measured one metre after the turbine follows the measurement:
#   build/bin/edl-calibrate data/examples/exhaust_path/calibrate.yaml \
#       --out-model exhaust_calibrated.yaml --report-json report.json \
#       --report-md report.md --figures figures
# The measurement (exhaust_measured.csv, 20 min at 10 Hz) was made by
# tools/make_exhaust_measurement.py with C_w = 4000 J/K, hA_gw = 40 W/K,
# G = 12 W/K and 1 K of sensor noise; the start values below are 50 % off.
# File format: docs/calibration-file.md.
model: exhaust.yaml
data: exhaust_measured.csv

parameters:                  # component.parameter: start, bounds, scaling
  pipe.C_w:   {start: 6000, lower: 300, upper: 60000, log: true}   # wall heat capacity [J/K]
  pipe.hA_gw: {start: 20,   lower: 1,   upper: 1000,  log: true}   # gas-wall conductance [W/K]
  loss.G:     {start: 18,   lower: 0.5, upper: 500,   log: true}   # wall-ambient conductance [W/K]

signals:                     # data column = model output: weight
  T_exh_1m: 1.0

windows:                     # as in the reference work: first 600 s calibrate, the rest validates
  calibration: [0, 600]
  validation: [600, 1200]

initial: steady              # every simulation starts at the steady state of its window's first row
algorithm: LN_NELDERMEAD     # Wahlstrom & Eriksson (2011); LN_SBPLX and LN_BOBYQA selectable
stop:
  max_evals: 400
  xtol_rel: 1.0e-4
  ftol_rel: 1.0e-7
  max_time: 600
