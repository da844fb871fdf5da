/*
 * model_int.h -- the simulator's private interface, shared by the files of
 * model/: the random numbers (rng.c), the friction law (friction.c), the
 * standard linear solid element (kelvin.c), the gel chain and its implicit
 * step (gel.c), and the public API in model.c.
 *
 * Nothing here is visible to the daemon: it sees model.h and
 * model_params.h only.  SI units throughout.
 */
#ifndef MODEL_INT_H
#define MODEL_INT_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "model.h"
#include "model_params.h"

/* --- rng.c: splitmix64 streams, keyed by (seed, index, stream). ------- */

struct rng {
	uint64_t	r_state;
	double		r_spare;	/* the polar method's second value */
	int		r_have;
};

void	rng_seed(struct rng *r, uint64_t seed, uint64_t index, uint64_t stream);
uint64_t rng_next(struct rng *r);
double	rng_uniform(struct rng *r);		/* in (0, 1) */
double	rng_gauss(struct rng *r);		/* standard normal */
double	rng_lognormal1(struct rng *r, double cv);	/* mean 1, CV cv */

/* --- friction.c: one segment-tissue friction element. ----------------- */

/*
 * A friction element's levels for its present contact area.  The sliding
 * force at relative velocity v (segment minus tissue) is
 *
 *     F(v) = sgn(v) [F_C + (F_brk - F_C) exp(-(v / v_St)^2)] + R(v),
 *     R(v) = f v_ref sgn(v) (|v| / v_ref)^n,   v_ref = FRICTION_VREF,
 *
 * the rate term R: linear viscous friction f v when n = 1, the sub-linear
 * rise of hydrogel friction with sliding speed when n < 1 (f is then the
 * slope of the linear term that gives the same force at v_ref),
 * and a stuck element holds any force up to F_brk times its grip factor;
 * a sliding element whose |v| falls inside the stick band v_stick sticks.
 */
/*
 * The power a^n of the rate term without exp() and log(): a = m 2^e
 * (frexp's split, from the bits, m in [0.5, 1)), a^n = 2^(n e) m^n, 2^(n e) from a table over
 * e and m^n a cubic Hermite interpolant on FRICTION_POW_NM cells of
 * [0.5, 1] (relative error below 1e-11 for 0 < n <= 1).  Built once per
 * sample (friction_pow_init()); a pure function of n, so the same n gives
 * the same forces bit for bit on any machine.  Exponents outside the
 * table take exp(n log a).
 */
#define FRICTION_POW_NM	128
#define FRICTION_POW_E	64	/* 2^-64 .. 2^64 tabulated */
struct friction_pow {
	double	fp_n;
	/* per cell, the cubic Hermite through m^n and h n m^(n-1) at its
	 * ends, as its four coefficients in s (friction_hermite()) */
	double	fp_c[FRICTION_POW_NM][4];
	double	fp_e[2 * FRICTION_POW_E + 1];	/* 2^(n e), e = -64..64 */
};

void	friction_pow_init(struct friction_pow *fp, double n);

/*
 * The cubic Hermite of a table cell at s in [0, 1) across it, from the
 * cell's four coefficients (friction.c's friction_hermite_cell(): its
 * values and slopes, times the cell width, at its ends) in Horner's form:
 * three multiplies and three adds (the basis-function form took 14
 * operations, 9% of the model's instructions).  The interpolation of
 * friction_pow() and friction_strb().
 */
static inline double
friction_hermite(const double c[4], double s)
{
	return ((c[3] * s + c[2]) * s + c[1]) * s + c[0];
}

/* a^n for a > 0 through the table. */
static inline double
friction_pow(const struct friction_pow *fp, double a)
{
	uint64_t	b;
	double		m, t;
	int		e, i;

	/* frexp() inline: the biased exponent, the mantissa set to 2^-1. */
	memcpy(&b, &a, sizeof(b));
	e = (int)((b >> 52) & 0x7ff) - 1022;
	if (e < -FRICTION_POW_E || e > FRICTION_POW_E)
		return exp(fp->fp_n * log(a));	/* also 0, inf, subnormals */
	b = (b & 0x000fffffffffffffULL) | 0x3fe0000000000000ULL;
	memcpy(&m, &b, sizeof(m));
	t = (m - 0.5) * (2 * FRICTION_POW_NM);
	i = (int)t;
	if (i >= FRICTION_POW_NM)
		i = FRICTION_POW_NM - 1;
	return fp->fp_e[e + FRICTION_POW_E] *
	    friction_hermite(fp->fp_c[i], t - i);
}

