/* input.c - the one reader of every offc command's inputs: regular files opened once and
 * read from that descriptor, streams read once into memory, everything else refused. */
#ifndef _POSIX_C_SOURCE /* the Makefile defines it; a bare compiler command may not */
#define _POSIX_C_SOURCE 200809L
#endif

#include "input.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "npsoff/load.h"

static bool failed(char *why, size_t n, const char *name, const char *what) {
    snprintf(why, n, "cannot read '%s': %s", name, what);
    return false;
}

/* "a character device": what a thing offc will not read is. */
static const char *kind_of(mode_t mode) {
    if (S_ISDIR(mode)) return "a directory";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    if (S_ISSOCK(mode)) return "a socket";
    if (S_ISFIFO(mode)) return "a FIFO";
    return "not a regular file";
}

static bool refuse_kind(char *why, size_t n, const char *name, mode_t mode) {
    if (S_ISDIR(mode)) {
        snprintf(why, n, "cannot read '%s': it is a directory", name);
    } else {
        snprintf(
            why, n,
            "cannot read '%s': it is %s; offc reads regular files, pipes and FIFOs ('-' for standard input)",
            name, kind_of(mode));
    }
    return false;
}

/* Waits until a descriptor someone left non-blocking has bytes (or its end) to read. */
static void wait_readable(int fd) {
    struct pollfd p = {fd, POLLIN, 0};
    while (poll(&p, 1, -1) < 0 && errno == EINTR) {
    }
}

/* Everything fd gives until its end, at most max bytes, into a NUL-terminated buffer. */
static bool read_stream(cli_input *in, int fd, size_t max, char *why, size_t n) {
    size_t limit = max < SIZE_MAX - 1 ? max + 1 : max; /* one byte past max says "too much" */
    size_t cap = limit < 65536 ? limit : 65536, size = 0;
    unsigned char *buf = malloc(cap + 1);
    if (!buf) return failed(why, n, in->name, "out of memory");
    for (;;) {
        if (size == cap) {
            if (cap == limit) break;
            size_t bigger = cap <= limit / 2 ? cap * 2 : limit;
            unsigned char *grown = realloc(buf, bigger + 1);
            if (!grown) {
                free(buf);
                return failed(why, n, in->name, "out of memory");
            }
            buf = grown;
            cap = bigger;
        }
        ssize_t got = read(fd, buf + size, cap - size);
        if (got > 0) {
            size += (size_t)got;
        } else if (got == 0) {
            break;
        } else if (errno == EAGAIN || errno == EWOULDBLOCK) {
            wait_readable(fd);
        } else if (errno != EINTR) {
            int e = errno;
            free(buf);
            return failed(why, n, in->name, strerror(e));
        }
    }
    if (size > max) {
        free(buf);
        if (max >= ((size_t)1 << 20))
            snprintf(why, n,
                     "cannot read '%s': more than %zu MiB from a stream, which offc reads whole; save it to "
                     "a file",
                     in->name, max >> 20);
        else
            snprintf(why, n,
                     "cannot read '%s': more than %zu bytes from a stream, which offc reads whole; save it "
                     "to a file",
                     in->name, max);
        return false;
    }
    buf[size] = '\0';
    in->data = buf;
    in->size = size;
    in->stream = true;
    in->binary = npsoff_is_offb(buf, size);
    return true;
}

/* A regular .offb, mapped read-only (read into memory where mapping is refused); the
 * descriptor is closed either way. */
static bool take_binary(cli_input *in, int fd, const struct stat *st, char *why, size_t n) {
    if ((uint64_t)st->st_size > (uint64_t)SIZE_MAX) {
        close(fd);
        return failed(why, n, in->name, "too large for this machine's memory");
    }
    size_t size = (size_t)st->st_size;
    void *m = mmap(NULL, size, PROT_READ, MAP_PRIVATE, fd, 0);
    if (m != MAP_FAILED) {
        in->map = m;
        in->map_size = size;
        in->data = m;
        in->size = size;
        close(fd);
        return true;
    }
    unsigned char *buf = malloc(size ? size : 1);
    size_t got = 0;
    while (buf && got < size) {
        ssize_t r = pread(fd, buf + got, size - got, (off_t)got);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) break;
        got += (size_t)r;
    }
    int e = errno;
    close(fd);
    if (!buf) return failed(why, n, in->name, "out of memory");
    if (got < size) {
        free(buf);
        return failed(why, n, in->name,
                      got ? "it ended early (was it truncated while being read?)" : strerror(e));
    }
    in->data = buf;
    in->size = size;
    return true;
}

