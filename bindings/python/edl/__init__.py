"""edl — Python bindings of the EDL engine-dynamics library (libedl, via ctypes).

    import edl
    edl.plugins()                          # descriptors of every component plugin found
    m = edl.Model("data/engines/we2011/we2011.yaml")
    m["cyl.eta_sc"] = 1.05                 # parameters by "component.symbol"
    df = m.run(cycle_df, dt_out=0.1)       # DataFrame: time + named outputs
    sim = m.simulate(); sim.initialize(u); y = sim.step(0.01, u)   # co-simulation
    edl.plot.plot_results(df, ["p_im", "n_t"]).savefig("x.png")

The CAN bridge is in edl.can (imported on demand: it needs python-can and cantools).
See docs/python.md.  libedl is found relative to this package (../../../build/lib) or by
EDL_LIB; its log goes to the Python logger "edl.lib".
"""
from ._lib import LIB_PATH, EdlError
from .core import (Model, Registry, Simulation, default_registry, describe, load_model, plugins,
                   run)
from . import plot

__all__ = ["LIB_PATH", "EdlError", "Model", "Registry", "Simulation", "default_registry", "describe",
           "load_model", "plugins", "run", "plot"]
__version__ = "0.1.0"
