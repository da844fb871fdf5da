/*
 * grant.c -- what one rig is told and when: lock-step time grants and the
 * commands that ride on them.
 *
 * Owns the grant schedule in struct probed_link (lk_granted_ns,
 * lk_granted_prev_ns) and the held commands (lk_held); sends heartbeats
 * and commands through rig.h.  Design notes:
 * (1) A simulated rig runs only inside the time the daemon grants it
 *     (protocol-defs/README.md, "Simulated time"), in windows of
 *     PROBED_GRANT_NS cut short at the trial's next deadline.  Whatever
 *     the core decides at a rig time t reaches the rig at the end of the
 *     window granted when it decided: the same rig time in every run, on
 *     any machine, provided that grant is itself a function of the data
 *     (and not of how the loop's turns happened to cut them).
 * (2) One window in flight.  A window is granted when the rig has used
 *     the last one (the drained grant, at the turn's end, after the
 *     core's timers ran).  Where core_may_run_ahead() allows it, the next
 *     window is granted already when the data reaches the start of the
 *     window in flight: at the release of that state (grant_on_state()),
 *     or at once with a drained grant.  Both are points of the data, so
 *     the schedule is the same in every run.  The simulator then computes
 *     the next window while the loop records this one; a rig runs at most
 *     GRANT_HORIZON_NS past the data the core has seen.
 * (3) Held commands.  A planned move chained behind another takes effect
 *     when that one completes: it may arrive any time before, and the
 *     core queues enough of them (core_trial.c (3)).  Anything else (a
 *     stop, a retract, a new sample, a first move) takes effect when the
 *     rig takes it, which must be a point of the data: while the rig may
 *     be running, such a command is held, with everything after it, and
 *     no more time is granted; once the rig stands at the end of what was
 *     granted (lk_hold_ns) they are sent, and time flows again.  A rig
 *     that vanished or gave no sign for GRANT_HOLD_WALL_NS of wall time
 *     gets what is held at once: a stop must never wait for a window
 *     that will not end.  A rig that restarted gets none of it: it was
 *     meant for the old incarnation (the core faults the trial anyway).
 * (4) A first state missed.  A rig states its clock when a new daemon's
 *     session begins, but a state is volatile: written before our reader
 *     had matched the rig's writer, it is lost, and a lock-step rig then
 *     stands still, stating nothing, while the core waits for a state
 *     before it starts anything.  So a lock-step rig seen for
 *     GRANT_NUDGE_NS with no state yet is granted 1 ms, once each
 *     GRANT_NUDGE_NS, and states its clock at the grant's end.
 * (5) A lapse while idle.  A lock-step rig stalled past its liveliness
 *     lease (a loaded host) while no trial runs writes nothing after it,
 *     so DDS never sees its writers alive again, and the core refuses a
 *     trial or a resume on a rig it holds lost: a state with no way out.
 *     So such a rig, still stating its status, gets the nudge of (4)
 *     too; its state at the grant's end brings its writers back.  No
 *     trial runs meanwhile, so no trial's data change.
 * A hardware rig runs free: grant -1, heartbeats every 50 ms, commands at
 * once.
 */
#include <inttypes.h>
#include <stdint.h>

#include "core.h"
#include "grant.h"
#include "log.h"
#include "loop.h"
#include "probed.h"
#include "rig.h"

#define GRANT_HEARTBEAT_NS	INT64_C(50000000)	/* contract: 50 ms */
#define GRANT_HORIZON_NS	(2 * PROBED_GRANT_NS)	/* (2) */
#define GRANT_HOLD_WALL_NS	INT64_C(5000000000)	/* (3) */
#define GRANT_NUDGE_NS		INT64_C(1000000000)	/* (4) */

