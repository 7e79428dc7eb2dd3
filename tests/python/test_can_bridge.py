"""The CAN bridge's pieces: the DBC (J1939 identifiers, rates, SPN resolutions), bad frames
and out-of-range commands (counted, ignored or clamped, the bridge keeps running), J1939
error / not-available values both ways, the command timeout (safe defaults, a log line and a
status flag, also on the bus), the torque governor, traffic logs (ASC, BLF, candump) and a
profile for another model given as a JSON file.  The bridge runs in manual mode here: the
test decides when a tick happens, so every check is deterministic."""
import itertools
import json
import logging
import os
import time

import can
import cantools
import pytest

from conftest import ROOT, run_tool

DBC = ROOT / "data" / "can" / "edl_engine.dbc"
MODEL = ROOT / "data" / "engines" / "we2011" / "we2011.yaml"
CTL = 0x27
_chan = itertools.count()

edl_can = pytest.importorskip("edl.can")


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_file(str(DBC))


class Rig:
    """A manual-mode bridge with a controller-side bus on the same virtual channel."""

    def __init__(self, db, profile="we2011", **kw):
        ch = f"rig-{os.getpid()}-{next(_chan)}"
        self.db = db
        self.ebus = can.Bus(interface="virtual", channel=ch)
        self.cbus = can.Bus(interface="virtual", channel=ch)
        self.br = edl_can.Bridge(self.ebus, profile, mode="manual", **kw)
        self.seen = []

    def frame(self, name, values, sa=CTL, da=0x00, raw=False, dlc=None):
        m = self.db.get_message_by_name(name)
        data = m.encode(values, scaling=not raw, padding=True, strict=False)
        if dlc is not None:
            data = data[:dlc]
        fid = (m.frame_id & ~0xFFFF) | (da << 8 if (m.frame_id >> 16) & 0xFF < 240 else m.frame_id & 0xFF00) | sa
        return can.Message(arbitration_id=fid, data=data, is_extended_id=True)

    def send(self, *a, **kw):
        self.cbus.send(self.frame(*a, **kw))

    def tsc1(self, mode=1, speed=1500.0, torque=0.0, **kw):
        self.send("TSC1", {"EngOverrideCtrlMode": mode, "EngRqedSpeedCtrlConditions": 0, "OverrideCtrlModePriority": 3,
                           "EngRqedSpeed_SpeedLimit": speed, "EngRqedTorque_TorqueLimit": torque,
                           "TSC1TransmissionRate": 7, "TSC1ControlPurpose": 31, "TSC1MessageCounter": 0,
                           "TSC1MessageChecksum": 0}, **kw)

    def act(self, fuel=120.0, vgt=40.0, egr=10.0, **kw):
        self.send("EDL_ActuatorCmd", {"FuelQuantityCmd": fuel, "VGTPositionCmd": vgt, "EGRValvePositionCmd": egr,
                                      "ThrottlePositionCmd": 100, "ActuatorCmdCounter": 0}, **kw)

    def ticks(self, n=1):
        for _ in range(n):
            self.br.poll()
            self.br.tick()

    def drive(self, n, speed=1500.0, **act):
        """n ticks of a controller sending TSC1 (speed) every tick and actuator commands."""
        for _ in range(n):
            self.tsc1(speed=speed)
            if act:
                self.act(**act)
            self.ticks(1)

    def frames(self):
        """Frames received since the last call (all of them are kept in self.seen)."""
        out = []
        while (m := self.cbus.recv(timeout=0)) is not None:
            out.append(m)
        self.seen.extend(out)
        return out

    def last(self, name, raw=False):
        """The latest frame of a group seen on the bus, decoded."""
        self.frames()
        msg = self.db.get_message_by_name(name)
        pgn = (msg.frame_id >> 8) & 0x3FFFF
        got = [m for m in self.seen if (m.arbitration_id >> 8) & 0x3FFFF == pgn]
        assert got, f"no {name} on the bus"
        return msg.decode(got[-1].data, decode_choices=False, scaling=not raw)

    def close(self):
        self.br.close()
        self.ebus.shutdown()
        self.cbus.shutdown()


