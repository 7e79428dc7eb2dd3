components:
  a: {plugin: "edl.vol\nume"}
