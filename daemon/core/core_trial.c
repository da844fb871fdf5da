/*
 * core_trial.c -- one trial as a table-driven state machine (drawn in
 * core.h): a fresh sample, the tare and its pre-flight check, the
 * insertion, the hold, the retraction; the recording of what the rig
 * sends while it runs, and its analysis at the end.
 *
 * Owns struct core_trial.  Pure: every command and record is an effect.
 * Invariants:
 * (1) A trial never uses a sample the store has seen before: the adapter
 *     says so in the status event (se_sample_known), and a known sample
 *     asks the rig for another (SAMPLE_USED).
 * (2) Every force sample from the tare to the end of the retraction is
 *     recorded, in sequence order, with its source and receive time.  A
 *     sample that is not plausible (NaN, a duplicate) is refused and noted;
 *     a gap or time running backwards is noted: each is an event and a
 *     flag of the trial, never silent.  At the end the trial gets a
 *     completeness verdict (expected against recorded, gaps listed) and a
 *     SHA-256 over its recorded data (see storage/README.md).
 * (3) In INSERT moves are queued on the rig ahead of the one running: two,
 *     or as many as 2.5 s of rig time holds (short strokes), so the rig
 *     chains them without a pause, and a stop-all never has much to cancel.
 *     A lock-step rig may run two grants past the data we have seen
 *     (grant.c): for it, 3.5 s, so that after any completion the moves
 *     still queued outlast those two grants (two moves of d seconds, or
 *     3.5 s - d: never under 2.33 s) and the refill is always in time.
 */
#include <assert.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis.h"
#include "core_int.h"

#define CORE_LOOKAHEAD	2	/* see (3) */
#define CORE_AHEAD_S	2.5	/* see (3): rig seconds queued ahead */
#define CORE_AHEAD_LOCKSTEP_S	3.5	/* see (3): the same for a lock-step rig */
#define CORE_AHEAD_MARGIN_S	0.1	/* see core_trial_may_run_ahead() */

const char *const core_trial_state_names[CORE_T_N] = {
	"idle", "loading", "tare", "preflight", "insert", "hold", "retract",
	"done"
};

const char *const core_trial_event_names[CORE_TE_N] = {
	"start", "sample_ready", "sample_used", "tare_done", "preflight_fail",
	"preflight_ok", "move_done", "insert_done", "hold_done",
	"retract_done", "abort", "fault", "safety"
};

enum trial_action {
	TA_LOAD = 0,
	TA_TARE,
	TA_PREFLIGHT_FAIL,
	TA_RETARE,
	TA_INSERT,
	TA_NEXT_MOVE,
	TA_HOLD,
	TA_RETRACT,
	TA_FINISH,
	TA_ABORT,
	TA_ABORT_IDLE,
	TA_FAULT,
	TA_SAFETY,
	TA_KEEP,
	TA_LATCH,
	TA_N
};

#define M(s)		(1u << (s))
#define T_RUNNING	(M(CORE_T_TARE) | M(CORE_T_PREFLIGHT) | \
			 M(CORE_T_INSERT) | M(CORE_T_HOLD))

static const struct trial_transition {
	unsigned int		from;	/* mask of CORE_T_* */
	enum core_trial_event	event;
	enum trial_action	action;
	enum core_trial_state	to;
} trial_tbl[] = {
	/* from			event			action		next */
	{ M(CORE_T_IDLE),	CORE_TE_START,		TA_LOAD,	CORE_T_LOADING },
	{ M(CORE_T_LOADING),	CORE_TE_SAMPLE_USED,	TA_LOAD,	CORE_T_LOADING },
	{ M(CORE_T_LOADING),	CORE_TE_SAMPLE_READY,	TA_TARE,	CORE_T_TARE },
	{ M(CORE_T_TARE),	CORE_TE_TARE_DONE,	TA_INSERT,	CORE_T_INSERT },
	{ M(CORE_T_TARE),	CORE_TE_PREFLIGHT_FAIL,	TA_PREFLIGHT_FAIL, CORE_T_PREFLIGHT },
	{ M(CORE_T_PREFLIGHT),	CORE_TE_PREFLIGHT_OK,	TA_RETARE,	CORE_T_TARE },
	{ M(CORE_T_INSERT),	CORE_TE_MOVE_DONE,	TA_NEXT_MOVE,	CORE_T_INSERT },
	{ M(CORE_T_INSERT),	CORE_TE_INSERT_DONE,	TA_HOLD,	CORE_T_HOLD },
	{ M(CORE_T_HOLD),	CORE_TE_HOLD_DONE,	TA_RETRACT,	CORE_T_RETRACT },
	{ M(CORE_T_RETRACT),	CORE_TE_RETRACT_DONE,	TA_FINISH,	CORE_T_DONE },
	{ M(CORE_T_LOADING),	CORE_TE_ABORT,		TA_ABORT_IDLE,	CORE_T_DONE },
	{ T_RUNNING,		CORE_TE_ABORT,		TA_ABORT,	CORE_T_RETRACT },
	{ T_RUNNING,		CORE_TE_SAFETY,		TA_SAFETY,	CORE_T_RETRACT },
	{ M(CORE_T_RETRACT),	CORE_TE_ABORT,		TA_KEEP,	CORE_T_RETRACT },
	{ M(CORE_T_RETRACT),	CORE_TE_SAFETY,		TA_LATCH,	CORE_T_RETRACT },
	{ CORE_T_ACTIVE_MASK,	CORE_TE_FAULT,		TA_FAULT,	CORE_T_DONE },
	{ 0,			0,			0,		0 }
};

static void	trial_tare_end(struct core *, int64_t);

/* --- series ------------------------------------------------------------ */

static int
series_reserve(struct core_series *s, size_t n)
{
	int64_t	*t;
	double	*x;

	if (n <= s->cs_cap)
		return 0;
	if (n > ((size_t)1 << 26))
		return -1;	/* 64 M values: not a trial of this rig */
	if ((t = realloc(s->cs_t_ns, n * sizeof(*t))) == NULL)
		return -1;
	s->cs_t_ns = t;
	if ((x = realloc(s->cs_v, n * sizeof(*x))) == NULL)
		return -1;
	s->cs_v = x;
	s->cs_cap = n;
	return 0;
}

/*
 * One point more for the analysis, which needs every series on one clock
 * (analysis.h: sorted by time).  A point stamped before the last one (a
 * rig clock set back, contract R20) is recorded as it came, and flagged,
 * but not analysed: until the rig's clock is past where it was, the
 * series waits, as the daemon's own time does.
 */
static int
series_add(struct core_series *s, int64_t t_ns, double v)
{
	if (s->cs_n > 0 && t_ns < s->cs_t_ns[s->cs_n - 1])
		return 0;
	if (s->cs_n == s->cs_cap &&
	    series_reserve(s, s->cs_cap ? s->cs_cap * 2 : 4096) == -1)
		return -1;
	s->cs_t_ns[s->cs_n] = t_ns;
	s->cs_v[s->cs_n] = v;
	s->cs_n++;
	return 0;
}

static void
series_free(struct core_series *s)
{
	free(s->cs_t_ns);
	free(s->cs_v);
	memset(s, 0, sizeof(*s));
}

/*
 * The series' memory is kept, emptied, for the next trial: a trial's
 * 300,000 samples would otherwise fault in 5 MB of fresh pages each time.
 */
void
core_trial_reset(struct core_trial *t)
{
	struct core_series	keep[3] = { t->tr_force, t->tr_probe, t->tr_x53 };
	int			i;

	free(t->tr_cmd);
	sha256_free(&t->tr_sha_force);	/* a digest never finished */
	sha256_free(&t->tr_sha_disp);
	memset(t, 0, sizeof(*t));
	for (i = 0; i < 3; i++)
		keep[i].cs_n = 0;
	t->tr_force = keep[0];
	t->tr_probe = keep[1];
	t->tr_x53 = keep[2];
	t->tr_state = CORE_T_IDLE;
	t->tr_end_status = VOCAB_TRIAL_RUNNING;
}

