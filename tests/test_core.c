/*
 * test_core.c -- the experiment core alone (daemon/core/): no DDS, no
 * SQLite, no clock.  Walks every (state, event) pair of the trial and the
 * campaign tables against an expectation written here from the diagrams
 * in core.h, and drives whole trials by events, reading the effects.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "core_int.h"

/* --- helpers ----------------------------------------------------------- */

static struct core *
tc_new(void)
{
	struct core		*c = calloc(1, sizeof(*c));
	struct core_config	 cf = { 5.0, 0, INT64_C(250000000) };

	assert_non_null(c);
	assert_int_equal(core_init(c, &cf), 0);
	core_on_rig_seen(c, 0, 0);
	core_on_liveliness(c, 1);
	/* the rig's first state: the probe at the surface */
	core_on_state(c, &(struct core_state_ev){ .te_t_ns = 0 });
	core_effects_clear(c);
	return c;
}

static void
tc_free(struct core *c)
{
	core_free(c);
	free(c);
}

/* Does the effects list hold an effect of kind k (with text, if given)? */
static int
tc_has(const struct core *c, enum core_fx_kind k, const char *text)
{
	const struct core_fx	*fx;
	size_t			 i, n;

	fx = core_effects(c, &n);
	for (i = 0; i < n; i++)
		if (fx[i].fx_kind == k && (text == NULL ||
		    strcmp(fx[i].fx_text, text) == 0))
			return 1;
	return 0;
}

static size_t
tc_count(const struct core *c, enum core_fx_kind k)
{
	const struct core_fx	*fx;
	size_t			 i, n, m = 0;

	fx = core_effects(c, &n);
	for (i = 0; i < n; i++)
		m += fx[i].fx_kind == k;
	return m;
}

/* A campaign (id 7) of one direct trial at 5 mm/s to depth mm, a 1 s hold. */
static void
tc_campaign_ev(struct core_campaign_ev *ev, double depth_mm,
    enum vocab_campaign_status st)
{
	memset(ev, 0, sizeof(*ev));
	ev->ce_id = 7;
	campaign_spec_default(&ev->ce_spec);
	ev->ce_spec.cs_nmethods = 1;
	ev->ce_spec.cs_repeats = 1;
	ev->ce_spec.cs_depth_mm = depth_mm;
	ev->ce_spec.cs_hold_s = 1;
	ev->ce_spec.cs_methods[0].cm_speed_mm_s = 5;
	ev->ce_status = st;
}

/* Load that campaign into c. */
static void
tc_campaign(struct core *c, double depth_mm, enum vocab_campaign_status st)
{
	struct core_campaign_ev	ev;

	tc_campaign_ev(&ev, depth_mm, st);
	c->co_loading = 1;
	core_on_campaign(c, &ev);
}

/* A core whose trial is in state s (reached by the table itself). */
static struct core *
tc_trial_in(enum core_trial_state s)
{
	struct core	*c = tc_new();

	if (s == CORE_T_IDLE)
		return c;
	tc_campaign(c, 10, VOCAB_CAMPAIGN_RUNNING);
	assert_int_equal(c->co_trial.tr_state, CORE_T_LOADING);
	if (s == CORE_T_DONE) {
		assert_int_equal(core_trial_fsm(c, CORE_TE_ABORT, 0), 0);
		assert_int_equal(c->co_trial.tr_state, CORE_T_DONE);
	} else if (s != CORE_T_LOADING) {
		/* the table's own way there, then the state itself */
		snprintf(c->co_trial.tr_sample_id, 65, "s-1");
		assert_int_equal(core_trial_fsm(c, CORE_TE_SAMPLE_READY, 0), 0);
		if (s == CORE_T_PREFLIGHT) {
			snprintf(c->co_trial.tr_preflight, 160, "test");
			assert_int_equal(core_trial_fsm(c,
			    CORE_TE_PREFLIGHT_FAIL, 0), 0);
		} else if (s != CORE_T_TARE) {
			assert_int_equal(core_trial_fsm(c, CORE_TE_TARE_DONE,
			    0), 0);
			if (s == CORE_T_HOLD || s == CORE_T_RETRACT)
				assert_int_equal(core_trial_fsm(c,
				    CORE_TE_INSERT_DONE, 0), 0);
			if (s == CORE_T_RETRACT)
				assert_int_equal(core_trial_fsm(c,
				    CORE_TE_HOLD_DONE, 0), 0);
		}
	}
	assert_int_equal(c->co_trial.tr_state, s);
	core_effects_clear(c);
	return c;
}

/* --- the trial table --------------------------------------------------- */

#define X	CORE_T_N	/* refused: -1, the state stays */
#define F	(CORE_T_N + 1)	/* unexpected: faulted, DONE */

/* The expectation, from the diagram in core.h. */
static const int trial_expect[CORE_T_N][CORE_TE_N] = {
	/* START SREADY SUSED TDONE PFAIL  POK  MDONE IDONE HDONE RDONE ABORT FAULT SAFETY */
	[CORE_T_IDLE] = { CORE_T_LOADING, X, X, X, X, X, X, X, X, X, X, X, X },
	[CORE_T_LOADING] = { F, CORE_T_TARE, CORE_T_LOADING, F, F, F, F, F, F,
	    F, CORE_T_DONE, CORE_T_DONE, F },
	[CORE_T_TARE] = { F, F, F, CORE_T_INSERT, CORE_T_PREFLIGHT, F, F, F,
	    F, F, CORE_T_RETRACT, CORE_T_DONE, CORE_T_RETRACT },
	[CORE_T_PREFLIGHT] = { F, F, F, F, F, CORE_T_TARE, F, F, F, F,
	    CORE_T_RETRACT, CORE_T_DONE, CORE_T_RETRACT },
	[CORE_T_INSERT] = { F, F, F, F, F, F, CORE_T_INSERT, CORE_T_HOLD, F,
	    F, CORE_T_RETRACT, CORE_T_DONE, CORE_T_RETRACT },
	[CORE_T_HOLD] = { F, F, F, F, F, F, F, F, CORE_T_RETRACT, F,
	    CORE_T_RETRACT, CORE_T_DONE, CORE_T_RETRACT },
	[CORE_T_RETRACT] = { F, F, F, F, F, F, F, F, F, CORE_T_DONE,
	    CORE_T_RETRACT, CORE_T_DONE, CORE_T_RETRACT },
	[CORE_T_DONE] = { X, X, X, X, X, X, X, X, X, X, X, X, X },
};

