components  :
a: {pluggin: edl.volume}
thermo: /dein:edl.ambient}
thermo: /dev/null
