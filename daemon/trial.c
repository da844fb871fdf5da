/*
 * trial.c -- run one trial: the state machine drawn in trial.h, the
 * recording of what the rig sends while it runs, and its analysis at the
 * end.
 *
 * Owns struct trial.  Borrows the daemon context for the rig (commands) and
 * the store (records).  Runs on the main loop's thread only.  Invariants:
 * (1) A trial never uses a sample the store has seen before: the sample is
 *     inserted into `samples` before the trial starts on it, and a refused
 *     insert (the id exists) asks the rig for another (SAMPLE_USED).
 * (2) Every force sample from the tare to the end of the retraction is
 *     recorded, in sequence order, with its source and receive time.  A
 *     sample that is not plausible (NaN, a duplicate) is refused and noted;
 *     a gap or time running backwards is noted: each is an event and a
 *     flag of the trial, never silent.  At the end the trial gets a
 *     completeness verdict (expected against recorded, gaps listed) and a
 *     SHA-256 over its recorded data (see storage/README.md).
 * (3) In INSERT at most two moves are queued on the rig ahead of the one
 *     running, so the rig chains them without a pause and a stop-all never
 *     has much to cancel.
 */
#include <sys/statvfs.h>

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <dds/dds.h>
#include <jansson.h>

#include "analysis.h"
#include "log.h"
#include "probed.h"
#include "rig.h"
#include "runner.h"
#include "store.h"
#include "trial.h"

#define TRIAL_LOOKAHEAD	2	/* see (3) */

const char *const trial_state_names[TRIAL_S_N] = {
	"idle", "loading", "tare", "insert", "hold", "retract", "done"
};

const char *const trial_event_names[TRIAL_EV_N] = {
	"start", "sample_ready", "sample_used", "tare_done", "move_done",
	"insert_done", "hold_done", "retract_done", "abort", "fault", "safety"
};

enum trial_action {
	TRIAL_A_LOAD = 0,
	TRIAL_A_TARE,
	TRIAL_A_INSERT,
	TRIAL_A_NEXT_MOVE,
	TRIAL_A_HOLD,
	TRIAL_A_RETRACT,
	TRIAL_A_FINISH,
	TRIAL_A_ABORT,
	TRIAL_A_FAULT,
	TRIAL_A_SAFETY,
	TRIAL_A_ABORT_IDLE,
	TRIAL_A_N
};

#define M(s)		(1u << (s))
#define TRIAL_S_ACTIVE	(M(TRIAL_S_LOADING) | M(TRIAL_S_TARE) | \
			 M(TRIAL_S_INSERT) | M(TRIAL_S_HOLD) | M(TRIAL_S_RETRACT))
#define TRIAL_STAY	TRIAL_S_N	/* next state: the action decides */

static const struct trial_transition {
	unsigned int		from;	/* mask of TRIAL_S_* */
	enum trial_event	event;
	enum trial_action	action;
	enum trial_state	to;
} trial_fsm_tbl[] = {
	/* current state	event			action			next state */
	{ M(TRIAL_S_IDLE),	TRIAL_EV_START,		TRIAL_A_LOAD,		TRIAL_S_LOADING },
	{ M(TRIAL_S_LOADING),	TRIAL_EV_SAMPLE_USED,	TRIAL_A_LOAD,		TRIAL_S_LOADING },
	{ M(TRIAL_S_LOADING),	TRIAL_EV_SAMPLE_READY,	TRIAL_A_TARE,		TRIAL_S_TARE },
	{ M(TRIAL_S_TARE),	TRIAL_EV_TARE_DONE,	TRIAL_A_INSERT,		TRIAL_S_INSERT },
	{ M(TRIAL_S_INSERT),	TRIAL_EV_MOVE_DONE,	TRIAL_A_NEXT_MOVE,	TRIAL_S_INSERT },
	{ M(TRIAL_S_INSERT),	TRIAL_EV_INSERT_DONE,	TRIAL_A_HOLD,		TRIAL_S_HOLD },
	{ M(TRIAL_S_HOLD),	TRIAL_EV_HOLD_DONE,	TRIAL_A_RETRACT,	TRIAL_S_RETRACT },
	{ M(TRIAL_S_RETRACT),	TRIAL_EV_RETRACT_DONE,	TRIAL_A_FINISH,		TRIAL_S_DONE },
	{ M(TRIAL_S_LOADING),	TRIAL_EV_ABORT,		TRIAL_A_ABORT_IDLE,	TRIAL_S_DONE },
	{ M(TRIAL_S_TARE) | M(TRIAL_S_INSERT) | M(TRIAL_S_HOLD),
				TRIAL_EV_ABORT,		TRIAL_A_ABORT,		TRIAL_S_RETRACT },
	{ M(TRIAL_S_TARE) | M(TRIAL_S_INSERT) | M(TRIAL_S_HOLD),
				TRIAL_EV_SAFETY,	TRIAL_A_SAFETY,		TRIAL_S_RETRACT },
	{ TRIAL_S_ACTIVE,	TRIAL_EV_FAULT,		TRIAL_A_FAULT,		TRIAL_S_DONE },
	{ 0,			0,			0,			0 }	/* end */
};

/* --- helpers ----------------------------------------------------------------- */

static int	trial_series_reserve(struct trial_series *, size_t);

static int
trial_series_add(struct trial_series *s, int64_t t_ns, double v)
{
	if (s->ts_n == s->ts_cap &&
	    trial_series_reserve(s, s->ts_cap ? s->ts_cap * 2 : 4096) == -1)
		return -1;
	s->ts_t_ns[s->ts_n] = t_ns;
	s->ts_v[s->ts_n] = v;
	s->ts_n++;
	return 0;
}

/* Make room for n values at once (the trial's expected length). */
static int
trial_series_reserve(struct trial_series *s, size_t n)
{
	int64_t	*t;
	double	*x;

	if (n <= s->ts_cap)
		return 0;
	if (n > ((size_t)1 << 26))
		return -1;	/* 64 M values: not a trial of this rig */
	if ((t = realloc(s->ts_t_ns, n * sizeof(*t))) == NULL)
		return -1;
	s->ts_t_ns = t;
	if ((x = realloc(s->ts_v, n * sizeof(*x))) == NULL)
		return -1;
	s->ts_v = x;
	s->ts_cap = n;
	return 0;
}

static void
trial_series_free(struct trial_series *s)
{
	free(s->ts_t_ns);
	free(s->ts_v);
	memset(s, 0, sizeof(*s));
}

