/* offb.h - the layout of the .offb binary format (formats/offb.md): the one contract between
 * the compiler's writer and the runtime's loader.  Constants only; the records are described
 * byte by byte here and in the specification, and are never C structs (their padding, bools
 * and enum sizes are the compiler's choice, the file's layout is not). */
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

#define NPSOFF_OFFB_MAJOR 1u
#define NPSOFF_OFFB_MINOR 0u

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

#define NPSOFF_OFFB_FILE_COMPACT 0x00000001u  /* some section uses its compact encoding */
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
#define NPSOFF_OFFB_SF_COMPACT 0x2u  /* vertices and polygons only: the compact encoding */

/* Sections start on this boundary (padding zero), so a mapped file's arrays are aligned for
 * any element type and on a cache line. */
#define NPSOFF_OFFB_ALIGN 64u

#define NPSOFF_OFFB_NONE 0xFFFFFFFFu /* an absent index, as NPSOFF_NONE */

/* The sections: X(ID, type id, "name", record size, compact record size or 0).  Record
 * size 0 marks the string table (a byte array).  Type ids are stable: never reuse one.
 * Layouts (byte offsets within a record; str = u32 string-table offset, 0 = absent, which
 * only the physics name and source, mesh and primitive names and unit words (empty) may be;
 * f64* = may be +-infinity, every other float must be finite):
 *   units       0 str length, 4 str force, 8 str mass, 12 str angle, 16 str time,
 *               20 u32 flags (bit 0 declared), 24..63 f64 x5 factors to SI
 *   physics     0 str name, 4 str source path, 8 u32 computed, 12 u32 flags (bit 0 closed),
 *               16 f64x3 location, 40 f64*x3 location_lower, 64 f64*x3 location_upper,
 *               88/112/136 orientation and bounds, 160/184/208 linear, 232/256/280 angular,
 *               304 mass, 312 density, 320 f64x3 center_of_mass, 344 f64x9 inertia,
 *               416 elasticity, 424 volume, 432 surface_area, 440 f64x3 sphere_center,
 *               464 sphere_radius, 472 f64x3 box_min, 496 f64x3 box_max, 520 bv_longitude,
 *               528 bv_vertical, 536 bv_latitude, 544 f64x3 viewpoint            (568)
 *   forces      0 str name, 4 u32 type, 8 u32 flags (bit 0 asleep), 12 reserved,
 *               16 f64x3 origin, 40 f64*x3 origin_low, 64 f64*x3 origin_high,
 *               88 f64x3 direction, 112 magnitude, 120 f64* magnitude_low,
 *               128 f64* magnitude_high, 136 duration                           (144)
 *   global      0 str name, 4 u32 type, 8 u32 flags (bit 0 asleep), 12 reserved,
 *               16 f64x3 direction, 40 magnitude, 48 acceleration, 56 linear_drag,
 *               64 quadratic_drag                                                (72)
 *   materials   0 str name, 4 reserved, 8 emission, 32 ambient, 56 diffuse, 80 specular
 *               (f64x3 each), 104 shininess, 112 alpha                           (120)
 *   lights      0 str name, 4 reserved, 8 f64x3 color, 32 f64x3 ambient, 56 f64x4
 *               position, 88 f64x3 spot_direction, 112 spot_exponent, 120 spot_cutoff (128)
 *   lmodels     0 str name, 4 u32 flags (bit 0 local viewer, bit 1 two-sided),
 *               8 f64x3 ambient, 32 f64x3 attenuation                            (56)
 *   textures    0 str name, 4 str file                                           (8)
 *   controls    0 str name, 4 reserved, 8 f64x3 translation, 32/56 f64*x3 its bounds,
 *               80 f64x3 rotation, 104/128 f64*x3 its bounds                     (152)
 *   mappings    0 str name, 4 u32 control, 8 u32 force, 12 reserved, 16/88/160/232 f64x9
 *               rot_to_force_origin, rot_to_force_vector, trans_to_force_origin,
 *               trans_to_force_vector                                            (304)
 *   vertices    f64x3 (compact: f32x3)                                           (24 / 12)
 *   corners     u32 vertex index                                                 (4)
 *   polygons    0 u32 first, 4 count, 8 material, 12 texture, 16 light, 20 lmodel,
 *               24 source, 28 group, 32 line, 36 reserved, 40 f64x3 normal,
 *               64 f64* break, 72 f64* bend                                      (80)
 *               compact: 0..35 the same, 36 i16x2 octahedral normal, 40 f64* break,
 *               48 f64* bend                                                     (56)
 *   lines       0 u32 first, 4 count, 8 material, 12 line                        (16)
 *   meshes      0 str name, 4 u32 first_polygon, 8 npolygons, 12 reserved        (16)
 *   primitives  0 str name, 4 u32 type, 8 quality, 12 material, 16 texture,
 *               20 first_polygon, 24 npolygons, 28 reserved, 32 radius, 40 height,
 *               48 f64x3 size, 72 f64x3 center, 96 f64x3 axis, 120 f64x3 orientation,
 *               144 f64* break, 152 f64* bend                                    (160) */