static void
test_trial_every_pair(void **state)
{
	int	s, e, rc, want;

	(void)state;
	for (s = 0; s < CORE_T_N; s++)
		for (e = 0; e < CORE_TE_N; e++) {
			struct core	*c = tc_trial_in((enum core_trial_state)s);

			if (e == CORE_TE_PREFLIGHT_FAIL)
				snprintf(c->co_trial.tr_preflight, 160, "why");
			want = trial_expect[s][e];
			rc = core_trial_fsm(c, (enum core_trial_event)e, 1000);
			if (want == X) {
				assert_int_equal(rc, -1);
				assert_int_equal(c->co_trial.tr_state, s);
				assert_int_equal(core_effects(c, &(size_t){0}) ==
				    NULL || tc_count(c, CORE_FX_MOVE) == 0, 1);
			} else if (want == F) {
				/* unexpected in an active state: a fault */
				assert_int_equal(c->co_trial.tr_state,
				    CORE_T_DONE);
				assert_true(tc_has(c, CORE_FX_STOP_ALL, NULL));
				assert_true(tc_has(c, CORE_FX_TRIAL_FINISH,
				    "faulted"));
			} else {
				if ((int)c->co_trial.tr_state != want)
					fail_msg("%s --%s--> %s, want %s",
					    core_trial_state_names[s],
					    core_trial_event_names[e],
					    core_trial_state_names[
					    c->co_trial.tr_state],
					    core_trial_state_names[want]);
				assert_int_equal(rc, 0);
			}
			/* Effects the diagram promises. */
			if (e == CORE_TE_ABORT && want == CORE_T_RETRACT &&
			    s != CORE_T_RETRACT) {
				assert_true(tc_has(c, CORE_FX_STOP_ALL, NULL));
				assert_int_equal(tc_count(c, CORE_FX_MOVE), 1);
			}
			if (e == CORE_TE_ABORT && s == CORE_T_RETRACT)
				assert_false(tc_has(c, CORE_FX_STOP_ALL, NULL));
			if (e == CORE_TE_SAFETY && want == CORE_T_RETRACT) {
				assert_true(c->co_latched);
				assert_true(tc_has(c, CORE_FX_LATCH_SET, NULL));
				assert_int_equal(tc_has(c, CORE_FX_STOP_ALL,
				    NULL), s != CORE_T_RETRACT);
			}
			if (e == CORE_TE_FAULT && want == CORE_T_DONE)
				assert_true(tc_has(c, CORE_FX_TRIAL_FINISH,
				    s == CORE_T_LOADING ? "faulted" : NULL));
			if (e == CORE_TE_TARE_DONE && want == CORE_T_INSERT)
				assert_true(tc_count(c, CORE_FX_MOVE) >= 1);
			if (e == CORE_TE_START && want == CORE_T_LOADING)
				assert_true(tc_has(c, CORE_FX_NEW_SAMPLE, NULL));
			tc_free(c);
		}
}

/* IDLE + START needs a trial row: it is walked through core_trial_start. */
static void
test_trial_start(void **state)
{
	struct core	*c = tc_new();

	(void)state;
	tc_campaign(c, 10, VOCAB_CAMPAIGN_RUNNING);
	assert_int_equal(c->co_trial.tr_state, CORE_T_LOADING);
	assert_true(tc_has(c, CORE_FX_TRIAL_INSERT, NULL));
	assert_true(tc_has(c, CORE_FX_NEW_SAMPLE, NULL));
	assert_true(tc_has(c, CORE_FX_CAMPAIGN_STATUS, "running"));
	tc_free(c);
}

/* --- the campaign table ------------------------------------------------ */

#define CX	CORE_C_N	/* refused */

static const int camp_expect[CORE_C_N][CORE_CE_N] = {
	/* LOAD_RUN  LOAD_PAUSED  PAUSE  RESUME  STOP  ABORT  HALT  IDLE */
	[CORE_C_NONE] = { CORE_C_RUNNING, CORE_C_PAUSED, CX, CX, CX, CX, CX,
	    CORE_C_NONE },
	[CORE_C_RUNNING] = { CX, CX, CORE_C_PAUSING, CX, CORE_C_STOPPING,
	    CORE_C_ABORTING, CORE_C_PAUSED, CORE_C_RUNNING },
	[CORE_C_PAUSING] = { CX, CX, CX, CORE_C_RUNNING, CORE_C_STOPPING,
	    CORE_C_ABORTING, CORE_C_PAUSED, CORE_C_PAUSED },
	[CORE_C_PAUSED] = { CX, CX, CX, CORE_C_RUNNING, CORE_C_STOPPING,
	    CORE_C_ABORTING, CORE_C_PAUSED, CORE_C_PAUSED },
	[CORE_C_STOPPING] = { CX, CX, CX, CX, CX, CORE_C_ABORTING,
	    CORE_C_STOPPING, CORE_C_NONE },
	[CORE_C_ABORTING] = { CX, CX, CX, CX, CX, CX, CORE_C_ABORTING,
	    CORE_C_NONE },
};

/* A core whose campaign is in state s, with its trial running (LOADING). */
static struct core *
tc_camp_in(enum core_camp_state s)
{
	struct core	*c = tc_new();

	if (s == CORE_C_NONE) {
		c->co_camp.cp_id = 0;
		return c;
	}
	tc_campaign(c, 10, VOCAB_CAMPAIGN_RUNNING);
	assert_int_equal(c->co_camp.cp_state, CORE_C_RUNNING);
	if (s != CORE_C_RUNNING)
		c->co_camp.cp_state = s;	/* the state under test */
	core_effects_clear(c);
	return c;
}

static void
test_campaign_every_pair(void **state)
{
	int	s, e, rc, want;

	(void)state;
	for (s = 0; s < CORE_C_N; s++)
		for (e = 0; e < CORE_CE_N; e++) {
			struct core	*c = tc_camp_in((enum core_camp_state)s);

			if (s == CORE_C_NONE && (e == CORE_CE_LOAD_RUNNING ||
			    e == CORE_CE_LOAD_PAUSED)) {
				/* what core_on_campaign sets before the event */
				c->co_camp.cp_id = 9;
				campaign_spec_default(&c->co_camp.cp_spec);
			}
			if (e == CORE_CE_IDLE && s != CORE_C_NONE) {
				/* IDLE claims no trial runs: make it so */
				assert_int_equal(core_camp_fsm(c, e), -1);
				core_trial_reset(&c->co_trial);
				c->co_camp.cp_trials[0].ctr_status =
				    VOCAB_TRIAL_FAULTED;
				core_effects_clear(c);
			}
			want = camp_expect[s][e];
			rc = core_camp_fsm(c, (enum core_camp_event)e);
			if (want == CX) {
				assert_int_equal(rc, -1);
				assert_int_equal(c->co_camp.cp_state, s);
				assert_int_equal(core_effects(c, &(size_t){0}) ==
				    NULL || tc_count(c, CORE_FX_CAMPAIGN_STATUS) ==
				    0, 1);
			} else {
				assert_int_equal(rc, 0);
				if ((int)c->co_camp.cp_state != want)
					fail_msg("%s --%s--> %s, want %s",
					    core_camp_state_names[s],
					    core_camp_event_names[e],
					    core_camp_state_names[
					    c->co_camp.cp_state],
					    core_camp_state_names[want]);
			}
			if (e == CORE_CE_HALT && want == CORE_C_PAUSED)
				assert_true(tc_has(c, CORE_FX_CAMPAIGN_STATUS,
				    "paused"));
			if (e == CORE_CE_IDLE && s == CORE_C_STOPPING)
				assert_true(tc_has(c, CORE_FX_CAMPAIGN_END,
				    "stopped"));
			if (e == CORE_CE_IDLE && s == CORE_C_ABORTING)
				assert_true(tc_has(c, CORE_FX_CAMPAIGN_END,
				    "aborted"));
			if (e == CORE_CE_IDLE && s == CORE_C_NONE)
				assert_true(tc_has(c, CORE_FX_LOAD_CAMPAIGN,
				    NULL));
			if (e == CORE_CE_ABORT && want == CORE_C_ABORTING)
				/* the trial (LOADING) ends at once */
				assert_true(tc_has(c, CORE_FX_TRIAL_FINISH,
				    "aborted"));
			tc_free(c);
		}
}

/* --- whole trials, by events ------------------------------------------- */

/* Feed the rig's side: a state every 10 ms, 10 force samples between. */
struct tc_rig {
	int64_t		t_ns;
	uint64_t	seq;
	double		pos[4];
	uint64_t	done[4];
	double		force_n;
	int64_t		disp_row_ns;	/* the last field recorded */
	struct core_trial_result end;	/* tc_advance(): the last trial's */
	char		end_status[16];	/* and how it ended */
};