@pytest.fixture
def rig(db):
    r = Rig(db)
    yield r
    r.close()


# ---- the DBC -----------------------------------------------------------------------------------------
# (group, PGN, priority, sender SA, cycle ms) and per SPN: (signal, start bit, length, scale, offset)
GROUPS = {
    "EEC1": (61444, 3, 0x00, 10), "EEC2": (61443, 3, 0x00, 50), "EGF1": (61450, 3, 0x00, 50),
    "AT1IG1": (61454, 6, 0x00, 50), "IC1": (65270, 6, 0x00, 500), "TC1": (65245, 6, 0x00, 500),
    "EEC6": (64966, 6, 0x00, 100), "EEC7": (64916, 6, 0x00, 100), "LFE1": (65266, 6, 0x00, 100),
    "AMB": (65269, 6, 0x00, 1000), "ET1": (65262, 6, 0x00, 1000), "TSC1": (0, 3, CTL, 10),
    "EEC5": (64981, 6, CTL, 50), "EDL_ActuatorCmd": (61184, 6, CTL, 50), "EDL_BridgeStatus": (65296, 6, 0x00, 100),
}
SPNS = {  # SPN: (group, start, length, resolution, offset) per J1939-71
    190: ("EEC1", 24, 16, 0.125, 0), 513: ("EEC1", 16, 8, 1, -125), 512: ("EEC1", 8, 8, 1, -125),
    899: ("EEC1", 0, 4, 1, 0), 1483: ("EEC1", 40, 8, 1, 0), 92: ("EEC2", 16, 8, 1, 0),
    102: ("IC1", 8, 8, 2, 0), 105: ("IC1", 16, 8, 1, -40), 106: ("IC1", 24, 8, 2, 0),
    173: ("IC1", 40, 16, 0.03125, -273), 2659: ("EGF1", 0, 16, 0.05, 0), 132: ("EGF1", 16, 16, 0.05, 0),
    103: ("TC1", 8, 16, 4, 0), 641: ("EEC6", 16, 8, 0.4, 0), 27: ("EEC7", 0, 16, 0.0025, 0),
    183: ("LFE1", 0, 16, 0.05, 0), 108: ("AMB", 0, 8, 0.5, 0), 171: ("AMB", 24, 16, 0.03125, -273),
    110: ("ET1", 0, 8, 1, -40), 3216: ("AT1IG1", 0, 16, 0.05, -200), 3217: ("AT1IG1", 16, 16, 0.000514, -12),
    695: ("TSC1", 0, 2, 1, 0), 898: ("TSC1", 8, 16, 0.125, 0), 518: ("TSC1", 24, 8, 1, -125),
    2791: ("EEC5", 32, 16, 0.0025, 0), 2795: ("EEC5", 56, 8, 0.4, 0),
}


def test_dbc_identifiers_rates_and_spns(db):
    assert db.dbc.attributes["ProtocolType"].value == "J1939"
    for name, (pgn, prio, sa, cyc) in GROUPS.items():
        m = db.get_message_by_name(name)
        assert m.is_extended_frame and m.protocol == "j1939" and m.length == 8, name
        jid = edl_can.j1939.unpack_id(m.frame_id)
        assert (jid.pgn, jid.priority, jid.sa) == (pgn, prio, sa), f"{name}: {jid}"
        if jid.pdu1:
            assert jid.da == 0x00, f"{name} must be addressed to the engine"
        assert m.cycle_time == cyc, name
        assert m.dbc.attributes["VFrameFormat"].value == 3  # J1939PG
    spns = {}
    for m in db.messages:
        for s in m.signals:
            assert s.byte_order == "little_endian" and not s.is_signed, (m.name, s.name)
            if s.spn:
                spns[s.spn] = (m.name, s.start, s.length, s.scale, s.offset)
    for spn, want in SPNS.items():
        assert spns.get(spn) == want, f"SPN {spn}: DBC {spns.get(spn)}, J1939 {want}"


