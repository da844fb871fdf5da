/*
 * runner.c -- the campaign layer above trial.c: which trial runs next.
 *
 * Borrows the daemon context.  Invariants:
 * (1) The store is the truth: the queue, the trials scheduled and their
 *     statuses are read back from it, so a restarted daemon carries on
 *     where the last one stopped, and never queues a campaign by itself.
 * (2) A trial that did not complete does not count: a replacement on a new
 *     sample is scheduled for its method, up to the campaign's retry limit.
 * (3) A trial found 'running' at start-up was interrupted by the daemon's
 *     death: it is marked so, its sample stays consumed, and it is
 *     replaced by (2).
 */
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "campaign.h"
#include "log.h"
#include "probed.h"
#include "rig.h"
#include "runner.h"
#include "store.h"
#include "trial.h"

static int
runner_tx(struct probed *pd)
{
	if (store_begin(pd->pd_store) == -1)
		return -1;
	pd->pd_dirty = 1;
	return 0;
}

int64_t
runner_queue(struct probed *pd, const struct campaign_spec *cs)
{
	int64_t	 id;
	char	*spec;

	if ((spec = campaign_spec_dump(cs)) == NULL)
		return -1;
	if (runner_tx(pd) == -1) {
		free(spec);
		return -1;
	}
	id = store_campaign_insert(pd->pd_store, cs->cs_name,
	    cs->cs_operator[0] ? cs->cs_operator : NULL, spec);
	free(spec);
	if (id == -1)
		log_warnx("runner: queue campaign: %s",
		    store_errmsg(pd->pd_store));
	else {
		(void)store_event(pd->pd_store, id, 0, -1, "campaign_queued",
		    cs->cs_name);
		log_info("campaign %" PRId64 " \"%s\" queued", id, cs->cs_name);
	}
	return id;
}

/* Schedule one pending trial of method m at position seq. */
static int
runner_add_trial(struct probed *pd, int m, int seq, int64_t *id)
{
	struct probed_campaign	*pc = &pd->pd_camp;
	struct store_trial	 tr;
	struct plan_spec	 ps;

	memset(&tr, 0, sizeof(tr));
	campaign_plan(&pc->pca_spec, m, &ps);
	tr.st_campaign_id = pc->pca_id;
	tr.st_seq = seq;
	tr.st_method_idx = m;
	snprintf(tr.st_method, sizeof(tr.st_method), "%s",
	    campaign_method_name(ps.ps_method));
	tr.st_speed_mm_s = ps.ps_speed_mm_s;
	tr.st_stroke_mm = ps.ps_stroke_mm;
	tr.st_depth_mm = ps.ps_depth_mm;
	tr.st_hold_s = pc->pca_spec.cs_hold_s;
	if (store_trial_insert(pd->pd_store, &tr) == -1)
		return -1;
	if (id != NULL)
		*id = tr.st_id;
	return 0;
}

/* Insert trial rows in the campaign's order. */
static int
runner_schedule(struct probed *pd)
{
	struct campaign_spec	*cs = &pd->pd_camp.pca_spec;
	int			*order, n, i;

	if ((order = calloc((size_t)(cs->cs_nmethods * cs->cs_repeats),
	    sizeof(*order))) == NULL)
		return -1;
	n = campaign_order(cs, order);
	for (i = 0; i < n; i++)
		if (runner_add_trial(pd, order[i], i, NULL) == -1) {
			free(order);
			return -1;
		}
	free(order);
	return 0;
}

