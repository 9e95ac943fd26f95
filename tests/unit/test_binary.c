/* test_binary.c - the .offb writer and the runtime loader (formats/offb.md): every example
 * compiled, written, loaded and compared field by field, bit for bit; written again to the
 * same bytes; compact mode within its stated error; forward compatibility through unknown
 * sections; and a crafted input for every load status. */
#include "testutil.h"

#include <float.h>
#include <glob.h>
#include <math.h>
#include <stdlib.h>
#include <unistd.h>
#include <zlib.h>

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

static npsoff_load_status load_blob(const blob *b, npsoff_ir **out, npsoff_load_error *err) {
    return npsoff_load_memory(b->p, b->n, out, err);
}

/* Loads a crafted blob that must fail with `want`; the message names a section and a byte. */
static void expect_status(const blob *b, npsoff_load_status want, const char *section) {
    npsoff_ir *ir = (npsoff_ir *)(uintptr_t)1;
    npsoff_load_error err;
    npsoff_load_status st = load_blob(b, &ir, &err);
    if (st != want)
        fail_msg("expected status %d (%s), got %d: %s", want, npsoff_load_status_string(want), st,
                 err.message);
    assert_null(ir);
    assert_int_equal(err.status, want);
    if (section) assert_string_equal(err.section, section);
    assert_non_null(strstr(err.message, "at byte"));
    assert_non_null(strstr(err.message, err.section));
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
        SAME(viewpoint, 0);
        SAMEI(closed, 0), SAMEI(computed, 0);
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
        SAMES(name, i), SAMEI(control, i), SAMEI(force, i);
        SAME(rot_to_force_origin, i), SAME(rot_to_force_vector, i);
        SAME(trans_to_force_origin, i), SAME(trans_to_force_vector, i);
    }
    assert_int_equal(a->nvertices, b->nvertices);
    if (geometry_exact) same_f64s(&a->vertices[0][0], &b->vertices[0][0], 3 * a->nvertices, "vertices", 0);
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

        /* Misaligned in memory: decoded into the object's own arrays, same values. */
        unsigned char *shifted = malloc(b.n + 8);
        assert_non_null(shifted);
        memcpy(shifted + 4, b.p, b.n);
        assert_int_equal(npsoff_load_memory(shifted + 4, b.n, &back, NULL), NPSOFF_LOAD_OK);
        expect_same_ir(ir, back, true);
        assert_true((const unsigned char *)back->vertices < shifted ||
                    (const unsigned char *)back->vertices > shifted + b.n + 8);
        npsoff_ir_free(back);
        free(shifted);

        /* From a file, mapped. */
        char tmp[] = "/tmp/test_binary-XXXXXX";
        int fd = mkstemp(tmp);
        assert_true(fd >= 0);
        assert_int_equal(write(fd, b.p, b.n), (ssize_t)b.n);
        close(fd);
        if (npsoff_load_file(tmp, &back, &lerr) != NPSOFF_LOAD_OK) fail_msg("%s: %s", path, lerr.message);
        expect_same_ir(ir, back, true);
        npsoff_ir_free(back);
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

/* Padding is zero and every section sits on its boundary, in order. */
static void test_layout(void **state) {
    (void)state;
    npsoff_ir *ir = compile_example(examples.gl_pathv[0]);
    blob b = write_ir(ir, false, NULL, NULL);
    assert_memory_equal(b.p, NPSOFF_OFFB_SIGNATURE, NPSOFF_OFFB_SIGNATURE_SIZE);
    assert_int_equal(rd64(b.p + NPSOFF_OFFB_H_LENGTH), b.n);
    assert_int_equal(nsections(&b), NPSOFF_OFFB_SEC_LAST);
    size_t end = NPSOFF_OFFB_HEADER_SIZE + nsections(&b) * NPSOFF_OFFB_ENTRY_SIZE;
    for (uint32_t i = 0; i < nsections(&b); i++) {
        const unsigned char *e = b.p + NPSOFF_OFFB_HEADER_SIZE + (size_t)i * NPSOFF_OFFB_ENTRY_SIZE;
        assert_int_equal(rd32(e + NPSOFF_OFFB_E_TYPE), i + 1);
        assert_int_equal(rd32(e + NPSOFF_OFFB_E_FLAGS), NPSOFF_OFFB_SF_CRITICAL);
        size_t off = (size_t)rd64(e + NPSOFF_OFFB_E_OFFSET);
        assert_int_equal(off % NPSOFF_OFFB_ALIGN, 0);
        for (size_t k = end; k < off; k++)
            assert_int_equal(b.p[k], 0);
        end = off + (size_t)rd64(e + NPSOFF_OFFB_E_LENGTH);
    }
    assert_int_equal(end, b.n);
    blob_free(&b);
    npsoff_ir_free(ir);
}

/* Compact: float32 vertices within half a float32 ulp, normals within the stated angle. */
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
        assert_int_equal(rd32(b.p + NPSOFF_OFFB_H_FLAGS), NPSOFF_OFFB_FILE_COMPACT);
        double bound = 0;
        for (size_t i = 0; i < ir->nvertices; i++)
            for (int k = 0; k < 3; k++) {
                /* Half an ulp of binary32 at |x|, and the smallest subnormal's half. */
                double half = fabs(ir->vertices[i][k]) * 0x1p-24 + 0x1p-150;
                if (half > bound) bound = half;
            }
        if (!(err >= 0 && err <= bound)) fail_msg("%s: max error %g, bound %g", path, err, bound);
        if (err > 0) some_error = true;
        if (!(nerr >= 0 && nerr < 5e-5)) fail_msg("%s: normal error %g rad", path, nerr);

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