/*
 * The Stribeck term's exp(-x^2) without exp(): a cubic Hermite on
 * FRICTION_STRB_N cells of [0, FRICTION_XMAX) with the exact values and
 * slopes at their ends (friction_strb_init()), within 4e-11 of exp(); a
 * pure function of x.  Sliding contacts call it once per iteration, where
 * exp() was 9% of the model's instructions.
 */
#define FRICTION_STRB_N	1024

struct friction_strb {
	/* per cell, the cubic Hermite through exp(-x^2) and its slope (x the
	 * cell width) at its ends, as four coefficients (friction_hermite()) */
	double	fs_c[FRICTION_STRB_N][4];
};

void	friction_strb_init(struct friction_strb *fs);

struct friction_law {
	double	fl_coulomb_n;		/* F_C */
	double	fl_breakaway_n;		/* F_brk */
	double	fl_viscous_n_s_m;	/* f */
	double	fl_stribeck_m_s;	/* v_St */
	double	fl_stick_m_s;		/* v_stick */
	double	fl_rate_exp;		/* n, 1 = linear viscous */
	const struct friction_pow *fl_pow;	/* a^n for n != 1 */
	const struct friction_strb *fl_strb;	/* exp(-x^2) (NULL: exp()) */
};

/* The rate term's reference speed: 1 mm/s, the paper's insertion speed. */
#define FRICTION_VREF	1.0e-3

/* Beyond 6 Stribeck velocities the Stribeck term is below 3e-16 of itself. */
#define FRICTION_XMAX	6.0

/* exp(-x^2) for 0 <= x < FRICTION_XMAX, from the table if there is one. */
static inline double
friction_strb(const struct friction_law *fl, double x)
{
	const struct friction_strb *fs = fl->fl_strb;
	double	t;
	int	i;

	if (fs == NULL)
		return exp(-x * x);
	t = x * (FRICTION_STRB_N / FRICTION_XMAX);
	i = (int)t;
	return friction_hermite(fs->fs_c[i], t - i);
}

/*
 * The rate term R(v) and its slope dR/dv (> 0 at v != 0).  n = 1 takes the
 * plain f v, bit for bit what the linear law always gave.
 */
static inline void
friction_rate(const struct friction_law *fl, double v, double *r,
    double *slope)
{
	double	a, e;

	if (fl->fl_rate_exp == 1.0) {
		*r = fl->fl_viscous_n_s_m * v;
		*slope = fl->fl_viscous_n_s_m;
		return;
	}
	a = fabs(v) / FRICTION_VREF;
	e = a > 0 ? friction_pow(fl->fl_pow, a) : 0;
	*r = fl->fl_viscous_n_s_m * FRICTION_VREF * (v >= 0 ? e : -e);
	*slope = a > 0 ? fl->fl_viscous_n_s_m * fl->fl_rate_exp * e / a :
	    fl->fl_viscous_n_s_m;
}

/*
 * Sliding force at relative velocity v (segment minus tissue, m/s):
 * sgn(v) [F_C + (F_brk - F_C) exp(-(v / v_St)^2)] + R(v).  F(0+) = F_brk,
 * the breakaway level; F -> F_C + R(v) at speeds well above v_St.
 */
static inline double
friction_slip_force(const struct friction_law *fl, double v)
{
	double	a = fabs(v), x, g, r, d;

	x = a / fl->fl_stribeck_m_s;
	g = fl->fl_coulomb_n;
	if (x < FRICTION_XMAX)
		g += (fl->fl_breakaway_n - fl->fl_coulomb_n) *
		    friction_strb(fl, x);
	friction_rate(fl, v, &r, &d);
	return (v >= 0 ? g : -g) + r;
}

