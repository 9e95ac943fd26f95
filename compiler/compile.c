/* compile.c - the compiler pipeline: parse (streaming geometry into the IR builder), check
 * shapes, names, units, geometry and physics, then lower to the IR and compute defaults.
 * Lint is this pipeline with the IR thrown away. */
#include <errno.h>
#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include "../common/alloc.h"
#include "../common/report.h"
#include "compile.h"
#include "convert.h"
#include "grammar.h"
#include "npsoff/compiler.h"
#include "npsoff/ir.h"
#include "parallel.h"
#include "units.h"

/* ---- the parser hooks ---- */

/* Polygons and lines are most of a large file and each is checked on its own, so they are
 * checked as they are parsed and go straight into the IR's vertex pool: the AST never holds
 * them, and memory grows with the unique vertices, not with the text. */
static void add_geometry(compile_ctx *cc, const ast_node *stmt) {
    irb *g = &cc->geometry;
    irb_begin(g);
    if (stmt->kw == KW_DEFPOLY) {
        uint32_t n = (uint32_t)stmt->args[3].v.num;
        for (uint32_t i = 0; i < n; i++) {
            double v[3];
            check_vec3(stmt, 4 + 3 * i, v);
            irb_corner(g, v);
        }
        double normal[3];
        check_vec3(stmt, 0, normal);
        irb_end_polygon(g, normal, NPSOFF_FROM_DEFPOLY, 0, stmt->kw_span.line);
    } else {
        uint32_t n = (uint32_t)stmt->args[0].v.num;
        for (uint32_t i = 0; i < n; i++) {
            double v[3];
            check_vec3(stmt, 1 + 3 * i, v);
            irb_corner(g, v);
        }
        irb_end_line(g, stmt->kw_span.line);
    }
}

/* State tokens stay in the AST (the name checks read them) and set the builder's state. */
static void track_state(compile_ctx *cc, const ast_node *stmt) {
    irb *g = &cc->geometry;
    bool named = stmt->nargs >= 1 && stmt->args[0].kind == ARG_NAME;
    switch (stmt->kw) {
    case KW_SETMATERIAL: irb_set_material(g, named ? stmt->args[0].v.text : NULL); break;
    case KW_SETTEXTURE: irb_set_texture(g, named ? stmt->args[0].v.text : NULL); break;
    case KW_SETLIGHT: irb_set_light(g, named ? stmt->args[0].v.text : NULL); break;
    case KW_SETLMODEL: irb_set_lmodel(g, named ? stmt->args[0].v.text : NULL); break;
    case KW_SETTHRESHOLD:
        if (stmt->nargs >= 4 && stmt->args[1].kind == ARG_NUMBER && stmt->args[3].kind == ARG_NUMBER)
            irb_set_thresholds(g, stmt->args[1].v.num, stmt->args[3].v.num);
        break;
    default: break;
    }
}

static bool on_statement(void *user, ast_file *file, ast_node *stmt) {
    compile_ctx *cc = user;
    if (stmt->kw != KW_DEFPOLY && stmt->kw != KW_DEFLINE) {
        track_state(cc, stmt);
        return false;
    }
    grammar_check_statement(file, cc->check.sink, stmt);
    if (stmt->ok) {
        check_geometry_statement(&cc->check, stmt);
        add_geometry(cc, stmt);
    }
    return true;
}

/* Meshes and primitives take the drawing state in force where they stand. */
static void on_block(void *user, ast_file *file, ast_node *block) {
    compile_ctx *cc = user;
    (void)file;
    if (block->kw != KW_DEFPMESH && block->kw != KW_DEFCYLINDER && block->kw != KW_DEFCONE &&
        block->kw != KW_DEFSPHERE && block->kw != KW_DEFBOX)
        return;
    if (common_grow((void **)&cc->block_states, &cc->block_states_cap, cc->nblock_states + 1,
                    sizeof *cc->block_states) != 0) {
        cc->nomem = true;
        return;
    }
    cc->block_states[cc->nblock_states].block = block;
    cc->block_states[cc->nblock_states].state = cc->geometry.current;
    cc->nblock_states++;
}

/* A text of this many bytes holds at most about this many polygons: a 'defpoly' of a
 * triangle with short numbers is some 40 bytes, with six decimals some 130. */
static size_t polygons_hint(uint64_t bytes) {
    uint64_t n = bytes / 64;
    return n > SIZE_MAX / 4 ? SIZE_MAX / 4 : (size_t)n;
}

/* ---- the pipeline ---- */

static void compile_init(compile_ctx *cc, ast_file *ast, npsoff_diags *sink,
                         const npsoff_lint_options *options) {
    static const npsoff_lint_options defaults;
    memset(cc, 0, sizeof *cc);
    cc->check.file = ast;
    cc->check.sink = sink;
    cc->check.options = options ? options : &defaults;
    cc->units.angle_to_degrees = 1.0;
    conv_defaults(cc->units.base_to_si);
    cc->check.units = &cc->units;
    irb_init(&cc->geometry);
    cc->errors_at_start = npsoff_diags_errors(sink);
    cc->check.errors_at_start = cc->errors_at_start;
}

