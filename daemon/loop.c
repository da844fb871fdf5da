/*
 * loop.c -- the main loop and the core's adapter: wait on the rig's
 * waitset, turn what the rig sent into the core's events in rig time,
 * carry the core's effects out to the rig link and the store, advance rig
 * time, grant the simulator its next window, commit, publish the status.
 *
 * Owns struct probed_link; runs the daemon context.  Design notes:
 * (1) Rig time is "complete" up to the newest SegmentState whose
 *     force_seq_next and disp_seq_next the daemon has received: then every
 *     sample up to that time is in, and decisions taken now are the same in
 *     every run (simnode.c (1)).  The core's timers run on that time only.
 * (2) A simulated rig gets time in grants of PROBED_GRANT_NS, cut short at
 *     the trial's next deadline, and only while a trial needs it; while the
 *     daemon is idle the simulator's clock stands still.  Where the core
 *     allows, one window is in flight while the loop records the last, and
 *     commands that must not land mid-window wait for its end (grant.c).
 *     A hardware rig runs free (grant -1) and gets a heartbeat every 50 ms.
 * (3) Writes go to the writer thread (record.h): handed over each turn,
 *     committed by it 20 ms after its transaction began, and at once on
 *     every change of state (a trial's phase, an operator command), when
 *     the rig is quiet, and at the end; the next grant leaves without
 *     waiting for them.  What needs the store's answer (a new id, a read,
 *     an operator command) takes the store back first and writes in the
 *     loop's own transaction, committed before the turn ends (and before
 *     a command's reply).
 * (4) Effects are carried out after each call into the core, in the order
 *     the core made them; the core never waits for one.
 * (5) Whose stall was it?  A turn waits at most 50 ms for the rig; one
 *     that ends LOOP_STALL_NS late means the daemon itself did not run
 *     (SIGSTOP, a stalled machine).  That is an event, not a rig fault:
 *     the silence watch counts from the end of the stall, and what DDS
 *     reported meanwhile (a missed deadline, a lapsed lease) is judged
 *     only after LOOP_STALL_GRACE_NS, on evidence about the rig.
 * (6) The store's trial ids (struct probed_link) are those the store has:
 *     a trial is inserted only right after the last one it has (a trial
 *     row that could not be written leaves no hole behind it), the ids a
 *     failed COMMIT rolled back are forgotten at once (SQLite may hand
 *     them out again), and a trial's record for which no row exists is
 *     refused as a failed write, never attached to a missing or wrong
 *     trial.  The core, paused by the failure, reads the campaign again
 *     on the resume (core.c (4)).
 */
#include <sys/statvfs.h>

#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <dds/dds.h>

#include "cmdq.h"
#include "control.h"
#include "core.h"
#include "dbfile.h"
#include "feed.h"
#include "lab.h"
#include "log.h"
#include "loop.h"
#include "probed.h"
#include "record.h"
#include "rig.h"
#include "store.h"
#include "timeline.h"
#include "topics.h"

#define LOOP_WAIT		DDS_MSECS(50)
#define LOOP_FEED_FORCE_NS	INT64_C(50000000)	/* live force: 20 Hz of rig time */
#define LOOP_COMMIT_NS		INT64_C(20000000)	/* see (3) */
#define LOOP_DISK_NS		INT64_C(1000000000)	/* free disk, checked each second */
#define LOOP_DB_CHECK_NS	INT64_C(1000000000)	/* loop_watch_db() */
#define LOOP_STALL_NS		INT64_C(500000000)	/* (5): a turn this late */
#define LOOP_STALL_GRACE_NS	INT64_C(1000000000)	/* (5): judged after */
#define LOOP_LAB_WAIT		DDS_MSECS(2)	/* loop_wait(): a lab's nap */
/* (1): a hardware rig's state's data this overdue (R21 says 1 s) are lost */
#define LOOP_DATA_LAG_NS	INT64_C(1500000000)
#define LOOP_SETTLE_NS		INT64_C(2000000000)	/* --rig '*': who else comes */

static void		loop_stall(struct probed_rig *, int64_t);
static void		loop_status_release(struct probed_rig *, int64_t);

int64_t
loop_mono_ns(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * INT64_C(1000000000) + ts.tv_nsec;
}

int64_t
loop_trial_id(const struct probed_rig *pr)
{
	const struct core	*c = pr->pr_core;
	const struct probed_link *lk = &pr->pr_link;
	int			 seq = c->co_trial.tr_seq;

	if (c->co_trial.tr_state == CORE_T_IDLE || c->co_camp.cp_id == 0 ||
	    c->co_camp.cp_id != lk->lk_camp_id || seq < 0 ||
	    seq >= lk->lk_ntrial_ids)
		return 0;
	return lk->lk_trial_ids[seq];
}

/* The store's id of trial seq of campaign id (0: unknown). */
static int64_t
loop_trial_of(const struct probed_rig *pr, int64_t campaign, int seq)
{
	const struct probed_link *lk = &pr->pr_link;

	if (campaign == 0 || campaign != lk->lk_camp_id || seq < 0 ||
	    seq >= lk->lk_ntrial_ids)
		return 0;
	return lk->lk_trial_ids[seq];
}

/* A write failed: remember SQLite's words for loop_store_failed(). */
static void
loop_write_failed(struct probed *pd, const char *what)
{
	log_warnx("store: %s: %s", what, pd->pd_store_failed ?
	    pd->pd_store_errmsg : store_errmsg(pd->pd_store));
	if (!pd->pd_store_failed)
		snprintf(pd->pd_store_errmsg, sizeof(pd->pd_store_errmsg), "%s",
		    store_errmsg(pd->pd_store));
	pd->pd_store_failed = 1;
}

void
loop_write_refused(struct probed *pd, const char *fmt, ...)
{
	char	why[sizeof(pd->pd_store_errmsg)];
	va_list	ap;

	va_start(ap, fmt);
	vsnprintf(why, sizeof(why), fmt, ap);
	va_end(ap);
	log_warnx("store: %s", why);
	if (!pd->pd_store_failed)
		snprintf(pd->pd_store_errmsg, sizeof(pd->pd_store_errmsg), "%s",
		    why);
	pd->pd_store_failed = 1;
}

int
loop_tx(struct probed *pd)
{
	/* Take the store back from the writer first (record.h). */
	if (!pd->pd_dirty && record_own(pd) == -1) {
		loop_write_failed(pd, "begin");
		return -1;
	}
	if (store_begin(pd->pd_store) == -1) {
		loop_write_failed(pd, "begin");
		return -1;
	}
	pd->pd_dirty = 1;
	return 0;
}

/* An event the adapter itself records (about the rig, not the trial). */
static void
loop_event(struct probed_rig *pr, int64_t t_ns, enum vocab_event kind,
    const char *detail)
{
	struct probed		*pd = pr->pr_pd;

	if (record_event(pd, pr->pr_core->co_camp.cp_id, loop_trial_id(pr),
	    t_ns, vocab_event_names[kind], detail) == -1)
		loop_write_failed(pd, "event");
}

/* --- effects ------------------------------------------------------------ */