void
trial_reset(struct trial *t)
{
	free(t->tr_cmd);
	trial_series_free(&t->tr_force);
	trial_series_free(&t->tr_probe);
	trial_series_free(&t->tr_x53);
	sha256_free(&t->tr_sha_force);
	sha256_free(&t->tr_sha_disp);
	memset(t, 0, sizeof(*t));
	t->tr_state = TRIAL_S_IDLE;
}

/* A write failed: remember SQLite's words for loop_store_failed(). */
static void
trial_store_failed(struct probed *pd)
{
	if (!pd->pd_store_failed)
		snprintf(pd->pd_store_errmsg, sizeof(pd->pd_store_errmsg), "%s",
		    store_errmsg(pd->pd_store));
	pd->pd_store_failed = 1;
}

/* Open the write transaction the main loop commits (lazily). */
static int
trial_tx(struct probed *pd)
{
	if (store_begin(pd->pd_store) == -1) {
		log_warnx("trial: begin: %s", store_errmsg(pd->pd_store));
		trial_store_failed(pd);
		return -1;
	}
	pd->pd_dirty = 1;
	return 0;
}

static void
trial_event(struct probed *pd, struct trial *t, int64_t t_ns,
    const char *kind, const char *detail)
{
	if (trial_tx(pd) == -1 ||
	    store_event(pd->pd_store, t->tr_row.st_campaign_id, t->tr_row.st_id,
	    t_ns, kind, detail) == -1)
		log_warnx("trial %" PRId64 ": record event %s: %s",
		    t->tr_row.st_id, kind, store_errmsg(pd->pd_store));
}

static void
trial_phase(struct probed *pd, struct trial *t, const char *phase,
    int64_t t_ns)
{
	if (trial_tx(pd) == -1 ||
	    store_trial_phase(pd->pd_store, t->tr_row.st_id, phase, t_ns) == -1)
		log_warnx("trial %" PRId64 ": record phase %s: %s",
		    t->tr_row.st_id, phase, store_errmsg(pd->pd_store));
	trial_event(pd, t, t_ns, "phase", phase);
}

/*
 * Has move i completed, given each segment's last completed command and
 * position?  A move the rig counts as done but whose segment is not at
 * its target was stopped short (a rig-side stop): *short_seg says which.
 * @retval 1 completed, 0 not yet, -1 stopped short
 */
static int
trial_move_completed(const struct trial *t, int i, const uint64_t done[4],
    const double pos_mm[4], int *short_seg)
{
	struct plan_move	mv;
	int			s;

	if (plan_move(&t->tr_plan, i, &mv) == -1)
		return 0;
	for (s = 0; s < PLAN_NSEG; s++) {
		if (mv.pm_seg != PLAN_ALL && mv.pm_seg != s)
			continue;
		if (done[s] < t->tr_cmd[i])
			return 0;
	}
	for (s = 0; s < PLAN_NSEG; s++) {
		if (mv.pm_seg != PLAN_ALL && mv.pm_seg != s)
			continue;
		if (fabs(pos_mm[s] - mv.pm_target_mm) > TRIAL_AT_TARGET_MM) {
			*short_seg = s;
			return -1;
		}
	}
	return 1;
}

/* Queue moves up to the look-ahead, see (3). */
static int
trial_send_moves(struct probed *pd, struct trial *t)
{
	struct plan_move	mv;
	uint64_t		after, id;
	char			why[160];
	int			s;

	while (t->tr_sent < t->tr_nmoves &&
	    t->tr_sent - t->tr_done < TRIAL_LOOKAHEAD + 1) {
		if (plan_move(&t->tr_plan, t->tr_sent, &mv) == -1)
			return -1;
		if (interlock_move_ok(&t->tr_il, t->tr_cmd_mm, mv.pm_seg,
		    mv.pm_target_mm, why, sizeof(why)) == -1) {
			snprintf(t->tr_reason, sizeof(t->tr_reason),
			    "interlock: %.140s", why);
			trial_event(pd, t, pd->pd_complete_ns, "interlock", why);
			return -1;
		}
		for (s = 0; s < 4; s++)
			if (mv.pm_seg == PLAN_ALL || mv.pm_seg == s)
				t->tr_cmd_mm[s] = mv.pm_target_mm;
		after = t->tr_sent > 0 ? t->tr_cmd[t->tr_sent - 1] : 0;
		id = rig_move(pd->pd_rig, mv.pm_seg, mv.pm_target_mm,
		    mv.pm_speed_mm_s, after);
		if (id == 0)
			return -1;
		t->tr_cmd[t->tr_sent++] = id;
	}
	return 0;
}

/* --- actions -------------------------------------------------------------------- */

static int
trial_act_load(struct probed *pd, struct trial *t, int64_t t_ns)
{
	(void)t_ns;
	snprintf(t->tr_prev_sample, sizeof(t->tr_prev_sample), "%s",
	    pd->pd_sample_id);
	if ((t->tr_sample_cmd = rig_new_sample(pd->pd_rig)) == 0)
		return -1;
	return 0;
}

static int
trial_act_tare(struct probed *pd, struct trial *t, int64_t t_ns)
{
	if (trial_tx(pd) == -1 ||
	    store_trial_start(pd->pd_store, t->tr_row.st_id, rig_id(pd->pd_rig),
	    t->tr_sample_id, t_ns) == -1) {
		log_warnx("trial %" PRId64 ": start: %s", t->tr_row.st_id,
		    store_errmsg(pd->pd_store));
		return -1;
	}
	t->tr_t_start_ns = t_ns;
	t->tr_recording = 1;
	pd->pd_trial_wall = dds_time();
	t->tr_tare_sum = 0;
	t->tr_tare_n = 0;
	log_info("trial %" PRId64 " (%d of campaign %" PRId64 "): %s at %g "
	    "mm/s on sample %s", t->tr_row.st_id, t->tr_row.st_seq + 1,
	    t->tr_row.st_campaign_id, t->tr_row.st_method,
	    t->tr_row.st_speed_mm_s, t->tr_sample_id);
	trial_event(pd, t, t_ns, "trial_start", t->tr_sample_id);
	return 0;
}

