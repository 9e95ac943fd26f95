/* test_commands.c - the words of the command line: a command's other spelling (`offc
 * normalize`), an option renamed so that one word means one thing (normalise's --units, its
 * old --to kept), and what a command says when it stops showing diagnostics. */
#define _GNU_SOURCE
#include "testcli.h"

/* `offc normalize` is `offc normalise`: the same bytes, the same help, and `offc --help`
 * says so; a misspelling of either is told the nearest. */
static void test_normalize_is_normalise(void **state) {
    (void)state;
    char *out1, *err1, *out2, *err2;
    assert_int_equal(TCLI_RUN(NULL, &out1, &err1, "normalise", "examples/auv.off"), 0);
    assert_int_equal(TCLI_RUN(NULL, &out2, &err2, "normalize", "examples/auv.off"), 0);
    assert_true(strlen(out1) > 1000);
    assert_string_equal(out2, out1);
    assert_string_equal(err2, "");
    free(out1), free(err1), free(out2), free(err2);

    assert_int_equal(TCLI_RUN(NULL, &out1, &err1, "help", "normalise"), 0);
    assert_int_equal(TCLI_RUN(NULL, &out2, &err2, "help", "normalize"), 0);
    assert_string_equal(out2, out1);
    assert_non_null(strstr(out1, "'offc normalize' is the same command."));
    free(out2), free(err2);
    assert_int_equal(TCLI_RUN(NULL, &out2, &err2, "normalize", "--help"), 0);
    assert_string_equal(out2, out1);
    free(out1), free(err1), free(out2), free(err2);

    assert_int_equal(TCLI_RUN(NULL, &out1, &err1, "--help"), 0);
    assert_non_null(strstr(out1,
                           "\n   normalise  rewrite a file into other units, keeping its comments and layout "
                           "(also: normalize)\n"));
    free(out1), free(err1);

    /* A usage error of the alias is the command's own. */
    assert_int_equal(TCLI_RUN(NULL, &out1, &err1, "normalize", "--lenght=feet", "examples/cube.off"), 2);
    assert_string_equal(err1, "offc: unknown option '--lenght'; did you mean '--length'?\n"
                              "Try 'offc normalise --help' for more information.\n");
    free(out1), free(err1);
    assert_int_equal(TCLI_RUN(NULL, &out1, &err1, "normalze", "examples/cube.off"), 2);
    assert_string_equal(err1, "offc: 'normalze' is not an offc command; did you mean 'normalize'?\n"
                              "Run 'offc --help' for the list of commands.\n");
    free(out1), free(err1);
}

/* normalise's target is --units (convert's --to is a format); --to=si, the old spelling, does
 * the same, and both refuse anything but 'si' with the options that choose other units. */
static void test_units_option(void **state) {
    (void)state;
    char *plain, *units, *to, *err;
    assert_int_equal(TCLI_RUN(NULL, &plain, &err, "normalise", "examples/auv.off"), 0);
    free(err);
    assert_int_equal(TCLI_RUN(NULL, &units, &err, "normalise", "--units=si", "examples/auv.off"), 0);
    free(err);
    assert_int_equal(TCLI_RUN(NULL, &to, &err, "normalise", "--to", "si", "examples/auv.off"), 0);
    free(err);
    assert_string_equal(units, plain);
    assert_string_equal(to, plain);
    free(plain), free(units), free(to);
    /* The units option still applies before a quantity's own: --length wins over --units. */
    assert_int_equal(
        TCLI_RUN(NULL, &units, &err, "normalise", "--length=feet", "--units", "si", "examples/auv.off"), 0);
    assert_non_null(strstr(units, "dimension meters"));
    free(units), free(err);

    static const struct {
        const char *option, *message;
    } refused[] = {
        {"--units=imperial",
         "offc: unknown units 'imperial': --units takes 'si' (--length, --force, --mass, --time "
         "and --angle choose others)\n"},
        {"--to=imperial",
         "offc: unknown units 'imperial': --to takes 'si' (--length, --force, --mass, --time "
         "and --angle choose others)\n"},
    };
    for (size_t i = 0; i < 2; i++) {
        char *out, *msg;
        assert_int_equal(TCLI_RUN(NULL, &out, &msg, "normalise", refused[i].option, "examples/cube.off"), 2);
        assert_memory_equal(msg, refused[i].message, strlen(refused[i].message));
        assert_string_equal(msg + strlen(refused[i].message),
                            "Try 'offc normalise --help' for more information.\n");
        assert_string_equal(out, "");
        free(out), free(msg);
    }
    /* A mistyped option is told the new name. */
    char *out, *msg;
    assert_int_equal(TCLI_RUN(NULL, &out, &msg, "normalise", "--unit=si", "examples/cube.off"), 2);
    assert_memory_equal(msg, "offc: unknown option '--unit'; did you mean '--units'?\n", 54);
    free(out), free(msg);
    assert_int_equal(TCLI_RUN(NULL, &out, &msg, "help", "normalise"), 0);
    assert_non_null(strstr(out, "  --units=si        the target units"));
    assert_non_null(strstr(out, "--to=si is the old spelling"));
    free(out), free(msg);
}