/* Schedule replacements, see (2).  @retval replacements added, or -1 */
static int
runner_replace(struct probed *pd)
{
	struct probed_campaign	*pc = &pd->pd_camp;
	struct campaign_spec	*cs = &pc->pca_spec;
	int64_t			 id;
	int			 m, have, total, done, added = 0;

	if (store_trial_counts(pd->pd_store, pc->pca_id, &total, &done) == -1)
		return -1;
	for (m = 0; m < cs->cs_nmethods; m++)
		if ((pc->pca_done_of[m] = store_trial_done_of(pd->pd_store,
		    pc->pca_id, m)) == -1)
			return -1;
	pc->pca_retries = total - cs->cs_nmethods * cs->cs_repeats;
	for (m = 0; m < cs->cs_nmethods; m++) {
		if ((have = store_trial_outstanding_of(pd->pd_store, pc->pca_id,
		    m)) == -1)
			return -1;
		for (; have < cs->cs_repeats; have++) {
			if (pc->pca_retries >= cs->cs_retry_limit)
				return added;
			if (runner_add_trial(pd, m, total++, &id) == -1)
				return -1;
			pc->pca_retries++;
			added++;
			(void)store_event(pd->pd_store, pc->pca_id, id, -1,
			    "trial_replacement", campaign_method_name(
			    cs->cs_methods[m].cm_method));
		}
	}
	return added;
}

/*
 * Take the next unfinished campaign from the queue, see (1) and (3).
 * @retval 1 loaded, 0 the queue is empty, 2 the one found was invalid
 * (marked failed), -1 store failure
 */
static int
runner_load(struct probed *pd)
{
	struct probed_campaign	*pc = &pd->pd_camp;
	char			*spec = NULL, status[16], err[CAMPAIGN_ERR_LEN];
	int64_t			 id;
	int			 rc, n;

	if ((rc = store_campaign_next(pd->pd_store, &id, &spec, status)) <= 0)
		return rc;
	memset(pc, 0, sizeof(*pc));
	if (campaign_spec_parse(spec, strlen(spec), &pc->pca_spec, err) != 0) {
		log_warnx("campaign %" PRId64 ": stored document invalid: %s",
		    id, err);
		free(spec);
		if (runner_tx(pd) == -1 || store_campaign_status(pd->pd_store,
		    id, "failed", "stored document invalid") == -1)
			return -1;
		return 2;
	}
	free(spec);
	pc->pca_id = id;
	pc->pca_total = pc->pca_spec.cs_nmethods * pc->pca_spec.cs_repeats;
	if (runner_tx(pd) == -1)
		return -1;
	if (strcmp(status, "queued") == 0) {
		if (runner_schedule(pd) == -1)
			return -1;
		log_info("campaign %" PRId64 " \"%s\": %d trials", id,
		    pc->pca_spec.cs_name, pc->pca_total);
	} else {
		if ((n = store_trial_mark_interrupted(pd->pd_store, id)) == -1)
			return -1;
		if (n > 0) {
			log_info("campaign %" PRId64 ": %d trial(s) interrupted "
			    "by the last stop", id, n);
			(void)store_event(pd->pd_store, id, 0, -1,
			    "trial_interrupted", "the daemon stopped during "
			    "the trial");
		}
		log_info("campaign %" PRId64 " \"%s\": carrying on", id,
		    pc->pca_spec.cs_name);
	}
	if (strcmp(status, "paused") == 0 || pd->pd_safety_latched) {
		pc->pca_paused = 1;
		log_info("campaign %" PRId64 ": paused; waiting for resume", id);
		return 1;
	}
	if (store_campaign_status(pd->pd_store, id, "running", NULL) == -1 ||
	    store_event(pd->pd_store, id, 0, -1, "campaign_running", NULL) == -1)
		return -1;
	return 1;
}

/* End the current campaign. */
static int
runner_end(struct probed *pd, const char *status, const char *reason)
{
	struct probed_campaign	*pc = &pd->pd_camp;

	if (runner_tx(pd) == -1 ||
	    store_campaign_status(pd->pd_store, pc->pca_id, status, reason) ==
	    -1 || store_event(pd->pd_store, pc->pca_id, 0, -1, "campaign_end",
	    status) == -1)
		return -1;
	log_info("campaign %" PRId64 " \"%s\": %s%s%s", pc->pca_id,
	    pc->pca_spec.cs_name, status, reason ? ": " : "",
	    reason ? reason : "");
	if (strcmp(status, "completed") != 0)
		pd->pd_failed = 1;
	if (pd->pd_nran < PROBED_MAX_RAN)
		pd->pd_ran[pd->pd_nran++] = pc->pca_id;
	memset(pc, 0, sizeof(*pc));
	return 0;
}

