/*
 * Internal header of the `tubedem` program: what its subcommands share
 * (progress, usage errors, number options, JSON helpers, the seeded
 * generator) and the subcommands' entry points. The fitting machinery is
 * fit.h. Nothing here is part of the library.
 */
#ifndef TUBEDEM_CLI_H
#define TUBEDEM_CLI_H

#include <stdio.h>

#include <tubedem/tubedem.h>

/* Exit codes: 0 success, 1 a failure (a file, a simulation), 2 usage. */
enum { EXIT_USAGE = 2 };

extern int cli_quiet; /* --quiet: no progress on stderr */

void cli_progress(const char *fmt, ...) TUBEDEM_PRINTF(1, 2);
int cli_usage_error(const char *cmd, const char *fmt, ...) TUBEDEM_PRINTF(2, 3);

/* Allocation for the program: a failure prints "tubedem: out of memory"
 * with the size and ends the process with status 1 (the program, not the
 * library: the library returns TUBEDEM_E_NOMEM and never exits). */
void *cli_malloc(size_t size);
void *cli_calloc(size_t n, size_t size);

/* 1 when a and b name the same existing file (device and inode, whatever
 * the spelling), else 0. */
int cli_same_file(const char *a, const char *b);
/* Refuse an output that is one of the inputs: 0, or EXIT_USAGE after a
 * message naming both. inputs: a NULL-terminated list (NULL entries of a
 * fixed list may be skipped by passing them as ""). */
int cli_refuse_overwrite(const char *cmd, const char *output, const char *what,
                         const char *const *inputs);

/* Parse option opt's value text as a finite decimal number (digits, one
 * point, an exponent; no hexadecimal, inf or nan) into *out: 1, or 0 after
 * a usage message naming the option. */
int cli_number(const char *cmd, const char *opt, const char *text, double *out);

/* SplitMix64: the next 64 bits of *state; a uniform double in (0, 1); a
 * standard normal deviate (Box-Muller). The same seed gives the same draws
 * on every platform. */
uint64_t cli_rng_next(uint64_t *state);
double cli_rng_uniform(uint64_t *state);
double cli_rng_gauss(uint64_t *state);

/* The subcommands. */
int cmd_bend(int argc, char **argv);
int cmd_fit(int argc, char **argv);
int cmd_diagnose(int argc, char **argv);
int cmd_generate(int argc, char **argv);

/* JSON helpers: a string with escapes, a number (null for non-finite). */
void json_string(tubedem_file *f, const char *s);
void json_number(tubedem_file *f, double v);

/* Every file the program writes itself goes through tubedem/file.h: the
 * old file or the whole new one, never a part. Open (NULL after a message
 * naming the file and the reason) and commit (0, or -1 after a message:
 * the target is then as it was). */
tubedem_file *cli_file_open(const char *cmd, const char *path);
int cli_file_commit(const char *cmd, tubedem_file *f);

#endif /* TUBEDEM_CLI_H */
