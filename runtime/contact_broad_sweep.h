/* contact_broad_sweep.h - the broadphase's sweep (contact_broad.c), included once for each
 * instruction set: BNAME(x) names its functions, BATTR gives their target, BVAR says how the
 * windows are scanned (0 scalar, 1 AVX2, 2 AVX-512).  All give the same pairs in the same order. */

/* Box a of a finer level against coarser level C: the nine columns around it there. */
BATTR static void BNAME(cross)(const rt_broad *bp, const view *v, size_t a, const level *C, part_out *o) {
    const size_t cend = C->first + C->count;
    if (C->exp == EXP_HUGE) { /* against every unbounded box */
        for (size_t b = C->first; b < cend; b++)
            if (overlaps(v, a, b)) emit(o, v->id[a], v->id[b]);
        return;
    }
    uint64_t ib = (uint64_t)(1023 - C->exp) << 52;
    double inv;
    memcpy(&inv, &ib, sizeof inv);
    int64_t cy = cell((double)bp->ly[a], inv), cz = cell((double)bp->lz[a], inv);
    const uint64_t base = (uint64_t)(C->exp + EXP_BIAS) << 56;
    const float thr = below(bp->lx[a], C->cd);
    size_t from = C->first;
    for (int64_t dz = -1; dz <= 1; dz++) {
        int64_t z = cz + dz;
        if (z < 1 - COL_HALF || z > COL_HALF - 2) continue;
        int64_t y0 = cy - 1 < 1 - COL_HALF ? 1 - COL_HALF : cy - 1;
        int64_t y1 = cy + 1 > COL_HALF - 2 ? COL_HALF - 2 : cy + 1;
        uint64_t k0 = base | (uint64_t)(z + COL_HALF) << COL_SHIFT | (uint64_t)(y0 + COL_HALF);
        uint64_t k1 = base | (uint64_t)(z + COL_HALF) << COL_SHIFT | (uint64_t)(y1 + COL_HALF);
        size_t r = key_lower(bp->key, from, cend, k0);
        from = r;
        while (r < cend && bp->key[r] <= k1) {
            size_t ce = key_lower(bp->key, r, cend, bp->key[r] + 1);
            size_t b = x_lower(bp->lx, r, ce, thr);
#if BVAR == 2
            (void)scan_avx(v, a, b, ce, thr, true, o);
#elif BVAR == 1
            (void)scan_avx2(v, a, b, ce, thr, true, o);
#else
            scan_scalar(v, a, b, ce, true, o);
#endif
            r = ce;
        }
    }
}

/* The boxes at positions [s, e) find their partners. */
BATTR static void BNAME(sweep)(const rt_broad *bp, size_t s, size_t e, part_out *out) {
    const uint64_t *key = bp->key;
    const view vw = view_of(bp), *v = &vw;
    part_out ol = *out, *o = &ol;
    const unsigned nlevels = bp->nlevels;
    size_t a = s;
    while (a < e) {
        const uint64_t k = key[a];
        const unsigned li = bp->level_of[k >> 56];
        const level *L = &bp->lv[li];
        const size_t lend = L->first + L->count;
        if (L->exp == EXP_HUGE) { /* every pair of unbounded boxes */
            for (; a < e; a++)
                for (size_t b = a + 1; b < lend; b++)
                    if (overlaps(v, a, b)) emit(o, v->id[a], v->id[b]);
            break;
        }
        /* The column's end, and the four columns after it: y + 1, and (y - 1 .. y + 1, z + 1)
         * (the lowest column in y is 1: k + ROW - 1 never borrows from z). */
        const size_t ce = key_lower(key, a + 1, lend, k + 1);
        col c[4];
        c[0].s = ce;
        c[0].e = key_lower(key, ce, lend, k + 2);
        size_t r = key_lower(key, c[0].e, lend, k + ROW - 1);
        for (unsigned q = 1; q < 4; q++) {
            c[q].s = r;
            r = c[q].e = key_lower(key, r, lend, k + ROW - 1 + q);
        }
        const double cd = L->cd;
        const float thr0 = below(v->lx[a], cd);
        for (unsigned q = 0; q < 4; q++)
            c[q].cur = x_lower(v->lx, c[q].s, c[q].e, thr0);
        const size_t stop = ce < e ? ce : e;
        for (; a < stop; a++) {
            const float thr = below(v->lx[a], cd);
#if BVAR == 2
            box_avx(v, a, ce, c, thr, o);
#elif BVAR == 1
            box_avx2(v, a, ce, c, thr, o);
#else
            scan_scalar(v, a, a + 1, ce, false, o);
            for (unsigned q = 0; q < 4; q++) {
                c[q].cur = skip_scalar(v, c[q].cur, c[q].e, thr);
                scan_scalar(v, a, c[q].cur, c[q].e, true, o);
            }
#endif
            for (unsigned lj = li + 1; lj < nlevels; lj++)
                BNAME(cross)(bp, v, a, &bp->lv[lj], o);
        }
    }
    *out = ol;
}

#undef BNAME
#undef BATTR
#undef BVAR
