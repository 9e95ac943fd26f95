/* test_spring.c - the bent polygon's damped spring (runtime/spring.h): the exact step against
 * the textbook solution in long double, zero crossings at the damped period 2 pi / omega_d and
 * the envelope exp(-zeta omega_n t) to 1e-9 at steps of 1 ms and of 1 s, no crossing when
 * critically or over-damped, no energy gained at any step however stiff the spring. */
#include <math.h>
#include <stdbool.h>

#include "testutil.h"

#include "../../runtime/spring.h"

static const double PI = 3.14159265358979323846;

#define assert_close(got, want, tol)                                                                         \
    do {                                                                                                     \
        double g_ = (got), w_ = (want), t_ = (tol);                                                          \
        if (!(fabs(g_ - w_) <= t_)) {                                                                        \
            print_error("%s = %.17g, want %.17g (off by %.3g, tolerance %.3g)\n", #got, g_, w_,              \
                        fabs(g_ - w_), t_);                                                                  \
            fail();                                                                                          \
        }                                                                                                    \
    } while (0)

/* The spring with decay a and damped frequency b (under), or rates as given, for mass m. */
static spring_def under(double m, double a, double b) {
    spring_def d = {m, m * (a * a + b * b), 2 * m * a};
    return d;
}
static spring_def with_zeta(double m, double wn, double zeta) {
    spring_def d = {m, m * wn * wn, 2 * zeta * m * wn};
    return d;
}

/* The textbook solution, in long double: x(t) from x0, v0. */
static double oracle(const spring_def *d, double x0, double v0, double t) {
    long double m = d->mass, a = (long double)d->kd / (2 * m), w2 = (long double)d->ks / m;
    long double disc = a * a - w2, e = expl(-a * t), x;
    if (disc < 0) {
        long double b = sqrtl(-disc);
        x = e * (x0 * cosl(b * t) + (v0 + a * x0) * sinl(b * t) / b);
    } else if (disc > 0) {
        long double g = sqrtl(disc);
        if (g * t < 1) {
            x = e * (x0 * coshl(g * t) + (v0 + a * x0) * sinhl(g * t) / g);
        } else { /* cosh and sinh as their exponentials: e^(-a t) cosh(g t) overflows otherwise */
            long double e1 = expl(-w2 / (a + g) * t), e2 = expl(-(a + g) * t);
            x = x0 * (e1 + e2) / 2 + (v0 + a * x0) * (e1 - e2) / (2 * g);
        }
    } else {
        x = e * (x0 + (v0 + a * x0) * t);
    }
    return (double)x;
}

/* The textbook velocity, in long double. */
static double oracle_v(const spring_def *d, double x0, double v0, double t) {
    long double m = d->mass, a = (long double)d->kd / (2 * m), w2 = (long double)d->ks / m;
    long double disc = a * a - w2, e = expl(-a * t), v;
    if (disc < 0) {
        long double b = sqrtl(-disc);
        v = e * (v0 * cosl(b * t) - (w2 * x0 + a * v0) * sinl(b * t) / b);
    } else if (disc > 0) {
        long double g = sqrtl(disc);
        if (g * t < 1) {
            v = e * (v0 * coshl(g * t) - (w2 * x0 + a * v0) * sinhl(g * t) / g);
        } else {
            long double e1 = expl(-w2 / (a + g) * t), e2 = expl(-(a + g) * t);
            v = v0 * (e1 + e2) / 2 - (w2 * x0 + a * v0) * (e1 - e2) / (2 * g);
        }
    } else {
        v = e * (v0 - (a * v0 + a * a * x0) * t);
    }
    return (double)v;
}

static double state_x(double x0, double v0, const spring_def *d, double t) {
    double x[3] = {x0, 0, 0}, v[3] = {v0, 0, 0};
    assert_int_equal(spring_advance(d, t, x, v), NPSOFF_OK);
    return x[0];
}

/* ---- modes and arguments ---- */

