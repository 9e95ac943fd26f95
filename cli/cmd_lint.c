/* cmd_lint.c - `offc lint`: check files, directories of *.off and *.offb files, or standard input. */
#ifndef _POSIX_C_SOURCE /* the Makefile defines it; a bare compiler command may not */
#define _POSIX_C_SOURCE 200809L
#endif

#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <stdint.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "commands.h"
#include "exitcodes.h"
#include "input.h"
#include "options.h"
#include "npsoff/compiler.h"
#include "render.h"
#include "suggest.h"

const char cmd_lint_usage[] =
    "usage: offc lint [options] FILE|DIR...\n"
    "\n"
    "Check NPSOFF files.  A directory is searched for *.off and *.offb files (one with none\n"
    "is an error, exit 2); '-' reads standard input, and a pipe or FIFO is read once.  A\n"
    "binary .offb file (known by its content, whatever its name) is loaded, and a file the\n"
    "loader rejects is a [bad-binary] error.  A device or a socket is refused.\n"
    "\n"
    "Options:\n"
    "  --format=FORMAT   text (default, on stderr), json or sarif (on stdout)\n"
    "  --werror          treat warnings as errors\n"
    "  --disable=RULE    switch RULE off (repeatable; also a comma-separated list)\n"
    "  --verbose         also report notes on what was computed or assumed\n"
    "  --color=WHEN      auto (default), always or never\n"
    "  -j, --jobs=N      threads for a large file (default: the processors online, at most 8;\n"
    "                    1: one pass): the output is the same whatever N\n"
    "  -q, --quiet       no summary line (a file past the limit of 1000 diagnostics still\n"
    "                    says how many more it had)\n"
    "  -h, --help        show this help\n";

typedef struct lint_run {
    npsoff_lint_options options;
    bool disabled[NPSOFF_RULE_COUNT];
    cli_render render;
    bool failed; /* a file could not be read: exit 2, whatever the diagnostics say */
} lint_run;

static const char *const format_names[] = {"text", "json", "sarif"}; /* cli_format order */
enum color_when { COLOR_AUTO, COLOR_ALWAYS, COLOR_NEVER };
static const char *const color_names[] = {"auto", "always", "never"};
static const char *const option_names[] = {"--format", "--werror", "--disable", "--verbose",
                                           "--color",  "--quiet",  "--jobs",    "--help"};
#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

static int usage_error(const char *what, const char *word, const char *const *choices, size_t n) {
    const char *guess = cli_suggest(word, choices, n);
    fprintf(stderr, "offc: unknown %s '%s'", what, word);
    if (guess) fprintf(stderr, "; did you mean '%s'?", guess);
    fputs("\nTry 'offc lint --help' for more information.\n", stderr);
    return CLI_EXIT_USAGE;
}

static int choose(const char *what, const char *value, const char *const *choices, size_t n) {
    for (size_t i = 0; i < n; i++)
        if (strcmp(value, choices[i]) == 0) return (int)i;
    usage_error(what, value, choices, n);
    return -1;
}

/* "--disable=a,b" and repeated --disable both land here; the list is split in place. */
static bool disable_rules(lint_run *run, char *list) {
    const char *names[NPSOFF_RULE_COUNT];
    for (int i = 0; i < NPSOFF_RULE_COUNT; i++)
        names[i] = npsoff_rule_name((npsoff_rule)i);
    for (char *name = list;;) {
        char *comma = strchr(name, ',');
        if (comma) *comma = '\0';
        npsoff_rule rule = npsoff_rule_lookup(name);
        if (rule == NPSOFF_RULE_COUNT) {
            usage_error("rule", name, names, NPSOFF_RULE_COUNT);
            return false;
        }
        run->disabled[rule] = true;
        if (!comma) return true;
        name = comma + 1;
    }
}