static int
trial_act_insert(struct probed *pd, struct trial *t, int64_t t_ns)
{
	t->tr_tare_n_value = t->tr_tare_n > 0 ?
	    t->tr_tare_sum / (double)t->tr_tare_n : 0;
	if (trial_tx(pd) == -1 || store_trial_tare(pd->pd_store,
	    t->tr_row.st_id, t->tr_tare_n_value) == -1)
		return -1;
	t->tr_t_insert_ns = t_ns;
	trial_phase(pd, t, "insert", t_ns);
	/* The probe is at the surface when the insertion begins. */
	if (trial_series_add(&t->tr_probe, t_ns, 0.0) == -1)
		return -1;
	t->tr_move_start_ns = t_ns;
	return trial_send_moves(pd, t);
}

static int
trial_act_next_move(struct probed *pd, struct trial *t, int64_t t_ns)
{
	t->tr_move_start_ns = t_ns;
	return trial_send_moves(pd, t);
}

static int
trial_act_hold(struct probed *pd, struct trial *t, int64_t t_ns)
{
	t->tr_t_hold_ns = t_ns;
	trial_phase(pd, t, "hold", t_ns);
	return 0;
}

static int
trial_act_retract(struct probed *pd, struct trial *t, int64_t t_ns)
{
	int	s;

	t->tr_t_retract_ns = t_ns;
	trial_phase(pd, t, "retract", t_ns);
	/* Outward, from wherever the segments are: always allowed. */
	t->tr_retract_cmd = rig_move(pd->pd_rig, PLAN_ALL, 0.0,
	    TRIAL_RETRACT_MM_S, 0);
	for (s = 0; s < 4; s++)
		t->tr_cmd_mm[s] = 0;
	t->tr_move_start_ns = t_ns;
	return t->tr_retract_cmd == 0 ? -1 : 0;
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
trial_verdict(struct trial *t, struct store_trial_result *res)
{
	struct sha256	 all;
	char		 hf[65], hd[65];
	size_t		 n = 0;
	int		 i;

	if (t->tr_t_end_ns > t->tr_t_start_ns)
		res->tr_expected = (t->tr_t_end_ns - t->tr_t_start_ns) /
		    (1000000000 / 1000);
	if (res->tr_expected > t->tr_nforce)
		t->tr_flags |= TRIAL_F_INCOMPLETE;
	res->tr_complete = res->tr_expected > 0 &&
	    t->tr_nforce >= res->tr_expected && t->tr_ngaps == 0;
	n += (size_t)snprintf(res->tr_gaps, sizeof(res->tr_gaps), "[");
	for (i = 0; i < t->tr_ngaps && n < sizeof(res->tr_gaps); i++)
		n += (size_t)snprintf(res->tr_gaps + n, sizeof(res->tr_gaps) -
		    n, "%s[%llu,%llu]", i ? "," : "",
		    (unsigned long long)t->tr_gap[i][0],
		    (unsigned long long)t->tr_gap[i][1]);
	if (n < sizeof(res->tr_gaps))
		snprintf(res->tr_gaps + n, sizeof(res->tr_gaps) - n, "]");
	/* The digest: SHA-256 of the force digest's hex then the fields'. */
	sha256_hex(&t->tr_sha_force, hf);
	sha256_hex(&t->tr_sha_disp, hd);
	sha256_init(&all);
	sha256_update(&all, hf, 64);
	sha256_update(&all, hd, 64);
	sha256_hex(&all, res->tr_sha256);
	trial_flags_text(t->tr_flags, res->tr_flags, sizeof(res->tr_flags));
}

/* Analyse what was recorded, see analysis.h. */
static void
trial_analyse(struct trial *t, struct store_trial_result *res)
{
	struct analysis_input	in;
	struct analysis_result	ar;

	memset(res, 0, sizeof(*res));
	res->tr_n_force = t->tr_nforce;
	res->tr_peak_force_n = res->tr_work_mj = NAN;
	res->tr_x53_peak_mm = res->tr_x53_relax_mm = NAN;
	res->tr_x53_plateau_mm = NAN;
	res->tr_cut_start_ns = res->tr_relax_start_ns = -1;
	memset(&in, 0, sizeof(in));
	in.ai_force_t_ns = t->tr_force.ts_t_ns;
	in.ai_force_n = t->tr_force.ts_v;
	in.ai_nforce = t->tr_force.ts_n;
	in.ai_probe_t_ns = t->tr_probe.ts_t_ns;
	in.ai_probe_mm = t->tr_probe.ts_v;
	in.ai_nprobe = t->tr_probe.ts_n;
	in.ai_disp_t_ns = t->tr_x53.ts_t_ns;
	in.ai_x53_mm = t->tr_x53.ts_v;
	in.ai_ndisp = t->tr_x53.ts_n;
	in.ai_insert_start_ns = t->tr_t_insert_ns;
	in.ai_insert_end_ns = t->tr_t_hold_ns;
	in.ai_hold_end_ns = t->tr_t_retract_ns;
	trial_verdict(t, res);
	if (analysis_trial(&in, &ar) == -1)
		return;
	res->tr_peak_force_n = ar.ar_peak_force_n;
	res->tr_work_mj = ar.ar_work_mj;
	res->tr_x53_peak_mm = ar.ar_x53_peak_mm;
	res->tr_x53_relax_mm = ar.ar_x53_relax_mm;
	res->tr_x53_plateau_mm = ar.ar_x53_plateau_mm;
	res->tr_cut_start_ns = ar.ar_deform_end_ns;
	res->tr_relax_start_ns = ar.ar_cut_end_ns;
}

static int
trial_act_finish(struct probed *pd, struct trial *t, int64_t t_ns)
{
	struct store_trial_result	res;
	const char			*status;
	char				 detail[64];

	status = t->tr_end_status[0] != '\0' ? t->tr_end_status : "completed";
	trial_flush(pd, t);
	t->tr_t_end_ns = t_ns;
	t->tr_recording = 0;
	trial_analyse(t, &res);
	if (!res.tr_complete && strcmp(status, "completed") == 0)
		trial_event(pd, t, t_ns, "incomplete", res.tr_gaps);
	if (t->tr_reason[0] == '\0' && strcmp(status, "completed") == 0)
		snprintf(t->tr_reason, sizeof(t->tr_reason), "every phase done: "
		    "tare, insertion to %.1f mm, %.0f s hold, retraction",
		    t->tr_row.st_depth_mm, t->tr_row.st_hold_s);
	if (trial_tx(pd) == -1 || store_trial_finish(pd->pd_store,
	    t->tr_row.st_id, status, t->tr_reason[0] ? t->tr_reason : NULL,
	    t_ns, &res) == -1) {
		log_warnx("trial %" PRId64 ": finish: %s", t->tr_row.st_id,
		    store_errmsg(pd->pd_store));
		return -1;
	}
	if (res.tr_cut_start_ns >= 0)
		trial_event(pd, t, res.tr_cut_start_ns, "phase_detected",
		    "cutting");
	if (res.tr_relax_start_ns >= 0)
		trial_event(pd, t, res.tr_relax_start_ns, "phase_detected",
		    "relaxation");
	snprintf(detail, sizeof(detail), "%s", status);
	trial_event(pd, t, t_ns, "trial_end", detail);
	if (status != t->tr_end_status)
		snprintf(t->tr_end_status, sizeof(t->tr_end_status), "%s",
		    status);
	log_info("trial %" PRId64 ": %s, %" PRId64 " force samples, peak %.3f N,"
	    " work %.2f mJ", t->tr_row.st_id, status, t->tr_nforce,
	    res.tr_peak_force_n, res.tr_work_mj);
	return 0;
}

static int
trial_act_abort(struct probed *pd, struct trial *t, int64_t t_ns)
{
	snprintf(t->tr_end_status, sizeof(t->tr_end_status), "aborted");
	if (rig_stop_all(pd->pd_rig) == 0)
		return -1;
	return trial_act_retract(pd, t, t_ns);
}

/* Aborted while waiting for its sample: nothing moved; stop and end now. */
static int
trial_act_abort_idle(struct probed *pd, struct trial *t, int64_t t_ns)
{
	snprintf(t->tr_end_status, sizeof(t->tr_end_status), "aborted");
	(void)rig_stop_all(pd->pd_rig);
	return trial_act_finish(pd, t, t_ns);
}

static int
trial_act_fault(struct probed *pd, struct trial *t, int64_t t_ns)
{
	(void)rig_stop_all(pd->pd_rig);
	if (strcmp(t->tr_end_status, "aborted_safety") != 0)
		snprintf(t->tr_end_status, sizeof(t->tr_end_status), "faulted");
	if (t->tr_reason[0] == '\0')
		snprintf(t->tr_reason, sizeof(t->tr_reason), "fault");
	trial_event(pd, t, t_ns, "fault", t->tr_reason);
	return trial_act_finish(pd, t, t_ns);
}

static int
trial_act_safety(struct probed *pd, struct trial *t, int64_t t_ns)
{
	/*
	 * Latch (and pause, in the store) before anything else can fail;
	 * then stop, within this control period; then retract.
	 */
	snprintf(t->tr_end_status, sizeof(t->tr_end_status), "aborted_safety");
	t->tr_pause_campaign = 1;
	runner_latch(pd, t->tr_row.st_id, t->tr_reason);
	trial_event(pd, t, t_ns, "safety_stop", t->tr_reason);
	if (rig_stop_all(pd->pd_rig) == 0)
		return -1;
	return trial_act_retract(pd, t, t_ns);
}

static int (*const trial_actions[TRIAL_A_N])(struct probed *, struct trial *,
    int64_t) = {
	[TRIAL_A_LOAD] = trial_act_load,
	[TRIAL_A_TARE] = trial_act_tare,
	[TRIAL_A_INSERT] = trial_act_insert,
	[TRIAL_A_NEXT_MOVE] = trial_act_next_move,
	[TRIAL_A_HOLD] = trial_act_hold,
	[TRIAL_A_RETRACT] = trial_act_retract,
	[TRIAL_A_FINISH] = trial_act_finish,
	[TRIAL_A_ABORT] = trial_act_abort,
	[TRIAL_A_FAULT] = trial_act_fault,
	[TRIAL_A_SAFETY] = trial_act_safety,
	[TRIAL_A_ABORT_IDLE] = trial_act_abort_idle,
};

int
trial_fsm(struct probed *pd, struct trial *t, enum trial_event ev,
    int64_t t_ns)
{
	const struct trial_transition	*tt;
	enum trial_state		 from = t->tr_state;

	for (tt = trial_fsm_tbl; tt->from != 0; tt++)
		if ((tt->from & M(from)) && tt->event == ev)
			break;
	if (tt->from == 0) {
		log_warnx("trial %" PRId64 ": unexpected event %s in state %s",
		    t->tr_row.st_id, trial_event_names[ev],
		    trial_state_names[from]);
		if (ev == TRIAL_EV_FAULT || !(M(from) & TRIAL_S_ACTIVE))
			return -1;
		snprintf(t->tr_reason, sizeof(t->tr_reason),
		    "unexpected event %s in state %s", trial_event_names[ev],
		    trial_state_names[from]);
		return trial_fsm(pd, t, TRIAL_EV_FAULT, t_ns);
	}
	if (tt->to != TRIAL_STAY)
		t->tr_state = tt->to;
	if (t->tr_state != TRIAL_S_TARE)
		t->tr_preflight[0] = '\0';	/* it gates the tare only */
	t->tr_transitions++;
	log_debug("trial %" PRId64 ": %s --%s--> %s", t->tr_row.st_id,
	    trial_state_names[from], trial_event_names[ev],
	    trial_state_names[t->tr_state]);
	if (trial_actions[tt->action](pd, t, t_ns) == -1) {
		if (ev == TRIAL_EV_FAULT)
			return -1;
		if (t->tr_reason[0] == '\0')
			snprintf(t->tr_reason, sizeof(t->tr_reason), "action "
			    "for %s failed", trial_event_names[ev]);
		(void)trial_fsm(pd, t, TRIAL_EV_FAULT, t_ns);
		return -1;
	}
	return 0;
}

int
trial_start(struct probed *pd, struct trial *t, const struct store_trial *row)
{
	trial_reset(t);
	t->tr_row = *row;
	t->tr_plan.ps_method = strcmp(row->st_method, "direct") == 0 ?
	    PLAN_DIRECT : PLAN_RECIPROCAL;
	t->tr_plan.ps_speed_mm_s = row->st_speed_mm_s;
	t->tr_plan.ps_stroke_mm = row->st_stroke_mm;
	t->tr_plan.ps_depth_mm = row->st_depth_mm;
	/* Never from stale setpoints: start from the measured positions. */
	memcpy(t->tr_cmd_mm, pd->pd_pos_mm, sizeof(t->tr_cmd_mm));
	t->tr_il.il_force_limit_n = pd->pd_cfg.pc_force_limit_n;
	t->tr_il.il_depth_mm = row->st_depth_mm;
	t->tr_il.il_stroke_mm = t->tr_plan.ps_method == PLAN_RECIPROCAL ?
	    row->st_stroke_mm : 0;
	sha256_init(&t->tr_sha_force);
	sha256_init(&t->tr_sha_disp);
	(void)trial_series_reserve(&t->tr_force, (size_t)((plan_duration_s(
	    &t->tr_plan) + row->st_hold_s + 1) * 1000));
	if ((t->tr_nmoves = plan_count(&t->tr_plan)) <= 0 ||
	    (t->tr_cmd = calloc((size_t)t->tr_nmoves, sizeof(*t->tr_cmd))) ==
	    NULL) {
		log_warnx("trial %" PRId64 ": invalid plan", row->st_id);
		return -1;
	}
	/* From here the state machine answers for the trial, faults included. */
	(void)trial_fsm(pd, t, TRIAL_EV_START, pd->pd_complete_ns);
	return 0;
}

/* --- what the rig sends ---------------------------------------------------------- */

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

	memcpy(&v, &d, sizeof(v));
	trial_hash_u64(h, v);
}

