/* output.c - write a command's output to what its name is: a descriptor, a FIFO or a device
 * directly, a regular file (through its links) atomically, a directory never. */
#ifndef _POSIX_C_SOURCE /* the Makefile defines it; a bare compiler command may not */
#define _POSIX_C_SOURCE 200809L
#endif

#include "output.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

/* The descriptor a name stands for ("/dev/stdout" is 1, "/dev/fd/7" is 7), or -1.  These are
 * links into /proc on Linux, to things that may have no name at all (a pipe, a socket): the
 * open descriptor is the only faithful way to them. */
static int fd_name(const char *s) {
    static const char *const prefixes[] = {"/dev/fd/", "/proc/self/fd/"};
    if (strcmp(s, "/dev/stdin") == 0) return 0;
    if (strcmp(s, "/dev/stdout") == 0) return 1;
    if (strcmp(s, "/dev/stderr") == 0) return 2;
    for (size_t i = 0; i < sizeof prefixes / sizeof *prefixes; i++) {
        size_t n = strlen(prefixes[i]);
        if (strncmp(s, prefixes[i], n) != 0 || !s[n]) continue;
        long fd = 0;
        for (const char *p = s + n; *p; p++) {
            if (*p < '0' || *p > '9' || fd > INT_MAX / 10) return -1;
            fd = fd * 10 + (*p - '0');
        }
        return fd <= INT_MAX ? (int)fd : -1;
    }
    return -1;
}

/* The contents of the symbolic link at path (malloc'd), or NULL with errno set. */
static char *read_link(const char *path) {
    for (size_t size = 256;; size *= 2) {
        char *buf = malloc(size);
        if (!buf) return NULL;
        ssize_t n = readlink(path, buf, size);
        if (n < 0) {
            int e = errno;
            free(buf);
            errno = e;
            return NULL;
        }
        if ((size_t)n < size) {
            buf[n] = '\0';
            return buf;
        }
        free(buf);
        if (size > (size_t)PATH_MAX * 4) {
            errno = ENAMETOOLONG;
            return NULL;
        }
    }
}

/* Follows path's symbolic links to the name that is to be written (which need not exist: a
 * dangling link is followed to the name it holds, as the shell's '>' does), or to a
 * descriptor.  Returns 0 with *name malloc'd or *fd set, or an errno value. */
static int resolve(const char *path, char **name, int *fd) {
    *name = NULL;
    *fd = -1;
    char *cur = strdup(path);
    if (!cur) return ENOMEM;
    for (int hops = 0;; hops++) {
        struct stat st;
        if ((*fd = fd_name(cur)) >= 0) {
            free(cur);
            return 0;
        }
        /* Not there, or not a link: that is the name (a failure here is the write's to report). */
        if (lstat(cur, &st) != 0 || !S_ISLNK(st.st_mode)) {
            *name = cur;
            return 0;
        }
        if (hops == 40) { /* the kernel's own limit */
            free(cur);
            return ELOOP;
        }
        char *target = read_link(cur);
        if (!target) {
            int e = errno;
            free(cur);
            return e;
        }
        const char *slash = strrchr(cur, '/');
        if (target[0] != '/' && slash) { /* relative to the link's own folder */
            size_t dir = (size_t)(slash - cur) + 1, n = strlen(target);
            char *joined = malloc(dir + n + 1);
            if (!joined) {
                free(target);
                free(cur);
                return ENOMEM;
            }
            memcpy(joined, cur, dir);
            memcpy(joined + dir, target, n + 1);
            free(target);
            target = joined;
        }
        free(cur);
        cur = target;
    }
}

static int put_all(int fd, const char *p, size_t len) {
    while (len > 0) {
        size_t chunk = len > (size_t)1 << 30 ? (size_t)1 << 30 : len;
        ssize_t n = write(fd, p, chunk);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            if (n == 0) errno = EIO;
            return errno;
        }
        p += n;
        len -= (size_t)n;
    }
    return 0;
}

static const char binary_on_terminal[] =
    "it is a terminal, where binary .offb bytes would be garbage; redirect it, or write text with --to=ascii";

static int refuse(cli_output_error *e, int err, const char *reason) {
    e->err = err;
    e->reason = reason;
    return -1;
}

/* An open descriptor: written from where it stands, and left open. */
static int write_fd(int fd, const void *data, size_t len, bool binary, cli_output_error *e) {
    int flags = fcntl(fd, F_GETFL);
    if (flags < 0) return refuse(e, EBADF, "no such open file descriptor");
    if ((flags & O_ACCMODE) == O_RDONLY) return refuse(e, EBADF, "that descriptor is open for reading only");
    if (binary && isatty(fd)) return refuse(e, ENOTTY, binary_on_terminal);
    /* What the program printed through stdio comes first. */
    if (fd == STDOUT_FILENO) fflush(stdout);
    if (fd == STDERR_FILENO) fflush(stderr);
    int err = put_all(fd, data, len);
    return err ? refuse(e, err, NULL) : 0;
}

