/*
 * control.h -- the campaign queue in the store and the operator's
 * commands: the adapter between the store and HTTP's commands on one side
 * and the experiment core on the other.  Main loop thread only.
 */
#ifndef CONTROL_H
#define CONTROL_H

#include <stdint.h>

struct probed;
struct probed_rig;
struct probed_cmd;
struct probed_reply;
struct campaign_spec;

/*
 * Queue a campaign (the store assigns its id) and tell the core.
 * @retval the id, or -1 (logged)
 */
int64_t	control_queue(struct probed *pd, const struct campaign_spec *cs);

/*
 * Carry out an operator command, audit it (accepted or refused), and say
 * how it went in *r (an HTTP status and the error envelope).  The core's
 * effects are carried out by the caller (loop_effects()).
 */
void	control_command(struct probed *pd, const struct probed_cmd *c,
	    struct probed_reply *r);

/*
 * Answer the core's CORE_FX_LOAD_CAMPAIGN: the next unfinished campaign
 * from the store (trials left 'running' by a dead daemon are marked
 * interrupted first), or none.  A stored document that no longer parses
 * marks that campaign failed and takes the next.
 * @retval 0 / -1 (a store failure)
 */
int	control_load(struct probed_rig *pr);

/* At start-up: a safety stop left latched by an earlier run, to the core. */
void	control_restore_latch(struct probed_rig *pr);

/*
 * A command whose record the database could not take (a full disk): keep
 * its audit row, with the reply it got, to write once it can.
 */
void	control_audit_defer(struct probed *pd, const struct probed_reply *r);

/* Write the deferred audit rows.  @retval 0 (or none), -1 not yet */
int	control_audit_flush(struct probed *pd);

/* Queued campaigns, for /status (counted after every change). */
int	control_queued(struct probed *pd);

#endif /* CONTROL_H */
