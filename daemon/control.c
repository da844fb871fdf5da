/*
 * control.c -- the campaign queue in the store, and operator commands:
 * what the core is not (documents, the store's queue, commands on
 * campaigns the core does not run, the audit log, HTTP statuses).
 *
 * Borrows the daemon context.  Invariants:
 * (1) Every operator action is audited, accepted or refused.
 * (2) The core never sees JSON: a campaign reaches it parsed
 *     (struct campaign_spec), a sample as fixed fields.
 */
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "campaign_doc.h"
#include "control.h"
#include "core.h"
#include "lab.h"
#include "log.h"
#include "loop.h"
#include "probed.h"
#include "record.h"
#include "rig.h"
#include "store.h"

static void
control_reply(struct probed_reply *r, int status, const char *error,
    const char *fmt, ...) __attribute__((format(printf, 4, 5)));

static void
control_reply(struct probed_reply *r, int status, const char *error,
    const char *fmt, ...)
{
	va_list	ap;

	r->pr_status = status;
	snprintf(r->pr_error, sizeof(r->pr_error), "%s", error);
	va_start(ap, fmt);
	vsnprintf(r->pr_detail, sizeof(r->pr_detail), fmt, ap);
	va_end(ap);
}

int
control_queued(struct probed *pd)
{
	int	n;

	if (record_own(pd) == -1)
		return 0;
	n = store_campaign_queued(pd->pd_store);
	return n < 0 ? 0 : n;
}

int64_t
control_queue(struct probed *pd, const struct campaign_spec *cs)
{
	int64_t	 id;
	char	*spec;
	int	 i;

	if ((spec = campaign_spec_dump(cs)) == NULL)
		return -1;
	if (loop_tx(pd) == -1) {
		free(spec);
		return -1;
	}
	id = store_campaign_insert(pd->pd_store, cs->cs_name,
	    cs->cs_operator[0] ? cs->cs_operator : NULL, spec);
	free(spec);
	if (id == -1) {
		log_warnx("control: queue campaign: %s",
		    store_errmsg(pd->pd_store));
		return -1;
	}
	(void)store_event(pd->pd_store, id, 0, -1,
	    vocab_event_names[VOCAB_EV_CAMPAIGN_QUEUED], cs->cs_name);
	log_info("campaign %" PRId64 " \"%s\" queued", id, cs->cs_name);
	for (i = 0; i < pd->pd_nrigs; i++)
		core_on_wake(pd->pd_rigs[i].pr_core);
	return id;
}

/* --- loading a campaign for the core ----------------------------------- */

struct control_rows {
	struct core_trial_row	*cr_rows;
	int64_t			*cr_ids;
	int			 cr_n, cr_cap;
	int			 cr_hole;	/* seq read where cr_n was due */
};

static int
control_row(void *arg, int64_t id, int seq, int method_idx,
    const char *status)
{
	struct control_rows	*cr = arg;
	int			 st;

	if (seq != cr->cr_n) {
		cr->cr_hole = seq;
		return -1;	/* seqs are 0.. without holes */
	}
	if (cr->cr_n == cr->cr_cap) {
		int			 n = cr->cr_cap ? cr->cr_cap * 2 : 64;
		struct core_trial_row	*r;
		int64_t			*ids;

		if ((r = realloc(cr->cr_rows, (size_t)n * sizeof(*r))) == NULL)
			return -1;
		cr->cr_rows = r;
		if ((ids = realloc(cr->cr_ids, (size_t)n * sizeof(*ids))) == NULL)
			return -1;
		cr->cr_ids = ids;
		cr->cr_cap = n;
	}
	if ((st = vocab_find(vocab_trial_status_names, VOCAB_TRIAL_N,
	    status)) == -1)
		return -1;
	cr->cr_rows[cr->cr_n].ctr_seq = seq;
	cr->cr_rows[cr->cr_n].ctr_method_idx = method_idx;
	cr->cr_rows[cr->cr_n].ctr_status = (enum vocab_trial_status)st;
	cr->cr_ids[cr->cr_n++] = id;
	return 0;
}

