/*
 * kelvin.c -- the standard linear solid (Modified Kelvin) spring every gel
 * element is made of: a permanent spring g_inf k in parallel with a Maxwell
 * arm (spring (1 - g_inf) k, damper (1 - g_inf) k tau).
 *
 * Pure functions.  The arm is integrated exactly for an extension that is
 * linear over the step (an exponential integrator), so a held extension
 * relaxes exactly as exp(-t / tau) at any step and the scheme is
 * unconditionally stable.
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

/* Stiffness of the new extension in the step's force. */
double
kelvin_k_eff(const struct kelvin_step *ks, double k)
{
	return k * (ks->ks_g_inf + (1.0 - ks->ks_g_inf) * ks->ks_beta);
}

/* The part of the step's force fixed by the old state. */
double
kelvin_hist(const struct kelvin_step *ks, double k, double m, double d_old)
{
	return ks->ks_e * m - (1.0 - ks->ks_g_inf) * k * ks->ks_beta * d_old;
}

/* The arm's force at the end of the step. */
double
kelvin_arm_update(const struct kelvin_step *ks, double k, double m,
    double d_old, double d_new)
{
	return ks->ks_e * m + (1.0 - ks->ks_g_inf) * k * ks->ks_beta *
	    (d_new - d_old);
}

double
kelvin_force(double g_inf, double k, double m, double d)
{
	return g_inf * k * d + m;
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

/*
 * Energy the damper dissipated over the step: the integral of m^2 / c,
 * with m^2 taken by the trapezoid rule.
 */
double
kelvin_dissipation(const struct kelvin_step *ks, double k, double m_old,
    double m_new)
{
	double	c = (1.0 - ks->ks_g_inf) * k * ks->ks_tau_s;

	if (c <= 0)
		return 0;
	return 0.5 * (m_old * m_old + m_new * m_new) / c * ks->ks_dt_s;
}
