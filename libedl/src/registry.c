/* registry.c — finding, loading and checking component plugins. */
#define _GNU_SOURCE
#include <dirent.h>
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "edl/registry.h"
#include "internal.h"

typedef struct {
    const edl_component_desc *d;
    int plugin; /* index into handles/paths */
} reg_entry;

struct edl_registry {
    edl_log *log;
    void **handles;
    char **paths;
    int nplugins;
    reg_entry *entries;
    int nentries;
    char **refused;
    int nrefused;
};

edl_registry *edl_registry_create(edl_log *log) {
    edl_registry *r = calloc(1, sizeof *r);
    if (r) r->log = log;
    return r;
}

void edl_registry_free(edl_registry *r) {
    if (!r) return;
    for (int i = 0; i < r->nplugins; i++) {
        if (r->handles[i]) dlclose(r->handles[i]);
        free(r->paths[i]);
    }
    for (int i = 0; i < r->nrefused; i++) free(r->refused[i]);
    free(r->handles);
    free(r->paths);
    free(r->entries);
    free(r->refused);
    free(r);
}

static int refuse(edl_registry *r, const char *path, const char *why) {
    char line[1400];
    snprintf(line, sizeof line, "plugin %s refused: %s", path, why);
    edl_logf(r->log, EDL_LOG_ERROR, "%s", line);
    char **v = realloc(r->refused, (size_t)(r->nrefused + 1) * sizeof *v);
    if (v) {
        r->refused = v;
        r->refused[r->nrefused++] = edl_strdup(line);
    }
    return -1;
}

static int dup_symbol(const char *const *syms, int n, const char **which) {
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++)
            if (strcmp(syms[i], syms[j]) == 0) { *which = syms[i]; return 1; }
    return 0;
}

