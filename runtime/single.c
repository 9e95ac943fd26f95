/* single.c - the single-precision option (NPSOFF_PRECISION_SINGLE): the float32 copy of the hot
 * record that the vector kernels step, and keeping it and the doubles in agreement.  The rest
 * of the runtime reads and writes the doubles only, through rt_hot, which calls
 * rt_single_touch for a block whose doubles are stale or not yet listed.  docs/runtime.md
 * ("Single precision") gives the rules and the accuracy. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "../common/alloc.h"
#include "rt_internal.h"
#include "single.h"

static const char *const precision_names[NPSOFF_PRECISION_COUNT] = {"auto", "double", "single"};

const char *npsoff_precision_name(npsoff_precision precision) {
    return (unsigned)precision < NPSOFF_PRECISION_COUNT ? precision_names[precision] : "?";
}

npsoff_status npsoff_precision_parse(const char *name, npsoff_precision *out) {
    if (!name || !out) return rt_null(!name ? "the precision's name" : "the precision's out-pointer");
    for (unsigned k = 0; k < NPSOFF_PRECISION_COUNT; k++)
        if (strcmp(name, precision_names[k]) == 0) {
            *out = (npsoff_precision)k;
            return NPSOFF_OK;
        }
    return rt_fail(NPSOFF_ERR_NOT_FOUND, "precision '%s': not one of auto, double, single", name);
}

npsoff_status rt_precision_choose(npsoff_precision want, npsoff_precision *out) {
    if ((unsigned)want >= NPSOFF_PRECISION_COUNT)
        return rt_fail(NPSOFF_ERR_ARGUMENT, "precision %u: not an npsoff_precision", (unsigned)want);
    if (want == NPSOFF_PRECISION_AUTO) {
        const char *var = getenv("NPSOFF_PRECISION");
        if (var && *var) {
            npsoff_precision named;
            if (npsoff_precision_parse(var, &named) != NPSOFF_OK)
                return rt_fail(NPSOFF_ERR_ARGUMENT,
                               "NPSOFF_PRECISION=%s: not a precision (one of auto, double, single)", var);
            want = named;
        }
    }
    *out = want == NPSOFF_PRECISION_SINGLE ? NPSOFF_PRECISION_SINGLE : NPSOFF_PRECISION_DOUBLE;
    return NPSOFF_OK;
}

/* ---- the record ---- */

static float *fblock(const rt_single *s, size_t b) { return s->hot + b * (RT_NFIELDS * RT_LANES); }
static double *dblock(const npsoff_env *env, size_t b) { return env->hot + b * (RT_NFIELDS * RT_LANES); }

npsoff_status rt_single_alloc(size_t capacity, rt_single *out) {
    memset(out, 0, sizeof *out);
    size_t nblocks = capacity / RT_LANES;
    if (nblocks == 0) return NPSOFF_OK;
    if (nblocks > SIZE_MAX / sizeof(float) / (RT_NFIELDS * RT_LANES) - 1) return rt_nomem("for the objects");
    size_t bytes = nblocks * RT_NFIELDS * RT_LANES * sizeof(float);
    out->hot_block = common_malloc(bytes + 64);
    out->sync = common_malloc(nblocks);
    out->listed = common_malloc(nblocks * sizeof *out->listed);
    if (!out->hot_block || !out->sync || !out->listed) {
        rt_single_release(out);
        return rt_nomem("for the objects' single-precision record");
    }
    common_advise_huge(out->hot_block, bytes);
    out->hot = (float *)(((uintptr_t)out->hot_block + 63) & ~(uintptr_t)63);
    out->nblocks = nblocks;
    /* Every block's doubles are the current state: all of it is rounded at the next step. */
    memset(out->sync, RT_SYNC_DOUBLE, nblocks);
    out->all = true;
    return NPSOFF_OK;
}

void rt_single_release(rt_single *s) {
    common_free(s->hot_block);
    common_free(s->sync);
    common_free(s->listed);
    memset(s, 0, sizeof *s);
}