static void test_modes(void **state) {
    (void)state;
    spring_modes md;
    /* The default: 10 Hz, critical, for any mass. */
    for (double m = 1e-3; m < 1e4; m *= 10) {
        spring_def d = spring_default_def(m);
        assert_close(d.mass, m, 0);
        assert_close(d.ks, m * 400 * PI * PI, 1e-15 * d.ks);
        assert_close(d.kd, m * 40 * PI, 1e-15 * d.kd);
        assert_int_equal(spring_modes_get(&d, &md), NPSOFF_OK);
        assert_int_equal(md.regime, SPRING_CRITICAL);
        assert_close(md.omega_n, 20 * PI, 1e-14);
        assert_close(md.zeta, 1, 1e-15);
        assert_close(md.decay, 20 * PI, 1e-14);
        assert_close(md.omega_d, 0, 0);
    }
    spring_def d = under(2, 0.3, 2 * PI);
    assert_int_equal(spring_modes_get(&d, &md), NPSOFF_OK);
    assert_int_equal(md.regime, SPRING_UNDERDAMPED);
    assert_close(md.omega_d, 2 * PI, 1e-15 * 2 * PI);
    assert_close(md.decay, 0.3, 1e-16);
    assert_close(md.zeta * md.omega_n, 0.3, 1e-15);
    d = with_zeta(1, 10, 3);
    assert_int_equal(spring_modes_get(&d, &md), NPSOFF_OK);
    assert_int_equal(md.regime, SPRING_OVERDAMPED);
    assert_close(md.zeta, 3, 1e-15);
    /* No spring, only a damper: infinitely over-damped; nothing at all: critical (free). */
    d = (spring_def){1, 0, 2};
    assert_int_equal(spring_modes_get(&d, &md), NPSOFF_OK);
    assert_int_equal(md.regime, SPRING_OVERDAMPED);
    assert_true(isinf(md.zeta));
    d = (spring_def){1, 0, 0};
    assert_int_equal(spring_modes_get(&d, &md), NPSOFF_OK);
    assert_int_equal(md.regime, SPRING_CRITICAL);
    /* No damping: oscillates for ever. */
    d = (spring_def){1, 4, 0};
    assert_int_equal(spring_modes_get(&d, &md), NPSOFF_OK);
    assert_int_equal(md.regime, SPRING_UNDERDAMPED);
    assert_close(md.omega_d, 2, 0);
}

