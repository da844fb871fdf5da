/*
 * test_simrig.c -- the simulated rig without DDS: the motion buffer, the
 * interlocks and the latch, sessions and incarnations, CMD_RETRACT, the
 * hardware-like rig's persistence across samples, its watchdog, the
 * lock-step grant, fault injection and the determinism of what it
 * publishes (daemon/rig/simrig.c).
 *
 * Each test drives a struct simrig through its API with a recording sink
 * standing in for the topics.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "sha256.h"
#include "simrig.h"

#define T_SESSION	UINT64_C(7)
#define T_INC		UINT64_C(42)
#define T_MS		INT64_C(1000000)

/* What the rig published, as the sink saw it. */
struct rec {
	struct simrig_state	 rc_state;	/* the last */
	struct simrig_status	 rc_status;	/* the last */
	int			 rc_nstate, rc_nstatus, rc_ndisp;
	uint64_t		 rc_nforce;
	double			 rc_max_force_n;
	/* the first state at which completed[0] reached rc_watch_id */
	uint64_t		 rc_watch_id;
	int64_t			 rc_watch_t_ns;
	int			 rc_watch_all;	/* every segment at once */
	struct sha256		 rc_hash;	/* everything, in order */
};

struct t_rig {
	struct simrig		*tr_rig;
	struct simrig_sink	 tr_sink;
	struct rec		 tr_rec;
	uint64_t		 tr_last_id;	/* the newest command sent */
	uint64_t		 tr_session;
	int64_t			 tr_rt_ns;	/* hardware-like: real time */
};

static int
rec_force(void *arg, const struct simrig_force *fs, uint32_t n)
{
	struct rec	*rc = arg;
	uint32_t	 i;

	for (i = 0; i < n; i++)
		if (fs[i].fs_force_n > rc->rc_max_force_n)
			rc->rc_max_force_n = fs[i].fs_force_n;
	rc->rc_nforce += n;
	sha256_update(&rc->rc_hash, fs, n * sizeof(*fs));
	return 0;
}

static int
rec_disp(void *arg, const struct simrig_disp *df)
{
	struct rec	*rc = arg;

	rc->rc_ndisp++;
	sha256_update(&rc->rc_hash, df, sizeof(*df));
	return 0;
}

static int
rec_state(void *arg, const struct simrig_state *ss)
{
	struct rec	*rc = arg;
	int		 s, all = 1;

	rc->rc_state = *ss;
	rc->rc_nstate++;
	if (rc->rc_watch_id != 0 && rc->rc_watch_t_ns < 0 &&
	    ss->ss_completed[0] >= rc->rc_watch_id) {
		rc->rc_watch_t_ns = ss->ss_t_ns;
		for (s = 0; s < SIMRIG_NSEG; s++)
			all &= ss->ss_completed[s] == ss->ss_completed[0];
		rc->rc_watch_all = all;
	}
	sha256_update(&rc->rc_hash, ss, sizeof(*ss));
	return 0;
}

static int
rec_status(void *arg, const struct simrig_status *st)
{
	struct rec	*rc = arg;

	rc->rc_status = *st;
	rc->rc_nstatus++;
	sha256_update(&rc->rc_hash, st, sizeof(*st));
	return 0;
}

static void
t_config(struct simrig_config *cf)
{
	memset(cf, 0, sizeof(*cf));
	cf->cf_seed = 1;
	cf->cf_accel_mm_s2 = 50.0;
	cf->cf_encoder_mm = 0.01;
	cf->cf_force_limit_n = 5.0;
	cf->cf_max_travel_mm = 88.2;
	cf->cf_max_lead_mm = 10.0;
	cf->cf_max_speed_mm_s = 20.0;
}

static void
t_open(struct t_rig *t, const struct simrig_config *cf)
{
	memset(t, 0, sizeof(*t));
	assert_int_equal(simrig_create(&t->tr_rig, cf, T_INC), 0);
	sha256_init(&t->tr_rec.rc_hash);
	t->tr_rec.rc_watch_t_ns = -1;
	t->tr_session = T_SESSION;
	t->tr_sink.sk_arg = &t->tr_rec;
	t->tr_sink.sk_force = rec_force;
	t->tr_sink.sk_disp = rec_disp;
	t->tr_sink.sk_state = rec_state;
	t->tr_sink.sk_status = rec_status;
	assert_int_equal(simrig_start(t->tr_rig, &t->tr_sink, 0), 0);
}

static void
t_close(struct t_rig *t)
{
	simrig_destroy(t->tr_rig);
}

