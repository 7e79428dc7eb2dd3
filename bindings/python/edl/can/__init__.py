"""edl.can — an EDL engine model as a J1939 engine ECU on a python-can bus.

    import can, edl.can
    bus = can.Bus(interface="socketcan", channel="vcan0")
    with edl.can.Bridge(bus, "we2011", mode="realtime") as br:
        br.run(duration=60)
    print(br.timing())            # achieved period and jitter per parameter group

The signal mapping (model quantity <-> SPN, unit conversions) is a profile (edl.can.profile),
the frame layouts come from data/can/edl_engine.dbc through cantools.  docs/can-bridge.md.
"""
import cantools

from . import j1939
from .bridge import Bridge, BridgeError
from .profile import DEFAULT_DBC, PROFILES, Profile, load_profile

__all__ = ["Bridge", "BridgeError", "Profile", "PROFILES", "load_profile", "DEFAULT_DBC", "load_dbc", "j1939"]


def load_dbc(path=None):
    """The project's J1939 DBC (or another) as a cantools database."""
    return cantools.database.load_file(str(path or DEFAULT_DBC))
