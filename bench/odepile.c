/* odepile.c - ODE (Debian libode-dev) with its own collision on the pile of pilescene.h, the
 * contact benchmark's second peer: the same bodies, open box, step and measures as
 * contactbench.  A hash space, dCollide for every near pair, up to 8 contact joints a pair
 * (friction PILE_FRICTION, pyramid approximation, the pair's restitution), dWorldQuickStep
 * with its default 20 iterations, ERP 0.2, CFM 1e-5 and auto-disable for sleep.  A program of
 * its own, so that the runtime is never linked with ODE.  Prints one PILE_LINE.
 * usage: odepile N */
#include <stdio.h>
#include <stdlib.h>

#include <ode/ode.h>

#include "pilescene.h"

#define MAX_CONTACTS 8

typedef struct ode_pile {
    dWorldID world;
    dJointGroupID contacts;
} ode_pile;

static void near(void *data, dGeomID a, dGeomID b) {
    ode_pile *p = data;
    dBodyID ba = dGeomGetBody(a), bb = dGeomGetBody(b);
    if (!ba && !bb) return;
    dContact c[MAX_CONTACTS];
    int k = dCollide(a, b, MAX_CONTACTS, &c[0].geom, sizeof c[0]);
    for (int i = 0; i < k; i++) {
        c[i].surface.mode = dContactBounce | dContactApprox1;
        c[i].surface.mu = PILE_FRICTION;
        c[i].surface.bounce = PILE_ELASTICITY;
        c[i].surface.bounce_vel = 0.01;
        dJointID j = dJointCreateContact(p->world, p->contacts, &c[i]);
        dJointAttach(j, ba, bb);
    }
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: odepile N\n");
        return 2;
    }
    size_t n = (size_t)strtoull(argv[1], NULL, 10);
    if (n == 0 || n > 1000000) return 2;
    pile_scene s;
    pile_make(&s, n);
    pile_body *before = calloc(n, sizeof *before);
    dBodyID *body = calloc(n, sizeof *body);
    if (!s.body || !before || !body) return 1;
    dInitODE2(0);
    ode_pile p;
    p.world = dWorldCreate();
    p.contacts = dJointGroupCreate(0);
    dWorldSetGravity(p.world, 0, -PILE_GRAVITY, 0);
    dWorldSetAutoDisableFlag(p.world, 1);
    dSpaceID space = dHashSpaceCreate(0);
    double wc[5][3], wh[5][3];
    pile_walls(&s, wc, wh);
    for (int i = 0; i < 5; i++) {
        dGeomID g = dCreateBox(space, 2 * wh[i][0], 2 * wh[i][1], 2 * wh[i][2]);
        dGeomSetPosition(g, wc[i][0], wc[i][1], wc[i][2]);
    }
    for (size_t i = 0; i < n; i++) {
        const pile_body *b = &s.body[i];
        body[i] = dBodyCreate(p.world);
        dMass m;
        dMassSetParameters(&m, b->mass, 0, 0, 0, b->inertia, b->inertia, b->inertia, 0, 0, 0);
        dBodySetMass(body[i], &m);
        dBodySetPosition(body[i], b->position[0], b->position[1], b->position[2]);
        dQuaternion q = {b->quat[0], b->quat[1], b->quat[2], b->quat[3]};
        dBodySetQuaternion(body[i], q);
        dBodySetLinearVel(body[i], b->velocity[0], b->velocity[1], b->velocity[2]);
        dGeomID g = b->box ? dCreateBox(space, 2 * PILE_HALF, 2 * PILE_HALF, 2 * PILE_HALF)
                           : dCreateSphere(space, PILE_RADIUS);
        dGeomSetBody(g, body[i]);
    }
    int nsteps = (int)lround(PILE_SETTLE_S / PILE_DT),
        drift_at = nsteps - (int)lround(PILE_DRIFT_S / PILE_DT);
    double t0 = pile_now();
    for (int k = 0; k < nsteps; k++) {
        if (k == drift_at)
            for (size_t i = 0; i < n; i++) {
                const dReal *x = dBodyGetPosition(body[i]);
                for (int j = 0; j < 3; j++)
                    before[i].position[j] = x[j];
            }
        dSpaceCollide(space, &p, near);
        dWorldQuickStep(p.world, PILE_DT);
        dJointGroupEmpty(p.contacts);
    }
    double ms = 1e3 * (pile_now() - t0) / nsteps;
    size_t asleep = 0;
    for (size_t i = 0; i < n; i++) {
        const dReal *x = dBodyGetPosition(body[i]), *q = dBodyGetQuaternion(body[i]);
        for (int j = 0; j < 3; j++)
            s.body[i].position[j] = x[j];
        for (int j = 0; j < 4; j++)
            s.body[i].quat[j] = q[j];
        if (!dBodyIsEnabled(body[i])) asleep++;
    }
    pile_measure m;
    if (pile_measure_of(&s, before, &m) != 0) return 1;
    printf(PILE_LINE, "ode", n, nsteps, ms, m.depth, m.mean_depth, m.drift, asleep, m.escaped);
    dJointGroupDestroy(p.contacts);
    dSpaceDestroy(space);
    dWorldDestroy(p.world);
    dCloseODE();
    free(s.body);
    free(before);
    free(body);
    return 0;
}
