#!/usr/bin/env python3
"""Fuzz the CAN bridge's frame decoder (edl.can.Bridge.handle) — issue 9.

An input (bytes) is read as a sequence of frames; each frame is handed to a
bridge in manual mode (WE2011 profile, virtual bus), then the bridge ticks
once.  The contract checked: handle() never raises and returns 0 or 1 for
any frame (bad frames are counted), and after the tick every model input is
finite and inside the profile's command range, the counters are sane, and
the frames the bridge transmits encode.

Engines:
  atheris (coverage-guided, libFuzzer) when importable in the venv;
  otherwise a bounded mutation loop with python's random, seeded from the
  DBC's own frames (every message encoded at its signals' minimum, maximum,
  middle and "not available" values), fixed seed.
Usage:
  fuzz_can.py --seconds N [--artifacts DIR] [--engine atheris|random]
  fuzz_can.py --replay DIR_OR_FILES...      (regressions: every file once)
Prints one summary line "can: runs=N exec/s=N crashes=N engine=...".
Exit 1 when an input broke the contract (saved as DIR/crash-<sha1>)."""
import argparse
import hashlib
import math
import os
import random
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bindings" / "python"))
os.environ.setdefault("EDL_BUILD", str(ROOT / "build"))

import logging  # noqa: E402

import can  # noqa: E402

logging.getLogger("edl.can").setLevel(logging.CRITICAL)

_bridge = None
_ids = []


def bridge():
    global _bridge, _ids
    if _bridge is None:
        from edl.can import Bridge
        bus = can.Bus(interface="virtual", channel=f"edl-fuzz-{os.getpid()}", receive_own_messages=False)
        _bridge = Bridge(bus, "we2011", mode="manual", record=False)
        import atexit
        atexit.register(lambda: (_bridge.close(), bus.shutdown()))
        _ids = sorted({m.frame_id for m in _bridge.db.messages})
    return _bridge


def frames_of(data):
    """bytes -> [can.Message]: per frame a flags byte, an id selector (4
    bytes), a length byte and the payload."""
    out, i, n = [], 0, len(data)
    while i < n and len(out) < 64:
        flags = data[i]
        sel = int.from_bytes(data[i + 1:i + 5].ljust(4, b"\0"), "little")
        ln = data[i + 5] if i + 5 < n else 8
        i += 6
        if flags & 0x80:   # a raw identifier
            arb = sel & 0x1FFFFFFF
        else:              # a DBC frame with its source / destination address bytes replaced
            arb = _ids[sel % len(_ids)]
            if flags & 0x01:
                arb = (arb & ~0xFF) | ((sel >> 8) & 0xFF)
            if flags & 0x02:
                arb = (arb & ~0xFF00) | (((sel >> 16) & 0xFF) << 8)
        size = ln & 0x0F if not flags & 0x40 else ln & 0x3F
        payload = bytes(data[i:i + size])
        i += size
        ext = not flags & 0x04
        if not ext:
            arb &= 0x7FF
        msg = can.Message(arbitration_id=arb, is_extended_id=ext, data=payload,
                          dlc=(ln >> 4) if flags & 0x08 else len(payload),
                          is_error_frame=bool(flags & 0x10), is_remote_frame=bool(flags & 0x20),
                          is_fd=bool(flags & 0x40), check=False)
        out.append(msg)
    return out


class ContractError(AssertionError):
    pass


def one(data):
    b = bridge()
    for msg in frames_of(bytes(data)):
        r = b.handle(msg)
        if r not in (0, 1):
            raise ContractError(f"handle returned {r!r}")
    b.tick()
    p = b.profile
    for k, c in p.commands.items():
        v = b.inputs[k]
        if not (math.isfinite(v) and c["min"] - 1e-9 <= v <= c["max"] + 1e-9 or v == c["safe"]):
            raise ContractError(f"input {k} = {v} outside [{c['min']}, {c['max']}]")
    if p.speed:
        v = b.inputs[p.speed["input"]]
        if not (math.isfinite(v) and p.speed["min"] - 1e-9 <= v <= p.speed["max"] + 1e-9 or v == p.speed["safe"]):
            raise ContractError(f"speed input = {v} outside [{p.speed['min']}, {p.speed['max']}]")
    if any(v < 0 for v in b.counters.values()):
        raise ContractError(f"negative counter {b.counters}")
    for v in b.sim.output_values().values():
        if not math.isfinite(v):
            raise ContractError("non-finite model output after commands")


def seeds():
    """The DBC's own frames at characteristic values, as inputs."""
    b = bridge()
    out = []
    for m in b.db.messages:
        for how in ("min", "max", "mid", "na"):
            vals = {}
            for s in m.signals:
                lo = s.minimum if s.minimum is not None else 0
                hi = s.maximum if s.maximum is not None else lo
                vals[s.name] = {"min": lo, "max": hi, "mid": (lo + hi) / 2}.get(how, lo)
            try:
                payload = m.encode(vals, strict=False) if how != "na" else b"\xff" * m.length
            except Exception:
                payload = bytes(m.length)
            sel = _ids.index(m.frame_id)
            frame = bytes([0, *sel.to_bytes(4, "little"), len(payload)]) + payload
            out.append(frame * (1 + (how == "mid")))
    return out


