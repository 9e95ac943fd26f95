/* sim_labels.c - see sim_labels.h. */
#include "sim_labels.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct sim_label_entry {
    char *label; /* NULL: an empty slot */
    uint64_t hash;
    unsigned next; /* for a label used as a name: the number its next "#N" tries first */
};

void sim_labels_init(sim_labels *t) { memset(t, 0, sizeof *t); }

void sim_labels_release(sim_labels *t) {
    for (size_t i = 0; i < t->cap; i++)
        free(t->slots[i].label);
    free(t->slots);
    memset(t, 0, sizeof *t);
}

/* FNV-1a, 64 bits: the labels are short and this is not exposed to an adversary beyond the
 * files a user chose to run, and a collision costs one more probe, never a wrong label. */
static uint64_t hash_of(const char *s) {
    uint64_t h = 14695981039346656037ull;
    for (; *s; s++)
        h = (h ^ (unsigned char)*s) * 1099511628211ull;
    return h;
}

/* The slot of s, or the empty slot where it would go. */
static sim_label_entry *slot_of(const sim_labels *t, const char *s, uint64_t h) {
    size_t mask = t->cap - 1;
    for (size_t i = (size_t)h & mask;; i = (i + 1) & mask) {
        sim_label_entry *e = &t->slots[i];
        if (!e->label || (e->hash == h && strcmp(e->label, s) == 0)) return e;
    }
}

/* Room for one more entry at a load of at most a half. */
static int reserve(sim_labels *t) {
    if ((t->count + 1) * 2 <= t->cap) return 0;
    size_t cap = t->cap ? t->cap * 2 : 64;
    if (cap < t->cap || cap > SIZE_MAX / sizeof *t->slots) return -1;
    sim_label_entry *slots = calloc(cap, sizeof *slots);
    if (!slots) return -1;
    sim_labels old = *t;
    t->slots = slots;
    t->cap = cap;
    for (size_t i = 0; i < old.cap; i++)
        if (old.slots[i].label) *slot_of(t, old.slots[i].label, old.slots[i].hash) = old.slots[i];
    free(old.slots);
    return 0;
}

/* Adds the label s (not there yet), taking ownership of it; its slot. */
static sim_label_entry *insert(sim_labels *t, char *s, uint64_t h) {
    sim_label_entry *e = slot_of(t, s, h);
    e->label = s;
    e->hash = h;
    e->next = 2;
    t->count++;
    return e;
}

const char *sim_labels_take(sim_labels *t, const char *name) {
    if (reserve(t) != 0) return NULL;
    uint64_t h = hash_of(name);
    sim_label_entry *e = slot_of(t, name, h);
    if (!e->label) {
        size_t n = strlen(name) + 1;
        char *copy = malloc(n);
        if (!copy) return NULL;
        memcpy(copy, name, n);
        return insert(t, copy, h)->label;
    }
    /* Taken: "name#N" from the number this name tried last.  A number is skipped only when an
     * object is literally named "name#N", so the search is short. */
    size_t size = strlen(name) + 16;
    char *label = malloc(size);
    if (!label) return NULL;
    for (unsigned k = e->next; k != 0; k++) {
        snprintf(label, size, "%s#%u", name, k);
        uint64_t hk = hash_of(label);
        if (slot_of(t, label, hk)->label) continue;
        e->next = k + 1; /* e is still valid: reserve() made room, and nothing moved since */
        return insert(t, label, hk)->label;
    }
    free(label);
    return NULL;
}
