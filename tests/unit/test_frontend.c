/* test_frontend.c - the scanner, parser and shape checker: positions, recovery, messages. */
#define _GNU_SOURCE
#include "testutil.h"

#include <stdlib.h>
#include <sys/resource.h>

#include "grammar.h"
#include "parse_internal.h"

/* Lints text and compares the whole rendered diagnostic list with `expected`. */
static void expect_diags(const char *text, const char *expected) {
    npsoff_diags *s = lint_text(text);
    char buf[8192];
    render_all(s, buf, sizeof buf);
    assert_string_equal(buf, expected);
    npsoff_diags_free(s);
}

static void test_clean_file(void **state) {
    (void)state;
    expect_diags(UNITS "defmaterial m diffuse 1 0 0 defend\nsetmaterial m\n"
                       "defpoly 0 0 1 3  0 0 0  1 0 0  0 1 0\n",
                 "");
}

static void test_crlf_and_bom_positions(void **state) {
    (void)state;
    expect_diags("\xEF\xBB\xBF"
                 "defunits\r\n  dimension meters\r\ndefend\r\n  foo\r\n",
                 "4:3: error: unknown keyword 'foo' [unknown-keyword]\n");
}

static void test_unterminated_comment_reports_opening_line(void **state) {
    (void)state;
    expect_diags(UNITS "/* one\n two\n three\n",
                 "2:1: error: comment opened here is never closed by '*/' [unterminated-comment]\n");
}

static void test_nested_comment_warns_and_points_at_opener(void **state) {
    (void)state;
    expect_diags(UNITS "/* a\n /* b */\n",
                 "3:2: warning: '/*' within a comment [nested-comment]\n"
                 "2:1: note: the comment opened here is still open; comments do not nest [nested-comment]\n");
}

static void test_missing_defend_at_next_block_and_eof(void **state) {
    (void)state;
    expect_diags(UNITS "defmaterial a diffuse 1 1 1\ndefmaterial b\n diffuse 1 1 1\n"
                       "setmaterial a setmaterial b\ndefforce f force_direction 1 0 0\n",
                 "3:1: error: expected 'defend' to close 'defmaterial' (line 2) before 'defmaterial' "
                 "[missing-defend]\n"
                 "2:1: note: 'defmaterial' opened here [missing-defend]\n"
                 "5:1: error: expected 'defend' to close 'defmaterial' (line 3) before 'setmaterial' "
                 "[missing-defend]\n"
                 "3:1: note: 'defmaterial' opened here [missing-defend]\n"
                 "7:1: error: expected 'defend' to close 'defforce' (line 6) before the end of the file "
                 "[missing-defend]\n"
                 "6:1: note: 'defforce' opened here [missing-defend]\n");
}

static void test_statement_inside_block_is_one_error(void **state) {
    (void)state;
    /* The statement is misplaced, not the defend missing: the fields after it stay in the block. */
    expect_diags(UNITS "defmaterial m\n diffuse 1 1 1\n setmaterial m\n alpha 0.5\ndefend\n",
                 "4:2: error: 'setmaterial' cannot stand inside 'defmaterial'; statements go between blocks: "
                 "move it after 'defend' [misplaced-keyword]\n");
}

static void test_stray_keywords(void **state) {
    (void)state;
    expect_diags(
        "3 4 5\n" UNITS "location 1 2 3\ndefend\ndefend setmatrial\n",
        "1:1: error: unexpected number 3 before the first keyword [syntax-error]\n"
        "3:1: error: 'location' outside a block; 'location' belongs in 'defphysics' [misplaced-keyword]\n"
        "4:1: error: 'defend' with no open block [unmatched-defend]\n"
        "5:1: error: 'defend' with no open block [unmatched-defend]\n"
        "5:8: error: unknown keyword 'setmatrial'; did you mean 'setmaterial'? [unknown-keyword]\n");
}

static void test_unknown_keyword_inside_block(void **state) {
    (void)state;
    expect_diags(UNITS "defphysics\n mass_amount 5 mass_centre 0 0 0\n elasticty 0.5\ndefend\n",
                 "3:16: error: unknown keyword 'mass_centre'; did you mean 'mass_center'? [unknown-keyword]\n"
                 "4:2: error: unknown keyword 'elasticty'; did you mean 'elasticity'? [unknown-keyword]\n");
}