static void
loop_fx_trial_insert(struct probed_rig *pr, const struct core_fx *fx)
{
	struct probed		*pd = pr->pr_pd;
	struct probed_link	*lk = &pr->pr_link;
	struct store_trial	 tr;
	int64_t			*ids;

	/* (6): right after the last trial the store has, or not at all */
	if (fx->fx_campaign != lk->lk_camp_id ||
	    fx->fx_seq != lk->lk_ntrial_ids) {
		loop_write_refused(pd, "trial %d of campaign %" PRId64 " not "
		    "scheduled: the database has %d of its trials",
		    fx->fx_seq + 1, fx->fx_campaign, fx->fx_campaign ==
		    lk->lk_camp_id ? lk->lk_ntrial_ids : 0);
		return;
	}
	if (loop_tx(pd) == -1)	/* the new id is needed now */
		return;
	memset(&tr, 0, sizeof(tr));
	tr.st_campaign_id = fx->fx_campaign;
	tr.st_seq = fx->fx_seq;
	tr.st_method_idx = fx->fx_method_idx;
	snprintf(tr.st_method, sizeof(tr.st_method), "%s",
	    campaign_method_name(fx->fx_plan.ps_method));
	tr.st_speed_mm_s = fx->fx_plan.ps_speed_mm_s;
	tr.st_stroke_mm = fx->fx_plan.ps_stroke_mm;
	tr.st_depth_mm = fx->fx_plan.ps_depth_mm;
	tr.st_hold_s = fx->fx_hold_s;
	if ((ids = realloc(lk->lk_trial_ids, (size_t)(fx->fx_seq + 1) *
	    sizeof(*ids))) == NULL) {
		loop_write_refused(pd, "trial %d of campaign %" PRId64 " not "
		    "scheduled: out of memory", fx->fx_seq + 1, fx->fx_campaign);
		return;
	}
	lk->lk_trial_ids = ids;
	if (store_trial_insert(pd->pd_store, &tr) == -1) {
		loop_write_failed(pd, "schedule a trial");
		return;
	}
	ids[fx->fx_seq] = tr.st_id;
	lk->lk_ntrial_ids = fx->fx_seq + 1;
}

/*
 * (6): rig data and phases of a trial are recorded only onto its row;
 * its end without one is said and dropped (the trial is not the store's).
 * @retval 1 fx names a trial the store has no row for
 */
static int
loop_fx_rowless(struct probed_rig *pr, const struct core_fx *fx,
    int64_t trial)
{
	struct probed	*pd = pr->pr_pd;

	if (trial != 0 || fx->fx_seq < 0)
		return 0;
	switch (fx->fx_kind) {
	case CORE_FX_TRIAL_FINISH:
		log_warnx("store: trial %d of campaign %" PRId64 " (%s) has no "
		    "row in the database: its end is not recorded",
		    fx->fx_seq + 1, fx->fx_campaign, fx->fx_text);
		return 1;
	case CORE_FX_TRIAL_START:
	case CORE_FX_TRIAL_TARE:
	case CORE_FX_TRIAL_PHASE:
	case CORE_FX_FORCE_ROWS:
	case CORE_FX_DISP_ROW:
	case CORE_FX_STATE_ROW:
		loop_write_refused(pd, "trial %d of campaign %" PRId64 " has no "
		    "row in the database: its data are not recorded",
		    fx->fx_seq + 1, fx->fx_campaign);
		return 1;
	default:
		return 0;
	}
}

/* One store effect: handed to the writer, or written now (record.h). */
static void
loop_fx_store(struct probed_rig *pr, const struct core_fx *fx)
{
	struct probed	*pd = pr->pr_pd;
	int64_t		 trial = loop_trial_of(pr, fx->fx_campaign, fx->fx_seq);

	if (fx->fx_kind == CORE_FX_TRIAL_INSERT)
		loop_fx_trial_insert(pr, fx);
	else if (loop_fx_rowless(pr, fx, trial))
		return;
	else if (record_fx(pd, fx, trial, lab_rig_name(pr), lab_bound(pr)) == -1)
		loop_write_failed(pd, fx->fx_kind == CORE_FX_EVENT ? fx->fx_text :
		    "record");
}

static int	loop_commit_now;

/*
 * A campaign status the store refused (another process holds the write
 * lock) is kept, not lost: a restart must never find a campaign that
 * paused or ended 'running', and the next load must not read it so.  The
 * newest status of a campaign replaces an older one still kept.
 */
static void
loop_status_keep(struct probed_rig *pr, const struct core_fx *fx)
{
	struct probed_link	*lk = &pr->pr_link;
	int			 i;

	for (i = 0; i < lk->lk_nstatus_pend; i++)
		if (lk->lk_status_pend[i].fx_campaign == fx->fx_campaign)
			break;
	if (i == PROBED_STATUS_PEND_MAX) {
		log_warnx("store: campaign %" PRId64 "'s status '%s' was "
		    "never written (the database refused it)",
		    lk->lk_status_pend[0].fx_campaign,
		    lk->lk_status_pend[0].fx_text);
		memmove(lk->lk_status_pend, lk->lk_status_pend + 1,
		    (size_t)--lk->lk_nstatus_pend * sizeof(*fx));
		i = lk->lk_nstatus_pend;
	}
	lk->lk_status_pend[i] = *fx;
	lk->lk_status_pend[i].fx_result = NULL;
	lk->lk_status_pend[i].fx_rows = NULL;
	lk->lk_status_pend[i].fx_disp = NULL;
	if (i == lk->lk_nstatus_pend)
		lk->lk_nstatus_pend++;
}

int
loop_status_flush(struct probed_rig *pr)
{
	struct probed		*pd = pr->pr_pd;
	struct probed_link	*lk = &pr->pr_link;
	const struct core_fx	*fx;

	while (lk->lk_nstatus_pend > 0) {
		fx = &lk->lk_status_pend[0];
		if (loop_tx(pd) == -1)
			return -1;
		if (record_fx(pd, fx, 0, lab_rig_name(pr), lab_bound(pr)) ==
		    -1) {
			loop_write_failed(pd, "campaign status");
			return -1;
		}
		memmove(lk->lk_status_pend, lk->lk_status_pend + 1,
		    (size_t)--lk->lk_nstatus_pend * sizeof(*fx));
	}
	return 0;
}

void
loop_effects(struct probed_rig *pr)
{
	struct probed		*pd = pr->pr_pd;
	const struct core_fx	*fx;
	size_t			 i, n;

	for (i = 0;; i++) {
		fx = core_effects(pr->pr_core, &n);
		if (i >= n)
			break;
		fx += i;	/* fx may move: loading appends */
		switch (fx->fx_kind) {
		case CORE_FX_MOVE:
		case CORE_FX_STOP_ALL:
		case CORE_FX_NEW_SAMPLE:
		case CORE_FX_ACK_SAFETY:
		case CORE_FX_RETRACT:
			grant_command(pr, fx);	/* now, or held (grant.c) */
			break;
		case CORE_FX_CAMPAIGN_STATUS:
			/* a share paused by the core, not an operator: (lab.c (4)) */
			if (pd->pd_lab && fx->fx_reason[0] != '\0' &&
			    strcmp(fx->fx_text, "paused") == 0)
				pr->pr_halted = 1;
			loop_status_keep(pr, fx);	/* written now, or later */
			(void)loop_status_flush(pr);
			break;
		case CORE_FX_CAMPAIGN_END:
			if (pd->pd_nran < PROBED_MAX_RAN)
				pd->pd_ran[pd->pd_nran++] = fx->fx_campaign;
			/* a share's end: its parent's (lab.c (3), (5)) */
			pd->pd_lab_settle = pd->pd_lab;
			break;
		case CORE_FX_LOAD_CAMPAIGN:
			if (control_load(pr) == -1)
				loop_write_failed(pd, "load the next campaign");
			break;
		case CORE_FX_COMMIT:
			loop_commit_now = 1;
			break;
		case CORE_FX_LOG:
			if (fx->fx_level == 1)
				log_warnx("%s", fx->fx_reason);
			else if (fx->fx_level == 2)
				log_debug("%s", fx->fx_reason);
			else
				log_info("%s", fx->fx_reason);
			break;
		default:
			loop_fx_store(pr, fx);
			break;
		}
	}
	core_effects_clear(pr->pr_core);
}

