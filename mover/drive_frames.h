/* drive_frames.h - the drive's binary frames (docs/mover-protocol.md, "The state frame" and
 * "The history frame"): what the drive is now, for the view, and what it was, for the plots. */
#ifndef MOVER_DRIVE_FRAMES_H
#define MOVER_DRIVE_FRAMES_H

#include <stddef.h>
#include <stdint.h>

#include "app.h"
#include "drive.h"

#define MOVER_STATE_MAGIC 0x5453464Fu   /* "OFST" */
#define MOVER_HISTORY_MAGIC 0x5348464Fu /* "OFHS" */
#define MOVER_STATE_VERSION 2u          /* 2: the DIS ghosts after the polygons */
#define MOVER_HISTORY_VERSION 1u
#define MOVER_MAX_DEFORM_ENTRIES 65536u /* broken and bent polygons in one frame */
#define MOVER_MAX_SHARDS_SENT 262144u   /* shards in one frame */
#define MOVER_MAX_GHOSTS_SENT 16384u    /* DIS ghosts in one frame (a session's table holds as many) */

/* The state frame for one subscription, in a buffer the caller frees (NULL: out of memory). */
unsigned char *mover_state_frame(const mover_drive *d, const mover_subscription *sub, uint32_t seq,
                                 size_t *len);

/* The history frame: recorded steps from .. to (inclusive, every `every`) of the objects listed;
 * NULL with why[] when the request cannot be met. */
unsigned char *mover_history_frame(const mover_drive *d, uint64_t from, uint64_t to, uint64_t every,
                                   const size_t *objects, size_t nobjects, size_t *len, char *why,
                                   size_t nwhy);

#endif