def test_id_helpers_and_ranges():
    j = edl_can.j1939
    assert j.pack_id(3, 61444, 0x00) == 0x0CF00400
    assert j.unpack_id(0x0C000027) == j.Id(3, 0, 0x27, 0x00)          # TSC1 to the engine
    assert j.unpack_id(0x18EF0027).pdu1 and j.unpack_id(0x18FEF600).da == j.GLOBAL
    assert [j.classify(v, 8) for v in (0, 250, 251, 253, 254, 255)] == \
        [j.VALID, j.VALID, j.RESERVED, j.RESERVED, j.ERROR, j.NOT_AVAILABLE]
    assert [j.classify(v, 16) for v in (0xFAFF, 0xFB00, 0xFE12, 0xFFFF)] == [j.VALID, j.RESERVED, j.ERROR, j.NOT_AVAILABLE]
    assert [j.classify(v, 2) for v in (0, 1, 2, 3)] == [j.VALID, j.VALID, j.ERROR, j.NOT_AVAILABLE]
    assert j.classify(14, 4) == j.VALID and j.classify(15, 4) == j.NOT_AVAILABLE   # SPN 899 "other" / n.a.
    assert j.max_valid(8) == 0xFA and j.max_valid(16) == 0xFAFF and j.not_available(16) == 0xFFFF


# ---- transmitting: values, clamping, not available -------------------------------------------------------------
def test_transmitted_values_and_not_available(rig):
    rig.drive(100, speed=1234.5, fuel=100, vgt=30, egr=20)   # 1 s: every group was sent
    out = rig.br.sim.output_values()
    inp = rig.br.inputs
    assert inp["n_e"] == pytest.approx(1234.5) and inp["u_vgt"] == pytest.approx(70) and inp["u_egr"] == pytest.approx(20)
    pa = rig.br.consts["p_amb"]
    frames = rig.frames()

    def last(name, raw=False):
        msg = rig.db.get_message_by_name(name)
        ms = [m for m in frames if (m.arbitration_id >> 8) & 0x3FFFF == (msg.frame_id >> 8) & 0x3FFFF]
        return msg.decode(ms[-1].data, decode_choices=False, scaling=not raw)

    e = last("EEC1")
    assert e["EngSpeed"] == pytest.approx(1234.5, abs=0.0625)
    assert e["ActualEngPercentTorque"] == pytest.approx(100 * out["M_e"] / 2200, abs=0.5)
    ic = last("IC1")
    assert ic["EngIntakeManifold1Press"] == pytest.approx((out["p_im"] - pa) / 1e3, abs=1.0)
    assert last("EEC6")["EngVarGeometryTurboActuator1"] == pytest.approx(30, abs=0.2)
    assert last("EEC7")["EngExhstGsRcrcltn1VlvPstn"] == pytest.approx(20, abs=0.00125)
    assert last("EGF1")["EngExhstGsRcrcltn1MssFlwRt"] == pytest.approx(out["W_egr"] * 3600, abs=0.025)
    assert out["W_egr"] > 0.005  # EGR open: a real flow was checked
    # not available: what we2011 does not model, and the unused signals of a group
    assert last("ET1", raw=True)["EngCoolantTemp"] == 0xFF
    assert last("ET1", raw=True)["EngOilTemp1"] == 0xFFFF
    at = last("AT1IG1", raw=True)
    assert at["Aftertreatment1IntakeNOx"] == 0xFFFF and at["Aftrtrtmnt1IntkGsSnsrPwrSts"] == 3
    assert last("EEC1", raw=True)["EngDemandPercentTorque"] == 0xFF
    assert "EngCoolantTemp" in rig.br.status()["not_available"]["ET1"]