/* Note an implausible sample, see (2); events are capped per kind. */
static void
trial_note(struct probed *pd, struct trial *t, enum interlock_sample k,
    uint64_t seq, int64_t t_ns, double force_n)
{
	static const unsigned int flag[INTERLOCK_S_N] = {
		0, TRIAL_F_NAN, TRIAL_F_DUPLICATE, TRIAL_F_GAP,
		TRIAL_F_BACKWARDS
	};
	char	detail[160];

	t->tr_flags |= flag[k];
	if (t->tr_nevents[k]++ >= 20)
		return;
	snprintf(detail, sizeof(detail), "seq %llu at %lld ns (last seq %llu "
	    "at %lld ns), force %g N%s", (unsigned long long)seq,
	    (long long)t_ns, (unsigned long long)t->tr_last_seq,
	    (long long)t->tr_last_t_ns, force_n, t->tr_nevents[k] == 20 ?
	    "; further ones not listed" : "");
	trial_event(pd, t, t_ns, interlock_sample_names[k], detail);
	log_warnx("trial %" PRId64 ": %s: %s", t->tr_row.st_id,
	    interlock_sample_names[k], detail);
}

static void
trial_add_gap(struct trial *t, uint64_t first, uint64_t last)
{
	t->tr_missing += last - first + 1;
	if (t->tr_ngaps < TRIAL_MAX_GAPS) {
		t->tr_gap[t->tr_ngaps][0] = first;
		t->tr_gap[t->tr_ngaps][1] = last;
		t->tr_ngaps++;
	}
}

