/*
 * core_campaign.c -- the campaign lifecycle as a table-driven state
 * machine (drawn in core.h): which trial runs next, replacements for the
 * trials that did not complete, pause, stop, abort, and the end of a
 * campaign with its status and reason; the safety latch.
 *
 * Owns struct core_campaign.  Pure: the store is written through effects,
 * and read only through what the adapter loaded (core_on_campaign).
 * Invariants:
 * (1) The store is the truth at load: the queue, the trials scheduled and
 *     their statuses come from it, so a restarted daemon carries on where
 *     the last one stopped.  From then on the core's copy of the trial
 *     rows changes only together with an effect that changes the store's.
 * (2) A trial that did not complete does not count: a replacement on a new
 *     sample is scheduled for its method, up to the campaign's retry limit.
 * (3) A latched safety stop pauses the campaign, in the store at once.
 * (4) Where (1) cannot hold (the store refused a write: a trial row or a
 *     trial's end may be missing), the campaign is loaded again from the
 *     store before it goes on (core_camp_reload(), on the resume).
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core_int.h"

const char *const core_camp_state_names[CORE_C_N] = {
	"none", "running", "pausing", "paused", "stopping", "aborting"
};

const char *const core_camp_event_names[CORE_CE_N] = {
	"load_running", "load_paused", "pause", "resume", "stop", "abort",
	"halt", "idle"
};

enum camp_action {
	CA_LOAD = 0,
	CA_PAUSE,
	CA_PAUSED,
	CA_RESUME,
	CA_STOP,
	CA_ABORT,
	CA_HALT,
	CA_END_STOPPED,
	CA_END_ABORTED,
	CA_NEXT,
	CA_WANT,
	CA_NOTHING,
	CA_N
};

#define M(s)		(1u << (s))
#define DECIDE		CORE_C_N	/* next state: the action decides */
#define C_LIVE		(M(CORE_C_RUNNING) | M(CORE_C_PAUSING) | M(CORE_C_PAUSED))

static const struct camp_transition {
	unsigned int		from;
	enum core_camp_event	event;
	enum camp_action	action;
	enum core_camp_state	to;
} camp_tbl[] = {
	/* from			event			action		next */
	{ M(CORE_C_NONE),	CORE_CE_LOAD_RUNNING,	CA_LOAD,	CORE_C_RUNNING },
	{ M(CORE_C_NONE),	CORE_CE_LOAD_PAUSED,	CA_LOAD,	CORE_C_PAUSED },
	{ M(CORE_C_NONE),	CORE_CE_IDLE,		CA_WANT,	CORE_C_NONE },
	{ M(CORE_C_RUNNING),	CORE_CE_PAUSE,		CA_PAUSE,	DECIDE },
	{ M(CORE_C_PAUSING),	CORE_CE_IDLE,		CA_PAUSED,	CORE_C_PAUSED },
	{ M(CORE_C_PAUSING) | M(CORE_C_PAUSED),
				CORE_CE_RESUME,		CA_RESUME,	CORE_C_RUNNING },
	{ C_LIVE,		CORE_CE_STOP,		CA_STOP,	CORE_C_STOPPING },
	{ C_LIVE | M(CORE_C_STOPPING),
				CORE_CE_ABORT,		CA_ABORT,	CORE_C_ABORTING },
	{ C_LIVE,		CORE_CE_HALT,		CA_HALT,	CORE_C_PAUSED },
	{ M(CORE_C_STOPPING) | M(CORE_C_ABORTING),
				CORE_CE_HALT,		CA_NOTHING,	DECIDE },
	{ M(CORE_C_STOPPING),	CORE_CE_IDLE,		CA_END_STOPPED,	CORE_C_NONE },
	{ M(CORE_C_ABORTING),	CORE_CE_IDLE,		CA_END_ABORTED,	CORE_C_NONE },
	{ M(CORE_C_RUNNING),	CORE_CE_IDLE,		CA_NEXT,	DECIDE },
	{ M(CORE_C_PAUSED),	CORE_CE_IDLE,		CA_NOTHING,	DECIDE },
	{ 0,			0,			0,		0 }
};

/* --- helpers ----------------------------------------------------------- */