/* The rig's state now, then the loop's tick with time complete there. */
static void
tc_report(struct core *c, const struct tc_rig *r, int64_t complete_ns)
{
	struct core_state_ev	 st;
	struct core_tick	 tk;

	memset(&st, 0, sizeof(st));
	st.te_t_ns = r->t_ns;
	memcpy(st.te_pos_mm, r->pos, sizeof(st.te_pos_mm));
	memcpy(st.te_completed, r->done, sizeof(st.te_completed));
	core_on_state(c, &st);
	memset(&tk, 0, sizeof(tk));
	tk.tk_complete_ns = complete_ns;
	tk.tk_mono_ns = r->t_ns;
	tk.tk_last_rx_mono_ns = r->t_ns;
	tk.tk_free_mb = 1e6;
	core_on_tick(c, &tk);
}

static void
tc_advance(struct core *c, struct tc_rig *r, int64_t until_ns)
{
	const struct core_fx	*fx;
	size_t			 i, n;
	int			 k, s;

	while (r->t_ns < until_ns) {
		for (k = 0; k < 10; k++) {
			r->t_ns += 1000000;
			core_on_force(c, r->seq++, r->t_ns, r->force_n, 0, 1);
		}
		/* the rig: each move completes at once, at its target */
		fx = core_effects(c, &n);
		for (i = 0; i < n; i++)
			if (fx[i].fx_kind == CORE_FX_TRIAL_FINISH &&
			    fx[i].fx_result != NULL) {
				r->end = *fx[i].fx_result;
				snprintf(r->end_status, sizeof(r->end_status),
				    "%s", fx[i].fx_text);
			}
			else if (fx[i].fx_kind == CORE_FX_MOVE)
				for (s = 0; s < 4; s++)
					if (fx[i].fx_seg == PLAN_ALL ||
					    fx[i].fx_seg == s) {
						r->pos[s] = fx[i].fx_mm;
						r->done[s] = fx[i].fx_cmd_id;
					}
		core_effects_clear(c);
		tc_report(c, r, r->t_ns);
	}
}

static void
tc_sample(struct core *c, int64_t t_ns, const char *id, int known)
{
	struct core_status_ev	ev;

	memset(&ev, 0, sizeof(ev));
	ev.se_t_ns = t_ns;
	ev.se_ours = 1;
	ev.se_sample_loaded = 1;
	ev.se_sample_known = known;
	ev.se_last_cmd_id = c->co_cmd_id;
	snprintf(ev.se_sample_id, sizeof(ev.se_sample_id), "%s", id);
	core_on_status(c, &ev);
}

/* The operator confirms sample id (a hardware rig): the command's result. */
static enum core_result
tc_confirm(struct core *c, const char *id, int known, char *d, size_t dl)
{
	struct core_cmd	cmd;

	memset(&cmd, 0, sizeof(cmd));
	cmd.cc_kind = CORE_CMD_SAMPLE;
	cmd.cc_sample_known = known;
	snprintf(cmd.cc_sample_id, sizeof(cmd.cc_sample_id), "%s", id);
	return core_command(c, &cmd, d, dl);
}

static void
test_trial_completes(void **state)
{
	struct core	*c = tc_new();
	struct tc_rig	 r = { 0 };

	(void)state;
	tc_campaign(c, 2, VOCAB_CAMPAIGN_RUNNING);
	tc_sample(c, 0, "old", 1);		/* used before: ask again */
	assert_true(tc_has(c, CORE_FX_EVENT, "sample_refused"));
	assert_int_equal(c->co_trial.tr_state, CORE_T_LOADING);
	tc_sample(c, 0, "fresh", 0);
	assert_int_equal(c->co_trial.tr_state, CORE_T_TARE);
	assert_true(tc_has(c, CORE_FX_SAMPLE_INSERT, "fresh"));
	core_effects_clear(c);
	tc_advance(c, &r, CORE_TARE_NS + 20000000);
	assert_true(c->co_trial.tr_state == CORE_T_INSERT ||
	    c->co_trial.tr_state == CORE_T_HOLD);
	tc_advance(c, &r, 3000000000);
	/* retracted and done: the campaign completes, nothing left */
	assert_int_equal(c->co_camp.cp_id, 0);
	assert_int_equal(c->co_camp.cp_end, VOCAB_CAMPAIGN_COMPLETED);
	assert_false(c->co_failed);
	tc_free(c);
}

static void
test_over_force_latches(void **state)
{
	struct core		*c = tc_new();
	struct tc_rig		 r = { 0 };
	struct core_cmd		 cmd;
	char			 d[256];

	(void)state;
	tc_campaign(c, 10, VOCAB_CAMPAIGN_RUNNING);
	tc_sample(c, 0, "s1", 0);
	tc_advance(c, &r, CORE_TARE_NS + 100000000);
	assert_true(c->co_trial.tr_state == CORE_T_INSERT ||
	    c->co_trial.tr_state == CORE_T_HOLD);
	r.force_n = 9.0;			/* over the 5 N limit */
	tc_advance(c, &r, r.t_ns + 20000000);
	assert_true(c->co_latched);
	assert_int_equal(core_state(c), VOCAB_STATE_SAFETY_STOP);
	/* resume is refused until acknowledged */
	memset(&cmd, 0, sizeof(cmd));
	cmd.cc_kind = CORE_CMD_RESUME;
	cmd.cc_campaign = 7;
	tc_advance(c, &r, r.t_ns + 2000000000);
	assert_int_equal(core_command(c, &cmd, d, sizeof(d)),
	    CORE_R_SAFETY_LATCHED);
	cmd.cc_kind = CORE_CMD_ACK_SAFETY;
	assert_int_equal(core_command(c, &cmd, d, sizeof(d)), CORE_R_DONE);
	assert_true(tc_has(c, CORE_FX_ACK_SAFETY, NULL));
	cmd.cc_kind = CORE_CMD_RESUME;
	assert_int_equal(core_command(c, &cmd, d, sizeof(d)), CORE_R_DONE);
	assert_int_equal(c->co_camp.cp_state, CORE_C_RUNNING);
	tc_free(c);
}

static void
test_pause_is_pausing(void **state)
{
	struct core	*c = tc_new();
	struct core_cmd	 cmd;
	char		 d[256], r[200], a[200];

	(void)state;
	tc_campaign(c, 10, VOCAB_CAMPAIGN_RUNNING);
	memset(&cmd, 0, sizeof(cmd));
	cmd.cc_kind = CORE_CMD_PAUSE;
	cmd.cc_campaign = 7;
	assert_int_equal(core_command(c, &cmd, d, sizeof(d)), CORE_R_ACCEPTED);
	assert_int_equal(core_state(c), VOCAB_STATE_PAUSING);
	core_reason(c, r, sizeof(r), a, sizeof(a));
	assert_non_null(strstr(r, "pausing"));
	assert_int_equal(core_command(c, &cmd, d, sizeof(d)), CORE_R_CONFLICT);
	cmd.cc_campaign = 8;
	assert_int_equal(core_command(c, &cmd, d, sizeof(d)),
	    CORE_R_NOT_RUNNING);
	tc_free(c);
}

/* A hardware rig: a sample confirmed with the probe inside is refused. */
static void
test_sample_refused_inside(void **state)
{
	struct core		*c = tc_new();
	struct core_state_ev	 st;
	char			 d[256];

	(void)state;
	c->co_rig_hardware = 1;
	memset(&st, 0, sizeof(st));
	st.te_pos_mm[2] = 12.0;
	core_on_state(c, &st);
	assert_int_equal(tc_confirm(c, "G1", 0, d, sizeof(d)), CORE_R_CONFLICT);
	assert_non_null(strstr(d, "not at the surface"));
	st.te_pos_mm[2] = 0.0;
	core_on_state(c, &st);
	assert_int_equal(tc_confirm(c, "G1", 0, d, sizeof(d)), CORE_R_ACCEPTED);
	c->co_pending_sample[0] = '\0';
	assert_int_equal(tc_confirm(c, "G1", 1, d, sizeof(d)),
	    CORE_R_SAMPLE_USED);
	tc_free(c);
}

