/* offb.h - the layout of the .offb binary format, version 2 (formats/offb.md): the one
 * contract between the compiler's writer and the runtime's loader.  Constants only; the
 * records are described byte by byte here and in the specification.  Records with a fixed
 * layout are decoded field by field; the geometry arrays and run tables are little-endian
 * arrays of u32 and f64 that a little-endian reader uses where they lie. */
#ifndef NPSOFF_OFFB_H
#define NPSOFF_OFFB_H

#ifdef __cplusplus
extern "C" {
#endif

/* The signature, PNG's idea: 0x89 catches 7-bit channels, "OFB" is for people reading a hex
 * dump, CR LF catches CRLF->LF translation, 0x1A stops DOS `type`, the last LF catches
 * LF->CRLF translation. */
#define NPSOFF_OFFB_SIGNATURE "\x89OFB\r\n\x1a\n"
#define NPSOFF_OFFB_SIGNATURE_SIZE 8

/* Version 2 stores the geometry lean (runs, normal exceptions); version 1 files are no longer
 * read (formats/offb.md, section 12). */
#define NPSOFF_OFFB_MAJOR 2u
/* The highest minor version this writer writes: 3 when the collision shape was computed, else
 * 2 with a contact section, else 1 with a dis section, else 0 (the lowest that describes the
 * file). */
#define NPSOFF_OFFB_MINOR 3u

/* A binary64 with bytes that any byte swap or non-IEEE layout changes (Lua's choice):
 * little-endian bytes 00 00 00 00 00 28 77 40. */
#define NPSOFF_OFFB_CHECK_VALUE 370.5
#define NPSOFF_OFFB_CHECK_BITS 0x4077280000000000ull

/* ---- header: 40 bytes at offset 0 (all little-endian) ----
 *   0  u8[8] signature
 *   8  u16   major version
 *  10  u16   minor version
 *  12  u32   file flags (NPSOFF_OFFB_FILE_*)
 *  16  u64   file length
 *  24  f64   float check value (370.5)
 *  32  u32   section count
 *  36  u32   CRC-32 of the header and section table, this field taken as zero */
#define NPSOFF_OFFB_HEADER_SIZE 40u
#define NPSOFF_OFFB_H_MAJOR 8u
#define NPSOFF_OFFB_H_MINOR 10u
#define NPSOFF_OFFB_H_FLAGS 12u
#define NPSOFF_OFFB_H_LENGTH 16u
#define NPSOFF_OFFB_H_CHECK 24u
#define NPSOFF_OFFB_H_NSECTIONS 32u
#define NPSOFF_OFFB_H_CRC 36u

#define NPSOFF_OFFB_FILE_COMPACT 0x00000001u /* some section uses its compact encoding */
/* Version 2.3: the collision shape was left out of the text, so it is the bounding volume the
 * compiler chose (the contact section's shape, or none without the section).  In the bits
 * 16-31 that a reader of an earlier minor version ignores: it sees the shape as given. */
#define NPSOFF_OFFB_FILE_SHAPE_COMPUTED 0x00010000u
#define NPSOFF_OFFB_FILE_RESERVED 0x0000FFFEu /* must be zero; bits 16-31 are ignored */

/* ---- section table: 32 bytes per entry, right after the header ----
 *   0  u32 type (NPSOFF_OFFB_SEC_*)
 *   4  u32 flags (NPSOFF_OFFB_SF_*)
 *   8  u64 offset (a multiple of NPSOFF_OFFB_ALIGN)
 *  16  u64 length
 *  24  u32 CRC-32 (zlib) of the section's bytes
 *  28  u32 element count */
#define NPSOFF_OFFB_ENTRY_SIZE 32u
#define NPSOFF_OFFB_E_TYPE 0u
#define NPSOFF_OFFB_E_FLAGS 4u
#define NPSOFF_OFFB_E_OFFSET 8u
#define NPSOFF_OFFB_E_LENGTH 16u
#define NPSOFF_OFFB_E_CRC 24u
#define NPSOFF_OFFB_E_COUNT 28u

#define NPSOFF_OFFB_SF_CRITICAL 0x1u /* a reader that does not know the type must reject */
#define NPSOFF_OFFB_SF_COMPACT 0x2u  /* vertices and normals only: the compact encoding */

/* Sections start on this boundary (padding zero), so a mapped file's arrays are aligned for
 * any element type and on a cache line. */
#define NPSOFF_OFFB_ALIGN 64u

#define NPSOFF_OFFB_NONE 0xFFFFFFFFu /* an absent index, as NPSOFF_NONE */

/* The sections, in the order a version 2.0 writer puts them in the file:
 * X(ID, type id, "name", record size, compact record size or 0, critical).
 * Record size 0 marks the string table (a byte array).  Type ids are stable: never reuse one.
 * Ids 3 (physics), 11 (mappings) and 14 (polygons) were version 1's and are retired.
 * Layouts (byte offsets within a record; str = u32 string-table offset, 0 = absent, which
 * only the physics name and source, mesh and primitive names and unit words (empty) may be;
 * f64* = may be +-infinity, every other float must be finite):
 *   units       0 str length, 4 str force, 8 str mass, 12 str angle, 16 str time,
 *               20 u32 flags (bit 0 declared), 24..63 f64 x5 factors to SI            (64)
 *   physics     0 str name, 4 str source path, 8 u32 computed, 12 u32 flags (bit 0 closed),
 *               16 f64x3 location, 40 f64*x3 location_lower, 64 f64*x3 location_upper,
 *               88/112/136 orientation and bounds, 160/184/208 linear, 232/256/280 angular,
 *               304 mass, 312 density, 320 f64x3 center_of_mass, 344 f64x9 inertia,
 *               416 elasticity, 424 volume, 432 surface_area, 440 f64x3 sphere_center,
 *               464 sphere_radius, 472 f64x3 box_min, 496 f64x3 box_max, 520 bv_longitude,
 *               528 bv_vertical, 536 bv_latitude, 544 f64x3 viewpoint,
 *               568 bend_stiffness, 576 bend_damping                               (584)
 *   forces      0 str name, 4 u32 type, 8 u32 flags (bit 0 asleep), 12 reserved,
 *               16 f64x3 origin, 40 f64*x3 origin_low, 64 f64*x3 origin_high,
 *               88 f64x3 direction, 112 magnitude, 120 f64* magnitude_low,
 *               128 f64* magnitude_high, 136 duration                              (144)
 *   global      0 str name, 4 u32 type, 8 u32 flags (bit 0 asleep), 12 reserved,
 *               16 f64x3 direction, 40 magnitude, 48 acceleration, 56 linear_drag,
 *               64 quadratic_drag                                                   (72)
 *   materials   0 str name, 4 reserved, 8 emission, 32 ambient, 56 diffuse, 80 specular
 *               (f64x3 each), 104 shininess, 112 alpha                              (120)
 *   lights      0 str name, 4 reserved, 8 f64x3 color, 32 f64x3 ambient, 56 f64x4
 *               position, 88 f64x3 spot_direction, 112 spot_exponent, 120 spot_cutoff (128)
 *   lmodels     0 str name, 4 u32 flags (bit 0 local viewer, bit 1 two-sided),
 *               8 f64x3 ambient, 32 f64x3 attenuation                               (56)
 *   textures    0 str name, 4 str file                                              (8)
 *   controls    0 str name, 4 reserved, 8 f64x3 translation, 32/56 f64*x3 its bounds,
 *               80 f64x3 rotation, 104/128 f64*x3 its bounds                        (152)
 *   mappings    0 str name, 4 u32 control, 8 u32 force, 12 u32 key_axis, 16/88/160/232
 *               f64x9 rot_to_force_origin, rot_to_force_vector, trans_to_force_origin,
 *               trans_to_force_vector, 304 u32 first_key, 308 u32 nkeys             (312)
 *   mapping_keys 0 f64 value, 8 f64x3 origin, 32 f64x3 vector                        (56)
 *   vertices    f64x3 (compact: f32x3)                                              (24 / 12)
 *   corners     u32 vertex index                                                    (4)
 *   polygons    0 u32 npolygons, 4 reserved                                         (8)
 *   corner_runs 0 u32 first_polygon, 4 npolygons, 8 first_corner, 12 corners each   (16)
 *   corner_offsets u32: polygon i has corners offsets[i] .. offsets[i+1] - 1        (4)
 *   attribute_runs 0 u32 first_polygon, 4 npolygons, 8 material, 12 texture, 16 light,
 *               20 lmodel, 24 source, 28 group, 32 f64* break, 40 f64* bend         (48)
 *   normal_runs 0 u32 first_polygon, 4 npolygons, 8 first (into normals or packed_normals),
 *               12 kind (0 exact, 1 packed)                                         (16)
 *   normals     f64x3 (compact: i16x2 octahedral)                                   (24 / 4)
 *   packed_normals f64x2: the two smaller components                                (16)
 *   normal_codes u8: bits 0-1 the component left out, bit 2 its sign, bits 3-7 the
 *               correction in units in the last place (5-bit two's complement)      (1)
 *   lines       0 u32 first, 4 count, 8 material, 12 line                           (16)
 *   meshes      0 str name, 4 u32 first_polygon, 8 npolygons, 12 reserved           (16)
 *   primitives  0 str name, 4 u32 type, 8 quality, 12 material, 16 texture,
 *               20 first_polygon, 24 npolygons, 28 reserved, 32 radius, 40 height,
 *               48 f64x3 size, 72 f64x3 center, 96 f64x3 axis, 120 f64x3 orientation,
 *               144 f64* break, 152 f64* bend                                       (160)
 *   line_runs   0 u32 first_polygon, 4 npolygons, 8 base, 12 step: polygon
 *               first_polygon + j came from source line base + j * step; not critical (16)
 *   dis         0 u8 kind, 1 u8 domain, 2 u16 country, 4 u8 category, 5 subcategory,
 *               6 specific, 7 extra, 8 reserved x8: the DIS entity type; version 2.1, not
 *               critical, written (count 1) only when the type is not all 0        (16)
 *   contact     0 u8 collision shape (npsoff_shape_type), 1 u8 flags (CONTACT_*),
 *               2 reserved x6, 8 f64 friction: the collision (formats/offb.md 7.17);
 *               version 2.2, not critical, written (count 1) only when the object's
 *               collision is not the default (no shape, default friction, moving) (16) */
#define NPSOFF_OFFB_SECTIONS(X)                                                                              \
    X(STRINGS, 1, "strings", 0, 0, 1)                                                                        \
    X(UNITS, 2, "units", 64, 0, 1)                                                                           \
    X(PHYSICS, 18, "physics", 584, 0, 1)                                                                     \
    X(FORCES, 4, "forces", 144, 0, 1)                                                                        \
    X(GLOBAL_FORCES, 5, "global_forces", 72, 0, 1)                                                           \
    X(MATERIALS, 6, "materials", 120, 0, 1)                                                                  \
    X(LIGHTS, 7, "lights", 128, 0, 1)                                                                        \
    X(LMODELS, 8, "lmodels", 56, 0, 1)                                                                       \
    X(TEXTURES, 9, "textures", 8, 0, 1)                                                                      \
    X(CONTROLS, 10, "controls", 152, 0, 1)                                                                   \
    X(MAPPINGS, 19, "mappings", 312, 0, 1)                                                                   \
    X(MAPPING_KEYS, 20, "mapping_keys", 56, 0, 1)                                                            \
    X(VERTICES, 12, "vertices", 24, 12, 1)                                                                   \
    X(CORNERS, 13, "corners", 4, 0, 1)                                                                       \
    X(POLYGONS, 21, "polygons", 8, 0, 1)                                                                     \
    X(CORNER_RUNS, 22, "corner_runs", 16, 0, 1)                                                              \
    X(CORNER_OFFSETS, 23, "corner_offsets", 4, 0, 1)                                                         \
    X(ATTRIBUTE_RUNS, 24, "attribute_runs", 48, 0, 1)                                                        \
    X(NORMAL_RUNS, 25, "normal_runs", 16, 0, 1)                                                              \
    X(NORMALS, 26, "normals", 24, 4, 1)                                                                      \
    X(PACKED_NORMALS, 27, "packed_normals", 16, 0, 1)                                                        \
    X(NORMAL_CODES, 28, "normal_codes", 1, 0, 1)                                                             \
    X(LINES, 15, "lines", 16, 0, 1)                                                                          \
    X(MESHES, 16, "meshes", 16, 0, 1)                                                                        \
    X(PRIMITIVES, 17, "primitives", 160, 0, 1)                                                               \
    X(LINE_RUNS, 29, "line_runs", 16, 0, 0)                                                                  \
    X(DIS, 30, "dis", 16, 0, 0)                                                                              \
    X(CONTACT, 31, "contact", 16, 0, 0)

enum npsoff_offb_section {
#define NPSOFF_OFFB_X_ID(id, value, name, size, csize, critical) NPSOFF_OFFB_SEC_##id = value,
    NPSOFF_OFFB_SECTIONS(NPSOFF_OFFB_X_ID)
#undef NPSOFF_OFFB_X_ID
        NPSOFF_OFFB_SEC_LAST = 31, /* the highest type id version 2.2 defines */
    NPSOFF_OFFB_SEC_COUNT = 28     /* how many it defines (ids 3, 11, 14 are retired) */
};

/* Record sizes, for code that needs a constant expression. */
enum npsoff_offb_record_size {
#define NPSOFF_OFFB_X_SIZE(id, value, name, size, csize, critical) NPSOFF_OFFB_SIZE_##id = size,
    NPSOFF_OFFB_SECTIONS(NPSOFF_OFFB_X_SIZE)
#undef NPSOFF_OFFB_X_SIZE
        NPSOFF_OFFB_SIZE_VERTICES_COMPACT = 12,
    NPSOFF_OFFB_SIZE_NORMALS_COMPACT = 4
};

/* Bits in the records' flag words. */
#define NPSOFF_OFFB_UNITS_DECLARED 0x1u
#define NPSOFF_OFFB_PHYSICS_CLOSED 0x1u
#define NPSOFF_OFFB_FORCE_ASLEEP 0x1u
#define NPSOFF_OFFB_LMODEL_LOCAL_VIEWER 0x1u
#define NPSOFF_OFFB_LMODEL_TWO_SIDE 0x2u
#define NPSOFF_OFFB_COMPUTED_KNOWN 0x3FFu /* npsoff_computed bits version 2.0 defines */
/* The contact record's flags (version 2.2).  Without the section an object has no shape, the
 * default friction (marked computed), and is not static. */
#define NPSOFF_OFFB_CONTACT_STATIC 0x1u
#define NPSOFF_OFFB_CONTACT_FRICTION_COMPUTED 0x2u
#define NPSOFF_OFFB_CONTACT_KNOWN 0x3u
#define NPSOFF_OFFB_KEY_AXIS_LAST 6u /* npsoff_key_axis: 0 none .. 6 translation z */

/* normal_runs kinds. */
#define NPSOFF_OFFB_NORMAL_EXACT 0u  /* f64x3 in `normals` (octahedral there when compact) */
#define NPSOFF_OFFB_NORMAL_PACKED 1u /* f64x2 in `packed_normals` + a byte in `normal_codes` */

/* Compact normals: octahedral, two snorm16 in -32767..32767; this pair is the zero normal.
 * The encoding moves a normal by less than NPSOFF_OFFB_OCT_MAX_ERROR radians. */
#define NPSOFF_OFFB_OCT_SCALE 32767
#define NPSOFF_OFFB_OCT_ZERO (-32768)
#define NPSOFF_OFFB_OCT_MAX_ERROR 5e-5

/* The longest unit word (npsoff_units keeps 64 bytes with the NUL). */
#define NPSOFF_OFFB_UNIT_WORD_MAX 63u

#ifdef __cplusplus
}
#endif
#endif
