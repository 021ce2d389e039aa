/*
 * tubedem/file.h - writing a file so that it is either the old file or the
 * complete new one: the path every file the library writes goes through
 * (measurements, model files, checkpoints, VTK frames and series), offered
 * to programs that write their own files beside them.
 *
 * A regular file, or a name not yet taken, is written as a temporary file
 * in the target's folder (unnamed where the system offers it: Linux's
 * O_TMPFILE, so a process killed while writing leaves nothing behind; else
 * a fresh name ".NAME.XXXXXX.tmp" created exclusively). tubedem_file_commit()
 * flushes it, syncs it to the disk, renames it over the target and syncs
 * the folder; the target is the old file until that rename and the whole
 * new file after it. On any error only the temporary file is removed: a
 * full disk, a killed process or a failed write never truncates or removes
 * the target. A replaced file keeps its permission bits; a new one gets
 * 0666 less the umask, as fopen() would give it.
 *
 * A target that is not a regular file is written directly and never
 * unlinked: a character or block device (/dev/null), a named pipe, and the
 * names of open descriptors: "-" and /dev/stdout (the process's standard
 * output, after stdout's own buffer is flushed), /dev/stderr, /dev/fd/N and
 * /proc/self/fd/N, each written through a duplicate of the descriptor,
 * whatever it is open on (a shell's "> file" is written in place).
 *
 * Refused (TUBEDEM_E_IO, nothing created): any other symbolic link as the
 * target (it is never followed: name the file it points to), a folder, an
 * empty path, a folder that does not exist or cannot be written.
 *
 * Errors are sticky: after the first failed write every later write and
 * print returns TUBEDEM_E_IO without writing, and tubedem_file_commit()
 * reports the first failure (which operation, the system's reason). A
 * writer may therefore check each call or only the commit.
 *
 * Numbers printed by tubedem_file_printf() use the C locale ('.' as the
 * decimal point, no grouping), whatever the calling thread's locale.
 *
 * Needs POSIX.1-2008 (Linux, the BSDs, macOS).
 *
 * Thread rules: a tubedem_file is used by one thread at a time; distinct
 * files may be written from distinct threads. Two writers of the same
 * target race as two renames do: the last commit wins, each file whole.
 */
#ifndef TUBEDEM_FILE_H
#define TUBEDEM_FILE_H

#include <stdarg.h>

#include "tubedem/base.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct tubedem_file tubedem_file; /* opaque */

/* Start writing path (see above). *out receives the file, to be ended by
 * exactly one tubedem_file_commit() or tubedem_file_discard(). On failure
 * *out is untouched and nothing was created. TUBEDEM_E_INVALID (NULL or
 * empty path, NULL out), TUBEDEM_E_IO, TUBEDEM_E_NOMEM. */
TUBEDEM_API tubedem_status tubedem_file_open(const char *path, tubedem_file **out,
                                             tubedem_error *err);

/* Append size bytes. TUBEDEM_E_IO when this or an earlier write failed. */
TUBEDEM_API tubedem_status tubedem_file_write(tubedem_file *file, const void *data, size_t size);

/* Append printf-formatted text (C locale). TUBEDEM_E_IO as above. */
TUBEDEM_API tubedem_status tubedem_file_printf(tubedem_file *file, const char *format, ...)
    TUBEDEM_PRINTF(2, 3);
TUBEDEM_API tubedem_status tubedem_file_vprintf(tubedem_file *file, const char *format,
                                                va_list args);

/* Finish: flush, sync, rename over the target, sync the folder (regular
 * targets); flush and close (direct targets). Frees file in every case.
 * TUBEDEM_OK when the whole file is in place. On TUBEDEM_E_IO the target
 * is as it was before tubedem_file_open(), and err says which operation
 * failed and why; a failure to sync the folder after the rename is the one
 * exception (the new file is in place but may not survive a power cut), and
 * its message says so. A NULL file is TUBEDEM_E_INVALID. */
TUBEDEM_API tubedem_status tubedem_file_commit(tubedem_file *file, tubedem_error *err);

/* Abandon: remove the temporary file (a direct target keeps what was
 * written to it) and free file. NULL is a no-op. */
TUBEDEM_API void tubedem_file_discard(tubedem_file *file);

/* The path given to tubedem_file_open() (for messages), or "" for NULL. */
TUBEDEM_API const char *tubedem_file_path(const tubedem_file *file);

#ifdef __cplusplus
}
#endif

#endif /* TUBEDEM_FILE_H */