void
core_trial_free(struct core_trial *t)
{
	core_trial_reset(t);
	series_free(&t->tr_force);
	series_free(&t->tr_probe);
	series_free(&t->tr_x53);
}

static void
trial_phase(struct core *c, enum vocab_phase ph, int64_t t_ns)
{
	struct core_fx	*fx;

	if ((fx = core_fx_trial(c, CORE_FX_TRIAL_PHASE)) != NULL) {
		snprintf(fx->fx_text, sizeof(fx->fx_text), "%s",
		    vocab_phase_names[ph]);
		fx->fx_t_ns = t_ns;
	}
	core_event(c, t_ns, VOCAB_EV_PHASE, vocab_phase_names[ph]);
}

/*
 * Has move i completed, given each segment's last completed command and
 * position?  A move the rig counts as done but whose segment is not at
 * its target was stopped short (a rig-side stop): *short_seg says which.
 * @retval 1 completed, 0 not yet, -1 stopped short
 */
static int
trial_move_completed(const struct core_trial *t, int i, const uint64_t done[4],
    const double pos_mm[4], int *short_seg)
{
	struct plan_move	mv;
	int			s;

	if (plan_move(&t->tr_plan, i, &mv) == -1)
		return 0;
	for (s = 0; s < PLAN_NSEG; s++)
		if ((mv.pm_seg == PLAN_ALL || mv.pm_seg == s) &&
		    done[s] < t->tr_cmd[i])
			return 0;
	for (s = 0; s < PLAN_NSEG; s++)
		if ((mv.pm_seg == PLAN_ALL || mv.pm_seg == s) &&
		    !(fabs(pos_mm[s] - mv.pm_target_mm) <= CORE_AT_TARGET_MM)) {
			*short_seg = s;
			return -1;
		}
	return 1;
}

/* Rig seconds move i of the plan takes at its speed. */
static double
trial_move_s(const struct core_trial *t, int i)
{
	struct plan_move	mv;

	if (plan_move(&t->tr_plan, i, &mv) == -1 || mv.pm_speed_mm_s <= 0)
		return 0;
	return (t->tr_plan.ps_method == PLAN_DIRECT ? mv.pm_target_mm :
	    t->tr_plan.ps_stroke_mm) / mv.pm_speed_mm_s;
}

/*
 * The commanded positions the interlock checks a trial's moves against,
 * from the measured ones (never from stale setpoints): a segment at the
 * surface (within its tolerance either side) is at the plan's start, 0,
 * so that a reading of -0.02 mm does not make the first stroke lead by
 * more than a stroke.  A position not known stays so (NaN: refused).
 */
static void
trial_cmd_from_measured(struct core *c)
{
	struct core_trial	*t = &c->co_trial;
	int			 s;

	for (s = 0; s < CORE_NSEG; s++)
		t->tr_cmd_mm[s] = core_at_surface(c->co_pos_mm[s]) ? 0 :
		    c->co_pos_mm[s];
}

/*
 * Queue moves up to the look-ahead, see (3): at least CORE_LOOKAHEAD
 * ahead of the running one, and as many as CORE_AHEAD_S of rig time
 * needs, so that the rig never waits for its next move between two of
 * the daemon's acknowledgements (short strokes keep their speed).
 */
static int
trial_send_moves(struct core *c)
{
	struct core_trial	*t = &c->co_trial;
	struct plan_move	 mv;
	uint64_t		 after;
	char			 why[160];
	double			 ahead_s = 0, want_s;
	int			 s, i;

	want_s = c->co_rig_hardware ? CORE_AHEAD_S : CORE_AHEAD_LOCKSTEP_S;
	if (t->tr_sent == 0)
		trial_cmd_from_measured(c);	/* where the insertion starts */
	for (i = t->tr_done; i < t->tr_sent; i++)
		ahead_s += trial_move_s(t, i);
	while (t->tr_sent < t->tr_nmoves &&
	    (t->tr_sent - t->tr_done < CORE_LOOKAHEAD + 1 ||
	    ahead_s < want_s)) {
		ahead_s += trial_move_s(t, t->tr_sent);
		if (plan_move(&t->tr_plan, t->tr_sent, &mv) == -1)
			return -1;
		if (interlock_move_ok(&t->tr_il, t->tr_cmd_mm, mv.pm_seg,
		    mv.pm_target_mm, why, sizeof(why)) == -1) {
			snprintf(t->tr_reason, sizeof(t->tr_reason),
			    "interlock: %.140s", why);
			core_event(c, c->co_complete_ns, VOCAB_EV_INTERLOCK, why);
			return -1;
		}
		for (s = 0; s < CORE_NSEG; s++)
			if (mv.pm_seg == PLAN_ALL || mv.pm_seg == s)
				t->tr_cmd_mm[s] = mv.pm_target_mm;
		after = t->tr_sent > 0 ? t->tr_cmd[t->tr_sent - 1] : 0;
		t->tr_cmd[t->tr_sent++] = core_rig_move(c, mv.pm_seg,
		    mv.pm_target_mm, mv.pm_speed_mm_s, after);
	}
	return 0;
}

/*
 * core_may_run_ahead() for the trial: the tare and the hold end on their
 * timers, which cut the grants; an insertion only while the moves queued
 * behind the running one outlast the horizon (or all are sent), and only
 * if its hold does too, so that the hold's deadline, set when the last
 * move completes, lies beyond any grant already given.
 */
int
core_trial_may_run_ahead(const struct core *c, int64_t horizon_ns)
{
	const struct core_trial	*t = &c->co_trial;
	double			 need_s, queued_s = 0;
	int			 i;

	need_s = (double)horizon_ns * 1e-9 + CORE_AHEAD_MARGIN_S;
	switch (t->tr_state) {
	case CORE_T_TARE:
	case CORE_T_HOLD:
		return 1;
	case CORE_T_INSERT:
		break;
	default:
		return 0;
	}
	if (t->tr_hold_s < need_s)
		return 0;
	if (t->tr_sent == t->tr_nmoves)
		return 1;
	for (i = t->tr_done + 1; i < t->tr_sent; i++)
		queued_s += trial_move_s(t, i);
	return queued_s >= need_s;
}

/* --- actions ------------------------------------------------------------ */

static int
act_load(struct core *c, int64_t t_ns)
{
	struct core_trial	*t = &c->co_trial;

	(void)t_ns;
	snprintf(t->tr_prev_sample, sizeof(t->tr_prev_sample), "%s",
	    c->co_sample_id);
	t->tr_sample_cmd = core_rig_plain(c, CORE_FX_NEW_SAMPLE);
	return 0;
}

static int
act_tare(struct core *c, int64_t t_ns)
{
	struct core_trial	*t = &c->co_trial;
	struct core_fx		*fx;

	if ((fx = core_fx_trial(c, CORE_FX_TRIAL_START)) == NULL)
		return -1;
	snprintf(fx->fx_text, sizeof(fx->fx_text), "%s", t->tr_sample_id);
	fx->fx_t_ns = t_ns;
	t->tr_t_start_ns = t->tr_tare_t0_ns = t_ns;
	t->tr_recording = 1;
	t->tr_start_mono_ns = c->co_mono_ns;
	t->tr_tare_sum = 0;
	t->tr_tare_n = 0;
	core_log(c, 0, "trial %d of campaign %" PRId64 ": %s at %g mm/s on "
	    "sample %s", t->tr_seq + 1, c->co_camp.cp_id,
	    campaign_method_name(t->tr_plan.ps_method),
	    t->tr_plan.ps_speed_mm_s, t->tr_sample_id);
	core_event(c, t_ns, VOCAB_EV_TRIAL_START, t->tr_sample_id);
	return 0;
}

/*
 * The end of a pre-flight wait (the check passes, or an abort retracts):
 * recording again from t_ns, the wait counted as not expected.
 */
static void
trial_resume_recording(struct core_trial *t, int64_t t_ns)
{
	if (t->tr_pf_t0_ns == 0)
		return;
	if (t_ns > t->tr_pf_t0_ns)
		t->tr_paused_ns += t_ns - t->tr_pf_t0_ns;
	t->tr_pf_t0_ns = 0;
	t->tr_recording = 1;
	t->tr_resync = 1;
}