/* Watch for the first state in which command id has completed. */
static void
t_watch(struct t_rig *t, uint64_t id)
{
	t->tr_rec.rc_watch_id = id;
	t->tr_rec.rc_watch_t_ns = -1;
	t->tr_rec.rc_watch_all = 0;
}

/* Send a command of this session; @retval simrig_command()'s */
static int
t_cmd(struct t_rig *t, uint64_t id, enum simrig_cmd_kind kind, int seg,
    double target_mm, double speed_mm_s, uint64_t after)
{
	struct simrig_cmd	c;

	memset(&c, 0, sizeof(c));
	c.cm_session = t->tr_session;
	c.cm_incarnation = T_INC;
	c.cm_id = id;
	c.cm_kind = kind;
	c.cm_segment = seg;
	c.cm_target_mm = target_mm;
	c.cm_speed_mm_s = speed_mm_s;
	c.cm_after_id = after;
	if (id > t->tr_last_id)
		t->tr_last_id = id;
	return simrig_command(t->tr_rig, &c);
}

static int
t_move(struct t_rig *t, uint64_t id, int seg, double target_mm,
    double speed_mm_s, uint64_t after)
{
	return t_cmd(t, id, SIMRIG_CMD_MOVE, seg, target_mm, speed_mm_s, after);
}

static int
t_plain(struct t_rig *t, uint64_t id, enum simrig_cmd_kind kind)
{
	return t_cmd(t, id, kind, SIMRIG_SEG_ALL, 0, 0, 0);
}

/*
 * A heartbeat granting ms more of rig time, presuming every command sent,
 * then a turn: poll and advance (hardware-like: real time moves on by ms).
 */
static void
t_run(struct t_rig *t, int64_t ms)
{
	struct simrig_hb	hb;

	memset(&hb, 0, sizeof(hb));
	hb.hb_session = t->tr_session;
	hb.hb_incarnation = T_INC;
	hb.hb_last_cmd_id = t->tr_last_id;
	hb.hb_grant_ns = simrig_now_ns(t->tr_rig) + ms * T_MS;
	assert_int_equal(simrig_heartbeat(t->tr_rig, &hb, 0), 0);
	assert_int_equal(simrig_poll(t->tr_rig, &t->tr_sink), 0);
	t->tr_rt_ns += ms * T_MS;
	assert_int_equal(simrig_advance(t->tr_rig, &t->tr_sink, 0,
	    t->tr_rt_ns), 0);
}

static void
t_state(struct t_rig *t, struct simrig_state *ss)
{
	simrig_get_state(t->tr_rig, ss);
}

static void
assert_all_at(const struct simrig_state *ss, double mm, double tol)
{
	int	s;

	for (s = 0; s < SIMRIG_NSEG; s++)
		assert_true(fabs(ss->ss_position_mm[s] - mm) <= tol);
}

static void
assert_all_completed(const struct simrig_state *ss, uint64_t id)
{
	int	s;

	for (s = 0; s < SIMRIG_NSEG; s++)
		assert_int_equal(ss->ss_completed[s], id);
}

/* Latch the rig's force interlock: a low limit, a deep move. */
static void
t_latch(struct t_rig *t, uint64_t id)
{
	int	i;

	assert_int_equal(t_move(t, id, SIMRIG_SEG_ALL, 40.0, 20.0, 0), 0);
	for (i = 0; i < 40 && !t->tr_rec.rc_status.st_latched; i++)
		t_run(t, 100);
	assert_true(t->tr_rec.rc_status.st_latched);
	assert_true(strstr(t->tr_rec.rc_status.st_fault, "safety") != NULL);
}

/* --- the tests -------------------------------------------------------------- */

/* (2): the next move starts the millisecond the previous one completes. */
static void
test_simrig_moves_chain(void **state)
{
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_state	ss;
	int64_t			t0;

	(void)state;
	t_config(&cf);
	t_open(&t, &cf);
	t0 = simrig_now_ns(t.tr_rig);
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 5.0, 10.0, 0), 0);
	assert_int_equal(t_move(&t, 2, SIMRIG_SEG_ALL, 1.0, 10.0, 1), 0);
	t_watch(&t, 1);
	t_run(&t, 600);
	assert_int_equal(t.tr_rec.rc_watch_t_ns - t0, 500 * T_MS);
	assert_true(t.tr_rec.rc_watch_all);
	t_watch(&t, 2);
	t_run(&t, 1000);
	/* 4 mm back at 10 mm/s, with no pause in between: 400 ms later. */
	assert_int_equal(t.tr_rec.rc_watch_t_ns - t0, 900 * T_MS);
	t_state(&t, &ss);
	assert_all_at(&ss, 1.0, 1e-6);
	assert_all_completed(&ss, 2);
	assert_int_equal(ss.ss_last_cmd_id, 2);
	t_close(&t);
}