static void
camp_status(struct core *c, enum vocab_campaign_status st, const char *reason)
{
	struct core_fx	*fx;

	if ((fx = core_fx_add(c, CORE_FX_CAMPAIGN_STATUS)) == NULL)
		return;
	fx->fx_campaign = c->co_camp.cp_id;
	snprintf(fx->fx_text, sizeof(fx->fx_text), "%s",
	    vocab_campaign_status_names[st]);
	snprintf(fx->fx_reason, sizeof(fx->fx_reason), "%s",
	    reason != NULL ? reason : "");
}

/* Schedule one pending trial of method m at position seq, see (1). */
static int
camp_add_trial(struct core *c, int m)
{
	struct core_campaign	*cp = &c->co_camp;
	struct core_fx		*fx;
	struct core_trial_row	*r;
	int			 seq = cp->cp_ntrials;

	if (cp->cp_ntrials == cp->cp_cap) {
		int	n = cp->cp_cap ? cp->cp_cap * 2 : 64;

		if (n > CORE_MAX_TRIALS || (r = realloc(cp->cp_trials,
		    (size_t)n * sizeof(*r))) == NULL)
			return -1;
		cp->cp_trials = r;
		cp->cp_cap = n;
	}
	if ((fx = core_fx_add(c, CORE_FX_TRIAL_INSERT)) == NULL)
		return -1;
	fx->fx_campaign = cp->cp_id;
	fx->fx_seq = seq;
	fx->fx_method_idx = m;
	campaign_plan(&cp->cp_spec, m, &fx->fx_plan);
	fx->fx_hold_s = cp->cp_spec.cs_hold_s;
	r = &cp->cp_trials[cp->cp_ntrials++];
	r->ctr_seq = seq;
	r->ctr_method_idx = m;
	r->ctr_status = VOCAB_TRIAL_PENDING;
	return seq;
}

/* Counts of the trial rows: completed of method m, or (outstanding)
 * completed, pending or running. */
static int
camp_count(const struct core_campaign *cp, int m, int outstanding)
{
	int	i, n = 0;

	for (i = 0; i < cp->cp_ntrials; i++) {
		enum vocab_trial_status s = cp->cp_trials[i].ctr_status;

		if (m >= 0 && cp->cp_trials[i].ctr_method_idx != m)
			continue;
		if (s == VOCAB_TRIAL_COMPLETED || (outstanding &&
		    (s == VOCAB_TRIAL_PENDING || s == VOCAB_TRIAL_RUNNING)))
			n++;
	}
	return n;
}

/* Schedule replacements, see (2).  @retval 0 / -1 */
static int
camp_replace(struct core *c)
{
	struct core_campaign	*cp = &c->co_camp;
	struct campaign_spec	*cs = &cp->cp_spec;
	struct core_fx		*fx;
	int			 m, have, seq;

	for (m = 0; m < cs->cs_nmethods; m++)
		cp->cp_done_of[m] = camp_count(cp, m, 0);
	cp->cp_retries = cp->cp_ntrials - cs->cs_nmethods * cs->cs_repeats;
	for (m = 0; m < cs->cs_nmethods; m++)
		for (have = camp_count(cp, m, 1); have < cs->cs_repeats; have++) {
			if (cp->cp_retries >= cs->cs_retry_limit)
				return 0;
			if ((seq = camp_add_trial(c, m)) == -1)
				return -1;
			cp->cp_retries++;
			if ((fx = core_fx_add(c, CORE_FX_EVENT)) != NULL) {
				fx->fx_campaign = cp->cp_id;
				fx->fx_seq = seq;
				snprintf(fx->fx_text, sizeof(fx->fx_text), "%s",
				    vocab_event_names[VOCAB_EV_TRIAL_REPLACEMENT]);
				snprintf(fx->fx_reason, sizeof(fx->fx_reason),
				    "%s", campaign_method_name(
				    cs->cs_methods[m].cm_method));
			}
		}
	return 0;
}

/*
 * The next pending trial: the lowest seq, except that in a blocked
 * campaign a replacement runs inside its method's block, before the
 * blocks that come after it (the campaign's order is kept).
 * @retval its seq, or -1 none
 */
