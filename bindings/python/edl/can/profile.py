"""Signal mapping of the CAN bridge: which model quantity feeds which DBC signal (SPN), which
received command feeds which model input, and the unit conversions — as data, one table
per engine model (docs/can-bridge.md, "Profiles").

A profile is a dict (or a JSON / YAML file holding one):

  name, model            model file (relative to the profile file, or to the repository)
  dbc                    optional; default data/can/edl_engine.dbc
  source_address         the engine's J1939 address (default 0x00)
  tick_s                 bridge tick = simulation step between transmissions (default 0.01)
  command_timeout_s      commands older than this are stale: safe defaults (default 0.5)
  init                   "steady" (default) or "given"
  constants              {name: number, or "component.parameter" of the model}
  curves                 {name: {"x": [...], "y": [...]}}: piecewise-linear functions name(x)
  transmit               {"MESSAGE.Signal": expression}: the value of a transmitted signal in the
                         DBC signal's unit.  Expressions are Python arithmetic over the model
                         outputs and inputs, the constants and curves, min/max/abs/sqrt/exp/log,
                         and the bridge's own values (BRIDGE_VALUES).  A signal with no entry,
                         or whose expression names something the model lacks, is sent as
                         J1939 "not available".
  commands               {model input: {"signals": ["MESSAGE.Signal", ...], "value": expression of x
                         (the received physical value), "min", "max", "initial", "safe"}}
  speed                  {"input": model input set by TSC1 speed requests, "min", "max",
                         "initial", "safe", "rate" [unit/s slew limit]}   (optional)
  torque                 {"fuel_input": model input the torque governor moves, "output": torque
                         output [N m], "reference": constant name of the reference torque
                         (TSC1/EEC1 percent base), "gain": [fuel unit per N m per s]}  (optional)
"""
import json
import math
import os
from pathlib import Path

import numpy as np

__all__ = ["Profile", "PROFILES", "BASE_TRANSMIT", "BRIDGE_VALUES", "load_profile", "ROOT",
           "DEFAULT_DBC"]

ROOT = Path(__file__).resolve().parents[4]
DEFAULT_DBC = ROOT / "data" / "can" / "edl_engine.dbc"

# Values the bridge itself provides to transmit expressions.
BRIDGE_VALUES = ("torque_mode", "controlling_sa", "demand_torque_pct", "cmd_timeout",
                 "speed_req_active", "torque_req_active", "actuator_cmd_active", "bad_frames",
                 "clamped_cmds", "overruns", "own_sa")

# Signals every profile transmits (a profile's own table overrides entries).
BASE_TRANSMIT = {
    "EEC1.EngTorqueMode": "torque_mode",
    "EEC1.SrcAddrssOfCtrllngDvcForEngCtrl": "controlling_sa",
    "EEC1.EngStarterMode": "0",            # start not requested
    "EDL_BridgeStatus.CmdTimeout": "cmd_timeout",
    "EDL_BridgeStatus.SpeedReqActive": "speed_req_active",
    "EDL_BridgeStatus.TorqueReqActive": "torque_req_active",
    "EDL_BridgeStatus.ActuatorCmdActive": "actuator_cmd_active",
    "EDL_BridgeStatus.BadFrames": "bad_frames",
    "EDL_BridgeStatus.ClampedCmds": "clamped_cmds",
    "EDL_BridgeStatus.TickOverruns": "overruns",
}

