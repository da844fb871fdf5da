/*
 * loop.c -- the main loop: wait on the rig's waitset, dispatch what the rig
 * sent to the running trial, advance rig time, grant the simulator its next
 * window, commit, publish the status snapshot.
 *
 * Owns nothing; runs the daemon context.  Design notes:
 * (1) Rig time is "complete" up to the newest SegmentState whose
 *     force_seq_next and disp_seq_next the daemon has received: then every
 *     sample up to that time is in, and decisions taken now are the same in
 *     every run (simnode.c (1)).  Timers (trial_tick) run on that time only.
 * (2) A simulated rig gets time in grants of PROBED_GRANT_NS, cut short at
 *     the trial's next deadline, and only while a trial needs it; while the
 *     daemon is idle the simulator's clock stands still.  A hardware rig
 *     runs free (grant -1) and gets a heartbeat every 50 ms of wall time.
 * (3) Writes are batched in one transaction that is committed 20 ms of
 *     wall time after it began, and at once on every change of state (a
 *     trial's phase, an operator command), when the rig is quiet, and at
 *     the end: a sample is committed within ~20 ms of its arrival, and a
 *     fast simulation does not pay a commit per 100 ms window.
 */
#include <inttypes.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <dds/dds.h>

#include "dbfile.h"
#include "feed.h"
#include "log.h"
#include "loop.h"
#include "plan.h"
#include "probed.h"
#include "rig.h"
#include "runner.h"
#include "store.h"
#include "timeline.h"
#include "topics.h"
#include "trial.h"

#define LOOP_WAIT		DDS_MSECS(50)
#define LOOP_HEARTBEAT_NS	DDS_MSECS(50)
#define LOOP_FEED_FORCE_NS	INT64_C(50000000)	/* live force: 20 Hz of rig time */
#define LOOP_COMMIT_NS		DDS_MSECS(20)		/* see (3) */
#define LOOP_DB_CHECK_NS	DDS_SECS(1)		/* loop_watch_db() */

static int
loop_trial_active(const struct probed *pd)
{
	enum trial_state	s = pd->pd_trial.tr_state;

	return s != TRIAL_S_IDLE && s != TRIAL_S_DONE;
}

/* The store's id for a sample's source, cached for the last writer. */
static int64_t
loop_source(struct probed *pd, const struct rig_src *src)
{
	if (strcmp(src->rs_writer, pd->pd_src_writer) == 0 && pd->pd_src_id > 0)
		return pd->pd_src_id;
	if (store_begin(pd->pd_store) == -1)
		return 0;
	pd->pd_dirty = 1;
	if ((pd->pd_src_id = store_source(pd->pd_store, src->rs_rig_id,
	    src->rs_writer)) <= 0) {
		pd->pd_src_id = 0;
		return 0;
	}
	snprintf(pd->pd_src_writer, sizeof(pd->pd_src_writer), "%s",
	    src->rs_writer);
	return pd->pd_src_id;
}

/* --- arrival: counters now, the trial later (see timeline.h) ----------- */

static void
loop_on_force(void *arg, const probe_ForceSample *s, size_t n,
    const struct rig_src *src)
{
	struct probed	*pd = arg;
	char		 detail[96];
	int64_t		 sid = loop_source(pd, src);
	size_t		 i;

	if (n > 0)
		pd->pd_last_rx_wall = src->rs_rx_ns;
	for (i = 0; i < n; i++) {
		if (pd->pd_force_next != 0 && s[i].seq > pd->pd_force_next)
			pd->pd_force_lost += (int64_t)(s[i].seq -
			    pd->pd_force_next);
		if (pd->pd_force_next != 0 && s[i].seq != pd->pd_force_next &&
		    !loop_trial_active(pd)) {
			snprintf(detail, sizeof(detail), "expected seq %" PRIu64
			    ", got %" PRIu64, pd->pd_force_next, s[i].seq);
			log_warnx("rig: force sequence gap: %s", detail);
			if (store_begin(pd->pd_store) == 0) {
				pd->pd_dirty = 1;
				(void)store_event(pd->pd_store,
				    pd->pd_camp.pca_id,
				    pd->pd_trial.tr_row.st_id, s[i].t_ns,
				    "force_gap", detail);
			}
		}
		pd->pd_force_next = s[i].seq + 1;
	}
	pd->pd_nforce += (int64_t)n;
	if (timeline_force(pd->pd_timeline, s, n, src->rs_rx_ns, sid) == -1)
		log_warnx("rig: out of memory holding force samples");
}

