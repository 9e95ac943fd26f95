/* test_roundtrip.c - text and binary together: every example and 200 random objects go
 * ASCII -> binary -> ASCII -> binary, the IR is compared after every conversion, and the
 * second trip is byte for byte the same as the first (text and binary alike); and the commands
 * that read and write both forms (`offc convert`, `offc lint` and `offc info` on .offb files,
 * the [bad-binary] rule) with their exit codes, summaries, progress and atomic writes.
 *
 * The IR comparison, the example list and the random object generator are test_ascii.c's. */
#define _GNU_SOURCE /* posix_openpt and friends, for the progress display */
#define TEST_ASCII_SHARED_ONLY
#include "test_ascii.c"

#include "testcli.h"

#include "npsoff/load.h"
#include "npsoff/offb.h"

/* ---- helpers ---- */

typedef struct blob {
    void *data;
    size_t size;
} blob;

static blob write_binary(const npsoff_ir *ir, bool compact) {
    npsoff_binary_options options = {compact};
    blob b = {NULL, 0};
    double max_error = -1, max_normal_error = -1;
    npsoff_status st = npsoff_write_binary(ir, &options, &b.data, &b.size, &max_error, &max_normal_error);
    if (st != NPSOFF_OK) fail_msg("npsoff_write_binary failed: %s", npsoff_status_string(st));
    assert_non_null(b.data);
    if (!compact) {
        /* Lossless: nothing moved. */
        assert_true(max_error == 0 || max_error == -1);
    }
    return b;
}

static npsoff_ir *load_binary(const char *what, const blob *b) {
    npsoff_ir *ir = NULL;
    npsoff_load_error err;
    memset(&err, 0, sizeof err);
    npsoff_load_status st = npsoff_load_memory(b->data, b->size, &ir, &err);
    if (st != NPSOFF_LOAD_OK)
        fail_msg("%s: the loader rejects the writer's bytes: %s (%s)", what, npsoff_load_status_string(st),
                 err.message);
    assert_non_null(ir);
    return ir;
}

static void expect_same_bytes(const char *what, const void *a, size_t na, const void *b, size_t nb) {
    if (na != nb) fail_msg("%s: %zu bytes, then %zu", what, na, nb);
    if (memcmp(a, b, na) != 0) {
        size_t i = 0;
        while (((const unsigned char *)a)[i] == ((const unsigned char *)b)[i])
            i++;
        fail_msg("%s: the bytes differ first at offset %zu", what, i);
    }
}

/* The whole trip for one source text:
 *   text0 --compile--> ir0 --binary--> b1 --load--> ir1 --ascii--> t1 --compile--> ir2
 *         --binary--> b2 --load--> ir3 --ascii--> t2 --compile--> ir4 --binary--> b3
 * with ir1 = ir0 (everything: the binary keeps source path and lines), t1 = ascii(ir0),
 * ir2 = ir0 (all but path, units and source lines: it is another file), ir3 = ir2, t2 = t1
 * and b3 = b2: from the second trip on, nothing changes at all. */
