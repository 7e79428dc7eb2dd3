"""The CAN bridge: an EDL engine model as a J1939 engine ECU on a python-can bus.

Each tick (profile tick_s, 10 ms by default) the bridge
  1. takes the commands received since the last tick (TSC1 speed/torque requests, actuator
     commands from EEC5 or EDL_ActuatorCmd), drops stale ones (older than the command
     timeout: the input goes to its safe value, logged, status flag set), slews the speed;
  2. advances the simulation by one tick with these inputs held (edl.Simulation.advance);
  3. transmits every parameter group that is due (its DBC GenMsgCycleTime, a multiple of
     the tick), with the values of the new time; signals the model cannot provide are sent
     as J1939 "not available".
Clocks (mode):
  "realtime"  ticks at tick_s / speed of wall time (speed 1.0: real time); frames are
              received in between, until each deadline;
  "lockstep"  one tick per TSC1 received (the controlling device's 10 ms TSC1 is the clock):
              deterministic whatever the machine's speed, for tests;
  "manual"    the caller calls tick() (and poll()) itself.
Command age and the timeout are measured on the bridge's clock: wall time in real time,
simulation time otherwise.
"""
import csv
import logging
from array import array
import math
import statistics
import threading
import time
from collections import deque

import can
import cantools
import pandas as pd

from ..core import Model, Simulation
from . import j1939
from .profile import BRIDGE_VALUES, load_profile

__all__ = ["Bridge", "BridgeError"]

log = logging.getLogger("edl.can")

COUNTERS = ("ticks", "rx_frames", "tx_frames", "tx_errors", "bad_length", "unknown_group",
            "error_frames", "standard_id", "not_for_us", "own_address", "echo", "reserved_values",
            "not_available", "error_values", "clamped", "overruns", "unmapped")


class BridgeError(RuntimeError):
    pass


class _TxGroup:
    def __init__(self, msg, every, sigs):
        self.msg = msg
        self.name = msg.name
        self.every = every          # ticks between transmissions
        self.sigs = sigs            # [(signal, Expr or None)]
        self.sent_wall = deque(maxlen=100000)
        self.sent_sim = deque(maxlen=100000)
        self.count = 0
        self.na = [s.name for s, e in sigs if e is None]


