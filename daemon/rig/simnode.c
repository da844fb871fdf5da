/*
 * simnode.c -- serve the rig side of the topic contract from the model:
 * the built-in simulator is a rig like any other.
 *
 * Owns the model, a rig-side topics_set and the command queue.  Design
 * notes:
 * (1) Simulated time.  The node's clock is the model's.  It advances only
 *     up to the daemon's latest time grant (Heartbeat.grant_until_ns), and
 *     only once it holds every command the daemon had sent when it wrote
 *     that heartbeat (Heartbeat.last_cmd_id).  Commands therefore take
 *     effect at the start of a grant, at the same simulated time in every
 *     run: the same seed gives the same data, whatever the machine's speed.
 *     With sc_pace > 0 it also waits for the wall clock (x sc_pace).
 * (2) Motion buffer.  Commands execute in cmd_id order.  A move whose
 *     after_cmd_id has not completed waits at the head of the queue, so a
 *     daemon can queue the next reciprocal stroke and have it start the
 *     millisecond the previous one ends, as the paper's protocol wants (no
 *     pause between moves).  A stop-all overtakes the queue and empties it.
 * (3) Publication order per step: force, displacement, then segment state.
 *     A SegmentState carries force_seq_next/disp_seq_next, so a daemon that
 *     holds the state also knows which data must have arrived before it.
 * (4) Rig-side interlocks, as a hardware bridge must have them: a raw force
 *     above sc_force_limit_n stops every segment and latches; while
 *     latched only outward moves run, until CMD_ACK_SAFETY.  A move beyond
 *     sc_max_travel_mm, or one that would put a segment more than
 *     sc_max_lead_mm ahead of another, is refused (completed at once,
 *     without moving).  In free-running mode (hardware-like) a heartbeat
 *     missing for its watchdog_ms stops every segment.
 * (5) Sessions.  A daemon numbers its commands from 1 in each session; a
 *     command or heartbeat of a new session means a new daemon: stop every
 *     segment and forget the old session's queue, ids and grant.  Each
 *     start of the node has a random incarnation, announced in RigStatus;
 *     commands and heartbeats addressed to another incarnation (meant for
 *     the rig before a restart) are ignored, so a restarted rig never runs
 *     its predecessor's moves nor takes its predecessor's time grant.
 */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <dds/dds.h>

#include "ids.h"
#include "log.h"
#include "model.h"
#include "simnode.h"
#include "topics.h"

#define SIM_PERIOD_NS		INT64_C(100000000)	/* state and PIV: 10 Hz */
#define SIM_STATUS_NS		INT64_C(1000000000)	/* rig status: 1 Hz */
#define SIM_MS_NS		INT64_C(1000000)
#define SIM_QUEUE_MAX		1024
#define SIM_TAKE_MAX		64
#define SIM_LAG_NS		INT64_C(20000000)	/* hardware-like: command lag */
#define SIM_PACED_MS		10	/* paced: force published every 10 ms */

const char *const simnode_fault_names[SIMNODE_F_N] = {
	"none", "dropout", "silent", "stuck", "spike", "nan", "gap", "dup",
	"backwards", "nostart"
};

struct simnode {
	struct simnode_config	 sn_cfg;
	struct model		*sn_model;
	struct topics_set	 sn_ts;
	dds_entity_t		 sn_ws;
	dds_entity_t		 sn_rc_cmd, sn_rc_hb;
	dds_entity_t		 sn_gc_stop;
	pthread_t		 sn_thread;
	int			 sn_thread_started;

	/* the clock and the grant, see (1) */
	int64_t			 sn_now_ns;
	int64_t			 sn_grant_ns;
	uint64_t		 sn_need_cmd_id;
	uint64_t		 sn_have_cmd_id;	/* highest cmd_id received */
	int64_t			 sn_wall0_ns;		/* pace: wall time at sim 0 */
	int64_t			 sn_sim0_ns;

	/* the motion buffer, see (2) */
	probe_SegmentCommand	 sn_queue[SIM_QUEUE_MAX];
	size_t			 sn_qhead, sn_qlen;
	uint64_t		 sn_active[MODEL_NSEG];	/* cmd_id being executed */
	uint64_t		 sn_completed[MODEL_NSEG];
	uint64_t		 sn_last_cmd_id;	/* last command accepted */
	uint64_t		 sn_session;		/* the daemon's, see (5) */
	uint64_t		 sn_incarnation;	/* ours, random per start */
	int64_t			 sn_status_wall_ns;	/* last status, wall */
	int			 sn_announce;		/* publish status and state now */
	double			 sn_target_mm[MODEL_NSEG];
	double			 sn_speed_mm_s[MODEL_NSEG];

	/* what is published, see (3) */
	probe_ForceSample	 sn_batch[probe_FORCE_BATCH_MAX];
	uint32_t		 sn_nbatch;
	uint64_t		 sn_force_seq;
	uint64_t		 sn_disp_seq;
	int64_t			 sn_state_t_ns;		/* last state published */
	int64_t			 sn_status_t_ns;
	uint32_t		 sn_sample_index;
	int			 sn_sample_loaded;
	char			 sn_sample_id[65];
	char			 sn_fault[129];

	/* (4) */
	int			 sn_latched;
	int64_t			 sn_hb_wall_ns;		/* last heartbeat, wall */
	uint32_t		 sn_watchdog_ms;
	/* hardware-like motion: a trapezoidal profile per segment */
	double			 sn_v_mm_s[MODEL_NSEG];	/* profile speed now */
	int64_t			 sn_start_ns[MODEL_NSEG]; /* lag: starts here */
	/* faults on demand */
	int64_t			 sn_first_move_ns;	/* -1: none yet */
	int			 sn_fired[SIMNODE_MAX_FAULTS];
	int			 sn_stuck_seg;		/* -1: none */
	int			 sn_silent;
	_Atomic int		 sn_gone;	/* read by simnode_stop() */
	_Atomic int		 sn_stop_flag;	/* simnode_stop(), also when gone */
};

