/*
 * rigcheck.c -- the conformance kit for rig bridges: play the daemon's side
 * of the topic contract against one rig on a DDS domain and walk the
 * contract clause by clause (protocol-defs/README.md, "Conformance
 * clauses"), one PASS/FAIL line per clause; exit 0 only if none failed.
 *
 * Owns struct rigcheck: a daemon-side topics_set joined with the shipped
 * configuration (as probed joins), its own session and command ids, and
 * what the rig has reported.  One thread.  Design notes:
 * (1) Every wait pumps the topics (rc_pump()): it takes every sample of the
 *     rig, checks the stream rules on it as it arrives, and writes a
 *     heartbeat every 50 ms of wall time unless a clause silenced them.
 * (2) Command clauses (R3-R15) run in order.  Between them the probe is
 *     brought home with a CMD_MOVE of every segment to 0 mm, not with
 *     CMD_RETRACT (a clause of its own), and home is judged on positions,
 *     not on completed_cmd_id, so that one broken rule fails its own
 *     clause and not every clause after it.
 * (3) Stream clauses (R16-R22: rates, sequence, time, data before state,
 *     the status period) are judged on everything received from the end
 *     of R1 to the end of the run; the first violation is kept and
 *     printed.  R1 ends once the streams flow: while a new reader is being
 *     matched, a reliable writer may block and what it wrote before it
 *     knew the reader may not reach it (a DDS discovery transient, not the
 *     rig's doing).
 * (4) Every wait is bounded in wall time (monotonic clock), with the
 *     tolerances named below, so a whole run takes well under a minute
 *     against probesim --hardware-like and a broken rig cannot hang it.
 * (5) A rig in simulated time (RIG_SIMULATED) is granted time as probed
 *     grants it: each heartbeat grants 200 ms past its newest state.
 * (6) Whose stall was it?  A pump turn lasts at most 20 ms and a little; one
 *     that ends RC_STALL_NS late means rigcheck itself did not run (an
 *     overloaded host), and what it then saw is not evidence about the
 *     rig.  A failure with such a stall in its clause (or, for a stream
 *     rule, within RC_STALL_NS x 4 before it was seen) is said to be void,
 *     and a run whose every failure is void exits 3: run it again.
 */
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <dds/dds.h>

#include "args.h"
#include "ids.h"
#include "log.h"
#include "rig.h"
#include "topics.h"

/* A ForceBatch spans less than the topic's 250 ms deadline (R17). */
#define RC_FORCE_SPAN_NS	INT64_C(250000000)
#define RC_NSEG		probe_NSEG
#define RC_ALL_SEGS	((1u << RC_NSEG) - 1)
#define RC_MS		INT64_C(1000000)
#define RC_S		INT64_C(1000000000)
#define RC_TAKE_MAX	64
#define RC_CLAIMS	64

#define RC_HB_NS	(50 * RC_MS)	/* the heartbeat period (contract 14) */
#define RC_WATCHDOG_MS	1000		/* Heartbeat.watchdog_ms, as probed's */
#define RC_FOUND_NS	(10 * RC_S)	/* R1: a rig's status within */
#define RC_POS_MM	0.05	/* at a target: 5 encoder steps of 0.01 mm */
#define RC_SURFACE_MM	0.5	/* at the surface (contract, "Retraction") */
#define RC_AT_ONCE_NS	(1500 * RC_MS)	/* "at once", over DDS and a busy host */
#define RC_STATE_GAP_NS	(110 * RC_MS)	/* R16: 100 ms of rig time and 10% */
#define RC_CLAIM_NS	(1 * RC_S)	/* R21: data due this long after its state */
#define RC_STATUS_GAP_NS (1500 * RC_MS)	/* R22: every second of rig time, +50% */
#define RC_SAFE_MM_S	10.0	/* CMD_RETRACT's safe speed */
#define RC_STALL_NS	(500 * RC_MS)	/* (6): a pump turn this late */

/* The stream clauses' first violations, see (3). */
enum rc_stream {
	RC_S_STATE_RATE = 0,
	RC_S_FORCE_RATE,
	RC_S_DISP_RATE,
	RC_S_SEQ,
	RC_S_TIME,
	RC_S_ORDER,
	RC_S_STATUS,
	RC_S_N
};

/* A state's promise: every force / displacement seq below was written. */
struct rc_claim {
	uint64_t	cl_force;
	uint64_t	cl_disp;
	int64_t		cl_t_ns;	/* the state's rig time */
	int64_t		cl_mono_ns;	/* its arrival */
};

/* The first state where commands completed on the watched segments. */
struct rc_watch {
	uint64_t		w_id;		/* 0: nothing watched */
	unsigned int		w_mask;
	int			w_any, w_all;	/* on some / on every segment */
	uint64_t		w_any_n, w_all_n;	/* at state number */
	probe_SegmentState	w_ss;		/* the state where all had */
	double			w_max_mm[RC_NSEG];	/* tracked until then */
};

struct rigcheck {
	struct topics_set	 rc_ts;
	dds_entity_t		 rc_ws;
	dds_entity_t		 rc_rd[TOPIC_N];	/* read conditions */
	char			 rc_rig_id[33];		/* "": the first rig */
	double			 rc_latch_mm;		/* R14's depth; 0: skip */

	/* our side: the daemon's */
	uint64_t		 rc_session;
	uint64_t		 rc_cmd_id;		/* last written */
	uint64_t		 rc_cmd_ours;	/* last written to the rig's incarnation */
	uint64_t		 rc_hb_seq;
	int			 rc_hb_on;
	int64_t			 rc_hb_next_ns;		/* monotonic */

	/* what the rig reported */
	int			 rc_have_status, rc_have_state;
	probe_RigStatus		 rc_st;
	probe_SegmentState	 rc_ss;
	uint64_t		 rc_nstate;		/* states received */

	/* a clause's view of the motion (rc_track()) */
	double			 rc_max_mm[RC_NSEG], rc_min_mm[RC_NSEG];
	double			 rc_vmax_mm_s[RC_NSEG];	/* from positions */
	double			 rc_force_max_n;	/* raw */
	struct rc_watch		 rc_w;
	int64_t			 rc_v_t_ns;		/* speed: last state used */
	double			 rc_v_mm[RC_NSEG];

	/* the streams, see (3) */
	int64_t			 rc_state_t_ns;		/* newest, -1: none */
	int64_t			 rc_state_gap_ns;	/* the longest */
	uint64_t		 rc_force_next;		/* expected seq */
	uint64_t		 rc_nforce;
	int64_t			 rc_force_t0_ns, rc_force_t_ns;
	uint32_t		 rc_batch_max;
	uint64_t		 rc_disp_next, rc_ndisp;
	int64_t			 rc_disp_t0_ns, rc_disp_t_ns;
	int64_t			 rc_status_t_ns;	/* rig time */
	int64_t			 rc_status_gap_ns;	/* the longest, rig time */
	int64_t			 rc_status_gap_t_ns;	/* ending at rig time */
	struct rc_claim		 rc_claims[RC_CLAIMS];
	int			 rc_nclaims;
	char			 rc_viol[RC_S_N][200];
	int			 rc_viol_void[RC_S_N];	/* (6) */

	/* (6): rigcheck's own stalls */
	int64_t			 rc_turn_ns;		/* last pump turn, mono */
	int64_t			 rc_stall_ns;		/* the last stall's end */
	int64_t			 rc_stall_ms;		/* its length */
	unsigned int		 rc_nstalls;
};

/* One clause: @retval 0 pass, 1 skipped, -1 fail (why says what was seen). */
struct rc_clause {
	const char	*cl_id;
	const char	*cl_title;
	int		(*cl_run)(struct rigcheck *, char *why, size_t whylen);
};

static int64_t
rc_mono_ns(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * RC_S + ts.tv_nsec;
}

static void rc_violate(struct rigcheck *, enum rc_stream, const char *, ...)
    __attribute__((format(printf, 3, 4)));

static void
rc_violate(struct rigcheck *rc, enum rc_stream k, const char *fmt, ...)
{
	va_list	ap;

	if (rc->rc_viol[k][0] != '\0')
		return;		/* the first is kept */
	rc->rc_viol_void[k] = rc->rc_nstalls > 0 && rc_mono_ns() -
	    rc->rc_stall_ns < 4 * RC_STALL_NS;
	va_start(ap, fmt);
	vsnprintf(rc->rc_viol[k], sizeof(rc->rc_viol[k]), fmt, ap);
	va_end(ap);
}

/* --- our side: commands and heartbeats -------------------------------------- */

static void
rc_heartbeat(struct rigcheck *rc)
{
	probe_Heartbeat	hb;
	dds_return_t	ret;

	memset(&hb, 0, sizeof(hb));
	snprintf(hb.rig_id, sizeof(hb.rig_id), "%s", rc->rc_rig_id);
	hb.session = rc->rc_session;
	hb.rig_incarnation = rc->rc_st.incarnation;
	hb.seq = ++rc->rc_hb_seq;
	hb.last_cmd_id = rc->rc_cmd_ours;
	hb.watchdog_ms = RC_WATCHDOG_MS;
	/* (5) */
	hb.grant_until_ns = rc->rc_st.kind == probe_RIG_SIMULATED ?
	    (rc->rc_have_state ? rc->rc_ss.t_ns : rc->rc_st.t_ns) +
	    200 * RC_MS : -1;
	if ((ret = dds_write(rc->rc_ts.ts_writer[TOPIC_HEARTBEAT], &hb)) < 0)
		log_warnx("rigcheck: write heartbeat: %s", dds_strretcode(ret));
}

/*
 * Write one command to incarnation inc (the rig's, or another to see it
 * ignored).  @retval its cmd_id; 0 if it could not be written (logged)
 */