# The Wahlstrom-Eriksson 13 l VGT/EGR truck diesel (data/engines/we2011).  Its speed n_e is an
# input (the engine on a dynamometer): TSC1 speed requests set it; TSC1 torque requests move
# the fuel u_delta through the bridge's torque governor.  It has no coolant, NOx or oil
# signals: ET1 and the NOx of AT1IG1 go out as "not available".
WE2011 = {
    "name": "we2011",
    "model": "data/engines/we2011/we2011.yaml",
    "source_address": 0x00,
    "tick_s": 0.01,
    "command_timeout_s": 0.5,
    "init": "steady",
    "constants": {
        "p_amb": "amb.p",          # Pa, ambient pressure of the model
        "T_amb": "amb.T",          # K
        "T_im": "im.T",            # K, intake manifold temperature (a parameter in this model)
        "M_ref": 2200.0,           # N m, engine reference torque (SPN 544): >= peak torque below
        "rho_fuel": 0.835,         # kg/l, diesel (EN 590: 0.820-0.845)
        "M_exh": 28.9,             # g/mol, exhaust gas (lean diesel, wet)
        "M_O2": 31.9988,           # g/mol
    },
    "curves": {
        # full-load torque of the model at u_delta = 250 mg/cycle, u_vgt 50 %, no EGR (steady state)
        "M_max": {"x": [600, 800, 1000, 1200, 1400, 1600, 1800, 2000],
                  "y": [1849, 2167, 2143, 2105, 2045, 1950, 1835, 1714]},
    },
    "transmit": {
        "EEC1.EngSpeed": "n_e",
        "EEC1.ActualEngPercentTorque": "100 * M_e / M_ref",   # brake torque: the model has no friction output
        "EEC1.DriversDemandEngPercentTorque": "demand_torque_pct",
        "EEC2.EngPercentLoadAtCurrentSpeed": "100 * max(M_e, 0) / M_max(n_e)",
        "EEC2.ActlMaxAvlblEngPercentTorque": "100 * M_max(n_e) / M_ref",
        "IC1.EngIntakeManifold1Press": "(p_im - p_amb) / 1e3",  # boost = gauge pressure, kPa
        "IC1.EngIntakeManifold1Temp": "T_im - 273.15",
        "IC1.EngAirInletPress": "p_im / 1e3",                   # absolute, kPa
        "IC1.EngExhaustGasTemp": "T_em - 273.15",
        "EGF1.EngExhstGsRcrcltn1MssFlwRt": "W_egr * 3600",      # kg/s -> kg/h
        "EGF1.EngIntakeAirMassFlowRate": "W_c * 3600",
        "TC1.EngTurbo1Speed": "n_t",
        "EEC6.EngVarGeometryTurboActuator1": "100 - u_vgt",     # J1939: 0 % open .. 100 % closed
        "EEC7.EngExhstGsRcrcltn1VlvPstn": "u_egr",
        "LFE1.EngFuelRate": "W_f * 3600 / rho_fuel",             # kg/s -> l/h
        "AMB.BarometricPress": "p_amb / 1e3",
        "AMB.AmbientAirTemp": "T_amb - 273.15",
        "AMB.EngAirIntakeTemp": "T_amb - 273.15",
        "AT1IG1.Aftrtrtmnt1IntakePercentO2": "100 * X_Oem * M_exh / M_O2",  # mass -> mole fraction
        "AT1IG1.Aftertreatment1IntakeNOx": "NOx_ppm",            # not in we2011: not available
        "ET1.EngCoolantTemp": "T_coolant - 273.15",              # not in we2011: not available
    },
    "commands": {
        "u_vgt": {"signals": ["EDL_ActuatorCmd.VGTPositionCmd", "EEC5.EngVrblGmtryTrbchrgr1ActtrPstn"],
                  "value": "100 - x", "min": 20.0, "max": 100.0, "initial": 100.0, "safe": 100.0},
        "u_egr": {"signals": ["EDL_ActuatorCmd.EGRValvePositionCmd", "EEC5.EngExhstGsRcrcltn1VlvCntrl"],
                  "value": "x", "min": 0.0, "max": 100.0, "initial": 0.0, "safe": 0.0},
        "u_delta": {"signals": ["EDL_ActuatorCmd.FuelQuantityCmd"],
                    "value": "x", "min": 0.0, "max": 250.0, "initial": 20.0, "safe": 20.0},
    },
    "speed": {"input": "n_e", "min": 500.0, "max": 2200.0, "initial": 600.0, "safe": 600.0, "rate": 2000.0},
    "torque": {"fuel_input": "u_delta", "output": "M_e", "reference": "M_ref", "gain": 0.5},
}

PROFILES = {"we2011": WE2011}

_MATH = {"min": min, "max": max, "abs": abs, "sqrt": math.sqrt, "exp": math.exp, "log": math.log,
         "pow": pow}


class Curve:
    """Piecewise-linear function of one variable, held constant outside its table."""

    def __init__(self, x, y):
        self.x = np.asarray(x, dtype=float)
        self.y = np.asarray(y, dtype=float)
        if self.x.ndim != 1 or self.x.shape != self.y.shape or len(self.x) < 1 or np.any(np.diff(self.x) <= 0):
            raise ValueError("curve: x must increase strictly and match y")

    def __call__(self, v):
        return float(np.interp(v, self.x, self.y))