/* A command or a failure may touch every rig's core: each one's effects. */
static void
loop_effects_all(struct probed *pd)
{
	int	i;

	for (i = 0; i < pd->pd_nrigs; i++)
		loop_effects(&pd->pd_rigs[i]);
}

/* --- arrival: counters now, the core later (see timeline.h) ------------ */

/*
 * The store's id for a sample's source, cached for the last few writers:
 * a look-up takes the store back from the writer (record.h).
 */
static int64_t
loop_source(struct probed_rig *pr, const struct rig_src *src)
{
	struct probed		*pd = pr->pr_pd;
	struct probed_link	*lk = &pr->pr_link;
	int64_t			 id;
	int			 i;

	for (i = 0; i < PROBED_NSRC; i++)
		if (lk->lk_src_id[i] > 0 &&
		    strcmp(src->rs_writer, lk->lk_src_writer[i]) == 0)
			return lk->lk_src_id[i];
	if (loop_tx(pd) == -1 || (id = store_source(pd->pd_store,
	    src->rs_rig_id, src->rs_writer)) <= 0)
		return 0;
	i = lk->lk_src_next;
	lk->lk_src_next = (i + 1) % PROBED_NSRC;
	lk->lk_src_id[i] = id;
	snprintf(lk->lk_src_writer[i], sizeof(lk->lk_src_writer[i]), "%s",
	    src->rs_writer);
	return id;
}

static void
loop_on_force(void *arg, const probe_ForceSample *s, size_t n,
    const struct rig_src *src)
{
	struct probed_rig	*pr = arg;
	struct probed_link	*lk = &pr->pr_link;
	char			 detail[96];
	int64_t			 sid = loop_source(pr, src);
	size_t			 i;

	if (n > 0)
		lk->lk_last_rx_mono = loop_mono_ns();
	for (i = 0; i < n; i++) {
		if (lk->lk_force_next != 0 && s[i].seq > lk->lk_force_next)
			lk->lk_force_lost += (int64_t)(s[i].seq -
			    lk->lk_force_next);
		if (lk->lk_force_next != 0 && s[i].seq != lk->lk_force_next &&
		    !core_trial_active(pr->pr_core)) {
			snprintf(detail, sizeof(detail), "expected seq %" PRIu64
			    ", got %" PRIu64, lk->lk_force_next, s[i].seq);
			log_warnx("rig: force sequence gap: %s", detail);
			loop_event(pr, s[i].t_ns, VOCAB_EV_FORCE_GAP, detail);
		}
		lk->lk_force_next = s[i].seq + 1;
	}
	lk->lk_nforce += (int64_t)n;
	if (timeline_force(pr->pr_timeline, s, n, src->rs_rx_ns, sid) == -1)
		log_warnx("rig: out of memory holding force samples");
}

static void
loop_on_disp(void *arg, const probe_DisplacementField *f,
    const struct rig_src *src)
{
	struct probed_rig	*pr = arg;

	pr->pr_link.lk_disp_next = f->seq + 1;
	if (timeline_disp(pr->pr_timeline, f, src->rs_rx_ns,
	    loop_source(pr, src)) == -1)
		log_warnx("rig: out of memory holding displacement fields");
}

/* --- release: what the core sees, in time order ------------------------ */

static void
loop_do_force(void *arg, const probe_ForceSample *s, int64_t rx_ns,
    int64_t sid)
{
	struct probed_rig	*pr = arg;
	struct probed		*pd = pr->pr_pd;
	struct probed_link	*lk = &pr->pr_link;
	char			 detail[160];

	if (s->t_ns - lk->lk_feed_force_t_ns >= LOOP_FEED_FORCE_NS &&
	    core_trial_active(pr->pr_core) && isfinite(s->force_n)) {
		/* rig ids are [A-Za-z0-9_.-] (rig.h): safe in JSON as they are */
		snprintf(detail, sizeof(detail), "{\"rig\":\"%s\",\"trial_id\":%"
		    PRId64 ",\"t_ns\":%" PRId64 ",\"force_n\":%.5f}",
		    lab_rig_name(pr), loop_trial_id(pr), s->t_ns, s->force_n -
		    pr->pr_core->co_trial.tr_tare_n_value);
		(void)feed_push(pd->pd_feed, "force", detail);
		lk->lk_feed_force_t_ns = s->t_ns;
	}
	core_on_force(pr->pr_core, s->seq, s->t_ns, s->force_n, rx_ns, sid);
	loop_effects(pr);
}

static void
loop_do_disp(void *arg, const probe_DisplacementField *f, int64_t rx_ns,
    int64_t sid)
{
	struct probed_rig	*pr = arg;
	struct core_disp	 d;

	d.cd_seq = f->seq;
	d.cd_t_ns = f->t_ns;
	memcpy(d.cd_x_mm, &f->x_mm[0][0], sizeof(d.cd_x_mm));
	memcpy(d.cd_y_mm, &f->y_mm[0][0], sizeof(d.cd_y_mm));
	d.cd_rx_ns = rx_ns;
	d.cd_src = sid;
	core_on_disp(pr->pr_core, &d);
	loop_effects(pr);
}

static void
loop_do_state(void *arg, const probe_SegmentState *s)
{
	struct probed_rig	*pr = arg;
	struct core_state_ev	 ev;

	loop_status_release(pr, s->t_ns);
	memset(&ev, 0, sizeof(ev));
	ev.te_t_ns = s->t_ns;
	memcpy(ev.te_pos_mm, s->position_mm, sizeof(ev.te_pos_mm));
	memcpy(ev.te_vel_mm_s, s->velocity_mm_s, sizeof(ev.te_vel_mm_s));
	/* A state counting another daemon's commands: time only, no acks. */
	if (s->session == rig_session(pr->pr_rig))
		memcpy(ev.te_completed, s->completed_cmd_id,
		    sizeof(ev.te_completed));
	core_on_state(pr->pr_core, &ev);
	loop_effects(pr);
	(void)grant_on_state(pr, s->t_ns);	/* logged */
}

static void
loop_do_batch_end(void *arg)
{
	struct probed_rig	*pr = arg;

	core_on_batch_end(pr->pr_core);
	loop_effects(pr);
}

static const struct timeline_cb loop_tl_cb = {
	.tc_force = loop_do_force,
	.tc_disp = loop_do_disp,
	.tc_state = loop_do_state,
	.tc_batch_end = loop_do_batch_end,
};

static void
loop_on_liveliness(void *arg, unsigned int alive)
{
	struct probed_rig	*pr = arg;

	loop_stall(pr, pr->pr_link.lk_turn_mono);
	pr->pr_link.lk_alive_mono = loop_mono_ns();
	core_on_liveliness(pr->pr_core, alive);
	loop_effects(pr);
}

/* The link's time starts at rig time t_ns: a rig seen, or a new clock. */
static void
loop_clock_at(struct probed_link *lk, int64_t t_ns)
{
	lk->lk_complete_ns = lk->lk_granted_ns = t_ns;
	lk->lk_state_max_ns = t_ns;
	lk->lk_npend = 0;
}

