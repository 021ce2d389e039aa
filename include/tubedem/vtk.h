/*
 * tubedem/vtk.h - VTK output for ParaView: one XML PolyData file (.vtp) per
 * frame, and a .pvd collection that lists the frames with their times.
 *
 * A frame holds:
 *   - points: for each live tube (in tubedem_world_get_tubes order) its
 *     first end, its joint centres (the midpoint of the two disk centres of
 *     each joint) and its last end: n_segments + 1 points; then one point per
 *     contact of the last step (tubedem_world_get_contacts order);
 *   - cells: one vertex per contact point, then one polyline per tube (VTK
 *     orders a PolyData's cells as vertices, then lines);
 *   - point data: "radius" (m; the tube's outer radius, 0 at contact
 *     points), "xi" and "delta" (m) of the joint at joint points (0 at tube
 *     ends and contact points), "force" (N, 3 components; the contact force
 *     on body B at contact points, 0 elsewhere);
 *   - cell data: "tube" (the tube's index in the listing, -1 for contacts)
 *     and "body_a", "body_b" (the contact's bodies, tubedem_contact_record's
 *     a and b: a segment's index, or -1 - the slot of an element; -1 for
 *     tube lines).
 * The arrays are Float64 (coordinates, radius, xi, delta, force) and Int64
 * (cell data, connectivity, offsets), written as the def's format says:
 * TUBEDEM_VTK_ASCII, text with 12 significant digits in the C locale (the
 * default, and the only format of the functions without a def); or
 * appended after the XML as raw bytes (TUBEDEM_VTK_BINARY: exact, the
 * smallest and fastest) or base64 (TUBEDEM_VTK_BASE64: exact, a pure-text
 * file), each array a UInt64 byte count and its values in the machine's
 * byte order, which the file names.
 *
 * Every file is written through the safe-write path (file.h): a frame or a
 * .pvd is the old file or the whole new one, never a part.
 *
 * Errors: TUBEDEM_E_INVALID for NULL arguments, TUBEDEM_E_IO when a file
 * cannot be written (the old file is kept), TUBEDEM_E_NOMEM.
 * err (may be NULL) says which file.
 *
 * Thread rules: the world is only read; call between steps (or from a step
 * callback, which runs on the stepping thread). A series is used by one
 * thread at a time.
 */
#ifndef TUBEDEM_VTK_H
#define TUBEDEM_VTK_H

#include "tubedem/base.h"
#include "tubedem/world.h"

#ifdef __cplusplus
extern "C" {
#endif

/* How frames are written. Fields are only ever appended (ABI); fill with
 * tubedem_vtk_def_init() first. */
enum { TUBEDEM_VTK_ASCII = 0, TUBEDEM_VTK_BINARY = 1, TUBEDEM_VTK_BASE64 = 2 };
typedef struct tubedem_vtk_def {
  size_t struct_size; /* sizeof(tubedem_vtk_def), set by _init */
  int format;         /* TUBEDEM_VTK_ASCII (default), _BINARY or _BASE64 */
} tubedem_vtk_def;
TUBEDEM_API tubedem_status tubedem_vtk_def_init(tubedem_vtk_def *def, size_t struct_size);

/* Write one frame of the world to path (a .vtp file, replaced if present),
 * in ASCII; _with in the def's format (def NULL: the defaults). */
TUBEDEM_API tubedem_status tubedem_vtk_write_frame(const tubedem_world *world, const char *path,
                                                   tubedem_error *err);
TUBEDEM_API tubedem_status tubedem_vtk_write_frame_with(const tubedem_world *world,
                                                        const char *path,
                                                        const tubedem_vtk_def *def,
                                                        tubedem_error *err);

typedef struct tubedem_vtk_series tubedem_vtk_series; /* opaque */

/*
 * A series of frames: pvd_path names the collection (e.g. "out/pile.pvd");
 * frames go beside it as <stem>_000000.vtp, <stem>_000001.vtp, ... where
 * <stem> is pvd_path without its ".pvd". The directory must exist. Each
 * tubedem_vtk_series_write() writes the next frame at the world's time and
 * rewrites the .pvd, so that an interrupted run leaves a valid collection.
 * On failure *out is untouched.
 */
TUBEDEM_API tubedem_status tubedem_vtk_series_open(const char *pvd_path, tubedem_vtk_series **out,
                                                   tubedem_error *err);
/* The same with the frames in the def's format (def NULL: ASCII). */
TUBEDEM_API tubedem_status tubedem_vtk_series_open_with(const char *pvd_path,
                                                        const tubedem_vtk_def *def,
                                                        tubedem_vtk_series **out,
                                                        tubedem_error *err);
TUBEDEM_API tubedem_status tubedem_vtk_series_write(tubedem_vtk_series *series,
                                                    const tubedem_world *world, tubedem_error *err);
/* Frames written so far. */
TUBEDEM_API size_t tubedem_vtk_series_get_count(const tubedem_vtk_series *series);
/* Free the series (the files stay). NULL is a no-op. */
TUBEDEM_API void tubedem_vtk_series_close(tubedem_vtk_series *series);

#ifdef __cplusplus
}
#endif

#endif /* TUBEDEM_VTK_H */
