/* test_binary.c - the .offb writer and the runtime loader, format version 2 (formats/offb.md):
 * every example compiled, written, loaded (as a full IR and as a zero-copy view) and compared
 * field by field, bit for bit; written again to the same bytes; the lean geometry (a uniform
 * mesh stores one run of each kind and no normal; a stated normal that is not Newell's is
 * stored, packed or whole, and comes back exactly); compact mode within its stated error;
 * forward compatibility through unknown sections; a crafted input for every load status; and
 * the shared pieces the format rests on (its CRC, its normal). */
#include "testutil.h"

#include <float.h>
#include <glob.h>
#include <math.h>
#include <stdlib.h>
#include <unistd.h>
#include <zlib.h>

#include "crc32.h"
#include "normal.h"
#include "npsoff/compiler.h"
#include "npsoff/formats.h"
#include "npsoff/ir.h"
#include "npsoff/load.h"
#include "npsoff/offb.h"

/* ---- helpers ---- */

static npsoff_ir *compile_example(const char *path) {
    npsoff_diags *sink = npsoff_diags_new(0);
    assert_non_null(sink);
    npsoff_ir *ir = NULL;
    npsoff_status st = npsoff_compile_file(path, NULL, sink, &ir);
    if (st != NPSOFF_OK) {
        char buf[4096];
        npsoff_diags_sort(sink);
        render_all(sink, buf, sizeof buf);
        npsoff_diags_free(sink);
        fail_msg("%s does not compile (%d):\n%s", path, st, buf);
    }
    npsoff_diags_free(sink);
    assert_non_null(ir);
    return ir;
}

/* A test's own object, which must compile without an error (warnings are allowed). */
static npsoff_ir *compile_text(const char *text) {
    npsoff_diags *sink = npsoff_diags_new(0);
    assert_non_null(sink);
    npsoff_ir *ir = NULL;
    npsoff_status st = npsoff_compile_buffer("t.off", text, strlen(text), NULL, sink, &ir);
    if (st != NPSOFF_OK || !ir) {
        char buf[4096];
        npsoff_diags_sort(sink);
        render_all(sink, buf, sizeof buf);
        npsoff_diags_free(sink);
        fail_msg("the test's object does not compile (%d):\n%s", st, buf);
    }
    npsoff_diags_free(sink);
    return ir;
}

typedef struct blob {
    unsigned char *p;
    size_t n;
} blob;

static blob write_ir(const npsoff_ir *ir, bool compact, double *max_error, double *max_normal_error) {
    npsoff_binary_options o = {.compact = compact};
    void *data = NULL;
    size_t size = 0;
    assert_int_equal(npsoff_write_binary(ir, &o, &data, &size, max_error, max_normal_error), NPSOFF_OK);
    assert_non_null(data);
    /* A copy in memory the test owns and may edit; malloc aligns it for doubles. */
    blob b = {malloc(size + 64), size};
    assert_non_null(b.p);
    memcpy(b.p, data, size);
    npsoff_free(data);
    return b;
}

static void blob_free(blob *b) {
    free(b->p);
    b->p = NULL;
    b->n = 0;
}