int
runner_step(struct probed *pd)
{
	struct probed_campaign	*pc = &pd->pd_camp;
	struct trial		*t = &pd->pd_trial;
	struct store_trial	 row;
	int			 rc, total, done;

	for (;;) {
		if (t->tr_state != TRIAL_S_IDLE && t->tr_state != TRIAL_S_DONE)
			return 0;	/* a trial is running */
		if (t->tr_state == TRIAL_S_DONE) {
			if (t->tr_pause_campaign && pc->pca_id != 0 &&
			    !pc->pca_abort_req && !pc->pca_stop_req) {
				/* A rig fault or safety stop: an operator decides. */
				pc->pca_paused = 1;
				snprintf(pc->pca_reason, sizeof(pc->pca_reason),
				    "%s", t->tr_reason);
				if (runner_tx(pd) == -1 || store_campaign_status(
				    pd->pd_store, pc->pca_id, "paused",
				    t->tr_reason) == -1)
					return -1;
				log_warnx("campaign %" PRId64 ": paused: %s",
				    pc->pca_id, t->tr_reason);
			}
			trial_reset(t);
		}
		if (pc->pca_id == 0) {
			if ((rc = runner_load(pd)) == -1)
				return -1;
			if (rc == 0) {
				pd->pd_queue_empty = 1;
				return 0;
			}
			if (rc == 2)
				continue;	/* that one failed; the next */
			pd->pd_queue_empty = 0;
		}
		if (pc->pca_abort_req || pc->pca_stop_req) {
			if (runner_end(pd, pc->pca_abort_req ? "aborted" :
			    "stopped", pc->pca_reason) == -1)
				return -1;
			continue;
		}
		if (pc->pca_pause_req) {
			pc->pca_pause_req = 0;
			pc->pca_paused = 1;
			if (runner_tx(pd) == -1 || store_campaign_status(
			    pd->pd_store, pc->pca_id, "paused", NULL) == -1)
				return -1;
			log_info("campaign %" PRId64 ": paused", pc->pca_id);
		}
		if (pc->pca_paused)
			return 0;
		if (runner_tx(pd) == -1 || runner_replace(pd) == -1)
			return -1;
		if (store_trial_counts(pd->pd_store, pc->pca_id, &total,
		    &done) == -1)
			return -1;
		pc->pca_done = done;
		if ((rc = store_trial_next_pending(pd->pd_store, pc->pca_id,
		    &row)) == -1)
			return -1;
		if (rc == 1) {
			if (trial_start(pd, t, &row) == 0)
				return 0;
			/* Not startable (an invalid plan): end it, never retry it. */
			log_warnx("trial %" PRId64 ": cannot start; failed",
			    row.st_id);
			if (store_trial_finish(pd->pd_store, row.st_id, "faulted",
			    "cannot start: the plan is invalid", -1, NULL) == -1)
				return -1;
			trial_reset(t);
			continue;
		}
		if (done >= pc->pca_total) {
			char	why[96];

			snprintf(why, sizeof(why), "every method has its %d valid "
			    "repeats", pc->pca_spec.cs_repeats);
			rc = runner_end(pd, "completed", why);
		}
		else
			rc = runner_end(pd, "failed", "retry limit reached "
			    "before every method had its repeats");
		if (rc == -1)
			return -1;
	}
}

/* --- safety stops ---------------------------------------------------------- */

