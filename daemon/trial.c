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
 *     recorded, in sequence order; a gap is an event, never silent.
 * (3) In INSERT at most two moves are queued on the rig ahead of the one
 *     running, so the rig chains them without a pause and a stop-all never
 *     has much to cancel.
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis.h"
#include "log.h"
#include "probed.h"
#include "rig.h"
#include "store.h"
#include "trial.h"

#define TRIAL_LOOKAHEAD	2	/* see (3) */

const char *const trial_state_names[TRIAL_S_N] = {
	"idle", "loading", "tare", "insert", "hold", "retract", "done"
};

const char *const trial_event_names[TRIAL_EV_N] = {
	"start", "sample_ready", "sample_used", "tare_done", "move_done",
	"insert_done", "hold_done", "retract_done", "abort", "fault"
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
	{ M(TRIAL_S_LOADING) | M(TRIAL_S_TARE) | M(TRIAL_S_INSERT) | M(TRIAL_S_HOLD),
				TRIAL_EV_ABORT,		TRIAL_A_ABORT,		TRIAL_S_RETRACT },
	{ TRIAL_S_ACTIVE,	TRIAL_EV_FAULT,		TRIAL_A_FAULT,		TRIAL_S_DONE },
	{ 0,			0,			0,			0 }	/* end */
};

/* --- helpers ----------------------------------------------------------------- */

static int
trial_series_add(struct trial_series *s, int64_t t_ns, double v)
{
	size_t	 cap;
	int64_t	*t;
	double	*x;

	if (s->ts_n == s->ts_cap) {
		cap = s->ts_cap ? s->ts_cap * 2 : 4096;
		if ((t = realloc(s->ts_t_ns, cap * sizeof(*t))) == NULL)
			return -1;
		s->ts_t_ns = t;
		if ((x = realloc(s->ts_v, cap * sizeof(*x))) == NULL)
			return -1;
		s->ts_v = x;
		s->ts_cap = cap;
	}
	s->ts_t_ns[s->ts_n] = t_ns;
	s->ts_v[s->ts_n] = v;
	s->ts_n++;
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
	memset(t, 0, sizeof(*t));
	t->tr_state = TRIAL_S_IDLE;
}