static int
camp_next_pending(const struct core_campaign *cp)
{
	int	rank[CAMPAIGN_MAX_METHODS], i, m, best = -1, r, rb = 0;

	for (m = 0; m < CAMPAIGN_MAX_METHODS; m++)
		rank[m] = INT32_MAX;
	for (i = 0; i < cp->cp_ntrials; i++) {
		m = cp->cp_trials[i].ctr_method_idx;
		if (m >= 0 && m < CAMPAIGN_MAX_METHODS && rank[m] == INT32_MAX)
			rank[m] = i;
	}
	for (i = 0; i < cp->cp_ntrials; i++) {
		if (cp->cp_trials[i].ctr_status != VOCAB_TRIAL_PENDING)
			continue;
		m = cp->cp_trials[i].ctr_method_idx;
		r = cp->cp_spec.cs_order == CAMPAIGN_ORDER_BLOCKED && m >= 0 &&
		    m < CAMPAIGN_MAX_METHODS ? rank[m] : 0;
		if (best == -1 || r < rb) {
			best = i;
			rb = r;
		}
	}
	return best;
}

/* End the current campaign. */
static void
camp_end(struct core *c, enum vocab_campaign_status st, const char *reason)
{
	struct core_campaign	*cp = &c->co_camp;
	struct core_fx		*fx;

	camp_status(c, st, reason);
	core_event(c, -1, VOCAB_EV_CAMPAIGN_END, vocab_campaign_status_names[st]);
	core_log(c, 0, "campaign %" PRId64 " \"%s\": %s%s%s", cp->cp_id,
	    cp->cp_spec.cs_name, vocab_campaign_status_names[st],
	    reason ? ": " : "", reason ? reason : "");
	if ((fx = core_fx_add(c, CORE_FX_CAMPAIGN_END)) != NULL) {
		fx->fx_campaign = cp->cp_id;
		snprintf(fx->fx_text, sizeof(fx->fx_text), "%s",
		    vocab_campaign_status_names[st]);
	}
	if (st != VOCAB_CAMPAIGN_COMPLETED)
		c->co_failed = 1;
	free(cp->cp_trials);
	memset(cp, 0, sizeof(*cp));
	cp->cp_end = st;
	core_fx_add(c, CORE_FX_COMMIT);
}

/* --- actions ------------------------------------------------------------- */

static enum core_camp_state
ca_load(struct core *c, enum core_camp_state to)
{
	struct core_campaign	*cp = &c->co_camp;
	int			 i;

	cp->cp_total = cp->cp_spec.cs_nmethods * cp->cp_spec.cs_repeats;
	if (cp->cp_ntrials == 0) {
		int	*order, n;

		if ((order = calloc((size_t)cp->cp_total, sizeof(*order))) ==
		    NULL)
			return CORE_C_NONE;
		n = campaign_order(&cp->cp_spec, order);
		for (i = 0; i < n; i++)
			(void)camp_add_trial(c, order[i]);
		free(order);
		core_log(c, 0, "campaign %" PRId64 " \"%s\": %d trials",
		    cp->cp_id, cp->cp_spec.cs_name, cp->cp_total);
	} else
		core_log(c, 0, "campaign %" PRId64 " \"%s\": carrying on",
		    cp->cp_id, cp->cp_spec.cs_name);
	cp->cp_done = camp_count(cp, -1, 0);
	for (i = 0; i < cp->cp_spec.cs_nmethods; i++)
		cp->cp_done_of[i] = camp_count(cp, i, 0);
	if (to == CORE_C_PAUSED || c->co_latched) {
		core_log(c, 0, "campaign %" PRId64 ": paused; waiting for resume",
		    cp->cp_id);
		return CORE_C_PAUSED;
	}
	camp_status(c, VOCAB_CAMPAIGN_RUNNING, NULL);
	core_event(c, -1, VOCAB_EV_CAMPAIGN_RUNNING, NULL);
	return CORE_C_RUNNING;
}

static enum core_camp_state
ca_pause(struct core *c, enum core_camp_state to)
{
	(void)to;
	if (core_trial_active(c))
		return CORE_C_PAUSING;
	camp_status(c, VOCAB_CAMPAIGN_PAUSED, NULL);
	core_log(c, 0, "campaign %" PRId64 ": paused", c->co_camp.cp_id);
	return CORE_C_PAUSED;
}

static enum core_camp_state
ca_paused(struct core *c, enum core_camp_state to)
{
	camp_status(c, VOCAB_CAMPAIGN_PAUSED, NULL);
	core_log(c, 0, "campaign %" PRId64 ": paused", c->co_camp.cp_id);
	return to;
}

static enum core_camp_state
ca_resume(struct core *c, enum core_camp_state to)
{
	c->co_camp.cp_reason[0] = '\0';
	camp_status(c, VOCAB_CAMPAIGN_RUNNING, NULL);
	return to;
}