/* ---- forward compatibility ---- */

/* Appends a section of a type this reader does not know.  The writer's table has room for it
 * inside the padding before the first section. */
static blob with_extra_section(const blob *b, uint32_t flags) {
    size_t at = (b->n + NPSOFF_OFFB_ALIGN - 1) & ~(size_t)(NPSOFF_OFFB_ALIGN - 1);
    static const char payload[] = "a later minor version's data";
    blob x = {calloc(1, at + sizeof payload), at + sizeof payload};
    assert_non_null(x.p);
    memcpy(x.p, b->p, b->n);
    uint32_t n = nsections(b);
    assert_true(NPSOFF_OFFB_HEADER_SIZE + (n + 1) * NPSOFF_OFFB_ENTRY_SIZE <=
                rd64(entry(b, 1) + NPSOFF_OFFB_E_OFFSET));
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

    blob_free(&b);
    npsoff_ir_free(ir);
}

/* ---- one crafted input per status ---- */

/* The AUV: it has forces, materials and a mesh, the records the crafted inputs edit. */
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
    npsoff_load_error err;
    npsoff_ir *back = NULL;
    const uint32_t sec_vertices = NPSOFF_OFFB_SEC_VERTICES;

    /* IO */
    assert_int_equal(npsoff_load_file("/nonexistent/x.offb", &back, &err), NPSOFF_LOAD_IO);
    assert_null(back);
    assert_int_equal(npsoff_load_file("/tmp", &back, &err), NPSOFF_LOAD_IO);

    /* NOMEM: an allocator that refuses everything. */
    {
        static const npsoff_allocator refuse = {refuse_malloc, refuse_realloc, plain_free, NULL};
        npsoff_set_allocator(&refuse);
        npsoff_load_status st = load_blob(&good, &back, &err);
        testutil_cmocka_alloc(NULL);
        assert_int_equal(st, NPSOFF_LOAD_NOMEM);
        assert_null(back);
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

    /* BAD_VERSION: major 2 (no CRC fix needed: the version is read first). */
    {
        blob c = copy_of(&good);
        c.p[NPSOFF_OFFB_H_MAJOR] = 2;
        expect_status(&c, NPSOFF_LOAD_BAD_VERSION, "header");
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

    /* BAD_CRC: one flipped bit in the header, then in the vertices. */
    {
        blob c = copy_of(&good);
        c.p[NPSOFF_OFFB_H_MINOR] ^= 1;
        expect_status(&c, NPSOFF_LOAD_BAD_CRC, "header");
        memcpy(c.p, good.p, good.n);
        section_data(&c, sec_vertices)[3] ^= 0x10;
        expect_status(&c, NPSOFF_LOAD_BAD_CRC, "vertices");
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

    /* BAD_LENGTH: a count that disagrees with the length; a string table count. */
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
        blob_free(&c);
    }

    /* BAD_STRING: a name past the table; a table that does not start with NUL. */
    {
        blob c = copy_of(&good);
        uint32_t nstr = (uint32_t)rd64(entry(&c, NPSOFF_OFFB_SEC_STRINGS) + NPSOFF_OFFB_E_LENGTH);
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

    /* BAD_INDEX: a corner one past the last vertex; a polygon range past the corners. */
    {
        blob c = copy_of(&good);
        wr32(section_data(&c, NPSOFF_OFFB_SEC_CORNERS) + 4, (uint32_t)ir->nvertices);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_INDEX, "corners");
        assert_int_equal(load_blob(&c, &back, &err), NPSOFF_LOAD_BAD_INDEX);
        assert_int_equal(err.offset, rd64(entry(&c, NPSOFF_OFFB_SEC_CORNERS) + NPSOFF_OFFB_E_OFFSET) + 4);
        memcpy(c.p, good.p, good.n);
        unsigned char *poly = section_data(&c, NPSOFF_OFFB_SEC_POLYGONS);
        wr32(poly, UINT32_MAX); /* first + count overflows 32 bits */
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_INDEX, "polygons");
        /* A string problem outranks an index problem found earlier in the file. */
        uint32_t nstr = (uint32_t)rd64(entry(&c, NPSOFF_OFFB_SEC_STRINGS) + NPSOFF_OFFB_E_LENGTH);
        wr32(section_data(&c, NPSOFF_OFFB_SEC_MESHES), nstr + 5);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_STRING, "meshes");
        blob_free(&c);
    }

    /* BAD_VALUE: a NaN vertex; an infinite one; an unknown force type; a reserved bit. */
    {
        blob c = copy_of(&good);
        wr64(section_data(&c, sec_vertices) + 8, 0x7FF8000000000000ull);
        fix_crcs(&c);
        expect_status(&c, NPSOFF_LOAD_BAD_VALUE, "vertices");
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
    const char *name = ir->forces[0].name;
    ir->forces[0].name = NULL;
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_ERR_INVALID);
    ir->forces[0].name = name;
    assert_int_equal(npsoff_write_binary(NULL, NULL, &data, &size, NULL, NULL), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(npsoff_write_binary(ir, NULL, &data, &size, NULL, NULL), NPSOFF_OK);
    npsoff_free(data);
    npsoff_ir_free(ir);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_examples_round_trip),
        cmocka_unit_test(test_layout),
        cmocka_unit_test(test_compact),
        cmocka_unit_test(test_unknown_sections),
        cmocka_unit_test(test_every_status),
        cmocka_unit_test(test_writer_refuses_bad_ir),
    };
    return cmocka_run_group_tests_name("binary", tests, setup, teardown);
}
