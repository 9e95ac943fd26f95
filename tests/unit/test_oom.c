/* test_oom.c - out-of-memory injection, SQLite's way: the allocator hook fails the Nth
 * allocation (and every one after it, or only that one), for N = 1, 2, 3, ... until a run
 * completes without reaching N.  Every run must end in a clean status, with nothing leaked.
 *
 * The pipeline compile -> write binary -> write ascii -> load is tested one stage at a time:
 * a run that fails in stage k never reaches stage k+1, so injecting into each stage on its own
 * (with the earlier stages' results made beforehand, outside the hook) covers exactly the runs
 * of the whole pipeline, at a fraction of the cost.  Linting files with errors adds the
 * diagnostics sink's allocations.  The inputs use only unit words offc resolves itself (SI,
 * and degrees), so the UDUNITS-2 database, which is read with the C library's malloc outside
 * the hook and kept for the process, is never loaded. */
#include "testutil.h"

#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <unistd.h>

#include "npsoff/compiler.h"
#include "npsoff/formats.h"
#include "npsoff/ir.h"
#include "npsoff/load.h"

/* A run that still reaches new allocations after this many is looping, not recovering. */
#define MAX_RUNS 200000ul

/* ---- the failing allocator (testutil.h's tu_oom) ---- */

static void oom_arm(unsigned long target, bool persistent) {
    tu_oom_begin(false);
    tu_oom()->persistent = persistent;
    tu_oom_refuse_from(target);
}

static void oom_disarm(void) { npsoff_set_allocator(NULL); }

/* ---- the driver ---- */

/* A stage runs once under the armed hook, frees everything it got, checks that its status is
 * clean for what the hook did, and returns true when it completed (false: it reported no
 * memory). */
typedef bool (*stage_fn)(void *ctx);

/* Runs the stage for N = 1, 2, ... until a run makes no more than N-1 allocations; returns
 * how many runs that took. */
static unsigned long oom_loop(const char *what, stage_fn stage, void *ctx, bool persistent) {
    unsigned long n;
    for (n = 1; n < MAX_RUNS; n++) {
        oom_arm(n, persistent);
        bool done = stage(ctx);
        oom_disarm();
        if (tu_oom()->live != 0)
            fail_msg("%s, allocation %lu failing (%s): %ld blocks leaked", what, n,
                     persistent ? "and all after it" : "alone", tu_oom()->live);
        if (tu_oom()->failures == 0) {
            if (!done) fail_msg("%s: reported no memory with no allocation refused (run %lu)", what, n);
            break;
        }
    }
    if (n == MAX_RUNS) fail_msg("%s: still allocating after %lu runs", what, n);
    print_message("%-40s %-10s %5lu runs (%lu allocations)\n", what, persistent ? "persistent" : "transient",
                  n, n - 1);
    return n;
}

/* The strict rule: success only when no allocation was refused, NOMEM only when one was. */
static bool verdict(const char *what, npsoff_status st) {
    if (st == NPSOFF_OK) {
        if (tu_oom()->failures)
            fail_msg("%s: OK although allocation %lu was refused", what, tu_oom()->target);
        return true;
    }
    if (st != NPSOFF_ERR_NOMEM)
        fail_msg("%s: status %d (%s) with allocation %lu refused, not NOMEM", what, st,
                 npsoff_status_string(st), tu_oom()->target);
    if (!tu_oom()->failures) fail_msg("%s: NOMEM with no allocation refused", what);
    return false;
}

/* ---- invariants of a finished object (a compile or a load that reported OK) ---- */

static void check_index(uint32_t i, size_t n, const char *what) {
    if (i != NPSOFF_NONE && i >= n) fail_msg("%s index %u out of %zu", what, i, n);
}

static void check_ir(const npsoff_ir *ir) {
    assert_non_null(ir);
    for (size_t i = 0; i < ir->nvertices; i++)
        for (int k = 0; k < 3; k++)
            if (isnan(ir->vertices[i][k])) fail_msg("vertex %zu is NaN", i);
    for (size_t i = 0; i < ir->ncorners; i++)
        assert_true(ir->corners[i] < ir->nvertices);
    for (size_t i = 0; i < ir->npolygons; i++) {
        const npsoff_polygon *p = &ir->polygons[i];
        assert_true(p->count <= ir->ncorners && p->first <= ir->ncorners - p->count);
        check_index(p->material, ir->nmaterials, "material");
        check_index(p->texture, ir->ntextures, "texture");
        check_index(p->light, ir->nlights, "light");
        check_index(p->lmodel, ir->nlmodels, "lmodel");
    }
    for (size_t i = 0; i < ir->nmaterials; i++)
        assert_non_null(ir->materials[i].name);
}

/* ---- the subjects ---- */

