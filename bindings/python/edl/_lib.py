"""ctypes declarations of libedl (libedl/include/edl/*.h) and the log bridge.

Finding the library (no environment variable needed):
  1. EDL_LIB, if set: the path of libedl.so, or a directory holding it;
  2. EDL_BUILD, if set: <repo>/$EDL_BUILD/lib/libedl.so (relative to the repository root);
  3. the build tree next to this package: bindings/python/edl/../../../build/lib/libedl.so;
  4. an installed libedl found by ctypes.util.find_library("edl").
The plugins are then found by the library itself (EDL_PLUGIN_PATH, then <libdir>/../plugins).

Every struct mirrors its header field for field; tests/python/test_bindings.py compiles a
small C program against the headers and compares sizeof/offsetof with these definitions.

The library never prints: all its messages go to one edl_log whose handler forwards them to
Python's logging (logger "edl.lib").  The callback object and the edl_log struct are kept
for the whole process life, since the registry and simulations keep the pointer.
"""
import ctypes
import ctypes.util
import logging
import os
import threading
from ctypes import (CFUNCTYPE, POINTER, Structure, c_char_p, c_double, c_int, c_long, c_size_t,
                    c_uint32, c_void_p)
from pathlib import Path

__all__ = ["lib", "LIB_PATH", "LOG", "EdlError", "capture_errors"]

ROOT = Path(__file__).resolve().parents[3]
log = logging.getLogger("edl.lib")


class EdlError(RuntimeError):
    """A libedl call failed; ``messages`` holds the ERROR lines the library logged."""

    def __init__(self, what, messages=()):
        self.messages = list(messages)
        text = what if not self.messages else what + ":\n  " + "\n  ".join(self.messages)
        super().__init__(text)


def _candidates():
    env = os.environ.get("EDL_LIB")
    if env:
        p = Path(env)
        yield p / "libedl.so" if p.is_dir() else p
        return
    b = os.environ.get("EDL_BUILD")
    if b:
        bp = Path(b)
        yield (bp if bp.is_absolute() else ROOT / bp) / "lib" / "libedl.so"
    yield ROOT / "build" / "lib" / "libedl.so"
    found = ctypes.util.find_library("edl")
    if found:
        yield Path(found)


def _load():
    tried = []
    for p in _candidates():
        tried.append(str(p))
        if p.exists() or not p.is_absolute():
            try:
                return ctypes.CDLL(str(p)), str(p)
            except OSError as e:
                tried[-1] += f" ({e})"
    raise ImportError("edl: libedl.so not found (run `make build`, or set EDL_LIB); tried: "
                      + "; ".join(tried))


lib, LIB_PATH = _load()

# ---- plugin.h -----------------------------------------------------------------------
EDL_LOG_DEBUG, EDL_LOG_INFO, EDL_LOG_WARNING, EDL_LOG_ERROR = range(4)
EDL_FEEDTHROUGH = 1
EDL_PORT_OPTIONAL = 1
EDL_PARAM_REAL, EDL_PARAM_STRING = 0, 1
EDL_PARAM_FILE = 1
EDL_STATE_POSITIVE = 1
EDL_STATE_ACCUMULATOR = 2
EDL_STATE_TRACE = 4
PORT_KINDS = ("gas", "shaft", "heat")
PORT_ROLES = ("node", "flow")


class PortDesc(Structure):
    _fields_ = [("symbol", c_char_p), ("kind", c_int), ("role", c_int), ("flags", c_uint32),
                ("description", c_char_p)]


class ParamDesc(Structure):
    _fields_ = [("symbol", c_char_p), ("unit", c_char_p), ("type", c_int), ("default", c_double),
                ("min", c_double), ("max", c_double), ("def_string", c_char_p), ("flags", c_uint32),
                ("description", c_char_p)]


class StateDesc(Structure):
    _fields_ = [("symbol", c_char_p), ("unit", c_char_p), ("nominal", c_double), ("flags", c_uint32),
                ("description", c_char_p)]


class SignalDesc(Structure):
    _fields_ = [("symbol", c_char_p), ("unit", c_char_p), ("description", c_char_p),
                ("default", c_double)]