static uint64_t
rc_send_to(struct rigcheck *rc, uint64_t inc, probe_CommandKind kind,
    int seg, double target_mm, double speed_mm_s, uint64_t after)
{
	probe_SegmentCommand	c;
	dds_return_t		ret;

	memset(&c, 0, sizeof(c));
	snprintf(c.rig_id, sizeof(c.rig_id), "%s", rc->rc_rig_id);
	c.session = rc->rc_session;
	c.rig_incarnation = inc;
	c.cmd_id = ++rc->rc_cmd_id;
	c.kind = kind;
	c.segment = (int16_t)seg;
	c.target_mm = target_mm;
	c.speed_mm_s = speed_mm_s;
	c.after_cmd_id = after;
	if ((ret = dds_write(rc->rc_ts.ts_writer[TOPIC_COMMAND], &c)) < 0) {
		log_warnx("rigcheck: write command: %s", dds_strretcode(ret));
		return 0;
	}
	if (inc == rc->rc_st.incarnation)
		rc->rc_cmd_ours = c.cmd_id;
	log_debug("rigcheck: command %" PRIu64 ": kind %d segment %d to %.3f "
	    "mm at %.3f mm/s after %" PRIu64, c.cmd_id, (int)kind, seg,
	    target_mm, speed_mm_s, after);
	return c.cmd_id;
}

static uint64_t
rc_move(struct rigcheck *rc, int seg, double target_mm, double speed_mm_s,
    uint64_t after)
{
	return rc_send_to(rc, rc->rc_st.incarnation, probe_CMD_MOVE, seg,
	    target_mm, speed_mm_s, after);
}

static uint64_t
rc_plain(struct rigcheck *rc, probe_CommandKind kind)
{
	return rc_send_to(rc, rc->rc_st.incarnation, kind, -1, 0, 0, 0);
}

/* --- the rig's side: taking, and the stream rules on arrival ----------------- */

/* (3): R21 -- settle the promises the data has kept, judge overdue ones. */
static void
rc_claims_settle(struct rigcheck *rc, int64_t now)
{
	struct rc_claim	*cl;
	int		 i = 0;

	while (i < rc->rc_nclaims) {
		cl = &rc->rc_claims[i];
		if (rc->rc_force_next >= cl->cl_force &&
		    rc->rc_disp_next >= cl->cl_disp) {
			memmove(cl, cl + 1, (size_t)(rc->rc_nclaims - i - 1) *
			    sizeof(*cl));
			rc->rc_nclaims--;
			continue;
		}
		if (now - cl->cl_mono_ns > RC_CLAIM_NS || rc->rc_nclaims ==
		    RC_CLAIMS)
			rc_violate(rc, RC_S_ORDER, "the state at %.3f s counts "
			    "force below seq %" PRIu64 " and displacement below "
			    "%" PRIu64 ", but %.0f s later only %" PRIu64 " / %"
			    PRIu64 " had arrived", (double)cl->cl_t_ns * 1e-9,
			    cl->cl_force, cl->cl_disp, (double)RC_CLAIM_NS * 1e-9,
			    rc->rc_force_next, rc->rc_disp_next);
		i++;
	}
	if (rc->rc_nclaims == RC_CLAIMS)
		rc->rc_nclaims = 0;	/* judged: start again */
}

static void
rc_on_state(struct rigcheck *rc, const probe_SegmentState *ss)
{
	struct rc_watch	*w = &rc->rc_w;
	double		 dt, v;
	int		 s, any = 0, all = 1;

	if (rc->rc_state_t_ns >= 0) {
		if (ss->t_ns < rc->rc_state_t_ns)
			rc_violate(rc, RC_S_TIME, "SegmentState t_ns went back "
			    "from %.3f s to %.3f s", (double)rc->rc_state_t_ns *
			    1e-9, (double)ss->t_ns * 1e-9);
		else if (ss->t_ns - rc->rc_state_t_ns > rc->rc_state_gap_ns) {
			rc->rc_state_gap_ns = ss->t_ns - rc->rc_state_t_ns;
			if (rc->rc_state_gap_ns > RC_STATE_GAP_NS)
				rc_violate(rc, RC_S_STATE_RATE, "no SegmentState "
				    "for %.0f ms of rig time (%.3f s to %.3f s)",
				    (double)rc->rc_state_gap_ns * 1e-6,
				    (double)rc->rc_state_t_ns * 1e-9,
				    (double)ss->t_ns * 1e-9);
		}
	}
	if (ss->t_ns > rc->rc_state_t_ns)
		rc->rc_state_t_ns = ss->t_ns;
	if (rc->rc_nclaims < RC_CLAIMS) {
		rc->rc_claims[rc->rc_nclaims].cl_force = ss->force_seq_next;
		rc->rc_claims[rc->rc_nclaims].cl_disp = ss->disp_seq_next;
		rc->rc_claims[rc->rc_nclaims].cl_t_ns = ss->t_ns;
		rc->rc_claims[rc->rc_nclaims].cl_mono_ns = rc_mono_ns();
		rc->rc_nclaims++;
	}
	rc->rc_ss = *ss;
	rc->rc_have_state = 1;
	rc->rc_nstate++;
	/* the clause's view: extremes, and speed from positions over >= 50 ms */
	dt = (double)(ss->t_ns - rc->rc_v_t_ns) * 1e-9;
	for (s = 0; s < RC_NSEG; s++) {
		rc->rc_max_mm[s] = fmax(rc->rc_max_mm[s], ss->position_mm[s]);
		rc->rc_min_mm[s] = fmin(rc->rc_min_mm[s], ss->position_mm[s]);
		if (dt >= 0.05) {
			v = fabs(ss->position_mm[s] - rc->rc_v_mm[s]) / dt;
			rc->rc_vmax_mm_s[s] = fmax(rc->rc_vmax_mm_s[s], v);
		}
	}
	if (dt >= 0.05 || dt < 0) {
		rc->rc_v_t_ns = ss->t_ns;
		memcpy(rc->rc_v_mm, ss->position_mm, sizeof(rc->rc_v_mm));
	}
	if (w->w_id == 0 || w->w_all)
		return;
	for (s = 0; s < RC_NSEG; s++) {
		if (!(w->w_mask & (1u << s)))
			continue;
		if (ss->completed_cmd_id[s] >= w->w_id)
			any = 1;
		else
			all = 0;
	}
	if (any && !w->w_any) {
		w->w_any = 1;
		w->w_any_n = rc->rc_nstate;
	}
	if (all) {
		w->w_all = 1;
		w->w_all_n = rc->rc_nstate;
		w->w_ss = *ss;
		memcpy(w->w_max_mm, rc->rc_max_mm, sizeof(w->w_max_mm));
	}
}

static void
rc_on_force(struct rigcheck *rc, const probe_ForceBatch *fb)
{
	const probe_ForceSample	*fs;
	int64_t			 span;
	uint32_t		 i;

	if (fb->samples._length > rc->rc_batch_max)
		rc->rc_batch_max = fb->samples._length;
	if (fb->samples._length > probe_FORCE_BATCH_MAX)
		rc_violate(rc, RC_S_FORCE_RATE, "a ForceBatch of %u samples "
		    "(at most %d)", fb->samples._length, probe_FORCE_BATCH_MAX);
	/* the 250 ms deadline: a message at least that often */
	span = fb->samples._length > 1 ? fb->samples._buffer[
	    fb->samples._length - 1].t_ns - fb->samples._buffer[0].t_ns : 0;
	if (span >= RC_FORCE_SPAN_NS)
		rc_violate(rc, RC_S_FORCE_RATE, "a ForceBatch spanning %.0f ms "
		    "of rig time (the topic's 250 ms deadline wants a message "
		    "at least every 250 ms)", (double)span * 1e-6);
	for (i = 0; i < fb->samples._length; i++) {
		fs = &fb->samples._buffer[i];
		if (rc->rc_nforce == 0) {
			rc->rc_force_t0_ns = fs->t_ns;
		} else {
			if (fs->seq != rc->rc_force_next)
				rc_violate(rc, RC_S_SEQ, "force seq %" PRIu64
				    " after %" PRIu64 " (%s)", fs->seq,
				    rc->rc_force_next - 1, fs->seq >
				    rc->rc_force_next ? "a gap" :
				    "a repeat or a reset");
			if (fs->t_ns <= rc->rc_force_t_ns)
				rc_violate(rc, RC_S_TIME, "force sample seq %"
				    PRIu64 " at %.3f s, not after the one before "
				    "(%.3f s)", fs->seq, (double)fs->t_ns * 1e-9,
				    (double)rc->rc_force_t_ns * 1e-9);
		}
		rc->rc_nforce++;
		rc->rc_force_next = fs->seq + 1;
		if (fs->t_ns > rc->rc_force_t_ns || rc->rc_nforce == 1)
			rc->rc_force_t_ns = fs->t_ns;
		if (isfinite(fs->force_n) && fs->force_n > rc->rc_force_max_n)
			rc->rc_force_max_n = fs->force_n;
	}
}

static void
rc_on_disp(struct rigcheck *rc, const probe_DisplacementField *df)
{
	if (rc->rc_ndisp == 0) {
		rc->rc_disp_t0_ns = df->t_ns;
	} else {
		if (df->seq != rc->rc_disp_next)
			rc_violate(rc, RC_S_SEQ, "displacement seq %" PRIu64
			    " after %" PRIu64, df->seq, rc->rc_disp_next - 1);
		if (df->t_ns <= rc->rc_disp_t_ns)
			rc_violate(rc, RC_S_TIME, "displacement seq %" PRIu64
			    " at %.3f s, not after the one before (%.3f s)",
			    df->seq, (double)df->t_ns * 1e-9,
			    (double)rc->rc_disp_t_ns * 1e-9);
	}
	rc->rc_ndisp++;
	rc->rc_disp_next = df->seq + 1;
	if (df->t_ns > rc->rc_disp_t_ns || rc->rc_ndisp == 1)
		rc->rc_disp_t_ns = df->t_ns;
}