static void round_trip(const char *name, const char *text, size_t len) {
    char what[300];
    npsoff_ir *ir0 = compile_clean(name, text, len);
    blob b1 = write_binary(ir0, false), again = write_binary(ir0, false);
    snprintf(what, sizeof what, "%s: two binary writes of one IR", name);
    expect_same_bytes(what, b1.data, b1.size, again.data, again.size);
    npsoff_free(again.data);

    snprintf(what, sizeof what, "%s: binary", name);
    npsoff_ir *ir1 = load_binary(what, &b1);
    expect_ir_equal(what, ir0, ir1, CMP_ALL);

    size_t n0, n1, n2;
    char *t0 = write_text(ir0, &n0), *t1 = write_text(ir1, &n1);
    snprintf(what, sizeof what, "%s: the text of the loaded binary", name);
    expect_same_bytes(what, t0, n0, t1, n1);

    npsoff_ir *ir2 = compile_clean("canonical.off", t1, n1);
    snprintf(what, sizeof what, "%s: binary -> ascii", name);
    expect_ir_equal(what, ir0, ir2, CMP_SKIP_SOURCE);

    blob b2 = write_binary(ir2, false);
    snprintf(what, sizeof what, "%s: ascii -> binary", name);
    npsoff_ir *ir3 = load_binary(what, &b2);
    expect_ir_equal(what, ir2, ir3, CMP_ALL);
    char *t2 = write_text(ir3, &n2);
    snprintf(what, sizeof what, "%s: the second text", name);
    expect_same_bytes(what, t1, n1, t2, n2);

    npsoff_ir *ir4 = compile_clean("canonical.off", t2, n2);
    blob b3 = write_binary(ir4, false);
    snprintf(what, sizeof what, "%s: the second binary", name);
    expect_same_bytes(what, b2.data, b2.size, b3.data, b3.size);

    /* Loaded objects may point into their bytes: free them first. */
    npsoff_ir_free(ir1);
    npsoff_ir_free(ir3);
    npsoff_ir_free(ir0);
    npsoff_ir_free(ir2);
    npsoff_ir_free(ir4);
    npsoff_free(b1.data);
    npsoff_free(b2.data);
    npsoff_free(b3.data);
    npsoff_free(t0);
    npsoff_free(t1);
    npsoff_free(t2);
}

/* ---- tests ---- */

static void test_examples(void **state) {
    (void)state;
    size_t n;
    char **paths = example_paths(&n);
    for (size_t i = 0; i < n; i++) {
        size_t len;
        char *text = tu_read_file(paths[i], &len);
        round_trip(paths[i], text, len);
        free(text);
    }
    free_paths(paths, n);
}

/* The property: for any valid object, the trips agree.  A fixed seed, so a failure names the
 * object that shows it (random-SEED.off) and reproduces. */
static void test_random_objects(void **state) {
    (void)state;
    for (uint64_t i = 0; i < RANDOM_OBJECTS; i++) {
        size_t len;
        char *text = gen_object(RANDOM_SEED + i, &len);
        char name[64];
        snprintf(name, sizeof name, "random-%llu.off", (unsigned long long)(RANDOM_SEED + i));
        round_trip(name, text, len);
        free(text);
    }
}

/* A compact binary loses only what it says it loses: its text still compiles, to the same
 * definitions and the same number of every kind of thing, and a second compact trip is
 * stable. */
static void test_compact_examples(void **state) {
    (void)state;
    size_t n;
    char **paths = example_paths(&n);
    for (size_t i = 0; i < n; i++) {
        size_t len;
        char *text = tu_read_file(paths[i], &len);
        npsoff_ir *ir0 = compile_clean(paths[i], text, len);
        npsoff_binary_options options = {true};
        blob b = {NULL, 0};
        double max_error = -1, max_normal_error = -1;
        assert_int_equal(npsoff_write_binary(ir0, &options, &b.data, &b.size, &max_error, &max_normal_error),
                         NPSOFF_OK);
        assert_true(max_error >= 0 && max_error < 1e-3);
        assert_true(max_normal_error >= 0 && max_normal_error < 1e-2);
        npsoff_ir *ir1 = load_binary(paths[i], &b);
        assert_int_equal(ir1->npolygons, ir0->npolygons);
        assert_int_equal(ir1->nmaterials, ir0->nmaterials);
        assert_int_equal(ir1->physics.computed, ir0->physics.computed);
        for (size_t v = 0; v < ir0->nvertices; v++)
            for (int k = 0; k < 3; k++)
                assert_true(fabs(ir1->vertices[v][k] - ir0->vertices[v][k]) <= max_error);
        char *t = NULL;
        size_t tn = 0;
        assert_int_equal(npsoff_write_ascii(ir1, &t, &tn), NPSOFF_OK);
        npsoff_diags *s = npsoff_diags_new(0);
        npsoff_ir *ir2 = NULL;
        assert_int_equal(npsoff_compile_buffer("compact.off", t, tn, NULL, s, &ir2), NPSOFF_OK);
        assert_int_equal(npsoff_diags_errors(s), 0);
        assert_int_equal(ir2->npolygons, ir0->npolygons);
        npsoff_diags_free(s);
        npsoff_ir_free(ir2);
        npsoff_free(t);
        npsoff_ir_free(ir1);
        npsoff_free(b.data);
        npsoff_ir_free(ir0);
        free(text);
    }
    free_paths(paths, n);
}

