components:
  a: {plugin: edl.volume, V: 0.01, p_init: 5.0e5, T_init: 300}
  b: {plugin: edl.volume, V: 0.02, p_init: 1.0e5, T_init: 300}
  o: {plugin: edl.orifice, A: 1.0e-5, Cd: 0.8}
connections:
  - [a.port, o.a]
  - [o.b, b.port]
inputs:
  u_area: {to: [o.u], default: 1}
outputs:
  p_a: a.p
  p_b: b.p
initial:
  a.U: 1.0e4