static void
rc_on_status(struct rigcheck *rc, const probe_RigStatus *st)
{
	if (rc->rc_have_status) {
		if (st->incarnation != rc->rc_st.incarnation) {
			/* contract 15; the one checked stays the first */
			rc_violate(rc, RC_S_STATUS, "RigStatus of \"%s\" from "
			    "incarnations %016" PRIx64 " and %016" PRIx64 ": "
			    "two rigs of one id on the domain (ids are unique), "
			    "or the rig restarted during the check",
			    st->rig_id, rc->rc_st.incarnation, st->incarnation);
			return;
		}
		if (st->t_ns < rc->rc_status_t_ns)
			rc_violate(rc, RC_S_TIME, "RigStatus t_ns went back "
			    "from %.3f s to %.3f s", (double)rc->rc_status_t_ns
			    * 1e-9, (double)st->t_ns * 1e-9);
		if (st->t_ns - rc->rc_status_t_ns > rc->rc_status_gap_ns) {
			rc->rc_status_gap_ns = st->t_ns - rc->rc_status_t_ns;
			rc->rc_status_gap_t_ns = st->t_ns;
		}
	}
	rc->rc_status_t_ns = st->t_ns;
	rc->rc_st = *st;
	rc->rc_have_status = 1;
}

/* Take every waiting sample of one topic; those of other rigs are dropped. */
static int
rc_take(struct rigcheck *rc, enum topics_id t)
{
	void			*ptrs[RC_TAKE_MAX];
	dds_sample_info_t	 info[RC_TAKE_MAX];
	const char		*id;
	int			 n, i;

	do {
		ptrs[0] = NULL;
		n = dds_take(rc->rc_rd[t], ptrs, info, RC_TAKE_MAX, RC_TAKE_MAX);
		if (n < 0) {
			log_warnx("rigcheck: take %s: %s", topics_tbl[t].te_name,
			    dds_strretcode(n));
			return -1;
		}
		for (i = 0; i < n; i++) {
			if (!info[i].valid_data)
				continue;
			/* rig_id is the first member of every rig topic */
			id = (const char *)ptrs[i];
			if (t == TOPIC_STATUS && rc->rc_rig_id[0] == '\0')
				snprintf(rc->rc_rig_id, sizeof(rc->rc_rig_id),
				    "%s", id);
			if (strcmp(id, rc->rc_rig_id) != 0 ||
			    (t != TOPIC_STATUS && !rc->rc_have_status))
				continue;
			switch (t) {
			case TOPIC_STATE:
				rc_on_state(rc, ptrs[i]);
				break;
			case TOPIC_FORCE:
				rc_on_force(rc, ptrs[i]);
				break;
			case TOPIC_DISP:
				rc_on_disp(rc, ptrs[i]);
				break;
			case TOPIC_STATUS:
				rc_on_status(rc, ptrs[i]);
				break;
			default:
				break;
			}
		}
		if (n > 0)
			dds_return_loan(rc->rc_rd[t], ptrs, n);
	} while (n == RC_TAKE_MAX);
	return 0;
}

/* (1): take, check and heartbeat for dur_ns of wall time. */
static void
rc_pump(struct rigcheck *rc, int64_t dur_ns)
{
	static const enum topics_id order[] = {
		/* data before the state that counts it, as the rig writes */
		TOPIC_FORCE, TOPIC_DISP, TOPIC_STATE, TOPIC_STATUS
	};
	int64_t	now = rc_mono_ns(), end = now + dur_ns, wait;
	size_t	i;

	do {
		/* (6) */
		if (rc->rc_turn_ns != 0 && now - rc->rc_turn_ns > RC_STALL_NS) {
			rc->rc_nstalls++;
			rc->rc_stall_ns = now;
			rc->rc_stall_ms = (now - rc->rc_turn_ns) / RC_MS;
			log_warnx("rigcheck: this process did not run for %lld "
			    "ms (an overloaded host?)",
			    (long long)rc->rc_stall_ms);
		}
		rc->rc_turn_ns = now;
		if (rc->rc_hb_on && rc->rc_have_status &&
		    now >= rc->rc_hb_next_ns) {
			rc_heartbeat(rc);
			rc->rc_hb_next_ns = now + RC_HB_NS;
		}
		wait = end - now;
		if (rc->rc_hb_on && rc->rc_hb_next_ns - now < wait)
			wait = rc->rc_hb_next_ns - now;
		if (wait > 20 * RC_MS)
			wait = 20 * RC_MS;
		if (wait > 0)
			(void)dds_waitset_wait(rc->rc_ws, NULL, 0, wait);
		for (i = 0; i < sizeof(order) / sizeof(order[0]); i++)
			(void)rc_take(rc, order[i]);
		now = rc_mono_ns();
		rc_claims_settle(rc, now);
	} while (now < end);
}

typedef int (*rc_pred)(const struct rigcheck *, const void *);

/* Pump until pred holds.  @retval 0 it does, -1 not within timeout_ns */
static int
rc_wait(struct rigcheck *rc, rc_pred pred, const void *arg,
    int64_t timeout_ns)
{
	int64_t	end = rc_mono_ns() + timeout_ns;

	for (;;) {
		if (pred(rc, arg))
			return 0;
		if (rc_mono_ns() > end)
			return -1;
		rc_pump(rc, 10 * RC_MS);
	}
}

/* --- predicates -------------------------------------------------------------- */

static int
rc_p_status(const struct rigcheck *rc, const void *arg)
{
	(void)arg;
	return rc->rc_have_status;
}

static int
rc_p_still(const struct rigcheck *rc, const void *arg)
{
	int	s;

	(void)arg;
	for (s = 0; s < RC_NSEG; s++)
		if (rc->rc_ss.moving[s])
			return 0;
	return rc->rc_have_state;
}

static int
rc_p_home(const struct rigcheck *rc, const void *arg)
{
	int	s;

	for (s = 0; s < RC_NSEG; s++)
		if (fabs(rc->rc_ss.position_mm[s]) > RC_POS_MM)
			return 0;
	return rc_p_still(rc, arg);
}

/* rc_p_beyond()'s argument: segment b_seg at b_mm or deeper. */
struct rc_beyond {
	int	b_seg;
	double	b_mm;
};

static int
rc_p_beyond(const struct rigcheck *rc, const void *arg)
{
	const struct rc_beyond	*b = arg;

	return rc->rc_ss.position_mm[b->b_seg] >= b->b_mm;
}

static int
rc_p_watched(const struct rigcheck *rc, const void *arg)
{
	(void)arg;
	return rc->rc_w.w_all;
}

static int
rc_p_session(const struct rigcheck *rc, const void *arg)
{
	(void)arg;
	return rc->rc_st.session == rc->rc_session && rc->rc_have_state &&
	    rc->rc_ss.session == rc->rc_session;
}

static int
rc_p_state_session(const struct rigcheck *rc, const void *arg)
{
	(void)arg;
	return rc->rc_have_state && rc->rc_ss.session == rc->rc_session;
}

static int
rc_p_accepted(const struct rigcheck *rc, const void *arg)
{
	return rc->rc_ss.last_cmd_id >= *(const uint64_t *)arg;
}

static int
rc_p_fault(const struct rigcheck *rc, const void *arg)
{
	(void)arg;
	return rc->rc_st.fault[0] != '\0';
}

static int
rc_p_clear(const struct rigcheck *rc, const void *arg)
{
	(void)arg;
	return rc->rc_st.fault[0] == '\0' && !rc->rc_st.safety_latched;
}

static int
rc_p_latched(const struct rigcheck *rc, const void *arg)
{
	(void)arg;
	return rc->rc_st.safety_latched;
}

/* --- clause helpers ---------------------------------------------------------- */

/* Forget the clause view: extremes from the newest positions. */
static void
rc_track(struct rigcheck *rc)
{
	int	s;

	for (s = 0; s < RC_NSEG; s++) {
		rc->rc_max_mm[s] = rc->rc_min_mm[s] = rc->rc_ss.position_mm[s];
		rc->rc_vmax_mm_s[s] = 0;
	}
	rc->rc_force_max_n = -INFINITY;
}

/* Watch for the first state where command id completed on every mask seg. */
static void
rc_watch(struct rigcheck *rc, unsigned int mask, uint64_t id)
{
	memset(&rc->rc_w, 0, sizeof(rc->rc_w));
	rc->rc_w.w_mask = mask;
	rc->rc_w.w_id = id;
}

/* Rig time a move of d_mm at v_mm_s takes at most: 1.5 x, and 3 s. */
static int64_t
rc_budget_ns(double d_mm, double v_mm_s)
{
	return (int64_t)(1.5e9 * fabs(d_mm) / v_mm_s) + 3 * RC_S;
}

static double
rc_speed(const struct rigcheck *rc, double want_mm_s)
{
	if (rc->rc_st.max_speed_mm_s > 0 && rc->rc_st.max_speed_mm_s < want_mm_s)
		return rc->rc_st.max_speed_mm_s;
	return want_mm_s;
}

static double
rc_deepest(const struct rigcheck *rc)
{
	double	d = 0;
	int	s;

	for (s = 0; s < RC_NSEG; s++)
		d = fmax(d, fabs(rc->rc_ss.position_mm[s]));
	return d;
}

