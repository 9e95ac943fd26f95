/* test_parts.c - a file compiled in parts (the parallel front end) and again after an edit (the
 * incremental compile) gives, byte for byte, what one pass over the whole file gives: the same
 * diagnostics in the same order, the same statistics, the same IR.  Every example and golden
 * input is cut at every split point it has, and at a few sizes; generated files add parts that
 * stop unclean (a comment, a block or a pending statement across the cut) and long runs of
 * polygons with state changes, errors and meshes between them. */
#define _GNU_SOURCE
#include <glob.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <unistd.h>

#include "grammar.h"
#include "irbuild.h"
#include "parallel.h"
#include "npsoff/edit.h"
#include "npsoff/formats.h"
#include "npsoff/ir.h"
#include "npsoff/load.h"
#include "testutil.h"

/* ---- what a compile gave, as bytes ---- */

typedef struct buf {
    char *p;
    size_t n, cap;
} buf;

static void put(buf *b, const void *data, size_t n) {
    if (b->n + n + 1 > b->cap) {
        b->cap = (b->n + n + 1) * 2;
        b->p = realloc(b->p, b->cap);
        assert_non_null(b->p);
    }
    memcpy(b->p + b->n, data, n);
    b->n += n;
    b->p[b->n] = '\0';
}

static void putf(buf *b, const char *fmt, ...) {
    char tmp[2048];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    put(b, tmp, (size_t)(n < (int)sizeof tmp ? n : (int)sizeof tmp - 1));
}

/* data with a NUL byte written as \0 and a backslash as \\. */
static void put_escaped(buf *b, const void *data, size_t n) {
    const unsigned char *p = data;
    size_t from = 0;
    for (size_t i = 0; i < n; i++) {
        if (p[i] != 0 && p[i] != '\\') continue;
        put(b, p + from, i - from);
        put(b, p[i] ? "\\\\" : "\\0", 2);
        from = i + 1;
    }
    put(b, p + from, n - from);
}

static void put_diags(buf *b, const npsoff_diags *s) {
    putf(b, "errors %u warnings %u dropped %u ok %d\n", npsoff_diags_errors(s), npsoff_diags_warnings(s),
         npsoff_diags_dropped(s), npsoff_diags_ok(s));
    for (uint32_t i = 0; i < npsoff_diags_count(s); i++) {
        const npsoff_diag *d = npsoff_diags_get(s, i);
        putf(b, "%d %s %s %u:%u-%u:%u %d [%s] [%s]\n", (int)d->severity, npsoff_rule_name(d->rule), d->file,
             d->span.line, d->span.col, d->span.end_line, d->span.end_col, d->attached, d->message,
             d->hint ? d->hint : "-");
    }
}

static void put_ir(buf *b, const npsoff_ir *ir) {
    if (!ir) {
        putf(b, "no IR\n");
        return;
    }
    void *data = NULL;
    size_t size = 0;
    npsoff_status st = npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL);
    putf(b, "binary %d %zu\n", (int)st, size);
    /* Escaped, so the dump is a string that strcmp reads to its end: a NUL byte in the
     * binary would otherwise end the comparison there. */
    if (st == NPSOFF_OK) put_escaped(b, data, size);
    npsoff_free(data);
    /* What the binary format leaves out: where each polygon and line came from. */
    for (size_t i = 0; i < ir->npolygons; i++) {
        const npsoff_polygon *p = &ir->polygons[i];
        putf(b, "p %u %u %u %u %u %u %d %u %u\n", p->first, p->count, p->material, p->texture, p->light,
             p->lmodel, (int)p->source, p->group, p->line);
    }
    for (size_t i = 0; i < ir->nlines; i++)
        putf(b, "l %u %u %u %u\n", ir->lines[i].first, ir->lines[i].count, ir->lines[i].material,
             ir->lines[i].line);
    const npsoff_physics *ph = &ir->physics;
    putf(b, "mass %a com %a %a %a I %a %a %a %a sphere %a computed %u\n", ph->mass, ph->center_of_mass[0],
         ph->center_of_mass[1], ph->center_of_mass[2], ph->inertia[0][0], ph->inertia[1][1],
         ph->inertia[2][2], ph->inertia[0][1], ph->sphere_radius, (unsigned)ph->computed);
}

/* A compile of text[0..len) with these options, as bytes. */
static char *compile_dump(const char *name, const char *text, size_t len, const npsoff_lint_options *o) {
    buf b = {0};
    npsoff_diags *s = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    npsoff_status st = npsoff_compile_buffer(name, text, len, o, s, &ir);
    putf(&b, "compile %d\n", (int)st);
    put_diags(&b, s);
    put_ir(&b, ir);
    npsoff_ir_free(ir);
    npsoff_diags_free(s);
    /* lint: its statistics too, and a small limit so that the parts' sinks overflow */
    s = npsoff_diags_new(3);
    npsoff_diags_disable(s, NPSOFF_RULE_NON_PLANAR_POLYGON);
    npsoff_lint_stats stats;
    memset(&stats, 0, sizeof stats);
    st = npsoff_lint_buffer(name, text, len, o, s, &stats);
    putf(&b, "lint %d bytes %llu items %llu args %llu polygons %llu\n", (int)st,
         (unsigned long long)stats.bytes, (unsigned long long)stats.items,
         (unsigned long long)stats.arguments, (unsigned long long)stats.polygons);
    put_diags(&b, s);
    npsoff_diags_free(s);
    return b.p;
}

