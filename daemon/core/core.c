/*
 * core.c -- the core's front: the rig as last reported, the events that
 * come from it and from time, operator commands, the effects list, and
 * what the core shows (state, reason and next step, ETA).  The two state
 * machines live in core_trial.c and core_campaign.c.
 *
 * Owns struct core.  Pure: no I/O, no clock; see core.h.
 * Invariants:
 * (1) The campaign machine is stepped (CORE_CE_IDLE) once per tick and
 *     after a campaign is loaded, never in the middle of a batch of
 *     samples: a trial that ends on a state sees the rest of its batch
 *     before the next one starts, the same in every run.
 * (2) Nothing moves inward while a safety stop is latched or a store write
 *     failed: the pre-flight check refuses it, and resume is refused.
 * (3) Every stop ends with the probe out of the tissue: see
 *     core_guard_surface().
 * (4) After a refused write the core's copy of the campaign may hold what
 *     the store lacks (a trial row never written or rolled back, a trial's
 *     end lost): the resume loads the campaign again from the store
 *     (core_camp_reload()), so the store is the truth again before
 *     anything more is scheduled, exactly as after a restart.
 */
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core_int.h"

const char *const core_result_names[CORE_R_N] = {
	"done", "accepted", "conflict", "not_running", "safety_latched",
	"rig_unavailable", "sample_used"
};

/* --- effects -------------------------------------------------------------- */

struct core_fx *
core_fx_add(struct core *c, enum core_fx_kind k)
{
	struct core_fx	*fx;

	if (c->co_nfx == c->co_fxcap) {
		size_t	n = c->co_fxcap ? c->co_fxcap * 2 : 64;

		if ((fx = realloc(c->co_fx, n * sizeof(*fx))) == NULL) {
			c->co_oom = 1;
			return NULL;
		}
		c->co_fx = fx;
		c->co_fxcap = n;
	}
	fx = &c->co_fx[c->co_nfx++];
	memset(fx, 0, offsetof(struct core_fx, fx_reason));
	fx->fx_reason[0] = '\0';
	fx->fx_plan = (struct plan_spec){ 0 };
	fx->fx_hold_s = 0;
	fx->fx_method_idx = 0;
	fx->fx_result = NULL;
	fx->fx_rows = NULL;
	fx->fx_nrows = 0;
	fx->fx_src = 0;
	fx->fx_disp = NULL;
	fx->fx_kind = k;
	fx->fx_seq = -1;
	fx->fx_t_ns = -1;
	return fx;
}

struct core_fx *
core_fx_trial(struct core *c, enum core_fx_kind k)
{
	struct core_fx	*fx;

	if ((fx = core_fx_add(c, k)) != NULL) {
		fx->fx_campaign = c->co_camp.cp_id;
		fx->fx_seq = c->co_trial.tr_seq;
	}
	return fx;
}

const struct core_fx *
core_effects(const struct core *c, size_t *n)
{
	*n = c->co_nfx;
	return c->co_fx;
}

void
core_effects_clear(struct core *c)
{
	c->co_nfx = 0;
	c->co_narena = 0;
	c->co_ndisp = 0;
	c->co_nresults = 0;
}

void
core_log(struct core *c, int level, const char *fmt, ...)
{
	struct core_fx	*fx;
	va_list		 ap;

	if ((fx = core_fx_add(c, CORE_FX_LOG)) == NULL)
		return;
	fx->fx_level = level;
	va_start(ap, fmt);
	vsnprintf(fx->fx_reason, sizeof(fx->fx_reason), fmt, ap);
	va_end(ap);
}

void
core_event(struct core *c, int64_t t_ns, enum vocab_event kind,
    const char *detail)
{
	struct core_fx	*fx;

	if ((fx = core_fx_add(c, CORE_FX_EVENT)) == NULL)
		return;
	fx->fx_campaign = c->co_camp.cp_id;
	fx->fx_seq = CORE_T_IS_ACTIVE(c->co_trial.tr_state) ||
	    c->co_trial.tr_state == CORE_T_DONE ? c->co_trial.tr_seq : -1;
	fx->fx_t_ns = t_ns;
	snprintf(fx->fx_text, sizeof(fx->fx_text), "%s", vocab_event_names[kind]);
	if (detail != NULL)
		snprintf(fx->fx_reason, sizeof(fx->fx_reason), "%s", detail);
}

static void	core_retract_sent(struct core *, uint64_t);

uint64_t
core_rig_move(struct core *c, int seg, double target_mm, double speed_mm_s,
    uint64_t after)
{
	struct core_fx	*fx;

	if ((fx = core_fx_add(c, CORE_FX_MOVE)) == NULL)
		return 0;
	fx->fx_cmd_id = ++c->co_cmd_id;
	fx->fx_seg = seg;
	fx->fx_mm = target_mm;
	fx->fx_speed = speed_mm_s;
	fx->fx_after = after;
	return fx->fx_cmd_id;
}

uint64_t
core_rig_plain(struct core *c, enum core_fx_kind k)
{
	struct core_fx	*fx;
	uint64_t	 id;

	if ((fx = core_fx_add(c, k)) == NULL)
		return 0;
	id = fx->fx_cmd_id = ++c->co_cmd_id;
	/*
	 * (3): a stop-all cancels a retraction under way on the rig; nothing
	 * may stop a probe on its way out, so the retraction is sent again.
	 */
	if (k == CORE_FX_STOP_ALL && c->co_retract_cmd != 0 &&
	    c->co_retract_failed[0] == '\0' &&
	    (fx = core_fx_add(c, CORE_FX_RETRACT)) != NULL) {
		core_retract_sent(c, fx->fx_cmd_id = ++c->co_cmd_id);
	}
	return id;
}

/* --- lifecycle ---------------------------------------------------------- */

int
core_init(struct core *c, const struct core_config *cfg)
{
	memset(c, 0, sizeof(*c));
	c->co_cfg = *cfg;
	c->co_free_mb = -1;
	core_trial_reset(&c->co_trial);
	return 0;
}

void
core_free(struct core *c)
{
	core_trial_free(&c->co_trial);
	free(c->co_camp.cp_trials);
	free(c->co_fx);
	free(c->co_arena);
	free(c->co_disp);
	free(c->co_results);
	memset(c, 0, sizeof(*c));
}

void
core_restore_latch(struct core *c, const char *reason)
{
	c->co_latched = 1;
	snprintf(c->co_latch_reason, sizeof(c->co_latch_reason), "%s", reason);
	core_log(c, 1, "a safety stop is still latched (%s): nothing moves "
	    "inward until it is acknowledged (POST /safety/ack) and the "
	    "campaign resumed", reason);
}

int
core_trial_active(const struct core *c)
{
	return CORE_T_IS_ACTIVE(c->co_trial.tr_state);
}