static void
loop_on_state(void *arg, const probe_SegmentState *s)
{
	struct probed_rig	*pr = arg;
	struct probed_link	*lk = &pr->pr_link;

	if (!lk->lk_seq_synced) {
		/*
		 * The first state since this rig appeared: what it published
		 * before we joined is not ours to wait for.
		 */
		lk->lk_seq_synced = 1;
		if (lk->lk_force_next < s->force_seq_next)
			lk->lk_force_next = s->force_seq_next;
		if (lk->lk_disp_next < s->disp_seq_next)
			lk->lk_disp_next = s->disp_seq_next;
	}
	/*
	 * A free-running rig's clock set back by a second or more (R20; a
	 * bridge whose clock was reset or stepped): a new clock, not a
	 * late state.  Time would otherwise stand still, and every timer
	 * with it, for as long as the step; it goes on from the new clock
	 * (what the core makes of it: core_on_rig_clock()).  The states
	 * waiting for their data are the old clock's.
	 */
	if (lk->lk_rig_seen && lk->lk_rig_hardware &&
	    s->t_ns <= lk->lk_state_max_ns - CORE_BACK_FAULT_NS) {
		core_on_rig_clock(pr->pr_core, s->t_ns);
		loop_effects(pr);
		loop_clock_at(lk, s->t_ns);
		lk->lk_lag_told = 0;
	}
	if (s->t_ns > lk->lk_state_max_ns)
		lk->lk_state_max_ns = s->t_ns;
	/*
	 * (1): this state completes time only once its data is in.  Each
	 * waits on its own: data that lag their states by more than the
	 * state period (R21 allows 1 s) still complete the older ones.
	 */
	if (lk->lk_npend == PROBED_PEND_MAX)
		lk->lk_npend--;		/* the newest gives way to this one */
	lk->lk_pend[lk->lk_npend].pd_t_ns = s->t_ns;
	lk->lk_pend[lk->lk_npend].pd_force = s->force_seq_next;
	lk->lk_pend[lk->lk_npend].pd_disp = s->disp_seq_next;
	lk->lk_npend++;
	if (timeline_state(pr->pr_timeline, s) == -1)
		log_warnx("rig: out of memory holding segment states");
}

static void
loop_on_foreign(void *arg, const char *topic, const char *id,
    uint64_t count)
{
	struct probed_rig	*pr = arg;
	char		 detail[128];

	snprintf(detail, sizeof(detail), "%s from rig \"%.32s\", not ours "
	    "(\"%.32s\"): refused (%llu so far)", topic, id,
	    rig_id(pr->pr_rig), (unsigned long long)count);
	log_warnx("rig: %s", detail);
	loop_event(pr, -1, VOCAB_EV_FOREIGN_RIG, detail);
}

/*
 * Two rigs of one id: a status from the writer we left for another one.
 * A restarted rig has a new writer, and its predecessor's never comes
 * back; one that does is a second rig.  @retval 1 ignore this status
 */
static int
loop_duplicate(struct probed_rig *pr, const probe_RigStatus *s,
    const struct rig_src *src)
{
	struct probed_link	*lk = &pr->pr_link;
	int64_t			 now = loop_mono_ns();
	char			 why[200];

	if (lk->lk_status_writer[0] == '\0' ||
	    strcmp(src->rs_writer, lk->lk_status_writer) == 0) {
		snprintf(lk->lk_status_writer, sizeof(lk->lk_status_writer), "%s",
		    src->rs_writer);
		/* the other one quiet for 5 s: it is gone */
		if (lk->lk_other_writer[0] != '\0' &&
		    now - lk->lk_other_mono > INT64_C(5000000000)) {
			lk->lk_other_writer[0] = '\0';
			core_on_duplicate_rig(pr->pr_core, NULL);
			loop_effects(pr);
		}
		return 0;
	}
	if (strcmp(src->rs_writer, lk->lk_other_writer) == 0) {
		/* the one we left speaks again: two rigs */
		lk->lk_other_mono = now;
		snprintf(why, sizeof(why), "two rigs publish as \"%.32s\" "
		    "(writers %.32s and %.32s): refused", s->rig_id,
		    lk->lk_status_writer, src->rs_writer);
		core_on_duplicate_rig(pr->pr_core, why);
		loop_effects(pr);
		return 1;
	}
	/* a new writer: a restart, or a second rig; it takes over */
	snprintf(lk->lk_other_writer, sizeof(lk->lk_other_writer), "%s",
	    lk->lk_status_writer);
	lk->lk_other_mono = now;
	snprintf(lk->lk_status_writer, sizeof(lk->lk_status_writer), "%s",
	    src->rs_writer);
	return 0;
}

static void
loop_status_to_core(struct probed_rig *pr, const struct core_status_ev *ev)
{
	struct probed_link	*lk = &pr->pr_link;

	core_on_status(pr->pr_core, ev);
	loop_effects(pr);
	/* A sample the core took is the store's now. */
	if (strcmp(pr->pr_core->co_trial.tr_sample_id, ev->se_sample_id) == 0 &&
	    ev->se_sample_id[0] != '\0')
		lk->lk_known = 1;
}

/* The held status i goes to the core now. */
static void
loop_status_core(struct probed_rig *pr, int i)
{
	struct probed_link	*lk = &pr->pr_link;
	struct core_status_ev	 ev = lk->lk_stq[i];

	memmove(&lk->lk_stq[i], &lk->lk_stq[i + 1], (size_t)(lk->lk_nstq -
	    i - 1) * sizeof(lk->lk_stq[0]));
	lk->lk_nstq--;
	loop_status_to_core(pr, &ev);
}

/* (1): every held status stamped up to t_ns goes to the core, oldest first. */
static void
loop_status_release(struct probed_rig *pr, int64_t t_ns)
{
	struct probed_link	*lk = &pr->pr_link;

	while (lk->lk_nstq > 0 && lk->lk_stq[0].se_t_ns <= t_ns)
		loop_status_core(pr, 0);
}

static void
loop_on_status(void *arg, const probe_RigStatus *s, const struct rig_src *rsrc)
{
	struct probed_rig	*pr = arg;
	struct probed		*pd = pr->pr_pd;
	struct probed_link	*lk = &pr->pr_link;
	struct core_status_ev	 ev;

	if (loop_duplicate(pr, s, rsrc))
		return;
	if (lk->lk_rig_seen && s->incarnation != lk->lk_incarnation) {
		/*
		 * Another incarnation: the rig restarted.  A new session.
		 * What was held for the old one is not for the new one (a
		 * first move must not start an insertion there).
		 */
		grant_drop(pr);
		core_on_rig_restart(pr->pr_core);
		loop_effects(pr);
		lk->lk_nstq = 0;	/* the old incarnation's */
		lk->lk_rig_seen = 0;
		lk->lk_force_next = lk->lk_disp_next = 0;
		lk->lk_seq_synced = 0;
		timeline_clear(pr->pr_timeline);
	}
	lk->lk_incarnation = s->incarnation;
	rig_set_incarnation(pr->pr_rig, s->incarnation);
	if (!lk->lk_rig_seen) {
		lk->lk_rig_seen = 1;
		lk->lk_nudge_mono = loop_mono_ns();
		loop_clock_at(lk, s->t_ns);
		core_on_rig_seen(pr->pr_core, s->t_ns,
		    s->kind == probe_RIG_HARDWARE);
		log_info("rig: %s rig, clock at %.3f s",
		    s->kind == probe_RIG_HARDWARE ? "hardware" : "simulated",
		    (double)s->t_ns * 1e-9);
	}
	lk->lk_rig_hardware = s->kind == probe_RIG_HARDWARE;
	memset(&ev, 0, sizeof(ev));
	ev.se_t_ns = s->t_ns;
	ev.se_hardware = lk->lk_rig_hardware;
	ev.se_ours = s->session == rig_session(pr->pr_rig);
	ev.se_sample_loaded = s->sample_loaded;
	snprintf(ev.se_sample_id, sizeof(ev.se_sample_id), "%s", s->sample_id);
	ev.se_last_cmd_id = s->last_cmd_id;
	ev.se_safety_latched = s->safety_latched;
	snprintf(ev.se_fault, sizeof(ev.se_fault), "%s", s->fault);
	ev.se_limits.cl_travel_mm = s->max_travel_mm;
	ev.se_limits.cl_lead_mm = s->max_lead_mm;
	ev.se_limits.cl_speed_mm_s = s->max_speed_mm_s;
	/* Has the store seen this sample?  Asked once per sample id. */
	if (ev.se_sample_loaded && ev.se_sample_id[0] != '\0' &&
	    strcmp(ev.se_sample_id, lk->lk_known_sample) != 0) {
		snprintf(lk->lk_known_sample, sizeof(lk->lk_known_sample), "%s",
		    ev.se_sample_id);
		lk->lk_known = record_sample_known(pd, ev.se_sample_id);
	}
	ev.se_sample_known = strcmp(ev.se_sample_id, lk->lk_known_sample) == 0 &&
	    lk->lk_known;
	/*
	 * (1): a lock-step rig that may be running past this status: the
	 * core hears of it when its time is released, not when it came.
	 */
	if (!lk->lk_rig_hardware && lk->lk_granted_ns > lk->lk_complete_ns &&
	    ev.se_t_ns > lk->lk_complete_ns) {
		if (lk->lk_nstq == PROBED_STQ_MAX)
			loop_status_core(pr, 0);
		lk->lk_stq[lk->lk_nstq++] = ev;
		return;
	}
	loop_status_release(pr, INT64_MAX);
	loop_status_to_core(pr, &ev);
}

