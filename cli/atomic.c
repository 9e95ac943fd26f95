/* atomic.c - replace a regular file through an unnamed temporary beside it (or a named one
 * where the file system has none), so the target is always the old file or the whole new one
 * and an interrupted run leaves no litter. */
/* O_TMPFILE, AT_EMPTY_PATH: Linux; the Makefile's _POSIX_C_SOURCE alone hides them. */
#define _GNU_SOURCE

#include "atomic.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "signals.h"

cli_atomic_step cli_atomic_fail_at = CLI_ATOMIC_NONE;
bool cli_atomic_named_only = false;
cli_atomic_step cli_atomic_raise_at = CLI_ATOMIC_NONE;
int cli_atomic_raise_signal = 0;

const char *cli_atomic_step_name(cli_atomic_step step) {
    switch (step) {
    case CLI_ATOMIC_NONE: return "none";
    case CLI_ATOMIC_CREATE: return "create a temporary file";
    case CLI_ATOMIC_WRITE: return "write";
    case CLI_ATOMIC_MODE: return "set permissions";
    case CLI_ATOMIC_SYNC: return "sync";
    case CLI_ATOMIC_RENAME: return "rename into place";
    }
    return "?";
}

/* The test hooks of a step: a signal as if from a user, a failure as if from the disk. */
static bool injected(cli_atomic_step step) {
    if (cli_atomic_raise_at == step && cli_atomic_raise_signal) raise(cli_atomic_raise_signal);
    if (cli_atomic_fail_at != step) return false;
    errno = EIO;
    return true;
}

/* ---- the signals that remove a named temporary ---- */

/* The signals a user or a service manager stops a program with.  While a named temporary
 * exists they remove it first; SIGKILL cannot be caught, which is why the unnamed file is
 * preferred. */
static const int held[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT};
#define NHELD (sizeof held / sizeof held[0])
static struct sigaction saved[NHELD];
static bool installed[NHELD];
static char pending[PATH_MAX + 64]; /* the named temporary, while armed */
static volatile sig_atomic_t armed;

static void restore_handlers(void) {
    for (size_t i = 0; i < NHELD; i++)
        if (installed[i]) {
            sigaction(held[i], &saved[i], NULL);
            installed[i] = false;
        }
}

/* Removes the temporary, then lets the signal do what it would have done. */
static void on_signal(int sig) {
    int e = errno;
    if (armed) unlink(pending);
    armed = 0;
    restore_handlers();
    raise(sig); /* blocked until this handler returns; then the old disposition acts */
    errno = e;
}

static void hold(sigset_t *old) {
    sigset_t set = cli_signal_set(held, NHELD);
    sigprocmask(SIG_BLOCK, &set, old);
}

static void unhold(const sigset_t *old) { sigprocmask(SIG_SETMASK, old, NULL); }

/* With the signals held: from now on they remove `pending` (a signal someone set to be
 * ignored stays ignored). */
static void arm(void) {
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sa.sa_mask = cli_signal_set(held, NHELD);
    for (size_t i = 0; i < NHELD; i++) {
        if (sigaction(held[i], NULL, &saved[i]) != 0 || saved[i].sa_handler == SIG_IGN) continue;
        installed[i] = sigaction(held[i], &sa, NULL) == 0;
    }
    armed = 1;
}

/* With the signals held: `pending` is gone or renamed; the signals act as before. */
static void disarm(void) {
    armed = 0;
    restore_handlers();
}

/* ---- writing ---- */