static void assert_same(const char *what, const char *name, const char *want, const char *got) {
    if (strcmp(want, got) == 0) return;
    size_t i = 0;
    while (want[i] && want[i] == got[i])
        i++;
    size_t from = i > 200 ? i - 200 : 0;
    {
        FILE *f1 = fopen("/tmp/cs2_want.txt", "w");
        fputs(want, f1);
        fclose(f1);
        f1 = fopen("/tmp/cs2_got.txt", "w");
        fputs(got, f1);
        fclose(f1);
    }
    print_error("%s: %s differs at byte %zu:\n--- one pass:\n%.400s\n--- %s:\n%.400s\n", name, what, i,
                want + from, what, got + from);
    fail();
}

/* Every way of cutting the text gives the one-pass bytes. */
static void check_text(const char *name, const char *text, size_t len) {
    static const struct {
        unsigned threads;
        size_t part_bytes;
    } cuts[] = {{2, 1}, {3, 1}, {2, 97}, {2, 4000}, {4, 20000}};
    for (int verbose = 0; verbose < 2; verbose++) {
        npsoff_lint_options one = {.verbose = verbose};
        /* The reference: one pass of the scanner, without the fast path. */
        grammar_set_fast_path(false);
        char *want = compile_dump(name, text, len, &one);
        grammar_set_fast_path(true);
        char *fast = compile_dump(name, text, len, &one);
        assert_same("the fast path", name, want, fast);
        free(fast);
        for (size_t c = 0; c < sizeof cuts / sizeof cuts[0]; c++) {
            npsoff_lint_options o = {
                .verbose = verbose, .threads = cuts[c].threads, .part_bytes = cuts[c].part_bytes};
            char *got = compile_dump(name, text, len, &o);
            char what[64];
            snprintf(what, sizeof what, "%u threads, parts of %zu bytes", cuts[c].threads,
                     cuts[c].part_bytes);
            assert_same(what, name, want, got);
            free(got);
        }
        free(want);
    }
}

static void test_examples_and_goldens(void **state) {
    (void)state;
    glob_t g;
    memset(&g, 0, sizeof g);
    glob("examples/*.off", 0, NULL, &g);
    glob("tests/golden/*.off", GLOB_APPEND, NULL, &g);
    glob("tests/golden/*/*.off", GLOB_APPEND, NULL, &g);
    assert_true(g.gl_pathc > 40);
    for (size_t i = 0; i < g.gl_pathc; i++) {
        size_t len = 0;
        char *text = tu_read_file(g.gl_pathv[i], &len);
        assert_non_null(text);
        check_text(g.gl_pathv[i], text, len);
        free(text);
    }
    globfree(&g);
}

/* ---- generated files ---- */

/* A closed UV sphere of about 2 * nlat^2 triangles as defpoly statements, with what a real
 * file has between them when extra is set: state changes, comments, blocks, mistakes. */
static char *sphere(int nlat, bool extra, size_t *len) {
    buf b = {0};
    int nlon = 2 * nlat;
    putf(&b, "/* a generated sphere */\ndefunits dimension meters force newtons mass kilos defend\n");
    putf(&b, "defphysics density 1000 defend\n");
    putf(&b, "defmaterial grey diffuse 0.5 0.5 0.5 defend\ndefmaterial red diffuse 1 0 0 defend\n");
    putf(&b, "setmaterial grey\n");
    int k = 0;
    for (int i = 0; i < nlat; i++)
        for (int j = 0; j < nlon; j++) {
            double v[4][3];
            for (int c = 0; c < 4; c++) {
                int ii = i + (c >> 1), jj = j + (c & 1);
                double th = acos(-1.0) * ii / nlat, ph = 2 * acos(-1.0) * jj / nlon;
                v[c][0] = round(100 * sin(th) * cos(ph) * 1e6) / 1e6;
                v[c][1] = round(100 * cos(th) * 1e6) / 1e6;
                v[c][2] = round(-100 * sin(th) * sin(ph) * 1e6) / 1e6;
            }
            static const int tri[2][3] = {{0, 2, 1}, {1, 2, 3}};
            for (int t = 0; t < 2; t++) {
                if ((t == 0 && i == 0) || (t == 1 && i == nlat - 1)) continue;
                const double *a = v[tri[t][0]], *p = v[tri[t][1]], *q = v[tri[t][2]];
                double u[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]},
                       w[3] = {q[0] - a[0], q[1] - a[1], q[2] - a[2]};
                double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                               u[0] * w[1] - u[1] * w[0]};
                double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                k++;
                if (extra && k % 37 == 0) putf(&b, "setmaterial %s\n", k % 74 ? "red" : "grey");
                if (extra && k % 101 == 0) putf(&b, "/* a comment\n   over lines */\n");
                if (extra && k % 157 == 0) putf(&b, "setthreshold break %d bend %d\n", k, k / 2);
                if (extra && k % 211 == 0) putf(&b, "defline 2 0 0 0 1 1 1\n");
                putf(&b, "defpoly %.6f %.6f %.6f 3 %.6f %.6f %.6f %.6f %.6f %.6f %.6f %.6f %.6f\n", n[0] / l,
                     n[1] / l, n[2] / l, a[0], a[1], a[2], p[0], p[1], p[2], q[0], q[1], q[2]);
            }
        }
    if (extra) {
        putf(&b, "defpmesh box vertices 4 0 0 0 1 0 0 0 1 0 0 0 1 faces 4 3 0 2 1 3 0 1 3 3 0 3 2 3 1 2 3 "
                 "defend\n");
        putf(&b, "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n");
    }
    *len = b.n;
    return b.p;
}

