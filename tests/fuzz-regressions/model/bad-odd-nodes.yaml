components:
  a: {plugin: edl.volume}
inputs:
  u: {to: {x: y}}
  time: a.nothing
outputs:
  [1]: a.p
initial:
  {a: b}: 1
