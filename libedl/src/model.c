/* model.c — reading, checking and writing model files (docs/model-file.md). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <yaml.h>
#include "model_impl.h"

typedef struct {
    yaml_document_t doc;
    const char *file;
    edl_log *log;
    int errors;
} ctx_t;

#define ERR(c, line, ...)                                                        \
    do {                                                                         \
        char m_[900];                                                            \
        snprintf(m_, sizeof m_, __VA_ARGS__);                                    \
        edl_logf((c)->log, EDL_LOG_ERROR, "%s:%d: %s", (c)->file, (line), m_);   \
        (c)->errors++;                                                           \
    } while (0)

static yaml_node_t *node(ctx_t *c, int id) { return yaml_document_get_node(&c->doc, id); }
static int line_of(const yaml_node_t *n) { return n ? (int)n->start_mark.line + 1 : 0; }
static const char *scalar(const yaml_node_t *n) {
    return n && n->type == YAML_SCALAR_NODE ? (const char *)n->data.scalar.value : NULL;
}

static int parse_real(const char *s, double *v) {
    if (!s || !*s) return -1;
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    while (*end == ' ') end++;
    return (*end || errno == ERANGE || !isfinite(*v)) ? -1 : 0;
}

/* "comp.symbol" -> component index and the symbol part. */
static int split_ref(const edl_model *m, const char *ref, const char **sym) {
    const char *dot = strrchr(ref, '.');
    if (!dot) return -1;
    size_t n = (size_t)(dot - ref);
    for (int i = 0; i < m->ncomps; i++)
        if (strlen(m->comps[i].name) == n && strncmp(m->comps[i].name, ref, n) == 0) {
            *sym = dot + 1;
            return i;
        }
    return -2;
}

static void free_model_parts(edl_model *m) {
    for (int i = 0; i < m->ncomps; i++) {
        model_comp *k = &m->comps[i];
        if (k->d)
            for (uint32_t j = 0; j < k->d->nparams; j++) free(k->str[j]);
        free(k->name); free(k->real); free(k->str);
    }
    free(m->comps);
    for (int i = 0; i < m->nnodes; i++) free(m->nodes[i].ends);
    free(m->nodes);
    for (int i = 0; i < m->ninputs; i++) { free(m->inputs[i].name); free(m->inputs[i].to); }
    free(m->inputs);
    for (int i = 0; i < m->noutputs; i++) { free(m->outputs[i].name); free(m->outputs[i].target); }
    free(m->outputs);
    free(m->initial);
}

void edl_model_free(edl_model *m) {
    if (!m) return;
    free_model_parts(m);
    edl_medium_free(m->medium);
    free(m->name); free(m->file); free(m->base_dir); free(m->thermo_path);
    free(m);
}

static int set_param_value(ctx_t *c, edl_model *m, model_comp *k, const char *sym,
                           yaml_node_t *v) {
    int line = line_of(v);
    int pi = edl_desc_param(k->d, sym);
    if (pi < 0) {
        ERR(c, line, "component '%s' (%s) has no parameter '%s'", k->name, k->d->id, sym);
        return -1;
    }
    const edl_param_desc *p = &k->d->params[pi];
    const char *s = scalar(v);
    if (!s) {
        ERR(c, line, "parameter '%s.%s': expected a scalar value", k->name, sym);
        return -1;
    }
    if (p->type == EDL_PARAM_REAL) {
        double x;
        if (parse_real(s, &x)) {
            ERR(c, line, "parameter '%s.%s': expected a number [%s], got '%s'", k->name, sym,
                p->unit, s);
            return -1;
        }
        if (!(x >= p->min && x <= p->max)) {
            ERR(c, line, "parameter '%s.%s' = %g %s outside its range [%g, %g]", k->name, sym, x,
                p->unit, p->min, p->max);
            return -1;
        }
        k->real[pi] = x;
    } else {
        free(k->str[pi]);
        k->str[pi] = (p->flags & EDL_PARAM_FILE) ? edl_path_join(m->base_dir, s) : edl_strdup(s);
    }
    return 0;
}