static uint32_t rd32(const unsigned char *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static uint64_t rd64(const unsigned char *p) { return (uint64_t)rd32(p) | (uint64_t)rd32(p + 4) << 32; }
static void wr32(unsigned char *p, uint32_t v) {
    for (int k = 0; k < 4; k++)
        p[k] = (unsigned char)(v >> (8 * k));
}
static void wr64(unsigned char *p, uint64_t v) {
    for (int k = 0; k < 8; k++)
        p[k] = (unsigned char)(v >> (8 * k));
}

static uint32_t nsections(const blob *b) { return rd32(b->p + NPSOFF_OFFB_H_NSECTIONS); }

/* The table entry of a section type. */
static unsigned char *entry(const blob *b, uint32_t type) {
    for (uint32_t i = 0; i < nsections(b); i++) {
        unsigned char *e = b->p + NPSOFF_OFFB_HEADER_SIZE + (size_t)i * NPSOFF_OFFB_ENTRY_SIZE;
        if (rd32(e + NPSOFF_OFFB_E_TYPE) == type) return e;
    }
    fail_msg("no section of type %u", type);
    return NULL;
}

static unsigned char *section_data(const blob *b, uint32_t type) {
    return b->p + rd64(entry(b, type) + NPSOFF_OFFB_E_OFFSET);
}
static uint32_t section_count(const blob *b, uint32_t type) {
    return rd32(entry(b, type) + NPSOFF_OFFB_E_COUNT);
}
static uint64_t section_length(const blob *b, uint32_t type) {
    return rd64(entry(b, type) + NPSOFF_OFFB_E_LENGTH);
}

/* After an edit, makes every CRC right again so that a later check is the one that fails. */
static void fix_crcs(blob *b) {
    for (uint32_t i = 0; i < nsections(b); i++) {
        unsigned char *e = b->p + NPSOFF_OFFB_HEADER_SIZE + (size_t)i * NPSOFF_OFFB_ENTRY_SIZE;
        uint64_t off = rd64(e + NPSOFF_OFFB_E_OFFSET), len = rd64(e + NPSOFF_OFFB_E_LENGTH);
        if (off <= b->n && len <= b->n - off)
            wr32(e + NPSOFF_OFFB_E_CRC, (uint32_t)crc32(0L, b->p + off, (uInt)len));
    }
    wr32(b->p + NPSOFF_OFFB_H_CRC, 0);
    size_t table = NPSOFF_OFFB_HEADER_SIZE + (size_t)nsections(b) * NPSOFF_OFFB_ENTRY_SIZE;
    wr32(b->p + NPSOFF_OFFB_H_CRC, (uint32_t)crc32(0L, b->p, (uInt)table));
}

static blob copy_of(const blob *b);

static npsoff_load_status load_blob(const blob *b, npsoff_ir **out, npsoff_load_error *err) {
    return npsoff_load_memory(b->p, b->n, out, err);
}

/* Loads a crafted blob that must fail with `want`, as an IR and as a view alike; the message
 * names a section and a byte. */
static void expect_status(const blob *b, npsoff_load_status want, const char *section) {
    npsoff_ir *ir = (npsoff_ir *)(uintptr_t)1;
    npsoff_load_error err;
    npsoff_load_status st = load_blob(b, &ir, &err);
    if (st != want)
        fail_msg("expected status %d (%s), got %d: %s", want, npsoff_load_status_string(want), st,
                 err.message);
    assert_null(ir);
    assert_int_equal(err.status, want);
    if (section && strcmp(err.section, section) != 0)
        fail_msg("expected a problem in '%s', got: %s", section, err.message);
    assert_non_null(strstr(err.message, "at byte"));
    assert_non_null(strstr(err.message, err.section));
    npsoff_view *v = (npsoff_view *)(uintptr_t)1;
    npsoff_load_error verr;
    assert_int_equal(npsoff_load_view(b->p, b->n, &v, &verr), want);
    assert_null(v);
    assert_string_equal(verr.message, err.message);
}

/* ---- comparing two IRs, field by field, doubles by their bits ---- */

static void same_f64s(const double *a, const double *b, size_t n, const char *what, size_t rec) {
    for (size_t i = 0; i < n; i++)
        if (memcmp(&a[i], &b[i], sizeof a[i]) != 0)
            fail_msg("%s (record %zu, element %zu): %.17g != %.17g", what, rec, i, a[i], b[i]);
}
#define SAME(field, rec)                                                                                     \
    same_f64s((const double *)(const void *)&(x->field), (const double *)(const void *)&(y->field),          \
              sizeof(x->field) / sizeof(double), #field, rec)

static void same_str(const char *a, const char *b, const char *what, size_t rec) {
    if (!a || !b) {
        if (a != b) fail_msg("%s (record %zu): '%s' != '%s'", what, rec, a ? a : "(null)", b ? b : "(null)");
        return;
    }
    if (strcmp(a, b) != 0) fail_msg("%s (record %zu): '%s' != '%s'", what, rec, a, b);
}
#define SAMES(field, rec) same_str(x->field, y->field, #field, rec)
static void same_int(uint64_t a, uint64_t b, const char *what, size_t rec) {
    if (a != b)
        fail_msg("%s (record %zu): %llu != %llu", what, rec, (unsigned long long)a, (unsigned long long)b);
}
#define SAMEI(field, rec) same_int((uint64_t)(x->field), (uint64_t)(y->field), #field, rec)

/* geometry_exact false: compact mode, vertices and normals compared by the caller. */
static void expect_same_ir(const npsoff_ir *a, const npsoff_ir *b, bool geometry_exact) {
    same_str(a->path, b->path, "path", 0);
    same_str(a->physics_name, b->physics_name, "physics_name", 0);
    {
        const npsoff_units *x = &a->units, *y = &b->units;
        assert_string_equal(x->length, y->length);
        assert_string_equal(x->force, y->force);
        assert_string_equal(x->mass, y->mass);
        assert_string_equal(x->angle, y->angle);
        assert_string_equal(x->time, y->time);
        SAME(length_to_si, 0), SAME(force_to_si, 0), SAME(mass_to_si, 0), SAME(angle_to_si, 0),
            SAME(time_to_si, 0);
        SAMEI(declared, 0);
    }
    {
        const npsoff_physics *x = &a->physics, *y = &b->physics;
        SAME(location, 0), SAME(location_lower, 0), SAME(location_upper, 0);
        SAME(orientation, 0), SAME(orientation_lower, 0), SAME(orientation_upper, 0);
        SAME(linear, 0), SAME(linear_lower, 0), SAME(linear_upper, 0);
        SAME(angular, 0), SAME(angular_lower, 0), SAME(angular_upper, 0);
        SAME(mass, 0), SAME(density, 0), SAME(center_of_mass, 0), SAME(inertia, 0), SAME(elasticity, 0);
        SAME(volume, 0), SAME(surface_area, 0), SAME(sphere_center, 0), SAME(sphere_radius, 0);
        SAME(box_min, 0), SAME(box_max, 0), SAME(bv_longitude, 0), SAME(bv_vertical, 0), SAME(bv_latitude, 0);
        SAME(viewpoint, 0), SAME(bend_stiffness, 0), SAME(bend_damping, 0);
        SAMEI(closed, 0), SAMEI(computed, 0);
        SAMEI(collision_shape, 0), SAME(friction, 0), SAMEI(is_static, 0);
    }
    assert_int_equal(a->nforces, b->nforces);
    for (size_t i = 0; i < a->nforces; i++) {
        const npsoff_force *x = &a->forces[i], *y = &b->forces[i];
        SAMES(name, i), SAMEI(type, i), SAMEI(asleep, i);
        SAME(origin, i), SAME(origin_low, i), SAME(origin_high, i), SAME(direction, i);
        SAME(magnitude, i), SAME(magnitude_low, i), SAME(magnitude_high, i), SAME(duration, i);
    }
    assert_int_equal(a->nglobal_forces, b->nglobal_forces);
    for (size_t i = 0; i < a->nglobal_forces; i++) {
        const npsoff_global_force *x = &a->global_forces[i], *y = &b->global_forces[i];
        SAMES(name, i), SAMEI(type, i), SAMEI(asleep, i);
        SAME(direction, i), SAME(magnitude, i), SAME(acceleration, i), SAME(linear_drag, i),
            SAME(quadratic_drag, i);
    }
    assert_int_equal(a->nmaterials, b->nmaterials);
    for (size_t i = 0; i < a->nmaterials; i++) {
        const npsoff_material *x = &a->materials[i], *y = &b->materials[i];
        SAMES(name, i), SAME(emission, i), SAME(ambient, i), SAME(diffuse, i), SAME(specular, i);
        SAME(shininess, i), SAME(alpha, i);
    }
    assert_int_equal(a->nlights, b->nlights);
    for (size_t i = 0; i < a->nlights; i++) {
        const npsoff_light *x = &a->lights[i], *y = &b->lights[i];
        SAMES(name, i), SAME(color, i), SAME(ambient, i), SAME(position, i), SAME(spot_direction, i);
        SAME(spot_exponent, i), SAME(spot_cutoff, i);
    }
    assert_int_equal(a->nlmodels, b->nlmodels);
    for (size_t i = 0; i < a->nlmodels; i++) {
        const npsoff_lmodel *x = &a->lmodels[i], *y = &b->lmodels[i];
        SAMES(name, i), SAME(ambient, i), SAMEI(local_viewer, i), SAMEI(two_side, i), SAME(attenuation, i);
    }
    assert_int_equal(a->ntextures, b->ntextures);
    for (size_t i = 0; i < a->ntextures; i++) {
        const npsoff_texture *x = &a->textures[i], *y = &b->textures[i];
        SAMES(name, i), SAMES(file, i);
    }
    assert_int_equal(a->ncontrols, b->ncontrols);
    for (size_t i = 0; i < a->ncontrols; i++) {
        const npsoff_control *x = &a->controls[i], *y = &b->controls[i];
        SAMES(name, i), SAME(translation, i), SAME(translation_lower, i), SAME(translation_upper, i);
        SAME(rotation, i), SAME(rotation_lower, i), SAME(rotation_upper, i);
    }
    assert_int_equal(a->nmappings, b->nmappings);
    for (size_t i = 0; i < a->nmappings; i++) {
        const npsoff_mapping *x = &a->mappings[i], *y = &b->mappings[i];
        SAMES(name, i), SAMEI(control, i), SAMEI(force, i), SAMEI(key_axis, i), SAMEI(first_key, i);
        SAMEI(nkeys, i);
        SAME(rot_to_force_origin, i), SAME(rot_to_force_vector, i);
        SAME(trans_to_force_origin, i), SAME(trans_to_force_vector, i);
    }
    assert_int_equal(a->nkeys, b->nkeys);
    for (size_t i = 0; i < a->nkeys; i++) {
        const npsoff_mapping_key *x = &a->keys[i], *y = &b->keys[i];
        SAME(value, i), SAME(origin, i), SAME(vector, i);
    }
    assert_int_equal(a->nvertices, b->nvertices);
    if (geometry_exact && a->nvertices)
        same_f64s(&a->vertices[0][0], &b->vertices[0][0], 3 * a->nvertices, "vertices", 0);
    assert_int_equal(a->ncorners, b->ncorners);
    if (a->ncorners) assert_memory_equal(a->corners, b->corners, a->ncorners * sizeof *a->corners);
    assert_int_equal(a->npolygons, b->npolygons);
    for (size_t i = 0; i < a->npolygons; i++) {
        const npsoff_polygon *x = &a->polygons[i], *y = &b->polygons[i];
        SAMEI(first, i), SAMEI(count, i), SAMEI(material, i), SAMEI(texture, i), SAMEI(light, i);
        SAMEI(lmodel, i), SAMEI(source, i), SAMEI(group, i), SAMEI(line, i);
        if (geometry_exact) SAME(normal, i);
        SAME(break_threshold, i), SAME(bend_threshold, i);
    }
    assert_int_equal(a->nlines, b->nlines);
    for (size_t i = 0; i < a->nlines; i++) {
        const npsoff_line *x = &a->lines[i], *y = &b->lines[i];
        SAMEI(first, i), SAMEI(count, i), SAMEI(material, i), SAMEI(line, i);
    }
    assert_int_equal(a->nmeshes, b->nmeshes);
    for (size_t i = 0; i < a->nmeshes; i++) {
        const npsoff_mesh *x = &a->meshes[i], *y = &b->meshes[i];
        SAMES(name, i), SAMEI(first_polygon, i), SAMEI(npolygons, i);
    }
    assert_int_equal(a->nprimitives, b->nprimitives);
    for (size_t i = 0; i < a->nprimitives; i++) {
        const npsoff_primitive *x = &a->primitives[i], *y = &b->primitives[i];
        SAMES(name, i), SAMEI(type, i), SAME(radius, i), SAME(height, i), SAME(size, i), SAME(center, i);
        SAME(axis, i), SAME(orientation, i), SAMEI(quality, i), SAMEI(material, i), SAMEI(texture, i);
        SAME(break_threshold, i), SAME(bend_threshold, i), SAMEI(first_polygon, i), SAMEI(npolygons, i);
    }
}

/* ---- a view against the IR it stands for ---- */

static bool same_normal(const double a[3], const double b[3]) { return memcmp(a, b, 3 * sizeof *a) == 0; }

/* Every accessor of the view, polygon by polygon, gives what the IR holds; in place, its
 * arrays are the file's bytes. */
static void expect_view_matches(const npsoff_view *v, const npsoff_ir *ir, const char *what) {
    assert_int_equal(v->npolygons, ir->npolygons);
    assert_int_equal(v->nvertices, ir->nvertices);
    assert_int_equal(v->ncorners, ir->ncorners);
    if (ir->ncorners) assert_memory_equal(v->corners, ir->corners, ir->ncorners * sizeof *ir->corners);
    for (size_t i = 0; i < ir->nvertices; i++) {
        double x[3];
        npsoff_view_vertex(v, i, x);
        if (!same_normal(x, ir->vertices[i])) fail_msg("%s: vertex %zu differs", what, i);
    }
    for (size_t i = 0; i < ir->npolygons; i++) {
        const npsoff_polygon *g = &ir->polygons[i];
        uint32_t first, count;
        npsoff_view_polygon_corners(v, i, &first, &count);
        if (first != g->first || count != g->count)
            fail_msg("%s: polygon %zu corners %u+%u, not %u+%u", what, i, first, count, g->first, g->count);
        const npsoff_attribute_run *a = npsoff_view_polygon_attributes(v, i);
        assert_true(i >= a->first_polygon && i - a->first_polygon < a->npolygons);
        if (a->material != g->material || a->texture != g->texture || a->light != g->light ||
            a->lmodel != g->lmodel || a->source != (uint32_t)g->source || a->group != g->group ||
            memcmp(&a->break_threshold, &g->break_threshold, 8) != 0 ||
            memcmp(&a->bend_threshold, &g->bend_threshold, 8) != 0)
            fail_msg("%s: polygon %zu attributes differ", what, i);
        if (npsoff_view_polygon_line(v, i) != g->line)
            fail_msg("%s: polygon %zu line %u, not %u", what, i, npsoff_view_polygon_line(v, i), g->line);
        double n[3];
        npsoff_view_polygon_normal(v, i, n);
        if (!same_normal(n, g->normal))
            fail_msg("%s: polygon %zu normal %.17g %.17g %.17g, not %.17g %.17g %.17g", what, i, n[0], n[1],
                     n[2], g->normal[0], g->normal[1], g->normal[2]);
    }
}

static glob_t examples;

static int setup(void **state) {
    if (glob("examples/*.off", 0, NULL, &examples) != 0 || examples.gl_pathc == 0) {
        fprintf(stderr, "test_binary: no examples/*.off (run from the repository root)\n");
        return -1;
    }
    return testutil_cmocka_alloc(state);
}

static int teardown(void **state) {
    globfree(&examples);
    npsoff_shutdown();
    return testutil_libc_alloc(state);
}

/* ---- round trips ---- */

static void test_examples_round_trip(void **state) {
    (void)state;
    for (size_t e = 0; e < examples.gl_pathc; e++) {
        const char *path = examples.gl_pathv[e];
        npsoff_ir *ir = compile_example(path);
        double err = -1, nerr = -1;
        blob b = write_ir(ir, false, &err, &nerr);
        assert_true(err == 0 && nerr == 0);

        /* From memory: in place where aligned, so the vertices point into the buffer. */
        npsoff_ir *back = NULL;
        npsoff_load_error lerr;
        if (load_blob(&b, &back, &lerr) != NPSOFF_LOAD_OK) fail_msg("%s: %s", path, lerr.message);
        assert_int_equal(lerr.status, NPSOFF_LOAD_OK);
        expect_same_ir(ir, back, true);
        if (back->nvertices) assert_ptr_equal(back->vertices, section_data(&b, NPSOFF_OFFB_SEC_VERTICES));
        if (back->ncorners) assert_ptr_equal(back->corners, section_data(&b, NPSOFF_OFFB_SEC_CORNERS));

        /* Written again from the loaded object: the same bytes. */
        blob again = write_ir(back, false, NULL, NULL);
        assert_int_equal(again.n, b.n);
        assert_memory_equal(again.p, b.p, b.n);
        blob_free(&again);
        npsoff_ir_free(back);

        /* The view: every polygon as the IR has it, the arrays where they lie in the file. */
        npsoff_view *v = NULL;
        if (npsoff_load_view(b.p, b.n, &v, &lerr) != NPSOFF_LOAD_OK) fail_msg("%s: %s", path, lerr.message);
        expect_view_matches(v, ir, path);
        assert_false(v->compact);
        assert_null(v->vertices_f32);
        assert_null(v->normals_oct);
        if (v->nvertices) assert_ptr_equal(v->vertices, section_data(&b, NPSOFF_OFFB_SEC_VERTICES));
        if (v->nattribute_runs)
            assert_ptr_equal(v->attribute_runs, section_data(&b, NPSOFF_OFFB_SEC_ATTRIBUTE_RUNS));
        if (v->npacked_normals)
            assert_ptr_equal(v->packed_normals, section_data(&b, NPSOFF_OFFB_SEC_PACKED_NORMALS));
        assert_int_equal(v->nforces, ir->nforces);
        assert_int_equal(v->nmaterials, ir->nmaterials);
        same_str(v->path, ir->path, "path", 0);
        /* An IR made from the view is the same object again. */
        npsoff_ir *from_view = NULL;
        assert_int_equal(npsoff_view_to_ir(v, &from_view, &lerr), NPSOFF_LOAD_OK);
        expect_same_ir(ir, from_view, true);
        npsoff_ir_free(from_view);
        npsoff_view_free(v);

        /* Misaligned in memory: copied once, aligned, into memory the object owns. */
        unsigned char *shifted = malloc(b.n + 8);
        assert_non_null(shifted);
        memcpy(shifted + 4, b.p, b.n);
        assert_int_equal(npsoff_load_memory(shifted + 4, b.n, &back, NULL), NPSOFF_LOAD_OK);
        expect_same_ir(ir, back, true);
        assert_true((const unsigned char *)back->vertices < shifted ||
                    (const unsigned char *)back->vertices > shifted + b.n + 8);
        npsoff_ir_free(back);
        assert_int_equal(npsoff_load_view(shifted + 4, b.n, &v, NULL), NPSOFF_LOAD_OK);
        expect_view_matches(v, ir, path);
        npsoff_view_free(v);
        free(shifted);

        /* From a file, mapped: as an IR and as a view. */
        char tmp[] = "/tmp/test_binary-XXXXXX";
        int fd = mkstemp(tmp);
        assert_true(fd >= 0);
        assert_int_equal(write(fd, b.p, b.n), (ssize_t)b.n);
        close(fd);
        if (npsoff_load_file(tmp, &back, &lerr) != NPSOFF_LOAD_OK) fail_msg("%s: %s", path, lerr.message);
        expect_same_ir(ir, back, true);
        npsoff_ir_free(back);
        if (npsoff_load_view_file(tmp, &v, &lerr) != NPSOFF_LOAD_OK) fail_msg("%s: %s", path, lerr.message);
        expect_view_matches(v, ir, path);
        npsoff_view_free(v);
        unlink(tmp);

        /* Deterministic: the same IR gives the same bytes. */
        blob twice = write_ir(ir, false, NULL, NULL);
        assert_int_equal(twice.n, b.n);
        assert_memory_equal(twice.p, b.p, b.n);
        blob_free(&twice);
        blob_free(&b);
        npsoff_ir_free(ir);
    }
}

/* The sections in offb.h's order, each on its boundary, padding zero, every one critical but
 * the source lines, the DIS type and the contact; the DIS type (version 2.1) only in a file
 * that has one, the contact (version 2.2) only in a file whose object collides, is static or
 * has its own friction; the minor version the lowest that has them, and every other file 2.0
 * as before. */
static void test_layout(void **state) {
    (void)state;
    static const struct {
        uint32_t type, critical;
    } want[] = {
#define X_WANT(id, value, name, size, csize, critical) {value, critical},
        NPSOFF_OFFB_SECTIONS(X_WANT)
#undef X_WANT
    };
    assert_int_equal(sizeof want / sizeof *want, NPSOFF_OFFB_SEC_COUNT);
    bool some_typed = false, some_not = false, some_colliding = false;
    for (size_t x = 0; x < examples.gl_pathc; x++) {
        npsoff_ir *ir = compile_example(examples.gl_pathv[x]);
        bool typed = false;
        for (int k = 0; k < 7; k++)
            typed = typed || ir->physics.dis_entity_type[k] != 0;
        bool contact = ir->physics.collision_shape != NPSOFF_SHAPE_NONE || ir->physics.is_static ||
                       !(ir->physics.computed & NPSOFF_COMPUTED_FRICTION);
        some_typed = some_typed || typed;
        some_not = some_not || !typed;
        some_colliding = some_colliding || contact;
        blob b = write_ir(ir, false, NULL, NULL);
        assert_memory_equal(b.p, NPSOFF_OFFB_SIGNATURE, NPSOFF_OFFB_SIGNATURE_SIZE);
        assert_int_equal(rd32(b.p + NPSOFF_OFFB_H_MAJOR) & 0xFFFF, 2);
        bool shape_computed = (ir->physics.computed & NPSOFF_COMPUTED_COLLISION_SHAPE) != 0;
        assert_int_equal(rd32(b.p + NPSOFF_OFFB_H_MAJOR) >> 16, shape_computed ? 3
                                                                : contact      ? 2
                                                                : typed        ? 1
                                                                               : 0);
        assert_int_equal(rd32(b.p + NPSOFF_OFFB_H_FLAGS) & NPSOFF_OFFB_FILE_SHAPE_COMPUTED,
                         shape_computed ? NPSOFF_OFFB_FILE_SHAPE_COMPUTED : 0);
        assert_int_equal(rd64(b.p + NPSOFF_OFFB_H_LENGTH), b.n);
        assert_int_equal(nsections(&b), NPSOFF_OFFB_SEC_COUNT - 2 + typed + contact);
        size_t end = NPSOFF_OFFB_HEADER_SIZE + nsections(&b) * NPSOFF_OFFB_ENTRY_SIZE;
        size_t wi = 0;
        for (uint32_t i = 0; i < nsections(&b); i++, wi++) {
            const unsigned char *e = b.p + NPSOFF_OFFB_HEADER_SIZE + (size_t)i * NPSOFF_OFFB_ENTRY_SIZE;
            if (want[wi].type == NPSOFF_OFFB_SEC_DIS && !typed) wi++;
            if (want[wi].type == NPSOFF_OFFB_SEC_CONTACT && !contact) wi++;
            assert_int_equal(rd32(e + NPSOFF_OFFB_E_TYPE), want[wi].type);
            assert_int_equal(rd32(e + NPSOFF_OFFB_E_FLAGS), want[wi].critical ? NPSOFF_OFFB_SF_CRITICAL : 0);
            size_t off = (size_t)rd64(e + NPSOFF_OFFB_E_OFFSET);
            assert_int_equal(off % NPSOFF_OFFB_ALIGN, 0);
            for (size_t k = end; k < off; k++)
                assert_int_equal(b.p[k], 0);
            end = off + (size_t)rd64(e + NPSOFF_OFFB_E_LENGTH);
        }
        assert_int_equal(end, b.n);
        /* And it loads back with its type. */
        npsoff_ir *back = NULL;
        npsoff_load_error lerr;
        assert_int_equal(load_blob(&b, &back, &lerr), NPSOFF_LOAD_OK);
        assert_memory_equal(back->physics.dis_entity_type, ir->physics.dis_entity_type,
                            sizeof ir->physics.dis_entity_type);
        assert_int_equal(back->physics.collision_shape, ir->physics.collision_shape);
        assert_true(back->physics.friction == ir->physics.friction);
        assert_int_equal(back->physics.is_static, ir->physics.is_static);
        npsoff_ir_free(back);
        blob_free(&b);
        npsoff_ir_free(ir);
    }
    assert_true(some_typed && some_not && some_colliding);
}

/* The contact section (version 2.2): what it holds, read back; a file without it (a 2.1
 * file: the same bytes with the section's table entry dropped) has no shape, the default
 * friction and moves; a bad shape, reserved flags or bytes, a negative friction are bad
 * values, a count other than 1 a bad length. */
static void test_contact_section(void **state) {
    (void)state;
    const char *text = "defunits dimension meters defend\n"
                       "defphysics wall mass_amount 10 collision_shape hull friction 0.75 static yes defend\n"
                       "defbox size 1 2 3 defend\n";
    npsoff_ir *ir = compile_text(text);
    assert_int_equal(ir->physics.collision_shape, NPSOFF_SHAPE_HULL);
    blob b = write_ir(ir, false, NULL, NULL);
    assert_int_equal(rd32(b.p + NPSOFF_OFFB_H_MAJOR) >> 16, 2);
    assert_int_equal(section_count(&b, NPSOFF_OFFB_SEC_CONTACT), 1);
    assert_int_equal(section_length(&b, NPSOFF_OFFB_SEC_CONTACT), 16);
    const unsigned char *d = section_data(&b, NPSOFF_OFFB_SEC_CONTACT);
    static const unsigned char want[16] = {4, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xE8, 0x3F}; /* 0.75 */
    assert_memory_equal(d, want, 16);
    npsoff_ir *back = NULL;
    npsoff_load_error lerr;
    assert_int_equal(load_blob(&b, &back, &lerr), NPSOFF_LOAD_OK);
    expect_same_ir(ir, back, true);
    npsoff_ir_free(back);

    struct {
        int at;
        unsigned char value;
    } bad_values[] = {{0, 7}, {1, 4}, {3, 1}, {15, 0xBF} /* -0.75 */};
    for (size_t k = 0; k < sizeof bad_values / sizeof *bad_values; k++) {
        blob bad = copy_of(&b);
        section_data(&bad, NPSOFF_OFFB_SEC_CONTACT)[bad_values[k].at] = bad_values[k].value;
        fix_crcs(&bad);
        expect_status(&bad, NPSOFF_LOAD_BAD_VALUE, "contact");
        blob_free(&bad);
    }
    blob bad = copy_of(&b);
    wr32(entry(&bad, NPSOFF_OFFB_SEC_CONTACT) + NPSOFF_OFFB_E_COUNT, 2);
    fix_crcs(&bad);
    expect_status(&bad, NPSOFF_LOAD_BAD_LENGTH, "contact");
    blob_free(&bad);

    /* An older file: the contact section is the last, in the table and in the file; drop its
     * entry and cut the file where it started. */
    blob old = copy_of(&b);
    uint32_t n = nsections(&old);
    unsigned char *last = old.p + NPSOFF_OFFB_HEADER_SIZE + (size_t)(n - 1) * NPSOFF_OFFB_ENTRY_SIZE;
    assert_int_equal(rd32(last + NPSOFF_OFFB_E_TYPE), NPSOFF_OFFB_SEC_CONTACT);
    old.n = (size_t)rd64(last + NPSOFF_OFFB_E_OFFSET);
    wr64(old.p + NPSOFF_OFFB_H_LENGTH, old.n);
    memset(last, 0, NPSOFF_OFFB_ENTRY_SIZE);
    wr32(old.p + NPSOFF_OFFB_H_NSECTIONS, n - 1);
    old.p[NPSOFF_OFFB_H_MINOR] = 1;
    fix_crcs(&old);
    assert_int_equal(load_blob(&old, &back, &lerr), NPSOFF_LOAD_OK);
    assert_int_equal(back->physics.collision_shape, NPSOFF_SHAPE_NONE);
    assert_true(back->physics.friction == 0.5);
    assert_true(back->physics.computed & NPSOFF_COMPUTED_FRICTION);
    assert_false(back->physics.is_static);
    npsoff_ir_free(back);
    blob_free(&old);
    blob_free(&b);
    npsoff_ir_free(ir);
}

/* A shape left out of the text is the bounding volume, computed: version 2.3's file flag bit 16
 * says so, beside the contact section's shape.  Without the flag (a 2.2 file) the same bytes
 * are a shape the text gave; without flag and section (a file of an older default) no shape,
 * given.  A flag the loader does not know in bits 17-31 is still ignored. */
static void test_computed_shape_flag(void **state) {
    (void)state;
    npsoff_ir *ir = compile_text("defunits dimension meters defend\ndefbox size 1 2 3 defend\n");
    assert_int_equal(ir->physics.collision_shape, NPSOFF_SHAPE_BOX);
    assert_true(ir->physics.computed & NPSOFF_COMPUTED_COLLISION_SHAPE);
    blob b = write_ir(ir, false, NULL, NULL);
    assert_int_equal(rd32(b.p + NPSOFF_OFFB_H_MAJOR) >> 16, 3);
    assert_int_equal(rd32(b.p + NPSOFF_OFFB_H_FLAGS), NPSOFF_OFFB_FILE_SHAPE_COMPUTED);
    assert_int_equal(section_count(&b, NPSOFF_OFFB_SEC_CONTACT), 1);
    assert_int_equal(section_data(&b, NPSOFF_OFFB_SEC_CONTACT)[0], NPSOFF_SHAPE_BOX);
    npsoff_ir *back = NULL;
    npsoff_load_error lerr;
    assert_int_equal(load_blob(&b, &back, &lerr), NPSOFF_LOAD_OK);
    assert_int_equal(back->physics.collision_shape, NPSOFF_SHAPE_BOX);
    assert_true(back->physics.computed & NPSOFF_COMPUTED_COLLISION_SHAPE);
    npsoff_ir_free(back);

    blob given = copy_of(&b);
    wr32(given.p + NPSOFF_OFFB_H_FLAGS, 0);
    given.p[NPSOFF_OFFB_H_MINOR] = 2;
    fix_crcs(&given);
    assert_int_equal(load_blob(&given, &back, &lerr), NPSOFF_LOAD_OK);
    assert_int_equal(back->physics.collision_shape, NPSOFF_SHAPE_BOX);
    assert_false(back->physics.computed & NPSOFF_COMPUTED_COLLISION_SHAPE);
    npsoff_ir_free(back);
    wr32(given.p + NPSOFF_OFFB_H_FLAGS, 0x80000000u | NPSOFF_OFFB_FILE_SHAPE_COMPUTED);
    fix_crcs(&given);
    assert_int_equal(load_blob(&given, &back, &lerr), NPSOFF_LOAD_OK);
    assert_true(back->physics.computed & NPSOFF_COMPUTED_COLLISION_SHAPE);
    npsoff_ir_free(back);
    blob_free(&given);
    blob_free(&b);
    npsoff_ir_free(ir);

    /* 'collision_shape none': no section, no flag, 2.0; loaded back, a none the text gave */
    ir = compile_text("defunits dimension meters defend\ndefphysics collision_shape none defend\n"
                      "defbox size 1 2 3 defend\n");
    assert_int_equal(ir->physics.collision_shape, NPSOFF_SHAPE_NONE);
    assert_false(ir->physics.computed & NPSOFF_COMPUTED_COLLISION_SHAPE);
    b = write_ir(ir, false, NULL, NULL);
    assert_int_equal(rd32(b.p + NPSOFF_OFFB_H_MAJOR) >> 16, 0);
    assert_int_equal(rd32(b.p + NPSOFF_OFFB_H_FLAGS), 0);
    assert_int_equal(nsections(&b), NPSOFF_OFFB_SEC_COUNT - 2); /* neither dis nor contact */
    assert_int_equal(load_blob(&b, &back, &lerr), NPSOFF_LOAD_OK);
    assert_int_equal(back->physics.collision_shape, NPSOFF_SHAPE_NONE);
    assert_false(back->physics.computed & NPSOFF_COMPUTED_COLLISION_SHAPE);
    npsoff_ir_free(back);
    blob_free(&b);
    npsoff_ir_free(ir);

    /* no geometry and no radius: no bounding volume, so no shape, computed, and no diagnostic */
    ir = compile_text("defunits dimension meters defend\ndefphysics mass_amount 1 defend\n");
    assert_true(ir->physics.computed & NPSOFF_COMPUTED_COLLISION_SHAPE);
    b = write_ir(ir, false, NULL, NULL);
    assert_int_equal(rd32(b.p + NPSOFF_OFFB_H_FLAGS) & NPSOFF_OFFB_FILE_SHAPE_COMPUTED,
                     NPSOFF_OFFB_FILE_SHAPE_COMPUTED);
    assert_int_equal(load_blob(&b, &back, &lerr), NPSOFF_LOAD_OK);
    assert_int_equal(back->physics.collision_shape, ir->physics.collision_shape);
    assert_true(back->physics.computed & NPSOFF_COMPUTED_COLLISION_SHAPE);
    npsoff_ir_free(back);
    blob_free(&b);
    npsoff_ir_free(ir);
}

/* The DIS type's section is checked like any other: a reserved byte set is a bad value, a
 * count other than 1 a bad length. */
static void test_dis_section(void **state) {
    (void)state;
    npsoff_ir *ir = NULL;
    for (size_t x = 0; x < examples.gl_pathc && !ir; x++)
        if (strstr(examples.gl_pathv[x], "jet.off")) ir = compile_example(examples.gl_pathv[x]);
    assert_non_null(ir);
    assert_int_equal(ir->physics.dis_entity_type[2], 225);
    blob b = write_ir(ir, false, NULL, NULL);
    assert_int_equal(section_count(&b, NPSOFF_OFFB_SEC_DIS), 1);
    assert_int_equal(section_length(&b, NPSOFF_OFFB_SEC_DIS), 16);
    unsigned char *d = section_data(&b, NPSOFF_OFFB_SEC_DIS);
    assert_true(d[0] == 1 && d[1] == 2 && d[2] == 225 && d[3] == 0 && d[4] == 1);
    blob bad = copy_of(&b);
    section_data(&bad, NPSOFF_OFFB_SEC_DIS)[12] = 1;
    fix_crcs(&bad);
    expect_status(&bad, NPSOFF_LOAD_BAD_VALUE, "dis");
    blob_free(&bad);
    bad = copy_of(&b);
    wr32(entry(&bad, NPSOFF_OFFB_SEC_DIS) + NPSOFF_OFFB_E_COUNT, 2);
    fix_crcs(&bad);
    expect_status(&bad, NPSOFF_LOAD_BAD_LENGTH, "dis");
    blob_free(&bad);
    blob_free(&b);
    npsoff_ir_free(ir);
}

/* Compact: float32 vertices within half a float32 ulp, every normal within the octahedral
 * encoding's bound (the computed ones from the float32 vertices too). */
static void test_compact(void **state) {
    (void)state;
    bool some_error = false;
    for (size_t e = 0; e < examples.gl_pathc; e++) {
        const char *path = examples.gl_pathv[e];
        npsoff_ir *ir = compile_example(path);
        double err = -1, nerr = -1;
        blob exact = write_ir(ir, false, NULL, NULL);
        blob b = write_ir(ir, true, &err, &nerr);
        assert_true(b.n < exact.n || ir->nvertices == 0);
        assert_int_equal(rd32(b.p + NPSOFF_OFFB_H_FLAGS) & ~NPSOFF_OFFB_FILE_SHAPE_COMPUTED,
                         NPSOFF_OFFB_FILE_COMPACT);
        assert_int_equal(section_count(&b, NPSOFF_OFFB_SEC_PACKED_NORMALS), 0);
        double bound = 0;
        for (size_t i = 0; i < ir->nvertices; i++)
            for (int k = 0; k < 3; k++) {
                /* Half an ulp of binary32 at |x|, and the smallest subnormal's half. */
                double half = fabs(ir->vertices[i][k]) * 0x1p-24 + 0x1p-150;
                if (half > bound) bound = half;
            }
        if (!(err >= 0 && err <= bound)) fail_msg("%s: max error %g, bound %g", path, err, bound);
        if (err > 0) some_error = true;
        if (!(nerr >= 0 && nerr <= NPSOFF_OFFB_OCT_MAX_ERROR))
            fail_msg("%s: normal error %g rad", path, nerr);

        npsoff_ir *back = NULL;
        npsoff_load_error lerr;
        if (load_blob(&b, &back, &lerr) != NPSOFF_LOAD_OK) fail_msg("%s: %s", path, lerr.message);
        expect_same_ir(ir, back, false);
        for (size_t i = 0; i < ir->nvertices; i++)
            for (int k = 0; k < 3; k++) {
                double d = fabs(back->vertices[i][k] - ir->vertices[i][k]);
                if (!(d <= err)) fail_msg("%s: vertex %zu moved %g > reported %g", path, i, d, err);
                assert_true(back->vertices[i][k] == (double)(float)ir->vertices[i][k]);
            }
        for (size_t i = 0; i < ir->npolygons; i++) {
            const double *n0 = ir->polygons[i].normal, *n1 = back->polygons[i].normal;
            double c[3] = {n0[1] * n1[2] - n0[2] * n1[1], n0[2] * n1[0] - n0[0] * n1[2],
                           n0[0] * n1[1] - n0[1] * n1[0]};
            double l0 = sqrt(n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2]);
            if (l0 == 0) {
                assert_true(n1[0] == 0 && n1[1] == 0 && n1[2] == 0);
                continue;
            }
            double angle = atan2(sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]),
                                 n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2]);
            if (!(angle <= nerr * (1 + 1e-9) + 1e-15))
                fail_msg("%s: polygon %zu normal moved %g rad > reported %g", path, i, angle, nerr);
        }
        /* The view agrees with the IR loaded from the same bytes, binary32 vertices and all. */
        npsoff_view *v = NULL;
        assert_int_equal(npsoff_load_view(b.p, b.n, &v, &lerr), NPSOFF_LOAD_OK);
        assert_true(v->compact);
        assert_null(v->vertices);
        if (v->nvertices) assert_ptr_equal(v->vertices_f32, section_data(&b, NPSOFF_OFFB_SEC_VERTICES));
        expect_view_matches(v, back, path);
        npsoff_view_free(v);
        /* Compact again from the loaded object: the same bytes (codes are fixed points). */
        blob again = write_ir(back, true, NULL, NULL);
        assert_int_equal(again.n, b.n);
        assert_memory_equal(again.p, b.p, b.n);
        blob_free(&again);
        npsoff_ir_free(back);
        blob_free(&b);
        blob_free(&exact);
        npsoff_ir_free(ir);
    }
    assert_true(some_error);
}