/* Each input, and the reference results the stages compare with, made beforehand with the C
 * library's allocator. */
typedef struct subject {
    const char *path;
    npsoff_ir *ir;
    void *bin, *compact;
    size_t bin_size, compact_size;
    char *text;
    size_t text_size;
} subject;

/* Both are SI: su25.off as the paper wrote it; primitives.off for the tessellations. */
static subject subjects[] = {{.path = "examples/su25.off"}, {.path = "examples/primitives.off"}};
#define NSUBJECTS (sizeof subjects / sizeof *subjects)

static int setup_refs(void **state) {
    (void)state;
    npsoff_binary_options lossless = {0}, compact = {.compact = true};
    for (size_t i = 0; i < NSUBJECTS; i++) {
        subject *j = &subjects[i];
        npsoff_diags *sink = npsoff_diags_new(0);
        if (!sink || npsoff_compile_file(j->path, NULL, sink, &j->ir) != NPSOFF_OK) return -1;
        npsoff_diags_free(sink);
        if (npsoff_write_binary(j->ir, &lossless, &j->bin, &j->bin_size, NULL, NULL) != NPSOFF_OK ||
            npsoff_write_binary(j->ir, &compact, &j->compact, &j->compact_size, NULL, NULL) != NPSOFF_OK ||
            npsoff_write_ascii(j->ir, &j->text, &j->text_size) != NPSOFF_OK)
            return -1;
    }
    return 0;
}

static int teardown_refs(void **state) {
    (void)state;
    for (size_t i = 0; i < NSUBJECTS; i++) {
        subject *j = &subjects[i];
        npsoff_free(j->bin);
        npsoff_free(j->compact);
        npsoff_free(j->text);
        npsoff_ir_free(j->ir);
    }
    npsoff_shutdown();
    return 0;
}

/* ---- the stages ---- */

/* Allocations the code recovers from by taking another way to the same result (SQLite's
 * "benign" failures): the bounding sphere, for one, falls back from a fast algorithm that
 * needs scratch memory to one that needs none.  Such a run may report OK, but only with the
 * very result an unhindered run gives. */
static unsigned long benign;

/* Compile: the sink is made inside the hook too. */
static bool stage_compile(void *ctx) {
    const subject *j = ctx;
    npsoff_diags *sink = npsoff_diags_new(0);
    if (!sink) {
        assert_true(tu_oom()->failures > 0);
        return false;
    }
    npsoff_ir *ir = NULL;
    npsoff_status st = npsoff_compile_file(j->path, NULL, sink, &ir);
    bool done;
    if (st == NPSOFF_OK && tu_oom()->failures) {
        /* Compare what was made with the reference: stop refusing, but keep counting blocks. */
        unsigned long target = tu_oom()->target;
        tu_oom()->target = 0;
        npsoff_binary_options lossless = {0};
        void *data = NULL;
        size_t size = 0;
        assert_int_equal(npsoff_write_binary(ir, &lossless, &data, &size, NULL, NULL), NPSOFF_OK);
        if (size != j->bin_size || memcmp(data, j->bin, size) != 0)
            fail_msg("compile %s: OK with allocation %lu refused, but the object differs from an unhindered "
                     "compile",
                     j->path, target);
        npsoff_free(data);
        tu_oom()->target = target;
        benign++;
        done = false; /* a refusal was seen: the loop goes on */
    } else {
        /* The inputs are clean: the sink holds nothing, so no diagnostic can have been lost. */
        done = verdict("compile", st);
    }
    if (st == NPSOFF_OK) {
        check_ir(ir);
        assert_int_equal(ir->npolygons, j->ir->npolygons);
    } else {
        assert_null(ir);
    }
    npsoff_ir_free(ir);
    npsoff_diags_free(sink);
    return done;
}

typedef struct write_ctx {
    const subject *j;
    bool compact;
} write_ctx;

static bool stage_write_binary(void *ctx) {
    const write_ctx *w = ctx;
    npsoff_binary_options opt = {.compact = w->compact};
    void *data = NULL;
    size_t size = 0;
    double max_error = -1, max_normal_error = -1;
    npsoff_status st = npsoff_write_binary(w->j->ir, &opt, &data, &size, &max_error, &max_normal_error);
    bool done = verdict(w->compact ? "write binary --compact" : "write binary", st);
    if (done) {
        /* A run that succeeded gives the same bytes as every other. */
        assert_int_equal(size, w->compact ? w->j->compact_size : w->j->bin_size);
        assert_memory_equal(data, w->compact ? w->j->compact : w->j->bin, size);
    }
    npsoff_free(data);
    return done;
}