int
control_load(struct probed_rig *pr)
{
	struct probed		*pd = pr->pr_pd;
	struct core_campaign_ev	 ev;
	struct control_rows	 cr;
	struct probed_link	*lk = &pr->pr_link;
	char			*spec = NULL, status[16], err[CAMPAIGN_ERR_LEN];
	int64_t			 id;
	int			 rc, st, unbound, split;

	memset(&cr, 0, sizeof(cr));
	/* (a status the store refused first: the queue must not read it old) */
	if (loop_status_flush(pr) == -1 || loop_tx(pd) == -1)
		return -1;
	for (;;) {
		if ((rc = store_campaign_next(pd->pd_store, lab_bound(pr), &id,
		    &spec, status, &unbound)) == -1)
			return -1;
		if (rc == 0) {
			core_on_campaign(pr->pr_core, NULL);
			return 0;
		}
		memset(&ev, 0, sizeof(ev));
		if (campaign_spec_parse(spec, strlen(spec), &ev.ce_spec,
		    err) != 0) {
			log_warnx("campaign %" PRId64 ": stored document "
			    "invalid: %s", id, err);
			free(spec);
			spec = NULL;
			if (store_campaign_status(pd->pd_store, id, "failed",
			    "stored document invalid") == -1)
				return -1;
			continue;
		}
		free(spec);
		spec = NULL;
		/* A lab splits a new campaign over its rigs (lab.c (2)). */
		if (!pd->pd_lab || !unbound || strcmp(status, "queued") != 0)
			break;
		if ((split = lab_split(pr, id, &ev.ce_spec)) == -1)
			return -1;
		if (split == 2) {
			core_on_campaign(pr->pr_core, NULL);
			return 0;
		}
		if (split == 0)
			break;
	}
	/*
	 * A lab runs a campaign bound to no rig whole on this rig (no other
	 * rig was clear to share it, or it ran on a one-rig daemon before):
	 * bind it here, so that no other rig loads it too.
	 */
	if (pd->pd_lab && unbound && store_campaign_bind(pd->pd_store, id,
	    lab_rig_name(pr)) == -1)
		return -1;
	st = vocab_find(vocab_campaign_status_names, VOCAB_CAMPAIGN_N, status);
	ev.ce_id = id;
	ev.ce_status = st < 0 ? VOCAB_CAMPAIGN_QUEUED :
	    (enum vocab_campaign_status)st;
	if (ev.ce_status != VOCAB_CAMPAIGN_QUEUED &&
	    (ev.ce_interrupted = store_trial_mark_interrupted(pd->pd_store,
	    id)) == -1)
		return -1;
	cr.cr_hole = -1;
	if (store_trial_list(pd->pd_store, id, control_row, &cr) == -1) {
		if (cr.cr_hole >= 0)
			loop_write_refused(pd, "campaign %" PRId64 ": trial seq "
			    "%d is missing (the next row is seq %d): the "
			    "campaign cannot be carried on", id, cr.cr_n,
			    cr.cr_hole);
		else
			log_warnx("campaign %" PRId64 ": cannot read its "
			    "trials: %s", id, store_errmsg(pd->pd_store));
		free(cr.cr_rows);
		free(cr.cr_ids);
		return -1;
	}
	free(lk->lk_trial_ids);
	lk->lk_camp_id = id;
	lk->lk_trial_ids = cr.cr_ids;
	lk->lk_ntrial_ids = lk->lk_ntrial_committed = cr.cr_n;
	ev.ce_trials = cr.cr_rows;
	ev.ce_ntrials = cr.cr_n;
	core_on_campaign(pr->pr_core, &ev);
	free(cr.cr_rows);
	return 0;
}

void
control_restore_latch(struct probed_rig *pr)
{
	char	reason[160];

	if (record_own(pr->pr_pd) == 0 &&
	    store_latch_get(pr->pr_pd->pd_store, lab_bound(pr), reason,
	    sizeof(reason)) == 1)
		core_restore_latch(pr->pr_core, reason);
}

/* --- operator commands ------------------------------------------------- */

