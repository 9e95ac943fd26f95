/* atomic.h - replace a regular file all at once: a reader sees the old bytes or the new, never
 * a mix; a failure leaves the old file as it was; and an interrupted run leaves nothing beside
 * it.  output.h decides which targets get this (regular files and new names only). */
#ifndef OFFC_ATOMIC_H
#define OFFC_ATOMIC_H

#include <stdbool.h>
#include <stddef.h>

/* The steps of a write, to say which one failed. */
typedef enum cli_atomic_step {
    CLI_ATOMIC_NONE = 0,
    CLI_ATOMIC_CREATE, /* making the temporary file */
    CLI_ATOMIC_WRITE,  /* writing the bytes */
    CLI_ATOMIC_MODE,   /* giving it the target's permissions */
    CLI_ATOMIC_SYNC,   /* fsync */
    CLI_ATOMIC_RENAME  /* linking or renaming it into place */
} cli_atomic_step;

/* Writes data[0..len) to path, which must name a regular file or nothing (a symbolic link, a
 * directory or a device is refused with EINVAL or EISDIR: the caller resolves links first).
 *
 * The bytes go to an unnamed file in path's folder (O_TMPFILE), are fsync'd, and the file is
 * then linked in: straight to path when nothing is there, else to a fresh hidden name that is
 * at once renamed over path, with SIGINT, SIGTERM, SIGHUP and SIGQUIT held off between the
 * two.  So a run killed while writing leaves nothing, and only a SIGKILL between those two
 * calls can leave a complete ".NAME.XXXXXX" beside path.  Where the file system has no unnamed
 * files (or they cannot be linked), a named ".NAME.XXXXXX" is written instead, and removed if
 * one of those four signals comes before the rename (a SIGKILL there leaves it).
 *
 * An existing file keeps its permission bits (and its owner where that is allowed); a new one
 * gets 0666 less the umask.  Returns 0, or an errno value with path untouched and no temporary
 * left; *failed (may be NULL) then names the step. */
int cli_atomic_write(const char *path, const void *data, size_t len, cli_atomic_step *failed);

/* A short name for a step ("write", "rename into place"), for messages. */
const char *cli_atomic_step_name(cli_atomic_step step);

/* For tests.  cli_atomic_fail_at makes one step fail with EIO, as a full disk or a yanked
 * drive would (CLI_ATOMIC_NONE, the default, fails nothing); cli_atomic_named_only acts as
 * if the file system had no unnamed files; cli_atomic_raise_at raises
 * cli_atomic_raise_signal as that step starts, as a user's kill would. */
extern cli_atomic_step cli_atomic_fail_at;
extern bool cli_atomic_named_only;
extern cli_atomic_step cli_atomic_raise_at;
extern int cli_atomic_raise_signal;

#endif