class ComponentDesc(Structure):
    _fields_ = [("struct_size", c_uint32), ("id", c_char_p), ("version", c_char_p),
                ("description", c_char_p), ("flags", c_uint32), ("instance_size", c_size_t),
                ("nports", c_uint32), ("ports", POINTER(PortDesc)),
                ("nparams", c_uint32), ("params", POINTER(ParamDesc)),
                ("nstates", c_uint32), ("states", POINTER(StateDesc)),
                ("ninputs", c_uint32), ("inputs", POINTER(SignalDesc)),
                ("noutputs", c_uint32), ("outputs", POINTER(SignalDesc)),
                ("setup", c_void_p), ("initial_state", c_void_p), ("compute_outputs", c_void_p),
                ("compute_derivatives", c_void_p), ("step_completed", c_void_p),
                ("teardown", c_void_p), ("get_extension", c_void_p)]


# ---- log.h ----------------------------------------------------------------------------
LOG_FN = CFUNCTYPE(None, c_void_p, c_int, c_char_p)


class Log(Structure):
    _fields_ = [("fn", LOG_FN), ("user", c_void_p), ("nerrors", c_int)]


# ---- sim.h ----------------------------------------------------------------------------
EDL_INIT_STEADY, EDL_INIT_GIVEN = 0, 1
EDL_NORM_RMS, EDL_NORM_MAX = 0, 1
EDL_TRACE_AUTO, EDL_TRACE_FULL = 0, 1


class SimOptions(Structure):
    _fields_ = [("rtol", c_double), ("atol", c_double), ("fixed_step", c_double),
                ("max_step", c_double), ("init", c_int), ("error_norm", c_int),
                ("max_order", c_int), ("jac_refresh_steps", c_int), ("trace_coupling", c_int),
                ("jac_async_steps", c_int)]


class SimStats(Structure):
    _fields_ = [("steps", c_long), ("rhs_evals", c_long), ("jac_evals", c_long),
                ("lin_setups", c_long), ("klu_factorizations", c_long), ("err_test_fails", c_long),
                ("nonlin_conv_fails", c_long), ("discards", c_long),
                ("wall_time_s", c_double), ("sim_time_s", c_double), ("fixed_retries", c_long),
                ("async_waits", c_long), ("dense_inversions", c_long)]


ROW_FN = CFUNCTYPE(c_int, c_void_p, c_double, POINTER(c_double), c_int)

