/* sim_labels.h - the names offc sim gives its objects in the output: unique, so that every
 * row says which object it is.  A name already taken gets "#2", "#3" and on; with a table of
 * the labels taken and, per name, the next number to try, n objects of one name are labelled
 * in O(n) expected time (a search of every label for every candidate was O(n^3): 10,000
 * objects took minutes). */
#ifndef OFFC_SIM_LABELS_H
#define OFFC_SIM_LABELS_H

#include <stddef.h>

typedef struct sim_label_entry sim_label_entry;

typedef struct sim_labels {
    sim_label_entry *slots; /* open addressing, linear probing; a power of two of them */
    size_t cap, count;
} sim_labels;

void sim_labels_init(sim_labels *labels);
void sim_labels_release(sim_labels *labels);

/* A label for one more object named `name`: the name itself when no label is that, else the
 * first of "name#2", "name#3", ... that none is.  The label stays owned by the table (valid
 * until sim_labels_release).  NULL when memory runs out. */
const char *sim_labels_take(sim_labels *labels, const char *name);

#endif
