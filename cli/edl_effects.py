"""The effect library shared by edl-diagnose and edl-synth (docs/diagnose.md).

A model file is read as text structure (YAML through PyYAML's BaseLoader: every scalar
stays the text the user wrote, so numbers, paths and choices are written back as they
were) and edited: components added, connections re-wired, parameters changed, input
scales set.  The candidate effects are generated from the model's structure, found
through the components' descriptors (libedl, via the edl package), never from names of
a particular engine:

  category           where                                    parameters
  heat_transfer      a REAL parameter in W/K or W/(m2 K) of a component whose heat ports
                     are connected (or that has none): gas-wall hA of a walled volume,
                     a wall-ambient conductance G, a block's UA, a cylinder's h_tot
  thermal_mass       a REAL parameter in J/K (a wall's C_w, a block's C), together with
                     the conductance from that wall to ambient when there is one
  leak               a gas volume (a component with a gas NODE port and dynamic states):
                     a new edl.orifice to a new edl.ambient at the model's ambient state
  restriction        a flow component (two or more gas FLOW ports, no gas node): its
                     area (m2), discharge coefficient or loss/friction coefficient
  efficiency         a REAL parameter eta*/eps* (unit -) that is an efficiency or an
                     effectiveness (not a floor or an estimate)
  fuel               a model input feeding an injected quantity (unit mg/...): its scale
  actuator_dynamics  a model input named u_* (an actuator command, not the fuel): a new
                     edl.effects.lag between the input and the components it drives
  sensor_dynamics    a model output that is a component output: a new edl.effects.lag
                     between the component and the output (time constant and dead time)
  sensor_offset      the same place: a new edl.effects.gain (gain and offset)
  friction           a torque output (N m) with a speed input (rpm): a new
                     edl.effects.friction taking c_0 + c_1 N + c_2 N^2 off the torque

Each candidate knows its parameters (bounds, scaling, the value meaning "no effect",
the perturbation used to screen it), how to write itself into a model (apply) and, for
the measurement-side ones (sensor_*, friction), how to act on simulated outputs without
a new simulation (predict), which is exactly what the inserted component computes.
"""
import copy
import math
import os
import re
from pathlib import Path

import numpy as np
import yaml

import edl
from edl import _lib

CATEGORIES = ("heat_transfer", "thermal_mass", "leak", "restriction", "sensor_dynamics",
              "sensor_offset", "actuator_dynamics", "efficiency", "fuel", "friction")
THERMAL = ("heat_transfer", "thermal_mass")
OUTPUT_SIDE = ("sensor_dynamics", "sensor_offset", "friction")

_lib.lib.edl_model_output_unit.restype = _lib.c_char_p
_lib.lib.edl_model_output_unit.argtypes = [_lib.c_void_p, _lib.c_int]
_lib.lib.edl_model_output_target.restype = _lib.c_char_p
_lib.lib.edl_model_output_target.argtypes = [_lib.c_void_p, _lib.c_int]


class EffectError(Exception):
    """A model file that cannot take an effect, or a bad effect specification."""


def output_units(model):
    """{output: unit} of an edl.Model (from the descriptors)."""
    out = {}
    for i, n in enumerate(model.outputs):
        u = _lib.lib.edl_model_output_unit(model._h, i)
        out[n] = u.decode() if u else ""
    return out


# ---- the model file as an editable structure ------------------------------------------------
_SAFE = re.compile(r"^[A-Za-z0-9_.+\-/]+$")


def _scalar(v):
    s = v if isinstance(v, str) else repr(float(v)) if isinstance(v, float) else str(v)
    if s == "" or not _SAFE.match(s) or s.lower() in ("yes", "no", "on", "off", "true", "false", "null", "~"):
        return "'" + s.replace("'", "''") + "'"
    return s


def fmt_num(v):
    return repr(float(v))