static const char *const control_cmd_names[PROBED_CMD_N] = {
	[PROBED_CMD_SUBMIT] = "submit", [PROBED_CMD_PAUSE] = "pause",
	[PROBED_CMD_RESUME] = "resume", [PROBED_CMD_STOP] = "stop",
	[PROBED_CMD_ABORT] = "abort", [PROBED_CMD_DELETE] = "delete",
	[PROBED_CMD_ACK_SAFETY] = "ack_safety", [PROBED_CMD_SAMPLE] = "sample",
	[PROBED_CMD_RETRACT] = "retract", [PROBED_CMD_STOP_ALL] = "stop_all",
};

/* Does the campaign name this rig? */
static int
control_names(const struct campaign_spec *cs, const char *rig)
{
	int	i;

	for (i = 0; i < cs->cs_nrigs; i++)
		if (strcmp(cs->cs_rigs[i], rig) == 0)
			return 1;
	return 0;
}

/* SUBMIT: the document was parsed and validated once, by the caller. */
static void
control_submit(struct probed *pd, const struct probed_cmd *c,
    struct probed_reply *r)
{
	struct probed_rig	*pr;
	int64_t			 id;
	char			 why[160], names[PROBED_MAX_RIGS * 36];
	int			 i;

	if (c->pcmd_campaign == NULL) {
		control_reply(r, 400, "bad_request", "no campaign document");
		return;
	}
	/* The rigs it names are this lab's. */
	for (i = 0; i < c->pcmd_campaign->cs_nrigs; i++)
		if (lab_find(pd, c->pcmd_campaign->cs_rigs[i]) == NULL) {
			lab_names(pd, names, sizeof(names));
			control_reply(r, 422, "out_of_range", "rigs: no rig \"%s\" "
			    "here (rigs: %s)", c->pcmd_campaign->cs_rigs[i], names);
			return;
		}
	/* A plan a rig cannot run is refused now, never left hanging. */
	for (i = 0; i < pd->pd_nrigs; i++) {
		pr = &pd->pd_rigs[i];
		if (c->pcmd_campaign->cs_nrigs > 0 &&
		    !control_names(c->pcmd_campaign, lab_rig_name(pr)))
			continue;
		if (core_plan_fits(&pr->pr_core->co_limits, c->pcmd_campaign,
		    why, sizeof(why)) == -1) {
			control_reply(r, 422, "out_of_range", "rig \"%s\": %s",
			    lab_rig_name(pr), why);
			return;
		}
	}
	if ((id = control_queue(pd, c->pcmd_campaign)) == -1) {
		control_reply(r, 500, "internal", "cannot queue: %s",
		    store_errmsg(pd->pd_store));
		return;
	}
	r->pr_id = id;
	control_reply(r, 201, "", "queued");
}

/* A command on a campaign that is not the one running. */
static void
control_other(struct probed *pd, const struct probed_cmd *c,
    const char *status, struct probed_reply *r)
{
	int	queued = strcmp(status, "queued") == 0;

	switch (c->pcmd_type) {
	case PROBED_CMD_DELETE:
		if (!queued)
			control_reply(r, 409, "conflict", "campaign %" PRId64 " is"
			    " %s; only a queued campaign can be deleted",
			    c->pcmd_id, status);
		else if (store_campaign_delete_queued(pd->pd_store,
		    c->pcmd_id) != 1)
			control_reply(r, 500, "internal", "delete failed: %s",
			    store_errmsg(pd->pd_store));
		else
			control_reply(r, 200, "", "deleted");
		return;
	case PROBED_CMD_ABORT:
	case PROBED_CMD_STOP:
		if (!queued)
			control_reply(r, 409, "conflict", "campaign %" PRId64
			    " is %s", c->pcmd_id, status);
		else if (store_campaign_status(pd->pd_store, c->pcmd_id,
		    c->pcmd_type == PROBED_CMD_ABORT ? "aborted" : "stopped",
		    "ended by an operator before it started") == -1)
			control_reply(r, 500, "internal", "%s",
			    store_errmsg(pd->pd_store));
		else
			control_reply(r, 200, "", "ended before it started");
		return;
	default:
		control_reply(r, 409, "conflict", "campaign %" PRId64 " is %s, "
		    "not the running campaign", c->pcmd_id, status);
		return;
	}
}