static void compile_release(compile_ctx *cc) {
    irb_release(&cc->geometry);
    common_free(cc->block_states);
}

static void release_compiled(npsoff_ir *ir);

/* Everything after parsing.  *out receives the IR when wanted and the file has no errors. */
static npsoff_status finish(compile_ctx *cc, npsoff_status st, npsoff_lint_stats *stats, npsoff_ir **out) {
    ast_file *ast = (ast_file *)cc->check.file;
    npsoff_diags *sink = cc->check.sink;
    uint32_t errors_before = cc->errors_at_start;
    npsoff_ir *ir = NULL;
    if (st == NPSOFF_OK && cc->nomem) st = NPSOFF_ERR_NOMEM;
    if (st == NPSOFF_OK && !ast->foreign) {
        grammar_check_shapes(ast, sink);
        check_names(&cc->check);
        resolve_units(&cc->check, &cc->units);
        check_geometry(&cc->check);
        check_physics(&cc->check);
        if (cc->check.nomem || cc->geometry.nomem) st = NPSOFF_ERR_NOMEM;
    }
    /* The IR pass runs only on a file without errors: its numbers would mean nothing. */
    bool clean = npsoff_diags_errors(sink) == errors_before && !ast->foreign;
    /* Nothing but comments and white space (a comment left open is its own error). */
    if (st == NPSOFF_OK && clean && ast->nitems == 0) {
        npsoff_span whole = {0, 0, 0, 0};
        npsoff_diags_add(sink, npsoff_rule_severity(NPSOFF_RULE_EMPTY_OBJECT), NPSOFF_RULE_EMPTY_OBJECT,
                         ast->path, whole, "the file defines nothing: %s",
                         ast->bytes ? "it has only comments and white space" : "it is empty");
        npsoff_diags_hint(sink,
                          "an object needs geometry, physics or definitions; is this the file you meant?");
    }
    if (st == NPSOFF_OK && clean) {
        ir = common_calloc(1, sizeof *ir);
        ir_internal *in = ir ? common_calloc(1, sizeof *in) : NULL;
        if (!in) {
            common_free(ir);
            ir = NULL;
            st = NPSOFF_ERR_NOMEM;
        } else {
            ir->internal = in;
            ir->release = release_compiled;
            in->refs = 1;
            arena_init(&in->mem);
            /* A number that overflows in SI stops here: what is computed from it means nothing. */
            if (!lower_ir(cc, ir))
                st = NPSOFF_ERR_NOMEM;
            else if (npsoff_diags_errors(sink) == errors_before && !compute_defaults(cc, ir))
                st = NPSOFF_ERR_NOMEM;
            /* The IR owns the geometry from here on. */
            in->geometry = cc->geometry;
            irb_init(&cc->geometry);
        }
    }
    if (stats) {
        stats->bytes = ast->bytes;
        stats->items = ast->nitems;
        stats->arguments = ast->nargs;
        stats->polygons = cc->check.polygons;
        stats->ast_bytes = ast->mem.total + cc->parts_ast_bytes;
    }
    if (st == NPSOFF_OK && !npsoff_diags_ok(sink)) st = NPSOFF_ERR_NOMEM;
    if (st == NPSOFF_OK && npsoff_diags_errors(sink) != errors_before) st = NPSOFF_ERR_INVALID;
    if (st != NPSOFF_OK || !out) {
        npsoff_ir_free(ir);
        ir = NULL;
    }
    if (out) *out = ir;
    return st;
}

/* ---- a file in parts (grammar.h, "segments"; docs/compiler.md) ---- */

/* Where the text comes from: a buffer holding all of it, or a regular file read with pread. */
typedef struct source_input {
    const char *name;
    const unsigned char *data; /* NULL: fd */
    int fd;
    uint64_t size;
    const npsoff_lint_options *options;
    const npsoff_diags *like; /* the sink whose limit and disabled rules the parts' sinks take */
} source_input;

/* Parts smaller than this are not worth a thread; tests set smaller ones (part_bytes). */
#define PART_MIN_BYTES ((uint64_t)1 << 20)

static void part_free(compile_part *p) {
    if (!p) return;
    compile_release(&p->cc);
    ast_file_release(&p->ast);
    npsoff_diags_free(p->sink);
    common_free(p);
}

/* Parses the part range of the input.  NULL when out of memory. */
static compile_part *part_parse(const source_input *in, grammar_segment range) {
    compile_part *p = common_calloc(1, sizeof *p);
    if (!p) return NULL;
    p->range = range;
    ast_file_init(&p->ast, in->name);
    p->sink = common_diags_new_like(in->like);
    if (!p->sink) {
        common_free(p);
        return NULL;
    }
    compile_init(&p->cc, &p->ast, p->sink, in->options);
    if (range.start > 0) irb_init_part(&p->cc.geometry);
    irb_reserve(&p->cc.geometry, polygons_hint(range.end - range.start));
    grammar_hook hook = {on_statement, on_block, &p->cc};
    p->status = grammar_parse_segment(in->data, in->fd, in->size, &p->range, &p->ast, p->sink, &hook);
    for (ast_node *n = p->ast.items; n; n = n->next)
        p->tail = n;
    return p;
}