/* A FIFO or a device: opened and written in place (a FIFO waits for its reader, as the
 * shell's '>' does).  Returns 1 when it turns out to be a regular file after all (replaced
 * meanwhile): the caller then replaces it atomically. */
static int write_direct(const char *name, const void *data, size_t len, bool binary, cli_output_error *e) {
    int fd = open(name, O_WRONLY | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) return refuse(e, errno, NULL);
    struct stat st;
    if (fstat(fd, &st) != 0) {
        int err = errno;
        close(fd);
        return refuse(e, err, NULL);
    }
    if (S_ISREG(st.st_mode)) {
        close(fd);
        return 1;
    }
    if (binary && isatty(fd)) {
        close(fd);
        return refuse(e, ENOTTY, binary_on_terminal);
    }
    int err = put_all(fd, data, len);
    if (close(fd) != 0 && !err) err = errno;
    return err ? refuse(e, err, NULL) : 0;
}

/* A Unix socket: connected to as a stream and written. */
static int write_socket(const char *name, const void *data, size_t len, cli_output_error *e) {
    struct sockaddr_un addr;
    memset(&addr, 0, sizeof addr);
    addr.sun_family = AF_UNIX;
    if (strlen(name) >= sizeof addr.sun_path)
        return refuse(e, ENAMETOOLONG, "the socket's name is too long to connect to");
    memcpy(addr.sun_path, name, strlen(name) + 1);
    int fd = socket(AF_UNIX, SOCK_STREAM, 0);
    if (fd < 0) return refuse(e, errno, NULL);
    (void)fcntl(fd, F_SETFD, FD_CLOEXEC);
    if (connect(fd, (const struct sockaddr *)&addr, sizeof addr) != 0) {
        int err = errno;
        close(fd);
        return refuse(e, err, err == EPROTOTYPE ? "it is a socket that takes no stream" : NULL);
    }
    int err = put_all(fd, data, len);
    if (close(fd) != 0 && !err) err = errno;
    return err ? refuse(e, err, NULL) : 0;
}

static int write_atomic(const char *name, const void *data, size_t len, cli_output_error *e) {
    int err = cli_atomic_write(name, data, len, &e->step);
    if (err == EISDIR) { /* made a folder meanwhile */
        e->step = CLI_ATOMIC_NONE;
        return refuse(e, err, "it is a directory");
    }
    e->unchanged = err != 0;
    return err ? refuse(e, err, NULL) : 0;
}

int cli_output_write(const char *path, const void *data, size_t len, bool binary, cli_output_error *e) {
    memset(e, 0, sizeof *e);
    if (strcmp(path, "-") == 0) return write_fd(STDOUT_FILENO, data, len, binary, e);
    char *name;
    int fd, err = resolve(path, &name, &fd);
    if (err) return refuse(e, err, NULL);
    if (fd >= 0) return write_fd(fd, data, len, binary, e);
    struct stat st;
    int rc;
    if (stat(name, &st) != 0) {
        rc = write_atomic(name, data, len, e); /* a new file; or the create step says why not */
    } else if (S_ISDIR(st.st_mode)) {
        rc = refuse(e, EISDIR, "it is a directory");
    } else if (S_ISREG(st.st_mode)) {
        e->existed = true;
        rc = write_atomic(name, data, len, e);
    } else if (S_ISSOCK(st.st_mode)) {
        e->existed = true;
        rc = write_socket(name, data, len, e);
    } else {
        e->existed = true;
        rc = write_direct(name, data, len, binary, e);
        if (rc == 1) rc = write_atomic(name, data, len, e);
    }
    free(name);
    return rc;
}

void cli_output_report(const char *path, const cli_output_error *e) {
    fprintf(stderr, "offc: cannot write '%s'", path);
    if (e->step != CLI_ATOMIC_NONE && !e->reason) fprintf(stderr, " (%s)", cli_atomic_step_name(e->step));
    fprintf(stderr, ": %s", e->reason ? e->reason : strerror(e->err));
    if (e->step == CLI_ATOMIC_CREATE && (e->err == EACCES || e->err == EPERM || e->err == EROFS))
        fputs(" (a file is replaced by writing the new one beside it, so its folder must be writable)",
              stderr);
    if (e->unchanged) fputs(e->existed ? "; it is unchanged" : "; nothing is left behind", stderr);
    fputc('\n', stderr);
}

cli_file_id cli_output_id(const char *path) {
    cli_file_id id = {0, 0, false};
    struct stat st;
    char *name;
    int fd;
    if (strcmp(path, "-") == 0) {
        fd = STDOUT_FILENO;
        name = NULL;
    } else if (resolve(path, &name, &fd) != 0) {
        return id;
    }
    int rc = fd >= 0 ? fstat(fd, &st) : stat(name, &st);
    free(name);
    if (rc == 0 && S_ISREG(st.st_mode)) id = (cli_file_id){st.st_dev, st.st_ino, true};
    return id;
}