static void
loop_on_disp(void *arg, const probe_DisplacementField *f,
    const struct rig_src *src)
{
	struct probed	*pd = arg;

	pd->pd_disp_next = f->seq + 1;
	if (timeline_disp(pd->pd_timeline, f, src->rs_rx_ns,
	    loop_source(pd, src)) == -1)
		log_warnx("rig: out of memory holding displacement fields");
}

/* --- release: what the trial sees, in time order ------------------------ */

static void
loop_do_force(void *arg, const probe_ForceSample *s, int64_t rx_ns,
    int64_t sid)
{
	struct probed	*pd = arg;
	char		 detail[96];

	if (s->t_ns - pd->pd_feed_force_t_ns >= LOOP_FEED_FORCE_NS &&
	    loop_trial_active(pd) && isfinite(s->force_n)) {
		snprintf(detail, sizeof(detail), "{\"trial_id\":%" PRId64
		    ",\"t_ns\":%" PRId64 ",\"force_n\":%.5f}",
		    pd->pd_trial.tr_row.st_id, s->t_ns, s->force_n -
		    pd->pd_trial.tr_tare_n_value);
		(void)feed_push(pd->pd_feed, "force", detail);
		pd->pd_feed_force_t_ns = s->t_ns;
	}
	pd->pd_last_force_t_ns = s->t_ns;
	pd->pd_last_force_n = s->force_n;
	trial_on_force(pd, &pd->pd_trial, s->seq, s->t_ns, s->force_n, rx_ns,
	    sid);
}

static void
loop_do_disp(void *arg, const probe_DisplacementField *f, int64_t rx_ns,
    int64_t sid)
{
	struct probed	*pd = arg;

	trial_flush(pd, &pd->pd_trial);
	trial_on_disp(pd, &pd->pd_trial, f->seq, f->t_ns, &f->x_mm[0][0],
	    &f->y_mm[0][0], rx_ns, sid);
}

static void
loop_do_state(void *arg, const probe_SegmentState *s)
{
	static const uint64_t	 none[4];
	struct probed		*pd = arg;

	memcpy(pd->pd_pos_mm, s->position_mm, sizeof(pd->pd_pos_mm));
	trial_flush(pd, &pd->pd_trial);
	/* A state counting another daemon's commands: time only, no acks. */
	trial_on_state(pd, &pd->pd_trial, s->t_ns, s->position_mm,
	    s->velocity_mm_s, s->session == rig_session(pd->pd_rig) ?
	    s->completed_cmd_id : none);
}

static void
loop_do_batch_end(void *arg)
{
	struct probed	*pd = arg;

	trial_flush(pd, &pd->pd_trial);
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
	struct probed	*pd = arg;

	pd->pd_rig_alive = alive;
	log_info("rig: %u live writer(s) of segment state", alive);
	if (alive == 0 && loop_trial_active(pd))
		trial_rig_fault(pd, &pd->pd_trial, pd->pd_complete_ns,
		    "rig lost: its liveliness lapsed (vanished or hung)");
}

static void
loop_on_state(void *arg, const probe_SegmentState *s)
{
	struct probed	*pd = arg;

	pd->pd_state_t_ns = s->t_ns;
	if (!pd->pd_seq_synced) {
		/*
		 * The first state since this rig appeared: what it published
		 * before we joined is not ours to wait for.
		 */
		pd->pd_seq_synced = 1;
		if (pd->pd_force_next < s->force_seq_next)
			pd->pd_force_next = s->force_seq_next;
		if (pd->pd_disp_next < s->disp_seq_next)
			pd->pd_disp_next = s->disp_seq_next;
	}
	/* (1): this state completes time only once its data is in. */
	pd->pd_pend_t_ns = s->t_ns;
	pd->pd_pend_force = s->force_seq_next;
	pd->pd_pend_disp = s->disp_seq_next;
	if (timeline_state(pd->pd_timeline, s) == -1)
		log_warnx("rig: out of memory holding segment states");
}

static void
loop_on_foreign(void *arg, const char *topic, const char *id,
    uint64_t count)
{
	struct probed	*pd = arg;
	char		 detail[128];

	snprintf(detail, sizeof(detail), "%s from rig \"%.32s\", not ours "
	    "(\"%.32s\"): refused (%llu so far)", topic, id,
	    rig_id(pd->pd_rig), (unsigned long long)count);
	log_warnx("rig: %s", detail);
	if (store_begin(pd->pd_store) == 0) {
		pd->pd_dirty = 1;
		(void)store_event(pd->pd_store, pd->pd_camp.pca_id,
		    pd->pd_trial.tr_row.st_id, -1, "foreign_rig", detail);
	}
}