void
trial_flush(struct probed *pd, struct trial *t)
{
	int	n;

	if (t->tr_nrows == 0)
		return;
	if (trial_tx(pd) == -1 || (n = store_force_rows(pd->pd_store,
	    t->tr_row.st_id, t->tr_rows_src, t->tr_rows, t->tr_nrows)) == -1) {
		log_warnx("trial %" PRId64 ": record %zu force samples: %s",
		    t->tr_row.st_id, t->tr_nrows, store_errmsg(pd->pd_store));
		trial_store_failed(pd);
	} else if ((size_t)n != t->tr_nrows) {
		/* (2): seqs the store holds already; never two rows of one. */
		t->tr_flags |= TRIAL_F_DUPLICATE;
		log_warnx("trial %" PRId64 ": %zu force samples were recorded "
		    "already", t->tr_row.st_id, t->tr_nrows - (size_t)n);
	}
	t->tr_nrows = 0;
}

void
trial_on_force(struct probed *pd, struct trial *t, uint64_t seq, int64_t t_ns,
    double force_n, int64_t rx_ns, int64_t source_id)
{
	enum interlock_sample	k;
	int			first = t->tr_nforce == 0 && t->tr_ngaps == 0 &&
				    t->tr_nevents[INTERLOCK_S_NAN] == 0;
	double			tared;

	if (!t->tr_recording || (first && t_ns <= t->tr_t_start_ns))
		return;
	k = interlock_classify(first, t->tr_last_seq, t->tr_last_t_ns, seq,
	    t_ns, force_n);
	if (k == INTERLOCK_S_DUPLICATE) {
		trial_note(pd, t, k, seq, t_ns, force_n);
		return;
	}
	if (k == INTERLOCK_S_GAP) {
		trial_note(pd, t, k, seq, t_ns, force_n);
		trial_add_gap(t, t->tr_last_seq + 1, seq - 1);
	}
	if (k == INTERLOCK_S_BACKWARDS) {
		trial_note(pd, t, k, seq, t_ns, force_n);
		if (seq != t->tr_last_seq + 1 && !first)
			trial_add_gap(t, t->tr_last_seq + 1, seq - 1);
	}
	if (k == INTERLOCK_S_NAN) {
		/* Refused, so it is missing from the series: a gap of one. */
		trial_note(pd, t, k, seq, t_ns, force_n);
		if (first || seq > t->tr_last_seq) {
			if (!first && seq > t->tr_last_seq + 1)
				trial_add_gap(t, t->tr_last_seq + 1, seq - 1);
			trial_add_gap(t, seq, seq);
			t->tr_last_seq = seq;
			t->tr_last_t_ns = t_ns;
		}
		/* A sensor that reads nothing blinds the force interlock. */
		if (++t->tr_nan_run >= TRIAL_NAN_RUN &&
		    (t->tr_state == TRIAL_S_INSERT ||
		    t->tr_state == TRIAL_S_HOLD)) {
			trial_rig_fault(pd, t, t_ns, "force sensor: no finite "
			    "reading for 10 samples (the force interlock is "
			    "blind)");
		}
		return;
	}
	t->tr_nan_run = 0;
	t->tr_last_seq = seq;
	t->tr_last_t_ns = t_ns;
	if (t->tr_nrows == TRIAL_ROWS || (t->tr_nrows > 0 &&
	    source_id != t->tr_rows_src))
		trial_flush(pd, t);
	t->tr_rows_src = source_id;
	t->tr_rows[t->tr_nrows].fr_seq = seq;
	t->tr_rows[t->tr_nrows].fr_t_ns = t_ns;
	t->tr_rows[t->tr_nrows].fr_force_n = force_n;
	t->tr_rows[t->tr_nrows].fr_rx_ns = rx_ns;
	t->tr_nrows++;
	if (t->tr_nforce == 0)
		t->tr_force_first_seq = seq;
	t->tr_nforce++;
	trial_hash_u64(&t->tr_sha_force, seq);
	trial_hash_u64(&t->tr_sha_force, (uint64_t)t_ns);
	trial_hash_double(&t->tr_sha_force, force_n);
	if (t->tr_state == TRIAL_S_TARE) {
		t->tr_tare_sum += force_n;
		t->tr_tare_n++;
		return;
	}
	if ((t->tr_state == TRIAL_S_INSERT || t->tr_state == TRIAL_S_HOLD) &&
	    t_ns > t->tr_t_insert_ns) {
		tared = force_n - t->tr_tare_n_value;
		(void)trial_series_add(&t->tr_force, t_ns, tared);
		if (interlock_over_force(&t->tr_il, tared)) {
			snprintf(t->tr_reason, sizeof(t->tr_reason),
			    "force %.3f N above the %.3f N limit at %.3f s",
			    tared, t->tr_il.il_force_limit_n, (double)t_ns *
			    1e-9);
			(void)trial_fsm(pd, t, TRIAL_EV_SAFETY, t_ns);
		}
	}
}