class Bridge:
    """An engine model on a CAN bus as J1939 engine ECU (see the module doc).

    bus         a python-can bus (the bridge does not close it)
    profile     'we2011', a Profile, a dict or a .json/.yaml path (edl.can.profile)
    model       model file or edl.Model overriding the profile's
    mode        'realtime', 'lockstep' or 'manual'
    speed       real-time multiple (realtime mode)
    initial     {input: value} overriding the profile's initial values
    command_timeout  seconds, overriding the profile's
    rates       {group name: period in seconds} overriding the DBC's cycle times (0: not sent)
    log_file    python-can log of all traffic (.asc, .blf, .log = candump, .csv, ...)
    results_file  CSV of time, inputs and outputs at every tick
    record      keep results in memory for results() (the last max_rows ticks; 60000 = 10 min)
    """

    def __init__(self, bus, profile="we2011", *, model=None, dbc=None, mode="realtime", speed=1.0,
                 initial=None, command_timeout=None, rates=None, log_file=None, results_file=None,
                 record=True, max_rows=60000, sim_options=None):
        if mode not in ("realtime", "lockstep", "manual"):
            raise ValueError(f"mode must be realtime, lockstep or manual, not {mode!r}")
        if not speed > 0:
            raise ValueError("speed must be > 0")
        self.bus = bus
        self.profile = p = load_profile(profile)
        self.mode = mode
        self.speed = float(speed)
        self.sa = p.source_address
        self.tick_s = p.tick_s
        self.timeout = float(command_timeout if command_timeout is not None else p.command_timeout_s)
        self.db = cantools.database.load_file(str(dbc or p.dbc_path))
        if isinstance(model, Model):
            self.model = model
        else:
            path = model or p.model_path
            if not path:
                raise BridgeError(f"profile {p.name} names no model; pass model=")
            self.model = Model(path)
        self.consts = p.constants(self.model)
        opts = dict(sim_options or {})
        opts.setdefault("init", p.init)
        self.sim = Simulation(self.model, **opts)
        self._inputs_set = set(self.model.inputs)
        self._outputs = self.model.outputs
        self._names = set(self._outputs) | self._inputs_set | set(self.consts) | set(p.curves) \
            | set(BRIDGE_VALUES) | {"min", "max", "abs", "sqrt", "exp", "log", "pow"}
        self._build_tx(rates or {})
        self._build_rx()
        self._check_commands()
        self.counters = dict.fromkeys(COUNTERS, 0)
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._thread = None
        self._error = None
        # command state
        self._cmd = {k: {"value": None, "time": None, "ever": False, "stale": False}
                     for k in p.commands}
        self._tsc1 = {"time": None, "mode": 0, "speed": None, "torque": None, "sa": None,
                      "ever": False, "stale": False}
        self.inputs = {}
        for k in p.commands:
            self.inputs[k] = p.commands[k]["initial"]
        if p.speed:
            self.inputs[p.speed["input"]] = p.speed["initial"]
        for k, v in (initial or {}).items():
            if k not in self._inputs_set:
                raise BridgeError(f"model has no input '{k}' (inputs: {self.model.inputs})")
            self.inputs[k] = float(v)
        missing = [k for k in self.model.inputs if k not in self.inputs and k not in self.model.input_defaults]
        if missing:
            raise BridgeError(f"no initial value for model input(s) {missing}: give initial= or map them in the profile")
        self._speed_target = self.inputs.get(p.speed["input"]) if p.speed else None
        self._demand_pct = None
        self._gov_fuel = None
        self._speed_active = self._torque_active = self._actuator_active = False
        self.fallback = False
        self.fallback_inputs = []
        # results
        self._record = record
        self._rows = deque(maxlen=max_rows)
        self._cols = ["time"] + self.model.inputs + self._outputs
        self._results_fh = self._results_w = None
        if results_file:
            self._results_fh = open(results_file, "w", newline="")
            self._results_w = csv.writer(self._results_fh)
            self._results_w.writerow(self._cols)
        self._writer = can.Logger(str(log_file)) if log_file else None
        self._k = 0
        self._wall0 = None
        self._echo = deque(maxlen=256)
        self.on_tick = None  # callable(bridge) after each tick of run()
        self._last_out = {}
        self._initialize()

    # ---- set-up -------------------------------------------------------------------------------
    def _find_signal(self, ref):
        try:
            mname, sname = ref.split(".", 1)
            msg = self.db.get_message_by_name(mname)
            return msg, msg.get_signal_by_name(sname)
        except (ValueError, KeyError):
            raise BridgeError(f"profile {self.profile.name}: no signal '{ref}' in the DBC") from None

    def _build_tx(self, rates):
        self.tx = []
        by_msg = {}
        for ref, expr in self.profile.transmit.items():
            msg, sig = self._find_signal(ref)
            by_msg.setdefault(msg.name, {})[sig.name] = expr
        sent = [m.name for m in self.db.messages if not m.senders or "EDL_Engine" in m.senders]
        unknown = set(rates) - set(sent)
        if unknown:
            raise BridgeError(f"rates for group(s) the engine does not send: {sorted(unknown)} (it sends {sent})")
        for msg in self.db.messages:
            if msg.senders and "EDL_Engine" not in msg.senders:
                continue
            period = rates.get(msg.name, (msg.cycle_time or 0) / 1000.0)   # 0: not sent
            if not period or period <= 0:
                continue
            every = period / self.tick_s
            if abs(every - round(every)) > 1e-6 or round(every) < 1:
                raise BridgeError(f"{msg.name}: period {period} s is not a multiple of the tick {self.tick_s} s")
            exprs = by_msg.get(msg.name, {})
            sigs = []
            for sig in msg.signals:
                e = exprs.get(sig.name)
                if e is not None:
                    missing = e.names - self._names
                    if missing:
                        log.info("%s.%s%s: the model provides no %s: sent as not available", msg.name, sig.name,
                                 f" (SPN {sig.spn})" if sig.spn else "", ", ".join(sorted(missing)))
                        e = None
                sigs.append((sig, e))
            self.tx.append(_TxGroup(msg, int(round(every)), sigs))
        self._tx_by_name = {g.name: g for g in self.tx}

    def _build_rx(self):
        self.rx = {}  # pgn -> (message, {signal name: [command inputs]}, kind)
        for msg in self.db.messages:
            if not msg.senders or "EDL_Engine" in msg.senders:
                continue
            pgn = j1939.pgn_of(msg.frame_id)
            kind = "tsc1" if pgn == 0 else "cmd"
            self.rx[pgn] = (msg, {}, kind)
        self._rx_pgns = {m.name: pgn for pgn, (m, _, _) in self.rx.items()}

    def _check_commands(self):
        for inp, c in self.profile.commands.items():
            if inp not in self._inputs_set:
                raise BridgeError(f"profile {self.profile.name}: command for '{inp}', which is not a model input")
            for ref in c["signals"]:
                msg, sig = self._find_signal(ref)
                if msg.name not in self._rx_pgns:
                    raise BridgeError(f"profile {self.profile.name}: {ref} is not a received message")
                self.rx[self._rx_pgns[msg.name]][1].setdefault(sig.name, []).append(inp)
        sp = self.profile.speed
        if sp and sp["input"] not in self._inputs_set:
            raise BridgeError(f"profile {self.profile.name}: speed input '{sp['input']}' is not a model input")
        tq = self.profile.torque
        if tq:
            if tq["output"] not in self._outputs:
                raise BridgeError(f"profile {self.profile.name}: torque output '{tq['output']}' is not a model output")
            if tq["reference"] not in self.consts:
                raise BridgeError(f"profile {self.profile.name}: torque reference '{tq['reference']}' is not a constant")

    def _initialize(self):
        self.sim.initialize(self.inputs, t0=0.0)
        self._last_out = self.sim.output_values()
        self._record_row()
        for g in self.tx:   # warm-up (and an early check of every expression)
            self.encode(g)

    # ---- clocks ----------------------------------------------------------------------------------
    @property
    def time(self):
        """Simulation time [s]."""
        return self._k * self.tick_s

    def _now(self):
        if self.mode == "realtime":
            return time.monotonic()
        return self.time

    # ---- receiving ------------------------------------------------------------------------------
    def poll(self):
        """Handle every frame already waiting on the bus (no blocking); returns the number of
        TSC1 clock frames among them."""
        clocks = 0
        while True:
            msg = self.bus.recv(timeout=0)
            if msg is None:
                return clocks
            clocks += self.handle(msg)

    def handle(self, msg):
        """Handle one received frame; returns 1 if it is a TSC1 addressed to this engine
        (the lock-step clock), else 0.  Never raises for bad frames: they are counted."""
        with self._lock:
            return self._handle(msg)

    def _count(self, key, n=1):
        self.counters[key] += n

    def _handle(self, msg):
        self._count("rx_frames")
        if self._writer:
            self._writer.on_message_received(msg)
        if msg.is_error_frame or msg.is_remote_frame:
            self._count("error_frames")
            return 0
        if not msg.is_extended_id:
            self._count("standard_id")
            return 0
        jid = j1939.unpack_id(msg.arbitration_id)
        if jid.sa == self.sa:
            key = (msg.arbitration_id, bytes(msg.data))
            if key in self._echo:   # our own frame looped back (e.g. udp_multicast)
                self._echo.remove(key)
                self._count("echo")
                return 0
            self._count("own_address")
            if self.counters["own_address"] == 1:
                log.warning("frame from this engine's own source address 0x%02X (address conflict?): ignored", self.sa)
            return 0
        if jid.pdu1 and jid.da not in (self.sa, j1939.GLOBAL):
            self._count("not_for_us")
            return 0
        entry = self.rx.get(jid.pgn)
        if entry is None:
            self._count("unknown_group")
            return 0
        dbmsg, mapping, kind = entry
        if msg.dlc != dbmsg.length or len(msg.data) != dbmsg.length:
            self._count("bad_length")
            log.debug("%s from 0x%02X with %d bytes (expected %d): ignored", dbmsg.name, jid.sa, msg.dlc, dbmsg.length)
            return 0
        raw = dbmsg.decode(bytes(msg.data), decode_choices=False, scaling=False)
        now = self._now()
        if kind == "tsc1":
            self._on_tsc1(dbmsg, raw, jid.sa, now)
            return 1
        self._on_commands(dbmsg, raw, mapping, now)
        return 0

    @staticmethod
    def _classify(sig, raw):
        """J1939 range class of a raw value; an enumerated signal (a DBC value table, e.g.
        TSC1's override control mode, where 0b10 is "torque control") is classed by its table."""
        if sig.choices and raw in sig.choices:
            text = str(sig.choices[raw]).lower()
            if "not available" in text:
                return j1939.NOT_AVAILABLE
            if text.startswith("error"):
                return j1939.ERROR
            return j1939.VALID
        return j1939.classify(raw, sig.length)

    def _physical(self, sig, raw):
        """(state, value): state is a j1939 range class; value the scaled value if valid."""
        st = self._classify(sig, int(raw))
        if st == j1939.VALID:
            return st, raw * sig.scale + sig.offset
        if st == j1939.NOT_AVAILABLE:
            self._count("not_available")
        elif st == j1939.ERROR:
            self._count("error_values")
        else:
            self._count("reserved_values")
        return st, None

    def _clamp(self, v, lo, hi, what):
        if v < lo or v > hi or not math.isfinite(v):
            self._count("clamped")
            log.debug("%s = %g outside [%g, %g]: clamped", what, v, lo, hi)
            return min(max(v, lo), hi) if math.isfinite(v) else lo
        return v

    def _on_commands(self, dbmsg, raw, mapping, now):
        for sname, inputs in mapping.items():
            st, x = self._physical(dbmsg.get_signal_by_name(sname), raw[sname])
            if x is None:
                continue  # error / not available / reserved: no command
            for inp in inputs:
                c = self.profile.commands[inp]
                try:
                    v = float(c["value"]({"x": x, **self.consts}))
                except Exception:
                    self._count("reserved_values")
                    continue
                v = self._clamp(v, c["min"], c["max"], f"{dbmsg.name}.{sname} -> {inp}")
                s = self._cmd[inp]
                s.update(value=v, time=now, ever=True)

    def _on_tsc1(self, dbmsg, raw, sa, now):
        t = self._tsc1
        st, mode = self._physical(dbmsg.get_signal_by_name("EngOverrideCtrlMode"), raw["EngOverrideCtrlMode"])
        if mode is None:
            return  # no command in this frame (still a clock tick)
        mode = int(mode)
        speed = torque = None
        if mode in (1, 3):
            _, speed = self._physical(dbmsg.get_signal_by_name("EngRqedSpeed_SpeedLimit"), raw["EngRqedSpeed_SpeedLimit"])
            if speed is not None and self.profile.speed:
                sp = self.profile.speed
                speed = self._clamp(speed, sp["min"], sp["max"], "TSC1 requested speed")
            elif speed is not None:
                self._count("unmapped")
                speed = None
        if mode in (2, 3):
            _, torque = self._physical(dbmsg.get_signal_by_name("EngRqedTorque_TorqueLimit"), raw["EngRqedTorque_TorqueLimit"])
            if torque is not None and not self.profile.torque:
                self._count("unmapped")
                torque = None
        t.update(time=now, mode=mode, sa=sa, ever=True)
        if mode == 0:
            t.update(torque=None)
        if mode in (1, 3) and speed is not None:
            t["speed"] = speed
        if mode in (2, 3):
            t["torque"] = torque
        if mode == 1:
            t["torque"] = None

    # ---- the tick --------------------------------------------------------------------------------
    def _fresh(self, s, now):
        return s["time"] is not None and now - s["time"] <= self.timeout + 1e-9

    def _update_inputs(self, now):
        p = self.profile
        stale = []
        active_cmd = False
        for inp, c in p.commands.items():
            s = self._cmd[inp]
            if self._fresh(s, now):
                self.inputs[inp] = s["value"]
                active_cmd = True
                s["stale"] = False
            elif s["ever"]:
                self.inputs[inp] = c["safe"]
                s["stale"] = True
                stale.append(inp)
        t = self._tsc1
        tsc1_fresh = self._fresh(t, now)
        if t["ever"] and not tsc1_fresh:
            stale.append("TSC1")
        self._speed_active = bool(tsc1_fresh and t["mode"] in (1, 3) and t["speed"] is not None and p.speed)
        self._torque_active = bool(tsc1_fresh and t["mode"] in (2, 3) and t["torque"] is not None and p.torque)
        self._actuator_active = active_cmd
        if p.speed:
            sp = p.speed
            if tsc1_fresh:
                if t["speed"] is not None:
                    self._speed_target = t["speed"]
            elif t["ever"]:
                self._speed_target = sp["safe"]
            cur = self.inputs[sp["input"]]
            step = sp["rate"] * self.tick_s
            tgt = self._speed_target
            self.inputs[sp["input"]] = tgt if abs(tgt - cur) <= step else cur + math.copysign(step, tgt - cur)
        if p.torque:
            tq = p.torque
            ref = self.consts[tq["reference"]]
            fi = tq["fuel_input"]
            c = p.commands[fi]
            if self._torque_active:
                target = t["torque"] / 100.0 * ref
                m = self._last_out.get(tq["output"], 0.0)
                base = self._gov_fuel if self._gov_fuel is not None else self.inputs[fi]
                g = min(max(base + tq["gain"] * (target - m) * self.tick_s, c["min"]), c["max"])
                if t["mode"] == 3:   # torque limit: never more fuel than commanded otherwise
                    g = min(g, self.inputs[fi])
                self._gov_fuel = g
                self.inputs[fi] = g
                self._demand_pct = t["torque"]
            else:
                self._gov_fuel = None
                self._demand_pct = None
        self._set_fallback(stale)

    def _set_fallback(self, stale):
        fb = bool(stale)
        if fb and (not self.fallback or stale != self.fallback_inputs):
            safe = {k: self.inputs[k] for k in stale if k in self.inputs}
            if "TSC1" in stale and self.profile.speed:
                safe[self.profile.speed["input"]] = self.profile.speed["safe"]
            log.warning("command timeout at t = %.3f s: no valid command for %s for more than %.3g s; "
                        "safe defaults: %s", self.time, ", ".join(stale), self.timeout,
                        ", ".join(f"{k} = {v:g}" for k, v in safe.items()))
        elif not fb and self.fallback:
            log.warning("commands resumed at t = %.3f s: fallback ended", self.time)
        self.fallback = fb
        self.fallback_inputs = stale

    def _bridge_values(self):
        t = self._tsc1
        external = self._speed_active or self._torque_active or self._actuator_active
        m = self._last_out.get(self.profile.torque["output"]) if self.profile.torque else None
        ref = self.consts.get(self.profile.torque["reference"]) if self.profile.torque else None
        demand = self._demand_pct
        if demand is None and m is not None and ref:
            demand = 100.0 * m / ref
        c = self.counters
        return {
            "torque_mode": 14 if external else 0,
            "controlling_sa": t["sa"] if (self._speed_active or self._torque_active) else self.sa,
            "demand_torque_pct": demand if demand is not None else math.nan,
            "cmd_timeout": 1 if self.fallback else 0,
            "speed_req_active": int(self._speed_active),
            "torque_req_active": int(self._torque_active),
            "actuator_cmd_active": int(self._actuator_active),
            "bad_frames": c["bad_length"] + c["unknown_group"] + c["error_frames"] + c["standard_id"] + c["reserved_values"],
            "clamped_cmds": c["clamped"],
            "overruns": c["overruns"],
            "own_sa": self.sa,
        }

    def tick(self):
        """One tick: apply the commands, advance the simulation by tick_s, transmit what is
        due.  Returns the outputs at the new time."""
        with self._lock:
            now = self._now()
            self._update_inputs(now)
            self.sim.set_inputs(self.inputs)
            self.sim.advance((self._k + 1) * self.tick_s)
            self._k += 1
            self._count("ticks")
            self._last_out = self.sim.output_values()
            self._record_row()
            self._transmit()
            return self._last_out

    def _record_row(self):
        row = [self.time] + [self.inputs.get(k, self.model.input_defaults.get(k, math.nan)) for k in self.model.inputs] \
            + [self._last_out[k] for k in self._outputs]
        if self._record:
            self._rows.append(array("d", row))
        if self._results_w:
            self._results_w.writerow([repr(v) for v in row])

    def _namespace(self):
        ns = dict(self._last_out)
        ns.update(self.inputs)
        ns.update(self.consts)
        ns.update(self.profile.curves)
        ns.update(self._bridge_values())
        ns.update({"min": min, "max": max, "abs": abs, "sqrt": math.sqrt, "exp": math.exp, "log": math.log,
                   "pow": pow})
        return ns

    def encode(self, group):
        """Raw signal values and the 8 data bytes of a transmit group at the current state."""
        g = self._tx_by_name[group] if isinstance(group, str) else group
        ns = self._namespace()
        raw = {}
        for sig, e in g.sigs:
            v = math.nan
            if e is not None:
                try:
                    v = float(e(ns))
                except Exception:
                    v = math.nan
            raw[sig.name] = self._raw(sig, v)
        return raw, g.msg.encode(raw, scaling=False, padding=True, strict=False)

    @staticmethod
    def _raw(sig, v):
        if not math.isfinite(v):
            return j1939.not_available(sig.length)
        r = round((v - sig.offset) / sig.scale)
        lo = 0
        hi = j1939.max_valid(sig.length) if not sig.choices else (1 << sig.length) - 1
        if sig.minimum is not None:
            lo = max(lo, math.ceil((sig.minimum - sig.offset) / sig.scale - 1e-9))
        if sig.maximum is not None:
            hi = min(hi, math.floor((sig.maximum - sig.offset) / sig.scale + 1e-9))
        return int(min(max(r, lo), hi))

    def _transmit(self):
        k = self._k
        for g in self.tx:
            if k % g.every:
                continue
            _, data = self.encode(g)
            m = can.Message(arbitration_id=j1939.pack_id(j1939.unpack_id(g.msg.frame_id).priority,
                                                         j1939.pgn_of(g.msg.frame_id), self.sa),
                            data=data, is_extended_id=True, is_rx=False)
            try:
                self.bus.send(m)
            except can.CanError as e:
                self._count("tx_errors")
                if self.counters["tx_errors"] in (1, 10, 100, 1000):
                    log.warning("transmit of %s failed (%s); %d so far", g.name, e, self.counters["tx_errors"])
                continue
            wall = time.perf_counter()
            self._echo.append((m.arbitration_id, bytes(data)))
            g.sent_wall.append(wall)
            g.sent_sim.append(self.time)
            g.count += 1
            self._count("tx_frames")
            if self._writer:
                m.timestamp = time.time()
                self._writer.on_message_received(m)

    # ---- loops ----------------------------------------------------------------------------------
    def run(self, duration=None, idle_timeout=None):
        """Run in the configured mode until stop(), or `duration` seconds of simulation time,
        or (lockstep) no clock frame for `idle_timeout` wall seconds."""
        if self.mode == "manual":
            raise BridgeError("manual mode: call tick() yourself")
        self._stop.clear()
        end_k = None if duration is None else int(round(duration / self.tick_s))
        try:
            if self.mode == "realtime":
                self._run_realtime(end_k)
            else:
                self._run_lockstep(end_k, idle_timeout)
        except Exception as e:
            self._error = e
            log.error("bridge stopped at t = %.3f s: %s", self.time, e)
            raise
        finally:
            self._flush()

    def _run_realtime(self, end_k):
        wall_tick = self.tick_s / self.speed
        late_limit = max(3 * wall_tick, 0.05)
        self._wall0 = time.perf_counter() - self._k * wall_tick
        while not self._stop.is_set() and (end_k is None or self._k < end_k):
            deadline = self._wall0 + (self._k + 1) * wall_tick
            while True:
                rem = deadline - time.perf_counter()
                if rem <= 0:
                    break
                msg = self.bus.recv(timeout=rem)
                if msg is not None:
                    self.handle(msg)
            late = time.perf_counter() - deadline
            if late > late_limit:   # descheduled for long: do not burst, re-anchor the clock
                missed = int(late / wall_tick)
                self._count("overruns", missed)
                self._wall0 += missed * wall_tick
            self.tick()
            if self.on_tick:
                self.on_tick(self)

    def _run_lockstep(self, end_k, idle_timeout):
        last = time.monotonic()
        while not self._stop.is_set() and (end_k is None or self._k < end_k):
            msg = self.bus.recv(timeout=0.05)
            if msg is None:
                if idle_timeout is not None and time.monotonic() - last > idle_timeout:
                    log.info("lock-step: no TSC1 for %.3g s: stopping", idle_timeout)
                    return
                continue
            if self.handle(msg):
                last = time.monotonic()
                self.tick()
                if self.on_tick:
                    self.on_tick(self)

    def start(self, duration=None, idle_timeout=None):
        """Run in a background thread (stop() ends it)."""
        if self._thread and self._thread.is_alive():
            raise BridgeError("bridge already running")

        def target():
            try:
                self.run(duration, idle_timeout)
            except Exception:
                pass  # kept in self._error, logged

        self._thread = threading.Thread(target=target, name="edl-can-bridge", daemon=True)
        self._thread.start()
        return self

    @property
    def running(self):
        """True while the background thread of start() runs."""
        return self._thread is not None and self._thread.is_alive()

    def join(self, timeout=None):
        """Wait for the background thread (e.g. after start(duration=...))."""
        if self._thread:
            self._thread.join(timeout)

    def stop(self, timeout=5.0):
        self._stop.set()
        if self._thread:
            self._thread.join(timeout)
            self._thread = None
        if self._error:
            raise BridgeError(f"bridge failed: {self._error}") from self._error

    def close(self):
        try:
            self.stop()
        finally:
            self._flush(close=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _flush(self, close=False):
        if self._results_fh:
            self._results_fh.flush()
            if close:
                self._results_fh.close()
                self._results_fh = self._results_w = None
        if self._writer and close:
            self._writer.stop()
            self._writer = None

    # ---- reports ----------------------------------------------------------------------------------
    def results(self):
        """DataFrame: time, the model inputs as applied and the outputs, at every tick
        (the first row is the initial state at t = 0)."""
        with self._lock:
            return pd.DataFrame(list(self._rows), columns=self._cols)

    def timing(self):
        """Per transmitted group: nominal and achieved wall-clock period and jitter [ms].
        jitter_ms is the standard deviation of the periods; max_dev_ms the largest
        deviation from nominal."""
        rows = {}
        with self._lock:
            for g in self.tx:
                nominal = g.every * self.tick_s / self.speed * 1e3
                w = list(g.sent_wall)
                d = [(b - a) * 1e3 for a, b in zip(w, w[1:])]
                if len(d) >= 1:
                    rows[g.name] = {"nominal_ms": nominal, "count": g.count, "mean_ms": statistics.fmean(d),
                                    "median_ms": statistics.median(d),
                                    "jitter_ms": statistics.pstdev(d) if len(d) > 1 else 0.0,
                                    "min_ms": min(d), "max_ms": max(d),
                                    "max_dev_ms": max(abs(x - nominal) for x in d)}
                else:
                    rows[g.name] = {"nominal_ms": nominal, "count": g.count, "mean_ms": math.nan,
                                    "median_ms": math.nan, "jitter_ms": math.nan, "min_ms": math.nan,
                                    "max_ms": math.nan, "max_dev_ms": math.nan}
        return pd.DataFrame.from_dict(rows, orient="index")

    def status(self):
        """A snapshot: time, mode, fallback flag and stale inputs, active requests, inputs,
        counters, not-available signals per group."""
        with self._lock:
            return {
                "time": self.time, "mode": self.mode, "speed": self.speed, "source_address": self.sa,
                "fallback": self.fallback, "stale": list(self.fallback_inputs),
                "speed_request_active": self._speed_active,
                "torque_request_active": self._torque_active,
                "actuator_commands_active": self._actuator_active,
                "inputs": dict(self.inputs), "counters": dict(self.counters),
                "not_available": {g.name: g.na for g in self.tx if g.na},
                "error": str(self._error) if self._error else None,
                "solver": dict(self.sim.options),
            }
