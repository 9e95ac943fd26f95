/* atomic.h - replace a file all at once: a reader sees the old bytes or the new, never a
 * mix, and a failure leaves the old file as it was.  For every command that writes files. */
#ifndef OFFC_ATOMIC_H
#define OFFC_ATOMIC_H

#include <stddef.h>

/* The steps of a write, to say which one failed. */
typedef enum offc_atomic_step {
    OFFC_ATOMIC_NONE = 0,
    OFFC_ATOMIC_CREATE, /* making the temporary file (mkstemp) */
    OFFC_ATOMIC_WRITE,  /* writing the bytes */
    OFFC_ATOMIC_MODE,   /* giving it the target's permissions */
    OFFC_ATOMIC_SYNC,   /* fsync and close */
    OFFC_ATOMIC_RENAME  /* rename(2) over the target */
} offc_atomic_step;

/* Writes data[0..len) to path: into a temporary "DIR/.NAME.XXXXXX" beside it, fsync'd, then
 * renamed over it.  An existing file keeps its permission bits (and its owner where that is
 * allowed); a new one gets 0666 less the umask.  A symbolic link is followed, so the file it
 * names is replaced and the link stays.  Returns 0, or an errno value after removing the
 * temporary, with path untouched; *failed (may be NULL) then names the step. */
int offc_atomic_write(const char *path, const void *data, size_t len, offc_atomic_step *failed);

/* A short name for a step ("write", "rename"), for messages. */
const char *offc_atomic_step_name(offc_atomic_step step);

/* Tests set this to make one step fail with EIO, as a full disk or a yanked drive would;
 * OFFC_ATOMIC_NONE (the default) fails nothing. */
extern offc_atomic_step offc_atomic_fail_at;

#endif