/* (2): a stop-all holds every segment and drops what was queued before. */
static void
test_simrig_stop_all_empties_queue(void **state)
{
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_state	ss;

	(void)state;
	t_config(&cf);
	t_open(&t, &cf);
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 10.0, 10.0, 0), 0);
	t_run(&t, 200);
	assert_int_equal(t_move(&t, 2, SIMRIG_SEG_ALL, 0.0, 10.0, 1), 0);
	assert_int_equal(t_move(&t, 3, 0, 6.0, 10.0, 0), 0);
	assert_int_equal(t_plain(&t, 4, SIMRIG_CMD_STOP_ALL), 0);
	t_run(&t, 2000);
	t_state(&t, &ss);
	assert_all_at(&ss, 2.0, 1e-6);	/* held where the stop found it */
	assert_all_completed(&ss, 4);
	assert_int_equal(ss.ss_last_cmd_id, 4);
	assert_false(ss.ss_moving[0] || ss.ss_moving[1] || ss.ss_moving[2] ||
	    ss.ss_moving[3]);
	t_close(&t);
}

/* (4): a move beyond travel, lead or speed completes at once, unmoved. */
static void
test_simrig_limits_refuse(void **state)
{
	static const struct {
		const char	*id;
		int		 seg;
		double		 target_mm, speed_mm_s;
	} cases[] = {
		{ "sr-3.1", SIMRIG_SEG_ALL, 88.3, 10.0 },	/* travel */
		{ "sr-3.2", SIMRIG_SEG_ALL, -0.5, 10.0 },	/* behind 0 */
		{ "sr-3.3", 1, 10.5, 10.0 },			/* lead */
		{ "sr-3.4", SIMRIG_SEG_ALL, 5.0, 20.5 },	/* speed */
		{ "sr-3.5", SIMRIG_SEG_ALL, 5.0, 0.0 },
		{ "sr-3.6", SIMRIG_SEG_ALL, NAN, 10.0 },
		{ "sr-3.7", 4, 5.0, 10.0 },			/* no segment 4 */
	};
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_state	ss;
	size_t			i;
	int			s;

	(void)state;
	for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		print_message("%s\n", cases[i].id);
		t_config(&cf);
		t_open(&t, &cf);
		assert_int_equal(t_move(&t, 1, cases[i].seg,
		    cases[i].target_mm, cases[i].speed_mm_s, 0), 0);
		t_watch(&t, 1);
		t_run(&t, 300);
		t_state(&t, &ss);
		assert_all_at(&ss, 0.0, 1e-9);
		assert_int_equal(ss.ss_last_cmd_id, 1);
		if (cases[i].seg == SIMRIG_SEG_ALL) {
			/* completed at the very start, not after moving */
			assert_int_equal(t.tr_rec.rc_watch_t_ns, 0);
			assert_all_completed(&ss, 1);
		} else if (cases[i].seg < SIMRIG_NSEG) {
			assert_int_equal(ss.ss_completed[cases[i].seg], 1);
		}
		for (s = 0; s < SIMRIG_NSEG; s++)
			assert_false(ss.ss_moving[s]);
		t_close(&t);
	}
}

/* (4): latched, only outward moves run; CMD_ACK_SAFETY clears it. */
static void
test_simrig_latch_outward_only(void **state)
{
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_state	ss;
	double			at;

	(void)state;
	t_config(&cf);
	cf.cf_force_limit_n = 0.3;
	t_open(&t, &cf);
	t_latch(&t, 1);
	t_state(&t, &ss);
	at = ss.ss_position_mm[0];
	assert_true(at > 0.5 && at < 40.0);	/* stopped on the way */
	/* inward: refused, completed at once without moving */
	assert_int_equal(t_move(&t, 2, SIMRIG_SEG_ALL, at + 2.0, 10.0, 0), 0);
	t_run(&t, 500);
	t_state(&t, &ss);
	assert_all_at(&ss, at, 1e-9);
	assert_all_completed(&ss, 2);
	/* outward: runs */
	assert_int_equal(t_move(&t, 3, SIMRIG_SEG_ALL, at - 0.5, 10.0, 0), 0);
	t_run(&t, 500);
	t_state(&t, &ss);
	assert_all_at(&ss, at - 0.5, 1e-6);
	assert_all_completed(&ss, 3);
	/* the operator's acknowledgement: the latch and its fault go */
	assert_int_equal(t_plain(&t, 4, SIMRIG_CMD_ACK_SAFETY), 0);
	t_run(&t, 10);
	assert_false(t.tr_rec.rc_status.st_latched);
	assert_string_equal(t.tr_rec.rc_status.st_fault, "");
	assert_int_equal(t_move(&t, 5, SIMRIG_SEG_ALL, at, 10.0, 0), 0);
	t_run(&t, 200);
	t_state(&t, &ss);
	assert_all_at(&ss, at, 1e-6);
	assert_all_completed(&ss, 5);
	t_close(&t);
}

