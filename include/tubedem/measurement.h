/*
 * tubedem/measurement.h - measured force-deflection curves: the interchange
 * format of docs (shared reference "measurement-format.md", version 1), read
 * and written exactly.
 *
 * One file holds one specimen family (one tube type and material) and any
 * number of tests on it: a first line "# tubedem-measurement 1", header lines
 * "# key = value", comment lines "# ...", a row naming the columns, then one
 * row per sample. The file uses mm, N, s and Pa as its key names say; this
 * API converts to SI (m, N, s, Pa) on reading and back on writing.
 *
 * Reading is all or nothing: any malformed input (a bad first line, a
 * missing or repeated key, a value that is not a plain decimal number, NaN or
 * infinity, an empty field, a wall thicker than the radius, a missing
 * column, a row with the wrong number of fields, a test whose rows are not
 * contiguous or not in time order, span or rate changing within a test, a
 * last line cut short, a control character in a text value, a line after
 * "# end", more than TUBEDEM_MEASUREMENT_MAX_BYTES) fails with
 * TUBEDEM_E_PARSE and a message "FILE:LINE: what was found: what was
 * expected"; *out is then untouched and nothing is left allocated.
 *
 * Completeness: tubedem_measurement_write() ends every file with the line
 * "# end" (a comment to older readers). A file cut short at a line
 * boundary lacks it: the reader sets `complete` to 0 then, and refuses the
 * file with TUBEDEM_MEASUREMENT_REQUIRE_END (files written before the line
 * existed read without the flag).
 *
 * Round trip: whatever the reader accepts the writer writes back so that it
 * reads as the same names, text and (to 10 significant digits) numbers.
 * Text values (material, unknown keys' values) may hold any byte but the
 * control characters (a tab is fine) and have no blanks at either end: the
 * setters, the check and the reader refuse others.
 *
 * Reading is linear in the size of the file (test names and keys are
 * hashed), numbers are read in the C locale whatever the caller's.
 *
 * Ownership: a tubedem_measurement and everything it points to belong to the
 * library; free it with tubedem_measurement_destroy(). Its fields may be read
 * and the scalar header fields changed by the caller; add tests and keys only
 * through the functions below (they own the memory).
 *
 * Thread rules: no global state; distinct objects may be used from distinct
 * threads, one object from one thread at a time.
 */
#ifndef TUBEDEM_MEASUREMENT_H
#define TUBEDEM_MEASUREMENT_H

#include "tubedem/base.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TUBEDEM_MEASUREMENT_FORMAT_VERSION 1

/* The largest file the reader takes: 256 MiB (some 5 million rows). */
#define TUBEDEM_MEASUREMENT_MAX_BYTES (256ull << 20)

/* Flags of the _with readers. */
#define TUBEDEM_MEASUREMENT_REQUIRE_END 1u /* refuse a file without "# end" */

/* One test: a contiguous block of rows with one test identifier. */
typedef struct tubedem_measurement_test {
  char *name;            /* the `test` identifier, owned */
  double span;           /* span_mm, in m, > 0 */
  double rate;           /* rate_mm_s, nominal plunger speed, m/s, > 0 */
  size_t n;              /* number of samples, >= 1 */
  double *time;          /* time_s, s, non-decreasing; NULL when the file had no time_s */
  double *displacement;  /* displacement_mm, plunger travel from the start, m, positive down */
  double *force;         /* force_N, N, positive pressing on the tube */
  int first_line;        /* line number of the test's first row in the file read (0 if built) */
  /* The optional per-test columns (constant within a test), NaN where the
   * file has none and the header's value applies; a program may set them
   * after tubedem_measurement_add_test(), which leaves them NaN. They let
   * one file hold specimens of their own size: outer_diameter_mm, wall_mm,
   * youngs_modulus_Pa and tube_length_mm replace the header's for this
   * test (mass per metre scaled by the wall's area), and preload_N is the
   * force under which the machine zeroed its displacement (the fit then
   * starts the model's curve there instead of estimating it). */
  double outer_diameter; /* m, > 0 */
  double wall;           /* m, 0 < wall <= outer_diameter / 2 (equal: solid) */
  double youngs_modulus; /* Pa, > 0 */
  double tube_length;    /* m, > span */
  double preload;        /* N, >= 0 */
} tubedem_measurement_test;

/* An unknown header key, kept verbatim (keys as written, value trimmed). */
typedef struct tubedem_measurement_extra {
  char *key;
  char *value;
  int line;              /* where it was found (0 if set by a program) */
} tubedem_measurement_extra;

typedef struct tubedem_measurement {
  size_t struct_size;        /* sizeof(tubedem_measurement) */
  char *material;            /* free text or NULL, owned */
  double outer_diameter;     /* m, > 0 (outer_diameter_mm, required) */
  double wall;               /* m, 0 < wall <= outer_diameter / 2 (wall_mm, required) */
  double youngs_modulus;     /* Pa, > 0 (youngs_modulus_Pa, required) */
  double poisson;            /* -1 < nu < 0.5 (poisson, default 0.3) */
  double mass_per_length;    /* kg/m, > 0 (mass_per_m_kg, required) */
  double support_radius;     /* m, > 0 (support_radius_mm, required) */
  double plunger_radius;     /* m, > 0 (plunger_radius_mm, required) */
  double friction_support;   /* >= 0 (friction_support, default 0.4) */
  double tube_length;        /* m, > 0; 0 when absent: span + 2 D per test */
  double noise;              /* force transducer's standard deviation, N, > 0; 0 when absent */
  size_t n_extra;
  tubedem_measurement_extra *extra;
  size_t n_tests;
  tubedem_measurement_test *tests;
  int complete;              /* read from a file ending in "# end" (0 if built) */
} tubedem_measurement;