/* In a blocked campaign a replacement runs inside its method's block. */
static void
test_replacement_keeps_order(void **state)
{
	struct core		*c = tc_new();
	struct core_campaign_ev	 ev;

	(void)state;
	memset(&ev, 0, sizeof(ev));
	ev.ce_id = 3;
	campaign_spec_default(&ev.ce_spec);
	ev.ce_spec.cs_nmethods = 2;
	ev.ce_spec.cs_repeats = 2;
	ev.ce_status = VOCAB_CAMPAIGN_RUNNING;
	c->co_loading = 1;
	core_on_campaign(c, &ev);
	assert_int_equal(c->co_camp.cp_ntrials, 4);	/* 0 0 1 1 */
	assert_int_equal(c->co_trial.tr_seq, 0);
	core_trial_fault(c, 0, "a test fault");
	c->co_latched = 0;
	core_effects_clear(c);
	{
		struct core_cmd	cmd = { .cc_kind = CORE_CMD_RESUME,
				    .cc_campaign = 3 };
		char		d[256];

		assert_int_equal(core_command(c, &cmd, d, sizeof(d)),
		    CORE_R_CONFLICT);	/* the fault pauses after the step */
		core_on_tick(c, &(struct core_tick){ .tk_complete_ns = 1 });
		assert_int_equal(c->co_camp.cp_state, CORE_C_PAUSED);
		assert_int_equal(core_command(c, &cmd, d, sizeof(d)),
		    CORE_R_DONE);
	}
	core_on_tick(c, &(struct core_tick){ .tk_complete_ns = 2 });
	/* the replacement (seq 4, method 0) before seq 1? no: seq 1 is
	 * method 0's second trial; then the replacement, then method 1 */
	assert_int_equal(c->co_trial.tr_seq, 1);
	c->co_trial.tr_end_status = VOCAB_TRIAL_COMPLETED;
	(void)core_trial_fsm(c, CORE_TE_ABORT, 3);	/* ends it (LOADING) */
	c->co_trial.tr_end_status = VOCAB_TRIAL_COMPLETED;
	c->co_trial.tr_pause_campaign = 0;
	core_on_tick(c, &(struct core_tick){ .tk_complete_ns = 4 });
	assert_int_equal(c->co_camp.cp_ntrials, 5);
	assert_int_equal(c->co_trial.tr_seq, 4);	/* method 0's block */
	assert_int_equal(c->co_trial.tr_method_idx, 0);
	tc_free(c);
}

/* A plan beyond what the rig states it can run is refused, saying why. */
static void
test_plan_fits(void **state)
{
	struct core_limits	lim = { 88.2, 3.0, 20.0 };
	struct campaign_spec	cs;
	char			why[160], name[128];

	(void)state;
	campaign_spec_default(&cs);
	assert_int_equal(core_plan_fits(&lim, &cs, why, sizeof(why)), -1);
	assert_non_null(strstr(why, "stroke 5.0 mm"));
	assert_non_null(strstr(why, "3.0 mm lead limit"));
	lim.cl_lead_mm = 10;
	assert_int_equal(core_plan_fits(&lim, &cs, why, sizeof(why)), 0);
	lim.cl_travel_mm = 50;
	assert_int_equal(core_plan_fits(&lim, &cs, why, sizeof(why)), -1);
	assert_non_null(strstr(why, "travel"));
	memset(&lim, 0, sizeof(lim));		/* nothing stated */
	assert_int_equal(core_plan_fits(&lim, &cs, why, sizeof(why)), 0);
	campaign_describe(&cs, name, sizeof(name));
	assert_string_equal(name, "paper protocol");
	cs.cs_nmethods = 1;
	cs.cs_methods[0] = cs.cs_methods[2];
	campaign_describe(&cs, name, sizeof(name));
	assert_string_equal(name, "reciprocal 1 mm/s x 5 mm, 70 mm");
}

/* Nothing starts, and no sample is taken, before the rig said where it is. */
static void
test_waits_for_first_state(void **state)
{
	struct core		*c = calloc(1, sizeof(*c));
	struct core_config	 cf = { 5.0, 0, INT64_C(250000000) };
	char			 d[256];

	(void)state;
	assert_non_null(c);
	assert_int_equal(core_init(c, &cf), 0);
	core_on_rig_seen(c, 0, 1);		/* a hardware rig, no state yet */
	tc_campaign(c, 10, VOCAB_CAMPAIGN_RUNNING);
	assert_int_equal(c->co_trial.tr_state, CORE_T_IDLE);
	assert_int_equal(tc_confirm(c, "G2", 0, d, sizeof(d)), CORE_R_CONFLICT);
	/* the first state: inside, so the probe is retracted first */
	core_on_state(c, &(struct core_state_ev){ .te_pos_mm = { 5, 5, 5, 5 } });
	core_effects_clear(c);
	core_on_tick(c, &(struct core_tick){ .tk_complete_ns = 1 });
	assert_true(tc_has(c, CORE_FX_RETRACT, NULL));
	assert_int_equal(core_state(c), VOCAB_STATE_RETRACTING);
	assert_int_equal(c->co_trial.tr_state, CORE_T_IDLE);
	core_on_state(c, &(struct core_state_ev){ .te_t_ns = 2 });
	core_on_tick(c, &(struct core_tick){ .tk_complete_ns = 2 });
	assert_int_equal(c->co_trial.tr_state, CORE_T_LOADING);
	tc_free(c);
}

/* A rig back after a lapse is sent the retract again (it may have lost it). */
static void
test_retract_again_after_lapse(void **state)
{
	struct core		*c = calloc(1, sizeof(*c));
	struct core_config	 cf = { 5.0, 0, INT64_C(250000000) };

	(void)state;
	assert_non_null(c);
	assert_int_equal(core_init(c, &cf), 0);
	core_on_rig_seen(c, 0, 1);
	core_on_liveliness(c, 1);
	core_on_state(c, &(struct core_state_ev){ .te_pos_mm = { 5, 5, 5, 5 } });
	core_effects_clear(c);
	core_on_tick(c, &(struct core_tick){ .tk_complete_ns = 1 });
	assert_true(tc_has(c, CORE_FX_RETRACT, NULL));
	/* the rig lapses, nothing is sent; it comes back, still inside */
	core_on_liveliness(c, 0);
	core_effects_clear(c);
	core_on_tick(c, &(struct core_tick){ .tk_complete_ns = 2 });
	assert_false(tc_has(c, CORE_FX_RETRACT, NULL));
	core_on_liveliness(c, 1);
	core_on_tick(c, &(struct core_tick){ .tk_complete_ns = 3 });
	assert_true(tc_has(c, CORE_FX_RETRACT, NULL));
	assert_int_equal(core_state(c), VOCAB_STATE_RETRACTING);
	/* once: the next turn sends nothing more */
	core_effects_clear(c);
	core_on_tick(c, &(struct core_tick){ .tk_complete_ns = 4 });
	assert_false(tc_has(c, CORE_FX_RETRACT, NULL));
	tc_free(c);
}

/*
 * A hardware rig whose data lag its states by lag_ns (the contract allows
 * 1 s, R21): states every 10 ms, the force up to lag_ns before them, the
 * fields 100 ms later again, and complete time where the force is.
 */