def test_transmit_clamps_to_the_valid_range(db):
    r = Rig(db, profile={**edl_can.PROFILES["we2011"],
                         "transmit": {**edl_can.PROFILES["we2011"]["transmit"],
                                      "IC1.EngIntakeManifold1Press": "(p_im - p_amb) / 1e3 - 1000",  # below 0
                                      "TC1.EngTurbo1Speed": "n_t * 100"}})                            # above max
    try:
        r.ticks(50)
        assert r.last("IC1", raw=True)["EngIntakeManifold1Press"] == 0
        assert r.last("TC1", raw=True)["EngTurbo1Speed"] == 0xFAFF   # the largest valid value, not "n.a."
    finally:
        r.close()


# ---- receiving: bad frames, J1939 special values, clamping ---------------------------------------------------
def test_bad_frames_are_counted_and_ignored(rig, caplog):
    rig.drive(60, speed=1500, fuel=120, vgt=40, egr=10)
    good = dict(rig.br.inputs)
    assert good["n_e"] == 1500
    c0 = dict(rig.br.counters)
    rig.act(fuel=200, vgt=70, egr=50, dlc=5)                          # wrong length
    rig.cbus.send(can.Message(arbitration_id=0x18FEF127, data=bytes(8), is_extended_id=True))  # group not received
    rig.cbus.send(can.Message(arbitration_id=0x123, data=bytes(8), is_extended_id=False))      # 11-bit id
    rig.cbus.send(can.Message(arbitration_id=0, is_error_frame=True))                          # error frame
    rig.act(fuel=200, vgt=70, egr=50, da=0x01)                         # to another ECU: not ours
    rig.tsc1(speed=3000, da=0x01)
    rig.send("EDL_ActuatorCmd", {"FuelQuantityCmd": 0xFFFF, "VGTPositionCmd": 0xFB00, "EGRValvePositionCmd": 0xFE00,
                                 "ThrottlePositionCmd": 0xFF, "ActuatorCmdCounter": 0}, raw=True)  # n.a., reserved, error
    rig.tsc1(speed=900, sa=0x00)                                        # someone using the engine's address
    rig.ticks(3)
    c = rig.br.counters
    d = {k: c[k] - c0[k] for k in c}
    assert d["bad_length"] == 1 and d["unknown_group"] == 1 and d["standard_id"] == 1 and d["error_frames"] == 1
    assert d["not_for_us"] == 2 and d["own_address"] == 1
    assert d["not_available"] >= 1 and d["reserved_values"] == 1 and d["error_values"] == 1
    for k in ("u_delta", "u_vgt", "u_egr", "n_e"):                     # nothing of it got through
        assert rig.br.inputs[k] == good[k], k
    assert "address conflict" in caplog.text
    # and the bridge went on transmitting the right values
    e = rig.last("EEC1")
    assert e["EngSpeed"] == pytest.approx(1500)
    rig.ticks(10)
    bs = rig.last("EDL_BridgeStatus")
    assert bs["BadFrames"] == c["bad_length"] + c["unknown_group"] + c["standard_id"] + c["error_frames"] + c["reserved_values"]


def test_out_of_range_commands_are_clamped(rig):
    for _ in range(100):
        rig.tsc1(speed=5000)                                            # above the profile's 2200 rpm
        rig.send("EEC5", {"EngTrbchrgr1ClcltdTrbnIntkTmp": 500, "EngTrbchrgr1ClcltdTrbnOtltTmp": 400,
                          "EngExhstGsRcrcltn1VlvCntrl": 150.0, "EngVrblGmtryTrbchrgrAirCntrlShtoffVlv": 0,
                          "EngVrblGmtryTrbchrgr1ActtrPstn": 96.0})    # VGT 96 % closed -> u_vgt 4 < 20
        rig.ticks(1)
    i = rig.br.inputs
    assert i["u_vgt"] == 20.0 and i["u_egr"] == 100.0 and i["n_e"] == 2200.0
    assert rig.br.counters["clamped"] == 300 and not rig.br.fallback
    assert rig.last("EEC1")["EngSpeed"] == 2200.0
    assert rig.last("EDL_BridgeStatus")["ClampedCmds"] == 300