static void
rc_positions(const struct rigcheck *rc, char *buf, size_t len)
{
	snprintf(buf, len, "%.2f %.2f %.2f %.2f mm",
	    rc->rc_ss.position_mm[0], rc->rc_ss.position_mm[1],
	    rc->rc_ss.position_mm[2], rc->rc_ss.position_mm[3]);
}

/* (2): every segment to 0 mm with a plain move; judged on positions. */
static int
rc_home(struct rigcheck *rc, char *why, size_t len)
{
	double	v = rc_speed(rc, RC_SAFE_MM_S);
	char	pos[64];

	if (rc_wait(rc, rc_p_home, NULL, 100 * RC_MS) == 0)
		return 0;
	if (rc_move(rc, -1, 0.0, v, 0) == 0) {
		snprintf(why, len, "setup: cannot write a command");
		return -1;
	}
	if (rc_wait(rc, rc_p_home, NULL, rc_budget_ns(rc_deepest(rc), v)) ==
	    0)
		return 0;
	rc_positions(rc, pos, sizeof(pos));
	snprintf(why, len, "setup: a move of every segment to 0 mm at %.1f "
	    "mm/s did not bring the probe home: %s", v, pos);
	return -1;
}

/* Wait for rc_w (set by rc_watch()); on a timeout say what was seen. */
static int
rc_wait_done(struct rigcheck *rc, int64_t timeout_ns, const char *what,
    char *why, size_t len)
{
	char	pos[64];

	if (rc_wait(rc, rc_p_watched, NULL, timeout_ns) == 0)
		return 0;
	rc_positions(rc, pos, sizeof(pos));
	snprintf(why, len, "%s: command %" PRIu64 " not in completed_cmd_id "
	    "%.1f s later (completed %" PRIu64 " %" PRIu64 " %" PRIu64 " %"
	    PRIu64 "; positions %s)", what, rc->rc_w.w_id,
	    (double)timeout_ns * 1e-9, rc->rc_ss.completed_cmd_id[0],
	    rc->rc_ss.completed_cmd_id[1], rc->rc_ss.completed_cmd_id[2],
	    rc->rc_ss.completed_cmd_id[3], pos);
	return -1;
}

/* Segments of mask at target_mm in the watched completion state. */
static int
rc_at_target(const struct rigcheck *rc, unsigned int mask, double target_mm,
    const char *what, char *why, size_t len)
{
	int	s;

	for (s = 0; s < RC_NSEG; s++)
		if (mask & (1u << s) && fabs(rc->rc_w.w_ss.position_mm[s] -
		    target_mm) > RC_POS_MM) {
			snprintf(why, len, "%s: completed with segment %d at "
			    "%.3f mm, %.3f mm wanted", what, s,
			    rc->rc_w.w_ss.position_mm[s], target_mm);
			return -1;
		}
	return 0;
}

/* (3): judge the streams from here on. */
static void
rc_streams_reset(struct rigcheck *rc)
{
	rc->rc_state_t_ns = -1;
	rc->rc_state_gap_ns = 0;
	rc->rc_nforce = rc->rc_ndisp = 0;
	rc->rc_force_t_ns = rc->rc_disp_t_ns = 0;
	rc->rc_batch_max = 0;
	rc->rc_nclaims = 0;
	rc->rc_status_gap_ns = 0;
	memset(rc->rc_viol, 0, sizeof(rc->rc_viol));
}

/* --- the clauses ---------------------------------------------------------------- */

static int
rc_c_discovery(struct rigcheck *rc, char *why, size_t len)
{
	dds_subscription_matched_status_t		sm;
	dds_requested_incompatible_qos_status_t		iq;
	uint64_t					n0;
	int64_t						end;
	int						t;

	if (rc_wait(rc, rc_p_status, NULL, RC_FOUND_NS) == -1) {
		snprintf(why, len, "no RigStatus%s%s in %.0f s (is the bridge "
		    "on this domain, with the shipped cyclonedds.xml?)",
		    rc->rc_rig_id[0] ? " from " : "", rc->rc_rig_id,
		    (double)RC_FOUND_NS * 1e-9);
		return -1;
	}
	/* (3): the other writers match, and their streams flow */
	n0 = rc->rc_nstate;
	end = rc_mono_ns() + RC_FOUND_NS;
	do
		rc_pump(rc, 100 * RC_MS);
	while ((rc->rc_nstate < n0 + 5 || rc->rc_nforce == 0) &&
	    rc_mono_ns() < end);
	rc_streams_reset(rc);
	for (t = 0; t < TOPIC_N; t++) {
		if (topics_tbl[t].te_dir != TOPICS_TO_DAEMON)
			continue;
		if (dds_get_requested_incompatible_qos_status(
		    rc->rc_ts.ts_reader[t], &iq) == 0 && iq.total_count > 0) {
			snprintf(why, len, "%s: the rig's writer offers a QoS "
			    "incompatible with the contract's (policy id %d)",
			    topics_tbl[t].te_name, (int)iq.last_policy_id);
			return -1;
		}
		if (dds_get_subscription_matched_status(rc->rc_ts.ts_reader[t],
		    &sm) == 0 && sm.current_count == 0) {
			snprintf(why, len, "%s: no writer matched",
			    topics_tbl[t].te_name);
			return -1;
		}
	}
	if (rc->rc_st.incarnation == 0 || (rc->rc_st.kind != probe_RIG_HARDWARE &&
	    rc->rc_st.kind != probe_RIG_SIMULATED)) {
		snprintf(why, len, "RigStatus: incarnation %" PRIu64 ", kind %d",
		    rc->rc_st.incarnation, (int)rc->rc_st.kind);
		return -1;
	}
	snprintf(why, len, "rig \"%s\", %s, incarnation %016" PRIx64,
	    rc->rc_rig_id, rc->rc_st.kind == probe_RIG_HARDWARE ? "hardware" :
	    "simulated", rc->rc_st.incarnation);
	return 0;
}

static int
rc_c_limits(struct rigcheck *rc, char *why, size_t len)
{
	const probe_RigStatus	*st = &rc->rc_st;

	if (!(st->max_travel_mm > 0 && st->max_travel_mm <= 130) ||
	    !(st->max_lead_mm > 0) || !(st->max_speed_mm_s >= 0)) {
		snprintf(why, len, "max_travel_mm %.2f (0 < it <= 130), "
		    "max_lead_mm %.2f (> 0), max_speed_mm_s %.2f (>= 0)",
		    st->max_travel_mm, st->max_lead_mm, st->max_speed_mm_s);
		return -1;
	}
	snprintf(why, len, "travel %.1f mm, lead %.1f mm, speed %.1f mm/s",
	    st->max_travel_mm, st->max_lead_mm, st->max_speed_mm_s);
	return 0;
}

static int
rc_c_session(struct rigcheck *rc, char *why, size_t len)
{
	rc->rc_hb_on = 1;
	if (rc_wait(rc, rc_p_session, NULL, 2 * RC_S) == -1) {
		snprintf(why, len, "2 s after our first heartbeat: RigStatus "
		    "session %016" PRIx64 ", SegmentState session %016" PRIx64
		    ", ours %016" PRIx64 "%s", rc->rc_st.session,
		    rc->rc_ss.session, rc->rc_session, rc->rc_have_state ? "" :
		    " (no state at all)");
		return -1;
	}
	return 0;
}

static int
rc_c_move(struct rigcheck *rc, char *why, size_t len)
{
	uint64_t	before[RC_NSEG], id;
	int		s;

	if (rc_home(rc, why, len) == -1)
		return -1;
	memcpy(before, rc->rc_ss.completed_cmd_id, sizeof(before));
	rc_track(rc);
	id = rc_move(rc, 1, 3.0, 5.0, 0);
	rc_watch(rc, 1u << 1, id);
	if (rc_wait_done(rc, rc_budget_ns(3, 5), "segment 1 to 3 mm at 5 mm/s",
	    why, len) == -1 || rc_at_target(rc, 1u << 1, 3.0, "segment 1",
	    why, len) == -1)
		return -1;
	rc_pump(rc, 200 * RC_MS);
	for (s = 0; s < RC_NSEG; s++) {
		if (s == 1)
			continue;
		if (rc->rc_max_mm[s] - rc->rc_min_mm[s] > RC_POS_MM) {
			snprintf(why, len, "segment %d moved too (%.2f to %.2f "
			    "mm)", s, rc->rc_min_mm[s], rc->rc_max_mm[s]);
			return -1;
		}
		if (rc->rc_ss.completed_cmd_id[s] != before[s]) {
			snprintf(why, len, "completed_cmd_id[%d] changed to %"
			    PRIu64 " though the move named segment 1 only", s,
			    rc->rc_ss.completed_cmd_id[s]);
			return -1;
		}
	}
	if (rc->rc_max_mm[1] > 3.0 + 2 * RC_POS_MM) {
		snprintf(why, len, "segment 1 overshot to %.3f mm",
		    rc->rc_max_mm[1]);
		return -1;
	}
	if (rc->rc_vmax_mm_s[1] > 5.0 * 1.1 + 0.2) {
		snprintf(why, len, "segment 1 ran at %.2f mm/s, 5 asked",
		    rc->rc_vmax_mm_s[1]);
		return -1;
	}
	snprintf(why, len, "at %.3f mm, at most %.2f mm/s",
	    rc->rc_w.w_ss.position_mm[1], rc->rc_vmax_mm_s[1]);
	return 0;
}