/* (5): a new daemon session stops the rig and forgets the old queue. */
static void
test_simrig_new_session_forgets(void **state)
{
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_state	ss;
	int			n;

	(void)state;
	t_config(&cf);
	t_open(&t, &cf);
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 5.0, 10.0, 0), 0);
	assert_int_equal(t_move(&t, 2, SIMRIG_SEG_ALL, 8.0, 10.0, 1), 0);
	t_run(&t, 100);
	n = t.tr_rec.rc_nstatus;
	t.tr_session = 8;
	t.tr_last_id = 0;
	t_run(&t, 2000);
	assert_true(t.tr_rec.rc_nstatus > n);	/* announced itself */
	assert_int_equal(t.tr_rec.rc_status.st_session, 8);
	t_state(&t, &ss);
	assert_int_equal(ss.ss_session, 8);
	assert_all_at(&ss, 1.0, 1e-6);	/* stopped; moves 1, 2 forgotten */
	assert_all_completed(&ss, 0);
	assert_int_equal(ss.ss_last_cmd_id, 0);
	/* the new session's ids start again at 1 */
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 2.0, 10.0, 0), 0);
	t_run(&t, 200);
	t_state(&t, &ss);
	assert_all_at(&ss, 2.0, 1e-6);
	assert_all_completed(&ss, 1);
	t_close(&t);
}

/* (5): commands and heartbeats for another incarnation are ignored. */
static void
test_simrig_other_incarnation_ignored(void **state)
{
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_state	ss;
	struct simrig_cmd	c;
	struct simrig_hb	hb;

	(void)state;
	t_config(&cf);
	t_open(&t, &cf);
	memset(&c, 0, sizeof(c));
	c.cm_session = T_SESSION;
	c.cm_incarnation = T_INC + 1;
	c.cm_id = 1;
	c.cm_kind = SIMRIG_CMD_MOVE;
	c.cm_segment = SIMRIG_SEG_ALL;
	c.cm_target_mm = 5.0;
	c.cm_speed_mm_s = 10.0;
	assert_int_equal(simrig_command(t.tr_rig, &c), 1);
	memset(&hb, 0, sizeof(hb));
	hb.hb_session = T_SESSION;
	hb.hb_incarnation = T_INC + 1;
	hb.hb_grant_ns = 1000 * T_MS;
	assert_int_equal(simrig_heartbeat(t.tr_rig, &hb, 0), 1);
	assert_int_equal(simrig_poll(t.tr_rig, &t.tr_sink), 0);
	assert_int_equal(simrig_advance(t.tr_rig, &t.tr_sink, 0, 0), 0);
	assert_int_equal(simrig_now_ns(t.tr_rig), 0);	/* no grant taken */
	t_run(&t, 1000);
	t_state(&t, &ss);
	assert_all_at(&ss, 0.0, 1e-9);
	assert_int_equal(ss.ss_last_cmd_id, 0);
	assert_int_equal(t.tr_rec.rc_status.st_incarnation, T_INC);
	t_close(&t);
}

