/*
 * friction.c -- the friction law of one segment-tissue contact element:
 * Stribeck + Coulomb + viscous while sliding, true stiction (any force up
 * to the breakaway level) while stuck.
 *
 * Pure functions of a struct friction_law, whose levels the caller has
 * already scaled by the element's contact area.  The stick/slip decision
 * itself (the active set) is made by gel.c.
 */
#include <math.h>

#include "model_int.h"

/* Beyond 6 Stribeck velocities the Stribeck term is below 3e-16 of itself. */
#define FRICTION_XMAX	6.0

/*
 * Sliding force at relative velocity v (segment minus tissue, m/s):
 * sgn(v) [F_C + (F_brk - F_C) exp(-(v / v_St)^2)] + f v.  F(0+) = F_brk,
 * the breakaway level; F -> F_C + f v at speeds well above v_St.
 */
double
friction_slip_force(const struct friction_law *fl, double v)
{
	double	a = fabs(v), x, g;

	x = a / fl->fl_stribeck_m_s;
	g = fl->fl_coulomb_n;
	if (x < FRICTION_XMAX)
		g += (fl->fl_breakaway_n - fl->fl_coulomb_n) * exp(-x * x);
	return (v >= 0 ? g : -g) + fl->fl_viscous_n_s_m * v;
}

/* dF/dv of the sliding force at v != 0. */
double
friction_slip_slope(const struct friction_law *fl, double v)
{
	double	x = fabs(v) / fl->fl_stribeck_m_s;

	if (x >= FRICTION_XMAX)
		return fl->fl_viscous_n_s_m;
	return (fl->fl_breakaway_n - fl->fl_coulomb_n) * exp(-x * x) *
	    (-2.0 * x / fl->fl_stribeck_m_s) + fl->fl_viscous_n_s_m;
}

/*
 * Whether a stuck element holds the force it is asked to transmit: up to
 * the breakaway level times its grip factor (1 fresh, less after resting).
 */
int
friction_holds(const struct friction_law *fl, double grip, double force_n)
{
	return fabs(force_n) <= fl->fl_breakaway_n * grip;
}