static int
rc_c_move_all(struct rigcheck *rc, char *why, size_t len)
{
	uint64_t	id;

	rc_track(rc);
	id = rc_move(rc, -1, 2.0, 4.0, 0);
	rc_watch(rc, RC_ALL_SEGS, id);
	if (rc_wait_done(rc, rc_budget_ns(3, 4), "every segment to 2 mm",
	    why, len) == -1 || rc_at_target(rc, RC_ALL_SEGS, 2.0,
	    "every segment to 2 mm", why, len) == -1)
		return -1;
	return 0;
}

static int
rc_c_buffer(struct rigcheck *rc, char *why, size_t len)
{
	uint64_t	a, b, c;

	/* from 2 mm everywhere: A, then B after A, and C (after 0) behind B */
	rc_track(rc);
	a = rc_move(rc, 0, 6.0, 5.0, 0);
	b = rc_move(rc, 0, 1.0, 5.0, a);
	c = rc_move(rc, 2, 4.0, 5.0, 0);
	rc_watch(rc, 1u << 0, a);
	if (rc_wait_done(rc, rc_budget_ns(4, 5), "A (segment 0 to 6 mm)", why,
	    len) == -1 || rc_at_target(rc, 1u << 0, 6.0, "A", why, len) == -1)
		return -1;
	if (rc->rc_w.w_max_mm[2] > 2.0 + RC_POS_MM) {
		snprintf(why, len, "C (segment 2, queued behind B, which waits "
		    "for A) moved to %.2f mm before A completed: everything "
		    "behind a waiting move must wait too", rc->rc_w.w_max_mm[2]);
		return -1;
	}
	rc_watch(rc, 1u << 0, b);
	if (rc_wait_done(rc, rc_budget_ns(5, 5), "B (segment 0 to 1 mm after A)",
	    why, len) == -1 || rc_at_target(rc, 1u << 0, 1.0, "B", why,
	    len) == -1)
		return -1;
	rc_watch(rc, 1u << 2, c);
	if (rc_wait_done(rc, rc_budget_ns(2, 5), "C (segment 2 to 4 mm)", why,
	    len) == -1 || rc_at_target(rc, 1u << 2, 4.0, "C", why, len) == -1)
		return -1;
	return 0;
}

static int
rc_c_replace(struct rigcheck *rc, char *why, size_t len)
{
	struct rc_beyond	b = { 3, 3.0 };
	uint64_t		id;

	/* from (1, 2, 4, 2) mm */
	rc_track(rc);
	(void)rc_move(rc, 3, 9.0, 2.0, 0);
	if (rc_wait(rc, rc_p_beyond, &b, rc_budget_ns(1, 2)) == -1) {
		snprintf(why, len, "segment 3 did not get to 3 mm on its way to "
		    "9 mm (at %.2f mm)", rc->rc_ss.position_mm[3]);
		return -1;
	}
	id = rc_move(rc, 3, 2.0, 5.0, 0);
	rc_watch(rc, 1u << 3, id);
	if (rc_wait_done(rc, rc_budget_ns(7, 5), "segment 3 to 2 mm (after 0) "
	    "while moving to 9 mm", why, len) == -1 || rc_at_target(rc, 1u << 3,
	    2.0, "the replacing move", why, len) == -1)
		return -1;
	if (rc->rc_w.w_max_mm[3] > 5.0) {
		snprintf(why, len, "segment 3 went on to %.2f mm before the "
		    "replacing move ran (after_cmd_id 0 replaces a move at once)",
		    rc->rc_w.w_max_mm[3]);
		return -1;
	}
	return 0;
}

/* R8's cases: a move of segment seg (-1: all) that must be refused. */
static int
rc_refused(struct rigcheck *rc, int seg, double target_mm,
    double speed_mm_s, const char *what, char *why, size_t len)
{
	char		whyhome[160];
	uint64_t	id;

	if (rc_home(rc, why, len) == -1)
		return -1;
	rc_track(rc);
	id = rc_move(rc, seg, target_mm, speed_mm_s, 0);
	rc_watch(rc, seg < 0 ? RC_ALL_SEGS : 1u << seg, id);
	if (seg < 0)
		seg = 0;	/* segment 0 stands for them all below */
	if (rc_wait(rc, rc_p_watched, NULL, RC_AT_ONCE_NS) == -1) {
		snprintf(why, len, "%s (to %.2f mm at %.2f mm/s): not completed "
		    "at once (a refused move is completed at once, without "
		    "moving); segment %d at %.2f mm", what, target_mm,
		    speed_mm_s, seg, rc->rc_ss.position_mm[seg]);
		(void)rc_home(rc, whyhome, sizeof(whyhome));
		return -1;
	}
	rc_pump(rc, 300 * RC_MS);
	if (rc->rc_max_mm[seg] > RC_POS_MM ||
	    rc->rc_min_mm[seg] < -RC_POS_MM) {
		snprintf(why, len, "%s (to %.2f mm at %.2f mm/s): it ran, "
		    "segment %d went to %.2f mm", what, target_mm, speed_mm_s,
		    seg, fabs(rc->rc_max_mm[seg]) > fabs(rc->rc_min_mm[seg]) ?
		    rc->rc_max_mm[seg] : rc->rc_min_mm[seg]);
		(void)rc_home(rc, whyhome, sizeof(whyhome));
		return -1;
	}
	if (rc->rc_st.safety_latched) {
		snprintf(why, len, "%s: refused, but the rig latched (a "
		    "rejection is not a stop)", what);
		return -1;
	}
	return 0;
}

static int
rc_c_reject(struct rigcheck *rc, char *why, size_t len)
{
	const probe_RigStatus	*st = &rc->rc_st;

	/* every segment, so that the lead limit is not what refuses it */
	if (rc_refused(rc, -1, st->max_travel_mm + 1.0, 5.0, "every segment "
	    "beyond max_travel_mm", why, len) == -1 || rc_refused(rc, 0, -1.0,
	    5.0, "segment 0 to a negative target", why, len) == -1 ||
	    rc_refused(rc, 0, 1.0, 0.0, "segment 0 at speed 0", why, len) == -1)
		return -1;
	if (st->max_lead_mm + 1.0 <= st->max_travel_mm && rc_refused(rc, 0,
	    st->max_lead_mm + 1.0, 5.0, "segment 0 leading by more than "
	    "max_lead_mm", why, len) == -1)
		return -1;
	if (st->max_speed_mm_s > 0 && rc_refused(rc, 0, 1.0,
	    st->max_speed_mm_s * 1.5, "segment 0 faster than max_speed_mm_s",
	    why, len) == -1)
		return -1;
	return 0;
}

static int
rc_c_stop(struct rigcheck *rc, char *why, size_t len)
{
	struct rc_beyond	b = { 0, 2.0 };
	double			held[RC_NSEG];
	uint64_t		a, w, stop, m;
	int			s;

	if (rc_home(rc, why, len) == -1)
		return -1;
	rc_track(rc);
	a = rc_move(rc, 0, 8.0, 4.0, 0);
	w = rc_move(rc, 1, 5.0, 5.0, a);	/* queued: must be dropped */
	if (rc_wait(rc, rc_p_beyond, &b, rc_budget_ns(2, 4)) == -1) {
		snprintf(why, len, "setup: segment 0 did not get to 2 mm");
		return -1;
	}
	stop = rc_plain(rc, probe_CMD_STOP_ALL);
	rc_watch(rc, RC_ALL_SEGS, stop);
	if (rc_wait_done(rc, RC_AT_ONCE_NS, "STOP_ALL (it sets completed_cmd_id "
	    "on every segment, moving or not)", why, len) == -1)
		return -1;
	if (rc_wait(rc, rc_p_still, NULL, RC_AT_ONCE_NS) == -1) {
		snprintf(why, len, "segments still moving %.1f s after STOP_ALL "
		    "completed", (double)RC_AT_ONCE_NS * 1e-9);
		return -1;
	}
	memcpy(held, rc->rc_ss.position_mm, sizeof(held));
	rc_pump(rc, 500 * RC_MS);
	for (s = 0; s < RC_NSEG; s++)
		if (fabs(rc->rc_ss.position_mm[s] - held[s]) > RC_POS_MM) {
			snprintf(why, len, "segment %d did not hold: %.2f mm, "
			    "then %.2f mm", s, held[s], rc->rc_ss.position_mm[s]);
			return -1;
		}
	if (rc->rc_ss.position_mm[0] > 8.0 - RC_POS_MM) {
		snprintf(why, len, "segment 0 finished its move (%.2f mm): "
		    "the stop did not stop it", rc->rc_ss.position_mm[0]);
		return -1;
	}
	if (rc->rc_max_mm[1] > RC_POS_MM) {
		snprintf(why, len, "the move queued before STOP_ALL ran "
		    "(segment 1 to %.2f mm): a stop drops the queue",
		    rc->rc_max_mm[1]);
		return -1;
	}
	/* contract 8: naming a dropped id means "at once" */
	m = rc_move(rc, 1, 1.0, 5.0, w);
	rc_watch(rc, 1u << 1, m);
	if (rc_wait_done(rc, rc_budget_ns(1, 5), "a move after the dropped "
	    "command (after_cmd_id naming a dropped id runs at once)", why,
	    len) == -1)
		return -1;
	return 0;
}