/* Is the trial moving the probe by its plan (insert, hold, retract)? */
static int
core_in_motion(const struct core *c)
{
	enum core_trial_state	s = c->co_trial.tr_state;

	return s == CORE_T_INSERT || s == CORE_T_HOLD || s == CORE_T_RETRACT;
}

int
core_at_surface(double pos_mm)
{
	/* A position that is not a number is not known: not there. */
	return fabs(pos_mm) <= VOCAB_SURFACE_MM;
}

int
core_inside(const struct core *c, int *seg)
{
	int	s;

	for (s = 0; s < CORE_NSEG; s++)
		if (!core_at_surface(c->co_pos_mm[s])) {
			*seg = s;
			return 1;
		}
	return 0;
}

/*
 * (3): retract id went to the rig now: its budget starts, and the rig's
 * statuses count from the newest rig time we have seen (complete time, or
 * a later sample) whether it took it.
 */
static void
core_retract_sent(struct core *c, uint64_t id)
{
	c->co_retract_cmd = id;
	c->co_retract_t0_ns = c->co_complete_ns;
	c->co_retract_nstat = 0;
	c->co_retract_seen_ns = c->co_last_force_t_ns > c->co_complete_ns ?
	    c->co_last_force_t_ns : c->co_complete_ns;
}

/*
 * (3) Every stop ends safe: whenever no trial moves the probe by its plan
 * and the rig reports it inside (a fault, a watchdog stop, a safety stop,
 * a daemon restart), it is retracted (CMD_RETRACT), and nothing else
 * starts until the rig reports it at the surface.  A rig that completes
 * the retraction with the probe still inside cannot retract: that is said,
 * and an operator decides.
 * @retval 1 the probe is inside (the caller waits), 0 at the surface
 */
static int
core_guard_surface(struct core *c)
{
	char	why[200];
	int	seg = 0, s, done = 1;

	if (!c->co_state_seen || core_in_motion(c))
		return 0;
	if (!core_inside(c, &seg)) {
		if (c->co_retract_cmd != 0) {
			core_log(c, 0, "rig: the probe is at the surface");
			core_event(c, c->co_complete_ns, VOCAB_EV_RETRACT,
			    "the probe is at the surface");
		}
		c->co_retract_cmd = 0;
		c->co_retract_failed[0] = '\0';
		return 0;
	}
	if (!c->co_rig_seen || c->co_rig_alive == 0)
		return 1;	/* the rig is not there to be told */
	if (c->co_retract_cmd == 0) {
		snprintf(c->co_retract_why, sizeof(c->co_retract_why), "the "
		    "probe was left inside (segment %d at %.2f mm): retracting",
		    seg, c->co_pos_mm[seg]);
		core_retract_sent(c, core_rig_plain(c, CORE_FX_RETRACT));
		c->co_retract_resends = 0;
		core_log(c, 1, "rig: %s", c->co_retract_why);
		core_event(c, c->co_complete_ns, VOCAB_EV_RETRACT,
		    c->co_retract_why);
		return 1;
	}
	for (s = 0; s < CORE_NSEG; s++)
		if (c->co_done_id[s] < c->co_retract_cmd)
			done = 0;
	/*
	 * Not taken: a rig back from a stall may say it is alive before our
	 * command writer has found it again, and a command written meanwhile
	 * is lost.  Two statuses since, neither counting it among the
	 * commands accepted: send it again (its budget starts again too), a
	 * few times.
	 */
	if (!done && c->co_retract_nstat >= CORE_RETRACT_NSTAT &&
	    c->co_retract_resends < CORE_RETRACT_RESENDS &&
	    c->co_retract_failed[0] == '\0') {
		c->co_retract_resends++;
		core_log(c, 1, "rig: %d statuses since the retract do not "
		    "count it as taken: sending it again", c->co_retract_nstat);
		core_retract_sent(c, core_rig_plain(c, CORE_FX_RETRACT));
		return 1;
	}
	if (!done && c->co_complete_ns - c->co_retract_t0_ns >
	    core_retract_budget_ns(c) && c->co_retract_failed[0] == '\0') {
		snprintf(why, sizeof(why), "the rig cannot retract: segment %d "
		    "still at %.2f mm %.0f s after CMD_RETRACT", seg,
		    c->co_pos_mm[seg], (double)(c->co_complete_ns -
		    c->co_retract_t0_ns) * 1e-9);
		snprintf(c->co_retract_failed, sizeof(c->co_retract_failed), "%s",
		    why);
		core_log(c, 1, "rig: %s", why);
		core_event(c, c->co_complete_ns, VOCAB_EV_RETRACT_FAILED, why);
	} else if (done && c->co_retract_failed[0] == '\0') {
		snprintf(why, sizeof(why), "the rig cannot retract: it completed "
		    "the retraction with segment %d at %.2f mm", seg,
		    c->co_pos_mm[seg]);
		snprintf(c->co_retract_failed, sizeof(c->co_retract_failed), "%s",
		    why);
		core_log(c, 1, "rig: %s", why);
		core_event(c, c->co_complete_ns, VOCAB_EV_RETRACT_FAILED, why);
	}
	return 1;
}

/* (1): a finished trial is counted, then the campaign decides. */
static void
core_step(struct core *c)
{
	struct core_trial	*t = &c->co_trial;
	struct core_campaign	*cp = &c->co_camp;
	enum core_camp_state	 before;
	int			 n;

	if (core_trial_active(c) || !c->co_rig_seen)
		return;
	if (t->tr_state == CORE_T_DONE) {
		if (cp->cp_id != 0 && t->tr_seq < cp->cp_ntrials)
			cp->cp_trials[t->tr_seq].ctr_status = t->tr_end_status;
		if (t->tr_pause_campaign && cp->cp_id != 0 &&
		    cp->cp_state != CORE_C_STOPPING &&
		    cp->cp_state != CORE_C_ABORTING) {
			/* A rig fault or safety stop: an operator decides. */
			snprintf(cp->cp_reason, sizeof(cp->cp_reason), "%s",
			    t->tr_reason);
			(void)core_camp_fsm(c, CORE_CE_HALT);
		}
		core_trial_reset(t);
	}
	if (!c->co_state_seen)
		return;		/* (3): where the probe is is not known yet */
	if (core_guard_surface(c))
		return;		/* (3): nothing starts with the probe inside */
	if (c->co_duplicate[0] != '\0')
		return;		/* two rigs answer to one id: nothing starts */
	for (n = 0; n < 4 && !core_trial_active(c); n++) {
		before = cp->cp_state;
		if (core_camp_fsm(c, CORE_CE_IDLE) == -1 ||
		    cp->cp_state == before)
			break;
	}
}

/* --- the rig ---------------------------------------------------------- */

