/* test_io.c - how offc reads its inputs and writes its outputs (cli/input.c,
 * output.c, atomic.c; docs/offc.1, INPUT AND OUTPUT): every kind of target (a regular file, a
 * new name, a symbolic link, a FIFO read by another process, a character device, a socket, a
 * directory, a read-only folder, a full file system, '-' and /dev/stdout) and every kind of
 * input (a directory, a device, a socket, a link loop, a FIFO, a pipe, '-'), run through the
 * built offc as a user would, asserting the target's kind, its bytes, the exit status, the
 * message and that no temporary file is left; a convert killed in the middle of its write;
 * and the atomic writer and the stream reader called directly. */
#define _GNU_SOURCE
/* The driver's modules live outside the library: test them directly. */
#include "../../cli/atomic.c"
#include "../../cli/input.c"
#include "../../cli/output.c"

#include "testutil.h"
#include "testcli.h"

#include <dirent.h>
#include <grp.h>
#include <sys/mount.h>
#include <sys/socket.h>
#include <sys/sysmacros.h>
#include <sys/un.h>

#include "npsoff/formats.h"

/* ---- helpers ---- */

static char repo[PATH_MAX]; /* the tests run from the repository's root */

/* examples/NAME as an absolute path (the runs below may change folder). */
static const char *example(const char *name) {
    static char paths[4][PATH_MAX + 64];
    static int next;
    char *p = paths[next++ % 4];
    snprintf(p, sizeof paths[0], "%s/examples/%s", repo, name);
    return p;
}

typedef struct blob {
    char *data;
    size_t size;
} blob;

static blob file_blob(const char *path) {
    blob b;
    b.data = tu_read_file(path, &b.size);
    return b;
}

/* What `offc convert` writes for a text file: its canonical text or its .offb. */
static blob converted(const char *path, bool binary) {
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    assert_int_equal(npsoff_compile_file(path, NULL, sink, &ir), NPSOFF_OK);
    npsoff_diags_free(sink);
    blob b = {NULL, 0};
    void *data = NULL;
    if (binary) {
        npsoff_binary_options options = {false};
        double e1, e2;
        assert_int_equal(npsoff_write_binary(ir, &options, &data, &b.size, &e1, &e2), NPSOFF_OK);
    } else {
        char *text = NULL;
        assert_int_equal(npsoff_write_ascii(ir, &text, &b.size), NPSOFF_OK);
        data = text;
    }
    npsoff_ir_free(ir);
    b.data = malloc(b.size + 1);
    memcpy(b.data, data, b.size);
    b.data[b.size] = '\0';
    npsoff_free(data);
    return b;
}

static void expect_bytes(const char *what, const char *got, size_t got_size, const blob *want) {
    if (got_size != want->size || memcmp(got, want->data, want->size) != 0)
        fail_msg("%s: %zu bytes, not the %zu expected", what, got_size, want->size);
}

static void expect_file_bytes(const char *path, const blob *want) {
    blob b = file_blob(path);
    expect_bytes(path, b.data, b.size, want);
    free(b.data);
}

static int compare_names(const void *a, const void *b) {
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The names in dir, sorted and joined with spaces. */
static void listing(const char *dir, char *buf, size_t n) {
    DIR *d = opendir(dir);
    if (!d) fail_msg("cannot list %s", dir);
    char *names[64];
    int count = 0;
    struct dirent *e;
    while ((e = readdir(d)) && count < 64)
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) names[count++] = strdup(e->d_name);
    closedir(d);
    qsort(names, (size_t)count, sizeof *names, compare_names);
    buf[0] = '\0';
    for (int i = 0; i < count; i++) {
        strncat(buf, i ? " " : "", n - strlen(buf) - 1);
        strncat(buf, names[i], n - strlen(buf) - 1);
        free(names[i]);
    }
}

/* dir holds exactly these names: no temporary file is left. */
static void expect_listing(const char *dir, const char *want) {
    char got[2048];
    listing(dir, got, sizeof got);
    if (strcmp(got, want) != 0) fail_msg("%s holds '%s', not '%s'", dir, got, want);
}

static const char *kind(mode_t mode) {
    return S_ISREG(mode)    ? "regular file"
           : S_ISDIR(mode)  ? "directory"
           : S_ISLNK(mode)  ? "symbolic link"
           : S_ISFIFO(mode) ? "FIFO"
           : S_ISCHR(mode)  ? "character device"
           : S_ISSOCK(mode) ? "socket"
                            : "other";
}

/* path is (by lstat, not following it) of this kind. */
static void expect_kind(const char *path, mode_t want) {
    struct stat st;
    if (lstat(path, &st) != 0) fail_msg("%s is gone", path);
    if ((st.st_mode & S_IFMT) != want) fail_msg("%s is a %s, not a %s", path, kind(st.st_mode), kind(want));
}

/* Everything fd gives until its end (malloc'd, NUL-terminated). */
static char *drain(int fd, size_t *size) {
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap + 1);
    for (;;) {
        ssize_t k = read(fd, buf + n, cap - n);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) break;
        if ((n += (size_t)k) == cap) buf = realloc(buf, (cap *= 2) + 1);
    }
    buf[n] = '\0';
    if (size) *size = n;
    return buf;
}

static size_t last_out_size; /* the bytes of the last run's standard output */

/* How to run offc; {0} is the plain run (standard input /dev/null, output captured). */
typedef struct io_opts {
    const char *cwd; /* the folder to run in */
    int in_fd;       /* standard input from this descriptor, when has_in */
    bool has_in;
    bool stdout_pipe; /* standard output is a pipe (else a file) */
    bool as_nobody;   /* drop root to uid/gid 65534, so permissions apply */
    unsigned timeout; /* seconds before the run is killed (SIGALRM); 0 is 120 */
} io_opts;

/* Runs offc with argv (NULL-terminated, without the program name), capturing standard output
 * and error into *out and *err (malloc'd).  The descriptors the test has open without
 * close-on-exec are inherited (for /dev/fd/N).  The test fails if offc does not exit by
 * itself: a crash, or a hang the alarm ends. */
