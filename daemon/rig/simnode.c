/*
 * simnode.c -- the built-in simulator's DDS adapter: serve the rig side of
 * the topic contract from simrig, so that the simulator is a rig like any
 * other.
 *
 * Owns a rig-side topics_set, the waitset, the thread and the stop flags,
 * and the simrig (simrig.c: the rig's behaviour, with its design notes
 * (1)-(6)).  This file only moves samples: it takes commands and
 * heartbeats for our rig id and hands them to simrig, publishes what
 * simrig emits through a struct simrig_sink, sleeps for the pace, and
 * reads the wall clock (monotonic) for the pace, the watchdog and the
 * once-a-second status.  It converts between the IDL's types and simrig's
 * plain ones and makes no decision of its own.  With sc_data_late_ns it
 * holds force and displacement back that long (simlate.c) before writing
 * them, as a slow link delivers them.
 */
#include <errno.h>
#include <inttypes.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <dds/dds.h>

#include "ids.h"
#include "log.h"
#include "simlate.h"
#include "simnode.h"
#include "simrig.h"
#include "topics.h"

#define SIM_TAKE_MAX		64
#define SIM_STATUS_WALL_NS	INT64_C(1000000000)	/* idle status: 1 Hz */

/*
 * Pace: time spent waiting (no grant, a daemon that idled or paused) is
 * not banked: a simulator more than SIM_PACE_SLACK_NS behind the wall
 * clock takes the wall clock as its new origin, so that motion after an
 * idle spell runs at the pace again instead of flat out.
 */
#define SIM_PACE_SLACK_NS	INT64_C(50000000)

