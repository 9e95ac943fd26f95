/* gltf.c - an object as glTF 2.0 or GLB, written by offc (docs/interop.md): every polygon
 * (primitives as their tessellation) as flat-shaded triangles, one primitive per material;
 * lines as LINES primitives; materials as metallic-roughness with the exact NPSOFF terms in
 * extras; the physics in KHR_physics_rigid_bodies and KHR_implicit_shapes, used but never
 * required.  The JSON is made with jansson; the same object gives the same bytes. */
#include <jansson.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "export_internal.h"

typedef struct bin {
    unsigned char *d;
    size_t n, cap;
    bool nomem;
} bin;

static size_t bin_put(bin *b, const void *p, size_t len) {
    size_t at = b->n;
    if (b->nomem) return at;
    if (b->n + len > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->n + len)
            cap *= 2;
        unsigned char *d = realloc(b->d, cap);
        if (!d) {
            b->nomem = true;
            return at;
        }
        b->d = d;
        b->cap = cap;
    }
    memcpy(b->d + b->n, p, len);
    b->n += len;
    return at;
}

static json_t *jvec(const double *v, size_t k) {
    json_t *a = json_array();
    for (size_t i = 0; i < k; i++)
        json_array_append_new(a, json_real(v[i] == 0 ? 0.0 : v[i]));
    return a;
}

static json_t *jvecf(const float *v, size_t k) {
    json_t *a = json_array();
    for (size_t i = 0; i < k; i++)
        json_array_append_new(a, json_real(v[i] == 0 ? 0.0 : (double)v[i]));
    return a;
}

typedef struct writer {
    const npsoff_ir *ir;
    const frame *f;
    bin b;
    json_t *views, *accessors;
} writer;

/* A bufferView and an accessor over float vec3s; min and max with `bounds`. */
static size_t add_vec3(writer *w, const float *v, size_t count, bool bounds) {
    size_t off = bin_put(&w->b, v, count * 3 * sizeof(float));
    json_t *view = json_pack("{s:i,s:I,s:I,s:i}", "buffer", 0, "byteOffset", (json_int_t)off, "byteLength",
                             (json_int_t)(count * 3 * sizeof(float)), "target", 34962);
    json_array_append_new(w->views, view);
    json_t *acc = json_pack("{s:I,s:i,s:I,s:s}", "bufferView", (json_int_t)(json_array_size(w->views) - 1),
                            "componentType", 5126, "count", (json_int_t)count, "type", "VEC3");
    if (bounds) {
        float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (size_t i = 0; i < count; i++)
            for (int j = 0; j < 3; j++) {
                if (v[3 * i + (size_t)j] < lo[j]) lo[j] = v[3 * i + (size_t)j];
                if (v[3 * i + (size_t)j] > hi[j]) hi[j] = v[3 * i + (size_t)j];
            }
        json_object_set_new(acc, "min", jvecf(lo, 3));
        json_object_set_new(acc, "max", jvecf(hi, 3));
    }
    json_array_append_new(w->accessors, acc);
    return json_array_size(w->accessors) - 1;
}

static void to_float(const frame *f, const double p[3], bool point, float out[3]) {
    double q[3];
    if (point)
        frame_point_out(f, p, q);
    else
        frame_dir_out(f, p, q);
    for (int i = 0; i < 3; i++)
        out[i] = (float)q[i];
}

/* The triangles of the polygons of one material (m: an index, or NPSOFF_NONE). */
static json_t *triangles(writer *w, uint32_t m, bool *nomem) {
    const npsoff_ir *ir = w->ir;
    size_t count = 0;
    for (size_t p = 0; p < ir->npolygons; p++)
        if (ir->polygons[p].material == m && ir->polygons[p].count >= 3)
            count += 3 * (ir->polygons[p].count - 2);
    if (count == 0) return NULL;
    float *pos = malloc(count * 3 * sizeof(float)), *nor = malloc(count * 3 * sizeof(float));
    if (!pos || !nor) {
        free(pos);
        free(nor);
        *nomem = true;
        return NULL;
    }
    size_t k = 0;
    for (size_t p = 0; p < ir->npolygons; p++) {
        const npsoff_polygon *poly = &ir->polygons[p];
        if (poly->material != m || poly->count < 3) continue;
        float n[3];
        to_float(w->f, poly->normal, false, n);
        for (uint32_t i = 1; i + 1 < poly->count; i++) {
            uint32_t c[3] = {ir->corners[poly->first], ir->corners[poly->first + i],
                             ir->corners[poly->first + i + 1]};
            for (int j = 0; j < 3; j++) {
                to_float(w->f, ir->vertices[c[j]], true, &pos[3 * k]);
                memcpy(&nor[3 * k], n, sizeof n);
                k++;
            }
        }
    }
    size_t a = add_vec3(w, pos, count, true), b = add_vec3(w, nor, count, false);
    free(pos);
    free(nor);
    json_t *prim = json_pack("{s:{s:I,s:I},s:i}", "attributes", "POSITION", (json_int_t)a, "NORMAL",
                             (json_int_t)b, "mode", 4);
    return prim;
}

