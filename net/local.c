/* local.c - a published entity: when its Entity State PDU goes out (the receivers' dead reckoning
 * would pass a threshold, or the heartbeat is due), and the PDU itself.  The sender keeps what
 * the receivers decoded from the last PDU and extrapolates it with their arithmetic, so the test
 * of the thresholds is theirs (1278.1-2012 5.3.2.3 and Annex E). */
#include <math.h>
#include <string.h>

#include "dis_internal.h"

npsoff_dis_local_def npsoff_dis_local_default_def(void) {
    npsoff_dis_local_def d;
    memset(&d, 0, sizeof d);
    d.id = (npsoff_dis_entity_id){1, 1, 1};
    d.exercise = 1;
    d.algorithm = NPSOFF_DIS_DR_RVW;
    d.timing = npsoff_dis_default_timing();
    return d;
}

static bool timing_ok(const npsoff_dis_timing *t) {
    return t->position_threshold >= 0 && t->orientation_threshold >= 0 && t->heartbeat >= 0 &&
           t->timeout_multiplier >= 0 && isfinite(t->heartbeat) && isfinite(t->timeout_multiplier);
}

npsoff_status npsoff_dis_local_init(npsoff_dis_local *local, const npsoff_dis_local_def *def) {
    if (!local || !def || !dis_id_valid(def->id) || (unsigned)def->algorithm >= NPSOFF_DIS_DR_COUNT ||
        !timing_ok(&def->timing))
        return NPSOFF_ERR_ARGUMENT;
    memset(local, 0, sizeof *local);
    local->def = *def;
    npsoff_dis_entity_state es;
    npsoff_dis_marking_set(&es, def->marking);
    memcpy(local->marking, es.marking, sizeof local->marking);
    local->def.marking = local->marking;
    return NPSOFF_OK;
}

void npsoff_dis_local_force_send(npsoff_dis_local *local) { local->force = true; }

static double heartbeat_of(const npsoff_dis_local_def *d) {
    return d->timing.heartbeat > 0 ? d->timing.heartbeat : npsoff_dis_heartbeat(&d->type);
}

/* Why a PDU must go now, or NONE. */
static npsoff_dis_send due(const npsoff_dis_local *l, double t, const npsoff_dis_truth *truth) {
    if (!l->sent) return NPSOFF_DIS_SEND_FIRST;
    if (l->force) return NPSOFF_DIS_SEND_FORCED;
    double dt = t - l->sent_time;
    npsoff_dis_motion p;
    npsoff_dis_dr_extrapolate(l->def.algorithm, &l->model, dt, &p);
    double d[3] = {truth->position[0] - p.position[0], truth->position[1] - p.position[1],
                   truth->position[2] - p.position[2]};
    if (dis_norm(d) > l->def.timing.position_threshold) return NPSOFF_DIS_SEND_POSITION;
    if (npsoff_dis_rotation_angle(truth->orientation, p.orientation) > l->def.timing.orientation_threshold)
        return NPSOFF_DIS_SEND_ORIENTATION;
    if (dt >= heartbeat_of(&l->def)) return NPSOFF_DIS_SEND_HEARTBEAT;
    return NPSOFF_DIS_SEND_NONE;
}

npsoff_dis_send npsoff_dis_local_update(npsoff_dis_local *l, double t, uint32_t timestamp,
                                        const npsoff_dis_truth *truth, uint8_t *buf, size_t *len) {
    npsoff_dis_send why = due(l, t, truth);
    if (why == NPSOFF_DIS_SEND_NONE) return why;
    const npsoff_dis_local_def *d = &l->def;
    npsoff_dis_entity_state es;
    memset(&es, 0, sizeof es);
    es.header.version = NPSOFF_DIS_VERSION;
    es.header.exercise = d->exercise;
    es.header.timestamp = timestamp;
    es.header.status = d->pdu_status;
    es.id = d->id;
    es.force = d->force;
    es.type = d->type;
    es.alternative_type = d->alternative_type;
    double e[3];
    npsoff_dis_matrix_to_euler(truth->orientation, e);
    bool body = d->algorithm >= NPSOFF_DIS_DR_FPB && d->algorithm <= NPSOFF_DIS_DR_FVB;
    double acc[3];
    if (body) {
        /* The body algorithms take the acceleration of the body velocity in body axes:
         * d/dt (R^T v) = R^T a - omega x (R^T v). */
        double vb[3], ab[3],
            w[3] = {truth->angular_velocity[0], truth->angular_velocity[1], truth->angular_velocity[2]};
        dis_mat_tvec(truth->orientation, truth->velocity, vb);
        dis_mat_tvec(truth->orientation, truth->acceleration, ab);
        acc[0] = ab[0] - (w[1] * vb[2] - w[2] * vb[1]);
        acc[1] = ab[1] - (w[2] * vb[0] - w[0] * vb[2]);
        acc[2] = ab[2] - (w[0] * vb[1] - w[1] * vb[0]);
    } else {
        memcpy(acc, truth->acceleration, sizeof acc);
    }
    for (int k = 0; k < 3; k++) {
        es.location[k] = truth->position[k];
        es.velocity[k] = (float)truth->velocity[k];
        es.orientation[k] = (float)e[k];
        es.dr_acceleration[k] = (float)acc[k];
        es.dr_angular_velocity[k] = (float)truth->angular_velocity[k];
    }
    es.appearance = d->appearance;
    es.capabilities = d->capabilities;
    es.dr_algorithm = (uint8_t)d->algorithm;
    memcpy(es.marking, l->marking, sizeof es.marking);
    es.marking_charset = 1;
    size_t n = 0;
    if (npsoff_dis_encode_entity_state(&es, buf, NPSOFF_DIS_ENTITY_STATE_SIZE, &n) != NPSOFF_OK)
        return NPSOFF_DIS_SEND_NONE;
    /* What the receivers will know: the PDU as they decode it, floats and all. */
    npsoff_dis_entity_state back;
    if (npsoff_dis_decode_entity_state(buf, n, &back) != NPSOFF_DIS_OK) return NPSOFF_DIS_SEND_NONE;
    npsoff_dis_motion_from_pdu(&back, &l->model);
    l->sent = true;
    l->force = false;
    l->sent_time = t;
    l->pdus++;
    l->by_reason[why]++;
    if (len) *len = n;
    return why;
}