static void
loop_on_status(void *arg, const probe_RigStatus *s)
{
	struct probed	*pd = arg;

	if (pd->pd_rig_seen && s->incarnation != pd->pd_rig_incarnation) {
		/* Another incarnation: the rig restarted.  A new session. */
		log_warnx("rig: a new incarnation of the rig (it restarted)");
		if (loop_trial_active(pd))
			trial_rig_fault(pd, &pd->pd_trial, pd->pd_complete_ns,
			    "rig restarted during the trial");
		pd->pd_rig_seen = 0;
		pd->pd_force_next = pd->pd_disp_next = 0;
		pd->pd_state_t_ns = 0;
		pd->pd_seq_synced = 0;
		timeline_clear(pd->pd_timeline);
	}
	pd->pd_rig_incarnation = s->incarnation;
	rig_set_incarnation(pd->pd_rig, s->incarnation);
	if (!pd->pd_rig_seen) {
		pd->pd_rig_seen = 1;
		pd->pd_complete_ns = pd->pd_granted_ns = s->t_ns;
		pd->pd_pend_t_ns = -1;
		log_info("rig: %s rig, clock at %.3f s",
		    s->kind == probe_RIG_HARDWARE ? "hardware" : "simulated",
		    (double)s->t_ns * 1e-9);
	}
	pd->pd_rig_hardware = s->kind == probe_RIG_HARDWARE;
	pd->pd_sample_loaded = s->sample_loaded;
	pd->pd_status_cmd_id = s->last_cmd_id;
	if (s->safety_latched && !pd->pd_safety_latched) {
		char	why[160];

		/* The rig's own interlock tripped: a safety stop here too. */
		snprintf(why, sizeof(why), "rig: %.150s", s->fault);
		if (!loop_trial_active(pd) ||
		    pd->pd_trial.tr_state == TRIAL_S_RETRACT ||
		    pd->pd_trial.tr_state == TRIAL_S_LOADING)
			runner_latch(pd, pd->pd_trial.tr_row.st_id, why);
		if (loop_trial_active(pd) &&
		    pd->pd_trial.tr_state != TRIAL_S_RETRACT &&
		    pd->pd_trial.tr_state != TRIAL_S_LOADING) {
			snprintf(pd->pd_trial.tr_reason,
			    sizeof(pd->pd_trial.tr_reason), "rig safety stop: "
			    "%.120s", s->fault);
			(void)trial_fsm(pd, &pd->pd_trial, TRIAL_EV_SAFETY,
			    s->t_ns);
		}
	} else if (s->fault[0] != '\0' && !s->safety_latched &&
	    loop_trial_active(pd)) {
		char	why[160];

		snprintf(why, sizeof(why), "rig fault: %.140s", s->fault);
		trial_rig_fault(pd, &pd->pd_trial, s->t_ns, why);
	}
	if (s->sample_loaded && s->session == rig_session(pd->pd_rig))
		trial_on_sample(pd, &pd->pd_trial, s->sample_id, s->last_cmd_id,
		    s->t_ns);
	/* A simulator that now holds another sample than the trial's. */
	if (!pd->pd_rig_hardware && loop_trial_active(pd) &&
	    pd->pd_trial.tr_state != TRIAL_S_LOADING &&
	    s->session == rig_session(pd->pd_rig) &&
	    strcmp(s->sample_id, pd->pd_trial.tr_sample_id) != 0) {
		char	why[160];

		snprintf(why, sizeof(why), "the rig reports sample \"%.40s\", "
		    "not the trial's \"%.40s\"", s->sample_id,
		    pd->pd_trial.tr_sample_id);
		if (store_begin(pd->pd_store) == 0) {
			pd->pd_dirty = 1;
			(void)store_event(pd->pd_store, pd->pd_camp.pca_id,
			    pd->pd_trial.tr_row.st_id, s->t_ns, "foreign_sample",
			    why);
		}
		trial_rig_fault(pd, &pd->pd_trial, s->t_ns, why);
	}
	snprintf(pd->pd_sample_id, sizeof(pd->pd_sample_id), "%s",
	    s->sample_id);
}

static void
loop_on_invalid(void *arg, const char *topic, const char *why, uint64_t count)
{
	struct probed	*pd = arg;
	char		 detail[128];

	snprintf(detail, sizeof(detail), "a %s sample on %.40s refused (%llu "
	    "so far)", why, topic, (unsigned long long)count);
	if (store_begin(pd->pd_store) == 0) {
		pd->pd_dirty = 1;
		(void)store_event(pd->pd_store, pd->pd_camp.pca_id,
		    pd->pd_trial.tr_row.st_id, -1, "invalid_sample", detail);
	}
}