static void
loop_on_invalid(void *arg, const char *topic, const char *why, uint64_t count)
{
	struct probed_rig	*pr = arg;
	char		 detail[128];

	snprintf(detail, sizeof(detail), "a %s sample on %.40s refused (%llu "
	    "so far)", why, topic, (unsigned long long)count);
	loop_event(pr, -1, VOCAB_EV_INVALID_SAMPLE, detail);
}

static void
loop_on_deadline(void *arg, const char *topic)
{
	struct probed_rig	*pr = arg;

	loop_stall(pr, pr->pr_link.lk_turn_mono);
	core_on_deadline(pr->pr_core, topic,
	    topics_tbl[TOPIC_FORCE].te_deadline_ms);
	loop_effects(pr);
}

static const struct rig_cb loop_cb = {
	.rc_force = loop_on_force,
	.rc_disp = loop_on_disp,
	.rc_state = loop_on_state,
	.rc_status = loop_on_status,
	.rc_liveliness = loop_on_liveliness,
	.rc_foreign = loop_on_foreign,
	.rc_deadline = loop_on_deadline,
	.rc_invalid = loop_on_invalid,
};

/* --- the status snapshot ----------------------------------------------- */

/* s as the inside of a JSON string (no quotes).  @retval 0 / -1 too long */
static int
loop_json_str(char *out, size_t len, const char *s)
{
	size_t	n = 0;

	for (; *s != '\0'; s++) {
		if (n + 7 >= len)
			return -1;
		if (*s == '"' || *s == '\\')
			n += (size_t)snprintf(out + n, len - n, "\\%c", *s);
		else if ((unsigned char)*s < 0x20)
			n += (size_t)snprintf(out + n, len - n, "\\u%04x",
			    (unsigned char)*s);
		else
			out[n++] = *s;
	}
	out[n] = '\0';
	return 0;
}

static void
loop_publish(struct probed_rig *pr)
{
	struct probed		*pd = pr->pr_pd;
	const struct core	*c = pr->pr_core;
	const struct core_trial	*t = &c->co_trial;
	const struct core_campaign *cp = &c->co_camp;
	struct probed_link	*lk = &pr->pr_link;
	struct status_snap	 s;
	char			 ev[FEED_DATA_LEN], why[320], next[320], rig[72];
	int			 s4;

	memset(&s, 0, sizeof(s));
	snprintf(s.ss_state, sizeof(s.ss_state), "%s",
	    vocab_state_names[core_state(c)]);
	core_reason(c, s.ss_reason, sizeof(s.ss_reason), s.ss_action,
	    sizeof(s.ss_action));
	snprintf(s.ss_rig_id, sizeof(s.ss_rig_id), "%s", lab_rig_name(pr));
	if (lk->lk_rig_seen)
		snprintf(s.ss_rig_kind, sizeof(s.ss_rig_kind), "%s",
		    lk->lk_rig_hardware ? "hardware" : "simulated");
	s.ss_campaign_id = cp->cp_id;
	if (s.ss_campaign_id != 0) {
		snprintf(s.ss_campaign_name, sizeof(s.ss_campaign_name), "%s",
		    cp->cp_spec.cs_name);
		snprintf(s.ss_campaign_status, sizeof(s.ss_campaign_status),
		    "%s", cp->cp_state == CORE_C_PAUSED ? "paused" : "running");
		s.ss_trials_done = cp->cp_done;
		s.ss_trials_total = cp->cp_total;
	}
	if (t->tr_state != CORE_T_IDLE) {
		s.ss_trial_id = loop_trial_id(pr);
		s.ss_trial_seq = t->tr_seq;
		snprintf(s.ss_method, sizeof(s.ss_method), "%s",
		    campaign_method_name(t->tr_plan.ps_method));
		s.ss_speed_mm_s = t->tr_plan.ps_speed_mm_s;
		s.ss_stroke_mm = t->tr_plan.ps_method == PLAN_RECIPROCAL ?
		    t->tr_plan.ps_stroke_mm : 0;
		snprintf(s.ss_phase, sizeof(s.ss_phase), "%s",
		    core_trial_state_names[t->tr_state]);
		snprintf(s.ss_sample_id, sizeof(s.ss_sample_id), "%s",
		    t->tr_sample_id);
	}
	s.ss_last_force_n = c->co_last_force_n - t->tr_tare_n_value;
	s.ss_sensor_t_ns = c->co_last_force_t_ns;
	for (s4 = 0; s4 < CORE_NSEG; s4++)
		s.ss_probe_mm += c->co_pos_mm[s4] / CORE_NSEG;
	s.ss_force_samples = lk->lk_nforce;
	s.ss_force_lost = lk->lk_force_lost;
	memcpy(s.ss_grants, lk->lk_ngrants, sizeof(s.ss_grants));
	s.ss_cmds_held = lk->lk_ncmds_held;
	s.ss_safety_latched = c->co_latched;
	s.ss_campaigns_queued = pd->pd_queued;
	snprintf(s.ss_error, sizeof(s.ss_error), "%.159s", c->co_duplicate[0] ?
	    c->co_duplicate : c->co_error);
	if (t->tr_state == CORE_T_PREFLIGHT)
		snprintf(s.ss_error, sizeof(s.ss_error), "pre-flight: %.140s",
		    t->tr_preflight);
	core_eta(c, &s.ss_eta_s, &s.ss_trial_progress);
	s.ss_pace = lk->lk_pace;
	status_publish(&pd->pd_status, pr->pr_idx, &s);
	status_read(&pd->pd_status, pr->pr_idx, &s);
	if (s.ss_version == lk->lk_feed_version)
		return;
	lk->lk_feed_version = s.ss_version;
	if (loop_json_str(why, sizeof(why), s.ss_reason) == -1 ||
	    loop_json_str(next, sizeof(next), s.ss_action) == -1)
		why[0] = next[0] = '\0';
	if (loop_json_str(rig, sizeof(rig), s.ss_rig_id) == -1)
		rig[0] = '\0';
	snprintf(ev, sizeof(ev), "{\"version\":%" PRIu64 ",\"rig\":\"%s\","
	    "\"state\":\"%s\","
	    "\"reason\":\"%s\",\"next_action\":\"%s\","
	    "\"campaign_id\":%" PRId64 ",\"trial_id\":%" PRId64 ","
	    "\"method\":\"%s\",\"phase\":\"%s\",\"done\":%d,\"total\":%d,"
	    "\"sensor_t_ns\":%" PRId64 "}", s.ss_version, rig,
	    s.ss_state, why, next,
	    s.ss_campaign_id, s.ss_trial_id, s.ss_method, s.ss_phase,
	    s.ss_trials_done, s.ss_trials_total, s.ss_sensor_t_ns);
	(void)feed_push(pd->pd_feed, "status", ev);
}