class Expr:
    """A compiled transmit/command expression."""

    def __init__(self, text, where):
        self.text = str(text)
        self.where = where
        try:
            self.code = compile(self.text, where, "eval")
        except SyntaxError as e:
            raise ValueError(f"{where}: bad expression {self.text!r}: {e.msg}") from None
        self.names = set(self.code.co_names)

    def __call__(self, ns):
        return eval(self.code, {"__builtins__": {}}, ns)


class Profile:
    """A checked mapping table (see the module doc)."""

    def __init__(self, data, base_dir=None):
        self.data = dict(data)
        self.base_dir = Path(base_dir) if base_dir else ROOT
        d = self.data
        self.name = d.get("name", "profile")
        self.source_address = int(d.get("source_address", 0))
        self.tick_s = float(d.get("tick_s", 0.01))
        self.command_timeout_s = float(d.get("command_timeout_s", 0.5))
        self.init = d.get("init", "steady")
        if not (0 <= self.source_address <= 253):
            raise ValueError(f"profile {self.name}: source_address {self.source_address} outside 0..253")
        if not self.tick_s > 0:
            raise ValueError(f"profile {self.name}: tick_s must be > 0")
        self.constants_spec = dict(d.get("constants", {}))
        self.curves = {k: Curve(v["x"], v["y"]) for k, v in d.get("curves", {}).items()}
        tx = dict(BASE_TRANSMIT)
        tx.update(d.get("transmit", {}))
        self.transmit = {k: Expr(v, f"transmit[{k}]") for k, v in tx.items() if v is not None}
        self.commands = {}
        for inp, c in d.get("commands", {}).items():
            c = dict(c)
            for key in ("signals", "min", "max"):
                if key not in c:
                    raise ValueError(f"profile {self.name}: command '{inp}' needs '{key}'")
            c["value"] = Expr(c.get("value", "x"), f"commands[{inp}].value")
            c["min"], c["max"] = float(c["min"]), float(c["max"])
            c["initial"] = float(c.get("initial", c.get("safe", c["min"])))
            c["safe"] = float(c.get("safe", c["initial"]))
            self.commands[inp] = c
        self.speed = dict(d["speed"]) if d.get("speed") else None
        if self.speed:
            for key in ("input", "min", "max"):
                if key not in self.speed:
                    raise ValueError(f"profile {self.name}: speed needs '{key}'")
            self.speed.setdefault("initial", self.speed["min"])
            self.speed.setdefault("safe", self.speed["initial"])
            self.speed.setdefault("rate", math.inf)
        self.torque = dict(d["torque"]) if d.get("torque") else None
        if self.torque:
            for key in ("fuel_input", "output", "reference", "gain"):
                if key not in self.torque:
                    raise ValueError(f"profile {self.name}: torque needs '{key}'")
            if self.torque["fuel_input"] not in self.commands:
                raise ValueError(f"profile {self.name}: torque.fuel_input must be one of the commands")

    @property
    def model_path(self):
        m = self.data.get("model")
        return self._resolve(m) if m else None

    @property
    def dbc_path(self):
        d = self.data.get("dbc")
        return self._resolve(d) if d else DEFAULT_DBC

    def _resolve(self, p):
        p = Path(os.path.expanduser(str(p)))
        if p.is_absolute():
            return p
        for base in (self.base_dir, ROOT):
            if (base / p).exists():
                return base / p
        return self.base_dir / p

    def constants(self, model):
        """Constants as numbers: literal values, or "component.parameter" read from the model."""
        out = {}
        for k, v in self.constants_spec.items():
            if isinstance(v, str):
                try:
                    out[k] = float(model.get(v))
                except KeyError:
                    raise ValueError(f"profile {self.name}: constant {k} = '{v}': the model has no such parameter") from None
            else:
                out[k] = float(v)
        return out


def load_profile(spec):
    """A Profile from a Profile, a dict, a built-in name ('we2011') or a .json/.yaml file."""
    if isinstance(spec, Profile):
        return spec
    if isinstance(spec, dict):
        return Profile(spec)
    s = str(spec)
    if s in PROFILES:
        return Profile(PROFILES[s])
    p = Path(s)
    if not p.exists():
        raise ValueError(f"unknown profile '{s}' (built-in: {sorted(PROFILES)}, or a .json/.yaml file)")
    text = p.read_text()
    if p.suffix in (".yaml", ".yml"):
        import yaml  # PyYAML, only needed for YAML profiles
        data = yaml.safe_load(text)
    else:
        data = json.loads(text)
    return Profile(data, base_dir=p.resolve().parent)