static int
grant_send(struct probed_rig *pr, const struct grant_cmd *gc)
{
	uint64_t	id = 0;

	switch (gc->gc_kind) {
	case CORE_FX_MOVE:
		id = rig_move(pr->pr_rig, gc->gc_id, gc->gc_seg, gc->gc_mm,
		    gc->gc_speed_mm_s, gc->gc_after);
		break;
	case CORE_FX_STOP_ALL:
		id = rig_stop_all(pr->pr_rig, gc->gc_id);
		break;
	case CORE_FX_NEW_SAMPLE:
		id = rig_new_sample(pr->pr_rig, gc->gc_id);
		break;
	case CORE_FX_ACK_SAFETY:
		id = rig_ack_safety(pr->pr_rig, gc->gc_id);
		break;
	case CORE_FX_RETRACT:
		id = rig_retract(pr->pr_rig, gc->gc_id);
		break;
	default:
		break;
	}
	if (id == 0)
		log_warnx("rig: command %" PRIu64 " not sent", gc->gc_id);
	return id == 0 ? -1 : 0;
}

void
grant_flush(struct probed_rig *pr)
{
	struct probed_link	*lk = &pr->pr_link;
	int			 i;

	for (i = 0; i < lk->lk_nheld; i++)
		(void)grant_send(pr, &lk->lk_held[i]);
	lk->lk_nheld = 0;
	lk->lk_hold_ns = 0;
}

void
grant_drop(struct probed_rig *pr)
{
	struct probed_link	*lk = &pr->pr_link;

	if (lk->lk_nheld > 0)
		log_info("rig: %d held command(s) dropped: they were for the "
		    "rig's last incarnation", lk->lk_nheld);
	lk->lk_nheld = 0;
	lk->lk_hold_ns = 0;
}

void
grant_command(struct probed_rig *pr, const struct core_fx *fx)
{
	struct probed_link	*lk = &pr->pr_link;
	struct grant_cmd	 gc;

	gc.gc_kind = fx->fx_kind;
	gc.gc_id = fx->fx_cmd_id;
	gc.gc_after = fx->fx_after;
	gc.gc_seg = fx->fx_seg;
	gc.gc_mm = fx->fx_mm;
	gc.gc_speed_mm_s = fx->fx_speed;
	/* (3): a chained move, or a rig that stands still: now. */
	if (lk->lk_rig_hardware || (lk->lk_nheld == 0 &&
	    ((gc.gc_kind == CORE_FX_MOVE && gc.gc_after != 0) ||
	    lk->lk_granted_ns <= lk->lk_complete_ns))) {
		(void)grant_send(pr, &gc);
		return;
	}
	if (lk->lk_nheld == GRANT_HELD_MAX) {
		log_warnx("rig: %d commands held: sending them now",
		    lk->lk_nheld);
		grant_flush(pr);
		(void)grant_send(pr, &gc);
		return;
	}
	if (lk->lk_nheld == 0) {
		lk->lk_hold_ns = lk->lk_granted_ns;
		lk->lk_hold_mono = loop_mono_ns();
	}
	lk->lk_held[lk->lk_nheld++] = gc;
	lk->lk_ncmds_held++;
}

/* (1): a window from t, to the next whole window or the trial's deadline. */
static int64_t
grant_window_end(const struct probed_rig *pr, int64_t t_ns)
{
	int64_t	next, dl;

	next = t_ns + PROBED_GRANT_NS;
	next -= next % PROBED_GRANT_NS;
	dl = core_next_deadline(pr->pr_core);
	if (dl > t_ns && dl < next)
		next = dl;
	return next;
}

/* (2): may the window after the one in flight be granted now? */
static int
grant_ahead_ok(const struct probed_rig *pr)
{
	const struct probed_link	*lk = &pr->pr_link;

	return lk->lk_nheld == 0 && lk->lk_granted_ns <
	    core_next_deadline(pr->pr_core) &&
	    core_may_run_ahead(pr->pr_core, GRANT_HORIZON_NS);
}

static int
grant_send_hb(struct probed_rig *pr, int64_t until_ns)
{
	struct probed_link	*lk = &pr->pr_link;
	int64_t			 now = loop_mono_ns();

	lk->lk_granted_ns = until_ns;
	pr->pr_last_hb = now;
	lk->lk_grant_mono = now;
	return rig_heartbeat(pr->pr_rig, until_ns);
}