void
trial_on_disp(struct probed *pd, struct trial *t, uint64_t seq, int64_t t_ns,
    const double *x_mm, const double *y_mm, int64_t rx_ns, int64_t source_id)
{
	int	i;

	if (!t->tr_recording || t_ns <= t->tr_t_start_ns)
		return;
	if (trial_tx(pd) == -1 || store_displacement(pd->pd_store,
	    t->tr_row.st_id, seq, t_ns, x_mm, y_mm, rx_ns, source_id) == -1) {
		log_warnx("trial %" PRId64 ": record displacement: %s",
		    t->tr_row.st_id, store_errmsg(pd->pd_store));
		trial_store_failed(pd);
		return;
	}
	trial_hash_u64(&t->tr_sha_disp, seq);
	trial_hash_u64(&t->tr_sha_disp, (uint64_t)t_ns);
	for (i = 0; i < 30; i++)
		trial_hash_double(&t->tr_sha_disp, x_mm[i]);
	for (i = 0; i < 30; i++)
		trial_hash_double(&t->tr_sha_disp, y_mm[i]);
	/* [5,3]: axial 5, row 3, row-major [axial][row]. */
	if (t->tr_state == TRIAL_S_INSERT || t->tr_state == TRIAL_S_HOLD)
		(void)trial_series_add(&t->tr_x53, t_ns, x_mm[4 * 6 + 2]);
}

void
trial_on_state(struct probed *pd, struct trial *t, int64_t t_ns,
    const double pos_mm[4], const double vel_mm_s[4],
    const uint64_t completed[4])
{
	int	changed = memcmp(completed, t->tr_state_done,
		    sizeof(t->tr_state_done)) != 0;

	memcpy(t->tr_state_done, completed, sizeof(t->tr_state_done));
	if (!t->tr_recording || t_ns <= t->tr_t_start_ns)
		return;
	/*
	 * States are recorded (and feed the probe advance) at 10 Hz of rig
	 * time and at every completion, however often the rig sends them: on
	 * the 100 ms marks, when a command completed, or 100 ms after the
	 * last one recorded (a rig whose clock is not on the marks).
	 */
	if (!changed && t_ns % TRIAL_STATE_NS != 0 &&
	    t_ns - t->tr_state_rec_ns < TRIAL_STATE_NS)
		goto acks;
	t->tr_state_rec_ns = t_ns;
	if (trial_tx(pd) == -1 || store_segment_state(pd->pd_store,
	    t->tr_row.st_id, t_ns, pos_mm, vel_mm_s) == -1) {
		log_warnx("trial %" PRId64 ": record state: %s",
		    t->tr_row.st_id, store_errmsg(pd->pd_store));
		trial_store_failed(pd);
	}
	if (t->tr_state == TRIAL_S_INSERT || t->tr_state == TRIAL_S_HOLD)
		(void)trial_series_add(&t->tr_probe, t_ns, (pos_mm[0] +
		    pos_mm[1] + pos_mm[2] + pos_mm[3]) / 4);
acks:
	if (t->tr_state == TRIAL_S_INSERT) {
		char	why[128];
		int	n = 0, rc = 0, seg = -1;

		while (t->tr_done < t->tr_sent && (rc = trial_move_completed(t,
		    t->tr_done, completed, pos_mm, &seg)) == 1) {
			t->tr_done++;
			n++;
		}
		if (rc == -1) {
			snprintf(why, sizeof(why), "segment %d stopped at %.3f mm, "
			    "short of its move (a stop by the rig)", seg,
			    pos_mm[seg]);
			trial_rig_fault(pd, t, t_ns, why);
		} else if (t->tr_done == t->tr_nmoves)
			(void)trial_fsm(pd, t, TRIAL_EV_INSERT_DONE, t_ns);
		else if (n > 0)
			(void)trial_fsm(pd, t, TRIAL_EV_MOVE_DONE, t_ns);
	} else if (t->tr_state == TRIAL_S_RETRACT && t->tr_retract_cmd != 0) {
		char	why[128];
		int	s, all = 1, out = 1;

		for (s = 0; s < 4; s++) {
			if (completed[s] < t->tr_retract_cmd)
				all = 0;
			if (fabs(pos_mm[s]) > TRIAL_SURFACE_MM)
				out = 0;
		}
		if (all && out)
			(void)trial_fsm(pd, t, TRIAL_EV_RETRACT_DONE, t_ns);
		else if (all) {
			snprintf(why, sizeof(why), "the retraction stopped short: "
			    "segments at %.2f/%.2f/%.2f/%.2f mm", pos_mm[0],
			    pos_mm[1], pos_mm[2], pos_mm[3]);
			trial_rig_fault(pd, t, t_ns, why);
		}
	}
}

static void
trial_reply(struct probed_reply *r, int status, const char *error,
    const char *detail)
{
	r->pr_status = status;
	snprintf(r->pr_error, sizeof(r->pr_error), "%s", error);
	snprintf(r->pr_detail, sizeof(r->pr_detail), "%s", detail);
}

