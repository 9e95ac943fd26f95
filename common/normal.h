/* normal.h - the polygon normal the binary format defines (formats/offb.md, section 8), and the
 * two stored forms of a normal that is not that one.  Shared by the compiler (which gives every
 * polygon without a stated normal exactly this one), the binary writer (which stores a normal
 * only where it differs) and the runtime's loader (which computes the rest), so the three
 * agree bit for bit.  The arithmetic is plain binary64, one rounding per operation, in the
 * order the specification writes: this file is compiled without contraction into fused
 * multiply-adds (-ffp-contract=off, and the pragma for compilers that honour it). */
#ifndef OFFC_NORMAL_H
#define OFFC_NORMAL_H

#include <stdbool.h>
#include <stdint.h>

/* Newell's method over the polygon whose `count` corners are corners[0 .. count-1], indices
 * into verts; the sum normalised.  A polygon whose sum has no finite, positive length
 * (degenerate, fewer than three corners, or coordinates so large that the squares overflow)
 * gets the zero normal, never a NaN. */
void common_newell_normal(const double (*verts)[3], const uint32_t *corners, uint32_t count, double out[3]);
/* The same on binary32 vertices (a compact file's), each coordinate widened exactly first. */
void common_newell_normal_f32(const float (*verts)[3], const uint32_t *corners, uint32_t count,
                              double out[3]);

/* The packed form of a normal: the two components other than the one of largest magnitude
 * (k, the first on ties), in the order k+1, k+2 (mod 3), and a code byte: k in bits 0-1, the
 * sign of component k in bit 2, and in bits 3-7 (two's complement) how many units in the last
 * place component k lies above sqrt(1 - a^2 - b^2).  common_normal_pack fails (false) for a
 * normal this cannot reproduce bit for bit: a zero or non-finite one, or one too far from unit
 * length. */
bool common_normal_pack(const double n[3], double ab[2], uint8_t *code);
/* Any two finite a, b and any code with k below 3 give a finite normal. */
void common_normal_unpack(const double ab[2], uint8_t code, double out[3]);

/* Octahedral compact normals (formats/offb.md, section 9): the pair's decoded direction, unit
 * length; the pair (-32768, -32768) is the zero normal. */
void common_oct_decode(int qu, int qv, double out[3]);

#endif