static enum core_camp_state
ca_stop(struct core *c, enum core_camp_state to)
{
	(void)c;
	return to;
}

static enum core_camp_state
ca_abort(struct core *c, enum core_camp_state to)
{
	struct core_trial	*t = &c->co_trial;

	if (core_trial_active(c) && t->tr_state != CORE_T_RETRACT) {
		snprintf(t->tr_reason, sizeof(t->tr_reason), "%s",
		    c->co_camp.cp_reason);
		(void)core_trial_fsm(c, CORE_TE_ABORT, c->co_complete_ns);
	}
	return to;
}

static enum core_camp_state
ca_halt(struct core *c, enum core_camp_state to)
{
	camp_status(c, VOCAB_CAMPAIGN_PAUSED, c->co_camp.cp_reason);
	core_log(c, 1, "campaign %" PRId64 ": paused: %s", c->co_camp.cp_id,
	    c->co_camp.cp_reason);
	return to;
}

/* The campaign ends as asked (its reason: who stopped or aborted it). */
static enum core_camp_state
camp_end_asked(struct core *c, enum core_camp_state to,
    enum vocab_campaign_status st)
{
	char	reason[160];

	snprintf(reason, sizeof(reason), "%s", c->co_camp.cp_reason);
	camp_end(c, st, reason);
	return to;
}

static enum core_camp_state
ca_end_stopped(struct core *c, enum core_camp_state to)
{
	return camp_end_asked(c, to, VOCAB_CAMPAIGN_STOPPED);
}

static enum core_camp_state
ca_end_aborted(struct core *c, enum core_camp_state to)
{
	return camp_end_asked(c, to, VOCAB_CAMPAIGN_ABORTED);
}

/* No trial runs: start the next one, or end the campaign. */
static enum core_camp_state
ca_next(struct core *c, enum core_camp_state to)
{
	struct core_campaign	*cp = &c->co_camp;
	char			 why[160];
	int			 i;

	(void)to;
	/* The rig may have changed since submission: never hang on it. */
	if (core_plan_fits(&c->co_limits, &cp->cp_spec, why, sizeof(why)) ==
	    -1) {
		char	reason[160];

		snprintf(reason, sizeof(reason), "the rig cannot run it: %.120s",
		    why);
		camp_end(c, VOCAB_CAMPAIGN_FAILED, reason);
		return CORE_C_NONE;
	}
	for (;;) {
		if (camp_replace(c) == -1) {
			camp_end(c, VOCAB_CAMPAIGN_FAILED, "cannot schedule a "
			    "replacement trial");
			return CORE_C_NONE;
		}
		cp->cp_done = camp_count(cp, -1, 0);
		if ((i = camp_next_pending(cp)) == -1)
			break;
		if (core_trial_start(c, i) == 0)
			return CORE_C_RUNNING;
		/* Not startable (an invalid plan): end it, never retry it. */
		{
			struct core_fx	*fx = core_fx_add(c, CORE_FX_TRIAL_FINISH);

			cp->cp_trials[i].ctr_status = VOCAB_TRIAL_FAULTED;
			if (fx != NULL) {
				fx->fx_campaign = cp->cp_id;
				fx->fx_seq = i;
				fx->fx_t_ns = -1;
				snprintf(fx->fx_text, sizeof(fx->fx_text), "%s",
				    vocab_trial_status_names[VOCAB_TRIAL_FAULTED]);
				snprintf(fx->fx_reason, sizeof(fx->fx_reason),
				    "cannot start: the plan is invalid");
			}
		}
	}
	if (cp->cp_done >= cp->cp_total) {
		snprintf(why, sizeof(why), "every method has its %d valid "
		    "repeats", cp->cp_spec.cs_repeats);
		camp_end(c, VOCAB_CAMPAIGN_COMPLETED, why);
	} else
		camp_end(c, VOCAB_CAMPAIGN_FAILED, "retry limit reached before "
		    "every method had its repeats");
	return CORE_C_NONE;
}

/* No campaign: ask the adapter for the next one (once). */
static enum core_camp_state
ca_want(struct core *c, enum core_camp_state to)
{
	if (!c->co_loading && !c->co_queue_empty &&
	    c->co_mono_ns >= c->co_load_retry_ns) {
		c->co_loading = 1;
		(void)core_fx_add(c, CORE_FX_LOAD_CAMPAIGN);
	}
	return to;
}