static void parse_components(ctx_t *c, edl_model *m, yaml_node_t *map) {
    if (!map || map->type != YAML_MAPPING_NODE) {
        ERR(c, line_of(map), "'components' must be a mapping of name -> {plugin: ID, parameters}");
        return;
    }
    int n = (int)(map->data.mapping.pairs.top - map->data.mapping.pairs.start);
    m->comps = calloc((size_t)(n ? n : 1), sizeof *m->comps);
    for (yaml_node_pair_t *pr = map->data.mapping.pairs.start; pr < map->data.mapping.pairs.top; pr++) {
        yaml_node_t *kn = node(c, pr->key), *vn = node(c, pr->value);
        const char *name = scalar(kn);
        if (!name || strchr(name, '.')) {
            ERR(c, line_of(kn), "component name must be a plain word without '.'");
            continue;
        }
        for (int i = 0; i < m->ncomps; i++)
            if (strcmp(m->comps[i].name, name) == 0) ERR(c, line_of(kn), "component '%s' defined twice", name);
        if (!vn || vn->type != YAML_MAPPING_NODE) {
            ERR(c, line_of(vn), "component '%s': expected a mapping with 'plugin: ID'", name);
            continue;
        }
        const char *id = NULL;
        for (yaml_node_pair_t *q = vn->data.mapping.pairs.start; q < vn->data.mapping.pairs.top; q++)
            if (scalar(node(c, q->key)) && strcmp(scalar(node(c, q->key)), "plugin") == 0)
                id = scalar(node(c, q->value));
        if (!id) {
            ERR(c, line_of(vn), "component '%s': missing 'plugin: ID'", name);
            continue;
        }
        const edl_component_desc *d = edl_registry_find(m->reg, id);
        if (!d) {
            ERR(c, line_of(vn), "component '%s': unknown plugin '%s' (see edl-inspect --list)", name, id);
            continue;
        }
        model_comp *k = &m->comps[m->ncomps++];
        k->name = edl_strdup(name);
        k->d = d;
        k->line = line_of(kn);
        size_t np = d->nparams ? d->nparams : 1;
        k->real = calloc(np, sizeof *k->real);
        k->str = calloc(np, sizeof *k->str);
        for (uint32_t j = 0; j < d->nparams; j++) {
            if (d->params[j].type == EDL_PARAM_REAL) k->real[j] = d->params[j].def;
            else if (d->params[j].def_string)
                k->str[j] = (d->params[j].flags & EDL_PARAM_FILE)
                                ? edl_path_join(m->base_dir, d->params[j].def_string)
                                : edl_strdup(d->params[j].def_string);
        }
        for (yaml_node_pair_t *q = vn->data.mapping.pairs.start; q < vn->data.mapping.pairs.top; q++) {
            const char *sym = scalar(node(c, q->key));
            if (!sym) { ERR(c, line_of(node(c, q->key)), "expected a parameter name"); continue; }
            for (yaml_node_pair_t *e = vn->data.mapping.pairs.start; e < q; e++)
                if (scalar(node(c, e->key)) && strcmp(scalar(node(c, e->key)), sym) == 0)
                    ERR(c, line_of(node(c, q->key)), "component '%s': '%s' given twice (first on line %d)", name,
                        sym, line_of(node(c, e->key)));
            if (strcmp(sym, "plugin") == 0) continue;
            set_param_value(c, m, k, sym, node(c, q->value));
        }
        for (uint32_t j = 0; j < d->nparams; j++)
            if (d->params[j].type == EDL_PARAM_STRING && !k->str[j])
                ERR(c, k->line, "component '%s': parameter '%s' (%s) needs a value", name,
                    d->params[j].symbol, d->params[j].description ? d->params[j].description : "");
    }
}

/* Resolves "comp.sym" in a connection to an endpoint; what: 0 port, 1 output, 2 input. */
static int resolve_end(ctx_t *c, edl_model *m, const char *ref, int line, model_end *e, int *what) {
    const char *sym;
    int ci = ref ? split_ref(m, ref, &sym) : -1;
    if (ci == -1) { ERR(c, line, "expected 'component.port', got '%s'", ref ? ref : "?"); return -1; }
    if (ci == -2) { ERR(c, line, "unknown component in '%s'", ref); return -1; }
    const edl_component_desc *d = m->comps[ci].d;
    e->comp = ci;
    e->line = line;
    if ((e->index = edl_desc_port(d, sym)) >= 0) { *what = 0; return 0; }
    if ((e->index = edl_desc_output(d, sym)) >= 0) { *what = 1; return 0; }
    if ((e->index = edl_desc_input(d, sym)) >= 0) { *what = 2; return 0; }
    ERR(c, line, "component '%s' (%s) has no port, output or input '%s'", m->comps[ci].name, d->id, sym);
    return -1;
}