/* dF/dv of the sliding force at v != 0. */
static inline double
friction_slip_slope(const struct friction_law *fl, double v)
{
	double	x = fabs(v) / fl->fl_stribeck_m_s, r, d;

	friction_rate(fl, v, &r, &d);
	if (!(x < FRICTION_XMAX))	/* NaN too: no table index from it */
		return d;
	return (fl->fl_breakaway_n - fl->fl_coulomb_n) * friction_strb(fl, x) *
	    (-2.0 * x / fl->fl_stribeck_m_s) + d;
}

/*
 * Both at once, with one Stribeck term: the same values,
 * bit for bit, as friction_slip_force(fl, v) and friction_slip_slope(fl,
 * v); rate_slope gets dR/dv alone (the slope without the falling Stribeck
 * branch).
 */
static inline void
friction_slip_both(const struct friction_law *fl, double v, double *force,
    double *slope, double *rate_slope)
{
	double	a = fabs(v), x, g, e, r, d;

	x = a / fl->fl_stribeck_m_s;
	g = fl->fl_coulomb_n;
	friction_rate(fl, v, &r, &d);
	if (x < FRICTION_XMAX) {
		e = friction_strb(fl, x);
		g += (fl->fl_breakaway_n - fl->fl_coulomb_n) * e;
		*slope = (fl->fl_breakaway_n - fl->fl_coulomb_n) * e *
		    (-2.0 * x / fl->fl_stribeck_m_s) + d;
	} else
		*slope = d;
	*rate_slope = d;
	*force = (v >= 0 ? g : -g) + r;
}

int	friction_holds(const struct friction_law *fl, double grip,
	    double force_n);

/* --- kelvin.c: the standard linear solid spring. ---------------------- */

/*
 * A spring of stiffness k whose fraction g_inf is permanent and whose rest
 * (1 - g_inf) k relaxes through a Maxwell arm of time constant tau:
 * F = g_inf k d + m,  dm/dt = (1 - g_inf) k dd/dt - m / tau.
 * Over a step of dt with d linear in time the arm is integrated exactly:
 * m' = e m + (1 - g_inf) k beta (d' - d), e = exp(-dt/tau),
 * beta = (tau/dt)(1 - e).  So F' = k_eff d' + hist, with the two below.
 */
struct kelvin_step {
	double	ks_e;		/* exp(-dt / tau) */
	double	ks_beta;	/* (tau / dt)(1 - e) */
	double	ks_g_inf;
	double	ks_dt_s;
	double	ks_tau_s;
};

void	kelvin_step_init(struct kelvin_step *ks, double g_inf, double tau_s,
	    double dt_s);
double	kelvin_energy(double g_inf, double k, double m, double d);

/* Stiffness of the new extension in the step's force. */
static inline double
kelvin_k_eff(const struct kelvin_step *ks, double k)
{
	return k * (ks->ks_g_inf + (1.0 - ks->ks_g_inf) * ks->ks_beta);
}

/*
 * One spring's step constants, for gel.c's inner loops: computed once per
 * step and spring stiffness (kelvin_spring_init()), so that the loops do
 * not recompute them per element (the same expressions: the same bits).
 */
struct kelvin_spring {
	double	ksp_e;		/* exp(-dt / tau) */
	double	ksp_kb;		/* (1 - g_inf) k beta: the arm's step stiffness */
	double	ksp_c;		/* (1 - g_inf) k tau: the damper (N s/m) */
	double	ksp_dt_s;
};

static inline void
kelvin_spring_init(const struct kelvin_step *ks, double k,
    struct kelvin_spring *sp)
{
	sp->ksp_e = ks->ks_e;
	sp->ksp_kb = (1.0 - ks->ks_g_inf) * k * ks->ks_beta;
	sp->ksp_c = (1.0 - ks->ks_g_inf) * k * ks->ks_tau_s;
	sp->ksp_dt_s = ks->ks_dt_s;
}

