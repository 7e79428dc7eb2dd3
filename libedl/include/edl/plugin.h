/*
 * edl/plugin.h — the one header a component plugin is built against.
 *
 * A plugin is a shared object exporting one const symbol, `edl_plugin_entry`
 * (type edl_plugin_entry_t), whose first fields are the ABI version and the
 * struct size (after CLAP's clap_plugin_entry).  A plugin never links libedl:
 * everything it needs from the host (media properties, tables, logging,
 * allocation) comes through the const edl_host_t table handed to setup(),
 * which only ever grows at its end (after sqlite3ext.h).
 *
 * Evaluation follows FMI 3 model exchange: compute_outputs() and
 * compute_derivatives() (outputs()/derivatives() for short) are
 * pure functions of (t, x, connected inputs); state changes happen only in
 * step_completed().  Status codes are FMI's; EDL_DISCARD means "not here,
 * try a smaller step" and is returned to CVODE as a recoverable failure.
 *
 * Connection semantics (see docs/plugin-abi.md): every gas, shaft and heat
 * port is either a NODE port (the component holds the state: it writes the
 * potential — p,h,X / w / T — and reads the sum of the flows the connected
 * components draw) or a FLOW port (the component reads the potential and
 * writes the flow it draws from the node).  Flows are positive INTO the
 * component that writes them (Modelica's convention); the host sums them, so
 * a NODE port sees  flow_node = -sum(flow written by the FLOW ports).
 *
 * Thread rules: a host may run several models in several threads; all calls
 * on one instance happen on one thread at a time.  Descriptors are immutable
 * and may be read from any thread.  Units are SI throughout.
 */
#ifndef EDL_PLUGIN_H
#define EDL_PLUGIN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ABI version.  A host refuses a plugin of another major, or of a newer
 * minor than its own.  Minor increments only add fields at struct ends. */
#define EDL_ABI_MAJOR 1
#define EDL_ABI_MINOR 4

/* ---- status codes (FMI 3) -------------------------------------------- */
typedef enum {
    EDL_OK = 0,
    EDL_WARNING = 1, /* result usable; a message was logged */
    EDL_DISCARD = 2, /* not evaluable here: the solver retries a smaller step */
    EDL_ERROR = 3,   /* this run cannot continue; the instance may be freed */
    EDL_FATAL = 4    /* the whole host is compromised */
} edl_status;

/* ---- species of the gas media --------------------------------------- */
/* Fixed species vector carried by every gas connector, in this order.
 * The first EDL_NMAIN species set the thermodynamic properties; the trace
 * species (NOx counted as NO2 mass, soot as carbon, HC, CO) are carried
 * with the flow and take the carrier gas' properties. */
enum {
    EDL_SP_N2 = 0, EDL_SP_O2, EDL_SP_CO2, EDL_SP_H2O, EDL_SP_AR,
    EDL_SP_NOX, EDL_SP_SOOT, EDL_SP_HC, EDL_SP_CO,
    EDL_NSPECIES
};
#define EDL_NMAIN 5

/* ---- connector variables --------------------------------------------- */
typedef enum {
    EDL_PORT_GAS = 0,
    EDL_PORT_SHAFT = 1,
    EDL_PORT_HEAT = 2
} edl_port_kind;

typedef enum {
    EDL_ROLE_NODE = 0, /* writes the potential, reads the summed flow */
    EDL_ROLE_FLOW = 1  /* reads the potential, writes its flow */
} edl_port_role;

/* Gas potential, written by the NODE side.  R, cp and rho are the node's
 * mixture properties at (p, T, X), given so that flow components need no
 * media calls for them. */
typedef struct {
    double p;   /* Pa */
    double T;   /* K */
    double h;   /* J/kg, specific enthalpy (NASA reference: formation incl.) */
    double R;   /* J/(kg K) */
    double cp;  /* J/(kg K) */
    double rho; /* kg/m3 */
    double X[EDL_NSPECIES]; /* mass fractions, sum 1 */
} edl_gas_state;

/* Gas flow drawn by a FLOW port from its node: positive out of the node and
 * into the component.  H = enthalpy flow [W], WX[i] = species mass flows. */