static void parse_connections(ctx_t *c, edl_model *m, yaml_node_t *seq) {
    if (!seq || seq->type != YAML_SEQUENCE_NODE) {
        ERR(c, line_of(seq), "'connections' must be a list of [a.port, b.port, ...]");
        return;
    }
    int n = (int)(seq->data.sequence.items.top - seq->data.sequence.items.start);
    m->nodes = calloc((size_t)(n ? n : 1), sizeof *m->nodes);
    for (yaml_node_item_t *it = seq->data.sequence.items.start; it < seq->data.sequence.items.top; it++) {
        yaml_node_t *ln = node(c, *it);
        int line = line_of(ln);
        if (!ln || ln->type != YAML_SEQUENCE_NODE) { ERR(c, line, "a connection is a list [a.port, b.port, ...]"); continue; }
        int k = (int)(ln->data.sequence.items.top - ln->data.sequence.items.start);
        if (k < 2) { ERR(c, line, "a connection joins at least two ports"); continue; }
        model_end *ends = calloc((size_t)k, sizeof *ends);
        int *what = calloc((size_t)k, sizeof *what);
        int bad = 0;
        for (int j = 0; j < k; j++)
            bad |= resolve_end(c, m, scalar(node(c, ln->data.sequence.items.start[j])),
                               line_of(node(c, ln->data.sequence.items.start[j])), &ends[j], &what[j]);
        model_node nd = {NODE_GAS, k, ends, line};
        if (!bad) {
            if (what[0] != 0) {
                /* signal connection: one output then inputs (order free) */
                int out = -1;
                for (int j = 0; j < k; j++) {
                    if (what[j] == 1) { if (out >= 0) { ERR(c, line, "signal connection with two outputs"); bad = 1; } out = j; }
                    else if (what[j] == 0) { ERR(c, line, "cannot connect a port with a signal"); bad = 1; }
                }
                if (out < 0 && !bad) { ERR(c, line, "signal connection without an output to feed it"); bad = 1; }
                if (!bad) {
                    model_end t = ends[0]; ends[0] = ends[out]; ends[out] = t;
                    nd.kind = NODE_SIGNAL;
                }
            } else {
                int nodeport = -1;
                edl_port_kind kind = m->comps[ends[0].comp].d->ports[ends[0].index].kind;
                for (int j = 0; j < k && !bad; j++) {
                    if (what[j] != 0) { ERR(c, line, "cannot connect a port with a signal"); bad = 1; break; }
                    const edl_port_desc *pd = &m->comps[ends[j].comp].d->ports[ends[j].index];
                    if (pd->kind != kind) { ERR(c, line, "ports of different kinds (gas/shaft/heat) in one connection"); bad = 1; }
                    if (pd->role == EDL_ROLE_NODE) {
                        if (nodeport >= 0) { ERR(c, line, "two NODE ports (volumes/inertias/walls) in one connection: put a flow component between them"); bad = 1; }
                        nodeport = j;
                    }
                }
                if (!bad && nodeport < 0) { ERR(c, line, "connection without a NODE port (a volume, inertia or wall holding the state)"); bad = 1; }
                if (!bad) {
                    model_end t = ends[0]; ends[0] = ends[nodeport]; ends[nodeport] = t;
                    nd.kind = kind == EDL_PORT_GAS ? NODE_GAS : kind == EDL_PORT_SHAFT ? NODE_SHAFT : NODE_HEAT;
                }
            }
        }
        free(what);
        if (bad) { free(ends); continue; }
        m->nodes[m->nnodes++] = nd;
    }
}

static void add_target(ctx_t *c, edl_model *m, model_input *in, const char *ref, int line) {
    model_end e;
    int what;
    if (resolve_end(c, m, ref, line, &e, &what)) return;
    if (what != 2) { ERR(c, line, "input '%s': '%s' is not a component input", in->name, ref); return; }
    in->to = realloc(in->to, (size_t)(in->n + 1) * sizeof *in->to);
    in->to[in->n++] = e;
}