static void test_argument_shapes(void **state) {
    (void)state;
    expect_diags(UNITS "defphysics\n location 1 2\n elasticity yes\ndefend\n"
                       "defforce f force_direction 1 0 0 asleep maybe force_type bent defend\n"
                       "defforce force_direction 1 0 0 defend\n"
                       "defforce g force_magnitude 1 defend\n",
                 "3:2: error: 'location' takes 3 numbers; 2 given [wrong-arg-count]\n"
                 "4:13: error: 'elasticity' takes a number here; found yes/no [wrong-arg-type]\n"
                 "6:41: error: 'asleep' takes yes or no; found a name [wrong-arg-type]\n"
                 "6:58: error: unknown force_type 'bent' [bad-value]\n"
                 "7:1: error: 'defforce' needs a name [missing-name]\n"
                 "8:1: error: 'defforce g' has no 'force_direction' [missing-field]\n");
}

static void test_repeated_field_warns_with_note(void **state) {
    (void)state;
    expect_diags(UNITS "defphysics\n elasticity 0.5\n elasticity 0.6\ndefend\n",
                 "4:2: warning: 'elasticity' given again in 'defphysics'; this one wins [repeated-field]\n"
                 "3:2: note: first given here [repeated-field]\n");
}

/* A fast line with no arguments, before any line with some (found by fuzz_write: the fast
 * path's argument array did not exist yet, and UBSan refuses an offset of a null pointer):
 * the same error as the scanner's path gives. */
static void test_fast_line_without_arguments(void **state) {
    (void)state;
    expect_diags(UNITS "defpoly \n",
                 "2:1: error: 'defpoly' needs a normal (3 numbers), a vertex count and the vertices "
                 "[wrong-arg-count]\n");
    expect_diags(UNITS "defpoly", "2:1: error: 'defpoly' needs a normal (3 numbers), a vertex count and "
                                  "the vertices [wrong-arg-count]\n");
}

static void test_vertex_counts(void **state) {
    (void)state;
    expect_diags(UNITS "defpoly 0 0 1 4 0 0 0 1 0 0 0 1 0\n"
                       "defpoly 0 0 1 3 0 0 0 1 0 0 0 1\n"
                       "defpoly 0 0 1 2.5 0 0 0\n"
                       "defpmesh vertices 3 0 0 0 1 0 0 0 1 0 faces 2 3 0 1 2 defend\n",
                 "2:15: error: 'defpoly' declares 4 vertices but gives 3 [vertex-count-mismatch]\n"
                 "3:15: error: 'defpoly' declares 3 vertices but gives 8 coordinates, not a whole number of "
                 "vertices [vertex-count-mismatch]\n"
                 "4:15: error: 'defpoly' needs a whole number of at least 3 vertices here; found 2.5 "
                 "[vertex-count-mismatch]\n"
                 "5:45: error: 'faces' declares 2 faces but gives 1 [vertex-count-mismatch]\n");
}

static void test_lexical_errors(void **state) {
    (void)state;
    static const char text[] = UNITS "defphysics location 1.5-2 0 0 defend\n@$%\x01\x02 \xC3\xA9\n\"open\n";
    npsoff_diags *s = npsoff_diags_new(0);
    assert_int_equal(npsoff_lint_buffer("t.off", text, sizeof text - 1, NULL, s, NULL), NPSOFF_OK);
    npsoff_diags_sort(s);
    char buf[4096];
    render_all(s, buf, sizeof buf);
    assert_string_equal(
        buf,
        "2:21: error: malformed number '1.5-2'; two numbers must be separated by white space [bad-number]\n"
        "3:1: error: 5 unexpected characters, starting with '@' [bad-character]\n"
        "3:7: error: 2 unexpected bytes, starting with 0xC3; NPSOFF text is ASCII outside comments "
        "[bad-character]\n"
        "4:1: error: string not closed by '\"' before the end of the line [bad-string]\n");
    npsoff_diags_free(s);
}