void
simnode_config_default(struct simnode_config *sc)
{
	sc->sc_accel_mm_s2 = 50.0;
	sc->sc_encoder_mm = 0.01;	/* the paper's actuator accuracy */
	sc->sc_force_limit_n = 5.0;
	sc->sc_max_travel_mm = 88.2;	/* the 86.2 mm box and a margin */
	sc->sc_max_lead_mm = 10.0;
	sc->sc_max_speed_mm_s = 20.0;	/* the actuators' top speed */
}

int
simnode_parse_fault(struct simnode_config *sc, const char *s, char *err,
    size_t errlen)
{
	struct simnode_fault	 f;
	const char		*at = strchr(s, '@');
	char			 kind[16], *end;
	size_t			 n = at != NULL ? (size_t)(at - s) : strlen(s);
	int			 k;

	memset(&f, 0, sizeof(f));
	if (n == 0 || n >= sizeof(kind)) {
		snprintf(err, errlen, "--fault: \"%s\" is not KIND@SECONDS", s);
		return -1;
	}
	memcpy(kind, s, n);
	kind[n] = '\0';
	for (k = 1; k < SIMNODE_F_N; k++)
		if (strcmp(kind, simnode_fault_names[k]) == 0)
			break;
	if (k == SIMNODE_F_N) {
		snprintf(err, errlen, "--fault: unknown kind \"%s\"", kind);
		return -1;
	}
	f.sf_kind = (enum simnode_fault_kind)k;
	if (at != NULL) {
		errno = 0;
		f.sf_at_s = strtod(at + 1, &end);
		if (errno != 0 || end == at + 1 || !(f.sf_at_s >= 0) ||
		    (*end != '\0' && *end != ':')) {
			snprintf(err, errlen, "--fault: bad time in \"%s\"", s);
			return -1;
		}
		if (*end == ':') {
			f.sf_arg = strtod(end + 1, &end);
			if (*end != '\0') {
				snprintf(err, errlen, "--fault: bad argument in "
				    "\"%s\"", s);
				return -1;
			}
		}
	} else if (f.sf_kind != SIMNODE_F_NOSTART) {
		snprintf(err, errlen, "--fault: %s needs @SECONDS", kind);
		return -1;
	}
	if (f.sf_kind == SIMNODE_F_STUCK && (f.sf_arg < 0 || f.sf_arg > 3)) {
		snprintf(err, errlen, "--fault: stuck needs a segment 0..3");
		return -1;
	}
	if (sc->sc_nfaults == SIMNODE_MAX_FAULTS) {
		snprintf(err, errlen, "--fault: at most %d", SIMNODE_MAX_FAULTS);
		return -1;
	}
	sc->sc_faults[sc->sc_nfaults++] = f;
	return 0;
}