/* A free-running rig missed a deadline: it went quiet mid-trial. */
static void
loop_on_deadline(void *arg, const char *topic)
{
	struct probed	*pd = arg;
	char		 why[128];

	if (!pd->pd_rig_hardware || !loop_trial_active(pd) ||
	    pd->pd_trial.tr_state == TRIAL_S_LOADING ||
	    pd->pd_trial.tr_preflight[0] != '\0')
		return;
	snprintf(why, sizeof(why), "rig silent: the %.40s deadline (%d ms) "
	    "was missed", topic, topics_tbl[TOPIC_FORCE].te_deadline_ms);
	trial_rig_fault(pd, &pd->pd_trial, pd->pd_complete_ns, why);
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

/* Rig seconds one trial of method m takes: tare, insert, hold, retract. */
static double
loop_trial_s(const struct campaign_spec *cs, int m)
{
	struct plan_spec	ps;

	campaign_plan(cs, m, &ps);
	return (double)TRIAL_TARE_NS * 1e-9 + plan_duration_s(&ps) +
	    cs->cs_hold_s + cs->cs_depth_mm / TRIAL_RETRACT_MM_S;
}

/* Rig seconds left in the campaign: the trials still to do, and this one. */
static void
loop_eta(const struct probed *pd, double *eta_s, double *trial_frac)
{
	const struct probed_campaign	*pc = &pd->pd_camp;
	const struct trial		*t = &pd->pd_trial;
	double				 left = 0, dur, el;
	int				 m, n;

	*eta_s = -1;
	*trial_frac = 0;
	if (pc->pca_id == 0)
		return;
	for (m = 0; m < pc->pca_spec.cs_nmethods; m++) {
		n = pc->pca_spec.cs_repeats - pc->pca_done_of[m];
		if (t->tr_state != TRIAL_S_IDLE && t->tr_state != TRIAL_S_DONE &&
		    t->tr_row.st_method_idx == m)
			n--;
		if (n > 0)
			left += n * loop_trial_s(&pc->pca_spec, m);
	}
	if (t->tr_state != TRIAL_S_IDLE && t->tr_state != TRIAL_S_DONE) {
		dur = loop_trial_s(&pc->pca_spec, t->tr_row.st_method_idx);
		el = t->tr_state > TRIAL_S_LOADING ? (double)(pd->pd_complete_ns -
		    t->tr_t_start_ns) * 1e-9 : 0;
		if (el > dur)
			el = dur;
		*trial_frac = dur > 0 ? el / dur : 0;
		left += dur - el;
	}
	*eta_s = left;
}

/* Build and publish the status snapshot; feed a change to /events. */
static void
loop_publish(struct probed *pd)
{
	const struct trial	*t = &pd->pd_trial;
	const struct probed_campaign *pc = &pd->pd_camp;
	struct status_snap	 s;
	char			 ev[FEED_DATA_LEN];

	memset(&s, 0, sizeof(s));
	snprintf(s.ss_state, sizeof(s.ss_state), "%s", !pd->pd_rig_seen ?
	    "waiting_rig" : pc->pca_id == 0 ? "idle" : pc->pca_paused ?
	    "paused" : "running");
	snprintf(s.ss_rig_id, sizeof(s.ss_rig_id), "%s", rig_id(pd->pd_rig));
	if (pd->pd_rig_seen)
		snprintf(s.ss_rig_kind, sizeof(s.ss_rig_kind), "%s",
		    pd->pd_rig_hardware ? "hardware" : "simulated");
	s.ss_campaign_id = pc->pca_id;
	if (s.ss_campaign_id != 0) {
		snprintf(s.ss_campaign_name, sizeof(s.ss_campaign_name), "%s",
		    pc->pca_spec.cs_name);
		snprintf(s.ss_campaign_status, sizeof(s.ss_campaign_status),
		    "%s", pc->pca_paused ? "paused" : "running");
		s.ss_trials_done = pc->pca_done;
		s.ss_trials_total = pc->pca_total;
	}
	if (t->tr_state != TRIAL_S_IDLE) {
		s.ss_trial_id = t->tr_row.st_id;
		s.ss_trial_seq = t->tr_row.st_seq;
		snprintf(s.ss_method, sizeof(s.ss_method), "%s",
		    t->tr_row.st_method);
		s.ss_speed_mm_s = t->tr_row.st_speed_mm_s;
		s.ss_stroke_mm = t->tr_row.st_stroke_mm;
		snprintf(s.ss_phase, sizeof(s.ss_phase), "%s",
		    trial_state_names[t->tr_state]);
		snprintf(s.ss_sample_id, sizeof(s.ss_sample_id), "%s",
		    t->tr_sample_id);
	}
	s.ss_last_force_n = pd->pd_last_force_n - t->tr_tare_n_value;
	s.ss_sensor_t_ns = pd->pd_last_force_t_ns;
	s.ss_probe_mm = (pd->pd_pos_mm[0] + pd->pd_pos_mm[1] +
	    pd->pd_pos_mm[2] + pd->pd_pos_mm[3]) / 4;
	s.ss_force_samples = pd->pd_nforce;
	s.ss_force_lost = pd->pd_force_lost;
	s.ss_safety_latched = pd->pd_safety_latched;
	snprintf(s.ss_error, sizeof(s.ss_error), "%.159s", pd->pd_error);
	if (t->tr_preflight[0] != '\0') {
		snprintf(s.ss_state, sizeof(s.ss_state), "preflight_failed");
		snprintf(s.ss_error, sizeof(s.ss_error), "pre-flight: %.140s",
		    t->tr_preflight);
	}
	if (pd->pd_safety_latched)
		snprintf(s.ss_state, sizeof(s.ss_state), "safety_stop");
	loop_eta(pd, &s.ss_eta_s, &s.ss_trial_progress);
	/* The ETA moves with time: keep it out of the state's identity. */
	status_publish(&pd->pd_status, &s);
	status_read(&pd->pd_status, &s);
	if (s.ss_version == pd->pd_feed_version)
		return;
	pd->pd_feed_version = s.ss_version;
	snprintf(ev, sizeof(ev), "{\"version\":%" PRIu64 ",\"state\":\"%s\","
	    "\"campaign_id\":%" PRId64 ",\"trial_id\":%" PRId64 ","
	    "\"method\":\"%s\",\"phase\":\"%s\",\"done\":%d,\"total\":%d,"
	    "\"sensor_t_ns\":%" PRId64 "}", s.ss_version, s.ss_state,
	    s.ss_campaign_id, s.ss_trial_id, s.ss_method, s.ss_phase,
	    s.ss_trials_done, s.ss_trials_total, s.ss_sensor_t_ns);
	(void)feed_push(pd->pd_feed, "status", ev);
}

static int	loop_commit(struct probed *, int);

/*
 * A pending probed_call(): shared by the caller and the main loop, freed by
 * whichever lets go last, so a caller that timed out never leaves the loop
 * writing into freed memory.
 */
struct probed_call {
	pthread_mutex_t		pc_mtx;
	pthread_cond_t		pc_cond;
	int			pc_done;
	int			pc_refs;
	struct probed_reply	pc_reply;
};

static void
loop_call_release(struct probed_call *call)
{
	int	last;

	pthread_mutex_lock(&call->pc_mtx);
	last = --call->pc_refs == 0;
	pthread_mutex_unlock(&call->pc_mtx);
	if (!last)
		return;
	pthread_cond_destroy(&call->pc_cond);
	pthread_mutex_destroy(&call->pc_mtx);
	free(call);
}

/* Take the commands other threads posted; answer the calls.  @retval how many */
static int
loop_drain_commands(struct probed *pd)
{
	struct probed_cmdq	*q = &pd->pd_cmdq;
	struct probed_reply	 r;
	struct probed_cmd	 c;
	int			 n = 0, failed;

	for (;; n++) {
		pthread_mutex_lock(&q->cq_mtx);
		if (q->cq_len == 0) {
			pthread_mutex_unlock(&q->cq_mtx);
			return n;
		}
		c = q->cq_ring[q->cq_head];
		q->cq_head = (q->cq_head + 1) % PROBED_CMDQ_LEN;
		q->cq_len--;
		pthread_mutex_unlock(&q->cq_mtx);
		c.pcmd_actor[sizeof(c.pcmd_actor) - 1] = '\0';
		c.pcmd_note[sizeof(c.pcmd_note) - 1] = '\0';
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
			runner_command(pd, &c, &r);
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
				    "can be written", pd->pd_error);
			}
			if (!pd->pd_db_lost && (failed ||
			    pd->pd_audit_unwritten))
				runner_audit_defer(pd, &r);
			pd->pd_audit_unwritten = 0;
			break;
		}
		free(c.pcmd_spec);
		if (c.pcmd_call != NULL) {
			pthread_mutex_lock(&c.pcmd_call->pc_mtx);
			c.pcmd_call->pc_reply = r;
			c.pcmd_call->pc_done = 1;
			pthread_cond_signal(&c.pcmd_call->pc_cond);
			pthread_mutex_unlock(&c.pcmd_call->pc_mtx);
			loop_call_release(c.pcmd_call);
		}
	}
}