/* Newlines in bytes [from, to) of the input. */
static uint64_t count_newlines(const source_input *in, uint64_t from, uint64_t to, bool *io_error) {
    uint64_t n = 0;
    if (in->data) {
        const unsigned char *p = in->data + from, *end = in->data + to;
        while (p < end && (p = memchr(p, '\n', (size_t)(end - p))) != NULL) {
            n++;
            p++;
        }
        return n;
    }
    enum { BLOCK = 1 << 20 };
    unsigned char *buf = common_malloc(BLOCK);
    if (!buf) {
        *io_error = true;
        return 0;
    }
    while (from < to) {
        size_t want = to - from < BLOCK ? (size_t)(to - from) : BLOCK;
        ssize_t got = pread(in->fd, buf, want, (off_t)from);
        if (got < 0 && errno == EINTR) continue;
        if (got <= 0) {
            *io_error = true;
            break;
        }
        for (const unsigned char *p = buf, *end = buf + got;
             p < end && (p = memchr(p, '\n', (size_t)(end - p))); p++)
            n++;
        from += (uint64_t)got;
    }
    common_free(buf);
    return n;
}

/* The first split point at or after from and before limit, or limit. */
static uint64_t next_split(const source_input *in, uint64_t from, uint64_t limit) {
    if (in->data) {
        size_t at = grammar_next_split(in->data, (size_t)in->size, (size_t)from);
        return at < limit ? at : limit;
    }
    enum { WINDOW = 1 << 16 };
    unsigned char buf[WINDOW];
    if (from == 0) from = 1;
    while (from < limit) {
        /* The window starts one byte early (the newline before a split point) and overlaps the
         * next by the length of a split point's keyword. */
        uint64_t at = from - 1;
        size_t want = in->size - at < WINDOW ? (size_t)(in->size - at) : WINDOW;
        ssize_t got = pread(in->fd, buf, want, (off_t)at);
        if (got < 0 && errno == EINTR) continue;
        if (got <= 0) break;
        size_t i = grammar_next_split(buf, (size_t)got, 1);
        if (i < (size_t)got) return at + i < limit ? at + i : limit;
        if ((size_t)got < want || (size_t)got <= 9) break;
        from = at + (uint64_t)got - 8;
    }
    return limit;
}

/* Cuts bytes [from, to) into parts of about part_bytes at split points; the first part of the
 * file is at least one byte.  Appends their ranges to *v (first_line not yet set). */
static bool plan_parts(const source_input *in, uint64_t from, uint64_t to, bool last_split,
                       uint64_t part_bytes, grammar_segment **v, size_t *n, size_t *cap) {
    uint64_t start = from;
    while (start < to || (start == to && from == to && *n == 0)) {
        uint64_t want = start + (part_bytes ? part_bytes : 1);
        uint64_t end = want >= to ? to : next_split(in, want, to);
        if (common_grow((void **)v, cap, *n + 1, sizeof **v) != 0) return false;
        grammar_segment g = {start, end, 0, end < to || last_split, false};
        (*v)[(*n)++] = g;
        if (end == start) break;
        start = end;
    }
    return true;
}

/* Parses parts[i] for every range, on up to threads threads (the caller's one of them). */
typedef struct part_work {
    const source_input *in;
    const grammar_segment *ranges;
    compile_part **parts;
} part_work;

static void part_task(void *user, size_t i) {
    part_work *w = user;
    w->parts[i] = part_parse(w->in, w->ranges[i]);
}

static void parse_parallel(const source_input *in, const grammar_segment *ranges, compile_part **parts,
                           size_t n, unsigned threads) {
    part_work w = {in, ranges, parts};
    par_run(n, threads, part_task, &w);
}

/* Sets each range's first line from the newlines before it: the ranges are counted in parallel
 * as they are parsed, by the same threads. */
typedef struct line_work {
    const source_input *in;
    grammar_segment *ranges;
    uint64_t *counts;
    atomic_bool io_error;
} line_work;

static void line_task(void *user, size_t i) {
    line_work *w = user;
    bool err = false;
    w->counts[i] = count_newlines(w->in, w->ranges[i].start, w->ranges[i].end, &err);
    if (err) atomic_store(&w->io_error, true);
}

static bool number_lines(const source_input *in, grammar_segment *ranges, size_t n, uint32_t first_line,
                         unsigned threads) {
    uint64_t *counts = common_calloc(n ? n : 1, sizeof *counts);
    if (!counts) return false;
    line_work w = {in, ranges, counts, false};
    atomic_init(&w.io_error, false);
    par_run(n, threads, line_task, &w);
    uint64_t line = first_line;
    for (size_t i = 0; i < n; i++) {
        ranges[i].first_line = line > UINT32_MAX ? UINT32_MAX : (uint32_t)line;
        line += counts[i];
    }
    common_free(counts);
    return !atomic_load(&w.io_error);
}

