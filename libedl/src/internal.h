/* internal.h — definitions shared by the core's own files (not installed). */
#ifndef EDL_INTERNAL_H
#define EDL_INTERNAL_H

#include "edl/plugin.h"
#include "edl/log.h"
#include "edl/media.h"
#include "edl/table.h"

/* edl_medium_T_from_u with h, cp and R at that T into *props (may be NULL):
 * NASA7 from the mixture polynomial the iterates were on (the piece between
 * T_mid values that holds T), the one edl_medium_props evaluates (the same
 * to the bit); LINEAR_CP as edl_medium_props.
 * The host's gas_T_from_u. */
double edl__medium_T_from_u_props(const edl_medium *m, double u, const double *X, double T_guess,
                                  edl_gas_props *props);

/* What the host knows of the caller of a host-table function: one per
 * component instance, passed to setup() as host_ctx. */
typedef struct {
    const char *inst_name;   /* component name in the model (or the id) */
    const char *file;        /* model file for messages (may be NULL) */
    int line;                /* line of the component in the model file */
    edl_log *log;
    const edl_medium *medium;
    const edl_component_desc *desc;   /* for naming the parameter of a failed map */
    const char *const *str;           /* the instance's STRING parameter values */
    edl_table **tables;      /* tables loaded by this instance (owned) */
    int ntables, cap_tables;
    /* output_wanted: per output 1 when another component's input reads it
     * (NULL: every output is read, as in the test harness), and the
     * simulation's flag raised while every output is read (reporting) */
    const unsigned char *read_by_inputs;
    const int *reporting;
} edl_hostctx;

extern const edl_host_t edl_host_table;

void edl_hostctx_init(edl_hostctx *c, const char *name, const char *file, int line,
                      edl_log *log, const edl_medium *medium);
void edl_hostctx_release(edl_hostctx *c);

/* One component instance as the core runs it. */
typedef struct {
    const edl_component_desc *d;
    void *self;              /* instance_size bytes, zeroed */
    edl_hostctx hctx;
    int set_up;              /* setup() was called (teardown is due) */
} edl_instance;

/* Allocate self, call setup(); on failure teardown is called and -1 returned. */
int edl_instance_setup(edl_instance *in, const edl_component_desc *d, const char *name,
                       const char *file, int line, edl_log *log, const edl_medium *medium,
                       const double *real, const char *const *str);
void edl_instance_release(edl_instance *in);

/* Sizes of the port buffers by kind. */
size_t edl_port_state_size(edl_port_kind k);
size_t edl_port_flow_size(edl_port_kind k);

/* Where shipped data lives: <libdir>/../../data (build tree) or
 * <libdir>/../share/edl (install tree); EDL_DATA_DIR overrides.  Returns a
 * static string, "" if not found. */
const char *edl_data_dir(void);
/* Directory of the loaded libedl.so (static string). */
const char *edl_lib_dir(void);

char *edl_strdup(const char *s);
/* Join dir and a relative path (absolute paths returned as copies). */
char *edl_path_join(const char *dir, const char *rel);
/* Parameter index by symbol, -1 if absent (likewise ports, states, inputs, outputs). */
int edl_desc_param(const edl_component_desc *d, const char *sym);
int edl_desc_port(const edl_component_desc *d, const char *sym);
int edl_desc_state(const edl_component_desc *d, const char *sym);
int edl_desc_input(const edl_component_desc *d, const char *sym);
int edl_desc_output(const edl_component_desc *d, const char *sym);

#endif