static void test_generated(void **state) {
    (void)state;
    size_t len;
    char *plain = sphere(12, false, &len);
    check_text("plain.off", plain, len);
    free(plain);
    char *extra = sphere(14, true, &len);
    check_text("extra.off", extra, len);
    free(extra);
}

/* The passes after parsing on several threads (mass properties in chunks, closure in ranges of
 * vertices, the bounding sphere beside them: docs/compiler.md) give the bytes of one thread,
 * mass properties and diagnostics included, on a file large enough to be split every way:
 * 141,000 triangles (three chunks of polygons), 70,000 vertices, parts of 1 MB and more.  The
 * plain sphere is closed (a solid); the one with extras is open (a stray triangle), so it
 * reports its first bad edge and weighs a shell. */
static void test_parallel_ir(void **state) {
    (void)state;
    for (int extra = 0; extra < 2; extra++) {
        size_t len;
        char *text = sphere(188, extra, &len);
        npsoff_lint_options one = {.threads = 1};
        char *want = compile_dump("big.off", text, len, &one);
        assert_non_null(strstr(want, "compile 0\n"));
        assert_non_null(strstr(want, extra ? " open-geometry big.off " : "\nmass 0x"));
        for (unsigned t = 2; t <= 3; t++) {
            npsoff_lint_options o = {.threads = t};
            char *got = compile_dump("big.off", text, len, &o);
            char what[32];
            snprintf(what, sizeof what, "%u threads", t);
            assert_same(what, "big.off", want, got);
            free(got);
        }
        free(want);
        free(text);
    }
}

/* Joining a part's geometry (irbuild.c): its vertices looked up in the pool before it in
 * numbered tasks, the new ones added in the order the part first used them, its polygons and
 * corners copied in tasks, the new vertices put into the table only when it is next needed.
 * With tasks of 1, 7 and 64 vertices, polygons or corners (the usual ones are 65,536 and more)
 * every small text is split too, each task ending anywhere in a polygon; the bytes (IR with its
 * vertex order, diagnostics, statistics) are the one pass's on 2, 3 and 4 threads, in parts of
 * 1 byte and more.  The texts: vertices shared across a split point (a strip of triangles cut
 * between its two polygons of a quad), a part all of whose vertices are old, one all new, -0
 * and +0 as one vertex in two parts (the first spelling kept), a mesh and a primitive after
 * the parts (the pool's table must then hold the joined vertices), a file unit that scales
 * every vertex after the joining (the table built again), and the generated spheres. */
/* A failed assertion leaves the test early: the usual task sizes come back all the same. */
static int join_teardown(void **state) {
    (void)state;
    irb_set_join_task_size(0);
    return 0;
}