void
core_on_rig_seen(struct core *c, int64_t t_ns, int hardware)
{
	c->co_rig_seen = 1;
	c->co_rig_hardware = hardware;
	c->co_complete_ns = t_ns;
	c->co_state_max_ns = t_ns;	/* a new incarnation's clock */
	c->co_back_told = 0;
	if (c->co_rig_alive == 0)
		c->co_rig_alive = 1;
}

void
core_on_rig_clock(struct core *c, int64_t t_ns)
{
	char	why[240];
	int64_t	delta = t_ns - c->co_complete_ns;

	snprintf(why, sizeof(why), "rig time went back %.3f s: a state at "
	    "%.3f s after one at %.3f s (contract R20): the rig's clock was "
	    "set back; time goes on from its new clock",
	    (double)(c->co_state_max_ns - t_ns) * 1e-9, (double)t_ns * 1e-9,
	    (double)c->co_state_max_ns * 1e-9);
	core_log(c, 1, "rig: %s", why);
	core_event(c, c->co_complete_ns, VOCAB_EV_TIME_BACKWARDS, why);
	/* Its records would be on two clocks. */
	if (core_trial_active(c) && c->co_trial.tr_state != CORE_T_LOADING)
		core_trial_fault(c, c->co_complete_ns, why);
	c->co_complete_ns = c->co_state_max_ns = t_ns;
	/* A retract under way: its budget counts on, on the new clock. */
	if (c->co_retract_cmd != 0) {
		c->co_retract_t0_ns += delta;
		c->co_retract_seen_ns += delta;
	}
	if (c->co_last_force_t_ns > t_ns)
		c->co_last_force_t_ns = t_ns;
	if (c->co_last_disp_t_ns > t_ns)
		c->co_last_disp_t_ns = t_ns;
}

void
core_on_rig_restart(struct core *c)
{
	core_log(c, 1, "rig: a new incarnation of the rig (it restarted)");
	if (core_trial_active(c))
		core_trial_fault(c, c->co_complete_ns, "rig restarted during the "
		    "trial");
	c->co_rig_seen = 0;
	c->co_force_flowing = 0;
}

void
core_on_status(struct core *c, const struct core_status_ev *ev)
{
	struct core_trial	*t = &c->co_trial;
	char			 why[200];

	c->co_rig_hardware = ev->se_hardware;
	c->co_limits = ev->se_limits;
	/*
	 * (3): one more status that does not count the retract as taken,
	 * stamped after everything we had seen of the rig when we sent it
	 */
	if (ev->se_ours && c->co_retract_cmd != 0 &&
	    ev->se_t_ns > c->co_retract_seen_ns)
		c->co_retract_nstat = ev->se_last_cmd_id < c->co_retract_cmd ?
		    c->co_retract_nstat + 1 : 0;
	if (ev->se_safety_latched && !c->co_latched) {
		/* The rig's own interlock tripped: a safety stop here too. */
		snprintf(why, sizeof(why), "rig: %.150s", ev->se_fault);
		if (!core_trial_active(c) || t->tr_state == CORE_T_RETRACT ||
		    t->tr_state == CORE_T_LOADING)
			core_latch(c, why);
		else {
			snprintf(t->tr_reason, sizeof(t->tr_reason), "rig safety "
			    "stop: %.120s", ev->se_fault);
			(void)core_trial_fsm(c, CORE_TE_SAFETY, ev->se_t_ns);
		}
	} else if (ev->se_fault[0] != '\0' && !ev->se_safety_latched &&
	    core_trial_active(c)) {
		snprintf(why, sizeof(why), "rig fault: %.140s", ev->se_fault);
		core_trial_fault(c, ev->se_t_ns, why);
	}
	if (ev->se_sample_loaded && ev->se_ours)
		core_trial_on_sample(c, ev);
	/* A simulator that now holds another sample than the trial's. */
	if (!c->co_rig_hardware && core_trial_active(c) &&
	    t->tr_state != CORE_T_LOADING && ev->se_ours &&
	    strcmp(ev->se_sample_id, t->tr_sample_id) != 0) {
		snprintf(why, sizeof(why), "the rig reports sample \"%.40s\", "
		    "not the trial's \"%.40s\"", ev->se_sample_id,
		    t->tr_sample_id);
		core_event(c, ev->se_t_ns, VOCAB_EV_FOREIGN_SAMPLE, why);
		core_trial_fault(c, ev->se_t_ns, why);
	}
	snprintf(c->co_sample_id, sizeof(c->co_sample_id), "%s",
	    ev->se_sample_id);
}

void
core_on_state(struct core *c, const struct core_state_ev *ev)
{
	char	why[200];
	int	s;

	/*
	 * Rig time that goes back (contract R20): the daemon's time only
	 * moves forward, so every budget and the hold stop until the rig's
	 * clock is past where it was.  Said once a rig incarnation (a bad
	 * clock would say it at every state); far back, the trial faults.
	 */
	if (c->co_state_seen && ev->te_t_ns < c->co_state_max_ns) {
		int64_t	back = c->co_state_max_ns - ev->te_t_ns;

		snprintf(why, sizeof(why), "rig time went back %.3f s: a state "
		    "at %.3f s after one at %.3f s (contract R20; or the rig "
		    "restarted)", (double)back * 1e-9, (double)ev->te_t_ns *
		    1e-9, (double)c->co_state_max_ns * 1e-9);
		if (!c->co_back_told) {
			c->co_back_told = 1;
			core_log(c, 1, "rig: %s", why);
			core_event(c, c->co_complete_ns,
			    VOCAB_EV_TIME_BACKWARDS, why);
		}
		if (back >= CORE_BACK_FAULT_NS && core_trial_active(c) &&
		    c->co_trial.tr_state != CORE_T_LOADING)
			core_trial_fault(c, c->co_complete_ns, why);
		/*
		 * Far back, a new clock from here (a free-running rig's link
		 * has said so already: core_on_rig_clock()): every trial
		 * until the old one is caught up would fault at once.
		 */
		if (back >= CORE_BACK_FAULT_NS)
			c->co_state_max_ns = ev->te_t_ns;
	} else
		c->co_state_max_ns = ev->te_t_ns;

	/*
	 * A position or speed that is not a number (a failed encoder): where
	 * the probe is is not known.  The segment counts as inside (nothing
	 * starts, a sample is refused, the probe is retracted), a running
	 * trial faults, and nothing of the state is recorded.
	 */
	for (s = 0; s < CORE_NSEG; s++)
		if (!isfinite(ev->te_pos_mm[s]) ||
		    !isfinite(ev->te_vel_mm_s[s]))
			break;
	if (s < CORE_NSEG) {
		snprintf(why, sizeof(why), "the rig reported segment %d at "
		    "%g mm, %g mm/s: where the probe is is not known", s,
		    ev->te_pos_mm[s], ev->te_vel_mm_s[s]);
		if (!c->co_pos_unknown)
			core_log(c, 1, "rig: %s", why);
		c->co_pos_unknown = 1;
		for (s = 0; s < CORE_NSEG; s++)
			c->co_pos_mm[s] = isfinite(ev->te_pos_mm[s]) ?
			    ev->te_pos_mm[s] : NAN;
		c->co_state_seen = 1;
		if (core_trial_active(c) &&
		    c->co_trial.tr_state != CORE_T_LOADING)
			core_trial_fault(c, c->co_complete_ns, why);
		return;
	}
	if (c->co_pos_unknown)
		core_log(c, 0, "rig: every segment's position is known again");
	c->co_pos_unknown = 0;
	memcpy(c->co_pos_mm, ev->te_pos_mm, sizeof(c->co_pos_mm));
	memcpy(c->co_done_id, ev->te_completed, sizeof(c->co_done_id));
	c->co_state_seen = 1;
	core_trial_flush(c);
	core_trial_on_state(c, ev);
}