/* Makes every boundary clean: a part that stopped unclean is parsed again with the part after
 * it, as one.  A part that failed, or found another format, ends the list. */
static npsoff_status settle_parts(const source_input *in, compile_part **parts, size_t *n) {
    for (size_t k = 0; k < *n; k++) {
        if (!parts[k]) {
            for (size_t j = k + 1; j < *n; j++)
                part_free(parts[j]);
            *n = k;
            return NPSOFF_ERR_NOMEM;
        }
        if (parts[k]->status != NPSOFF_OK || parts[k]->ast.foreign) {
            for (size_t j = k + 1; j < *n; j++)
                part_free(parts[j]);
            *n = k + 1;
            return parts[k]->status;
        }
        if (k + 1 == *n || parts[k]->range.clean) continue;
        if (!parts[k + 1]) continue; /* reported when k + 1 comes up */
        grammar_segment r = {parts[k]->range.start, parts[k + 1]->range.end, parts[k]->range.first_line,
                             parts[k + 1]->range.split, false};
        part_free(parts[k]);
        part_free(parts[k + 1]);
        memmove(&parts[k + 1], &parts[k + 2], (*n - k - 2) * sizeof *parts);
        (*n)--;
        parts[k] = part_parse(in, r);
        k--; /* look at the joined part again */
    }
    return NPSOFF_OK;
}

/* The parts' results, in order, as the one parse of the whole file would have left them in cc.
 * consume: the parts' geometry is not needed afterwards (the first part's becomes cc's, the
 * others' are let go as they are copied), so memory holds the geometry about once. */
static void join_parts(compile_ctx *cc, compile_part **parts, size_t n, bool consume) {
    ast_file *ast = (ast_file *)cc->check.file;
    ast_node *tail = NULL;
    /* Room for all of it at once: growing by doubling would copy the arrays again and again. */
    size_t np = 0, nc = 0, nv = 0, nl = 0;
    for (size_t i = consume ? 1 : 0; i < n; i++) {
        const irb *g = &parts[i]->cc.geometry;
        np += g->npolys;
        nc += g->ncorners;
        nv += g->nverts;
        nl += g->nlines;
    }
    if (!consume) irb_reserve_exact(&cc->geometry, np, nc, nv, nl);
    for (size_t i = 0; i < n; i++) {
        compile_part *p = parts[i];
        if (consume && i == 1) irb_reserve_exact(&cc->geometry, np, nc, nv, nl);
        if (p->ast.items) {
            if (tail)
                tail->next = p->ast.items;
            else
                ast->items = p->ast.items;
            tail = p->tail;
        }
        ast->nitems += p->ast.nitems;
        ast->nargs += p->ast.nargs;
        ast->bytes += p->ast.bytes;
        if (p->ast.foreign) ast->foreign = true;
        cc->parts_ast_bytes += p->ast.mem.total;
        irb_state in_force = cc->geometry.current;
        if (consume && i == 0 && p->range.start == 0 && cc->geometry.nstates == 0 &&
            cc->geometry.npolys == 0 && cc->geometry.nlines == 0 && cc->geometry.nverts == 0) {
            irb_release(&cc->geometry);
            cc->geometry = p->cc.geometry;
            irb_init(&p->cc.geometry);
        } else {
            if (consume ? !irb_append_consume(&cc->geometry, &p->cc.geometry, 0, cc->check.options->threads)
                        : !irb_append(&cc->geometry, &p->cc.geometry, 0))
                cc->nomem = true;
        }
        for (size_t b = 0; b < p->cc.nblock_states; b++) {
            if (common_grow((void **)&cc->block_states, &cc->block_states_cap, cc->nblock_states + 1,
                            sizeof *cc->block_states) != 0) {
                cc->nomem = true;
                break;
            }
            block_state bs = p->cc.block_states[b];
            irb_resolve(&in_force, &bs.state);
            cc->block_states[cc->nblock_states++] = bs;
        }
        cc->check.polygons += p->cc.check.polygons;
        if (p->cc.nomem) cc->nomem = true;
        if (p->cc.check.nomem) cc->check.nomem = true;
        common_diags_append(cc->check.sink, p->sink, 0);
    }
    if (tail) tail->next = NULL;
}

static uint64_t part_size(const source_input *in, unsigned threads) {
    const npsoff_lint_options *o = in->options;
    if (o && o->part_bytes) return o->part_bytes;
    uint64_t each = in->size / (threads ? threads : 1);
    return each < PART_MIN_BYTES ? PART_MIN_BYTES : each;
}