static void test_nul_bytes(void **state) {
    (void)state;
    static const char text[] = "defunits\0\0\0 defend\n";
    npsoff_diags *s = npsoff_diags_new(0);
    assert_int_equal(npsoff_lint_buffer("t.off", text, sizeof text - 1, NULL, s, NULL), NPSOFF_OK);
    char buf[1024];
    render_all(s, buf, sizeof buf);
    assert_string_equal(buf, "1:9: error: 3 unexpected bytes, starting with 0x00 [bad-character]\n");
    npsoff_diags_free(s);
}

static void test_long_tokens(void **state) {
    (void)state;
    char text[2048];
    char name[301];
    memset(name, 'a', 300);
    name[300] = '\0';
    snprintf(text, sizeof text, UNITS "defmaterial %.255s defend setmaterial %.255s\ndefmaterial %s defend\n",
             name, name, name);
    npsoff_diags *s = lint_text(text);
    char buf[4096];
    render_all(s, buf, sizeof buf);
    /* The over-long name is cut to its first 255 bytes, so it repeats the first material's. */
    assert_string_equal(buf, "3:13: error: name of 300 bytes; the limit is 255 [token-too-long]\n"
                             "3:13: error: material '"
                             "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa' is defined twice "
                             "[duplicate-definition]\n"
                             "2:13: note: first defined here [duplicate-definition]\n");
    npsoff_diags_free(s);
}

static void test_foreign_formats(void **state) {
    (void)state;
    expect_diags("OFF\n4 4 6\n0 0 0\n",
                 "1:1: error: this is a Geomview OFF file, not an NPSOFF file; "
                 "offc reads the NPS Object File Format; 'offc import FILE -o OUT.off' "
                 "converts this one [foreign-format]\n");
    expect_diags("name cube\ntype polyobj\ngeometry indexed_poly cube.geom\n",
                 "1:1: error: this is a DEC OFF file, not an NPSOFF file; "
                 "offc reads the NPS Object File Format; convert the file first [foreign-format]\n");
    expect_diags("v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\n",
                 "1:1: error: this is an NFF file, not an NPSOFF file; "
                 "offc reads the NPS Object File Format; 'offc import FILE -o OUT.off' converts this one "
                 "[foreign-format]\n");
    /* A material called OFF is not a Geomview file. */
    expect_diags(UNITS "defmaterial OFF defend setmaterial OFF\n", "");
}

/* ---- numbers ---- */

static void test_number_syntax(void **state) {
    (void)state;
    static const struct {
        const char *s;
        int ok;
        double v;
        int integer;
    } cases[] = {
        {"1.5", 1, 1.5, 0}, {"-0.00", 1, -0.0, 0}, {"1e3", 1, 1000, 0},    {".5", 1, 0.5, 0},
        {"5.", 1, 5, 0},    {"+3", 1, 3, 1},       {"10000", 1, 10000, 1}, {"2.5E-3", 1, 0.0025, 0},
        {"1e", 0, 0, 0},    {"1.2.3", 0, 0, 0},    {".", 0, 0, 0},         {"1e+", 0, 0, 0},
        {"0x10", 0, 0, 0},  {"1f", 0, 0, 0},       {"--1", 0, 0, 0},       {"1-2", 0, 0, 0},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        double v = 99;
        bool integer = false;
        bool ok = gr_number(cases[i].s, strlen(cases[i].s), &v, &integer);
        assert_int_equal(ok, cases[i].ok);
        if (ok) {
            assert_memory_equal(&v, &cases[i].v, sizeof v); /* bit-exact, so -0 stays -0 */
            assert_int_equal(integer, cases[i].integer);
        }
    }
}