void
core_on_batch_end(struct core *c)
{
	core_trial_flush(c);
}

void
core_on_liveliness(struct core *c, unsigned int alive)
{
	unsigned int	was = c->co_rig_alive;

	c->co_rig_alive = alive;
	/*
	 * Lost, or back after a lapse: only force that comes from now on
	 * says the stream flows (what was in flight before is not the
	 * writer's new match).
	 */
	if (alive == 0 || was == 0)
		c->co_force_flowing = 0;
	core_log(c, 0, "rig: %u live writer(s) of segment state", alive);
	/*
	 * (3) A rig back after a lapse (stalled, hung) may never have got the
	 * retract sent meanwhile: DDS drops what a writer holds for a reader
	 * it lost, and commands are volatile.  Send it again (its budget
	 * starts again too).
	 */
	if (was == 0 && alive > 0 && c->co_retract_cmd != 0) {
		core_log(c, 1, "rig: back after a lapse, the probe still inside: "
		    "retracting again");
		c->co_retract_cmd = 0;
		c->co_retract_failed[0] = '\0';
	}
	/* During the daemon's own stall the verdict waits (core_on_tick). */
	if (alive == 0 && core_trial_active(c) && !c->co_stalled)
		core_trial_fault(c, c->co_complete_ns, "rig lost: its liveliness "
		    "lapsed (vanished or hung)");
}

void
core_on_stall(struct core *c, int64_t ms)
{
	char	why[128];

	c->co_stalled = 1;
	/* A sample's wait for force does not count the daemon's own stall. */
	if (c->co_force_waiting)
		c->co_force_wait_mono_ns += ms * INT64_C(1000000);
	snprintf(why, sizeof(why), "the daemon did not run for %lld ms (its "
	    "own stall or the machine's): not the rig's", (long long)ms);
	core_log(c, 1, "%s", why);
	core_event(c, c->co_complete_ns, VOCAB_EV_DAEMON_STALL, why);
}

void
core_on_deadline(struct core *c, const char *topic, int deadline_ms)
{
	char	why[128];

	if (c->co_stalled) {
		core_log(c, 0, "rig: the %s deadline passed while the daemon "
		    "stalled: not the rig's", topic);
		return;
	}
	/*
	 * Only a stream that ran and then stopped: one that never started
	 * is the silence watch's (a reader's first deadline may pass before
	 * its writer's first sample).
	 */
	if (!c->co_rig_hardware || !core_trial_active(c) ||
	    c->co_trial.tr_state == CORE_T_LOADING ||
	    c->co_trial.tr_state == CORE_T_PREFLIGHT ||
	    c->co_trial.tr_nforce == 0)
		return;
	snprintf(why, sizeof(why), "rig silent: the %.40s deadline (%d ms) "
	    "was missed", topic, deadline_ms);
	core_trial_fault(c, c->co_complete_ns, why);
}

void
core_on_duplicate_rig(struct core *c, const char *why)
{
	struct core_campaign	*cp = &c->co_camp;

	if (why == NULL) {
		if (c->co_duplicate[0] != '\0')
			core_log(c, 0, "rig: one rig of that id is left; resume "
			    "when ready");
		c->co_duplicate[0] = '\0';
		return;
	}
	if (c->co_duplicate[0] != '\0')
		return;		/* said once */
	snprintf(c->co_duplicate, sizeof(c->co_duplicate), "%s", why);
	core_log(c, 1, "rig: %s", why);
	core_event(c, c->co_complete_ns, VOCAB_EV_FOREIGN_RIG, why);
	(void)core_rig_plain(c, CORE_FX_STOP_ALL);
	if (core_trial_active(c))
		core_trial_fault(c, c->co_complete_ns, why);
	if (cp->cp_id != 0 && cp->cp_state != CORE_C_PAUSED) {
		snprintf(cp->cp_reason, sizeof(cp->cp_reason), "%.150s", why);
		(void)core_camp_fsm(c, CORE_CE_HALT);
	}
}

void
core_on_store_failed(struct core *c, const char *why)
{
	struct core_campaign	*cp = &c->co_camp;
	int			 again = c->co_error[0] != '\0';

	/*
	 * A database that stays locked fails every turn until it is free:
	 * the failure is handled once.  Above all a retraction under way
	 * (the way out, (3)) is not stopped: a stop-all at every failure
	 * stopped it again and again, and the guard sent it again.
	 */
	if (!again)
		core_log(c, 1, "%s; motion stopped", why);
	snprintf(c->co_error, sizeof(c->co_error), "%s", why);
	/*
	 * A load that failed (the database locked, say) answered nothing:
	 * ask again a second on (the host's time: the database is the
	 * host's, and an idle lock-step rig's clock stands still), or at the
	 * next submission, or no campaign ever runs.
	 */
	if (c->co_loading) {
		c->co_loading = 0;
		c->co_load_retry_ns = c->co_mono_ns + CORE_LOAD_RETRY_NS;
	}
	if (c->co_retract_cmd == 0 && (!again || core_in_motion(c)))
		(void)core_rig_plain(c, CORE_FX_STOP_ALL);
	if (core_trial_active(c))
		core_trial_fault(c, c->co_complete_ns, why);
	if (cp->cp_id != 0 && (!again || cp->cp_state != CORE_C_PAUSED)) {
		snprintf(cp->cp_reason, sizeof(cp->cp_reason), "%.150s", why);
		(void)core_camp_fsm(c, CORE_CE_HALT);
	}
}

/*
 * Does a confirmed sample wait for the rig's force stream (lost, or not
 * yet seen) before its trial starts?
 */
static int
core_sample_waits(const struct core *c)
{
	return c->co_trial.tr_state == CORE_T_LOADING && c->co_rig_hardware &&
	    c->co_pending_sample[0] != '\0' && !c->co_force_flowing;
}

