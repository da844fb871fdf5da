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
