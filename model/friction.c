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
 * The table of friction_pow() for the exponent n: m^n and its slope (times
 * the cell width) at the FRICTION_POW_NM + 1 cell ends of [0.5, 1], and
 * 2^(n e) for every tabulated binary exponent e.
 */
void
friction_pow_init(struct friction_pow *fp, double n)
{
	double	h = 0.5 / FRICTION_POW_NM, m;
	int	i;

	fp->fp_n = n;
	for (i = 0; i <= FRICTION_POW_NM; i++) {
		m = 0.5 + i * h;
		fp->fp_m[i] = pow(m, n);
		fp->fp_dm[i] = h * n * pow(m, n - 1);
	}
	for (i = -FRICTION_POW_E; i <= FRICTION_POW_E; i++)
		fp->fp_e[i + FRICTION_POW_E] = pow(2.0, n * i);
}

/*
 * The table of friction_strb(): exp(-x^2) and its slope (times the cell
 * width) at the FRICTION_STRB_N + 1 cell ends of [0, FRICTION_XMAX].
 */
void
friction_strb_init(struct friction_strb *fs)
{
	double	h = FRICTION_XMAX / FRICTION_STRB_N, x;
	int	i;

	for (i = 0; i <= FRICTION_STRB_N; i++) {
		x = i * h;
		fs->fs_e[i] = exp(-x * x);
		fs->fs_de[i] = -2 * x * h * fs->fs_e[i];
	}
}