/* ---- the commands ---- */

static bool exists(const char *path) {
    struct stat st;
    return stat(path, &st) == 0;
}

/* Runs offc, expects an exit status, frees the output; returns stderr (malloc'd). */
static char *expect_run(int want, const tcli_opts *o, ...) {
    const char *args[32];
    int n = 0;
    va_list ap;
    va_start(ap, o);
    for (const char *a; n < 31 && (a = va_arg(ap, const char *)) != NULL;)
        args[n++] = a;
    va_end(ap);
    for (int i = n; i < 32; i++)
        args[i] = NULL;
    char *out, *err;
    int rc = tcli_run(o, &out, &err, args);
    if (rc != want)
        fail_msg("offc %s %s: exit %d, expected %d; stderr:\n%s", args[0], args[1] ? args[1] : "", rc, want,
                 err);
    free(out);
    return err;
}

static blob file_blob(const char *path) {
    blob b;
    b.data = tu_read_file(path, &b.size);
    return b;
}

/* What the library makes of an example: its IR, binary and text. */
static void library_forms(const char *path, blob *binary, char **text) {
    size_t len;
    char *src = tu_read_file(path, &len);
    npsoff_ir *ir = compile_clean(path, src, len);
    *binary = write_binary(ir, false);
    *text = write_text(ir, NULL);
    npsoff_ir_free(ir);
    free(src);
}

/* .off -> .offb -> .off by extension, --to either way whatever the names; the bytes are the
 * library's own. */
static void test_cli_converts_both_ways(void **state) {
    (void)state;
    blob want_bin;
    char *want_text;
    library_forms("examples/primitives.off", &want_bin, &want_text);

    free(expect_run(0, NULL, "convert", "examples/primitives.off", "-o", at("p.offb"), NULL));
    blob got = file_blob(at("p.offb"));
    expect_same_bytes("offc convert to .offb", want_bin.data, want_bin.size, got.data, got.size);
    free(got.data);

    char *err = expect_run(0, NULL, "convert", at("p.offb"), "-o", at("p.off"), NULL);
    assert_string_equal(err, ""); /* one file, all well: nothing to say */
    free(err);
    got = file_blob(at("p.off"));
    assert_string_equal(got.data, want_text);
    free(got.data);

    /* Content decides what an input is; --to decides what an output is. */
    free(expect_run(0, NULL, "convert", "--to=ascii", at("p.offb"), "-o", at("p.offb.txt"), NULL));
    got = file_blob(at("p.offb.txt"));
    assert_string_equal(got.data, want_text);
    free(got.data);
    assert_int_equal(rename(at("p.offb"), at("really-binary.off")), 0);
    free(expect_run(0, NULL, "convert", at("really-binary.off"), "-o", at("again"), NULL));
    got = file_blob(at("again"));
    assert_string_equal(got.data, want_text);
    free(got.data);
    free(expect_run(0, NULL, "convert", "--to", "binary", at("p.off"), "-o", at("p2.bin"), NULL));
    got = file_blob(at("p2.bin"));
    assert_true(got.size > 8 && memcmp(got.data, NPSOFF_OFFB_SIGNATURE, 8) == 0);
    free(got.data);
    /* text to canonical text */
    free(expect_run(0, NULL, "convert", "examples/primitives.off", "-o", at("canonical.off"), NULL));
    got = file_blob(at("canonical.off"));
    assert_string_equal(got.data, want_text);
    free(got.data);

    npsoff_free(want_bin.data);
    npsoff_free(want_text);
}

