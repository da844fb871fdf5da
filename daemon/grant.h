/*
 * grant.h -- what one rig is told and when: the lock-step time grants
 * (one window in flight while the core allows it) and the commands that
 * must wait for the rig to stand still.  See grant.c for the design.
 *
 * Main loop thread only.
 */
#ifndef GRANT_H
#define GRANT_H

#include <stdint.h>

struct core_fx;
struct probed_rig;

#define GRANT_HELD_MAX	16	/* commands held at once (then sent anyway) */

/* A command held back (grant.c (3)): what the rig_*() call needs. */
struct grant_cmd {
	int		gc_kind;	/* enum core_fx_kind, CORE_FX_MOVE..RETRACT */
	uint64_t	gc_id, gc_after;
	int		gc_seg;
	double		gc_mm, gc_speed_mm_s;
};

/* A command effect of the core (MOVE..RETRACT): sent now or held. */
void	grant_command(struct probed_rig *pr, const struct core_fx *fx);

/*
 * The state stamped t_ns was released to the core, and its effects are
 * carried out: at the start of the window in flight, grant the next one
 * if the core allows it (grant.c (2)).
 * @retval 0 / -1 (the heartbeat was not written; logged)
 */
int	grant_on_state(struct probed_rig *pr, int64_t t_ns);

/*
 * The turn's end: send what is held once the rig stands where it must,
 * grant the next window(s) of a rig that used its time, keep the
 * heartbeat going.
 * @retval 0 / -1 (a DDS write failed; logged)
 */
int	grant_turn(struct probed_rig *pr);

/* Send everything held now, in order (the loop's end). */
void	grant_flush(struct probed_rig *pr);

/* Forget what is held, logged (the rig restarted: it was for the old one). */
void	grant_drop(struct probed_rig *pr);

#endif /* GRANT_H */