# ---- prototypes ------------------------------------------------------------------------
_P = c_void_p
_DESC = POINTER(ComponentDesc)
_LOGP = POINTER(Log)
_PROTOS = {
    # registry.h
    "edl_registry_create": (_P, [_LOGP]),
    "edl_registry_load_default": (c_int, [_P]),
    "edl_registry_load_dir": (c_int, [_P, c_char_p]),
    "edl_registry_load_file": (c_int, [_P, c_char_p]),
    "edl_registry_free": (None, [_P]),
    "edl_registry_count": (c_int, [_P]),
    "edl_registry_get": (_DESC, [_P, c_int]),
    "edl_registry_source": (c_char_p, [_P, c_int]),
    "edl_registry_find": (_DESC, [_P, c_char_p]),
    "edl_registry_refused_count": (c_int, [_P]),
    "edl_registry_refused": (c_char_p, [_P, c_int]),
    # model.h
    "edl_model_load": (_P, [c_char_p, _P, _LOGP]),
    "edl_model_parse": (_P, [c_char_p, c_size_t, c_char_p, c_char_p, _P, _LOGP]),
    "edl_model_free": (None, [_P]),
    "edl_model_write": (c_int, [_P, c_char_p, _LOGP]),
    "edl_model_name": (c_char_p, [_P]),
    "edl_model_ncomponents": (c_int, [_P]),
    "edl_model_component_name": (c_char_p, [_P, c_int]),
    "edl_model_component_desc": (_DESC, [_P, c_int]),
    "edl_model_find_component": (c_int, [_P, c_char_p]),
    "edl_model_set_param": (c_int, [_P, c_char_p, c_double]),
    "edl_model_get_param": (c_int, [_P, c_char_p, POINTER(c_double)]),
    "edl_model_set_string": (c_int, [_P, c_char_p, c_char_p]),
    "edl_model_get_string": (c_char_p, [_P, c_char_p]),
    "edl_model_ninputs": (c_int, [_P]),
    "edl_model_input_name": (c_char_p, [_P, c_int]),
    "edl_model_input_default": (c_int, [_P, c_int, POINTER(c_double)]),
    "edl_model_noutputs": (c_int, [_P]),
    "edl_model_output_name": (c_char_p, [_P, c_int]),
    "edl_model_output_unit": (c_char_p, [_P, c_int]),
    "edl_model_find_output": (c_int, [_P, c_char_p]),
    "edl_model_set_initial": (c_int, [_P, c_char_p, c_double]),
    # csv.h
    "edl_csv_parse": (_P, [c_char_p, c_size_t, c_char_p, _LOGP]),
    "edl_csv_load": (_P, [c_char_p, _LOGP]),
    "edl_csv_free": (None, [_P]),
    "edl_csv_ncols": (c_int, [_P]),
    "edl_csv_nrows": (c_int, [_P]),
    "edl_csv_header": (c_char_p, [_P, c_int]),
    "edl_csv_col": (POINTER(c_double), [_P, c_int]),
    # sim.h
    "edl_sim_options_default": (None, [POINTER(SimOptions)]),
    "edl_sim_create": (_P, [_P, POINTER(SimOptions), _LOGP]),
    "edl_sim_free": (None, [_P]),
    "edl_sim_nstates": (c_int, [_P]),
    "edl_sim_state_name": (c_char_p, [_P, c_int]),
    "edl_sim_find_state": (c_int, [_P, c_char_p]),
    "edl_sim_states": (POINTER(c_double), [_P]),
    "edl_sim_nominal": (POINTER(c_double), [_P]),
    "edl_sim_outputs": (POINTER(c_double), [_P]),
    "edl_sim_time": (c_double, [_P]),
    "edl_sim_bind_cycle": (c_int, [_P, _P]),
    "edl_sim_set_input": (c_int, [_P, c_char_p, c_double]),
    "edl_sim_set_input_at": (c_int, [_P, c_int, c_double]),
    "edl_sim_get_input": (c_double, [_P, c_int]),
    "edl_sim_initialize": (c_int, [_P, c_double]),
    "edl_sim_load_states": (c_int, [_P, c_char_p]),
    "edl_sim_advance": (c_int, [_P, c_double]),
    "edl_sim_wait_until": (c_int, [_P, c_double, c_int]),
    "edl_sim_run": (c_int, [_P, c_double, c_double, ROW_FN, c_void_p, POINTER(c_int)]),
    "edl_sim_rhs": (c_int, [_P, c_double, POINTER(c_double), POINTER(c_double)]),
    "edl_sim_ncolors": (c_int, [_P]),
    "edl_sim_get_stats": (None, [_P, POINTER(SimStats)]),
}
for _name, (_res, _args) in _PROTOS.items():
    _f = getattr(lib, _name)
    _f.restype = _res
    _f.argtypes = _args

# ---- log routing -------------------------------------------------------------------------
_LEVELS = {EDL_LOG_DEBUG: logging.DEBUG, EDL_LOG_INFO: logging.INFO,
           EDL_LOG_WARNING: logging.WARNING, EDL_LOG_ERROR: logging.ERROR}
_tls = threading.local()


def _on_log(user, level, msg):
    text = msg.decode("utf-8", "replace") if msg else ""
    try:
        stack = getattr(_tls, "stack", None)
        if stack and level >= EDL_LOG_ERROR:
            stack[-1].append(text)
        log.log(_LEVELS.get(level, logging.ERROR), "%s", text)
    except Exception:  # never let an exception cross back into C
        pass


_LOG_CB = LOG_FN(_on_log)   # kept alive for the process: the library holds the pointer
LOG = Log(_LOG_CB, None, 0)
LOGP = ctypes.pointer(LOG)


class capture_errors:
    """Context manager collecting the ERROR lines the library logs on this thread."""

    def __enter__(self):
        if not hasattr(_tls, "stack"):
            _tls.stack = []
        self.lines = []
        _tls.stack.append(self.lines)
        return self.lines

    def __exit__(self, *exc):
        _tls.stack.pop()
        return False


def b(s):
    """str -> bytes for a char* argument."""
    return s.encode() if isinstance(s, str) else s


def s(v):
    """char* result -> str (None stays None)."""
    return v.decode("utf-8", "replace") if v is not None else None