/*
 * A rig that stopped sending, or never started: DDS liveliness does not
 * fire for a writer that never appeared, so watch the force stream itself
 * (monotonic time: the lease for a free-running rig, 5 x lease while the
 * daemon grants time).
 */
static void
core_watch_silence(struct core *c, const struct core_tick *tk)
{
	const struct core_trial	*t = &c->co_trial;
	int64_t			 lease = c->co_cfg.cf_lease_ns, last;
	char			 why[160];

	/* A sample waiting for force: said once, a fault if it never comes. */
	if (core_sample_waits(c)) {
		if (!c->co_force_waiting) {
			c->co_force_waiting = 1;
			c->co_force_wait_mono_ns = tk->tk_mono_ns;
			core_log(c, 1, "campaign %" PRId64 " trial %d: sample %s "
			    "waits for the rig's force stream", c->co_camp.cp_id,
			    t->tr_seq + 1, c->co_pending_sample);
		} else if (tk->tk_mono_ns - c->co_force_wait_mono_ns >
		    CORE_FORCE_WAIT_NS) {
			c->co_force_waiting = 0;
			snprintf(why, sizeof(why), "rig silent: no force sample "
			    "in %.0f s of waiting with sample %.40s confirmed "
			    "(the force stream did not come back)",
			    (double)(tk->tk_mono_ns - c->co_force_wait_mono_ns) *
			    1e-9, c->co_pending_sample);
			core_trial_fault(c, c->co_complete_ns, why);
		}
		return;
	}
	c->co_force_waiting = 0;
	if (t->tr_state != CORE_T_TARE && t->tr_state != CORE_T_INSERT &&
	    t->tr_state != CORE_T_HOLD && t->tr_state != CORE_T_RETRACT)
		return;
	if (!c->co_rig_hardware)
		lease *= 5;
	/* Silence counts from the trial's start, and from our last grant. */
	last = tk->tk_last_rx_mono_ns;
	if (last < t->tr_start_mono_ns)
		last = t->tr_start_mono_ns;
	if (!c->co_rig_hardware && last < tk->tk_grant_mono_ns)
		last = tk->tk_grant_mono_ns;
	if (tk->tk_mono_ns - last <= lease)
		return;
	snprintf(why, sizeof(why), "rig silent: no force sample for %.0f ms%s",
	    (double)(tk->tk_mono_ns - last) * 1e-6, t->tr_nforce == 0 ?
	    " (the stream never started)" : "");
	core_trial_fault(c, c->co_complete_ns, why);
}

void
core_on_tick(struct core *c, const struct core_tick *tk)
{
	int	advanced = tk->tk_complete_ns > c->co_complete_ns;

	if (advanced)
		c->co_complete_ns = tk->tk_complete_ns;
	c->co_mono_ns = tk->tk_mono_ns;
	c->co_free_mb = tk->tk_free_mb;
	c->co_stalled = tk->tk_stalled;
	/*
	 * After the daemon's own stall the rig's time ran on unseen: a move's
	 * time budget counts again from now (a stuck segment is still caught,
	 * a budget later).
	 */
	if (c->co_stalled && advanced)
		c->co_trial.tr_move_start_ns = tk->tk_complete_ns;
	/* A verdict a stall held back: the rig is still not there. */
	if (!c->co_stalled && c->co_rig_alive == 0 && core_trial_active(c) &&
	    c->co_trial.tr_state != CORE_T_LOADING)
		core_trial_fault(c, c->co_complete_ns, "rig lost: its liveliness "
		    "lapsed (vanished or hung)");
	if (c->co_trial.tr_state != CORE_T_PREFLIGHT)
		core_trial_tick(c, advanced);
	core_watch_silence(c, tk);
	if (c->co_trial.tr_state == CORE_T_PREFLIGHT)
		core_trial_tick(c, advanced);
	if (core_trial_active(c))
		(void)core_guard_surface(c);	/* a trial waiting to start */
	core_step(c);
	if (c->co_oom && core_trial_active(c)) {
		c->co_oom = 0;
		core_trial_fault(c, c->co_complete_ns, "out of memory: a record "
		    "was lost");
	}
}

void
core_on_campaign(struct core *c, const struct core_campaign_ev *ev)
{
	struct core_campaign	*cp = &c->co_camp;
	int			 i;

	c->co_loading = 0;
	if (c->co_camp.cp_id == 0)
		c->co_error[0] = '\0';	/* the database answered a load */
	if (ev == NULL) {
		c->co_queue_empty = 1;
		return;
	}
	c->co_queue_empty = 0;
	free(cp->cp_trials);
	memset(cp, 0, sizeof(*cp));
	cp->cp_id = ev->ce_id;
	cp->cp_spec = ev->ce_spec;
	if (ev->ce_ntrials > 0) {
		if ((cp->cp_trials = calloc((size_t)ev->ce_ntrials,
		    sizeof(*cp->cp_trials))) == NULL) {
			core_log(c, 1, "campaign %" PRId64 ": out of memory",
			    ev->ce_id);
			memset(cp, 0, sizeof(*cp));
			return;
		}
		cp->cp_cap = ev->ce_ntrials;
		for (i = 0; i < ev->ce_ntrials; i++) {
			cp->cp_trials[i] = ev->ce_trials[i];
			cp->cp_trials[i].ctr_seq = i;
		}
		cp->cp_ntrials = ev->ce_ntrials;
	}
	if (ev->ce_interrupted > 0) {
		core_log(c, 0, "campaign %" PRId64 ": %d trial(s) interrupted by "
		    "the last stop", ev->ce_id, ev->ce_interrupted);
		core_event(c, -1, VOCAB_EV_TRIAL_INTERRUPTED, "the daemon stopped "
		    "during the trial");
	}
	(void)core_camp_fsm(c, ev->ce_status == VOCAB_CAMPAIGN_PAUSED ?
	    CORE_CE_LOAD_PAUSED : CORE_CE_LOAD_RUNNING);
	core_step(c);
}

void
core_on_wake(struct core *c)
{
	c->co_queue_empty = 0;
	c->co_load_retry_ns = 0;	/* a submission: ask now */
	if (c->co_camp.cp_id == 0 && !core_trial_active(c))
		core_step(c);
}