int
probed_post(struct probed *pd, const struct probed_cmd *cmd)
{
	struct probed_cmdq	*q = &pd->pd_cmdq;
	int			 rc = -1;

	pthread_mutex_lock(&q->cq_mtx);
	if (q->cq_len < PROBED_CMDQ_LEN) {
		q->cq_ring[(q->cq_head + q->cq_len) % PROBED_CMDQ_LEN] = *cmd;
		q->cq_len++;
		rc = 0;
	}
	pthread_mutex_unlock(&q->cq_mtx);
	if (rc == 0)
		rig_wake(pd->pd_rig);
	else
		free(cmd->pcmd_spec);
	return rc;
}

int
probed_call(struct probed *pd, struct probed_cmd *cmd,
    struct probed_reply *reply, int timeout_ms)
{
	struct probed_call	*call;
	struct timespec		 until;
	int			 rc = 0;

	memset(reply, 0, sizeof(*reply));
	reply->pr_status = 503;
	snprintf(reply->pr_error, sizeof(reply->pr_error), "unavailable");
	if ((call = calloc(1, sizeof(*call))) == NULL) {
		free(cmd->pcmd_spec);
		snprintf(reply->pr_detail, sizeof(reply->pr_detail),
		    "out of memory");
		return -1;
	}
	pthread_mutex_init(&call->pc_mtx, NULL);
	pthread_cond_init(&call->pc_cond, NULL);
	call->pc_refs = 2;	/* the caller and the main loop */
	cmd->pcmd_call = call;
	if (probed_post(pd, cmd) == -1) {
		call->pc_refs = 1;
		loop_call_release(call);
		snprintf(reply->pr_detail, sizeof(reply->pr_detail),
		    "the command queue is full");
		return -1;
	}
	clock_gettime(CLOCK_REALTIME, &until);
	until.tv_sec += timeout_ms / 1000;
	until.tv_nsec += (long)(timeout_ms % 1000) * 1000000L;
	if (until.tv_nsec >= 1000000000L) {
		until.tv_sec++;
		until.tv_nsec -= 1000000000L;
	}
	pthread_mutex_lock(&call->pc_mtx);
	while (!call->pc_done && rc == 0)
		rc = pthread_cond_timedwait(&call->pc_cond, &call->pc_mtx,
		    &until);
	if (call->pc_done)
		*reply = call->pc_reply;
	else
		snprintf(reply->pr_detail, sizeof(reply->pr_detail),
		    "the main loop did not answer in %d ms", timeout_ms);
	rc = call->pc_done ? 0 : -1;
	pthread_mutex_unlock(&call->pc_mtx);
	loop_call_release(call);
	return rc;
}