typedef struct {
    double W;  /* kg/s */
    double H;  /* W */
    double WX[EDL_NSPECIES]; /* kg/s */
} edl_gas_flow;

typedef struct { double w; } edl_shaft_state;    /* rad/s */
typedef struct { double tau; } edl_shaft_flow;   /* N m, acting on the component */
typedef struct { double T; } edl_heat_state;     /* K */
typedef struct { double Q; } edl_heat_flow;      /* W, into the component */

/* What a component sees of one port during an evaluation.  For a NODE port
 * the component writes *state in outputs() and reads *flow (summed by the
 * host) in derivatives(); there *state still holds what its outputs() wrote
 * at the same (t, x) (a volume need not solve for its temperature twice).
 * For a FLOW port it reads *state and writes *flow in outputs().  Pointers
 * are owned by the host, valid only in the call. */
typedef struct {
    void *state; /* edl_gas_state / edl_shaft_state / edl_heat_state */
    void *flow;  /* edl_gas_flow  / edl_shaft_flow  / edl_heat_flow  */
    int connected; /* 0 when an optional port is left open (flow is zero) */
} edl_port_io;

/* ---- descriptor ------------------------------------------------------- */
typedef struct {
    const char *symbol;      /* e.g. "in", "out", "flange", "wall" */
    edl_port_kind kind;
    edl_port_role role;
    uint32_t flags;          /* EDL_PORT_OPTIONAL */
    const char *description;
} edl_port_desc;
#define EDL_PORT_OPTIONAL 1u

typedef enum {
    EDL_PARAM_REAL = 0,  /* double, checked against [min, max] */
    EDL_PARAM_STRING = 1 /* text: a map file (path relative to the model
                            file, resolved by the host) or a choice */
} edl_param_type;

typedef struct {
    const char *symbol;      /* e.g. "V", "eta_max", "map" */
    const char *unit;        /* SI unit or "-" for dimensionless; required */
    edl_param_type type;
    double def, min, max;    /* REAL: default and inclusive bounds */
    const char *def_string;  /* STRING: default (NULL: required) */
    uint32_t flags;          /* EDL_PARAM_FILE: the string is a path */
    const char *description;
} edl_param_desc;
#define EDL_PARAM_FILE 1u

typedef struct {
    const char *symbol;      /* e.g. "m_O2", "U", "w" */
    const char *unit;
    double nominal;          /* scale for error weights (may be refined in init) */
    uint32_t flags;          /* EDL_STATE_POSITIVE, EDL_STATE_ACCUMULATOR, EDL_STATE_TRACE */
    const char *description;
} edl_state_desc;
#define EDL_STATE_POSITIVE 1u    /* physically >= 0 (mass, pressure, temperature) */
/* A bookkeeping integral (mass or energy that left a boundary, work done)
 * that no derivative depends on: it has no steady state, so the steady-state
 * solve holds it fixed. */
#define EDL_STATE_ACCUMULATOR 2u
/* The mass of a trace species (EDL_SP_NOX and after) in a gas volume, with
 * the volume's total mass as its nominal (x / nominal is the mass fraction).
 * The volume's other results depend on it only through the total mass, as
 * the mass of any species; trace species set no mixture property.  The host
 * may leave its effect on the other states out of the time integrators'
 * Newton matrix (sim.h, trace_coupling).  An older host ignores the flag. */
#define EDL_STATE_TRACE 4u

/* A scalar signal: an input the component reads or an output it computes.
 * Outputs can be aliased in the model file and connected to inputs.  An
 * input left unconnected reads def (NAN allowed: "use the parameter"). */
typedef struct {
    const char *symbol;
    const char *unit;
    const char *description;
    double def;              /* inputs only */
} edl_signal_desc;

/* Dependency flags of a component (FMI's model structure, coarse form):
 * EDL_FEEDTHROUGH — what outputs() writes depends on port potentials or
 * inputs (a restriction; a node whose temperature is an input); without it,
 * on the states only (a volume, an inertia).  The host evaluates outputs()
 * in dependency order; a cycle of feedthrough components is evaluated in
 * repeated passes (a member again only when another member changed what it
 * wrote since its last call), accepted at assembly only if a further pass
 * changes nothing (no true algebraic loop). */
#define EDL_FEEDTHROUGH 1u