/* CMD_RETRACT: every segment to 0 at 10 mm/s, completing on all at once. */
static void
test_simrig_retract(void **state)
{
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_state	ss;
	int64_t			t0;

	(void)state;
	t_config(&cf);
	t_open(&t, &cf);
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 5.0, 20.0, 0), 0);
	assert_int_equal(t_move(&t, 2, 0, 8.0, 20.0, 1), 0);
	t_run(&t, 1000);
	t_state(&t, &ss);
	assert_true(fabs(ss.ss_position_mm[0] - 8.0) < 1e-6);
	t0 = simrig_now_ns(t.tr_rig);
	assert_int_equal(t_plain(&t, 3, SIMRIG_CMD_RETRACT), 0);
	t_watch(&t, 3);
	t_run(&t, 1500);
	/* the farthest, 8 mm out at 10 mm/s: 800 ms; the others wait for it */
	assert_int_equal(t.tr_rec.rc_watch_t_ns - t0, 800 * T_MS);
	assert_true(t.tr_rec.rc_watch_all);
	t_state(&t, &ss);
	assert_all_at(&ss, 0.0, 1e-6);
	assert_all_completed(&ss, 3);
	t_close(&t);

	/* the rig's top speed below 10 mm/s: at that speed */
	t_config(&cf);
	cf.cf_max_speed_mm_s = 5.0;
	t_open(&t, &cf);
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 5.0, 5.0, 0), 0);
	t_run(&t, 1000);
	t0 = simrig_now_ns(t.tr_rig);
	assert_int_equal(t_plain(&t, 2, SIMRIG_CMD_RETRACT), 0);
	t_watch(&t, 2);
	t_run(&t, 1500);
	assert_int_equal(t.tr_rec.rc_watch_t_ns - t0, 1000 * T_MS);
	t_close(&t);
}

/* A retract at the surface completes at once. */
static void
test_simrig_retract_at_surface(void **state)
{
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_state	ss;

	(void)state;
	t_config(&cf);
	t_open(&t, &cf);
	assert_int_equal(t_plain(&t, 1, SIMRIG_CMD_RETRACT), 0);
	assert_int_equal(simrig_poll(t.tr_rig, &t.tr_sink), 0);
	t_state(&t, &ss);	/* no rig time has passed */
	assert_int_equal(ss.ss_t_ns, 0);
	assert_all_completed(&ss, 1);
	assert_int_equal(ss.ss_last_cmd_id, 1);
	t_close(&t);
}

/* A retract overtakes the queue; what follows waits until it is done. */
static void
test_simrig_retract_mid_queue(void **state)
{
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_state	ss;

	(void)state;
	t_config(&cf);
	t_open(&t, &cf);
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 8.0, 10.0, 0), 0);
	assert_int_equal(t_move(&t, 2, SIMRIG_SEG_ALL, 2.0, 10.0, 1), 0);
	assert_int_equal(t_move(&t, 3, SIMRIG_SEG_ALL, 8.0, 10.0, 2), 0);
	t_run(&t, 300);			/* 3 mm into move 1 */
	assert_int_equal(t_move(&t, 4, SIMRIG_SEG_ALL, 6.0, 10.0, 3), 0);
	assert_int_equal(t_plain(&t, 5, SIMRIG_CMD_RETRACT), 0);
	assert_int_equal(t_move(&t, 6, SIMRIG_SEG_ALL, 1.0, 10.0, 0), 0);
	t_run(&t, 200);			/* still retracting: move 6 waits */
	t_state(&t, &ss);
	assert_all_at(&ss, 1.0, 1e-6);
	assert_all_completed(&ss, 0);
	assert_int_equal(ss.ss_last_cmd_id, 5);
	t_watch(&t, 5);
	t_run(&t, 3000);
	assert_int_equal(t.tr_rec.rc_watch_t_ns, 600 * T_MS);	/* 3 mm out */
	/* moves 1-4 dropped; move 6 ran after the retract, and nothing else */
	t_state(&t, &ss);
	assert_all_at(&ss, 1.0, 1e-6);
	assert_all_completed(&ss, 6);
	assert_int_equal(ss.ss_last_cmd_id, 6);
	t_close(&t);
}

/* A retract runs while latched, and the latch stays. */
static void
test_simrig_retract_latched(void **state)
{
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_state	ss;

	(void)state;
	t_config(&cf);
	cf.cf_force_limit_n = 0.3;
	t_open(&t, &cf);
	t_latch(&t, 1);
	assert_int_equal(t_plain(&t, 2, SIMRIG_CMD_RETRACT), 0);
	t_run(&t, 6000);
	t_state(&t, &ss);
	assert_all_at(&ss, 0.0, 1e-6);
	assert_all_completed(&ss, 2);
	assert_true(t.tr_rec.rc_status.st_latched);
	t_close(&t);
}

