components:
  a: {plugin: edl.volume}
  a: {plugin: edl.volume}
