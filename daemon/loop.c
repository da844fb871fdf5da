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
 * (3) One write transaction per loop turn: every sample taken in the turn
 *     is committed before the next wait.
 */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include <dds/dds.h>

#include "log.h"
#include "loop.h"
#include "probed.h"
#include "rig.h"
#include "runner.h"
#include "store.h"
#include "trial.h"

#define LOOP_WAIT		DDS_MSECS(50)
#define LOOP_HEARTBEAT_NS	DDS_MSECS(50)

static int
loop_trial_active(const struct probed *pd)
{
	enum trial_state	s = pd->pd_trial.tr_state;

	return s != TRIAL_S_IDLE && s != TRIAL_S_DONE;
}

static void
loop_on_force(void *arg, const probe_ForceSample *s, size_t n)
{
	struct probed	*pd = arg;
	char		 detail[96];
	size_t		 i;

	for (i = 0; i < n; i++) {
		if (pd->pd_force_next != 0 && s[i].seq != pd->pd_force_next) {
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
		pd->pd_last_force_t_ns = s[i].t_ns;
		pd->pd_last_force_n = s[i].force_n;
		trial_on_force(pd, &pd->pd_trial, s[i].seq, s[i].t_ns,
		    s[i].force_n);
	}
	pd->pd_nforce += (int64_t)n;
}

static void
loop_on_disp(void *arg, const probe_DisplacementField *f)
{
	struct probed	*pd = arg;

	pd->pd_disp_next = f->seq + 1;
	trial_on_disp(pd, &pd->pd_trial, f->seq, f->t_ns, &f->x_mm[0][0],
	    &f->y_mm[0][0]);
}

static void
loop_on_state(void *arg, const probe_SegmentState *s)
{
	struct probed	*pd = arg;

	memcpy(pd->pd_pos_mm, s->position_mm, sizeof(pd->pd_pos_mm));
	pd->pd_state_t_ns = s->t_ns;
	/* (1): this state completes time only once its data is in. */
	pd->pd_pend_t_ns = s->t_ns;
	pd->pd_pend_force = s->force_seq_next;
	pd->pd_pend_disp = s->disp_seq_next;
	trial_on_state(pd, &pd->pd_trial, s->t_ns, s->position_mm,
	    s->velocity_mm_s, s->completed_cmd_id);
}

static void
loop_on_status(void *arg, const probe_RigStatus *s)
{
	struct probed	*pd = arg;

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
	if (s->fault[0] != '\0' && loop_trial_active(pd) &&
	    pd->pd_trial.tr_reason[0] == '\0') {
		snprintf(pd->pd_trial.tr_reason, sizeof(pd->pd_trial.tr_reason),
		    "rig fault: %s", s->fault);
		(void)trial_fsm(pd, &pd->pd_trial, TRIAL_EV_FAULT, s->t_ns);
	}
	if (s->sample_loaded)
		trial_on_sample(pd, &pd->pd_trial, s->sample_id, s->last_cmd_id,
		    s->t_ns);
	snprintf(pd->pd_sample_id, sizeof(pd->pd_sample_id), "%s",
	    s->sample_id);
}

static const struct rig_cb loop_cb = {
	.rc_force = loop_on_force,
	.rc_disp = loop_on_disp,
	.rc_state = loop_on_state,
	.rc_status = loop_on_status,
};

/* Build and publish the status snapshot. */
static void
loop_publish(struct probed *pd)
{
	const struct trial	*t = &pd->pd_trial;
	struct status_snap	 s;

	memset(&s, 0, sizeof(s));
	snprintf(s.ss_state, sizeof(s.ss_state), "%s", !pd->pd_rig_seen ?
	    "waiting_rig" : pd->pd_camp.pca_id != 0 ? "running" : "idle");
	snprintf(s.ss_rig_id, sizeof(s.ss_rig_id), "%s", rig_id(pd->pd_rig));
	if (pd->pd_rig_seen)
		snprintf(s.ss_rig_kind, sizeof(s.ss_rig_kind), "%s",
		    pd->pd_rig_hardware ? "hardware" : "simulated");
	s.ss_campaign_id = pd->pd_camp.pca_id;
	if (s.ss_campaign_id != 0) {
		snprintf(s.ss_campaign_name, sizeof(s.ss_campaign_name), "%s",
		    pd->pd_camp.pca_spec.cs_name);
		snprintf(s.ss_campaign_status, sizeof(s.ss_campaign_status),
		    "running");
		s.ss_trials_done = pd->pd_camp.pca_done;
		s.ss_trials_total = pd->pd_camp.pca_total;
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
	status_publish(&pd->pd_status, &s);
}

/* Take the commands other threads posted. */
static void
loop_drain_commands(struct probed *pd)
{
	struct probed_cmdq	*q = &pd->pd_cmdq;
	struct probed_cmd	 c;

	for (;;) {
		pthread_mutex_lock(&q->cq_mtx);
		if (q->cq_len == 0) {
			pthread_mutex_unlock(&q->cq_mtx);
			return;
		}
		c = q->cq_ring[q->cq_head];
		q->cq_head = (q->cq_head + 1) % PROBED_CMDQ_LEN;
		q->cq_len--;
		pthread_mutex_unlock(&q->cq_mtx);
		switch (c.pcmd_type) {
		case PROBED_CMD_QUIT:
			*pd->pd_stop = 1;
			break;
		case PROBED_CMD_WAKE:
		case PROBED_CMD_NONE:
			break;
		default:
			log_warnx("loop: unknown command %d", (int)c.pcmd_type);
			break;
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
	if (loop_trial_active(pd) && pd->pd_complete_ns >= pd->pd_granted_ns) {
		next = pd->pd_granted_ns + PROBED_GRANT_NS;
		next -= next % PROBED_GRANT_NS;
		dl = trial_next_deadline(&pd->pd_trial);
		if (dl > pd->pd_complete_ns && dl < next)
			next = dl;
		pd->pd_granted_ns = next;
		*last_hb_wall = now;
		return rig_heartbeat(pd->pd_rig, next);
	}
	if (now - *last_hb_wall >= LOOP_HEARTBEAT_NS) {
		*last_hb_wall = now;
		return rig_heartbeat(pd->pd_rig, pd->pd_granted_ns);
	}
	return 0;
}

static int
loop_commit(struct probed *pd)
{
	if (!pd->pd_dirty)
		return 0;
	pd->pd_dirty = 0;
	if (store_commit(pd->pd_store) == -1) {
		log_warnx("store: commit: %s", store_errmsg(pd->pd_store));
		return -1;
	}
	return 0;
}

/* Wait for a rig to report and to match our writers. */
static int
loop_wait_rig(struct probed *pd)
{
	int64_t	until = dds_time() + (int64_t)(pd->pd_cfg.pc_rig_timeout_s * 1e9);

	log_info("waiting for a rig%s%s%s", pd->pd_cfg.pc_rig_id[0] ? " \"" : "",
	    pd->pd_cfg.pc_rig_id, pd->pd_cfg.pc_rig_id[0] ? "\"" : "");
	while (!pd->pd_rig_seen) {
		if (*pd->pd_stop)
			return -1;
		if (dds_time() > until) {
			log_warnx("no rig reported within %.0f s",
			    pd->pd_cfg.pc_rig_timeout_s);
			return -1;
		}
		loop_publish(pd);
		if (rig_wait(pd->pd_rig, LOOP_WAIT, &loop_cb, pd) == -1)
			return -1;
	}
	if (rig_wait_matched(pd->pd_rig, until - dds_time()) == -1) {
		log_warnx("the rig does not subscribe to our commands");
		return -1;
	}
	return 0;
}

int
loop_run(struct probed *pd)
{
	int64_t	last_hb = 0, prev_complete;

	if (loop_wait_rig(pd) == -1)
		return -1;
	for (;;) {
		if (*pd->pd_stop)
			break;
		prev_complete = pd->pd_complete_ns;
		if (rig_wait(pd->pd_rig, LOOP_WAIT, &loop_cb, pd) == -1)
			return -1;
		loop_drain_commands(pd);
		/* (1) */
		if (pd->pd_pend_t_ns > pd->pd_complete_ns &&
		    pd->pd_force_next >= pd->pd_pend_force &&
		    pd->pd_disp_next >= pd->pd_pend_disp)
			pd->pd_complete_ns = pd->pd_pend_t_ns;
		if (pd->pd_complete_ns > prev_complete)
			trial_tick(pd, &pd->pd_trial, pd->pd_complete_ns);
		if (runner_step(pd) == -1)
			return -1;
		if (loop_commit(pd) == -1)
			return -1;
		if (loop_grant(pd, &last_hb) == -1)
			return -1;
		loop_publish(pd);
		if (pd->pd_cfg.pc_once && pd->pd_queue_empty)
			break;
	}
	/* Leave the rig at rest. */
	if (loop_trial_active(pd))
		(void)rig_stop_all(pd->pd_rig);
	return loop_commit(pd);
}
