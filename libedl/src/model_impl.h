/* model_impl.h — the parsed model, shared by model.c and sim.c. */
#ifndef EDL_MODEL_IMPL_H
#define EDL_MODEL_IMPL_H

#include "edl/model.h"
#include "internal.h"

typedef struct {
    char *name;
    const edl_component_desc *d;
    int line;
    double *real;   /* nparams */
    char **str;     /* nparams; resolved paths for FILE parameters */
} model_comp;

/* An endpoint of a connection: component and index of a port, output or
 * input (by what the node connects). */
typedef struct { int comp, index, line; } model_end;

typedef enum { NODE_GAS, NODE_SHAFT, NODE_HEAT, NODE_SIGNAL } node_kind;

/* A connection.  Physical: ends[0] is the NODE port, the rest FLOW ports.
 * Signal: ends[0] is the output (index into outputs), the rest inputs. */
typedef struct {
    node_kind kind;
    int n;
    model_end *ends;
    int line;
} model_node;

typedef struct {
    char *name;
    int n;
    model_end *to;   /* component inputs fed */
    int has_def;
    double def;      /* in the input's own unit (before scale/offset) */
    double scale, offset; /* value seen by the components: scale*u + offset */
    int has_range;
    double lo, hi;   /* valid range of the cycle values (input's own unit) */
    int range_line;
    int hold;        /* interpolation: hold (the row's value until the next row) */
    int line;
} model_input;

typedef enum { REF_OUTPUT, REF_STATE, REF_INPUT } ref_kind;

typedef struct {
    char *name;
    int comp, index;
    ref_kind kind;
    int line;
    char *target;    /* "component.symbol" */
} model_output;

typedef struct { int comp, state; double value; } model_initial;

struct edl_model {
    char *name, *file, *base_dir;
    const edl_registry *reg;
    edl_medium *medium;
    edl_medium_kind medium_kind;
    char *thermo_path;
    int thermo_given;         /* 'thermo:' was in the file (else the shipped data) */
    model_comp *comps; int ncomps;
    model_node *nodes; int nnodes;
    model_input *inputs; int ninputs;
    model_output *outputs; int noutputs;
    model_initial *initial; int ninitial;
};

#endif