static void parse_inputs(ctx_t *c, edl_model *m, yaml_node_t *map) {
    if (!map || map->type != YAML_MAPPING_NODE) { ERR(c, line_of(map), "'inputs' must be a mapping name -> target(s)"); return; }
    int n = (int)(map->data.mapping.pairs.top - map->data.mapping.pairs.start);
    m->inputs = calloc((size_t)(n ? n : 1), sizeof *m->inputs);
    for (yaml_node_pair_t *pr = map->data.mapping.pairs.start; pr < map->data.mapping.pairs.top; pr++) {
        yaml_node_t *kn = node(c, pr->key), *vn = node(c, pr->value);
        if (!scalar(kn)) { ERR(c, line_of(kn), "expected an input name"); continue; }
        model_input *in = &m->inputs[m->ninputs++];
        in->name = edl_strdup(scalar(kn));
        in->line = line_of(kn);
        in->scale = 1.0;
        if (strcmp(in->name, "time") == 0) ERR(c, in->line, "'time' cannot be an input name");
        if (scalar(vn)) add_target(c, m, in, scalar(vn), line_of(vn));
        else if (vn && vn->type == YAML_SEQUENCE_NODE) {
            for (yaml_node_item_t *it = vn->data.sequence.items.start; it < vn->data.sequence.items.top; it++)
                add_target(c, m, in, scalar(node(c, *it)), line_of(node(c, *it)));
        } else if (vn && vn->type == YAML_MAPPING_NODE) {
            for (yaml_node_pair_t *q = vn->data.mapping.pairs.start; q < vn->data.mapping.pairs.top; q++) {
                const char *key = scalar(node(c, q->key));
                yaml_node_t *v = node(c, q->value);
                if (key && strcmp(key, "to") == 0) {
                    if (scalar(v)) add_target(c, m, in, scalar(v), line_of(v));
                    else if (v->type == YAML_SEQUENCE_NODE)
                        for (yaml_node_item_t *it = v->data.sequence.items.start; it < v->data.sequence.items.top; it++)
                            add_target(c, m, in, scalar(node(c, *it)), line_of(node(c, *it)));
                } else if (key && strcmp(key, "default") == 0) {
                    if (parse_real(scalar(v), &in->def)) ERR(c, line_of(v), "input '%s': default must be a number", in->name);
                    else in->has_def = 1;
                } else if (key && (strcmp(key, "scale") == 0 || strcmp(key, "offset") == 0)) {
                    double x;
                    if (parse_real(scalar(v), &x))
                        ERR(c, line_of(v), "input '%s': %s must be a number", in->name, key);
                    else if (key[0] == 's') in->scale = x;
                    else in->offset = x;
                } else if (key && strcmp(key, "range") == 0) {
                    yaml_node_item_t *it = v->type == YAML_SEQUENCE_NODE ? v->data.sequence.items.start : NULL;
                    if (!it || v->data.sequence.items.top - it != 2 ||
                        parse_real(scalar(node(c, it[0])), &in->lo) ||
                        parse_real(scalar(node(c, it[1])), &in->hi) || !(in->lo <= in->hi))
                        ERR(c, line_of(v), "input '%s': range must be [min, max] with min <= max", in->name);
                    else { in->has_range = 1; in->range_line = line_of(v); }
                } else if (key && strcmp(key, "interpolation") == 0) {
                    const char *how = scalar(v);
                    if (how && strcmp(how, "hold") == 0) in->hold = 1;
                    else if (how && strcmp(how, "linear") == 0) in->hold = 0;
                    else ERR(c, line_of(v), "input '%s': interpolation must be 'linear' or 'hold'", in->name);
                } else if (key && strcmp(key, "unit") == 0) {
                    /* documentation only */
                } else ERR(c, line_of(node(c, q->key)), "input '%s': expected 'to', 'default', 'range', 'interpolation', 'scale', 'offset' or 'unit'", in->name);
            }
        } else ERR(c, line_of(vn), "input '%s': expected a target 'component.input'", in->name);
        if (in->n == 0) ERR(c, in->line, "input '%s' feeds nothing", in->name);
    }
}

static int resolve_ref(ctx_t *c, edl_model *m, const char *ref, int line, int *comp, int *idx,
                       ref_kind *kind) {
    const char *sym;
    int ci = ref ? split_ref(m, ref, &sym) : -1;
    if (ci < 0) { ERR(c, line, "expected 'component.symbol' naming an output, state or input, got '%s'", ref ? ref : "?"); return -1; }
    const edl_component_desc *d = m->comps[ci].d;
    *comp = ci;
    if ((*idx = edl_desc_output(d, sym)) >= 0) { *kind = REF_OUTPUT; return 0; }
    if ((*idx = edl_desc_state(d, sym)) >= 0) { *kind = REF_STATE; return 0; }
    if ((*idx = edl_desc_input(d, sym)) >= 0) { *kind = REF_INPUT; return 0; }
    ERR(c, line, "component '%s' (%s) has no output, state or input '%s'", m->comps[ci].name, d->id, sym);
    return -1;
}

static void parse_outputs(ctx_t *c, edl_model *m, yaml_node_t *map) {
    if (!map || map->type != YAML_MAPPING_NODE) { ERR(c, line_of(map), "'outputs' must be a mapping alias -> component.symbol"); return; }
    int n = (int)(map->data.mapping.pairs.top - map->data.mapping.pairs.start);
    m->outputs = calloc((size_t)(n ? n : 1), sizeof *m->outputs);
    for (yaml_node_pair_t *pr = map->data.mapping.pairs.start; pr < map->data.mapping.pairs.top; pr++) {
        yaml_node_t *kn = node(c, pr->key), *vn = node(c, pr->value);
        model_output o = {0};
        if (!scalar(kn)) { ERR(c, line_of(kn), "expected an output name"); continue; }
        if (resolve_ref(c, m, scalar(vn), line_of(vn), &o.comp, &o.index, &o.kind)) continue;
        for (int i = 0; i < m->noutputs; i++)
            if (strcmp(m->outputs[i].name, scalar(kn)) == 0) ERR(c, line_of(kn), "output '%s' defined twice", scalar(kn));
        o.name = edl_strdup(scalar(kn));
        o.line = line_of(kn);
        o.target = edl_strdup(scalar(vn));
        m->outputs[m->noutputs++] = o;
    }
}