class ModelDoc:
    """A model file's structure: components, connections, inputs, outputs, initial."""

    def __init__(self, path=None, data=None, base_dir=None):
        if path is not None:
            self.path = Path(path).resolve()
            self.base_dir = self.path.parent
            with open(path) as f:
                data = yaml.load(f, Loader=yaml.BaseLoader)
        else:
            self.path = None
            self.base_dir = Path(base_dir)
        if not isinstance(data, dict) or not isinstance(data.get("components"), dict):
            raise EffectError(f"{path}: not a model file (no 'components' mapping)")
        self.data = data
        self.data.setdefault("connections", [])
        self.data.setdefault("inputs", {})
        self.data.setdefault("outputs", {})
        self._desc = {}

    def copy(self):
        d = ModelDoc(data=copy.deepcopy(self.data), base_dir=self.base_dir)
        d.path = self.path
        d._desc = self._desc
        return d

    # structure
    @property
    def components(self):
        return self.data["components"]

    @property
    def connections(self):
        return self.data["connections"]

    @property
    def inputs(self):
        return self.data["inputs"]

    @property
    def outputs(self):
        return self.data["outputs"]

    def plugin(self, comp):
        return self.components[comp]["plugin"]

    def desc(self, comp):
        pid = self.plugin(comp)
        if pid not in self._desc:
            try:
                self._desc[pid] = edl.describe(pid)
            except KeyError:
                raise EffectError(f"component '{comp}': unknown plugin id '{pid}' (edl-inspect --list shows them)")
        return self._desc[pid]

    def param_desc(self, comp, sym):
        for p in self.desc(comp)["parameters"]:
            if p["symbol"] == sym:
                return p
        return None

    def port_desc(self, comp, sym):
        for p in self.desc(comp)["ports"]:
            if p["symbol"] == sym:
                return p
        return None

    def get(self, comp, sym):
        """A REAL parameter's value (the file's, else the descriptor default)."""
        v = self.components[comp].get(sym)
        if v is None:
            v = self.param_desc(comp, sym)["default"]
        return float(v)

    def set(self, comp, sym, value):
        self.components[comp][sym] = fmt_num(value)

    def unique(self, base):
        name, k = re.sub(r"[^A-Za-z0-9_]", "_", base), 2
        cand = name
        while cand in self.components:
            cand = f"{name}_{k}"
            k += 1
        return cand

    def node_of(self, ref):
        """Index of the connection holding 'comp.sym', or -1."""
        for i, node in enumerate(self.connections):
            if ref in node:
                return i
        return -1

    def port_connected(self, comp, sym):
        return self.node_of(f"{comp}.{sym}") >= 0

    def input_targets(self, name):
        v = self.inputs[name]
        to = v.get("to") if isinstance(v, dict) else v
        return list(to) if isinstance(to, list) else [to]

    def set_input_targets(self, name, targets):
        v = self.inputs[name]
        t = targets[0] if len(targets) == 1 else list(targets)
        if isinstance(v, dict):
            v["to"] = t
        else:
            self.inputs[name] = t

    def input_option(self, name, key, default):
        v = self.inputs[name]
        return float(v[key]) if isinstance(v, dict) and key in v else default

    def set_input_option(self, name, key, value):
        v = self.inputs[name]
        if not isinstance(v, dict):
            v = {"to": v}
            self.inputs[name] = v
        v[key] = fmt_num(value)

    def add_component(self, name, plugin, **params):
        self.components[name] = {"plugin": plugin, **{k: (fmt_num(v) if not isinstance(v, str) else v)
                                                       for k, v in params.items()}}

    def connect_signal(self, src, dst):
        """Feed input dst from output src (joining the node src already starts)."""
        for node in self.connections:
            if node and node[0] == src:
                node.append(dst)
                return
        self.connections.append([src, dst])

    def reroute_signal(self, src, new_src, keep=()):
        """Every input fed by src is fed by new_src instead (except those in keep)."""
        moved = []
        for node in self.connections:
            if node and node[0] == src:
                rest = [r for r in node[1:] if r not in keep]
                node[1:] = [r for r in node[1:] if r in keep]
                moved += rest
        self.connections[:] = [n for n in self.connections if len(n) > 1 or not n or n[0] != src]
        for r in moved:
            self.connect_signal(new_src, r)

    def without_unused(self, keep_outputs):
        """A copy without the signal components (no ports) that drive no other component
        and no output in keep_outputs: bookkeeping integrals and the like, which only cost
        solver time in a diagnosis (an unbounded integral makes the error control work)."""
        d = self.copy()
        while True:
            drop = None
            for c in d.components:
                if d.desc(c)["ports"]:
                    continue
                drives = any(n and n[0].split(".")[0] == c and len(n) > 1 for n in d.connections)
                shown = any(v.split(".")[0] == c for k, v in d.outputs.items() if k in keep_outputs)
                if drives or shown:
                    continue
                sole = any(d.input_targets(n) and all(t.split(".")[0] == c for t in d.input_targets(n))
                           for n in d.inputs)
                if not sole:
                    drop = c
                    break
            if drop is None:
                return d
            del d.components[drop]
            d.data["connections"] = [n for n in ([r for r in n if r.split(".")[0] != drop] for n in d.connections)
                                     if len(n) > 1]
            d.data["outputs"] = {k: v for k, v in d.outputs.items() if v.split(".")[0] != drop}
            for n in list(d.inputs):
                tg = d.input_targets(n)
                if any(t.split(".")[0] == drop for t in tg):
                    d.set_input_targets(n, [t for t in tg if t.split(".")[0] != drop])

    # writing
    def file_params(self):
        out = []
        for c, spec in self.components.items():
            for p in self.desc(c)["parameters"]:
                if p["type"] == "file" and spec.get(p["symbol"]):
                    out.append((c, p["symbol"]))
        return out

    def text(self, dest_dir=None):
        """The model file text; file paths re-based to dest_dir (default: the model's own)."""
        d = copy.deepcopy(self.data)

        def rebase(v):
            if not v or dest_dir is None:
                return v
            p = Path(v) if os.path.isabs(v) else (self.base_dir / v)
            return os.path.relpath(os.path.normpath(p), dest_dir)

        for c, s in self.file_params():
            d["components"][c][s] = rebase(d["components"][c][s])
        if d.get("thermo"):
            d["thermo"] = rebase(d["thermo"])
        lines = []
        for k, v in d.items():
            if k == "components":
                lines.append("components:")
                for c, spec in v.items():
                    lines.append(f"  {c}:")
                    for pk, pv in spec.items():
                        lines.append(f"    {pk}: {_scalar(pv)}")
            elif k == "connections":
                lines.append("connections:")
                for node in v:
                    lines.append("  - [" + ", ".join(_scalar(r) for r in node) + "]")
            elif k == "inputs":
                lines.append("inputs:")
                for n, spec in v.items():
                    lines.append(f"  {n}: {_flow(spec)}")
            elif isinstance(v, dict):
                lines.append(f"{k}:")
                for n, spec in v.items():
                    lines.append(f"  {_scalar(n)}: {_flow(spec)}")
            elif isinstance(v, list):
                lines.append(f"{k}: {_flow(v)}")
            else:
                lines.append(f"{k}: {_scalar(v)}")
        return "\n".join(lines) + "\n"

    def model(self, registry=None):
        return edl.Model.parse(self.text(), name=self.data.get("name", "model"), base_dir=self.base_dir,
                               registry=registry)

    def write(self, path, header=""):
        path = Path(path)
        txt = self.text(dest_dir=path.resolve().parent)
        return header + txt


