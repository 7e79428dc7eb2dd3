"""edl-can — run an engine model as a J1939 engine ECU (source address 0x00) on a CAN bus.

    edl-can [--profile we2011|FILE] [--model MODEL.yaml] [--dbc FILE]
            [--interface socketcan|virtual|udp_multicast|...] [--channel CH] [--bitrate B]
            [--bus-option KEY=VALUE ...]
            [--mode realtime|lockstep] [--speed X] [--duration S] [--idle-exit S]
            [--timeout S] [--set INPUT=VALUE ...] [--rate GROUP=MS ...]
            [--log FILE.asc|.blf|.log] [--results FILE.csv] [--status-json FILE]
            [--status-interval S] [--rt-priority N] [-v | -q]

Transmits the J1939 groups of data/can/edl_engine.dbc at their rates, takes TSC1 and the
actuator commands (EEC5, EDL_ActuatorCmd) from the bus; docs/can-bridge.md.  Stops on
SIGINT/SIGTERM, after --duration seconds of simulation time, or (lockstep) when no TSC1
came for --idle-exit seconds.  Prints "edl-can: ready ..." on stderr once on the bus, and a
summary (counters, achieved period and jitter per group) at the end.
Exit: 0 ok; 1 bad input (profile, model, DBC, bus); 2 usage; 4 simulation failure.
"""
import argparse
import json
import logging
import math
import os
import signal
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bindings" / "python"))

PROG = "edl-can"


def fail(msg, code=1):
    print(f"{PROG}: {msg}", file=sys.stderr)
    return code


def kv_list(items, what, conv=float):
    out = {}
    for it in items or []:
        if "=" not in it:
            raise ValueError(f"{what}: expected NAME=VALUE, got '{it}'")
        k, v = it.split("=", 1)
        try:
            out[k.strip()] = conv(v)
        except ValueError:
            raise ValueError(f"{what}: '{v}' is not a number") from None
    return out


def bus_value(v):
    for conv in (int, float):
        try:
            return conv(v)
        except ValueError:
            pass
    return {"true": True, "false": False}.get(v.lower(), v)