/* ---- the lean geometry ---- */

/* An n x n grid of squares, each split in two triangles, as one defpmesh: a uniform mesh. */
static char *grid_text(int n) {
    size_t side = (size_t)n, cap = 256 + (side + 1) * (side + 1) * 40 + side * side * 40;
    char *t = malloc(cap);
    assert_non_null(t);
    size_t len = (size_t)snprintf(t, cap,
                                  UNITS "defphysics mass_amount 1 defend\n"
                                        "defmaterial m diffuse 1 1 1 defend\nsetmaterial m\n"
                                        "defpmesh grid\nvertices %d\n",
                                  (n + 1) * (n + 1));
    for (int y = 0; y <= n; y++)
        for (int x = 0; x <= n; x++)
            len += (size_t)snprintf(t + len, cap - len, "  %d %d 0\n", x, y);
    len += (size_t)snprintf(t + len, cap - len, "faces %d\n", 2 * n * n);
    for (int y = 0; y < n; y++)
        for (int x = 0; x < n; x++) {
            int a = y * (n + 1) + x, b = a + 1, c = a + n + 1, d = c + 1;
            len += (size_t)snprintf(t + len, cap - len, "  3 %d %d %d\n  3 %d %d %d\n", a, b, d, a, d, c);
        }
    snprintf(t + len, cap - len, "defend\n");
    return t;
}