static int run_offc(const io_opts *o, char **out, char **err, const char *const *argv) {
    static const io_opts plain;
    if (!o) o = &plain;
    const char *args[64];
    int n = 0;
    args[n++] = tcli_offc;
    while (argv[n - 1] && n < 63) {
        args[n] = argv[n - 1];
        n++;
    }
    args[n] = NULL;
    char out_path[PATH_MAX], err_path[PATH_MAX];
    snprintf(out_path, sizeof out_path, "/tmp/%s-out-XXXXXX", tcli_prefix);
    snprintf(err_path, sizeof err_path, "/tmp/%s-err-XXXXXX", tcli_prefix);
    int fo = mkstemp(out_path), fe = mkstemp(err_path);
    assert_true(fo >= 0 && fe >= 0);
    int p[2] = {-1, -1};
    if (o->stdout_pipe) assert_int_equal(pipe(p), 0);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        if (o->cwd && chdir(o->cwd) != 0) _exit(126);
        dup2(o->stdout_pipe ? p[1] : fo, 1);
        dup2(fe, 2);
        dup2(o->has_in ? o->in_fd : open("/dev/null", O_RDONLY), 0);
        if (o->stdout_pipe) close(p[0]), close(p[1]);
        if (o->as_nobody && geteuid() == 0 &&
            (setgroups(0, NULL) != 0 || setgid(65534) != 0 || setuid(65534) != 0))
            _exit(125);
        alarm(o->timeout ? o->timeout : 120);
        execv(tcli_offc, (char *const *)args);
        _exit(127);
    }
    if (o->stdout_pipe) {
        close(p[1]);
        *out = drain(p[0], &last_out_size);
        close(p[0]);
    }
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    close(fo);
    close(fe);
    if (!o->stdout_pipe) *out = tu_read_file(out_path, &last_out_size);
    *err = tu_read_file(err_path, NULL);
    unlink(out_path);
    unlink(err_path);
    if (!WIFEXITED(status))
        fail_msg("offc %s %s did not exit (signal %d%s)\nstderr: %s", argv[0], argv[1] ? argv[1] : "",
                 WIFSIGNALED(status) ? WTERMSIG(status) : 0,
                 WIFSIGNALED(status) && WTERMSIG(status) == SIGALRM ? ": it hung" : "", *err);
    return WEXITSTATUS(status);
}

#define RUN(o, out, err, ...) run_offc(o, out, err, (const char *const[]){__VA_ARGS__, NULL})

/* Runs offc, expects the exit status and exactly this standard error (NULL: any). */
static void expect_run(const io_opts *o, int status, const char *want_err, const char *const *argv) {
    char *out, *err;
    int rc = run_offc(o, &out, &err, argv);
    if (rc != status || (want_err && strcmp(err, want_err) != 0))
        fail_msg("offc %s: exit %d, stderr:\n%s\nwanted exit %d%s%s", argv[0], rc, err, status,
                 want_err ? " and stderr:\n" : "", want_err ? want_err : "");
    free(out);
    free(err);
}

/* scratch/NAME in a buffer of the caller's own, for a path kept across many at() calls
 * (at() rotates through eight). */
#define KEEP(var, name)                                                                                      \
    char var[PATH_MAX + 64];                                                                                 \
    snprintf(var, sizeof var, "%s/%s", tcli_scratch, name)

#define EXPECT(o, status, want_err, ...)                                                                     \
    expect_run(o, status, want_err, (const char *const[]){__VA_ARGS__, NULL})

static char mounted[PATH_MAX + 64]; /* a tmpfs a test mounted, for the teardown to unmount */

static int setup(void **state) {
    cli_atomic_fail_at = CLI_ATOMIC_NONE;
    cli_atomic_named_only = false;
    cli_atomic_raise_at = CLI_ATOMIC_NONE;
    cli_atomic_raise_signal = 0;
    return tcli_scratch_setup(state);
}

static int teardown(void **state) {
    if (mounted[0]) {
        umount2(mounted, MNT_DETACH);
        mounted[0] = '\0';
    }
    cli_atomic_fail_at = CLI_ATOMIC_NONE;
    cli_atomic_named_only = false;
    cli_atomic_raise_at = CLI_ATOMIC_NONE;
    return tcli_scratch_teardown(state);
}

static char *msg(const char *fmt, ...) {
    static char bufs[4][PATH_MAX * 3];
    static int next;
    char *b = bufs[next++ % 4];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(b, sizeof bufs[0], fmt, ap);
    va_end(ap);
    return b;
}

/* ---- outputs ---- */

/* A regular file and a new name: replaced and made atomically, the old permissions kept. */
static void test_output_regular_and_new(void **state) {
    (void)state;
    blob want = converted(example("cube.off"), false);
    tcli_write_text(at("old.off"), "old\n");
    assert_int_equal(chmod(at("old.off"), 0640), 0);
    EXPECT(NULL, 0, "", "convert", example("cube.off"), "--to=ascii", "-o", at("old.off"));
    expect_kind(at("old.off"), S_IFREG);
    expect_file_bytes(at("old.off"), &want);
    struct stat st;
    assert_int_equal(stat(at("old.off"), &st), 0);
    assert_int_equal(st.st_mode & 07777, 0640);
    EXPECT(NULL, 0, "", "convert", example("cube.off"), "--to=ascii", "-o", at("new.off"));
    expect_file_bytes(at("new.off"), &want);
    expect_listing(tcli_scratch, "new.off old.off");
    free(want.data);
}

/* A FIFO another process reads: written straight into it, and still a FIFO afterwards. */
static void test_output_fifo_read_by_a_child(void **state) {
    (void)state;
    blob want = converted(example("cube.off"), false);
    KEEP(fifo, "fifo");
    assert_int_equal(mkfifo(fifo, 0600), 0);
    int p[2];
    assert_int_equal(pipe(p), 0);
    pid_t reader = fork();
    assert_true(reader >= 0);
    if (reader == 0) {
        close(p[0]);
        alarm(60);
        int fd = open(fifo, O_RDONLY);
        char buf[4096];
        ssize_t k;
        while (fd >= 0 && (k = read(fd, buf, sizeof buf)) > 0)
            if (write(p[1], buf, (size_t)k) != k) _exit(1);
        _exit(fd >= 0 ? 0 : 1);
    }
    close(p[1]);
    char *out, *err;
    int rc = RUN(NULL, &out, &err, "convert", example("cube.off"), "--to=ascii", "-o", fifo);
    struct stat st;
    bool still = lstat(fifo, &st) == 0 && S_ISFIFO(st.st_mode);
    if (!still) kill(reader, SIGKILL); /* nobody will ever write to the FIFO it waits on */
    size_t got_size;
    char *got = drain(p[0], &got_size);
    close(p[0]);
    waitpid(reader, NULL, 0);
    expect_kind(fifo, S_IFIFO);
    assert_int_equal(rc, 0);
    assert_string_equal(err, "");
    expect_bytes("what the FIFO's reader got", got, got_size, &want);
    expect_listing(tcli_scratch, "fifo");
    free(got);
    free(out);
    free(err);
    free(want.data);
}

/* A link's target is replaced, never the link: a link to a file, a chain, a link in another
 * folder, and a dangling link (which makes the name it holds, as the shell's '>' does). */