/* (2): grant the simulator its next window once it used the last. */
static int
loop_grant(struct probed *pd, int64_t *last_hb_wall)
{
	int64_t	next, dl, now = dds_time();

	if (pd->pd_rig_hardware) {
		if (now - *last_hb_wall < LOOP_HEARTBEAT_NS)
			return 0;
		*last_hb_wall = now;
		return rig_heartbeat(pd->pd_rig, -1);
	}
	/*
	 * No time while a trial waits for its sample: the simulator would
	 * run on and send samples before the trial could start recording.
	 */
	if (loop_trial_active(pd) && pd->pd_trial.tr_state != TRIAL_S_LOADING &&
	    pd->pd_trial.tr_preflight[0] == '\0' &&
	    pd->pd_complete_ns >= pd->pd_granted_ns) {
		/* The rig's clock may be ahead of our last grant (a rig that
		 * served another daemon before): grant from where it is. */
		next = pd->pd_complete_ns + PROBED_GRANT_NS;
		next -= next % PROBED_GRANT_NS;
		dl = trial_next_deadline(&pd->pd_trial);
		if (dl > pd->pd_complete_ns && dl < next)
			next = dl;
		pd->pd_granted_ns = next;
		*last_hb_wall = now;
		pd->pd_grant_wall = now;
		return rig_heartbeat(pd->pd_rig, next);
	}
	if (now - *last_hb_wall >= LOOP_HEARTBEAT_NS) {
		*last_hb_wall = now;
		return rig_heartbeat(pd->pd_rig, pd->pd_granted_ns);
	}
	return 0;
}

/*
 * The database refused a write: stop motion, fault the trial (what is
 * committed stays), pause the campaign, keep serving.  Never a crash.
 */