/* simnode_open() hands the fault list over as is. */
#define SIMNODE_SAME_FAULT(k) \
	_Static_assert((int)SIMNODE_F_##k == (int)SIMRIG_F_##k, \
	    "simnode.h and simrig.h number fault " #k " alike")
SIMNODE_SAME_FAULT(NONE);
SIMNODE_SAME_FAULT(DROPOUT);
SIMNODE_SAME_FAULT(SILENT);
SIMNODE_SAME_FAULT(STUCK);
SIMNODE_SAME_FAULT(SPIKE);
SIMNODE_SAME_FAULT(NAN);
SIMNODE_SAME_FAULT(GAP);
SIMNODE_SAME_FAULT(DUP);
SIMNODE_SAME_FAULT(BACKWARDS);
SIMNODE_SAME_FAULT(NOSTART);
SIMNODE_SAME_FAULT(LATESTART);
SIMNODE_SAME_FAULT(NANPOS);
SIMNODE_SAME_FAULT(CLOCKBACK);
SIMNODE_SAME_FAULT(SEQRESET);
SIMNODE_SAME_FAULT(N);
_Static_assert(SIMNODE_MAX_FAULTS == SIMRIG_MAX_FAULTS, "fault list size");
_Static_assert(probe_NSEG == SIMRIG_NSEG && probe_PIV_AXIAL ==
    SIMRIG_PIV_AXIAL && probe_PIV_ROWS == SIMRIG_PIV_ROWS &&
    probe_FORCE_BATCH_MAX == SIMRIG_BATCH_MAX, "probe.idl and simrig.h");

const char *const simnode_fault_names[SIMNODE_F_N] = {
	"none", "dropout", "silent", "stuck", "spike", "nan", "gap", "dup",
	"backwards", "nostart", "latestart", "nanpos", "clockback", "seqreset"
};

struct simnode {
	struct simnode_config	 sn_cfg;
	struct simrig		*sn_rig;
	struct simrig_sink	 sn_sink;
	struct topics_set	 sn_ts;
	dds_entity_t		 sn_ws;
	dds_entity_t		 sn_rc_cmd, sn_rc_hb;
	dds_entity_t		 sn_gc_stop;
	pthread_t		 sn_thread;
	int			 sn_thread_started;
	int64_t			 sn_wall0_ns;		/* pace: wall time at sim0 */
	int64_t			 sn_sim0_ns;
	int64_t			 sn_status_wall_ns;	/* last status, wall */
	probe_ForceSample	 sn_batch[probe_FORCE_BATCH_MAX];
	struct simlate		*sn_late;	/* sc_data_late_ns: data held back */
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
	if (f.sf_kind == SIMNODE_F_CLOCKBACK)
		f.sf_arg = 2;	/* s, when no ARG says */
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
	if ((f.sf_kind == SIMNODE_F_STUCK || f.sf_kind == SIMNODE_F_NANPOS) &&
	    (f.sf_arg < 0 || f.sf_arg > 3 || f.sf_arg != (int)f.sf_arg)) {
		snprintf(err, errlen, "--fault: %s needs a segment 0..3", kind);
		return -1;
	}
	if (f.sf_kind == SIMNODE_F_CLOCKBACK && !(f.sf_arg > 0 &&
	    f.sf_arg <= 3600)) {
		snprintf(err, errlen, "--fault: clockback needs 0 < s <= 3600");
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

/* --- the sink: simrig's output onto the topics ------------------------------ */

/* What sn_late holds. */
enum { SIMNODE_Q_FORCE, SIMNODE_Q_DISP };

static int
simnode_write_force(struct simnode *sn, const struct simrig_force *fs,
    uint32_t n)
{
	probe_ForceBatch	 fb;
	dds_return_t		 rc;
	uint32_t		 i;

	memset(&fb, 0, sizeof(fb));
	snprintf(fb.rig_id, sizeof(fb.rig_id), "%s", sn->sn_cfg.sc_rig_id);
	for (i = 0; i < n; i++) {
		sn->sn_batch[i].t_ns = fs[i].fs_t_ns + sn->sn_cfg.sc_clock0_ns;
		sn->sn_batch[i].seq = fs[i].fs_seq;
		sn->sn_batch[i].force_n = fs[i].fs_force_n;
	}
	fb.samples._buffer = sn->sn_batch;
	fb.samples._length = n;
	fb.samples._maximum = probe_FORCE_BATCH_MAX;
	fb.samples._release = false;
	if ((rc = dds_write(sn->sn_ts.ts_writer[TOPIC_FORCE], &fb)) < 0) {
		log_warnx("simnode: write force: %s", dds_strretcode(rc));
		return -1;
	}
	return 0;
}

static int
simnode_write_disp(struct simnode *sn, const struct simrig_disp *d)
{
	probe_DisplacementField	 df;
	dds_return_t		 rc;

	memset(&df, 0, sizeof(df));
	snprintf(df.rig_id, sizeof(df.rig_id), "%s", sn->sn_cfg.sc_rig_id);
	df.t_ns = d->df_t_ns + sn->sn_cfg.sc_clock0_ns;
	df.seq = d->df_seq;
	memcpy(df.x_mm, d->df_x_mm, sizeof(df.x_mm));
	memcpy(df.y_mm, d->df_y_mm, sizeof(df.y_mm));
	if ((rc = dds_write(sn->sn_ts.ts_writer[TOPIC_DISP], &df)) < 0) {
		log_warnx("simnode: write displacement: %s", dds_strretcode(rc));
		return -1;
	}
	return 0;
}

static int
simnode_put_state(void *arg, const struct simrig_state *st)
{
	struct simnode		*sn = arg;
	probe_SegmentState	 ss;
	dds_return_t		 rc;
	int			 s;

	memset(&ss, 0, sizeof(ss));
	snprintf(ss.rig_id, sizeof(ss.rig_id), "%s", sn->sn_cfg.sc_rig_id);
	ss.t_ns = st->ss_t_ns + sn->sn_cfg.sc_clock0_ns;
	for (s = 0; s < probe_NSEG; s++) {
		ss.position_mm[s] = st->ss_position_mm[s];
		ss.velocity_mm_s[s] = st->ss_velocity_mm_s[s];
		ss.moving[s] = st->ss_moving[s] != 0;
		ss.completed_cmd_id[s] = st->ss_completed[s];
	}
	ss.last_cmd_id = st->ss_last_cmd_id;
	ss.session = st->ss_session;
	ss.force_seq_next = st->ss_force_seq_next;
	ss.disp_seq_next = st->ss_disp_seq_next;
	if ((rc = dds_write(sn->sn_ts.ts_writer[TOPIC_STATE], &ss)) < 0) {
		log_warnx("simnode: write state: %s", dds_strretcode(rc));
		return -1;
	}
	return 0;
}

/* A queue's message, now due: written as it would have been at once. */
static int
simnode_write_held(void *arg, int kind, const void *msg, uint32_t n)
{
	struct simnode	*sn = arg;

	return kind == SIMNODE_Q_FORCE ? simnode_write_force(sn, msg, n) :
	    simnode_write_disp(sn, msg);
}

/* The sink: data held back (sc_data_late_ns), or written at once. */
static int
simnode_put_force(void *arg, const struct simrig_force *fs, uint32_t n)
{
	struct simnode	*sn = arg;

	if (sn->sn_late != NULL)
		return simlate_put(sn->sn_late, simnode_wall_ns(),
		    SIMNODE_Q_FORCE, fs, n * sizeof(*fs), n);
	return simnode_write_force(sn, fs, n);
}

static int
simnode_put_disp(void *arg, const struct simrig_disp *d)
{
	struct simnode	*sn = arg;

	if (sn->sn_late != NULL)
		return simlate_put(sn->sn_late, simnode_wall_ns(),
		    SIMNODE_Q_DISP, d, sizeof(*d), 1);
	return simnode_write_disp(sn, d);
}

static int
simnode_put_status(void *arg, const struct simrig_status *st)
{
	struct simnode	*sn = arg;
	probe_RigStatus	 rs;
	dds_return_t	 rc;

	memset(&rs, 0, sizeof(rs));
	snprintf(rs.rig_id, sizeof(rs.rig_id), "%s", sn->sn_cfg.sc_rig_id);
	rs.kind = st->st_hardware ? probe_RIG_HARDWARE : probe_RIG_SIMULATED;
	rs.t_ns = st->st_t_ns + sn->sn_cfg.sc_clock0_ns;
	rs.sample_loaded = st->st_sample_loaded != 0;
	snprintf(rs.sample_id, sizeof(rs.sample_id), "%s", st->st_sample_id);
	rs.last_cmd_id = st->st_last_cmd_id;
	rs.session = st->st_session;
	rs.incarnation = st->st_incarnation;
	rs.safety_latched = st->st_latched != 0;
	snprintf(rs.fault, sizeof(rs.fault), "%s", st->st_fault);
	rs.max_travel_mm = st->st_max_travel_mm;
	rs.max_lead_mm = st->st_max_lead_mm;
	rs.max_speed_mm_s = st->st_max_speed_mm_s;
	if ((rc = dds_write(sn->sn_ts.ts_writer[TOPIC_STATUS], &rs)) < 0) {
		log_warnx("simnode: write status: %s", dds_strretcode(rc));
		return -1;
	}
	sn->sn_status_wall_ns = simnode_wall_ns();
	return 0;
}

/* Sleep until the wall clock has caught up with rig time (see above). */
static void
simnode_pace(void *arg, int64_t rig_now_ns)
{
	struct simnode	*sn = arg;
	int64_t		 due, now;

	if (sn->sn_cfg.sc_pace <= 0)
		return;
	due = sn->sn_wall0_ns + (int64_t)((double)(rig_now_ns -
	    sn->sn_sim0_ns) / sn->sn_cfg.sc_pace);
	now = simnode_wall_ns();
	if (due < now - SIM_PACE_SLACK_NS) {
		sn->sn_wall0_ns = now;
		sn->sn_sim0_ns = rig_now_ns;
		return;
	}
	if (due > now)
		dds_sleepfor(due - now);
}

/* The sink's sk_stop: simnode_stop() or the process's stop signal. */
static int
simnode_stopping(void *arg)
{
	const struct simnode	*sn = arg;

	return sn->sn_stop_flag || (sn->sn_cfg.sc_stop_signal != NULL &&
	    *sn->sn_cfg.sc_stop_signal);
}

/* --- taking -------------------------------------------------------------------- */

static enum simrig_cmd_kind
simnode_kind(probe_CommandKind k)
{
	switch (k) {
	case probe_CMD_MOVE:
		return SIMRIG_CMD_MOVE;
	case probe_CMD_STOP_ALL:
		return SIMRIG_CMD_STOP_ALL;
	case probe_CMD_NEW_SAMPLE:
		return SIMRIG_CMD_NEW_SAMPLE;
	case probe_CMD_ACK_SAFETY:
		return SIMRIG_CMD_ACK_SAFETY;
	case probe_CMD_RETRACT:
		return SIMRIG_CMD_RETRACT;
	}
	return SIMRIG_CMD_OTHER;
}

/* Take every command and heartbeat waiting for our rig id. */
static int
simnode_take(struct simnode *sn)
{
	void			*ptrs[SIM_TAKE_MAX];
	dds_sample_info_t	 info[SIM_TAKE_MAX];
	const probe_SegmentCommand *c;
	const probe_Heartbeat	*hb;
	struct simrig_cmd	 rc;
	struct simrig_hb	 rh;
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
			memset(&rc, 0, sizeof(rc));
			rc.cm_session = c->session;
			rc.cm_incarnation = c->rig_incarnation;
			rc.cm_id = c->cmd_id;
			rc.cm_kind = simnode_kind(c->kind);
			rc.cm_segment = c->segment;
			rc.cm_target_mm = c->target_mm;
			rc.cm_speed_mm_s = c->speed_mm_s;
			rc.cm_after_id = c->after_cmd_id;
			if (simrig_command(sn->sn_rig, &rc) == 0)
				simrig_touch(sn->sn_rig, simnode_wall_ns());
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
		    strcmp(hb->rig_id, sn->sn_cfg.sc_rig_id) != 0)
			continue;
		memset(&rh, 0, sizeof(rh));
		rh.hb_session = hb->session;
		rh.hb_incarnation = hb->rig_incarnation;
		rh.hb_last_cmd_id = hb->last_cmd_id;
		rh.hb_grant_ns = hb->grant_until_ns;
		rh.hb_watchdog_ms = hb->watchdog_ms;
		(void)simrig_heartbeat(sn->sn_rig, &rh, simnode_wall_ns());
	}
	if (n > 0)
		dds_return_loan(sn->sn_rc_hb, ptrs, n);
	return 0;
}

/* --- the node -------------------------------------------------------------------- */

/* Write what sn_late holds that is due. */
static int
simnode_flush(struct simnode *sn)
{
	if (sn->sn_late != NULL && simlate_flush(sn->sn_late,
	    simnode_wall_ns(), simnode_write_held, sn) == -1)
		return -1;
	return 0;
}

int
simnode_run(struct simnode *sn)
{
	const struct simrig_sink *sk = &sn->sn_sink;
	dds_attach_t	 trig[4];
	bool		 stop = false;
	int64_t		 wall, rt_until;
	int		 n;

	sn->sn_wall0_ns = simnode_wall_ns();
	sn->sn_sim0_ns = simrig_now_ns(sn->sn_rig);
	if (simrig_start(sn->sn_rig, sk, sn->sn_wall0_ns) == -1 ||
	    simnode_flush(sn) == -1)
		return -1;
	for (;;) {
		if (simrig_gone(sn->sn_rig))
			sn->sn_gone = 1;
		if (sn->sn_gone) {
			/* Dropout: leave the domain, wait to be stopped. */
			topics_close(&sn->sn_ts);
			while (!simnode_stopping(sn))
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
		if (stop || simnode_stopping(sn))
			return 0;
		if (simnode_take(sn) == -1)
			return -1;
		if (simrig_silent(sn->sn_rig))
			continue;
		if (simrig_poll(sn->sn_rig, sk) == -1 || simnode_flush(sn) == -1)
			return -1;
		/* Idle (no grant): still say every second of wall time who we are. */
		if (simnode_wall_ns() - sn->sn_status_wall_ns > SIM_STATUS_WALL_NS &&
		    simrig_status(sn->sn_rig, sk) == -1)
			return -1;
		/*
		 * A free-running rig runs to real time x pace.  Time it did
		 * not run (SIGSTOP, a stalled machine) is not banked either
		 * (see SIM_PACE_SLACK_NS): caught up, a 5 s stall would be
		 * run in one simrig_advance(), deaf to commands and heartbeats
		 * all along, and the daemon would see its moves "stuck" and
		 * the watchdog stop it.
		 */
		wall = simnode_wall_ns();
		rt_until = sn->sn_sim0_ns + (int64_t)((double)(wall -
		    sn->sn_wall0_ns) * sn->sn_cfg.sc_pace);
		if (sn->sn_cfg.sc_hardware_like && rt_until -
		    simrig_now_ns(sn->sn_rig) > (int64_t)((double)
		    SIM_PACE_SLACK_NS * sn->sn_cfg.sc_pace)) {
			sn->sn_wall0_ns = wall;
			sn->sn_sim0_ns = rt_until = simrig_now_ns(sn->sn_rig);
		}
		if (simrig_advance(sn->sn_rig, sk, wall, rt_until) == -1)
			return -1;
		if (simnode_flush(sn) == -1)
			return -1;
	}
}

int
simnode_open(struct simnode **out, const struct simnode_config *cfg,
    char *err, size_t errlen)
{
	struct simnode		*sn = NULL;
	struct simrig_config	 rc;
	dds_return_t		 drc;
	int			 i;

	*out = NULL;
	if ((sn = calloc(1, sizeof(*sn))) == NULL) {
		snprintf(err, errlen, "simnode: out of memory");
		return -1;
	}
	sn->sn_cfg = *cfg;
	if (sn->sn_cfg.sc_hardware_like && sn->sn_cfg.sc_pace <= 0)
		sn->sn_cfg.sc_pace = 1.0;	/* a real rig runs in real time */
	if (sn->sn_cfg.sc_max_travel_mm <= 0)
		simnode_config_default(&sn->sn_cfg);
	memset(&rc, 0, sizeof(rc));
	rc.cf_seed = sn->sn_cfg.sc_seed;
	rc.cf_pace = sn->sn_cfg.sc_pace;
	rc.cf_hardware_like = sn->sn_cfg.sc_hardware_like;
	rc.cf_accel_mm_s2 = sn->sn_cfg.sc_accel_mm_s2;
	rc.cf_encoder_mm = sn->sn_cfg.sc_encoder_mm;
	rc.cf_force_limit_n = sn->sn_cfg.sc_force_limit_n;
	rc.cf_max_travel_mm = sn->sn_cfg.sc_max_travel_mm;
	rc.cf_max_lead_mm = sn->sn_cfg.sc_max_lead_mm;
	rc.cf_max_speed_mm_s = sn->sn_cfg.sc_max_speed_mm_s;
	rc.cf_nfaults = sn->sn_cfg.sc_nfaults;
	rc.cf_breaks = sn->sn_cfg.sc_breaks;
	for (i = 0; i < sn->sn_cfg.sc_nfaults; i++) {
		rc.cf_faults[i].fl_kind =
		    (enum simrig_fault_kind)sn->sn_cfg.sc_faults[i].sf_kind;
		rc.cf_faults[i].fl_at_s = sn->sn_cfg.sc_faults[i].sf_at_s;
		rc.cf_faults[i].fl_arg = sn->sn_cfg.sc_faults[i].sf_arg;
	}
	if (simrig_create(&sn->sn_rig, &rc, ids_random()) == -1) {
		snprintf(err, errlen, "simnode: cannot create the model");
		goto fail;
	}
	if (sn->sn_cfg.sc_data_late_ns > 0 && (sn->sn_late =
	    simlate_create(sn->sn_cfg.sc_data_late_ns)) == NULL) {
		snprintf(err, errlen, "simnode: out of memory");
		goto fail;
	}
	sn->sn_sink.sk_arg = sn;
	sn->sn_sink.sk_force = simnode_put_force;
	sn->sn_sink.sk_disp = simnode_put_disp;
	sn->sn_sink.sk_state = simnode_put_state;
	sn->sn_sink.sk_status = simnode_put_status;
	sn->sn_sink.sk_pace = simnode_pace;
	sn->sn_sink.sk_stop = simnode_stopping;
	if (topics_open(&sn->sn_ts, cfg->sc_domain, TOPICS_SIDE_RIG,
	    cfg->sc_rig_id, err, errlen) == -1)	/* its own partition */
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
	if ((drc = dds_waitset_attach(sn->sn_ws, sn->sn_rc_cmd, 0)) < 0 ||
	    (drc = dds_waitset_attach(sn->sn_ws, sn->sn_rc_hb, 1)) < 0 ||
	    (drc = dds_waitset_attach(sn->sn_ws, sn->sn_gc_stop, 2)) < 0) {
		snprintf(err, errlen, "simnode: attach: %s", dds_strretcode(drc));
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
	simrig_destroy(sn->sn_rig);
	simlate_destroy(sn->sn_late);
	free(sn);
}