static void test_output_symlinks(void **state) {
    (void)state;
    blob want = converted(example("cube.off"), false);
    tcli_write_text(at("real.off"), "old\n");
    assert_int_equal(symlink("real.off", at("link.off")), 0);
    EXPECT(NULL, 0, "", "convert", example("cube.off"), "--to=ascii", "-o", at("link.off"));
    expect_kind(at("link.off"), S_IFLNK);
    expect_kind(at("real.off"), S_IFREG);
    expect_file_bytes(at("real.off"), &want);

    /* dangling: the same rule, so the name it holds is made */
    assert_int_equal(symlink("made.off", at("dangling.off")), 0);
    EXPECT(NULL, 0, "", "convert", example("cube.off"), "--to=ascii", "-o", at("dangling.off"));
    expect_kind(at("dangling.off"), S_IFLNK);
    expect_kind(at("made.off"), S_IFREG);
    expect_file_bytes(at("made.off"), &want);

    /* a chain, the last link relative to its own folder */
    assert_int_equal(mkdir(at("sub"), 0700), 0);
    tcli_write_text(at("sub/target.off"), "old\n");
    assert_int_equal(symlink("target.off", at("sub/inner.off")), 0);
    assert_int_equal(symlink("sub/inner.off", at("outer.off")), 0);
    EXPECT(NULL, 0, "", "convert", example("cube.off"), "--to=ascii", "-o", at("outer.off"));
    expect_kind(at("outer.off"), S_IFLNK);
    expect_kind(at("sub/inner.off"), S_IFLNK);
    expect_file_bytes(at("sub/target.off"), &want);

    /* a link to a folder is a folder; a loop is said as one */
    assert_int_equal(symlink("sub", at("dirlink")), 0);
    EXPECT(NULL, 2, msg("offc: cannot write '%s': it is a directory\n", at("dirlink")), "convert",
           example("cube.off"), "-o", at("dirlink"));
    assert_int_equal(symlink("loop2", at("loop1")), 0);
    assert_int_equal(symlink("loop1", at("loop2")), 0);
    EXPECT(NULL, 2, msg("offc: cannot write '%s': Too many levels of symbolic links\n", at("loop1")),
           "convert", example("cube.off"), "-o", at("loop1"));
    expect_kind(at("loop1"), S_IFLNK);
    expect_listing(tcli_scratch, "dangling.off dirlink link.off loop1 loop2 made.off outer.off real.off sub");
    expect_listing(at("sub"), "inner.off target.off");
    free(want.data);
}

/* A character device made with mknod is written, not replaced: a copy of /dev/null takes the
 * bytes, a copy of /dev/full says the disk is full; both stay devices. */
static void test_output_character_device(void **state) {
    (void)state;
    if (mknod(at("null"), S_IFCHR | 0666, makedev(1, 3)) != 0) {
        print_message("skipped: mknod is not permitted here (%s); it needs root or CAP_MKNOD\n",
                      strerror(errno));
        skip();
    }
    assert_int_equal(mknod(at("full"), S_IFCHR | 0666, makedev(1, 7)), 0);
    EXPECT(NULL, 0, "", "convert", example("cube.off"), "-o", at("null"));
    struct stat st;
    assert_int_equal(lstat(at("null"), &st), 0);
    assert_true(S_ISCHR(st.st_mode));
    assert_true(st.st_rdev == makedev(1, 3));
    EXPECT(NULL, 2, msg("offc: cannot write '%s': No space left on device\n", at("full")), "convert",
           example("cube.off"), "-o", at("full"));
    assert_int_equal(lstat(at("full"), &st), 0);
    assert_true(S_ISCHR(st.st_mode));
    assert_true(st.st_rdev == makedev(1, 7));
    /* the system's own, by its name */
    EXPECT(NULL, 2, "offc: cannot write '/dev/full': No space left on device\n", "normalise",
           example("cube.off"), "-o", "/dev/full");
    expect_kind("/dev/full", S_IFCHR);
    expect_listing(tcli_scratch, "full null");
}

/* A directory is an error that says so, for -o and for --in-place's input. */
static void test_output_directory(void **state) {
    (void)state;
    assert_int_equal(mkdir(at("d"), 0700), 0);
    EXPECT(NULL, 2, msg("offc: cannot write '%s': it is a directory\n", at("d")), "convert",
           example("cube.off"), "-o", at("d"));
    EXPECT(NULL, 2, msg("offc: cannot write '%s': it is a directory\n", at("d")), "normalise",
           example("cube.off"), "-o", at("d"));
    expect_kind(at("d"), S_IFDIR);
    expect_listing(at("d"), "");
    expect_listing(tcli_scratch, "d");
}

/* A read-only folder: a file in it cannot be replaced atomically, and the message says why.
 * Root ignores permissions, so as root the run drops to uid 65534. */
static void test_output_read_only_folder(void **state) {
    (void)state;
    assert_int_equal(mkdir(at("ro"), 0755), 0);
    tcli_write_text(at("ro/out.off"), "old\n");
    assert_int_equal(chmod(at("ro/out.off"), 0666), 0);
    blob cube = file_blob(example("cube.off"));
    tcli_write(at("in.off"), cube.data, cube.size);
    free(cube.data);
    assert_int_equal(chmod(at("in.off"), 0644), 0);
    assert_int_equal(chmod(tcli_scratch, 0755), 0);
    assert_int_equal(chmod(at("ro"), 0555), 0);
    io_opts nobody = {.as_nobody = true};
    const char *tail =
        " (a file is replaced by writing the new one beside it, so its folder must be writable)";
    EXPECT(&nobody, 2,
           msg("offc: cannot write '%s' (create a temporary file): Permission denied%s; it is unchanged\n",
               at("ro/out.off"), tail),
           "convert", at("in.off"), "--to=ascii", "-o", at("ro/out.off"));
    EXPECT(&nobody, 2,
           msg("offc: cannot write '%s' (create a temporary file): Permission denied%s; nothing is left "
               "behind\n",
               at("ro/new.off"), tail),
           "normalise", at("in.off"), "-o", at("ro/new.off"));
    blob old = {"old\n", 4};
    expect_file_bytes(at("ro/out.off"), &old);
    expect_listing(at("ro"), "out.off");
    assert_int_equal(chmod(at("ro"), 0755), 0);
}

/* A full file system (a 8 KiB tmpfs): the old file is whole, a new one is not made, and no
 * temporary is left. */