/* The state of block b, float32 into the doubles: a value the kernels changed (its float32
 * is no longer the double's rounding) is the float32 one, converted exactly; one they did not
 * change keeps the double's bits, so that an object the step does not move (kinematic, static,
 * resting, frozen: in a block with moving ones) or a value it did not change keeps what it was
 * set to.  A value that is not finite in float32 is one the double could not be rounded to
 * (beyond FLT_MAX): the double keeps it too, so that an object frozen by it keeps its last
 * finite state. */
static void block_up(const npsoff_env *env, size_t b) {
    const float *f = fblock(env->single, b);
    double *d = dblock(env, b);
    for (size_t k = 0; k < RT_NSTATE * RT_LANES; k++)
        if (isfinite(f[k]) && (float)d[k] != f[k]) d[k] = (double)f[k];
}

/* Block b's record rounded into the float32 copy (the doubles keep their bits). */
static void block_down(const npsoff_env *env, size_t b) {
    float *f = fblock(env->single, b);
    const double *d = dblock(env, b);
    for (size_t k = 0; k < RT_NFIELDS * RT_LANES; k++)
        f[k] = (float)d[k];
}

void rt_single_touch(const npsoff_env *env, size_t b) {
    rt_single *s = env->single;
    if (s->sync[b] == RT_SYNC_FLOAT) block_up(env, b);
    if (s->sync[b] != RT_SYNC_DOUBLE) {
        s->sync[b] = RT_SYNC_DOUBLE;
        if (!s->all) s->listed[s->nlisted++] = (uint32_t)b;
    }
}

void rt_single_up(const npsoff_env *env) {
    rt_single *s = env->single;
    for (size_t b = 0; b < s->nblocks; b++)
        if (s->sync[b] == RT_SYNC_FLOAT) {
            block_up(env, b);
            s->sync[b] = RT_SYNC_SAME;
        }
}

void rt_single_down(const npsoff_env *env) {
    rt_single *s = env->single;
    if (s->all) {
        for (size_t b = 0; b < s->nblocks; b++) {
            if (s->sync[b] == RT_SYNC_FLOAT) continue; /* the floats are the newer */
            if (s->sync[b] == RT_SYNC_DOUBLE) block_down(env, b);
            s->sync[b] = RT_SYNC_SAME;
        }
        s->all = false;
    } else
        for (size_t i = 0; i < s->nlisted; i++) {
            block_down(env, s->listed[i]);
            s->sync[s->listed[i]] = RT_SYNC_SAME;
        }
    s->nlisted = 0;
}

void rt_single_stepped(const npsoff_env *env, size_t b0, size_t b1) {
    if (b1 > b0) memset(env->single->sync + b0, RT_SYNC_FLOAT, b1 - b0);
}

void rt_single_written(const npsoff_env *env) {
    rt_single *s = env->single;
    memset(s->sync, RT_SYNC_DOUBLE, s->nblocks);
    s->all = true;
    s->nlisted = 0;
}

void rt_single_all_double(const npsoff_env *env) {
    rt_single_up(env);
    rt_single_written(env);
}

/* ---- the setting ---- */

npsoff_precision npsoff_env_precision(const npsoff_env *env) {
    return env && env->single ? NPSOFF_PRECISION_SINGLE : NPSOFF_PRECISION_DOUBLE;
}

npsoff_status rt_single_start(npsoff_env *env) {
    rt_single *s = common_malloc(sizeof *s);
    if (!s) return rt_nomem("for the single-precision record");
    npsoff_status st = rt_single_alloc(env->capacity, s);
    if (st != NPSOFF_OK) {
        common_free(s);
        return st;
    }
    env->single = s;
    return NPSOFF_OK;
}

void rt_single_stop(npsoff_env *env) {
    if (!env->single) return;
    rt_single_up(env);
    rt_single_release(env->single);
    common_free(env->single);
    env->single = NULL;
}

npsoff_status npsoff_env_set_precision(npsoff_env *env, npsoff_precision precision) {
    if (!env) return rt_null("the environment");
    npsoff_precision chosen;
    npsoff_status st = rt_precision_choose(precision, &chosen);
    if (st != NPSOFF_OK) return st;
    if (chosen == NPSOFF_PRECISION_SINGLE && !env->single) return rt_single_start(env);
    if (chosen == NPSOFF_PRECISION_DOUBLE) rt_single_stop(env);
    return NPSOFF_OK;
}