static bool stage_write_ascii(void *ctx) {
    const subject *j = ctx;
    char *text = NULL;
    size_t size = 0;
    npsoff_status st = npsoff_write_ascii(j->ir, &text, &size);
    bool done = verdict("write ascii", st);
    if (done) {
        assert_int_equal(size, j->text_size);
        assert_memory_equal(text, j->text, size);
        assert_int_equal(text[size], '\0');
    }
    npsoff_free(text);
    return done;
}

typedef struct load_ctx {
    const subject *j;
    const void *data; /* for npsoff_load_memory and npsoff_load_view */
    size_t size;
    const char *path; /* for npsoff_load_file and npsoff_load_view_file */
} load_ctx;

/* The load statuses allowed: NOMEM exactly when an allocation was refused. */
static bool load_verdict(const load_ctx *l, const char *what, npsoff_load_status st,
                         const npsoff_load_error *err, npsoff_ir *ir) {
    if (st == NPSOFF_LOAD_OK) {
        if (tu_oom()->failures)
            fail_msg("%s: OK although allocation %lu was refused", what, tu_oom()->target);
        check_ir(ir);
        assert_int_equal(ir->npolygons, l->j->ir->npolygons);
        assert_int_equal(ir->nvertices, l->j->ir->nvertices);
        return true;
    }
    if (st != NPSOFF_LOAD_NOMEM)
        fail_msg("%s: status %d (%s: %s) with allocation %lu refused, not NOMEM", what, st,
                 npsoff_load_status_string(st), err->message, tu_oom()->target);
    if (!tu_oom()->failures) fail_msg("%s: NOMEM with no allocation refused", what);
    assert_null(ir);
    return false;
}

static bool stage_load(void *ctx) {
    const load_ctx *l = ctx;
    npsoff_ir *ir = NULL;
    npsoff_load_error err;
    memset(&err, 0, sizeof err);
    npsoff_load_status st =
        l->path ? npsoff_load_file(l->path, &ir, &err) : npsoff_load_memory(l->data, l->size, &ir, &err);
    bool done = load_verdict(l, l->path ? "load file" : "load memory", st, &err, ir);
    npsoff_ir_free(ir);
    return done;
}

/* The zero-copy view, and the IR made from it afterwards (one more allocation). */
static bool stage_load_view(void *ctx) {
    const load_ctx *l = ctx;
    npsoff_view *v = NULL;
    npsoff_load_error err;
    memset(&err, 0, sizeof err);
    npsoff_load_status st =
        l->path ? npsoff_load_view_file(l->path, &v, &err) : npsoff_load_view(l->data, l->size, &v, &err);
    const char *what = l->path ? "load view file" : "load view";
    if (st != NPSOFF_LOAD_OK) {
        if (st != NPSOFF_LOAD_NOMEM)
            fail_msg("%s: status %d (%s: %s) with allocation %lu refused, not NOMEM", what, st,
                     npsoff_load_status_string(st), err.message, tu_oom()->target);
        if (!tu_oom()->failures) fail_msg("%s: NOMEM with no allocation refused", what);
        assert_null(v);
        return false;
    }
    assert_int_equal(v->npolygons, l->j->ir->npolygons);
    assert_int_equal(v->nvertices, l->j->ir->nvertices);
    npsoff_ir *ir = NULL;
    st = npsoff_view_to_ir(v, &ir, &err);
    bool done = load_verdict(l, "view to IR", st, &err, ir);
    npsoff_ir_free(ir);
    npsoff_view_free(v);
    return done;
}

/* Lint a file with errors: here diagnostics do go to the sink, and a sink allocation that
 * fails loses a diagnostic rather than the run, so OK is also clean when the sink says so. */
static bool stage_lint(void *ctx) {
    const char *path = ctx;
    npsoff_diags *sink = npsoff_diags_new(0);
    if (!sink) {
        assert_true(tu_oom()->failures > 0);
        return false;
    }
    npsoff_lint_stats stats;
    npsoff_status st = npsoff_lint_file(path, NULL, sink, &stats);
    bool done;
    if (st == NPSOFF_OK && tu_oom()->failures) {
        if (npsoff_diags_ok(sink))
            fail_msg("lint %s: OK, sink intact, although allocation %lu was refused", path, tu_oom()->target);
        done = false;
    } else {
        done = verdict("lint", st);
        if (done) assert_true(npsoff_diags_errors(sink) > 0);
    }
    /* Whatever survived must be whole: sorting and reading every record may not crash. */
    npsoff_diags_sort(sink);
    for (uint32_t i = 0; i < npsoff_diags_count(sink); i++) {
        const npsoff_diag *d = npsoff_diags_get(sink, i);
        assert_non_null(d->message);
        assert_non_null(d->file);
    }
    npsoff_diags_free(sink);
    return done;
}

/* ---- the tests ---- */

static const char *base(const char *path) {
    const char *b = strrchr(path, '/');
    return b ? b + 1 : path;
}