static void test_join_tasks(void **state) {
    (void)state;
    static const char *texts[] = {
        UNITS "defphysics density 1 defend\n"
              "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\ndefpoly 0 0 1 3 1 0 0 1 1 0 0 1 0\n"
              "defpoly 0 0 1 3 1 0 0 2 0 0 1 1 0\ndefpoly 0 0 1 3 2 0 0 2 1 0 1 1 0\n"
              "defpoly 0 0 -1 3 0 0 0 0 1 0 1 0 0\ndefpoly 0 0 -1 3 1 0 0 0 1 0 1 1 0\n",
        UNITS "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\ndefpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n"
              "defpoly 0 0 1 3 0 1 0 0 0 0 1 0 0\n",
        UNITS "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\ndefpoly 0 0 1 3 5 5 5 6 5 5 5 6 5\n"
              "defpoly 0 0 1 3 7 7 7 8 7 7 7 8 7\n",
        UNITS "defpoly 0 0 1 3 -0 0 0 1 0 0 0 1 -0\ndefpoly 0 0 1 3 0 -0 -0 1 -0 0 -0 1 0\n"
              "defline 2 0 0 -0 1 0 0\n",
        UNITS "defphysics density 1 defend\n"
              "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\ndefpoly 0 0 1 3 1 0 0 1 1 0 0 1 0\n"
              "defpmesh m vertices 4 0 0 0 1 0 0 0 1 0 0 0 1 faces 4 3 0 2 1 3 0 1 3 3 0 3 2 3 1 2 3 "
              "defend\ndefbox b size 1 1 1 defend\ndefpoly 0 0 1 3 1 1 0 0 1 0 1 0 0\n",
        "defunits dimension centimeters force newtons mass kilos defend\ndefphysics density 1 defend\n"
        "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\ndefpoly 0 0 1 3 1 0 0 1 1 0 0 1 0\n"
        "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n"
        "defpmesh m vertices 3 0 0 0 1 0 0 0 1 0 faces 1 3 0 1 2 defend\n",
    };
    static const size_t sizes[] = {1, 7, 64};
    size_t plain_len, extra_len;
    char *plain = sphere(12, false, &plain_len), *extra = sphere(14, true, &extra_len);
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        irb_set_join_task_size(sizes[k]);
        for (size_t i = 0; i < sizeof texts / sizeof texts[0]; i++) {
            char name[32];
            snprintf(name, sizeof name, "join-%zu.off", i);
            check_text(name, texts[i], strlen(texts[i]));
        }
        check_text("plain.off", plain, plain_len);
        check_text("extra.off", extra, extra_len);
    }
    irb_set_join_task_size(0);
    /* -0 and +0 in two parts are one vertex, the first one's spelling: (-0, 0, 0). */
    npsoff_lint_options o = {.threads = 2, .part_bytes = 1};
    npsoff_diags *s = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    assert_int_equal(npsoff_compile_buffer("z.off", texts[3], strlen(texts[3]), &o, s, &ir), NPSOFF_OK);
    assert_non_null(ir);
    assert_int_equal(ir->nvertices, 3);
    assert_true(ir->vertices[0][0] == 0 && signbit(ir->vertices[0][0]));
    assert_int_equal(ir->corners[3], 0);
    npsoff_ir_free(ir);
    npsoff_diags_free(s);
    free(plain);
    free(extra);
}

/* Cuts that must be parsed again with what follows: a comment, a block and a pending statement
 * across a split point, mistakes on either side of one. */
static void test_unclean_cuts(void **state) {
    (void)state;
    static const char *texts[] = {
        UNITS "defphysics density 1 defend\n/* commented out:\ndefpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n*/\n"
              "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n",
        UNITS "defphysics density 1\ndefpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\ndefpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n",
        UNITS
        "defphysics density 1\nsetmaterial m\ndefpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\nmass_amount 3\ndefend\n"
        "defmaterial m diffuse 1 1 1 defend\n",
        UNITS "defbx\nsize 1 2 3\ndefpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\ndefend\n",
        UNITS "defphysics density 1 defend\ndefpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n\"open string\n"
              "defpoly 0 0 1 3 0 0 0 1 0 0 0 1,5 0\ndefpoly 0 0 1 3 0 0 0 1 0 0 0 1 0 \x01\x02\n"
              "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n/* never closed\ndefpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n",
        "\xEF\xBB\xBF" UNITS "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\ndefpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n",
        "OFF\n3 1 0\ndefpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\ndefpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n",
        "",
        "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n",
        /* A block whose 'defend' is missing, a statement taken back into it, and a statement
         * of no block at a split point: the block's missing 'defend' is reported before what
         * comes after the split, which is the next part's (libFuzzer's fuzz_compile found the
         * part reporting "before the end of the file"). */
        "defunits\n dimension meters\n mass kilograms\n\ndefpoly 0 0 1 4 mass kilograms\ndensity 1\n"
        "defpoly 0 0 1 3 0 0 0 1 0 0 2 0 0\n",
    };
    for (size_t i = 0; i < sizeof texts / sizeof texts[0]; i++) {
        char name[32];
        snprintf(name, sizeof name, "unclean-%zu.off", i);
        check_text(name, texts[i], strlen(texts[i]));
    }
}

/* The stream path reads a regular file in parts with pread. */
static void test_stream_parts(void **state) {
    (void)state;
    size_t len;
    char *text = sphere(14, true, &len);
    char path[] = "/tmp/offc-parts-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, text, len), (ssize_t)len);
    close(fd);
    char *dumps[2];
    for (int k = 0; k < 2; k++) {
        npsoff_lint_options o = {.threads = k ? 2 : 1, .part_bytes = k ? 700 : 0};
        grammar_set_fast_path(k == 1);
        FILE *fp = fopen(path, "rb");
        assert_non_null(fp);
        npsoff_diags *s = npsoff_diags_new(0);
        npsoff_lint_stats stats;
        memset(&stats, 0, sizeof stats);
        assert_int_equal(npsoff_lint_stream(path, fp, &o, s, &stats), NPSOFF_OK);
        assert_int_equal(fgetc(fp), EOF); /* read to its end either way */
        fclose(fp);
        buf b = {0};
        putf(&b, "bytes %llu items %llu polygons %llu\n", (unsigned long long)stats.bytes,
             (unsigned long long)stats.items, (unsigned long long)stats.polygons);
        put_diags(&b, s);
        npsoff_diags_free(s);
        fp = fopen(path, "rb");
        s = npsoff_diags_new(0);
        npsoff_ir *ir = NULL;
        putf(&b, "compile %d\n", (int)npsoff_compile_stream(path, fp, &o, s, &ir));
        fclose(fp);
        put_ir(&b, ir);
        npsoff_ir_free(ir);
        npsoff_diags_free(s);
        dumps[k] = b.p;
    }
    assert_same("the stream in parts", path, dumps[0], dumps[1]);
    assert_non_null(strstr(dumps[0], "polygons 7"));
    free(dumps[0]);
    free(dumps[1]);
    unlink(path);
    free(text);
}