/* SAMPLE: parse the operator's document into the core's fixed fields. */
static int
control_sample_doc(struct probed *pd, const char *doc, struct core_cmd *cc,
    struct probed_reply *r)
{
	static const char *const keys[] = {
		"id", "recipe", "cast_at", "rest_h", "notes", NULL
	};
	json_error_t	 je;
	json_t		*root = NULL, *v;
	const char	*k, *const *p;
	char		*props = NULL, status[16];
	int		 i, rc = -1;

	if (doc == NULL ||
	    (root = json_loads(doc, JSON_REJECT_DUPLICATES, &je)) == NULL ||
	    !json_is_object(root)) {
		control_reply(r, 400, "bad_request", "a sample is a JSON object");
		goto done;
	}
	json_object_foreach(root, k, v) {
		for (p = keys; *p != NULL && strcmp(*p, k) != 0; p++)
			;
		if (*p == NULL) {
			control_reply(r, 400, "bad_request", "unknown field "
			    "\"%.40s\"", k);
			goto done;
		}
	}
	v = json_object_get(root, "id");
	if (!json_is_string(v) || json_string_length(v) < 1 ||
	    json_string_length(v) > 64) {
		control_reply(r, json_is_string(v) ? 422 : 400,
		    json_is_string(v) ? "out_of_range" : "bad_request",
		    "id: a string of 1..64");
		goto done;
	}
	snprintf(cc->cc_sample_id, sizeof(cc->cc_sample_id), "%s",
	    json_string_value(v));
	if ((v = json_object_get(root, "rest_h")) != NULL &&
	    (!json_is_number(v) || json_number_value(v) < 0 ||
	    json_number_value(v) > 1000)) {
		control_reply(r, json_is_number(v) ? 422 : 400,
		    json_is_number(v) ? "out_of_range" : "bad_request",
		    "rest_h: hours, 0..1000");
		goto done;
	}
	if ((props = json_dumps(root, JSON_COMPACT)) == NULL ||
	    strlen(props) >= sizeof(cc->cc_sample_props)) {
		control_reply(r, 422, "out_of_range", "sample document too long");
		goto done;
	}
	snprintf(cc->cc_sample_props, sizeof(cc->cc_sample_props), "%s", props);
	cc->cc_sample_known = store_sample_exists(pd->pd_store, cc->cc_sample_id,
	    status) != 0;
	/*
	 * Nor one confirmed for a rig of the lab, or in its trial, and not
	 * yet in the store (a sample is recorded when its trial starts).
	 */
	for (i = 0; !cc->cc_sample_known && i < pd->pd_nrigs; i++) {
		const struct core	*co = pd->pd_rigs[i].pr_core;

		if (strcmp(co->co_pending_sample, cc->cc_sample_id) == 0 ||
		    (core_trial_active(co) && strcmp(co->co_trial.tr_sample_id,
		    cc->cc_sample_id) == 0)) {
			control_reply(r, 409, "sample_used", "sample %s is "
			    "confirmed for rig %s already (or in its trial): a "
			    "sample is never used twice", cc->cc_sample_id,
			    lab_rig_name(&pd->pd_rigs[i]));
			goto done;
		}
	}
	rc = 0;
done:
	free(props);
	json_decref(root);
	return rc;
}

/* Ask rig pr's core; its result as an HTTP status. */
static void
control_core(struct probed *pd, struct probed_rig *pr,
    const struct probed_cmd *c, enum core_cmd_kind kind,
    struct probed_reply *r)
{
	static const int http[CORE_R_N] = {
		[CORE_R_DONE] = 200, [CORE_R_ACCEPTED] = 202,
		[CORE_R_CONFLICT] = 409, [CORE_R_NOT_RUNNING] = 409,
		[CORE_R_SAFETY_LATCHED] = 409, [CORE_R_RIG_UNAVAILABLE] = 409,
		[CORE_R_SAMPLE_USED] = 409,
	};
	static const char *const err[CORE_R_N] = {
		[CORE_R_DONE] = "", [CORE_R_ACCEPTED] = "",
		[CORE_R_CONFLICT] = "conflict", [CORE_R_NOT_RUNNING] = "conflict",
		[CORE_R_SAFETY_LATCHED] = "safety_latched",
		[CORE_R_RIG_UNAVAILABLE] = "rig_unavailable",
		[CORE_R_SAMPLE_USED] = "sample_used",
	};
	struct core_cmd		cc;
	enum core_result	res;
	char			detail[256];