/* Use the operator's confirmed sample, see (1). */
static void
trial_use_pending(struct probed *pd, struct trial *t, int64_t t_ns)
{
	int	rc;

	if (trial_tx(pd) == -1)
		return;
	rc = store_sample_insert(pd->pd_store, pd->pd_pending_sample,
	    rig_id(pd->pd_rig), "operator", pd->pd_pending_props, t_ns);
	if (rc != 0) {
		log_warnx("trial %" PRId64 ": operator sample %s refused",
		    t->tr_row.st_id, pd->pd_pending_sample);
		pd->pd_pending_sample[0] = '\0';
		return;
	}
	snprintf(t->tr_sample_id, sizeof(t->tr_sample_id), "%s",
	    pd->pd_pending_sample);
	pd->pd_pending_sample[0] = '\0';
	(void)trial_fsm(pd, t, TRIAL_EV_SAMPLE_READY, t_ns);
}

void
trial_operator_sample(struct probed *pd, struct trial *t, const char *doc,
    struct probed_reply *r)
{
	static const char *const keys[] = {
		"id", "recipe", "cast_at", "rest_h", "notes", NULL
	};
	json_error_t	 je;
	json_t		*root = NULL, *v;
	const char	*k, *const *p, *id;
	char		*props = NULL, status[16];
	char		 msg[160];

	if (doc == NULL ||
	    (root = json_loads(doc, JSON_REJECT_DUPLICATES, &je)) == NULL ||
	    !json_is_object(root)) {
		trial_reply(r, 400, "bad_request", "a sample is a JSON object");
		goto done;
	}
	json_object_foreach(root, k, v) {
		for (p = keys; *p != NULL && strcmp(*p, k) != 0; p++)
			;
		if (*p == NULL) {
			snprintf(msg, sizeof(msg), "unknown field \"%.40s\"", k);
			trial_reply(r, 400, "bad_request", msg);
			goto done;
		}
	}
	v = json_object_get(root, "id");
	if (!json_is_string(v) || json_string_length(v) < 1 ||
	    json_string_length(v) > 64) {
		trial_reply(r, json_is_string(v) ? 422 : 400, json_is_string(v) ?
		    "out_of_range" : "bad_request", "id: a string of 1..64");
		goto done;
	}
	id = json_string_value(v);
	if ((v = json_object_get(root, "rest_h")) != NULL &&
	    (!json_is_number(v) || json_number_value(v) < 0 ||
	    json_number_value(v) > 1000)) {
		trial_reply(r, json_is_number(v) ? 422 : 400, json_is_number(v) ?
		    "out_of_range" : "bad_request", "rest_h: hours, 0..1000");
		goto done;
	}
	if (!pd->pd_rig_hardware) {
		trial_reply(r, 409, "conflict", "the simulator loads its own "
		    "samples");
		goto done;
	}
	if (pd->pd_pending_sample[0] != '\0') {
		trial_reply(r, 409, "conflict", "a confirmed sample already "
		    "waits for the next trial");
		goto done;
	}
	if (store_sample_exists(pd->pd_store, id, status) != 0) {
		trial_reply(r, 409, "sample_used", "this sample id was recorded "
		    "before; a sample is never used twice");
		goto done;
	}
	if ((props = json_dumps(root, JSON_COMPACT)) == NULL ||
	    strlen(props) >= sizeof(pd->pd_pending_props)) {
		trial_reply(r, 422, "out_of_range", "sample document too long");
		goto done;
	}
	snprintf(pd->pd_pending_sample, sizeof(pd->pd_pending_sample), "%s", id);
	snprintf(pd->pd_pending_props, sizeof(pd->pd_pending_props), "%s",
	    props);
	if (t->tr_state == TRIAL_S_LOADING) {
		trial_use_pending(pd, t, pd->pd_complete_ns);
		trial_reply(r, 201, "", "sample confirmed; the trial starts");
	} else
		trial_reply(r, 202, "", "sample confirmed for the next trial");
done:
	free(props);
	json_decref(root);
}

void
trial_on_sample(struct probed *pd, struct trial *t, const char *sample_id,
    uint64_t last_cmd_id, int64_t t_ns)
{
	char	props[96];
	int	rc;

	/* A hardware rig's samples are the operator's to confirm. */
	if (pd->pd_rig_hardware)
		return;
	if (t->tr_state != TRIAL_S_LOADING || last_cmd_id < t->tr_sample_cmd ||
	    sample_id[0] == '\0' || strcmp(sample_id, t->tr_prev_sample) == 0)
		return;
	snprintf(t->tr_prev_sample, sizeof(t->tr_prev_sample), "%s", sample_id);
	snprintf(props, sizeof(props), "{\"loaded_t_ns\":%" PRId64 "}", t_ns);
	if (trial_tx(pd) == -1)
		return;
	rc = store_sample_insert(pd->pd_store, sample_id, rig_id(pd->pd_rig),
	    pd->pd_rig_hardware ? "operator" : "simulator", props, t_ns);
	if (rc == -1) {
		log_warnx("trial %" PRId64 ": record sample: %s",
		    t->tr_row.st_id, store_errmsg(pd->pd_store));
		snprintf(t->tr_reason, sizeof(t->tr_reason),
		    "cannot record sample %s", sample_id);
		(void)trial_fsm(pd, t, TRIAL_EV_FAULT, t_ns);
		return;
	}
	if (rc == 1) {
		/* (1): this sample was used before; never again. */
		trial_event(pd, t, t_ns, "sample_refused", sample_id);
		log_info("trial %" PRId64 ": sample %s was used before, asking "
		    "for another", t->tr_row.st_id, sample_id);
		(void)trial_fsm(pd, t, TRIAL_EV_SAMPLE_USED, t_ns);
		return;
	}
	snprintf(t->tr_sample_id, sizeof(t->tr_sample_id), "%s", sample_id);
	(void)trial_fsm(pd, t, TRIAL_EV_SAMPLE_READY, t_ns);
}

/*
 * Rig time the head move should take at most: its distance over its
 * speed, half as long again, and a second (a stuck segment never ends).
 */
static int64_t
trial_move_budget_ns(const struct trial *t)
{
	struct plan_move	mv;
	double			d;

	if (t->tr_state == TRIAL_S_RETRACT) {
		d = t->tr_row.st_depth_mm + INTERLOCK_MARGIN_MM;
		return (int64_t)(1.5e9 * d / TRIAL_RETRACT_MM_S) + 1000000000;
	}
	if (plan_move(&t->tr_plan, t->tr_done, &mv) == -1)
		return INT64_MAX / 2;
	d = t->tr_plan.ps_method == PLAN_DIRECT ? mv.pm_target_mm :
	    t->tr_plan.ps_stroke_mm;
	return (int64_t)(1.5e9 * d / mv.pm_speed_mm_s) + 1000000000;
}

