"""HIL-style bench tests of the CAN bridge (edl.can, edl-can) with the we2011 engine.

A controller that only talks CAN (python-can, cantools and data/can/edl_engine.dbc; it never
imports edl) closes a boost-pressure loop through VGT commands:
  - in one process, bridge and controller on a python-can `virtual` bus;
  - in two processes (build/bin/edl-can and this file run as a script) on `udp_multicast`
    inside a network namespace the test makes (`unshare -n`: only `lo`, multicast routed
    to it), so no packet leaves the machine.
Every frame the controller received is decoded with cantools and compared with the
simulation's own results at the frame's time (within the J1939 resolution).
Also: the EEC1 period in real-time mode (median within 10 % of the nominal 10 ms).

Run as a script (`python test_can_bench.py controller --help`) this file is the controller.
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

import can
import cantools

ROOT = Path(__file__).resolve().parents[2]
DBC = ROOT / "data" / "can" / "edl_engine.dbc"
MODEL = ROOT / "data" / "engines" / "we2011" / "we2011.yaml"
CTL_SA = 0x27
ENGINE_SA = 0x00
TICK = 0.01
SETPOINT = 150.0          # kPa boost (gauge), reached at 1500 rpm / 150 mg with the VGT ~57 % closed
N_TICKS = 1200            # 12 s of simulated time


# ---- the controller: CAN only -------------------------------------------------------------------
class BoostController:
    """Test-cell controller at SA 0x27: TSC1 speed request every 10 ms (the lock-step clock),
    EDL_ActuatorCmd (fuel, VGT, EGR) every 50 ms, and a PI loop on the boost pressure of IC1
    (SPN 102, every 500 ms) acting on the VGT position (0 % open .. 100 % closed)."""

    def __init__(self, bus, setpoint=SETPOINT, speed=1500.0, fuel=150.0, ki=0.5, kp=0.5, pos0=40.0,
                 reply_timeout=5.0):
        self.bus = bus
        self.db = cantools.database.load_file(str(DBC))
        self.tsc1 = self.db.get_message_by_name("TSC1")
        self.act = self.db.get_message_by_name("EDL_ActuatorCmd")
        self.sp, self.speed, self.fuel, self.ki, self.kp = setpoint, speed, fuel, ki, kp
        self.pos = pos0
        self.e_prev = None
        self.k = 0
        self.received = []       # every frame from the engine, in order
        self.boost = []          # (tick, kPa) from IC1
        self.reply_timeout = reply_timeout

    def _send(self, msg, values, da=ENGINE_SA):
        fid = (msg.frame_id & ~0xFFFF) | (da << 8) | CTL_SA  # PDU1: destination, our SA
        self.bus.send(can.Message(arbitration_id=fid, data=msg.encode(values, padding=True), is_extended_id=True))

    def _on_frame(self, m):
        if not m.is_extended_id or (m.arbitration_id & 0xFF) != ENGINE_SA:
            return None   # our own echo (udp_multicast) or another node
        self.received.append(m)
        pgn = (m.arbitration_id >> 8) & 0x3FFFF
        if pgn == 0xFEF6:    # IC1
            boost = self.db.get_message_by_name("IC1").decode(m.data)["EngIntakeManifold1Press"]
            self.boost.append((self.k, boost))
            e = self.sp - boost
            if self.k * TICK > 1.0:   # let the speed ramp up first
                self.pos += self.ki * 0.5 * e + (self.kp * (e - self.e_prev) if self.e_prev is not None else 0.0)
                self.pos = min(max(self.pos, 0.0), 80.0)
            self.e_prev = e
        return pgn

    def step(self):
        """One lock-step tick: commands, TSC1, then every frame until the engine's EEC1."""
        if self.k % 5 == 0:
            self._send(self.act, {"FuelQuantityCmd": self.fuel, "VGTPositionCmd": self.pos,
                                  "EGRValvePositionCmd": 0.0, "ThrottlePositionCmd": 100.0,
                                  "ActuatorCmdCounter": (self.k // 5) % 16})
            self.pos_sent = self.pos
        self._send(self.tsc1, {"EngOverrideCtrlMode": 1, "EngRqedSpeedCtrlConditions": 0,
                               "OverrideCtrlModePriority": 3, "EngRqedSpeed_SpeedLimit": self.speed,
                               "EngRqedTorque_TorqueLimit": 0, "TSC1TransmissionRate": 7,
                               "TSC1ControlPurpose": 31, "TSC1MessageCounter": self.k % 16,
                               "TSC1MessageChecksum": 0})
        self.k += 1
        deadline = time.monotonic() + self.reply_timeout
        while True:
            rem = deadline - time.monotonic()
            if rem <= 0:
                raise TimeoutError(f"no EEC1 from the engine for tick {self.k}")
            m = self.bus.recv(timeout=rem)
            if m is not None and self._on_frame(m) == 0xF004:
                return

    def run(self, n, drain=0.3):
        for _ in range(n):
            self.step()
        end = time.monotonic() + drain   # the groups sent after the last EEC1
        while (rem := end - time.monotonic()) > 0:
            m = self.bus.recv(timeout=rem)
            if m is not None:
                self._on_frame(m)
        return self


def controller_main(argv):
    ap = argparse.ArgumentParser(prog="test_can_bench.py controller")
    ap.add_argument("--interface", default="udp_multicast")
    ap.add_argument("--channel", default="239.74.163.2")
    ap.add_argument("--port", type=int, default=43113)
    ap.add_argument("--ticks", type=int, default=N_TICKS)
    ap.add_argument("--log", required=True, help="received frames, python-can writer by suffix")
    ap.add_argument("--out", required=True, help="JSON summary")
    a = ap.parse_args(argv)
    kw = {"port": a.port} if a.interface == "udp_multicast" else {}
    with can.Bus(interface=a.interface, channel=a.channel, **kw) as bus:
        c = BoostController(bus)
        try:
            c.run(a.ticks)
        finally:
            w = can.Logger(a.log)
            for m in c.received:
                w.on_message_received(m)
            w.stop()
            Path(a.out).write_text(json.dumps({"ticks": c.k, "boost": c.boost, "pos": c.pos}))
    return 0


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "controller":
        sys.exit(controller_main(sys.argv[2:]))
    sys.exit("usage: test_can_bench.py controller [options]")

# ---- the tests (below: pytest only) -----------------------------------------------------------------
import numpy as np    # noqa: E402
import pandas as pd   # noqa: E402
import pytest         # noqa: E402

from conftest import BIN  # noqa: E402


def we2011_runs():
    return MODEL.exists() and (BIN / "edl-run").exists()


pytestmark = pytest.mark.skipif(not we2011_runs(), reason="we2011 model or build missing")


def amb_p():
    import edl
    return edl.Model(MODEL)["amb.p"]


def amb_T():
    import edl
    return edl.Model(MODEL)["amb.T"]


def check_frames_against_results(frames, res):
    """Decode every engine frame with cantools and the DBC and compare it with the results
    row of its simulation time.  A group of period P (DBC cycle time) is sent at t = P, 2P, ...
    so the i-th frame of a group belongs to t = i * P.  Returns the number of checks done."""
    db = cantools.database.load_file(str(DBC))
    res = res.reset_index(drop=True)
    times = np.round(res["time"].to_numpy() / TICK).astype(int)
    assert np.array_equal(times, np.arange(len(res))), "results: one row per 10 ms tick expected"
    pa, Ta = amb_p(), amb_T()
    count = {}
    checks = 0

    def near(got, want, res_, what):
        nonlocal checks
        checks += 1
        assert abs(got - want) <= res_ / 2 + 1e-9 * max(1.0, abs(want)), f"{what}: frame {got}, simulation {want}"

    for m in frames:
        msg = db.get_message_by_frame_id(m.arbitration_id)
        assert len(m.data) == 8 and (m.arbitration_id & 0xFF) == ENGINE_SA
        count[msg.name] = count.get(msg.name, 0) + 1
        every = round(msg.cycle_time / 1000 / TICK)
        k = count[msg.name] * every
        r = res.iloc[k]
        v = db.decode_message(m.arbitration_id, m.data, decode_choices=False)
        raw = db.decode_message(m.arbitration_id, m.data, decode_choices=False, scaling=False)
        if msg.name == "EEC1":
            near(v["EngSpeed"], r["n_e"], 0.125, f"EEC1 speed at t={r.time}")
            near(v["ActualEngPercentTorque"], 100 * r["M_e"] / 2200.0, 1, f"EEC1 torque at t={r.time}")
            assert raw["EngDemandPercentTorque"] == 0xFF       # not available
            assert v["SrcAddrssOfCtrllngDvcForEngCtrl"] == CTL_SA and v["EngTorqueMode"] == 14
        elif msg.name == "IC1":
            near(v["EngIntakeManifold1Press"], max(0.0, (r["p_im"] - pa) / 1e3), 2, f"IC1 boost at t={r.time}")
            near(v["EngAirInletPress"], r["p_im"] / 1e3, 2, "IC1 SPN 106")
            near(v["EngExhaustGasTemp"], r["T_em"] - 273.15, 0.03125, "IC1 SPN 173")
            assert raw["EngCoolantFilterDiffPress"] == 0xFF
        elif msg.name == "EGF1":
            near(v["EngExhstGsRcrcltn1MssFlwRt"], r["W_egr"] * 3600, 0.05, "EGF1 SPN 2659")
            near(v["EngIntakeAirMassFlowRate"], r["W_c"] * 3600, 0.05, "EGF1 SPN 132")
        elif msg.name == "TC1":
            near(v["EngTurbo1Speed"], r["n_t"], 4, "TC1 SPN 103")
        elif msg.name == "EEC6":
            near(v["EngVarGeometryTurboActuator1"], 100 - r["u_vgt"], 0.4, "EEC6 SPN 641")
        elif msg.name == "EEC7":
            near(v["EngExhstGsRcrcltn1VlvPstn"], r["u_egr"], 0.0025, "EEC7 SPN 27")
        elif msg.name == "LFE1":
            near(v["EngFuelRate"], r["W_f"] * 3600 / 0.835, 0.05, "LFE1 SPN 183")
        elif msg.name == "AMB":
            near(v["BarometricPress"], pa / 1e3, 0.5, "AMB SPN 108")
            near(v["AmbientAirTemp"], Ta - 273.15, 0.03125, "AMB SPN 171")
        elif msg.name == "AT1IG1":
            near(v["Aftrtrtmnt1IntakePercentO2"], 100 * r["X_Oem"] * 28.9 / 31.9988, 0.000514, "AT1IG1 SPN 3217")
            assert raw["Aftertreatment1IntakeNOx"] == 0xFFFF  # we2011 has no NOx: not available
        elif msg.name == "ET1":
            assert raw["EngCoolantTemp"] == 0xFF             # not available
        elif msg.name == "EEC2":
            assert 0 <= v["EngPercentLoadAtCurrentSpeed"] <= 125
    assert count.get("EEC1", 0) >= 100 and count.get("IC1", 0) >= 2, count
    return checks


def assert_setpoint_reached(boost):
    """boost: [(tick, kPa)] from IC1.  The last 3 s stay within 2 resolutions (4 kPa) of the
    setpoint, and their mean within 2 kPa."""
    last = [b for k, b in boost if k * TICK >= N_TICKS * TICK - 3.0]
    assert len(last) >= 5, boost
    assert all(abs(b - SETPOINT) <= 4.0 for b in last), f"boost not settled at {SETPOINT}: {boost[-10:]}"
    assert abs(statistics.fmean(last) - SETPOINT) <= 2.0
    assert boost[0][1] < SETPOINT - 50  # it really started far away


def test_boost_loop_closed_over_virtual_bus():
    from edl.can import Bridge
    chan = f"bench-{os.getpid()}"
    with can.Bus(interface="virtual", channel=chan) as ebus, can.Bus(interface="virtual", channel=chan) as cbus:
        br = Bridge(ebus, "we2011", mode="lockstep").start()
        try:
            ctl = BoostController(cbus).run(N_TICKS)
        finally:
            br.stop()
        res = br.results()
        st = br.status()
    assert len(res) == N_TICKS + 1 and st["time"] == pytest.approx(N_TICKS * TICK)
    assert_setpoint_reached(ctl.boost)
    # the engine followed the speed request (2000 rpm/s slew) and the VGT commands
    assert res["n_e"].iloc[-1] == pytest.approx(1500.0)
    assert res["u_vgt"].iloc[-1] == pytest.approx(100 - ctl.pos_sent, abs=0.0025)
    assert res["p_im"].iloc[-1] / 1e3 - amb_p() / 1e3 == pytest.approx(SETPOINT, abs=3.0)
    c = st["counters"]
    assert c["bad_length"] == c["unknown_group"] == c["reserved_values"] == c["clamped"] == 0
    assert not st["fallback"]
    assert check_frames_against_results(ctl.received, res) > 1000


# ---- two processes, udp_multicast, in a network namespace ----------------------------------------------
NETNS_SCRIPT = r"""
set -eu
ip link set lo up
ip link set lo multicast on
ip route add 224.0.0.0/4 dev lo
"$EDLCAN" --interface udp_multicast --channel 239.74.163.2 --bus-option port=43113 --mode lockstep \
    --duration {duration} --idle-exit 20 --results "$WORK/results.csv" --log "$WORK/bridge.asc" \
    --status-json "$WORK/status.json" 2> "$WORK/bridge.err" &
bridge=$!
for i in $(seq 600); do grep -q ': ready:' "$WORK/bridge.err" && break; sleep 0.05; done
grep -q ': ready:' "$WORK/bridge.err" || {{ echo "bridge did not start" >&2; kill $bridge; exit 3; }}
"$PY" "$BENCH" controller --interface udp_multicast --channel 239.74.163.2 --port 43113 \
    --ticks {ticks} --log "$WORK/controller.log" --out "$WORK/controller.json"
wait $bridge
"""


def netns_prefix():
    """A command prefix that runs in a new network namespace, or (None, reason)."""
    if not shutil.which("unshare") or not shutil.which("ip"):
        return None, "unshare or ip (iproute2) not installed"
    reasons = []
    for pre in (["unshare", "-n"], ["unshare", "-rn"]):
        p = subprocess.run(pre + ["sh", "-c", "ip link set lo up && ip link set lo multicast on && "
                                  "ip route add 224.0.0.0/4 dev lo"], capture_output=True, text=True, timeout=30)
        if p.returncode == 0:
            return pre, None
        reasons.append(f"{' '.join(pre)}: {p.stderr.strip() or p.returncode}")
    return None, "network namespaces unavailable here (" + "; ".join(reasons) + ")"


def test_boost_loop_two_processes_udp_multicast_in_netns(tmp_path):
    pytest.importorskip("msgpack", reason="python-can's udp_multicast needs msgpack")
    pre, why = netns_prefix()
    if pre is None:
        pytest.skip(why)
    script = tmp_path / "bench.sh"
    script.write_text(NETNS_SCRIPT.format(duration=N_TICKS * TICK, ticks=N_TICKS))
    env = dict(os.environ, EDLCAN=str(BIN / "edl-can"), PY=sys.executable, BENCH=str(Path(__file__).resolve()),
               WORK=str(tmp_path))
    p = subprocess.run(pre + ["bash", str(script)], capture_output=True, text=True, timeout=240, env=env, cwd=ROOT)
    err = (tmp_path / "bridge.err").read_text() if (tmp_path / "bridge.err").exists() else ""
    assert p.returncode == 0, f"rc {p.returncode}\n{p.stderr}\nbridge:\n{err}"
    ctl = json.loads((tmp_path / "controller.json").read_text())
    assert ctl["ticks"] == N_TICKS
    assert_setpoint_reached([tuple(b) for b in ctl["boost"]])
    res = pd.read_csv(tmp_path / "results.csv")
    assert len(res) == N_TICKS + 1
    frames = list(can.LogReader(str(tmp_path / "controller.log")))   # candump log written by the controller
    assert check_frames_against_results(frames, res) > 1000
    st = json.loads((tmp_path / "status.json").read_text())
    assert st["counters"]["ticks"] == N_TICKS and not st["fallback"]
    assert st["counters"]["echo"] > 0 and st["counters"]["own_address"] == 0  # its own frames came back
    # the bridge's ASC log holds what it sent, frame for frame as the controller received it
    sent = [m for m in can.LogReader(str(tmp_path / "bridge.asc")) if (m.arbitration_id & 0xFF) == ENGINE_SA and not m.is_rx]
    assert [(m.arbitration_id, bytes(m.data)) for m in sent] == [(m.arbitration_id, bytes(m.data)) for m in frames]
    assert "edl-can: achieved period per group" in err


# ---- real time ----------------------------------------------------------------------------------------
def test_realtime_eec1_period_within_10_percent():
    """EEC1 nominal 10 ms: over 3 s of real time, the median period seen on the bus is within
    10 % of it (a robust statistic: one late tick does not fail the test)."""
    from edl.can import Bridge
    chan = f"rt-{os.getpid()}"
    with can.Bus(interface="virtual", channel=chan) as ebus, can.Bus(interface="virtual", channel=chan) as lbus:
        br = Bridge(ebus, "we2011", mode="realtime", record=False)
        br.start(duration=3.0)
        br.join(timeout=15.0)      # the listener reads afterwards: the virtual bus keeps the
        assert not br.running      # frames with their send time, and no second thread competes
        stamps = []                # for the interpreter meanwhile
        while (m := lbus.recv(timeout=0)) is not None:
            if (m.arbitration_id >> 8) & 0x3FFFF == 0xF004:
                stamps.append(m.timestamp)
        br.stop()
        timing = br.timing()
    periods = np.diff(stamps) * 1e3
    assert len(stamps) == 300, len(stamps)
    med = float(np.median(periods))
    assert abs(med - 10.0) <= 1.0, f"median EEC1 period {med:.3f} ms"
    r = timing.loc["EEC1"]
    assert r["nominal_ms"] == pytest.approx(10.0) and abs(r["median_ms"] - 10.0) <= 1.0
    assert abs(timing.loc["IC1", "median_ms"] - 500.0) <= 50.0
    assert 2.7 <= stamps[-1] - stamps[0] <= 5.0   # real time: not faster (slower only if descheduled)
    print(f"\nEEC1 period on the bus: median {med:.3f} ms, mean {periods.mean():.3f} ms, "
          f"std {periods.std():.3f} ms, p99 {np.percentile(periods, 99):.3f} ms, max {periods.max():.3f} ms")