	memset(&cc, 0, sizeof(cc));
	cc.cc_kind = kind;
	cc.cc_campaign = c->pcmd_id;
	snprintf(cc.cc_actor, sizeof(cc.cc_actor), "%s",
	    c->pcmd_actor[0] ? c->pcmd_actor : "api");
	if (kind == CORE_CMD_SAMPLE &&
	    control_sample_doc(pd, c->pcmd_spec, &cc, r) == -1)
		return;
	res = core_command(pr->pr_core, &cc, detail, sizeof(detail));
	if (pd->pd_lab)
		control_reply(r, http[res], err[res], "rig %s: %s",
		    lab_rig_name(pr), detail);
	else
		control_reply(r, http[res], err[res], "%s", detail);
	/* A sample taken now starts the trial: 201, as a resource made. */
	if (kind == CORE_CMD_SAMPLE && res == CORE_R_DONE)
		r->pr_status = 201;
}

/*
 * The rig a rig command names (c->pcmd_rig); "" names the only rig, or
 * the only latched one for an acknowledgement.  NULL: r says why.
 */
static struct probed_rig *
control_rig(struct probed *pd, const struct probed_cmd *c,
    struct probed_reply *r)
{
	struct probed_rig	*pr, *latched = NULL;
	char			 names[PROBED_MAX_RIGS * 36];
	int			 i, n = 0;

	if ((pr = lab_find(pd, c->pcmd_rig)) != NULL)
		return pr;
	if (c->pcmd_type == PROBED_CMD_ACK_SAFETY && c->pcmd_rig[0] == '\0') {
		for (i = 0; i < pd->pd_nrigs; i++)
			if (pd->pd_rigs[i].pr_core->co_latched) {
				latched = &pd->pd_rigs[i];
				n++;
			}
		if (n == 1)
			return latched;
	}
	lab_names(pd, names, sizeof(names));
	if (c->pcmd_rig[0] == '\0')
		control_reply(r, 400, "bad_request", "this lab has %d rigs: "
		    "name one (rig: %s)", pd->pd_nrigs, names);
	else
		control_reply(r, 404, "not_found", "no rig \"%s\" (rigs: %s)",
		    c->pcmd_rig, names);
	return NULL;
}

/* Append "rig: detail" of one rig's answer to a lab-wide reply. */
static void
control_gather(char *out, size_t len, const struct probed_reply *one)
{
	size_t	n = strlen(out), m = strlen(one->pr_detail);

	if (n > 0 && n + 2 < len) {
		memcpy(out + n, "; ", 2);
		n += 2;
	}
	if (m > len - 1 - n)
		m = len - 1 - n;
	memcpy(out + n, one->pr_detail, m);
	out[n + m] = '\0';
}

/*
 * PAUSE..ABORT of a campaign split over rigs: each child running on a
 * rig's core hears it.  @retval 1 some did (r set), 0 none runs
 */
static int
control_children(struct probed *pd, const struct probed_cmd *c,
    enum core_cmd_kind kind, struct probed_reply *r)
{
	struct probed_cmd	 child = *c;
	struct probed_reply	 one;
	struct probed_rig	*pr;
	char			 all[sizeof(r->pr_detail)] = "";
	int			 i, n = 0, status = 0;

	for (i = 0; i < pd->pd_nrigs; i++) {
		pr = &pd->pd_rigs[i];
		if (pr->pr_core->co_camp.cp_id == 0 || store_campaign_parent(
		    pd->pd_store, pr->pr_core->co_camp.cp_id) != c->pcmd_id)
			continue;
		memset(&one, 0, sizeof(one));
		child.pcmd_id = pr->pr_core->co_camp.cp_id;
		control_core(pd, pr, &child, kind, &one);
		control_gather(all, sizeof(all), &one);
		if (status == 0 || one.pr_status >= 400)
			status = one.pr_status;
		n++;
	}
	if (n == 0)
		return 0;
	control_reply(r, status, status >= 400 ? "conflict" : "", "%s", all);
	return 1;
}