def main(argv=None):
    ap = argparse.ArgumentParser(prog=PROG, description="EDL engine model as a J1939 engine ECU on a CAN bus")
    ap.add_argument("--profile", default="we2011", help="signal mapping: built-in name or .json/.yaml file")
    ap.add_argument("--model", help="model file (default: the profile's)")
    ap.add_argument("--dbc", help="DBC (default: the profile's, data/can/edl_engine.dbc)")
    ap.add_argument("--interface", default="socketcan", help="python-can interface (default socketcan)")
    ap.add_argument("--channel", default="vcan0", help="python-can channel (default vcan0)")
    ap.add_argument("--bitrate", type=int, help="bit rate for interfaces that set it (J1939: 250000 or 500000)")
    ap.add_argument("--bus-option", action="append", metavar="KEY=VALUE", help="further python-can bus arguments")
    ap.add_argument("--mode", choices=("realtime", "lockstep"), default="realtime")
    ap.add_argument("--speed", type=float, default=1.0, help="real-time multiple (realtime mode)")
    ap.add_argument("--duration", type=float, help="stop after this much simulated time [s]")
    ap.add_argument("--idle-exit", type=float, help="lockstep: stop when no TSC1 came for this long [s]")
    ap.add_argument("--timeout", type=float, help="command timeout [s] (default: the profile's, 0.5)")
    ap.add_argument("--set", action="append", metavar="INPUT=VALUE", help="initial value of a model input")
    ap.add_argument("--rate", action="append", metavar="GROUP=MS", help="transmit period of a group [ms]")
    ap.add_argument("--log", help="log all traffic with python-can's writer for the suffix (.asc .blf .log .csv)")
    ap.add_argument("--results", help="CSV of time, inputs and outputs at every tick")
    ap.add_argument("--status-json", help="write status, counters and timing as JSON at the end")
    ap.add_argument("--status-interval", type=float, default=0, help="print a status line every S wall seconds")
    ap.add_argument("--rt-priority", type=int, default=0,
                    help="run with SCHED_FIFO at this priority (1-99; needs root or CAP_SYS_NICE)")
    sv = ap.add_argument_group("solver (edl.Simulation options; default: CVODE at rtol 1e-6)")
    sv.add_argument("--fixed-step", type=float, metavar="H", help="fixed-step mode with this step [s] (e.g. 0.001)")
    sv.add_argument("--jac-refresh-steps", type=int, metavar="R",
                    help="fixed step: the Jacobian refreshed over R steps (cheaper steps, default 1)")
    sv.add_argument("--jac-async-steps", type=int, metavar="L",
                    help="fixed step: the matrix made on a worker thread every L steps (steps of two RHS "
                         "evaluations and two solves; needs a second core)")
    sv.add_argument("--rtol", type=float, help="CVODE relative tolerance")
    sv.add_argument("--atol", type=float, help="CVODE absolute tolerance, a fraction of each state's nominal")
    sv.add_argument("--error-norm", choices=("rms", "max"), help="CVODE error norm")
    sv.add_argument("--max-order", type=int, metavar="Q", help="highest BDF order, 1..5")
    sv.add_argument("--trace-coupling", choices=("auto", "full"),
                    help="Newton matrix: leave out rare trace species' effect (auto, default) or keep all")
    ap.add_argument("-v", "--verbose", action="store_true")
    ap.add_argument("-q", "--quiet", action="store_true")
    a = ap.parse_args(argv)

    logging.basicConfig(level=logging.INFO if a.verbose else logging.WARNING,
                        format=f"{PROG}: %(levelname)s: %(message)s")
    if a.quiet:
        logging.getLogger().setLevel(logging.ERROR)
    try:
        initial = kv_list(a.set, "--set")
        rates = {k: v / 1000.0 for k, v in kv_list(a.rate, "--rate").items()}
        bus_kw = kv_list(a.bus_option, "--bus-option", bus_value)
    except ValueError as e:
        return fail(str(e), 2)
    if not a.speed > 0:
        return fail("--speed must be > 0", 2)

    import can
    from edl import EdlError
    from edl.can import Bridge, BridgeError

    if a.bitrate:
        bus_kw["bitrate"] = a.bitrate
    try:
        bus = can.Bus(interface=a.interface, channel=a.channel, **bus_kw)
    except Exception as e:  # python-can raises many kinds (CanInterfaceNotImplementedError, OSError, ...)
        return fail(f"cannot open {a.interface} bus '{a.channel}': {e}")
    try:
        try:
            solver = {k: getattr(a, k) for k in ("fixed_step", "jac_refresh_steps", "jac_async_steps", "rtol", "atol", "error_norm",
                                                 "max_order", "trace_coupling") if getattr(a, k) is not None}
            br = Bridge(bus, a.profile, model=a.model, dbc=a.dbc, mode=a.mode, speed=a.speed, initial=initial,
                        command_timeout=a.timeout, rates=rates, log_file=a.log, results_file=a.results,
                        record=False, sim_options=solver)
        except (EdlError, BridgeError, ValueError, OSError) as e:
            return fail(str(e))

        def on_signal(sig, frame):
            br._stop.set()

        if a.rt_priority > 0:
            try:
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(a.rt_priority))
            except (OSError, AttributeError, ValueError) as e:
                logging.getLogger("edl.can").warning("--rt-priority %d not applied: %s", a.rt_priority, e)
        signal.signal(signal.SIGINT, on_signal)
        signal.signal(signal.SIGTERM, on_signal)
        if a.status_interval > 0:
            nxt = [time.monotonic() + a.status_interval]

            def on_tick(b):
                now = time.monotonic()
                if now >= nxt[0]:
                    nxt[0] = now + a.status_interval
                    st = b.status()
                    c = st["counters"]
                    print(f"{PROG}: t = {st['time']:.2f} s  fallback {'ON (' + ', '.join(st['stale']) + ')' if st['fallback'] else 'off'}"
                          f"  rx {c['rx_frames']} tx {c['tx_frames']}  bad {c['bad_length'] + c['unknown_group'] + c['reserved_values']}"
                          f"  clamped {c['clamped']}  overruns {c['overruns']}", file=sys.stderr, flush=True)
            br.on_tick = on_tick
        print(f"{PROG}: ready: model {br.model.name}, engine SA 0x{br.sa:02X} on {a.interface}:{a.channel}, "
              f"{a.mode}{'' if a.mode != 'realtime' else f' x{a.speed:g}'}, tick {br.tick_s * 1e3:g} ms",
              file=sys.stderr, flush=True)
        rc = 0
        try:
            br.run(duration=a.duration, idle_timeout=a.idle_exit)
        except EdlError as e:
            fail(f"simulation failed at t = {br.time:.3f} s: {e}")
            rc = 4
        finally:
            timing = br.timing()
            st = br.status()
            br.close() if rc == 0 else br._flush(close=True)
        c = st["counters"]
        if not a.quiet:
            print(f"{PROG}: {st['time']:.2f} s simulated; rx {c['rx_frames']} frames, tx {c['tx_frames']}, "
                  f"bad length {c['bad_length']}, unknown groups {c['unknown_group']}, reserved values "
                  f"{c['reserved_values']}, clamped {c['clamped']}, not available {c['not_available']}, "
                  f"overruns {c['overruns']}, tx errors {c['tx_errors']}; fallback {'ON' if st['fallback'] else 'off'}",
                  file=sys.stderr)
            print(f"{PROG}: achieved period per group [ms] (nominal / median / mean / jitter = std dev / max deviation):",
                  file=sys.stderr)
            for name, r in timing.iterrows():
                if r["count"] > 1:
                    print(f"  {name:<18} {r['nominal_ms']:8.2f} {r['median_ms']:8.3f} {r['mean_ms']:8.3f} "
                          f"{r['jitter_ms']:8.3f} {r['max_dev_ms']:8.3f}  ({int(r['count'])} frames)", file=sys.stderr)
        if a.status_json:
            def clean(v):
                return None if isinstance(v, float) and not math.isfinite(v) else v
            st["timing"] = {n: {k: clean(v) for k, v in r.items()} for n, r in timing.to_dict(orient="index").items()}
            Path(a.status_json).write_text(json.dumps(st, indent=2, default=float))
        return rc
    finally:
        bus.shutdown()


if __name__ == "__main__":
    sys.exit(main())