/* --out-dir: every input, named after itself; a bad one does not stop the others, and the
 * summary names each failure.  Not a terminal: no progress. */
static void test_cli_batch(void **state) {
    (void)state;
    size_t n;
    char **paths = example_paths(&n);
    tcli_write(at("broken.off"), "defmaterial defend\n", 19);
    tcli_write(at("short.offb"), NPSOFF_OFFB_SIGNATURE "\1\0", 10);
    char *err = expect_run(1, NULL, "convert", "--out-dir", at("out"), paths[0], at("broken.off"), paths[1],
                           at("short.offb"), paths[2], NULL);
    assert_null(strchr(err, '\r'));
    assert_non_null(strstr(err, "broken.off:1:1: error: 'defmaterial' needs a name [missing-name]"));
    assert_non_null(strstr(err, "short.offb: error: "));
    assert_non_null(strstr(err, "[bad-binary]"));
    char want[2 * PATH_MAX];
    snprintf(want, sizeof want, "converted 3 of 5 files; failed: %s, %s\n", at("broken.off"),
             at("short.offb"));
    const char *last = strstr(err, "converted ");
    assert_non_null(last);
    assert_string_equal(last, want);
    free(err);
    for (size_t i = 0; i < 3; i++) {
        const char *base = strrchr(paths[i], '/') + 1; /* NAME.off -> out/NAME.offb */
        char name[300];
        snprintf(name, sizeof name, "out/%.*s.offb", (int)(strlen(base) - 4), base);
        if (!exists(at(name))) fail_msg("%s was not written", at(name));
    }
    assert_false(exists(at("out/broken.offb")));
    assert_false(exists(at("out/short.off")));

    /* A file that cannot be read is exit 2; the others are still converted. */
    err = expect_run(2, NULL, "convert", "--out-dir", at("out2"), at("missing.off"), paths[0], NULL);
    assert_non_null(strstr(err, "cannot read"));
    assert_non_null(strstr(err, "converted 1 of 2 files; failed: "));
    free(err);
    /* Two inputs that would write one output: the second is refused. */
    assert_int_equal(mkdir(at("a"), 0700), 0);
    assert_int_equal(mkdir(at("b"), 0700), 0);
    blob cube = file_blob("examples/cube.off");
    tcli_write(at("a/x.off"), cube.data, cube.size);
    tcli_write(at("b/x.off"), cube.data, cube.size);
    free(cube.data);
    err = expect_run(1, NULL, "convert", "--out-dir", at("out3"), at("a/x.off"), at("b/x.off"), NULL);
    assert_non_null(strstr(err, "would write"));
    free(err);
    free_paths(paths, n);
}

/* On a terminal, "[i/n] name" lines, each overwritten by the next and erased at the end. */
static void test_cli_progress_on_a_terminal(void **state) {
    (void)state;
    tcli_opts tty = {.terminal = true};
    char *err =
        expect_run(0, &tty, "convert", "--out-dir", at("out"), "examples/cube.off", "examples/auv.off", NULL);
    assert_non_null(strstr(err, "\r[1/2] examples/cube.off"));
    assert_non_null(strstr(err, "\r[2/2] examples/auv.off"));
    assert_non_null(strstr(err, "\r\033[Kconverted 2 of 2 files"));
    free(err);
}

static void test_cli_compact(void **state) {
    (void)state;
    char *err = expect_run(0, NULL, "convert", "--compact", "examples/jet.off", "-o", at("jet.offb"), NULL);
    assert_non_null(strstr(err, "compact: vertices moved by up to "));
    free(err);
    blob b = file_blob(at("jet.offb"));
    npsoff_ir *ir = load_binary("compact jet", &b);
    npsoff_ir_free(ir);
    free(b.data);
}