/* ---- the incremental compile ---- */

/* A source compile as bytes: the compile and the outline the edits are made against. */
static void put_source(buf *b, npsoff_status st, const npsoff_diags *s, const npsoff_source *src,
                       const npsoff_ir *ir) {
    putf(b, "status %d source %d\n", (int)st, src != NULL);
    put_diags(b, s);
    put_ir(b, ir);
    if (!src) return;
    size_t nb, ns;
    const npsoff_source_block *blocks = npsoff_source_blocks(src, &nb);
    for (size_t i = 0; i < nb; i++) {
        putf(b, "block %s %s %u-%u\n", blocks[i].keyword, blocks[i].name ? blocks[i].name : "-",
             blocks[i].line, blocks[i].end_line);
        for (size_t f = 0; f < blocks[i].nfields; f++)
            putf(b, "  %s %u-%u %u\n", blocks[i].fields[f].keyword, blocks[i].fields[f].line,
                 blocks[i].fields[f].end_line, blocks[i].fields[f].occurrence);
    }
    const npsoff_source_state *states = npsoff_source_states(src, &ns);
    for (size_t i = 0; i < ns; i++)
        putf(b, "state %s %s %u\n", states[i].keyword, states[i].name ? states[i].name : "-", states[i].line);
    double u[5];
    npsoff_source_units(src, u);
    putf(b, "units %a %a %a %a %a\n", u[0], u[1], u[2], u[3], u[4]);
}

/* text with bytes [off, off + cut) replaced by put. */
static char *splice(const char *text, size_t len, size_t off, size_t cut, const char *put_text,
                    size_t *out_len) {
    size_t n = strlen(put_text);
    char *t = malloc(len - cut + n + 1);
    memcpy(t, text, off);
    memcpy(t + off, put_text, n);
    memcpy(t + off + n, text + off + cut, len - off - cut);
    *out_len = len - cut + n;
    t[*out_len] = '\0';
    return t;
}

static size_t find(const char *text, const char *what, int nth) {
    const char *p = text;
    for (int i = 0; i <= nth; i++) {
        p = strstr(i ? p + 1 : p, what);
        assert_non_null(p);
    }
    return (size_t)(p - text);
}

