"""SAE J1939 basics the bridge needs: 29-bit identifiers and the parameter ranges of
J1939-71 (valid / parameter-specific / reserved / error / not available).

Identifier: priority (3 bits) | EDP, DP (1+1) | PDU format PF (8) | PDU specific PS (8) | SA (8).
PF < 240 (PDU1): PS is the destination address and not part of the PGN; PF >= 240 (PDU2):
PS is the group extension.

Ranges of a raw value of n >= 8 bits, by its most significant byte:
  0x00..0xFA valid, 0xFB parameter-specific indicator, 0xFC..0xFD reserved,
  0xFE error indicator, 0xFF not available.
For n < 8 bits: all ones = not available; for 2-bit status fields also 0b10 = error
(other short fields, e.g. the 4-bit torque mode, define their values per SPN).
"""
from dataclasses import dataclass

__all__ = ["Id", "unpack_id", "pack_id", "pgn_of", "VALID", "ERROR", "NOT_AVAILABLE", "RESERVED",
           "classify", "not_available", "error_value", "max_valid", "GLOBAL"]

GLOBAL = 0xFF
VALID, RESERVED, ERROR, NOT_AVAILABLE = "valid", "reserved", "error", "not_available"


@dataclass(frozen=True)
class Id:
    priority: int
    pgn: int
    sa: int
    da: int  # destination (PDU1) or GLOBAL (PDU2)

    @property
    def pdu1(self):
        return ((self.pgn >> 8) & 0xFF) < 240


def unpack_id(arbitration_id):
    """29-bit identifier -> Id(priority, pgn, sa, da)."""
    prio = (arbitration_id >> 26) & 0x7
    dp = (arbitration_id >> 24) & 0x3  # EDP and DP
    pf = (arbitration_id >> 16) & 0xFF
    ps = (arbitration_id >> 8) & 0xFF
    sa = arbitration_id & 0xFF
    if pf < 240:
        return Id(prio, (dp << 16) | (pf << 8), sa, ps)
    return Id(prio, (dp << 16) | (pf << 8) | ps, sa, GLOBAL)


def pack_id(priority, pgn, sa, da=GLOBAL):
    """Id fields -> 29-bit identifier (da used only for PDU1 groups)."""
    pf = (pgn >> 8) & 0xFF
    if pf < 240:
        pgn = (pgn & 0x3FF00) | (da & 0xFF)
    return ((priority & 7) << 26) | ((pgn & 0x3FFFF) << 8) | (sa & 0xFF)


def pgn_of(arbitration_id):
    return unpack_id(arbitration_id).pgn


def not_available(nbits):
    return (1 << nbits) - 1


def error_value(nbits):
    """The 'error indicator' raw value (0xFE, 0xFExx, ...; 0b10 for a 2-bit status)."""
    if nbits < 8:
        return 2 if nbits == 2 else None
    return 0xFE << (nbits - 8)


def max_valid(nbits):
    """Largest raw value in the valid range (0xFA, 0xFAFF, 0xFAFFFFFF; 0b01 for a 2-bit status,
    all ones minus one for other short fields)."""
    if nbits < 8:
        return 1 if nbits == 2 else (1 << nbits) - 2
    return ((0xFA + 1) << (nbits - 8)) - 1


def classify(raw, nbits):
    """VALID, RESERVED (parameter-specific or reserved range), ERROR or NOT_AVAILABLE."""
    if nbits < 8:
        if raw == (1 << nbits) - 1:
            return NOT_AVAILABLE
        if nbits == 2 and raw == 2:
            return ERROR
        return VALID
    top = raw >> (nbits - 8)
    if top <= 0xFA:
        return VALID
    if top == 0xFE:
        return ERROR
    if top == 0xFF:
        return NOT_AVAILABLE
    return RESERVED