static void parse_initial(ctx_t *c, edl_model *m, yaml_node_t *map) {
    if (!map || map->type != YAML_MAPPING_NODE) { ERR(c, line_of(map), "'initial' must be a mapping component.state -> value"); return; }
    for (yaml_node_pair_t *pr = map->data.mapping.pairs.start; pr < map->data.mapping.pairs.top; pr++) {
        yaml_node_t *kn = node(c, pr->key), *vn = node(c, pr->value);
        int comp, idx;
        ref_kind kind;
        double v;
        if (resolve_ref(c, m, scalar(kn), line_of(kn), &comp, &idx, &kind)) continue;
        const char *ref = scalar(kn) ? scalar(kn) : "?";
        if (kind != REF_STATE) { ERR(c, line_of(kn), "'%s' is not a state", ref); continue; }
        if (parse_real(scalar(vn), &v)) { ERR(c, line_of(vn), "initial value of '%s' must be a number", ref); continue; }
        m->initial = realloc(m->initial, (size_t)(m->ninitial + 1) * sizeof *m->initial);
        m->initial[m->ninitial++] = (model_initial){comp, idx, v};
    }
}

/* Every required port in exactly one connection; every input fed at most once. */
static void check_wiring(ctx_t *c, edl_model *m) {
    for (int ci = 0; ci < m->ncomps; ci++) {
        const edl_component_desc *d = m->comps[ci].d;
        for (uint32_t p = 0; p < d->nports; p++) {
            int count = 0;
            for (int i = 0; i < m->nnodes; i++)
                if (m->nodes[i].kind != NODE_SIGNAL)
                    for (int j = 0; j < m->nodes[i].n; j++)
                        count += m->nodes[i].ends[j].comp == ci && m->nodes[i].ends[j].index == (int)p;
            if (count > 1) ERR(c, m->comps[ci].line, "port '%s.%s' is in %d connections (join them in one list)", m->comps[ci].name, d->ports[p].symbol, count);
            if (count == 0 && !(d->ports[p].flags & EDL_PORT_OPTIONAL))
                ERR(c, m->comps[ci].line, "port '%s.%s' (%s) is not connected", m->comps[ci].name, d->ports[p].symbol,
                    d->ports[p].description ? d->ports[p].description : "required");
        }
        for (uint32_t u = 0; u < d->ninputs; u++) {
            int count = 0;
            for (int i = 0; i < m->nnodes; i++)
                if (m->nodes[i].kind == NODE_SIGNAL)
                    for (int j = 1; j < m->nodes[i].n; j++)
                        count += m->nodes[i].ends[j].comp == ci && m->nodes[i].ends[j].index == (int)u;
            for (int i = 0; i < m->ninputs; i++)
                for (int j = 0; j < m->inputs[i].n; j++)
                    count += m->inputs[i].to[j].comp == ci && m->inputs[i].to[j].index == (int)u;
            if (count > 1) ERR(c, m->comps[ci].line, "input '%s.%s' is fed %d times", m->comps[ci].name, d->inputs[u].symbol, count);
        }
    }
}

static char *dir_of(const char *path) {
    char *d = edl_strdup(path);
    char *s = strrchr(d, '/');
    if (s) *s = 0; else { free(d); d = edl_strdup("."); }
    return d;
}