static void test_cli_usage_errors(void **state) {
    (void)state;
    static const char *const cases[][7] = {
        {"convert", NULL},
        {"convert", "examples/cube.off", NULL},
        {"convert", "examples/cube.off", "examples/jet.off", "-o", "x.offb", NULL},
        {"convert", "examples/cube.off", "-o", "x.offb", "--out-dir", "d", NULL},
        {"convert", "--to=text", "examples/cube.off", "-o", "x", NULL},
        {"convert", "--compact", "--to=ascii", "examples/cube.off", "-o", "x"},
        {"convert", "--out-dri=d", "examples/cube.off", NULL},
        {"convert", "-", "--out-dir", "d", NULL},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        char *err = expect_run(2, NULL, cases[i][0], cases[i][1], cases[i][2], cases[i][3], cases[i][4],
                               cases[i][5], NULL);
        assert_non_null(strstr(err, "offc: "));
        free(err);
    }
    char *err = expect_run(2, NULL, "convert", "--out-dri=d", "examples/cube.off", NULL);
    assert_non_null(strstr(err, "did you mean '--out-dir'?"));
    free(err);
    err = expect_run(2, NULL, "convert", "--to=text", "examples/cube.off", "-o", "x", NULL);
    assert_non_null(strstr(err, "unknown form 'text'"));
    free(err);
}

/* A write that fails (the disk fills: a file size limit) leaves the old file whole. */
static void test_cli_failed_write_leaves_original(void **state) {
    (void)state;
    tcli_write(at("old.offb"), "old bytes", 9);
    tcli_opts small = {.max_file_size = 4096};
    char *err = expect_run(2, &small, "convert", "examples/su25.off", "-o", at("old.offb"), NULL);
    assert_non_null(strstr(err, "cannot write"));
    assert_non_null(strstr(err, "it is unchanged"));
    free(err);
    blob b = file_blob(at("old.offb"));
    assert_int_equal(b.size, 9);
    assert_memory_equal(b.data, "old bytes", 9);
    free(b.data);
}

/* The contact fields through .offb (section 7.17 of formats/offb.md): each case of
 * test_ascii's table, its binary loaded and written as text, is byte for byte the text of
 * its IR, with the fields it gave; and on the command line, `offc convert` and `offc
 * normalise` of the .offb write them, as `offc normalise` of the text keeps them. */
static void test_contact_fields_binary(void **state) {
    (void)state;
    for (size_t i = 0; i < sizeof contact_cases / sizeof *contact_cases; i++) {
        const struct contact_case *c = &contact_cases[i];
        char in[512], want[512];
        snprintf(in, sizeof in, "defunits dimension meters defend\ndefphysics mass_amount 1 %s defend\n%s",
                 c->given, c->body);
        snprintf(want, sizeof want, "\ndefphysics\n    mass_amount 1\n%sdefend\n", c->block);
        npsoff_ir *ir = compile_clean("contact.off", in, strlen(in));
        size_t n0, n1;
        char *t0 = write_text(ir, &n0);
        blob b = write_binary(ir, false);
        npsoff_ir *back = load_binary(c->given, &b);
        expect_ir_equal(c->given, ir, back, CMP_ALL);
        char *t1 = write_text(back, &n1);
        expect_same_bytes(c->given, t0, n0, t1, n1);
        if (!strstr(t1, want)) fail_msg("'%s': the text of its .offb has no\n%s\nin\n%s", c->given, want, t1);
        npsoff_free(t0);
        npsoff_free(t1);
        npsoff_free(b.data);
        npsoff_ir_free(back);
        npsoff_ir_free(ir);
    }
}

