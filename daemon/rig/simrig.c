/*
 * simrig.c -- the simulated rig's behaviour: the model behind the rig side
 * of the topic contract, with no DDS and no clock of its own.
 *
 * Owns the model, the rig's clock, the command queue and everything a rig
 * publishes; borrows the sink it publishes through for each call.  The
 * DDS adapter is simnode.c.  Design notes:
 * (1) Simulated time.  The rig's clock is the model's.  It advances only
 *     up to the daemon's latest time grant (Heartbeat.grant_until_ns), and
 *     only once it holds every command the daemon had sent when it wrote
 *     that heartbeat (Heartbeat.last_cmd_id).  Commands therefore take
 *     effect at the start of a grant, at the same simulated time in every
 *     run: the same seed gives the same data, whatever the machine's speed.
 *     Paced, the adapter also waits for the wall clock (sink sk_pace).
 * (2) Motion buffer.  Commands execute in cmd_id order.  A move whose
 *     after_cmd_id has not completed waits at the head of the queue, so a
 *     daemon can queue the next reciprocal stroke and have it start the
 *     millisecond the previous one ends, as the paper's protocol wants (no
 *     pause between moves).  A stop-all overtakes the queue and empties it.
 *     So does a retract: every segment back to 0 mm at the safe speed
 *     (SIMRIG_RETRACT_MM_S, or the rig's top speed if lower); what is
 *     queued behind it waits until every segment is at the surface, when
 *     the retract completes on all four at once.
 * (3) Publication order per step: force, displacement, then segment state.
 *     A SegmentState carries force_seq_next/disp_seq_next, so a daemon that
 *     holds the state also knows which data must have arrived before it.
 * (4) Rig-side interlocks, as a hardware bridge must have them: a raw force
 *     above cf_force_limit_n stops every segment and latches; while
 *     latched only outward moves (and retracts) run, until CMD_ACK_SAFETY;
 *     a retract under way is not stopped by the latch.  A move beyond
 *     cf_max_travel_mm or cf_max_speed_mm_s, or one that would put a
 *     segment more than cf_max_lead_mm ahead of another, is refused
 *     (completed at once, without moving).  In free-running mode
 *     (hardware-like) a heartbeat missing for its watchdog_ms stops every
 *     segment.
 * (5) Sessions.  A daemon numbers its commands from 1 in each session; a
 *     command or heartbeat of a new session means a new daemon: stop every
 *     segment and forget the old session's queue, ids and grant.  Each
 *     start of the rig has a random incarnation (given to
 *     simrig_create()), announced in RigStatus; commands and heartbeats
 *     addressed to another incarnation are ignored, so a restarted rig
 *     never runs its predecessor's moves nor takes its predecessor's grant.
 * (6) Hardware-like: positions persist.  Like a hardware rig it ignores
 *     CMD_NEW_SAMPLE (the operator loads samples): the gel and the
 *     segments' positions stay as they are.  Motion follows a trapezoidal
 *     profile after a command lag, and encoders are quantised.
 * (7) Breaks (cf_breaks, enum simrig_break): on demand only, the rig
 *     breaks one rule of the contract as a bad bridge would, so that
 *     build/rigcheck is seen to fail; with no break bit set nothing here
 *     differs.
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "log.h"
#include "model.h"
#include "simrig.h"

#define SIM_STATUS_NS		INT64_C(1000000000)	/* rig status: 1 Hz */
#define SIM_QUEUE_MAX		1024
#define SIM_LAG_NS		INT64_C(20000000)	/* hardware-like: command lag */
#define SIM_PACED_MS		10	/* paced: force published every 10 ms */

#if SIMRIG_NSEG != MODEL_NSEG || SIMRIG_PIV_AXIAL != MODEL_PIV_AXIAL || \
    SIMRIG_PIV_ROWS != MODEL_PIV_ROWS
#error "simrig.h and model.h disagree on the geometry"
#endif

static const char *const simrig_fault_names[SIMRIG_F_N] = {
	"none", "dropout", "silent", "stuck", "spike", "nan", "gap", "dup",
	"backwards", "nostart", "latestart", "nanpos", "clockback", "seqreset"
};

const char *const simrig_break_names[SIMRIG_B_N] = {
	"retract", "completed", "backwards", "travel", "staterate", "watchdog",
	"batch", "overcount", "announce"
};

int
simrig_break_parse(const char *name, unsigned int *mask)
{
	int	b;

	for (b = 0; b < SIMRIG_B_N; b++)
		if (strcmp(name, simrig_break_names[b]) == 0) {
			*mask |= 1u << b;
			return 0;
		}
	return -1;
}

struct simrig {
	struct simrig_config	 rg_cfg;
	struct model		*rg_model;

	/* the clock and the grant, see (1) */
	int64_t			 rg_now_ns;
	int64_t			 rg_grant_ns;
	uint64_t		 rg_need_cmd_id;
	uint64_t		 rg_have_cmd_id;	/* highest cmd_id received */

	/* the motion buffer, see (2) */
	struct simrig_cmd	 rg_queue[SIM_QUEUE_MAX];
	size_t			 rg_qhead, rg_qlen;
	uint64_t		 rg_active[SIMRIG_NSEG];	/* cmd_id being executed */
	uint64_t		 rg_completed[SIMRIG_NSEG];
	uint64_t		 rg_retract_id;		/* a retract under way */
	uint64_t		 rg_last_cmd_id;	/* last command accepted */
	uint64_t		 rg_session;		/* the daemon's, see (5) */
	uint64_t		 rg_incarnation;	/* ours */
	int			 rg_announce;		/* publish status and state now */
	double			 rg_target_mm[SIMRIG_NSEG];
	double			 rg_speed_mm_s[SIMRIG_NSEG];