/* Open the write transaction the main loop commits (lazily). */
static int
trial_tx(struct probed *pd)
{
	if (store_begin(pd->pd_store) == -1) {
		log_warnx("trial: begin: %s", store_errmsg(pd->pd_store));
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

/* Has move i completed, given each segment's last completed command? */
static int
trial_move_completed(const struct trial *t, int i, const uint64_t done[4])
{
	struct plan_move	mv;
	int			s;

	if (plan_move(&t->tr_plan, i, &mv) == -1)
		return 0;
	if (mv.pm_seg != PLAN_ALL)
		return done[mv.pm_seg] >= t->tr_cmd[i];
	for (s = 0; s < PLAN_NSEG; s++)
		if (done[s] < t->tr_cmd[i])
			return 0;
	return 1;
}

/* Queue moves up to the look-ahead, see (3). */
static int
trial_send_moves(struct probed *pd, struct trial *t)
{
	struct plan_move	mv;
	uint64_t		after, id;

	while (t->tr_sent < t->tr_nmoves &&
	    t->tr_sent - t->tr_done < TRIAL_LOOKAHEAD + 1) {
		if (plan_move(&t->tr_plan, t->tr_sent, &mv) == -1)
			return -1;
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
	return trial_send_moves(pd, t);
}

static int
trial_act_next_move(struct probed *pd, struct trial *t, int64_t t_ns)
{
	(void)t_ns;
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
	t->tr_t_retract_ns = t_ns;
	trial_phase(pd, t, "retract", t_ns);
	t->tr_retract_cmd = rig_move(pd->pd_rig, PLAN_ALL, 0.0,
	    TRIAL_RETRACT_MM_S, 0);
	return t->tr_retract_cmd == 0 ? -1 : 0;
}

/* Analyse what was recorded, see analysis.h. */
static void
trial_analyse(const struct trial *t, struct store_trial_result *res)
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
	t->tr_t_end_ns = t_ns;
	t->tr_recording = 0;
	trial_analyse(t, &res);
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
	snprintf(t->tr_end_status, sizeof(t->tr_end_status), "%s", status);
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
	if (t->tr_t_start_ns == 0 && t->tr_recording == 0) {
		/* Aborted before a sample: nothing moved; end at once. */
		t->tr_t_start_ns = t_ns;
	}
	return trial_act_retract(pd, t, t_ns);
}

static int
trial_act_fault(struct probed *pd, struct trial *t, int64_t t_ns)
{
	(void)rig_stop_all(pd->pd_rig);
	snprintf(t->tr_end_status, sizeof(t->tr_end_status), "faulted");
	if (t->tr_reason[0] == '\0')
		snprintf(t->tr_reason, sizeof(t->tr_reason), "fault");
	trial_event(pd, t, t_ns, "fault", t->tr_reason);
	return trial_act_finish(pd, t, t_ns);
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
	t->tr_transitions++;
	log_debug("trial %" PRId64 ": %s --%s--> %s", t->tr_row.st_id,
	    trial_state_names[from], trial_event_names[ev],
	    trial_state_names[t->tr_state]);
	if (trial_actions[tt->action](pd, t, t_ns) == -1) {
		if (ev == TRIAL_EV_FAULT)
			return -1;
		snprintf(t->tr_reason, sizeof(t->tr_reason), "action for %s "
		    "failed", trial_event_names[ev]);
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
	if ((t->tr_nmoves = plan_count(&t->tr_plan)) <= 0 ||
	    (t->tr_cmd = calloc((size_t)t->tr_nmoves, sizeof(*t->tr_cmd))) ==
	    NULL) {
		log_warnx("trial %" PRId64 ": invalid plan", row->st_id);
		return -1;
	}
	return trial_fsm(pd, t, TRIAL_EV_START, pd->pd_complete_ns);
}

/* --- what the rig sends ---------------------------------------------------------- */

void
trial_on_force(struct probed *pd, struct trial *t, uint64_t seq, int64_t t_ns,
    double force_n)
{
	if (!t->tr_recording || t_ns <= t->tr_t_start_ns)
		return;
	if (t->tr_nforce == 0)
		t->tr_force_first_seq = seq;
	if (trial_tx(pd) == -1 || store_force(pd->pd_store, t->tr_row.st_id,
	    seq, t_ns, force_n) == -1) {
		log_warnx("trial %" PRId64 ": record force %" PRIu64 ": %s",
		    t->tr_row.st_id, seq, store_errmsg(pd->pd_store));
		return;
	}
	t->tr_nforce++;
	if (t->tr_state == TRIAL_S_TARE) {
		t->tr_tare_sum += force_n;
		t->tr_tare_n++;
	} else if ((t->tr_state == TRIAL_S_INSERT ||
	    t->tr_state == TRIAL_S_HOLD) && t_ns > t->tr_t_insert_ns)
		(void)trial_series_add(&t->tr_force, t_ns,
		    force_n - t->tr_tare_n_value);
}

void
trial_on_disp(struct probed *pd, struct trial *t, uint64_t seq, int64_t t_ns,
    const double *x_mm, const double *y_mm)
{
	if (!t->tr_recording || t_ns <= t->tr_t_start_ns)
		return;
	if (trial_tx(pd) == -1 || store_displacement(pd->pd_store,
	    t->tr_row.st_id, seq, t_ns, x_mm, y_mm) == -1) {
		log_warnx("trial %" PRId64 ": record displacement: %s",
		    t->tr_row.st_id, store_errmsg(pd->pd_store));
		return;
	}
	/* [5,3]: axial 5, row 3, row-major [axial][row]. */
	if (t->tr_state == TRIAL_S_INSERT || t->tr_state == TRIAL_S_HOLD)
		(void)trial_series_add(&t->tr_x53, t_ns, x_mm[4 * 6 + 2]);
}

void
trial_on_state(struct probed *pd, struct trial *t, int64_t t_ns,
    const double pos_mm[4], const double vel_mm_s[4],
    const uint64_t completed[4])
{
	if (!t->tr_recording || t_ns <= t->tr_t_start_ns)
		return;
	if (trial_tx(pd) == -1 || store_segment_state(pd->pd_store,
	    t->tr_row.st_id, t_ns, pos_mm, vel_mm_s) == -1)
		log_warnx("trial %" PRId64 ": record state: %s",
		    t->tr_row.st_id, store_errmsg(pd->pd_store));
	if (t->tr_state == TRIAL_S_INSERT || t->tr_state == TRIAL_S_HOLD)
		(void)trial_series_add(&t->tr_probe, t_ns, (pos_mm[0] +
		    pos_mm[1] + pos_mm[2] + pos_mm[3]) / 4);
	if (t->tr_state == TRIAL_S_INSERT) {
		int n = 0;

		while (t->tr_done < t->tr_sent &&
		    trial_move_completed(t, t->tr_done, completed)) {
			t->tr_done++;
			n++;
		}
		if (t->tr_done == t->tr_nmoves)
			(void)trial_fsm(pd, t, TRIAL_EV_INSERT_DONE, t_ns);
		else if (n > 0)
			(void)trial_fsm(pd, t, TRIAL_EV_MOVE_DONE, t_ns);
	} else if (t->tr_state == TRIAL_S_RETRACT && t->tr_retract_cmd != 0) {
		int s, all = 1;

		for (s = 0; s < 4; s++)
			if (completed[s] < t->tr_retract_cmd)
				all = 0;
		if (all)
			(void)trial_fsm(pd, t, TRIAL_EV_RETRACT_DONE, t_ns);
	}
}

void
trial_on_sample(struct probed *pd, struct trial *t, const char *sample_id,
    uint64_t last_cmd_id, int64_t t_ns)
{
	char	props[96];
	int	rc;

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

void
trial_tick(struct probed *pd, struct trial *t, int64_t t_ns)
{
	if (t->tr_state == TRIAL_S_TARE &&
	    t_ns >= t->tr_t_start_ns + TRIAL_TARE_NS)
		(void)trial_fsm(pd, t, TRIAL_EV_TARE_DONE, t_ns);
	else if (t->tr_state == TRIAL_S_HOLD &&
	    t_ns >= t->tr_t_hold_ns + (int64_t)llround(t->tr_row.st_hold_s *
	    1e9))
		(void)trial_fsm(pd, t, TRIAL_EV_HOLD_DONE, t_ns);
}

int64_t
trial_next_deadline(const struct trial *t)
{
	if (t->tr_state == TRIAL_S_TARE)
		return t->tr_t_start_ns + TRIAL_TARE_NS;
	if (t->tr_state == TRIAL_S_HOLD)
		return t->tr_t_hold_ns + (int64_t)llround(t->tr_row.st_hold_s *
		    1e9);
	return INT64_MAX;
}