void
runner_latch(struct probed *pd, int64_t trial_id, const char *reason)
{
	struct probed_campaign	*pc = &pd->pd_camp;

	if (pd->pd_safety_latched)
		return;
	pd->pd_safety_latched = 1;
	snprintf(pd->pd_safety_reason, sizeof(pd->pd_safety_reason), "%s",
	    reason);
	log_warnx("SAFETY STOP latched: %s", reason);
	if (pc->pca_id != 0) {
		pc->pca_paused = 1;
		snprintf(pc->pca_reason, sizeof(pc->pca_reason), "safety stop: "
		    "%.140s", reason);
	}
	/* In the store at once: a restart must find the latch and the pause. */
	if (runner_tx(pd) == -1 ||
	    store_latch_set(pd->pd_store, pc->pca_id, trial_id, reason) == -1 ||
	    (pc->pca_id != 0 && store_campaign_status(pd->pd_store, pc->pca_id,
	    "paused", pc->pca_reason) == -1))
		log_warnx("runner: record the safety stop: %s",
		    store_errmsg(pd->pd_store));
}

void
runner_restore_latch(struct probed *pd)
{
	char	reason[160];

	if (store_latch_get(pd->pd_store, reason, sizeof(reason)) != 1)
		return;
	pd->pd_safety_latched = 1;
	snprintf(pd->pd_safety_reason, sizeof(pd->pd_safety_reason), "%s",
	    reason);
	log_warnx("a safety stop is still latched (%s): nothing moves inward "
	    "until it is acknowledged (POST /safety/ack) and the campaign "
	    "resumed", reason);
}

/* --- operator commands ------------------------------------------------------ */

static void
runner_reply(struct probed_reply *r, int status, const char *error,
    const char *fmt, ...) __attribute__((format(printf, 4, 5)));

static void
runner_reply(struct probed_reply *r, int status, const char *error,
    const char *fmt, ...)
{
	va_list	ap;

	r->pr_status = status;
	snprintf(r->pr_error, sizeof(r->pr_error), "%s", error);
	va_start(ap, fmt);
	vsnprintf(r->pr_detail, sizeof(r->pr_detail), fmt, ap);
	va_end(ap);
}

static const char *const runner_cmd_names[PROBED_CMD_N] = {
	[PROBED_CMD_SUBMIT] = "submit", [PROBED_CMD_PAUSE] = "pause",
	[PROBED_CMD_RESUME] = "resume", [PROBED_CMD_STOP] = "stop",
	[PROBED_CMD_ABORT] = "abort", [PROBED_CMD_DELETE] = "delete",
	[PROBED_CMD_ACK_SAFETY] = "ack_safety", [PROBED_CMD_SAMPLE] = "sample",
};

/* ACK_SAFETY: clear the latch here and on the rig. */
static void
runner_cmd_ack(struct probed *pd, const char *actor, struct probed_reply *r)
{
	if (!pd->pd_safety_latched) {
		runner_reply(r, 409, "conflict", "no safety stop to acknowledge");
		return;
	}
	if (rig_ack_safety(pd->pd_rig) == 0) {
		runner_reply(r, 503, "rig_unavailable", "cannot reach the rig");
		return;
	}
	if (store_latch_ack(pd->pd_store, actor) == -1) {
		runner_reply(r, 500, "internal", "%s", store_errmsg(pd->pd_store));
		return;
	}
	pd->pd_safety_latched = 0;
	runner_reply(r, 200, "", "safety stop acknowledged (%s); resume the "
	    "campaign to carry on", pd->pd_safety_reason);
	pd->pd_safety_reason[0] = '\0';
}

/* SUBMIT: the document was validated by the caller; check it again. */
static void
runner_cmd_submit(struct probed *pd, const struct probed_cmd *c,
    struct probed_reply *r)
{
	struct campaign_spec	cs;
	char			err[CAMPAIGN_ERR_LEN];
	int			rc;
	int64_t			id;

	if (c->pcmd_spec == NULL) {
		runner_reply(r, 400, "bad_request", "no campaign document");
		return;
	}
	if ((rc = campaign_spec_parse(c->pcmd_spec, strlen(c->pcmd_spec), &cs,
	    err)) != 0) {
		runner_reply(r, rc, rc == 400 ? "bad_request" : "out_of_range",
		    "%s", err);
		return;
	}
	if ((id = runner_queue(pd, &cs)) == -1) {
		runner_reply(r, 500, "internal", "cannot queue: %s",
		    store_errmsg(pd->pd_store));
		return;
	}
	r->pr_id = id;
	runner_reply(r, 201, "", "queued");
}