static void test_arguments(void **state) {
    (void)state;
    spring_modes md;
    spring_transition t;
    const spring_def bad[] = {{0, 1, 1},        {-1, 1, 1},       {NAN, 1, 1},        {INFINITY, 1, 1},
                              {1, -1, 1},       {1, 1, -1},       {1, NAN, 1},        {1, 1, NAN},
                              {1, INFINITY, 1}, {1, 1, INFINITY}, {1e-300, 1e300, 0}, {1e-300, 0, 1e300}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        assert_int_equal(spring_modes_get(&bad[i], &md), NPSOFF_ERR_ARGUMENT);
        assert_int_equal(spring_transition_get(&bad[i], 0.1, &t), NPSOFF_ERR_ARGUMENT);
    }
    spring_def d = spring_default_def(1);
    assert_int_equal(spring_transition_get(&d, -1e-9, &t), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(spring_transition_get(&d, NAN, &t), NPSOFF_ERR_ARGUMENT);
    assert_int_equal(spring_transition_get(&d, INFINITY, &t), NPSOFF_ERR_ARGUMENT);
    double x[3] = {1, 2, 3}, v[3] = {4, 5, 6};
    assert_int_equal(spring_advance(&d, -1, x, v), NPSOFF_ERR_ARGUMENT);
    assert_close(x[0], 1, 0); /* untouched */
    assert_close(v[2], 6, 0);
    /* dt = 0 is the identity, exactly, in every regime. */
    const spring_def regimes[] = {
        under(1, 0.3, 5), spring_default_def(1), with_zeta(1, 3, 4), {1, 0, 0}, {1, 0, 3}};
    for (size_t i = 0; i < sizeof regimes / sizeof regimes[0]; i++) {
        assert_int_equal(spring_transition_get(&regimes[i], 0, &t), NPSOFF_OK);
        assert_close(t.xx, 1, 0);
        assert_close(t.xv, 0, 0);
        assert_close(t.vx, 0, 0);
        assert_close(t.vv, 1, 0);
    }
}

/* Every entry of the step matrix against the textbook, in every regime and at steps from 1 us
 * to 1000 s (so each of the forms in spring.c is reached, near critical and far from it).  The
 * entries are the states reached from (1, 0) and (0, 1), scaled by omega_n to compare alike. */
static void test_transition_sweep(void **state) {
    (void)state;
    const double zetas[] = {0, 1e-3, 0.3, 0.999, 1 - 1e-9, 1, 1 + 1e-9, 1.001, 1.5, 3, 50, 1e6};
    const double wns[] = {0.5, 10, 400};
    for (size_t i = 0; i < sizeof zetas / sizeof zetas[0]; i++)
        for (size_t j = 0; j < sizeof wns / sizeof wns[0]; j++) {
            spring_def d = with_zeta(1.7, wns[j], zetas[i]);
            const double w = wns[j];
            for (double dt = 1e-6; dt <= 1e3; dt *= 1.41) {
                spring_transition t;
                assert_int_equal(spring_transition_get(&d, dt, &t), NPSOFF_OK);
                /* A double's rounding of omega_d t shifts the phase by up to 1e-16 of it. */
                double tol = 1e-12 + 1e-15 * w * dt;
                assert_close(t.xx, oracle(&d, 1, 0, dt), tol);
                assert_close(t.xv * w, oracle(&d, 0, 1, dt) * w, tol);
                assert_close(t.vx / w, oracle_v(&d, 1, 0, dt) / w, tol);
                assert_close(t.vv, oracle_v(&d, 0, 1, dt), tol);
            }
        }
}

static void test_force(void **state) {
    (void)state;
    spring_def d = {2, 100, 3};
    double f[3];
    spring_force(&d, (double[3]){0.1, -0.2, 0}, (double[3]){1, 0, -2}, f);
    assert_close(f[0], -(10 + 3), 1e-15);
    assert_close(f[1], 20, 1e-15);
    assert_close(f[2], 6, 1e-15);
}

/* ---- under-damped: period and envelope ---- */

/* The time in [0, dt) after the state (x, v) at which x reaches 0, by bisection on exact steps. */
static double crossing_in_step(const spring_def *d, double x, double v, double dt) {
    double lo = 0, hi = dt, s = x > 0 ? 1 : -1;
    for (int i = 0; i < 200 && hi - lo > 1e-15; i++) {
        double mid = 0.5 * (lo + hi);
        if (s * state_x(x, v, d, mid) > 0)
            lo = mid;
        else
            hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* Steps a spring with a = 0.3/s and omega_d = 2 pi (period 1 s) from x = 1 at rest, by dt:
 * every state matches the textbook to 1e-9; whole periods land on the envelope exp(-a t); the
 * zero crossings come at (phi + pi/2 + j pi) / omega_d, one period 2 pi / omega_d apart. */
static void run_underdamped(double dt, int steps_per_period, int periods) {
    const double a = 0.3, b = 2 * PI;
    spring_def d = under(1.5, a, b);
    spring_modes md;
    assert_int_equal(spring_modes_get(&d, &md), NPSOFF_OK);
    assert_close(md.zeta * md.omega_n, a, 1e-15);
    spring_transition t;
    assert_int_equal(spring_transition_get(&d, dt, &t), NPSOFF_OK);
    double x[3] = {1, 0, -2}, v[3] = {0, 0, 0};
    const double phi = atan2(a, b), wn = md.omega_n;
    double crossings[64];
    int nc = 0;
    for (int k = 1; k <= steps_per_period * periods; k++) {
        double x0 = x[0], v0 = v[0];
        spring_apply(&t, x, v);
        double time = k * dt;
        assert_close(x[0], oracle(&d, 1, 0, time), 1e-9);
        assert_close(x[2], -2 * x[0], 1e-15); /* every axis alike */
        assert_close(x[1], 0, 0);
        /* Inside the envelope: x = (wn / b) exp(-a t) cos(b t - phi). */
        assert_true(fabs(x[0]) <= (wn / b) * exp(-a * time) * (1 + 1e-12));
        if (k % steps_per_period == 0) {
            assert_close(x[0], exp(-a * time), 1e-9);
            assert_close(v[0], 0, 1e-9);
        }
        if ((x0 > 0) != (x[0] > 0) && nc < 64)
            crossings[nc++] = (k - 1) * dt + crossing_in_step(&d, x0, v0, dt);
    }
    if (steps_per_period > 1) {
        assert_int_equal(nc, 2 * periods);
        for (int j = 0; j < nc; j++) {
            assert_close(crossings[j], (phi + PI / 2 + j * PI) / b, 1e-9);
            if (j >= 2) assert_close(crossings[j] - crossings[j - 2], 2 * PI / md.omega_d, 1e-9);
        }
    }
}

static void test_underdamped_small_step(void **state) {
    (void)state;
    run_underdamped(1e-3, 1000, 8);
}

static void test_underdamped_large_step(void **state) {
    (void)state;
    run_underdamped(1, 1, 12);
    /* Half a period a step: the signs alternate, the magnitudes follow the envelope. */
    run_underdamped(0.5, 2, 10);
    /* A step that is no fraction of the period, 0.37 s: still the textbook value. */
    spring_def d = under(1, 0.3, 2 * PI);
    double x[3] = {0, 0, 0}, v[3] = {2, 0, 0};
    for (int k = 1; k <= 40; k++) {
        assert_int_equal(spring_advance(&d, 0.37, x, v), NPSOFF_OK);
        assert_close(x[0], oracle(&d, 0, 2, 0.37 * k), 1e-12);
    }
}

/* One step of 1 s is a thousand steps of 1 ms. */
static void test_step_independence(void **state) {
    (void)state;
    const spring_def defs[] = {under(1, 0.3, 2 * PI), spring_default_def(0.7), with_zeta(2, 40, 5)};
    for (size_t i = 0; i < sizeof defs / sizeof defs[0]; i++) {
        double x1[3] = {0.2, -0.1, 0}, v1[3] = {3, 0, 1}, x2[3] = {0.2, -0.1, 0}, v2[3] = {3, 0, 1};
        assert_int_equal(spring_advance(&defs[i], 1, x1, v1), NPSOFF_OK);
        spring_transition t;
        assert_int_equal(spring_transition_get(&defs[i], 1e-3, &t), NPSOFF_OK);
        for (int k = 0; k < 1000; k++)
            spring_apply(&t, x2, v2);
        for (int c = 0; c < 3; c++) {
            assert_close(x1[c], x2[c], 1e-9 * (1 + fabs(x1[c])));
            assert_close(v1[c], v2[c], 1e-9 * (1 + fabs(v1[c])));
        }
    }
}

/* A stiff, lightly damped spring (100 Hz, zeta 0.01) stepped at 1 s, and an undamped one: no
 * step gains energy (explicit Euler would grow without bound, implicit Euler would lose it). */
static void test_stability(void **state) {
    (void)state;
    spring_def d = with_zeta(0.5, 200 * PI, 0.01);
    double x[3] = {0.01, 0, 0}, v[3] = {0, 0, 0};
    double e0 = 0.5 * d.ks * x[0] * x[0];
    for (int k = 1; k <= 20; k++) {
        assert_int_equal(spring_advance(&d, 1, x, v), NPSOFF_OK);
        double e = 0.5 * d.mass * v[0] * v[0] + 0.5 * d.ks * x[0] * x[0];
        assert_true(e <= e0 * (1 + 1e-12));
        e0 = e;
        assert_close(x[0], oracle(&d, 0.01, 0, k), 1e-12);
    }
    spring_def free = {2, 50, 0};
    x[0] = 1, v[0] = 0;
    spring_transition t;
    assert_int_equal(spring_transition_get(&free, 1, &t), NPSOFF_OK);
    for (int k = 0; k < 10000; k++)
        spring_apply(&t, x, v);
    double e = 0.5 * free.mass * v[0] * v[0] + 0.5 * free.ks * x[0] * x[0];
    assert_close(e, 25, 25 * 1e-10); /* conserved */
    /* Any length of step, even absurd ones, stays finite and at rest or bounded. */
    const spring_def defs[] = {d, free, spring_default_def(1), with_zeta(1, 1e3, 1e6), {1, 0, 3}};
    const double dts[] = {1e-300, 1e-9, 1e6, 1e300};
    for (size_t i = 0; i < sizeof defs / sizeof defs[0]; i++)
        for (size_t j = 0; j < sizeof dts / sizeof dts[0]; j++) {
            assert_int_equal(spring_transition_get(&defs[i], dts[j], &t), NPSOFF_OK);
            assert_true(isfinite(t.xx) && isfinite(t.xv) && isfinite(t.vx) && isfinite(t.vv));
        }
}

/* ---- critical and over-damped: back without crossing ---- */

/* From an offset at rest, or from an impact (x0 = 0, v0 != 0), x never changes sign; after its
 * peak it only shrinks; and every state is the textbook's. */
static void run_no_crossing(const spring_def *d, double x0, double v0, double dt, int steps) {
    double x[3] = {x0, 0, 0}, v[3] = {v0, 0, 0}, peak = fabs(x0), last = fabs(x0);
    bool falling = x0 != 0;
    double s = x0 != 0 ? (x0 > 0 ? 1 : -1) : (v0 > 0 ? 1 : -1);
    spring_transition t;
    assert_int_equal(spring_transition_get(d, dt, &t), NPSOFF_OK);
    for (int k = 1; k <= steps; k++) {
        spring_apply(&t, x, v);
        assert_true(s * x[0] >= 0);
        double want = oracle(d, x0, v0, k * dt);
        assert_close(x[0], want, 1e-9 * (fabs(x0) + fabs(v0) * 0.1) + 1e-300);
        if (falling) assert_true(fabs(x[0]) <= last * (1 + 1e-12));
        if (fabs(x[0]) < last) falling = true;
        peak = fmax(peak, fabs(x[0]));
        last = fabs(x[0]);
    }
    /* Settled (a very over-damped spring creeps back too slowly to be asked this). */
    spring_modes md;
    assert_int_equal(spring_modes_get(d, &md), NPSOFF_OK);
    if (md.zeta <= 3 && steps * dt >= 1) assert_true(last < 1e-3 * peak);
}

static void test_critical(void **state) {
    (void)state;
    spring_def d = spring_default_def(3);
    run_no_crossing(&d, 1, 0, 1e-3, 3000);
    run_no_crossing(&d, 0, 5, 1e-3, 3000);
    run_no_crossing(&d, -0.2, 0, 1, 20);
    run_no_crossing(&d, 0, -5, 1, 20);
    run_no_crossing(&d, 0, 5, 0.25, 40);
    /* An impact at v0 reaches its farthest, v0 / (omega e), at t = 1 / omega. */
    double w = 20 * PI, x[3] = {0, 0, 0}, v[3] = {5, 0, 0};
    assert_int_equal(spring_advance(&d, 1 / w, x, v), NPSOFF_OK);
    assert_close(x[0], 5 / (w * exp(1)), 1e-15);
    assert_close(v[0], 0, 1e-15);
    /* And is back to rest a second later: e^-63 of it is left. */
    assert_int_equal(spring_advance(&d, 1, x, v), NPSOFF_OK);
    assert_true(fabs(x[0]) < 1e-27 && fabs(v[0]) < 1e-25);
    /* Thrown back hard enough, a critical spring crosses once (x = e^-wt (x0 + (v0 + w x0) t)). */
    x[0] = 1, v[0] = -3 * w;
    int crossings = 0;
    for (int k = 0; k < 2000; k++) {
        double before = x[0];
        assert_int_equal(spring_advance(&d, 1e-3, x, v), NPSOFF_OK);
        crossings += (before > 0) != (x[0] > 0) && x[0] != 0;
    }
    assert_int_equal(crossings, 1);
}

static void test_overdamped(void **state) {
    (void)state;
    const double zetas[] = {1 + 1e-9, 1 + 1e-6, 1.5, 3, 1e3, 1e6};
    for (size_t i = 0; i < sizeof zetas / sizeof zetas[0]; i++) {
        spring_def d = with_zeta(2, 40, zetas[i]);
        spring_modes md;
        assert_int_equal(spring_modes_get(&d, &md), NPSOFF_OK);
        assert_int_equal(md.regime, SPRING_OVERDAMPED);
        int steps = zetas[i] > 100 ? 200 : 2000;
        run_no_crossing(&d, 1, 0, 1e-3, steps);
        run_no_crossing(&d, 0, 4, 1e-3, steps);
        run_no_crossing(&d, 1, 0, 1, 30);
        run_no_crossing(&d, 0, -4, 1, 30);
    }
    /* Very over-damped: after the fast transient it creeps at the slow rate w^2 / (a + g). */
    spring_def d = with_zeta(1, 10, 1e4);
    double a = d.kd / 2, g = sqrt(a * a - 100), slow = 100 / (a + g);
    double r = state_x(1, 0, &d, 3) / state_x(1, 0, &d, 2);
    assert_close(r, exp(-slow), 1e-12);
    /* A damper with no spring: v decays as e^(-kd t / m) and x stops at x0 + v0 m / kd. */
    spring_def damper = {2, 0, 4};
    double x[3] = {1, 0, 0}, v[3] = {3, 0, 0};
    assert_int_equal(spring_advance(&damper, 0.5, x, v), NPSOFF_OK);
    assert_close(v[0], 3 * exp(-1), 1e-15);
    assert_close(x[0], 1 + 1.5 * (1 - exp(-1)), 1e-15);
    assert_int_equal(spring_advance(&damper, 1e3, x, v), NPSOFF_OK);
    assert_close(x[0], 2.5, 1e-15);
    assert_close(v[0], 0, 1e-300);
    /* And nothing at all: free flight. */
    spring_def none = {1, 0, 0};
    x[0] = 1, v[0] = -2;
    assert_int_equal(spring_advance(&none, 4, x, v), NPSOFF_OK);
    assert_close(x[0], -7, 0);
    assert_close(v[0], -2, 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_modes),
        cmocka_unit_test(test_arguments),
        cmocka_unit_test(test_force),
        cmocka_unit_test(test_transition_sweep),
        cmocka_unit_test(test_underdamped_small_step),
        cmocka_unit_test(test_underdamped_large_step),
        cmocka_unit_test(test_step_independence),
        cmocka_unit_test(test_stability),
        cmocka_unit_test(test_critical),
        cmocka_unit_test(test_overdamped),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
