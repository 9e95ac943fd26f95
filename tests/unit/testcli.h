/* testcli.h - shared helpers for the suites that run the built `offc` as a user does: find the
 * driver beside the test binary, a fresh scratch folder per test, paths and files in it, and
 * one runner that captures stdout and stderr.  Include it in a file that defines _GNU_SOURCE
 * before its first include (mkdtemp, nftw, posix_openpt). */
#ifndef OFFC_TESTCLI_H
#define OFFC_TESTCLI_H

#ifndef _GNU_SOURCE
#error "define _GNU_SOURCE before the first include to use testcli.h"
#endif

#include <fcntl.h>
#include <ftw.h>
#include <limits.h>
#include <signal.h>
#include <stdbool.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "testutil.h"

static char tcli_offc[PATH_MAX];              /* the driver, beside the tests' folder */
static char tcli_scratch[PATH_MAX];           /* this test's folder, made by tcli_scratch_setup */
static const char *tcli_prefix = "offc-test"; /* names the scratch folder and capture files */

/* Call first from main: build/tests/test_x -> build/offc, and the prefix ("offc-sim") for
 * every temporary name, so a folder left behind says which suite left it. */
static inline void tcli_init(const char *argv0, const char *prefix) {
    tcli_prefix = prefix;
    snprintf(tcli_offc, sizeof tcli_offc, "%s", argv0);
    char *slash = strrchr(tcli_offc, '/');
    if (slash) *slash = '\0';
    slash = strrchr(tcli_offc, '/');
    if (slash)
        snprintf(slash + 1, sizeof tcli_offc - (size_t)(slash + 1 - tcli_offc), "offc");
    else
        snprintf(tcli_offc, sizeof tcli_offc, "offc");
}

/* A cmocka setup: a fresh, empty /tmp/PREFIX-XXXXXX. */
static inline int tcli_scratch_setup(void **state) {
    (void)state;
    snprintf(tcli_scratch, sizeof tcli_scratch, "/tmp/%s-XXXXXX", tcli_prefix);
    assert_non_null(mkdtemp(tcli_scratch));
    return 0;
}

static inline int tcli_remove_one(const char *path, const struct stat *st, int flag, struct FTW *ftw) {
    (void)st, (void)flag, (void)ftw;
    return remove(path);
}

/* A cmocka teardown: the scratch folder and all in it are gone.  The folder is made writable
 * again first, since a test may have made it read-only to make writes fail. */
static inline int tcli_scratch_teardown(void **state) {
    (void)state;
    chmod(tcli_scratch, 0700);
    /* depth first, and links removed, never followed */
    assert_int_equal(nftw(tcli_scratch, tcli_remove_one, 16, FTW_DEPTH | FTW_PHYS), 0);
    return 0;
}

/* scratch/NAME, in one of a few rotating buffers (so one call can take several). */
static inline const char *at(const char *name) {
    static char paths[8][PATH_MAX + 512];
    static int next;
    char *p = paths[next++ % 8];
    snprintf(p, sizeof paths[0], "%s/%s", tcli_scratch, name);
    return p;
}

/* Writes n bytes to path, replacing it; the test fails if it cannot. */
static inline void tcli_write(const char *path, const void *data, size_t n) {
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(data, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
}

/* Writes text (without its NUL) to path, replacing it. */
static inline void tcli_write_text(const char *path, const char *text) {
    tcli_write(path, text, strlen(text));
}

/* Writes text to scratch/NAME; returns its path (an at() buffer). */
static inline const char *tcli_spit(const char *name, const char *text) {
    const char *path = at(name);
    tcli_write_text(path, text);
    return path;
}

/* How to run the child; NULL or {0} is the plain run. */
typedef struct tcli_opts {
    const char *input;    /* standard input from this file, or NULL for /dev/null */
    const char *env;      /* "NAME=VALUE" added to the child's environment, or NULL */
    rlim_t max_file_size; /* RLIMIT_FSIZE for the child, or 0 for none */
    bool terminal;        /* standard error is a pseudo-terminal (read into *err) */
} tcli_opts;

/* Everything the master side of a terminal receives until the child closes it (malloc'd). */
static inline char *tcli_drain(int master) {
    size_t cap = 1 << 16, len = 0;
    char *buf = malloc(cap);
    assert_non_null(buf);
    for (;;) {
        ssize_t k = read(master, buf + len, cap - len - 1);
        if (k <= 0) break; /* EIO once the child has closed its side */
        len += (size_t)k;
        if (len + 1 == cap) {
            buf = realloc(buf, cap *= 2);
            assert_non_null(buf);
        }
    }
    buf[len] = '\0';
    return buf;
}

/* Runs offc with argv (NULL-terminated, without the program name); stdout and stderr are
 * captured into *out and *err (malloc'd, NUL-terminated).  Returns the exit status; the test
 * fails if offc did not exit normally (a signal, a crash). */
static inline int tcli_run(const tcli_opts *o, char **out, char **err, const char *const *argv) {
    const char *args[64];
    int n = 0;
    args[n++] = tcli_offc;
    while (argv[n - 1]) {
        if (n == 63) fail_msg("tcli_run: more than 62 arguments");
        args[n] = argv[n - 1];
        n++;
    }
    args[n] = NULL;
    char out_path[PATH_MAX], err_path[PATH_MAX];
    snprintf(out_path, sizeof out_path, "/tmp/%s-out-XXXXXX", tcli_prefix);
    snprintf(err_path, sizeof err_path, "/tmp/%s-err-XXXXXX", tcli_prefix);
    int fo = mkstemp(out_path), fe = mkstemp(err_path);
    assert_true(fo >= 0 && fe >= 0);
    int master = -1;
    char *slave = NULL;
    if (o && o->terminal) {
        master = posix_openpt(O_RDWR | O_NOCTTY);
        assert_true(master >= 0);
        assert_int_equal(grantpt(master), 0);
        assert_int_equal(unlockpt(master), 0);
        slave = ptsname(master);
        assert_non_null(slave);
    }
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        dup2(fo, 1);
        dup2(slave ? open(slave, O_RDWR | O_NOCTTY) : fe, 2);
        dup2(open(o && o->input ? o->input : "/dev/null", O_RDONLY), 0);
        if (o && o->env) putenv((char *)o->env); /* the child's own copy of the environment */
        if (o && o->max_file_size) {
            /* A write past the limit then fails with EFBIG, as on a full disk, instead of
             * killing the process. */
            signal(SIGXFSZ, SIG_IGN);
            struct rlimit rl = {o->max_file_size, o->max_file_size};
            setrlimit(RLIMIT_FSIZE, &rl);
        }
        execv(tcli_offc, (char *const *)args);
        _exit(127);
    }
    /* Drain the terminal while the child runs, so it never blocks on a full buffer. */
    if (master >= 0) {
        *err = tcli_drain(master);
        close(master);
    }
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    close(fo);
    close(fe);
    *out = tu_read_file(out_path, NULL);
    if (master < 0) *err = tu_read_file(err_path, NULL);
    unlink(out_path);
    unlink(err_path);
    if (!WIFEXITED(status))
        fail_msg("%s %s did not exit (signal %d)", tcli_offc, argv[0] ? argv[0] : "",
                 WIFSIGNALED(status) ? WTERMSIG(status) : 0);
    return WEXITSTATUS(status);
}

/* tcli_run with the arguments listed in the call: TCLI_RUN(NULL, &out, &err, "sim", path). */
#define TCLI_RUN(o, out, err, ...) tcli_run(o, out, err, (const char *const[]){__VA_ARGS__, NULL})

#endif
