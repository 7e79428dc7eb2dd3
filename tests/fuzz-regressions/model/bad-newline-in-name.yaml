components:
  "a\nb": {plugin: edl.volume}