static void test_output_full_file_system(void **state) {
    (void)state;
    KEEP(dir, "full");
    assert_int_equal(mkdir(dir, 0700), 0);
    if (mount("tmpfs", dir, "tmpfs", MS_NOSUID | MS_NODEV, "size=8k,mode=0700") != 0) {
        print_message(
            "skipped: cannot mount a small tmpfs here to fill (%s); it needs root or CAP_SYS_ADMIN\n",
            strerror(errno));
        skip();
    }
    snprintf(mounted, sizeof mounted, "%s", dir);
    tcli_write(at("full/old.offb"), "old bytes", 9);
    EXPECT(NULL, 2,
           msg("offc: cannot write '%s' (write): No space left on device; it is unchanged\n",
               at("full/old.offb")),
           "convert", example("jet.off"), "-o", at("full/old.offb"));
    EXPECT(NULL, 2,
           msg("offc: cannot write '%s' (write): No space left on device; nothing is left behind\n",
               at("full/new.offb")),
           "convert", example("jet.off"), "-o", at("full/new.offb"));
    blob old = {"old bytes", 9};
    expect_file_bytes(at("full/old.offb"), &old);
    expect_listing(dir, "old.offb");
}

/* A Unix socket that a process listens on: connected to and written, never replaced. */
static void test_output_socket(void **state) {
    (void)state;
    blob want = converted(example("cube.off"), false);
    int s = socket(AF_UNIX, SOCK_STREAM, 0);
    assert_true(s >= 0);
    struct sockaddr_un addr;
    memset(&addr, 0, sizeof addr);
    addr.sun_family = AF_UNIX;
    snprintf(addr.sun_path, sizeof addr.sun_path, "%s", at("sock"));
    assert_int_equal(bind(s, (struct sockaddr *)&addr, sizeof addr), 0);
    assert_int_equal(listen(s, 1), 0);
    int p[2];
    assert_int_equal(pipe(p), 0);
    pid_t acceptor = fork();
    assert_true(acceptor >= 0);
    if (acceptor == 0) {
        close(p[0]);
        alarm(60);
        int c = accept(s, NULL, NULL);
        char buf[4096];
        ssize_t k;
        while (c >= 0 && (k = read(c, buf, sizeof buf)) > 0)
            if (write(p[1], buf, (size_t)k) != k) _exit(1);
        _exit(c >= 0 ? 0 : 1);
    }
    close(p[1]);
    close(s);
    char *out, *err;
    int rc = RUN(NULL, &out, &err, "convert", example("cube.off"), "--to=ascii", "-o", at("sock"));
    struct stat st;
    if (!(lstat(at("sock"), &st) == 0 && S_ISSOCK(st.st_mode))) kill(acceptor, SIGKILL);
    size_t got_size;
    char *got = drain(p[0], &got_size);
    close(p[0]);
    waitpid(acceptor, NULL, 0);
    expect_kind(at("sock"), S_IFSOCK);
    assert_int_equal(rc, 0);
    assert_string_equal(err, "");
    expect_bytes("what the socket's listener got", got, got_size, &want);
    expect_listing(tcli_scratch, "sock");
    free(got);
    free(out);
    free(err);
    free(want.data);
}

/* '-' is standard output for every -o (no file named '-'); /dev/stdout and /dev/fd/1 are the
 * open descriptor, even when it is a pipe, and the link /dev/stdout stays a link. */
static void test_output_dash_and_standard_output(void **state) {
    (void)state;
    blob text = converted(example("cube.off"), false), binary = converted(example("cube.off"), true);
    io_opts here = {.cwd = tcli_scratch};
    char *out, *err;
    assert_int_equal(RUN(&here, &out, &err, "convert", example("cube.off"), "--to=ascii", "-o", "-"), 0);
    assert_string_equal(err, "");
    expect_bytes("convert -o -", out, strlen(out), &text);
    free(out), free(err);
    assert_int_equal(RUN(&here, &out, &err, "normalise", example("cube.off"), "--output=-"), 0);
    assert_string_equal(err, "");
    assert_non_null(strstr(out, "defunits"));
    free(out), free(err);
    expect_listing(tcli_scratch, "");

    /* /dev/stdout when standard output is a pipe: the bytes go down the pipe */
    struct stat before;
    assert_int_equal(lstat("/dev/stdout", &before), 0);
    io_opts piped = {.stdout_pipe = true};
    int rc = RUN(&piped, &out, &err, "convert", example("cube.off"), "-o", "/dev/stdout");
    struct stat after;
    bool link_kept = lstat("/dev/stdout", &after) == 0 && S_ISLNK(after.st_mode);
    if (!link_kept && S_ISLNK(before.st_mode) && geteuid() == 0) { /* put the system's link back */
        unlink("/dev/stdout");
        assert_int_equal(symlink("/proc/self/fd/1", "/dev/stdout"), 0);
    }
    if (S_ISLNK(before.st_mode) && !link_kept) fail_msg("/dev/stdout was replaced (and has been put back)");
    assert_int_equal(rc, 0);
    assert_string_equal(err, "");
    expect_bytes("convert -o /dev/stdout into a pipe", out, last_out_size, &binary);
    free(out), free(err);

    /* /dev/fd/1 when standard output is a file */
    assert_int_equal(RUN(NULL, &out, &err, "convert", example("cube.off"), "--to=ascii", "-o", "/dev/fd/1"),
                     0);
    assert_string_equal(err, "");
    expect_bytes("convert -o /dev/fd/1", out, strlen(out), &text);
    free(out), free(err);

    /* binary bytes are refused on a terminal (here the slave side of a pseudo-terminal) */
    int master = posix_openpt(O_RDWR | O_NOCTTY);
    assert_true(master >= 0);
    assert_int_equal(grantpt(master), 0);
    assert_int_equal(unlockpt(master), 0);
    char slave[256];
    snprintf(slave, sizeof slave, "%s", ptsname(master));
    EXPECT(NULL, 2,
           msg("offc: cannot write '%s': it is a terminal, where binary .offb bytes would be garbage; "
               "redirect it, or "
               "write text with --to=ascii\n",
               slave),
           "convert", example("cube.off"), "-o", slave);
    expect_kind(slave, S_IFCHR);
    close(master);
    expect_listing(tcli_scratch, "");
    free(text.data);
    free(binary.data);
}

/* An output that is an input, by any name (the same name, ./name, a symbolic link, a hard
 * link, an --out-dir that names it), is refused unless --overwrite-input says so. */