static int
rc_c_retract(struct rigcheck *rc, char *why, size_t len)
{
	struct rc_beyond	b = { 0, 4.0 };
	double			safe = rc_speed(rc, RC_SAFE_MM_S), v;
	uint64_t		a, r, m;
	int			s;

	if (rc_home(rc, why, len) == -1)
		return -1;
	(void)rc_move(rc, 3, 2.0, 5.0, 0);
	rc_track(rc);
	a = rc_move(rc, 0, 8.0, 4.0, 0);
	(void)rc_move(rc, 1, 5.0, 5.0, a);	/* queued: must be dropped */
	if (rc_wait(rc, rc_p_beyond, &b, rc_budget_ns(4, 4)) == -1) {
		snprintf(why, len, "setup: segment 0 did not get to 4 mm");
		return -1;
	}
	r = rc_plain(rc, probe_CMD_RETRACT);
	m = rc_move(rc, 2, 2.0, 5.0, 0);	/* behind: waits for the surface */
	rc_watch(rc, RC_ALL_SEGS, r);
	if (rc_wait_done(rc, rc_budget_ns(rc_deepest(rc), safe), "RETRACT",
	    why, len) == -1)
		return -1;
	if (rc->rc_w.w_any_n != rc->rc_w.w_all_n) {
		snprintf(why, len, "the retract completed on some segments "
		    "%" PRIu64 " state(s) before the others (on all at once, "
		    "when every segment is at the surface)",
		    rc->rc_w.w_all_n - rc->rc_w.w_any_n);
		return -1;
	}
	for (s = 0; s < RC_NSEG; s++)
		if (fabs(rc->rc_w.w_ss.position_mm[s]) > RC_SURFACE_MM) {
			snprintf(why, len, "the retract completed with segment "
			    "%d at %.2f mm", s, rc->rc_w.w_ss.position_mm[s]);
			return -1;
		}
	if (rc->rc_w.w_max_mm[1] > RC_POS_MM) {
		snprintf(why, len, "the move queued before the retract ran "
		    "(segment 1 to %.2f mm): a retract drops the queue",
		    rc->rc_w.w_max_mm[1]);
		return -1;
	}
	if (rc->rc_w.w_max_mm[2] > RC_SURFACE_MM) {
		snprintf(why, len, "the move behind the retract ran before it "
		    "completed (segment 2 at %.2f mm)", rc->rc_w.w_max_mm[2]);
		return -1;
	}
	v = 0;
	for (s = 0; s < RC_NSEG; s++)
		v = fmax(v, rc->rc_vmax_mm_s[s]);
	if (v > safe * 1.1 + 0.2) {
		snprintf(why, len, "retracted at %.2f mm/s, above the safe "
		    "%.1f mm/s", v, safe);
		return -1;
	}
	rc_watch(rc, 1u << 2, m);
	if (rc_wait_done(rc, rc_budget_ns(2, 5), "the move behind the retract",
	    why, len) == -1)
		return -1;
	if (rc_home(rc, why, len) == -1)
		return -1;
	r = rc_plain(rc, probe_CMD_RETRACT);
	rc_watch(rc, RC_ALL_SEGS, r);
	if (rc_wait_done(rc, RC_AT_ONCE_NS, "a RETRACT at the surface "
	    "(completes at once)", why, len) == -1)
		return -1;
	snprintf(why, len, "at most %.2f mm/s", v);
	return 0;
}

static int
rc_c_new_sample(struct rigcheck *rc, char *why, size_t len)
{
	char		old[sizeof(rc->rc_st.sample_id)];
	uint64_t	id;
	int		s;

	snprintf(old, sizeof(old), "%s", rc->rc_st.sample_id);
	rc_track(rc);
	id = rc_plain(rc, probe_CMD_NEW_SAMPLE);
	if (rc_wait(rc, rc_p_accepted, &id, RC_AT_ONCE_NS) == -1) {
		snprintf(why, len, "last_cmd_id %" PRIu64 " %.1f s later, not "
		    "the NEW_SAMPLE's %" PRIu64, rc->rc_ss.last_cmd_id,
		    (double)RC_AT_ONCE_NS * 1e-9, id);
		return -1;
	}
	rc_pump(rc, 300 * RC_MS);
	for (s = 0; s < RC_NSEG; s++)
		if (rc->rc_max_mm[s] - rc->rc_min_mm[s] > RC_POS_MM) {
			snprintf(why, len, "segment %d moved (%.2f to %.2f mm)",
			    s, rc->rc_min_mm[s], rc->rc_max_mm[s]);
			return -1;
		}
	if (rc->rc_st.kind == probe_RIG_HARDWARE && (rc->rc_st.sample_loaded ||
	    rc->rc_st.sample_id[0] != '\0')) {
		snprintf(why, len, "a hardware rig reports sample_loaded %d, "
		    "sample_id \"%s\" (false and \"\": samples are the "
		    "operator's)", rc->rc_st.sample_loaded, rc->rc_st.sample_id);
		return -1;
	}
	if (rc->rc_st.kind == probe_RIG_SIMULATED && (!rc->rc_st.sample_loaded ||
	    rc->rc_st.sample_id[0] == '\0' || strcmp(old,
	    rc->rc_st.sample_id) == 0)) {
		snprintf(why, len, "a simulator reports sample_loaded %d, "
		    "sample_id \"%s\" (a new one named)",
		    rc->rc_st.sample_loaded, rc->rc_st.sample_id);
		return -1;
	}
	return 0;
}

static int
rc_c_incarnation(struct rigcheck *rc, char *why, size_t len)
{
	uint64_t	last = rc->rc_ss.last_cmd_id, id;

	rc_track(rc);
	id = rc_send_to(rc, rc->rc_st.incarnation ^ UINT64_C(0x5a5a5a5a5a5a5a5a),
	    probe_CMD_MOVE, 0, 3.0, 5.0, 0);
	rc_pump(rc, 1 * RC_S);
	if (rc->rc_max_mm[0] - rc->rc_min_mm[0] > RC_POS_MM ||
	    rc->rc_ss.last_cmd_id >= id || rc->rc_ss.completed_cmd_id[0] >= id) {
		snprintf(why, len, "a move for another incarnation was taken: "
		    "segment 0 %.2f to %.2f mm, last_cmd_id %" PRIu64 " (was %"
		    PRIu64 ")", rc->rc_min_mm[0], rc->rc_max_mm[0],
		    rc->rc_ss.last_cmd_id, last);
		return -1;
	}
	return 0;
}

static int
rc_c_watchdog(struct rigcheck *rc, char *why, size_t len)
{
	struct rc_beyond	b = { 0, 1.0 };
	char			whyhome[160];
	uint64_t		a;
	int64_t			t0, t1 = 0;
	int			rv = -1;

	if (rc->rc_st.kind == probe_RIG_SIMULATED) {
		snprintf(why, len, "a lock-step simulator stops with its grants "
		    "(contract 10)");
		return 1;
	}
	if (rc_home(rc, why, len) == -1)
		return -1;
	a = rc_move(rc, 0, 9.0, 2.0, 0);
	if (rc_wait(rc, rc_p_beyond, &b, rc_budget_ns(1, 2)) == -1) {
		snprintf(why, len, "setup: segment 0 did not get to 1 mm");
		return -1;
	}
	rc->rc_hb_on = 0;
	t0 = rc_mono_ns();
	if (rc_wait(rc, rc_p_still, NULL, (RC_WATCHDOG_MS + 1000) * RC_MS) ==
	    -1) {
		snprintf(why, len, "still moving %.1f s after the last heartbeat "
		    "(watchdog_ms %d): segment 0 at %.2f mm",
		    (double)(rc_mono_ns() - t0) * 1e-9, RC_WATCHDOG_MS,
		    rc->rc_ss.position_mm[0]);
		goto out;
	}
	t1 = rc_mono_ns();
	if (t1 - t0 < (RC_WATCHDOG_MS - 200) * RC_MS) {
		snprintf(why, len, "stopped %.2f s after the last heartbeat, "
		    "before watchdog_ms %d", (double)(t1 - t0) * 1e-9,
		    RC_WATCHDOG_MS);
		goto out;
	}
	if (rc_wait(rc, rc_p_fault, NULL, RC_AT_ONCE_NS) == -1) {
		snprintf(why, len, "stopped, but RigStatus.fault is empty (say "
		    "so in fault)");
		goto out;
	}
	if (rc->rc_ss.completed_cmd_id[0] >= a) {
		snprintf(why, len, "the stopped move is reported completed "
		    "(completed_cmd_id[0] %" PRIu64 ")",
		    rc->rc_ss.completed_cmd_id[0]);
		goto out;
	}
	rv = 0;
out:
	rc->rc_hb_on = 1;
	if (rv == 0 && rc_wait(rc, rc_p_clear, NULL, RC_AT_ONCE_NS) == -1) {
		snprintf(why, len, "the watchdog's fault \"%s\" did not clear "
		    "with the heartbeats back", rc->rc_st.fault);
		rv = -1;
	}
	if (rv == 0)
		snprintf(why, len, "stopped %.2f s after the last heartbeat, "
		    "said and cleared", (double)(t1 - t0) * 1e-9);
	(void)rc_home(rc, whyhome, sizeof(whyhome));
	return rv;
}