def test_not_available_command_keeps_the_last_one(rig):
    rig.act(fuel=100, vgt=50, egr=0)
    rig.ticks(1)
    rig.send("EDL_ActuatorCmd", {"FuelQuantityCmd": 0xFFFF, "VGTPositionCmd": 0.4 * 0 + 24000,
                                 "EGRValvePositionCmd": 0xFFFF, "ThrottlePositionCmd": 0xFF, "ActuatorCmdCounter": 1},
             raw=True)   # only VGT given (raw 24000 = 60 %)
    rig.ticks(1)
    assert rig.br.inputs["u_vgt"] == pytest.approx(40.0) and rig.br.inputs["u_delta"] == pytest.approx(100.0)


# ---- command timeout -----------------------------------------------------------------------------------------
def test_command_timeout_falls_back_and_recovers(rig, caplog):
    caplog.set_level(logging.WARNING, logger="edl.can")
    for _ in range(100):           # 1 s of commands every tick
        rig.tsc1(speed=1500)
        rig.act(fuel=150, vgt=50, egr=20)
        rig.ticks(1)
    assert not rig.br.status()["fallback"] and rig.br.inputs["u_vgt"] == pytest.approx(50)
    for k in range(49):            # actuator commands stop; TSC1 goes on: within the 0.5 s timeout
        rig.tsc1(speed=1500)
        rig.ticks(1)
    assert not rig.br.fallback and rig.br.inputs["u_delta"] == pytest.approx(150)
    for k in range(3):
        rig.tsc1(speed=1500)
        rig.ticks(1)
    st = rig.br.status()
    assert st["fallback"] and sorted(st["stale"]) == ["u_delta", "u_egr", "u_vgt"]
    assert st["inputs"]["u_vgt"] == 100.0 and st["inputs"]["u_egr"] == 0.0 and st["inputs"]["u_delta"] == 20.0
    assert st["inputs"]["n_e"] == pytest.approx(1500)          # speed requests still fresh
    assert "command timeout" in caplog.text and "u_vgt = 100" in caplog.text
    rig.ticks(10)
    bs = rig.last("EDL_BridgeStatus")
    assert bs["CmdTimeout"] == 1 and bs["ActuatorCmdActive"] == 0
    # everything stops: the speed ramps to the safe 600 rpm at 2000 rpm/s
    rig.ticks(60)
    assert rig.br.inputs["n_e"] < 1500 and "TSC1" in rig.br.status()["stale"]
    rig.ticks(50)
    assert rig.br.inputs["n_e"] == 600.0
    assert rig.last("EEC1")["EngTorqueMode"] == 0   # no request
    # commands come back: fallback ends, with a log line
    caplog.clear()
    rig.tsc1(speed=1000)
    rig.act(fuel=80, vgt=30, egr=0)
    rig.ticks(1)
    st = rig.br.status()
    assert not st["fallback"] and st["inputs"]["u_vgt"] == pytest.approx(70) and "commands resumed" in caplog.text


def test_command_timeout_in_real_time_mode(db):
    """The real-time clock is the wall clock: 0.2 s without commands is a timeout."""
    ch = f"rt-to-{os.getpid()}"
    with can.Bus(interface="virtual", channel=ch) as eb, can.Bus(interface="virtual", channel=ch) as cb:
        br = edl_can.Bridge(eb, "we2011", mode="realtime", command_timeout=0.2, record=False)
        rig = Rig.__new__(Rig)
        rig.db, rig.cbus, rig.seen = db, cb, []
        br.start()
        try:
            t_end = time.monotonic() + 0.3
            while time.monotonic() < t_end:
                rig.act(fuel=100, vgt=50, egr=0)
                time.sleep(0.02)
            assert br.status()["actuator_commands_active"] and not br.status()["fallback"]
            time.sleep(0.5)
            st = br.status()
            assert st["fallback"] and st["inputs"]["u_vgt"] == 100.0
        finally:
            br.stop()