static void test_compile(void **state) {
    (void)state;
    for (size_t i = 0; i < NSUBJECTS; i++) {
        char what[64];
        snprintf(what, sizeof what, "compile %s", base(subjects[i].path));
        oom_loop(what, stage_compile, &subjects[i], true);
        benign = 0;
        oom_loop(what, stage_compile, &subjects[i], false);
        if (benign)
            print_message("  (%lu of those refusals recovered from, giving the same object)\n", benign);
    }
}

static void test_write_binary(void **state) {
    (void)state;
    for (size_t i = 0; i < NSUBJECTS; i++)
        for (int compact = 0; compact <= 1; compact++) {
            char what[64];
            snprintf(what, sizeof what, "write binary %s%s", base(subjects[i].path),
                     compact ? " --compact" : "");
            write_ctx w = {&subjects[i], compact != 0};
            oom_loop(what, stage_write_binary, &w, true);
            oom_loop(what, stage_write_binary, &w, false);
        }
}

static void test_write_ascii(void **state) {
    (void)state;
    for (size_t i = 0; i < NSUBJECTS; i++) {
        char what[64];
        snprintf(what, sizeof what, "write ascii %s", base(subjects[i].path));
        oom_loop(what, stage_write_ascii, &subjects[i], true);
        oom_loop(what, stage_write_ascii, &subjects[i], false);
    }
}

static void test_load_memory(void **state) {
    (void)state;
    for (size_t i = 0; i < NSUBJECTS; i++)
        for (int compact = 0; compact <= 1; compact++) {
            const subject *j = &subjects[i];
            size_t size = compact ? j->compact_size : j->bin_size;
            /* A copy in a block of its own, so ASan sees any read past its end. */
            void *copy = malloc(size);
            assert_non_null(copy);
            memcpy(copy, compact ? j->compact : j->bin, size);
            char what[64];
            snprintf(what, sizeof what, "load memory %s%s", base(j->path), compact ? " --compact" : "");
            load_ctx l = {j, copy, size, NULL};
            oom_loop(what, stage_load, &l, true);
            oom_loop(what, stage_load, &l, false);
            snprintf(what, sizeof what, "load view %s%s", base(j->path), compact ? " --compact" : "");
            oom_loop(what, stage_load_view, &l, true);
            oom_loop(what, stage_load_view, &l, false);
            free(copy);
            /* Misaligned: the loader copies the input first, one allocation more. */
            unsigned char *shifted = malloc(size + 1);
            assert_non_null(shifted);
            memcpy(shifted + 1, compact ? j->compact : j->bin, size);
            snprintf(what, sizeof what, "load memory %s%s, misaligned", base(j->path),
                     compact ? " --compact" : "");
            load_ctx m = {j, shifted + 1, size, NULL};
            unsigned long runs = oom_loop(what, stage_load, &m, true);
            assert_int_equal(runs, 4); /* the copy, the view, the IR: three allocations */
            oom_loop(what, stage_load, &m, false);
            free(shifted);
        }
}

static void test_load_file(void **state) {
    (void)state;
    for (size_t i = 0; i < NSUBJECTS; i++) {
        const subject *j = &subjects[i];
        char path[] = "/tmp/offc-oom-XXXXXX";
        int fd = mkstemp(path);
        assert_true(fd >= 0);
        assert_int_equal(write(fd, j->bin, j->bin_size), (ssize_t)j->bin_size);
        close(fd);
        char what[64];
        snprintf(what, sizeof what, "load file %s", base(j->path));
        load_ctx l = {j, NULL, 0, path};
        oom_loop(what, stage_load, &l, true);
        oom_loop(what, stage_load, &l, false);
        snprintf(what, sizeof what, "load view file %s", base(j->path));
        oom_loop(what, stage_load_view, &l, true);
        oom_loop(what, stage_load_view, &l, false);
        unlink(path);
    }
}

static void test_lint(void **state) {
    (void)state;
    static const char *const files[] = {"tests/golden/paper_sample.off",
                                        "tests/golden/rules/unknown-keyword.off",
                                        "tests/golden/rules/duplicate-definition.off"};
    for (size_t i = 0; i < sizeof files / sizeof *files; i++) {
        char what[64];
        snprintf(what, sizeof what, "lint %s", base(files[i]));
        oom_loop(what, stage_lint, (void *)files[i], true);
        oom_loop(what, stage_lint, (void *)files[i], false);
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_compile),     cmocka_unit_test(test_write_binary),
        cmocka_unit_test(test_write_ascii), cmocka_unit_test(test_load_memory),
        cmocka_unit_test(test_load_file),   cmocka_unit_test(test_lint),
    };
    return cmocka_run_group_tests_name("oom", tests, setup_refs, teardown_refs);
}