static int
rc_latch_body(struct rigcheck *rc, char *why, size_t len)
{
	double		v = rc_speed(rc, 20.0), d = rc->rc_latch_mm, p0, peak;
	char		whyhome[160];
	uint64_t	id;

	if (d <= 0)
		return 1;
	if (d > rc->rc_st.max_travel_mm)
		d = rc->rc_st.max_travel_mm;
	if (rc_home(rc, why, len) == -1)
		return -1;
	rc_track(rc);
	(void)rc_move(rc, -1, d, v, 0);
	if (rc_wait(rc, rc_p_latched, NULL, rc_budget_ns(d, v)) == -1) {
		snprintf(why, len, "the rig never latched on the way in to %.1f "
		    "mm (peak raw force %.3f N): give its interlock a force "
		    "above its limit (probesim --force-limit), or --no-latch",
		    d, rc->rc_force_max_n);
		(void)rc_home(rc, whyhome, sizeof(whyhome));
		return -1;
	}
	if (rc_wait(rc, rc_p_still, NULL, RC_AT_ONCE_NS) == -1) {
		snprintf(why, len, "latched, but still moving %.1f s later",
		    (double)RC_AT_ONCE_NS * 1e-9);
		return -1;
	}
	if (rc->rc_st.fault[0] == '\0') {
		snprintf(why, len, "latched with an empty fault (say why)");
		return -1;
	}
	peak = rc->rc_force_max_n;
	rc_track(rc);
	p0 = rc->rc_ss.position_mm[0];
	id = rc_move(rc, 0, p0 + 2.0, 2.0, 0);
	rc_watch(rc, 1u << 0, id);
	if (rc_wait(rc, rc_p_watched, NULL, RC_AT_ONCE_NS) == 0)
		rc_pump(rc, 300 * RC_MS);
	if (!rc->rc_w.w_all || rc->rc_max_mm[0] > p0 + RC_POS_MM) {
		snprintf(why, len, "an inward move while latched was not refused "
		    "(completed at once: %s; segment 0 %.2f to %.2f mm)",
		    rc->rc_w.w_all ? "yes" : "no", p0, rc->rc_max_mm[0]);
		(void)rc_home(rc, whyhome, sizeof(whyhome));
		return -1;
	}
	id = rc_plain(rc, probe_CMD_RETRACT);
	rc_watch(rc, RC_ALL_SEGS, id);
	if (rc_wait_done(rc, rc_budget_ns(d, rc_speed(rc, RC_SAFE_MM_S)),
	    "RETRACT while latched", why, len) == -1)
		return -1;
	id = rc_plain(rc, probe_CMD_ACK_SAFETY);
	if (rc_wait(rc, rc_p_clear, NULL, RC_AT_ONCE_NS) == -1) {
		snprintf(why, len, "ACK_SAFETY: still latched %d, fault \"%s\"",
		    rc->rc_st.safety_latched, rc->rc_st.fault);
		return -1;
	}
	snprintf(why, len, "latched at %.1f mm, peak %.3f N raw", p0, peak);
	return 0;
}

/* R14, and whatever it saw, the rig unlatched and home for the next. */
static int
rc_c_latch(struct rigcheck *rc, char *why, size_t len)
{
	char	whyhome[160];
	int	rv = rc_latch_body(rc, why, len);

	if (rv != 1 && (rc->rc_st.safety_latched || rc->rc_st.fault[0])) {
		(void)rc_plain(rc, probe_CMD_ACK_SAFETY);
		(void)rc_wait(rc, rc_p_clear, NULL, RC_AT_ONCE_NS);
	}
	(void)rc_home(rc, whyhome, sizeof(whyhome));
	return rv;
}

static int
rc_c_new_session(struct rigcheck *rc, char *why, size_t len)
{
	struct rc_beyond	b = { 0, 1.0 };
	double			held;
	uint64_t		a, m;
	int			s;

	if (rc_home(rc, why, len) == -1)
		return -1;
	a = rc_move(rc, 0, 8.0, 2.0, 0);
	(void)rc_move(rc, 1, 3.0, 5.0, a);	/* the old session's queue */
	if (rc_wait(rc, rc_p_beyond, &b, rc_budget_ns(1, 2)) == -1) {
		snprintf(why, len, "setup: segment 0 did not get to 1 mm");
		return -1;
	}
	rc_track(rc);
	rc->rc_session = ids_random();		/* a daemon restarted */
	rc->rc_cmd_id = rc->rc_cmd_ours = 0;
	rc->rc_hb_next_ns = 0;			/* its first heartbeat now */
	if (rc_wait(rc, rc_p_state_session, NULL, RC_AT_ONCE_NS) == -1) {
		snprintf(why, len, "no SegmentState of the new session %.1f s "
		    "after its first heartbeat (one at once)",
		    (double)RC_AT_ONCE_NS * 1e-9);
		return -1;
	}
	for (s = 0; s < RC_NSEG; s++)
		if (rc->rc_ss.completed_cmd_id[s] != 0) {
			snprintf(why, len, "the new session's first state shows "
			    "completed_cmd_id[%d] %" PRIu64 ", an old session's "
			    "id", s, rc->rc_ss.completed_cmd_id[s]);
			return -1;
		}
	if (rc_wait(rc, rc_p_session, NULL, RC_AT_ONCE_NS) == -1) {
		snprintf(why, len, "RigStatus.session not the new one");
		return -1;
	}
	if (rc_wait(rc, rc_p_still, NULL, RC_AT_ONCE_NS) == -1) {
		snprintf(why, len, "still moving in the new session (a new "
		    "session stops every segment)");
		return -1;
	}
	held = rc->rc_ss.position_mm[0];
	rc_pump(rc, 500 * RC_MS);
	if (fabs(rc->rc_ss.position_mm[0] - held) > RC_POS_MM ||
	    rc->rc_max_mm[1] > RC_POS_MM) {
		snprintf(why, len, "the old session's moves ran on (segment 0 "
		    "%.2f to %.2f mm, segment 1 to %.2f mm)", held,
		    rc->rc_ss.position_mm[0], rc->rc_max_mm[1]);
		return -1;
	}
	m = rc_move(rc, 0, 0.0, 5.0, 0);	/* cmd_id 1 again */
	rc_watch(rc, 1u << 0, m);
	if (rc_wait_done(rc, rc_budget_ns(held, 5), "the new session's command "
	    "1", why, len) == -1)
		return -1;
	return 0;
}

/* --- the stream clauses, see (3) ------------------------------------------------- */

static int
rc_stream(const struct rigcheck *rc, enum rc_stream k, char *why, size_t len)
{
	if (rc->rc_viol[k][0] == '\0')
		return 0;
	snprintf(why, len, "%s%s", rc->rc_viol[k], rc->rc_viol_void[k] ?
	    " [void: rigcheck itself had just stalled]" : "");
	return rc->rc_viol_void[k] ? -2 : -1;
}

static int
rc_c_state_rate(struct rigcheck *rc, char *why, size_t len)
{
	int	rv;

	if ((rv = rc_stream(rc, RC_S_STATE_RATE, why, len)) != 0)
		return rv;
	if (rc->rc_nstate < 10) {
		snprintf(why, len, "%" PRIu64 " states in the whole run",
		    rc->rc_nstate);
		return -1;
	}
	snprintf(why, len, "%" PRIu64 " states, at most %.0f ms apart",
	    rc->rc_nstate, (double)rc->rc_state_gap_ns * 1e-6);
	return 0;
}

/* Samples per second of rig time; NAN with fewer than two. */
static double
rc_rate_hz(uint64_t n, int64_t t0_ns, int64_t t1_ns)
{
	if (n < 2 || t1_ns <= t0_ns)
		return NAN;
	return (double)(n - 1) / ((double)(t1_ns - t0_ns) * 1e-9);
}

static int
rc_c_force_rate(struct rigcheck *rc, char *why, size_t len)
{
	double	hz = rc_rate_hz(rc->rc_nforce, rc->rc_force_t0_ns,
		    rc->rc_force_t_ns);
	int	rv;

	if ((rv = rc_stream(rc, RC_S_FORCE_RATE, why, len)) != 0)
		return rv;
	if (!(hz >= 950 && hz <= 1050)) {
		snprintf(why, len, "%.1f force samples per second of rig time "
		    "(%" PRIu64 " samples), 1000 wanted", hz, rc->rc_nforce);
		return -1;
	}
	snprintf(why, len, "%.1f Hz, %" PRIu64 " samples, batches up to %u",
	    hz, rc->rc_nforce, rc->rc_batch_max);
	return 0;
}

static int
rc_c_disp_rate(struct rigcheck *rc, char *why, size_t len)
{
	double	hz = rc_rate_hz(rc->rc_ndisp, rc->rc_disp_t0_ns,
		    rc->rc_disp_t_ns);
	int	rv;

	if ((rv = rc_stream(rc, RC_S_DISP_RATE, why, len)) != 0)
		return rv;
	if (!(hz >= 9.5 && hz <= 10.5)) {
		snprintf(why, len, "%.2f fields per second of rig time (%"
		    PRIu64 " fields), 10 wanted", hz, rc->rc_ndisp);
		return -1;
	}
	snprintf(why, len, "%.2f Hz", hz);
	return 0;
}

static int
rc_c_seq(struct rigcheck *rc, char *why, size_t len)
{
	return rc_stream(rc, RC_S_SEQ, why, len);
}

static int
rc_c_time(struct rigcheck *rc, char *why, size_t len)
{
	return rc_stream(rc, RC_S_TIME, why, len);
}

static int
rc_c_order(struct rigcheck *rc, char *why, size_t len)
{
	rc_pump(rc, RC_CLAIM_NS + 100 * RC_MS);	/* the last states' data */
	return rc_stream(rc, RC_S_ORDER, why, len);
}

static int
rc_c_status(struct rigcheck *rc, char *why, size_t len)
{
	int	rv;

	if ((rv = rc_stream(rc, RC_S_STATUS, why, len)) != 0)
		return rv;
	if (rc->rc_status_gap_ns > RC_STATUS_GAP_NS) {
		snprintf(why, len, "no RigStatus for %.2f s of rig time (until "
		    "%.3f s)", (double)rc->rc_status_gap_ns * 1e-9,
		    (double)rc->rc_status_gap_t_ns * 1e-9);
		return -1;
	}
	snprintf(why, len, "at most %.2f s apart (until rig time %.3f s)",
	    (double)rc->rc_status_gap_ns * 1e-9,
	    (double)rc->rc_status_gap_t_ns * 1e-9);
	return 0;
}