# ---- torque requests -------------------------------------------------------------------------------------------
def test_tsc1_torque_request_is_followed(rig):
    for _ in range(300):                                   # 1400 rpm, then 50 % torque (speed held)
        rig.tsc1(mode=1 if rig.br.time < 0.5 else 2, speed=1400, torque=50)
        rig.ticks(1)
    assert rig.br.inputs["n_e"] == 1400
    out = rig.br.sim.output_values()
    assert out["M_e"] == pytest.approx(0.5 * 2200, rel=0.02)
    e = rig.last("EEC1")
    assert e["ActualEngPercentTorque"] == pytest.approx(50, abs=1) and e["DriversDemandEngPercentTorque"] == 50
    assert rig.last("EDL_BridgeStatus")["TorqueReqActive"] == 1


# ---- traffic logs ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("suffix", [".asc", ".blf", ".log"])
def test_traffic_log_formats(db, tmp_path, suffix):
    path = tmp_path / f"traffic{suffix}"
    r = Rig(db, log_file=path)
    try:
        r.tsc1(speed=1500)
        r.act()
        r.ticks(20)
        seen = r.frames()
        c = dict(r.br.counters)
    finally:
        r.close()
    logged = list(can.LogReader(str(path)))
    assert len(logged) == c["rx_frames"] + c["tx_frames"] == 2 + len(seen)
    tx = [m for m in logged if (m.arbitration_id & 0xFF) == 0x00]
    assert [(m.arbitration_id, bytes(m.data)) for m in tx] == [(m.arbitration_id, bytes(m.data)) for m in seen]
    rx = [m for m in logged if (m.arbitration_id & 0xFF) == CTL]
    assert {(m.arbitration_id >> 8) & 0x3FFFF for m in rx} == {0, 0xEF00}
    ts = [m.timestamp for m in logged]
    assert all(b >= a - 1e-3 for a, b in zip(ts, ts[1:])) and ts[-1] > ts[0]


# ---- another model through a profile file --------------------------------------------------------------------
TANK = """
components:
  amb: {plugin: edl.ambient, p: 1.0e5, T: 300}
  tank: {plugin: edl.volume, V: 0.02, p_init: 2.0e5, T_init: 300}
  valve: {plugin: edl.orifice, A: 2.0e-5, Cd: 0.8}
connections:
  - [tank.port, valve.a]
  - [valve.b, amb.port]
inputs:
  u_valve: valve.u
outputs:
  p_tank: tank.p
  T_tank: tank.T
"""


def test_profile_file_maps_another_model(db, tmp_path):
    (tmp_path / "tank.yaml").write_text(TANK)
    prof = {"name": "tank", "model": "tank.yaml", "init": "given", "constants": {"p0": "amb.p"},
            "transmit": {"IC1.EngAirInletPress": "p_tank / 1e3", "IC1.EngIntakeManifold1Press": "(p_tank - p0) / 1e3",
                         "IC1.EngIntakeManifold1Temp": "T_tank - 273.15", "EEC1.EngSpeed": "n_e"},
            "commands": {"u_valve": {"signals": ["EDL_ActuatorCmd.ThrottlePositionCmd"], "value": "x / 100",
                                     "min": 0, "max": 1, "initial": 0, "safe": 0}}}
    pf = tmp_path / "tank.json"
    pf.write_text(json.dumps(prof))
    r = Rig(db, profile=str(pf))
    try:
        r.ticks(50)
        assert r.last("IC1")["EngAirInletPress"] == 200     # valve closed: the tank holds 2 bar
        assert r.last("EEC1", raw=True)["EngSpeed"] == 0xFFFF  # this model has no speed: not available
        for _ in range(300):
            r.send("EDL_ActuatorCmd", {"FuelQuantityCmd": 0, "VGTPositionCmd": 0, "EGRValvePositionCmd": 0,
                                       "ThrottlePositionCmd": 100, "ActuatorCmdCounter": 0})
            r.ticks(1)
        p = r.br.sim.output_values()["p_tank"]
        assert p < 1.9e5 and r.br.inputs["u_valve"] == 1.0
        assert r.last("IC1")["EngAirInletPress"] == pytest.approx(p / 1e3, abs=1.0)
    finally:
        r.close()