/*
 * The lab-wide stop: every rig stops now and retracts; a campaign running
 * on a rig is aborted (its trial ends, the probe comes out).
 */
static void
control_stop_all(struct probed *pd, const struct probed_cmd *c,
    struct probed_reply *r)
{
	struct probed_cmd	 one_c = *c;
	struct probed_reply	 one;
	struct probed_rig	*pr;
	char			 all[sizeof(r->pr_detail)] = "";
	char			 d[sizeof(one.pr_detail)];
	int			 i;

	for (i = 0; i < pd->pd_nrigs; i++) {
		pr = &pd->pd_rigs[i];
		memset(&one, 0, sizeof(one));
		one_c.pcmd_id = pr->pr_core->co_camp.cp_id;
		control_core(pd, pr, &one_c, one_c.pcmd_id != 0 ?
		    CORE_CMD_ABORT : CORE_CMD_RETRACT, &one);
		if (!pd->pd_lab) {
			snprintf(d, sizeof(d), "%.200s", one.pr_detail);
			snprintf(one.pr_detail, sizeof(one.pr_detail), "rig %.32s: "
			    "%.200s", lab_rig_name(pr), d);
		}
		control_gather(all, sizeof(all), &one);
	}
	control_reply(r, 202, "", "every rig stops and retracts: %.220s", all);
}

void
control_command(struct probed *pd, const struct probed_cmd *c,
    struct probed_reply *r)
{
	struct probed_rig	*run = NULL, *pr = NULL;
	struct probed_audit	*a;
	char			 status[16] = "", result[300];
	int			 rc, i, current;
	enum core_cmd_kind	 kind;