static void
tc_advance_late(struct core *c, struct tc_rig *r, int64_t until_ns,
    int64_t lag_ns, int64_t *force_t_ns, struct core_trial_result *done)
{
	const struct core_fx	*fx;
	size_t			 i, n;
	int			 s;

	while (r->t_ns < until_ns) {
		r->t_ns += 10000000;
		for (; *force_t_ns + 1000000 <= r->t_ns - lag_ns;
		    *force_t_ns += 1000000) {
			core_on_force(c, r->seq++, *force_t_ns + 1000000,
			    r->force_n, 0, 1);
			/* fields at 10 Hz, 100 ms later still than force */
			if ((*force_t_ns + 1000000) % 100000000 == 0 &&
			    *force_t_ns >= 100000000) {
				struct core_disp	df = { 0 };

				df.cd_t_ns = *force_t_ns + 1000000 - 100000000;
				df.cd_seq = (uint64_t)(df.cd_t_ns / 100000000);
				core_on_disp(c, &df);
			}
		}
		fx = core_effects(c, &n);
		for (i = 0; i < n; i++)
			if (fx[i].fx_kind == CORE_FX_TRIAL_FINISH &&
			    fx[i].fx_result != NULL)
				*done = *fx[i].fx_result;
			else if (fx[i].fx_kind == CORE_FX_DISP_ROW)
				r->disp_row_ns = fx[i].fx_disp->cd_t_ns;
		for (i = 0; i < n; i++)
			if (fx[i].fx_kind == CORE_FX_MOVE ||
			    fx[i].fx_kind == CORE_FX_RETRACT)
				for (s = 0; s < 4; s++)
					if (fx[i].fx_kind == CORE_FX_RETRACT ||
					    fx[i].fx_seg == PLAN_ALL ||
					    fx[i].fx_seg == s) {
						r->pos[s] = fx[i].fx_kind ==
						    CORE_FX_RETRACT ? 0 :
						    fx[i].fx_mm;
						r->done[s] = fx[i].fx_cmd_id;
					}
		core_effects_clear(c);
		tc_report(c, r, *force_t_ns - *force_t_ns % 10000000);
	}
}

/*
 * A hardware rig's data lag its states by 0.8 s: the trial still holds
 * every force sample and field up to its end (it waits for them, and ends
 * on the first after it, well before the 2 s bound), none after it.
 */
static void
test_hardware_end_waits_for_data(void **state)
{
	struct core		*c = tc_new();
	struct tc_rig		 r = { 0 };
	struct core_trial_result res = { 0 };
	int64_t			 force_t = 0, end_ns = 0;
	char			 d[256];

	(void)state;
	c->co_rig_hardware = 1;
	tc_campaign(c, 2, VOCAB_CAMPAIGN_RUNNING);
	/* no force yet (it lags 0.8 s): the trial starts once it flows */
	assert_int_equal(tc_confirm(c, "G7", 0, d, sizeof(d)), CORE_R_ACCEPTED);
	assert_non_null(strstr(d, "force stream"));
	tc_advance_late(c, &r, 1000000000, 800000000, &force_t, &res);
	assert_int_not_equal(c->co_trial.tr_state, CORE_T_LOADING);
	/* the retraction done, its data still on the way: not ended yet */
	while (res.cr_expected == 0 && r.t_ns < 20000000000) {
		tc_advance_late(c, &r, r.t_ns + 10000000, 800000000, &force_t,
		    &res);
		if (c->co_trial.tr_end_wait_ns != 0)
			end_ns = c->co_trial.tr_end_wait_ns;
	}
	assert_true(end_ns > 0);
	assert_true(r.t_ns - end_ns < 1000000000);
	/* the last field recorded is the trial's last 100 ms mark */
	assert_int_equal(r.disp_row_ns, end_ns - end_ns % 100000000);
	assert_true(res.cr_expected > 1000);
	assert_int_equal(res.cr_n_force, res.cr_expected);
	assert_true(res.cr_complete);
	tc_free(c);
}

/*
 * A hardware rig back after a lapse: DDS matches its writers again one by
 * one, and its state may come back before its force, whose samples
 * written meanwhile are lost.  A sample confirmed then waits for the force
 * to flow, and the trial starts after what was lost: complete, no gap.
 * (This rig sends no fields: the end waits for one in vain, and the
 * retraction, done meanwhile, is no move that overruns its budget.)
 */
static void
test_sample_waits_for_force(void **state)
{
	struct core		*c = tc_new();
	struct tc_rig		 r = { 0 };
	struct core_trial_result res;
	char			 d[256];

	(void)state;
	c->co_rig_hardware = 1;
	tc_advance(c, &r, 100000000);		/* the rig streams */
	core_on_liveliness(c, 0);		/* stalled, */
	/* a sample of before the stall, handed over late, does not count */
	core_on_force(c, r.seq++, r.t_ns += 1000000, r.force_n, 0, 1);
	core_on_liveliness(c, 1);		/* its state writer back first */
	tc_campaign(c, 2, VOCAB_CAMPAIGN_RUNNING);
	assert_int_equal(c->co_trial.tr_state, CORE_T_LOADING);
	assert_int_equal(tc_confirm(c, "G8", 0, d, sizeof(d)), CORE_R_ACCEPTED);
	assert_non_null(strstr(d, "force stream is back"));
	{
		char	why[300], act[300];

		core_reason(c, why, sizeof(why), act, sizeof(act));
		assert_non_null(strstr(why, "G8"));
		assert_non_null(strstr(act, "force stream"));
	}
	/* states, and no force: 50 samples lost while the writer rematches */
	r.t_ns += 50000000;
	r.seq += 50;
	tc_report(c, &r, r.t_ns);
	assert_int_equal(c->co_trial.tr_state, CORE_T_LOADING);
	/* the force flows again: the trial starts on it */
	tc_advance(c, &r, r.t_ns + 10000000);
	assert_int_not_equal(c->co_trial.tr_state, CORE_T_LOADING);
	assert_true(c->co_trial.tr_t_start_ns >= 150000000);
	while (r.end.cr_expected == 0 && r.t_ns < 20000000000)
		tc_advance(c, &r, r.t_ns + 10000000);
	res = r.end;
	assert_true(res.cr_expected > 1000);
	assert_int_equal(res.cr_n_force, res.cr_expected);
	assert_true(res.cr_complete);
	assert_string_equal(res.cr_gaps, "[]");
	tc_free(c);
}

/*
 * The rig's states at 10 Hz and no force, until until_ns or until the
 * trial no longer loads (it began, or ended before it began).
 */
static void
tc_quiet(struct core *c, struct tc_rig *r, int64_t until_ns)
{
	while (c->co_trial.tr_state == CORE_T_LOADING && r->t_ns < until_ns) {
		r->t_ns += 100000000;
		tc_report(c, r, r->t_ns);
	}
}

/*
 * A hardware rig that streamed, was lost and is back, no force since; a
 * campaign of two trials running, the first loading.
 */
static void
tc_rig_back(struct core *c, struct tc_rig *r)
{
	c->co_rig_hardware = 1;
	tc_advance(c, r, 100000000);
	core_on_liveliness(c, 0);
	core_on_liveliness(c, 1);
	tc_campaign(c, 2, VOCAB_CAMPAIGN_RUNNING);
}

/*
 * The same, but the force writer never comes back: the confirmed sample
 * does not wait for good; the trial faults, saying why, and the campaign
 * pauses for an operator.
 */