/* The clauses, in the README's order (protocol-defs/README.md). */
static const struct rc_clause rc_clauses[] = {
	{ "R1",  "discovery: RigStatus, QoS matched", rc_c_discovery },
	{ "R2",  "the rig's limits stated", rc_c_limits },
	{ "R3",  "session adopted from the first heartbeat", rc_c_session },
	{ "R4",  "CMD_MOVE of one segment, completed_cmd_id", rc_c_move },
	{ "R5",  "CMD_MOVE of every segment (SEG_ALL)", rc_c_move_all },
	{ "R6",  "motion buffer: after_cmd_id waits", rc_c_buffer },
	{ "R7",  "after_cmd_id 0 replaces a running move", rc_c_replace },
	{ "R8",  "bad moves refused, completed at once", rc_c_reject },
	{ "R9",  "CMD_STOP_ALL", rc_c_stop },
	{ "R10", "CMD_RETRACT", rc_c_retract },
	{ "R11", "CMD_NEW_SAMPLE", rc_c_new_sample },
	{ "R12", "commands for another incarnation ignored", rc_c_incarnation },
	{ "R13", "heartbeat loss: the watchdog", rc_c_watchdog },
	{ "R14", "safety latch and CMD_ACK_SAFETY", rc_c_latch },
	{ "R15", "a new daemon session", rc_c_new_session },
	{ "R16", "SegmentState every 100 ms of rig time", rc_c_state_rate },
	{ "R17", "force at 1 kHz, batches of at most 1000 and 250 ms",
	    rc_c_force_rate },
	{ "R18", "displacement at 10 Hz", rc_c_disp_rate },
	{ "R19", "sequence numbers +1, no gap, no reset", rc_c_seq },
	{ "R20", "rig time never goes backwards", rc_c_time },
	{ "R21", "data before the state that counts it", rc_c_order },
	{ "R22", "RigStatus every second", rc_c_status },
};
#define RC_NCLAUSES	(sizeof(rc_clauses) / sizeof(rc_clauses[0]))

/* --- the program ------------------------------------------------------------------- */

static int
rc_open(struct rigcheck *rc, uint32_t domain, char *err, size_t errlen)
{
	static const enum topics_id rd[] = {
		TOPIC_FORCE, TOPIC_DISP, TOPIC_STATE, TOPIC_STATUS
	};
	struct rig_scan	*sc = NULL;
	char		 ids[1][33];
	dds_return_t	 ret;
	size_t		 i;
	int		 n = 0;

	/* A rig's topics are in its partition: find the first rig if none named. */
	if (rc->rc_rig_id[0] == '\0') {
		if (rig_scan_open(&sc, domain, err, errlen) == -1)
			return -1;
		for (i = 0; i < 200 && (n = rig_scan_poll(sc, ids, 1)) == 0; i++)
			dds_sleepfor(DDS_MSECS(50));
		rig_scan_close(sc);
		if (n <= 0) {
			snprintf(err, errlen, "no rig on DDS domain %u within 10 s",
			    (unsigned)domain);
			return -1;
		}
		snprintf(rc->rc_rig_id, sizeof(rc->rc_rig_id), "%s", ids[0]);
	}
	if (topics_open(&rc->rc_ts, domain, TOPICS_SIDE_DAEMON, rc->rc_rig_id,
	    err, errlen) == -1)
		return -1;
	if ((rc->rc_ws = dds_create_waitset(rc->rc_ts.ts_participant)) < 0) {
		snprintf(err, errlen, "waitset: %s", dds_strretcode(rc->rc_ws));
		return -1;
	}
	for (i = 0; i < sizeof(rd) / sizeof(rd[0]); i++) {
		rc->rc_rd[rd[i]] = dds_create_readcondition(
		    rc->rc_ts.ts_reader[rd[i]], DDS_ANY_STATE);
		if (rc->rc_rd[rd[i]] < 0) {
			snprintf(err, errlen, "read condition: %s",
			    dds_strretcode(rc->rc_rd[rd[i]]));
			return -1;
		}
		if ((ret = dds_waitset_attach(rc->rc_ws, rc->rc_rd[rd[i]],
		    (dds_attach_t)i)) < 0) {
			snprintf(err, errlen, "attach: %s", dds_strretcode(ret));
			return -1;
		}
	}
	rc->rc_session = ids_random();
	rc->rc_state_t_ns = -1;
	return 0;
}

static void
rc_usage(FILE *out)
{
	fprintf(out, "usage: rigcheck [options]\n"
	    "The conformance kit for rig bridges: plays the daemon's side of "
	    "the\ntopic contract (protocol-defs/README.md) against one rig and "
	    "walks it\nclause by clause, one PASS/FAIL line each.  Exit 0 only "
	    "if none failed.\nIt moves the probe: run it on a rig with no "
	    "sample in it.\n\n"
	    "  --domain N      DDS domain id (default 0)\n"
	    "  --rig-id ID     the rig to check (default: the first that "
	    "reports)\n"
	    "  --latch-mm MM   R14 drives every segment in to MM (default 60, at "
	    "most\n"
	    "                  the rig's travel) to see its force interlock "
	    "latch\n"
	    "  --no-latch      skip R14 (a rig that cannot be made to latch)\n"
	    "  --verbose       log every command\n"
	    "  --help          print this help and exit\n\n"
	    "Exit status: 0 every clause passed (or was skipped), 1 a clause "
	    "failed,\n2 bad usage or no DDS, 3 every failure is void: "
	    "rigcheck itself\nstalled (an overloaded host), run it again.\n");
}

int
main(int argc, char **argv)
{
	static const struct option lo[] = {
		{ "domain", required_argument, NULL, 'd' },
		{ "rig-id", required_argument, NULL, 'i' },
		{ "latch-mm", required_argument, NULL, 'L' },
		{ "no-latch", no_argument, NULL, 'N' },
		{ "verbose", no_argument, NULL, 'v' },
		{ "help", no_argument, NULL, 'h' },
		{ NULL, 0, NULL, 0 }
	};
	struct rigcheck	*rc = NULL;
	char		 err[256], why[512];
	uint32_t	 domain = 0;
	size_t		 i;
	int		 c, verbose = 0, r, nfail = 0, nvoid = 0, nskip = 0;
	int		 found = 1;
	unsigned int	 stalls;
	int64_t		 t0;

	if ((rc = calloc(1, sizeof(*rc))) == NULL) {
		fprintf(stderr, "rigcheck: out of memory\n");
		return 2;
	}
	rc->rc_latch_mm = 60.0;
	opterr = 0;
	while ((c = getopt_long(argc, argv, "hv", lo, NULL)) != -1) {
		switch (c) {
		case 'd':
			domain = (uint32_t)args_u64("rigcheck", "domain", optarg,
			    230);
			break;
		case 'i':
			if (strlen(optarg) >= sizeof(rc->rc_rig_id) || !*optarg)
				args_die("rigcheck", "--rig-id: bad id");
			snprintf(rc->rc_rig_id, sizeof(rc->rc_rig_id), "%s",
			    optarg);
			break;
		case 'L':
			rc->rc_latch_mm = args_pos("rigcheck", "latch-mm",
			    optarg);
			break;
		case 'N':
			rc->rc_latch_mm = 0;
			break;
		case 'v':
			verbose = 1;
			break;
		case 'h':
			rc_usage(stdout);
			free(rc);
			return 0;
		default:
			args_die("rigcheck", "unknown option or missing value: %s",
			    argv[optind - 1]);
		}
	}
	if (optind < argc)
		args_die("rigcheck", "unexpected argument \"%s\"", argv[optind]);
	log_init(verbose ? LOG_L_DEBUG : LOG_L_INFO, "rigcheck");
	if (rc_open(rc, domain, err, sizeof(err)) == -1) {
		log_warnx("%s", err);
		topics_close(&rc->rc_ts);
		free(rc);
		topics_fini();
		return 2;
	}
	t0 = rc_mono_ns();
	printf("rigcheck: DDS domain %u, session %016" PRIx64 "\n", domain,
	    rc->rc_session);
	for (i = 0; i < RC_NCLAUSES; i++) {
		why[0] = '\0';
		stalls = rc->rc_nstalls;
		r = found ? rc_clauses[i].cl_run(rc, why, sizeof(why)) : 1;
		if (r == -1 && rc->rc_nstalls != stalls) {	/* (6) */
			snprintf(why + strlen(why), sizeof(why) - strlen(why),
			    " [void: rigcheck itself did not run for %lld ms "
			    "meanwhile]", (long long)rc->rc_stall_ms);
			r = -2;
		}
		if (!found)
			snprintf(why, sizeof(why), "not run: no rig");
		else if (r == 1 && why[0] == '\0')
			snprintf(why, sizeof(why), "not run (--no-latch)");
		printf("%-4s %-4s %-44s%s%s\n", r == 0 ? "PASS" : r == 1 ?
		    "SKIP" : "FAIL", rc_clauses[i].cl_id, rc_clauses[i].cl_title,
		    why[0] ? " " : "", why);
		fflush(stdout);
		nfail += r < 0;
		nvoid += r == -2;
		nskip += r == 1;
		if (i == 0 && r < 0)
			found = 0;
	}
	if (found)
		(void)rc_home(rc, why, sizeof(why));
	printf("rigcheck: %zu clauses, %zu passed, %d failed (%d void), %d "
	    "skipped, in %.1f s\n", RC_NCLAUSES, RC_NCLAUSES - (size_t)nfail -
	    (size_t)nskip, nfail, nvoid, nskip,
	    (double)(rc_mono_ns() - t0) * 1e-9);
	topics_close(&rc->rc_ts);
	free(rc);
	topics_fini();
	if (nfail == 0)
		return 0;
	return nfail == nvoid ? 3 : 1;	/* (6): 3, inconclusive */
}