/* A command on a campaign that is not the one running. */
static void
runner_cmd_other(struct probed *pd, const struct probed_cmd *c,
    const char *status, struct probed_reply *r)
{
	int	queued = strcmp(status, "queued") == 0;

	switch (c->pcmd_type) {
	case PROBED_CMD_DELETE:
		if (!queued) {
			runner_reply(r, 409, "conflict", "campaign %" PRId64
			    " is %s; only a queued campaign can be deleted",
			    c->pcmd_id, status);
			return;
		}
		if (store_campaign_delete_queued(pd->pd_store, c->pcmd_id) != 1) {
			runner_reply(r, 500, "internal", "delete failed: %s",
			    store_errmsg(pd->pd_store));
			return;
		}
		runner_reply(r, 200, "", "deleted");
		return;
	case PROBED_CMD_ABORT:
	case PROBED_CMD_STOP:
		if (!queued) {
			runner_reply(r, 409, "conflict", "campaign %" PRId64
			    " is %s", c->pcmd_id, status);
			return;
		}
		if (store_campaign_status(pd->pd_store, c->pcmd_id,
		    c->pcmd_type == PROBED_CMD_ABORT ? "aborted" : "stopped",
		    "ended by an operator before it started") == -1) {
			runner_reply(r, 500, "internal", "%s",
			    store_errmsg(pd->pd_store));
			return;
		}
		runner_reply(r, 200, "", "ended before it started");
		return;
	default:
		runner_reply(r, 409, "conflict", "campaign %" PRId64 " is %s, "
		    "not the running campaign", c->pcmd_id, status);
		return;
	}
}

/* A command on the current campaign. */
static void
runner_cmd_current(struct probed *pd, const struct probed_cmd *c,
    struct probed_reply *r)
{
	struct probed_campaign	*pc = &pd->pd_camp;
	struct trial		*t = &pd->pd_trial;
	int			 active = t->tr_state != TRIAL_S_IDLE &&
				    t->tr_state != TRIAL_S_DONE;

	switch (c->pcmd_type) {
	case PROBED_CMD_PAUSE:
		if (pc->pca_paused || pc->pca_pause_req) {
			runner_reply(r, 409, "conflict", "already paused");
			return;
		}
		pc->pca_pause_req = 1;
		runner_reply(r, active ? 202 : 200, "", active ? "pausing "
		    "after the current trial" : "paused");
		break;
	case PROBED_CMD_RESUME:
		if (!pc->pca_paused && !pc->pca_pause_req) {
			runner_reply(r, 409, "conflict", "not paused");
			return;
		}
		if (pd->pd_safety_latched) {
			runner_reply(r, 409, "safety_latched", "acknowledge the "
			    "safety stop first (%s)", pd->pd_safety_reason);
			return;
		}
		if (pd->pd_rig_alive == 0 || !pd->pd_rig_seen) {
			runner_reply(r, 409, "rig_unavailable", "the rig is not "
			    "there; resume once it is back");
			return;
		}
		if (pd->pd_error[0] != '\0') {
			/* Writing failed before: try again before moving. */
			if (store_commit(pd->pd_store) == -1 ||
			    store_begin(pd->pd_store) == -1 ||
			    store_trial_mark_running(pd->pd_store, pc->pca_id,
			    "faulted", pd->pd_error) == -1) {
				runner_reply(r, 503, "store_failed", "%s",
				    store_errmsg(pd->pd_store));
				return;
			}
			/* A trial whose end could not be written is ended now. */
			pd->pd_error[0] = '\0';
		}
		pc->pca_paused = pc->pca_pause_req = 0;
		if (store_campaign_status(pd->pd_store, pc->pca_id, "running",
		    NULL) == -1) {
			runner_reply(r, 500, "internal", "%s",
			    store_errmsg(pd->pd_store));
			return;
		}
		runner_reply(r, 200, "", "resumed");
		break;
	case PROBED_CMD_STOP:
		if (pc->pca_stop_req || pc->pca_abort_req) {
			runner_reply(r, 409, "conflict", "already ending");
			return;
		}
		pc->pca_stop_req = 1;
		snprintf(pc->pca_reason, sizeof(pc->pca_reason),
		    "stopped by %s", c->pcmd_actor);
		runner_reply(r, active ? 202 : 200, "", active ? "stopping "
		    "after the current trial" : "stopped");
		break;
	case PROBED_CMD_ABORT:
		if (pc->pca_abort_req) {
			runner_reply(r, 409, "conflict", "already aborting");
			return;
		}
		pc->pca_abort_req = 1;
		snprintf(pc->pca_reason, sizeof(pc->pca_reason),
		    "aborted by %s", c->pcmd_actor);
		if (active && t->tr_state != TRIAL_S_RETRACT) {
			snprintf(t->tr_reason, sizeof(t->tr_reason),
			    "aborted by %s", c->pcmd_actor);
			(void)trial_fsm(pd, t, TRIAL_EV_ABORT,
			    pd->pd_complete_ns);
		}
		runner_reply(r, active ? 202 : 200, "", active ? "stopping "
		    "motion, retracting" : "aborted");
		break;
	case PROBED_CMD_DELETE:
		runner_reply(r, 409, "conflict", "campaign %" PRId64 " is "
		    "running; abort it first", c->pcmd_id);
		return;
	default:
		runner_reply(r, 400, "bad_request", "unknown command");
		return;
	}
}