static void test_output_over_an_input(void **state) {
    (void)state;
    blob cube = file_blob(example("cube.off")), canonical = converted(example("cube.off"), false);
    KEEP(same, "same.off");
    tcli_write(same, cube.data, cube.size);
    assert_int_equal(symlink("same.off", at("alias.off")), 0);
    assert_int_equal(link(same, at("hard.off")), 0);
    char dotted[PATH_MAX + 64];
    snprintf(dotted, sizeof dotted, "%s/./same.off", tcli_scratch);
    const char *outs[] = {same, dotted, at("alias.off"), at("hard.off")};
    for (size_t i = 0; i < sizeof outs / sizeof *outs; i++)
        EXPECT(
            NULL, 2,
            msg("offc: refusing to write '%s': it is the input '%s'; give --overwrite-input to replace it\n",
                outs[i], same),
            "convert", same, "--to=ascii", "-o", outs[i]);
    EXPECT(NULL, 2,
           msg("offc: refusing to write '%s/same.off': it is the input '%s'; give --overwrite-input to "
               "replace it\n",
               tcli_scratch, same),
           "convert", same, "--to=ascii", "--out-dir", tcli_scratch);
    EXPECT(NULL, 2,
           msg("offc: refusing to write '%s': it is the input '%s'; use --in-place to rewrite it\n", dotted,
               same),
           "normalise", same, "-o", dotted);
    expect_file_bytes(same, &cube);
    expect_kind(at("alias.off"), S_IFLNK);
    /* asked for explicitly */
    EXPECT(NULL, 0, "", "convert", same, "--to=ascii", "--overwrite-input", "-o", at("alias.off"));
    expect_file_bytes(same, &canonical);
    expect_kind(at("alias.off"), S_IFLNK);
    expect_listing(tcli_scratch, "alias.off hard.off same.off");
    free(cube.data);
    free(canonical.data);
}

/* ---- a convert killed while it writes ---- */

/* A closed grid of n x n quads split into triangles: big enough that writing its canonical
 * text takes a while. */
static void write_big_object(const char *path, int n) {
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "defunits dimension meters force newtons mass kilos defend\n");
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double x0 = i, x1 = i + 1, y0 = j, y1 = j + 1;
            fprintf(f, "defpoly 0 0 1 3 %g %g 0 %g %g 0 %g %g 0\n", x0, y0, x1, y0, x1, y1);
            fprintf(f, "defpoly 0 0 1 3 %g %g 0 %g %g 0 %g %g 0\n", x0, y0, x1, y1, x0, y1);
        }
    assert_int_equal(fclose(f), 0);
}

/* Whether pid has a file open in the scratch folder other than `input`: its output's
 * temporary (named, or unnamed: "#123 (deleted)"). */
static bool writing_in_scratch(pid_t pid, const char *input) {
    char dir[64];
    snprintf(dir, sizeof dir, "/proc/%d/fd", (int)pid);
    DIR *d = opendir(dir);
    if (!d) return false;
    bool found = false;
    size_t n = strlen(tcli_scratch);
    struct dirent *e;
    while (!found && (e = readdir(d))) {
        char link[PATH_MAX + 64], target[PATH_MAX + 64];
        snprintf(link, sizeof link, "%s/%s", dir, e->d_name);
        ssize_t k = readlink(link, target, sizeof target - 1);
        if (k <= 0) continue;
        target[k] = '\0';
        found = strncmp(target, tcli_scratch, n) == 0 && target[n] == '/' && strcmp(target, input) != 0;
    }
    closedir(d);
    return found;
}

/* Starts `offc convert big.offb --to=ascii -o OUT` and stops it (SIGSTOP) while its output is
 * open.  Returns the stopped pid, or 0 when the run ended before it could be caught. */
static pid_t start_and_catch(const char *input, const char *out) {
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        int null = open("/dev/null", O_RDWR);
        dup2(null, 0), dup2(null, 1), dup2(null, 2);
        execl(tcli_offc, tcli_offc, "convert", input, "--to=ascii", "-o", out, (char *)NULL);
        _exit(127);
    }
    for (;;) {
        if (writing_in_scratch(pid, input)) {
            kill(pid, SIGSTOP);
            int status;
            assert_int_equal(waitpid(pid, &status, WUNTRACED), pid);
            if (WIFSTOPPED(status)) return pid;
            return 0; /* it ended just then */
        }
        int status;
        pid_t w = waitpid(pid, &status, WNOHANG);
        if (w == pid) return 0;
        usleep(200);
    }
}

static void kill_and_wait(pid_t pid, int sig) {
    kill(pid, sig);
    kill(pid, SIGCONT);
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    if (!WIFSIGNALED(status) || WTERMSIG(status) != sig)
        fail_msg("offc was not ended by signal %d (status %d)", sig, status);
}

/* SIGKILL or SIGTERM in the middle of the write leaves no temporary file: the output is
 * either absent (or as it was) or whole. */
static void test_kill_in_the_middle_of_a_write(void **state) {
    (void)state;
    write_big_object(at("big.off"), 220); /* about 97,000 triangles */
    EXPECT(NULL, 0, NULL, "convert", at("big.off"), "-o", at("big.offb"));
    blob whole = {NULL, 0};
    {
        npsoff_ir *ir = NULL;
        npsoff_load_error le;
        blob b = file_blob(at("big.offb"));
        assert_int_equal(npsoff_load_memory(b.data, b.size, &ir, &le), NPSOFF_LOAD_OK);
        char *text;
        assert_int_equal(npsoff_write_ascii(ir, &text, &whole.size), NPSOFF_OK);
        whole.data = malloc(whole.size);
        memcpy(whole.data, text, whole.size);
        npsoff_free(text);
        npsoff_ir_free(ir);
        free(b.data);
    }
    /* A new output, SIGKILL: while stopped in the write, the folder already shows nothing
     * but the inputs (the temporary has no name); after the kill too. */
    pid_t pid = 0;
    for (int tries = 0; tries < 5 && !pid; tries++) {
        unlink(at("out.off"));
        pid = start_and_catch(at("big.offb"), at("out.off"));
    }
    if (!pid) fail_msg("offc finished each time before its write could be caught");
    char names[2048];
    listing(tcli_scratch, names, sizeof names);
    bool clean_while_writing =
        strcmp(names, "big.off big.offb") == 0 || strcmp(names, "big.off big.offb out.off") == 0;
    kill_and_wait(pid, SIGKILL);
    if (!clean_while_writing) fail_msg("while offc was writing, the folder held '%s'", names);
    listing(tcli_scratch, names, sizeof names);
    if (strcmp(names, "big.off big.offb out.off") == 0)
        expect_file_bytes(at("out.off"), &whole); /* linked in just before the kill: whole */
    else
        expect_listing(tcli_scratch, "big.off big.offb");

    /* An existing output, SIGTERM: it is as it was, or whole; nothing else is left. */
    pid = 0;
    for (int tries = 0; tries < 5 && !pid; tries++) {
        tcli_write_text(at("out.off"), "old\n");
        pid = start_and_catch(at("big.offb"), at("out.off"));
    }
    if (!pid) fail_msg("offc finished each time before its write could be caught");
    kill_and_wait(pid, SIGTERM);
    expect_listing(tcli_scratch, "big.off big.offb out.off");
    blob out = file_blob(at("out.off"));
    if (!(out.size == 4 && memcmp(out.data, "old\n", 4) == 0))
        expect_bytes(at("out.off"), out.data, out.size, &whole);
    free(out.data);
    free(whole.data);
}

