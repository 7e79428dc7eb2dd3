"""Plugins, models and simulations over libedl (see docs/python.md).

The physics runs in C; this module only moves numbers across.  Objects own their C
counterparts and free them when garbage-collected (or on close()); a Simulation keeps its
Model alive, a Model keeps its Registry alive, since the C side borrows them.
"""
import math
import os
import threading
import weakref
from ctypes import byref, c_double, c_int
from pathlib import Path

import numpy as np
import pandas as pd

from . import _lib
from ._lib import EdlError, b, capture_errors, lib, s

__all__ = ["Registry", "Model", "Simulation", "plugins", "describe", "load_model", "run",
           "default_registry"]


# ---- descriptors -------------------------------------------------------------------------------
def _num(v):
    return None if not math.isfinite(v) else float(v)


def _desc_dict(d, source=None):
    """A component descriptor as a dict (the same keys as `edl-inspect ID`)."""
    out = {"id": s(d.id), "version": s(d.version), "description": s(d.description),
           "feedthrough": bool(d.flags & _lib.EDL_FEEDTHROUGH)}
    if source:
        out["plugin_file"] = source
    out["ports"] = [{"symbol": s(p.symbol), "kind": _lib.PORT_KINDS[p.kind], "role": _lib.PORT_ROLES[p.role],
                     "optional": bool(p.flags & _lib.EDL_PORT_OPTIONAL), "description": s(p.description)}
                    for p in (d.ports[i] for i in range(d.nports))]
    params = []
    for i in range(d.nparams):
        p = d.params[i]
        q = {"symbol": s(p.symbol), "unit": s(p.unit)}
        if p.type == _lib.EDL_PARAM_REAL:
            q.update(type="real", default=_num(p.default), min=_num(p.min), max=_num(p.max))
        else:
            q.update(type="file" if p.flags & _lib.EDL_PARAM_FILE else "string", default=s(p.def_string))
        q["description"] = s(p.description)
        params.append(q)
    out["parameters"] = params
    out["states"] = [{"symbol": s(x.symbol), "unit": s(x.unit), "nominal": _num(x.nominal),
                      "positive": bool(x.flags & _lib.EDL_STATE_POSITIVE),
                      "accumulator": bool(x.flags & _lib.EDL_STATE_ACCUMULATOR),
                      "trace": bool(x.flags & _lib.EDL_STATE_TRACE),
                      "description": s(x.description)}
                     for x in (d.states[i] for i in range(d.nstates))]
    out["inputs"] = [{"symbol": s(x.symbol), "unit": s(x.unit), "description": s(x.description),
                      "default": _num(x.default)} for x in (d.inputs[i] for i in range(d.ninputs))]
    out["outputs"] = [{"symbol": s(x.symbol), "unit": s(x.unit), "description": s(x.description)}
                      for x in (d.outputs[i] for i in range(d.noutputs))]
    return out


class Registry:
    """The component plugins found on the search path (EDL_PLUGIN_PATH, then the build tree)."""

    def __init__(self, dirs=(), files=(), default=True):
        self._h = lib.edl_registry_create(_lib.LOGP)
        if not self._h:
            raise EdlError("edl_registry_create failed")
        if default:
            lib.edl_registry_load_default(self._h)
        for d in dirs:
            lib.edl_registry_load_dir(self._h, b(str(d)))
        for f in files:
            lib.edl_registry_load_file(self._h, b(str(f)))
        weakref.finalize(self, lib.edl_registry_free, self._h)

    def __len__(self):
        return lib.edl_registry_count(self._h)

    def ids(self):
        return [s(lib.edl_registry_get(self._h, i).contents.id) for i in range(len(self))]

    def descriptors(self):
        return [_desc_dict(lib.edl_registry_get(self._h, i).contents, s(lib.edl_registry_source(self._h, i)))
                for i in range(len(self))]

    def describe(self, component_id):
        for i in range(len(self)):
            d = lib.edl_registry_get(self._h, i).contents
            if s(d.id) == component_id:
                return _desc_dict(d, s(lib.edl_registry_source(self._h, i)))
        raise KeyError(f"unknown component '{component_id}' (edl.plugins() lists them)")

    @property
    def refused(self):
        return [s(lib.edl_registry_refused(self._h, i)) for i in range(lib.edl_registry_refused_count(self._h))]