/* A uniform mesh costs its vertices and corners and a few runs: nothing per polygon. */
static void test_uniform_mesh_stores_runs(void **state) {
    (void)state;
    char *text = grid_text(20);
    npsoff_ir *ir = compile_text(text);
    free(text);
    assert_int_equal(ir->npolygons, 800);
    blob b = write_ir(ir, false, NULL, NULL);
    assert_int_equal(section_count(&b, NPSOFF_OFFB_SEC_POLYGONS), 1);
    assert_int_equal(rd32(section_data(&b, NPSOFF_OFFB_SEC_POLYGONS)), 800);
    assert_int_equal(section_length(&b, NPSOFF_OFFB_SEC_VERTICES), 441 * 24);
    assert_int_equal(section_length(&b, NPSOFF_OFFB_SEC_CORNERS), 800 * 3 * 4);
    assert_int_equal(section_length(&b, NPSOFF_OFFB_SEC_CORNER_RUNS), 16);
    assert_int_equal(section_length(&b, NPSOFF_OFFB_SEC_CORNER_OFFSETS), 0);
    assert_int_equal(section_length(&b, NPSOFF_OFFB_SEC_ATTRIBUTE_RUNS), 48);
    assert_int_equal(section_length(&b, NPSOFF_OFFB_SEC_LINE_RUNS), 16);
    /* Every normal is the one the format computes: none is stored. */
    assert_int_equal(section_length(&b, NPSOFF_OFFB_SEC_NORMAL_RUNS), 0);
    assert_int_equal(section_length(&b, NPSOFF_OFFB_SEC_NORMALS), 0);
    assert_int_equal(section_length(&b, NPSOFF_OFFB_SEC_PACKED_NORMALS), 0);
    assert_int_equal(section_length(&b, NPSOFF_OFFB_SEC_NORMAL_CODES), 0);
    const unsigned char *run = section_data(&b, NPSOFF_OFFB_SEC_CORNER_RUNS);
    assert_int_equal(rd32(run), 0);
    assert_int_equal(rd32(run + 4), 800);
    assert_int_equal(rd32(run + 8), 0);
    assert_int_equal(rd32(run + 12), 3);
    /* Beyond the vertex and corner arrays, what the file holds does not grow with the
     * polygons: the header, the table, the fixed records and a few runs. */
    size_t arrays = 441 * 24 + 800 * 3 * 4;
    if (!(b.n - arrays < 3072)) fail_msg("%zu bytes besides the arrays", b.n - arrays);
    npsoff_ir *back = NULL;
    assert_int_equal(load_blob(&b, &back, NULL), NPSOFF_LOAD_OK);
    expect_same_ir(ir, back, true);
    npsoff_ir_free(back);
    blob_free(&b);
    npsoff_ir_free(ir);
}

