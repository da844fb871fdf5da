/*
 * runner.h -- run the campaign queue: take the next unfinished campaign,
 * schedule its trials, start them one at a time, replace the ones that did
 * not complete, and end the campaign with a status and a reason.
 */
#ifndef RUNNER_H
#define RUNNER_H

#include <stdint.h>

struct probed;
struct campaign_spec;

/*
 * Advance the queue as far as it can go now: called by the main loop after
 * rig time advanced and on wake-ups.  Never blocks.
 * @retval 0 / -1 (a store failure, logged)
 */
int	runner_step(struct probed *pd);

/*
 * Queue a campaign (the store assigns its id).
 * @retval the id, or -1
 */
int64_t	runner_queue(struct probed *pd, const struct campaign_spec *cs);

struct probed_cmd;
struct probed_reply;

/*
 * Carry out an operator command (submit, pause, resume, stop, abort,
 * delete), audit it, and say how it went in *r (an HTTP status and the
 * error envelope).  Pause and stop take effect after the current trial;
 * abort stops motion at once and retracts.
 */
void	runner_command(struct probed *pd, const struct probed_cmd *c,
	    struct probed_reply *r);

/*
 * The last command's audit row did not reach the database (its commit
 * failed): keep it, with the reply the operator got, for
 * runner_audit_flush().  At most PROBED_AUDIT_BACKLOG rows wait; beyond,
 * the oldest is dropped (and logged).
 * @param[in] r  the reply sent instead (503, and why)
 */
void	runner_audit_defer(struct probed *pd, const struct probed_reply *r);

/*
 * Write the rows runner_audit_defer() kept, in a transaction of their own
 * (only when no other is open).
 * @retval 0 written (or none waiting)
 * @retval -1 not now: the database still refuses, or a transaction is open
 */
int	runner_audit_flush(struct probed *pd);

/*
 * Latch a safety stop: remember it in the store (it survives a restart),
 * pause the running campaign, and refuse inward motion until an operator
 * acknowledges it and resumes.  Idempotent.
 */
void	runner_latch(struct probed *pd, int64_t trial_id, const char *reason);

/* At start-up: restore a safety stop left latched by an earlier run. */
void	runner_restore_latch(struct probed *pd);

#endif /* RUNNER_H */