/* Report a file that could not be linted; the run then exits 2. */
static void fail(lint_run *run, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void fail(lint_run *run, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    fputs("offc: ", stderr);
    vfprintf(stderr, fmt, ap);
    putc('\n', stderr);
    va_end(ap);
    run->failed = true;
}

/* Lint one file, then render and forget its diagnostics: one sink per file keeps memory
 * bounded over thousands of files. */
static void lint_one(lint_run *run, const char *path) {
    cli_input in;
    char why[PATH_MAX + 256];
    if (!cli_input_open(&in, path, CLI_INPUT_STREAM_MAX, why, sizeof why)) {
        fail(run, "%s", why);
        return;
    }
    npsoff_diags *sink = npsoff_diags_new(0);
    if (!sink) {
        fail(run, "out of memory while linting '%s'", in.name);
        cli_input_close(&in);
        return;
    }
    for (int i = 0; i < NPSOFF_RULE_COUNT; i++)
        if (run->disabled[i]) npsoff_diags_disable(sink, (npsoff_rule)i);
    npsoff_status status = cli_input_lint(&in, &run->options, sink, why, sizeof why);
    if (status == NPSOFF_ERR_IO) {
        fail(run, "%s", why);
    } else if (status != NPSOFF_OK) {
        fail(run, "cannot lint '%s': %s", in.name, npsoff_status_string(status));
    } else {
        if (!npsoff_diags_ok(sink)) fail(run, "out of memory: diagnostics for '%s' were lost", in.name);
        size_t size;
        const void *source = cli_input_source(&in, &size);
        cli_render_file(&run->render, in.name, sink, source, size);
    }
    npsoff_diags_free(sink);
    cli_input_close(&in);
}

static int compare_names(const void *a, const void *b) {
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static bool is_off_name(const char *name) {
    size_t n = strlen(name);
    return (n >= 4 && strcmp(name + n - 4, ".off") == 0) || (n >= 5 && strcmp(name + n - 5, ".offb") == 0);
}

static char *join_path(const char *dir, const char *name) {
    size_t n = strlen(dir), m = strlen(name);
    bool slash = n > 0 && dir[n - 1] == '/';
    char *path = malloc(n + !slash + m + 1);
    if (path) snprintf(path, n + !slash + m + 1, "%s%s%s", dir, slash ? "" : "/", name);
    return path;
}

static void lint_dir(lint_run *run, const char *dir);

/* lstat, so a symlink to a directory is never followed (no loops); a symlink to a *.off or
 * *.offb file is linted like the file. */
static void lint_entry(lint_run *run, const char *path, const char *name) {
    struct stat st;
    if (lstat(path, &st) != 0)
        fail(run, "cannot read '%s': %s", path, strerror(errno));
    else if (S_ISDIR(st.st_mode))
        lint_dir(run, path);
    else if (is_off_name(name)) {
        if (S_ISLNK(st.st_mode) && stat(path, &st) != 0)
            fail(run, "cannot read '%s': %s", path, strerror(errno));
        else if (S_ISREG(st.st_mode))
            lint_one(run, path);
    }
}

/* Names are read and the directory closed before descending, so deep trees do not hold one
 * open descriptor per level; sorting makes the output the same on every file system. */
static void lint_dir(lint_run *run, const char *dir) {
    DIR *dp = opendir(dir);
    if (!dp) {
        fail(run, "cannot read '%s': %s", dir, strerror(errno));
        return;
    }
    char **names = NULL;
    size_t n = 0, cap = 0;
    struct dirent *e;
    while ((errno = 0, e = readdir(dp)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
        if (n == cap) {
            size_t bigger_cap = cap ? cap * 2 : 64;
            char **bigger = realloc(names, bigger_cap * sizeof *names);
            if (!bigger) break;
            names = bigger;
            cap = bigger_cap;
        }
        if ((names[n] = strdup(e->d_name)) == NULL) break;
        n++;
    }
    if (e) /* the loop stopped early */
        fail(run, "out of memory reading '%s'", dir);
    else if (errno)
        fail(run, "cannot read '%s': %s", dir, strerror(errno));
    closedir(dp);
    if (n > 0) qsort(names, n, sizeof *names, compare_names); /* names is NULL when n == 0 */
    for (size_t i = 0; i < n; i++) {
        char *path = join_path(dir, names[i]);
        if (path)
            lint_entry(run, path, names[i]);
        else
            fail(run, "out of memory in '%s'", dir);
        free(path);
        free(names[i]);
    }
    free(names);
}

/* A path named on the command line is followed even through a symlink, and linted whatever
 * its name; only directories are filtered to *.off and *.offb. */
static void lint_arg(lint_run *run, const char *path) {
    struct stat st;
    if (strcmp(path, "-") != 0 && stat(path, &st) == 0 && S_ISDIR(st.st_mode)) {
        /* A folder with nothing to check is a mistake (a wrong path, a glob that matched
         * nothing), not a clean run. */
        uint64_t before = run->render.files;
        bool failed_before = run->failed;
        lint_dir(run, path);
        if (run->render.files == before && run->failed == failed_before)
            fail(run, "'%s' holds no .off or .offb file", path);
    } else {
        lint_one(run, path); /* the reader says why it cannot be read, if it cannot */
    }
}

/* no-color.org: set and not empty means no colour. */
static bool want_color(enum color_when when) {
    const char *no_color = getenv("NO_COLOR");
    return when == COLOR_ALWAYS ||
           (when == COLOR_AUTO && isatty(fileno(stderr)) && !(no_color && no_color[0]));
}

int cmd_lint(int argc, char **argv) {
    lint_run run;
    cli_render_options render = {CLI_FORMAT_TEXT, false, false, false};
    int color = COLOR_AUTO, nfiles = 0;
    bool options_done = false;
    memset(&run, 0, sizeof run);
    run.options.threads = cli_default_jobs();
    /* Options may come between the files; the files are gathered at the front of argv. */
    for (int i = 1; i < argc; i++) {
        char *arg = argv[i];
        char *value;
        if (options_done || arg[0] != '-' || arg[1] == '\0')
            argv[nfiles++] = arg;
        else if (strcmp(arg, "--") == 0)
            options_done = true;
        else if (strcmp(arg, "--werror") == 0)
            render.werror = true;
        else if (strcmp(arg, "--verbose") == 0)
            run.options.verbose = true;
        else if (strcmp(arg, "-q") == 0 || strcmp(arg, "--quiet") == 0)
            render.quiet = true;
        else if (strcmp(arg, "-j") == 0 && i + 1 < argc) {
            if (!cli_parse_jobs("lint", argv[++i], &run.options.threads)) return CLI_EXIT_USAGE;
        } else if (strncmp(arg, "-j", 2) == 0 && arg[2] >= '0' && arg[2] <= '9') {
            if (!cli_parse_jobs("lint", arg + 2, &run.options.threads)) return CLI_EXIT_USAGE;
        } else if ((value = cli_option_value(argc, argv, &i, "--jobs")) != NULL) {
            if (!cli_parse_jobs("lint", value, &run.options.threads)) return CLI_EXIT_USAGE;
        } else if ((value = cli_option_value(argc, argv, &i, "--format")) != NULL) {
            int f = choose("format", value, format_names, COUNT(format_names));
            if (f < 0) return CLI_EXIT_USAGE;
            render.format = (cli_format)f;
        } else if ((value = cli_option_value(argc, argv, &i, "--color")) != NULL) {
            if ((color = choose("colour mode", value, color_names, COUNT(color_names))) < 0)
                return CLI_EXIT_USAGE;
        } else if ((value = cli_option_value(argc, argv, &i, "--disable")) != NULL) {
            if (!disable_rules(&run, value)) return CLI_EXIT_USAGE;
        } else {
            arg[strcspn(arg, "=")] = '\0'; /* "--frmat=json" is a mistyped "--format" */
            return usage_error("option", arg, option_names, COUNT(option_names));
        }
    }
    if (cli_input_count_stdin((const char *const *)argv, nfiles) > 1) {
        fputs("offc: '-' is given twice, but standard input can be read only once\n"
              "Try 'offc lint --help' for more information.\n",
              stderr);
        return CLI_EXIT_USAGE;
    }
    if (nfiles == 0) {
        fputs("offc: 'lint' needs a FILE or DIR ('-' for standard input)\n"
              "Try 'offc lint --help' for more information.\n",
              stderr);
        return CLI_EXIT_USAGE;
    }
    render.color = want_color((enum color_when)color);

    cli_render_begin(&run.render, &render);
    for (int i = 0; i < nfiles; i++)
        lint_arg(&run, argv[i]);
    cli_render_end(&run.render);
    if (run.failed) return CLI_EXIT_USAGE;
    return run.render.errors ? CLI_EXIT_ERRORS : CLI_EXIT_OK;
}
