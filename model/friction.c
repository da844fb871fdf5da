/*
 * friction.c -- the friction law of one segment-tissue contact element:
 * Stribeck + Coulomb + viscous while sliding, true stiction (any force up
 * to the breakaway level) while stuck.
 *
 * Pure functions of a struct friction_law, whose levels the caller has
 * already scaled by the element's contact area.  The stick/slip decision
 * itself (the active set) is made by gel.c.  The sliding law itself
 * (friction_slip_force() and friction_slip_slope()) is static inline in
 * model_int.h: gel.c calls it in its innermost loop, and inlining it there
 * is a third of the step's cost (see model/README.md, Speed).
 * friction_pow_init() builds the rate term's power table,
 * friction_strb_init() the Stribeck term's.
 */
#include <math.h>

#include "model_int.h"

/*
 * Whether a stuck element holds the force it is asked to transmit: up to
 * the breakaway level times its grip factor (1 fresh, less after resting).
 */
int
friction_holds(const struct friction_law *fl, double grip, double force_n)
{
	return fabs(force_n) <= fl->fl_breakaway_n * grip;
}

/*
 * One cell's cubic Hermite through v0, v1 with slopes (times the cell
 * width) dv0, dv1 at its ends, as the coefficients of 1, s, s^2, s^3.
 */
static void
friction_hermite_cell(double c[4], double v0, double dv0, double v1,
    double dv1)
{
	c[0] = v0;
	c[1] = dv0;
	c[2] = 3 * (v1 - v0) - 2 * dv0 - dv1;
	c[3] = 2 * (v0 - v1) + dv0 + dv1;
}

/*
 * The table of friction_pow() for the exponent n: the cubic Hermite of
 * every one of the FRICTION_POW_NM cells of [0.5, 1] through m^n and its
 * slope (times the cell width) at the cell's ends, and 2^(n e) for every
 * tabulated binary exponent e.
 */
void
friction_pow_init(struct friction_pow *fp, double n)
{
	double	h = 0.5 / FRICTION_POW_NM, m, v0, dv0, v1, dv1;
	int	i;

	fp->fp_n = n;
	v0 = pow(0.5, n);
	dv0 = h * n * pow(0.5, n - 1);
	for (i = 0; i < FRICTION_POW_NM; i++) {
		/* each cell end once: a cell starts where the last one ended */
		m = 0.5 + (i + 1) * h;
		v1 = pow(m, n);
		dv1 = h * n * pow(m, n - 1);
		friction_hermite_cell(fp->fp_c[i], v0, dv0, v1, dv1);
		v0 = v1;
		dv0 = dv1;
	}
	for (i = -FRICTION_POW_E; i <= FRICTION_POW_E; i++)
		fp->fp_e[i + FRICTION_POW_E] = pow(2.0, n * i);
}

/*
 * The table of friction_strb(): the cubic Hermite of every one of the
 * FRICTION_STRB_N cells of [0, FRICTION_XMAX) through exp(-x^2) and its
 * slope (times the cell width) at the cell's ends.
 */
void
friction_strb_init(struct friction_strb *fs)
{
	double	h = FRICTION_XMAX / FRICTION_STRB_N, x, e0, de0, e1, de1;
	int	i;

	e0 = 1;		/* exp(-0^2) */
	de0 = 0;
	for (i = 0; i < FRICTION_STRB_N; i++) {
		/* each cell end once: a cell starts where the last one ended */
		x = (i + 1) * h;
		e1 = exp(-x * x);
		de1 = -2 * x * h * e1;
		friction_hermite_cell(fs->fs_c[i], e0, de0, e1, de1);
		e0 = e1;
		de0 = de1;
	}
}
