/* sim_budget.h - how much offc sim may print: objects x samples x row length has no natural
 * bound (the step cap alone allows ~15 GB of CSV), so a run whose output could pass a limit
 * is refused before it starts, with the bound in the message, unless --max-output allows it. */
#ifndef OFFC_SIM_BUDGET_H
#define OFFC_SIM_BUDGET_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* The default limit: 1 GiB. */
#define SIM_MAX_OUTPUT_DEFAULT (UINT64_C(1) << 30)

/* The longest a number cli_json_number prints can be: "-2.2250738585072014e-308". */
#define SIM_NUMBER_CHARS 24

/* SIZE for --max-output: a whole number of bytes, optionally followed by K, M, G or T
 * (2^10, 2^20, 2^30, 2^40 bytes), or "none" (UINT64_MAX: no limit).  false if it is not one. */
bool sim_parse_size(const char *text, uint64_t *out);

/* n bytes for a person, in the unit SIZE takes ("14.6 GiB", "812 bytes"). */
void sim_format_size(uint64_t n, char *buf, size_t size);

/* The smallest SIZE, in whole units of the largest that fits, that allows n ("15G"). */
void sim_size_option(uint64_t n, char *buf, size_t size);

/* a + b and a * b, saturating at UINT64_MAX. */
static inline uint64_t sim_add(uint64_t a, uint64_t b) { return a > UINT64_MAX - b ? UINT64_MAX : a + b; }
static inline uint64_t sim_mul(uint64_t a, uint64_t b) {
    return a && b > UINT64_MAX / a ? UINT64_MAX : a * b;
}

#endif
