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
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "campaign.h"
#include "log.h"
#include "probed.h"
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
	pc->pca_retries = total - cs->cs_nmethods * cs->cs_repeats;
	for (m = 0; m < cs->cs_nmethods; m++) {
		if ((have = store_trial_completed_of(pd->pd_store, pc->pca_id,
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
		if (t->tr_state == TRIAL_S_DONE)
			trial_reset(t);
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
		if (runner_tx(pd) == -1 || runner_replace(pd) == -1)
			return -1;
		if (store_trial_counts(pd->pd_store, pc->pca_id, &total,
		    &done) == -1)
			return -1;
		pc->pca_done = done;
		if ((rc = store_trial_next_pending(pd->pd_store, pc->pca_id,
		    &row)) == -1)
			return -1;
		if (rc == 1)
			return trial_start(pd, t, &row);
		if (done >= pc->pca_total)
			rc = runner_end(pd, "completed", NULL);
		else
			rc = runner_end(pd, "failed", "retry limit reached "
			    "before every method had its repeats");
		if (rc == -1)
			return -1;
	}
}