/* ---- inputs ---- */

static const char device_tail[] = "; offc reads regular files, pipes and FIFOs ('-' for standard input)\n";

/* Every command refuses what is not a file or a stream at once, with the same words: a
 * directory (but lint, which searches it), a character device (one of them endless), a
 * socket, a link loop. */
static void test_input_refused_alike_by_every_command(void **state) {
    (void)state;
    assert_int_equal(mkdir(at("dir"), 0700), 0);
    bool have_mknod = mknod(at("zero"), S_IFCHR | 0666, makedev(1, 5)) == 0;
    int s = socket(AF_UNIX, SOCK_STREAM, 0);
    struct sockaddr_un addr;
    memset(&addr, 0, sizeof addr);
    addr.sun_family = AF_UNIX;
    snprintf(addr.sun_path, sizeof addr.sun_path, "%s", at("sock"));
    assert_int_equal(bind(s, (struct sockaddr *)&addr, sizeof addr), 0);
    assert_int_equal(symlink("loop", at("loop")), 0);
    const char *zero = have_mknod ? at("zero") : "/dev/zero";
    struct {
        const char *path, *why;
    } inputs[] = {
        {at("dir"), "it is a directory\n"},
        {"/dev/zero", msg("it is a character device%s", device_tail)},
        {zero, msg("it is a character device%s", device_tail)},
        {at("sock"), msg("it is a socket%s", device_tail)},
        {at("loop"), "Too many levels of symbolic links\n"},
    };
    io_opts quick = {.timeout = 20};
    for (size_t i = 0; i < sizeof inputs / sizeof *inputs; i++) {
        char want[PATH_MAX * 2];
        snprintf(want, sizeof want, "offc: cannot read '%s': %s", inputs[i].path, inputs[i].why);
        EXPECT(&quick, 2, want, "info", inputs[i].path);
        EXPECT(&quick, 2, want, "normalise", inputs[i].path);
        EXPECT(&quick, 2, want, "convert", inputs[i].path, "-o", at("x.offb"));
        EXPECT(&quick, 2, want, "sim", inputs[i].path);
        if (i > 0) {
            char with_summary[PATH_MAX * 2 + 64];
            snprintf(with_summary, sizeof with_summary, "%s0 errors, 0 warnings in 0 files\n", want);
            EXPECT(&quick, 2, with_summary, "lint", inputs[i].path);
        }
    }
    close(s);
    expect_listing(tcli_scratch, have_mknod ? "dir loop sock zero" : "dir loop sock");
}

/* A command's argument that is a pipe (as `<(cat file)` gives) or a FIFO, and '-': read once,
 * sniffed from the bytes read, by every command. */
static void test_input_streams_read_once(void **state) {
    (void)state;
    blob cube = file_blob(example("cube.off")), binary = converted(example("cube.off"), true);
    tcli_write(at("cube.offb"), binary.data, binary.size);
    const char *commands[][6] = {
        {"info", "%s", NULL},
        {"lint", "%s", NULL},
        {"normalise", "%s", NULL},
        {"sim", "--duration=0.1", "%s", NULL},
        {"convert", "%s", "--to=ascii", "-o", "-", NULL},
    };
    for (int form = 0; form < 2; form++) {
        const blob *bytes = form ? &binary : &cube;
        for (size_t c = 0; c < sizeof commands / sizeof *commands; c++) {
            for (int how = 0; how < 3; how++) {
                /* how 0: /dev/fd/N of a pipe; 1: a FIFO; 2: '-' */
                int p[2];
                assert_int_equal(pipe(p), 0);
                char name[PATH_MAX + 64];
                if (how == 0) snprintf(name, sizeof name, "/dev/fd/%d", p[0]);
                if (how == 1) {
                    snprintf(name, sizeof name, "%s", at("fifo"));
                    assert_int_equal(mkfifo(name, 0600), 0);
                }
                if (how == 2) snprintf(name, sizeof name, "-");
                pid_t writer = fork();
                assert_true(writer >= 0);
                if (writer == 0) {
                    close(p[0]);
                    alarm(60);
                    int fd = how == 1 ? open(name, O_WRONLY) : p[1];
                    if (fd < 0 || write(fd, bytes->data, bytes->size) != (ssize_t)bytes->size) _exit(1);
                    _exit(0);
                }
                close(p[1]);
                const char *argv[8];
                int n = 0;
                for (int k = 0; commands[c][k]; k++)
                    argv[n++] = strcmp(commands[c][k], "%s") == 0 ? name : commands[c][k];
                argv[n] = NULL;
                io_opts o = {.has_in = how == 2, .in_fd = p[0], .timeout = 30};
                char *out, *err;
                int rc = run_offc(&o, &out, &err, argv);
                close(p[0]);
                kill(writer, SIGKILL); /* done already, unless offc did not read it */
                waitpid(writer, NULL, 0);
                if (how == 1) unlink(name);
                if (rc != 0)
                    fail_msg("offc %s of %s (%s): exit %d\n%s", argv[0], name, form ? "binary" : "text", rc,
                             err);
                const char *shown = how == 2 ? "<stdin>" : name;
                if (strcmp(argv[0], "info") == 0) {
                    assert_non_null(strstr(out, "geometry         6 polygons, 8 vertices"));
                    if (!form) assert_true(strncmp(out, shown, strlen(shown)) == 0);
                } else if (strcmp(argv[0], "lint") == 0) {
                    assert_string_equal(err, "0 errors, 0 warnings in 1 file\n");
                } else if (strcmp(argv[0], "sim") == 0) {
                    assert_non_null(strstr(out, "t,object,x,y,z"));
                } else if (strcmp(argv[0], "convert") == 0) {
                    blob want = converted(example("cube.off"), false);
                    expect_bytes("convert of a stream", out, strlen(out), &want);
                    free(want.data);
                } else {
                    assert_non_null(strstr(out, "defunits"));
                }
                free(out);
                free(err);
            }
        }
    }
    /* standard input only once */
    EXPECT(NULL, 2,
           "offc: '-' is given twice, but standard input can be read only once\nTry 'offc lint --help' for "
           "more information.\n",
           "lint", "-", "-");
    EXPECT(NULL, 2,
           "offc: '-' is given twice, but standard input can be read only once\nTry 'offc sim --help' for "
           "more information.\n",
           "sim", "-", "-");
    EXPECT(NULL, 2,
           "offc: standard input ('-') has no name for --out-dir to name its output after; use -o\nTry 'offc "
           "convert "
           "--help' for more information.\n",
           "convert", "-", "--out-dir", at("out"));
    expect_listing(tcli_scratch, "cube.offb");
    free(cube.data);
    free(binary.data);
}