	/* what is published, see (3) */
	struct simrig_force	 rg_batch[SIMRIG_BATCH_MAX];
	uint32_t		 rg_nbatch;
	uint64_t		 rg_force_seq;
	uint64_t		 rg_force_written;	/* seq next after those written */
	uint64_t		 rg_disp_seq;
	int64_t			 rg_state_t_ns;		/* last state published */
	uint64_t		 rg_nstates;		/* states published */
	int64_t			 rg_status_t_ns;
	uint32_t		 rg_sample_index;
	int			 rg_sample_loaded;
	char			 rg_sample_id[65];
	char			 rg_fault[129];

	/* (4) */
	int			 rg_latched;
	int64_t			 rg_hb_wall_ns;		/* last heartbeat, wall */
	uint32_t		 rg_watchdog_ms;
	/* hardware-like motion: a trapezoidal profile per segment */
	double			 rg_v_mm_s[SIMRIG_NSEG];	/* profile speed now */
	int64_t			 rg_start_ns[SIMRIG_NSEG]; /* lag: starts here */
	/* faults on demand */
	int64_t			 rg_first_move_ns;	/* -1: none yet */
	int64_t			 rg_hb0_ns;		/* rig time of the first heartbeat; -1 */
	int			 rg_fired[SIMRIG_MAX_FAULTS];
	int			 rg_stuck_seg;		/* -1: none */
	int			 rg_nanpos_seg;		/* -1: none */
	int64_t			 rg_nanpos_end_ns;	/* its position NaN until */
	int64_t			 rg_back_ns;		/* clock published this far back */
	int			 rg_silent;
	int			 rg_gone;
};

static int
simrig_has_fault(const struct simrig *r, enum simrig_fault_kind k)
{
	int	i;

	for (i = 0; i < r->rg_cfg.cf_nfaults; i++)
		if (r->rg_cfg.cf_faults[i].fl_kind == k)
			return 1;
	return 0;
}

/* --- publishing ----------------------------------------------------------- */

/*
 * latestart@S: the force written until S s of rig time after the
 * daemon's first heartbeat is lost (seq numbers and all), as when the
 * daemon's reader matches the force writer late, after the state writer
 * (a DDS rematch).  Counted from the heartbeat, not the rig's start, so
 * that a daemon that found the rig late still meets the late stream.
 * Said once, when the stream starts.
 */
static int
simrig_force_late(struct simrig *r)
{
	const struct simrig_fault	*f;
	int				 i, late = 0;

	for (i = 0; i < r->rg_cfg.cf_nfaults; i++) {
		f = &r->rg_cfg.cf_faults[i];
		if (f->fl_kind != SIMRIG_F_LATESTART || r->rg_fired[i])
			continue;
		if (r->rg_hb0_ns < 0 || r->rg_now_ns - r->rg_hb0_ns <
		    (int64_t)(f->fl_at_s * 1e9)) {
			late = 1;
			continue;
		}
		r->rg_fired[i] = 1;
		log_warnx("simnode: fault: latestart: the force stream starts "
		    "now, %.1f s after the first heartbeat", f->fl_at_s);
	}
	return late;
}

/*
 * clockback@S:ARG: from S on the rig's clock reads ARG s less than its
 * model's time, in every time stamp it publishes (a bridge whose clock
 * was set back, by NTP or by hand).  The fault decisions and the model
 * run on rg_now_ns as before.
 */
static void
simrig_stamp_back(struct simrig *r, uint32_t n)
{
	uint32_t	i;

	for (i = 0; i < n && r->rg_back_ns != 0; i++)
		r->rg_batch[i].fs_t_ns -= r->rg_back_ns;
}

static int
simrig_flush_force(struct simrig *r, const struct simrig_sink *sk)
{
	uint32_t	n = r->rg_nbatch;

	if (n == 0)
		return 0;
	/* (7): a bridge that writes a message only when it is full */
	if (r->rg_cfg.cf_breaks & SIMRIG_B_BATCH && n < SIMRIG_BATCH_MAX - 1)
		return 0;
	r->rg_nbatch = 0;
	r->rg_force_written = r->rg_batch[n - 1].fs_seq + 1;
	if (simrig_has_fault(r, SIMRIG_F_NOSTART))
		return 0;	/* the stream that never starts */
	if (simrig_force_late(r))
		return 0;
	simrig_stamp_back(r, n);
	return sk->sk_force(sk->sk_arg, r->rg_batch, n);
}