static void
loop_store_failed(struct probed *pd, const char *what)
{
	char	why[300];

	snprintf(why, sizeof(why), "database %.160s: %s: %.100s",
	    pd->pd_cfg.pc_db, what, pd->pd_store_failed ?
	    pd->pd_store_errmsg : store_errmsg(pd->pd_store));
	log_warnx("%s; motion stopped", why);
	(void)rig_stop_all(pd->pd_rig);
	if (loop_trial_active(pd))
		trial_rig_fault(pd, &pd->pd_trial, pd->pd_complete_ns, why);
	pd->pd_camp.pca_paused = 1;
	snprintf(pd->pd_camp.pca_reason, sizeof(pd->pd_camp.pca_reason),
	    "%.150s", why);
	snprintf(pd->pd_error, sizeof(pd->pd_error), "%s", why);
	pd->pd_store_failed = 0;
}

/*
 * (3): commit what this turn wrote once the transaction is LOOP_COMMIT_NS
 * of wall time old, or at once when force is set (a state change, an
 * operator command, an idle turn, the end).
 */
/* How long to wait for the rig: no longer than the open transaction may. */
static dds_duration_t
loop_timeout(const struct probed *pd)
{
	int64_t	left;

	if (!pd->pd_dirty || pd->pd_tx_wall == 0)
		return LOOP_WAIT;
	left = pd->pd_tx_wall + LOOP_COMMIT_NS - dds_time();
	if (left < DDS_MSECS(1))
		left = DDS_MSECS(1);
	return left < LOOP_WAIT ? left : LOOP_WAIT;
}