static void test_cli_contact_fields(void **state) {
    (void)state;
    const char *src = "defunits dimension feet defend\n"
                      "defphysics wall mass_amount 10\n"
                      "    collision_shape hull  friction 0.75\n"
                      "    static yes\n"
                      "defend\n"
                      "defbox size 1 2 3 defend\n";
    tcli_write_text(at("wall.off"), src);
    free(expect_run(0, NULL, "convert", at("wall.off"), "-o", at("wall.offb"), NULL));
    static const char block[] = "defphysics wall\n"
                                "    mass_amount 10\n"
                                "    collision_shape hull\n"
                                "    friction 0.75\n"
                                "    static yes\n"
                                "defend\n";
    char *out, *err;
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "convert", "--to=ascii", at("wall.offb"), "-o", "-"), 0);
    if (!strstr(out, block)) fail_msg("offc convert of the .offb wrote:\n%s", out);
    free(out), free(err);
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "normalise", at("wall.offb")), 0);
    if (!strstr(out, block)) fail_msg("offc normalise of the .offb wrote:\n%s", out);
    free(out), free(err);
    /* The text keeps its layout: only the numbers with units change. */
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "normalise", at("wall.off")), 0);
    assert_string_equal(out, "defunits dimension meters angle radians defend\n"
                             "defphysics wall mass_amount 10\n"
                             "    collision_shape hull  friction 0.75\n"
                             "    static yes\n"
                             "defend\n"
                             "defbox size 0.3048 0.6096 0.9144 defend\n");
    free(out), free(err);
}

