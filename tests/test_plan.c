/*
 * test_plan.c -- the motion plans of daemon/core/plan.c: move counts, targets,
 * the one-stroke lead invariant, durations, and spec validation.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "plan.h"

static void
test_plan_direct_is_one_move_of_all_segments(void **state)
{
	struct plan_spec	ps = { PLAN_DIRECT, 1.0, 0, 70.0 };
	struct plan_move	mv;

	(void)state;
	assert_int_equal(plan_count(&ps), 1);
	assert_int_equal(plan_move(&ps, 0, &mv), 0);
	assert_int_equal(mv.pm_seg, PLAN_ALL);
	assert_true(mv.pm_target_mm == 70.0);
	assert_true(fabs(plan_duration_s(&ps) - 70.0) < 1e-9);
	assert_int_equal(plan_move(&ps, 1, &mv), -1);
}

static void
test_plan_reciprocal_paper_protocol(void **state)
{
	struct plan_spec	ps = { PLAN_RECIPROCAL, 4.0, 5.0, 70.0 };
	struct plan_move	mv;
	double			pos[PLAN_NSEG] = { 0 }, lo, hi;
	int			i, s, n;

	(void)state;
	n = plan_count(&ps);
	assert_int_equal(n, 4 * 14);
	for (i = 0; i < n; i++) {
		assert_int_equal(plan_move(&ps, i, &mv), 0);
		assert_int_equal(mv.pm_seg, i % 4);
		assert_true(mv.pm_target_mm > pos[mv.pm_seg]);
		pos[mv.pm_seg] = mv.pm_target_mm;
		lo = hi = pos[0];
		for (s = 1; s < PLAN_NSEG; s++) {
			lo = fmin(lo, pos[s]);
			hi = fmax(hi, pos[s]);
		}
		/* No segment leads another by more than one stroke. */
		assert_true(hi - lo <= ps.ps_stroke_mm + 1e-9);
	}
	for (s = 0; s < PLAN_NSEG; s++)
		assert_true(pos[s] == 70.0);
	/* 56 strokes of 5 mm at 4 mm/s: 70 s, the paper's 1 mm/s overall. */
	assert_true(fabs(plan_duration_s(&ps) - 70.0) < 1e-9);
	ps.ps_speed_mm_s = 1.0;
	assert_true(fabs(plan_duration_s(&ps) - 280.0) < 1e-9);
}

static void
test_plan_reciprocal_short_last_stroke(void **state)
{
	struct plan_spec	ps = { PLAN_RECIPROCAL, 2.0, 4.0, 10.0 };
	struct plan_move	mv;

	(void)state;
	assert_int_equal(plan_count(&ps), 4 * 3);
	assert_int_equal(plan_move(&ps, 11, &mv), 0);
	assert_true(mv.pm_target_mm == 10.0);
	assert_int_equal(plan_move(&ps, 4, &mv), 0);
	assert_true(mv.pm_target_mm == 8.0);
}

static void
test_plan_check_rejects_bad_specs(void **state)
{
	static const struct {
		const char		*id;
		struct plan_spec	 ps;
	} bad[] = {
		{ "check-1.1", { PLAN_DIRECT, 0, 0, 70 } },
		{ "check-1.2", { PLAN_DIRECT, -1, 0, 70 } },
		{ "check-1.3", { PLAN_DIRECT, NAN, 0, 70 } },
		{ "check-1.4", { PLAN_DIRECT, 1, 0, 0 } },
		{ "check-1.5", { PLAN_RECIPROCAL, 1, 0, 70 } },
		{ "check-1.6", { PLAN_RECIPROCAL, 1, 71, 70 } },
		{ "check-1.7", { PLAN_RECIPROCAL, 1, INFINITY, 70 } },
		{ "check-1.8", { (enum plan_method)7, 1, 5, 70 } },
	};
	const char	*why;
	size_t		 i;

	(void)state;
	for (i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		why = NULL;
		if (plan_check(&bad[i].ps, &why) != -1 || why == NULL)
			fail_msg("%s: accepted", bad[i].id);
		assert_int_equal(plan_count(&bad[i].ps), -1);
	}
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_plan_direct_is_one_move_of_all_segments),
		cmocka_unit_test(test_plan_reciprocal_paper_protocol),
		cmocka_unit_test(test_plan_reciprocal_short_last_stroke),
		cmocka_unit_test(test_plan_check_rejects_bad_specs),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
