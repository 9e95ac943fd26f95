/* single.h - the single-precision option's record (single.c), for env.c and step.c. */
#ifndef OFFC_RT_SINGLE_H
#define OFFC_RT_SINGLE_H

#include "rt_internal.h"

/* The precision an environment gets: want, or with AUTO the variable NPSOFF_PRECISION (double
 * when unset); never AUTO.  NPSOFF_ERR_ARGUMENT for a value or a name that is none. */
npsoff_status rt_precision_choose(npsoff_precision want, npsoff_precision *out);

/* A record for `capacity` objects (a multiple of RT_LANES), every block to be rounded at the
 * next step; NPSOFF_ERR_NOMEM with nothing allocated.  Release frees one. */
npsoff_status rt_single_alloc(size_t capacity, rt_single *out);
void rt_single_release(rt_single *s);

/* env->single for env->capacity objects (rt_single_start), or back to double only, the state
 * brought into the doubles first (rt_single_stop). */
npsoff_status rt_single_start(npsoff_env *env);
void rt_single_stop(npsoff_env *env);

/* Every block the kernels left newer in float32 into the doubles (they then agree). */
void rt_single_up(const npsoff_env *env);
/* Every block whose doubles were reached since (rt_single_touch) rounded into float32: before
 * the kernels. */
void rt_single_down(const npsoff_env *env);
/* The kernels stepped blocks [b0, b1) in float32: their doubles' state is stale. */
void rt_single_stepped(const npsoff_env *env, size_t b0, size_t b1);
/* Something stepped the doubles of every block (the paper's kernel): round them all next. */
void rt_single_written(const npsoff_env *env);

#endif