/* The fast path must round exactly as strtod does: compare bit patterns on many numbers. */
static void test_number_matches_strtod(void **state) {
    (void)state;
    uint64_t x = 0x9E3779B97F4A7C15ull;
    char buf[64];
    for (int i = 0; i < 200000; i++) {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        int digits = 1 + (int)(x % 17), point = (int)((x >> 8) % (unsigned)(digits + 1));
        int e = (int)((x >> 16) % 61) - 30;
        size_t n = 0;
        if (x & 0x100000) buf[n++] = '-';
        uint64_t y = x;
        for (int d = 0; d < digits; d++) {
            if (d == point) buf[n++] = '.';
            buf[n++] = (char)('0' + (y % 10));
            y = y / 10 ^ (y << 5);
        }
        if (x & 0x200000) n += (size_t)snprintf(buf + n, sizeof buf - n, "e%d", e);
        buf[n] = '\0';
        double got, want = strtod(buf, NULL);
        bool integer;
        assert_true(gr_number(buf, n, &got, &integer));
        if (memcmp(&got, &want, sizeof got) != 0) fail_msg("'%s': %.17g != strtod %.17g", buf, got, want);
    }
}

/* ---- hostile input ---- */

static void test_random_bytes_never_crash(void **state) {
    (void)state;
    enum { N = 1 << 20 };
    unsigned char *buf = malloc(N);
    assert_non_null(buf);
    uint64_t x = 12345;
    for (int round = 0; round < 8; round++) {
        for (size_t i = 0; i < N; i++) {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            /* Mix keywords' letters, digits and white space with raw bytes. */
            static const char alpha[] = "defpolyunitsmaterial 0123456789.-e\n\t/*\"";
            buf[i] = round & 1 ? (unsigned char)x : (unsigned char)alpha[x % (sizeof alpha - 1)];
        }
        npsoff_diags *s = npsoff_diags_new(100);
        assert_int_equal(npsoff_lint_buffer("r.off", buf, N, NULL, s, NULL), NPSOFF_OK);
        assert_true(npsoff_diags_count(s) <= 100 + 100); /* the limit, plus at most a note each */
        assert_true(npsoff_diags_errors(s) > 0);
        npsoff_diags_free(s);
    }
    free(buf);
}

/* A generated stream, so gigabyte inputs need no gigabytes: `head`, then `fill` bytes of
 * `pattern` repeated, then `tail`. */
typedef struct gen_stream {
    const char *head, *pattern, *tail;
    uint64_t fill, pos;
} gen_stream;

static ssize_t gen_read(void *cookie, char *out, size_t n) {
    gen_stream *g = cookie;
    size_t hl = strlen(g->head), pl = strlen(g->pattern), tl = strlen(g->tail);
    uint64_t total = hl + g->fill + tl;
    size_t k = 0;
    while (k < n && g->pos < total) {
        uint64_t p = g->pos;
        if (p >= hl && p < hl + g->fill) {
            /* Bulk copy of whole runs of the pattern: gigabytes must be cheap to make. */
            size_t off = (size_t)((p - hl) % pl), run = pl - off;
            uint64_t left = hl + g->fill - p;
            if (run > left) run = (size_t)left;
            if (run > n - k) run = n - k;
            memcpy(out + k, g->pattern + off, run);
            k += run;
            g->pos += run;
            continue;
        }
        out[k++] = p < hl ? g->head[p] : g->tail[p - hl - g->fill];
        g->pos++;
    }
    return (ssize_t)k;
}

static long max_rss_kb(void) {
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss;
}

static uint64_t stress_bytes(void) {
    const char *e = getenv("OFFC_STRESS_BYTES");
    return e ? strtoull(e, NULL, 10) : (2ull << 30);
}

static npsoff_diags *lint_stream(gen_stream *g, ast_file *ast) {
    cookie_io_functions_t io = {gen_read, NULL, NULL, NULL};
    FILE *fp = fopencookie(g, "r", io);
    assert_non_null(fp);
    npsoff_diags *s = npsoff_diags_new(0);
    ast_file_init(ast, "big.off");
    assert_int_equal(grammar_parse_stream(fp, ast, s, NULL), NPSOFF_OK);
    grammar_check_shapes(ast, s);
    fclose(fp);
    npsoff_diags_sort(s);
    return s;
}