def _flow(v):
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_flow(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(_flow(x) for x in v) + "]"
    return _scalar(v)


# ---- the model's structure as seen through the descriptors -----------------------------------
class Structure:
    """Volumes, walls, flow components, heat links, actuator and fuel inputs, measured outputs."""

    def __init__(self, doc, model):
        self.doc, self.model = doc, model
        self.units = output_units(model)
        self.out_targets = {n: doc.outputs[n] for n in model.outputs}
        # component adjacency through physical nodes
        self.adj = {c: set() for c in doc.components}
        for node in doc.connections:
            comps = {r.split(".")[0] for r in node}
            for a in comps:
                self.adj.setdefault(a, set()).update(comps - {a})

    def distance(self, a, targets, limit=6):
        seen, front, d = {a}, {a}, 0
        while front and d <= limit:
            if front & set(targets):
                return d
            nxt = set()
            for c in front:
                nxt |= self.adj.get(c, set())
            front = nxt - seen
            seen |= nxt
            d += 1
        return limit + 1

    def is_volume(self, c):
        d = self.doc.desc(c)
        gas_node = any(p["kind"] == "gas" and p["role"] == "node" for p in d["ports"])
        dyn = any(not s["accumulator"] for s in d["states"])
        return gas_node and dyn

    def gas_node_port(self, c):
        for p in self.doc.desc(c)["ports"]:
            if p["kind"] == "gas" and p["role"] == "node":
                return p["symbol"]
        return None

    def is_flow_component(self, c):
        d = self.doc.desc(c)
        gflow = [p for p in d["ports"] if p["kind"] == "gas" and p["role"] == "flow"]
        gnode = [p for p in d["ports"] if p["kind"] == "gas" and p["role"] == "node"]
        return len(gflow) >= 2 and not gnode

    def heat_ports_ok(self, c):
        """Heat ports all connected (or none): its heat parameters act."""
        hp = [p for p in self.doc.desc(c)["ports"] if p["kind"] == "heat"]
        return all(self.doc.port_connected(c, p["symbol"]) for p in hp) if hp else True

    def wall_links(self, c):
        """Conductances (heat FLOW components with a W/K parameter) on c's heat NODE port."""
        out = []
        for p in self.doc.desc(c)["ports"]:
            if p["kind"] == "heat" and p["role"] == "node":
                i = self.doc.node_of(f"{c}.{p['symbol']}")
                if i < 0:
                    continue
                for r in self.doc.connections[i]:
                    k = r.split(".")[0]
                    if k == c:
                        continue
                    for q in self.doc.desc(k)["parameters"]:
                        if q["type"] == "real" and q["unit"] == "W/K":
                            out.append((k, q["symbol"]))
        return out

    def heat_owner(self, c):
        """For a conductance: the component whose heat node it touches that has a J/K parameter."""
        for p in self.doc.desc(c)["ports"]:
            if p["kind"] != "heat":
                continue
            i = self.doc.node_of(f"{c}.{p['symbol']}")
            if i < 0:
                continue
            for r in self.doc.connections[i]:
                k, s = r.split(".", 1)
                pd = self.doc.port_desc(k, s)
                if k != c and pd and pd["role"] == "node" and any(
                        q["type"] == "real" and q["unit"] == "J/K" for q in self.doc.desc(k)["parameters"]):
                    return k
        return None

    def ambient(self):
        """(p, T, {param: input names feeding it}) of the model's first gas ambient."""
        for c in self.doc.components:
            d = self.doc.desc(c)
            if any(p["kind"] == "gas" and p["role"] == "node" for p in d["ports"]) and not self.is_volume(c):
                pn = {q["symbol"] for q in d["parameters"]}
                if {"p", "T"} <= pn:
                    feeds = {}
                    for n in self.doc.inputs:
                        for t in self.doc.input_targets(n):
                            if t.split(".")[0] == c:
                                feeds.setdefault(t.split(".", 1)[1], []).append(n)
                    return c, self.doc.get(c, "p"), self.doc.get(c, "T"), feeds
        return None, 101325.0, 298.15, {}

    def input_target_unit(self, name):
        units = []
        for t in self.doc.input_targets(name):
            c, s = t.split(".", 1)
            for q in self.doc.desc(c)["inputs"]:
                if q["symbol"] == s:
                    units.append(q["unit"])
        return units

    def is_fuel_input(self, name):
        return any("mg" in u for u in self.input_target_unit(name))

    def is_actuator_input(self, name):
        return name.startswith("u_") and not self.is_fuel_input(name)

    def output_source(self, name):
        """(component, output symbol) when the output is a component output (connectable)."""
        t = self.out_targets.get(name)
        if not t or "." not in t:
            return None
        c, s = t.split(".", 1)
        if c not in self.doc.components:
            return None
        if any(o["symbol"] == s for o in self.doc.desc(c)["outputs"]):
            return c, s
        return None

    def speed_input(self):
        for n in self.doc.inputs:
            if "rpm" in self.input_target_unit(n):
                return n
        return None


# ---- candidates -----------------------------------------------------------------------------------
class Param:
    """One parameter of a candidate: name as written in the new model, bounds, scaling."""

    def __init__(self, name, lo, hi, start, log=False, none=None, pert=None, short=None):
        self.name, self.lo, self.hi, self.start, self.log = name, float(lo), float(hi), float(start), log
        self.none = none          # value meaning "no effect" (None: the start is the model's own)
        self.pert = pert          # screening value
        self.short = short or name.split(".")[-1]

    def z(self, v):
        v = min(max(v, self.lo), self.hi)
        if self.log:
            return (math.log(v) - math.log(self.lo)) / (math.log(self.hi) - math.log(self.lo))
        return (v - self.lo) / (self.hi - self.lo)

    def v(self, z):
        z = min(max(z, 0.0), 1.0)
        if self.log:
            return math.exp(math.log(self.lo) + z * (math.log(self.hi) - math.log(self.lo)))
        return self.lo + z * (self.hi - self.lo)


class Candidate:
    side = "model"   # "model": changes the simulation; "output": acts on simulated outputs

    def __init__(self, category, location, detail, params, signal=None):
        self.category, self.location, self.detail, self.params = category, location, detail, params
        self.signal = signal          # the output a measurement-side candidate acts on
        self.near = [location]        # components it sits at (for the signal-local pruning)

    @property
    def key(self):
        return f"{self.category}@{self.location}" + (f"[{self.detail}]" if self.detail else "")

    def apply(self, doc, values):
        raise NotImplementedError

    def describe_values(self, values):
        return {p.name: float(v) for p, v in zip(self.params, values)}


class ParamCandidate(Candidate):
    """Changes existing REAL parameters of components."""

    def __init__(self, category, location, detail, params, refs):
        super().__init__(category, location, detail, params)
        self.refs = refs   # [(comp, sym)] per param
        self.near = sorted({c for c, _ in refs} | {location})

    def apply(self, doc, values):
        d = doc.copy()
        for (c, s), v in zip(self.refs, values):
            d.set(c, s, v)
        return d


class LeakCandidate(Candidate):
    def __init__(self, st, vol, names):
        self.vol, self.port = vol, st.gas_node_port(vol)
        self.orifice, self.amb_name = names
        self.amb = st.ambient()
        super().__init__("leak", vol, None,
                         [Param(f"{self.orifice}.A", 1e-7, 1e-3, 1e-5, log=True, none=0.0, pert=1e-5)])

    def apply(self, doc, values):
        d = doc.copy()
        comp, p, T, feeds = self.amb
        d.add_component(self.orifice, "edl.orifice", A=values[0])
        d.add_component(self.amb_name, "edl.ambient", p=p, T=T)
        i = d.node_of(f"{self.vol}.{self.port}")
        if i < 0:
            d.connections.append([f"{self.vol}.{self.port}", f"{self.orifice}.a"])
        else:
            d.connections[i].append(f"{self.orifice}.a")
        d.connections.append([f"{self.amb_name}.port", f"{self.orifice}.b"])
        for sym, ins in feeds.items():
            for n in ins:
                d.set_input_targets(n, d.input_targets(n) + [f"{self.amb_name}.{sym}"])
        return d


class FuelCandidate(Candidate):
    def __init__(self, name, scale0):
        self.input = name
        super().__init__("fuel", name, None,
                         [Param(f"inputs.{name}.scale", 0.7 * scale0, 1.3 * scale0, scale0, pert=1.05 * scale0)])
        self.scale0 = scale0

    def apply(self, doc, values):
        d = doc.copy()
        s = values[0] / self.scale0
        off = d.input_option(self.input, "offset", 0.0)
        d.set_input_option(self.input, "scale", values[0])
        if off:
            d.set_input_option(self.input, "offset", off * s)
        return d


class ActuatorCandidate(Candidate):
    def __init__(self, name, lagname, dt_min):
        self.input, self.lag = name, lagname
        super().__init__("actuator_dynamics", name, None,
                         [Param(f"{lagname}.tau", dt_min, 30.0, 1.0, log=True, none=0.0, pert=1.0),
                          Param(f"{lagname}.tau_d", 0.0, 5.0, 0.0, none=0.0, pert=None)])
        self.screen_params = [0]   # the dead time is left to the calibration

    def apply(self, doc, values):
        d = doc.copy()
        targets = d.input_targets(self.input)
        d.add_component(self.lag, "edl.effects.lag", tau=max(values[0], 1e-6), tau_d=values[1],
                        dt_hist=0.01)
        d.set_input_targets(self.input, [f"{self.lag}.u"])
        for t in targets:
            d.connect_signal(f"{self.lag}.y", t)
        return d


class OutputCandidate(Candidate):
    side = "output"

    def __init__(self, category, signal, src, comp_name, params):
        super().__init__(category, signal, None, params, signal=signal)
        self.src, self.comp = src, comp_name
        self.near = [src[0]]

    def _insert(self, doc, plugin, inp, out, **params):
        d = doc.copy()
        d.add_component(self.comp, plugin, **params)
        c, s = self.src
        d.connect_signal(f"{c}.{s}", f"{self.comp}.{inp}")
        d.outputs[self.signal] = f"{self.comp}.{out}"
        return d


class SensorLagCandidate(OutputCandidate):
    def __init__(self, signal, src, name, dt_min, nominal):
        super().__init__("sensor_dynamics", signal, src, name,
                         [Param(f"{name}.tau", dt_min, 120.0, max(2 * dt_min, 1.0), log=True, none=0.0),
                          Param(f"{name}.tau_d", 0.0, 20.0, 0.0, none=0.0)])
        self.nominal = nominal

    def apply(self, doc, values):
        return self._insert(doc, "edl.effects.lag", "u", "y", tau=max(values[0], 1e-6), tau_d=values[1],
                            dt_hist=0.01, y_nominal=self.nominal)

    @staticmethod
    def predict(t, y, values):
        """First-order lag (exact for a piecewise-linear input) after a dead time."""
        tau, td = max(values[0], 1e-9), values[1]
        u = np.interp(t - td, t, y) if td > 0 else y
        out = np.empty_like(u)
        out[0] = u[0]
        dt = np.diff(t)
        a = np.exp(-dt / tau)
        b = 1 - (tau / dt) * (1 - a)      # weight of the ramp's end point
        for k in range(1, len(u)):
            out[k] = a[k - 1] * out[k - 1] + (1 - a[k - 1] - b[k - 1]) * u[k - 1] + b[k - 1] * u[k]
        return out


class SensorGainCandidate(OutputCandidate):
    def __init__(self, signal, src, name, scale):
        super().__init__("sensor_offset", signal, src, name,
                         [Param(f"{name}.gain", 0.5, 1.5, 1.0, none=1.0),
                          Param(f"{name}.offset", -scale, scale, 0.0, none=0.0)])

    def apply(self, doc, values):
        return self._insert(doc, "edl.effects.gain", "u", "y", gain=values[0], offset=values[1])

    @staticmethod
    def predict(t, y, values):
        return values[0] * y + values[1]


class FrictionCandidate(OutputCandidate):
    def __init__(self, signal, src, name, speed_input, scale):
        super().__init__("friction", signal, src, name,
                         [Param(f"{name}.c_0", -scale, scale, 0.0, none=0.0),
                          Param(f"{name}.c_1", -scale, scale, 0.0, none=0.0),
                          Param(f"{name}.c_2", -scale, scale, 0.0, none=0.0)])
        self.speed = speed_input

    def apply(self, doc, values):
        d = self._insert(doc, "edl.effects.friction", "M_in", "M_out",
                         c_0=values[0], c_1=values[1], c_2=values[2])
        d.set_input_targets(self.speed, d.input_targets(self.speed) + [f"{self.comp}.n"])
        # what read the torque reads it after the loss
        c, s = self.src
        d.reroute_signal(f"{c}.{s}", f"{self.comp}.M_out", keep=(f"{self.comp}.M_in",))
        return d

    @staticmethod
    def predict_with_speed(y, n, values):
        N = n / 1000.0
        return y - (values[0] + values[1] * N + values[2] * N * N)


_EFF_EXCLUDE = re.compile(r"floor|minimum|estimate|compensation", re.I)


def generate(doc, model, measured, dt_sample, scales):
    """Every candidate the model's structure offers.  measured: the signals in the data;
    dt_sample: their sample interval [s] (the shortest time constant that can be told
    apart); scales: {signal: typical magnitude} for offsets and nominals."""
    st = Structure(doc, model)
    cands = []
    ht_done = set()
    for c in doc.components:
        d = doc.desc(c)
        for q in d["parameters"]:
            if q["type"] != "real":
                continue
            sym, unit = q["symbol"], q["unit"]
            v0 = doc.get(c, sym)
            ref = f"{c}.{sym}"
            if unit in ("W/K", "W/(m2 K)") and v0 > 0 and st.heat_ports_ok(c):
                owner = st.heat_owner(c) if not st.is_volume(c) else c
                loc = owner or c
                detail = "wall_ambient" if owner and owner != c else ("gas_wall" if sym.startswith("hA") else sym)
                lo, hi = max(v0 / 30, q["min"] if q["min"] and q["min"] > 0 else 1e-12), min(v0 * 30, q["max"])
                cands.append(ParamCandidate("heat_transfer", loc, detail,
                                            [Param(ref, lo, hi, v0, log=True, pert=2 * v0)], [(c, sym)]))
                ht_done.add(ref)
            if unit == "J/K" and v0 > 0:
                lo, hi = max(v0 / 30, q["min"] if q["min"] and q["min"] > 0 else 1e-12), min(v0 * 30, q["max"])
                ps, refs = [Param(ref, lo, hi, v0, log=True, pert=2 * v0)], [(c, sym)]
                for k, s in st.wall_links(c):
                    g0 = doc.get(k, s)
                    if g0 > 0:
                        gq = doc.param_desc(k, s)
                        ps.append(Param(f"{k}.{s}", max(g0 / 30, 1e-12), min(g0 * 30, gq["max"]), g0, log=True,
                                        pert=2 * g0))
                        refs.append((k, s))
                        break
                cands.append(ParamCandidate("thermal_mass", c, None, ps, refs))
            if re.match(r"^(eta|eps)(_|$)", sym) and unit == "-" and v0 > 0 and not _EFF_EXCLUDE.search(
                    q["description"] or ""):
                hi = min(1.4 * v0, q["max"], 1.0 if v0 <= 1.0 else q["max"])
                cands.append(ParamCandidate("efficiency", c, sym,
                                            [Param(ref, max(0.6 * v0, q["min"]), hi, v0, pert=0.95 * v0)],
                                            [(c, sym)]))
        if st.is_volume(c):
            cands.append(LeakCandidate(st, c, (doc.unique(f"leak_{c}"), doc.unique(f"leak_{c}_amb"))))
        if st.is_flow_component(c):
            r = _restriction_param(doc, c)
            if r:
                sym, kind = r
                v0 = doc.get(c, sym)
                q = doc.param_desc(c, sym)
                lo, hi = max(v0 / 5, q["min"] if q["min"] and q["min"] > 0 else 1e-15), min(5 * v0, q["max"])
                pert = 0.8 * v0 if kind == "area" else 1.25 * v0
                cands.append(ParamCandidate("restriction", c, sym, [Param(f"{c}.{sym}", lo, hi, v0, log=True,
                                                                          pert=pert)], [(c, sym)]))
    for n in doc.inputs:
        if st.is_fuel_input(n):
            cands.append(FuelCandidate(n, doc.input_option(n, "scale", 1.0)))
        elif st.is_actuator_input(n):
            cands.append(ActuatorCandidate(n, doc.unique(f"act_{n}"), dt_sample))
    speed = st.speed_input()
    for s in measured:
        src = st.output_source(s)
        if not src:
            continue
        sc = scales.get(s, 1.0)
        cands.append(SensorLagCandidate(s, src, doc.unique(f"sensor_lag_{s}"), dt_sample, sc))
        cands.append(SensorGainCandidate(s, src, doc.unique(f"sensor_cal_{s}"), sc))
        if st.units.get(s) == "N m" and speed:
            cands.append(FrictionCandidate(s, src, doc.unique(f"friction_{s}"), speed, sc))
    return st, cands


def _restriction_param(doc, c):
    """The parameter that sets a flow component's restriction: (symbol, 'area' | 'loss')."""
    ps = [q for q in doc.desc(c)["parameters"] if q["type"] == "real"]
    for q in ps:
        if q["unit"] == "m2" and doc.get(c, q["symbol"]) > 0:
            return q["symbol"], "area"
    for q in ps:
        if q["symbol"] in ("Cd", "Kv") or "discharge coefficient" in (q["description"] or ""):
            if doc.get(c, q["symbol"]) > 0:
                return q["symbol"], "area"
    for q in ps:
        txt = (q["description"] or "").lower()
        if (q["unit"] == "-" and _LOSS.search(txt) and not re.match(r"^(eta|eps)", q["symbol"])
                and doc.get(c, q["symbol"]) > 0):
            return q["symbol"], "loss"
    return None


_LOSS = re.compile(r"friction (factor|coefficient)|loss coefficient|pressure[- ]loss|darcy")


def find(cands, category, location, detail=None):
    hits = [c for c in cands if c.category == category and c.location == location
            and (detail is None or c.detail == detail)]
    return hits


def values_from_spec(cand, given):
    """Parameter values of a candidate from {name or short name: value}; others at start."""
    vals = []
    used = set()
    for p in cand.params:
        v = None
        for k in (p.name, p.short):
            if k in given:
                v = float(given[k])
                used.add(k)
                break
        vals.append(p.start if v is None and p.none is None else (p.none if v is None else v))
    unknown = set(given) - used
    if unknown:
        raise EffectError(f"effect {cand.key}: unknown parameter(s) {sorted(unknown)} "
                          f"(expected {[p.name for p in cand.params]})")
    return vals
