/*
 * kelvin.c -- the standard linear solid (Modified Kelvin) spring every gel
 * element is made of: a permanent spring g_inf k in parallel with a Maxwell
 * arm (spring (1 - g_inf) k, damper (1 - g_inf) k tau).
 *
 * Pure functions.  The arm is integrated exactly for an extension that is
 * linear over the step (an exponential integrator), so a held extension
 * relaxes exactly as exp(-t / tau) at any step and the scheme is
 * unconditionally stable.  The per-step arithmetic (kelvin_k_eff() ..
 * kelvin_spring_dissipation()) is static inline in model_int.h, for
 * gel.c's inner loops; here are the parts called once per step or per
 * query.
 */
#include <math.h>

#include "model_int.h"

void
kelvin_step_init(struct kelvin_step *ks, double g_inf, double tau_s,
    double dt_s)
{
	double	r = dt_s / tau_s;

	ks->ks_g_inf = g_inf;
	ks->ks_dt_s = dt_s;
	ks->ks_tau_s = tau_s;
	ks->ks_e = exp(-r);
	/* (1 - e^-r) / r, by its series where r is tiny. */
	ks->ks_beta = r < 1e-6 ? 1.0 - 0.5 * r : -expm1(-r) / r;
}

/* Elastic energy: both springs. */
double
kelvin_energy(double g_inf, double k, double m, double d)
{
	double	e = 0.5 * g_inf * k * d * d;

	if (g_inf < 1.0 && k > 0)
		e += 0.5 * m * m / ((1.0 - g_inf) * k);
	return e;
}
