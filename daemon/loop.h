/*
 * loop.h -- the main loop: the one thread that owns the experiment, and
 * the adapter between the rig link, the store and the core (core/core.h).
 */
#ifndef LOOP_H
#define LOOP_H

#include <stdint.h>

struct probed;
struct probed_rig;

/*
 * Wait for the rig, then run the campaign queue until a stop is requested
 * (*pd_stop) or, with --once, until the queue is empty.
 * @retval 0 stopped as asked
 * @retval -1 no rig, or a DDS or store failure (logged)
 */
int	loop_run(struct probed *pd);

/*
 * Carry out the core's effects, in order, then clear them (main loop
 * thread; also after a command).  Effects that load a campaign may append
 * more: they are carried out too.
 */
void	loop_effects(struct probed_rig *pr);

/* Open the writer's transaction (lazily).  @retval 0 / -1 (noted) */
int	loop_tx(struct probed *pd);
/*
 * Write the campaign statuses of pr the store refused before (loop.c).
 * @retval 0 none is left, -1 the store refuses still
 */
int	loop_status_flush(struct probed_rig *pr);

/*
 * A write refused without an SQLite error (a trial row missing, out of
 * memory): log why (printf-style) and keep it as the store's failure,
 * handled as any failed write at the end of the turn (the first reason
 * of a turn is kept).
 */
void	loop_write_refused(struct probed *pd, const char *fmt, ...)
	    __attribute__((format(printf, 2, 3)));

/* The store's id of the core's current trial, or 0. */
int64_t	loop_trial_id(const struct probed_rig *pr);

/* CLOCK_MONOTONIC in ns. */
int64_t	loop_mono_ns(void);

#endif /* LOOP_H */
