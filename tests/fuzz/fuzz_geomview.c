/* fuzz_geomview.c - libFuzzer target for the front end's Geomview OFF reader
 * (grammar/geomview.c), the one `offc import` uses for OFF, COFF, NOFF, 4OFF...  Only the
 * reader is instrumented (see the Makefile).  Besides any crash, leak or sanitizer report,
 * these are bugs:
 *   - a status other than OK, INVALID, LIMIT or NOMEM, or an INVALID without a reason;
 *   - an accepted mesh with a face index that is not a vertex, face offsets that run
 *     backwards, a vertex that is not finite, or a colour outside [0, 1];
 *   - geomview_is and geomview_read disagreeing about whether the bytes are OFF at all. */
#include <math.h>
#include <string.h>

#include "fuzz_util.h"
#include "geomview.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    geomview_mesh m;
    char why[512];
    uint32_t line = 0;
    npsoff_status st = geomview_read(data, size, &m, why, sizeof why, &line);
    EXPECT(st == NPSOFF_OK || st == NPSOFF_ERR_INVALID || st == NPSOFF_ERR_LIMIT || st == NPSOFF_ERR_NOMEM);
    if (st == NPSOFF_ERR_INVALID) EXPECT(why[0] != '\0');
    if (st == NPSOFF_OK) {
        EXPECT(geomview_is(data, size));
        EXPECT(m.nfaces > 0 && m.start[0] == 0);
        for (uint32_t v = 0; v < m.nvertices; v++)
            for (int j = 0; j < 3; j++)
                EXPECT(isfinite(m.xyz[3 * (size_t)v + (size_t)j]));
        for (uint32_t f = 0; f < m.nfaces; f++) {
            EXPECT(m.start[f + 1] > m.start[f]);
            for (uint32_t i = m.start[f]; i < m.start[f + 1]; i++)
                EXPECT(m.idx[i] < m.nvertices);
        }
        for (size_t i = 0; m.vertex_rgba && i < 4 * (size_t)m.nvertices; i++)
            EXPECT(m.vertex_rgba[i] >= 0 && m.vertex_rgba[i] <= 1);
        for (size_t i = 0; m.face_rgba && i < 4 * (size_t)m.nfaces; i++)
            EXPECT(m.face_rgba[i] >= 0 && m.face_rgba[i] <= 1);
    }
    geomview_free(&m);
    return 0;
}