static json_t *lines(writer *w, uint32_t m, bool *nomem) {
    const npsoff_ir *ir = w->ir;
    size_t count = 0;
    for (size_t l = 0; l < ir->nlines; l++)
        if (ir->lines[l].material == m && ir->lines[l].count >= 2) count += 2 * (ir->lines[l].count - 1);
    if (count == 0) return NULL;
    float *pos = malloc(count * 3 * sizeof(float));
    if (!pos) {
        *nomem = true;
        return NULL;
    }
    size_t k = 0;
    for (size_t l = 0; l < ir->nlines; l++) {
        const npsoff_line *line = &ir->lines[l];
        if (line->material != m || line->count < 2) continue;
        for (uint32_t i = 0; i + 1 < line->count; i++) {
            to_float(w->f, ir->vertices[ir->corners[line->first + i]], true, &pos[3 * k++]);
            to_float(w->f, ir->vertices[ir->corners[line->first + i + 1]], true, &pos[3 * k++]);
        }
    }
    size_t a = add_vec3(w, pos, count, true);
    free(pos);
    return json_pack("{s:{s:I},s:i}", "attributes", "POSITION", (json_int_t)a, "mode", 1);
}

double export_roughness(double shininess) {
    double s = shininess < 0 ? 0 : shininess > 128 ? 128 : shininess;
    return 1 - sqrt(s / 128);
}

static json_t *material(const npsoff_material *m) {
    double base[4] = {m->diffuse[0], m->diffuse[1], m->diffuse[2], m->alpha};
    json_t *pbr = json_pack("{s:o,s:f,s:f}", "baseColorFactor", jvec(base, 4), "metallicFactor", 0.0,
                            "roughnessFactor", export_roughness(m->shininess));
    json_t *mat = json_pack("{s:s,s:o}", "name", m->name, "pbrMetallicRoughness", pbr);
    if (m->emission[0] != 0 || m->emission[1] != 0 || m->emission[2] != 0)
        json_object_set_new(mat, "emissiveFactor", jvec(m->emission, 3));
    if (m->alpha < 1) json_object_set_new(mat, "alphaMode", json_string("BLEND"));
    json_t *npsoff = json_pack("{s:o,s:o,s:o,s:o,s:f,s:f}", "emission", jvec(m->emission, 3), "ambient",
                               jvec(m->ambient, 3), "diffuse", jvec(m->diffuse, 3), "specular",
                               jvec(m->specular, 3), "shininess", m->shininess, "alpha", m->alpha);
    json_object_set_new(mat, "extras", json_pack("{s:o}", "npsoff", npsoff));
    return mat;
}