int
trial_preflight(struct probed *pd, const struct trial *t, char *why,
    size_t whylen)
{
	struct statvfs	sv;
	char		dir[512], *slash;
	double		free_mb, tare;
	int64_t		want;
	int		s;

	tare = t->tr_tare_n > 0 ? t->tr_tare_sum / (double)t->tr_tare_n : NAN;
	want = TRIAL_TARE_NS / 1000000 * 9 / 10;
	snprintf(dir, sizeof(dir), "%s", pd->pd_cfg.pc_db);
	if ((slash = strrchr(dir, '/')) != NULL)
		*slash = '\0';
	else
		snprintf(dir, sizeof(dir), ".");
	if (pd->pd_rig_alive == 0 || !pd->pd_rig_seen)
		snprintf(why, whylen, "rig not alive");
	else if (t->tr_tare_n < want)
		snprintf(why, whylen, "rig not streaming: %lld force samples in "
		    "the %lld ms tare, %lld expected", (long long)t->tr_tare_n,
		    (long long)(TRIAL_TARE_NS / 1000000), (long long)want);
	else if (!isfinite(tare) || fabs(tare) > TRIAL_TARE_MAX_N)
		snprintf(why, whylen, "sensor not tared: baseline %.3f N at rest "
		    "(at most %.1f N)", tare, TRIAL_TARE_MAX_N);
	else if (t->tr_sample_id[0] == '\0')
		snprintf(why, whylen, "no confirmed sample");
	else if (pd->pd_safety_latched)
		snprintf(why, whylen, "a safety stop is latched");
	else if (statvfs(dir, &sv) == -1)
		snprintf(why, whylen, "cannot check free disk in %.100s: %s",
		    dir, strerror(errno));
	else if ((free_mb = (double)sv.f_bavail * (double)sv.f_frsize /
	    1048576.0) < pd->pd_cfg.pc_min_free_mb)
		snprintf(why, whylen, "not enough free disk in %.80s: %.0f MiB, "
		    "%.0f MiB needed", dir, free_mb, pd->pd_cfg.pc_min_free_mb);
	else {
		for (s = 0; s < 4; s++)
			if (fabs(pd->pd_pos_mm[s]) > TRIAL_SURFACE_MM) {
				snprintf(why, whylen, "probe not at the surface: "
				    "segment %d at %.2f mm", s, pd->pd_pos_mm[s]);
				return -1;
			}
		why[0] = '\0';
		return 0;
	}
	return -1;
}

void
trial_preflight_retry(struct probed *pd, struct trial *t)
{
	char	why[160];

	if (t->tr_state != TRIAL_S_TARE || t->tr_preflight[0] == '\0' ||
	    dds_time() - t->tr_preflight_wall < DDS_SECS(1))
		return;
	t->tr_preflight_wall = dds_time();
	/* Everything but the tare, which is measured again if the rest holds. */
	t->tr_tare_n = TRIAL_TARE_NS;	/* stand-ins for the check below */
	t->tr_tare_sum = 0;
	if (trial_preflight(pd, t, why, sizeof(why)) == -1) {
		t->tr_tare_n = 0;
		if (strcmp(why, t->tr_preflight) != 0) {
			snprintf(t->tr_preflight, sizeof(t->tr_preflight), "%s",
			    why);
			trial_event(pd, t, pd->pd_complete_ns, "preflight_failed",
			    why);
		}
		return;
	}
	log_info("trial %" PRId64 ": pre-flight check passes now; taring "
	    "again", t->tr_row.st_id);
	t->tr_preflight[0] = '\0';
	t->tr_tare_n = 0;
	t->tr_tare_sum = 0;
	t->tr_t_start_ns = pd->pd_complete_ns;
	trial_phase(pd, t, "tare", pd->pd_complete_ns);
}

void
trial_rig_fault(struct probed *pd, struct trial *t, int64_t t_ns,
    const char *reason)
{
	if (t->tr_state == TRIAL_S_IDLE || t->tr_state == TRIAL_S_DONE)
		return;
	snprintf(t->tr_reason, sizeof(t->tr_reason), "%s", reason);
	t->tr_pause_campaign = 1;
	(void)trial_fsm(pd, t, TRIAL_EV_FAULT, t_ns);
}

void
trial_tick(struct probed *pd, struct trial *t, int64_t t_ns)
{
	char	why[96];

	if (t->tr_state == TRIAL_S_LOADING && pd->pd_rig_hardware &&
	    pd->pd_pending_sample[0] != '\0') {
		trial_use_pending(pd, t, t_ns);
		return;
	}

	if ((t->tr_state == TRIAL_S_INSERT || t->tr_state == TRIAL_S_RETRACT) &&
	    t_ns - t->tr_move_start_ns > trial_move_budget_ns(t)) {
		snprintf(why, sizeof(why), "a segment did not complete its move "
		    "in %.1f s (stuck?)", (double)(t_ns - t->tr_move_start_ns) *
		    1e-9);
		trial_rig_fault(pd, t, t_ns, why);
		return;
	}
	if (t->tr_state == TRIAL_S_TARE && t->tr_preflight[0] == '\0' &&
	    t_ns >= t->tr_t_start_ns + TRIAL_TARE_NS) {
		if (trial_preflight(pd, t, t->tr_preflight,
		    sizeof(t->tr_preflight)) == 0)
			(void)trial_fsm(pd, t, TRIAL_EV_TARE_DONE, t_ns);
		else {
			t->tr_preflight_wall = dds_time();
			trial_event(pd, t, t_ns, "preflight_failed",
			    t->tr_preflight);
			log_warnx("trial %" PRId64 ": pre-flight check failed: %s; "
			    "waiting", t->tr_row.st_id, t->tr_preflight);
		}
	}
	else if (t->tr_state == TRIAL_S_HOLD &&
	    t_ns >= t->tr_t_hold_ns + (int64_t)llround(t->tr_row.st_hold_s *
	    1e9))
		(void)trial_fsm(pd, t, TRIAL_EV_HOLD_DONE, t_ns);
}

int64_t
trial_next_deadline(const struct trial *t)
{
	if (t->tr_state == TRIAL_S_TARE && t->tr_preflight[0] == '\0')
		return t->tr_t_start_ns + TRIAL_TARE_NS;
	if (t->tr_state == TRIAL_S_HOLD)
		return t->tr_t_hold_ns + (int64_t)llround(t->tr_row.st_hold_s *
		    1e9);
	return INT64_MAX;
}