/* A new, empty measurement with the defaults above (required fields 0: set
 * them before writing). *out receives it. TUBEDEM_E_NOMEM, TUBEDEM_E_INVALID.
 * Every measurement comes from here (or from a reader): the library keeps
 * its own bookkeeping beside the struct, so never make one yourself. */
TUBEDEM_API tubedem_status tubedem_measurement_create(tubedem_measurement **out);

/* Free everything (NULL is a no-op). */
TUBEDEM_API void tubedem_measurement_destroy(tubedem_measurement *m);

/* Read a file. path is used in messages. See the top of this header for the
 * errors; TUBEDEM_E_IO when the file cannot be opened or read. */
TUBEDEM_API tubedem_status tubedem_measurement_read(const char *path, tubedem_measurement **out,
                                                    tubedem_error *err);

/* Parse len bytes of text already in memory (not NUL-terminated necessarily);
 * name stands for the file name in messages. Same rules as reading a file. */
TUBEDEM_API tubedem_status tubedem_measurement_parse(const char *text, size_t len,
                                                     const char *name,
                                                     tubedem_measurement **out,
                                                     tubedem_error *err);

/* The same with flags (TUBEDEM_MEASUREMENT_REQUIRE_END, or 0 as above);
 * unknown flag bits are TUBEDEM_E_INVALID. */
TUBEDEM_API tubedem_status tubedem_measurement_read_with(const char *path, unsigned flags,
                                                         tubedem_measurement **out,
                                                         tubedem_error *err);
TUBEDEM_API tubedem_status tubedem_measurement_parse_with(const char *text, size_t len,
                                                          const char *name, unsigned flags,
                                                          tubedem_measurement **out,
                                                          tubedem_error *err);

/* Check a measurement as the reader would (required fields, ranges, every
 * sample finite, time order) without a file; err names the field or test. */
TUBEDEM_API tubedem_status tubedem_measurement_check(const tubedem_measurement *m,
                                                     tubedem_error *err);

/* Write m to path in the format (checked first; nothing is written when the
 * check fails). Keys in a fixed order, then the unknown keys as they were;
 * columns test,span_mm,rate_mm_s[,time_s],displacement_mm,force_N (time_s
 * when every test has times), then "# end". Numbers with 10 significant
 * digits in the C locale, so a file
 * read and written again is the same text. Written through the safe-write
 * path (file.h): path is the old file or the whole new one; TUBEDEM_E_IO
 * on a write error, with the old file kept. */
TUBEDEM_API tubedem_status tubedem_measurement_write(const tubedem_measurement *m,
                                                     const char *path, tubedem_error *err);

/* Append a test; the arrays (n entries; time may be NULL) are copied.
 * Units as in tubedem_measurement_test. The name must be a non-empty
 * identifier of letters, digits, '_', '-' and '.', not already used.
 * TUBEDEM_E_INVALID (err says which) or TUBEDEM_E_NOMEM; m unchanged then. */
TUBEDEM_API tubedem_status tubedem_measurement_add_test(tubedem_measurement *m, const char *name,
                                                        double span, double rate, size_t n,
                                                        const double *time,
                                                        const double *displacement,
                                                        const double *force, tubedem_error *err);

/* Set (or replace) an unknown key's value, kept and written after the known
 * keys. The key must be an identifier that is not a known key; the value
 * a text value as above. */
TUBEDEM_API tubedem_status tubedem_measurement_set_extra(tubedem_measurement *m, const char *key,
                                                         const char *value, tubedem_error *err);

/* Set the material text (copied; NULL clears it). TUBEDEM_E_INVALID for a
 * text value the file cannot hold (see above), TUBEDEM_E_NOMEM. */
TUBEDEM_API tubedem_status tubedem_measurement_set_material(tubedem_measurement *m,
                                                            const char *material);

/* Test i's own values where its columns give them, else the header's (NaN
 * for an index out of range): the tube length (the header's tube_length_mm,
 * else span + 2 D), outer diameter, wall, Young's modulus and mass per
 * metre (the header's, times the ratio of the walls' areas). */
TUBEDEM_API double tubedem_measurement_get_tube_length(const tubedem_measurement *m, size_t i);
TUBEDEM_API double tubedem_measurement_get_outer_diameter(const tubedem_measurement *m, size_t i);
TUBEDEM_API double tubedem_measurement_get_wall(const tubedem_measurement *m, size_t i);
TUBEDEM_API double tubedem_measurement_get_youngs_modulus(const tubedem_measurement *m, size_t i);
TUBEDEM_API double tubedem_measurement_get_mass_per_length(const tubedem_measurement *m, size_t i);

#ifdef __cplusplus
}
#endif

#endif /* TUBEDEM_MEASUREMENT_H */