static void
test_force_never_back(void **state)
{
	struct core	*c = tc_new();
	struct tc_rig	 r = { 0 };
	char		 d[256];

	(void)state;
	tc_rig_back(c, &r);
	assert_int_equal(tc_confirm(c, "G9", 0, d, sizeof(d)), CORE_R_ACCEPTED);
	tc_quiet(c, &r, 30000000000);
	assert_true(r.t_ns > CORE_FORCE_WAIT_NS);
	assert_true(tc_has(c, CORE_FX_TRIAL_FINISH, "faulted"));
	assert_int_equal(c->co_camp.cp_state, CORE_C_PAUSED);
	assert_non_null(strstr(c->co_camp.cp_reason, "did not come back"));
	/* the trial never began: its sample is withdrawn, another taken */
	assert_string_equal(c->co_pending_sample, "");
	assert_int_equal(tc_confirm(c, "G10", 0, d, sizeof(d)),
	    CORE_R_ACCEPTED);
	tc_free(c);
}

/*
 * The daemon's own stall while a sample waits for force is not the rig's:
 * the 10 s count without it.
 */
static void
test_force_wait_skips_stall(void **state)
{
	struct core	*c = tc_new();
	struct tc_rig	 r = { 0 };
	char		 d[256];
	int64_t		 t0;

	(void)state;
	tc_rig_back(c, &r);
	assert_int_equal(tc_confirm(c, "G12", 0, d, sizeof(d)), CORE_R_ACCEPTED);
	t0 = r.t_ns;
	tc_quiet(c, &r, t0 + 8000000000);	/* 8 s of states, no force */
	core_on_stall(c, 5000);			/* then the daemon stalled 5 s */
	r.t_ns += 5000000000;
	tc_quiet(c, &r, t0 + 14500000000);
	/* 14.5 s since, 9.5 s of them waiting: not yet a fault */
	assert_int_equal(c->co_trial.tr_state, CORE_T_LOADING);
	tc_quiet(c, &r, t0 + 30000000000);
	assert_true(tc_has(c, CORE_FX_TRIAL_FINISH, "faulted"));
	assert_true(r.t_ns > t0 + 15000000000);
	tc_free(c);
}

/*
 * An abort while a confirmed sample waits for force: the trial ends
 * before it began, and the sample is not left for the next campaign.
 */
static void
test_abort_withdraws_sample(void **state)
{
	struct core	*c = tc_new();
	struct tc_rig	 r = { 0 };
	struct core_cmd	 cmd;
	char		 d[256];

	(void)state;
	tc_rig_back(c, &r);
	assert_int_equal(tc_confirm(c, "G11", 0, d, sizeof(d)), CORE_R_ACCEPTED);
	memset(&cmd, 0, sizeof(cmd));
	cmd.cc_kind = CORE_CMD_ABORT;
	cmd.cc_campaign = 7;
	assert_int_not_equal(core_command(c, &cmd, d, sizeof(d)),
	    CORE_R_CONFLICT);
	r.t_ns += 100000000;
	tc_report(c, &r, r.t_ns);
	assert_true(tc_has(c, CORE_FX_TRIAL_FINISH, "aborted"));
	assert_string_equal(c->co_pending_sample, "");
	tc_free(c);
}

/*
 * Into the insertion: a campaign of one trial (reciprocal when recip),
 * tared; tc_advance()'s rig completes moves at once, so it may be holding.
 */
static void
tc_inserting(struct core *c, struct tc_rig *r, int recip)
{
	struct core_campaign_ev	ev;

	tc_campaign_ev(&ev, 20, VOCAB_CAMPAIGN_RUNNING);
	ev.ce_spec.cs_hold_s = 10;
	if (recip)
		ev.ce_spec.cs_methods[0] = ev.ce_spec.cs_methods[1];
	c->co_loading = 1;
	core_on_campaign(c, &ev);
	tc_sample(c, 0, "s1", 0);
	tc_advance(c, r, CORE_TARE_NS + 300000000);
	assert_true(c->co_trial.tr_state == CORE_T_INSERT ||
	    c->co_trial.tr_state == CORE_T_HOLD);
	assert_int_equal(c->co_camp.cp_state, CORE_C_RUNNING);
}

/* The trial ended faulted; the next turn pauses the campaign for why. */
static void
tc_faulted(struct core *c, struct tc_rig *r, const char *why)
{
	assert_true(tc_has(c, CORE_FX_TRIAL_FINISH, "faulted"));
	tc_report(c, r, r->t_ns);
	assert_int_equal(c->co_camp.cp_state, CORE_C_PAUSED);
	assert_non_null(strstr(c->co_camp.cp_reason, why));
}

/* A position that is not a number: unknown, so inside; the trial faults. */
static void
test_nan_position(void **state)
{
	struct core		*c = tc_new();
	struct tc_rig		 r = { 0 };
	struct core_state_ev	 st;
	char			 d[256];

	(void)state;
	c->co_rig_hardware = 1;
	memset(&st, 0, sizeof(st));
	st.te_pos_mm[1] = NAN;
	core_on_state(c, &st);
	assert_int_equal(tc_confirm(c, "N1", 0, d, sizeof(d)), CORE_R_CONFLICT);
	assert_non_null(strstr(d, "not at the surface"));
	st.te_pos_mm[1] = 0;
	core_on_state(c, &st);
	assert_int_equal(tc_confirm(c, "N1", 0, d, sizeof(d)), CORE_R_ACCEPTED);
	tc_free(c);

	c = tc_new();
	tc_inserting(c, &r, 0);
	memset(&st, 0, sizeof(st));
	st.te_t_ns = r.t_ns + 1000000;
	memcpy(st.te_pos_mm, r.pos, sizeof(st.te_pos_mm));
	st.te_vel_mm_s[2] = NAN;
	core_on_state(c, &st);
	tc_faulted(c, &r, "is not known");
	tc_free(c);
}

/* Force samples whose numbers came before are still read by the interlock. */
static void
test_duplicate_force(void **state)
{
	struct core	*c = tc_new();
	struct tc_rig	 r = { 0 };
	int		 k;

	(void)state;
	tc_inserting(c, &r, 0);
	/* the rig's counter restarts: numbers seen before, 9 N */
	for (k = 0; k < 5; k++)
		core_on_force(c, (uint64_t)k, r.t_ns + (k + 1) * 1000000, 9.0,
		    0, 1);
	assert_true(c->co_latched);
	assert_int_equal(core_state(c), VOCAB_STATE_SAFETY_STOP);
	tc_free(c);

	/* a long run of them at a low force: nothing recordable, a fault */
	c = tc_new();
	memset(&r, 0, sizeof(r));
	tc_inserting(c, &r, 0);
	for (k = 0; k < CORE_DUP_RUN - 1; k++)
		core_on_force(c, (uint64_t)k, r.t_ns + (k + 1) * 1000000, 0.1,
		    0, 1);
	assert_int_equal(c->co_camp.cp_state, CORE_C_RUNNING);
	core_on_force(c, 0, r.t_ns + (k + 1) * 1000000, 0.1, 0, 1);
	tc_faulted(c, &r, "seen before");
	tc_free(c);
}

/*
 * A segment that reads -0.02 mm at rest (within the surface's tolerance):
 * the first stroke does not count as leading by more than a stroke.
 */
static void
test_lead_from_surface(void **state)
{
	struct core		*c = tc_new();
	struct tc_rig		 r = { 0 };

	(void)state;
	r.pos[1] = -0.02;
	core_on_state(c, &(struct core_state_ev){ .te_pos_mm = { 0, -0.02,
	    0, 0 } });
	core_effects_clear(c);
	tc_inserting(c, &r, 1);		/* no interlock fault on the way */
	assert_true(r.pos[0] > 4.9);		/* the strokes ran */
	tc_free(c);
}