/* Polygons whose corner counts vary and follow one another store an offsets array instead. */
static void test_varying_counts_store_offsets(void **state) {
    (void)state;
    npsoff_ir *ir = compile_example("examples/auv.off");
    blob b = write_ir(ir, false, NULL, NULL);
    assert_int_equal(section_count(&b, NPSOFF_OFFB_SEC_CORNER_RUNS), 0);
    assert_int_equal(section_count(&b, NPSOFF_OFFB_SEC_CORNER_OFFSETS), ir->npolygons + 1);
    const unsigned char *off = section_data(&b, NPSOFF_OFFB_SEC_CORNER_OFFSETS);
    for (size_t i = 0; i < ir->npolygons; i++) {
        assert_int_equal(rd32(off + 4 * i), ir->polygons[i].first);
        assert_int_equal(rd32(off + 4 * (i + 1)) - rd32(off + 4 * i), ir->polygons[i].count);
    }
    blob_free(&b);
    npsoff_ir_free(ir);
}

/* A stated normal bit for bit Newell's is left out; one that differs is stored packed (two
 * components and a code byte) and comes back exactly; one the packed form cannot give back
 * (here zero, and a vector that is not of unit length) is stored whole. */
static void test_normal_exceptions(void **state) {
    (void)state;
    static const char text[] = UNITS "defphysics mass_amount 1 defend\n"
                                     "defpoly 0 0 1 4  0 0 0  1 0 0  1 1 0  0 1 0\n"
                                     "defpoly 0.000001 0 1 4  0 0 1  1 0 1  1 1 1  0 1 1\n"
                                     "defpoly 0 0 1 4  0 0 2  1 0 2  1 1 2  0 1 2\n"
                                     "defpoly 0 0.000002 1 4  0 0 3  1 0 3  1 1 3  0 1 3\n";
    npsoff_ir *ir = compile_text(text);
    assert_int_equal(ir->npolygons, 4);
    double newell[3];
    common_newell_normal((const double(*)[3])ir->vertices, ir->corners, ir->polygons[0].count, newell);
    assert_true(same_normal(newell, ir->polygons[0].normal));
    assert_false(same_normal(ir->polygons[0].normal, ir->polygons[1].normal));
    blob b = write_ir(ir, false, NULL, NULL);
    /* Polygons 1 and 3, two runs of one; both packed. */
    assert_int_equal(section_count(&b, NPSOFF_OFFB_SEC_NORMAL_RUNS), 2);
    assert_int_equal(section_count(&b, NPSOFF_OFFB_SEC_PACKED_NORMALS), 2);
    assert_int_equal(section_count(&b, NPSOFF_OFFB_SEC_NORMAL_CODES), 2);
    assert_int_equal(section_count(&b, NPSOFF_OFFB_SEC_NORMALS), 0);
    const unsigned char *runs = section_data(&b, NPSOFF_OFFB_SEC_NORMAL_RUNS);
    assert_int_equal(rd32(runs), 1);
    assert_int_equal(rd32(runs + 4), 1);
    assert_int_equal(rd32(runs + 8), 0);
    assert_int_equal(rd32(runs + 12), NPSOFF_OFFB_NORMAL_PACKED);
    assert_int_equal(rd32(runs + 16), 3);
    assert_int_equal(rd32(runs + 24), 1);
    /* The packed form: z is the largest component, x and y are stored as they are. */
    const unsigned char *pk = section_data(&b, NPSOFF_OFFB_SEC_PACKED_NORMALS);
    double ab[2];
    memcpy(ab, pk, sizeof ab);
    assert_true(ab[0] == ir->polygons[1].normal[0] && ab[1] == ir->polygons[1].normal[1]);
    assert_int_equal(section_data(&b, NPSOFF_OFFB_SEC_NORMAL_CODES)[0] & 3, 2);
    npsoff_ir *back = NULL;
    assert_int_equal(load_blob(&b, &back, NULL), NPSOFF_LOAD_OK);
    expect_same_ir(ir, back, true);
    npsoff_ir_free(back);
    blob_free(&b);

    /* Edited by hand: a zero normal and one of length 2 cannot be packed. */
    ir->polygons[2].normal[2] = 0;
    ir->polygons[3].normal[0] = 0, ir->polygons[3].normal[1] = 0, ir->polygons[3].normal[2] = 2;
    b = write_ir(ir, false, NULL, NULL);
    assert_int_equal(section_count(&b, NPSOFF_OFFB_SEC_NORMAL_RUNS), 2); /* 1 packed, 2-3 exact */
    assert_int_equal(section_count(&b, NPSOFF_OFFB_SEC_PACKED_NORMALS), 1);
    assert_int_equal(section_count(&b, NPSOFF_OFFB_SEC_NORMALS), 2);
    runs = section_data(&b, NPSOFF_OFFB_SEC_NORMAL_RUNS);
    assert_int_equal(rd32(runs + 16), 2);
    assert_int_equal(rd32(runs + 20), 2);
    assert_int_equal(rd32(runs + 28), NPSOFF_OFFB_NORMAL_EXACT);
    assert_int_equal(load_blob(&b, &back, NULL), NPSOFF_LOAD_OK);
    expect_same_ir(ir, back, true);
    npsoff_view *v = NULL;
    assert_int_equal(npsoff_load_view(b.p, b.n, &v, NULL), NPSOFF_LOAD_OK);
    expect_view_matches(v, ir, "edited normals");
    npsoff_view_free(v);
    npsoff_ir_free(back);
    blob_free(&b);
    npsoff_ir_free(ir);
}

/* Key-pose mappings and the bend spring (version 2's new fields) come back exactly, and a
 * view holds them decoded. */
static void test_keys_and_bend_spring(void **state) {
    (void)state;
    static const char text[] =
        UNITS "defphysics mass_amount 1 bend_damping 3 defend\n"
              "defcontrol c rotation_upper 10 0 0 defend\n"
              "defcontrol t translation_upper 0.5 0 0 defend\n"
              "defforce f force_direction 1 0 0 defend\n"
              "defmapping m object c force f key_rotation roll 0 0 0 0 0 0 0\n"
              "  key_rotation roll 5 1 0 0 2 0 0  key_rotation roll 10 0 0 0 1 0 0 defend\n"
              "defmapping n object t force f\n"
              "  key_translation x 0  0 0 0  0 0 0  key_translation x 0.5  0 0 0  100 0 0\n"
              "defend\n"
              "defmapping o object c force f rot_to_force_vector 1 0 0 0 1 0 0 0 1 defend\n";
    npsoff_ir *ir = compile_text(text);
    assert_int_equal(ir->nkeys, 5);
    assert_int_equal(ir->nmappings, 3);
    assert_int_equal(ir->mappings[0].key_axis, NPSOFF_KEY_ROT_ROLL);
    assert_true(ir->physics.computed & NPSOFF_COMPUTED_BEND_STIFFNESS);
    assert_false(ir->physics.computed & NPSOFF_COMPUTED_BEND_DAMPING);
    blob b = write_ir(ir, false, NULL, NULL);
    assert_int_equal(section_count(&b, NPSOFF_OFFB_SEC_MAPPING_KEYS), 5);
    const unsigned char *m = section_data(&b, NPSOFF_OFFB_SEC_MAPPINGS) + NPSOFF_OFFB_SIZE_MAPPINGS;
    assert_int_equal(rd32(m + 12), NPSOFF_KEY_TRANS_X);
    assert_int_equal(rd32(m + 304), 3);
    assert_int_equal(rd32(m + 308), 2);
    double damping;
    memcpy(&damping, section_data(&b, NPSOFF_OFFB_SEC_PHYSICS) + 576, sizeof damping);
    assert_true(damping == 3);
    npsoff_ir *back = NULL;
    assert_int_equal(load_blob(&b, &back, NULL), NPSOFF_LOAD_OK);
    expect_same_ir(ir, back, true);
    npsoff_view *v = NULL;
    assert_int_equal(npsoff_load_view(b.p, b.n, &v, NULL), NPSOFF_LOAD_OK);
    assert_int_equal(v->nkeys, 5);
    assert_true(v->keys[4].vector[0] == 100 && v->mappings[1].first_key == 3);
    npsoff_view_free(v);
    npsoff_ir_free(back);
    /* Keys out of order, or a mapping with one key, are not written (the loader refuses them). */
    double first = ir->keys[0].value;
    ir->keys[0].value = ir->keys[1].value;
    void *data = NULL;
    size_t size = 0;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_ERR_INVALID);
    ir->keys[0].value = first;
    ir->mappings[1].nkeys = 1;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_ERR_INVALID);
    ir->mappings[1].nkeys = 2;
    /* In the file: keys that do not increase are refused. */
    unsigned char *k = section_data(&b, NPSOFF_OFFB_SEC_MAPPING_KEYS);
    memcpy(k + NPSOFF_OFFB_SIZE_MAPPING_KEYS, k, 8); /* key 1's value = key 0's */
    fix_crcs(&b);
    expect_status(&b, NPSOFF_LOAD_BAD_VALUE, "mappings");
    blob_free(&b);
    npsoff_ir_free(ir);
}

/* ---- forward compatibility ---- */

/* Appends a section of a type this reader does not know, moving the sections along to make
 * room for its table entry, as a later minor version's writer would lay the file out. */