edl_model *edl_model_parse(const char *text, size_t len, const char *name, const char *base_dir,
                           const edl_registry *reg, edl_log *log) {
    ctx_t c = {.file = name, .log = log};
    yaml_parser_t p;
    yaml_parser_initialize(&p);
    yaml_parser_set_input_string(&p, (const unsigned char *)text, len);
    if (!yaml_parser_load(&p, &c.doc)) {
        edl_logf(log, EDL_LOG_ERROR, "%s:%d: YAML: %s %s", name, (int)p.problem_mark.line + 1,
                 p.problem ? p.problem : "syntax error", p.context ? p.context : "");
        yaml_parser_delete(&p);
        return NULL;
    }
    yaml_parser_delete(&p);
    yaml_node_t *root = yaml_document_get_root_node(&c.doc);
    edl_model *m = calloc(1, sizeof *m);
    m->reg = reg;
    m->file = edl_strdup(name);
    m->base_dir = edl_strdup(base_dir ? base_dir : ".");
    const char *base = strrchr(name, '/') ? strrchr(name, '/') + 1 : name;
    m->name = edl_strdup(base);
    if (strrchr(m->name, '.')) *strrchr(m->name, '.') = 0;
    if (!root || root->type != YAML_MAPPING_NODE) {
        ERR(&c, 1, "a model file is a mapping with 'components', 'connections', 'inputs', 'outputs'");
    } else {
        yaml_node_t *sec[6] = {0};
        const char *keys[6] = {"components", "connections", "inputs", "outputs", "initial", NULL};
        for (yaml_node_pair_t *pr = root->data.mapping.pairs.start; pr < root->data.mapping.pairs.top; pr++) {
            const char *k = scalar(node(&c, pr->key));
            yaml_node_t *v = node(&c, pr->value);
            int found = 0;
            for (yaml_node_pair_t *e = root->data.mapping.pairs.start; e < pr; e++)
                if (k && scalar(node(&c, e->key)) && strcmp(scalar(node(&c, e->key)), k) == 0)
                    ERR(&c, line_of(node(&c, pr->key)), "section '%s' given twice (first on line %d)", k,
                        line_of(node(&c, e->key)));
            for (int i = 0; keys[i]; i++) if (k && strcmp(k, keys[i]) == 0) { sec[i] = v; found = 1; }
            if (found) continue;
            if (k && strcmp(k, "name") == 0 && scalar(v)) { free(m->name); m->name = edl_strdup(scalar(v)); }
            else if (k && strcmp(k, "medium") == 0 && scalar(v)) {
                if (strcmp(scalar(v), "nasa7") == 0) m->medium_kind = EDL_MEDIUM_NASA7;
                else if (strcmp(scalar(v), "linear_cp") == 0) m->medium_kind = EDL_MEDIUM_LINEAR_CP;
                else ERR(&c, line_of(v), "medium: expected 'nasa7' or 'linear_cp', got '%s'", scalar(v));
            } else if (k && strcmp(k, "thermo") == 0 && scalar(v)) {
                free(m->thermo_path);
                m->thermo_path = edl_path_join(m->base_dir, scalar(v));
                m->thermo_given = 1;
            }
            else if (k && strcmp(k, "description") == 0) { /* free text */ }
            else ERR(&c, line_of(node(&c, pr->key)), "unknown section '%s' (expected name, description, medium, thermo, components, connections, inputs, outputs, initial)", k ? k : "?");
        }
        if (!sec[0]) ERR(&c, 1, "no 'components' section");
        else parse_components(&c, m, sec[0]);
        if (c.errors == 0) {
            if (sec[1]) parse_connections(&c, m, sec[1]);
            if (sec[2]) parse_inputs(&c, m, sec[2]);
            if (sec[3]) parse_outputs(&c, m, sec[3]);
            if (sec[4]) parse_initial(&c, m, sec[4]);
            check_wiring(&c, m);
        }
    }
    yaml_document_delete(&c.doc);
    if (!c.errors) {
        if (!m->thermo_path) {
            const char *dd = edl_data_dir();
            if (!dd[0]) ERR(&c, 1, "cannot find the shipped thermo data (data/thermo/nasa7.csv); set 'thermo:' or EDL_DATA_DIR");
            else m->thermo_path = edl_path_join(dd, "thermo/nasa7.csv");
        }
        if (!c.errors) {
            edl_species_data *sd = edl_species_data_load(m->thermo_path, log);
            if (sd) m->medium = edl_medium_create(sd, m->medium_kind, log);
            edl_species_data_free(sd);
            if (!m->medium) c.errors++;
        }
    }
    if (c.errors) {
        edl_model_free(m);
        return NULL;
    }
    return m;
}

edl_model *edl_model_load(const char *path, const edl_registry *reg, edl_log *log) {
    FILE *f = fopen(path, "rb");
    if (!f) {
        edl_logf(log, EDL_LOG_ERROR, "%s: cannot open model file: %s", path, strerror(errno));
        return NULL;
    }
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)n + 1);
    size_t got = buf ? fread(buf, 1, (size_t)n, f) : 0;
    fclose(f);
    if (!buf || got != (size_t)n) {
        free(buf);
        edl_logf(log, EDL_LOG_ERROR, "%s: cannot read model file", path);
        return NULL;
    }
    buf[n] = 0;
    char *dir = dir_of(path);
    edl_model *m = edl_model_parse(buf, (size_t)n, path, dir, reg, log);
    free(dir);
    free(buf);
    return m;
}

