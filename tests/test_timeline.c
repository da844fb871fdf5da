/*
 * test_timeline.c -- what the trial sees comes out in time order: data
 * before the state of the same instant, nothing after upto, each topic's
 * own order kept.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "timeline.h"

struct trace {
	char	ev[64];
	int64_t	t[64];
	int	n;
};

static void
on_force(void *arg, const probe_ForceSample *s, int64_t rx, int64_t sid)
{
	struct trace *tr = arg;

	(void)rx;
	(void)sid;
	if (tr->n < 64) {
		tr->ev[tr->n] = 'f';
		tr->t[tr->n] = s->t_ns;
	}
	tr->n++;
}

static void
on_disp(void *arg, const probe_DisplacementField *f, int64_t rx, int64_t sid)
{
	struct trace *tr = arg;

	(void)rx;
	(void)sid;
	if (tr->n < 64) {
		tr->ev[tr->n] = 'd';
		tr->t[tr->n] = f->t_ns;
	}
	tr->n++;
}

static void
on_state(void *arg, const probe_SegmentState *s)
{
	struct trace *tr = arg;

	if (tr->n < 64) {
		tr->ev[tr->n] = 's';
		tr->t[tr->n] = s->t_ns;
	}
	tr->n++;
}

static const struct timeline_cb cb = { on_force, on_disp, on_state, NULL };

static void
test_timeline_releases_in_time_order(void **state)
{
	struct timeline		*tl;
	struct trace		 tr;
	probe_ForceSample	 f[3];
	probe_DisplacementField	 d;
	probe_SegmentState	 s;

	(void)state;
	assert_int_equal(timeline_open(&tl), 0);
	memset(&tr, 0, sizeof(tr));
	memset(&d, 0, sizeof(d));
	memset(&s, 0, sizeof(s));
	/* The state arrives first, its data later: as DDS may deliver them. */
	s.t_ns = 200;
	assert_int_equal(timeline_state(tl, &s), 0);
	d.t_ns = 200;
	assert_int_equal(timeline_disp(tl, &d, 0, 0), 0);
	f[0].t_ns = 100; f[1].t_ns = 200; f[2].t_ns = 300;
	assert_int_equal(timeline_force(tl, f, 3, 0, 0), 0);
	timeline_release(tl, 200, &cb, &tr);
	assert_int_equal(tr.n, 4);
	assert_memory_equal(tr.ev, "ffds", 4);	/* data before the state */
	assert_int_equal(timeline_held(tl), 1);	/* 300 waits */
	timeline_release(tl, INT64_MAX, &cb, &tr);
	assert_int_equal(tr.n, 5);
	assert_true(tr.t[4] == 300);
	timeline_close(tl);
}

static void
test_timeline_keeps_a_topic_s_order(void **state)
{
	struct timeline		*tl;
	struct trace		 tr;
	probe_ForceSample	 f[3];
	int			 i;

	(void)state;
	assert_int_equal(timeline_open(&tl), 0);
	memset(&tr, 0, sizeof(tr));
	/* Time going backwards inside the stream: not reordered away. */
	f[0].t_ns = 100; f[1].t_ns = 90; f[2].t_ns = 110;
	for (i = 0; i < 200; i++)	/* and the ring grows */
		assert_int_equal(timeline_force(tl, f, 3, 0, 0), 0);
	timeline_release(tl, 1000, &cb, &tr);
	assert_true(tr.t[0] == 100 && tr.t[1] == 90 && tr.t[2] == 110);
	assert_int_equal(tr.n, 600);
	assert_int_equal(timeline_held(tl), 0);
	timeline_clear(tl);
	assert_int_equal(timeline_held(tl), 0);
	timeline_close(tl);
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_timeline_releases_in_time_order),
		cmocka_unit_test(test_timeline_keeps_a_topic_s_order),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