static void test_again(void **state) {
    (void)state;
    size_t len;
    char *text = sphere(14, true, &len);
    /* Each edit of the text before it; the compile after each edit, from the previous one's
     * source, against a compile from scratch. */
    struct {
        const char *at;
        int nth;
        size_t cut;
        const char *put;
    } edits[] = {
        {"density 1000", 0, 12, "mass_amount 2500"},    /* physics: the geometry stays */
        {"defphysics", 0, 0, "/* new line */\n"},       /* every later line moves */
        {"setmaterial red", 3, 15, "setmaterial grey"}, /* a state change mid-file */
        {"defpoly", 500, 0, "/* open\n"},               /* a comment across many parts */
        {"/* open\n", 0, 8, ""},                        /* closed again */
        {"defpoly", 300, 7, "defpolx"},                 /* an error mid-file */
        {"defpolx", 0, 7, "defpoly"},
        {"100.000000", 0, 10, "100.000001"},                       /* the geometry changes */
        {"defpmesh", 0, 0, "defpoly 0 0 1 3 0 0 0 2 0 0 0 2 0\n"}, /* near the end */
        {"defpoly", 0, 0, "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n"},  /* at the first split point */
        {"/* a generated", 0, 0, "\xEF\xBB\xBF"},                  /* at the very start */
        {"defpoly", 0, 0, NULL}, /* longer than the room the source's copy has: a new one */
    };
    /* A comment of 70 kB: more than the 4 kB and 1/64 of the text a source's copy grows into. */
    static char big[70000];
    memset(big, 'x', sizeof big - 1);
    memcpy(big, "/* ", 3);
    memcpy(big + sizeof big - 5, " */\n", 4);
    big[sizeof big - 1] = '\0';
    edits[sizeof edits / sizeof edits[0] - 1].put = big;
    npsoff_source *src = NULL;
    npsoff_diags *s = npsoff_diags_new(0);
    npsoff_ir *ir = NULL;
    npsoff_lint_options small = {.part_bytes = 3000};
    npsoff_status st = npsoff_source_compile_again("e.off", text, len, &small, s, NULL, &src, &ir);
    assert_int_equal(st, NPSOFF_OK);
    assert_non_null(src);
    npsoff_ir_free(ir);
    /* The same edits compiled with the text borrowed (the source keeps no copy; told what
     * changed), from the previous borrowed source: the same results again. */
    npsoff_source *bsrc = NULL;
    npsoff_diags *bs = npsoff_diags_new(0);
    npsoff_ir *bir = NULL;
    assert_int_equal(npsoff_source_compile_borrowed("e.off", text, len, &small, bs, NULL, NULL, &bsrc, &bir),
                     NPSOFF_OK);
    assert_non_null(bsrc);
    assert_ptr_equal(npsoff_source_text(bsrc, NULL), text); /* no copy */
    npsoff_ir_free(bir);
    for (size_t e = 0; e < sizeof edits / sizeof edits[0]; e++) {
        size_t nlen, at = find(text, edits[e].at, edits[e].nth);
        char *next = splice(text, len, at, edits[e].cut, edits[e].put, &nlen);
        npsoff_text_change change = {at, edits[e].cut, strlen(edits[e].put)};
        free(text); /* the borrowed source's text: it is told what changed, and never reads it */
        text = next;
        len = nlen;
        /* from scratch, without the fast path */
        grammar_set_fast_path(false);
        npsoff_diags *s1 = npsoff_diags_new(0);
        npsoff_source *src1 = NULL;
        npsoff_ir *ir1 = NULL;
        npsoff_status st1 = npsoff_source_compile("e.off", text, len, NULL, s1, &src1, &ir1);
        buf want = {0};
        put_source(&want, st1, s1, src1, ir1);
        grammar_set_fast_path(true);
        /* again, from the previous source (which the call frees) */
        npsoff_diags_clear(s);
        ir = NULL;
        npsoff_source *prev = src;
        src = NULL;
        st = npsoff_source_compile_again("e.off", text, len, &small, s, prev, &src, &ir);
        buf got = {0};
        put_source(&got, st, s, src, ir);
        char what[64];
        snprintf(what, sizeof what, "compile again after edit %zu", e);
        assert_same(what, "e.off", want.p, got.p);
        free(got.p);
        /* borrowed; edit 3 without its change (the whole text parsed again) */
        npsoff_diags_clear(bs);
        bir = NULL;
        npsoff_source *bprev = bsrc;
        bsrc = NULL;
        st = npsoff_source_compile_borrowed("e.off", text, len, &small, bs, bprev, e == 3 ? NULL : &change,
                                            &bsrc, &bir);
        buf got2 = {0};
        put_source(&got2, st, bs, bsrc, bir);
        snprintf(what, sizeof what, "compile borrowed after edit %zu", e);
        assert_same(what, "e.off", want.p, got2.p);
        if (bsrc) assert_ptr_equal(npsoff_source_text(bsrc, NULL), text);
        free(got2.p);
        npsoff_ir_free(bir);
        if (!bsrc) {
            st = npsoff_source_compile_borrowed("e.off", text, len, &small, bs, NULL, NULL, &bsrc, &bir);
            npsoff_ir_free(bir);
        }
        free(want.p);
        npsoff_ir_free(ir);
        npsoff_ir_free(ir1);
        npsoff_source_free(src1);
        npsoff_diags_free(s1);
        if (!src) { /* a text that does not parse starts the next compile from scratch */
            st = npsoff_source_compile_again("e.off", text, len, &small, s, NULL, &src, &ir);
            npsoff_ir_free(ir);
            ir = NULL;
        }
    }
    npsoff_source_free(src);
    src = NULL;
    /* a change that does not fit the lengths is refused (the source given is freed) */
    npsoff_text_change wrong = {len, 5, 0};
    bir = NULL;
    assert_int_equal(npsoff_source_compile_borrowed("e.off", text, len, &small, bs, bsrc, &wrong, &src, &bir),
                     NPSOFF_ERR_ARGUMENT);
    assert_null(src);
    assert_null(bir);
    /* a text not NUL-terminated where it ends cannot be borrowed */
    assert_int_equal(
        npsoff_source_compile_borrowed("e.off", text, len - 1, &small, bs, NULL, NULL, &src, &bir),
        text[len - 1] ? NPSOFF_ERR_ARGUMENT : NPSOFF_OK);
    npsoff_source_free(src);
    npsoff_ir_free(bir);
    npsoff_diags_free(bs);
    npsoff_diags_free(s);
    free(text);
}

/* npsoff_ir_share: the same IR bit for bit without a copy of the geometry; the share's small
 * arrays are its own; either may go first (a sanitizer or valgrind sees a use after free). */
static char *ir_dump(const npsoff_ir *ir) {
    buf b = {0};
    put_ir(&b, ir);
    putf(&b, "forces %zu globals %zu controls %zu mappings %zu keys %zu materials %zu path %s name %s\n",
         ir->nforces, ir->nglobal_forces, ir->ncontrols, ir->nmappings, ir->nkeys, ir->nmaterials,
         ir->path ? ir->path : "-", ir->physics_name ? ir->physics_name : "-");
    for (size_t i = 0; i < ir->nforces; i++)
        putf(&b, "force %s %a\n", ir->forces[i].name ? ir->forces[i].name : "-", ir->forces[i].magnitude);
    for (size_t i = 0; i < ir->nglobal_forces; i++)
        putf(&b, "global %s\n", ir->global_forces[i].name ? ir->global_forces[i].name : "-");
    return b.p;
}