/* ---- access ------------------------------------------------------------- */
const char *edl_model_name(const edl_model *m) { return m->name; }
const edl_medium *edl_model_medium(const edl_model *m) { return m->medium; }
int edl_model_ncomponents(const edl_model *m) { return m->ncomps; }
const char *edl_model_component_name(const edl_model *m, int i) { return m->comps[i].name; }
const edl_component_desc *edl_model_component_desc(const edl_model *m, int i) { return m->comps[i].d; }
int edl_model_find_component(const edl_model *m, const char *name) {
    for (int i = 0; i < m->ncomps; i++) if (strcmp(m->comps[i].name, name) == 0) return i;
    return -1;
}

static int find_param(const edl_model *m, const char *path, int *ci, int *pi) {
    const char *sym;
    *ci = split_ref(m, path, &sym);
    if (*ci < 0) return -1;
    *pi = edl_desc_param(m->comps[*ci].d, sym);
    return *pi < 0 ? -1 : 0;
}

int edl_model_set_param(edl_model *m, const char *path, double v) {
    int ci, pi;
    if (find_param(m, path, &ci, &pi) || m->comps[ci].d->params[pi].type != EDL_PARAM_REAL) return -1;
    const edl_param_desc *p = &m->comps[ci].d->params[pi];
    if (!(v >= p->min && v <= p->max)) return -1;
    m->comps[ci].real[pi] = v;
    return 0;
}

int edl_model_get_param(const edl_model *m, const char *path, double *v) {
    int ci, pi;
    if (find_param(m, path, &ci, &pi) || m->comps[ci].d->params[pi].type != EDL_PARAM_REAL) return -1;
    *v = m->comps[ci].real[pi];
    return 0;
}

int edl_model_set_string(edl_model *m, const char *path, const char *v) {
    int ci, pi;
    if (find_param(m, path, &ci, &pi) || m->comps[ci].d->params[pi].type != EDL_PARAM_STRING) return -1;
    free(m->comps[ci].str[pi]);
    m->comps[ci].str[pi] = (m->comps[ci].d->params[pi].flags & EDL_PARAM_FILE)
                               ? edl_path_join(m->base_dir, v) : edl_strdup(v);
    return 0;
}

const char *edl_model_get_string(const edl_model *m, const char *path) {
    int ci, pi;
    if (find_param(m, path, &ci, &pi) || m->comps[ci].d->params[pi].type != EDL_PARAM_STRING) return NULL;
    return m->comps[ci].str[pi];
}

int edl_model_ninputs(const edl_model *m) { return m->ninputs; }
const char *edl_model_input_name(const edl_model *m, int i) { return m->inputs[i].name; }
int edl_model_find_input(const edl_model *m, const char *name) {
    for (int i = 0; i < m->ninputs; i++) if (strcmp(m->inputs[i].name, name) == 0) return i;
    return -1;
}
int edl_model_input_default(const edl_model *m, int i, double *v) {
    if (m->inputs[i].has_def) *v = m->inputs[i].def;
    return m->inputs[i].has_def;
}
int edl_model_input_range(const edl_model *m, int i, double *lo, double *hi) {
    if (m->inputs[i].has_range) { *lo = m->inputs[i].lo; *hi = m->inputs[i].hi; }
    return m->inputs[i].has_range;
}
int edl_model_noutputs(const edl_model *m) { return m->noutputs; }
const char *edl_model_output_name(const edl_model *m, int i) { return m->outputs[i].name; }
int edl_model_find_output(const edl_model *m, const char *name) {
    for (int i = 0; i < m->noutputs; i++) if (strcmp(m->outputs[i].name, name) == 0) return i;
    return -1;
}

const char *edl_model_output_target(const edl_model *m, int i) { return m->outputs[i].target; }

const char *edl_model_output_unit(const edl_model *m, int i) {
    const model_output *o = &m->outputs[i];
    const edl_component_desc *d = m->comps[o->comp].d;
    return o->kind == REF_OUTPUT ? d->outputs[o->index].unit
         : o->kind == REF_STATE ? d->states[o->index].unit : d->inputs[o->index].unit;
}

int edl_model_set_initial(edl_model *m, const char *path, double v) {
    const char *sym;
    int ci = split_ref(m, path, &sym);
    if (ci < 0) return -1;
    int si = edl_desc_state(m->comps[ci].d, sym);
    if (si < 0) return -1;
    for (int i = 0; i < m->ninitial; i++)
        if (m->initial[i].comp == ci && m->initial[i].state == si) { m->initial[i].value = v; return 0; }
    m->initial = realloc(m->initial, (size_t)(m->ninitial + 1) * sizeof *m->initial);
    m->initial[m->ninitial++] = (model_initial){ci, si, v};
    return 0;
}