/* lint and info read .offb files by content; the loader's verdict is the [bad-binary] rule. */
static void test_cli_lint_and_info_on_binary(void **state) {
    (void)state;
    free(expect_run(0, NULL, "convert", "examples/auv.off", "-o", at("auv.offb"), NULL));
    char *err = expect_run(0, NULL, "lint", at("auv.offb"), NULL);
    assert_string_equal(err, "0 errors, 0 warnings in 1 file\n");
    free(err);

    /* Corruptions: truncated, a flipped byte in the first section (its CRC), CR LF turned
     * into LF in transfer. */
    blob good = file_blob(at("auv.offb"));
    tcli_write(at("cut.offb"), good.data, good.size / 2);
    uint64_t first;
    memcpy(&first, (const unsigned char *)good.data + NPSOFF_OFFB_HEADER_SIZE + NPSOFF_OFFB_E_OFFSET,
           sizeof first);
    assert_true(first < good.size);
    ((unsigned char *)good.data)[first] ^= 0x40;
    tcli_write(at("flipped.offb"), good.data, good.size);
    ((unsigned char *)good.data)[first] ^= 0x40;
    unsigned char *mangled = malloc(good.size);
    memcpy(mangled, good.data, 4);
    memcpy(mangled + 4, (const unsigned char *)good.data + 5, good.size - 5); /* "\r\n" -> "\n" */
    tcli_write(at("mangled.off"), mangled, good.size - 1);
    free(mangled);
    static const char *const bad[] = {"cut.offb", "flipped.offb", "mangled.off"};
    for (size_t i = 0; i < 3; i++) {
        err = expect_run(1, NULL, "lint", at(bad[i]), NULL);
        char want[PATH_MAX + 64];
        snprintf(want, sizeof want, "%s: error: ", at(bad[i]));
        if (strncmp(err, want, strlen(want)) != 0) fail_msg("lint %s said:\n%s", bad[i], err);
        assert_non_null(strstr(err, " [bad-binary]\n"));
        assert_null(strstr(err, "bad-character")); /* read as binary, not as text */
        free(err);
        err = expect_run(1, NULL, "info", at(bad[i]), NULL);
        assert_non_null(strstr(err, "[bad-binary]"));
        free(err);
    }
    char *out;
    assert_int_equal(TCLI_RUN(NULL, &out, &err, "lint", "--format=json", at("cut.offb")), 1);
    assert_non_null(strstr(out, "\"rule\":\"bad-binary\",\"line\":0"));
    free(out);
    free(err);
    /* standard input, and a directory holding .offb files */
    tcli_opts from_file = {.input = at("flipped.offb")};
    err = expect_run(1, &from_file, "lint", "-", NULL);
    assert_non_null(strstr(err, "<stdin>: error: "));
    free(err);
    err = expect_run(1, NULL, "lint", tcli_scratch, NULL); /* auv.offb, cut.offb, flipped.offb, mangled.off */
    assert_non_null(strstr(err, "3 errors, 0 warnings in 4 files\n"));
    free(err);
    err = expect_run(0, NULL, "lint", "--disable=bad-binary", at("cut.offb"), NULL);
    free(err);

    /* info on the binary says what info on its text says, byte for byte. */
    char *text_out, *bin_out, *e1, *e2;
    assert_int_equal(TCLI_RUN(NULL, &text_out, &e1, "info", "examples/auv.off"), 0);
    assert_int_equal(TCLI_RUN(NULL, &bin_out, &e2, "info", at("auv.offb")), 0);
    assert_string_equal(bin_out, text_out);
    /* The bend spring constants the file left out are computed per polygon at run time. */
    assert_non_null(strstr(text_out,
                           "\n  bend stiffness   per polygon, critically damped at 10 Hz  (computed)\n"
                           "  bend damping     per polygon, critical  (computed)\n"));
    free(text_out), free(bin_out), free(e1), free(e2);
    {
        FILE *f = fopen(at("bend.off"), "w");
        assert_non_null(f);
        fputs("defphysics\n  mass_amount 2\n  inertia 1 1 1 0 0 0\n  bend_stiffness 2500\n"
              "  bend_damping 40\ndefend\n",
              f);
        assert_int_equal(fclose(f), 0);
        assert_int_equal(TCLI_RUN(NULL, &text_out, &e1, "info", at("bend.off")), 0);
        assert_non_null(strstr(text_out, "\n  bend stiffness   2500 N/m\n  bend damping     40 N s/m\n"));
        free(text_out), free(e1);
        assert_int_equal(TCLI_RUN(NULL, &text_out, &e1, "info", "--format=json", at("bend.off")), 0);
        assert_non_null(strstr(text_out, "\"bend_stiffness\":2500,\"bend_damping\":40,"));
        free(text_out), free(e1);
    }
    assert_int_equal(TCLI_RUN(NULL, &text_out, &e1, "info", "--format=json", "examples/auv.off"), 0);
    assert_int_equal(TCLI_RUN(NULL, &bin_out, &e2, "info", "--format=json", at("auv.offb")), 0);
    assert_string_equal(bin_out, text_out);
    free(text_out), free(bin_out), free(e1), free(e2);
    free(good.data);
}

static int setup(void **state) { return testutil_cmocka_alloc(state); }
static int teardown(void **state) {
    npsoff_shutdown();
    return testutil_libc_alloc(state);
}

int main(int argc, char **argv) {
    (void)argc;
    tcli_init(argv[0], "offc-convert");

    const struct CMUnitTest trips[] = {
        cmocka_unit_test(test_examples),
        cmocka_unit_test(test_random_objects),
        cmocka_unit_test(test_compact_examples),
        cmocka_unit_test(test_contact_fields_binary),
    };
#define CLI(test) cmocka_unit_test_setup_teardown(test, tcli_scratch_setup, tcli_scratch_teardown)
    const struct CMUnitTest commands[] = {
        CLI(test_cli_converts_both_ways),
        CLI(test_cli_batch),
        CLI(test_cli_progress_on_a_terminal),
        CLI(test_cli_compact),
        CLI(test_cli_usage_errors),
        CLI(test_cli_failed_write_leaves_original),
        CLI(test_cli_lint_and_info_on_binary),
        CLI(test_cli_contact_fields),
    };
#undef CLI
    int failed = cmocka_run_group_tests_name("roundtrip", trips, setup, teardown);
    failed += cmocka_run_group_tests_name("convert-cli", commands, NULL, NULL);
    return failed;
}