_default = None
_default_lock = threading.Lock()


def default_registry():
    """The process-wide registry of the default search path, loaded on first use."""
    global _default
    with _default_lock:
        if _default is None:
            _default = Registry()
        return _default


def plugins():
    """Descriptors of every component found (list of dicts, as `edl-inspect --all`)."""
    return default_registry().descriptors()


def describe(component_id):
    """The descriptor of one component id (dict, as `edl-inspect ID`)."""
    return default_registry().describe(component_id)


# ---- models ---------------------------------------------------------------------------------------
class Model:
    """A model file: components, connections, inputs, outputs.  Parameters can be changed
    (they take effect in simulations created afterwards) and the model written back."""

    def __init__(self, path=None, *, text=None, name="<text>", base_dir=None, registry=None):
        self.registry = registry or default_registry()
        with capture_errors() as errs:
            if text is not None:
                raw = b(text)
                bd = str(base_dir) if base_dir is not None else os.getcwd()
                self._h = lib.edl_model_parse(raw, len(raw), b(name), b(bd), self.registry._h, _lib.LOGP)
                self.path = None
            else:
                self.path = Path(path)
                self._h = lib.edl_model_load(b(str(path)), self.registry._h, _lib.LOGP)
        if not self._h:
            raise EdlError(f"cannot load model {path if text is None else name}", errs)
        # freed when collected; the finalizer holds the registry, so the plugins stay loaded
        # until then even when model and registry die together in a reference cycle
        weakref.finalize(self, _free_model, self._h, self.registry)

    @classmethod
    def load(cls, path, registry=None):
        return cls(path, registry=registry)

    @classmethod
    def parse(cls, text, name="<text>", base_dir=None, registry=None):
        return cls(text=text, name=name, base_dir=base_dir, registry=registry)

    def __repr__(self):
        return f"<edl.Model {self.name!r}: {len(self.components)} components, inputs {self.inputs}>"

    # structure
    @property
    def name(self):
        return s(lib.edl_model_name(self._h))

    @property
    def components(self):
        """{component name: plugin id}."""
        n = lib.edl_model_ncomponents(self._h)
        return {s(lib.edl_model_component_name(self._h, i)): s(lib.edl_model_component_desc(self._h, i).contents.id)
                for i in range(n)}

    def component_descriptor(self, name):
        i = lib.edl_model_find_component(self._h, b(name))
        if i < 0:
            raise KeyError(f"model '{self.name}' has no component '{name}'")
        return _desc_dict(lib.edl_model_component_desc(self._h, i).contents)

    @property
    def inputs(self):
        return [s(lib.edl_model_input_name(self._h, i)) for i in range(lib.edl_model_ninputs(self._h))]

    @property
    def input_defaults(self):
        """{input: default} for the inputs that have one."""
        out, v = {}, c_double()
        for i in range(lib.edl_model_ninputs(self._h)):
            if lib.edl_model_input_default(self._h, i, byref(v)):
                out[s(lib.edl_model_input_name(self._h, i))] = v.value
        return out

    @property
    def outputs(self):
        return [s(lib.edl_model_output_name(self._h, i)) for i in range(lib.edl_model_noutputs(self._h))]

    @property
    def output_units(self):
        """{output: unit} as the target's component descriptor gives it (e.g. "Pa", "rpm")."""
        return {s(lib.edl_model_output_name(self._h, i)): s(lib.edl_model_output_unit(self._h, i))
                for i in range(lib.edl_model_noutputs(self._h))}

    # parameters
    def parameters(self, component=None):
        """{"component.symbol": value} of every parameter (REAL as float, STRING as str)."""
        out = {}
        n = lib.edl_model_ncomponents(self._h)
        for i in range(n):
            cname = s(lib.edl_model_component_name(self._h, i))
            if component is not None and cname != component:
                continue
            d = lib.edl_model_component_desc(self._h, i).contents
            for j in range(d.nparams):
                path = f"{cname}.{s(d.params[j].symbol)}"
                out[path] = self.get(path) if d.params[j].type == _lib.EDL_PARAM_REAL else self.get_string(path)
        return out

    def get(self, path):
        v = c_double()
        if lib.edl_model_get_param(self._h, b(path), byref(v)) != 0:
            sv = lib.edl_model_get_string(self._h, b(path))
            if sv is not None:
                return s(sv)
            raise KeyError(f"model '{self.name}' has no parameter '{path}'")
        return v.value

    def get_string(self, path):
        sv = lib.edl_model_get_string(self._h, b(path))
        if sv is None:
            raise KeyError(f"model '{self.name}' has no string parameter '{path}'")
        return s(sv)

    def set(self, path, value):
        """Set a parameter "component.symbol"; ValueError (with the library's message) when the
        name is unknown or the value outside the descriptor's [min, max]."""
        with capture_errors() as errs:
            if isinstance(value, str):
                rc = lib.edl_model_set_string(self._h, b(path), b(value))
            else:
                rc = lib.edl_model_set_param(self._h, b(path), float(value))
        if rc != 0:
            raise ValueError("; ".join(errs) or f"cannot set '{path}' = {value!r}")

    __getitem__ = get
    __setitem__ = set

    def set_initial(self, path, value):
        with capture_errors() as errs:
            rc = lib.edl_model_set_initial(self._h, b(path), float(value))
        if rc != 0:
            raise ValueError("; ".join(errs) or f"cannot set initial '{path}'")

    def save(self, path):
        with capture_errors() as errs:
            rc = lib.edl_model_write(self._h, b(str(path)), _lib.LOGP)
        if rc != 0:
            raise EdlError(f"cannot write {path}", errs)

    # simulation
    def simulate(self, **options):
        """A new Simulation of this model (options: rtol, atol, fixed_step, max_step, init, error_norm,
        max_order, jac_refresh_steps, jac_async_steps, trace_coupling)."""
        return Simulation(self, **options)

    def run(self, cycle, dt_out=0.1, t_end=None, timeout=None, **options):
        """Simulate over a cycle (DataFrame / dict of columns / CSV path) -> DataFrame
        (Simulation.run; options as simulate())."""
        return Simulation(self, **options).run(cycle, dt_out=dt_out, t_end=t_end, timeout=timeout)


