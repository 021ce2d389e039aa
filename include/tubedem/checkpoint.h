/*
 * tubedem/checkpoint.h - checkpoint files: a world's full dynamic state in a
 * versioned binary file with a checksum, and its restoration.
 *
 * A checkpoint holds tubedem_world_save_state()'s blob (world.h: time, step
 * count, dt, bodies, stored forces, joint outputs and law states with their
 * plastic memory, elements, the last contacts) and optionally a host's own
 * bytes (a scene's bookkeeping, say). Restore it into a world built by the
 * same calls with the same defs (the blob checks the tube and element
 * tables and a fingerprint of masses, radii, springs and shapes); the
 * restored world's next steps are bit-identical to those of the world that
 * was saved, whatever either's thread count.
 *
 * File layout (all integers little-endian on the machines we build for; the
 * header records the writer's byte order and a reader refuses another):
 *   offset 0   8 bytes  magic "TDCKPT\r\n" (catches text-mode mangling)
 *          8   u32      format version (TUBEDEM_CHECKPOINT_VERSION)
 *         12   u32      byte-order mark 0x01020304 as written
 *         16   u64      world blob size W
 *         24   u64      user blob size U
 *         32   W bytes  world blob
 *     32 + W   U bytes  user blob
 * 32 + W + U   u64      FNV-1a 64 of every byte before it
 *
 * Errors: TUBEDEM_E_IO when the file cannot be opened, read or written;
 * TUBEDEM_E_PARSE for a wrong magic, version or byte order, a truncated or
 * over-long file, a checksum mismatch (corruption), or a state that does not
 * fit the world; TUBEDEM_E_INVALID for NULL arguments. On any error the
 * world is unchanged, and err (if not NULL) says what was wrong.
 *
 * Thread rules: as for the world (one thread at a time per world).
 */
#ifndef TUBEDEM_CHECKPOINT_H
#define TUBEDEM_CHECKPOINT_H

#include "tubedem/base.h"
#include "tubedem/world.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TUBEDEM_CHECKPOINT_VERSION 1u

/* Write the world's state to path through the safe-write path (file.h): a
 * temporary file beside it (unnamed where the system offers it, so a
 * killed save leaves nothing behind), synced to the disk, renamed over
 * path, the folder synced; path is the old checkpoint or the whole new one.
 * A symbolic link at path is refused, not followed. Not from a callback of
 * this world's step (TUBEDEM_E_LOCKED). */
TUBEDEM_API tubedem_status tubedem_checkpoint_save(const tubedem_world *world, const char *path,
                                                   tubedem_error *err);

/* Restore a world's state from path (see above). */
TUBEDEM_API tubedem_status tubedem_checkpoint_load(tubedem_world *world, const char *path,
                                                   tubedem_error *err);

/* The same with a host's own bytes: user (user_size bytes, may be NULL when
 * 0) is stored after the world's blob and covered by the checksum. On load,
 * up to user_cap bytes go to user (may be NULL when user_cap is 0) and
 * *user_size (may be NULL) receives the stored size; a stored blob larger
 * than user_cap is TUBEDEM_E_INVALID, with nothing restored. */
TUBEDEM_API tubedem_status tubedem_checkpoint_save_with(const tubedem_world *world,
                                                        const char *path, const void *user,
                                                        size_t user_size, tubedem_error *err);
TUBEDEM_API tubedem_status tubedem_checkpoint_load_with(tubedem_world *world, const char *path,
                                                        void *user, size_t user_cap,
                                                        size_t *user_size, tubedem_error *err);

/* Only the host bytes of a checkpoint, after checking the whole file
 * (magic, version, sizes, checksum), without touching any world: a host
 * reads its own bookkeeping first to rebuild what the world needs. */
TUBEDEM_API tubedem_status tubedem_checkpoint_read_user(const char *path, void *user,
                                                        size_t user_cap, size_t *user_size,
                                                        tubedem_error *err);

#ifdef __cplusplus
}
#endif

#endif /* TUBEDEM_CHECKPOINT_H */