/* (6): hardware-like, NEW_SAMPLE is ignored and positions persist. */
static void
test_simrig_hardware_keeps_positions(void **state)
{
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_state	ss;
	int			i;

	(void)state;
	t_config(&cf);
	cf.cf_hardware_like = 1;
	cf.cf_pace = 1.0;
	t_open(&t, &cf);
	assert_int_equal(t.tr_rec.rc_status.st_hardware, 1);
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 3.0, 10.0, 0), 0);
	for (i = 0; i < 20; i++)
		t_run(&t, 100);
	t_state(&t, &ss);
	assert_all_at(&ss, 3.0, 1e-9);	/* quantised by the encoders */
	assert_all_completed(&ss, 1);
	assert_int_equal(t_plain(&t, 2, SIMRIG_CMD_NEW_SAMPLE), 0);
	t_run(&t, 500);
	t_state(&t, &ss);
	assert_all_at(&ss, 3.0, 1e-9);
	assert_int_equal(ss.ss_last_cmd_id, 2);
	assert_false(t.tr_rec.rc_status.st_sample_loaded);
	assert_string_equal(t.tr_rec.rc_status.st_sample_id, "");
	t_close(&t);

	/* the lock-step simulator loads a sample, every segment at 0 */
	t_config(&cf);
	t_open(&t, &cf);
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 3.0, 10.0, 0), 0);
	t_run(&t, 500);
	assert_int_equal(t_plain(&t, 2, SIMRIG_CMD_NEW_SAMPLE), 0);
	t_run(&t, 100);
	t_state(&t, &ss);
	assert_all_at(&ss, 0.0, 1e-9);
	assert_true(t.tr_rec.rc_status.st_sample_loaded);
	assert_string_equal(t.tr_rec.rc_status.st_sample_id,
	    "sim-0000000000000001-0000");
	t_close(&t);
}

/* (1): lock-step, the clock stops at the grant, and waits for commands. */
static void
test_simrig_grant_limits_clock(void **state)
{
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_hb	hb;

	(void)state;
	t_config(&cf);
	t_open(&t, &cf);
	t_run(&t, 250);
	assert_int_equal(simrig_now_ns(t.tr_rig), 250 * T_MS);
	assert_int_equal(t.tr_rec.rc_nforce, 250);
	assert_int_equal(t.tr_rec.rc_ndisp, 2);
	assert_int_equal(t.tr_rec.rc_state.ss_t_ns, 250 * T_MS);
	assert_int_equal(t.tr_rec.rc_state.ss_force_seq_next, 250);
	/* no new grant: the clock stands */
	assert_int_equal(simrig_advance(t.tr_rig, &t.tr_sink, 0, 0), 0);
	assert_int_equal(simrig_now_ns(t.tr_rig), 250 * T_MS);
	/* a grant presuming command 1, not here yet: the clock stands */
	memset(&hb, 0, sizeof(hb));
	hb.hb_session = T_SESSION;
	hb.hb_incarnation = T_INC;
	hb.hb_last_cmd_id = 1;
	hb.hb_grant_ns = 500 * T_MS;
	assert_int_equal(simrig_heartbeat(t.tr_rig, &hb, 0), 0);
	assert_int_equal(simrig_advance(t.tr_rig, &t.tr_sink, 0, 0), 0);
	assert_int_equal(simrig_now_ns(t.tr_rig), 250 * T_MS);
	/* it arrives: the rig runs to the grant, the move from its start */
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 1.0, 10.0, 0), 0);
	assert_int_equal(simrig_poll(t.tr_rig, &t.tr_sink), 0);
	assert_int_equal(simrig_advance(t.tr_rig, &t.tr_sink, 0, 0), 0);
	assert_int_equal(simrig_now_ns(t.tr_rig), 500 * T_MS);
	assert_all_at(&t.tr_rec.rc_state, 1.0, 1e-6);
	assert_int_equal(t.tr_rec.rc_nforce, 500);
	t_close(&t);
}