void
runner_audit_defer(struct probed *pd, const struct probed_reply *r)
{
	struct probed_audit	*a;

	if (pd->pd_naudit_backlog == PROBED_AUDIT_BACKLOG) {
		log_warnx("runner: %d operator actions wait for the database; "
		    "the oldest is dropped from the audit log",
		    PROBED_AUDIT_BACKLOG);
		memmove(&pd->pd_audit_backlog[0], &pd->pd_audit_backlog[1],
		    sizeof(pd->pd_audit_backlog[0]) *
		    (PROBED_AUDIT_BACKLOG - 1));
		pd->pd_naudit_backlog--;
	}
	a = &pd->pd_audit_backlog[pd->pd_naudit_backlog++];
	*a = pd->pd_audit_last;
	snprintf(a->pa_result, sizeof(a->pa_result), "%d %s: %s",
	    r->pr_status, r->pr_error, r->pr_detail);
}

int
runner_audit_flush(struct probed *pd)
{
	const struct probed_audit	*a;
	int				 i;

	if (pd->pd_naudit_backlog == 0)
		return 0;
	if (pd->pd_dirty || pd->pd_db_lost || store_begin(pd->pd_store) == -1)
		return -1;
	for (i = 0; i < pd->pd_naudit_backlog; i++) {
		a = &pd->pd_audit_backlog[i];
		if (store_audit(pd->pd_store, a->pa_actor, a->pa_action,
		    a->pa_campaign_id, a->pa_trial_id, a->pa_note,
		    a->pa_result) == -1)
			break;
	}
	if (i < pd->pd_naudit_backlog || store_commit(pd->pd_store) == -1) {
		(void)store_commit(pd->pd_store);	/* rolls back */
		return -1;
	}
	log_info("runner: %d deferred operator actions are in the audit log "
	    "now", pd->pd_naudit_backlog);
	pd->pd_naudit_backlog = 0;
	return 0;
}

void
runner_command(struct probed *pd, const struct probed_cmd *c,
    struct probed_reply *r)
{
	struct probed_audit	*a;
	char			 status[16] = "", result[300];
	int			 rc;

