components:
  a: {plugin: edl.volume}
thermo: /dev/null
