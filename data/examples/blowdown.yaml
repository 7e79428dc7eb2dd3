# Blow-down between two rigid, adiabatic tanks of air through an orifice
# whose open area is ramped by the cycle (blowdown_cycle.csv, input u_area):
#   edl-run data/examples/blowdown.yaml --cycle data/examples/blowdown_cycle.csv \
#           --out blowdown.csv --init-given
# (--init-given starts from the tanks' initial states; the default steady
# initialisation would start at the end state, equal pressures.)
# Tank a: 0.01 m3 at 5 bar, tank b: 0.02 m3 at 1 bar, both 300 K.  Mass and
# energy are conserved: the pressures meet at 2.33 bar after about 1.6 s,
# tank a cools by expansion to about 241 K, tank b warms to about 341 K.
name: blowdown
medium: nasa7

components:
  tank_a:
    plugin: edl.volume
    V: 0.01
    p_init: 5.0e5
    T_init: 300
    composition: air
  orifice:
    plugin: edl.orifice
    Cd: 0.8
    A: 5.0e-5
  tank_b:
    plugin: edl.volume
    V: 0.02
    p_init: 1.0e5
    T_init: 300
    composition: air

connections:
  - [tank_a.port, orifice.a]
  - [orifice.b, tank_b.port]

inputs:
  u_area: orifice.u

outputs:
  p_a: tank_a.p
  p_b: tank_b.p
  T_a: tank_a.T
  T_b: tank_b.T
  W: orifice.W
