/*
 * edl/registry.h — finding and loading component plugins.
 *
 * Search order (contract): each directory of EDL_PLUGIN_PATH (':'-separated),
 * then the build or install tree next to libedl (<libdir>/../plugins).
 * Every *.so found is dlopen'ed and its edl_plugin_entry checked: another
 * ABI major, a newer minor, a wrong struct size, a missing symbol or a bad
 * descriptor (missing unit, default outside its bounds, duplicate symbols or
 * ids) is refused with one ERROR line naming the file, and loading goes on.
 * The first plugin providing a component id wins; later ones are reported.
 * A registry is immutable after loading and can be shared by threads.
 */
#ifndef EDL_REGISTRY_H
#define EDL_REGISTRY_H

#include "edl/log.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct edl_registry edl_registry;

/* An empty registry; log is kept (not owned) for later loads. */
edl_registry *edl_registry_create(edl_log *log);
/* Load every plugin of the default search path; returns the number of
 * plugin files refused (0 = all fine). */
int edl_registry_load_default(edl_registry *r);
/* Load every *.so of one directory (missing directory: 0, nothing logged). */
int edl_registry_load_dir(edl_registry *r, const char *dir);
/* Load one plugin file; 0 on success, -1 refused (logged). */
int edl_registry_load_file(edl_registry *r, const char *path);
void edl_registry_free(edl_registry *r);

int edl_registry_count(const edl_registry *r);
const edl_component_desc *edl_registry_get(const edl_registry *r, int i);
/* Path of the plugin file that provided component i. */
const char *edl_registry_source(const edl_registry *r, int i);
const edl_component_desc *edl_registry_find(const edl_registry *r, const char *id);
/* Refusals recorded while loading (one line each), for tools and tests. */
int edl_registry_refused_count(const edl_registry *r);
const char *edl_registry_refused(const edl_registry *r, int i);

/* Check a descriptor as the registry does; 0 ok, else -1 with reason logged. */
int edl_descriptor_check(const edl_component_desc *d, const char *source, edl_log *log);

#ifdef __cplusplus
}
#endif
#endif
