/*
 * ids.h -- the random ids of the contract: a daemon's session and a rig's
 * incarnation (protocol-defs/README.md, "Sessions and restarts").
 */
#ifndef IDS_H
#define IDS_H

#include <stdint.h>

/* A random 64-bit id, never 0 (from /dev/urandom; the clock if it fails). */
uint64_t ids_random(void);

#endif /* IDS_H */