/*
 * The pace, rig seconds per wall second, measured over windows of at least
 * a second while the rig moves (for the ETA in wall time); the last one is
 * kept while it stands still.
 */
static void
loop_pace(struct probed_rig *pr, int64_t mono)
{
	struct probed_link	*lk = &pr->pr_link;

	if (!core_wants_time(pr->pr_core) || lk->lk_pace_mono == 0 ||
	    lk->lk_complete_ns < lk->lk_pace_rig) {
		lk->lk_pace_mono = core_wants_time(pr->pr_core) ? mono : 0;
		lk->lk_pace_rig = lk->lk_complete_ns;
		return;
	}
	if (mono - lk->lk_pace_mono < INT64_C(1000000000))
		return;
	lk->lk_pace = (double)(lk->lk_complete_ns - lk->lk_pace_rig) /
	    (double)(mono - lk->lk_pace_mono);
	lk->lk_pace_mono = mono;
	lk->lk_pace_rig = lk->lk_complete_ns;
}

/*
 * (5): did the daemon itself not run since `since` (a turn's start: the
 * turn ended late, or is late already inside a callback)?  The core hears
 * of the stall once, before what DDS says of the rig meanwhile.
 */
static void
loop_stall(struct probed_rig *pr, int64_t since)
{
	struct probed_link	*lk = &pr->pr_link;
	int64_t			 now = loop_mono_ns();

	if (since == 0 || now < lk->lk_stall_until ||
	    now - since < LOOP_STALL_NS + LOOP_WAIT)
		return;
	lk->lk_stall_until = now + LOOP_STALL_GRACE_NS;
	lk->lk_last_rx_mono = now;	/* the silence is ours */
	lk->lk_grant_mono = now;
	core_on_stall(pr->pr_core, (now - since) / 1000000);
	loop_effects(pr);
}

/* --- commands, commits, grants ---------------------------------------- */

static int	loop_commit(struct probed *, int);

/* Take the commands other threads posted; answer them.  @retval how many */
static int
loop_drain_commands(struct probed *pd)
{
	struct probed_reply	r;
	struct probed_cmd	c;
	int			n = 0, failed, i;

	while (cmdq_take(&pd->pd_cmdq, &c) == 1) {
		n++;
		memset(&r, 0, sizeof(r));
		r.pr_status = 200;
		switch (c.pcmd_type) {
		case PROBED_CMD_QUIT:
			*pd->pd_stop = 1;
			break;
		case PROBED_CMD_WAKE:
		case PROBED_CMD_NONE:
			break;
		default:
			control_command(pd, &c, &r);
			loop_effects_all(pd);
			if (!pd->pd_db_lost)
				pd->pd_queued = control_queued(pd);
			/* Read your writes: the answer leaves once committed. */
			failed = loop_commit(pd, 1) == -1;
			if (failed && !pd->pd_db_lost) {
				/*
				 * Not recorded (the failure stopped motion and
				 * paused the campaign): say so, and audit it
				 * once the database takes writes again.
				 */
				r.pr_status = 503;
				snprintf(r.pr_error, sizeof(r.pr_error),
				    "store_failed");
				snprintf(r.pr_detail, sizeof(r.pr_detail),
				    "%.150s; not recorded: motion stopped, "
				    "campaign paused; audited once the database "
				    "can be written",
				    pd->pd_rigs[0].pr_core->co_error);
			}
			if (!pd->pd_db_lost && (failed ||
			    pd->pd_audit_unwritten))
				control_audit_defer(pd, &r);
			pd->pd_audit_unwritten = 0;
			/*
			 * And /status shows it: a client that reads the status
			 * after its answer (probectl safety ack, then status)
			 * sees the command's effect, not the snapshot of the
			 * turn before.
			 */
			for (i = 0; i < pd->pd_nrigs; i++)
				loop_publish(&pd->pd_rigs[i]);
			break;
		}
		free(c.pcmd_spec);
		free(c.pcmd_campaign);
		cmdq_answer(&c, &r);
	}
	return n;
}

/*
 * The database refused a write: the core stops motion, faults the trial
 * (what is committed stays) and pauses the campaign; the daemon keeps
 * serving.  Never a crash.
 */
static void
loop_store_failed(struct probed *pd, const char *what)
{
	char	why[300];
	int	i;

	snprintf(why, sizeof(why), "database %.160s: %s: %.100s",
	    pd->pd_cfg.pc_db, what, pd->pd_store_failed ?
	    pd->pd_store_errmsg : store_errmsg(pd->pd_store));
	pd->pd_store_failed = 0;
	for (i = 0; i < pd->pd_nrigs; i++) {
		core_on_store_failed(pd->pd_rigs[i].pr_core, why);
		loop_effects(&pd->pd_rigs[i]);
	}
	record_settle(pd);		/* what the effects wrote fails again */
	pd->pd_store_failed = 0;
}

/*
 * (6): the loop's transaction committed (the trial ids it inserted are
 * the store's now) or was rolled back (they are forgotten).
 */
static void
loop_ids_settle(struct probed *pd, int committed)
{
	struct probed_link	*lk;
	int			 i;

	for (i = 0; i < pd->pd_nrigs; i++) {
		lk = &pd->pd_rigs[i].pr_link;
		if (committed)
			lk->lk_ntrial_committed = lk->lk_ntrial_ids;
		else if (lk->lk_ntrial_ids > lk->lk_ntrial_committed) {
			log_warnx("store: campaign %" PRId64 ": trials %d to %d "
			    "were rolled back with the transaction that "
			    "scheduled them", lk->lk_camp_id,
			    lk->lk_ntrial_committed + 1, lk->lk_ntrial_ids);
			lk->lk_ntrial_ids = lk->lk_ntrial_committed;
		}
	}
}

/*
 * (3): commit once the transaction is old enough, or now when forced.
 * @retval 0 committed or nothing due, -1 a write or the commit failed
 */
static int
loop_commit(struct probed *pd, int force)
{
	int	rc = 0;

	if (pd->pd_store_failed) {
		loop_store_failed(pd, "write");
		rc = -1;
	}
	/* The loop's own transaction ends with the turn (record.h). */
	if (pd->pd_dirty) {
		pd->pd_dirty = 0;
		if (store_commit(pd->pd_store) == -1) {
			loop_ids_settle(pd, 0);		/* (6), first */
			loop_store_failed(pd, "commit");
			rc = -1;
		} else
			loop_ids_settle(pd, 1);
	}
	/* The rows of this turn to the writer; its failures since the last. */
	if (record_submit(pd, force) > 0) {
		loop_store_failed(pd, "write");
		rc = -1;
	}
	return rc;
}

