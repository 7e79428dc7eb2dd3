components:
  a: {plugin: edl.volume}
thermo: x.csv
thermo: y.csv