static void base64(const unsigned char *d, size_t n, char *out) {
    static const char t[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    size_t o = 0;
    for (size_t i = 0; i < n; i += 3) {
        uint32_t v =
            (uint32_t)d[i] << 16 | (i + 1 < n ? (uint32_t)d[i + 1] << 8 : 0) | (i + 2 < n ? d[i + 2] : 0);
        out[o++] = t[v >> 18 & 63];
        out[o++] = t[v >> 12 & 63];
        out[o++] = i + 1 < n ? t[v >> 6 & 63] : '=';
        out[o++] = i + 2 < n ? t[v & 63] : '=';
    }
    out[o] = '\0';
}

/* The body: mass, centre of mass, principal inertia and its orientation, velocities (node
 * space: NPSOFF's object frame), and the bounding box (or sphere) as the collider. */
static void physics(json_t *root, json_t *node, json_t *nodes, const npsoff_ir *ir, const frame *f,
                    const char *name) {
    const npsoff_physics *p = &ir->physics;
    double com[3], lin[3], ang[3], s = f->factor * f->factor;
    frame_point_out(f, p->center_of_mass, com);
    frame_point_out(f, p->linear, lin);
    frame_dir_out(f, p->angular, ang);
    double ig[3][3], d[3], v[3][3], q[4];
    frame_conjugate_t(f->m, p->inertia, ig);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            ig[i][j] /= s;
    frame_eigen(FRAME_C3(ig), d, v);
    frame_matrix_to_quat(FRAME_C3(v), q);
    json_t *motion = json_pack("{s:f,s:o,s:o,s:o,s:o,s:o}", "mass", p->mass, "centerOfMass", jvec(com, 3),
                               "inertiaDiagonal", jvec(d, 3), "inertiaOrientation", jvec(q, 4),
                               "linearVelocity", jvec(lin, 3), "angularVelocity", jvec(ang, 3));
    json_object_set_new(node, "extensions",
                        json_pack("{s:{s:o}}", "KHR_physics_rigid_bodies", "motion", motion));
    /* The collider: the axis-aligned bounding box about its centre, on a child node. */
    double size_n[3], centre_n[3], centre[3], size[3];
    for (int i = 0; i < 3; i++) {
        size_n[i] = p->box_max[i] - p->box_min[i];
        centre_n[i] = (p->box_max[i] + p->box_min[i]) / 2;
    }
    frame_point_out(f, centre_n, centre);
    frame_dir_out(f, size_n, size);
    json_t *shape;
    bool flat = false;
    for (int i = 0; i < 3; i++) {
        size[i] = fabs(size[i]) / f->factor;
        if (!(size[i] > 0)) flat = true;
    }
    if (flat) {
        frame_point_out(f, p->sphere_center, centre);
        shape =
            json_pack("{s:s,s:{s:f}}", "type", "sphere", "sphere", "radius", p->sphere_radius / f->factor);
    } else {
        shape = json_pack("{s:s,s:{s:o}}", "type", "box", "box", "size", jvec(size, 3));
    }
    char cname[300];
    snprintf(cname, sizeof cname, "%s collider", name);
    json_t *collider = json_pack("{s:s,s:o,s:{s:{s:{s:{s:i},s:i}}}}", "name", cname, "translation",
                                 jvec(centre, 3), "extensions", "KHR_physics_rigid_bodies", "collider",
                                 "geometry", "shape", 0, "physicsMaterial", 0);
    json_array_append_new(nodes, collider);
    json_object_set_new(node, "children", json_pack("[i]", 1));
    json_t *ext = json_pack("{s:{s:[o]},s:{s:[{s:f}]}}", "KHR_implicit_shapes", "shapes", shape,
                            "KHR_physics_rigid_bodies", "physicsMaterials", "restitution", p->elasticity);
    json_object_set_new(root, "extensions", ext);
    json_object_set_new(root, "extensionsUsed",
                        json_pack("[s,s]", "KHR_implicit_shapes", "KHR_physics_rigid_bodies"));
}

npsoff_status export_gltf(const npsoff_ir *ir, const npsoff_export_options *o, const frame *f,
                          const char *name, bool glb, npsoff_interop_result *r) {
    writer w = {ir, f, {0}, json_array(), json_array()};
    json_t *root = json_object();
    json_object_set_new(root, "asset",
                        json_pack("{s:s,s:s}", "generator", "offc " NPSOFF_VERSION_STRING, "version", "2.0"));
    json_t *prims = json_array(), *mats = json_array();
    bool nomem = false;
    /* Materials in the IR's order; polygons drawn before any setmaterial get NPSOFF's default. */
    for (size_t m = 0; m <= ir->nmaterials && !nomem; m++) {
        uint32_t mi = m < ir->nmaterials ? (uint32_t)m : NPSOFF_NONE;
        json_t *t = triangles(&w, mi, &nomem), *l = lines(&w, mi, &nomem);
        if (!t && !l) continue;
        if (mi == NPSOFF_NONE) {
            npsoff_material def = {"default", {0, 0, 0}, {0.2, 0.2, 0.2}, {0.8, 0.8, 0.8}, {0, 0, 0}, 0, 1};
            json_array_append_new(mats, material(&def));
        } else {
            json_array_append_new(mats, material(&ir->materials[mi]));
        }
        json_int_t mindex = (json_int_t)json_array_size(mats) - 1;
        if (t) {
            json_object_set_new(t, "material", json_integer(mindex));
            json_array_append_new(prims, t);
        }
        if (l) {
            json_object_set_new(l, "material", json_integer(mindex));
            json_array_append_new(prims, l);
        }
    }
    json_t *node = json_pack("{s:s}", "name", name);
    double loc[3], rg[3][3], rn[3][3], q[4];
    frame_point_out(f, ir->physics.location, loc);
    frame_euler_to_matrix(ir->physics.orientation, rn);
    frame_conjugate_t(f->m, FRAME_C3(rn), rg);
    frame_matrix_to_quat(FRAME_C3(rg), q);
    if (loc[0] != 0 || loc[1] != 0 || loc[2] != 0) json_object_set_new(node, "translation", jvec(loc, 3));
    if (q[0] != 0 || q[1] != 0 || q[2] != 0) json_object_set_new(node, "rotation", jvec(q, 4));
    if (json_array_size(prims)) {
        json_object_set_new(node, "mesh", json_integer(0));
        json_object_set_new(root, "meshes", json_pack("[{s:s,s:o}]", "name", name, "primitives", prims));
    } else {
        json_decref(prims);
    }
    if (json_array_size(mats))
        json_object_set_new(root, "materials", mats);
    else
        json_decref(mats);
    json_t *nodes = json_array();
    json_array_append_new(nodes, node);
    if (!o->no_physics) physics(root, node, nodes, ir, f, name);
    json_object_set_new(root, "scene", json_integer(0));
    json_object_set_new(root, "scenes", json_pack("[{s:[i]}]", "nodes", 0));
    json_object_set_new(root, "nodes", nodes);
    if (w.b.n) {
        json_t *buffer = json_pack("{s:I}", "byteLength", (json_int_t)w.b.n);
        if (!glb) {
            static const char prefix[] = "data:application/octet-stream;base64,";
            char *uri = malloc(sizeof prefix + (w.b.n + 2) / 3 * 4 + 1);
            if (uri) {
                memcpy(uri, prefix, sizeof prefix - 1);
                base64(w.b.d, w.b.n, uri + sizeof prefix - 1);
                json_object_set_new(buffer, "uri", json_string(uri));
                free(uri);
            } else {
                nomem = true;
            }
        }
        json_object_set_new(root, "buffers", json_pack("[o]", buffer));
        json_object_set_new(root, "bufferViews", w.views);
        json_object_set_new(root, "accessors", w.accessors);
    } else {
        json_decref(w.views);
        json_decref(w.accessors);
    }
    char *text = nomem || w.b.nomem ? NULL : json_dumps(root, JSON_COMPACT | JSON_REAL_PRECISION(17));
    json_decref(root);
    if (!text) {
        free(w.b.d);
        snprintf(r->error, sizeof r->error, "out of memory");
        return NPSOFF_ERR_NOMEM;
    }
    size_t jlen = strlen(text);
    if (!glb) {
        r->data = text;
        r->size = jlen;
        free(w.b.d);
        return NPSOFF_OK;
    }
    size_t jpad = (jlen + 3) & ~(size_t)3, bpad = (w.b.n + 3) & ~(size_t)3;
    size_t total = 12 + 8 + jpad + (w.b.n ? 8 + bpad : 0);
    unsigned char *out = total <= UINT32_MAX ? calloc(1, total) : NULL;
    if (!out) {
        free(text);
        free(w.b.d);
        snprintf(r->error, sizeof r->error,
                 total > UINT32_MAX ? "the object is too large for a GLB (4 GiB)" : "out of memory");
        return total > UINT32_MAX ? NPSOFF_ERR_LIMIT : NPSOFF_ERR_NOMEM;
    }
    uint32_t hdr[5] = {0x46546C67u, 2, (uint32_t)total, (uint32_t)jpad, 0x4E4F534Au};
    for (int i = 0; i < 5; i++)
        for (int b = 0; b < 4; b++)
            out[4 * i + b] = (unsigned char)(hdr[i] >> (8 * b));
    memcpy(out + 20, text, jlen);
    memset(out + 20 + jlen, ' ', jpad - jlen);
    if (w.b.n) {
        uint32_t bh[2] = {(uint32_t)bpad, 0x004E4942u};
        size_t at = 20 + jpad;
        for (int i = 0; i < 2; i++)
            for (int b = 0; b < 4; b++)
                out[at + 4 * (size_t)i + (size_t)b] = (unsigned char)(bh[i] >> (8 * b));
        memcpy(out + at + 8, w.b.d, w.b.n);
    }
    free(text);
    free(w.b.d);
    r->data = out;
    r->size = total;
    return NPSOFF_OK;
}