static int
act_preflight_fail(struct core *c, int64_t t_ns)
{
	struct core_trial	*t = &c->co_trial;

	t->tr_preflight_mono_ns = c->co_mono_ns;
	t->tr_recording = 0;		/* until it passes: nothing stored */
	t->tr_pf_t0_ns = t_ns;
	core_event(c, t_ns, VOCAB_EV_PREFLIGHT_FAILED, t->tr_preflight);
	core_log(c, 1, "campaign %" PRId64 " trial %d: pre-flight check "
	    "failed: %s; waiting", c->co_camp.cp_id, t->tr_seq + 1,
	    t->tr_preflight);
	return 0;
}

/* The check passes again: tare afresh from now. */
static int
act_retare(struct core *c, int64_t t_ns)
{
	struct core_trial	*t = &c->co_trial;

	core_log(c, 0, "campaign %" PRId64 " trial %d: pre-flight check "
	    "passes now; taring again", c->co_camp.cp_id, t->tr_seq + 1);
	t->tr_preflight[0] = '\0';
	t->tr_tare_n = 0;
	t->tr_tare_sum = 0;
	/*
	 * A new tare window, and recording again.  The trial's start stays
	 * where its recording began; the wait, not recorded, is not expected
	 * either (trial_verdict()).
	 */
	t->tr_tare_t0_ns = t_ns;
	trial_resume_recording(t, t_ns);
	trial_phase(c, VOCAB_PHASE_TARE, t_ns);
	return 0;
}

static int
act_insert(struct core *c, int64_t t_ns)
{
	struct core_trial	*t = &c->co_trial;
	struct core_fx		*fx;

	t->tr_tare_n_value = t->tr_tare_n > 0 ?
	    t->tr_tare_sum / (double)t->tr_tare_n : 0;
	if ((fx = core_fx_trial(c, CORE_FX_TRIAL_TARE)) == NULL)
		return -1;
	fx->fx_value = t->tr_tare_n_value;
	t->tr_t_insert_ns = t_ns;
	trial_phase(c, VOCAB_PHASE_INSERT, t_ns);
	/* The probe is at the surface when the insertion begins. */
	if (series_add(&t->tr_probe, t_ns, 0.0) == -1)
		return -1;
	t->tr_move_start_ns = t_ns;
	return trial_send_moves(c);
}

static int
act_next_move(struct core *c, int64_t t_ns)
{
	c->co_trial.tr_move_start_ns = t_ns;
	return trial_send_moves(c);
}

static int
act_hold(struct core *c, int64_t t_ns)
{
	c->co_trial.tr_t_hold_ns = t_ns;
	trial_phase(c, VOCAB_PHASE_HOLD, t_ns);
	return 0;
}

static int
act_retract(struct core *c, int64_t t_ns)
{
	struct core_trial	*t = &c->co_trial;
	int			 s;

	t->tr_t_retract_ns = t_ns;
	trial_resume_recording(t, t_ns);	/* from a pre-flight wait */
	trial_phase(c, VOCAB_PHASE_RETRACT, t_ns);
	/* Outward, from wherever the segments are: always allowed. */
	t->tr_retract_mm_s = core_retract_mm_s(c);
	t->tr_retract_cmd = core_rig_move(c, PLAN_ALL, 0.0, t->tr_retract_mm_s,
	    0);
	for (s = 0; s < CORE_NSEG; s++)
		t->tr_cmd_mm[s] = 0;
	t->tr_move_start_ns = t_ns;
	return 0;
}

/* The flags as text, for trials.flags. */
static void
trial_flags_text(unsigned int f, char *out, size_t len)
{
	static const char *const names[] = {
		"nan_force", "seq_duplicate", "seq_gap", "time_backwards",
		"incomplete"
	};
	size_t	i, n = 0;

	out[0] = '\0';
	for (i = 0; i < sizeof(names) / sizeof(names[0]); i++)
		if (f & (1u << i))
			n += (size_t)snprintf(out + n, n < len ? len - n : 0,
			    "%s%s", n ? "," : "", names[i]);
}

/* Completeness and integrity, see (2). */
static void
trial_verdict(struct core_trial *t, struct core_trial_result *res)
{
	struct sha256	 all;
	char		 hf[65], hd[65];
	size_t		 n = 0;
	int		 i;
	int64_t		 span = t->tr_t_end_ns - t->tr_t_start_ns - t->tr_paused_ns;

	/* (a pre-flight wait it ended in was not recorded either) */
	if (t->tr_pf_t0_ns != 0 && t->tr_t_end_ns > t->tr_pf_t0_ns)
		span -= t->tr_t_end_ns - t->tr_pf_t0_ns;
	if (span > 0)
		res->cr_expected = span / (1000000000 / 1000);
	if (res->cr_expected > t->tr_nforce)
		t->tr_flags |= CORE_F_INCOMPLETE;
	res->cr_complete = res->cr_expected > 0 &&
	    t->tr_nforce >= res->cr_expected && t->tr_ngaps == 0;
	n += (size_t)snprintf(res->cr_gaps, sizeof(res->cr_gaps), "[");
	for (i = 0; i < t->tr_ngaps && n < sizeof(res->cr_gaps); i++)
		n += (size_t)snprintf(res->cr_gaps + n, sizeof(res->cr_gaps) -
		    n, "%s[%llu,%llu]", i ? "," : "",
		    (unsigned long long)t->tr_gap[i][0],
		    (unsigned long long)t->tr_gap[i][1]);
	if (n < sizeof(res->cr_gaps))
		snprintf(res->cr_gaps + n, sizeof(res->cr_gaps) - n, "]");
	/* The digest: SHA-256 of the force digest's hex then the fields'. */
	sha256_hex(&t->tr_sha_force, hf);
	sha256_hex(&t->tr_sha_disp, hd);
	sha256_init(&all);
	sha256_update(&all, hf, 64);
	sha256_update(&all, hd, 64);
	sha256_hex(&all, res->cr_sha256);
	trial_flags_text(t->tr_flags, res->cr_flags, sizeof(res->cr_flags));
}

/* Analyse what was recorded, see analysis.h. */
static void
trial_analyse(struct core_trial *t, struct core_trial_result *res)
{
	struct analysis_input	in;
	struct analysis_result	ar;

	memset(res, 0, sizeof(*res));
	res->cr_n_force = t->tr_nforce;
	res->cr_n_disp = t->tr_ndisp;
	res->cr_peak_force_n = res->cr_work_mj = NAN;
	res->cr_x53_peak_mm = res->cr_x53_relax_mm = NAN;
	res->cr_x53_plateau_mm = NAN;
	res->cr_cut_start_ns = res->cr_relax_start_ns = -1;
	memset(&in, 0, sizeof(in));
	in.ai_force_t_ns = t->tr_force.cs_t_ns;
	in.ai_force_n = t->tr_force.cs_v;
	in.ai_nforce = t->tr_force.cs_n;
	in.ai_probe_t_ns = t->tr_probe.cs_t_ns;
	in.ai_probe_mm = t->tr_probe.cs_v;
	in.ai_nprobe = t->tr_probe.cs_n;
	in.ai_disp_t_ns = t->tr_x53.cs_t_ns;
	in.ai_x53_mm = t->tr_x53.cs_v;
	in.ai_ndisp = t->tr_x53.cs_n;
	in.ai_insert_start_ns = t->tr_t_insert_ns;
	in.ai_insert_end_ns = t->tr_t_hold_ns;
	in.ai_hold_end_ns = t->tr_t_retract_ns;
	trial_verdict(t, res);
	if (analysis_trial(&in, &ar) == -1)
		return;
	res->cr_peak_force_n = ar.ar_peak_force_n;
	res->cr_work_mj = ar.ar_work_mj;
	res->cr_x53_peak_mm = ar.ar_x53_peak_mm;
	res->cr_x53_relax_mm = ar.ar_x53_relax_mm;
	res->cr_x53_plateau_mm = ar.ar_x53_plateau_mm;
	res->cr_cut_start_ns = ar.ar_deform_end_ns;
	res->cr_relax_start_ns = ar.ar_cut_end_ns;
}