void
core_on_shutdown(struct core *c)
{
	struct core_trial	*t = &c->co_trial;
	struct core_fx		*fx;
	int			 seg;

	if (core_trial_active(c) || core_inside(c, &seg))
		(void)core_rig_plain(c, CORE_FX_STOP_ALL);
	/* (3): the rig brings the probe out (a lock-step simulator once a
	 * daemon grants it time again: the next start retracts it). */
	if (c->co_state_seen && core_inside(c, &seg))
		(void)core_rig_plain(c, CORE_FX_RETRACT);
	if (!core_trial_active(c) || t->tr_state == CORE_T_LOADING)
		return;		/* not started: it stays pending */
	core_trial_flush(c);
	if ((fx = core_fx_trial(c, CORE_FX_TRIAL_FINISH)) != NULL) {
		snprintf(fx->fx_text, sizeof(fx->fx_text), "%s",
		    vocab_trial_status_names[VOCAB_TRIAL_INTERRUPTED]);
		snprintf(fx->fx_reason, sizeof(fx->fx_reason), "the daemon was "
		    "stopped by a signal");
		fx->fx_t_ns = c->co_complete_ns;
	}
	core_event(c, c->co_complete_ns, VOCAB_EV_TRIAL_INTERRUPTED, "signal");
	core_log(c, 0, "campaign %" PRId64 " trial %d: interrupted; motion "
	    "stopped", c->co_camp.cp_id, t->tr_seq + 1);
}

/* --- operator commands ------------------------------------------------ */

static enum core_result
cmd_campaign(struct core *c, const struct core_cmd *cmd, char *d, size_t dl)
{
	struct core_campaign	*cp = &c->co_camp;
	enum core_camp_state	 s = cp->cp_state;
	int			 active = core_trial_active(c);

	if (cp->cp_id == 0 || cmd->cc_campaign != cp->cp_id) {
		snprintf(d, dl, "campaign %" PRId64 " is not the running "
		    "campaign", cmd->cc_campaign);
		return CORE_R_NOT_RUNNING;
	}
	switch (cmd->cc_kind) {
	case CORE_CMD_PAUSE:
		if (s == CORE_C_PAUSED || s == CORE_C_PAUSING) {
			snprintf(d, dl, "already paused");
			return CORE_R_CONFLICT;
		}
		if (core_camp_fsm(c, CORE_CE_PAUSE) == -1) {
			snprintf(d, dl, "the campaign is ending");
			return CORE_R_CONFLICT;
		}
		snprintf(d, dl, active ? "pausing after the current trial" :
		    "paused");
		return active ? CORE_R_ACCEPTED : CORE_R_DONE;
	case CORE_CMD_RESUME:
		if (s != CORE_C_PAUSED && s != CORE_C_PAUSING) {
			snprintf(d, dl, "not paused");
			return CORE_R_CONFLICT;
		}
		if (c->co_latched) {
			snprintf(d, dl, "acknowledge the safety stop first (%s)",
			    c->co_latch_reason);
			return CORE_R_SAFETY_LATCHED;
		}
		if (c->co_rig_alive == 0 || !c->co_rig_seen) {
			snprintf(d, dl, "the rig is not there; resume once it "
			    "is back");
			return CORE_R_RIG_UNAVAILABLE;
		}
		if (c->co_duplicate[0] != '\0') {
			snprintf(d, dl, "%s: stop one of them first",
			    c->co_duplicate);
			return CORE_R_RIG_UNAVAILABLE;
		}
		if (c->co_error[0] != '\0') {
			/*
			 * (4): a write was refused since the campaign was
			 * loaded.  A trial whose end could not be written
			 * ends now; then the campaign is read again from
			 * the store, as a restart would.
			 */
			struct core_fx *fx;

			if (active) {	/* a store failure faulted it: never */
				snprintf(d, dl, "a trial is still ending; "
				    "resume once it has");
				return CORE_R_CONFLICT;
			}
			if ((fx = core_fx_add(c, CORE_FX_TRIAL_FAIL_RUNNING)) !=
			    NULL) {
				fx->fx_campaign = cp->cp_id;
				snprintf(fx->fx_text, sizeof(fx->fx_text), "%s",
				    vocab_trial_status_names[VOCAB_TRIAL_FAULTED]);
				snprintf(fx->fx_reason, sizeof(fx->fx_reason),
				    "%s", c->co_error);
			}
			c->co_error[0] = '\0';
			(void)core_camp_fsm(c, CORE_CE_RESUME);
			core_camp_reload(c);
			snprintf(d, dl, "resumed; its trials are read again "
			    "from the database (a write was refused)");
			return CORE_R_DONE;
		}
		(void)core_camp_fsm(c, CORE_CE_RESUME);
		snprintf(d, dl, "resumed");
		return CORE_R_DONE;
	case CORE_CMD_STOP:
		if (s == CORE_C_STOPPING || s == CORE_C_ABORTING) {
			snprintf(d, dl, "already ending");
			return CORE_R_CONFLICT;
		}
		snprintf(cp->cp_reason, sizeof(cp->cp_reason), "stopped by %s",
		    cmd->cc_actor);
		(void)core_camp_fsm(c, CORE_CE_STOP);
		snprintf(d, dl, active ? "stopping after the current trial" :
		    "stopped");
		return active ? CORE_R_ACCEPTED : CORE_R_DONE;
	case CORE_CMD_ABORT:
		if (s == CORE_C_ABORTING) {
			snprintf(d, dl, "already aborting");
			return CORE_R_CONFLICT;
		}
		snprintf(cp->cp_reason, sizeof(cp->cp_reason), "aborted by %s",
		    cmd->cc_actor);
		(void)core_camp_fsm(c, CORE_CE_ABORT);
		snprintf(d, dl, active ? "stopping motion, retracting" :
		    "aborted");
		return active ? CORE_R_ACCEPTED : CORE_R_DONE;
	default:
		snprintf(d, dl, "unknown command");
		return CORE_R_CONFLICT;
	}
}

static enum core_result
cmd_sample(struct core *c, const struct core_cmd *cmd, char *d, size_t dl)
{
	int	s;

	if (!c->co_rig_hardware) {
		snprintf(d, dl, "the simulator loads its own samples");
		return CORE_R_CONFLICT;
	}
	if (c->co_pending_sample[0] != '\0') {
		snprintf(d, dl, "a confirmed sample already waits for the next "
		    "trial");
		return CORE_R_CONFLICT;
	}
	if (!c->co_state_seen) {
		snprintf(d, dl, "the rig has not said where the probe is yet; "
		    "confirm the sample once it has");
		return CORE_R_CONFLICT;
	}
	if (cmd->cc_sample_known) {
		snprintf(d, dl, "this sample id was recorded before; a sample "
		    "is never used twice");
		return CORE_R_SAMPLE_USED;
	}
	if (core_inside(c, &s)) {
		snprintf(d, dl, "the probe is not at the surface (segment %d "
		    "at %.2f mm): retract it first", s, c->co_pos_mm[s]);
		return CORE_R_CONFLICT;
	}
	snprintf(c->co_pending_sample, sizeof(c->co_pending_sample), "%s",
	    cmd->cc_sample_id);
	snprintf(c->co_pending_props, sizeof(c->co_pending_props), "%s",
	    cmd->cc_sample_props);
	if (c->co_trial.tr_state == CORE_T_LOADING && c->co_force_flowing) {
		core_trial_use_pending(c);
		snprintf(d, dl, "sample confirmed; the trial starts");
		return CORE_R_DONE;
	}
	if (c->co_trial.tr_state == CORE_T_LOADING) {
		snprintf(d, dl, "sample confirmed; the trial starts once the "
		    "rig's force stream is back");
		return CORE_R_ACCEPTED;
	}
	snprintf(d, dl, "sample confirmed for the next trial");
	return CORE_R_ACCEPTED;
}