/* 1500 bad lines: the sink keeps 1000 diagnostics.  lint's summary says how many more there
 * were; convert, which prints no summary, and lint -q say it for the file instead. */
static void test_diagnostics_past_the_limit(void **state) {
    (void)state;
    size_t n = 1500;
    char *text = malloc(n * 2 + 1);
    assert_non_null(text);
    for (size_t i = 0; i < n; i++)
        memcpy(text + 2 * i, "@\n", 2);
    text[2 * n] = '\0';
    const char *path = tcli_spit("many.off", text);
    free(text);

    char *out, *err, want[512];
    /* 1500 errors and the missing-units warning; 1000 shown. */
    snprintf(want, sizeof want, "%s: 1500 errors, 1 warning (501 more diagnostics not shown)\n", path);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "convert", path, "-o", at("many.offb")), 1);
    size_t len = strlen(err), wlen = strlen(want);
    assert_true(len > wlen);
    assert_string_equal(err + len - wlen, want);
    /* Exactly the 1000 kept are shown, each with its source and caret lines: the first 1000
     * errors (the warning, found after them, is among those dropped). */
    size_t lines = 0, shown = 0;
    for (const char *p = err; *p; p++)
        lines += *p == '\n';
    for (const char *p = err; (p = strstr(p, ": error: ")) != NULL; p++)
        shown++;
    assert_int_equal(shown, 1000);
    assert_int_equal(lines, 1000 * 3 + 1);
    free(out), free(err);

    assert_int_equal(TCLI_RUN(NULL, &out, &err, "lint", "-q", path), 1);
    len = strlen(err);
    assert_string_equal(err + len - wlen, want);
    free(out), free(err);

    /* Without -q the summary says it, once. */
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "lint", path), 1);
    len = strlen(err);
    static const char summary[] = "1500 errors, 1 warning in 1 file (501 more diagnostics not shown)\n";
    assert_string_equal(err + len - strlen(summary), summary);
    assert_null(strstr(err, "1 warning (501"));
    free(out), free(err);

    /* --werror counts the warning as an error there too. */
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "lint", "-q", "--werror", path), 1);
    snprintf(want, sizeof want, "%s: 1501 errors, 0 warnings (501 more diagnostics not shown)\n", path);
    len = strlen(err);
    wlen = strlen(want);
    assert_true(len > wlen);
    assert_string_equal(err + len - wlen, want);
    free(out), free(err);

    /* Under the limit nothing is added. */
    const char *few = tcli_spit("few.off", "@\n");
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "convert", few, "-o", at("few.offb")), 1);
    assert_null(strstr(err, "not shown"));
    free(out), free(err);
}

int main(int argc, char **argv) {
    (void)argc;
    tcli_init(argv[0], "offc-commands");
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_normalize_is_normalise),
        cmocka_unit_test(test_units_option),
        cmocka_unit_test_setup_teardown(test_diagnostics_past_the_limit, tcli_scratch_setup,
                                        tcli_scratch_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