static int
act_finish(struct core *c, int64_t t_ns)
{
	struct core_trial	*t = &c->co_trial;
	struct core_trial_result *res = &t->tr_result;
	struct core_fx		*fx;
	enum vocab_trial_status	 status;
	char			 figs[64];

	if (t->tr_end_status == VOCAB_TRIAL_RUNNING)
		t->tr_end_status = VOCAB_TRIAL_COMPLETED;
	status = t->tr_end_status;
	core_trial_flush(c);
	/*
	 * A hardware rig's force runs ahead of the time the trial ends on (a
	 * fault or abort at complete time, the state that says the
	 * retraction is done): what it recorded up to then is the trial's,
	 * and its end covers it.
	 */
	t->tr_t_end_ns = t->tr_nforce > 0 && t->tr_max_t_ns > t_ns ?
	    t->tr_max_t_ns : t_ns;
	t->tr_recording = 0;
	trial_analyse(t, res);
	if (!res->cr_complete && status == VOCAB_TRIAL_COMPLETED)
		core_event(c, t->tr_t_end_ns, VOCAB_EV_INCOMPLETE, res->cr_gaps);
	if (t->tr_reason[0] == '\0' && status == VOCAB_TRIAL_COMPLETED)
		snprintf(t->tr_reason, sizeof(t->tr_reason), "every phase done: "
		    "tare, insertion to %.1f mm, %.0f s hold, retraction",
		    t->tr_plan.ps_depth_mm, t->tr_hold_s);
	if ((fx = core_fx_trial(c, CORE_FX_TRIAL_FINISH)) == NULL)
		return -1;
	snprintf(fx->fx_text, sizeof(fx->fx_text), "%s",
	    vocab_trial_status_names[status]);
	snprintf(fx->fx_reason, sizeof(fx->fx_reason), "%s", t->tr_reason);
	fx->fx_t_ns = t->tr_t_end_ns;
	if (c->co_nresults == c->co_rescap) {
		size_t			  n = c->co_rescap ? c->co_rescap * 2 : 4;
		struct core_trial_result *r = realloc(c->co_results,
		    n * sizeof(*r));

		if (r == NULL)
			return -1;
		c->co_results = r;
		c->co_rescap = n;
		/* earlier effects point into the old array: re-point them */
		for (size_t i = 0; i < c->co_nfx; i++)
			if (c->co_fx[i].fx_kind == CORE_FX_TRIAL_FINISH &&
			    c->co_fx[i].fx_result != NULL)
				c->co_fx[i].fx_result = &r[c->co_fx[i].fx_at];
	}
	c->co_results[c->co_nresults] = *res;
	fx->fx_at = c->co_nresults;
	fx->fx_result = &c->co_results[c->co_nresults++];
	if (res->cr_cut_start_ns >= 0)
		core_event(c, res->cr_cut_start_ns, VOCAB_EV_PHASE_DETECTED,
		    "cutting");
	if (res->cr_relax_start_ns >= 0)
		core_event(c, res->cr_relax_start_ns, VOCAB_EV_PHASE_DETECTED,
		    "relaxation");
	core_event(c, t->tr_t_end_ns, VOCAB_EV_TRIAL_END,
	    vocab_trial_status_names[status]);
	if (isfinite(res->cr_peak_force_n) && isfinite(res->cr_work_mj))
		snprintf(figs, sizeof(figs), "peak %.3f N, work %.2f mJ",
		    res->cr_peak_force_n, res->cr_work_mj);
	else	/* ended before its insertion did */
		snprintf(figs, sizeof(figs), "no peak or work");
	core_log(c, 0, "campaign %" PRId64 " trial %d: %s, %" PRId64 " force "
	    "samples, %s", c->co_camp.cp_id, t->tr_seq + 1,
	    vocab_trial_status_names[status], t->tr_nforce, figs);
	return 0;
}

static int
act_abort(struct core *c, int64_t t_ns)
{
	c->co_trial.tr_end_status = VOCAB_TRIAL_ABORTED;
	(void)core_rig_plain(c, CORE_FX_STOP_ALL);
	return act_retract(c, t_ns);
}

/* Aborted while waiting for its sample: nothing moved; stop and end now. */
static int
act_abort_idle(struct core *c, int64_t t_ns)
{
	c->co_trial.tr_end_status = VOCAB_TRIAL_ABORTED;
	(void)core_rig_plain(c, CORE_FX_STOP_ALL);
	return act_finish(c, t_ns);
}

static int
act_fault(struct core *c, int64_t t_ns)
{
	struct core_trial	*t = &c->co_trial;

	(void)core_rig_plain(c, CORE_FX_STOP_ALL);
	if (t->tr_end_status != VOCAB_TRIAL_ABORTED_SAFETY)
		t->tr_end_status = VOCAB_TRIAL_FAULTED;
	if (t->tr_reason[0] == '\0')
		snprintf(t->tr_reason, sizeof(t->tr_reason), "fault");
	core_event(c, t_ns, VOCAB_EV_FAULT, t->tr_reason);
	return act_finish(c, t_ns);
}

static int
act_safety(struct core *c, int64_t t_ns)
{
	struct core_trial	*t = &c->co_trial;

	/*
	 * Latch (and pause, in the store) before anything else; then stop,
	 * within this control period; then retract.
	 */
	t->tr_end_status = VOCAB_TRIAL_ABORTED_SAFETY;
	t->tr_pause_campaign = 1;
	core_latch(c, t->tr_reason);
	core_event(c, t_ns, VOCAB_EV_SAFETY_STOP, t->tr_reason);
	(void)core_rig_plain(c, CORE_FX_STOP_ALL);
	return act_retract(c, t_ns);
}

/* Aborted while retracting: the retraction goes on, and ends the trial. */
static int
act_keep(struct core *c, int64_t t_ns)
{
	(void)c;
	(void)t_ns;
	return 0;
}

/* Over-force while retracting: latch, and keep retracting (outward). */
static int
act_latch(struct core *c, int64_t t_ns)
{
	struct core_trial	*t = &c->co_trial;

	t->tr_pause_campaign = 1;
	core_latch(c, t->tr_reason);
	core_event(c, t_ns, VOCAB_EV_SAFETY_STOP, t->tr_reason);
	return 0;
}

static int (*const trial_actions[TA_N])(struct core *, int64_t) = {
	[TA_LOAD] = act_load,
	[TA_TARE] = act_tare,
	[TA_PREFLIGHT_FAIL] = act_preflight_fail,
	[TA_RETARE] = act_retare,
	[TA_INSERT] = act_insert,
	[TA_NEXT_MOVE] = act_next_move,
	[TA_HOLD] = act_hold,
	[TA_RETRACT] = act_retract,
	[TA_FINISH] = act_finish,
	[TA_ABORT] = act_abort,
	[TA_ABORT_IDLE] = act_abort_idle,
	[TA_FAULT] = act_fault,
	[TA_SAFETY] = act_safety,
	[TA_KEEP] = act_keep,
	[TA_LATCH] = act_latch,
};

/*
 * A trial that ends before it began (a fault or an abort while it loads:
 * a lapse, a restart, no force for CORE_FORCE_WAIT_NS) never took the
 * sample confirmed for it.  The sample is withdrawn, not left for
 * whatever trial comes next (another campaign's, after an abort), and the
 * operator confirms one again; nothing of it was recorded.
 */
static void
trial_withdraw_pending(struct core *c)
{
	if (c->co_pending_sample[0] == '\0')
		return;
	core_log(c, 1, "campaign %" PRId64 " trial %d: sample %s withdrawn: "
	    "the trial ended before it began; confirm a sample again",
	    c->co_camp.cp_id, c->co_trial.tr_seq + 1, c->co_pending_sample);
	c->co_pending_sample[0] = '\0';
	c->co_pending_props[0] = '\0';
}