static void test_share(void **state) {
    (void)state;
    static const char *const files[] = {"examples/jet.off", "examples/breakable_cube.off"};
    for (size_t f = 0; f < sizeof files / sizeof files[0]; f++) {
        size_t len;
        char *text = tu_read_file(files[f], &len);
        npsoff_diags *s = npsoff_diags_new(0);
        npsoff_ir *ir = NULL;
        assert_int_equal(npsoff_compile_buffer(files[f], text, len, NULL, s, &ir), NPSOFF_OK);
        char *want = ir_dump(ir);
        npsoff_ir *a = NULL, *b = NULL;
        assert_int_equal(npsoff_ir_share(ir, &a), NPSOFF_OK);
        char *got = ir_dump(a);
        assert_same("a share", files[f], want, got);
        free(got);
        /* the geometry is the same memory; the small arrays are the share's own */
        assert_ptr_equal(a->vertices, ir->vertices);
        assert_ptr_equal(a->polygons, ir->polygons);
        assert_ptr_equal(a->corners, ir->corners);
        assert_true(f > 0 || ir->nforces > 0); /* the jet's forces */
        if (ir->nforces) {
            assert_ptr_not_equal(a->forces, ir->forces);
            a->forces[0].magnitude = 12345;
        }
        a->nglobal_forces = 0;
        got = ir_dump(ir);
        assert_same("the IR after its share changed", files[f], want, got);
        free(got);
        /* a share of a share, then the compiled IR goes first, then the first share */
        if (ir->nforces) a->forces[0].magnitude = ir->forces[0].magnitude;
        a->nglobal_forces = ir->nglobal_forces;
        assert_int_equal(npsoff_ir_share(a, &b), NPSOFF_OK);
        npsoff_ir_free(ir);
        got = ir_dump(b);
        assert_same("a share of a share, its IR freed", files[f], want, got);
        free(got);
        npsoff_ir_free(a);
        got = ir_dump(b);
        assert_same("the last share", files[f], want, got);
        free(got);
        /* a loaded IR is not the compiler's: refused */
        void *data = NULL;
        size_t size = 0;
        assert_int_equal(npsoff_write_binary(b, NULL, &data, &size, NULL, NULL), NPSOFF_OK);
        npsoff_ir *loaded = NULL, *c = b;
        assert_int_equal(npsoff_load_memory(data, size, &loaded, NULL), NPSOFF_LOAD_OK);
        assert_int_equal(npsoff_ir_share(loaded, &c), NPSOFF_ERR_ARGUMENT);
        assert_null(c);
        assert_int_equal(npsoff_ir_share(NULL, &c), NPSOFF_ERR_ARGUMENT);
        npsoff_ir_free(loaded);
        npsoff_free(data);
        npsoff_ir_free(b);
        free(want);
        npsoff_diags_free(s);
        free(text);
    }
}

/* ---- the worker pool (compiler/parallel.c) ---- */

/* Each task writes its own slot once: every task runs, and runs once, whatever the threads
 * (more than PAR_MAX_THREADS are as many), and what a worker wrote is seen after par_run. */
static void count_task(void *user, size_t i) { ((atomic_uint *)user)[i]++; }

static void test_pool_tasks(void **state) {
    (void)state;
    enum { N = 1000 };
    static atomic_uint seen[N];
    static const size_t ntasks[] = {0, 1, 2, 7, N};
    static const unsigned threads[] = {0, 1, 2, 3, 8, 200};
    for (size_t a = 0; a < sizeof ntasks / sizeof ntasks[0]; a++)
        for (size_t t = 0; t < sizeof threads / sizeof threads[0]; t++) {
            for (size_t i = 0; i < N; i++)
                atomic_init(&seen[i], 0);
            par_run(ntasks[a], threads[t], count_task, seen);
            for (size_t i = 0; i < N; i++)
                if (atomic_load(&seen[i]) != (i < ntasks[a] ? 1u : 0u))
                    fail_msg("%zu tasks on %u threads: task %zu ran %u times", ntasks[a], threads[t], i,
                             atomic_load(&seen[i]));
            par_stats st = par_get_stats();
            assert_true(st.alive <= PAR_MAX_THREADS);
            assert_int_equal(st.idle, st.alive); /* every worker parked again */
        }
    /* a task beside the caller's own work, then par_run while it runs */
    for (size_t i = 0; i < N; i++)
        atomic_init(&seen[i], 0);
    par_async a;
    bool started = par_start(&a, count_task, seen + N - 1);
    par_run(N - 1, 4, count_task, seen);
    par_wait(&a);
    if (!started) count_task(seen + N - 1, 0);
    for (size_t i = 0; i < N; i++)
        assert_int_equal(atomic_load(&seen[i]), 1);
}

/* The workers are kept between calls: compiling a text in parts many times on 3 threads
 * starts at most 2 threads (the caller is the third), where starting them on every call made
 * one of each pass, part and object (a joining of a part alone started two).  npsoff_shutdown
 * joins them all; the next compile starts them again and gives the same bytes. */