/* The whole pipeline over the input in parts parsed on threads threads. */
static npsoff_status compile_parts(const source_input *in, unsigned threads, npsoff_diags *sink,
                                   npsoff_lint_stats *stats, npsoff_ir **out) {
    grammar_segment *ranges = NULL;
    size_t n = 0, cap = 0;
    npsoff_status st = NPSOFF_OK;
    if (!plan_parts(in, 0, in->size, false, part_size(in, threads), &ranges, &n, &cap)) st = NPSOFF_ERR_NOMEM;
    if (st == NPSOFF_OK && !number_lines(in, ranges, n, 1, threads)) st = NPSOFF_ERR_IO;
    compile_part **parts = st == NPSOFF_OK ? common_calloc(n ? n : 1, sizeof *parts) : NULL;
    if (st == NPSOFF_OK && !parts) st = NPSOFF_ERR_NOMEM;
    if (st != NPSOFF_OK) {
        common_free(ranges);
        return st;
    }
    parse_parallel(in, ranges, parts, n, threads);
    common_free(ranges);
    st = settle_parts(in, parts, &n);
    ast_file ast;
    ast_file_init(&ast, in->name);
    compile_ctx cc;
    compile_init(&cc, &ast, sink, in->options);
    join_parts(&cc, parts, n, true);
    st = finish(&cc, st, stats, out);
    compile_release(&cc);
    ast_file_release(&ast);
    for (size_t i = 0; i < n; i++)
        part_free(parts[i]);
    common_free(parts);
    return st;
}

static unsigned option_threads(const npsoff_lint_options *o) { return o && o->threads > 1 ? o->threads : 1; }

/* Whether a text of size bytes is worth cutting for these options. */
static bool worth_parts(const npsoff_lint_options *o, uint64_t size) {
    unsigned t = option_threads(o);
    if (t < 2) return false;
    uint64_t each = o->part_bytes ? o->part_bytes : PART_MIN_BYTES;
    return size > each;
}

static npsoff_status compile_stream(const char *name, FILE *fp, const npsoff_lint_options *options,
                                    npsoff_diags *sink, npsoff_lint_stats *stats, npsoff_ir **out) {
    if (out) *out = NULL;
    if (!fp || !sink) return NPSOFF_ERR_ARGUMENT;
    /* A regular file read from its start can be cut into parts and read in parallel. */
    struct stat sb;
    int fd = fileno(fp);
    if (option_threads(options) > 1 && fd >= 0 && fstat(fd, &sb) == 0 && S_ISREG(sb.st_mode) &&
        ftello(fp) == 0 && worth_parts(options, (uint64_t)sb.st_size)) {
        source_input in = {name ? name : "<stream>", NULL, fd, (uint64_t)sb.st_size, options, sink};
        npsoff_status st = compile_parts(&in, option_threads(options), sink, stats, out);
        (void)fseeko(fp, 0, SEEK_END); /* read to its end, as the one-pass parse leaves it */
        return st;
    }
    ast_file ast;
    ast_file_init(&ast, name ? name : "<stream>");
    compile_ctx cc;
    compile_init(&cc, &ast, sink, options);
    if (fd >= 0 && fstat(fd, &sb) == 0 && S_ISREG(sb.st_mode))
        irb_reserve(&cc.geometry, polygons_hint((uint64_t)sb.st_size));
    grammar_hook hook = {on_statement, on_block, &cc};
    npsoff_status st = grammar_parse_stream(fp, &ast, sink, &hook);
    st = finish(&cc, st, stats, out);
    compile_release(&cc);
    ast_file_release(&ast);
    return st;
}

static npsoff_status compile_path(const char *path, const npsoff_lint_options *options, npsoff_diags *sink,
                                  npsoff_lint_stats *stats, npsoff_ir **out) {
    if (out) *out = NULL;
    if (!path || !sink) return NPSOFF_ERR_ARGUMENT;
    FILE *fp = fopen(path, "rb");
    if (!fp) return NPSOFF_ERR_IO;
    npsoff_status st = compile_stream(path, fp, options, sink, stats, out);
    fclose(fp);
    return st;
}

static npsoff_status compile_memory(const char *name, const void *data, size_t size,
                                    const npsoff_lint_options *options, npsoff_diags *sink,
                                    npsoff_lint_stats *stats, npsoff_ir **out) {
    if (out) *out = NULL;
    if (!sink || (!data && size)) return NPSOFF_ERR_ARGUMENT;
    if (worth_parts(options, size)) {
        source_input in = {name ? name : "<buffer>", data, -1, size, options, sink};
        return compile_parts(&in, option_threads(options), sink, stats, out);
    }
    ast_file ast;
    ast_file_init(&ast, name ? name : "<buffer>");
    compile_ctx cc;
    compile_init(&cc, &ast, sink, options);
    irb_reserve(&cc.geometry, polygons_hint(size));
    grammar_hook hook = {on_statement, on_block, &cc};
    npsoff_status st = grammar_parse_buffer(data ? data : "", size, &ast, sink, &hook);
    st = finish(&cc, st, stats, out);
    compile_release(&cc);
    ast_file_release(&ast);
    return st;
}