def _free_model(h, registry):
    lib.edl_model_free(h)


def _free_sim(h, cycle, model):
    lib.edl_sim_free(h)
    if cycle[0]:
        lib.edl_csv_free(cycle[0])


def load_model(path, registry=None):
    return Model(path, registry=registry)


# ---- cycles -------------------------------------------------------------------------------------
def _cycle_text(cycle):
    """A cycle (DataFrame, dict of columns or path) as CSV text with 'time' first."""
    if isinstance(cycle, (str, os.PathLike)):
        return Path(cycle).read_bytes(), str(cycle)
    df = pd.DataFrame(cycle)
    if "time" not in df.columns:
        if df.index.name == "time":
            df = df.reset_index()
        else:
            raise ValueError("cycle needs a 'time' column [s]")
    cols = ["time"] + [c for c in df.columns if c != "time"]
    arr = df[cols].to_numpy(dtype=float)
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(f"cycle: non-finite value in row {bad[0]}, column '{cols[bad[1]]}'")
    lines = [",".join(cols)] + [",".join(repr(float(v)) for v in row) for row in arr]
    return ("\n".join(lines) + "\n").encode(), "<cycle>"


# ---- simulations ------------------------------------------------------------------------------
_INIT = {"steady": _lib.EDL_INIT_STEADY, "given": _lib.EDL_INIT_GIVEN}
_NORM = {"rms": _lib.EDL_NORM_RMS, "max": _lib.EDL_NORM_MAX}
_TRACE = {"auto": _lib.EDL_TRACE_AUTO, "full": _lib.EDL_TRACE_FULL}