int
grant_on_state(struct probed_rig *pr, int64_t t_ns)
{
	struct probed_link	*lk = &pr->pr_link;

	if (lk->lk_rig_hardware || t_ns != lk->lk_granted_prev_ns ||
	    lk->lk_granted_ns <= t_ns || !grant_ahead_ok(pr))
		return 0;
	lk->lk_granted_prev_ns = lk->lk_granted_ns;
	lk->lk_ngrants[1]++;
	return grant_send_hb(pr, grant_window_end(pr, lk->lk_granted_ns));
}

int
grant_turn(struct probed_rig *pr)
{
	struct probed_link	*lk = &pr->pr_link;
	int64_t			 now = loop_mono_ns(), next;
	int			 first, lapsed;

	if (lk->lk_rig_hardware) {
		if (lk->lk_nheld > 0)
			grant_flush(pr);
		if (now - pr->pr_last_hb < GRANT_HEARTBEAT_NS)
			return 0;
		pr->pr_last_hb = now;
		return rig_heartbeat(pr->pr_rig, -1);
	}
	/* (3): the rig stands where it must (or will not get there). */
	if (lk->lk_nheld > 0 && (lk->lk_complete_ns >= lk->lk_hold_ns ||
	    lk->lk_granted_ns < lk->lk_hold_ns || !lk->lk_rig_seen ||
	    now - lk->lk_hold_mono > GRANT_HOLD_WALL_NS)) {
		if (lk->lk_complete_ns < lk->lk_hold_ns)
			log_warnx("rig: held commands sent before the rig "
			    "reached %.3f s (it is at %.3f s)",
			    (double)lk->lk_hold_ns * 1e-9,
			    (double)lk->lk_complete_ns * 1e-9);
		grant_flush(pr);
	}
	/*
	 * No time while a trial waits for its sample or its pre-flight
	 * check: the simulator would run on and send samples before the
	 * trial could use them.
	 */
	if (lk->lk_nheld == 0 && core_wants_time(pr->pr_core) &&
	    lk->lk_complete_ns >= lk->lk_granted_ns) {
		/* The rig's clock may be ahead of our last grant (a rig that
		 * served another daemon before): grant from where it is. */
		next = grant_window_end(pr, lk->lk_complete_ns);
		lk->lk_granted_prev_ns = lk->lk_complete_ns;
		lk->lk_granted_ns = next;
		lk->lk_ngrants[0]++;
		if (grant_ahead_ok(pr)) {	/* (2): and the next one */
			lk->lk_granted_prev_ns = next;
			next = grant_window_end(pr, next);
			lk->lk_ngrants[1]++;
		}
		return grant_send_hb(pr, next);
	}
	/* (4), (5): a lock-step rig that owes a state gets 1 ms for one */
	first = !lk->lk_seq_synced;
	lapsed = pr->pr_core->co_rig_alive == 0 &&
	    !core_trial_active(pr->pr_core);
	if ((first || lapsed) && lk->lk_rig_seen && lk->lk_nheld == 0 &&
	    lk->lk_complete_ns >= lk->lk_granted_ns &&
	    now - lk->lk_nudge_mono >= GRANT_NUDGE_NS) {
		if (first)
			log_info("rig: no state from the rig yet: 1 ms of time "
			    "granted for one");
		else if (lk->lk_nudge_mono < lk->lk_alive_mono)	/* once a lapse */
			log_info("rig: its liveliness lapsed while idle: 1 ms "
			    "of time granted for a state");
		lk->lk_nudge_mono = now;
		lk->lk_granted_prev_ns = lk->lk_granted_ns;
		return grant_send_hb(pr, lk->lk_granted_ns + INT64_C(1000000));
	}
	if (now - pr->pr_last_hb >= GRANT_HEARTBEAT_NS) {
		pr->pr_last_hb = now;
		return rig_heartbeat(pr->pr_rig, lk->lk_granted_ns);
	}
	return 0;
}