typedef struct edl_component_desc edl_component_desc;
typedef struct edl_host edl_host_t;

/* The evaluation context the host passes to outputs() and derivatives().
 * All pointers are owned by the host and valid only during the call.
 *   x      — the component's states (nstates), read-only
 *   ports  — one per descriptor port, in descriptor order
 *   u      — inputs, one per descriptor input (unconnected: the input's def)
 *   y      — outputs, one per descriptor output; written in outputs()
 *   xdot   — derivatives, written in derivatives() only (NULL in outputs()) */
typedef struct {
    double t;
    const double *x;
    edl_port_io *ports;
    const double *u;
    double *y;
    double *xdot;
} edl_eval;

struct edl_component_desc {
    uint32_t struct_size;    /* sizeof(edl_component_desc) at build time */
    const char *id;          /* reverse-dotted, e.g. "edl.compressor.map" */
    const char *version;     /* "1.0.0" */
    const char *description;
    uint32_t flags;          /* EDL_FEEDTHROUGH */
    size_t instance_size;    /* bytes the host allocates (zeroed) per instance */

    uint32_t nports;   const edl_port_desc *ports;
    uint32_t nparams;  const edl_param_desc *params;
    uint32_t nstates;  const edl_state_desc *states;
    uint32_t ninputs;  const edl_signal_desc *inputs;
    uint32_t noutputs; const edl_signal_desc *outputs;

    /* Lifecycle, enforced by the host:
     *   setup -> initial_state -> { compute_outputs, compute_derivatives,
     *                               step_completed }* -> teardown
     * teardown is called after a failed setup too.  [instance thread] */

    /* Read the parameters (descriptor order; REAL already range-checked by
     * the host; STRING file paths already resolved) into self, load maps
     * through the host, and check what the ranges cannot (e.g. an ordering
     * between two parameters).  On failure log through host->log naming the
     * parameter and return EDL_ERROR. */
    edl_status (*setup)(void *self, const edl_host_t *host, void *host_ctx,
                        const double *real_params, const char *const *string_params);
    /* Write the initial states x0 and their nominal scales (both nstates
     * long; nominal preset from the descriptor).  May be NULL if nstates==0. */
    edl_status (*initial_state)(void *self, double *x0, double *nominal);
    /* Compute the NODE potentials (non-feedthrough components), FLOW-port
     * flows and the outputs.  Pure in (t, x, inputs).  An output that needs
     * the summed flows at the component's NODE ports (the net torque on an
     * inertia, the heat into a block) may instead be written in
     * compute_derivatives(); such an output must not feed another
     * component's input (it is not available yet in the outputs phase). */
    edl_status (*compute_outputs)(void *self, const edl_eval *ev);
    /* Compute xdot.  Called after every component's outputs(), with the
     * summed flows available at NODE ports.  NULL if nstates == 0. */
    edl_status (*compute_derivatives)(void *self, const edl_eval *ev);
    /* Called once after each accepted solver step at time t with the accepted
     * states; the only place an instance may change its internal memory
     * (e.g. a dead-time buffer).  May be NULL. */
    edl_status (*step_completed)(void *self, double t, const double *x,
                                 const double *u);
    /* Free what setup() acquired outside host-owned tables.  May be NULL. */
    void (*teardown)(void *self);

    /* Extensions, looked up by a versioned id (e.g. "org.edl.analytic-jacobian/1");
     * returns NULL when not provided.  May be NULL. */
    const void *(*get_extension)(const char *id);
};

/* ---- the host table ---------------------------------------------------- */
/* Opaque host objects. */
typedef struct edl_table edl_table;   /* a 1-D or 2-D map, host-owned */

typedef enum { EDL_LOG_DEBUG = 0, EDL_LOG_INFO, EDL_LOG_WARNING, EDL_LOG_ERROR } edl_log_level;

/* The extent of a loaded table: axis ranges and the range of its values
 * (ABI 1.1).  For a 1-D table y_min = y_max = 0. */
typedef struct {
    int dims;             /* 1 or 2 */
    double x_min, x_max;  /* first axis (the rows) */
    double y_min, y_max;  /* second axis (the header cells), 2-D only */
    double z_min, z_max;  /* values */
} edl_table_extent;

