/* edl-inspect — what the plugins and models declare, as JSON.
 *   edl-inspect --list            component ids, one per line, with their plugin file
 *   edl-inspect [--all | ID ...]  descriptors as JSON (the components' documentation)
 *   edl-inspect MODEL.yaml        a model: components, states, inputs, outputs, sparsity
 * Exit 0, or 1 when an id or model is unknown/bad. */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "tool.h"

static json_t *num(double v) { return isfinite(v) ? json_real(v) : json_null(); }
static json_t *str(const char *s) { return s ? json_string(s) : json_null(); }

/* The symbols of a mask's set bits ("*" for EDL_DEP_ALL). */
static json_t *mask_json(uint64_t mask, uint32_t n, const char *(*sym)(const edl_component_desc *, uint32_t),
                         const edl_component_desc *d) {
    json_t *a = json_array();
    if (mask == EDL_DEP_ALL && n) json_array_append_new(a, json_string("*"));
    else
        for (uint32_t k = 0; k < n && k < 64; k++)
            if ((mask >> k) & 1u) json_array_append_new(a, json_string(sym(d, k)));
    return a;
}
static const char *port_sym(const edl_component_desc *d, uint32_t k) { return d->ports[k].symbol; }
static const char *input_sym(const edl_component_desc *d, uint32_t k) { return d->inputs[k].symbol; }
static const char *state_sym(const edl_component_desc *d, uint32_t k) { return d->states[k].symbol; }
static const char *output_sym(const edl_component_desc *d, uint32_t k) { return d->outputs[k].symbol; }

/* org.edl.dependencies/1 when the component offers it: what each result reads. */
static json_t *dependencies_json(const edl_component_desc *d) {
    const edl_dependencies *x = d->get_extension ? d->get_extension(EDL_EXT_DEPENDENCIES) : NULL;
    if (!x) return NULL;
    static const char *kinds[] = {"port", "output", "derivative"};
    json_t *a = json_array();
    for (uint32_t i = 0; i < x->count; i++) {
        const edl_dependency *e = &x->deps[i];
        uint32_t lim = e->kind == EDL_RESULT_PORT ? d->nports : e->kind == EDL_RESULT_OUTPUT ? d->noutputs : d->nstates;
        if ((unsigned)e->kind > EDL_RESULT_DERIVATIVE || e->index >= lim) continue;
        const char *name = e->kind == EDL_RESULT_PORT ? port_sym(d, e->index)
                         : e->kind == EDL_RESULT_OUTPUT ? output_sym(d, e->index) : state_sym(d, e->index);
        json_array_append_new(a, json_pack("{s:s, s:s, s:o, s:o, s:o}", "kind", kinds[e->kind], "result", name,
                                           "ports", mask_json(e->ports, d->nports, port_sym, d),
                                           "inputs", mask_json(e->inputs, d->ninputs, input_sym, d),
                                           "states", mask_json(e->states, d->nstates, state_sym, d)));
    }
    return a;
}

static json_t *desc_json(const edl_component_desc *d, const char *source) {
    static const char *kinds[] = {"gas", "shaft", "heat"}, *roles[] = {"node", "flow"};
    json_t *o = json_object();
    json_object_set_new(o, "id", str(d->id));
    json_object_set_new(o, "version", str(d->version));
    json_object_set_new(o, "description", str(d->description));
    json_object_set_new(o, "feedthrough", json_boolean(d->flags & EDL_FEEDTHROUGH));
    if (source) json_object_set_new(o, "plugin_file", str(source));
    json_t *a = json_array();
    for (uint32_t i = 0; i < d->nports; i++)
        json_array_append_new(a, json_pack("{s:s, s:s, s:s, s:b, s:o}", "symbol", d->ports[i].symbol,
                                           "kind", kinds[d->ports[i].kind], "role", roles[d->ports[i].role],
                                           "optional", (d->ports[i].flags & EDL_PORT_OPTIONAL) != 0,
                                           "description", str(d->ports[i].description)));
    json_object_set_new(o, "ports", a);
    a = json_array();
    for (uint32_t i = 0; i < d->nparams; i++) {
        const edl_param_desc *p = &d->params[i];
        json_t *q = json_pack("{s:s, s:s, s:s}", "symbol", p->symbol, "unit", p->unit, "type",
                              p->type == EDL_PARAM_REAL ? "real" : (p->flags & EDL_PARAM_FILE) ? "file" : "string");
        if (p->type == EDL_PARAM_REAL) {
            json_object_set_new(q, "default", num(p->def));
            json_object_set_new(q, "min", num(p->min));
            json_object_set_new(q, "max", num(p->max));
        } else json_object_set_new(q, "default", str(p->def_string));
        json_object_set_new(q, "description", str(p->description));
        json_array_append_new(a, q);
    }
    json_object_set_new(o, "parameters", a);
    a = json_array();
    for (uint32_t i = 0; i < d->nstates; i++)
        json_array_append_new(a, json_pack("{s:s, s:s, s:o, s:b, s:b, s:b, s:o}", "symbol", d->states[i].symbol, "unit",
                                           d->states[i].unit, "nominal", num(d->states[i].nominal), "positive",
                                           (d->states[i].flags & EDL_STATE_POSITIVE) != 0, "accumulator",
                                           (d->states[i].flags & EDL_STATE_ACCUMULATOR) != 0, "trace",
                                           (d->states[i].flags & EDL_STATE_TRACE) != 0, "description",
                                           str(d->states[i].description)));
    json_object_set_new(o, "states", a);
    for (int io = 0; io < 2; io++) {
        uint32_t n = io ? d->noutputs : d->ninputs;
        const edl_signal_desc *sd = io ? d->outputs : d->inputs;
        a = json_array();
        for (uint32_t i = 0; i < n; i++) {
            json_t *q = json_pack("{s:s, s:s, s:o}", "symbol", sd[i].symbol, "unit", sd[i].unit, "description",
                                  str(sd[i].description));
            if (!io) json_object_set_new(q, "default", num(sd[i].def));
            json_array_append_new(a, q);
        }
        json_object_set_new(o, io ? "outputs" : "inputs", a);
    }
    json_t *deps = dependencies_json(d);
    if (deps) json_object_set_new(o, "dependencies", deps);
    return o;
}