static int64_t
simnode_wall_ns(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int
simnode_has_fault(const struct simnode *sn, enum simnode_fault_kind k)
{
	int	i;

	for (i = 0; i < sn->sn_cfg.sc_nfaults; i++)
		if (sn->sn_cfg.sc_faults[i].sf_kind == k)
			return 1;
	return 0;
}

/* --- publishing ----------------------------------------------------------- */

static int
simnode_flush_force(struct simnode *sn)
{
	probe_ForceBatch	fb;
	dds_return_t		rc;

	if (sn->sn_nbatch == 0)
		return 0;
	if (simnode_has_fault(sn, SIMNODE_F_NOSTART)) {
		sn->sn_nbatch = 0;	/* the stream that never starts */
		return 0;
	}
	memset(&fb, 0, sizeof(fb));
	snprintf(fb.rig_id, sizeof(fb.rig_id), "%s", sn->sn_cfg.sc_rig_id);
	fb.samples._buffer = sn->sn_batch;
	fb.samples._length = sn->sn_nbatch;
	fb.samples._maximum = probe_FORCE_BATCH_MAX;
	fb.samples._release = false;
	rc = dds_write(sn->sn_ts.ts_writer[TOPIC_FORCE], &fb);
	sn->sn_nbatch = 0;
	if (rc < 0) {
		log_warnx("simnode: write force: %s", dds_strretcode(rc));
		return -1;
	}
	return 0;
}

static int
simnode_publish_disp(struct simnode *sn)
{
	probe_DisplacementField	 df;
	double			 x[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	double			 y[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	dds_return_t		 rc;
	int			 a, r;

	memset(&df, 0, sizeof(df));
	snprintf(df.rig_id, sizeof(df.rig_id), "%s", sn->sn_cfg.sc_rig_id);
	df.t_ns = sn->sn_now_ns;
	df.seq = sn->sn_disp_seq;
	model_piv(sn->sn_model, x, y);
	for (a = 0; a < MODEL_PIV_AXIAL; a++)
		for (r = 0; r < MODEL_PIV_ROWS; r++) {
			df.x_mm[a][r] = x[a][r] * 1e3;
			df.y_mm[a][r] = y[a][r] * 1e3;
		}
	if ((rc = dds_write(sn->sn_ts.ts_writer[TOPIC_DISP], &df)) < 0) {
		log_warnx("simnode: write displacement: %s", dds_strretcode(rc));
		return -1;
	}
	sn->sn_disp_seq++;
	return 0;
}

static int
simnode_publish_state(struct simnode *sn)
{
	probe_SegmentState	ss;
	double			pos_m, vel_m_s;
	dds_return_t		rc;
	int			s, moving;

	if (simnode_flush_force(sn) == -1)
		return -1;
	memset(&ss, 0, sizeof(ss));
	snprintf(ss.rig_id, sizeof(ss.rig_id), "%s", sn->sn_cfg.sc_rig_id);
	ss.t_ns = sn->sn_now_ns;
	for (s = 0; s < MODEL_NSEG; s++) {
		moving = model_segment(sn->sn_model, s, &pos_m, &vel_m_s);
		ss.position_mm[s] = pos_m * 1e3;
		if (sn->sn_cfg.sc_hardware_like && sn->sn_cfg.sc_encoder_mm > 0)
			ss.position_mm[s] = round(ss.position_mm[s] /
			    sn->sn_cfg.sc_encoder_mm) * sn->sn_cfg.sc_encoder_mm;
		if (sn->sn_active[s] != 0)
			moving = 1;	/* lagging or ramping: not done */
		ss.velocity_mm_s[s] = vel_m_s * 1e3;
		ss.moving[s] = moving == 1;
		ss.completed_cmd_id[s] = sn->sn_completed[s];
	}
	ss.last_cmd_id = sn->sn_last_cmd_id;
	ss.session = sn->sn_session;
	ss.force_seq_next = sn->sn_force_seq;
	ss.disp_seq_next = sn->sn_disp_seq;
	if ((rc = dds_write(sn->sn_ts.ts_writer[TOPIC_STATE], &ss)) < 0) {
		log_warnx("simnode: write state: %s", dds_strretcode(rc));
		return -1;
	}
	sn->sn_state_t_ns = sn->sn_now_ns;
	return 0;
}

static int
simnode_publish_status(struct simnode *sn)
{
	probe_RigStatus	rs;
	dds_return_t	rc;

	memset(&rs, 0, sizeof(rs));
	snprintf(rs.rig_id, sizeof(rs.rig_id), "%s", sn->sn_cfg.sc_rig_id);
	rs.kind = sn->sn_cfg.sc_hardware_like ? probe_RIG_HARDWARE :
	    probe_RIG_SIMULATED;
	rs.t_ns = sn->sn_now_ns;
	rs.sample_loaded = sn->sn_sample_loaded;
	snprintf(rs.sample_id, sizeof(rs.sample_id), "%s", sn->sn_sample_id);
	rs.last_cmd_id = sn->sn_last_cmd_id;
	rs.session = sn->sn_session;
	rs.incarnation = sn->sn_incarnation;
	rs.safety_latched = sn->sn_latched;
	snprintf(rs.fault, sizeof(rs.fault), "%s", sn->sn_fault);
	/* What it can run: a daemon refuses plans beyond (contract (10)). */
	rs.max_travel_mm = sn->sn_cfg.sc_max_travel_mm;
	rs.max_lead_mm = sn->sn_cfg.sc_max_lead_mm;
	rs.max_speed_mm_s = sn->sn_cfg.sc_max_speed_mm_s;
	if ((rc = dds_write(sn->sn_ts.ts_writer[TOPIC_STATUS], &rs)) < 0) {
		log_warnx("simnode: write status: %s", dds_strretcode(rc));
		return -1;
	}
	sn->sn_status_t_ns = sn->sn_now_ns;
	sn->sn_status_wall_ns = simnode_wall_ns();
	return 0;
}

/* --- commands ----------------------------------------------------------------- */

static int
simnode_completed(const struct simnode *sn, uint64_t cmd_id)
{
	int	s;

	if (cmd_id == 0)
		return 1;
	for (s = 0; s < MODEL_NSEG; s++)
		if (sn->sn_completed[s] >= cmd_id)
			return 1;
	return 0;
}

/* (4): may this move run?  @retval 0 yes, -1 refused (logged) */
static int
simnode_move_ok(struct simnode *sn, const probe_SegmentCommand *c)
{
	double	pos[MODEL_NSEG], p, v, lo, hi;
	int	s;

	for (s = 0; s < MODEL_NSEG; s++) {
		(void)model_segment(sn->sn_model, s, &p, &v);
		pos[s] = sn->sn_active[s] ? sn->sn_target_mm[s] : p * 1e3;
	}
	if (c->segment < probe_SEG_ALL || c->segment >= MODEL_NSEG ||
	    !isfinite(c->target_mm) || c->target_mm < 0 ||
	    c->target_mm > sn->sn_cfg.sc_max_travel_mm) {
		log_warnx("simnode: interlock: command %" PRIu64 " refused: "
		    "target %.3f mm outside [0, %.1f]", c->cmd_id, c->target_mm,
		    sn->sn_cfg.sc_max_travel_mm);
		return -1;
	}
	if (!isfinite(c->speed_mm_s) || c->speed_mm_s <= 0 ||
	    (sn->sn_cfg.sc_max_speed_mm_s > 0 &&
	    c->speed_mm_s > sn->sn_cfg.sc_max_speed_mm_s)) {
		log_warnx("simnode: interlock: command %" PRIu64 " refused: "
		    "speed %.3f mm/s outside (0, %.1f]", c->cmd_id,
		    c->speed_mm_s, sn->sn_cfg.sc_max_speed_mm_s);
		return -1;
	}
	for (s = 0; s < MODEL_NSEG; s++) {
		if (c->segment == probe_SEG_ALL || c->segment == s) {
			if (sn->sn_latched && c->target_mm > pos[s] + 1e-9) {
				log_warnx("simnode: interlock: command %" PRIu64
				    " refused: safety latched, only outward "
				    "moves", c->cmd_id);
				return -1;
			}
			pos[s] = c->target_mm;
		}
	}
	lo = hi = pos[0];
	for (s = 1; s < MODEL_NSEG; s++) {
		lo = fmin(lo, pos[s]);
		hi = fmax(hi, pos[s]);
	}
	if (hi - lo > sn->sn_cfg.sc_max_lead_mm + 1e-9) {
		log_warnx("simnode: interlock: command %" PRIu64 " refused: a "
		    "segment would lead by %.3f mm", c->cmd_id, hi - lo);
		return -1;
	}
	return 0;
}

static void
simnode_do_move(struct simnode *sn, const probe_SegmentCommand *c)
{
	int	s, lo, hi;

	lo = c->segment == probe_SEG_ALL ? 0 : c->segment;
	hi = c->segment == probe_SEG_ALL ? MODEL_NSEG - 1 : c->segment;
	if (sn->sn_first_move_ns < 0)
		sn->sn_first_move_ns = sn->sn_now_ns;
	if (simnode_move_ok(sn, c) == -1) {
		for (s = lo; s <= hi; s++)
			sn->sn_completed[s] = c->cmd_id;
		return;
	}
	for (s = lo; s <= hi; s++) {
		if (s == sn->sn_stuck_seg)
			continue;	/* stuck: it never moves again */
		if (sn->sn_cfg.sc_hardware_like) {
			/* Lag and ramp: simnode_profile() drives the model. */
			sn->sn_active[s] = c->cmd_id;
			sn->sn_target_mm[s] = c->target_mm;
			sn->sn_speed_mm_s[s] = c->speed_mm_s;
			sn->sn_start_ns[s] = sn->sn_now_ns + SIM_LAG_NS;
			sn->sn_v_mm_s[s] = 0;
			continue;
		}
		if (model_move(sn->sn_model, s, c->target_mm * 1e-3,
		    c->speed_mm_s * 1e-3) == -1) {
			log_warnx("simnode: command %" PRIu64 " refused: segment "
			    "%d to %.3f mm at %.3f mm/s", c->cmd_id, s,
			    c->target_mm, c->speed_mm_s);
			sn->sn_completed[s] = c->cmd_id;
			continue;
		}
		sn->sn_active[s] = c->cmd_id;
		sn->sn_target_mm[s] = c->target_mm;
		sn->sn_speed_mm_s[s] = c->speed_mm_s;
	}
}

static void
simnode_do_stop(struct simnode *sn, uint64_t cmd_id)
{
	int	s;

	model_stop_all(sn->sn_model);
	for (s = 0; s < MODEL_NSEG; s++) {
		/*
		 * A stop-all command completes what it ended; a stop the rig
		 * makes by itself (cmd_id 0: interlock, watchdog, fault) does
		 * not pretend any move reached its target.
		 */
		if (cmd_id != 0) {
			sn->sn_active[s] = 0;
			sn->sn_completed[s] = cmd_id;
		} else if (sn->sn_active[s] != 0) {
			double	pos, vel;

			(void)model_segment(sn->sn_model, s, &pos, &vel);
			sn->sn_target_mm[s] = pos * 1e3;	/* held here */
			sn->sn_active[s] = 0;
		}
		sn->sn_v_mm_s[s] = 0;
	}
	if (cmd_id == 0)
		sn->sn_qhead = sn->sn_qlen = 0;	/* queued moves are void too */
}

static void
simnode_do_new_sample(struct simnode *sn)
{
	struct model_sample	ms;

	model_new_sample(sn->sn_model, sn->sn_sample_index, &ms);
	snprintf(sn->sn_sample_id, sizeof(sn->sn_sample_id),
	    "sim-%016" PRIx64 "-%04u", sn->sn_cfg.sc_seed,
	    sn->sn_sample_index);
	sn->sn_sample_index++;
	sn->sn_sample_loaded = 1;
	memset(sn->sn_active, 0, sizeof(sn->sn_active));
	log_debug("simnode: sample %s: G %.0f Pa, tau %.1f s", sn->sn_sample_id,
	    ms.ms_shear_modulus_pa, ms.ms_relax_time_s);
}

/*
 * Execute what the queue allows now, see (2).
 * @retval 1 the rig status changed (a new sample)
 */
static int
simnode_execute(struct simnode *sn)
{
	probe_SegmentCommand	*c;
	size_t			 i;
	int			 changed = 0;

	/* A stop-all anywhere in the queue overtakes everything before it. */
	for (i = 0; i < sn->sn_qlen; i++) {
		c = &sn->sn_queue[(sn->sn_qhead + i) % SIM_QUEUE_MAX];
		if (c->kind == probe_CMD_STOP_ALL) {
			simnode_do_stop(sn, c->cmd_id);
			sn->sn_last_cmd_id = c->cmd_id;
			sn->sn_qhead = (sn->sn_qhead + i + 1) % SIM_QUEUE_MAX;
			sn->sn_qlen -= i + 1;
			i = (size_t)-1;
		}
	}
	while (sn->sn_qlen > 0) {
		c = &sn->sn_queue[sn->sn_qhead];
		if (c->kind == probe_CMD_MOVE) {
			if (!simnode_completed(sn, c->after_cmd_id))
				break;
			simnode_do_move(sn, c);
		} else if (c->kind == probe_CMD_NEW_SAMPLE) {
			simnode_do_new_sample(sn);
			changed = 1;
		} else if (c->kind == probe_CMD_ACK_SAFETY) {
			if (sn->sn_latched)
				log_info("simnode: safety latch acknowledged");
			sn->sn_latched = 0;
			sn->sn_fault[0] = '\0';
			changed = 1;
		}
		sn->sn_last_cmd_id = c->cmd_id;
		sn->sn_qhead = (sn->sn_qhead + 1) % SIM_QUEUE_MAX;
		sn->sn_qlen--;
	}
	return changed;
}

/* (5): a new daemon session. */
static void
simnode_session(struct simnode *sn, uint64_t session)
{
	int	s;

	if (session == sn->sn_session)
		return;
	if (sn->sn_session != 0) {
		log_info("simnode: a new daemon session: stopping, forgetting "
		    "the old commands");
		model_stop_all(sn->sn_model);
	}
	sn->sn_session = session;
	sn->sn_qhead = sn->sn_qlen = 0;
	sn->sn_have_cmd_id = sn->sn_need_cmd_id = sn->sn_last_cmd_id = 0;
	for (s = 0; s < MODEL_NSEG; s++)
		sn->sn_active[s] = sn->sn_completed[s] = 0;
	sn->sn_grant_ns = sn->sn_now_ns;
	sn->sn_announce = 1;	/* tell the new daemon where the clock is */
	/* A watchdog or model fault was the old daemon's; a latch is not. */
	if (!sn->sn_latched)
		sn->sn_fault[0] = '\0';
}

/* Take every command and heartbeat waiting. */
static int
simnode_take(struct simnode *sn)
{
	void			*ptrs[SIM_TAKE_MAX];
	dds_sample_info_t	 info[SIM_TAKE_MAX];
	const probe_SegmentCommand *c;
	const probe_Heartbeat	*hb;
	int			 n, i;

	for (;;) {
		ptrs[0] = NULL;
		n = dds_take(sn->sn_rc_cmd, ptrs, info, SIM_TAKE_MAX,
		    SIM_TAKE_MAX);
		if (n < 0) {
			log_warnx("simnode: take commands: %s", dds_strretcode(n));
			return -1;
		}
		for (i = 0; i < n; i++) {
			c = ptrs[i];
			if (!info[i].valid_data ||
			    strcmp(c->rig_id, sn->sn_cfg.sc_rig_id) != 0)
				continue;
			if (c->rig_incarnation != sn->sn_incarnation) {
				log_info("simnode: command %" PRIu64 " was "
				    "meant for another incarnation: ignored",
				    c->cmd_id);
				continue;
			}
			simnode_session(sn, c->session);
			if (c->cmd_id <= sn->sn_have_cmd_id)
				continue;	/* a duplicate: already queued */
			if (sn->sn_qlen == SIM_QUEUE_MAX) {
				log_warnx("simnode: command queue full, "
				    "command %" PRIu64 " dropped", c->cmd_id);
				continue;
			}
			sn->sn_queue[(sn->sn_qhead + sn->sn_qlen) %
			    SIM_QUEUE_MAX] = *c;
			sn->sn_qlen++;
			sn->sn_have_cmd_id = c->cmd_id;
		}
		if (n > 0)
			dds_return_loan(sn->sn_rc_cmd, ptrs, n);
		if (n < SIM_TAKE_MAX)
			break;
	}
	ptrs[0] = NULL;
	n = dds_take(sn->sn_rc_hb, ptrs, info, SIM_TAKE_MAX, SIM_TAKE_MAX);
	if (n < 0) {
		log_warnx("simnode: take heartbeat: %s", dds_strretcode(n));
		return -1;
	}
	for (i = 0; i < n; i++) {
		hb = ptrs[i];
		if (!info[i].valid_data ||
		    strcmp(hb->rig_id, sn->sn_cfg.sc_rig_id) != 0 ||
		    hb->rig_incarnation != sn->sn_incarnation)
			continue;
		simnode_session(sn, hb->session);
		if (hb->grant_until_ns > sn->sn_grant_ns)
			sn->sn_grant_ns = hb->grant_until_ns;
		if (hb->last_cmd_id > sn->sn_need_cmd_id)
			sn->sn_need_cmd_id = hb->last_cmd_id;
		sn->sn_hb_wall_ns = simnode_wall_ns();
		sn->sn_watchdog_ms = hb->watchdog_ms;
	}
	if (n > 0)
		dds_return_loan(sn->sn_rc_hb, ptrs, n);
	return 0;
}

/* --- advancing the model --------------------------------------------------------- */

/* Whole ms until the first moving segment should reach its target. */
static int64_t
simnode_ms_to_completion(const struct simnode *sn)
{
	double	pos_m, vel, rem_s, best = INFINITY;
	int	s;

	for (s = 0; s < MODEL_NSEG; s++) {
		if (sn->sn_active[s] == 0 || s == sn->sn_stuck_seg)
			continue;
		if (sn->sn_cfg.sc_hardware_like)
			return 10;	/* the profile is updated every 10 ms */
		(void)model_segment(sn->sn_model, s, &pos_m, &vel);
		rem_s = fabs(sn->sn_target_mm[s] - pos_m * 1e3) /
		    sn->sn_speed_mm_s[s];
		if (rem_s < best)
			best = rem_s;
	}
	if (isinf(best))
		return INT64_MAX;
	best = ceil(best * 1e3 - 1e-6);
	return best < 1 ? 1 : (int64_t)best;
}

/*
 * Pace: sleep until the wall clock has caught up with simulated time.
 * Time spent waiting (no grant, a daemon that idled or paused) is not
 * banked: a simulator more than SIM_PACE_SLACK_NS behind the wall clock
 * takes the wall clock as its new origin, so that motion after an idle
 * spell runs at the pace again instead of flat out.
 */
#define SIM_PACE_SLACK_NS	INT64_C(50000000)

static void
simnode_pace(struct simnode *sn)
{
	int64_t	due, now;

	if (sn->sn_cfg.sc_pace <= 0)
		return;
	due = sn->sn_wall0_ns + (int64_t)((double)(sn->sn_now_ns -
	    sn->sn_sim0_ns) / sn->sn_cfg.sc_pace);
	now = simnode_wall_ns();
	if (due < now - SIM_PACE_SLACK_NS) {
		sn->sn_wall0_ns = now;
		sn->sn_sim0_ns = sn->sn_now_ns;
		return;
	}
	if (due > now)
		dds_sleepfor(due - now);
}

/* Mark completed moves; @retval 1 if any completed. */
static int
simnode_check_completion(struct simnode *sn)
{
	double	pos, vel;
	int	s, any = 0;

	for (s = 0; s < MODEL_NSEG; s++) {
		if (sn->sn_active[s] == 0 || s == sn->sn_stuck_seg)
			continue;
		if (model_segment(sn->sn_model, s, &pos, &vel) != 0)
			continue;
		if (sn->sn_cfg.sc_hardware_like &&
		    (sn->sn_now_ns < sn->sn_start_ns[s] ||
		    fabs(pos * 1e3 - sn->sn_target_mm[s]) > 1e-6))
			continue;	/* lagging, or between profile steps */
		sn->sn_completed[s] = sn->sn_active[s];
		sn->sn_active[s] = 0;
		any = 1;
	}
	return any;
}

/*
 * Hardware-like motion: after the command lag, each segment ramps its
 * speed at the acceleration limit and slows down to stop at its target
 * (a trapezoidal profile), re-commanded every 10 ms.
 */
static void
simnode_profile(struct simnode *sn)
{
	double	pos, vel, d, a = sn->sn_cfg.sc_accel_mm_s2, dt = 0.010, v;
	int	s;

	for (s = 0; s < MODEL_NSEG; s++) {
		if (sn->sn_active[s] == 0 || s == sn->sn_stuck_seg ||
		    sn->sn_now_ns < sn->sn_start_ns[s])
			continue;
		(void)model_segment(sn->sn_model, s, &pos, &vel);
		d = fabs(sn->sn_target_mm[s] - pos * 1e3);
		v = fmin(sn->sn_speed_mm_s[s], sn->sn_v_mm_s[s] + a * dt);
		v = fmin(v, sqrt(2 * a * d) + a * dt);
		if (v < 0.05)
			v = 0.05;
		sn->sn_v_mm_s[s] = v;
		(void)model_move(sn->sn_model, s, sn->sn_target_mm[s] * 1e-3,
		    v * 1e-3);
	}
}

/* Faults on demand due by rig time t_ns: is fault i due? */
static int
simnode_fault_due(const struct simnode *sn, int i, int64_t t_ns)
{
	const struct simnode_fault	*f = &sn->sn_cfg.sc_faults[i];

	return !sn->sn_fired[i] && sn->sn_first_move_ns >= 0 &&
	    t_ns >= sn->sn_first_move_ns + (int64_t)(f->sf_at_s * 1e9);
}

/* Time-triggered faults: dropout, silence, a stuck segment. */
static void
simnode_faults_now(struct simnode *sn)
{
	double	pos, vel;
	int	i;

	for (i = 0; i < sn->sn_cfg.sc_nfaults; i++) {
		if (!simnode_fault_due(sn, i, sn->sn_now_ns))
			continue;
		switch (sn->sn_cfg.sc_faults[i].sf_kind) {
		case SIMNODE_F_DROPOUT:
			log_warnx("simnode: fault: dropout (leaving the domain)");
			sn->sn_gone = 1;
			break;
		case SIMNODE_F_SILENT:
			log_warnx("simnode: fault: silent from now on");
			sn->sn_silent = 1;
			break;
		case SIMNODE_F_STUCK:
			sn->sn_stuck_seg = (int)sn->sn_cfg.sc_faults[i].sf_arg;
			(void)model_segment(sn->sn_model, sn->sn_stuck_seg,
			    &pos, &vel);
			(void)model_move(sn->sn_model, sn->sn_stuck_seg, pos,
			    1e-3);
			log_warnx("simnode: fault: segment %d stuck at %.3f mm",
			    sn->sn_stuck_seg, pos * 1e3);
			break;
		default:
			continue;	/* sample faults: simnode_faults_sample() */
		}
		sn->sn_fired[i] = 1;
	}
}

/*
 * Sample-triggered faults on the batch entry i (just written), and the
 * rig-side force interlock (4).  @retval entries added (a duplicate)
 */
static uint32_t
simnode_faults_sample(struct simnode *sn, uint32_t i)
{
	probe_ForceSample	*fs = &sn->sn_batch[i];
	uint32_t		 added = 0;
	int			 f;

	for (f = 0; f < sn->sn_cfg.sc_nfaults; f++) {
		if (!simnode_fault_due(sn, f, fs->t_ns))
			continue;
		switch (sn->sn_cfg.sc_faults[f].sf_kind) {
		case SIMNODE_F_SPIKE:
			fs->force_n = sn->sn_cfg.sc_faults[f].sf_arg;
			break;
		case SIMNODE_F_NAN:
			fs->force_n = NAN;
			break;
		case SIMNODE_F_GAP:
			fs->seq = sn->sn_force_seq++;	/* one seq never sent */
			break;
		case SIMNODE_F_BACKWARDS:
			fs->t_ns -= 5 * SIM_MS_NS;
			break;
		case SIMNODE_F_DUP:
			if (i + 1 < probe_FORCE_BATCH_MAX) {
				sn->sn_batch[i + 1] = *fs;
				added = 1;
			}
			break;
		default:
			continue;
		}
		sn->sn_fired[f] = 1;
		log_warnx("simnode: fault: %s at seq %" PRIu64,
		    simnode_fault_names[sn->sn_cfg.sc_faults[f].sf_kind],
		    fs->seq);
	}
	if (!sn->sn_latched && isfinite(fs->force_n) &&
	    fs->force_n > sn->sn_cfg.sc_force_limit_n) {
		simnode_do_stop(sn, 0);
		sn->sn_latched = 1;
		snprintf(sn->sn_fault, sizeof(sn->sn_fault), "safety: force "
		    "%.3f N above the rig's %.3f N limit", fs->force_n,
		    sn->sn_cfg.sc_force_limit_n);
		log_warnx("simnode: %s: stopped, latched", sn->sn_fault);
		sn->sn_status_t_ns = INT64_MIN / 2;	/* publish it now */
	}
	return added;
}

/* (4): the command watchdog of a free-running rig. */
static void
simnode_watchdog(struct simnode *sn)
{
	int64_t	quiet;
	int	s, moving = 0;

	if (!sn->sn_cfg.sc_hardware_like || sn->sn_watchdog_ms == 0)
		return;
	for (s = 0; s < MODEL_NSEG; s++)
		moving |= sn->sn_active[s] != 0;
	quiet = simnode_wall_ns() - sn->sn_hb_wall_ns;
	if (!moving || quiet <= (int64_t)sn->sn_watchdog_ms * 1000000)
		return;
	simnode_do_stop(sn, 0);
	snprintf(sn->sn_fault, sizeof(sn->sn_fault), "watchdog: no heartbeat "
	    "for %lld ms: stopped", (long long)(quiet / 1000000));
	log_warnx("simnode: %s", sn->sn_fault);
	(void)simnode_publish_status(sn);
}

/* Advance to the grant, publishing as the contract says. */
static int
simnode_advance(struct simnode *sn)
{
	double		 force[probe_FORCE_BATCH_MAX];
	int64_t		 n, k, next_period, to_done;
	uint32_t	 i;

	while (sn->sn_now_ns < sn->sn_grant_ns) {
		simnode_faults_now(sn);
		if (sn->sn_gone || sn->sn_silent)
			return 0;
		if (simnode_execute(sn) && simnode_publish_status(sn) == -1)
			return -1;
		if (sn->sn_cfg.sc_hardware_like)
			simnode_profile(sn);
		next_period = (sn->sn_now_ns / SIM_PERIOD_NS + 1) *
		    SIM_PERIOD_NS;
		n = (sn->sn_grant_ns < next_period ? sn->sn_grant_ns :
		    next_period) - sn->sn_now_ns;
		n = (n + SIM_MS_NS - 1) / SIM_MS_NS;
		to_done = simnode_ms_to_completion(sn);
		if (to_done < n)
			n = to_done;
		/*
		 * In real time a sample should not wait 100 ms for its batch:
		 * paced, publish every SIM_PACED_MS (the model's output does not
		 * depend on how its time is cut into calls).
		 */
		if (sn->sn_cfg.sc_pace > 0 && n > SIM_PACED_MS)
			n = SIM_PACED_MS;
		/* Room for every sample, and for a duplicate fault's copy. */
		if (n > probe_FORCE_BATCH_MAX - 1 - (int64_t)sn->sn_nbatch)
			n = probe_FORCE_BATCH_MAX - 1 - sn->sn_nbatch;
		if (n <= 0 && simnode_flush_force(sn) == -1)
			return -1;
		if (n <= 0)
			continue;
		simnode_pace(sn);
		if (model_run(sn->sn_model, (unsigned int)n, force) == -1) {
			snprintf(sn->sn_fault, sizeof(sn->sn_fault),
			    "model integration failed");
			log_warnx("simnode: %s", sn->sn_fault);
			simnode_do_stop(sn, 0);
			(void)simnode_publish_status(sn);
		}
		for (k = 0; k < n; k++) {
			i = sn->sn_nbatch++;
			sn->sn_now_ns += SIM_MS_NS;
			sn->sn_batch[i].t_ns = sn->sn_now_ns;
			sn->sn_batch[i].seq = sn->sn_force_seq++;
			sn->sn_batch[i].force_n = force[k];
			sn->sn_nbatch += simnode_faults_sample(sn, i);
			if (sn->sn_nbatch >= probe_FORCE_BATCH_MAX - 1 &&
			    simnode_flush_force(sn) == -1)
				return -1;
		}
		sn->sn_now_ns = model_time_ns(sn->sn_model);
		/*
		 * Paced, say where the clock is every SIM_PACED_MS too, so a
		 * daemon can release and commit samples without waiting for
		 * the 100 ms state (it records states at 10 Hz all the same).
		 */
		if (sn->sn_cfg.sc_pace > 0 && (simnode_flush_force(sn) == -1 ||
		    (sn->sn_now_ns % SIM_PERIOD_NS != 0 &&
		    simnode_publish_state(sn) == -1)))
			return -1;
		/* (3): the period's data first, then any state. */
		if (sn->sn_now_ns % SIM_PERIOD_NS == 0 &&
		    (simnode_flush_force(sn) == -1 ||
		    simnode_publish_disp(sn) == -1))
			return -1;
		if (simnode_check_completion(sn)) {
			(void)simnode_execute(sn);
			if (simnode_publish_state(sn) == -1)
				return -1;
		}
		if (sn->sn_now_ns % SIM_PERIOD_NS == 0 &&
		    sn->sn_state_t_ns != sn->sn_now_ns &&
		    simnode_publish_state(sn) == -1)
			return -1;
		if (sn->sn_now_ns - sn->sn_status_t_ns >= SIM_STATUS_NS &&
		    simnode_publish_status(sn) == -1)
			return -1;
	}
	/* The grant's end: the daemon needs a state stamped with it. */
	if (sn->sn_state_t_ns != sn->sn_now_ns)
		return simnode_publish_state(sn);
	return 0;
}

/* --- the node -------------------------------------------------------------------- */

int
simnode_run(struct simnode *sn)
{
	dds_attach_t	 trig[4];
	bool		 stop = false;
	int		 n;

	if (simnode_publish_status(sn) == -1 || simnode_publish_state(sn) == -1)
		return -1;
	sn->sn_wall0_ns = simnode_wall_ns();
	sn->sn_sim0_ns = sn->sn_now_ns;
	sn->sn_hb_wall_ns = sn->sn_wall0_ns;
	for (;;) {
		if (sn->sn_gone) {
			/* Dropout: leave the domain, wait to be stopped. */
			topics_close(&sn->sn_ts);
			while (!sn->sn_stop_flag && (sn->sn_cfg.sc_stop_signal ==
			    NULL || !*sn->sn_cfg.sc_stop_signal))
				dds_sleepfor(DDS_MSECS(20));
			return 0;
		}
		n = dds_waitset_wait(sn->sn_ws, trig, 4,
		    sn->sn_cfg.sc_hardware_like ? DDS_MSECS(10) : DDS_MSECS(100));
		if (n < 0) {
			log_warnx("simnode: wait: %s", dds_strretcode(n));
			return -1;
		}
		(void)dds_read_guardcondition(sn->sn_gc_stop, &stop);
		if (stop || sn->sn_stop_flag || (sn->sn_cfg.sc_stop_signal !=
		    NULL && *sn->sn_cfg.sc_stop_signal))
			return 0;
		if (simnode_take(sn) == -1)
			return -1;
		if (sn->sn_silent)
			continue;
		if (simnode_execute(sn) && simnode_publish_status(sn) == -1)
			return -1;
		if (sn->sn_announce) {
			sn->sn_announce = 0;
			if (simnode_publish_status(sn) == -1 ||
			    simnode_publish_state(sn) == -1)
				return -1;
		}
		/* Idle (no grant): still say every second of wall time who we are. */
		if (simnode_wall_ns() - sn->sn_status_wall_ns > 1000000000 &&
		    simnode_publish_status(sn) == -1)
			return -1;
		if (sn->sn_cfg.sc_hardware_like) {
			/* Free running: real time x pace, grants ignored. */
			simnode_watchdog(sn);
			sn->sn_grant_ns = sn->sn_sim0_ns + (int64_t)((double)(
			    simnode_wall_ns() - sn->sn_wall0_ns) *
			    sn->sn_cfg.sc_pace);
			sn->sn_grant_ns -= sn->sn_grant_ns % SIM_MS_NS;
			if (sn->sn_grant_ns > sn->sn_now_ns &&
			    simnode_advance(sn) == -1)
				return -1;
			continue;
		}
		/* (1): run only with every command the grant presumes. */
		if (sn->sn_grant_ns > sn->sn_now_ns &&
		    sn->sn_have_cmd_id >= sn->sn_need_cmd_id &&
		    simnode_advance(sn) == -1)
			return -1;
	}
}

int
simnode_open(struct simnode **out, const struct simnode_config *cfg,
    char *err, size_t errlen)
{
	struct simnode	*sn = NULL;
	dds_return_t	 rc;

	*out = NULL;
	if ((sn = calloc(1, sizeof(*sn))) == NULL) {
		snprintf(err, errlen, "simnode: out of memory");
		return -1;
	}
	sn->sn_cfg = *cfg;
	sn->sn_first_move_ns = -1;
	sn->sn_stuck_seg = -1;
	if (sn->sn_cfg.sc_hardware_like && sn->sn_cfg.sc_pace <= 0)
		sn->sn_cfg.sc_pace = 1.0;	/* a real rig runs in real time */
	if (sn->sn_cfg.sc_max_travel_mm <= 0)
		simnode_config_default(&sn->sn_cfg);
	if ((sn->sn_model = model_create(NULL, cfg->sc_seed)) == NULL) {
		snprintf(err, errlen, "simnode: cannot create the model");
		goto fail;
	}
	sn->sn_now_ns = model_time_ns(sn->sn_model);
	sn->sn_state_t_ns = -1;
	sn->sn_incarnation = ids_random();
	if (topics_open(&sn->sn_ts, cfg->sc_domain, TOPICS_SIDE_RIG, err,
	    errlen) == -1)
		goto fail;
	sn->sn_ws = dds_create_waitset(sn->sn_ts.ts_participant);
	sn->sn_rc_cmd = dds_create_readcondition(
	    sn->sn_ts.ts_reader[TOPIC_COMMAND], DDS_ANY_STATE);
	sn->sn_rc_hb = dds_create_readcondition(
	    sn->sn_ts.ts_reader[TOPIC_HEARTBEAT], DDS_ANY_STATE);
	sn->sn_gc_stop = dds_create_guardcondition(sn->sn_ts.ts_participant);
	if (sn->sn_ws < 0 || sn->sn_rc_cmd < 0 || sn->sn_rc_hb < 0 ||
	    sn->sn_gc_stop < 0) {
		snprintf(err, errlen, "simnode: create waitset: %s",
		    dds_strretcode(sn->sn_ws < 0 ? sn->sn_ws : sn->sn_rc_cmd));
		goto fail;
	}
	if ((rc = dds_waitset_attach(sn->sn_ws, sn->sn_rc_cmd, 0)) < 0 ||
	    (rc = dds_waitset_attach(sn->sn_ws, sn->sn_rc_hb, 1)) < 0 ||
	    (rc = dds_waitset_attach(sn->sn_ws, sn->sn_gc_stop, 2)) < 0) {
		snprintf(err, errlen, "simnode: attach: %s", dds_strretcode(rc));
		goto fail;
	}
	*out = sn;
	return 0;
fail:
	simnode_close(sn);
	return -1;
}

void
simnode_stop(struct simnode *sn)
{
	if (sn == NULL)
		return;
	sn->sn_stop_flag = 1;
	if (!sn->sn_gone && sn->sn_gc_stop > 0)
		(void)dds_set_guardcondition(sn->sn_gc_stop, true);
}

static void *
simnode_thread_main(void *arg)
{
	struct simnode	*sn = arg;

	if (simnode_run(sn) == -1)
		log_warnx("simnode: stopped on an error");
	return NULL;
}

int
simnode_start_thread(struct simnode *sn)
{
	if (pthread_create(&sn->sn_thread, NULL, simnode_thread_main, sn) != 0)
		return -1;
	sn->sn_thread_started = 1;
	return 0;
}

int
simnode_join(struct simnode *sn)
{
	if (!sn->sn_thread_started)
		return 0;
	sn->sn_thread_started = 0;
	return pthread_join(sn->sn_thread, NULL) == 0 ? 0 : -1;
}

void
simnode_close(struct simnode *sn)
{
	if (sn == NULL)
		return;
	if (sn->sn_thread_started) {
		simnode_stop(sn);
		(void)simnode_join(sn);
	}
	topics_close(&sn->sn_ts);
	model_destroy(sn->sn_model);
	free(sn);
}
