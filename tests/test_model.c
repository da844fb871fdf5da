/*
 * test_model.c -- the simulator library against closed forms and its own
 * contracts: the friction law, the standard linear solid's relaxation and
 * creep, time-step convergence, the energy balance, determinism, the
 * sensor's range, the actuators' kinematics and the direct-vs-reciprocal
 * ordering.
 *
 * Uses the real library (the model/ sources) and the real motion plan (plan.c).
 */
#include <float.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "model.h"
#include "model_int.h"
#include "model_params.h"
#include "plan.h"

#define TEST_SEED	42ULL

/* Figures of one driven insertion. */
struct test_run {
	double	tr_peak_n;	/* max force, insertion and hold */
	double	tr_end_n;	/* force at the end of insertion */
	double	tr_x53_m;	/* X at [5,3] at the end of insertion */
	double	tr_hold_n;	/* force at the end of the hold */
};

/*
 * Drive one insertion as the simulator node does: sample, 200 ms rest,
 * the plan's moves (each run to its completion in whole ms), the hold.
 */
static int
test_drive(struct model *m, const struct plan_spec *ps, uint32_t index,
    unsigned int hold_ms, struct test_run *tr)
{
	struct plan_move	mv;
	double			f[1000], x[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	double			y[MODEL_PIV_AXIAL][MODEL_PIV_ROWS], pos, d, dur;
	unsigned int		k, left, ch;
	int			i, n, s, s0, s1;

	memset(tr, 0, sizeof(*tr));
	(void)model_new_sample(m, index, NULL);
	if (model_run(m, 200, NULL) == -1)
		return -1;
	n = plan_count(ps);
	for (i = 0; i < n; i++) {
		(void)plan_move(ps, i, &mv);
		s0 = mv.pm_seg == PLAN_ALL ? 0 : mv.pm_seg;
		s1 = mv.pm_seg == PLAN_ALL ? MODEL_NSEG - 1 : mv.pm_seg;
		dur = 0;
		for (s = s0; s <= s1; s++) {
			(void)model_segment(m, s, &pos, NULL);
			d = fabs(mv.pm_target_mm * 1e-3 - pos) /
			    (mv.pm_speed_mm_s * 1e-3);
			if (d > dur)
				dur = d;
			(void)model_move(m, s, mv.pm_target_mm * 1e-3,
			    mv.pm_speed_mm_s * 1e-3);
		}
		for (left = (unsigned int)lround(dur * 1e3); left > 0;
		    left -= ch) {
			ch = left > 1000 ? 1000 : left;
			if (model_run(m, ch, f) == -1)
				return -1;
			for (k = 0; k < ch; k++)
				if (f[k] > tr->tr_peak_n)
					tr->tr_peak_n = f[k];
			tr->tr_end_n = f[ch - 1];
		}
		for (s = 0; s < MODEL_NSEG; s++)
			if (model_segment(m, s, NULL, NULL) != 0)
				return -1;
	}
	model_piv(m, x, y);
	tr->tr_x53_m = x[4][2];
	for (left = hold_ms; left > 0; left -= ch) {
		ch = left > 1000 ? 1000 : left;
		if (model_run(m, ch, f) == -1)
			return -1;
		for (k = 0; k < ch; k++)
			if (f[k] > tr->tr_peak_n)
				tr->tr_peak_n = f[k];
		tr->tr_hold_n = f[ch - 1];
	}
	return 0;
}

static void
test_friction_slip_closed_form(void **state)
{
	static struct friction_strb fs;
	struct friction_law	fl = { 0.010, 0.015, 2.0, 1e-4, 1e-5, 1.0, NULL,
	    &fs };
	static const double	v[] = { 1e-5, 5e-5, 1e-4, 3e-4, 1e-3, 4e-3,
	    -2e-4, -1e-3 };
	double			a, want;
	size_t			i;

	(void)state;
	friction_strb_init(&fs);
	for (i = 0; i < sizeof(v) / sizeof(v[0]); i++) {
		a = fabs(v[i]);
		want = (v[i] > 0 ? 1 : -1) * (0.010 + 0.005 *
		    exp(-(a / 1e-4) * (a / 1e-4))) + 2.0 * v[i];
		assert_true(fabs(friction_slip_force(&fl, v[i]) - want) <
		    1e-12);
	}
	/* Breakaway at v -> 0+, Coulomb plus viscous far above v_St. */
	assert_true(fabs(friction_slip_force(&fl, 1e-12) - 0.015) < 1e-9);
	assert_true(fabs(friction_slip_force(&fl, 0.01) - (0.010 + 0.02)) <
	    1e-12);
	/* The slope is the derivative of the force. */
	a = (friction_slip_force(&fl, 1.0001e-4) -
	    friction_slip_force(&fl, 0.9999e-4)) / 2e-8;
	assert_true(fabs(friction_slip_slope(&fl, 1e-4) - a) < 1e-3 *
	    fabs(a) + 1e-6);
}

/*
 * The sub-linear rate term: f v_ref (|v| / v_ref)^n, so the force at v_ref
 * is the linear law's, at 4 v_ref only 4^n of its rate part; its slope is
 * the derivative, and no negative stiffness hides in it.
 */
static void
test_friction_rate_power_law(void **state)
{
	struct friction_pow	fp;
	struct friction_law	fl = { 0.010, 0.012, 2.0, 1e-4, 1e-5, 0.5, &fp,
	    NULL };
	struct friction_law	lin = fl;
	double			want, a, f, d, dr;

	(void)state;
	friction_pow_init(&fp, 0.5);
	lin.fl_rate_exp = 1.0;
	assert_true(fabs(friction_slip_force(&fl, FRICTION_VREF) -
	    friction_slip_force(&lin, FRICTION_VREF)) < 1e-15);
	want = 0.010 + 2.0 * FRICTION_VREF * 2.0;	/* 4^0.5 = 2 */
	assert_true(fabs(friction_slip_force(&fl, 4 * FRICTION_VREF) - want) <
	    1e-12);
	assert_true(fabs(friction_slip_force(&fl, -4 * FRICTION_VREF) +
	    want) < 1e-12);
	a = (friction_slip_force(&fl, 2.0001e-3) -
	    friction_slip_force(&fl, 1.9999e-3)) / 2e-7;
	assert_true(fabs(friction_slip_slope(&fl, 2e-3) - a) < 1e-4 * a);
	friction_slip_both(&fl, 2e-3, &f, &d, &dr);
	assert_true(f == friction_slip_force(&fl, 2e-3));
	assert_true(d == friction_slip_slope(&fl, 2e-3));
	assert_true(dr > 0 && dr >= d - 1e-12);
}

/*
 * The rate term's power table against pow(): within 1e-11 of it over
 * twenty decades, inside the table and through its exp-log fallback
 * beyond, for exponents across the rate law's range; exact where the
 * mantissa is a cell end (a power of two has the table's own 2^(n e)).
 */
static void
test_friction_pow_table(void **state)
{
	static const double	ns[] = { 0.2, 0.5, 0.741, 0.95, 1.0 };
	struct friction_pow	fp;
	double			a, want, got, worst;
	size_t			i;

	(void)state;
	for (i = 0; i < sizeof(ns) / sizeof(ns[0]); i++) {
		friction_pow_init(&fp, ns[i]);
		worst = 0;
		for (a = 1e-25; a < 1e25; a *= 1.0137) {
			want = pow(a, ns[i]);
			got = friction_pow(&fp, a);
			if (fabs(got - want) / want > worst)
				worst = fabs(got - want) / want;
		}
		assert_true(worst < 1e-11);
		assert_true(fabs(friction_pow(&fp, 4.0) - pow(4.0, ns[i])) <=
		    4 * DBL_EPSILON * pow(4.0, ns[i]));
		assert_true(friction_pow(&fp, 0.75) ==
		    friction_pow(&fp, 0.75));	/* a pure function */
	}
}

static void
test_friction_stick_breakaway(void **state)
{
	struct friction_law	fl = { 0.010, 0.015, 2.0, 1e-4, 1e-5, 1.0, NULL,
	    NULL };

	(void)state;
	assert_true(friction_holds(&fl, 1.0, 0.0));
	assert_true(friction_holds(&fl, 1.0, 0.0149));
	assert_true(friction_holds(&fl, 1.0, -0.0149));
	assert_false(friction_holds(&fl, 1.0, 0.0151));
	assert_false(friction_holds(&fl, 1.0, -0.0151));
	/* A rested contact grips less. */
	assert_false(friction_holds(&fl, 0.8, 0.0130));
	assert_true(friction_holds(&fl, 0.8, 0.0119));
}

static void
test_kelvin_step_relaxation(void **state)
{
	struct kelvin_step	ks;
	const double		k = 10, g = 0.3, tau = 5, d0 = 0.002;
	double			m = 0, t = 0, f, want;
	int			i;

	(void)state;
	/* The step itself, over 1 ns. */
	kelvin_step_init(&ks, g, tau, 1e-9);
	m = kelvin_arm_update(&ks, k, m, 0, d0);
	t = 1e-9;
	kelvin_step_init(&ks, g, tau, 0.25);
	for (i = 0; i < 80; i++) {
		m = kelvin_arm_update(&ks, k, m, d0, d0);
		t += 0.25;
		f = kelvin_force(g, k, m, d0);
		want = k * d0 * (g + (1 - g) * exp(-t / tau));
		assert_true(fabs(f - want) < 1e-9 * k * d0);
	}
}

static void
test_kelvin_creep(void **state)
{
	struct kelvin_step	ks;
	const double		k = 10, g = 0.3, tau = 5, f0 = 0.02;
	double			m, d, dn, t, want, h, err = 0;
	int			i;

	(void)state;
	/* Instant response to the load: both springs, d = F / k. */
	d = f0 / k;
	m = (1 - g) * k * d;
	t = 0;
	kelvin_step_init(&ks, g, tau, 0.01);
	for (i = 0; i < 5000; i++) {
		h = kelvin_hist(&ks, k, m, d);
		dn = (f0 - h) / kelvin_k_eff(&ks, k);
		m = kelvin_arm_update(&ks, k, m, d, dn);
		d = dn;
		t += 0.01;
		/* Retardation time tau / g. */
		want = f0 / (g * k) - (f0 / (g * k) - f0 / k) *
		    exp(-t * g / tau);
		if (fabs(d - want) > err)
			err = fabs(d - want);
	}
	assert_true(err < 1e-4 * f0 / (g * k));
	assert_true(fabs(kelvin_force(g, k, m, d) - f0) < 1e-12);
}

/*
 * The 30 mm reciprocal 4 mm/s insertion and its hold at the step p says
 * and at half of it agree: peak and end force and X[5,3] within 2%, the
 * hold's end within 5%.
 */
static void
test_converges(struct model_params *p)
{
	struct plan_spec	ps = { PLAN_RECIPROCAL, 4.0, 5.0, 30.0 };
	struct test_run		r1, r2;
	struct model		*m;

	p->mp_sensor_err = 0;
	assert_non_null(m = model_create(p, TEST_SEED));
	assert_int_equal(test_drive(m, &ps, 0, 5000, &r1), 0);
	model_destroy(m);
	p->mp_dt_s /= 2;
	p->mp_dt_rest_s /= 2;
	assert_non_null(m = model_create(p, TEST_SEED));
	assert_int_equal(test_drive(m, &ps, 0, 5000, &r2), 0);
	model_destroy(m);
	assert_true(r1.tr_peak_n > 0.05);
	assert_true(fabs(r1.tr_peak_n - r2.tr_peak_n) < 0.02 * r2.tr_peak_n);
	assert_true(fabs(r1.tr_end_n - r2.tr_end_n) < 0.02 * r2.tr_end_n);
	assert_true(fabs(r1.tr_x53_m - r2.tr_x53_m) < 0.02 *
	    fabs(r2.tr_x53_m) + 1e-6);
	assert_true(fabs(r1.tr_hold_n - r2.tr_hold_n) < 0.05 * r2.tr_hold_n);
}

static void
test_model_convergence_dt_halving(void **state)
{
	struct model_params	p;

	(void)state;
	model_params_default(&p);
	test_converges(&p);
}

/*
 * A stuck threshold near the top of its range (2.9 x the breakaway
 * level): whether a fresh contact at the tip holds at its first step must
 * not depend on where the step's end falls against the slice's edge (a
 * contact that began within the step is dragged only by the travel since;
 * before, X[5,3] was 0.075 vs 0.081 mm at 40 / 20 ms).
 */
static void
test_model_convergence_stuck_threshold(void **state)
{
	struct model_params	p;

	(void)state;
	model_params_default(&p);
	p.mp_static_hold = 2.9;
	test_converges(&p);
}

/*
 * The books balance: actuator + held = dissipated + stored, within the 1%
 * of the actuator work model/README.md states.
 */
static void
test_assert_balanced(const struct model_energy *e)
{
	double	bal = e->me_actuator_work_j + e->me_held_j -
		    e->me_dissipated_j - e->me_stored_j;

	assert_true(fabs(bal) < 0.01 * e->me_actuator_work_j);
}

static void
test_model_energy_balance(void **state)
{
	struct plan_spec	ps[2] = {
		{ PLAN_DIRECT, 1.0, 5.0, 40.0 },
		{ PLAN_RECIPROCAL, 4.0, 5.0, 40.0 },
	};
	struct model_energy	e;
	struct test_run		r;
	struct model		*m;
	int			i;

	(void)state;
	assert_non_null(m = model_create(NULL, TEST_SEED));
	for (i = 0; i < 2; i++) {
		assert_int_equal(test_drive(m, &ps[i], 0, 10000, &r), 0);
		model_energy(m, &e);
		assert_true(e.me_actuator_work_j > 1e-3);
		assert_true(e.me_dissipated_j > 0);
		assert_true(e.me_stored_j > 0);
		test_assert_balanced(&e);
	}
	/* A new sample zeroes the books. */
	(void)model_new_sample(m, 1, NULL);
	model_energy(m, &e);
	assert_true(e.me_actuator_work_j == 0 && e.me_stored_j == 0);
	model_destroy(m);
}

/*
 * Through retraction too (issue 14): the segments pull out at 10 mm/s, the
 * gel pulls the box off its bearing (it lifts off rather than pulling the
 * sensor), and the books still balance within 1%.
 */
static void
test_model_energy_retraction(void **state)
{
	struct plan_spec	ps[2] = {
		{ PLAN_DIRECT, 1.0, 5.0, 70.0 },
		{ PLAN_RECIPROCAL, 4.0, 5.0, 70.0 },
	};
	struct model_params	p;
	struct model_energy	e;
	struct test_run		r;
	struct model		*m;
	double			f[1000], fmax;
	int			i, s, k;

	(void)state;
	model_params_default(&p);
	p.mp_sensor_err = 0;
	p.mp_sensor_noise_n = 0;
	assert_non_null(m = model_create(&p, TEST_SEED));
	for (i = 0; i < 2; i++) {
		assert_int_equal(test_drive(m, &ps[i], 0, 30000, &r), 0);
		for (s = 0; s < MODEL_NSEG; s++)
			assert_int_equal(model_move(m, s, 0, 10e-3), 0);
		fmax = 0;
		for (k = 0; k < 9; k++) {
			assert_int_equal(model_run(m, 1000, f), 0);
			if (k >= 7 && f[999] > fmax)
				fmax = f[999];
		}
		/* Out of the gel and at rest: the box pushes nothing. */
		assert_true(fmax < 0.02 * r.tr_peak_n);
		model_energy(m, &e);
		test_assert_balanced(&e);
	}
	model_destroy(m);
}

static void
test_model_deterministic_seed(void **state)
{
	struct model_sample	 s1, s2, s3;
	struct model		*a, *b, *c;
	double			*fa, *fb;
	int			 k;

	(void)state;
	fa = calloc(20000, sizeof(double));
	fb = calloc(20000, sizeof(double));
	assert_non_null(fa);
	assert_non_null(fb);
	assert_non_null(a = model_create(NULL, TEST_SEED));
	assert_non_null(b = model_create(NULL, TEST_SEED));
	assert_non_null(c = model_create(NULL, TEST_SEED + 1));
	/* The same index draws the same sample whatever came before. */
	(void)model_new_sample(b, 7, NULL);
	(void)model_new_sample(a, 3, &s1);
	(void)model_new_sample(b, 3, &s2);
	(void)model_new_sample(c, 3, &s3);
	assert_memory_equal(&s1, &s2, sizeof(s1));
	assert_true(s1.ms_shear_modulus_pa != s3.ms_shear_modulus_pa);
	for (k = 0; k < MODEL_NSEG; k++) {
		assert_int_equal(model_move(a, k, 0.02, 1e-3), 0);
		assert_int_equal(model_move(b, k, 0.02, 1e-3), 0);
	}
	assert_int_equal(model_run(a, 20000, fa), 0);
	/* Chunking the same time differently gives the same readings. */
	for (k = 0; k < 20000; k += 7)
		assert_int_equal(model_run(b, k + 7 <= 20000 ? 7 :
		    20000 - k, fb + k), 0);
	assert_memory_equal(fa, fb, 20000 * sizeof(double));
	assert_true(fa[19999] > 0);
	model_destroy(a);
	model_destroy(b);
	model_destroy(c);
	free(fa);
	free(fb);
}

static void
test_model_sensor_range(void **state)
{
	struct model	*m;
	double		 f[5000];
	int		 k, s, zero;

	(void)state;
	assert_non_null(m = model_create(NULL, TEST_SEED));
	for (s = 0; s < MODEL_NSEG; s++)
		(void)model_move(m, s, 0.03, 2e-3);
	assert_int_equal(model_run(m, 5000, f), 0);
	assert_int_equal(model_run(m, 5000, f), 0);
	assert_int_equal(model_run(m, 5000, f), 0);
	/* Pull out fast: the gel pulls the box back, the sensor reads 0. */
	for (s = 0; s < MODEL_NSEG; s++)
		(void)model_move(m, s, 0, 10e-3);
	assert_int_equal(model_run(m, 3000, f), 0);
	zero = 0;
	for (k = 0; k < 3000; k++) {
		assert_true(f[k] >= 0 && f[k] <= 14.7);
		zero += f[k] == 0;
	}
	assert_true(zero > 100);
	model_destroy(m);
}

/*
 * The light sheet's azimuth: at a segment's middle (270 deg: segment 3)
 * row 3 sees that segment's drag alone; at the split between it and
 * segment 0 (315 deg) half of it, across the wrap from quadrant 3 to 0.
 * After all four have cut to 20 mm, segment 3 alone advances 5 mm: its
 * side's X at [1,3] grows more when the sheet faces it, the other side's
 * (row 4, segments 1 and 2 at rest) moves far less.
 */
static void
test_model_piv_azimuth(void **state)
{
	struct model_params	 p;
	struct model		*m[2];
	double			 x[2][MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	double			 y[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	const char		*why;
	int			 i, s;

	(void)state;
	model_params_default(&p);
	p.mp_piv_azimuth_deg = -1;
	assert_int_equal(model_params_check(&p, &why), -1);
	assert_string_equal(why, "mp_piv_azimuth_deg");
	p.mp_piv_azimuth_deg = 361;
	assert_int_equal(model_params_check(&p, &why), -1);
	for (i = 0; i < 2; i++) {
		model_params_default(&p);
		p.mp_piv_x0_m = 10e-3;
		p.mp_piv_azimuth_deg = i == 0 ? 315 : 270;
		assert_non_null(m[i] = model_create(&p, TEST_SEED));
		for (s = 0; s < MODEL_NSEG; s++)
			assert_int_equal(model_move(m[i], s, 0.02, 1e-3), 0);
		assert_int_equal(model_run(m[i], 20000, NULL), 0);
		assert_int_equal(model_move(m[i], 3, 0.025, 1e-3), 0);
		assert_int_equal(model_run(m[i], 5000, NULL), 0);
		model_piv(m[i], x[i], y);
	}
	assert_true(x[1][0][2] > x[0][0][2] + 1e-5);
	assert_true(fabs(x[1][0][3] - x[0][0][3]) <
	    0.2 * (x[1][0][2] - x[0][0][2]));
	model_destroy(m[0]);
	model_destroy(m[1]);
}

/*
 * Y is the cavity's section, whichever quarter opened it: with segment 0
 * alone 10 mm past the sheet's first location (no split share, no
 * drainage), both sides see a quarter of the probe's section,
 * r - sqrt(r^2 - a^2 / 4) at rows 3 and 4 alike, where a light sheet
 * facing segment 0 would have seen the whole cone on row 3 and nothing on
 * row 4; with all four there, the whole section, r - sqrt(r^2 - a^2).
 */
static void
test_model_y_cavity(void **state)
{
	struct model_params	 p;
	struct model		*m;
	double			 x[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	double			 y[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	double			 a, r;
	int			 s;

	(void)state;
	model_params_default(&p);
	p.mp_piv_x0_m = 10e-3;
	p.mp_y_split = 0;
	p.mp_y_drain = 0;
	a = 0.5 * p.mp_probe_diam_m;
	r = a + p.mp_piv_gap_m;
	assert_non_null(m = model_create(&p, TEST_SEED));
	assert_int_equal(model_move(m, 0, 0.02, 1e-3), 0);
	assert_int_equal(model_run(m, 20000, NULL), 0);
	model_piv(m, x, y);
	assert_true(fabs(y[0][2] - (r - sqrt(r * r - 0.25 * a * a))) < 1e-9);
	assert_true(fabs(y[0][3] - y[0][2]) < 1e-12);
	for (s = 1; s < MODEL_NSEG; s++)
		assert_int_equal(model_move(m, s, 0.02, 1e-3), 0);
	assert_int_equal(model_run(m, 20000, NULL), 0);
	model_piv(m, x, y);
	assert_true(fabs(y[0][2] - (r - sqrt(r * r - a * a))) < 1e-9);
	assert_true(fabs(y[4][3]) < 1e-12);
	model_destroy(m);
}

/*
 * Y's split and drainage are the section's: with segment 0 alone past the
 * first location, both sides' Y lose y_split x a quarter (the share of the
 * section a lone tip opened), whatever the sheet's azimuth.  Then segment
 * 1 follows: its other neighbour, segment 2, lags, so it opens alone too
 * (against its old side partner 0 alone it would not), and Y over the
 * half-open section loses y_split x a half.
 */
static void
test_model_y_split(void **state)
{
	struct model_params	 p;
	struct model		*m;
	double			 x[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	double			 y[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	double			 a, r, y0;
	int			 i;

	(void)state;
	for (i = 0; i < 2; i++) {
		model_params_default(&p);
		p.mp_piv_x0_m = 10e-3;
		p.mp_y_drain = 0;
		p.mp_piv_azimuth_deg = i == 0 ? 0 : 270;
		a = 0.5 * p.mp_probe_diam_m;
		r = a + p.mp_piv_gap_m;
		y0 = (r - sqrt(r * r - 0.25 * a * a)) * (1 - 0.25 * p.mp_y_split);
		assert_non_null(m = model_create(&p, TEST_SEED));
		assert_int_equal(model_move(m, 0, 0.02, 1e-3), 0);
		assert_int_equal(model_run(m, 20000, NULL), 0);
		model_piv(m, x, y);
		assert_true(fabs(y[0][2] - y0) < 1e-9);
		assert_true(fabs(y[0][3] - y0) < 1e-9);
		assert_int_equal(model_move(m, 1, 0.02, 1e-3), 0);
		assert_int_equal(model_run(m, 20000, NULL), 0);
		model_piv(m, x, y);
		y0 = (r - sqrt(r * r - 0.5 * a * a)) * (1 - 0.5 * p.mp_y_split);
		assert_true(fabs(y[0][2] - y0) < 1e-9);
		assert_true(fabs(y[0][3] - y0) < 1e-9);
		model_destroy(m);
	}
}

/*
 * A model on the defaults with a Stribeck law (breakaway 1.1 x Coulomb, no
 * grip decay, no static ageing), one parameter set by name, its four
 * segments sent to 30 mm at 1 mm/s together.
 */
static struct model *
test_stribeck_cut(const char *name, double v)
{
	struct model_params	 p;
	struct model		*m;
	int			 s;

	model_params_default(&p);
	p.mp_breakaway_pa = 1.1 * p.mp_coulomb_pa;
	p.mp_grip_inf = 1;
	p.mp_fresh_hold = 1;	/* no ageing: each test's own mechanism alone */
	p.mp_rest_s = 5;
	assert_int_equal(model_params_set(&p, name, v), 0);
	assert_non_null(m = model_create(&p, TEST_SEED));
	for (s = 0; s < MODEL_NSEG; s++)
		assert_int_equal(model_move(m, s, 0.03, 1e-3), 0);
	return m;
}

/*
 * A stuck contact holds static_hold x F_brk: with 2 the three resting
 * segments' contacts keep holding where with 1 they slip as a fourth
 * segment drags the gel past them, so the force on the sensor differs
 * (by 4% on the defaults: 0.204 -> 0.213 N); a threshold below the
 * sliding law's start is refused.
 */
static void
test_model_static_hold(void **state)
{
	struct model_params	 p;
	struct model		*m;
	double			 f[2000], peak[2];
	int			 i, k;

	(void)state;
	for (i = 0; i < 2; i++) {
		m = test_stribeck_cut("static_hold", i == 0 ? 1.0 : 2.0);
		assert_int_equal(model_run(m, 35000, NULL), 0);
		assert_int_equal(model_move(m, 0, 0.035, 1e-3), 0);
		peak[i] = 0;
		for (k = 0; k < 3; k++) {
			assert_int_equal(model_run(m, 2000, f), 0);
			if (f[1999] > peak[i])
				peak[i] = f[1999];
		}
		model_destroy(m);
	}
	assert_true(peak[0] > 0);
	assert_true(fabs(peak[1] - peak[0]) > 0.01 * peak[0]);
	model_params_default(&p);
	p.mp_static_hold = 0.9;
	assert_null(model_create(&p, TEST_SEED));
}

/* The defaults for a noise-free nominal sample (no spread, no noise). */
static void
test_params_nominal(struct model_params *p)
{
	model_params_default(p);
	p->mp_cv_shear = p->mp_cv_relax = p->mp_cv_friction = 0;
	p->mp_cv_cut = p->mp_cv_static = p->mp_cv_indent = 0;
	p->mp_cv_entry = 0;
	p->mp_sensor_err = p->mp_sensor_noise_n = 0;
}

/*
 * Sample 0 of a model on p, its four segments sent to depth_m at 1 mm/s
 * together: the force of the first n_s seconds at 1 kHz into f.
 */
static void
test_direct_force(const struct model_params *p, double depth_m, double *f,
    int n_s)
{
	struct model	*m;
	int		 s, k;

	assert_non_null(m = model_create(p, TEST_SEED));
	assert_int_equal(model_new_sample(m, 0, NULL), 0);
	for (s = 0; s < MODEL_NSEG; s++)
		assert_int_equal(model_move(m, s, depth_m, 1e-3), 0);
	for (k = 0; k < n_s; k++)
		assert_int_equal(model_run(m, 1000, f + 1000 * k), 0);
	model_destroy(m);
}

/*
 * The crack opens over cut_open_m past puncture: the cutting force takes
 * over from the surface's indentation gradually.  A noise-free nominal
 * sample, all four segments at 1 mm/s to 12 mm: with the crack at full
 * width at once (cut_open_m 0, the earlier law) the force steps by about
 * the four tips' cutting force within 100 ms of puncture; with the
 * defaults' 3 mm the largest 100 ms rise is under half of that.
 */
static void
test_model_crack_opening(void **state)
{
	struct model_params	 p;
	static double		 f[12000];
	double			 rise[2], cut;
	int			 i, k;

	(void)state;
	for (i = 0; i < 2; i++) {
		test_params_nominal(&p);
		if (i == 0)
			p.mp_cut_open_m = 0;
		test_direct_force(&p, 0.012, f, 12);
		rise[i] = 0;
		for (k = 100; k < 12000; k++)
			if (f[k] - f[k - 100] > rise[i])
				rise[i] = f[k] - f[k - 100];
	}
	cut = MODEL_NSEG * p.mp_cut_force_n;
	print_message("largest 100 ms rise %.4f N at once, %.4f N opening; "
	    "cutting %.4f N\n", rise[0], rise[1], cut);
	assert_true(rise[0] > 0.8 * cut);
	assert_true(rise[1] < 0.5 * rise[0]);
}

/*
 * A tip held at the crack front keeps the load it had cut with
 * (tip_hold): a noise-free nominal sample, the four segments to 20 mm at
 * 1 mm/s (past the puncture, the crack at full width), then segment 0
 * alone 5 mm on at 4 mm/s, segment 1 after it, segment 0 again.  With
 * tip_hold 0 (the law before it) the cutting load vanishes the moment
 * segment 0 stops and comes back at once when it moves on: the force
 * while segment 1 moves lacks it, and segment 0's restart rises by more
 * than its share of it within 100 ms.  With 1 the force while segment 1
 * moves is higher by part of that load, the restart rises by less, the
 * books still balance within 1%, and the held load's own book (its work
 * on the gel segment 1 drags) is under 0.1% of the actuators' work.
 */
static void
test_model_tip_hold(void **state)
{
	struct model_params	 p;
	struct model		*m;
	struct model_energy	 e;
	static double		 f[26250];
	double			 mid[2], rise[2], held[2], cut;
	int			 i, k, s;

	(void)state;
	for (i = 0; i < 2; i++) {
		test_params_nominal(&p);
		p.mp_tip_hold = i;
		assert_non_null(m = model_create(&p, TEST_SEED));
		assert_int_equal(model_new_sample(m, 0, NULL), 0);
		for (s = 0; s < MODEL_NSEG; s++)
			assert_int_equal(model_move(m, s, 0.020, 1e-3), 0);
		assert_int_equal(model_run(m, 20000, f), 0);
		assert_int_equal(model_move(m, 0, 0.025, 4e-3), 0);
		assert_int_equal(model_run(m, 1250, f + 20000), 0);
		assert_int_equal(model_move(m, 1, 0.025, 4e-3), 0);
		assert_int_equal(model_run(m, 1250, f + 21250), 0);
		assert_int_equal(model_move(m, 0, 0.030, 4e-3), 0);
		assert_int_equal(model_run(m, 3750, f + 22500), 0);
		mid[i] = f[22499];
		rise[i] = 0;
		for (k = 22500; k < 22800; k++)
			if (f[k + 100] - f[k] > rise[i])
				rise[i] = f[k + 100] - f[k];
		model_energy(m, &e);
		test_assert_balanced(&e);
		held[i] = e.me_held_j / e.me_actuator_work_j;
		model_destroy(m);
	}
	cut = p.mp_cut_force_n;
	print_message("the held load's work: %.2g / %.2g of the actuator's\n",
	    held[0], held[1]);
	assert_true(held[0] == 0);
	assert_true(held[1] != 0 && fabs(held[1]) < 1e-3);
	print_message("segment 1's stroke ends at %.4f N (tip_hold 0) / %.4f "
	    "N (1); segment 0's restart rises %.4f / %.4f N in 100 ms; "
	    "cutting %.4f N\n", mid[0], mid[1], rise[0], rise[1], cut);
	assert_true(mid[1] - mid[0] > 0.5 * cut);
	assert_true(rise[0] - rise[1] > 0.5 * cut);
	p.mp_tip_hold = 1.5;
	assert_null(model_create(&p, TEST_SEED));
}

/*
 * The torn surface closes onto the shaft in front of the puncture depth
 * over close_s: a noise-free nominal sample, all four segments at 1 mm/s
 * to 40 mm.  With the whole dimple in contact at once (close0 1, the law
 * before it) the contacts the puncture brings on load the gel within a few
 * mm, a knee: the largest rise over 3 mm after the onset is several times
 * the mean rise per 3 mm to 40 mm; with the surface closing (the
 * defaults, or 0.4 over 20 s if they turn it off) it is below 2x, and by
 * 40 mm the force is within 5% of the force without it: the closing
 * shapes the onset, not the level.
 */
static void
test_model_surface_closing(void **state)
{
	struct model_params	 p;
	static double		 f[40000];
	double			 knee[2], end[2], top;
	int			 i, k, k0;

	(void)state;
	for (i = 0; i < 2; i++) {
		test_params_nominal(&p);
		if (i == 0)
			p.mp_close0 = 1;
		else if (p.mp_close0 >= 1) {
			p.mp_close0 = 0.4;
			p.mp_close_s = 20;
		}
		test_direct_force(&p, 0.040, f, 40);
		for (k0 = 0; k0 < 40000 && f[k0] < 0.02; k0++)
			;
		assert_true(k0 < 20000);
		top = 0;
		for (k = k0; k + 3000 < 40000; k++)
			if (f[k + 3000] - f[k] > top)
				top = f[k + 3000] - f[k];
		knee[i] = top / ((f[39999] - f[k0]) * 3000 / (40000 - k0));
		end[i] = f[39999];
	}
	print_message("largest rise over 3 mm after the onset %.2fx the mean "
	    "with the whole dimple at once, %.2fx closing; at 40 mm %.4f / "
	    "%.4f N\n", knee[0], knee[1], end[0], end[1]);
	assert_true(knee[0] > 2.5);
	assert_true(knee[1] < 2.0);
	assert_true(fabs(end[1] - end[0]) < 0.05 * end[0]);
}

/*
 * The layer by the front wall (entry_m) has its own friction level per
 * sample (cv_entry), all of it: a noise-free nominal sample but for that
 * layer (cv_entry 0.3), all four segments at 1 mm/s.  At 15 mm every
 * contact lies in the layer, so the force moves by most of the layer's
 * factor against the same sample without it (cv_entry 0); at 45 mm the
 * deeper contacts, unchanged, carry most of it and the force moves by a
 * smaller fraction.  An empty layer (entry_m 0) is the model without it,
 * bit for bit.
 */
static void
test_model_entry_layer(void **state)
{
	struct model_params	 p;
	struct model		*m;
	struct model_sample	 ms;
	static double		 f[3][2000];
	double			 fin[3], deep[3], sc = 1;
	int			 i, s;

	(void)state;
	for (i = 0; i < 3; i++) {
		test_params_nominal(&p);
		p.mp_cv_entry = i == 0 ? 0 : 0.3;
		if (i == 2)
			p.mp_entry_m = 0;
		assert_non_null(m = model_create(&p, TEST_SEED));
		assert_int_equal(model_new_sample(m, 0, &ms), 0);
		if (i == 1)
			sc = ms.ms_entry_scale;
		for (s = 0; s < MODEL_NSEG; s++)
			assert_int_equal(model_move(m, s, 0.045, 1e-3), 0);
		assert_int_equal(model_run(m, 13000, NULL), 0);
		assert_int_equal(model_run(m, 2000, f[i]), 0);
		fin[i] = f[i][1999];
		assert_int_equal(model_run(m, 28000, NULL), 0);
		assert_int_equal(model_run(m, 2000, f[i]), 0);
		deep[i] = f[i][1999];
		model_destroy(m);
	}
	print_message("entry scale %.3f: force at 15 mm %.4f -> %.4f N, "
	    "at 45 mm %.4f -> %.4f N\n", sc, fin[0], fin[1], deep[0], deep[1]);
	assert_true(fabs(sc - 1) > 0.05);
	assert_true((fin[1] - fin[0]) / (fin[0] * (sc - 1)) > 0.5);
	assert_true((fin[1] - fin[0]) / (fin[0] * (sc - 1)) < 1.1);
	assert_true(fabs(deep[1] - deep[0]) > 0);
	assert_true(fabs(deep[1] / deep[0] - 1) <
	    0.7 * fabs(fin[1] / fin[0] - 1));
	assert_true(fin[2] == fin[0] && deep[2] == deep[0]);
	assert_memory_equal(f[0], f[2], sizeof(f[0]));
}

/*
 * A resting segment's interface relaxes while its neighbours slide
 * (rest_inf < 1): all four segments cut to 30 mm together and hold 20 s
 * exactly as with the interface unchanged (1, bit for bit the old law:
 * no segment rested while another moved, and nothing moves in a hold);
 * then segment 0 alone advances 10 mm, the three resting ones hold less,
 * and the force on the sensor is lower (0.216 -> 0.200 N on the defaults,
 * 0.262 -> 0.225 N on the old fit); the energy books still balance
 * within 1% of the actuator work.
 */
static void
test_model_rest_relaxation(void **state)
{
	struct model_params	 p;
	struct model		*m;
	struct model_energy	 e;
	double			 f[1000], hold[2], lone[2];
	int			 i, k;

	(void)state;
	for (i = 0; i < 2; i++) {
		m = test_stribeck_cut("rest_inf", i == 0 ? 1.0 : 0.5);
		for (k = 0; k < 50; k++)	/* 30 s to 30 mm, 20 s hold */
			assert_int_equal(model_run(m, 1000, f), 0);
		hold[i] = f[999];
		assert_int_equal(model_move(m, 0, 0.04, 1e-3), 0);
		for (k = 0; k < 10; k++)
			assert_int_equal(model_run(m, 1000, f), 0);
		lone[i] = f[999];
		model_energy(m, &e);
		test_assert_balanced(&e);
		model_destroy(m);
	}
	assert_true(hold[0] > 0.05);
	assert_true(hold[1] == hold[0]);
	assert_true(lone[1] < 0.95 * lone[0]);
	model_params_default(&p);
	p.mp_rest_inf = 0.01;
	assert_null(model_create(&p, TEST_SEED));
}

/*
 * Static friction ages (model/README.md, Ninth pass): a contact that has
 * just stuck holds fresh_hold of its threshold's excess over F_brk,
 * rising to all of it over age_s.  What that does: the fresh contacts at the tip break away before
 * they have dragged the tissue far, so a point by the probe no longer
 * overshoots as the tip passes it.  A noise-free nominal sample, direct
 * insertion at 1 mm/s to 70 mm: at [1..4,3] the largest X over X at the
 * insertion's end, without ageing (fresh_hold 1) 15-33% above it, with
 * the defaults' ageing less than half of that (6-12%).
 */
static void
test_model_static_ageing(void **state)
{
	struct model_params	 p;
	struct model		*m;
	double			 x[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	double			 y[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	double			 pk[MODEL_PIV_AXIAL], over[2][MODEL_PIV_AXIAL];
	int			 i, s, k, a;

	(void)state;
	for (i = 0; i < 2; i++) {
		test_params_nominal(&p);
		if (i == 0)
			p.mp_fresh_hold = 1;
		assert_non_null(m = model_create(&p, TEST_SEED));
		for (s = 0; s < MODEL_NSEG; s++)
			assert_int_equal(model_move(m, s, 0.07, 1e-3), 0);
		memset(pk, 0, sizeof(pk));
		for (k = 0; k < 700; k++) {	/* every 100 ms */
			assert_int_equal(model_run(m, 100, NULL), 0);
			model_piv(m, x, y);
			for (a = 0; a < MODEL_PIV_AXIAL; a++)
				if (x[a][2] > pk[a])
					pk[a] = x[a][2];
		}
		for (a = 0; a < 4; a++)
			over[i][a] = pk[a] / x[a][2] - 1;
		model_destroy(m);
	}
	print_message("overshoot at [1..4,3] without ageing %.3f %.3f %.3f "
	    "%.3f, with %.3f %.3f %.3f %.3f\n", over[0][0], over[0][1],
	    over[0][2], over[0][3], over[1][0], over[1][1], over[1][2],
	    over[1][3]);
	for (a = 0; a < 4; a++) {
		assert_true(over[0][a] > 0.02);
		assert_true(over[1][a] < over[0][a] / 2);
	}
	model_params_default(&p);
	p.mp_fresh_hold = -0.1;
	assert_null(model_create(&p, TEST_SEED));
}

static void
test_model_move_kinematics(void **state)
{
	struct model	*m;
	double		 pos, vel;

	(void)state;
	assert_non_null(m = model_create(NULL, TEST_SEED));
	assert_int_equal(model_move(m, 4, 0.01, 1e-3), -1);
	assert_int_equal(model_move(m, 0, 0.01, 0), -1);
	assert_int_equal(model_move(m, 0, NAN, 1e-3), -1);
	assert_int_equal(model_segment(m, -1, &pos, &vel), -1);
	assert_int_equal(model_move(m, 1, 5e-3, 4e-3), 0);
	assert_int_equal(model_run(m, 1249, NULL), 0);
	assert_int_equal(model_segment(m, 1, &pos, &vel), 1);
	assert_true(fabs(vel - 4e-3) < 1e-15);
	assert_true(fabs(pos - 4.996e-3) < 1e-12);
	assert_int_equal(model_run(m, 1, NULL), 0);
	assert_int_equal(model_segment(m, 1, &pos, &vel), 0);
	assert_true(pos == 5e-3 && vel == 0);
	assert_int_equal(model_segment(m, 0, &pos, NULL), 0);
	assert_true(pos == 0);
	assert_true(model_time_ns(m) == 1250000000LL);
	model_destroy(m);
}

static void
test_model_direct_above_reciprocal(void **state)
{
	struct plan_spec	d = { PLAN_DIRECT, 1.0, 5.0, 70.0 };
	struct plan_spec	r4 = { PLAN_RECIPROCAL, 4.0, 5.0, 70.0 };
	struct plan_spec	r1 = { PLAN_RECIPROCAL, 1.0, 5.0, 70.0 };
	struct test_run		td, t4, t1;
	struct model		*m;

	(void)state;
	assert_non_null(m = model_create(NULL, TEST_SEED));
	assert_int_equal(test_drive(m, &d, 0, 30000, &td), 0);
	assert_int_equal(test_drive(m, &r4, 6, 30000, &t4), 0);
	assert_int_equal(test_drive(m, &r1, 12, 30000, &t1), 0);
	assert_true(td.tr_peak_n > t4.tr_peak_n);
	assert_true(t4.tr_peak_n > t1.tr_peak_n);
	/* The hold relaxes the force. */
	assert_true(td.tr_hold_n < 0.8 * td.tr_end_n);
	model_destroy(m);
}

static void
test_model_params_check(void **state)
{
	struct model_params	p;
	const char		*why;
	double			v;

	(void)state;
	model_params_default(&p);
	assert_int_equal(model_params_check(&p, &why), 0);
	assert_int_equal(model_params_set(&p, "shear_mod_pa", -1), 0);
	assert_int_equal(model_params_check(&p, &why), -1);
	assert_string_equal(why, "mp_shear_mod_pa");
	assert_null(model_create(&p, 1));
	assert_int_equal(model_params_set(&p, "no_such", 1), -1);
	assert_int_equal(model_params_get(&p, "mp_g_inf", &v), 0);
	assert_true(v == p.mp_g_inf);
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_friction_slip_closed_form),
		cmocka_unit_test(test_friction_rate_power_law),
		cmocka_unit_test(test_friction_pow_table),
		cmocka_unit_test(test_friction_stick_breakaway),
		cmocka_unit_test(test_kelvin_step_relaxation),
		cmocka_unit_test(test_kelvin_creep),
		cmocka_unit_test(test_model_convergence_dt_halving),
		cmocka_unit_test(test_model_convergence_stuck_threshold),
		cmocka_unit_test(test_model_energy_balance),
		cmocka_unit_test(test_model_energy_retraction),
		cmocka_unit_test(test_model_deterministic_seed),
		cmocka_unit_test(test_model_sensor_range),
		cmocka_unit_test(test_model_piv_azimuth),
		cmocka_unit_test(test_model_y_cavity),
		cmocka_unit_test(test_model_y_split),
		cmocka_unit_test(test_model_entry_layer),
		cmocka_unit_test(test_model_static_hold),
		cmocka_unit_test(test_model_rest_relaxation),
		cmocka_unit_test(test_model_static_ageing),
		cmocka_unit_test(test_model_crack_opening),
		cmocka_unit_test(test_model_surface_closing),
		cmocka_unit_test(test_model_tip_hold),
		cmocka_unit_test(test_model_move_kinematics),
		cmocka_unit_test(test_model_direct_above_reciprocal),
		cmocka_unit_test(test_model_params_check),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