/* ---- writing -------------------------------------------------------------- */
static void write_ref(FILE *f, const edl_model *m, int comp, const char *sym) {
    fprintf(f, "%s.%s", m->comps[comp].name, sym);
}

static const char *end_symbol(const edl_model *m, const model_node *nd, int j) {
    const edl_component_desc *d = m->comps[nd->ends[j].comp].d;
    if (nd->kind != NODE_SIGNAL) return d->ports[nd->ends[j].index].symbol;
    return j == 0 ? d->outputs[nd->ends[j].index].symbol : d->inputs[nd->ends[j].index].symbol;
}

/* Paths are written as given relative to the new file when it sits in the
 * same directory; otherwise absolute (always loadable). */
int edl_model_write(const edl_model *m, const char *path, edl_log *log) {
    FILE *f = fopen(path, "w");
    if (!f) {
        edl_logf(log, EDL_LOG_ERROR, "%s: cannot write model file: %s", path, strerror(errno));
        return -1;
    }
    fprintf(f, "# written by libedl from %s\nname: %s\nmedium: %s\n", m->file, m->name,
            m->medium_kind == EDL_MEDIUM_LINEAR_CP ? "linear_cp" : "nasa7");
    if (m->thermo_given) fprintf(f, "thermo: %s\n", m->thermo_path);
    fprintf(f, "\ncomponents:\n");
    for (int i = 0; i < m->ncomps; i++) {
        const model_comp *k = &m->comps[i];
        fprintf(f, "  %s:\n    plugin: %s\n", k->name, k->d->id);
        for (uint32_t j = 0; j < k->d->nparams; j++) {
            const edl_param_desc *p = &k->d->params[j];
            if (p->type == EDL_PARAM_REAL) fprintf(f, "    %s: %.17g\n", p->symbol, k->real[j]);
            else if (k->str[j]) fprintf(f, "    %s: \"%s\"\n", p->symbol, k->str[j]);
        }
    }
    if (m->nnodes) fprintf(f, "\nconnections:\n");
    for (int i = 0; i < m->nnodes; i++) {
        fprintf(f, "  - [");
        for (int j = 0; j < m->nodes[i].n; j++) {
            if (j) fprintf(f, ", ");
            write_ref(f, m, m->nodes[i].ends[j].comp, end_symbol(m, &m->nodes[i], j));
        }
        fprintf(f, "]\n");
    }
    if (m->ninputs) fprintf(f, "\ninputs:\n");
    for (int i = 0; i < m->ninputs; i++) {
        fprintf(f, "  %s:\n    to: [", m->inputs[i].name);
        for (int j = 0; j < m->inputs[i].n; j++) {
            if (j) fprintf(f, ", ");
            write_ref(f, m, m->inputs[i].to[j].comp,
                      m->comps[m->inputs[i].to[j].comp].d->inputs[m->inputs[i].to[j].index].symbol);
        }
        fprintf(f, "]\n");
        if (m->inputs[i].has_def) fprintf(f, "    default: %.17g\n", m->inputs[i].def);
        if (m->inputs[i].scale != 1.0) fprintf(f, "    scale: %.17g\n", m->inputs[i].scale);
        if (m->inputs[i].offset != 0.0) fprintf(f, "    offset: %.17g\n", m->inputs[i].offset);
        if (m->inputs[i].has_range) fprintf(f, "    range: [%.17g, %.17g]\n", m->inputs[i].lo, m->inputs[i].hi);
        if (m->inputs[i].hold) fprintf(f, "    interpolation: hold\n");
    }
    if (m->noutputs) fprintf(f, "\noutputs:\n");
    for (int i = 0; i < m->noutputs; i++) {
        const model_output *o = &m->outputs[i];
        const edl_component_desc *d = m->comps[o->comp].d;
        const char *sym = o->kind == REF_OUTPUT ? d->outputs[o->index].symbol
                        : o->kind == REF_STATE ? d->states[o->index].symbol : d->inputs[o->index].symbol;
        fprintf(f, "  %s: ", o->name);
        write_ref(f, m, o->comp, sym);
        fprintf(f, "\n");
    }
    if (m->ninitial) fprintf(f, "\ninitial:\n");
    for (int i = 0; i < m->ninitial; i++) {
        fprintf(f, "  ");
        write_ref(f, m, m->initial[i].comp, m->comps[m->initial[i].comp].d->states[m->initial[i].state].symbol);
        fprintf(f, ": %.17g\n", m->initial[i].value);
    }
    int bad = ferror(f);
    if (fclose(f) || bad) {
        edl_logf(log, EDL_LOG_ERROR, "%s: write failed", path);
        return -1;
    }
    return 0;
}