static blob with_extra_section(const blob *b, uint32_t flags) {
    const uint32_t n = nsections(b);
    const size_t align = NPSOFF_OFFB_ALIGN;
    size_t old_first = (size_t)rd64(b->p + NPSOFF_OFFB_HEADER_SIZE + NPSOFF_OFFB_E_OFFSET);
    size_t new_first =
        (NPSOFF_OFFB_HEADER_SIZE + (n + 1) * NPSOFF_OFFB_ENTRY_SIZE + align - 1) & ~(align - 1);
    size_t delta = new_first - old_first;
    size_t at = (b->n + delta + align - 1) & ~(align - 1);
    static const char payload[] = "a later minor version's data";
    blob x = {calloc(1, at + sizeof payload), at + sizeof payload};
    assert_non_null(x.p);
    memcpy(x.p, b->p, NPSOFF_OFFB_HEADER_SIZE + (size_t)n * NPSOFF_OFFB_ENTRY_SIZE);
    memcpy(x.p + new_first, b->p + old_first, b->n - old_first);
    for (uint32_t i = 0; i < n; i++) {
        unsigned char *e = x.p + NPSOFF_OFFB_HEADER_SIZE + (size_t)i * NPSOFF_OFFB_ENTRY_SIZE;
        wr64(e + NPSOFF_OFFB_E_OFFSET, rd64(e + NPSOFF_OFFB_E_OFFSET) + delta);
    }
    unsigned char *e = x.p + NPSOFF_OFFB_HEADER_SIZE + (size_t)n * NPSOFF_OFFB_ENTRY_SIZE;
    wr32(e + NPSOFF_OFFB_E_TYPE, 1000);
    wr32(e + NPSOFF_OFFB_E_FLAGS, flags);
    wr64(e + NPSOFF_OFFB_E_OFFSET, at);
    wr64(e + NPSOFF_OFFB_E_LENGTH, sizeof payload);
    wr32(e + NPSOFF_OFFB_E_COUNT, 7);
    memcpy(x.p + at, payload, sizeof payload);
    wr32(x.p + NPSOFF_OFFB_H_NSECTIONS, n + 1);
    wr64(x.p + NPSOFF_OFFB_H_LENGTH, x.n);
    wr32(x.p + NPSOFF_OFFB_H_MINOR, 7); /* with bytes 12..15: minor 7, flags 0 */
    fix_crcs(&x);
    return x;
}

static void test_unknown_sections(void **state) {
    (void)state;
    npsoff_ir *ir = compile_example(examples.gl_pathv[0]);
    blob b = write_ir(ir, false, NULL, NULL);

    blob skip = with_extra_section(&b, 0);
    npsoff_ir *back = NULL;
    npsoff_load_error err;
    if (load_blob(&skip, &back, &err) != NPSOFF_LOAD_OK) fail_msg("%s", err.message);
    expect_same_ir(ir, back, true);
    npsoff_ir_free(back);
    blob_free(&skip);

    blob critical = with_extra_section(&b, NPSOFF_OFFB_SF_CRITICAL);
    expect_status(&critical, NPSOFF_LOAD_UNKNOWN_CRITICAL, "section table");
    blob_free(&critical);

    /* The source lines are not critical: a file without them loads, every line 0. */
    blob c = {malloc(b.n), b.n};
    assert_non_null(c.p);
    memcpy(c.p, b.p, b.n);
    wr32(entry(&c, NPSOFF_OFFB_SEC_LINE_RUNS) + NPSOFF_OFFB_E_TYPE, 999);
    fix_crcs(&c);
    assert_int_equal(load_blob(&c, &back, &err), NPSOFF_LOAD_OK);
    for (size_t i = 0; i < back->npolygons; i++)
        assert_int_equal(back->polygons[i].line, 0);
    npsoff_view *v = NULL;
    assert_int_equal(npsoff_load_view(c.p, c.n, &v, NULL), NPSOFF_LOAD_OK);
    assert_int_equal(v->nline_runs, 0);
    assert_null(v->line_runs);
    if (v->npolygons) assert_int_equal(npsoff_view_polygon_line(v, 0), 0);
    npsoff_view_free(v);
    npsoff_ir_free(back);
    blob_free(&c);

    blob_free(&b);
    npsoff_ir_free(ir);
}

/* ---- one crafted input per status ---- */

static npsoff_ir *auv_ir;

/* The AUV: forces, materials, a mesh, polygons of varying size (corner offsets). */
static blob crafting_blob(npsoff_ir **ir_out) {
    npsoff_ir *ir = compile_example("examples/auv.off");
    assert_true(ir->nvertices > 0 && ir->npolygons > 0 && ir->nmaterials > 0 && ir->nforces > 0 &&
                ir->nmeshes > 0);
    blob b = write_ir(ir, false, NULL, NULL);
    *ir_out = ir;
    return b;
}

static blob copy_of(const blob *b) {
    blob c = {malloc(b->n + 64), b->n};
    assert_non_null(c.p);
    memcpy(c.p, b->p, b->n);
    return c;
}

/* Applies a text-mode conversion to the whole file. */
static blob convert_newlines(const blob *b, bool to_crlf) {
    blob c = {malloc(2 * b->n + 1), 0};
    assert_non_null(c.p);
    for (size_t i = 0; i < b->n; i++) {
        if (!to_crlf && b->p[i] == '\r' && i + 1 < b->n && b->p[i + 1] == '\n') continue;
        if (to_crlf && b->p[i] == '\n') c.p[c.n++] = '\r';
        c.p[c.n++] = b->p[i];
    }
    return c;
}

static void *refuse_malloc(size_t n, void *u) {
    (void)n, (void)u;
    return NULL;
}
static void *refuse_realloc(void *p, size_t n, void *u) {
    (void)p, (void)n, (void)u;
    return NULL;
}
static void plain_free(void *p, void *u) {
    (void)u;
    test_free(p);
}