/* A regular file: its identity, its first bytes, and either a stream for the compiler or
 * the whole .offb for the loader. */
static bool take_regular(cli_input *in, int fd, const struct stat *st, char *why, size_t n) {
    in->id = (cli_file_id){st->st_dev, st->st_ino, true};
    unsigned char head[4];
    size_t got = 0;
    while (got < sizeof head) {
        ssize_t r = pread(fd, head + got, sizeof head - got, (off_t)got);
        if (r < 0 && errno == EINTR) continue;
        if (r < 0) {
            int e = errno;
            close(fd);
            return failed(why, n, in->name, strerror(e));
        }
        if (r == 0) break;
        got += (size_t)r;
    }
    in->binary = npsoff_is_offb(head, got);
    if (in->binary) return take_binary(in, fd, st, why, n);
    /* pread left the offset at 0: the compiler reads from the start. */
    in->fp = fdopen(fd, "rb");
    if (!in->fp) {
        close(fd);
        return failed(why, n, in->name, "out of memory");
    }
    return true;
}

bool cli_input_open(cli_input *in, const char *path, size_t stream_max, char *why, size_t why_size) {
    memset(in, 0, sizeof *in);
    in->path = path;
    bool is_stdin = strcmp(path, "-") == 0;
    in->name = is_stdin ? "<stdin>" : path;
    struct stat st;
    if (is_stdin) {
        /* Read as a stream whatever it is (a redirected file too: its source lines cannot be
         * read back by a name), but never a device that would not end, nor a directory. */
        if (fstat(STDIN_FILENO, &st) != 0) return failed(why, why_size, in->name, strerror(errno));
        bool terminal = S_ISCHR(st.st_mode) && isatty(STDIN_FILENO);
        if (!S_ISREG(st.st_mode) && !S_ISFIFO(st.st_mode) && !S_ISSOCK(st.st_mode) && !terminal)
            return refuse_kind(why, why_size, in->name, st.st_mode);
        if (S_ISREG(st.st_mode)) in->id = (cli_file_id){st.st_dev, st.st_ino, true};
        return read_stream(in, STDIN_FILENO, stream_max, why, why_size);
    }
    /* The kind first, so that a device is never opened (opening one can have effects) and a
     * FIFO is opened blocking: it is read from its first writer to its end. */
    if (stat(path, &st) != 0) return failed(why, why_size, in->name, strerror(errno));
    if (!S_ISREG(st.st_mode) && !S_ISFIFO(st.st_mode))
        return refuse_kind(why, why_size, in->name, st.st_mode);
    bool fifo = S_ISFIFO(st.st_mode);
    int fd = open(path, O_RDONLY | O_CLOEXEC | O_NOCTTY | (fifo ? 0 : O_NONBLOCK));
    if (fd < 0) return failed(why, why_size, in->name, strerror(errno));
    struct stat now;
    if (fstat(fd, &now) != 0) {
        int e = errno;
        close(fd);
        return failed(why, why_size, in->name, strerror(e));
    }
    if ((now.st_mode & S_IFMT) != (st.st_mode & S_IFMT)) { /* replaced between stat and open */
        close(fd);
        return S_ISREG(now.st_mode) || S_ISFIFO(now.st_mode)
                   ? failed(why, why_size, in->name, "it was replaced while being opened")
                   : refuse_kind(why, why_size, in->name, now.st_mode);
    }
    if (fifo) {
        bool ok = read_stream(in, fd, stream_max, why, why_size);
        close(fd);
        return ok;
    }
    int flags = fcntl(fd, F_GETFL);
    if (flags >= 0) (void)fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
    return take_regular(in, fd, &now, why, why_size);
}