static void test_pool_kept(void **state) {
    (void)state;
    size_t len;
    char *text = sphere(14, true, &len);
    npsoff_lint_options one = {.threads = 1};
    char *want = compile_dump("extra.off", text, len, &one);
    npsoff_shutdown();
    par_stats before = par_get_stats();
    assert_int_equal(before.alive, 0);
    for (int k = 0; k < 20; k++) {
        npsoff_lint_options o = {.threads = 3, .part_bytes = (size_t)97 + (size_t)k * 500};
        char *got = compile_dump("extra.off", text, len, &o);
        assert_same("3 threads, again and again", "extra.off", want, got);
        free(got);
    }
    par_stats after = par_get_stats();
    assert_true(after.started - before.started >= 1); /* the parts did run in parallel */
    assert_true(after.started - before.started <= 2);
    assert_int_equal(after.alive, after.started - before.started);
    assert_int_equal(after.idle, after.alive);
    npsoff_shutdown();
    assert_int_equal(par_get_stats().alive, 0);
    npsoff_lint_options o = {.threads = 3, .part_bytes = 97};
    char *got = compile_dump("extra.off", text, len, &o);
    assert_same("3 threads after npsoff_shutdown", "extra.off", want, got);
    free(got);
    assert_true(par_get_stats().alive >= 1);
    free(want);
    free(text);
}

/* A thread the system refuses (pthread_create failing) means fewer threads, never another
 * result or a crash: with no worker at all, and with one (which the bounding sphere of the
 * large text takes, so that the passes beside it get none), the bytes are one thread's. */
static int pool_teardown(void **state) {
    (void)state;
    par_set_thread_limit(PAR_NO_LIMIT);
    return 0;
}

static void test_pool_refused(void **state) {
    (void)state;
    size_t small_len, big_len;
    char *small = sphere(14, true, &small_len), *big = sphere(188, false, &big_len);
    npsoff_lint_options one = {.threads = 1};
    char *want_small = compile_dump("extra.off", small, small_len, &one);
    char *want_big = compile_dump("big.off", big, big_len, &one);
    for (unsigned limit = 0; limit < 2; limit++) {
        npsoff_shutdown();
        par_set_thread_limit(limit);
        npsoff_lint_options o = {.threads = 4, .part_bytes = 97};
        char *got = compile_dump("extra.off", small, small_len, &o);
        char what[64];
        snprintf(what, sizeof what, "4 threads, %u of them to be had", limit);
        assert_same(what, "extra.off", want_small, got);
        free(got);
        npsoff_lint_options ob = {.threads = 3};
        got = compile_dump("big.off", big, big_len, &ob);
        assert_same(what, "big.off", want_big, got);
        free(got);
        par_stats st = par_get_stats();
        assert_int_equal(st.alive, limit);
    }
    par_set_thread_limit(PAR_NO_LIMIT);
    free(want_small);
    free(want_big);
    free(small);
    free(big);
}

/* Two users in one process: two threads compile at once, each on 3 threads, each taking
 * workers of its own; both get one thread's bytes, every time. */
typedef struct pool_user {
    const char *text;
    size_t len;
    char *got[4];
} pool_user;

static void *pool_user_main(void *arg) {
    pool_user *u = arg;
    for (int k = 0; k < 4; k++) {
        npsoff_lint_options o = {.threads = 3, .part_bytes = (size_t)97 + (size_t)k * 1000};
        u->got[k] = compile_dump("extra.off", u->text, u->len, &o);
    }
    return NULL;
}

static void test_pool_two_users(void **state) {
    (void)state;
    size_t len;
    char *text = sphere(14, true, &len);
    npsoff_lint_options one = {.threads = 1};
    char *want = compile_dump("extra.off", text, len, &one);
    par_stats before = par_get_stats();
    pool_user u[2] = {{text, len, {NULL}}, {text, len, {NULL}}};
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, pool_user_main, &u[1]), 0);
    pool_user_main(&u[0]);
    assert_int_equal(pthread_join(t, NULL), 0);
    for (int i = 0; i < 2; i++)
        for (int k = 0; k < 4; k++) {
            assert_same("two compiles at once", "extra.off", want, u[i].got[k]);
            free(u[i].got[k]);
        }
    par_stats after = par_get_stats();
    assert_true(after.alive <= before.alive + 4); /* two callers, two workers each at most */
    assert_int_equal(after.idle, after.alive);
    free(want);
    free(text);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_examples_and_goldens),
        cmocka_unit_test(test_generated),
        cmocka_unit_test(test_parallel_ir),
        cmocka_unit_test_teardown(test_join_tasks, join_teardown),
        cmocka_unit_test(test_unclean_cuts),
        cmocka_unit_test(test_stream_parts),
        cmocka_unit_test(test_again),
        cmocka_unit_test(test_share),
        cmocka_unit_test(test_pool_tasks),
        cmocka_unit_test(test_pool_kept),
        cmocka_unit_test_teardown(test_pool_refused, pool_teardown),
        cmocka_unit_test(test_pool_two_users),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    npsoff_shutdown();
    return rc;
}