static int write_all(int fd, const char *p, size_t len) {
    while (len > 0) {
        if (injected(CLI_ATOMIC_WRITE)) return -1;
        size_t chunk = len > (size_t)1 << 30 ? (size_t)1 << 30 : len;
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

typedef struct job {
    const char *path; /* the target */
    const char *dir;  /* its folder, for the named temporary's path */
    const char *name; /* its last component */
    int dfd;          /* the folder, open */
    const void *data;
    size_t len;
    bool exists;
    struct stat st; /* the target's, when it exists */
    mode_t mode;
    cli_atomic_step step;
} job;

/* The bytes, the permissions and fsync, into an open temporary. */
static int fill(job *j, int fd) {
    j->step = CLI_ATOMIC_WRITE;
    if (write_all(fd, j->data, j->len) != 0) return errno;
    j->step = CLI_ATOMIC_MODE;
    if (injected(CLI_ATOMIC_MODE) || fchmod(fd, j->mode) != 0) return errno;
    /* Keep the owner when replacing someone else's file (only root may; failure is fine). */
    if (j->exists && (j->st.st_uid != geteuid() || j->st.st_gid != getegid()))
        (void)!fchown(fd, j->st.st_uid, j->st.st_gid);
    j->step = CLI_ATOMIC_SYNC;
    if (injected(CLI_ATOMIC_SYNC) || fsync(fd) != 0) return errno;
    return 0;
}

/* ".NAME.XXXXXX": hidden, unlikely to be taken, and within NAME_MAX however long NAME is. */
static void temp_name(char *buf, size_t n, const char *name) {
    static const char chars[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
    static uint64_t counter;
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    uint64_t x = ((uint64_t)ts.tv_nsec << 20) ^ (uint64_t)ts.tv_sec ^ ((uint64_t)getpid() << 40) ^
                 ++counter * 0x9E3779B97F4A7C15u;
    char suffix[7];
    for (int i = 0; i < 6; i++) {
        x ^= x >> 12, x ^= x << 25, x ^= x >> 27; /* xorshift64* */
        suffix[i] = chars[(x * 0x2545F4914F6CDD1Du >> 58) % (sizeof chars - 1)];
    }
    suffix[6] = '\0';
    snprintf(buf, n, ".%.200s.%s", name, suffix);
}

/* Links the unnamed file fd in as dfd/name: through /proc (the way open(2) documents, for
 * anyone), else by the descriptor itself (which needs privilege on older kernels). */
static int link_unnamed(int fd, int dfd, const char *name) {
    char proc[64];
    snprintf(proc, sizeof proc, "/proc/self/fd/%d", fd);
    if (linkat(AT_FDCWD, proc, dfd, name, AT_SYMLINK_FOLLOW) == 0) return 0;
    int e = errno;
    if (e == EEXIST) return e;
    if (linkat(fd, "", dfd, name, AT_EMPTY_PATH) == 0) return 0;
    return errno == EEXIST ? EEXIST : e;
}

/* Errors that say this system cannot link an unnamed file, rather than that the disk or the
 * folder refuses: the named way is tried instead. */
static bool cannot_link(int e) {
    return e == ENOENT || e == EPERM || e == EACCES || e == EXDEV || e == ENOTSUP || e == EOPNOTSUPP ||
           e == EINVAL;
}

#define UNSUPPORTED (-1) /* no unnamed file here: write a named one */

static int write_unnamed(job *j) {
    j->step = CLI_ATOMIC_CREATE;
    if (injected(CLI_ATOMIC_CREATE)) return errno;
    int fd = openat(j->dfd, ".", O_TMPFILE | O_WRONLY | O_CLOEXEC, 0600);
    if (fd < 0) {
        /* Kernels and file systems without O_TMPFILE say so in one of these ways. */
        if (errno == EOPNOTSUPP || errno == ENOTSUP || errno == EISDIR || errno == EINVAL) return UNSUPPORTED;
        return errno;
    }
    int err = fill(j, fd);
    if (err) {
        close(fd); /* an unnamed file vanishes with its last descriptor */
        return err;
    }
    j->step = CLI_ATOMIC_RENAME;
    if (injected(CLI_ATOMIC_RENAME)) {
        err = errno;
        close(fd);
        return err;
    }
    if (!j->exists) {
        err = link_unnamed(fd, j->dfd, j->name);
        if (err == 0 || (err != EEXIST && !cannot_link(err))) {
            close(fd);
            return err;
        }
        if (err != EEXIST) {
            close(fd);
            return UNSUPPORTED;
        }
        /* someone made the name meanwhile: replace it as any existing file */
    }
    /* linkat cannot replace a name, so: link to a fresh name, rename that over the target.
     * The signals are held between the two, so only SIGKILL can leave the fresh name. */
    char tmp[NAME_MAX + 1];
    sigset_t old;
    hold(&old);
    for (int tries = 0; tries < 100; tries++) {
        temp_name(tmp, sizeof tmp, j->name);
        if ((err = link_unnamed(fd, j->dfd, tmp)) != EEXIST) break;
    }
    if (err == 0 && renameat(j->dfd, tmp, j->dfd, j->name) != 0) {
        err = errno;
        unlinkat(j->dfd, tmp, 0);
    }
    unhold(&old);
    close(fd);
    if (err && cannot_link(err)) return UNSUPPORTED;
    return err;
}

static int write_named(job *j) {
    j->step = CLI_ATOMIC_CREATE;
    if (injected(CLI_ATOMIC_CREATE)) return errno;
    char base[NAME_MAX + 1];
    temp_name(base, sizeof base, j->name);
    size_t n = strlen(base);
    memcpy(base + n - 6, "XXXXXX", 6); /* mkstemp picks the letters */
    if ((size_t)snprintf(pending, sizeof pending, "%s/%s", j->dir, base) >= sizeof pending)
        return ENAMETOOLONG;
    /* Made and armed with the signals held, so a signal never finds a name half-known. */
    sigset_t old;
    hold(&old);
    int fd = mkstemp(pending);
    int err = fd < 0 ? errno : 0;
    if (fd >= 0) arm();
    unhold(&old);
    if (fd < 0) return err;
    err = fill(j, fd);
    if (close(fd) != 0 && !err) err = errno;
    if (!err) {
        j->step = CLI_ATOMIC_RENAME;
        if (injected(CLI_ATOMIC_RENAME) || rename(pending, j->path) != 0) err = errno;
    }
    hold(&old);
    if (err) unlink(pending);
    disarm();
    unhold(&old);
    return err;
}

int cli_atomic_write(const char *path, const void *data, size_t len, cli_atomic_step *failed) {
    if (failed) *failed = CLI_ATOMIC_NONE;
    if (!path || !*path || (!data && len)) return EINVAL;
    job j;
    memset(&j, 0, sizeof j);
    j.path = path;
    j.data = data ? data : "";
    j.len = len;
    j.step = CLI_ATOMIC_CREATE;
    int err = 0;
    char *dir = NULL;
    if (lstat(path, &j.st) == 0) {
        j.exists = true;
        if (S_ISDIR(j.st.st_mode))
            err = EISDIR;
        else if (!S_ISREG(j.st.st_mode))
            err = EINVAL; /* a link, a FIFO, a device: not ours to replace */
    } else if (errno != ENOENT) {
        err = errno;
    }
    const char *slash = strrchr(path, '/');
    j.name = slash ? slash + 1 : path;
    if (!err && !*j.name) err = EISDIR; /* "folder/" */
    if (!err) {
        size_t dir_len = slash ? (size_t)(slash - path) : 1;
        dir = malloc(dir_len + 1);
        if (!dir)
            err = ENOMEM;
        else if (!slash)
            memcpy(dir, ".", 2);
        else {
            memcpy(dir, dir_len ? path : "/", dir_len ? dir_len : 1); /* "/name" lives in "/" */
            dir[dir_len ? dir_len : 1] = '\0';
        }
    }
    if (!err) {
        j.dir = dir;
        j.dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
        if (j.dfd < 0) err = errno;
    }
    if (!err) {
        if (j.exists) {
            j.mode = j.st.st_mode & 07777;
        } else {
            mode_t mask = umask(0); /* reading the umask means setting it: put it straight back */
            umask(mask);
            j.mode = 0666 & ~mask;
        }
        err = cli_atomic_named_only ? UNSUPPORTED : write_unnamed(&j);
        if (err == UNSUPPORTED) err = write_named(&j);
        /* The new name's directory entry too; some file systems need it to survive a crash.
         * Best effort: the data is already safe in the file. */
        if (!err) (void)fsync(j.dfd);
        close(j.dfd);
    }
    free(dir);
    if (err && failed) *failed = j.step;
    return err;
}
