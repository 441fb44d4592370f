/* checkpoint.h: the complete state of a run, for --resume.
 *
 * A checkpoint holds everything the next step depends on: grains (positions,
 * velocities, spin, forces, radii, in id order), the walls, the
 * tangential springs by id pairs, the strain reference, the driver's own
 * state (an opaque block) and the configuration text. The neighbour list is
 * rebuilt on reading: it holds every pair that can touch before its next
 * rebuild whenever it is built, pairs out of contact contribute exact zeros,
 * and every sum runs in id order, so the continued run is bitwise the run
 * that was never stopped. Written to PATH.tmp, synced, then renamed over
 * PATH, so a kill at any moment leaves the old or the new checkpoint whole. */
#ifndef ESH_CHECKPOINT_H
#define ESH_CHECKPOINT_H

#include <stddef.h>

#include "sim.h"
#include "strain.h"

/* Writes the checkpoint; util_die on an I/O failure. */
void checkpoint_write(const char *path, sim *s, const strain *e, const void *extra,
                      size_t extra_len, const char *config_text);

/* Reads a checkpoint into s, which sim_init made for the same n, and e
 * (strain_init'ed); sim_derive must follow, then sim_rebuild_from_history.
 * *config_text receives the stored configuration (caller frees). Returns 0,
 * or -1 with a message in err. */
int checkpoint_read(const char *path, sim *s, strain *e, void *extra, size_t extra_len,
                    char **config_text, char *err, int errlen);

/* The number of grains of a checkpoint, or -1 (message in err). */
int checkpoint_peek_n(const char *path, char *err, int errlen);

#endif