def mutate(rng, data, pool):
    d = bytearray(data)
    for _ in range(rng.randint(1, 6)):
        op = rng.randrange(8)
        if op == 0 and d:
            d[rng.randrange(len(d))] ^= 1 << rng.randrange(8)
        elif op == 1 and d:
            d[rng.randrange(len(d))] = rng.choice((0, 0xFF, 0xFE, 0xFB, 0x7F, 0x80, rng.randrange(256)))
        elif op == 2:
            d[rng.randrange(len(d) + 1):0] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 8)))
        elif op == 3 and len(d) > 1:
            a = rng.randrange(len(d))
            del d[a:a + rng.randint(1, 8)]
        elif op == 4:
            d += rng.choice(pool)
        elif op == 5 and d:
            a = rng.randrange(len(d))
            d[a:a] = d[a:a + rng.randint(1, 16)]
        elif op == 6 and len(d) >= 6:
            d[0] = rng.randrange(256)   # flags of the first frame
        elif op == 7 and len(d) >= 6:
            d[5] = rng.randrange(256)   # its length byte
    return bytes(d[:4096])


def save(art, data):
    art.mkdir(parents=True, exist_ok=True)
    p = art / f"crash-{hashlib.sha1(data).hexdigest()}"
    p.write_bytes(data)
    return p


def run_random(seconds, art, max_runs=None):
    rng = random.Random(20260914)
    pool = seeds()
    corpus = list(pool)
    t0, runs = time.monotonic(), 0
    for s in pool:
        one(s)
        runs += 1
    while time.monotonic() - t0 < seconds and (max_runs is None or runs < max_runs):
        data = mutate(rng, rng.choice(corpus), pool)
        try:
            one(data)
        except Exception as e:  # noqa: BLE001 — any exception breaks the contract
            p = save(art, data)
            print(f"can: crash {type(e).__name__}: {e} (input {p})", file=sys.stderr)
            return runs, 1, time.monotonic() - t0
        runs += 1
        if rng.random() < 0.02 and len(corpus) < 2000:
            corpus.append(data)
    return runs, 0, time.monotonic() - t0


def run_atheris(seconds, art):
    """Runs itself under atheris in a child (libFuzzer ends the process), then
    reads the figures from the child's log."""
    import subprocess
    art.mkdir(parents=True, exist_ok=True)
    corpus_dir = ROOT / "build-fuzz" / "corpus" / "can"
    corpus_dir.mkdir(parents=True, exist_ok=True)
    log_path = ROOT / "build-fuzz" / "can.log"
    before = set(art.glob("crash-*"))
    with open(log_path, "w") as lf:
        rc = subprocess.call([sys.executable, __file__, "--atheris-child", str(corpus_dir),
                              f"-max_total_time={int(seconds)}", f"-artifact_prefix={art}/",
                              "-max_len=4096", "-timeout=20", "-rss_limit_mb=4096",
                              "-print_final_stats=1"], stdout=lf, stderr=subprocess.STDOUT)
    text = log_path.read_text(errors="replace")
    runs = 0
    for line in text.splitlines():
        if line.startswith("stat::number_of_executed_units:"):
            runs = int(line.split(":")[-1])
    eps = 0
    for line in text.splitlines():
        if line.startswith("stat::average_exec_per_sec:"):
            eps = int(line.split(":")[-1])
    crashes = len(set(art.glob("crash-*")) - before) or (1 if rc else 0)
    print(f"can: runs={runs} exec/s={eps} crashes={crashes} engine=atheris rc={rc}")
    if crashes:
        print("\n".join(text.splitlines()[-30:]), file=sys.stderr)
    return runs, crashes


def atheris_child(argv):
    import atheris
    with atheris.instrument_imports():
        import cantools  # noqa: F401
        import edl.can.bridge  # noqa: F401
        import edl.can.j1939  # noqa: F401
    corpus_dir = Path(argv[0])
    for s in seeds():
        (corpus_dir / f"seed-{hashlib.sha1(s).hexdigest()[:12]}").write_bytes(s)
    atheris.Setup([sys.argv[0], *argv[1:], str(corpus_dir)], one)
    atheris.Fuzz()


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--atheris-child":
        atheris_child(sys.argv[2:])
        return 0
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=60)
    ap.add_argument("--runs", type=int, default=None, help="stop after this many inputs (random engine)")
    ap.add_argument("--artifacts", default=str(ROOT / "build-fuzz" / "artifacts" / "can"))
    ap.add_argument("--engine", choices=("atheris", "random"), default=None)
    ap.add_argument("--replay", nargs="+", default=None)
    a = ap.parse_args()
    art = Path(a.artifacts)
    if a.replay:
        files = []
        for r in a.replay:
            p = Path(r)
            files += sorted(f for f in p.iterdir() if f.is_file() and f.name != "README") if p.is_dir() else [p]
        bad = 0
        for f in files:
            try:
                one(f.read_bytes())
            except Exception as e:  # noqa: BLE001
                bad += 1
                print(f"can: {f}: {type(e).__name__}: {e}", file=sys.stderr)
        print(f"can: {len(files)} inputs replayed, {bad} failed")
        return 1 if bad else 0
    engine = a.engine
    if engine is None:
        try:
            import atheris  # noqa: F401
            engine = "atheris"
        except ImportError:
            engine = "random"
    if engine == "atheris":
        _, crashes = run_atheris(a.seconds, art)
        return 1 if crashes else 0
    runs, crashes, el = run_random(a.seconds, art, a.runs)
    print(f"can: runs={runs} exec/s={runs / max(el, 1e-9):.0f} crashes={crashes} engine=random")
    return 1 if crashes else 0


if __name__ == "__main__":
    sys.exit(main())