static enum core_camp_state
ca_nothing(struct core *c, enum core_camp_state to)
{
	(void)to;
	return c->co_camp.cp_state;
}

static enum core_camp_state (*const camp_actions[CA_N])(struct core *,
    enum core_camp_state) = {
	[CA_LOAD] = ca_load,
	[CA_PAUSE] = ca_pause,
	[CA_PAUSED] = ca_paused,
	[CA_RESUME] = ca_resume,
	[CA_STOP] = ca_stop,
	[CA_ABORT] = ca_abort,
	[CA_HALT] = ca_halt,
	[CA_END_STOPPED] = ca_end_stopped,
	[CA_END_ABORTED] = ca_end_aborted,
	[CA_NEXT] = ca_next,
	[CA_WANT] = ca_want,
	[CA_NOTHING] = ca_nothing,
};

int
core_camp_fsm(struct core *c, enum core_camp_event ev)
{
	const struct camp_transition	*tt;
	enum core_camp_state		 from = c->co_camp.cp_state, to;

	/* IDLE says that no trial runs: with one running it is refused. */
	if (ev == CORE_CE_IDLE && core_trial_active(c))
		return -1;
	for (tt = camp_tbl; tt->from != 0; tt++)
		if ((tt->from & M(from)) && tt->event == ev)
			break;
	if (tt->from == 0)
		return -1;	/* not in this state: the caller says why */
	/* The actions that end the campaign clear it: keep their verdict. */
	to = camp_actions[tt->action](c, tt->to == DECIDE ? from : tt->to);
	if (tt->to != DECIDE)
		to = tt->action == CA_END_STOPPED || tt->action ==
		    CA_END_ABORTED ? CORE_C_NONE : tt->to;
	c->co_camp.cp_state = to;
	if (from != to)
		core_log(c, 2, "campaign: %s --%s--> %s",
		    core_camp_state_names[from], core_camp_event_names[ev],
		    core_camp_state_names[to]);
	/* Invariants: a campaign without an id is none; a trial needs one. */
	if ((to == CORE_C_NONE) != (c->co_camp.cp_id == 0) ||
	    (core_trial_active(c) && c->co_camp.cp_id == 0))
		core_log(c, 1, "core: campaign invariant broken in %s",
		    core_camp_state_names[to]);
	return 0;
}

/* (4): forget the campaign, not ended, and load it again. */
void
core_camp_reload(struct core *c)
{
	struct core_campaign	*cp = &c->co_camp;
	struct core_fx		*fx;
	int64_t			 id = cp->cp_id;

	core_log(c, 0, "campaign %" PRId64 ": a write was refused since it "
	    "was loaded: reading its trials again from the database", id);
	free(cp->cp_trials);
	memset(cp, 0, sizeof(*cp));
	/* a trial the failure ended is in the store's rows, not ours */
	if (c->co_trial.tr_state == CORE_T_DONE)
		core_trial_reset(&c->co_trial);
	c->co_queue_empty = 0;
	c->co_load_retry_ns = 0;
	c->co_loading = 1;
	if ((fx = core_fx_add(c, CORE_FX_LOAD_CAMPAIGN)) != NULL)
		fx->fx_campaign = id;
}

/* --- safety ------------------------------------------------------------ */

void
core_latch(struct core *c, const char *reason)
{
	struct core_campaign	*cp = &c->co_camp;
	struct core_fx		*fx;

	if (c->co_latched)
		return;
	c->co_latched = 1;
	snprintf(c->co_latch_reason, sizeof(c->co_latch_reason), "%s", reason);
	core_log(c, 1, "SAFETY STOP latched: %s", reason);
	/* (3): in the store at once, with the pause. */
	if ((fx = core_fx_add(c, CORE_FX_LATCH_SET)) != NULL) {
		fx->fx_campaign = cp->cp_id;
		fx->fx_seq = core_trial_active(c) || c->co_trial.tr_state ==
		    CORE_T_DONE ? c->co_trial.tr_seq : -1;
		snprintf(fx->fx_reason, sizeof(fx->fx_reason), "%s", reason);
	}
	if (cp->cp_id != 0) {
		snprintf(cp->cp_reason, sizeof(cp->cp_reason), "safety stop: "
		    "%.140s", reason);
		(void)core_camp_fsm(c, CORE_CE_HALT);
	}
}