/* Properties of the model's gas medium at (T, X); X of length EDL_NSPECIES. */
typedef struct {
    double h;  /* J/kg */
    double cp; /* J/(kg K) */
    double R;  /* J/(kg K) */
} edl_gas_props;

struct edl_host {
    uint32_t struct_size;    /* grows only at its end; check before using a new field */
    uint32_t abi_major, abi_minor;

    /* Log a message attributed to the calling instance (host adds its name). */
    void (*log)(void *host_ctx, edl_log_level level, const char *fmt, ...)
#if defined(__GNUC__)
        __attribute__((format(printf, 3, 4)))
#endif
        ;
    /* Medium of the model: properties, T from h, and entropy s(T, p, X)
     * [J/(kg K)] including the ideal mixing term.  Thread-safe, no allocation. */
    void (*gas_props)(void *host_ctx, double T, const double *X, edl_gas_props *out);
    double (*gas_T_from_h)(void *host_ctx, double h, const double *X, double T_guess);
    double (*gas_s)(void *host_ctx, double T, double p, const double *X);

    /* Tables: load a CSV map (path already resolved); the host owns the
     * table and frees it with the model.  NULL on error (already logged with
     * file:line).  Evaluation is thread-safe and allocation-free. */
    edl_table *(*table_load)(void *host_ctx, const char *path);
    int (*table_dims)(const edl_table *t); /* 1 or 2 */
    double (*table_eval1)(const edl_table *t, double x);
    double (*table_eval2)(const edl_table *t, double x, double y);

    /* Memory for what an instance keeps beyond instance_size (free with
     * host->free in teardown). */
    void *(*alloc)(size_t n);
    void (*free)(void *p);

    /* ABI 1.1: axis and value ranges of a table (e.g. to report leaving a
     * map or to refuse values outside physical bounds).  Thread-safe. */
    void (*table_extent)(const edl_table *t, edl_table_extent *out);

    /* ABI 1.2: temperature with h(T, X) - R(X) T = u [J/kg] (a volume's
     * specific internal energy), the properties there into *props (may be
     * NULL); T_guess <= 0: 600 K.  Converged to rounding, a function of
     * (u, X) only.  Thread-safe, no allocation. */
    double (*gas_T_from_u)(void *host_ctx, double u, const double *X, double T_guess, edl_gas_props *props);

    /* ABI 1.3: the end temperature [K] of an isentropic change of state at
     * fixed X from T_1 by the pressure ratio pi = p_2/p_1, i.e. s(T, p_2, X) =
     * s(T_1, p_1, X) (compressor and turbine efficiencies are against it),
     * the properties there into *props (may be NULL).  Converged to
     * rounding; NaN when T_1 or pi is not positive.  Thread-safe, no
     * allocation. */
    double (*gas_T_isentropic)(void *host_ctx, double T_1, double pi, const double *X, edl_gas_props *props);

    /* ABI 1.4: 1 when output `index` of the calling instance is read at the
     * evaluation in progress, 0 when nothing reads it there.  The solvers'
     * evaluations read only the outputs wired to another component's input;
     * the evaluations that report (output rows, edl_sim_outputs) read every
     * output.  compute_outputs() may leave an output that is not wanted
     * unwritten and skip what only it needs (a machine's outlet temperature:
     * a T(h) inversion a call); the output then keeps its last value until
     * an evaluation wants it.  Anything else a result depends on must still
     * be computed.  Call from compute_outputs() or compute_derivatives()
     * only; no allocation, O(1).  (Like FMI, where only the variables the
     * importer gets are computed.) */
    int (*output_wanted)(void *host_ctx, uint32_t index);
};