/* `offc lint DIR` that finds nothing to check says so and fails. */
static void test_lint_empty_directory(void **state) {
    (void)state;
    assert_int_equal(mkdir(at("empty"), 0700), 0);
    assert_int_equal(mkdir(at("other"), 0700), 0);
    assert_int_equal(mkdir(at("other/deeper"), 0700), 0);
    tcli_write_text(at("other/notes.txt"), "not an object\n");
    EXPECT(NULL, 2,
           msg("offc: '%s' holds no .off or .offb file\n0 errors, 0 warnings in 0 files\n", at("empty")),
           "lint", at("empty"));
    EXPECT(NULL, 2,
           msg("offc: '%s' holds no .off or .offb file\n0 errors, 0 warnings in 0 files\n", at("other")),
           "lint", at("other"));
    /* one folder with files is enough for the others to be fine */
    tcli_write(at("other/deeper/a.off"), "", 0);
    char *out, *err;
    int rc = RUN(NULL, &out, &err, "lint", at("other"));
    assert_null(strstr(err, "holds no"));
    assert_int_not_equal(rc, 2);
    free(out), free(err);
}

/* normalise reads an .offb for what it is: its canonical text, rewritten. */
static void test_normalise_binary(void **state) {
    (void)state;
    blob binary = converted(example("jet.off"), true), text = converted(example("jet.off"), false);
    tcli_write(at("jet.offb"), binary.data, binary.size);
    tcli_write(at("jet.off"), text.data, text.size);
    char *from_binary, *from_text, *err;
    assert_int_equal(RUN(NULL, &from_binary, &err, "normalise", "--length=feet", at("jet.offb")), 0);
    assert_string_equal(err, "");
    free(err);
    assert_int_equal(RUN(NULL, &from_text, &err, "normalise", "--length=feet", at("jet.off")), 0);
    free(err);
    assert_string_equal(from_binary, from_text);
    assert_non_null(strstr(from_binary, "dimension feet"));
    free(from_binary);
    free(from_text);
    EXPECT(NULL, 2,
           msg("offc: --in-place would turn the binary '%s' into text; write the text with -o\n",
               at("jet.offb")),
           "normalise", "--in-place", at("jet.offb"));
    expect_file_bytes(at("jet.offb"), &binary);
    free(binary.data);
    free(text.data);
}

/* ---- the reader, directly ---- */

/* A stream is read whole up to the limit, and refused past it, with the limit said. */
static void test_stream_limit(void **state) {
    (void)state;
    char block[101];
    memset(block, ' ', sizeof block);
    for (size_t n = 100; n <= 101; n++) {
        int p[2];
        assert_int_equal(pipe(p), 0);
        assert_int_equal(write(p[1], block, n), (ssize_t)n);
        close(p[1]);
        char name[64], why[512];
        snprintf(name, sizeof name, "/dev/fd/%d", p[0]);
        cli_input in;
        bool ok = cli_input_open(&in, name, 100, why, sizeof why);
        close(p[0]);
        if (n == 100) {
            assert_true(ok);
            assert_true(in.stream);
            assert_false(in.binary);
            assert_int_equal(in.size, 100);
            cli_input_close(&in);
        } else {
            assert_false(ok);
            char want[256];
            snprintf(want, sizeof want,
                     "cannot read '%s': more than 100 bytes from a stream, which offc reads whole; save it "
                     "to a file",
                     name);
            assert_string_equal(why, want);
        }
    }
}

/* A regular file: its identity, text kept as a stream, an .offb mapped; the same file by
 * another name has the same identity. */
static void test_reader_regular_files(void **state) {
    (void)state;
    blob binary = converted(example("cube.off"), true);
    tcli_write(at("c.offb"), binary.data, binary.size);
    assert_int_equal(symlink("c.offb", at("l.offb")), 0);
    char why[512];
    cli_input in;
    assert_true(cli_input_open(&in, at("c.offb"), CLI_INPUT_STREAM_MAX, why, sizeof why));
    assert_true(in.binary);
    assert_false(in.stream);
    assert_true(in.id.valid);
    assert_int_equal(in.size, binary.size);
    assert_memory_equal(in.data, binary.data, binary.size);
    cli_file_id other = cli_input_id(at("l.offb")), out = cli_output_id(at("l.offb"));
    assert_true(cli_file_id_equal(&in.id, &other));
    assert_true(cli_file_id_equal(&in.id, &out));
    npsoff_diags *sink = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    assert_int_equal(cli_input_compile(&in, NULL, sink, &ir, why, sizeof why), NPSOFF_OK);
    assert_int_equal(ir->npolygons, 6);
    npsoff_ir_free(ir);
    npsoff_diags_free(sink);
    cli_input_close(&in);
    assert_true(cli_input_open(&in, example("cube.off"), CLI_INPUT_STREAM_MAX, why, sizeof why));
    assert_false(in.binary);
    assert_non_null(in.fp);
    size_t size;
    assert_null(cli_input_source(&in, &size)); /* read back from its path by the renderer */
    cli_input_close(&in);
    cli_file_id none = cli_output_id(at("new.off"));
    assert_false(none.valid);
    free(binary.data);
}

/* ---- the atomic writer, directly ---- */

static const char *const modes[] = {"unnamed (O_TMPFILE)", "named"};

static void test_atomic_replaces_and_keeps_mode(void **state) {
    (void)state;
    for (int named = 0; named < 2; named++) {
        cli_atomic_named_only = named;
        KEEP(path, "a.off");
        tcli_write_text(path, "old");
        assert_int_equal(chmod(path, 0640), 0);
        cli_atomic_step step;
        assert_int_equal(cli_atomic_write(path, "new bytes", 9, &step), 0);
        assert_int_equal(step, CLI_ATOMIC_NONE);
        blob want = {"new bytes", 9};
        expect_file_bytes(path, &want);
        struct stat st;
        assert_int_equal(stat(path, &st), 0);
        assert_int_equal(st.st_mode & 07777, 0640);
        /* a new file gets 0666 less the umask */
        mode_t mask = umask(022);
        assert_int_equal(cli_atomic_write(at("new.off"), "", 0, NULL), 0);
        umask(mask);
        assert_int_equal(stat(at("new.off"), &st), 0);
        assert_int_equal(st.st_mode & 07777, 0644);
        assert_int_equal(st.st_size, 0);
        /* not for anything but a regular file or a new name: the caller resolves links */
        assert_int_equal(symlink("a.off", at("link.off")), 0);
        assert_int_equal(cli_atomic_write(at("link.off"), "x", 1, NULL), EINVAL);
        expect_kind(at("link.off"), S_IFLNK);
        assert_int_equal(mkdir(at("folder"), 0700), 0);
        assert_int_equal(cli_atomic_write(at("folder"), "x", 1, NULL), EISDIR);
        expect_listing(tcli_scratch, "a.off folder link.off new.off");
        unlink(at("link.off")), unlink(at("new.off")), rmdir(at("folder"));
        (void)modes;
    }
}