/* Fault injection: the stream that never starts, a gap, a duplicate. */
static void
test_simrig_faults_on_demand(void **state)
{
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_state	ss;

	(void)state;
	t_config(&cf);
	cf.cf_faults[0].fl_kind = SIMRIG_F_NOSTART;
	cf.cf_nfaults = 1;
	t_open(&t, &cf);
	t_run(&t, 300);
	assert_int_equal(t.tr_rec.rc_nforce, 0);
	assert_int_equal(t.tr_rec.rc_state.ss_force_seq_next, 300);
	t_close(&t);

	/* gap and dup, 0.1 s after the first move: one seq missing, one twice */
	t_config(&cf);
	cf.cf_faults[0].fl_kind = SIMRIG_F_GAP;
	cf.cf_faults[0].fl_at_s = 0.1;
	cf.cf_faults[1].fl_kind = SIMRIG_F_DUP;
	cf.cf_faults[1].fl_at_s = 0.2;
	cf.cf_nfaults = 2;
	t_open(&t, &cf);
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 1.0, 10.0, 0), 0);
	t_run(&t, 500);
	assert_int_equal(t.tr_rec.rc_nforce, 501);
	assert_int_equal(t.tr_rec.rc_state.ss_force_seq_next, 501);
	t_close(&t);

	/* a stuck segment never completes, the others do */
	t_config(&cf);
	cf.cf_faults[0].fl_kind = SIMRIG_F_STUCK;
	cf.cf_faults[0].fl_at_s = 0.1;
	cf.cf_faults[0].fl_arg = 2;
	cf.cf_nfaults = 1;
	t_open(&t, &cf);
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 3.0, 10.0, 0), 0);
	t_run(&t, 1000);
	t_state(&t, &ss);
	assert_true(fabs(ss.ss_position_mm[2] - 1.0) < 1e-6);
	assert_int_equal(ss.ss_completed[2], 0);
	assert_true(ss.ss_moving[2]);
	assert_int_equal(ss.ss_completed[0], 1);
	t_close(&t);
}

/* (4): hardware-like, a heartbeat missing for watchdog_ms stops it all. */
static void
test_simrig_hardware_watchdog(void **state)
{
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_state	ss;
	struct simrig_hb	hb;
	double			at;

	(void)state;
	t_config(&cf);
	cf.cf_hardware_like = 1;
	cf.cf_pace = 1.0;
	t_open(&t, &cf);
	memset(&hb, 0, sizeof(hb));
	hb.hb_session = T_SESSION;
	hb.hb_incarnation = T_INC;
	hb.hb_grant_ns = -1;
	hb.hb_watchdog_ms = 1000;
	assert_int_equal(simrig_heartbeat(t.tr_rig, &hb, 0), 0);
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 20.0, 10.0, 0), 0);
	assert_int_equal(simrig_poll(t.tr_rig, &t.tr_sink), 0);
	/* 0.9 s of wall time without a heartbeat: fine */
	assert_int_equal(simrig_advance(t.tr_rig, &t.tr_sink, 900 * T_MS,
	    900 * T_MS), 0);
	assert_string_equal(t.tr_rec.rc_status.st_fault, "");
	/* 1.1 s: stopped, and said */
	assert_int_equal(simrig_advance(t.tr_rig, &t.tr_sink, 1100 * T_MS,
	    1100 * T_MS), 0);
	assert_true(strstr(t.tr_rec.rc_status.st_fault, "watchdog") != NULL);
	t_state(&t, &ss);
	at = ss.ss_position_mm[0];
	assert_int_equal(ss.ss_completed[0], 0);	/* no move pretended done */
	assert_int_equal(simrig_advance(t.tr_rig, &t.tr_sink, 1100 * T_MS,
	    2000 * T_MS), 0);
	t_state(&t, &ss);
	assert_all_at(&ss, at, 1e-9);
	assert_false(ss.ss_moving[0]);
	t_close(&t);
}

/* A hardware-like retract: after the lag and the ramps, all at 0 at once. */
static void
test_simrig_hardware_retract(void **state)
{
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_state	ss;
	int			i;

	(void)state;
	t_config(&cf);
	cf.cf_hardware_like = 1;
	cf.cf_pace = 1.0;
	t_open(&t, &cf);
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 4.0, 10.0, 0), 0);
	assert_int_equal(t_move(&t, 2, 3, 6.0, 10.0, 1), 0);
	for (i = 0; i < 20; i++)
		t_run(&t, 100);
	t_state(&t, &ss);
	assert_true(fabs(ss.ss_position_mm[3] - 6.0) < 1e-9);
	assert_int_equal(t_plain(&t, 3, SIMRIG_CMD_RETRACT), 0);
	t_watch(&t, 3);
	for (i = 0; i < 20; i++)
		t_run(&t, 100);
	assert_true(t.tr_rec.rc_watch_t_ns > 0);
	assert_true(t.tr_rec.rc_watch_all);
	t_state(&t, &ss);
	assert_all_at(&ss, 0.0, 1e-9);
	assert_all_completed(&ss, 3);
	t_close(&t);
}