#define NPSOFF_OFFB_SECTIONS(X)                                                                              \
    X(STRINGS, 1, "strings", 0, 0)                                                                           \
    X(UNITS, 2, "units", 64, 0)                                                                              \
    X(PHYSICS, 3, "physics", 568, 0)                                                                         \
    X(FORCES, 4, "forces", 144, 0)                                                                           \
    X(GLOBAL_FORCES, 5, "global_forces", 72, 0)                                                              \
    X(MATERIALS, 6, "materials", 120, 0)                                                                     \
    X(LIGHTS, 7, "lights", 128, 0)                                                                           \
    X(LMODELS, 8, "lmodels", 56, 0)                                                                          \
    X(TEXTURES, 9, "textures", 8, 0)                                                                         \
    X(CONTROLS, 10, "controls", 152, 0)                                                                      \
    X(MAPPINGS, 11, "mappings", 304, 0)                                                                      \
    X(VERTICES, 12, "vertices", 24, 12)                                                                      \
    X(CORNERS, 13, "corners", 4, 0)                                                                          \
    X(POLYGONS, 14, "polygons", 80, 56)                                                                      \
    X(LINES, 15, "lines", 16, 0)                                                                             \
    X(MESHES, 16, "meshes", 16, 0)                                                                           \
    X(PRIMITIVES, 17, "primitives", 160, 0)

enum npsoff_offb_section {
#define NPSOFF_OFFB_X_ID(id, value, name, size, csize) NPSOFF_OFFB_SEC_##id = value,
    NPSOFF_OFFB_SECTIONS(NPSOFF_OFFB_X_ID)
#undef NPSOFF_OFFB_X_ID
        NPSOFF_OFFB_SEC_LAST = 17 /* the highest type id version 1.0 defines */
};

/* Record sizes, for code that needs a constant expression. */
enum npsoff_offb_record_size {
#define NPSOFF_OFFB_X_SIZE(id, value, name, size, csize) NPSOFF_OFFB_SIZE_##id = size,
    NPSOFF_OFFB_SECTIONS(NPSOFF_OFFB_X_SIZE)
#undef NPSOFF_OFFB_X_SIZE
        NPSOFF_OFFB_SIZE_VERTICES_COMPACT = 12,
    NPSOFF_OFFB_SIZE_POLYGONS_COMPACT = 56
};

/* Bits in the records' flag words. */
#define NPSOFF_OFFB_UNITS_DECLARED 0x1u
#define NPSOFF_OFFB_PHYSICS_CLOSED 0x1u
#define NPSOFF_OFFB_FORCE_ASLEEP 0x1u
#define NPSOFF_OFFB_LMODEL_LOCAL_VIEWER 0x1u
#define NPSOFF_OFFB_LMODEL_TWO_SIDE 0x2u
#define NPSOFF_OFFB_COMPUTED_KNOWN 0xFFu /* npsoff_computed bits version 1.0 defines */

/* Compact normals: octahedral, two snorm16 in -32767..32767; this pair is the zero normal. */
#define NPSOFF_OFFB_OCT_SCALE 32767
#define NPSOFF_OFFB_OCT_ZERO (-32768)

/* The longest unit word (npsoff_units keeps 64 bytes with the NUL). */
#define NPSOFF_OFFB_UNIT_WORD_MAX 63u

#ifdef __cplusplus
}
#endif
#endif