/* A 2 GB line of blanks and one 2 GB name: memory must not grow with the line. */
static void test_huge_line_bounded_memory(void **state) {
    (void)state;
    long before = max_rss_kb();
    gen_stream blanks = {
        "defunits dimension meters",
        "  \t  \t  \t  \t  \t  \t  \t  \t  \t  \t  \t  \t  \t  \t  \t  \t  \t  \t  \t  \t  \t  \t  \t  \t",
        " defend\n", stress_bytes(), 0};
    ast_file ast;
    npsoff_diags *s = lint_stream(&blanks, &ast);
    assert_int_equal(npsoff_diags_count(s), 0);
    assert_int_equal(ast.nitems, 1);
    ast_file_release(&ast);
    npsoff_diags_free(s);

    gen_stream name = {"defunits\ndefend\ndefmaterial ",
                       "abcdefghijklmnopqrstuvwxyzabcdefghijklmnopqrstuvwxyzabcdefghijklmnopqrstuvwxyz",
                       " defend\n", stress_bytes(), 0};
    s = lint_stream(&name, &ast);
    char buf[1024];
    render_all(s, buf, sizeof buf);
    char want[256];
    snprintf(want, sizeof want, "3:13: error: name of %llu bytes; the limit is 255 [token-too-long]\n",
             (unsigned long long)stress_bytes());
    assert_string_equal(buf, want);
    ast_file_release(&ast);
    npsoff_diags_free(s);
    long grown = max_rss_kb() - before;
    if (grown > 64 * 1024)
        fail_msg("memory grew by %ld kB on a %llu-byte line", grown, (unsigned long long)stress_bytes());
}

/* Ten million tokens: the AST costs a bounded number of bytes per token, nothing else grows. */
static void test_ten_million_tokens(void **state) {
    (void)state;
    const uint64_t tokens = getenv("OFFC_STRESS_BYTES") ? 1000000 : 10000000;
    static const char tri[] = "defpoly 0 0 1 3 0 0 0 1 0 0 0 1 0\n"; /* 14 tokens */
    gen_stream g = {UNITS, tri, "", tokens / 14 * (sizeof tri - 1), 0};
    ast_file ast;
    npsoff_diags *s = lint_stream(&g, &ast);
    assert_int_equal(npsoff_diags_count(s), 0);
    assert_int_equal(ast.nitems, 1 + tokens / 14);
    double per_token = (double)ast.mem.total / (double)tokens;
    if (per_token > 40) fail_msg("the AST takes %.1f bytes per token", per_token);
    ast_file_release(&ast);
    npsoff_diags_free(s);
}

int main(void) {
    const struct CMUnitTest checked[] = {
        cmocka_unit_test(test_clean_file),
        cmocka_unit_test(test_crlf_and_bom_positions),
        cmocka_unit_test(test_unterminated_comment_reports_opening_line),
        cmocka_unit_test(test_nested_comment_warns_and_points_at_opener),
        cmocka_unit_test(test_missing_defend_at_next_block_and_eof),
        cmocka_unit_test(test_statement_inside_block_is_one_error),
        cmocka_unit_test(test_stray_keywords),
        cmocka_unit_test(test_unknown_keyword_inside_block),
        cmocka_unit_test(test_argument_shapes),
        cmocka_unit_test(test_repeated_field_warns_with_note),
        cmocka_unit_test(test_fast_line_without_arguments),
        cmocka_unit_test(test_vertex_counts),
        cmocka_unit_test(test_lexical_errors),
        cmocka_unit_test(test_nul_bytes),
        cmocka_unit_test(test_long_tokens),
        cmocka_unit_test(test_foreign_formats),
        cmocka_unit_test(test_number_syntax),
    };
    /* These allocate too much for cmocka's tracking allocator to be quick: plain malloc. */
    const struct CMUnitTest heavy[] = {
        cmocka_unit_test(test_number_matches_strtod),
        cmocka_unit_test(test_random_bytes_never_crash),
        cmocka_unit_test(test_huge_line_bounded_memory),
        cmocka_unit_test(test_ten_million_tokens),
    };
    int failed = cmocka_run_group_tests_name("frontend", checked, testutil_cmocka_alloc, testutil_libc_alloc);
    failed += cmocka_run_group_tests_name("frontend-stress", heavy, NULL, NULL);
    return failed;
}