int
core_trial_fsm(struct core *c, enum core_trial_event ev, int64_t t_ns)
{
	struct core_trial		*t = &c->co_trial;
	const struct trial_transition	*tt;
	enum core_trial_state		 from = t->tr_state;

	assert(ev < CORE_TE_N && from < CORE_T_N);
	for (tt = trial_tbl; tt->from != 0; tt++)
		if ((tt->from & M(from)) && tt->event == ev)
			break;
	if (tt->from == 0) {
		core_log(c, 1, "trial %d: unexpected event %s in state %s",
		    t->tr_seq + 1, core_trial_event_names[ev],
		    core_trial_state_names[from]);
		if (ev == CORE_TE_FAULT || !CORE_T_IS_ACTIVE(from))
			return -1;
		snprintf(t->tr_reason, sizeof(t->tr_reason),
		    "unexpected event %s in state %s", core_trial_event_names[ev],
		    core_trial_state_names[from]);
		return core_trial_fsm(c, CORE_TE_FAULT, t_ns);
	}
	t->tr_state = tt->to;
	t->tr_transitions++;
	if (from == CORE_T_LOADING && tt->to == CORE_T_DONE)
		trial_withdraw_pending(c);
	if (tt->to != CORE_T_RETRACT)
		t->tr_end_wait_ns = 0;	/* a fault ends the end's wait too */
	/*
	 * Leaving a state in which the rig is given no time: the silence
	 * watch counts from now, not from the last sample before the wait.
	 */
	if (from == CORE_T_LOADING || from == CORE_T_PREFLIGHT)
		t->tr_start_mono_ns = c->co_mono_ns;
	core_log(c, 2, "trial %d: %s --%s--> %s", t->tr_seq + 1,
	    core_trial_state_names[from], core_trial_event_names[ev],
	    core_trial_state_names[t->tr_state]);
	if (trial_actions[tt->action](c, t_ns) == -1) {
		if (ev == CORE_TE_FAULT)
			return -1;
		if (t->tr_reason[0] == '\0')
			snprintf(t->tr_reason, sizeof(t->tr_reason), "action "
			    "for %s failed", core_trial_event_names[ev]);
		(void)core_trial_fsm(c, CORE_TE_FAULT, t_ns);
		return -1;
	}
	/* Invariants of the states, after SQLite's assert_pager_state(). */
	assert(t->tr_state != CORE_T_INSERT || t->tr_t_insert_ns >= t->tr_t_start_ns);
	assert(t->tr_state != CORE_T_PREFLIGHT || t->tr_preflight[0] != '\0');
	assert(t->tr_state != CORE_T_DONE || !t->tr_recording);
	return 0;
}

int
core_trial_start(struct core *c, int seq)
{
	struct core_campaign	*cp = &c->co_camp;
	struct core_trial	*t = &c->co_trial;
	const struct core_trial_row *row = &cp->cp_trials[seq];

	core_trial_reset(t);
	t->tr_seq = seq;
	t->tr_method_idx = row->ctr_method_idx;
	campaign_plan(&cp->cp_spec, row->ctr_method_idx, &t->tr_plan);
	t->tr_hold_s = cp->cp_spec.cs_hold_s;
	t->tr_il.il_force_limit_n = c->co_cfg.cf_force_limit_n;
	t->tr_il.il_depth_mm = t->tr_plan.ps_depth_mm;
	t->tr_il.il_stroke_mm = t->tr_plan.ps_method == PLAN_RECIPROCAL ?
	    t->tr_plan.ps_stroke_mm : 0;
	sha256_init(&t->tr_sha_force);
	sha256_init(&t->tr_sha_disp);
	(void)series_reserve(&t->tr_force, (size_t)((plan_duration_s(
	    &t->tr_plan) + t->tr_hold_s + 1) * 1000));
	if ((t->tr_nmoves = plan_count(&t->tr_plan)) <= 0 ||
	    (t->tr_cmd = calloc((size_t)t->tr_nmoves, sizeof(*t->tr_cmd))) ==
	    NULL) {
		core_log(c, 1, "campaign %" PRId64 " trial %d: invalid plan",
		    cp->cp_id, seq + 1);
		core_trial_reset(t);
		return -1;
	}
	cp->cp_trials[seq].ctr_status = VOCAB_TRIAL_RUNNING;
	/* From here the state machine answers for the trial, faults included. */
	(void)core_trial_fsm(c, CORE_TE_START, c->co_complete_ns);
	return 0;
}

/* --- what the rig sends ------------------------------------------------- */

/* Append v big-endian to a hash (a layout independent of the host). */
static void
trial_hash_u64(struct sha256 *h, uint64_t v)
{
	uint8_t	b[8];
	int	i;

	for (i = 0; i < 8; i++)
		b[i] = (uint8_t)(v >> (56 - 8 * i));
	sha256_update(h, b, sizeof(b));
}

static void
trial_hash_double(struct sha256 *h, double d)
{
	uint64_t	v;

	/* any NaN as the one the table's NULL reads back as */
	if (isnan(d))
		d = NAN;
	memcpy(&v, &d, sizeof(v));
	trial_hash_u64(h, v);
}

/* Note an implausible sample, see (2); events are capped per kind. */
static void
trial_note(struct core *c, enum interlock_sample k, uint64_t seq,
    int64_t t_ns, double force_n)
{
	static const unsigned int flag[INTERLOCK_S_N] = {
		0, CORE_F_NAN, CORE_F_DUPLICATE, CORE_F_GAP, CORE_F_BACKWARDS
	};
	static const enum vocab_event kind[INTERLOCK_S_N] = {
		VOCAB_EV_NAN_FORCE, VOCAB_EV_NAN_FORCE, VOCAB_EV_SEQ_DUPLICATE,
		VOCAB_EV_SEQ_GAP, VOCAB_EV_TIME_BACKWARDS
	};
	struct core_trial	*t = &c->co_trial;
	char			 detail[160];

	t->tr_flags |= flag[k];
	if (t->tr_nevents[k]++ >= 20)
		return;
	snprintf(detail, sizeof(detail), "seq %llu at %lld ns (last seq %llu "
	    "at %lld ns), force %g N%s", (unsigned long long)seq,
	    (long long)t_ns, (unsigned long long)t->tr_last_seq,
	    (long long)t->tr_last_t_ns, force_n, t->tr_nevents[k] == 20 ?
	    "; further ones not listed" : "");
	core_event(c, t_ns, kind[k], detail);
	core_log(c, 1, "trial %d: %s: %s", t->tr_seq + 1,
	    interlock_sample_names[k], detail);
}

static void
trial_add_gap(struct core_trial *t, uint64_t first, uint64_t last)
{
	t->tr_missing += last - first + 1;
	if (t->tr_ngaps < CORE_MAX_GAPS) {
		t->tr_gap[t->tr_ngaps][0] = first;
		t->tr_gap[t->tr_ngaps][1] = last;
		t->tr_ngaps++;
	}
}

void
core_trial_flush(struct core *c)
{
	struct core_trial	*t = &c->co_trial;
	struct core_fx		*fx;
	size_t			 i, at = c->co_narena;

	if (t->tr_nrows == 0)
		return;
	if (c->co_narena + t->tr_nrows > c->co_arenacap) {
		size_t			 n = c->co_arenacap ? c->co_arenacap : 4096;
		struct core_force_row	*r;

		while (n < c->co_narena + t->tr_nrows)
			n *= 2;
		if ((r = realloc(c->co_arena, n * sizeof(*r))) == NULL) {
			c->co_oom = 1;
			t->tr_nrows = 0;
			return;
		}
		for (i = 0; i < c->co_nfx; i++)
			if (c->co_fx[i].fx_kind == CORE_FX_FORCE_ROWS)
				c->co_fx[i].fx_rows = r + c->co_fx[i].fx_at;
		c->co_arena = r;
		c->co_arenacap = n;
	}
	memcpy(c->co_arena + at, t->tr_rows, t->tr_nrows * sizeof(*t->tr_rows));
	c->co_narena += t->tr_nrows;
	if ((fx = core_fx_trial(c, CORE_FX_FORCE_ROWS)) != NULL) {
		fx->fx_rows = c->co_arena + at;
		fx->fx_at = at;
		fx->fx_nrows = t->tr_nrows;
		fx->fx_src = t->tr_rows_src;
	}
	t->tr_nrows = 0;
}