static void test_every_status(void **state) {
    (void)state;
    npsoff_ir *ir = NULL;
    blob good = crafting_blob(&ir);
    auv_ir = ir;
    npsoff_load_error err;
    npsoff_ir *back = NULL;
    const uint32_t sec_vertices = NPSOFF_OFFB_SEC_VERTICES;

    /* IO */
    assert_int_equal(npsoff_load_file("/nonexistent/x.offb", &back, &err), NPSOFF_LOAD_IO);
    assert_null(back);
    assert_int_equal(npsoff_load_file("/tmp", &back, &err), NPSOFF_LOAD_IO);
    npsoff_view *v = NULL;
    assert_int_equal(npsoff_load_view_file("/nonexistent/x.offb", &v, &err), NPSOFF_LOAD_IO);
    assert_null(v);
    assert_int_equal(npsoff_load_view(NULL, 5, &v, &err), NPSOFF_LOAD_IO);
    assert_int_equal(npsoff_load_view(good.p, good.n, NULL, &err), NPSOFF_LOAD_IO);

    /* NOMEM: an allocator that refuses everything. */
    {
        static const npsoff_allocator refuse = {refuse_malloc, refuse_realloc, plain_free, NULL};
        npsoff_set_allocator(&refuse);
        npsoff_load_status st = load_blob(&good, &back, &err);
        npsoff_load_status vst = npsoff_load_view(good.p, good.n, &v, NULL);
        testutil_cmocka_alloc(NULL);
        assert_int_equal(st, NPSOFF_LOAD_NOMEM);
        assert_int_equal(vst, NPSOFF_LOAD_NOMEM);
        assert_null(back);
        assert_null(v);
    }

    /* TRUNCATED: cut short, shorter than the header, a prefix of the signature, empty. */
    {
        blob c = copy_of(&good);
        c.n = good.n / 2;
        expect_status(&c, NPSOFF_LOAD_TRUNCATED, "header");
        c.n = 20;
        expect_status(&c, NPSOFF_LOAD_TRUNCATED, "header");
        c.n = 5;
        expect_status(&c, NPSOFF_LOAD_TRUNCATED, "header");
        c.n = 0;
        expect_status(&c, NPSOFF_LOAD_TRUNCATED, "header");
        blob_free(&c);
    }

    /* BAD_SIGNATURE: through a text-mode transfer either way, and not .offb at all. */
    {
        blob c = convert_newlines(&good, false);
        expect_status(&c, NPSOFF_LOAD_BAD_SIGNATURE, "header");
        assert_int_equal(load_blob(&c, &back, &err), NPSOFF_LOAD_BAD_SIGNATURE);
        assert_non_null(strstr(err.message, "CR LF became LF"));
        blob_free(&c);
        c = convert_newlines(&good, true);
        assert_int_equal(load_blob(&c, &back, &err), NPSOFF_LOAD_BAD_SIGNATURE);
        assert_non_null(strstr(err.message, "LF became CR LF"));
        blob_free(&c);
        c = copy_of(&good);
        memcpy(c.p, "defunits", 8);
        expect_status(&c, NPSOFF_LOAD_BAD_SIGNATURE, "header");
        blob_free(&c);
    }

    /* BAD_HEADER: trailing bytes; a section count the file cannot hold; a reserved flag. */
    {
        blob c = copy_of(&good);
        c.n = good.n + 3;
        memset(c.p + good.n, 0, 3);
        expect_status(&c, NPSOFF_LOAD_BAD_HEADER, "header");
        c.n = good.n;
        wr32(c.p + NPSOFF_OFFB_H_NSECTIONS, 0x10000000u);
        expect_status(&c, NPSOFF_LOAD_BAD_HEADER, "header");
        memcpy(c.p, good.p, good.n);
        wr32(c.p + NPSOFF_OFFB_H_FLAGS, 0x4);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_HEADER, "header");
        /* Bits 16-31 are for later minor versions: ignored. */
        wr32(c.p + NPSOFF_OFFB_H_FLAGS, 0x10000);
        fix_crcs(&c);
        assert_int_equal(load_blob(&c, &back, &err), NPSOFF_LOAD_OK);
        npsoff_ir_free(back);
        blob_free(&c);
    }

    /* BAD_VERSION: major 3; and a version 1 file, which this reader no longer reads (no CRC
     * fix needed: the version is read first). */
    {
        blob c = copy_of(&good);
        c.p[NPSOFF_OFFB_H_MAJOR] = 3;
        expect_status(&c, NPSOFF_LOAD_BAD_VERSION, "header");
        c.p[NPSOFF_OFFB_H_MAJOR] = 1;
        expect_status(&c, NPSOFF_LOAD_BAD_VERSION, "header");
        assert_int_equal(load_blob(&c, &back, &err), NPSOFF_LOAD_BAD_VERSION);
        char want[64];
        snprintf(want, sizeof want, "format version 1.%u; this reader knows 2.x",
                 rd32(c.p + NPSOFF_OFFB_H_MAJOR) >> 16);
        assert_non_null(strstr(err.message, want));
        blob_free(&c);
    }

    /* BAD_FLOAT: the check value as a big-endian writer would put it. */
    {
        blob c = copy_of(&good);
        for (unsigned k = 0; k < 8; k++)
            c.p[NPSOFF_OFFB_H_CHECK + k] = good.p[NPSOFF_OFFB_H_CHECK + 7 - k];
        expect_status(&c, NPSOFF_LOAD_BAD_FLOAT, "header");
        blob_free(&c);
    }

    /* BAD_CRC: one flipped bit in the header, then in the vertices, then in the last byte of
     * a large section (the CRC is taken in blocks). */
    {
        blob c = copy_of(&good);
        c.p[NPSOFF_OFFB_H_MINOR] ^= 1;
        expect_status(&c, NPSOFF_LOAD_BAD_CRC, "header");
        memcpy(c.p, good.p, good.n);
        section_data(&c, sec_vertices)[3] ^= 0x10;
        expect_status(&c, NPSOFF_LOAD_BAD_CRC, "vertices");
        memcpy(c.p, good.p, good.n);
        section_data(&c, NPSOFF_OFFB_SEC_CORNERS)[section_length(&c, NPSOFF_OFFB_SEC_CORNERS) - 1] ^= 0x80;
        expect_status(&c, NPSOFF_LOAD_BAD_CRC, "corners");
        blob_free(&c);
    }

    /* BAD_SECTION: misaligned, past the end (with an overflowing length), overlapping,
     * a flag the section does not define. */
    {
        blob c = copy_of(&good);
        unsigned char *e = entry(&c, sec_vertices);
        wr64(e + NPSOFF_OFFB_E_OFFSET, rd64(e + NPSOFF_OFFB_E_OFFSET) + 8);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_SECTION, "vertices");
        memcpy(c.p, good.p, good.n);
        wr64(e + NPSOFF_OFFB_E_LENGTH, UINT64_MAX - 10);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_SECTION, "vertices");
        memcpy(c.p, good.p, good.n);
        wr64(e + NPSOFF_OFFB_E_OFFSET, rd64(entry(&c, NPSOFF_OFFB_SEC_MATERIALS) + NPSOFF_OFFB_E_OFFSET));
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_SECTION, "vertices");
        memcpy(c.p, good.p, good.n);
        wr32(entry(&c, NPSOFF_OFFB_SEC_MATERIALS) + NPSOFF_OFFB_E_FLAGS,
             NPSOFF_OFFB_SF_CRITICAL | NPSOFF_OFFB_SF_COMPACT);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_SECTION, "materials");
        blob_free(&c);
    }

    /* MISSING_SECTION: one renamed to an unknown, skippable type; then one given twice. */
    {
        blob c = copy_of(&good);
        wr32(entry(&c, NPSOFF_OFFB_SEC_LINES) + NPSOFF_OFFB_E_TYPE, 99);
        wr32(entry(&c, 99) + NPSOFF_OFFB_E_FLAGS, 0);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_MISSING_SECTION, "lines");
        memcpy(c.p, good.p, good.n);
        wr32(entry(&c, NPSOFF_OFFB_SEC_LINES) + NPSOFF_OFFB_E_TYPE, NPSOFF_OFFB_SEC_MESHES);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_MISSING_SECTION, "meshes");
        blob_free(&c);
    }

    /* BAD_LENGTH: a count that disagrees with the length; a string table count; a polygons
     * section of two records (codes that do not match the packed normals: test_run_rules). */
    {
        blob c = copy_of(&good);
        unsigned char *e = entry(&c, sec_vertices);
        wr32(e + NPSOFF_OFFB_E_COUNT, rd32(e + NPSOFF_OFFB_E_COUNT) + 1);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_LENGTH, "vertices");
        memcpy(c.p, good.p, good.n);
        wr32(entry(&c, NPSOFF_OFFB_SEC_STRINGS) + NPSOFF_OFFB_E_COUNT, 1);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_LENGTH, "strings");
        memcpy(c.p, good.p, good.n);
        wr32(entry(&c, NPSOFF_OFFB_SEC_POLYGONS) + NPSOFF_OFFB_E_COUNT, 2);
        wr64(entry(&c, NPSOFF_OFFB_SEC_POLYGONS) + NPSOFF_OFFB_E_LENGTH, 16);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_LENGTH, "polygons");
        blob_free(&c);
    }

    /* BAD_STRING: a name past the table; a table that does not start with NUL. */
    {
        blob c = copy_of(&good);
        uint32_t nstr = (uint32_t)section_length(&c, NPSOFF_OFFB_SEC_STRINGS);
        wr32(section_data(&c, NPSOFF_OFFB_SEC_MATERIALS), nstr);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_STRING, "materials");
        /* A force must have a name: reference 0 is refused there (a mesh may go without). */
        memcpy(c.p, good.p, good.n);
        wr32(section_data(&c, NPSOFF_OFFB_SEC_FORCES), 0);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_STRING, "forces");
        memcpy(c.p, good.p, good.n);
        wr32(section_data(&c, NPSOFF_OFFB_SEC_MESHES), 0);
        fix_crcs(&c);
        assert_int_equal(load_blob(&c, &back, &err), NPSOFF_LOAD_OK);
        assert_null(back->meshes[0].name);
        npsoff_ir_free(back);
        memcpy(c.p, good.p, good.n);
        section_data(&c, NPSOFF_OFFB_SEC_STRINGS)[0] = 'x';
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_STRING, "strings");
        blob_free(&c);
    }

    /* BAD_INDEX: a corner one past the last vertex (found by the block scan, at its byte); the
     * last corner offset past the corners; a polygon index past the count in a mesh. */
    {
        blob c = copy_of(&good);
        wr32(section_data(&c, NPSOFF_OFFB_SEC_CORNERS) + 4, (uint32_t)ir->nvertices);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_INDEX, "corners");
        assert_int_equal(load_blob(&c, &back, &err), NPSOFF_LOAD_BAD_INDEX);
        assert_int_equal(err.offset, rd64(entry(&c, NPSOFF_OFFB_SEC_CORNERS) + NPSOFF_OFFB_E_OFFSET) + 4);
        assert_non_null(strstr(err.message, "record 1: corner refers to vertex"));
        memcpy(c.p, good.p, good.n);
        unsigned char *offs = section_data(&c, NPSOFF_OFFB_SEC_CORNER_OFFSETS);
        wr32(offs + 4 * ir->npolygons, (uint32_t)ir->ncorners + 1);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_INDEX, "corner_offsets");
        memcpy(c.p, good.p, good.n);
        wr32(section_data(&c, NPSOFF_OFFB_SEC_MESHES) + 8, (uint32_t)ir->npolygons + 1);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_INDEX, "meshes");
        /* A string problem outranks an index problem found earlier in the file. */
        memcpy(c.p, good.p, good.n);
        wr32(section_data(&c, NPSOFF_OFFB_SEC_CORNERS) + 4, (uint32_t)ir->nvertices);
        uint32_t nstr = (uint32_t)section_length(&c, NPSOFF_OFFB_SEC_STRINGS);
        wr32(section_data(&c, NPSOFF_OFFB_SEC_MESHES), nstr + 5);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_STRING, "meshes");
        /* Two index problems: the one earlier in the file wins, whatever the check order. */
        memcpy(c.p, good.p, good.n);
        wr32(section_data(&c, NPSOFF_OFFB_SEC_MESHES) + 8, (uint32_t)ir->npolygons + 1);
        wr32(section_data(&c, NPSOFF_OFFB_SEC_CORNERS) + 8, (uint32_t)ir->nvertices + 7);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_INDEX, "corners");
        blob_free(&c);
    }

    /* BAD_VALUE: a NaN vertex; an infinite one; an unknown force type; a reserved bit; a
     * corner offset that goes back; an attribute run that does not end at the last polygon. */
    {
        blob c = copy_of(&good);
        wr64(section_data(&c, sec_vertices) + 8, 0x7FF8000000000000ull);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "vertices");
        assert_int_equal(load_blob(&c, &back, &err), NPSOFF_LOAD_BAD_VALUE);
        assert_non_null(strstr(err.message, "record 0: 'y' is NaN"));
        memcpy(c.p, good.p, good.n);
        wr64(section_data(&c, sec_vertices), 0x7FF0000000000000ull);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "vertices");
        memcpy(c.p, good.p, good.n);
        wr32(section_data(&c, NPSOFF_OFFB_SEC_FORCES) + 4, 7);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "forces");
        memcpy(c.p, good.p, good.n);
        wr32(section_data(&c, NPSOFF_OFFB_SEC_PHYSICS) + 12, 0x2);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "physics");
        memcpy(c.p, good.p, good.n);
        wr32(section_data(&c, NPSOFF_OFFB_SEC_CORNER_OFFSETS) + 8, 0);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "corner_offsets");
        memcpy(c.p, good.p, good.n);
        unsigned char *run = section_data(&c, NPSOFF_OFFB_SEC_ATTRIBUTE_RUNS);
        wr32(run + 4, rd32(run + 4) - 1);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "attribute_runs");
        memcpy(c.p, good.p, good.n);
        wr32(section_data(&c, NPSOFF_OFFB_SEC_POLYGONS), (uint32_t)ir->npolygons + 1);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_VALUE, NULL);
        /* Infinity where the format allows it: a bound. */
        memcpy(c.p, good.p, good.n);
        wr64(section_data(&c, NPSOFF_OFFB_SEC_PHYSICS) + 40, 0xFFF0000000000000ull);
        fix_crcs(&c);
        assert_int_equal(load_blob(&c, &back, &err), NPSOFF_LOAD_OK);
        assert_true(isinf(back->physics.location_lower[0]) && back->physics.location_lower[0] < 0);
        npsoff_ir_free(back);
        blob_free(&c);
    }

    /* Every status but OK has a phrase, and so does a value out of range. */
    for (int s = 0; s <= NPSOFF_LOAD_STATUS_COUNT; s++)
        assert_non_null(npsoff_load_status_string((npsoff_load_status)s));
    blob_free(&good);
    npsoff_ir_free(ir);
}

/* The runs and stored normals of a file with packed normals (the jet) and one with corner
 * runs (the primitives): each rule of formats/offb.md 8.3 and 8.4 broken once. */