static int is_model(const char *a) {
    size_t n = strlen(a);
    return (n > 5 && !strcmp(a + n - 5, ".yaml")) || (n > 4 && !strcmp(a + n - 4, ".yml"));
}

static int inspect_model(const char *path, edl_registry *reg) {
    edl_model *m = edl_model_load(path, reg, &tool_log);
    if (!m) return 1;
    edl_sim_options o;
    edl_sim_options_default(&o);
    edl_sim *s = edl_sim_create(m, &o, &tool_log);
    if (!s) { edl_model_free(m); return 1; }
    json_t *root = json_object(), *a = json_array();
    json_object_set_new(root, "model", str(edl_model_name(m)));
    for (int i = 0; i < edl_model_ncomponents(m); i++)
        json_array_append_new(a, json_pack("{s:s, s:s}", "name", edl_model_component_name(m, i), "plugin",
                                           edl_model_component_desc(m, i)->id));
    json_object_set_new(root, "components", a);
    a = json_array();
    for (int i = 0; i < edl_sim_nstates(s); i++)
        json_array_append_new(a, json_pack("{s:s, s:o, s:o}", "name", edl_sim_state_name(s, i), "initial",
                                           num(edl_sim_states(s)[i]), "nominal", num(edl_sim_nominal(s)[i])));
    json_object_set_new(root, "states", a);
    a = json_array();
    for (int i = 0; i < edl_model_ninputs(m); i++) {
        double v;
        json_t *q = json_pack("{s:s}", "name", edl_model_input_name(m, i));
        if (edl_model_input_default(m, i, &v)) json_object_set_new(q, "default", num(v));
        json_array_append_new(a, q);
    }
    json_object_set_new(root, "inputs", a);
    a = json_array();
    for (int i = 0; i < edl_model_noutputs(m); i++) json_array_append_new(a, json_string(edl_model_output_name(m, i)));
    json_object_set_new(root, "outputs", a);
    const int *cp, *ri;
    int nnz = edl_sim_pattern(s, &cp, &ri);
    json_object_set_new(root, "jacobian", json_pack("{s:i, s:i, s:i}", "nstates", edl_sim_nstates(s), "nnz", nnz,
                                                    "colors", edl_sim_ncolors(s)));
    json_dumpf(root, stdout, JSON_INDENT(2));
    putchar('\n');
    json_decref(root);
    edl_sim_free(s);
    edl_model_free(m);
    return 0;
}

int main(int argc, char **argv) {
    edl_registry *reg = tool_registry();
    int rc = 0;
    if (argc >= 2 && !strcmp(argv[1], "--list")) {
        for (int i = 0; i < edl_registry_count(reg); i++)
            printf("%-32s %s\n", edl_registry_get(reg, i)->id, edl_registry_source(reg, i));
        for (int i = 0; i < edl_registry_refused_count(reg); i++) printf("# %s\n", edl_registry_refused(reg, i));
    } else if (argc >= 2 && is_model(argv[1])) {
        rc = inspect_model(argv[1], reg);
    } else {
        json_t *a = json_array();
        for (int i = 0; i < edl_registry_count(reg); i++) {
            const edl_component_desc *d = edl_registry_get(reg, i);
            int want = argc < 2 || !strcmp(argv[1], "--all");
            for (int k = 1; k < argc && !want; k++) want = !strcmp(argv[k], d->id);
            if (want) json_array_append_new(a, desc_json(d, edl_registry_source(reg, i)));
        }
        for (int k = 1; k < argc; k++)
            if (strcmp(argv[k], "--all") && !edl_registry_find(reg, argv[k])) {
                tool_fail("edl-inspect", "unknown component '%s' (edl-inspect --list shows them)", argv[k]);
                rc = 1;
            }
        json_dumpf(a, stdout, JSON_INDENT(2));
        putchar('\n');
        json_decref(a);
    }
    edl_registry_free(reg);
    return rc;
}