/* Rig time that goes back: said once; a second or more faults the trial. */
static void
test_state_time_backwards(void **state)
{
	struct core		*c = tc_new();
	struct tc_rig		 r = { 0 };
	struct core_state_ev	 st;

	(void)state;
	tc_inserting(c, &r, 0);
	memset(&st, 0, sizeof(st));
	memcpy(st.te_pos_mm, r.pos, sizeof(st.te_pos_mm));
	memcpy(st.te_completed, r.done, sizeof(st.te_completed));
	st.te_t_ns = r.t_ns - 150000000;		/* 150 ms back */
	core_on_state(c, &st);
	assert_true(tc_has(c, CORE_FX_EVENT, "time_backwards"));
	assert_int_equal(c->co_camp.cp_state, CORE_C_RUNNING);
	core_effects_clear(c);
	st.te_t_ns = r.t_ns - 2000000000;		/* 2 s back */
	core_on_state(c, &st);
	assert_false(tc_has(c, CORE_FX_EVENT, "time_backwards"));  /* once */
	/* a new clock from there: the next trial would not fault at once */
	assert_int_equal(c->co_state_max_ns, r.t_ns - 2000000000);
	tc_faulted(c, &r, "went back");
	tc_free(c);
}

/*
 * A free-running rig's clock set back 3 s (the link saw it): the trial
 * faults, and time goes on from the new clock, a retract's budget with it;
 * the states that follow on that clock are not "back" any more.
 */
static void
test_rig_clock_set_back(void **state)
{
	struct core		*c = tc_new();
	struct tc_rig		 r = { 0 };
	struct core_state_ev	 st;
	int64_t			 t_new;

	(void)state;
	c->co_rig_hardware = 1;
	tc_inserting(c, &r, 0);
	t_new = r.t_ns - 3000000000;
	core_on_rig_clock(c, t_new);
	assert_true(tc_has(c, CORE_FX_EVENT, "time_backwards"));
	assert_int_equal(c->co_complete_ns, t_new);
	assert_int_equal(c->co_state_max_ns, t_new);
	r.t_ns = t_new;			/* the rig reports on its new clock */
	tc_faulted(c, &r, "set back");
	core_effects_clear(c);
	memset(&st, 0, sizeof(st));
	memcpy(st.te_pos_mm, r.pos, sizeof(st.te_pos_mm));
	memcpy(st.te_completed, r.done, sizeof(st.te_completed));
	st.te_t_ns = t_new + 100000000;
	core_on_state(c, &st);
	assert_false(tc_has(c, CORE_FX_EVENT, "time_backwards"));
	assert_int_equal(c->co_state_max_ns, t_new + 100000000);
	tc_free(c);
}

/*
 * A database that stays locked fails every turn: handled once.  Above all
 * the retraction that the first failure started is not stopped by the
 * next ones (a stop-all each turn stopped it again and again).
 */
static void
test_store_failure_once(void **state)
{
	struct core	*c = tc_new();
	struct tc_rig	 r = { 0 };

	(void)state;
	tc_inserting(c, &r, 0);
	core_on_store_failed(c, "database x: locked");
	assert_true(tc_count(c, CORE_FX_STOP_ALL) >= 1);	/* and the fault's */
	assert_true(tc_has(c, CORE_FX_TRIAL_FINISH, "faulted"));
	tc_report(c, &r, r.t_ns);		/* the guard: out of the gel */
	assert_int_equal(tc_count(c, CORE_FX_RETRACT), 1);
	assert_int_equal(c->co_camp.cp_state, CORE_C_PAUSED);
	core_effects_clear(c);
	core_on_store_failed(c, "database x: locked");
	core_on_store_failed(c, "database x: locked");
	assert_int_equal(tc_count(c, CORE_FX_STOP_ALL), 0);
	assert_int_equal(tc_count(c, CORE_FX_CAMPAIGN_STATUS), 0);
	assert_int_equal(tc_count(c, CORE_FX_LOG), 0);
	assert_true(c->co_retract_cmd != 0);
	tc_free(c);
}

/* A rig slower than the 10 mm/s retraction: it retracts at its top speed. */
static void
test_slow_rig(void **state)
{
	struct core_limits	 lim = { 88.2, 10.0, 5.0 };
	struct campaign_spec	 cs;
	struct core		*c;
	char			 why[160];

	(void)state;
	campaign_spec_default(&cs);
	assert_int_equal(core_plan_fits(&lim, &cs, why, sizeof(why)), 0);
	lim.cl_speed_mm_s = 3.0;		/* below the 4 mm/s strokes */
	assert_int_equal(core_plan_fits(&lim, &cs, why, sizeof(why)), -1);
	assert_non_null(strstr(why, "4.0 mm/s is above the rig's 3.0"));
	c = tc_new();
	assert_true(core_retract_mm_s(c) == CORE_RETRACT_MM_S);
	assert_true(core_retract_budget_ns(c) == CORE_RETRACT_BUDGET_NS);
	c->co_limits.cl_speed_mm_s = 5.0;
	assert_true(core_retract_mm_s(c) == 5.0);
	assert_true(core_retract_budget_ns(c) == 2 * CORE_RETRACT_BUDGET_NS);
	tc_free(c);
}

/* A load the database refused is asked again a second (monotonic) on. */
static void
test_load_retried(void **state)
{
	struct core	*c = tc_new();
	struct tc_rig	 r = { 0 };
	char		 why[200], act[200];

	(void)state;
	tc_report(c, &r, 0);		/* the first turn asks for a campaign */
	assert_true(c->co_loading);
	core_on_store_failed(c, "database x.db: load the next campaign: "
	    "database is locked");
	assert_false(c->co_loading);
	core_effects_clear(c);
	core_reason(c, why, sizeof(why), act, sizeof(act));
	assert_non_null(strstr(why, "database is locked"));
	assert_non_null(strstr(act, "tried again"));
	r.t_ns = 500000000;
	tc_report(c, &r, r.t_ns);
	assert_int_equal(tc_count(c, CORE_FX_LOAD_CAMPAIGN), 0);
	r.t_ns = 1000000000;
	tc_report(c, &r, r.t_ns);
	assert_int_equal(tc_count(c, CORE_FX_LOAD_CAMPAIGN), 1);
	core_on_campaign(c, NULL);		/* it answered: nothing queued */
	core_reason(c, why, sizeof(why), act, sizeof(act));
	assert_string_equal(why, "no campaign queued");
	tc_free(c);
}

/* A hardware rig's trial on sample id, waiting in pre-flight (a 2 N tare). */
static void
tc_preflight_waiting(struct core *c, struct tc_rig *r, const char *id)
{
	c->co_rig_hardware = 1;
	tc_campaign(c, 2, VOCAB_CAMPAIGN_RUNNING);
	tc_sample(c, 0, id, 0);
	r->force_n = 2.0;			/* a tare no sensor at rest reads */
	tc_advance(c, r, CORE_TARE_NS + 50000000);
	assert_int_equal(c->co_trial.tr_state, CORE_T_PREFLIGHT);
}

/*
 * A pre-flight wait records nothing (it may last hours; a full disk is one
 * of its causes), and what it did not record is not expected either: the
 * trial that goes on after it is complete.
 */