/* The part of the step's force fixed by the old state. */
static inline double
kelvin_spring_hist(const struct kelvin_spring *sp, double m, double d_old)
{
	return sp->ksp_e * m - sp->ksp_kb * d_old;
}

/* The arm's force at the end of the step. */
static inline double
kelvin_spring_update(const struct kelvin_spring *sp, double m, double d_old,
    double d_new)
{
	return sp->ksp_e * m + sp->ksp_kb * (d_new - d_old);
}

/*
 * Energy the damper dissipated over the step: the integral of m^2 / c,
 * with m^2 taken by the trapezoid rule.
 */
static inline double
kelvin_spring_dissipation(const struct kelvin_spring *sp, double m_old,
    double m_new)
{
	if (sp->ksp_c <= 0)
		return 0;
	return 0.5 * (m_old * m_old + m_new * m_new) / sp->ksp_c *
	    sp->ksp_dt_s;
}

/* kelvin_spring_hist() for the spring of stiffness k. */
static inline double
kelvin_hist(const struct kelvin_step *ks, double k, double m, double d_old)
{
	struct kelvin_spring	sp;

	kelvin_spring_init(ks, k, &sp);
	return kelvin_spring_hist(&sp, m, d_old);
}

/* kelvin_spring_update() for the spring of stiffness k. */
static inline double
kelvin_arm_update(const struct kelvin_step *ks, double k, double m,
    double d_old, double d_new)
{
	struct kelvin_spring	sp;

	kelvin_spring_init(ks, k, &sp);
	return kelvin_spring_update(&sp, m, d_old, d_new);
}

static inline double
kelvin_force(double g_inf, double k, double m, double d)
{
	return g_inf * k * d + m;
}

/* --- gel.c: the gel chain, its contacts and its implicit step. -------- */

enum gel_contact {
	GEL_C_NONE = 0,		/* no segment surface at this node */
	GEL_C_STICK,
	GEL_C_SLIP_POS,		/* sliding, segment faster than tissue */
	GEL_C_SLIP_NEG
};

/*
 * The per-sample constants of the gel (stiffnesses already scaled by the
 * sample's G, friction by its level).
 */
struct gel_const {
	int	gc_nslice;
	double	gc_h_m;			/* slice length */
	double	gc_radius_m;		/* probe radius a */
	double	gc_tip_m;
	double	gc_perim_m;		/* quadrant's perimeter, pi D / 4 */
	double	gc_k_wall;		/* bulk to side walls, per slice */
	double	gc_k_front;		/* slice 0 bulk to the front wall */
	double	gc_k_axial;		/* bulk to bulk */
	double	gc_k_radial;		/* quadrant near field to bulk */
	double	gc_k_circ;		/* quadrant to neighbouring quadrant */
	double	gc_g_inf;
	double	gc_tau_s;
	double	gc_coulomb_pa;
	double	gc_breakaway_pa;
	double	gc_viscous_pa_s_m;
	double	gc_rate_exp;		/* the rate term's exponent n */
	struct friction_pow gc_pow;	/* its power table */
	struct friction_strb gc_strb;	/* the Stribeck term's table */
	double	gc_stribeck_m_s;
	double	gc_stick_m_s;
	double	gc_grip_inf;
	double	gc_grip_time_s;
	double	gc_static_hold;		/* stuck threshold / F_brk, >= 1 */
	double	gc_fresh_hold;		/* a just-stuck contact's share of the excess over 1 */
	double	gc_age_s;		/* its ageing time to static_hold */
	double	gc_hold_min;		/* the lowest threshold / F_brk of any age */
	double	gc_fgrad;		/* interface levels' slope over the box */
	double	gc_entry_scale;	/* friction of the slices below gc_entry_i, x */
	int	gc_entry_i;		/* first slice past entry_m from the front wall */
	double	gc_box_m;		/* box length */
	double	gc_cut_n;		/* per segment */
	double	gc_cut_open_m;		/* crack opening length past puncture */
	double	gc_close0;		/* share of the dimple's shaft in contact at puncture */
	double	gc_close_s;		/* its closing time */
	double	gc_tip_hold;		/* share of the cutting load a held tip keeps */
	double	gc_indent_k;		/* per segment, N/m^2 */
	double	gc_puncture_n;		/* whole probe */
	double	gc_weak_inf;		/* friction left after long sliding */
	double	gc_weak_m;		/* its slid distance scale */
	double	gc_rest_inf;		/* resting interface levels, long rest */
	double	gc_rest_s;		/* their relaxation time at rest */
};

