/* golden.c - golden tests: run `offc lint` on every input under a folder and compare its exact
 * output with the reviewed expectations beside it:
 *   NAME.off   the input
 *   NAME.txt   the text report (stderr, no colour), then a last line "exit: N"
 *   NAME.json  the JSON report (stdout)
 *   NAME.args  optional: extra lint options, one per line (e.g. --verbose)
 * Inputs in a folder named info/ are run through `offc info` instead: NAME.txt is its text
 * output (stdout), then its diagnostics after a line "--- stderr", then "exit: N"; NAME.json
 * its JSON output (the diagnostics are the same either way).
 * With GOLDEN_UPDATE=1 in the environment the expectations are rewritten instead: review the
 * diff by hand before committing, never regenerate blindly. */
#define _GNU_SOURCE
#include <dirent.h>
#include <fcntl.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

static const char *offc;
static int updating;

typedef struct golden_case {
    char path[1024]; /* the .off input */
    char name[1100];
} golden_case;

/* Reads a whole file; NULL if it does not exist. */
static char *slurp(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    for (;;) {
        if (n + 4096 > cap) buf = realloc(buf, cap *= 2);
        size_t r = fread(buf + n, 1, cap - n - 1, f);
        n += r;
        if (r == 0) break;
    }
    fclose(f);
    buf[n] = '\0';
    if (len) *len = n;
    return buf;
}

static void spit(const char *path, const char *data, size_t len) {
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(data, 1, len, f), len);
    assert_int_equal(fclose(f), 0);
}

/* Runs offc with args; captures stdout and stderr into malloc'd strings; returns exit code. */
static int run_offc(char *const args[], char **out, char **err) {
    char out_path[] = "/tmp/offc-golden-out-XXXXXX", err_path[] = "/tmp/offc-golden-err-XXXXXX";
    int fo = mkstemp(out_path), fe = mkstemp(err_path);
    assert_true(fo >= 0 && fe >= 0);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        dup2(fo, 1);
        dup2(fe, 2);
        int devnull = open("/dev/null", O_RDONLY);
        dup2(devnull, 0);
        execv(offc, args);
        _exit(127);
    }
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    close(fo);
    close(fe);
    *out = slurp(out_path, NULL);
    *err = slurp(err_path, NULL);
    unlink(out_path);
    unlink(err_path);
    assert_true(WIFEXITED(status));
    return WEXITSTATUS(status);
}

/* Compares got with the expectation file, or rewrites it when updating. */
static void expect_file(const char *expected_path, const char *got) {
    if (updating) {
        spit(expected_path, got, strlen(got));
        return;
    }
    char *want = slurp(expected_path, NULL);
    if (!want) fail_msg("missing expectation %s (run make golden-update and review it)", expected_path);
    if (strcmp(want, got) != 0) {
        print_error("--- expected %s\n%s--- got\n%s", expected_path, want, got);
        free(want);
        fail_msg("output differs from %s", expected_path);
    }
    free(want);
}

static void test_golden(void **state) {
    golden_case *gc = *state;
    char base[1024];
    snprintf(base, sizeof base, "%.*s", (int)(strlen(gc->path) - 4), gc->path);
    char txt[1100], json[1100];
    snprintf(txt, sizeof txt, "%s.txt", base);
    snprintf(json, sizeof json, "%s.json", base);

    /* Extra options from NAME.args, one per line. */
    char args_path[1100], *extra[8] = {NULL};
    int nextra = 0;
    snprintf(args_path, sizeof args_path, "%s.args", base);
    char *args_text = slurp(args_path, NULL);
    for (char *line = args_text ? strtok(args_text, "\n") : NULL; line && nextra < 8;
         line = strtok(NULL, "\n"))
        extra[nextra++] = line;

    char *out, *err;
    if (strstr(gc->path, "/info/")) {
        char *info_args[8] = {(char *)offc, "info", gc->path, NULL};
        char *json_info_args[8] = {(char *)offc, "info", "--format=json", gc->path, NULL};
        int rc = run_offc(info_args, &out, &err);
        size_t n = strlen(out) + strlen(err) + 64;
        char *report = malloc(n);
        snprintf(report, n, "%s--- stderr\n%sexit: %d\n", out, err, rc);
        expect_file(txt, report);
        free(report);
        char *jout, *jerr;
        int rc2 = run_offc(json_info_args, &jout, &jerr);
        assert_string_equal(jerr, err); /* the format never changes the diagnostics */
        assert_int_equal(rc2, rc);
        expect_file(json, jout);
        free(out), free(err), free(jout), free(jerr), free(args_text);
        return;
    }
    char *text_args[16] = {(char *)offc, "lint", "--color=never"};
    char *json_args[16] = {(char *)offc, "lint", "--format=json"};
    for (int i = 0; i < nextra; i++)
        text_args[3 + i] = json_args[3 + i] = extra[i];
    text_args[3 + nextra] = json_args[3 + nextra] = gc->path;
    int rc = run_offc(text_args, &out, &err);
    size_t n = strlen(err);
    char *report = malloc(n + 32);
    snprintf(report, n + 32, "%sexit: %d\n", err, rc);
    assert_string_equal(out, ""); /* text reports go to stderr only */
    expect_file(txt, report);
    free(report);
    free(out);
    free(err);

    int rc2 = run_offc(json_args, &out, &err);
    assert_string_equal(err, "");
    assert_int_equal(rc2, rc); /* the format never changes the verdict */
    expect_file(json, out);
    free(out);
    free(err);
    free(args_text);
}

static int by_name(const void *a, const void *b) {
    return strcmp(((const golden_case *)a)->path, ((const golden_case *)b)->path);
}

/* Collects every .off under dir, recursively. */
static void collect(const char *dir, golden_case **cases, size_t *n, size_t *cap) {
    DIR *d = opendir(dir);
    if (!d) return;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.') continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        struct stat st;
        if (stat(path, &st) != 0) continue;
        if (S_ISDIR(st.st_mode)) {
            collect(path, cases, n, cap);
        } else {
            size_t len = strlen(path);
            if (len > 4 && strcmp(path + len - 4, ".off") == 0) {
                if (*n == *cap) *cases = realloc(*cases, (*cap = *cap ? *cap * 2 : 64) * sizeof **cases);
                snprintf((*cases)[*n].path, sizeof(*cases)[*n].path, "%s", path);
                snprintf((*cases)[*n].name, sizeof(*cases)[*n].name, "golden %s", path);
                (*n)++;
            }
        }
    }
    closedir(d);
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: golden OFFC DIR\n");
        return 2;
    }
    offc = argv[1];
    updating = getenv("GOLDEN_UPDATE") != NULL;
    golden_case *cases = NULL;
    size_t n = 0, cap = 0;
    collect(argv[2], &cases, &n, &cap);
    if (n == 0) {
        fprintf(stderr, "golden: no .off files under %s\n", argv[2]);
        return 1;
    }
    qsort(cases, n, sizeof *cases, by_name);
    struct CMUnitTest *tests = calloc(n, sizeof *tests);
    for (size_t i = 0; i < n; i++) {
        tests[i].name = cases[i].name;
        tests[i].test_func = test_golden;
        tests[i].initial_state = &cases[i];
    }
    int failed = _cmocka_run_group_tests("golden", tests, n, NULL, NULL);
    free(tests);
    free(cases);
    return failed;
}
