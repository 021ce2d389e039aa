/*
 * tubedem/version.h - the single source of tubedem's version.
 *
 * CMake reads the three TUBEDEM_VERSION_* lines below to set the project
 * version and the shared library's SONAME; nothing else states the version.
 *
 * Compare the compile-time TUBEDEM_VERSION_NUMBER with tubedem_version_number()
 * at run time to detect a header/library mismatch (libuv's discipline).
 */
#ifndef TUBEDEM_VERSION_H
#define TUBEDEM_VERSION_H

#define TUBEDEM_VERSION_MAJOR 0
#define TUBEDEM_VERSION_MINOR 1
#define TUBEDEM_VERSION_PATCH 0

/* While in 0.x, the ABI (and the SONAME, libtubedem.so.0.MINOR) changes with
 * the minor version; from 1.0 on it changes only with the major version. */

#define TUBEDEM_VERSION_STRINGIFY_(x) #x
#define TUBEDEM_VERSION_STRINGIFY(x) TUBEDEM_VERSION_STRINGIFY_(x)

/* "0.1.0" */
#define TUBEDEM_VERSION_STRING                         \
  TUBEDEM_VERSION_STRINGIFY(TUBEDEM_VERSION_MAJOR) "." \
  TUBEDEM_VERSION_STRINGIFY(TUBEDEM_VERSION_MINOR) "." \
  TUBEDEM_VERSION_STRINGIFY(TUBEDEM_VERSION_PATCH)

/* major * 10000 + minor * 100 + patch: 100 for 0.1.0 */
#define TUBEDEM_VERSION_NUMBER \
  (TUBEDEM_VERSION_MAJOR * 10000 + TUBEDEM_VERSION_MINOR * 100 + TUBEDEM_VERSION_PATCH)

#endif /* TUBEDEM_VERSION_H */
