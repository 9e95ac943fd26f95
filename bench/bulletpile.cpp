// bulletpile.cpp - Bullet (Debian libbullet-dev) on the pile of pilescene.h, the contact
// benchmark's peer: the same bodies, open box, step and measures as contactbench, with Bullet's
// own defaults (a dynamic AABB tree broadphase, the sequential impulse solver with 10
// iterations and split impulses, its sleep thresholds).  A program of its own, so that the
// runtime is never linked with Bullet.  Prints one PILE_LINE.  usage: bulletpile N
#include <btBulletDynamicsCommon.h>

#include <cstdio>
#include <cstdlib>

#include "pilescene.h"

int main(int argc, char **argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: bulletpile N\n");
        return 2;
    }
    size_t n = (size_t)std::strtoull(argv[1], nullptr, 10);
    if (n == 0 || n > 1000000) return 2;
    pile_scene s;
    pile_make(&s, n);
    pile_body *before = (pile_body *)std::calloc(n, sizeof *before);
    if (!s.body || !before) return 1;
    btDefaultCollisionConfiguration config;
    btCollisionDispatcher dispatcher(&config);
    btDbvtBroadphase broadphase;
    btSequentialImpulseConstraintSolver solver;
    btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
    world.setGravity(btVector3(0, -PILE_GRAVITY, 0));
    double wc[5][3], wh[5][3];
    pile_walls(&s, wc, wh);
    btAlignedObjectArray<btCollisionShape *> shapes;
    btAlignedObjectArray<btRigidBody *> bodies;
    for (int i = 0; i < 5; i++) {
        btCollisionShape *box = new btBoxShape(btVector3(wh[i][0], wh[i][1], wh[i][2]));
        shapes.push_back(box);
        btTransform t;
        t.setIdentity();
        t.setOrigin(btVector3(wc[i][0], wc[i][1], wc[i][2]));
        btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, box);
        info.m_startWorldTransform = t;
        info.m_friction = 1;
        info.m_restitution = 1;
        btRigidBody *b = new btRigidBody(info);
        world.addRigidBody(b);
        bodies.push_back(b);
    }
    btCollisionShape *sphere = new btSphereShape(PILE_RADIUS);
    btCollisionShape *cube = new btBoxShape(btVector3(PILE_HALF, PILE_HALF, PILE_HALF));
    shapes.push_back(sphere);
    shapes.push_back(cube);
    btRigidBody **dyn = new btRigidBody *[n];
    for (size_t i = 0; i < n; i++) {
        const pile_body *pb = &s.body[i];
        btTransform t;
        t.setIdentity();
        t.setOrigin(btVector3(pb->position[0], pb->position[1], pb->position[2]));
        t.setRotation(btQuaternion(pb->quat[1], pb->quat[2], pb->quat[3], pb->quat[0]));
        btRigidBody::btRigidBodyConstructionInfo info(pb->mass, nullptr, pb->box ? cube : sphere,
                                                      btVector3(pb->inertia, pb->inertia, pb->inertia));
        info.m_startWorldTransform = t;
        info.m_friction = PILE_FRICTION;
        info.m_restitution = PILE_ELASTICITY;
        dyn[i] = new btRigidBody(info);
        dyn[i]->setLinearVelocity(btVector3(pb->velocity[0], pb->velocity[1], pb->velocity[2]));
        world.addRigidBody(dyn[i]);
    }
    int nsteps = (int)lround(PILE_SETTLE_S / PILE_DT),
        drift_at = nsteps - (int)lround(PILE_DRIFT_S / PILE_DT);
    double t0 = pile_now();
    for (int k = 0; k < nsteps; k++) {
        if (k == drift_at)
            for (size_t i = 0; i < n; i++) {
                const btVector3 &o = dyn[i]->getWorldTransform().getOrigin();
                before[i].position[0] = o.x(), before[i].position[1] = o.y(), before[i].position[2] = o.z();
            }
        world.stepSimulation(PILE_DT, 1, PILE_DT);
    }
    double ms = 1e3 * (pile_now() - t0) / nsteps;
    size_t asleep = 0;
    for (size_t i = 0; i < n; i++) {
        const btTransform &t = dyn[i]->getWorldTransform();
        btQuaternion q = t.getRotation();
        s.body[i].position[0] = t.getOrigin().x(), s.body[i].position[1] = t.getOrigin().y(),
        s.body[i].position[2] = t.getOrigin().z();
        s.body[i].quat[0] = q.w(), s.body[i].quat[1] = q.x(), s.body[i].quat[2] = q.y(),
        s.body[i].quat[3] = q.z();
        if (dyn[i]->getActivationState() == ISLAND_SLEEPING) asleep++;
    }
    pile_measure m;
    if (pile_measure_of(&s, before, &m) != 0) return 1;
    std::printf(PILE_LINE, "bullet", n, nsteps, ms, m.depth, m.mean_depth, m.drift, asleep, m.escaped);
    for (size_t i = 0; i < n; i++) {
        world.removeRigidBody(dyn[i]);
        delete dyn[i];
    }
    delete[] dyn;
    for (int i = 0; i < bodies.size(); i++) {
        world.removeRigidBody(bodies[i]);
        delete bodies[i];
    }
    for (int i = 0; i < shapes.size(); i++)
        delete shapes[i];
    std::free(s.body);
    std::free(before);
    return 0;
}