enum core_result
core_command(struct core *c, const struct core_cmd *cmd, char *d, size_t dl)
{
	struct core_fx	*fx;

	switch (cmd->cc_kind) {
	case CORE_CMD_PAUSE:
	case CORE_CMD_RESUME:
	case CORE_CMD_STOP:
	case CORE_CMD_ABORT:
		return cmd_campaign(c, cmd, d, dl);
	case CORE_CMD_ACK_SAFETY:
		if (!c->co_latched) {
			snprintf(d, dl, "no safety stop to acknowledge");
			return CORE_R_CONFLICT;
		}
		(void)core_rig_plain(c, CORE_FX_ACK_SAFETY);
		if ((fx = core_fx_add(c, CORE_FX_LATCH_ACK)) != NULL)
			snprintf(fx->fx_text, sizeof(fx->fx_text), "%s",
			    cmd->cc_actor);
		c->co_latched = 0;
		snprintf(d, dl, "safety stop acknowledged (%s); resume the "
		    "campaign to carry on", c->co_latch_reason);
		c->co_latch_reason[0] = '\0';
		return CORE_R_DONE;
	case CORE_CMD_SAMPLE:
		return cmd_sample(c, cmd, d, dl);
	case CORE_CMD_RETRACT:
		if (core_in_motion(c)) {
			snprintf(d, dl, "a trial is moving the probe; abort its "
			    "campaign to stop it and retract");
			return CORE_R_CONFLICT;
		}
		if (!c->co_rig_seen || c->co_rig_alive == 0) {
			snprintf(d, dl, "the rig is not there; retract once it "
			    "is back");
			return CORE_R_RIG_UNAVAILABLE;
		}
		(void)core_rig_plain(c, CORE_FX_STOP_ALL);
		core_retract_sent(c, core_rig_plain(c, CORE_FX_RETRACT));
		c->co_retract_failed[0] = '\0';
		c->co_retract_resends = 0;
		snprintf(c->co_retract_why, sizeof(c->co_retract_why),
		    "retracting, as %s asked", cmd->cc_actor);
		core_event(c, c->co_complete_ns, VOCAB_EV_RETRACT,
		    c->co_retract_why);
		snprintf(d, dl, "retracting: every segment to the surface");
		return CORE_R_ACCEPTED;
	default:
		snprintf(d, dl, "unknown command %d", (int)cmd->cc_kind);
		return CORE_R_CONFLICT;
	}
}

int
core_plan_fits(const struct core_limits *lim, const struct campaign_spec *cs,
    char *why, size_t len)
{
	struct plan_spec	ps;
	int			m;

	for (m = 0; m < cs->cs_nmethods; m++) {
		campaign_plan(cs, m, &ps);
		if (lim->cl_travel_mm > 0 && ps.ps_depth_mm +
		    INTERLOCK_MARGIN_MM > lim->cl_travel_mm + 1e-9) {
			snprintf(why, len, "method %d: depth %.1f mm (and the "
			    "%.0f mm margin) is beyond the rig's %.1f mm travel",
			    m + 1, ps.ps_depth_mm, INTERLOCK_MARGIN_MM,
			    lim->cl_travel_mm);
			return -1;
		}
		if (lim->cl_lead_mm > 0 && ps.ps_method == PLAN_RECIPROCAL &&
		    ps.ps_stroke_mm > lim->cl_lead_mm + 1e-9) {
			snprintf(why, len, "method %d: stroke %.1f mm is more "
			    "than the rig's %.1f mm lead limit", m + 1,
			    ps.ps_stroke_mm, lim->cl_lead_mm);
			return -1;
		}
		/* (the retraction runs at the rig's top speed if lower) */
		if (lim->cl_speed_mm_s > 0 && ps.ps_speed_mm_s >
		    lim->cl_speed_mm_s + 1e-9) {
			snprintf(why, len, "method %d: speed %.1f mm/s is above "
			    "the rig's %.1f mm/s", m + 1, ps.ps_speed_mm_s,
			    lim->cl_speed_mm_s);
			return -1;
		}
	}
	why[0] = '\0';
	return 0;
}

/* --- what the core shows ---------------------------------------------- */

enum vocab_daemon_state
core_state(const struct core *c)
{
	if (!c->co_rig_seen)
		return VOCAB_STATE_WAITING_RIG;
	if ((c->co_retract_cmd != 0 || c->co_retract_failed[0] != '\0') &&
	    !core_in_motion(c))
		return VOCAB_STATE_RETRACTING;
	if (c->co_latched)
		return VOCAB_STATE_SAFETY_STOP;
	if (c->co_trial.tr_state == CORE_T_PREFLIGHT)
		return VOCAB_STATE_PREFLIGHT_FAILED;
	switch (c->co_camp.cp_state) {
	case CORE_C_RUNNING:
		return VOCAB_STATE_RUNNING;
	case CORE_C_PAUSING:
		return VOCAB_STATE_PAUSING;
	case CORE_C_PAUSED:
		return VOCAB_STATE_PAUSED;
	case CORE_C_STOPPING:
	case CORE_C_ABORTING:
		return VOCAB_STATE_STOPPING;
	default:
		return VOCAB_STATE_IDLE;
	}
}