/*
 * Once a second: is the database file still the one we hold (dbfile.c
 * (3))?  One that was deleted or replaced is handled like a database that
 * refuses writes (stop motion, fault the trial, pause), for good: nothing
 * is recorded and every command is refused until probed is restarted.
 * Also write the audit rows a full disk held back, once it can.
 */
static void
loop_watch_db(struct probed *pd)
{
	int64_t	now = loop_mono_ns();
	char	why[200];

	if (pd->pd_naudit_backlog > 0 && now >= pd->pd_audit_retry_mono &&
	    control_audit_flush(pd) == -1)
		pd->pd_audit_retry_mono = now + LOOP_DB_CHECK_NS;
	/* lab.c (5): a split campaign's end the store refused, again */
	if (pd->pd_lab_settle && !pd->pd_db_lost && now >= pd->pd_settle_mono) {
		if (loop_tx(pd) == 0 && lab_settle(pd) == 0)
			pd->pd_lab_settle = 0;
		else
			pd->pd_settle_mono = now + LOOP_DB_CHECK_NS;
	}
	if (pd->pd_db_lost || pd->pd_dbfile == NULL ||
	    now - pd->pd_db_check_mono < LOOP_DB_CHECK_NS)
		return;
	pd->pd_db_check_mono = now;
	if (dbfile_check(pd->pd_dbfile, why, sizeof(why)) == 0)
		return;
	pd->pd_db_lost = 1;
	snprintf(pd->pd_store_errmsg, sizeof(pd->pd_store_errmsg), "%.120s",
	    why);
	pd->pd_store_failed = 1;
	loop_store_failed(pd, "lost");
	log_warnx("database %s: nothing more is recorded and every command is "
	    "refused; restart probed", pd->pd_cfg.pc_db);
}

/* Free disk beside the database (MiB), for the pre-flight check. */
static double
loop_free_mb(const struct probed *pd)
{
	struct statvfs	sv;
	char		dir[512], *slash;

	snprintf(dir, sizeof(dir), "%s", pd->pd_cfg.pc_db);
	if ((slash = strrchr(dir, '/')) != NULL)
		*slash = '\0';
	else
		snprintf(dir, sizeof(dir), ".");
	if (statvfs(dir, &sv) == -1)
		return 0;	/* cannot tell: the check refuses */
	return (double)sv.f_bavail * (double)sv.f_frsize / 1048576.0;
}

/*
 * Wait up to timeout for any rig's data or a wake-up; dispatch what came.
 * One rig: its waitset.  A lab: every rig is taken at once without
 * waiting, and only when none had anything does the loop sleep, briefly
 * (LOOP_LAB_WAIT) on one rig after the other, so no rig's data waits
 * behind another's wait (each rig link has its own participant and
 * waitset: rig.c).
 * @retval samples dispatched, -1 DDS failure
 */
static int
loop_wait(struct probed *pd, dds_duration_t timeout)
{
	struct probed_rig	*pr;
	int			 i, n, total = 0;

	if (pd->pd_nrigs == 0) {	/* --rig '*' before the first rig */
		struct timespec	ts = { 0, (long)(timeout < LOOP_WAIT ? timeout :
				    LOOP_WAIT) };

		nanosleep(&ts, NULL);
		return 0;
	}
	if (pd->pd_nrigs == 1)
		return rig_wait(pd->pd_rigs[0].pr_rig, timeout, &loop_cb,
		    &pd->pd_rigs[0]);
	for (i = 0; i < pd->pd_nrigs; i++) {
		pr = &pd->pd_rigs[i];
		if ((n = rig_wait(pr->pr_rig, 0, &loop_cb, pr)) == -1)
			return -1;
		total += n;
	}
	if (total > 0)
		return total;
	pr = &pd->pd_rigs[pd->pd_wait_next++ % pd->pd_nrigs];
	return rig_wait(pr->pr_rig, timeout < LOOP_LAB_WAIT ? timeout :
	    LOOP_LAB_WAIT, &loop_cb, pr);
}

/*
 * Wait for the rigs to report and to match our writers, answering commands
 * meanwhile (the cores refuse what needs a rig).  A lab goes on with the
 * rigs that came once the time is up (a late one joins when it reports).
 * @retval 0 there, 1 a stop was asked for first, -1 none came in time
 */
static int
loop_wait_rigs(struct probed *pd)
{
	int64_t	until = loop_mono_ns() + (int64_t)(pd->pd_cfg.pc_rig_timeout_s *
		    1e9), settle = 0;
	int	i, seen;

	if (pd->pd_scan != NULL)
		log_info("looking for every rig on DDS domain %u",
		    (unsigned)pd->pd_cfg.pc_domain);
	else
		log_info("waiting for %s%s%s%s", pd->pd_nrigs > 1 ? "rigs " :
		    "a rig", pd->pd_cfg.pc_rig_id[0] ? " \"" : "",
		    pd->pd_nrigs > 1 ? "" : pd->pd_cfg.pc_rig_id,
		    pd->pd_cfg.pc_rig_id[0] ? "\"" : "");
	for (;;) {
		lab_discover(pd, loop_mono_ns());
		for (i = seen = 0; i < pd->pd_nrigs; i++)
			seen += pd->pd_rigs[i].pr_link.lk_rig_seen != 0;
		/* '*': the rigs found in the first LOOP_SETTLE_NS after one */
		if (pd->pd_scan != NULL && seen > 0 && settle == 0)
			settle = loop_mono_ns() + LOOP_SETTLE_NS;
		if (seen == pd->pd_nrigs && seen > 0 && (pd->pd_scan == NULL ||
		    loop_mono_ns() > settle))
			break;
		if (*pd->pd_stop)
			return 1;	/* asked to stop before a rig came */
		if (loop_mono_ns() > until) {
			if (seen > 0) {
				log_warnx("%d of %d rigs reported within %.0f s; "
				    "the others join when they report", seen,
				    pd->pd_nrigs, pd->pd_cfg.pc_rig_timeout_s);
				break;
			}
			log_warnx("no rig reported within %.0f s",
			    pd->pd_cfg.pc_rig_timeout_s);
			return -1;
		}
		for (i = 0; i < pd->pd_nrigs; i++)
			loop_publish(&pd->pd_rigs[i]);
		if (loop_wait(pd, LOOP_WAIT) == -1)
			return -1;
		(void)loop_drain_commands(pd);
	}
	for (i = 0; i < pd->pd_nrigs; i++) {
		if (!pd->pd_rigs[i].pr_link.lk_rig_seen)
			continue;
		if (rig_wait_matched(pd->pd_rigs[i].pr_rig, until -
		    loop_mono_ns()) == -1) {
			log_warnx("rig \"%s\" does not subscribe to our commands",
			    rig_id(pd->pd_rigs[i].pr_rig));
			return -1;
		}
	}
	return 0;
}

/* What a turn compares to see whether a rig's core changed state. */
struct loop_mark {
	int64_t		lm_camp;
	int		lm_seq;
	int		lm_trial_state;
	unsigned int	lm_transitions;
};

static void
loop_mark(const struct probed_rig *pr, struct loop_mark *m)
{
	const struct core	*c = pr->pr_core;

	m->lm_camp = c->co_camp.cp_id;
	m->lm_seq = c->co_trial.tr_seq;
	m->lm_trial_state = (int)c->co_trial.tr_state;
	m->lm_transitions = c->co_trial.tr_transitions;
}

/* @retval 1 the core's campaign, trial or phase changed since m */
static int
loop_changed(const struct probed_rig *pr, const struct loop_mark *m)
{
	struct loop_mark	now;

	loop_mark(pr, &now);
	return now.lm_camp != m->lm_camp || now.lm_seq != m->lm_seq ||
	    now.lm_trial_state != m->lm_trial_state ||
	    now.lm_transitions != m->lm_transitions;
}