/*
 * One consistent state of the gel and probe at one instant.  The arrays
 * point into the same allocation as the struct; gel_state_copy() copies
 * the lot.  Quadrant arrays are [slice * MODEL_NSEG + seg].
 */
struct gel_state {
	double	 gs_p[MODEL_NSEG];	/* segment tip positions */
	double	 gs_crack_m;		/* deepest cut (0 before puncture) */
	double	 gs_punct_m;		/* the crack's depth at puncture, m */
	int	 gs_punctured;
	double	 gs_t_punct_s;		/* time since the puncture */
	int	 gs_nact;		/* slices whose quadrants have moved */
	double	 gs_force_n;		/* box reaction on the sensor */
	double	 gs_m_front;		/* front wall arm */
	double	 gs_ubox;		/* box travel off the sensor (<= 0) */
	double	 gs_tool_f[MODEL_NSEG];	/* tip force (cut, held or indent) on tissue */
	double	 gs_rest_s[MODEL_NSEG];	/* time each segment has rested */
	double	 gs_tip_n[MODEL_NSEG];	/* cutting load of a tip at the front (kept while held), N */
	double	 gs_tip_r[MODEL_NSEG];	/* e^(-t/tau), t the time it has been held there */
	double	 gs_e_act_j;		/* actuator work */
	double	 gs_e_diss_j;		/* dissipated */
	double	 gs_e_ind_j;		/* stored in the surface indentation */
	double	 gs_e_held_j;		/* work of the held tip loads on the gel */
	/* The radial (Y) state at each PIV location (model.c). */
	double	 gs_ydr[MODEL_PIV_AXIAL];	/* drained fraction */
	double	 gs_ysp[MODEL_PIV_AXIAL][MODEL_NSEG];	/* opened alone */
	double	*gs_b;			/* [n] bulk axial displacement */
	double	*gs_q;			/* [4n] near-field displacement */
	double	*gs_m_wall;		/* [n] Maxwell arm forces */
	double	*gs_m_axial;		/* [n] (n - 1 used) */
	double	*gs_m_rad;		/* [4n] */
	double	*gs_m_circ;		/* [4n] quadrant s to s + 1 */
	double	*gs_cf;			/* [4n] contact force on the tissue */
	double	*gs_cv;			/* [4n] contact slip velocity */
	double	*gs_age;		/* [4n] time stuck (s) */
	double	*gs_slip;		/* [4n] distance slid past (m) */
	int	*gs_cs;			/* [4n] enum gel_contact */
};

struct gel_state *gel_state_new(int nslice);
void	gel_state_free(struct gel_state *gs);
void	gel_state_reset(struct gel_state *gs, int nslice);
void	gel_state_copy(struct gel_state *dst, const struct gel_state *src,
	    int nslice);
double	gel_stored_j(const struct gel_const *gc, const struct gel_state *gs);

struct gel_work;
struct gel_work *gel_work_new(int nslice);
void	gel_work_free(struct gel_work *w);
void	gel_work_reset(struct gel_work *w, int nslice);

/*
 * One implicit step of dt from a to b with the segment tips moving
 * linearly to p_new.
 * @retval 0 done, -1 a non-finite state
 */
int	gel_step(const struct gel_const *gc, struct gel_work *w,
	    const struct gel_state *a, struct gel_state *b,
	    const double p_new[MODEL_NSEG], double dt_s);

/* Axial displacement of quadrant s's near field / the bulk at x_m. */
void	gel_sample_at(const struct gel_const *gc, const struct gel_state *gs,
	    double x_m, double q_out[MODEL_NSEG], double *b_out);

#endif /* MODEL_INT_H */