/* ---- extension org.edl.dependencies/1 ---------------------------------
 * What each result of a component is computed from, finer than
 * EDL_FEEDTHROUGH (FMI 3's ModelStructure, at port level).  The host builds
 * the Jacobian's sparsity pattern from it: a cylinder block whose intake
 * flow reads the intake port and the crank but not the exhaust port keeps
 * the exhaust manifold's states out of the intake manifold's rows.  It also
 * orders the evaluation: a component's outputs() runs after the writers of
 * only those ports and inputs its outputs-phase results read, so an input
 * read in derivatives() alone (a controller's integrator on a measurement)
 * closes no algebraic cycle.
 * A result is one of
 *   EDL_RESULT_PORT        port `index`: the flow a FLOW port writes, the
 *                          potential a NODE port writes;
 *   EDL_RESULT_OUTPUT      output `index`;
 *   EDL_RESULT_DERIVATIVE  the derivative of state `index`;
 * and it reads
 *   ports   bit p: port p — a FLOW port's potential; a NODE port's summed
 *           flow (derivatives only: outputs() sees no summed flows);
 *   inputs  bit i: input i;
 *   states  bit k: the component's own state k.
 * EDL_DEP_ALL in a mask reads every one (also the only meaning of a mask
 * for a component with more than 64 ports, inputs or states).  A result
 * that is not listed, and every result of a component without the
 * extension, reads all its component's ports, inputs and states (a
 * component without EDL_FEEDTHROUGH: its states only, for what outputs()
 * writes).  Declaring too little gives the solver a wrong Jacobian, and
 * outputs() values read before they are written: the host's tests compare
 * declarations with finite differences.  The returned
 * table is static and immutable; it may be read from any thread. */
#define EDL_EXT_DEPENDENCIES "org.edl.dependencies/1"
#define EDL_DEP_ALL UINT64_MAX
typedef enum { EDL_RESULT_PORT = 0, EDL_RESULT_OUTPUT = 1, EDL_RESULT_DERIVATIVE = 2 } edl_result_kind;
typedef struct {
    edl_result_kind kind;
    uint32_t index;
    uint64_t ports, inputs, states;
} edl_dependency;
typedef struct {
    uint32_t count;
    const edl_dependency *deps;
} edl_dependencies;

/* ---- the one exported symbol ------------------------------------------ */
typedef struct {
    uint32_t abi_major;      /* EDL_ABI_MAJOR at build time */
    uint32_t abi_minor;      /* EDL_ABI_MINOR at build time */
    uint32_t struct_size;    /* sizeof(edl_plugin_entry_t) at build time */
    const char *plugin_name; /* e.g. "volume" */
    uint32_t (*component_count)(void);
    const edl_component_desc *(*component_get)(uint32_t index);
} edl_plugin_entry_t;

#define EDL_PLUGIN_ENTRY_SYMBOL "edl_plugin_entry"

#if defined(__GNUC__)
#define EDL_EXPORT __attribute__((visibility("default")))
#else
#define EDL_EXPORT
#endif

/* Convenience for a plugin holding a static array of descriptors. */
#define EDL_DECLARE_PLUGIN(NAME, DESC_ARRAY)                                        \
    static uint32_t edl__count(void) {                                              \
        return (uint32_t)(sizeof(DESC_ARRAY) / sizeof(DESC_ARRAY[0]));              \
    }                                                                               \
    static const edl_component_desc *edl__get(uint32_t i) {                         \
        return i < edl__count() ? DESC_ARRAY[i] : NULL;                             \
    }                                                                               \
    EDL_EXPORT const edl_plugin_entry_t edl_plugin_entry = {                        \
        EDL_ABI_MAJOR, EDL_ABI_MINOR, sizeof(edl_plugin_entry_t), NAME,             \
        edl__count, edl__get}

#define EDL_COUNT(a) ((uint32_t)(sizeof(a) / sizeof((a)[0])))

/* Convenience: FN, a get_extension offering the static edl_dependency array
 * DEPS as org.edl.dependencies/1 (and no other extension).  EDL_BIT(k) is
 * mask bit k. */
#define EDL_BIT(k) (UINT64_C(1) << (k))
static inline int edl_extension_is(const char *id, const char *want) {
    while (*id && *id == *want) { id++; want++; }
    return *id == *want;
}
#define EDL_DECLARE_DEPENDENCIES(FN, DEPS)                                         \
    static const edl_dependencies FN##_table = {EDL_COUNT(DEPS), DEPS};            \
    static const void *FN(const char *id) {                                       \
        return edl_extension_is(id, EDL_EXT_DEPENDENCIES) ? (const void *)&FN##_table : NULL; \
    }

#ifdef __cplusplus
}
#endif
#endif /* EDL_PLUGIN_H */