/* @retval 0 committed or nothing due, -1 a write or the commit failed */
static int
loop_commit(struct probed *pd, int force)
{
	int64_t	now = dds_time();
	int	rc = 0;

	if (pd->pd_store_failed) {
		loop_store_failed(pd, "write");
		rc = -1;
	}
	if (!pd->pd_dirty)
		return rc;
	if (pd->pd_tx_wall == 0)
		pd->pd_tx_wall = now;
	if (!force && now - pd->pd_tx_wall < LOOP_COMMIT_NS)
		return rc;
	pd->pd_dirty = 0;
	pd->pd_tx_wall = 0;
	if (store_commit(pd->pd_store) == -1) {
		loop_store_failed(pd, "commit");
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
	int64_t	now = dds_time();
	char	why[200];

	if (pd->pd_naudit_backlog > 0 && now >= pd->pd_audit_retry_wall &&
	    runner_audit_flush(pd) == -1)
		pd->pd_audit_retry_wall = now + LOOP_DB_CHECK_NS;
	if (pd->pd_db_lost || pd->pd_dbfile == NULL ||
	    now - pd->pd_db_check_wall < LOOP_DB_CHECK_NS)
		return;
	pd->pd_db_check_wall = now;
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

/*
 * A rig that stopped sending, or never started: DDS liveliness does not
 * fire for a writer that never appeared, so watch the force stream itself
 * (wall time: lease in real time, 5 x lease while the daemon grants).
 */
static void
loop_watch_silence(struct probed *pd)
{
	const struct trial	*t = &pd->pd_trial;
	int64_t			 now = dds_time(), lease;
	char			 why[128];

	if (t->tr_state != TRIAL_S_TARE && t->tr_state != TRIAL_S_INSERT &&
	    t->tr_state != TRIAL_S_HOLD && t->tr_state != TRIAL_S_RETRACT)
		return;
	if (t->tr_preflight[0] != '\0') {
		/*
		 * Waiting, not granting: nothing is due, and the silence is
		 * ours.  It counts from the end of the wait, so an abort during
		 * a failing pre-flight check ends the trial aborted, not
		 * "rig silent" (tests/faults.sh, preflight, on a busy machine).
		 */
		pd->pd_last_rx_wall = now;
		return;
	}
	lease = (int64_t)(pd->pd_cfg.pc_lease_s * 1e9);
	if (!pd->pd_rig_hardware)
		lease *= 5;
	/* Silence counts from the trial's start, and from our last grant. */
	if (pd->pd_last_rx_wall == 0 || pd->pd_last_rx_wall < pd->pd_trial_wall)
		pd->pd_last_rx_wall = pd->pd_trial_wall;
	if (!pd->pd_rig_hardware && pd->pd_last_rx_wall < pd->pd_grant_wall)
		pd->pd_last_rx_wall = pd->pd_grant_wall;
	if (now - pd->pd_last_rx_wall <= lease)
		return;
	snprintf(why, sizeof(why), "rig silent: no force sample for %.0f ms%s",
	    (double)(now - pd->pd_last_rx_wall) * 1e-6, t->tr_nforce == 0 ?
	    " (the stream never started)" : "");
	trial_rig_fault(pd, &pd->pd_trial, pd->pd_complete_ns, why);
}

/*
 * Wait for a rig to report and to match our writers.
 * @retval 0 there, 1 a stop was asked for first, -1 none came in time
 */
static int
loop_wait_rig(struct probed *pd)
{
	int64_t	until = dds_time() + (int64_t)(pd->pd_cfg.pc_rig_timeout_s * 1e9);

	log_info("waiting for a rig%s%s%s", pd->pd_cfg.pc_rig_id[0] ? " \"" : "",
	    pd->pd_cfg.pc_rig_id, pd->pd_cfg.pc_rig_id[0] ? "\"" : "");
	while (!pd->pd_rig_seen) {
		if (*pd->pd_stop)
			return 1;	/* asked to stop before a rig came */
		if (dds_time() > until) {
			log_warnx("no rig reported within %.0f s",
			    pd->pd_cfg.pc_rig_timeout_s);
			return -1;
		}
		loop_publish(pd);
		if (rig_wait(pd->pd_rig, LOOP_WAIT, &loop_cb, pd) == -1)
			return -1;
	}
	pd->pd_rig_alive = 1;
	if (rig_wait_matched(pd->pd_rig, until - dds_time()) == -1) {
		log_warnx("the rig does not subscribe to our commands");
		return -1;
	}
	return 0;
}

int
loop_run(struct probed *pd)
{
	int64_t		last_hb = 0, prev_complete, prev_trial;
	unsigned int	prev_transitions;
	int		n, ncmd;

	runner_restore_latch(pd);
	switch (loop_wait_rig(pd)) {
	case -1:
		return -1;
	case 1:
		return 0;
	default:
		break;
	}
	for (;;) {
		if (*pd->pd_stop)
			break;
		prev_complete = pd->pd_complete_ns;
		prev_trial = pd->pd_trial.tr_row.st_id;
		prev_transitions = pd->pd_trial.tr_transitions;
		if ((n = rig_wait(pd->pd_rig, loop_timeout(pd), &loop_cb,
		    pd)) == -1)
			return -1;
		ncmd = loop_drain_commands(pd);
		/* (1) */
		if (pd->pd_pend_t_ns > pd->pd_complete_ns &&
		    pd->pd_force_next >= pd->pd_pend_force &&
		    pd->pd_disp_next >= pd->pd_pend_disp)
			pd->pd_complete_ns = pd->pd_pend_t_ns;
		/*
		 * A simulated rig's data goes to the trial in time order up to
		 * complete time; a hardware rig's at once (real time: waiting
		 * for the next state would add up to 100 ms of latency).
		 */
		timeline_release(pd->pd_timeline, pd->pd_rig_hardware ?
		    INT64_MAX : pd->pd_complete_ns, &loop_tl_cb, pd);
		if (pd->pd_complete_ns > prev_complete)
			trial_tick(pd, &pd->pd_trial, pd->pd_complete_ns);
		loop_watch_silence(pd);
		trial_preflight_retry(pd, &pd->pd_trial);
		if (!pd->pd_db_lost && runner_step(pd) == -1)
			loop_store_failed(pd, "runner");
		loop_commit(pd, n == 0 || ncmd > 0 ||
		    pd->pd_trial.tr_row.st_id != prev_trial ||
		    pd->pd_trial.tr_transitions != prev_transitions);
		loop_watch_db(pd);
		if (loop_grant(pd, &last_hb) == -1)
			return -1;
		loop_publish(pd);
		if (pd->pd_cfg.pc_once && pd->pd_queue_empty)
			break;
	}
	/*
	 * Leave the rig at rest; say why the trial did not finish (one still
	 * waiting for its sample has not started: it stays pending).
	 */
	if (loop_trial_active(pd) && pd->pd_trial.tr_state == TRIAL_S_LOADING)
		(void)rig_stop_all(pd->pd_rig);
	else if (loop_trial_active(pd)) {
		(void)rig_stop_all(pd->pd_rig);
		if (store_begin(pd->pd_store) == 0) {
			(void)store_trial_finish(pd->pd_store,
			    pd->pd_trial.tr_row.st_id, "interrupted",
			    "the daemon was stopped by a signal",
			    pd->pd_complete_ns, NULL);
			(void)store_event(pd->pd_store, pd->pd_camp.pca_id,
			    pd->pd_trial.tr_row.st_id, pd->pd_complete_ns,
			    "trial_interrupted", "signal");
			pd->pd_dirty = 1;
		}
		log_info("trial %" PRId64 ": interrupted; motion stopped",
		    pd->pd_trial.tr_row.st_id);
	}
	loop_commit(pd, 1);
	return 0;
}