npsoff_status compile_buffer_ast(const char *name, const void *data, size_t size,
                                 const npsoff_lint_options *options, npsoff_diags *sink, npsoff_ir **out,
                                 ast_file *ast) {
    if (out) *out = NULL;
    if (!sink || !ast || (!data && size)) return NPSOFF_ERR_ARGUMENT;
    (void)name;
    compile_ctx cc;
    compile_init(&cc, ast, sink, options);
    grammar_hook hook = {on_statement, on_block, &cc};
    npsoff_status st = grammar_parse_buffer(data ? data : "", size, ast, sink, &hook);
    st = finish(&cc, st, NULL, out);
    compile_release(&cc);
    return st;
}

/* ---- the incremental compile (compile_buffer_again) ---- */

void compile_cache_init(compile_cache *c) { memset(c, 0, sizeof *c); }

void compile_cache_release(compile_cache *c) {
    for (size_t i = 0; i < c->nparts; i++)
        part_free(c->parts[i]);
    common_free(c->parts);
    common_free(c->verts);
    common_free(c->corners);
    common_free(c->poly_first);
    common_free(c->poly_count);
    common_free(c->sets);
    memset(c, 0, sizeof *c);
}

/* Moves every line of a part's AST and geometry by delta: the part is the same bytes further on. */
static uint32_t moved(uint32_t line, int64_t delta) {
    if (line == 0) return 0;
    int64_t l = (int64_t)line + delta;
    return l < 1 ? 1 : l > UINT32_MAX ? UINT32_MAX : (uint32_t)l;
}

static void move_span(npsoff_span *s, int64_t delta) {
    s->line = moved(s->line, delta);
    s->end_line = moved(s->end_line, delta);
}

/* Moves the items from n through last (NULL: to the end of the list).  A part's items are
 * linked on into the next part's by the joining, so a part's list ends at its tail, not at
 * NULL: walking on would move the later parts' items too, once for every part moved. */
static void move_nodes(ast_node *n, const ast_node *last, int64_t delta) {
    for (; n; n = n->next) {
        move_span(&n->kw_span, delta);
        move_span(&n->span, delta);
        move_span(&n->end_span, delta);
        for (uint32_t i = 0; i < n->nargs; i++)
            n->args[i].line = moved(n->args[i].line, delta);
        if (n->kind == NODE_BLOCK) move_nodes(n->fields, NULL, delta);
        if (n == last) break;
    }
}

static void move_part(compile_part *p, int64_t bytes, int64_t lines) {
    p->range.start = (uint64_t)((int64_t)p->range.start + bytes);
    p->range.end = (uint64_t)((int64_t)p->range.end + bytes);
    if (lines == 0) return;
    p->range.first_line = moved(p->range.first_line, lines);
    move_nodes(p->tail ? p->ast.items : NULL, p->tail, lines);
    irb *g = &p->cc.geometry;
    for (size_t i = 0; i < g->npolys; i++)
        g->polys[i].line = moved(g->polys[i].line, lines);
    for (size_t i = 0; i < g->nlines; i++)
        g->lines[i].line = moved(g->lines[i].line, lines);
}

/* Whether a part said anything: its messages may hold line numbers, so it is not moved. */
static bool part_spoke(const compile_part *p) {
    return npsoff_diags_count(p->sink) || npsoff_diags_errors(p->sink) || npsoff_diags_warnings(p->sink) ||
           npsoff_diags_dropped(p->sink);
}

void compile_text_change(const char *old_text, size_t oldlen, const char *new_text, size_t size,
                         size_t *pre_out, size_t *suf_out) {
    const unsigned char *old = (const unsigned char *)old_text, *text = (const unsigned char *)new_text;
    size_t max = oldlen < size ? oldlen : size, pre = 0, suf = 0;
    enum { STEP = 256 }; /* memcmp a block at a time: a byte loop over 100 MB is noticeable */
    while (pre + STEP <= max && memcmp(old + pre, text + pre, STEP) == 0)
        pre += STEP;
    while (pre < max && old[pre] == text[pre])
        pre++;
    while (suf + STEP <= max - pre && memcmp(old + oldlen - suf - STEP, text + size - suf - STEP, STEP) == 0)
        suf += STEP;
    while (suf < max - pre && old[oldlen - 1 - suf] == text[size - 1 - suf])
        suf++;
    *pre_out = pre;
    *suf_out = suf;
}