npsoff_status cli_input_compile(cli_input *in, const npsoff_lint_options *options, npsoff_diags *sink,
                                npsoff_ir **ir, char *why, size_t why_size) {
    *ir = NULL;
    if (in->binary) {
        npsoff_load_error err;
        memset(&err, 0, sizeof err);
        npsoff_load_status st = npsoff_load_memory(in->data, in->size, ir, &err);
        npsoff_status status = npsoff_load_status_to_status(st);
        if (status == NPSOFF_OK) return NPSOFF_OK;
        *ir = NULL;
        if (status != NPSOFF_ERR_INVALID) return status; /* memory (the bytes are in memory already) */
        npsoff_span whole = {0, 0, 0, 0};
        npsoff_diags_add(sink, NPSOFF_SEV_ERROR, NPSOFF_RULE_BAD_BINARY, in->name, whole, "%s",
                         err.message[0] ? err.message : npsoff_load_status_string(st));
        return NPSOFF_ERR_INVALID;
    }
    if (in->stream) return npsoff_compile_buffer(in->name, in->data, in->size, options, sink, ir);
    if (!in->fp) {
        failed(why, why_size, in->name, "it was read already");
        return NPSOFF_ERR_IO;
    }
    errno = 0;
    npsoff_status st = npsoff_compile_stream(in->name, in->fp, options, sink, ir);
    if (st == NPSOFF_ERR_IO) failed(why, why_size, in->name, errno ? strerror(errno) : "input/output error");
    return st;
}

npsoff_status cli_input_lint(cli_input *in, const npsoff_lint_options *options, npsoff_diags *sink, char *why,
                             size_t why_size) {
    if (in->binary) {
        npsoff_ir *ir = NULL;
        npsoff_status st = cli_input_compile(in, options, sink, &ir, why, why_size);
        npsoff_ir_free(ir);
        return st == NPSOFF_ERR_INVALID ? NPSOFF_OK : st; /* its error is in the sink */
    }
    if (in->stream) return npsoff_lint_buffer(in->name, in->data, in->size, options, sink, NULL);
    if (!in->fp) {
        failed(why, why_size, in->name, "it was read already");
        return NPSOFF_ERR_IO;
    }
    errno = 0;
    npsoff_status st = npsoff_lint_stream(in->name, in->fp, options, sink, NULL);
    if (st == NPSOFF_ERR_IO) failed(why, why_size, in->name, errno ? strerror(errno) : "input/output error");
    return st;
}

bool cli_input_bytes(cli_input *in, const char **data, size_t *size, char *why, size_t why_size) {
    if (!in->data && in->fp) {
        size_t cap = 65536, n = 0, got;
        unsigned char *buf = malloc(cap + 1);
        while (buf && (got = fread(buf + n, 1, cap - n, in->fp)) > 0) {
            n += got;
            if (n == cap) {
                unsigned char *bigger = cap <= (SIZE_MAX - 1) / 2 ? realloc(buf, cap * 2 + 1) : NULL;
                if (!bigger) free(buf);
                buf = bigger;
                cap *= 2;
            }
        }
        if (!buf) return failed(why, why_size, in->name, "out of memory");
        if (ferror(in->fp)) {
            int e = errno;
            free(buf);
            return failed(why, why_size, in->name, e ? strerror(e) : "input/output error");
        }
        buf[n] = '\0';
        fclose(in->fp);
        in->fp = NULL;
        in->data = buf;
        in->size = n;
    }
    if (!in->data) return failed(why, why_size, in->name, "it was read already");
    *data = (const char *)in->data;
    *size = in->size;
    return true;
}

const void *cli_input_source(const cli_input *in, size_t *size) {
    if (!in->stream || in->binary) {
        *size = 0;
        return NULL;
    }
    *size = in->size;
    return in->data;
}

void cli_input_close(cli_input *in) {
    if (in->fp) fclose(in->fp);
    if (in->map)
        munmap(in->map, in->map_size);
    else
        free(in->data);
    memset(in, 0, sizeof *in);
}

cli_file_id cli_input_id(const char *path) {
    struct stat st;
    cli_file_id id = {0, 0, false};
    int rc = strcmp(path, "-") == 0 ? fstat(STDIN_FILENO, &st) : stat(path, &st);
    if (rc == 0 && S_ISREG(st.st_mode)) id = (cli_file_id){st.st_dev, st.st_ino, true};
    return id;
}

int cli_input_count_stdin(const char *const *paths, int n) {
    int count = 0;
    for (int i = 0; i < n; i++)
        count += strcmp(paths[i], "-") == 0;
    return count;
}