/* Whatever step fails, the original is untouched and no temporary is left, either way. */
static void test_atomic_failures_leave_original(void **state) {
    (void)state;
    static const cli_atomic_step steps[] = {CLI_ATOMIC_CREATE, CLI_ATOMIC_WRITE, CLI_ATOMIC_MODE,
                                            CLI_ATOMIC_SYNC, CLI_ATOMIC_RENAME};
    KEEP(path, "keep.off");
    blob original = {"original bytes\n", 15};
    tcli_write(path, original.data, original.size);
    for (int named = 0; named < 2; named++) {
        cli_atomic_named_only = named;
        for (size_t i = 0; i < sizeof steps / sizeof *steps; i++) {
            cli_atomic_fail_at = steps[i];
            cli_atomic_step failed;
            if (cli_atomic_write(path, "replacement", 11, &failed) != EIO || failed != steps[i])
                fail_msg("%s: a failure at '%s' was not reported as such", modes[named],
                         cli_atomic_step_name(steps[i]));
            expect_file_bytes(path, &original);
            expect_listing(tcli_scratch, "keep.off");
            /* and for a new name, nothing is made */
            assert_int_equal(cli_atomic_write(at("new.off"), "replacement", 11, &failed), EIO);
            expect_listing(tcli_scratch, "keep.off");
        }
        cli_atomic_fail_at = CLI_ATOMIC_NONE;
    }
}

/* A signal in the middle of a write (SIGTERM, SIGINT, SIGHUP) leaves the original and no
 * temporary, for the unnamed way (there is none to leave) and the named way (its handler
 * removes it); then the program dies of the signal as it would have.  An ignored signal
 * stays ignored. */
static void test_atomic_signal_leaves_nothing(void **state) {
    (void)state;
    static const int sigs[] = {SIGTERM, SIGINT, SIGHUP};
    static const cli_atomic_step at_steps[] = {CLI_ATOMIC_WRITE, CLI_ATOMIC_SYNC, CLI_ATOMIC_RENAME};
    KEEP(path, "keep.off");
    blob original = {"original bytes\n", 15};
    tcli_write(path, original.data, original.size);
    for (int named = 0; named < 2; named++)
        for (size_t s = 0; s < sizeof sigs / sizeof *sigs; s++)
            for (size_t k = 0; k < sizeof at_steps / sizeof *at_steps; k++) {
                pid_t pid = fork();
                assert_true(pid >= 0);
                if (pid == 0) {
                    signal(sigs[s], SIG_DFL);
                    cli_atomic_named_only = named;
                    cli_atomic_raise_at = at_steps[k];
                    cli_atomic_raise_signal = sigs[s];
                    cli_atomic_write(path, "replacement", 11, NULL);
                    _exit(0); /* not reached: the signal ends it */
                }
                int status;
                assert_int_equal(waitpid(pid, &status, 0), pid);
                if (!WIFSIGNALED(status) || WTERMSIG(status) != sigs[s])
                    fail_msg("%s, signal %d at '%s': the writer was not ended by it (status %d)",
                             modes[named], sigs[s], cli_atomic_step_name(at_steps[k]), status);
                expect_file_bytes(path, &original);
                expect_listing(tcli_scratch, "keep.off");
            }
    /* ignored: the write goes on to the end */
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        signal(SIGTERM, SIG_IGN);
        cli_atomic_named_only = true;
        cli_atomic_raise_at = CLI_ATOMIC_WRITE;
        cli_atomic_raise_signal = SIGTERM;
        _exit(cli_atomic_write(path, "replacement", 11, NULL) == 0 ? 0 : 1);
    }
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    blob replaced = {"replacement", 11};
    expect_file_bytes(path, &replaced);
    expect_listing(tcli_scratch, "keep.off");
}

int main(int argc, char **argv) {
    (void)argc;
    tcli_init(argv[0], "offc-io");
    /* The runs change folder, so the driver and the examples are named absolutely. */
    char abs[PATH_MAX];
    if (realpath(tcli_offc, abs)) snprintf(tcli_offc, sizeof tcli_offc, "%s", abs);
    if (!getcwd(repo, sizeof repo)) return 1;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_output_regular_and_new, setup, teardown),
        cmocka_unit_test_setup_teardown(test_output_fifo_read_by_a_child, setup, teardown),
        cmocka_unit_test_setup_teardown(test_output_symlinks, setup, teardown),
        cmocka_unit_test_setup_teardown(test_output_character_device, setup, teardown),
        cmocka_unit_test_setup_teardown(test_output_directory, setup, teardown),
        cmocka_unit_test_setup_teardown(test_output_read_only_folder, setup, teardown),
        cmocka_unit_test_setup_teardown(test_output_full_file_system, setup, teardown),
        cmocka_unit_test_setup_teardown(test_output_socket, setup, teardown),
        cmocka_unit_test_setup_teardown(test_output_dash_and_standard_output, setup, teardown),
        cmocka_unit_test_setup_teardown(test_output_over_an_input, setup, teardown),
        cmocka_unit_test_setup_teardown(test_kill_in_the_middle_of_a_write, setup, teardown),
        cmocka_unit_test_setup_teardown(test_input_refused_alike_by_every_command, setup, teardown),
        cmocka_unit_test_setup_teardown(test_input_streams_read_once, setup, teardown),
        cmocka_unit_test_setup_teardown(test_lint_empty_directory, setup, teardown),
        cmocka_unit_test_setup_teardown(test_normalise_binary, setup, teardown),
        cmocka_unit_test_setup_teardown(test_stream_limit, setup, teardown),
        cmocka_unit_test_setup_teardown(test_reader_regular_files, setup, teardown),
        cmocka_unit_test_setup_teardown(test_atomic_replaces_and_keeps_mode, setup, teardown),
        cmocka_unit_test_setup_teardown(test_atomic_failures_leave_original, setup, teardown),
        cmocka_unit_test_setup_teardown(test_atomic_signal_leaves_nothing, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
