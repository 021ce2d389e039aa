/*
 * tubedem/base.h - export macro, status codes, error reports, allocator.
 *
 * Everything public in tubedem is prefixed tubedem_ / TUBEDEM_. Units are SI
 * throughout the API: metres, kilograms, seconds, newtons, radians.
 *
 * Names: a function that reads a property of an object (a world, a tube, an
 * element, a law, a model, a scene, a series, a measurement) is
 * tubedem_<object>_get_<property>, whether it returns the value or copies it
 * out and returns a status; the one that changes it is
 * tubedem_<object>_set_<property>. Look-ups in the library's own tables
 * (tubedem_status_string, tubedem_*_type_find, tubedem_extension_*,
 * tubedem_bend_table2_label) and computations (tubedem_*_evaluate,
 * tubedem_*_stiffness_bound, tubedem_buckling_delta) are named for what
 * they do.
 *
 * Thread rules: no function in tubedem touches global mutable state. Objects
 * (a world, a joint law, a contact model) may be used from one thread at a
 * time; distinct objects may be used from distinct threads concurrently. The
 * read-only type tables returned by the tubedem_*_type_*() getters are
 * immutable and may be shared freely.
 */
#ifndef TUBEDEM_BASE_H
#define TUBEDEM_BASE_H

#include <stddef.h>
#include <stdint.h>

#include "tubedem/version.h"

#if defined(_WIN32) && defined(TUBEDEM_SHARED)
#  if defined(TUBEDEM_BUILDING)
#    define TUBEDEM_API __declspec(dllexport)
#  else
#    define TUBEDEM_API __declspec(dllimport)
#  endif
#elif defined(__GNUC__) && defined(TUBEDEM_BUILDING)
#  define TUBEDEM_API __attribute__((visibility("default")))
#else
#  define TUBEDEM_API
#endif

#if defined(__GNUC__)
#  define TUBEDEM_PRINTF(fmt, args) __attribute__((format(printf, fmt, args)))
#else
#  define TUBEDEM_PRINTF(fmt, args)
#endif

#ifdef __cplusplus
extern "C" {
#endif

/*
 * Status codes. 0 is success, errors are negative. The values are pinned
 * forever: new codes are only appended.
 */
typedef enum tubedem_status {
  TUBEDEM_OK = 0,
  TUBEDEM_E_INVALID = -1,     /* an argument is NULL, NaN, out of range, inconsistent */
  TUBEDEM_E_NOMEM = -2,       /* an allocation failed; nothing was changed */
  TUBEDEM_E_UNSUPPORTED = -3, /* the object does not offer this operation */
  TUBEDEM_E_ABI = -4,         /* a user table's struct_size or abi_version is not one we know */
  TUBEDEM_E_LOCKED = -5,      /* the world is stepping (called from a callback) */
  TUBEDEM_E_UNSTABLE = -6,    /* the time step exceeds the stable limit */
  TUBEDEM_E_NUMERIC = -7,     /* a computation produced NaN or infinity; nothing was committed */
  TUBEDEM_E_IO = -8,          /* a file could not be opened, read or written */
  TUBEDEM_E_PARSE = -9,       /* a file's content is malformed */
  TUBEDEM_E_STALE = -10,      /* a handle refers to an object that no longer exists */
  TUBEDEM_E_CALLBACK = -11    /* a user callback asked to stop */
} tubedem_status;

/* A static, English description of a status ("invalid argument"). Never NULL. */
TUBEDEM_API const char *tubedem_status_string(tubedem_status status);

/* The library's version, "0.1.0", and TUBEDEM_VERSION_NUMBER as compiled into
 * the library (compare with the header's macro to detect a mismatch). */
TUBEDEM_API const char *tubedem_version(void);
TUBEDEM_API int tubedem_version_number(void);

/*
 * An error report. Functions that can fail for a reason worth a sentence
 * take an optional `tubedem_error *err` as their last argument: when not
 * NULL it receives the status and a message naming the argument, its value
 * and what was expected ("kb = -3 N/m: expected a finite value >= 0").
 * On success err->status is TUBEDEM_OK and err->message is "".
 */
#define TUBEDEM_ERROR_MESSAGE_SIZE 320
typedef struct tubedem_error {
  tubedem_status status;
  char message[TUBEDEM_ERROR_MESSAGE_SIZE];
} tubedem_error;

/* Fill *err (if not NULL) with status and a printf-formatted message, and
 * return status. Offered to writers of joint laws and contact laws so that
 * their checks report the same way the built-in ones do. */
TUBEDEM_API tubedem_status tubedem_error_set(tubedem_error *err, tubedem_status status,
                                             const char *format, ...) TUBEDEM_PRINTF(3, 4);

/* Reset *err (if not NULL) to TUBEDEM_OK and an empty message. */
TUBEDEM_API void tubedem_error_clear(tubedem_error *err);

/*
 * An optional allocator (zstd's custom memory with Box2D's alignment).
 * alloc returns memory aligned to `align` (a power of two, at most 64) or
 * NULL; free receives the size that was asked for. A NULL allocator pointer,
 * or one whose alloc is NULL, means the C library's aligned allocation.
 */
typedef struct tubedem_allocator {
  void *(*alloc)(size_t size, size_t align, void *user_data);
  void (*free)(void *ptr, size_t size, void *user_data);
  void *user_data;
} tubedem_allocator;

#ifdef __cplusplus
}
#endif

#endif /* TUBEDEM_BASE_H */
