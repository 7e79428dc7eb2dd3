components:
  a: {plugin: edl.volume}
connections:
  - [a.port, a.port]
  - [a.p, a.p]
  - [.x, a.]
  - ["", null]