void
core_reason(const struct core *c, char *r, size_t rl, char *a, size_t al)
{
	const struct core_campaign *cp = &c->co_camp;

	r[0] = a[0] = '\0';
	switch (core_state(c)) {
	case VOCAB_STATE_WAITING_RIG:
		snprintf(r, rl, "no rig has reported on the DDS domain");
		snprintf(a, al, "start the rig's bridge (or probesim) on this "
		    "domain with the shipped DDS configuration");
		break;
	case VOCAB_STATE_RETRACTING:
		if (c->co_retract_failed[0] != '\0') {
			snprintf(r, rl, "%s", c->co_retract_failed);
			snprintf(a, al, "free the probe by hand, then retract "
			    "again (probectl rig retract, POST /rig/retract or "
			    "the page)");
		} else {
			snprintf(r, rl, "%s", c->co_retract_why);
			snprintf(a, al, "wait: nothing starts until the rig "
			    "reports the probe at the surface");
		}
		break;
	case VOCAB_STATE_SAFETY_STOP:
		snprintf(r, rl, "safety stop: %s", c->co_latch_reason);
		if (cp->cp_id != 0)
			snprintf(a, al, "probectl safety ack, then probectl "
			    "campaign resume %" PRId64 " (or the page's "
			    "Acknowledge, POST /safety/ack)", cp->cp_id);
		else
			snprintf(a, al, "probectl safety ack (or the page's "
			    "Acknowledge, POST /safety/ack)");
		break;
	case VOCAB_STATE_PREFLIGHT_FAILED:
		snprintf(r, rl, "pre-flight: %s", c->co_trial.tr_preflight);
		snprintf(a, al, "fix what the check names: it is checked again "
		    "every second (nothing is recorded meanwhile), and the "
		    "trial tares afresh once it passes");
		break;
	case VOCAB_STATE_PAUSED:
		if (c->co_duplicate[0] != '\0') {
			snprintf(r, rl, "%s", c->co_duplicate);
			snprintf(a, al, "stop one of the two rigs (rig ids must "
			    "be unique on a domain), then resume");
			break;
		}
		snprintf(r, rl, "%s", c->co_error[0] ? c->co_error :
		    cp->cp_reason[0] ? cp->cp_reason : "paused by an operator");
		snprintf(a, al, "probectl campaign resume %" PRId64 " (or the "
		    "page's Resume, POST /campaigns/%" PRId64 "/resume)",
		    cp->cp_id, cp->cp_id);
		break;
	case VOCAB_STATE_RUNNING:
		if (!core_sample_waits(c))
			break;
		snprintf(r, rl, "sample %s is confirmed, but no force sample has "
		    "come from the rig yet, or since it was lost",
		    c->co_pending_sample);
		snprintf(a, al, "wait: the trial starts once the rig's force "
		    "stream is back (a fault after %.0f s without it)",
		    (double)CORE_FORCE_WAIT_NS * 1e-9);
		break;
	case VOCAB_STATE_PAUSING:
		snprintf(r, rl, "pausing after the current trial");
		if (core_sample_waits(c))
			snprintf(a, al, "wait: sample %s waits for the rig's "
			    "force stream, and the campaign pauses after its "
			    "trial; resume cancels the pause", c->co_pending_sample);
		else
			snprintf(a, al, "wait for the trial to end; resume "
			    "cancels the pause");
		break;
	case VOCAB_STATE_STOPPING:
		snprintf(r, rl, "%s", cp->cp_reason);
		snprintf(a, al, "wait: the campaign ends %s",
		    cp->cp_state == CORE_C_ABORTING ? "once the probe is "
		    "retracted" : "after the current trial");
		break;
	case VOCAB_STATE_IDLE:
		if (c->co_duplicate[0] != '\0') {
			snprintf(r, rl, "%s", c->co_duplicate);
			snprintf(a, al, "stop one of the two rigs: rig ids must be "
			    "unique on a domain");
			break;
		}
		snprintf(r, rl, "%s", c->co_error[0] ? c->co_error :
		    "no campaign queued");
		if (c->co_error[0] != '\0' && !c->co_queue_empty)
			snprintf(a, al, "the next campaign's load is tried "
			    "again every second: free the database (another "
			    "process holding a write lock?)");
		else
			snprintf(a, al, "submit a campaign (probectl campaign "
			    "submit)");
		break;
	default:
		break;
	}
}

int64_t
core_next_deadline(const struct core *c)
{
	const struct core_trial	*t = &c->co_trial;

	if (t->tr_state == CORE_T_TARE)
		return t->tr_tare_t0_ns + CORE_TARE_NS;
	if (t->tr_state == CORE_T_HOLD)
		return t->tr_t_hold_ns + (int64_t)llround(t->tr_hold_s * 1e9);
	return INT64_MAX;
}

int
core_wants_time(const struct core *c)
{
	/* a retraction (3) runs on rig time too */
	if (c->co_retract_cmd != 0 && c->co_retract_failed[0] == '\0')
		return 1;
	return core_trial_active(c) && c->co_trial.tr_state != CORE_T_LOADING &&
	    c->co_trial.tr_state != CORE_T_PREFLIGHT;
}

int
core_may_run_ahead(const struct core *c, int64_t horizon_ns)
{
	if (c->co_rig_hardware || c->co_retract_cmd != 0 ||
	    !core_wants_time(c))
		return 0;
	return core_trial_may_run_ahead(c, horizon_ns);
}

/* Rig seconds one trial of method m takes: tare, insert, hold, retract. */
static double
core_trial_s(const struct core *c, const struct campaign_spec *cs, int m)
{
	struct plan_spec	ps;

	campaign_plan(cs, m, &ps);
	return (double)CORE_TARE_NS * 1e-9 + plan_duration_s(&ps) +
	    cs->cs_hold_s + cs->cs_depth_mm / core_retract_mm_s(c);
}

/*
 * The speed a trial retracts at (contract, CMD_RETRACT): 10 mm/s, or the
 * rig's top speed if lower.  core_retract_budget_ns() is the rig time
 * CMD_RETRACT may take from the deepest travel at it (20 s at 10 mm/s,
 * longer in proportion at a slower one).
 */
double
core_retract_mm_s(const struct core *c)
{
	double	lim = c->co_limits.cl_speed_mm_s;

	return lim > 0 && lim < CORE_RETRACT_MM_S ? lim : CORE_RETRACT_MM_S;
}

int64_t
core_retract_budget_ns(const struct core *c)
{
	return (int64_t)((double)CORE_RETRACT_BUDGET_NS * CORE_RETRACT_MM_S /
	    core_retract_mm_s(c));
}

void
core_eta(const struct core *c, double *eta_s, double *trial_frac)
{
	const struct core_campaign *cp = &c->co_camp;
	const struct core_trial	*t = &c->co_trial;
	double			 left = 0, dur, el;
	int			 m, n, active = core_trial_active(c);

	*eta_s = -1;
	*trial_frac = 0;
	if (cp->cp_id == 0)
		return;
	for (m = 0; m < cp->cp_spec.cs_nmethods; m++) {
		n = cp->cp_spec.cs_repeats - cp->cp_done_of[m];
		if (active && t->tr_method_idx == m)
			n--;
		if (n > 0)
			left += n * core_trial_s(c, &cp->cp_spec, m);
	}
	if (active) {
		dur = core_trial_s(c, &cp->cp_spec, t->tr_method_idx);
		el = t->tr_state > CORE_T_LOADING ? (double)(c->co_complete_ns -
		    t->tr_t_start_ns) * 1e-9 : 0;
		if (el > dur)
			el = dur;
		*trial_frac = dur > 0 ? el / dur : 0;
		left += dur - el;
	}
	*eta_s = left;
}