/*
 * One rig's turn after the wait: (1) complete time, the time line released
 * to the core in time order, the tick.
 */
static void
loop_advance(struct probed_rig *pr, struct core_tick *tk)
{
	struct probed_link	*lk = &pr->pr_link;
	int			 n = 0;

	/*
	 * Oldest first, each state whose data are in completes time.  So
	 * does a hardware rig's state whose data did not come LOOP_DATA_LAG_NS
	 * of rig time later (R21: 1 s): it counts data that will never come
	 * (a bridge that counts what it dropped), and waiting would stop the
	 * clock, and every timer of the trial with it, for good.  Time goes
	 * on without them; what never comes is a gap in the trial's data.
	 */
	while (n < lk->lk_npend) {
		const struct probed_state_wait *pd = &lk->lk_pend[n];

		if (lk->lk_force_next >= pd->pd_force &&
		    lk->lk_disp_next >= pd->pd_disp)
			lk->lk_lag_told = 0;
		else if (!lk->lk_rig_hardware || n + 1 == lk->lk_npend ||
		    lk->lk_pend[lk->lk_npend - 1].pd_t_ns - pd->pd_t_ns <=
		    LOOP_DATA_LAG_NS)
			break;
		else if (!lk->lk_lag_told) {
			char	detail[200];

			lk->lk_lag_told = 1;
			snprintf(detail, sizeof(detail), "the state at %.3f s "
			    "counts force samples below seq %" PRIu64 " and "
			    "fields below %" PRIu64 "; below %" PRIu64 " and %"
			    PRIu64 " came within %.1f s (contract R21: 1 s): "
			    "time goes on without the rest",
			    (double)pd->pd_t_ns * 1e-9, pd->pd_force,
			    pd->pd_disp, lk->lk_force_next, lk->lk_disp_next,
			    (double)LOOP_DATA_LAG_NS * 1e-9);
			log_warnx("rig: %s", detail);
			loop_event(pr, pd->pd_t_ns, VOCAB_EV_FORCE_GAP, detail);
		}
		if (pd->pd_t_ns > lk->lk_complete_ns)
			lk->lk_complete_ns = pd->pd_t_ns;
		n++;
	}
	if (n > 0) {
		lk->lk_npend -= n;
		memmove(lk->lk_pend, lk->lk_pend + n, (size_t)lk->lk_npend *
		    sizeof(lk->lk_pend[0]));
	}
	/*
	 * A simulated rig's data goes to the core in time order up to
	 * complete time; a hardware rig's at once (real time: waiting for
	 * the next state would add up to 100 ms of latency).
	 */
	timeline_release(pr->pr_timeline, lk->lk_rig_hardware ? INT64_MAX :
	    lk->lk_complete_ns, &loop_tl_cb, pr);
	loop_status_release(pr, lk->lk_granted_ns <= lk->lk_complete_ns ?
	    INT64_MAX : lk->lk_complete_ns);
	tk->tk_complete_ns = lk->lk_complete_ns;
	tk->tk_mono_ns = loop_mono_ns();
	tk->tk_last_rx_mono_ns = lk->lk_last_rx_mono;
	tk->tk_grant_mono_ns = lk->lk_grant_mono;
	tk->tk_stalled = tk->tk_mono_ns < lk->lk_stall_until;
	/* a campaign status the store refused: again once a second */
	if (lk->lk_nstatus_pend > 0 && tk->tk_mono_ns >=
	    lk->lk_status_retry_mono) {
		lk->lk_status_retry_mono = tk->tk_mono_ns + INT64_C(1000000000);
		(void)loop_status_flush(pr);
	}
	core_on_tick(pr->pr_core, tk);
	loop_effects(pr);
}

/* --once is done when no rig has a campaign and none is left for any. */
static int
loop_all_done(const struct probed *pd)
{
	int	i;

	for (i = 0; i < pd->pd_nrigs; i++)
		if (!pd->pd_rigs[i].pr_core->co_queue_empty ||
		    pd->pd_rigs[i].pr_core->co_camp.cp_id != 0)
			return 0;
	return 1;
}

int
loop_run(struct probed *pd)
{
	struct loop_mark	 mark[PROBED_MAX_RIGS];
	struct core_tick	 tk;
	struct probed_rig	*pr;
	int64_t			 disk_mono = 0, turn = 0;
	int			 i, n, ncmd, changed, camp_changed;

	for (i = 0; i < pd->pd_nrigs; i++) {
		control_restore_latch(&pd->pd_rigs[i]);
		loop_effects(&pd->pd_rigs[i]);
	}
	pd->pd_queued = control_queued(pd);
	switch (loop_wait_rigs(pd)) {
	case -1:
		return -1;
	case 1:
		return 0;
	default:
		break;
	}
	memset(&tk, 0, sizeof(tk));
	tk.tk_free_mb = loop_free_mb(pd);
	for (;;) {
		if (*pd->pd_stop)
			break;
		lab_discover(pd, loop_mono_ns());
		for (i = 0; i < pd->pd_nrigs; i++)
			loop_mark(&pd->pd_rigs[i], &mark[i]);
		loop_commit_now = 0;
		/* (5): also a stall between two turns (after the last wait) */
		if (turn != 0 && loop_mono_ns() - turn > LOOP_STALL_NS +
		    2 * LOOP_WAIT)
			for (i = 0; i < pd->pd_nrigs; i++)
				loop_stall(&pd->pd_rigs[i], turn);
		turn = loop_mono_ns();
		for (i = 0; i < pd->pd_nrigs; i++)
			pd->pd_rigs[i].pr_link.lk_turn_mono = turn;
		if ((n = loop_wait(pd, LOOP_WAIT)) == -1)
			return -1;
		for (i = 0; i < pd->pd_nrigs; i++)
			loop_stall(&pd->pd_rigs[i], turn);
		ncmd = loop_drain_commands(pd);
		if (loop_mono_ns() - disk_mono >= LOOP_DISK_NS) {
			tk.tk_free_mb = loop_free_mb(pd);
			disk_mono = loop_mono_ns();
		}
		changed = camp_changed = 0;
		for (i = 0; i < pd->pd_nrigs; i++) {
			pr = &pd->pd_rigs[i];
			loop_advance(pr, &tk);
			if (pr->pr_halted) {
				pr->pr_halted = 0;
				if (loop_tx(pd) == 0)
					lab_handover(pr);
				loop_effects(pr);
			}
			changed |= loop_changed(pr, &mark[i]);
			camp_changed |= pr->pr_core->co_camp.cp_id !=
			    mark[i].lm_camp;
		}
		if (camp_changed && !pd->pd_db_lost)
			pd->pd_queued = control_queued(pd);
		(void)loop_commit(pd, n == 0 || ncmd > 0 || loop_commit_now ||
		    changed);
		loop_watch_db(pd);
		for (i = 0; i < pd->pd_nrigs; i++) {
			pr = &pd->pd_rigs[i];
			if (grant_turn(pr) == -1)
				return -1;
			loop_pace(pr, tk.tk_mono_ns);
			loop_publish(pr);
		}
		if (pd->pd_cfg.pc_once && loop_all_done(pd))
			break;
	}
	/* Leave the rigs at rest; say why the trials did not finish. */
	for (i = 0; i < pd->pd_nrigs; i++) {
		core_on_shutdown(pd->pd_rigs[i].pr_core);
		loop_effects(&pd->pd_rigs[i]);
		grant_flush(&pd->pd_rigs[i]);
	}
	loop_commit(pd, 1);
	return 0;
}