/* Checks a descriptor; on failure writes the reason into why. */
static int check_desc(const edl_component_desc *d, char *why, size_t n) {
    if (!d) { snprintf(why, n, "NULL component descriptor"); return -1; }
    if (d->struct_size < sizeof(edl_component_desc)) {
        snprintf(why, n, "component descriptor struct_size %u < %zu", d->struct_size,
                 sizeof(edl_component_desc));
        return -1;
    }
    if (!d->id || !d->id[0]) { snprintf(why, n, "component without id"); return -1; }
    if (!d->setup || !d->compute_outputs) {
        snprintf(why, n, "component '%s': missing setup or outputs function", d->id);
        return -1;
    }
    if (d->nstates && (!d->initial_state || !d->compute_derivatives)) {
        snprintf(why, n, "component '%s': has states but no initial_state/derivatives", d->id);
        return -1;
    }
    for (uint32_t i = 0; i < d->nparams; i++) {
        const edl_param_desc *p = &d->params[i];
        if (!p->symbol || !p->symbol[0]) { snprintf(why, n, "component '%s': parameter %u without symbol", d->id, i); return -1; }
        if (!p->unit || !p->unit[0]) { snprintf(why, n, "component '%s': parameter '%s' has no unit", d->id, p->symbol); return -1; }
        if (p->type == EDL_PARAM_REAL &&
            (!(p->min <= p->max) || !(p->def >= p->min && p->def <= p->max))) {
            snprintf(why, n, "component '%s': parameter '%s' default %g outside [%g, %g]", d->id,
                     p->symbol, p->def, p->min, p->max);
            return -1;
        }
    }
    for (uint32_t i = 0; i < d->nstates; i++) {
        const edl_state_desc *s = &d->states[i];
        if (!s->symbol || !s->unit || !s->unit[0]) { snprintf(why, n, "component '%s': state %u has no symbol or unit", d->id, i); return -1; }
        if (!(s->nominal > 0)) { snprintf(why, n, "component '%s': state '%s' nominal must be > 0", d->id, s->symbol); return -1; }
    }
    for (uint32_t i = 0; i < d->ninputs; i++)
        if (!d->inputs[i].symbol || !d->inputs[i].unit || !d->inputs[i].unit[0]) { snprintf(why, n, "component '%s': input %u has no symbol or unit", d->id, i); return -1; }
    for (uint32_t i = 0; i < d->noutputs; i++)
        if (!d->outputs[i].symbol || !d->outputs[i].unit || !d->outputs[i].unit[0]) { snprintf(why, n, "component '%s': output %u has no symbol or unit", d->id, i); return -1; }
    for (uint32_t i = 0; i < d->nports; i++)
        if (!d->ports[i].symbol || d->ports[i].kind > EDL_PORT_HEAT || d->ports[i].role > EDL_ROLE_FLOW) { snprintf(why, n, "component '%s': port %u malformed", d->id, i); return -1; }
    /* Symbols must be unique where the model file resolves them: parameters
     * among parameters; ports, inputs and outputs together (connections);
     * states among states (an output may share a state's symbol, e.g. "p",
     * and is then what an output alias names). */
    uint32_t total = d->nparams + d->nstates + d->ninputs + d->noutputs + d->nports;
    const char **syms = malloc((total ? total : 1) * sizeof *syms);
    if (!syms) { snprintf(why, n, "out of memory"); return -1; }
    const char *which = NULL;
    int k = 0, bad;
    for (uint32_t i = 0; i < d->nparams; i++) syms[k++] = d->params[i].symbol;
    bad = dup_symbol(syms, k, &which);
    if (!bad) {
        k = 0;
        for (uint32_t i = 0; i < d->nports; i++) syms[k++] = d->ports[i].symbol;
        for (uint32_t i = 0; i < d->ninputs; i++) syms[k++] = d->inputs[i].symbol;
        for (uint32_t i = 0; i < d->noutputs; i++) syms[k++] = d->outputs[i].symbol;
        bad = dup_symbol(syms, k, &which);
    }
    if (!bad) {
        k = 0;
        for (uint32_t i = 0; i < d->nstates; i++) syms[k++] = d->states[i].symbol;
        bad = dup_symbol(syms, k, &which);
    }
    free(syms);
    if (bad) { snprintf(why, n, "component '%s': duplicate symbol '%s'", d->id, which); return -1; }
    return 0;
}

int edl_descriptor_check(const edl_component_desc *d, const char *source, edl_log *log) {
    char why[512];
    if (check_desc(d, why, sizeof why) == 0) return 0;
    edl_logf(log, EDL_LOG_ERROR, "%s: %s", source ? source : "descriptor", why);
    return -1;
}

