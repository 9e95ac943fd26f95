/* atomic.c - write a file through a temporary beside it and rename(2), so the target is
 * always either the old file or the complete new one. */
/* realpath(3) is X/Open; the Makefile's _POSIX_C_SOURCE alone hides it. */
#define _XOPEN_SOURCE 700

#include "atomic.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

offc_atomic_step offc_atomic_fail_at = OFFC_ATOMIC_NONE;

const char *offc_atomic_step_name(offc_atomic_step step) {
    switch (step) {
    case OFFC_ATOMIC_NONE: return "none";
    case OFFC_ATOMIC_CREATE: return "create a temporary file";
    case OFFC_ATOMIC_WRITE: return "write";
    case OFFC_ATOMIC_MODE: return "set permissions";
    case OFFC_ATOMIC_SYNC: return "sync";
    case OFFC_ATOMIC_RENAME: return "rename";
    }
    return "?";
}

/* The injected failure, if this is the step tests asked to fail. */
static bool injected(offc_atomic_step step) {
    if (offc_atomic_fail_at != step) return false;
    errno = EIO;
    return true;
}

static int write_all(int fd, const char *p, size_t len) {
    while (len > 0) {
        if (injected(OFFC_ATOMIC_WRITE)) return -1;
        size_t chunk = len > (size_t)SSIZE_MAX ? (size_t)SSIZE_MAX : len;
        ssize_t n = write(fd, p, chunk);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            if (n == 0) errno = EIO;
            return -1;
        }
        p += n;
        len -= (size_t)n;
    }
    return 0;
}

/* Flushes the directory entry of the rename too; some file systems need it to survive a crash.
 * Best effort: the data is already safe in the file. */
static void sync_dir(const char *dir) {
    int fd = open(dir, O_RDONLY | O_DIRECTORY);
    if (fd < 0) return;
    (void)fsync(fd);
    close(fd);
}

int offc_atomic_write(const char *path, const void *data, size_t len, offc_atomic_step *failed) {
    offc_atomic_step step = OFFC_ATOMIC_CREATE;
    int err = 0, fd = -1;
    char *target = NULL, *tmp = NULL, *dir = NULL;
    struct stat st, lst;
    if (failed) *failed = OFFC_ATOMIC_NONE;
    if (!path || !*path || (!data && len)) return EINVAL;

    /* Through a symbolic link to the file it names; a dangling link is replaced itself. */
    if (lstat(path, &lst) == 0 && S_ISLNK(lst.st_mode)) target = realpath(path, NULL);
    if (!target) target = strdup(path);
    if (!target) return ENOMEM;
    bool exists = stat(target, &st) == 0;
    if (exists && S_ISDIR(st.st_mode)) {
        free(target);
        if (failed) *failed = OFFC_ATOMIC_CREATE;
        return EISDIR;
    }
    mode_t mode;
    if (exists) {
        mode = st.st_mode & 07777;
    } else {
        mode_t mask = umask(0); /* reading the umask means setting it: put it straight back */
        umask(mask);
        mode = 0666 & ~mask;
    }

    const char *slash = strrchr(target, '/');
    const char *name = slash ? slash + 1 : target;
    size_t dir_len = slash ? (size_t)(slash - target) : 0;
    size_t tmp_size = dir_len + strlen(name) + 16;
    tmp = malloc(tmp_size);
    dir = malloc(dir_len + 2);
    if (!tmp || !dir) {
        err = ENOMEM;
        goto fail;
    }
    if (slash) {
        memcpy(dir, target, dir_len ? dir_len : 1); /* "/name" lives in "/" */
        dir[dir_len ? dir_len : 1] = '\0';
        snprintf(tmp, tmp_size, "%.*s/.%s.XXXXXX", (int)dir_len, target, name);
    } else {
        snprintf(dir, dir_len + 2, ".");
        snprintf(tmp, tmp_size, ".%s.XXXXXX", name);
    }

    if (injected(OFFC_ATOMIC_CREATE) || (fd = mkstemp(tmp)) < 0) {
        err = errno;
        tmp[0] = '\0'; /* nothing to remove */
        goto fail;
    }
    step = OFFC_ATOMIC_WRITE;
    if (write_all(fd, data, len) != 0) goto fail_errno;
    step = OFFC_ATOMIC_MODE;
    if (injected(OFFC_ATOMIC_MODE) || fchmod(fd, mode) != 0) goto fail_errno;
    /* Keep the owner when replacing someone else's file (only root may; failure is fine). */
    if (exists && (st.st_uid != geteuid() || st.st_gid != getegid())) (void)!fchown(fd, st.st_uid, st.st_gid);
    step = OFFC_ATOMIC_SYNC;
    if (injected(OFFC_ATOMIC_SYNC) || fsync(fd) != 0) goto fail_errno;
    int closed = close(fd);
    fd = -1;
    if (closed != 0) goto fail_errno;
    step = OFFC_ATOMIC_RENAME;
    if (injected(OFFC_ATOMIC_RENAME) || rename(tmp, target) != 0) goto fail_errno;
    sync_dir(dir);
    free(tmp);
    free(dir);
    free(target);
    return 0;

fail_errno:
    err = errno ? errno : EIO;
fail:
    if (fd >= 0) close(fd);
    if (tmp && tmp[0]) unlink(tmp);
    free(tmp);
    free(dir);
    free(target);
    if (failed) *failed = step;
    return err;
}