/* One scripted trial; @param hex the digest of everything published. */
static void
t_script(uint64_t seed, char hex[65])
{
	struct t_rig		t;
	struct simrig_config	cf;

	t_config(&cf);
	cf.cf_seed = seed;
	t_open(&t, &cf);
	assert_int_equal(t_plain(&t, 1, SIMRIG_CMD_NEW_SAMPLE), 0);
	assert_int_equal(t_move(&t, 2, SIMRIG_SEG_ALL, 20.0, 10.0, 0), 0);
	assert_int_equal(t_move(&t, 3, 0, 25.0, 10.0, 2), 0);
	assert_int_equal(t_move(&t, 4, 1, 25.0, 10.0, 3), 0);
	t_run(&t, 1000);
	t_run(&t, 1000);
	t_run(&t, 700);
	assert_int_equal(t_plain(&t, 5, SIMRIG_CMD_RETRACT), 0);
	t_run(&t, 1000);
	t_run(&t, 2000);
	assert_true(t.tr_rec.rc_max_force_n > 0);
	sha256_hex(&t.tr_rec.rc_hash, hex);
	t_close(&t);
}

/* (7): each break breaks its rule, and the names parse. */
static void
test_simrig_breaks(void **state)
{
	struct t_rig		t;
	struct simrig_config	cf;
	struct simrig_state	ss;
	unsigned int		mask = 0;
	int			b;

	(void)state;
	for (b = 0; b < SIMRIG_B_N; b++)
		assert_int_equal(simrig_break_parse(simrig_break_names[b],
		    &mask), 0);
	assert_int_equal(mask, (1u << SIMRIG_B_N) - 1);
	assert_int_equal(simrig_break_parse("nothing", &mask), -1);

	/* completed: a move reaches its target, the field stays 0 */
	t_config(&cf);
	cf.cf_breaks = SIMRIG_B_COMPLETED;
	t_open(&t, &cf);
	assert_int_equal(t_move(&t, 1, 0, 2.0, 10.0, 0), 0);
	t_run(&t, 500);
	t_state(&t, &ss);
	assert_true(fabs(ss.ss_position_mm[0] - 2.0) < 1e-6);
	assert_all_completed(&ss, 0);
	t_close(&t);

	/* retract: taken, nothing moves, nothing completes */
	t_config(&cf);
	cf.cf_breaks = SIMRIG_B_RETRACT;
	t_open(&t, &cf);
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 3.0, 10.0, 0), 0);
	t_run(&t, 500);
	assert_int_equal(t_plain(&t, 2, SIMRIG_CMD_RETRACT), 0);
	t_run(&t, 1000);
	t_state(&t, &ss);
	assert_all_at(&ss, 3.0, 1e-6);
	assert_all_completed(&ss, 1);
	assert_int_equal(ss.ss_last_cmd_id, 2);
	t_close(&t);

	/* travel: a move beyond max_travel_mm runs */
	t_config(&cf);
	cf.cf_breaks = SIMRIG_B_TRAVEL;
	cf.cf_max_travel_mm = 1.0;
	t_open(&t, &cf);
	assert_int_equal(t_move(&t, 1, SIMRIG_SEG_ALL, 2.0, 10.0, 0), 0);
	t_run(&t, 500);
	t_state(&t, &ss);
	assert_all_at(&ss, 2.0, 1e-6);
	t_close(&t);
}

/* (1): the same seed and commands give the same published data. */
static void
test_simrig_same_seed_same_data(void **state)
{
	char	a[65], b[65], c[65];

	(void)state;
	t_script(3, a);
	t_script(3, b);
	t_script(4, c);
	assert_string_equal(a, b);
	assert_string_not_equal(a, c);
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_simrig_moves_chain),
		cmocka_unit_test(test_simrig_stop_all_empties_queue),
		cmocka_unit_test(test_simrig_limits_refuse),
		cmocka_unit_test(test_simrig_latch_outward_only),
		cmocka_unit_test(test_simrig_new_session_forgets),
		cmocka_unit_test(test_simrig_other_incarnation_ignored),
		cmocka_unit_test(test_simrig_retract),
		cmocka_unit_test(test_simrig_retract_at_surface),
		cmocka_unit_test(test_simrig_retract_mid_queue),
		cmocka_unit_test(test_simrig_retract_latched),
		cmocka_unit_test(test_simrig_hardware_keeps_positions),
		cmocka_unit_test(test_simrig_grant_limits_clock),
		cmocka_unit_test(test_simrig_faults_on_demand),
		cmocka_unit_test(test_simrig_hardware_watchdog),
		cmocka_unit_test(test_simrig_hardware_retract),
		cmocka_unit_test(test_simrig_breaks),
		cmocka_unit_test(test_simrig_same_seed_same_data),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