/*
 * The retraction is done at t_ns: the trial ends there.  A hardware rig's
 * data reach the core as they come, and its data up to t_ns may still be
 * on their way (a batch of force is written up to 1 s after its first
 * sample, R17, and arrives up to 1 s after its state, R21): the trial
 * waits for a force sample and a displacement field stamped after t_ns
 * (so every one before is in: each stream comes in order), or a state
 * CORE_END_WAIT_NS later.  What comes after t_ns from then on is not
 * the trial's; what came before the state (a force stream ahead of its
 * states) is, and act_finish() ends the trial at its newest row.  A
 * simulated rig's data reach the core in time order, complete: it ends
 * at once.
 */
static void
trial_retract_done(struct core *c, int64_t t_ns)
{
	struct core_trial	*t = &c->co_trial;

	t->tr_end_need = 0;
	if (c->co_rig_hardware && c->co_last_force_t_ns <= t_ns)
		t->tr_end_need |= CORE_END_FORCE;
	if (c->co_rig_hardware && c->co_last_disp_t_ns <= t_ns)
		t->tr_end_need |= CORE_END_DISP;
	if (t->tr_end_need != 0) {
		t->tr_end_wait_ns = t_ns;
		return;
	}
	(void)core_trial_fsm(c, CORE_TE_RETRACT_DONE, t_ns);
}

/* The wait of trial_retract_done() is over: the trial ends where it was. */
static void
trial_end_wait_over(struct core *c)
{
	struct core_trial	*t = &c->co_trial;
	int64_t			 t_ns = t->tr_end_wait_ns;

	t->tr_end_wait_ns = 0;
	(void)core_trial_fsm(c, CORE_TE_RETRACT_DONE, t_ns);
}

/*
 * Data stamped t_ns came while the trial waits for its end: what of it is
 * in now (need, one of CORE_END_*), and the trial ends once all is.
 * @retval 1 after the end: not the trial's
 */
static int
trial_end_data(struct core *c, int64_t t_ns, unsigned int need)
{
	struct core_trial	*t = &c->co_trial;

	if (t->tr_end_wait_ns == 0 || t_ns <= t->tr_end_wait_ns)
		return 0;
	t->tr_end_need &= ~need;
	if (t->tr_end_need == 0)
		trial_end_wait_over(c);
	return 1;
}

/* Does a force reading at t_ns count against the limit (tared)? */
static int
trial_limited(const struct core_trial *t, int64_t t_ns)
{
	return (t->tr_state == CORE_T_INSERT || t->tr_state == CORE_T_HOLD) &&
	    t_ns > t->tr_t_insert_ns;
}

/* The force interlock on one tared reading: over the limit, a safety stop. */
static void
trial_force_limit(struct core *c, double tared, int64_t t_ns)
{
	struct core_trial	*t = &c->co_trial;

	if (!interlock_over_force(&t->tr_il, tared))
		return;
	snprintf(t->tr_reason, sizeof(t->tr_reason), "force %.3f N above the "
	    "%.3f N limit at %.3f s", tared, t->tr_il.il_force_limit_n,
	    (double)t_ns * 1e-9);
	(void)core_trial_fsm(c, CORE_TE_SAFETY, t_ns);
}

void
core_on_force(struct core *c, uint64_t seq, int64_t t_ns, double force_n,
    int64_t rx_ns, int64_t src)
{
	struct core_trial	*t = &c->co_trial;
	enum interlock_sample	 k;
	int			 first = (t->tr_nforce == 0 && t->tr_ngaps == 0 &&
				    t->tr_nevents[INTERLOCK_S_NAN] == 0) ||
				    (t->tr_resync && seq > t->tr_last_seq);
	double			 tared;

	c->co_last_force_t_ns = t_ns;
	c->co_last_force_n = force_n;
	c->co_force_flowing = 1;
	if (trial_end_data(c, t_ns, CORE_END_FORCE))
		return;
	if (!t->tr_recording || (first && t_ns <= t->tr_t_start_ns))
		return;
	k = interlock_classify(first, t->tr_last_seq, t->tr_last_t_ns, seq,
	    t_ns, force_n);
	if (k == INTERLOCK_S_DUPLICATE) {
		/*
		 * Not recorded (its number came before), but the force is
		 * read all the same: a counter that restarted must not blind
		 * the interlock.  A long run of them is a counter that went
		 * back, and nothing of the trial would be recorded: a fault.
		 */
		trial_note(c, k, seq, t_ns, force_n);
		if (trial_limited(t, t_ns))
			trial_force_limit(c, force_n - t->tr_tare_n_value, t_ns);
		if (++t->tr_dup_run == CORE_DUP_RUN &&
		    t->tr_state != CORE_T_DONE) {
			char	why[160];

			snprintf(why, sizeof(why), "force samples: %d in a "
			    "row with sequence numbers seen before (the rig's "
			    "counter went back?): none can be recorded",
			    CORE_DUP_RUN);
			core_trial_fault(c, t_ns, why);
		}
		return;
	}
	t->tr_dup_run = 0;
	if (k == INTERLOCK_S_GAP) {
		trial_note(c, k, seq, t_ns, force_n);
		trial_add_gap(t, t->tr_last_seq + 1, seq - 1);
	}
	if (k == INTERLOCK_S_BACKWARDS) {
		trial_note(c, k, seq, t_ns, force_n);
		if (seq != t->tr_last_seq + 1 && !first)
			trial_add_gap(t, t->tr_last_seq + 1, seq - 1);
	}
	if (k == INTERLOCK_S_NAN) {
		/* Refused, so it is missing from the series: a gap of one. */
		trial_note(c, k, seq, t_ns, force_n);
		if (first || seq > t->tr_last_seq) {
			if (!first && seq > t->tr_last_seq + 1)
				trial_add_gap(t, t->tr_last_seq + 1, seq - 1);
			trial_add_gap(t, seq, seq);
			t->tr_resync = 0;
			t->tr_last_seq = seq;
			t->tr_last_t_ns = t_ns;
		}
		/* A sensor that reads nothing blinds the force interlock. */
		if (++t->tr_nan_run >= CORE_NAN_RUN &&
		    (t->tr_state == CORE_T_INSERT || t->tr_state == CORE_T_HOLD))
			core_trial_fault(c, t_ns, "force sensor: no finite "
			    "reading for 10 samples (the force interlock is "
			    "blind)");
		return;
	}
	t->tr_nan_run = 0;
	t->tr_resync = 0;
	t->tr_last_seq = seq;
	t->tr_last_t_ns = t_ns;
	if (t->tr_nrows == CORE_ROWS || (t->tr_nrows > 0 &&
	    src != t->tr_rows_src))
		core_trial_flush(c);
	t->tr_rows_src = src;
	t->tr_rows[t->tr_nrows].fr_seq = seq;
	t->tr_rows[t->tr_nrows].fr_t_ns = t_ns;
	t->tr_rows[t->tr_nrows].fr_force_n = force_n;
	t->tr_rows[t->tr_nrows].fr_rx_ns = rx_ns;
	t->tr_nrows++;
	t->tr_nforce++;
	if (t_ns > t->tr_max_t_ns)
		t->tr_max_t_ns = t_ns;
	trial_hash_u64(&t->tr_sha_force, seq);
	trial_hash_u64(&t->tr_sha_force, (uint64_t)t_ns);
	trial_hash_double(&t->tr_sha_force, force_n);
	if (t->tr_state == CORE_T_TARE || t->tr_state == CORE_T_PREFLIGHT) {
		if (t_ns > t->tr_tare_t0_ns) {
			t->tr_tare_sum += force_n;
			t->tr_tare_n++;
		}
		/*
		 * A free-running rig's data comes at once, its states at
		 * 10 Hz at least: its tare ends on the force samples' own
		 * clock, exactly 200 ms after it began, whatever the state
		 * rate (contract, "Answers" 2).
		 */
		if (c->co_rig_hardware)
			trial_tare_end(c, t_ns);
		return;
	}
	if (trial_limited(t, t_ns)) {
		tared = force_n - t->tr_tare_n_value;
		(void)series_add(&t->tr_force, t_ns, tared);
		trial_force_limit(c, tared, t_ns);
	}
}