npsoff_status compile_buffer_again(const char *name, const void *data, size_t size,
                                   const npsoff_lint_options *options, npsoff_diags *sink, npsoff_ir **out,
                                   ast_file *ast, compile_cache *cache, const size_t *change) {
    if (out) *out = NULL;
    if (!sink || !ast || !cache || (!data && size)) return NPSOFF_ERR_ARGUMENT;
    const unsigned char *text = data ? data : (const unsigned char *)"";
    source_input in = {name ? name : "<buffer>", text, -1, size, options, sink};
    /* Parts of about this size: an edit parses one of them again. */
    const uint64_t part_bytes = options && options->part_bytes ? options->part_bytes : (uint64_t)1 << 18;

    /* What changed: the bytes between the common prefix and the common suffix. */
    size_t oldlen = cache->nparts ? cache->len : 0, nold = cache->nparts;
    size_t pre = 0, suf = 0;
    if (change && nold) {
        pre = change[0];
        suf = change[1];
    } else if (nold) {
        compile_text_change(cache->text, oldlen, (const char *)text, size, &pre, &suf);
    }
    int64_t delta = (int64_t)size - (int64_t)oldlen;
    bool same = nold && oldlen == size && pre == size;

    /* Old parts kept as they are: wholly before the change (and not the file's end, unless
     * nothing changed); old parts kept further on: wholly after it (never the first part). */
    size_t head = 0;
    while (head < nold && cache->parts[head]->status == NPSOFF_OK &&
           ((cache->parts[head]->range.end <= pre && cache->parts[head]->range.split) || same))
        head++;
    size_t tail = nold;
    while (tail > head && cache->parts[tail - 1]->range.start > 0 &&
           cache->parts[tail - 1]->status == NPSOFF_OK && cache->parts[tail - 1]->range.start > oldlen - suf)
        tail--;
    /* The bytes to parse again, [from, to) of the new text, start at a split point. */
    for (;;) {
        uint64_t from = head ? cache->parts[head - 1]->range.end : 0;
        if (from == 0 || head == nold || grammar_split_point(text, size, (size_t)from)) break;
        head--;
    }
    uint64_t from = head ? cache->parts[head - 1]->range.end : 0;
    uint32_t from_line = head ? 0 : 1;
    if (head) {
        bool err = false;
        from_line = (uint32_t)(cache->parts[head - 1]->range.first_line +
                               count_newlines(&in, cache->parts[head - 1]->range.start, from, &err));
    }
    uint64_t to = 0;
    int64_t lines = 0;
    for (;;) {
        to = tail < nold ? (uint64_t)((int64_t)cache->parts[tail]->range.start + delta) : size;
        if (tail == nold) break;
        bool err = false;
        uint64_t to_line = from_line + count_newlines(&in, from, to, &err);
        lines = (int64_t)to_line - (int64_t)cache->parts[tail]->range.first_line;
        size_t spoke = tail;
        if (lines != 0)
            for (size_t k = tail; k < nold; k++)
                if (part_spoke(cache->parts[k])) spoke = k + 1;
        if (spoke == tail) break;
        tail = spoke;
    }

    grammar_segment *ranges = NULL;
    size_t nr = 0, cap = 0;
    npsoff_status st = NPSOFF_OK;
    if ((from < to || size == 0) && !plan_parts(&in, from, to, tail < nold, part_bytes, &ranges, &nr, &cap))
        st = NPSOFF_ERR_NOMEM;
    if (st == NPSOFF_OK && !number_lines(&in, ranges, nr, from_line, option_threads(options)))
        st = NPSOFF_ERR_IO;
    size_t n = head + nr + (nold - tail);
    compile_part **parts = st == NPSOFF_OK ? common_calloc(n ? n : 1, sizeof *parts) : NULL;
    if (st == NPSOFF_OK && !parts) st = NPSOFF_ERR_NOMEM;
    if (st != NPSOFF_OK) {
        common_free(ranges);
        compile_cache_release(cache);
        return st;
    }
    for (size_t i = 0; i < head; i++)
        parts[i] = cache->parts[i];
    parse_parallel(&in, ranges, parts + head, nr, option_threads(options));
    common_free(ranges);
    for (size_t i = tail; i < nold; i++) {
        move_part(cache->parts[i], delta, lines);
        parts[head + nr + i - tail] = cache->parts[i];
    }
    for (size_t i = head; i < tail; i++)
        part_free(cache->parts[i]);
    common_free(cache->parts);
    cache->parts = NULL;
    cache->nparts = 0;
    st = settle_parts(&in, parts, &n);

    compile_ctx cc;
    compile_init(&cc, ast, sink, options);
    cc.cache = cache;
    join_parts(&cc, parts, n, false);
    st = finish(&cc, st, NULL, out);
    compile_release(&cc);
    cache->parts = parts;
    cache->nparts = n;
    cache->text = (const char *)text;
    cache->len = size;
    return st;
}

/* Lint reports errors through the sink, not the status: a file with errors is a successful lint. */
static npsoff_status lint_status(npsoff_status st) { return st == NPSOFF_ERR_INVALID ? NPSOFF_OK : st; }

npsoff_status npsoff_lint_file(const char *path, const npsoff_lint_options *options, npsoff_diags *sink,
                               npsoff_lint_stats *stats) {
    return lint_status(compile_path(path, options, sink, stats, NULL));
}

npsoff_status npsoff_lint_buffer(const char *name, const void *data, size_t size,
                                 const npsoff_lint_options *options, npsoff_diags *sink,
                                 npsoff_lint_stats *stats) {
    return lint_status(compile_memory(name, data, size, options, sink, stats, NULL));
}