static void test_run_rules(void **state) {
    (void)state;
    npsoff_ir *jet = compile_example("examples/jet.off");
    blob good = write_ir(jet, false, NULL, NULL);
    assert_true(section_count(&good, NPSOFF_OFFB_SEC_PACKED_NORMALS) > 0);
    blob c = copy_of(&good);
    /* One code fewer than there are packed normals. */
    uint32_t ncodes = section_count(&c, NPSOFF_OFFB_SEC_NORMAL_CODES);
    wr32(entry(&c, NPSOFF_OFFB_SEC_NORMAL_CODES) + NPSOFF_OFFB_E_COUNT, ncodes - 1);
    wr64(entry(&c, NPSOFF_OFFB_SEC_NORMAL_CODES) + NPSOFF_OFFB_E_LENGTH, ncodes - 1);
    fix_crcs(&c);
    expect_status(&c, NPSOFF_LOAD_BAD_LENGTH, "normal_codes");
    /* A code naming component 3. */
    memcpy(c.p, good.p, good.n);
    section_data(&c, NPSOFF_OFFB_SEC_NORMAL_CODES)[0] |= 3;
    fix_crcs(&c);
    expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "normal_codes");
    /* A packed component that is NaN. */
    memcpy(c.p, good.p, good.n);
    wr64(section_data(&c, NPSOFF_OFFB_SEC_PACKED_NORMALS) + 8, 0x7FF8000000000001ull);
    fix_crcs(&c);
    expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "packed_normals");
    unsigned char *runs = NULL;
    /* A normal run of an unknown kind; one whose normals do not follow on; one past the
     * polygons; the normals not all used. */
    memcpy(c.p, good.p, good.n);
    runs = section_data(&c, NPSOFF_OFFB_SEC_NORMAL_RUNS);
    wr32(runs + 12, 2);
    fix_crcs(&c);
    expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "normal_runs");
    memcpy(c.p, good.p, good.n);
    wr32(runs + 8, 1);
    fix_crcs(&c);
    expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "normal_runs");
    memcpy(c.p, good.p, good.n);
    wr32(runs, (uint32_t)jet->npolygons);
    fix_crcs(&c);
    expect_status(&c, NPSOFF_LOAD_BAD_INDEX, "normal_runs");
    memcpy(c.p, good.p, good.n);
    uint32_t nruns = section_count(&c, NPSOFF_OFFB_SEC_NORMAL_RUNS);
    unsigned char *last = runs + 16 * (nruns - 1);
    assert_true(rd32(last + 4) > 1);
    wr32(last + 4, rd32(last + 4) - 1);
    fix_crcs(&c);
    expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "normal_runs");
    /* Overlapping normal runs. */
    if (nruns > 1) {
        memcpy(c.p, good.p, good.n);
        wr32(runs + 16, rd32(runs));
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "normal_runs");
    }
    /* A line run whose lines pass 2^32 - 1. */
    memcpy(c.p, good.p, good.n);
    unsigned char *lr = section_data(&c, NPSOFF_OFFB_SEC_LINE_RUNS);
    if (rd32(lr + 4) > 1) {
        wr32(lr + 12, 0xFFFFFFFFu);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "line_runs");
    }
    /* A keyed mapping without keys, and one whose keys are out of range. */
    if (jet->nmappings) {
        memcpy(c.p, good.p, good.n);
        unsigned char *m = section_data(&c, NPSOFF_OFFB_SEC_MAPPINGS);
        wr32(m + 12, 1);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "mappings");
        memcpy(c.p, good.p, good.n);
        wr32(m + 12, 1);
        wr32(m + 304, 0);
        wr32(m + 308, 2);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_INDEX, "mappings");
    }
    blob_free(&c);
    blob_free(&good);
    npsoff_ir_free(jet);

    /* Corner runs: a gap between runs, an empty run, a run past the corners. */
    npsoff_ir *prim = compile_example("examples/primitives.off");
    good = write_ir(prim, false, NULL, NULL);
    assert_true(section_count(&good, NPSOFF_OFFB_SEC_CORNER_RUNS) > 1);
    c = copy_of(&good);
    runs = section_data(&c, NPSOFF_OFFB_SEC_CORNER_RUNS);
    wr32(runs + 16, rd32(runs + 16) + 1);
    fix_crcs(&c);
    expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "corner_runs");
    memcpy(c.p, good.p, good.n);
    wr32(runs + 4, 0);
    fix_crcs(&c);
    expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "corner_runs");
    memcpy(c.p, good.p, good.n);
    wr32(runs + 12, 0x40000000u);
    fix_crcs(&c);
    expect_status(&c, NPSOFF_LOAD_BAD_INDEX, "corner_runs");
    /* Polygons without corners; a run whose corners go back into the run before's. */
    memcpy(c.p, good.p, good.n);
    wr32(runs + 12, 0);
    fix_crcs(&c);
    expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "corner_runs");
    memcpy(c.p, good.p, good.n);
    wr32(runs + 16 + 8, rd32(runs + 8));
    fix_crcs(&c);
    expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "corner_runs");
    /* Runs and offsets both, or neither. */
    memcpy(c.p, good.p, good.n);
    wr32(entry(&c, NPSOFF_OFFB_SEC_CORNER_RUNS) + NPSOFF_OFFB_E_COUNT, 0);
    wr64(entry(&c, NPSOFF_OFFB_SEC_CORNER_RUNS) + NPSOFF_OFFB_E_LENGTH, 0);
    fix_crcs(&c);
    expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "corner_runs");
    /* An attribute run with a group past the primitives. */
    memcpy(c.p, good.p, good.n);
    unsigned char *ar = section_data(&c, NPSOFF_OFFB_SEC_ATTRIBUTE_RUNS);
    assert_int_equal(rd32(ar + 24), NPSOFF_FROM_PRIMITIVE);
    wr32(ar + 28, (uint32_t)prim->nprimitives);
    fix_crcs(&c);
    expect_status(&c, NPSOFF_LOAD_BAD_INDEX, "attribute_runs");
    blob_free(&c);
    blob_free(&good);
    npsoff_ir_free(prim);
}

/* The writer refuses what the loader would reject, so every file it writes loads. */
static void test_writer_refuses_bad_ir(void **state) {
    (void)state;
    npsoff_ir *ir = NULL;
    blob good = crafting_blob(&ir);
    blob_free(&good);
    void *data = NULL;
    size_t size = 0;
    double saved = ir->vertices[0][0];
    ir->vertices[0][0] = NAN;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_ERR_INVALID);
    assert_null(data);
    ir->vertices[0][0] = 1e39; /* fine exact, beyond binary32 compact */
    npsoff_binary_options compact = {.compact = true};
    assert_int_equal(npsoff_write_binary(ir, &compact, &data, &size, NULL, NULL), NPSOFF_ERR_LIMIT);
    ir->vertices[0][0] = saved;
    uint32_t corner = ir->corners[0];
    ir->corners[0] = (uint32_t)ir->nvertices;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_ERR_INVALID);
    ir->corners[0] = corner;
    uint32_t material = ir->polygons[0].material;
    ir->polygons[0].material = (uint32_t)ir->nmaterials;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_ERR_INVALID);
    ir->polygons[0].material = material;
    double normal = ir->polygons[1].normal[1];
    ir->polygons[1].normal[1] = NAN;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_ERR_INVALID);
    ir->polygons[1].normal[1] = normal;
    uint32_t count = ir->polygons[2].count, first = ir->polygons[2].first;
    ir->polygons[2].count = (uint32_t)ir->ncorners;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_ERR_INVALID);
    /* A polygon without corners, and one whose corners come before its predecessor's: the
     * format keeps polygons in corner order, each with a corner (formats/offb.md 8.3). */
    ir->polygons[2].count = 0;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_ERR_INVALID);
    ir->polygons[2].count = count;
    ir->polygons[2].first = ir->polygons[1].first;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_ERR_INVALID);
    ir->polygons[2].first = first;
    const char *name = ir->forces[0].name;
    ir->forces[0].name = NULL;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_ERR_INVALID);
    ir->forces[0].name = name;
    ir->physics.computed |= 1u << 12;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_ERR_INVALID);
    ir->physics.computed &= ~(1u << 12);
    assert_int_equal(npsoff_write_binary(NULL, NULL, &data, &size, NULL, NULL), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_OK);
    npsoff_free(data);
    npsoff_ir_free(ir);
}

/* ---- the pieces the format rests on ---- */

/* common_crc32 is zlib's CRC-32 at every length and alignment, continued or not. */
static void test_crc32_is_zlib(void **state) {
    (void)state;
    const size_t big = (1u << 20) + 77;
    unsigned char *buf = malloc(big + 16);
    assert_non_null(buf);
    uint32_t x = 12345;
    for (size_t i = 0; i < big + 16; i++) {
        x = x * 1103515245u + 12345u;
        buf[i] = (unsigned char)(x >> 24);
    }
    for (size_t len = 0; len <= 2100; len++)
        for (size_t al = 0; al < 4; al++) {
            uint32_t start = (uint32_t)(len * 2654435761u);
            uint32_t want = (uint32_t)crc32(start, buf + al, (uInt)len);
            if (common_crc32(start, buf + al, len) != want) fail_msg("length %zu at alignment %zu", len, al);
        }
    assert_int_equal(common_crc32(0, buf + 3, big), (uint32_t)crc32(0, buf + 3, (uInt)big));
    /* In two pieces, as the loader takes a large section: the same as in one. */
    assert_int_equal(common_crc32(common_crc32(0, buf, 65536), buf + 65536, big - 65536),
                     common_crc32(0, buf, big));
    /* The check value of CRC-32 (ISO 3309): "123456789" gives 0xCBF43926. */
    assert_int_equal(common_crc32(0, "123456789", 9), 0xCBF43926u);
    free(buf);
}

/* The format's normal: Newell's method, never NaN; the packed form exact where it applies and
 * total where a file's bytes are arbitrary. */
static void test_normal_functions(void **state) {
    (void)state;
    const double v[5][3] = {{0, 0, 0}, {2, 0, 0}, {2, 3, 0}, {0, 3, 0}, {1e300, -1e300, 1e300}};
    const uint32_t square[4] = {0, 1, 2, 3}, line[2] = {0, 1}, huge[3] = {0, 4, 2};
    double n[3];
    common_newell_normal(v, square, 4, n);
    assert_true(n[0] == 0 && n[1] == 0 && n[2] == 1 && !signbit(n[0]) && !signbit(n[1]));
    common_newell_normal(v, square + 1, 3, n); /* (2,0,0) (2,3,0) (0,3,0): counter-clockwise */
    assert_true(n[2] == 1);
    common_newell_normal(v, line, 2, n);
    assert_true(n[0] == 0 && n[1] == 0 && n[2] == 0);
    common_newell_normal(v, square, 0, n);
    assert_true(n[0] == 0 && n[1] == 0 && n[2] == 0);
    /* Squares that overflow: no direction, and no NaN. */
    common_newell_normal(v, huge, 3, n);
    assert_true(n[0] == 0 && n[1] == 0 && n[2] == 0);
    const float vf[4][3] = {{0, 0, 0}, {2, 0, 0}, {2, 3, 0}, {0, 3, 0}};
    common_newell_normal_f32(vf, square, 4, n);
    assert_true(n[0] == 0 && n[1] == 0 && n[2] == 1);

    /* Random unit vectors pack and unpack exactly; the zero vector and a long one do not pack. */
    uint64_t s = 88172645463325252ull;
    unsigned packed = 0;
    for (int i = 0; i < 100000; i++) {
        double u[3];
        for (int k = 0; k < 3; k++) {
            s ^= s << 13, s ^= s >> 7, s ^= s << 17;
            u[k] = (double)(s >> 11) * 0x1p-53 * 2 - 1;
        }
        double len = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        if (!(len > 0)) continue;
        for (int k = 0; k < 3; k++)
            u[k] /= len;
        double ab[2], back[3];
        uint8_t code;
        if (!common_normal_pack(u, ab, &code)) continue;
        packed++;
        assert_true((code & 3) < 3);
        common_normal_unpack(ab, code, back);
        assert_memory_equal(back, u, sizeof u);
    }
    assert_true(packed > 99990); /* a normalised vector essentially always packs */
    double ab[2];
    uint8_t code;
    const double zero[3] = {0, 0, 0}, longer[3] = {0, 0, 2}, nan3[3] = {NAN, 0, 1};
    assert_false(common_normal_pack(zero, ab, &code));
    assert_false(common_normal_pack(longer, ab, &code));
    assert_false(common_normal_pack(nan3, ab, &code));
    /* Any finite pair and any code a file may hold decode to finite numbers. */
    const double pairs[][2] = {{0, 0}, {1, 1}, {-1e300, 1e300}, {0.5, -0.5}, {DBL_MIN, -0.0}};
    for (size_t p = 0; p < sizeof pairs / sizeof *pairs; p++)
        for (unsigned c = 0; c < 256; c++) {
            if ((c & 3) == 3) continue;
            common_normal_unpack(pairs[p], (uint8_t)c, n);
            assert_true(isfinite(n[0]) && isfinite(n[1]) && isfinite(n[2]));
        }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_examples_round_trip),
        cmocka_unit_test(test_layout),
        cmocka_unit_test(test_contact_section),
        cmocka_unit_test(test_computed_shape_flag),
        cmocka_unit_test(test_dis_section),
        cmocka_unit_test(test_compact),
        cmocka_unit_test(test_uniform_mesh_stores_runs),
        cmocka_unit_test(test_varying_counts_store_offsets),
        cmocka_unit_test(test_normal_exceptions),
        cmocka_unit_test(test_keys_and_bend_spring),
        cmocka_unit_test(test_unknown_sections),
        cmocka_unit_test(test_every_status),
        cmocka_unit_test(test_run_rules),
        cmocka_unit_test(test_writer_refuses_bad_ir),
        cmocka_unit_test(test_crc32_is_zlib),
        cmocka_unit_test(test_normal_functions),
    };
    return cmocka_run_group_tests_name("binary", tests, setup, teardown);
}