static void
test_preflight_records_nothing(void **state)
{
	struct core	*c = tc_new();
	struct tc_rig	 r = { 0 };
	struct core_cmd	 cmd;
	char		 d[256];
	int64_t		 n0;

	(void)state;
	tc_preflight_waiting(c, &r, "p1");
	n0 = c->co_trial.tr_nforce;
	tc_advance(c, &r, r.t_ns + 5000000000);	/* 5 s waiting, at 1 kHz */
	assert_true(c->co_trial.tr_state == CORE_T_PREFLIGHT ||
	    c->co_trial.tr_state == CORE_T_TARE);
	assert_true(c->co_trial.tr_nforce - n0 < 1000);	/* retares only */
	r.force_n = 0.0;			/* fixed: it goes on */
	tc_advance(c, &r, r.t_ns + 10000000000);
	assert_int_equal(c->co_camp.cp_end, VOCAB_CAMPAIGN_COMPLETED);
	assert_true(r.end.cr_complete);
	/* 2.2 s recorded (tare, insertion, hold, retraction), not the 5 s */
	assert_true(r.end.cr_expected > 0 && r.end.cr_expected < 4000);
	assert_true(r.end.cr_n_force >= r.end.cr_expected);
	tc_free(c);

	/* an abort during the wait retracts (recorded), and ends aborted */
	c = tc_new();
	memset(&r, 0, sizeof(r));
	tc_preflight_waiting(c, &r, "p2");
	memset(&cmd, 0, sizeof(cmd));
	cmd.cc_kind = CORE_CMD_ABORT;
	cmd.cc_campaign = 7;
	assert_int_equal(core_command(c, &cmd, d, sizeof(d)), CORE_R_ACCEPTED);
	tc_advance(c, &r, r.t_ns + 5000000000);
	assert_int_equal(c->co_camp.cp_end, VOCAB_CAMPAIGN_ABORTED);
	assert_string_equal(r.end_status, "aborted");
	tc_free(c);
}

/*
 * The displacement digest is over what the table holds: a point not
 * tracked (NaN, stored as NULL) hashes the same whatever its NaN's bits,
 * and a field whose seq is not above the last one is not recorded.
 */
static void
test_disp_digest(void **state)
{
	static const uint64_t	 nan_bits[2] = {
		UINT64_C(0x7ff8000000000000), UINT64_C(0xfff4000000000001)
	};
	char			 sha[2][65];
	int			 k;

	(void)state;
	for (k = 0; k < 2; k++) {
		struct core	*c = tc_new();
		struct tc_rig	 r = { 0 };
		struct core_disp df;
		double		 v;

		tc_inserting(c, &r, 0);
		memset(&df, 0, sizeof(df));
		df.cd_seq = 1;
		df.cd_t_ns = r.t_ns;
		memcpy(&v, &nan_bits[k], sizeof(v));
		df.cd_x_mm[3] = v;
		df.cd_y_mm[0] = 1.5;
		core_effects_clear(c);
		core_on_disp(c, &df);
		assert_int_equal(tc_count(c, CORE_FX_DISP_ROW), 1);
		if (k == 1) {		/* sent twice, and a counter gone back */
			df.cd_y_mm[0] = 2.5;
			core_on_disp(c, &df);
			df.cd_seq = 0;
			core_on_disp(c, &df);
			assert_int_equal(tc_count(c, CORE_FX_DISP_ROW), 1);
		}
		tc_advance(c, &r, r.t_ns + 15000000000);
		assert_int_equal(c->co_camp.cp_end, VOCAB_CAMPAIGN_COMPLETED);
		snprintf(sha[k], sizeof(sha[k]), "%s", r.end.cr_sha256);
		assert_int_equal(strlen(sha[k]), 64);
		tc_free(c);
	}
	assert_string_equal(sha[0], sha[1]);
}

/*
 * A refused write leaves the core's copy of the campaign in doubt (here the
 * row of trial seq 1 never reached the store, or was rolled back): the
 * resume lets go of it and asks for it again, and the campaign goes on
 * from the store's rows (core.c (4)): the next trial is the store's next
 * seq, never one past a hole.
 */
static void
test_resume_reloads_after_store_failure(void **state)
{
	static const struct core_trial_row stored[1] = {
		{ .ctr_seq = 0, .ctr_method_idx = 0,
		  .ctr_status = VOCAB_TRIAL_FAULTED },
	};
	struct core		*c = tc_new();
	struct tc_rig		 r = { 0 };
	struct core_campaign_ev	 ev;
	struct core_cmd		 cmd;
	const struct core_fx	*fx;
	char			 d[256];
	size_t			 i, n;

	(void)state;
	tc_campaign_ev(&ev, 10, VOCAB_CAMPAIGN_RUNNING);
	ev.ce_spec.cs_repeats = 2;
	c->co_loading = 1;
	core_on_campaign(c, &ev);
	assert_int_equal(c->co_camp.cp_ntrials, 2);
	assert_int_equal(c->co_trial.tr_seq, 0);
	core_on_store_failed(c, "database x.db: commit: disk full");
	assert_int_equal(c->co_camp.cp_state, CORE_C_PAUSED);
	tc_report(c, &r, 1);		/* the faulted trial is counted */
	core_effects_clear(c);
	memset(&cmd, 0, sizeof(cmd));
	cmd.cc_kind = CORE_CMD_RESUME;
	cmd.cc_campaign = 7;
	assert_int_equal(core_command(c, &cmd, d, sizeof(d)), CORE_R_DONE);
	/* the end the store could not take ends now; the rest is the store's */
	assert_true(tc_has(c, CORE_FX_TRIAL_FAIL_RUNNING, "faulted"));
	assert_true(tc_has(c, CORE_FX_CAMPAIGN_STATUS, "running"));
	assert_int_equal(tc_count(c, CORE_FX_LOAD_CAMPAIGN), 1);
	assert_int_equal(tc_count(c, CORE_FX_TRIAL_INSERT), 0);
	assert_int_equal(c->co_camp.cp_id, 0);	/* nothing believed meanwhile */
	assert_int_equal(c->co_camp.cp_ntrials, 0);
	assert_true(c->co_loading);
	assert_int_equal(c->co_error[0], '\0');
	core_effects_clear(c);
	/* the store has seq 0 only: seq 1 is scheduled again, then started */
	ev.ce_trials = stored;
	ev.ce_ntrials = 1;
	core_on_campaign(c, &ev);
	assert_int_equal(c->co_camp.cp_state, CORE_C_RUNNING);
	fx = core_effects(c, &n);
	for (i = 0; i < n && fx[i].fx_kind != CORE_FX_TRIAL_INSERT; i++)
		;
	assert_true(i < n);
	assert_int_equal(fx[i].fx_seq, 1);
	assert_int_equal(c->co_camp.cp_ntrials, 3);	/* seq 1, 2: owed */
	assert_int_equal(c->co_trial.tr_seq, 1);
	assert_int_equal(c->co_trial.tr_state, CORE_T_LOADING);
	tc_free(c);
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_trial_every_pair),
		cmocka_unit_test(test_trial_start),
		cmocka_unit_test(test_campaign_every_pair),
		cmocka_unit_test(test_trial_completes),
		cmocka_unit_test(test_over_force_latches),
		cmocka_unit_test(test_pause_is_pausing),
		cmocka_unit_test(test_sample_refused_inside),
		cmocka_unit_test(test_replacement_keeps_order),
		cmocka_unit_test(test_plan_fits),
		cmocka_unit_test(test_waits_for_first_state),
		cmocka_unit_test(test_retract_again_after_lapse),
		cmocka_unit_test(test_hardware_end_waits_for_data),
		cmocka_unit_test(test_sample_waits_for_force),
		cmocka_unit_test(test_force_never_back),
		cmocka_unit_test(test_abort_withdraws_sample),
		cmocka_unit_test(test_force_wait_skips_stall),
		cmocka_unit_test(test_nan_position),
		cmocka_unit_test(test_duplicate_force),
		cmocka_unit_test(test_lead_from_surface),
		cmocka_unit_test(test_state_time_backwards),
		cmocka_unit_test(test_rig_clock_set_back),
		cmocka_unit_test(test_store_failure_once),
		cmocka_unit_test(test_slow_rig),
		cmocka_unit_test(test_load_retried),
		cmocka_unit_test(test_preflight_records_nothing),
		cmocka_unit_test(test_disp_digest),
		cmocka_unit_test(test_resume_reloads_after_store_failure),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
