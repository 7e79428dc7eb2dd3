/*
 * edl/model.h — a model: components (plugin id + parameters), connections,
 * inputs, output aliases and initial states, read from a YAML model file
 * (docs/model-file.md) and checked against the plugins' descriptors.
 *
 * A model is a description, not a simulation: parameters can be changed and
 * the model written back; edl_sim_create() (edl/sim.h) instantiates it.
 * Not thread-safe: one thread changes a model at a time; a model that is no
 * longer changed can be instantiated by several threads at once.
 */
#ifndef EDL_MODEL_H
#define EDL_MODEL_H

#include "edl/registry.h"
#include "edl/media.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct edl_model edl_model;

/* Parse and check a model file.  Errors are logged "FILE:LINE: what was
 * expected" (every error found, not just the first) and NULL is returned.
 * The registry is borrowed and must outlive the model.  Relative paths
 * (maps, thermo data) are taken relative to the model file's directory. */
edl_model *edl_model_load(const char *path, const edl_registry *reg, edl_log *log);
/* The same from text in memory; name stands for the file in messages and
 * base_dir for relative paths. */
edl_model *edl_model_parse(const char *text, size_t len, const char *name,
                           const char *base_dir, const edl_registry *reg, edl_log *log);
void edl_model_free(edl_model *m);
/* Write the model (with its current parameter values) as a model file. */
int edl_model_write(const edl_model *m, const char *path, edl_log *log);

const char *edl_model_name(const edl_model *m);
const edl_medium *edl_model_medium(const edl_model *m);

int edl_model_ncomponents(const edl_model *m);
const char *edl_model_component_name(const edl_model *m, int i);
const edl_component_desc *edl_model_component_desc(const edl_model *m, int i);
int edl_model_find_component(const edl_model *m, const char *name);

/* Parameters by "component.symbol".  set: -1 (logged) when unknown or out
 * of the declared range.  get: returns 0 and writes *value, or -1. */
int edl_model_set_param(edl_model *m, const char *path, double value);
int edl_model_get_param(const edl_model *m, const char *path, double *value);
int edl_model_set_string(edl_model *m, const char *path, const char *value);
const char *edl_model_get_string(const edl_model *m, const char *path);

/* Model inputs (matched to cycle CSV columns by name). */
int edl_model_ninputs(const edl_model *m);
const char *edl_model_input_name(const edl_model *m, int i);
/* Index of the input called name (for edl_sim_set_input_at), -1 if none. */
int edl_model_find_input(const edl_model *m, const char *name);
/* 1 and *value when the input has a default, 0 when it must be given. */
int edl_model_input_default(const edl_model *m, int i, double *value);
/* 1 and [*lo, *hi] when the model file gives the input a valid range (e.g. the
 * speeds its maps cover; a cycle value outside it stops a run), 0 otherwise. */
int edl_model_input_range(const edl_model *m, int i, double *lo, double *hi);
/* Named outputs (aliases) in declaration order. */
int edl_model_noutputs(const edl_model *m);
const char *edl_model_output_name(const edl_model *m, int i);
int edl_model_find_output(const edl_model *m, const char *name);
/* What output i refers to, "component.symbol", and its unit (from the
 * descriptor); strings owned by the model. */
const char *edl_model_output_target(const edl_model *m, int i);
const char *edl_model_output_unit(const edl_model *m, int i);

/* Initial states given in the model file or later ("component.state"). */
int edl_model_set_initial(edl_model *m, const char *path, double value);

#ifdef __cplusplus
}
#endif
#endif
