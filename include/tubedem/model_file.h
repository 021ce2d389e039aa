/*
 * tubedem/model_file.h - a calibrated model (the paper's six bending
 * parameters plus any extensions of extensions.h), its text file, and the
 * bending test run with it.
 *
 * Model file, version 1 (UTF-8 text, one "key = value" a line; '#' starts a
 * comment line; keys in any order; each key once):
 *
 *   # tubedem-model 1                 <- first line, exactly
 *   law = combined                    <- required; the only law of version 1
 *   kb_N_m = 242000                   <- required, the six of Table 2, in
 *   p_ov_per_m2 = 0.0032                 the paper's units: theta in degrees,
 *   theta_b_deg = 0.55                   b in rad/rad, b2 in rad
 *   b = 107.3
 *   theta_b2_deg = 1.06
 *   b2_rad = 0.032
 *   extensions = seating, rig_compliance   <- optional; "none" or a list
 *   seating.gap_mm = 0.4              <- "<id>.<key>" of each listed extension,
 *   seating.force_N = 5                  in the units its key names; a missing
 *   rig_compliance.compliance_mm_per_kN = 2   one takes its neutral value
 *
 * Unknown keys, parameters of extensions not listed, values out of their
 * bounds and a later version are errors: a model that silently lost part of
 * itself would be worse than none.
 *
 * Thread rules: no global state; concurrent calls are safe.
 */
#ifndef TUBEDEM_MODEL_FILE_H
#define TUBEDEM_MODEL_FILE_H

#include "tubedem/base.h"
#include "tubedem/bend.h"
#include "tubedem/extensions.h"
#include "tubedem/measurement.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TUBEDEM_MODEL_FORMAT_VERSION 1

typedef struct tubedem_model {
  size_t struct_size;             /* sizeof(tubedem_model), set by _init */
  tubedem_bending_params bending; /* kb, p_ov, theta_b, b, theta_b2, b2 (SI, radians) */
  unsigned extensions;            /* bit (1u << id) per enabled extension */
  double ext[TUBEDEM_EXT_COUNT][TUBEDEM_EXT_MAX_PARAMS]; /* their parameters, SI */
} tubedem_model;

/* Defaults: tubedem_bending_params_init()'s (Table 2, Cu200-12.9), no
 * extension, every extension parameter at its neutral value. */
TUBEDEM_API tubedem_status tubedem_model_init(tubedem_model *model, size_t struct_size);

/* Check ranges: kb > 0, p_ov >= 0, 0 <= theta_b < theta_b2, b > 0, b2 > 0,
 * each enabled extension's parameters within their bounds. */
TUBEDEM_API tubedem_status tubedem_model_check(const tubedem_model *model, tubedem_error *err);

/* Read a model file (all or nothing: *model is changed only on success).
 * Errors: TUBEDEM_E_IO, TUBEDEM_E_PARSE with "FILE:LINE: ...: expected ...".
 * model->struct_size must be set (call tubedem_model_init first). */
TUBEDEM_API tubedem_status tubedem_model_read(const char *path, tubedem_model *model,
                                              tubedem_error *err);
TUBEDEM_API tubedem_status tubedem_model_parse(const char *text, size_t len, const char *name,
                                               tubedem_model *model, tubedem_error *err);

/* Write a model file. comment (may be NULL) is written as '#' lines after
 * the first line (each '\n' starts a new comment line). 10 significant
 * digits. Written through the safe-write path (file.h): on TUBEDEM_E_IO
 * the old file at path is kept whole. */
TUBEDEM_API tubedem_status tubedem_model_write(const tubedem_model *model, const char *path,
                                               const char *comment, tubedem_error *err);

/*
 * Fill a bend def (after tubedem_bend_def_init) from a measurement's header
 * and its test number `test`: span, tube geometry and material, support and
 * plunger radii, friction at the supports, tube length, max_travel = the
 * test's largest displacement and, when the test unloads (its last
 * displacement is below its largest by more than 2% of it and 0.05 mm),
 * unloading with unload_stop_at_zero. With accelerated != 0 the def uses the
 * accelerated quasi-static mode: tube.inertia_scale 1000 and rate 10 mm/s,
 * which reproduce the 1 mm/s curve within 0.1% of its peak; a plunger
 * offset of 3e-4 of the span and the servo at 2, which make the buckle
 * localise and snap at constant travel as at 1 mm/s (bend.h); 0.9 of the
 * critical time step. Otherwise the test's own rate and true inertia. The
 * sample spacing is 1/1000 of max_travel, at most 0.01 mm.
 */
TUBEDEM_API tubedem_status tubedem_bend_def_from_measurement(const tubedem_measurement *m,
                                                             size_t test, int accelerated,
                                                             tubedem_bend_def *def,
                                                             tubedem_error *err);

/* The machine's displacement of the rig extensions: travel + compliance F
 * + gap (1 - exp(-F_max / seating force)), F_max the largest force so far
 * (the toe is taken up once and stays). travel and result in m, forces in N.
 * Without rig extensions it returns travel. */
TUBEDEM_API double tubedem_model_rig_displacement(const tubedem_model *model, double travel,
                                                  double force, double force_max);

/*
 * Run the bending test of def with a model: def->bending is replaced by the
 * model's; the extended joint law, the plastic-dent plunger contact and the
 * support friction are set up as the model's extensions ask (objects
 * created and destroyed inside the call; def->tube.law, support_contact and
 * plunger_contact must be NULL). test_rate (m/s) is the test's true loading
 * rate, for the viscoelastic extension; 0 means def->rate.
 * samples, cap, count, result, err: as tubedem_bend_run(). displacement (cap
 * entries, may be NULL) receives each sample's machine displacement
 * (tubedem_model_rig_displacement), in m.
 */
TUBEDEM_API tubedem_status tubedem_model_bend_run(const tubedem_model *model,
                                                  const tubedem_bend_def *def, double test_rate,
                                                  tubedem_bend_sample *samples, size_t cap,
                                                  size_t *count, double *displacement,
                                                  tubedem_bend_result *result,
                                                  tubedem_error *err);

/*
 * One specimen of a model's population. With the specimen_variability
 * extension, kb and both buckling thresholds (theta_b, theta_b2 together)
 * are multiplied by lognormal factors of median 1 whose coefficients of
 * variation are the extension's kb_cv and threshold_cv, drawn from `seed`
 * (the same seed, the same specimen, on every platform); the specimen has
 * the other extensions and not this one. Without it the specimen is the
 * model. A bulk scene draws each tube's law from this. tubedem_model_bend_run()
 * of a model with the extension runs its median specimen.
 */
TUBEDEM_API tubedem_status tubedem_model_draw(const tubedem_model *model, uint64_t seed,
                                              tubedem_model *specimen, tubedem_error *err);

#ifdef __cplusplus
}
#endif

#endif /* TUBEDEM_MODEL_FILE_H */