static int
simrig_publish_disp(struct simrig *r, const struct simrig_sink *sk)
{
	struct simrig_disp	 df;
	double			 x[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	double			 y[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	int			 a, i;

	memset(&df, 0, sizeof(df));
	df.df_t_ns = r->rg_now_ns - r->rg_back_ns;
	df.df_seq = r->rg_disp_seq;
	model_piv(r->rg_model, x, y);
	for (a = 0; a < MODEL_PIV_AXIAL; a++)
		for (i = 0; i < MODEL_PIV_ROWS; i++) {
			df.df_x_mm[a][i] = x[a][i] * 1e3;
			df.df_y_mm[a][i] = y[a][i] * 1e3;
		}
	if (sk->sk_disp(sk->sk_arg, &df) == -1)
		return -1;
	r->rg_disp_seq++;
	return 0;
}

void
simrig_get_state(const struct simrig *r, struct simrig_state *ss)
{
	double	pos_m, vel_m_s;
	int	s, moving;

	memset(ss, 0, sizeof(*ss));
	ss->ss_t_ns = r->rg_now_ns - r->rg_back_ns;
	for (s = 0; s < SIMRIG_NSEG; s++) {
		moving = model_segment(r->rg_model, s, &pos_m, &vel_m_s);
		ss->ss_position_mm[s] = pos_m * 1e3;
		if (r->rg_cfg.cf_hardware_like && r->rg_cfg.cf_encoder_mm > 0)
			ss->ss_position_mm[s] = round(ss->ss_position_mm[s] /
			    r->rg_cfg.cf_encoder_mm) * r->rg_cfg.cf_encoder_mm;
		if (r->rg_active[s] != 0)
			moving = 1;	/* lagging, ramping, retracting: not done */
		ss->ss_velocity_mm_s[s] = vel_m_s * 1e3;
		ss->ss_moving[s] = moving == 1;
		/* (7): a bridge that never fills the field */
		ss->ss_completed[s] = r->rg_cfg.cf_breaks & SIMRIG_B_COMPLETED ?
		    0 : r->rg_completed[s];
	}
	/* nanpos@S:SEG: an encoder that reads nothing for a second */
	if (r->rg_nanpos_seg >= 0 && r->rg_now_ns < r->rg_nanpos_end_ns) {
		ss->ss_position_mm[r->rg_nanpos_seg] = NAN;
		ss->ss_velocity_mm_s[r->rg_nanpos_seg] = NAN;
	}
	ss->ss_last_cmd_id = r->rg_last_cmd_id;
	ss->ss_session = r->rg_session;
	/* (7): batched, a state counts only what was written */
	ss->ss_force_seq_next = r->rg_cfg.cf_breaks & SIMRIG_B_BATCH ?
	    r->rg_force_written : r->rg_force_seq;
	if (r->rg_cfg.cf_breaks & SIMRIG_B_OVERCOUNT)	/* what never comes */
		ss->ss_force_seq_next += UINT64_C(1000000000);
	ss->ss_disp_seq_next = r->rg_disp_seq;
}

static int
simrig_publish_state(struct simrig *r, const struct simrig_sink *sk)
{
	struct simrig_state	ss;

	if (simrig_flush_force(r, sk) == -1)
		return -1;
	simrig_get_state(r, &ss);
	/* (7): a bridge stamping some states from another clock */
	if (r->rg_cfg.cf_breaks & SIMRIG_B_BACKWARDS &&
	    ++r->rg_nstates % 10 == 0)
		ss.ss_t_ns -= 150 * SIMRIG_MS_NS;
	if (sk->sk_state(sk->sk_arg, &ss) == -1)
		return -1;
	r->rg_state_t_ns = r->rg_now_ns;
	return 0;
}

void
simrig_get_status(const struct simrig *r, struct simrig_status *st)
{
	memset(st, 0, sizeof(*st));
	st->st_hardware = r->rg_cfg.cf_hardware_like != 0;
	st->st_t_ns = r->rg_now_ns - r->rg_back_ns;
	st->st_sample_loaded = r->rg_sample_loaded;
	snprintf(st->st_sample_id, sizeof(st->st_sample_id), "%s",
	    r->rg_sample_id);
	st->st_last_cmd_id = r->rg_last_cmd_id;
	st->st_session = r->rg_session;
	st->st_incarnation = r->rg_incarnation;
	st->st_latched = r->rg_latched;
	snprintf(st->st_fault, sizeof(st->st_fault), "%s", r->rg_fault);
	/* What it can run: a daemon refuses plans beyond (contract (10)). */
	st->st_max_travel_mm = r->rg_cfg.cf_max_travel_mm;
	st->st_max_lead_mm = r->rg_cfg.cf_max_lead_mm;
	st->st_max_speed_mm_s = r->rg_cfg.cf_max_speed_mm_s;
}

int
simrig_status(struct simrig *r, const struct simrig_sink *sk)
{
	struct simrig_status	st;

	simrig_get_status(r, &st);
	if (sk->sk_status(sk->sk_arg, &st) == -1)
		return -1;
	r->rg_status_t_ns = r->rg_now_ns;
	return 0;
}

/* --- commands ----------------------------------------------------------------- */

static int
simrig_completed(const struct simrig *r, uint64_t cmd_id)
{
	int	s;

	if (cmd_id == 0)
		return 1;
	for (s = 0; s < SIMRIG_NSEG; s++)
		if (r->rg_completed[s] >= cmd_id)
			return 1;
	return 0;
}

/* (4): may this move run?  @retval 0 yes, -1 refused (logged) */
static int
simrig_move_ok(const struct simrig *r, const struct simrig_cmd *c)
{
	double	pos[SIMRIG_NSEG], p, v, lo, hi, travel;
	int	s;

	/* (7): a bridge that checks only the probe's own 130 mm */
	travel = r->rg_cfg.cf_breaks & SIMRIG_B_TRAVEL ? 130.0 :
	    r->rg_cfg.cf_max_travel_mm;
	for (s = 0; s < SIMRIG_NSEG; s++) {
		(void)model_segment(r->rg_model, s, &p, &v);
		pos[s] = r->rg_active[s] ? r->rg_target_mm[s] : p * 1e3;
	}
	if (c->cm_segment < SIMRIG_SEG_ALL || c->cm_segment >= SIMRIG_NSEG ||
	    !isfinite(c->cm_target_mm) || c->cm_target_mm < 0 ||
	    c->cm_target_mm > travel) {
		log_warnx("simnode: interlock: command %" PRIu64 " refused: "
		    "target %.3f mm outside [0, %.1f]", c->cm_id,
		    c->cm_target_mm, travel);
		return -1;
	}
	if (!isfinite(c->cm_speed_mm_s) || c->cm_speed_mm_s <= 0 ||
	    (r->rg_cfg.cf_max_speed_mm_s > 0 &&
	    c->cm_speed_mm_s > r->rg_cfg.cf_max_speed_mm_s)) {
		log_warnx("simnode: interlock: command %" PRIu64 " refused: "
		    "speed %.3f mm/s outside (0, %.1f]", c->cm_id,
		    c->cm_speed_mm_s, r->rg_cfg.cf_max_speed_mm_s);
		return -1;
	}
	for (s = 0; s < SIMRIG_NSEG; s++) {
		if (c->cm_segment == SIMRIG_SEG_ALL || c->cm_segment == s) {
			if (r->rg_latched && c->cm_target_mm > pos[s] + 1e-9) {
				log_warnx("simnode: interlock: command %" PRIu64
				    " refused: safety latched, only outward "
				    "moves", c->cm_id);
				return -1;
			}
			pos[s] = c->cm_target_mm;
		}
	}
	lo = hi = pos[0];
	for (s = 1; s < SIMRIG_NSEG; s++) {
		lo = fmin(lo, pos[s]);
		hi = fmax(hi, pos[s]);
	}
	if (hi - lo > r->rg_cfg.cf_max_lead_mm + 1e-9) {
		log_warnx("simnode: interlock: command %" PRIu64 " refused: a "
		    "segment would lead by %.3f mm", c->cm_id, hi - lo);
		return -1;
	}
	return 0;
}

/*
 * Drive segment s to target_mm at speed_mm_s for command cmd_id.
 * @retval 0 under way, -1 the model refused it (logged)
 */
static int
simrig_drive(struct simrig *r, int s, uint64_t cmd_id, double target_mm,
    double speed_mm_s)
{
	if (r->rg_cfg.cf_hardware_like) {
		/* Lag and ramp: simrig_profile() drives the model. */
		r->rg_active[s] = cmd_id;
		r->rg_target_mm[s] = target_mm;
		r->rg_speed_mm_s[s] = speed_mm_s;
		r->rg_start_ns[s] = r->rg_now_ns + SIM_LAG_NS;
		r->rg_v_mm_s[s] = 0;
		return 0;
	}
	if (model_move(r->rg_model, s, target_mm * 1e-3,
	    speed_mm_s * 1e-3) == -1) {
		log_warnx("simnode: command %" PRIu64 " refused: segment "
		    "%d to %.3f mm at %.3f mm/s", cmd_id, s, target_mm,
		    speed_mm_s);
		return -1;
	}
	r->rg_active[s] = cmd_id;
	r->rg_target_mm[s] = target_mm;
	r->rg_speed_mm_s[s] = speed_mm_s;
	return 0;
}

static void
simrig_do_move(struct simrig *r, const struct simrig_cmd *c)
{
	int	s, lo, hi;

	lo = c->cm_segment == SIMRIG_SEG_ALL ? 0 : c->cm_segment;
	hi = c->cm_segment == SIMRIG_SEG_ALL ? SIMRIG_NSEG - 1 : c->cm_segment;
	if (r->rg_first_move_ns < 0)
		r->rg_first_move_ns = r->rg_now_ns;
	if (simrig_move_ok(r, c) == -1) {
		/* A bad segment number leaves lo..hi out of range. */
		if (lo >= 0 && hi < SIMRIG_NSEG)
			for (s = lo; s <= hi; s++)
				r->rg_completed[s] = c->cm_id;
		return;
	}
	for (s = lo; s <= hi; s++) {
		if (s == r->rg_stuck_seg)
			continue;	/* stuck: it never moves again */
		if (simrig_drive(r, s, c->cm_id, c->cm_target_mm,
		    c->cm_speed_mm_s) == -1)
			r->rg_completed[s] = c->cm_id;
	}
}

static void
simrig_do_stop(struct simrig *r, uint64_t cmd_id)
{
	int	s;

	model_stop_all(r->rg_model);
	r->rg_retract_id = 0;
	for (s = 0; s < SIMRIG_NSEG; s++) {
		/*
		 * A stop-all command completes what it ended; a stop the rig
		 * makes by itself (cmd_id 0: interlock, watchdog, fault) does
		 * not pretend any move reached its target.
		 */
		if (cmd_id != 0) {
			r->rg_active[s] = 0;
			r->rg_completed[s] = cmd_id;
		} else if (r->rg_active[s] != 0) {
			double	pos, vel;

			(void)model_segment(r->rg_model, s, &pos, &vel);
			r->rg_target_mm[s] = pos * 1e3;	/* held here */
			r->rg_active[s] = 0;
		}
		r->rg_v_mm_s[s] = 0;
	}
	if (cmd_id == 0)
		r->rg_qhead = r->rg_qlen = 0;	/* queued moves are void too */
}

/* Is segment s at rest at the surface (and past its command lag)? */
static int
simrig_at_surface(const struct simrig *r, int s)
{
	double	pos, vel;

	if (model_segment(r->rg_model, s, &pos, &vel) != 0)
		return 0;
	if (r->rg_active[s] != 0 && r->rg_cfg.cf_hardware_like &&
	    r->rg_now_ns < r->rg_start_ns[s])
		return 0;
	return fabs(pos * 1e3) <= 1e-6;
}

/* (2): a retract completes on every segment once all are at the surface. */
static int
simrig_retract_done(struct simrig *r)
{
	int	s;

	if (r->rg_retract_id == 0)
		return 0;
	for (s = 0; s < SIMRIG_NSEG; s++)
		if (!simrig_at_surface(r, s))
			return 0;
	for (s = 0; s < SIMRIG_NSEG; s++) {
		r->rg_active[s] = 0;
		r->rg_completed[s] = r->rg_retract_id;
		r->rg_v_mm_s[s] = 0;
	}
	r->rg_retract_id = 0;
	return 1;
}

static void
simrig_do_retract(struct simrig *r, uint64_t cmd_id)
{
	double	speed = SIMRIG_RETRACT_MM_S;
	int	s;

	if (r->rg_cfg.cf_max_speed_mm_s > 0 &&
	    r->rg_cfg.cf_max_speed_mm_s < speed)
		speed = r->rg_cfg.cf_max_speed_mm_s;
	if (r->rg_first_move_ns < 0)
		r->rg_first_move_ns = r->rg_now_ns;
	model_stop_all(r->rg_model);
	r->rg_retract_id = cmd_id;
	for (s = 0; s < SIMRIG_NSEG; s++) {
		r->rg_active[s] = 0;
		r->rg_v_mm_s[s] = 0;
		if (s == r->rg_stuck_seg || simrig_at_surface(r, s))
			continue;	/* there already, or never */
		(void)simrig_drive(r, s, cmd_id, 0.0, speed);
	}
	(void)simrig_retract_done(r);	/* at the surface already: at once */
}

static void
simrig_do_new_sample(struct simrig *r)
{
	struct model_sample	ms;

	model_new_sample(r->rg_model, r->rg_sample_index, &ms);
	snprintf(r->rg_sample_id, sizeof(r->rg_sample_id),
	    "sim-%016" PRIx64 "-%04u", r->rg_cfg.cf_seed,
	    r->rg_sample_index);
	r->rg_sample_index++;
	r->rg_sample_loaded = 1;
	memset(r->rg_active, 0, sizeof(r->rg_active));
	log_debug("simnode: sample %s: G %.0f Pa, tau %.1f s", r->rg_sample_id,
	    ms.ms_shear_modulus_pa, ms.ms_relax_time_s);
}

/*
 * Execute what the queue allows now, see (2).
 * @retval 1 the rig status changed (a new sample, a latch acknowledged)
 */
static int
simrig_execute(struct simrig *r)
{
	struct simrig_cmd	*c;
	size_t			 i;
	int			 changed = 0;

	/* A stop-all or retract anywhere overtakes everything before it. */
	for (i = 0; i < r->rg_qlen; i++) {
		c = &r->rg_queue[(r->rg_qhead + i) % SIM_QUEUE_MAX];
		if (c->cm_kind != SIMRIG_CMD_STOP_ALL &&
		    c->cm_kind != SIMRIG_CMD_RETRACT)
			continue;
		log_debug("simnode: command %" PRIu64 ": %s", c->cm_id,
		    c->cm_kind == SIMRIG_CMD_STOP_ALL ? "stop all" : "retract");
		if (c->cm_kind == SIMRIG_CMD_STOP_ALL)
			simrig_do_stop(r, c->cm_id);
		else if (!(r->rg_cfg.cf_breaks & SIMRIG_B_RETRACT))
			simrig_do_retract(r, c->cm_id);	/* (7): else ignored */
		r->rg_last_cmd_id = c->cm_id;
		r->rg_qhead = (r->rg_qhead + i + 1) % SIM_QUEUE_MAX;
		r->rg_qlen -= i + 1;
		i = (size_t)-1;
	}
	/* Behind a retract under way, everything waits. */
	while (r->rg_qlen > 0 && r->rg_retract_id == 0) {
		c = &r->rg_queue[r->rg_qhead];
		if (c->cm_kind == SIMRIG_CMD_MOVE) {
			if (!simrig_completed(r, c->cm_after_id))
				break;
			simrig_do_move(r, c);
		} else if (c->cm_kind == SIMRIG_CMD_NEW_SAMPLE) {
			if (r->rg_cfg.cf_hardware_like) {
				/* (6): the operator's business. */
				log_debug("simnode: new sample ignored, as a "
				    "hardware rig does");
			} else {
				simrig_do_new_sample(r);
				changed = 1;
			}
		} else if (c->cm_kind == SIMRIG_CMD_ACK_SAFETY) {
			if (r->rg_latched)
				log_info("simnode: safety latch acknowledged");
			r->rg_latched = 0;
			r->rg_fault[0] = '\0';
			changed = 1;
		}
		r->rg_last_cmd_id = c->cm_id;
		r->rg_qhead = (r->rg_qhead + 1) % SIM_QUEUE_MAX;
		r->rg_qlen--;
	}
	return changed;
}

/* (5): a new daemon session. */
static void
simrig_session(struct simrig *r, uint64_t session)
{
	int	s;

	if (session == r->rg_session)
		return;
	if (r->rg_session != 0) {
		log_info("simnode: a new daemon session: stopping, forgetting "
		    "the old commands");
		model_stop_all(r->rg_model);
	}
	r->rg_session = session;
	r->rg_qhead = r->rg_qlen = 0;
	r->rg_have_cmd_id = r->rg_need_cmd_id = r->rg_last_cmd_id = 0;
	r->rg_retract_id = 0;
	for (s = 0; s < SIMRIG_NSEG; s++)
		r->rg_active[s] = r->rg_completed[s] = 0;
	r->rg_grant_ns = r->rg_now_ns;
	r->rg_announce = 1;	/* tell the new daemon where the clock is */
	/* A watchdog or model fault was the old daemon's; a latch is not. */
	if (!r->rg_latched)
		r->rg_fault[0] = '\0';
}

int
simrig_command(struct simrig *r, const struct simrig_cmd *c)
{
	if (c->cm_incarnation != r->rg_incarnation) {
		log_info("simnode: command %" PRIu64 " was meant for another "
		    "incarnation: ignored", c->cm_id);
		return 1;
	}
	simrig_session(r, c->cm_session);
	if (c->cm_id <= r->rg_have_cmd_id)
		return 1;	/* a duplicate: already queued */
	if (r->rg_qlen == SIM_QUEUE_MAX) {
		log_warnx("simnode: command queue full, command %" PRIu64
		    " dropped", c->cm_id);
		return 1;
	}
	r->rg_queue[(r->rg_qhead + r->rg_qlen) % SIM_QUEUE_MAX] = *c;
	r->rg_qlen++;
	r->rg_have_cmd_id = c->cm_id;
	return 0;
}

int
simrig_heartbeat(struct simrig *r, const struct simrig_hb *hb,
    int64_t wall_ns)
{
	if (hb->hb_incarnation != r->rg_incarnation)
		return 1;
	simrig_session(r, hb->hb_session);
	if (r->rg_hb0_ns < 0)
		r->rg_hb0_ns = r->rg_now_ns;
	if (hb->hb_grant_ns > r->rg_grant_ns)
		r->rg_grant_ns = hb->hb_grant_ns;
	if (hb->hb_last_cmd_id > r->rg_need_cmd_id)
		r->rg_need_cmd_id = hb->hb_last_cmd_id;
	r->rg_hb_wall_ns = wall_ns;
	r->rg_watchdog_ms = hb->hb_watchdog_ms;
	/* Heartbeats again: the watchdog's stop is over (contract 10). */
	if (strncmp(r->rg_fault, "watchdog:", 9) == 0) {
		r->rg_fault[0] = '\0';
		r->rg_announce = 1;
	}
	return 0;
}

/* --- advancing the model --------------------------------------------------------- */

/* Whole ms until the first moving segment should reach its target. */
static int64_t
simrig_ms_to_completion(const struct simrig *r)
{
	double	pos_m, vel, rem_s, best = INFINITY;
	int	s, moving;

	for (s = 0; s < SIMRIG_NSEG; s++) {
		if (r->rg_active[s] == 0 || s == r->rg_stuck_seg)
			continue;
		if (r->rg_cfg.cf_hardware_like)
			return 10;	/* the profile is updated every 10 ms */
		moving = model_segment(r->rg_model, s, &pos_m, &vel);
		if (r->rg_active[s] == r->rg_retract_id && moving == 0)
			continue;	/* out, waiting for the others */
		rem_s = fabs(r->rg_target_mm[s] - pos_m * 1e3) /
		    r->rg_speed_mm_s[s];
		if (rem_s < best)
			best = rem_s;
	}
	if (isinf(best))
		return INT64_MAX;
	best = ceil(best * 1e3 - 1e-6);
	return best < 1 ? 1 : (int64_t)best;
}

/* Mark completed moves; @retval 1 if any completed. */
static int
simrig_check_completion(struct simrig *r)
{
	double	pos, vel;
	int	s, any = 0;

	for (s = 0; s < SIMRIG_NSEG; s++) {
		if (r->rg_active[s] == 0 || s == r->rg_stuck_seg ||
		    (r->rg_retract_id != 0 &&
		    r->rg_active[s] == r->rg_retract_id))
			continue;
		if (model_segment(r->rg_model, s, &pos, &vel) != 0)
			continue;
		if (r->rg_cfg.cf_hardware_like &&
		    (r->rg_now_ns < r->rg_start_ns[s] ||
		    fabs(pos * 1e3 - r->rg_target_mm[s]) > 1e-6))
			continue;	/* lagging, or between profile steps */
		r->rg_completed[s] = r->rg_active[s];
		r->rg_active[s] = 0;
		any = 1;
	}
	return simrig_retract_done(r) || any;
}

/*
 * Hardware-like motion: after the command lag, each segment ramps its
 * speed at the acceleration limit and slows down to stop at its target
 * (a trapezoidal profile), re-commanded every 10 ms.
 */
static void
simrig_profile(struct simrig *r)
{
	double	pos, vel, d, a = r->rg_cfg.cf_accel_mm_s2, dt = 0.010, v;
	int	s;

	for (s = 0; s < SIMRIG_NSEG; s++) {
		if (r->rg_active[s] == 0 || s == r->rg_stuck_seg ||
		    r->rg_now_ns < r->rg_start_ns[s])
			continue;
		(void)model_segment(r->rg_model, s, &pos, &vel);
		d = fabs(r->rg_target_mm[s] - pos * 1e3);
		v = fmin(r->rg_speed_mm_s[s], r->rg_v_mm_s[s] + a * dt);
		v = fmin(v, sqrt(2 * a * d) + a * dt);
		if (v < 0.05)
			v = 0.05;
		r->rg_v_mm_s[s] = v;
		(void)model_move(r->rg_model, s, r->rg_target_mm[s] * 1e-3,
		    v * 1e-3);
	}
}

/* Faults on demand due by rig time t_ns: is fault i due? */
static int
simrig_fault_due(const struct simrig *r, int i, int64_t t_ns)
{
	const struct simrig_fault	*f = &r->rg_cfg.cf_faults[i];

	return !r->rg_fired[i] && r->rg_first_move_ns >= 0 &&
	    t_ns >= r->rg_first_move_ns + (int64_t)(f->fl_at_s * 1e9);
}

/*
 * Time-triggered faults: dropout, silence, a stuck segment, a position
 * that reads NaN, the clock set back, the force counter restarted.
 */
static void
simrig_faults_now(struct simrig *r)
{
	double	pos, vel;
	int	i;

	for (i = 0; i < r->rg_cfg.cf_nfaults; i++) {
		if (!simrig_fault_due(r, i, r->rg_now_ns))
			continue;
		switch (r->rg_cfg.cf_faults[i].fl_kind) {
		case SIMRIG_F_DROPOUT:
			log_warnx("simnode: fault: dropout (leaving the domain)");
			r->rg_gone = 1;
			break;
		case SIMRIG_F_SILENT:
			log_warnx("simnode: fault: silent from now on");
			r->rg_silent = 1;
			break;
		case SIMRIG_F_NANPOS:
			r->rg_nanpos_seg = (int)r->rg_cfg.cf_faults[i].fl_arg;
			r->rg_nanpos_end_ns = r->rg_now_ns + SIM_STATUS_NS;
			log_warnx("simnode: fault: segment %d's position reads "
			    "NaN for 1 s", r->rg_nanpos_seg);
			break;
		case SIMRIG_F_CLOCKBACK:
			r->rg_back_ns += (int64_t)(r->rg_cfg.cf_faults[i].fl_arg *
			    1e9);
			log_warnx("simnode: fault: the clock steps back %.3f s",
			    r->rg_cfg.cf_faults[i].fl_arg);
			break;
		case SIMRIG_F_SEQRESET:
			log_warnx("simnode: fault: the force counter starts "
			    "again at 0 (it was at %" PRIu64 ")", r->rg_force_seq);
			r->rg_force_seq = 0;
			break;
		case SIMRIG_F_STUCK:
			r->rg_stuck_seg = (int)r->rg_cfg.cf_faults[i].fl_arg;
			(void)model_segment(r->rg_model, r->rg_stuck_seg,
			    &pos, &vel);
			(void)model_move(r->rg_model, r->rg_stuck_seg, pos,
			    1e-3);
			log_warnx("simnode: fault: segment %d stuck at %.3f mm",
			    r->rg_stuck_seg, pos * 1e3);
			break;
		default:
			continue;	/* sample faults: simrig_faults_sample() */
		}
		r->rg_fired[i] = 1;
	}
}

/*
 * Sample-triggered faults on the batch entry i (just written), and the
 * rig-side force interlock (4).  @retval entries added (a duplicate)
 */
static uint32_t
simrig_faults_sample(struct simrig *r, uint32_t i)
{
	struct simrig_force	*fs = &r->rg_batch[i];
	uint32_t		 added = 0;
	int			 f;

	for (f = 0; f < r->rg_cfg.cf_nfaults; f++) {
		if (!simrig_fault_due(r, f, fs->fs_t_ns))
			continue;
		switch (r->rg_cfg.cf_faults[f].fl_kind) {
		case SIMRIG_F_SPIKE:
			fs->fs_force_n = r->rg_cfg.cf_faults[f].fl_arg;
			break;
		case SIMRIG_F_NAN:
			fs->fs_force_n = NAN;
			break;
		case SIMRIG_F_GAP:
			fs->fs_seq = r->rg_force_seq++;	/* one seq never sent */
			break;
		case SIMRIG_F_BACKWARDS:
			fs->fs_t_ns -= 5 * SIMRIG_MS_NS;
			break;
		case SIMRIG_F_DUP:
			if (i + 1 < SIMRIG_BATCH_MAX) {
				r->rg_batch[i + 1] = *fs;
				added = 1;
			}
			break;
		default:
			continue;
		}
		r->rg_fired[f] = 1;
		log_warnx("simnode: fault: %s at seq %" PRIu64,
		    simrig_fault_names[r->rg_cfg.cf_faults[f].fl_kind],
		    fs->fs_seq);
	}
	if (!r->rg_latched && isfinite(fs->fs_force_n) &&
	    fs->fs_force_n > r->rg_cfg.cf_force_limit_n) {
		/* A retract under way goes on: it is the way out. */
		if (r->rg_retract_id == 0)
			simrig_do_stop(r, 0);
		r->rg_latched = 1;
		snprintf(r->rg_fault, sizeof(r->rg_fault), "safety: force "
		    "%.3f N above the rig's %.3f N limit", fs->fs_force_n,
		    r->rg_cfg.cf_force_limit_n);
		log_warnx("simnode: %s: stopped, latched", r->rg_fault);
		r->rg_status_t_ns = INT64_MIN / 2;	/* publish it now */
	}
	return added;
}

/* (4): the command watchdog of a free-running rig. */
static int
simrig_watchdog(struct simrig *r, const struct simrig_sink *sk,
    int64_t wall_ns)
{
	int64_t	quiet;
	int	s, moving = 0;

	if (!r->rg_cfg.cf_hardware_like || r->rg_watchdog_ms == 0 ||
	    r->rg_cfg.cf_breaks & SIMRIG_B_WATCHDOG)	/* (7) */
		return 0;
	for (s = 0; s < SIMRIG_NSEG; s++)
		moving |= r->rg_active[s] != 0;
	quiet = wall_ns - r->rg_hb_wall_ns;
	if (!moving || quiet <= (int64_t)r->rg_watchdog_ms * 1000000)
		return 0;
	simrig_do_stop(r, 0);
	snprintf(r->rg_fault, sizeof(r->rg_fault), "watchdog: no heartbeat "
	    "for %lld ms: stopped", (long long)(quiet / 1000000));
	log_warnx("simnode: %s", r->rg_fault);
	(void)simrig_status(r, sk);
	return 0;
}

/* Advance to the grant, publishing as the contract says. */
static int
simrig_run_to_grant(struct simrig *r, const struct simrig_sink *sk)
{
	double		 force[SIMRIG_BATCH_MAX];
	int64_t		 n, k, next_period, to_done;
	uint32_t	 i;

	while (r->rg_now_ns < r->rg_grant_ns) {
		simrig_faults_now(r);
		if (r->rg_gone || r->rg_silent)
			return 0;
		if (sk->sk_stop != NULL && sk->sk_stop(sk->sk_arg))
			return 0;
		if (simrig_execute(r) && simrig_status(r, sk) == -1)
			return -1;
		if (r->rg_cfg.cf_hardware_like)
			simrig_profile(r);
		next_period = (r->rg_now_ns / SIMRIG_PERIOD_NS + 1) *
		    SIMRIG_PERIOD_NS;
		n = (r->rg_grant_ns < next_period ? r->rg_grant_ns :
		    next_period) - r->rg_now_ns;
		n = (n + SIMRIG_MS_NS - 1) / SIMRIG_MS_NS;
		to_done = simrig_ms_to_completion(r);
		if (to_done < n)
			n = to_done;
		/*
		 * In real time a sample should not wait 100 ms for its batch:
		 * paced, publish every SIM_PACED_MS (the model's output does not
		 * depend on how its time is cut into calls).
		 */
		if (r->rg_cfg.cf_pace > 0 && n > SIM_PACED_MS)
			n = SIM_PACED_MS;
		/* Room for every sample, and for a duplicate fault's copy. */
		if (n > SIMRIG_BATCH_MAX - 1 - (int64_t)r->rg_nbatch)
			n = SIMRIG_BATCH_MAX - 1 - r->rg_nbatch;
		if (n <= 0 && simrig_flush_force(r, sk) == -1)
			return -1;
		if (n <= 0)
			continue;
		if (sk->sk_pace != NULL)
			sk->sk_pace(sk->sk_arg, r->rg_now_ns);
		if (model_run(r->rg_model, (unsigned int)n, force) == -1) {
			snprintf(r->rg_fault, sizeof(r->rg_fault),
			    "model integration failed");
			log_warnx("simnode: %s", r->rg_fault);
			simrig_do_stop(r, 0);
			(void)simrig_status(r, sk);
		}
		for (k = 0; k < n; k++) {
			i = r->rg_nbatch++;
			r->rg_now_ns += SIMRIG_MS_NS;
			r->rg_batch[i].fs_t_ns = r->rg_now_ns;
			r->rg_batch[i].fs_seq = r->rg_force_seq++;
			r->rg_batch[i].fs_force_n = force[k];
			r->rg_nbatch += simrig_faults_sample(r, i);
			if (r->rg_nbatch >= SIMRIG_BATCH_MAX - 1 &&
			    simrig_flush_force(r, sk) == -1)
				return -1;
		}
		r->rg_now_ns = model_time_ns(r->rg_model);
		/*
		 * Paced, say where the clock is every SIM_PACED_MS too, so a
		 * daemon can release and commit samples without waiting for
		 * the 100 ms state (it records states at 10 Hz all the same).
		 */
		if (r->rg_cfg.cf_pace > 0 && (simrig_flush_force(r, sk) == -1 ||
		    (!r->rg_cfg.cf_hardware_like &&
		    r->rg_now_ns % SIMRIG_PERIOD_NS != 0 &&
		    simrig_publish_state(r, sk) == -1)))
			return -1;
		/* (3): the period's data first, then any state. */
		if (r->rg_now_ns % SIMRIG_PERIOD_NS == 0 &&
		    (simrig_flush_force(r, sk) == -1 ||
		    simrig_publish_disp(r, sk) == -1))
			return -1;
		if (simrig_check_completion(r)) {
			(void)simrig_execute(r);
			if (simrig_publish_state(r, sk) == -1)
				return -1;
		}
		if (r->rg_now_ns % SIMRIG_PERIOD_NS == 0 &&
		    r->rg_state_t_ns != r->rg_now_ns &&
		    (!(r->rg_cfg.cf_breaks & SIMRIG_B_STATERATE) ||
		    r->rg_now_ns / SIMRIG_PERIOD_NS % 2 == 0) &&	/* (7) */
		    simrig_publish_state(r, sk) == -1)
			return -1;
		if (r->rg_now_ns - r->rg_status_t_ns >= SIM_STATUS_NS &&
		    simrig_status(r, sk) == -1)
			return -1;
	}
	/*
	 * The grant's end: the daemon needs a state stamped with it.  A
	 * hardware-like rig is not granted time: it states its clock at the
	 * contract's minimum, every 100 ms and at completions, as a bridge
	 * may (contract, "Answers" 2).
	 */
	if (!r->rg_cfg.cf_hardware_like && r->rg_state_t_ns != r->rg_now_ns)
		return simrig_publish_state(r, sk);
	return 0;
}

/* --- the rig ---------------------------------------------------------------------- */

int
simrig_start(struct simrig *r, const struct simrig_sink *sk, int64_t wall_ns)
{
	r->rg_hb_wall_ns = wall_ns;
	if (simrig_status(r, sk) == -1 ||
	    (!(r->rg_cfg.cf_breaks & SIMRIG_B_ANNOUNCE) &&	/* (7) */
	    simrig_publish_state(r, sk) == -1))
		return -1;
	return 0;
}

int
simrig_poll(struct simrig *r, const struct simrig_sink *sk)
{
	if (r->rg_silent || r->rg_gone)
		return 0;
	if (simrig_execute(r) && simrig_status(r, sk) == -1)
		return -1;
	if (r->rg_announce) {
		r->rg_announce = 0;
		if (simrig_status(r, sk) == -1 ||
		    (!(r->rg_cfg.cf_breaks & SIMRIG_B_ANNOUNCE) &&	/* (7) */
		    simrig_publish_state(r, sk) == -1))
			return -1;
	}
	return 0;
}

int
simrig_advance(struct simrig *r, const struct simrig_sink *sk,
    int64_t wall_ns, int64_t rt_until_ns)
{
	if (r->rg_silent || r->rg_gone)
		return 0;
	if (r->rg_cfg.cf_hardware_like) {
		/* Free running: real time x pace, grants ignored. */
		if (simrig_watchdog(r, sk, wall_ns) == -1)
			return -1;
		r->rg_grant_ns = rt_until_ns - rt_until_ns % SIMRIG_MS_NS;
		if (r->rg_grant_ns > r->rg_now_ns)
			return simrig_run_to_grant(r, sk);
		return 0;
	}
	/* (1): run only with every command the grant presumes. */
	if (r->rg_grant_ns > r->rg_now_ns &&
	    r->rg_have_cmd_id >= r->rg_need_cmd_id)
		return simrig_run_to_grant(r, sk);
	return 0;
}

int64_t
simrig_now_ns(const struct simrig *r)
{
	return r->rg_now_ns;
}

int
simrig_gone(const struct simrig *r)
{
	return r->rg_gone;
}

int
simrig_silent(const struct simrig *r)
{
	return r->rg_silent;
}

int
simrig_create(struct simrig **out, const struct simrig_config *cfg,
    uint64_t incarnation)
{
	struct simrig	*r = NULL;

	*out = NULL;
	if ((r = calloc(1, sizeof(*r))) == NULL)
		goto fail;
	r->rg_cfg = *cfg;
	r->rg_first_move_ns = -1;
	r->rg_stuck_seg = -1;
	r->rg_nanpos_seg = -1;
	r->rg_incarnation = incarnation;
	if ((r->rg_model = model_create(NULL, cfg->cf_seed)) == NULL)
		goto fail;
	r->rg_now_ns = model_time_ns(r->rg_model);
	r->rg_hb0_ns = -1;
	r->rg_state_t_ns = -1;
	*out = r;
	return 0;
fail:
	simrig_destroy(r);
	return -1;
}

void
simrig_destroy(struct simrig *r)
{
	if (r == NULL)
		return;
	model_destroy(r->rg_model);
	free(r);
}

void
simrig_touch(struct simrig *r, int64_t wall_ns)
{
	/* (4): a daemon that sends commands is alive, as its heartbeat says */
	if (wall_ns > r->rg_hb_wall_ns)
		r->rg_hb_wall_ns = wall_ns;
}
