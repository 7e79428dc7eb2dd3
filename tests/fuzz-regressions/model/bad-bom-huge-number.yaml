components:
  a: {plugin: edl.volume, V: 1e400}