def test_bad_profiles_are_refused(db):
    base = edl_can.PROFILES["we2011"]
    with pytest.raises(edl_can.BridgeError, match="no signal 'IC1.NoSuch'"):
        Rig(db, profile={**base, "transmit": {"IC1.NoSuch": "p_im"}})
    with pytest.raises(edl_can.BridgeError, match="not a model input"):
        Rig(db, profile={**base, "commands": {**base["commands"], "u_thr": {"signals": ["EDL_ActuatorCmd.ThrottlePositionCmd"],
                                                                              "min": 0, "max": 100}}})
    with pytest.raises(ValueError, match="bad expression"):
        Rig(db, profile={**base, "transmit": {"IC1.EngAirInletPress": "p_im /"}})


# ---- the command-line tool ----------------------------------------------------------------------------------------
def test_edl_can_cli_runs_and_reports(tmp_path):
    st = tmp_path / "st.json"
    p = run_tool("edl-can", "--interface", "virtual", "--channel", f"cli-{os.getpid()}", "--duration", 1.0,
                 "--speed", 5, "--status-json", st, "--results", tmp_path / "r.csv", "--set", "n_e=1200", timeout=120)
    assert p.returncode == 0, p.stderr
    assert "edl-can: ready: model we2011" in p.stderr and "EEC1" in p.stderr
    s = json.loads(st.read_text())
    assert s["counters"]["ticks"] == 100 and s["timing"]["EEC1"]["nominal_ms"] == pytest.approx(2.0)
    rows = (tmp_path / "r.csv").read_text().splitlines()
    assert rows[0].startswith("time,n_e,") and len(rows) == 102
    # the HIL solver: fixed 1 ms steps, the Jacobian spread over 4 of them
    p = run_tool("edl-can", "--interface", "virtual", "--channel", f"cli2-{os.getpid()}", "--duration", 0.5,
                 "--speed", 5, "--status-json", st, "--fixed-step", 0.001, "--jac-refresh-steps", 4, timeout=120)
    assert p.returncode == 0, p.stderr
    s = json.loads(st.read_text())
    assert s["solver"]["fixed_step"] == 0.001 and s["solver"]["jac_refresh_steps"] == 4
    assert s["counters"]["ticks"] == 50
    # the hard real-time solver: the matrix made on a worker thread every 4 steps
    p = run_tool("edl-can", "--interface", "virtual", "--channel", f"cli3-{os.getpid()}", "--duration", 0.5,
                 "--speed", 5, "--status-json", st, "--fixed-step", 0.001, "--jac-async-steps", 4, timeout=120)
    assert p.returncode == 0, p.stderr
    s = json.loads(st.read_text())
    assert s["solver"]["jac_async_steps"] == 4 and s["counters"]["ticks"] == 50
    bad = run_tool("edl-can", "--interface", "virtual", "--profile", "nonesuch", timeout=120)
    assert bad.returncode == 1 and "unknown profile 'nonesuch'" in bad.stderr
    bad = run_tool("edl-can", "--interface", "no_such_interface", timeout=120)
    assert bad.returncode == 1 and "cannot open" in bad.stderr