class Simulation:
    """One simulation of a model.  Two ways to drive it:

    - ``run(cycle)`` integrates over a cycle table and returns a DataFrame (time + outputs);
    - ``initialize(inputs)`` then ``step(dt, inputs)`` for co-simulation: inputs are held
      constant over each step, ``step`` returns the outputs at the new time.
    Not thread-safe: use one simulation from one thread at a time.
    """

    def __init__(self, model, *, rtol=None, atol=None, fixed_step=None, max_step=None, init="steady",
                 error_norm="rms", max_order=None, jac_refresh_steps=None, jac_async_steps=None,
                 trace_coupling="auto"):
        if isinstance(model, (str, os.PathLike)):
            model = Model(model)
        self.model = model
        o = _lib.SimOptions()
        lib.edl_sim_options_default(byref(o))
        if rtol is not None:
            o.rtol = rtol
        if atol is not None:
            o.atol = atol
        if fixed_step is not None:
            o.fixed_step = fixed_step
        if max_step is not None:
            o.max_step = max_step
        if init not in _INIT:
            raise ValueError(f"init must be one of {sorted(_INIT)}, not {init!r}")
        o.init = _INIT[init]
        if error_norm not in _NORM:
            raise ValueError(f"error_norm must be one of {sorted(_NORM)}, not {error_norm!r}")
        o.error_norm = _NORM[error_norm]
        if trace_coupling not in _TRACE:
            raise ValueError(f"trace_coupling must be one of {sorted(_TRACE)}, not {trace_coupling!r}")
        o.trace_coupling = _TRACE[trace_coupling]
        if max_order is not None:
            if max_order not in range(1, 6):
                raise ValueError(f"max_order must be 1..5, not {max_order!r}")
            o.max_order = max_order
        if jac_refresh_steps is not None:
            if int(jac_refresh_steps) != jac_refresh_steps or jac_refresh_steps < 1:
                raise ValueError(f"jac_refresh_steps must be an integer >= 1, not {jac_refresh_steps!r}")
            o.jac_refresh_steps = int(jac_refresh_steps)
        if jac_async_steps is not None:
            if int(jac_async_steps) != jac_async_steps or jac_async_steps < 0:
                raise ValueError(f"jac_async_steps must be an integer >= 0, not {jac_async_steps!r}")
            o.jac_async_steps = int(jac_async_steps)
        self.options = {"rtol": o.rtol, "atol": o.atol, "fixed_step": o.fixed_step,
                        "max_step": o.max_step, "init": init, "error_norm": error_norm,
                        "max_order": o.max_order or 5, "jac_refresh_steps": o.jac_refresh_steps,
                        "jac_async_steps": o.jac_async_steps, "trace_coupling": trace_coupling}
        self._opts = o
        with capture_errors() as errs:
            self._h = lib.edl_sim_create(model._h, byref(o), _lib.LOGP)
        if not self._h:
            raise EdlError(f"cannot create a simulation of model '{model.name}'", errs)
        self.inputs = model.inputs
        self.outputs = model.outputs
        self._in_index = {n: i for i, n in enumerate(self.inputs)}
        self._n_out = len(self.outputs)
        self._cycle = [None]   # the bound cycle (the simulation borrows it)
        self._stop_flag = c_int(0)
        self._initialized = False
        self._ran = False
        self._finalizer = weakref.finalize(self, _free_sim, self._h, self._cycle, model)

    def close(self):
        """Free the C simulation now (it is also freed when garbage-collected)."""
        self._h = None
        self._finalizer()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _check(self):
        if not self._h:
            raise EdlError("simulation is closed")

    # state
    @property
    def time(self):
        self._check()
        return lib.edl_sim_time(self._h)

    @property
    def state_names(self):
        return [s(lib.edl_sim_state_name(self._h, i)) for i in range(lib.edl_sim_nstates(self._h))]

    @property
    def states(self):
        """A copy of the state vector (numpy array, in state_names order)."""
        self._check()
        n = lib.edl_sim_nstates(self._h)
        return np.ctypeslib.as_array(lib.edl_sim_states(self._h), (n,)).copy() if n else np.zeros(0)

    @property
    def nominal(self):
        """The states' nominal scales (numpy array, in state_names order): the
        error weights of the solver and the scale of the steady-state test."""
        self._check()
        n = lib.edl_sim_nstates(self._h)
        return np.ctypeslib.as_array(lib.edl_sim_nominal(self._h), (n,)).copy() if n else np.zeros(0)

    def set_states(self, values):
        """Set states before the first step (dict name -> value, or a full array)."""
        self._check()
        if self._ran:
            raise EdlError("states can only be set before the simulation has advanced")
        n = lib.edl_sim_nstates(self._h)
        x = np.ctypeslib.as_array(lib.edl_sim_states(self._h), (n,))
        if isinstance(values, dict):
            for k, v in values.items():
                i = lib.edl_sim_find_state(self._h, b(k))
                if i < 0:
                    raise KeyError(f"no state '{k}'")
                x[i] = v
        else:
            x[:] = np.asarray(values, dtype=float)

    def load_states(self, path):
        with capture_errors() as errs:
            rc = lib.edl_sim_load_states(self._h, b(str(path)))
        if rc:
            raise EdlError(f"cannot load states from {path}", errs)

    # inputs / outputs
    def set_inputs(self, inputs=None, **kw):
        """Set model inputs (held until set again)."""
        self._check()
        vals = dict(inputs or {}, **kw)
        for k, v in vals.items():
            i = self._in_index.get(k)
            if i is None:
                raise KeyError(f"model '{self.model.name}' has no input '{k}' (inputs: {self.inputs})")
            v = float(v)
            if not math.isfinite(v):
                raise ValueError(f"input '{k}' = {v} is not finite")
            lib.edl_sim_set_input_at(self._h, i, v)

    def get_inputs(self):
        self._check()
        return {n: lib.edl_sim_get_input(self._h, i) for n, i in self._in_index.items()}

    def output_array(self):
        """Outputs at the current time and state, as a numpy array in `outputs` order."""
        self._check()
        p = lib.edl_sim_outputs(self._h)
        return np.ctypeslib.as_array(p, (self._n_out,)).copy() if self._n_out else np.zeros(0)

    def output_values(self):
        """Outputs at the current time and state, {name: value}."""
        return dict(zip(self.outputs, self.output_array().tolist()))

    # step-wise co-simulation
    def initialize(self, inputs=None, t0=0.0, **kw):
        """Set inputs and initialise at t0 (steady state or given states per `init`)."""
        self._check()
        if self._ran:
            raise EdlError("initialize() must come before the first step")
        self.set_inputs(inputs, **kw)
        with capture_errors() as errs:
            rc = lib.edl_sim_initialize(self._h, float(t0))
        if rc != 0:
            raise EdlError(f"initialisation of '{self.model.name}' failed at t = {t0}", errs)
        self._initialized = True
        return self.output_values()

    def advance(self, t):
        """Integrate to absolute time t with the inputs as set."""
        self._check()
        if not self._initialized:
            self.initialize()
        self._ran = True
        with capture_errors() as errs:
            rc = lib.edl_sim_advance(self._h, float(t))
        if rc != 0:
            raise EdlError(f"simulation of '{self.model.name}' failed at t = {self.time:.6g} s", errs)

    def wait_until(self, deadline, warm=True):
        """Wait on this thread until time.monotonic() reaches `deadline` [s] (CLOCK_MONOTONIC),
        as a real-time loop waits for its next tick: polling, with the model's right-hand side
        evaluated over and over at the current state meanwhile if `warm`, so that the next
        step does not start cold (edl_sim_wait_until).  Changes no result or statistic.
        The GIL is released while waiting.  Returns the number of warm evaluations."""
        self._check()
        return lib.edl_sim_wait_until(self._h, float(deadline), 1 if warm else 0)

    def step(self, dt, inputs=None, **kw):
        """Hold `inputs` (dict, or keywords) for dt seconds; returns the outputs at the new
        time as {name: value}.  The first call initialises with these inputs if needed."""
        if inputs or kw:
            self.set_inputs(inputs, **kw)
        if not self._initialized:
            self.initialize(t0=0.0)
        if not dt > 0:
            raise ValueError("dt must be > 0")
        self.advance(self.time + dt)
        return self.output_values()

    # cycles
    def run(self, cycle, dt_out=0.1, t_end=None, timeout=None):
        """Integrate over a cycle (DataFrame or dict with a 'time' column, or a CSV path) from
        its first time to its last (or t_end) and return a DataFrame: time + outputs every
        dt_out.  On a solver failure raises EdlError with the rows so far in .results.
        timeout: wall seconds after which the run is stopped (EdlError with .results);
        stop() from another thread ends the run early (the rows so far are returned)."""
        self._check()
        if self._ran or self._initialized:
            raise EdlError("run() needs a fresh simulation (Model.run() makes one)")
        text, name = _cycle_text(cycle)
        with capture_errors() as errs:
            c = lib.edl_csv_parse(text, len(text), b(name), _lib.LOGP)
            if not c:
                raise EdlError("bad cycle", errs)
            self._cycle[0] = c  # the simulation borrows it: freed with the simulation
            if lib.edl_sim_bind_cycle(self._h, c) != 0:
                raise EdlError("cycle does not fit the model", errs)
        t0 = lib.edl_csv_col(c, 0)[0]
        with capture_errors() as errs:
            if lib.edl_sim_initialize(self._h, t0) != 0:
                raise EdlError(f"initialisation of '{self.model.name}' failed at t = {t0}", errs)
        self._initialized = self._ran = True
        rows, failure = [], []

        def on_row(user, t, y, ny):
            try:
                rows.append((t, *y[:ny]))
                return 0
            except BaseException as e:  # e.g. KeyboardInterrupt: stop the run, re-raise below
                failure.append(e)
                return 1

        cb = _lib.ROW_FN(on_row)
        stop = self._stop_flag
        stop.value = 0
        timer, fired = None, []
        if timeout is not None:
            timer = threading.Timer(timeout, lambda: (fired.append(True), self.stop()))
            timer.daemon = True
            timer.start()
        try:
            with capture_errors() as errs:   # the GIL is released during the call
                rc = lib.edl_sim_run(self._h, float(dt_out), float(t_end or 0.0), cb, None, byref(stop))
        finally:
            if timer:
                timer.cancel()
        df = pd.DataFrame(rows, columns=["time"] + self.outputs)
        if failure:
            raise failure[0]
        if rc == 1:
            if fired:
                e = EdlError(f"run of '{self.model.name}' stopped after the {timeout} s timeout at t = {self.time:.6g} s")
                e.results = df
                raise e
            return df
        if rc != 0:
            e = EdlError(f"run of '{self.model.name}' failed at t = {self.time:.6g} s", errs)
            e.results = df
            raise e
        return df

    def stop(self):
        """Ask a running run() (in another thread) to stop after its current step."""
        self._stop_flag.value = 1

    @property
    def stats(self):
        st = _lib.SimStats()
        lib.edl_sim_get_stats(self._h, byref(st))
        return {k: getattr(st, k) for k, _ in _lib.SimStats._fields_}


def run(model, cycle, dt_out=0.1, t_end=None, timeout=None, **options):
    """Run a model (Model or model-file path) over a cycle -> DataFrame."""
    if not isinstance(model, Model):
        model = Model(model)
    return model.run(cycle, dt_out=dt_out, t_end=t_end, timeout=timeout, **options)