int edl_registry_load_file(edl_registry *r, const char *path) {
    char why[700];
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) return refuse(r, path, dlerror());
    const edl_plugin_entry_t *e = dlsym(h, EDL_PLUGIN_ENTRY_SYMBOL);
    if (!e) {
        dlclose(h);
        return refuse(r, path, "missing symbol '" EDL_PLUGIN_ENTRY_SYMBOL "'");
    }
    if (e->abi_major != EDL_ABI_MAJOR || e->abi_minor > EDL_ABI_MINOR) {
        snprintf(why, sizeof why, "built for EDL ABI %u.%u, this host speaks %d.%d", e->abi_major,
                 e->abi_minor, EDL_ABI_MAJOR, EDL_ABI_MINOR);
        dlclose(h);
        return refuse(r, path, why);
    }
    if (e->struct_size < sizeof(edl_plugin_entry_t) || !e->component_count || !e->component_get) {
        dlclose(h);
        return refuse(r, path, "malformed plugin entry (struct size or functions)");
    }
    uint32_t n = e->component_count();
    for (uint32_t i = 0; i < n; i++) {
        if (check_desc(e->component_get(i), why, sizeof why)) {
            dlclose(h);
            return refuse(r, path, why);
        }
    }
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t j = i + 1; j < n; j++)
            if (strcmp(e->component_get(i)->id, e->component_get(j)->id) == 0) {
                snprintf(why, sizeof why, "duplicate component id '%s'", e->component_get(i)->id);
                dlclose(h);
                return refuse(r, path, why);
            }
    int pi = r->nplugins;
    void **hv = realloc(r->handles, (size_t)(pi + 1) * sizeof *hv);
    if (!hv) { dlclose(h); return -1; }
    r->handles = hv;
    char **pv = realloc(r->paths, (size_t)(pi + 1) * sizeof *pv);
    if (!pv) { dlclose(h); return -1; }
    r->paths = pv;
    r->handles[pi] = h;
    r->paths[pi] = edl_strdup(path);
    r->nplugins++;
    for (uint32_t i = 0; i < n; i++) {
        const edl_component_desc *d = e->component_get(i);
        if (edl_registry_find(r, d->id)) {
            edl_logf(r->log, EDL_LOG_INFO, "%s: component '%s' already provided; first one kept",
                     path, d->id);
            continue;
        }
        reg_entry *ev = realloc(r->entries, (size_t)(r->nentries + 1) * sizeof *ev);
        if (!ev) return -1;
        r->entries = ev;
        r->entries[r->nentries].d = d;
        r->entries[r->nentries].plugin = pi;
        r->nentries++;
    }
    return 0;
}

static int cmp_str(const void *a, const void *b) {
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

int edl_registry_load_dir(edl_registry *r, const char *dir) {
    DIR *d = opendir(dir);
    if (!d) return 0;
    char **names = NULL;
    int n = 0;
    struct dirent *de;
    while ((de = readdir(d))) {
        size_t len = strlen(de->d_name);
        if (len > 3 && strcmp(de->d_name + len - 3, ".so") == 0) {
            char **v = realloc(names, (size_t)(n + 1) * sizeof *v);
            if (!v) break;
            names = v;
            names[n++] = edl_path_join(dir, de->d_name);
        }
    }
    closedir(d);
    qsort(names, (size_t)n, sizeof *names, cmp_str); /* deterministic order */
    int bad = 0;
    for (int i = 0; i < n; i++) {
        if (edl_registry_load_file(r, names[i])) bad++;
        free(names[i]);
    }
    free(names);
    return bad;
}

int edl_registry_load_default(edl_registry *r) {
    int bad = 0;
    const char *env = getenv("EDL_PLUGIN_PATH");
    if (env) {
        char *copy = edl_strdup(env), *save = NULL;
        for (char *tok = strtok_r(copy, ":", &save); tok; tok = strtok_r(NULL, ":", &save))
            if (tok[0]) bad += edl_registry_load_dir(r, tok);
        free(copy);
    }
    char p[4200];
    snprintf(p, sizeof p, "%s/../plugins", edl_lib_dir());
    bad += edl_registry_load_dir(r, p);
    snprintf(p, sizeof p, "%s/edl/plugins", edl_lib_dir());
    bad += edl_registry_load_dir(r, p);
    return bad;
}

int edl_registry_count(const edl_registry *r) { return r->nentries; }
const edl_component_desc *edl_registry_get(const edl_registry *r, int i) {
    return i >= 0 && i < r->nentries ? r->entries[i].d : NULL;
}
const char *edl_registry_source(const edl_registry *r, int i) {
    return i >= 0 && i < r->nentries ? r->paths[r->entries[i].plugin] : NULL;
}
const edl_component_desc *edl_registry_find(const edl_registry *r, const char *id) {
    for (int i = 0; i < r->nentries; i++)
        if (strcmp(r->entries[i].d->id, id) == 0) return r->entries[i].d;
    return NULL;
}
int edl_registry_refused_count(const edl_registry *r) { return r->nrefused; }
const char *edl_registry_refused(const edl_registry *r, int i) {
    return i >= 0 && i < r->nrefused ? r->refused[i] : NULL;
}