void
core_on_disp(struct core *c, const struct core_disp *d)
{
	struct core_trial	*t = &c->co_trial;
	struct core_fx		*fx;
	int			 i;

	core_trial_flush(c);
	c->co_last_disp_t_ns = d->cd_t_ns;
	if (trial_end_data(c, d->cd_t_ns, CORE_END_DISP))
		return;
	if (!t->tr_recording || d->cd_t_ns <= t->tr_t_start_ns)
		return;
	/*
	 * A field whose seq is not above the last one recorded (sent twice,
	 * or a counter gone back) is not recorded: the table keeps one row
	 * per seq, and the digest is over what the table holds, in seq order.
	 */
	if (t->tr_ndisp > 0 && d->cd_seq <= t->tr_last_disp_seq) {
		if (t->tr_disp_refused++ == 0)
			core_log(c, 1, "campaign %" PRId64 " trial %d: a "
			    "displacement field with seq %" PRIu64 " after %"
			    PRIu64 ": not recorded (said once a trial)",
			    c->co_camp.cp_id, t->tr_seq + 1, d->cd_seq,
			    t->tr_last_disp_seq);
		return;
	}
	if (c->co_ndisp == c->co_dispcap) {
		size_t		 n = c->co_dispcap ? c->co_dispcap * 2 : 16;
		struct core_disp *r;

		if ((r = realloc(c->co_disp, n * sizeof(*r))) == NULL) {
			c->co_oom = 1;
			return;
		}
		for (size_t j = 0; j < c->co_nfx; j++)
			if (c->co_fx[j].fx_kind == CORE_FX_DISP_ROW)
				c->co_fx[j].fx_disp = r + c->co_fx[j].fx_at;
		c->co_disp = r;
		c->co_dispcap = n;
	}
	c->co_disp[c->co_ndisp] = *d;
	if ((fx = core_fx_trial(c, CORE_FX_DISP_ROW)) == NULL)
		return;
	fx->fx_at = c->co_ndisp;
	fx->fx_disp = &c->co_disp[c->co_ndisp++];
	t->tr_ndisp++;
	t->tr_last_disp_seq = d->cd_seq;
	trial_hash_u64(&t->tr_sha_disp, d->cd_seq);
	trial_hash_u64(&t->tr_sha_disp, (uint64_t)d->cd_t_ns);
	for (i = 0; i < CORE_NGRID; i++)
		trial_hash_double(&t->tr_sha_disp, d->cd_x_mm[i]);
	for (i = 0; i < CORE_NGRID; i++)
		trial_hash_double(&t->tr_sha_disp, d->cd_y_mm[i]);
	/* [5,3]: axial 5, row 3, row-major [axial][row]. */
	if (t->tr_state == CORE_T_INSERT || t->tr_state == CORE_T_HOLD)
		(void)series_add(&t->tr_x53, d->cd_t_ns, d->cd_x_mm[4 * 6 + 2]);
}

void
core_trial_on_state(struct core *c, const struct core_state_ev *ev)
{
	struct core_trial	*t = &c->co_trial;
	const double		*pos_mm = ev->te_pos_mm;
	struct core_fx		*fx;
	int64_t			 t_ns = ev->te_t_ns;
	int			 changed = memcmp(ev->te_completed,
				    t->tr_state_done, sizeof(t->tr_state_done)) != 0;
	char			 why[128];

	memcpy(t->tr_state_done, ev->te_completed, sizeof(t->tr_state_done));
	if (!t->tr_recording || t_ns <= t->tr_t_start_ns)
		return;
	/*
	 * States are recorded (and feed the probe advance) at 10 Hz of rig
	 * time and at every completion, however often the rig sends them: on
	 * the 100 ms marks, when a command completed, or 100 ms after the
	 * last one recorded (a rig whose clock is not on the marks).
	 */
	if (changed || t_ns % CORE_STATE_NS == 0 ||
	    t_ns - t->tr_state_rec_ns >= CORE_STATE_NS) {
		t->tr_state_rec_ns = t_ns;
		if ((fx = core_fx_trial(c, CORE_FX_STATE_ROW)) != NULL) {
			fx->fx_t_ns = t_ns;
			memcpy(fx->fx_pos, pos_mm, sizeof(fx->fx_pos));
			memcpy(fx->fx_vel, ev->te_vel_mm_s, sizeof(fx->fx_vel));
		}
		if (t->tr_state == CORE_T_INSERT || t->tr_state == CORE_T_HOLD)
			(void)series_add(&t->tr_probe, t_ns, (pos_mm[0] +
			    pos_mm[1] + pos_mm[2] + pos_mm[3]) / 4);
	}
	if (t->tr_state == CORE_T_INSERT) {
		int	n = 0, rc = 0, seg = -1;

		while (t->tr_done < t->tr_sent && (rc = trial_move_completed(t,
		    t->tr_done, ev->te_completed, pos_mm, &seg)) == 1) {
			t->tr_done++;
			n++;
		}
		if (rc == -1) {
			snprintf(why, sizeof(why), "segment %d stopped at %.3f mm, "
			    "short of its move (a stop by the rig)", seg,
			    pos_mm[seg]);
			core_trial_fault(c, t_ns, why);
		} else if (t->tr_done == t->tr_nmoves)
			(void)core_trial_fsm(c, CORE_TE_INSERT_DONE, t_ns);
		else if (n > 0)
			(void)core_trial_fsm(c, CORE_TE_MOVE_DONE, t_ns);
	} else if (t->tr_state == CORE_T_RETRACT && t->tr_end_wait_ns != 0) {
		if (t_ns - t->tr_end_wait_ns >= CORE_END_WAIT_NS)
			trial_end_wait_over(c);	/* the data never came */
	} else if (t->tr_state == CORE_T_RETRACT && t->tr_retract_cmd != 0) {
		int	s, all = 1, out = 1;

		for (s = 0; s < CORE_NSEG; s++) {
			if (ev->te_completed[s] < t->tr_retract_cmd)
				all = 0;
			if (!core_at_surface(pos_mm[s]))
				out = 0;
		}
		if (all && out)
			trial_retract_done(c, t_ns);
		else if (all) {
			snprintf(why, sizeof(why), "the retraction stopped short: "
			    "segments at %.2f/%.2f/%.2f/%.2f mm", pos_mm[0],
			    pos_mm[1], pos_mm[2], pos_mm[3]);
			core_trial_fault(c, t_ns, why);
		}
	}
}

/* Insert a sample the store has not seen, and start on it, see (1). */
static void
trial_take_sample(struct core *c, const char *id, const char *origin,
    const char *props, int64_t t_ns)
{
	struct core_trial	*t = &c->co_trial;
	struct core_fx		*fx;

	if ((fx = core_fx_trial(c, CORE_FX_SAMPLE_INSERT)) != NULL) {
		snprintf(fx->fx_text, sizeof(fx->fx_text), "%s", id);
		snprintf(fx->fx_origin, sizeof(fx->fx_origin), "%s", origin);
		snprintf(fx->fx_reason, sizeof(fx->fx_reason), "%s", props);
		fx->fx_t_ns = t_ns;
	}
	snprintf(t->tr_sample_id, sizeof(t->tr_sample_id), "%s", id);
	(void)core_trial_fsm(c, CORE_TE_SAMPLE_READY, t_ns);
}