	memset(r, 0, sizeof(*r));
	if (c->pcmd_type <= PROBED_CMD_QUIT || c->pcmd_type >= PROBED_CMD_N) {
		control_reply(r, 400, "bad_request", "unknown command %d",
		    (int)c->pcmd_type);
		return;
	}
	if (pd->pd_db_lost) {
		/* Nothing can be recorded, the audit row included: say so. */
		control_reply(r, 503, "store_lost", "%.200s; nothing is done or "
		    "recorded until probed is restarted",
		    pd->pd_rigs[0].pr_core->co_error);
		log_warnx("operator %s: %s campaign %" PRId64 ": refused, not "
		    "audited: the database is gone", c->pcmd_actor[0] ?
		    c->pcmd_actor : "api", control_cmd_names[c->pcmd_type],
		    c->pcmd_id);
		return;
	}
	/* The rig whose core runs the campaign named, if any. */
	for (i = 0; c->pcmd_id != 0 && i < pd->pd_nrigs; i++)
		if (pd->pd_rigs[i].pr_core->co_camp.cp_id == c->pcmd_id)
			run = &pd->pd_rigs[i];
	current = run != NULL;
	if (loop_tx(pd) == -1) {
		control_reply(r, 503, "store_failed", "database %s: %s",
		    pd->pd_cfg.pc_db, pd->pd_store_failed ? pd->pd_store_errmsg :
		    store_errmsg(pd->pd_store));
		goto audit;
	}
	kind = c->pcmd_type == PROBED_CMD_PAUSE ? CORE_CMD_PAUSE :
	    c->pcmd_type == PROBED_CMD_RESUME ? CORE_CMD_RESUME :
	    c->pcmd_type == PROBED_CMD_STOP ? CORE_CMD_STOP :
	    c->pcmd_type == PROBED_CMD_ABORT ? CORE_CMD_ABORT :
	    c->pcmd_type == PROBED_CMD_ACK_SAFETY ? CORE_CMD_ACK_SAFETY :
	    c->pcmd_type == PROBED_CMD_SAMPLE ? CORE_CMD_SAMPLE :
	    CORE_CMD_RETRACT;
	switch (c->pcmd_type) {
	case PROBED_CMD_SUBMIT:
		control_submit(pd, c, r);
		break;
	case PROBED_CMD_STOP_ALL:
		control_stop_all(pd, c, r);
		break;
	case PROBED_CMD_ACK_SAFETY:
	case PROBED_CMD_SAMPLE:
	case PROBED_CMD_RETRACT:
		if ((pr = control_rig(pd, c, r)) != NULL)
			control_core(pd, pr, c, kind, r);
		break;
	case PROBED_CMD_PAUSE:
	case PROBED_CMD_RESUME:
	case PROBED_CMD_STOP:
	case PROBED_CMD_ABORT:
		if (current) {
			pr = run;
			control_core(pd, run, c, kind, r);
			break;
		}
		if (pd->pd_lab && control_children(pd, c, kind, r))
			break;
		/* FALLTHROUGH */
	default:
		if (current && c->pcmd_type == PROBED_CMD_DELETE)
			control_reply(r, 409, "conflict", "campaign %" PRId64
			    " is running; abort it first", c->pcmd_id);
		else if ((rc = store_campaign_get_status(pd->pd_store,
		    c->pcmd_id, status)) == -1)
			control_reply(r, 500, "internal", "%s",
			    store_errmsg(pd->pd_store));
		else if (rc == 0)
			control_reply(r, 404, "not_found", "no campaign %" PRId64,
			    c->pcmd_id);
		else
			control_other(pd, c, status, r);
		break;
	}
audit:
	/* (1) */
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
	    control_cmd_names[c->pcmd_type]);
	snprintf(a->pa_rig, sizeof(a->pa_rig), "%s", pr != NULL &&
	    pd->pd_lab ? lab_rig_name(pr) : "");
	a->pa_campaign_id = c->pcmd_type == PROBED_CMD_SUBMIT ? r->pr_id :
	    (c->pcmd_type == PROBED_CMD_DELETE && r->pr_status == 200) ||
	    r->pr_status == 404 ? 0 : c->pcmd_id;
	a->pa_trial_id = current ? loop_trial_id(run) : 0;
	snprintf(a->pa_note, sizeof(a->pa_note), "%s", c->pcmd_note);
	snprintf(a->pa_result, sizeof(a->pa_result), "%s", result);
	pd->pd_audit_unwritten = 0;
	/* Not holding the store (loop_tx() failed): the writer may be in it. */
	if (!pd->pd_dirty) {
		log_warnx("control: audit: the database is not ours now");
		pd->pd_audit_unwritten = 1;	/* the loop defers it */
	} else if (store_audit(pd->pd_store, a->pa_rig, a->pa_actor,
	    a->pa_action,
	    a->pa_campaign_id, a->pa_trial_id, a->pa_note, a->pa_result) ==
	    -1) {
		log_warnx("control: audit: %s", store_errmsg(pd->pd_store));
		pd->pd_audit_unwritten = 1;	/* the loop defers it */
	}
	log_info("operator %s: %s campaign %" PRId64 ": %s",
	    c->pcmd_actor[0] ? c->pcmd_actor : "api",
	    control_cmd_names[c->pcmd_type], c->pcmd_type == PROBED_CMD_SUBMIT ?
	    r->pr_id : c->pcmd_id, result);
}

void
control_audit_defer(struct probed *pd, const struct probed_reply *r)
{
	struct probed_audit	*a;

	if (pd->pd_naudit_backlog == PROBED_AUDIT_BACKLOG) {
		log_warnx("control: %d operator actions wait for the database; "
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
control_audit_flush(struct probed *pd)
{
	const struct probed_audit	*a;
	int				 i;

	if (pd->pd_naudit_backlog == 0)
		return 0;
	if (pd->pd_dirty || pd->pd_db_lost || record_own(pd) == -1 ||
	    store_begin(pd->pd_store) == -1)
		return -1;
	for (i = 0; i < pd->pd_naudit_backlog; i++) {
		a = &pd->pd_audit_backlog[i];
		if (store_audit(pd->pd_store, a->pa_rig, a->pa_actor,
		    a->pa_action,
		    a->pa_campaign_id, a->pa_trial_id, a->pa_note,
		    a->pa_result) == -1)
			break;
	}
	if (i < pd->pd_naudit_backlog || store_commit(pd->pd_store) == -1) {
		(void)store_commit(pd->pd_store);	/* rolls back */
		return -1;
	}
	log_info("control: %d deferred operator actions are in the audit log "
	    "now", pd->pd_naudit_backlog);
	pd->pd_naudit_backlog = 0;
	return 0;
}