npsoff_status npsoff_compile_file(const char *path, const npsoff_lint_options *options, npsoff_diags *sink,
                                  npsoff_ir **out) {
    return compile_path(path, options, sink, NULL, out);
}

npsoff_status npsoff_lint_stream(const char *name, FILE *fp, const npsoff_lint_options *options,
                                 npsoff_diags *sink, npsoff_lint_stats *stats) {
    return lint_status(compile_stream(name, fp, options, sink, stats, NULL));
}

npsoff_status npsoff_compile_stream(const char *name, FILE *fp, const npsoff_lint_options *options,
                                    npsoff_diags *sink, npsoff_ir **out) {
    return compile_stream(name, fp, options, sink, NULL, out);
}

npsoff_status npsoff_compile_buffer(const char *name, const void *data, size_t size,
                                    const npsoff_lint_options *options, npsoff_diags *sink, npsoff_ir **out) {
    return compile_memory(name, data, size, options, sink, NULL, out);
}

void npsoff_shutdown(void) {
    units_shutdown();
    par_shutdown();
}

/* Drops one IR's hold on the memory; the last one frees it.  Atomic: a share may be freed on
 * another thread than the IR it was made from. */
static void internal_unref(ir_internal *in) {
    if (!in || __atomic_sub_fetch(&in->refs, 1, __ATOMIC_ACQ_REL) != 0) return;
    arena_release(&in->mem);
    irb_release(&in->geometry);
    common_free(in);
}

static void release_compiled(npsoff_ir *ir) {
    internal_unref(ir->internal);
    common_free(ir);
}

/* ---- sharing a compiled IR (npsoff_ir_share) ---- */

/* A share's own memory: its copies of the small arrays, in one block, and the compiled IR's
 * memory it holds. */
typedef struct share_internal {
    ir_internal *origin;
    void *block;
} share_internal;

static void release_share(npsoff_ir *ir) {
    share_internal *sh = ir->internal;
    if (sh) {
        internal_unref(sh->origin);
        common_free(sh->block);
        common_free(sh);
    }
    common_free(ir);
}

/* Room for n elements of size bytes at *at in the block, 8-byte aligned (every element has a
 * double or a pointer, or is a uint32_t); *at advances. */
static size_t share_room(size_t *at, size_t n, size_t size) {
    size_t off = (*at + 7) & ~(size_t)7;
    *at = off + n * size;
    return off;
}

npsoff_status npsoff_ir_share(const npsoff_ir *ir, npsoff_ir **out) {
    if (out) *out = NULL;
    if (!ir || !out) return NPSOFF_ERR_ARGUMENT;
    ir_internal *origin = NULL;
    if (ir->release == release_compiled)
        origin = ir->internal;
    else if (ir->release == release_share)
        origin = ((const share_internal *)ir->internal)->origin;
    if (!origin) return NPSOFF_ERR_ARGUMENT;
    /* The small arrays: copied into one block, so the share's owner may change them.  Counts
     * of arrays an IR holds in memory: their sizes cannot overflow. */
    size_t at = 0;
#define ROOM(a, n) const size_t off_##a = share_room(&at, ir->n, sizeof *ir->a)
    ROOM(forces, nforces);
    ROOM(global_forces, nglobal_forces);
    ROOM(materials, nmaterials);
    ROOM(lights, nlights);
    ROOM(lmodels, nlmodels);
    ROOM(textures, ntextures);
    ROOM(controls, ncontrols);
    ROOM(mappings, nmappings);
    ROOM(keys, nkeys);
    ROOM(meshes, nmeshes);
    ROOM(primitives, nprimitives);
#undef ROOM
    npsoff_ir *s = common_calloc(1, sizeof *s);
    share_internal *sh = s ? common_calloc(1, sizeof *sh) : NULL;
    char *block = sh ? common_malloc(at ? at : 1) : NULL;
    if (!block) {
        common_free(sh);
        common_free(s);
        return NPSOFF_ERR_NOMEM;
    }
    *s = *ir;
#define COPY(a, n)                                                                                           \
    do {                                                                                                     \
        if (ir->a) {                                                                                         \
            s->a = (void *)(block + off_##a);                                                                \
            if (ir->n) memcpy(s->a, ir->a, ir->n * sizeof *ir->a);                                           \
        }                                                                                                    \
    } while (0)
    COPY(forces, nforces);
    COPY(global_forces, nglobal_forces);
    COPY(materials, nmaterials);
    COPY(lights, nlights);
    COPY(lmodels, nlmodels);
    COPY(textures, ntextures);
    COPY(controls, ncontrols);
    COPY(mappings, nmappings);
    COPY(keys, nkeys);
    COPY(meshes, nmeshes);
    COPY(primitives, nprimitives);
#undef COPY
    __atomic_add_fetch(&origin->refs, 1, __ATOMIC_RELAXED);
    sh->origin = origin;
    sh->block = block;
    s->internal = sh;
    s->release = release_share;
    *out = s;
    return NPSOFF_OK;
}