void
core_trial_use_pending(struct core *c)
{
	char	id[65];
	int64_t	t_ns = c->co_complete_ns;

	snprintf(id, sizeof(id), "%s", c->co_pending_sample);
	c->co_pending_sample[0] = '\0';
	/*
	 * A free-running rig's force samples reach the core as they come,
	 * ahead of its 10 Hz states: the trial starts at the newest of
	 * them, so that every sample it counts as expected it also records.
	 */
	if (c->co_rig_hardware && c->co_last_force_t_ns > t_ns)
		t_ns = c->co_last_force_t_ns;
	trial_take_sample(c, id, "operator", c->co_pending_props, t_ns);
}

void
core_trial_on_sample(struct core *c, const struct core_status_ev *ev)
{
	struct core_trial	*t = &c->co_trial;
	char			 props[96];

	/* A hardware rig's samples are the operator's to confirm. */
	if (c->co_rig_hardware)
		return;
	if (t->tr_state != CORE_T_LOADING || ev->se_last_cmd_id <
	    t->tr_sample_cmd || ev->se_sample_id[0] == '\0' ||
	    strcmp(ev->se_sample_id, t->tr_prev_sample) == 0)
		return;
	snprintf(t->tr_prev_sample, sizeof(t->tr_prev_sample), "%s",
	    ev->se_sample_id);
	if (ev->se_sample_known) {
		/* (1): this sample was used before; never again. */
		core_event(c, ev->se_t_ns, VOCAB_EV_SAMPLE_REFUSED,
		    ev->se_sample_id);
		core_log(c, 0, "trial %d: sample %s was used before, asking for "
		    "another", t->tr_seq + 1, ev->se_sample_id);
		(void)core_trial_fsm(c, CORE_TE_SAMPLE_USED, ev->se_t_ns);
		return;
	}
	snprintf(props, sizeof(props), "{\"loaded_t_ns\":%" PRId64 "}",
	    ev->se_t_ns);
	trial_take_sample(c, ev->se_sample_id, "simulator", props, ev->se_t_ns);
}

/*
 * Rig time the head move should take at most: its distance over its
 * speed, half as long again, and a second (a stuck segment never ends).
 */
static int64_t
trial_move_budget_ns(const struct core_trial *t)
{
	struct plan_move	mv;
	double			d;

	if (t->tr_state == CORE_T_RETRACT) {
		d = t->tr_plan.ps_depth_mm + INTERLOCK_MARGIN_MM;
		return (int64_t)(1.5e9 * d / (t->tr_retract_mm_s > 0 ?
		    t->tr_retract_mm_s : CORE_RETRACT_MM_S)) + 1000000000;
	}
	if (plan_move(&t->tr_plan, t->tr_done, &mv) == -1)
		return INT64_MAX / 2;
	d = t->tr_plan.ps_method == PLAN_DIRECT ? mv.pm_target_mm :
	    t->tr_plan.ps_stroke_mm;
	return (int64_t)(1.5e9 * d / mv.pm_speed_mm_s) + 1000000000;
}

int
core_trial_preflight(const struct core *c, char *why, size_t whylen)
{
	const struct core_trial	*t = &c->co_trial;
	double			 tare;
	int64_t			 want;
	int			 s;

	tare = t->tr_tare_n > 0 ? t->tr_tare_sum / (double)t->tr_tare_n : NAN;
	want = CORE_TARE_NS / 1000000 * 9 / 10;
	if (c->co_rig_alive == 0 || !c->co_rig_seen)
		snprintf(why, whylen, "rig not alive");
	else if (t->tr_tare_n < want)
		snprintf(why, whylen, "rig not streaming: %lld force samples in "
		    "the %lld ms tare, %lld expected", (long long)t->tr_tare_n,
		    (long long)(CORE_TARE_NS / 1000000), (long long)want);
	else if (!isfinite(tare) || fabs(tare) > CORE_TARE_MAX_N)
		snprintf(why, whylen, "sensor not tared: baseline %.3f N at rest "
		    "(at most %.1f N)", tare, CORE_TARE_MAX_N);
	else if (t->tr_sample_id[0] == '\0')
		snprintf(why, whylen, "no confirmed sample");
	else if (c->co_latched)
		snprintf(why, whylen, "a safety stop is latched");
	else if (c->co_free_mb >= 0 && c->co_free_mb < c->co_cfg.cf_min_free_mb)
		snprintf(why, whylen, "not enough free disk beside the database: "
		    "%.0f MiB, %.0f MiB needed", c->co_free_mb,
		    c->co_cfg.cf_min_free_mb);
	else {
		if (core_inside(c, &s)) {
			snprintf(why, whylen, "probe not at the surface: "
			    "segment %d at %.2f mm", s, c->co_pos_mm[s]);
			return -1;
		}
		why[0] = '\0';
		return 0;
	}
	return -1;
}

void
core_trial_fault(struct core *c, int64_t t_ns, const char *reason)
{
	struct core_trial	*t = &c->co_trial;

	if (!CORE_T_IS_ACTIVE(t->tr_state))
		return;
	snprintf(t->tr_reason, sizeof(t->tr_reason), "%s", reason);
	t->tr_pause_campaign = 1;
	(void)core_trial_fsm(c, CORE_TE_FAULT, t_ns);
}

/* The tare's time is up at rig time t_ns: check, then insert or wait. */
static void
trial_tare_end(struct core *c, int64_t t_ns)
{
	struct core_trial	*t = &c->co_trial;

	if (t->tr_state != CORE_T_TARE || t_ns < t->tr_tare_t0_ns + CORE_TARE_NS)
		return;
	if (core_trial_preflight(c, t->tr_preflight, sizeof(t->tr_preflight)) ==
	    0)
		(void)core_trial_fsm(c, CORE_TE_TARE_DONE, t_ns);
	else
		(void)core_trial_fsm(c, CORE_TE_PREFLIGHT_FAIL, t_ns);
}

/*
 * Time: rig time, for the timers, when it advanced; monotonic time, for
 * the pre-flight retry, on every turn.
 */
void
core_trial_tick(struct core *c, int advanced)
{
	struct core_trial	*t = &c->co_trial;
	int64_t			 t_ns = c->co_complete_ns;
	char			 why[160];

	if (!advanced && t->tr_state != CORE_T_PREFLIGHT)
		return;
	switch (t->tr_state) {
	case CORE_T_LOADING:
		if (c->co_rig_hardware && c->co_pending_sample[0] != '\0' &&
		    c->co_force_flowing)
			core_trial_use_pending(c);
		break;
	case CORE_T_INSERT:
	case CORE_T_RETRACT:
		/* (a retraction done, its data awaited, is not a move) */
		if (t->tr_end_wait_ns == 0 &&
		    t_ns - t->tr_move_start_ns > trial_move_budget_ns(t)) {
			snprintf(why, sizeof(why), "a segment did not complete "
			    "its move in %.1f s (stuck?)", (double)(t_ns -
			    t->tr_move_start_ns) * 1e-9);
			core_trial_fault(c, t_ns, why);
		}
		break;
	case CORE_T_TARE:
		trial_tare_end(c, t_ns);
		break;
	case CORE_T_PREFLIGHT:
		if (c->co_mono_ns - t->tr_preflight_mono_ns <
		    CORE_PREFLIGHT_RETRY_NS)
			break;
		t->tr_preflight_mono_ns = c->co_mono_ns;
		/* Everything but the tare, which is measured again. */
		t->tr_tare_n = CORE_TARE_NS;
		t->tr_tare_sum = 0;
		if (core_trial_preflight(c, why, sizeof(why)) == -1) {
			t->tr_tare_n = 0;
			if (strcmp(why, t->tr_preflight) != 0) {
				snprintf(t->tr_preflight, sizeof(t->tr_preflight),
				    "%s", why);
				core_event(c, t_ns, VOCAB_EV_PREFLIGHT_FAILED,
				    why);
			}
			break;
		}
		(void)core_trial_fsm(c, CORE_TE_PREFLIGHT_OK, t_ns);
		break;
	case CORE_T_HOLD:
		if (t_ns >= t->tr_t_hold_ns + (int64_t)llround(t->tr_hold_s *
		    1e9))
			(void)core_trial_fsm(c, CORE_TE_HOLD_DONE, t_ns);
		break;
	default:
		break;
	}
}