	memset(r, 0, sizeof(*r));
	if (c->pcmd_type <= PROBED_CMD_QUIT || c->pcmd_type >= PROBED_CMD_N) {
		runner_reply(r, 400, "bad_request", "unknown command %d",
		    (int)c->pcmd_type);
		return;
	}
	if (pd->pd_db_lost) {
		/* Nothing can be recorded, the audit row included: say so. */
		runner_reply(r, 503, "store_lost", "%.200s; nothing is done or "
		    "recorded until probed is restarted", pd->pd_error);
		log_warnx("operator %s: %s campaign %" PRId64 ": refused, not "
		    "audited: the database is gone", c->pcmd_actor[0] ?
		    c->pcmd_actor : "api", runner_cmd_names[c->pcmd_type],
		    c->pcmd_id);
		return;
	}
	if (runner_tx(pd) == -1)
		runner_reply(r, 503, "store_failed", "database %s: %s",
		    pd->pd_cfg.pc_db, store_errmsg(pd->pd_store));
	else if (c->pcmd_type == PROBED_CMD_SUBMIT)
		runner_cmd_submit(pd, c, r);
	else if (c->pcmd_type == PROBED_CMD_ACK_SAFETY)
		runner_cmd_ack(pd, c->pcmd_actor[0] ? c->pcmd_actor : "api", r);
	else if (c->pcmd_type == PROBED_CMD_SAMPLE)
		trial_operator_sample(pd, &pd->pd_trial, c->pcmd_spec, r);
	else if (c->pcmd_id == pd->pd_camp.pca_id && c->pcmd_id != 0)
		runner_cmd_current(pd, c, r);
	else if ((rc = store_campaign_get_status(pd->pd_store, c->pcmd_id,
	    status)) == -1)
		runner_reply(r, 500, "internal", "%s", store_errmsg(pd->pd_store));
	else if (rc == 0)
		runner_reply(r, 404, "not_found", "no campaign %" PRId64,
		    c->pcmd_id);
	else
		runner_cmd_other(pd, c, status, r);
	/* Every operator action is audited, accepted or refused. */
	snprintf(result, sizeof(result), "%d %s%s%s", r->pr_status,
	    r->pr_error[0] ? r->pr_error : "ok", r->pr_detail[0] ? ": " : "",
	    r->pr_detail);
	/* A deleted campaign is gone: its id stays in the result text. */
	if (c->pcmd_type == PROBED_CMD_DELETE && r->pr_status == 200)
		snprintf(result, sizeof(result), "200 ok: campaign %" PRId64
		    " deleted", c->pcmd_id);
	a = &pd->pd_audit_last;
	memset(a, 0, sizeof(*a));
	snprintf(a->pa_actor, sizeof(a->pa_actor), "%s", c->pcmd_actor[0] ?
	    c->pcmd_actor : "api");
	snprintf(a->pa_action, sizeof(a->pa_action), "%s",
	    runner_cmd_names[c->pcmd_type]);
	a->pa_campaign_id = c->pcmd_type == PROBED_CMD_SUBMIT ? r->pr_id :
	    (c->pcmd_type == PROBED_CMD_DELETE && r->pr_status == 200) ||
	    r->pr_status == 404 ? 0 : c->pcmd_id;
	a->pa_trial_id = c->pcmd_id == pd->pd_camp.pca_id ?
	    pd->pd_trial.tr_row.st_id : 0;
	snprintf(a->pa_note, sizeof(a->pa_note), "%s", c->pcmd_note);
	snprintf(a->pa_result, sizeof(a->pa_result), "%s", result);
	pd->pd_audit_unwritten = 0;
	if (store_audit(pd->pd_store, a->pa_actor, a->pa_action,
	    a->pa_campaign_id, a->pa_trial_id, a->pa_note, a->pa_result) ==
	    -1) {
		log_warnx("runner: audit: %s", store_errmsg(pd->pd_store));
		pd->pd_audit_unwritten = 1;	/* the loop defers it */
	}
	log_info("operator %s: %s campaign %" PRId64 ": %s",
	    c->pcmd_actor[0] ? c->pcmd_actor : "api",
	    runner_cmd_names[c->pcmd_type], c->pcmd_type == PROBED_CMD_SUBMIT ?
	    r->pr_id : c->pcmd_id, result);
}
