/*
 * test_analysis.c -- daemon/core/analysis.c on synthetic series whose figures
 * are known in closed form: peak force, work, the X [5,3] figures, the
 * phase boundaries, input checks and the mean/SD helper.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include <cmocka.h>

#include "analysis.h"

#define MS	1000000LL
#define S	1000000000LL

/*
 * A direct insertion at 1 mm/s for 70 s, then a 30 s hold: force zero
 * for the first 7 s, then 0.01 N per mm beyond 7 mm; it relaxes to half
 * over the hold.  X at [5,3]: 0.1 mm/s to 3 mm at 30 s, flat to 70 s,
 * then 1.5 mm after the first second of the hold.
 */
struct synth {
	int64_t	ft[100001];
	double	f[100001];
	int64_t	pt[1001];
	double	p[1001];
	int64_t	dt[1001];
	double	x[1001];
};

static void
synth_fill(struct synth *sy, struct analysis_input *in)
{
	int	i;
	double	t;

	for (i = 0; i <= 100000; i++) {
		t = i * 1e-3;
		sy->ft[i] = 10 * S + i * MS;
		if (t <= 70)
			sy->f[i] = t > 7 ? 0.01 * (t - 7) : 0;
		else
			sy->f[i] = 0.63 * (0.5 + 0.5 * exp(-(t - 70) / 3));
	}
	for (i = 0; i <= 1000; i++) {
		t = i * 0.1;
		sy->pt[i] = 10 * S + i * 100 * MS;
		sy->p[i] = t < 70 ? t : 70;
		sy->dt[i] = sy->pt[i];
		if (t <= 30)
			sy->x[i] = 0.1 * t;
		else if (t <= 70)
			sy->x[i] = 3.0;
		else if (t <= 71)
			sy->x[i] = 3.0 - 1.5 * (t - 70);
		else
			sy->x[i] = 1.5;
	}
	in->ai_force_t_ns = sy->ft;
	in->ai_force_n = sy->f;
	in->ai_nforce = 100001;
	in->ai_probe_t_ns = sy->pt;
	in->ai_probe_mm = sy->p;
	in->ai_nprobe = 1001;
	in->ai_disp_t_ns = sy->dt;
	in->ai_x53_mm = sy->x;
	in->ai_ndisp = 1001;
	in->ai_insert_start_ns = 10 * S;
	in->ai_insert_end_ns = 80 * S;
	in->ai_hold_end_ns = 110 * S;
}

static void
test_analysis_peak_and_work(void **state)
{
	struct synth		*sy;
	struct analysis_input	 in;
	struct analysis_result	 ar;

	(void)state;
	assert_non_null(sy = calloc(1, sizeof(*sy)));
	synth_fill(sy, &in);
	assert_int_equal(analysis_trial(&in, &ar), 0);
	assert_true(fabs(ar.ar_peak_force_n - 0.63) < 1e-9);
	/* Work: 0.01 N/mm over 63 mm: 0.5 * 0.01 * 63^2 = 19.845 mJ. */
	assert_true(fabs(ar.ar_work_mj - 19.845) < 1e-3);
	free(sy);
}

static void
test_analysis_x53_figures(void **state)
{
	struct synth		*sy;
	struct analysis_input	 in;
	struct analysis_result	 ar;

	(void)state;
	assert_non_null(sy = calloc(1, sizeof(*sy)));
	synth_fill(sy, &in);
	assert_int_equal(analysis_trial(&in, &ar), 0);
	assert_true(fabs(ar.ar_x53_peak_mm - 3.0) < 1e-9);
	assert_true(fabs(ar.ar_x53_relax_mm - 1.5) < 1e-9);
	/* The plateau starts within the ramp's last 10%, ends at 70 s. */
	assert_true(fabs(ar.ar_x53_plateau_mm - 3.0) < 0.05);
	assert_true(ar.ar_x53_plateau_mm <= 3.0);
	free(sy);
}

static void
test_analysis_phases(void **state)
{
	struct synth		*sy;
	struct analysis_input	 in;
	struct analysis_result	 ar;
	double			 t;

	(void)state;
	assert_non_null(sy = calloc(1, sizeof(*sy)));
	synth_fill(sy, &in);
	assert_int_equal(analysis_trial(&in, &ar), 0);
	/*
	 * Onset: the 100 ms trailing mean reaches 5% of 0.63 N, i.e. the
	 * force 0.0315 N + 0.0005 N of lag: 7 s + 3.2 s.
	 */
	t = (double)(ar.ar_deform_end_ns - 10 * S) * 1e-9;
	assert_true(fabs(t - 10.2) < 0.02);
	/* Cutting ends where the probe reaches 70 mm. */
	assert_true(ar.ar_cut_end_ns == 80 * S);
	free(sy);
}

static void
test_analysis_rejects_bad_input(void **state)
{
	struct synth		*sy;
	struct analysis_input	 in;
	struct analysis_result	 ar;

	(void)state;
	assert_non_null(sy = calloc(1, sizeof(*sy)));
	synth_fill(sy, &in);
	in.ai_nforce = 0;
	assert_int_equal(analysis_trial(&in, &ar), -1);
	assert_true(isnan(ar.ar_peak_force_n));
	synth_fill(sy, &in);
	sy->ft[500] = sy->ft[499] - 1;
	assert_int_equal(analysis_trial(&in, &ar), -1);
	/* No PIV: the force figures only, X figures NAN. */
	synth_fill(sy, &in);
	in.ai_ndisp = 0;
	assert_int_equal(analysis_trial(&in, &ar), 0);
	assert_true(isnan(ar.ar_x53_peak_mm));
	assert_false(isnan(ar.ar_work_mj));
	free(sy);
}

static void
test_analysis_mean_sd(void **state)
{
	const double	v[] = { 2, 4, NAN, 4, 4, 5, 5, 7, 9 };
	double		mean, sd;

	(void)state;
	assert_int_equal(analysis_mean_sd(v, 9, &mean, &sd), 8);
	assert_true(fabs(mean - 5.0) < 1e-12);
	assert_true(fabs(sd - sqrt(32.0 / 7.0)) < 1e-12);
	assert_int_equal(analysis_mean_sd(v, 1, &mean, &sd), 1);
	assert_true(mean == 2 && sd == 0);
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_analysis_peak_and_work),
		cmocka_unit_test(test_analysis_x53_figures),
		cmocka_unit_test(test_analysis_phases),
		cmocka_unit_test(test_analysis_rejects_bad_input),
		cmocka_unit_test(test_analysis_mean_sd),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
