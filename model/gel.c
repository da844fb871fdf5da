/*
 * gel.c -- the gel chain and its implicit step: axial slices of gelatin,
 * each a bulk node and four near-field nodes (one per probe quadrant),
 * joined by standard linear solid springs, held by the box, and dragged by
 * the probe segments through friction, cutting and, before puncture, the
 * indentation of the surface.
 *
 * Owns struct gel_state (one instant) and struct gel_work (scratch).
 * Borrows struct gel_const (per-sample constants, from model.c).
 *
 * Design notes.
 * (1) Quasi-static: the gel's inertia is neglected (speeds of mm/s, a
 *     gel of grams: inertial forces are ~1e-6 of the elastic ones).  Each
 *     step solves equilibrium at the step's end (implicit Euler for the
 *     friction velocity, exact exponential integration of every Maxwell
 *     arm), so no explicit stability limit applies however stiff the stuck
 *     contacts are.
 * (2) Contacts are true stick/slip elements decided by an active set: a
 *     stuck node moves with its segment (a constraint); a sliding node
 *     feels the sliding force, linearised about the last iterate (Newton;
 *     a falling Stribeck branch contributes no negative stiffness).  Stuck
 *     nodes whose holding force exceeds the grip slip; sliding nodes whose
 *     velocity falls into the stick band (or reverses) stick.  A node that
 *     flips twice in one step is frozen in its last state for that step.
 * (3) Only the bulk nodes couple axially, so the four near-field nodes of
 *     a slice are condensed onto its bulk node (a 4x4 solve), leaving one
 *     tridiagonal system along the axis: O(n) per iteration.
 * (4) Slices ahead of every tip that have never carried a load keep their
 *     near field equal to the bulk (gs_nact): their quadrant springs carry
 *     nothing and are skipped.
 * (5) The sensor force is the sum of the wall springs' forces: what the
 *     gel puts on its box.  In equilibrium it equals the net force of the
 *     segments on the gel.
 * (6) The box (side and front walls) rests on a frictionless bearing
 *     against the sensor: it can push it, never pull it.  When the walls'
 *     total force would be negative the box lifts off by gs_ubox (<= 0),
 *     found from a second right-hand side of the same tridiagonal system,
 *     so that the force is zero; the wall springs stretch by b - gs_ubox.
 * (7) A contact that begins within a step (its slice's edge passed by the
 *     segment's contact front) is dragged only by the segment's travel
 *     since it began, which is its length (gw_dpc), not by the whole
 *     step's: otherwise its first holding force against its threshold
 *     (both grow with its length) depends on where the step's end falls
 *     against the slice's edge, and a fresh contact near its threshold
 *     holds at one step and slips at another (model/README.md, Seventh
 *     pass).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model_int.h"

#define NS		MODEL_NSEG
#define GEL_MAXIT	16

struct gel_work {
	int	 gw_n;
	double	*gw_diag;	/* tridiagonal system along the axis */
	double	*gw_off;	/* [i] couples i and i + 1 */
	double	*gw_rhs;
	double	*gw_y;		/* [4n] q = y + z b */
	double	*gw_z;
	double	*gw_vhat;	/* [4n] slip velocity iterate */
	int	*gw_flips;	/* [4n] state changes this step */
	double	*gw_ext;	/* [4n] tip forces on the near field */
	double	*gw_len;	/* [4n] contact length */
	double	*gw_hs;		/* [4n] spring history forces on the node */
	double	*gw_hr;		/* [4n] radial arm history */
	double	*gw_qo;		/* [4n] near field at the step's start */
	double	*gw_dg0;	/* [n] fixed part of the diagonal */
	double	*gw_rh0_cut;	/* [n] cutting forces on the bulk */
	double	*gw_rh0;	/* [n] fixed part of the right-hand side */
	double	*gw_dgs;	/* [n] condensed near field: diagonal */
	double	*gw_rhs_s;	/* [n] condensed near field: right-hand side */
	int	*gw_dirty;	/* [n] slice must be condensed again */
	double	*gw_x2;		/* [n] response to a unit box travel */
	double	*gw_wk;		/* [4n] run-in factor of each contact, this step */
	/*
	 * [4n] the segment's travel (m) while in contact this step: dp, but
	 * for a contact that began within the step only what the segment
	 * travelled since (design note (7)).
	 */
	double	*gw_dpc;
	/*
	 * [4n] the sliding law at the velocity the active-set check last
	 * found (its force, slope and rate slope), for the next iteration's
	 * linearisation about the same velocity: one evaluation, not two.
	 * gw_fv is NAN when none is valid.
	 */
	double	*gw_fv, *gw_ff, *gw_fd, *gw_fdr;
	/* [4n] the run-in factor gw_rw at the slid distance gw_rs (NAN: none) */
	double	*gw_rs, *gw_rw;
};

struct gel_state *
gel_state_new(int n)
{
	struct gel_state	*gs;
	size_t			 nd = (size_t)n * (3 + 7 * NS), off = 0;
	double			*d;

	if ((gs = calloc(1, sizeof(*gs))) == NULL)
		return NULL;
	if ((d = calloc(nd, sizeof(double))) == NULL)
		goto fail;
	gs->gs_b = d + off;		off += (size_t)n;
	gs->gs_m_wall = d + off;	off += (size_t)n;
	gs->gs_m_axial = d + off;	off += (size_t)n;
	gs->gs_q = d + off;		off += (size_t)n * NS;
	gs->gs_m_rad = d + off;		off += (size_t)n * NS;
	gs->gs_m_circ = d + off;	off += (size_t)n * NS;
	gs->gs_cf = d + off;		off += (size_t)n * NS;
	gs->gs_cv = d + off;		off += (size_t)n * NS;
	gs->gs_age = d + off;		off += (size_t)n * NS;
	gs->gs_slip = d + off;
	if ((gs->gs_cs = calloc((size_t)n * NS, sizeof(int))) == NULL)
		goto fail;
	return gs;
fail:
	gel_state_free(gs);
	return NULL;
}

void
gel_state_free(struct gel_state *gs)
{
	if (gs == NULL)
		return;
	free(gs->gs_b);		/* the base of the double block */
	free(gs->gs_cs);
	free(gs);
}

void
gel_state_reset(struct gel_state *gs, int n)
{
	double	*d = gs->gs_b;
	int	*cs = gs->gs_cs;

	memset(d, 0, (size_t)n * (3 + 7 * NS) * sizeof(double));
	memset(cs, 0, (size_t)n * NS * sizeof(int));
	memset(gs->gs_p, 0, sizeof(gs->gs_p));
	memset(gs->gs_tool_f, 0, sizeof(gs->gs_tool_f));
	memset(gs->gs_rest_s, 0, sizeof(gs->gs_rest_s));
	memset(gs->gs_tip_n, 0, sizeof(gs->gs_tip_n));
	memset(gs->gs_tip_r, 0, sizeof(gs->gs_tip_r));
	gs->gs_crack_m = 0;
	gs->gs_punct_m = 0;
	gs->gs_punctured = 0;
	gs->gs_t_punct_s = 0;
	gs->gs_nact = 0;
	gs->gs_force_n = 0;
	gs->gs_m_front = 0;
	gs->gs_ubox = 0;
	gs->gs_e_act_j = gs->gs_e_diss_j = gs->gs_e_ind_j = 0;
	gs->gs_e_held_j = 0;
	memset(gs->gs_ydr, 0, sizeof(gs->gs_ydr));
	memset(gs->gs_ysp, 0, sizeof(gs->gs_ysp));
}

void
gel_state_copy(struct gel_state *dst, const struct gel_state *src, int n)
{
	size_t	na = (size_t)src->gs_nact * NS;

	memcpy(dst->gs_p, src->gs_p, sizeof(dst->gs_p));
	memcpy(dst->gs_tool_f, src->gs_tool_f, sizeof(dst->gs_tool_f));
	memcpy(dst->gs_rest_s, src->gs_rest_s, sizeof(dst->gs_rest_s));
	memcpy(dst->gs_tip_n, src->gs_tip_n, sizeof(dst->gs_tip_n));
	memcpy(dst->gs_tip_r, src->gs_tip_r, sizeof(dst->gs_tip_r));
	dst->gs_crack_m = src->gs_crack_m;
	dst->gs_punct_m = src->gs_punct_m;
	dst->gs_punctured = src->gs_punctured;
	dst->gs_t_punct_s = src->gs_t_punct_s;
	dst->gs_nact = src->gs_nact;
	dst->gs_force_n = src->gs_force_n;
	dst->gs_m_front = src->gs_m_front;
	dst->gs_ubox = src->gs_ubox;
	dst->gs_e_act_j = src->gs_e_act_j;
	dst->gs_e_diss_j = src->gs_e_diss_j;
	dst->gs_e_ind_j = src->gs_e_ind_j;
	dst->gs_e_held_j = src->gs_e_held_j;
	memcpy(dst->gs_ydr, src->gs_ydr, sizeof(dst->gs_ydr));
	memcpy(dst->gs_ysp, src->gs_ysp, sizeof(dst->gs_ysp));
	memcpy(dst->gs_b, src->gs_b, (size_t)n * sizeof(double));
	memcpy(dst->gs_m_wall, src->gs_m_wall, (size_t)n * sizeof(double));
	memcpy(dst->gs_m_axial, src->gs_m_axial, (size_t)n * sizeof(double));
	/* Beyond gs_nact the quadrant arrays are untouched zeros / bulk. */
	memcpy(dst->gs_q, src->gs_q, (size_t)n * NS * sizeof(double));
	memcpy(dst->gs_m_rad, src->gs_m_rad, na * sizeof(double));
	memcpy(dst->gs_m_circ, src->gs_m_circ, na * sizeof(double));
	memcpy(dst->gs_cf, src->gs_cf, na * sizeof(double));
	memcpy(dst->gs_cv, src->gs_cv, na * sizeof(double));
	memcpy(dst->gs_age, src->gs_age, na * sizeof(double));
	memcpy(dst->gs_slip, src->gs_slip, na * sizeof(double));
	memcpy(dst->gs_cs, src->gs_cs, na * sizeof(int));
}

struct gel_work *
gel_work_new(int n)
{
	struct gel_work	*w;
	double		*d;

	if ((w = calloc(1, sizeof(*w))) == NULL)
		return NULL;
	w->gw_n = n;
	if ((d = calloc((size_t)n * (8 + 8 * NS), sizeof(double))) == NULL)
		goto fail;
	w->gw_diag = d;
	w->gw_off = d + n;
	w->gw_rhs = d + 2 * n;
	w->gw_y = d + 3 * n;
	w->gw_z = d + 3 * n + NS * n;
	w->gw_vhat = d + 3 * n + 2 * NS * n;
	w->gw_ext = d + 3 * n + 3 * NS * n;
	w->gw_len = d + 3 * n + 4 * NS * n;
	w->gw_hs = d + 3 * n + 5 * NS * n;
	w->gw_hr = d + 3 * n + 6 * NS * n;
	w->gw_qo = d + 3 * n + 7 * NS * n;
	w->gw_dg0 = d + 3 * n + 8 * NS * n;
	w->gw_rh0 = d + 4 * n + 8 * NS * n;
	w->gw_dgs = d + 5 * n + 8 * NS * n;
	w->gw_rhs_s = d + 6 * n + 8 * NS * n;
	w->gw_rh0_cut = d + 7 * n + 8 * NS * n;
	if ((w->gw_dirty = calloc((size_t)n, sizeof(int))) == NULL)
		goto fail;
	if ((w->gw_x2 = calloc((size_t)n, sizeof(double))) == NULL ||
	    (w->gw_wk = calloc((size_t)n * NS, sizeof(double))) == NULL ||
	    (w->gw_dpc = calloc((size_t)n * NS, sizeof(double))) == NULL ||
	    (w->gw_fv = calloc((size_t)n * NS * 6, sizeof(double))) == NULL)
		goto fail;
	w->gw_ff = w->gw_fv + (size_t)n * NS;
	w->gw_fd = w->gw_fv + 2 * (size_t)n * NS;
	w->gw_fdr = w->gw_fv + 3 * (size_t)n * NS;
	w->gw_rs = w->gw_fv + 4 * (size_t)n * NS;
	w->gw_rw = w->gw_fv + 5 * (size_t)n * NS;
	gel_work_reset(w, n);
	if ((w->gw_flips = calloc((size_t)n * NS, sizeof(int))) == NULL)
		goto fail;
	return w;
fail:
	gel_work_free(w);
	return NULL;
}

void
gel_work_free(struct gel_work *w)
{
	if (w == NULL)
		return;
	free(w->gw_diag);
	free(w->gw_flips);
	free(w->gw_dirty);
	free(w->gw_x2);
	free(w->gw_wk);
	free(w->gw_dpc);
	free(w->gw_fv);
	free(w);
}

/* A new sample: no contact's run-in factor is known. */
void
gel_work_reset(struct gel_work *w, int n)
{
	size_t	i;

	for (i = 0; i < (size_t)n * NS; i++)
		w->gw_rs[i] = NAN;
}

/* Length of [a0, a1] inside [b0, b1]. */
static double
gel_overlap(double a0, double a1, double b0, double b1)
{
	double	lo = a0 > b0 ? a0 : b0, hi = a1 < b1 ? a1 : b1;

	return hi > lo ? hi - lo : 0;
}

/*
 * The run-in factor of a contact the segment has slid past for slip_m:
 * its interface levels fall towards weak_inf of themselves over weak_m.
 */
static double
gel_runin(const struct gel_const *gc, double slip_m)
{
	if (gc->gc_weak_inf >= 1)
		return 1;
	return gc->gc_weak_inf + (1 - gc->gc_weak_inf) *
	    exp(-slip_m / gc->gc_weak_m);
}

/*
 * The sample's interface levels along the box at slice i: a gelatin block
 * sets from its walls and surface inwards, so its surface properties drift
 * along the insertion axis; a slope drawn per sample (gc_fgrad over the
 * box's length, mean 1 at its middle) varies the entry's friction against
 * the deep end's: the work (which weighs the entry's friction longest)
 * against the peak (the whole length's).
 */
static double
gel_fgrad(const struct gel_const *gc, int i)
{
	if (gc->gc_fgrad == 0)
		return 1;
	return 1 + gc->gc_fgrad * ((i + 0.5) * gc->gc_h_m / gc->gc_box_m -
	    0.5);
}

/*
 * The interface factor of a resting segment whose neighbours have slid
 * for rest_s since it stopped: its levels relax towards rest_inf of
 * themselves over gc_rest_s (the gel the moving segments drag past a held
 * interface pulls its adsorbed chains off); back to 1 as soon as the
 * segment moves.  Nothing moving (the hold), nothing changes.
 */
static double
gel_rest(const struct gel_const *gc, double rest_s)
{
	if (gc->gc_rest_inf >= 1 || rest_s <= 0)
		return 1;
	return gc->gc_rest_inf + (1 - gc->gc_rest_inf) *
	    exp(-rest_s / gc->gc_rest_s);
}

/*
 * The crack's width integrated over the tip's advance to x_m, in units of
 * the full width times m: the surface breaks at the cone's apex (depth
 * punct_m) and the crack opens to the probe's full width over the next
 * gc_cut_open_m of advance, so the cutting force (toughness x width) takes
 * over from the indentation's gradually, not as a step (0: at once).
 */
static double
gel_crack_width(const struct gel_const *gc, double punct_m, double x_m)
{
	double	d = x_m - punct_m, l = gc->gc_cut_open_m;

	if (l <= 0)
		return x_m;
	if (d <= 0)
		return 0;
	return d < l ? 0.5 * d * d / l : d - 0.5 * l;
}

/* The crack's width at the tip's depth x_m, a share of the full width. */
static double
gel_crack_share(const struct gel_const *gc, double punct_m, double x_m)
{
	double	d = x_m - punct_m, l = gc->gc_cut_open_m;

	if (l <= 0)
		return 1;
	if (d <= 0)
		return 0;
	return d < l ? d / l : 1;
}

/* The parts of the law every contact shares (set once per step). */
static void
gel_law_init(const struct gel_const *gc, struct friction_law *fl)
{
	fl->fl_stribeck_m_s = gc->gc_stribeck_m_s;
	fl->fl_stick_m_s = gc->gc_stick_m_s;
	fl->fl_rate_exp = gc->gc_rate_exp;
	fl->fl_pow = &gc->gc_pow;
	fl->fl_strb = &gc->gc_strb;
}

/* The breakaway level for contact length len and run-in factor wk. */
static inline double
gel_law_brk(const struct gel_const *gc, double len, double wk)
{
	return gc->gc_breakaway_pa * (len * gc->gc_perim_m) * wk;
}

/*
 * The levels for contact length len and run-in factor wk, into a law
 * whose shared parts gel_law_init() has set.
 */
static void
gel_law(const struct gel_const *gc, double len, double wk,
    struct friction_law *fl)
{
	double	area = len * gc->gc_perim_m;

	fl->fl_coulomb_n = gc->gc_coulomb_pa * area * wk;
	fl->fl_breakaway_n = gc->gc_breakaway_pa * area * wk;
	fl->fl_viscous_n_s_m = gc->gc_viscous_pa_s_m * area;
}

/*
 * A stuck contact's threshold over F_brk at age_s stuck: static_hold,
 * less while it is young (static friction ageing: a contact that has just
 * stuck holds fresh_hold of the excess over the sliding law's start F_brk,
 * growing to all of it over age_s; never below F_brk), times the grip's
 * decay at rest.
 */
static double
gel_grip(const struct gel_const *gc, double age_s)
{
	double	hold = gc->gc_static_hold;

	if (gc->gc_fresh_hold < 1)
		hold -= (hold - 1) * (1 - gc->gc_fresh_hold) *
		    exp(-age_s / gc->gc_age_s);
	if (gc->gc_grip_time_s <= 0 || gc->gc_grip_inf >= 1)
		return hold;
	return hold * (gc->gc_grip_inf + (1.0 -
	    gc->gc_grip_inf) * exp(-age_s / gc->gc_grip_time_s));
}

/*
 * Solve a 4x4 symmetric positive definite system for two right-hand sides
 * in place (Cholesky without pivoting).
 */
static void
gel_solve4(double a[NS][NS], double r1[NS], double r2[NS])
{
	double	l[NS][NS], inv[NS];
	int	i, j, k;
	double	s;

	for (j = 0; j < NS; j++) {
		s = a[j][j];
		for (k = 0; k < j; k++)
			s -= l[j][k] * l[j][k];
		l[j][j] = sqrt(s);
		inv[j] = 1.0 / l[j][j];
		for (i = j + 1; i < NS; i++) {
			s = a[i][j];
			for (k = 0; k < j; k++)
				s -= l[i][k] * l[j][k];
			l[i][j] = s * inv[j];
		}
	}
	for (i = 0; i < NS; i++) {
		for (k = 0; k < i; k++) {
			r1[i] -= l[i][k] * r1[k];
			r2[i] -= l[i][k] * r2[k];
		}
		r1[i] *= inv[i];
		r2[i] *= inv[i];
	}
	for (i = NS - 1; i >= 0; i--) {
		for (k = i + 1; k < NS; k++) {
			r1[i] -= l[k][i] * r1[k];
			r2[i] -= l[k][i] * r2[k];
		}
		r1[i] *= inv[i];
		r2[i] *= inv[i];
	}
}

/*
 * gel_solve4() when only one or two nodes (idx[0..m-1], m = 1 or 2) are
 * free, the others stuck: the stuck nodes' rows and columns are the
 * identity's, so every term they add to the factorisation is an exact
 * zero and they keep their right-hand sides; the free nodes' figures are
 * gel_solve4()'s, the same operations in the same order without the zero
 * terms.
 */
static void
gel_solve_free(double a[NS][NS], double r1[NS], double r2[NS],
    const int idx[NS], int m)
{
	int	p = idx[0], q;
	double	l00, inv0, l10, l11, inv1;

	l00 = sqrt(a[p][p]);
	inv0 = 1.0 / l00;
	if (m == 1) {
		r1[p] *= inv0;
		r2[p] *= inv0;
		r1[p] *= inv0;
		r2[p] *= inv0;
		return;
	}
	q = idx[1];
	l10 = a[q][p] * inv0;
	l11 = sqrt(a[q][q] - l10 * l10);
	inv1 = 1.0 / l11;
	r1[p] *= inv0;
	r2[p] *= inv0;
	r1[q] -= l10 * r1[p];
	r2[q] -= l10 * r2[p];
	r1[q] *= inv1;
	r2[q] *= inv1;
	r1[q] *= inv1;
	r2[q] *= inv1;
	r1[p] -= l10 * r1[q];
	r2[p] -= l10 * r2[q];
	r1[p] *= inv0;
	r2[p] *= inv0;
}

/*
 * Contact force on the tissue of a sliding node, linearised about the
 * iterate vh: F ~ c0 - c1 q, returned as (c0, c1).
 */
static void
gel_slip_lin(const struct friction_law *fl, const struct gel_work *w,
    size_t ix, int cs, double vh, double dp, double q_old, double dt,
    double *c0, double *c1)
{
	double	sg = cs == GEL_C_SLIP_POS ? 1.0 : -1.0, d, f, dr;

	if (w->gw_fv[ix] == vh) {	/* the check's evaluation */
		f = w->gw_ff[ix];
		d = w->gw_fd[ix];
		dr = w->gw_fdr[ix];
		vh = sg * vh < fl->fl_stick_m_s ? sg * fl->fl_stick_m_s : vh;
	} else {
		if (sg * vh < fl->fl_stick_m_s)
			vh = sg * fl->fl_stick_m_s;
		friction_slip_both(fl, vh, &f, &d, &dr);
	}
	if (d < dr)
		d = dr;		/* no negative stiffness */
	/* v = (dp - (q - q_old)) / dt */
	*c1 = d / dt;
	*c0 = f - d * vh + d * (dp + q_old) / dt;
}

int
gel_step(const struct gel_const *gc, struct gel_work *w,
    const struct gel_state *a, struct gel_state *b,
    const double p_new[NS], double dt)
{
	struct kelvin_step	 ks;
	struct kelvin_spring	 spw, spf, spa, spr, spc;
	struct friction_law	 fl;
	const int		 n = gc->gc_nslice;
	const double		 h = gc->gc_h_m;
	double			 kw, kf, ka, kr, kc, dp[NS], tool[NS];
	double			 A[NS][NS], A0[NS][NS], r1[NS], r2[NS], c0, c1, x, len;
	double			 hr[NS], hc[NS], v, req, fsum, e_in, ed;
	double			 hw, hsum = 0, fb, ub, lraw, close;
	int			 i, s, j, it, nact, changed, cs, imax, nstuck;
	int			 tslice[NS], ifree[NS], nfree;
	double			 twt[NS], rf[NS], reach[NS];
	int			 nmove;
	size_t			 ix;

	gel_state_copy(b, a, n);
	gel_law_init(gc, &fl);
	kelvin_step_init(&ks, gc->gc_g_inf, gc->gc_tau_s, dt);
	kw = kelvin_k_eff(&ks, gc->gc_k_wall);
	kf = kelvin_k_eff(&ks, gc->gc_k_front);
	ka = kelvin_k_eff(&ks, gc->gc_k_axial);
	kr = kelvin_k_eff(&ks, gc->gc_k_radial);
	kc = kelvin_k_eff(&ks, gc->gc_k_circ);
	kelvin_spring_init(&ks, gc->gc_k_wall, &spw);
	kelvin_spring_init(&ks, gc->gc_k_front, &spf);
	kelvin_spring_init(&ks, gc->gc_k_axial, &spa);
	kelvin_spring_init(&ks, gc->gc_k_radial, &spr);
	kelvin_spring_init(&ks, gc->gc_k_circ, &spc);
	nmove = 0;
	for (s = 0; s < NS; s++) {
		b->gs_p[s] = p_new[s];
		dp[s] = p_new[s] - a->gs_p[s];
		nmove += dp[s] != 0;
	}
	for (s = 0; s < NS; s++) {
		b->gs_rest_s[s] = dp[s] != 0 ? 0 : a->gs_rest_s[s] +
		    (nmove > 0 ? dt : 0);
		rf[s] = gel_rest(gc, b->gs_rest_s[s]);
	}

	/*
	 * Tip forces, fixed over the step.  Before puncture each quarter tip
	 * indents the surface (F = k d^2 on slice 0's near field); the
	 * surface breaks when the four together reach the puncture force.
	 * After it, a tip advancing past the deepest cut pays the cutting
	 * force on the tissue ahead of it, for the part of the step it cuts.
	 * A tip that stops at the crack front keeps pressing the tissue it
	 * had loaded to the fracture load: tip_hold of that load, relaxing
	 * as the gel does (g_inf + (1 - g_inf) e^(-t/tau) with its time t
	 * held, the exponential carried from step to step), until it moves
	 * back or cuts on.  The load is held as a force, not a spring, so
	 * the work it does on the gel the others drag comes from no
	 * modelled store: it has a book of its own (gs_e_held_j; some 10 uJ
	 * in a trial of the paper's plans).
	 */
	memset(w->gw_ext, 0, (size_t)n * NS * sizeof(double));
	memset(w->gw_rh0_cut, 0, (size_t)n * sizeof(double));
	for (s = 0; s < NS; s++)
		tslice[s] = -1;
	nact = a->gs_nact;
	if (!a->gs_punctured) {
		fsum = 0;
		for (s = 0; s < NS; s++) {
			x = p_new[s] - a->gs_q[s];
			tool[s] = x > 0 ? gc->gc_indent_k * x * x : 0;
			fsum += tool[s];
		}
		if (fsum >= gc->gc_puncture_n) {
			b->gs_punctured = 1;
			b->gs_crack_m = 0;
			for (s = 0; s < NS; s++)
				if (p_new[s] > b->gs_crack_m)
					b->gs_crack_m = p_new[s];
			b->gs_punct_m = b->gs_crack_m;
			/* The indentation's energy goes into the fracture. */
			b->gs_e_diss_j += a->gs_e_ind_j;
			b->gs_e_ind_j = 0;
			for (s = 0; s < NS; s++)
				tool[s] = 0;
		} else {
			for (s = 0; s < NS; s++)
				w->gw_ext[s] = tool[s];
			if (nact < 1)
				nact = 1;
		}
	} else {
		for (s = 0; s < NS; s++) {
			tool[s] = 0;
			b->gs_tip_n[s] = 0;
			b->gs_tip_r[s] = 1;
			if (dp[s] > 0 && p_new[s] > a->gs_crack_m) {
				x = a->gs_p[s] > a->gs_crack_m ? a->gs_p[s] :
				    a->gs_crack_m;
				tool[s] = gc->gc_cut_n * (gel_crack_width(gc,
				    a->gs_punct_m, p_new[s]) -
				    gel_crack_width(gc, a->gs_punct_m, x)) /
				    dp[s];
				b->gs_tip_n[s] = gc->gc_cut_n *
				    gel_crack_share(gc, a->gs_punct_m,
				    p_new[s]);
			} else if (gc->gc_tip_hold > 0 && dp[s] == 0 &&
			    a->gs_tip_n[s] > 0 && p_new[s] >= a->gs_crack_m) {
				b->gs_tip_n[s] = a->gs_tip_n[s];
				b->gs_tip_r[s] = a->gs_tip_r[s] * ks.ks_e;
				tool[s] = gc->gc_tip_hold * a->gs_tip_n[s] *
				    (gc->gc_g_inf + (1 - gc->gc_g_inf) *
				    b->gs_tip_r[s]);
			} else
				continue;
			/*
			 * The crack opens the tissue ahead of the tip across
			 * the probe's whole section: the cutting force loads
			 * the bulk there, not one quadrant's near field,
			 * shared between the two slices whose centres bracket
			 * the tip, so the load moves smoothly with it.
			 */
			x = p_new[s] / h - 0.5;
			if (x < 0)
				x = 0;
			if (x > n - 1.000001)
				x = n - 1.000001;
			i = (int)x;
			tslice[s] = i;
			twt[s] = x - i;
			w->gw_rh0_cut[i] += tool[s] * (1 - twt[s]);
			w->gw_rh0_cut[i + 1] += tool[s] * twt[s];
			if (p_new[s] > b->gs_crack_m)
				b->gs_crack_m = p_new[s];
		}
	}

	/*
	 * Contact lengths; new contacts start stuck, dragged only by the
	 * segment's travel since they began (the contact front moves with
	 * the segment: at most their length).  In front of the puncture
	 * depth (the dimple the indentation pressed in) the torn surface
	 * closes onto the shaft over time: only the share close of it is in
	 * contact, close0 at puncture rising towards all of it.
	 */
	b->gs_t_punct_s = a->gs_punctured ? a->gs_t_punct_s + dt : 0;
	close = 1;
	if (gc->gc_close0 < 1 && b->gs_punctured)
		close = 1 - (1 - gc->gc_close0) *
		    exp(-b->gs_t_punct_s / gc->gc_close_s);
	for (s = 0; s < NS; s++) {	/* how far each segment's contact reaches */
		reach[s] = p_new[s] - 0.5 * gc->gc_tip_m;
		if (reach[s] > b->gs_crack_m)
			reach[s] = b->gs_crack_m;
	}
	for (i = 0; i < n; i++) {
		for (s = 0; s < NS; s++) {
			ix = (size_t)i * NS + s;
			len = 0;
			if (b->gs_punctured)
				len = gel_overlap(i * h, (i + 1) * h, 0,
				    reach[s]);
			w->gw_dpc[ix] = dp[s];
			lraw = len;
			if (close < 1 && len > 0 && i * h < b->gs_punct_m)
				len -= (1 - close) * gel_overlap(i * h,
				    (i + 1) * h, 0, reach[s] < b->gs_punct_m ?
				    reach[s] : b->gs_punct_m);
			/*
			 * The layer by the front wall: all its friction
			 * (levels, rate term, stuck threshold) x the
			 * sample's entry_scale, as if its area were.
			 */
			if (i < gc->gc_entry_i)
				len *= gc->gc_entry_scale;
			w->gw_len[ix] = len;
			if (len <= 0) {
				if (i < nact)
					b->gs_cs[ix] = GEL_C_NONE;
				continue;
			}
			if (i + 1 > nact) {
				/* First load here: the near field is the bulk. */
				for (j = nact; j <= i; j++) {
					int	t;
					for (t = 0; t < NS; t++) {
						size_t	jx = (size_t)j * NS + t;
						b->gs_q[jx] = a->gs_b[j];
						b->gs_cs[jx] = GEL_C_NONE;
						b->gs_m_rad[jx] = 0;
						b->gs_m_circ[jx] = 0;
						b->gs_cf[jx] = 0;
						b->gs_cv[jx] = 0;
						b->gs_age[jx] = 0;
						b->gs_slip[jx] = 0;
					}
				}
				nact = i + 1;
			}
			if (b->gs_cs[ix] == GEL_C_NONE) {
				b->gs_cs[ix] = GEL_C_STICK;
				b->gs_age[ix] = 0;
				b->gs_cf[ix] = 0;
				if (dp[s] > lraw)
					w->gw_dpc[ix] = lraw;
			}
		}
	}
	if (nact > a->gs_nact) {
		for (i = a->gs_nact; i < nact; i++)
			for (s = 0; s < NS; s++) {
				ix = (size_t)i * NS + s;
				if (w->gw_len[ix] > 0)
					continue;
				b->gs_q[ix] = a->gs_b[i];
				b->gs_cs[ix] = GEL_C_NONE;
				b->gs_m_rad[ix] = b->gs_m_circ[ix] = 0;
				b->gs_cf[ix] = b->gs_cv[ix] = b->gs_age[ix] = 0;
				b->gs_slip[ix] = 0;
			}
	}
	b->gs_nact = nact;
	/* The old state's view of newly active quadrants: q = b. */
	for (i = 0; i < nact; i++)
		for (s = 0; s < NS; s++) {
			ix = (size_t)i * NS + s;
			w->gw_vhat[ix] = b->gs_cv[ix];
			w->gw_fv[ix] = NAN;
			w->gw_flips[ix] = 0;
			if (!(w->gw_rs[ix] == b->gs_slip[ix])) {
				/* Slid since: the run-in moved on. */
				w->gw_rs[ix] = b->gs_slip[ix];
				w->gw_rw[ix] = gel_runin(gc, b->gs_slip[ix]) *
				    gel_fgrad(gc, i);
			}
			w->gw_wk[ix] = w->gw_rw[ix] * rf[s];
		}

	/*
	 * The parts of the system fixed over the step: the old state's
	 * displacements and every arm's history force.
	 */
	for (i = 0; i < n; i++) {
		double	dg = kw, rh;

		hw = kelvin_spring_hist(&spw, a->gs_m_wall[i],
		    a->gs_b[i] - a->gs_ubox);
		hsum += hw;
		rh = -hw;
		if (i == 0) {
			dg += kf;
			hw = kelvin_spring_hist(&spf, a->gs_m_front,
			    a->gs_b[0] - a->gs_ubox);
			hsum += hw;
			rh -= hw;
		}
		if (i + 1 < n) {
			dg += ka;
			rh += kelvin_spring_hist(&spa, a->gs_m_axial[i],
			    a->gs_b[i + 1] - a->gs_b[i]);
		}
		if (i > 0) {
			dg += ka;
			rh -= kelvin_spring_hist(&spa, a->gs_m_axial[i - 1],
			    a->gs_b[i] - a->gs_b[i - 1]);
		}
		w->gw_dg0[i] = dg;
		w->gw_rh0[i] = rh + w->gw_rh0_cut[i];
		w->gw_dirty[i] = 1;
		if (i >= nact)
			continue;
		for (s = 0; s < NS; s++) {
			ix = (size_t)i * NS + s;
			w->gw_qo[ix] = i < a->gs_nact ? a->gs_q[ix] : a->gs_b[i];
		}
		for (s = 0; s < NS; s++) {
			ix = (size_t)i * NS + s;
			hr[s] = kelvin_spring_hist(&spr, b->gs_m_rad[ix],
			    w->gw_qo[ix] - a->gs_b[i]);
			hc[s] = kelvin_spring_hist(&spc, b->gs_m_circ[ix],
			    w->gw_qo[ix] - w->gw_qo[(size_t)i * NS +
			    (s + 1) % NS]);
		}
		for (s = 0; s < NS; s++) {
			ix = (size_t)i * NS + s;
			w->gw_hr[ix] = hr[s];
			w->gw_hs[ix] = hr[s] + hc[s] - hc[(s + NS - 1) % NS];
		}
	}

	/* A slice's near-field springs, before its contacts' terms. */
	memset(A0, 0, sizeof(A0));
	for (s = 0; s < NS; s++) {
		A0[s][s] = kr + 2 * kc;
		A0[s][(s + 1) % NS] = -kc;
		A0[s][(s + NS - 1) % NS] = -kc;
	}
	for (it = 0; it < GEL_MAXIT; it++) {
		/* Build the axial tridiagonal system. */
		for (i = 0; i < n; i++) {
			double	dg = w->gw_dg0[i], rh = w->gw_rh0[i];
			int	slip = 0;

			if (i + 1 < n)
				w->gw_off[i] = -ka;
			if (i >= nact) {
				w->gw_diag[i] = dg;
				w->gw_rhs[i] = rh;
				continue;
			}
			if (!w->gw_dirty[i]) {
				/* Nothing here changed: the same condensation. */
				w->gw_diag[i] = dg + w->gw_dgs[i];
				w->gw_rhs[i] = rh + w->gw_rhs_s[i];
				continue;
			}
			memcpy(A, A0, sizeof(A));
			for (s = 0; s < NS; s++) {
				ix = (size_t)i * NS + s;
				cs = b->gs_cs[ix];
				r1[s] = -w->gw_hs[ix] + w->gw_ext[ix];
				r2[s] = kr;
				if (cs == GEL_C_SLIP_POS || cs == GEL_C_SLIP_NEG) {
					gel_law(gc, w->gw_len[ix], w->gw_wk[ix], &fl);
					gel_slip_lin(&fl, w, ix, cs,
					    w->gw_vhat[ix], w->gw_dpc[ix], w->gw_qo[ix],
					    dt, &c0, &c1);
					A[s][s] += c1;
					r1[s] += c0;
					slip = 1;
				}
			}
			/* Stuck nodes: known displacement. */
			nstuck = 0;
			nfree = 0;
			for (s = 0; s < NS; s++) {
				double	qs;

				ix = (size_t)i * NS + s;
				if (b->gs_cs[ix] != GEL_C_STICK) {
					ifree[nfree++] = s;
					continue;
				}
				nstuck++;
				qs = w->gw_qo[ix] + w->gw_dpc[ix];
				for (j = 0; j < NS; j++) {
					if (j == s || A[j][s] == 0)
						continue;
					r1[j] -= A[j][s] * qs;
					A[j][s] = A[s][j] = 0;
				}
				A[s][s] = 1;
				r1[s] = qs;
				r2[s] = 0;
			}
			if (nfree > 2)
				gel_solve4(A, r1, r2);
			else if (nfree > 0)
				gel_solve_free(A, r1, r2, ifree, nfree);
			{
				double	ds = 0, rs = 0;

				for (s = 0; s < NS; s++) {
					ix = (size_t)i * NS + s;
					w->gw_y[ix] = r1[s];
					w->gw_z[ix] = r2[s];
					ds += kr - kr * r2[s];
					rs += w->gw_hr[ix] + kr * r1[s];
				}
				w->gw_dgs[i] = ds;
				w->gw_rhs_s[i] = rs;
				w->gw_diag[i] = dg + ds;
				w->gw_rhs[i] = rh + rs;
			}
			w->gw_dirty[i] = slip;
		}
		/* Thomas algorithm (symmetric, diagonally dominant). */
		w->gw_x2[0] = kw + kf;
		for (i = 1; i < n; i++) {
			double	f = w->gw_off[i - 1] / w->gw_diag[i - 1];

			w->gw_diag[i] -= f * w->gw_off[i - 1];
			w->gw_rhs[i] -= f * w->gw_rhs[i - 1];
			w->gw_x2[i] = kw - f * w->gw_x2[i - 1];
		}
		b->gs_b[n - 1] = w->gw_rhs[n - 1] / w->gw_diag[n - 1];
		w->gw_x2[n - 1] /= w->gw_diag[n - 1];
		for (i = n - 2; i >= 0; i--) {
			b->gs_b[i] = (w->gw_rhs[i] - w->gw_off[i] *
			    b->gs_b[i + 1]) / w->gw_diag[i];
			w->gw_x2[i] = (w->gw_x2[i] - w->gw_off[i] *
			    w->gw_x2[i + 1]) / w->gw_diag[i];
		}
		/*
		 * The box rests on a frictionless bearing against the sensor:
		 * it can push the sensor, never pull it.  Where the gel would
		 * pull it (during retraction), it lifts off: its travel ub
		 * (<= 0) makes the walls' total force zero.  The gel's answer
		 * is linear in ub: b = b(0) + ub x2.
		 */
		fb = hsum + kf * b->gs_b[0];
		for (i = 0; i < n; i++)
			fb += kw * b->gs_b[i];
		ub = 0;
		if (fb < 0) {
			double	c = kf + n * kw, cx = kf * w->gw_x2[0];

			for (i = 0; i < n; i++)
				cx += kw * w->gw_x2[i];
			if (c - cx > 0)
				ub = fb / (c - cx);
			for (i = 0; i < n; i++)
				b->gs_b[i] += ub * w->gw_x2[i];
		}
		b->gs_ubox = ub;
		for (i = 0; i < nact; i++)
			for (s = 0; s < NS; s++) {
				ix = (size_t)i * NS + s;
				b->gs_q[ix] = w->gw_y[ix] + w->gw_z[ix] *
				    b->gs_b[i];
			}

		/* Check the active set. */
		changed = 0;
		for (i = 0; i < nact; i++) {
			for (s = 0; s < NS; s++) {
				double	qo, q, qp, qm;

				ix = (size_t)i * NS + s;
				cs = b->gs_cs[ix];
				if (cs == GEL_C_NONE)
					continue;
				qo = w->gw_qo[ix];
				q = b->gs_q[ix];
				v = (w->gw_dpc[ix] - (q - qo)) / dt;
				if (cs == GEL_C_STICK) {
					/* Only the breakaway level matters here. */
					fl.fl_breakaway_n = gel_law_brk(gc,
					    w->gw_len[ix], w->gw_wk[ix]);
					qp = b->gs_q[(size_t)i * NS + (s + 1) % NS];
					qm = b->gs_q[(size_t)i * NS +
					    (s + NS - 1) % NS];
					/* Holding force: what the springs pull back. */
					req = kr * (q - b->gs_b[i]) + kc * (2 * q - qp -
					    qm) + w->gw_hs[ix] - w->gw_ext[ix];
					b->gs_cf[ix] = req;
					/* The grip's decay only matters near the limit. */
					if (w->gw_flips[ix] < 2 &&
					    fabs(req) > fl.fl_breakaway_n *
					    gc->gc_hold_min &&
					    !friction_holds(&fl, gel_grip(gc,
					    b->gs_age[ix]), req)) {
						b->gs_cs[ix] = req > 0 ?
						    GEL_C_SLIP_POS : GEL_C_SLIP_NEG;
						w->gw_vhat[ix] = req > 0 ?
						    fl.fl_stick_m_s : -fl.fl_stick_m_s;
						w->gw_fv[ix] = NAN;
						w->gw_flips[ix]++;
						w->gw_dirty[i] = 1;
						changed = 1;
					}
					continue;
				}
				gel_law(gc, w->gw_len[ix], w->gw_wk[ix], &fl);
				x = cs == GEL_C_SLIP_POS ? v : -v;
				if (x < fl.fl_stick_m_s && w->gw_flips[ix] < 2) {
					b->gs_cs[ix] = GEL_C_STICK;
					w->gw_fv[ix] = NAN;
					w->gw_flips[ix]++;
					w->gw_dirty[i] = 1;
					changed = 1;
					continue;
				}
				if (fabs(v - w->gw_vhat[ix]) >
				    1e-3 * fl.fl_stick_m_s + 1e-6 * fabs(v))
					changed = 1;
				w->gw_vhat[ix] = v;
				/* The law at v, at least the stick band's edge. */
				if (cs == GEL_C_SLIP_POS)
					x = v > fl.fl_stick_m_s ? v :
					    fl.fl_stick_m_s;
				else
					x = v < -fl.fl_stick_m_s ? v :
					    -fl.fl_stick_m_s;
				friction_slip_both(&fl, x, &b->gs_cf[ix],
				    &w->gw_fd[ix], &w->gw_fdr[ix]);
				w->gw_ff[ix] = b->gs_cf[ix];
				w->gw_fv[ix] = v;
			}
		}
		if (!changed)
			break;
	}

	/*
	 * Commit: the arms, the contact bookkeeping, the energy and the box
	 * force.  Actuator work and interface dissipation use the trapezoid
	 * rule over the step.
	 */
	e_in = 0;
	ed = 0;
	fsum = 0;
	for (i = 0; i < n; i++) {
		double	mo = a->gs_m_wall[i];

		b->gs_m_wall[i] = kelvin_spring_update(&spw, mo,
		    a->gs_b[i] - a->gs_ubox, b->gs_b[i] - b->gs_ubox);
		ed += kelvin_spring_dissipation(&spw, mo,
		    b->gs_m_wall[i]);
		fsum += kelvin_force(gc->gc_g_inf, gc->gc_k_wall,
		    b->gs_m_wall[i], b->gs_b[i] - b->gs_ubox);
		if (i + 1 < n) {
			mo = a->gs_m_axial[i];
			b->gs_m_axial[i] = kelvin_spring_update(&spa, mo,
			    a->gs_b[i + 1] - a->gs_b[i],
			    b->gs_b[i + 1] - b->gs_b[i]);
			ed += kelvin_spring_dissipation(&spa, mo,
			    b->gs_m_axial[i]);
		}
	}
	{
		double	mo = a->gs_m_front;

		b->gs_m_front = kelvin_spring_update(&spf, mo,
		    a->gs_b[0] - a->gs_ubox, b->gs_b[0] - b->gs_ubox);
		ed += kelvin_spring_dissipation(&spf, mo,
		    b->gs_m_front);
		fsum += kelvin_force(gc->gc_g_inf, gc->gc_k_front,
		    b->gs_m_front, b->gs_b[0] - b->gs_ubox);
	}
	imax = nact;
	for (i = 0; i < imax; i++) {
		for (s = 0; s < NS; s++) {
			double	qo, qo1, bo, mo, dq;
			size_t	ix1 = (size_t)i * NS + (s + 1) % NS;

			ix = (size_t)i * NS + s;
			bo = a->gs_b[i];
			qo = i < a->gs_nact ? a->gs_q[ix] : bo;
			qo1 = i < a->gs_nact ? a->gs_q[ix1] : bo;
			mo = b->gs_m_rad[ix];
			b->gs_m_rad[ix] = kelvin_spring_update(&spr, mo,
			    qo - bo, b->gs_q[ix] - b->gs_b[i]);
			ed += kelvin_spring_dissipation(&spr, mo,
			    b->gs_m_rad[ix]);
			mo = b->gs_m_circ[ix];
			b->gs_m_circ[ix] = kelvin_spring_update(&spc, mo,
			    qo - qo1, b->gs_q[ix] - b->gs_q[ix1]);
			ed += kelvin_spring_dissipation(&spc, mo,
			    b->gs_m_circ[ix]);

			cs = b->gs_cs[ix];
			dq = b->gs_q[ix] - qo;
			if (cs != GEL_C_NONE) {
				double	fo = (i < a->gs_nact &&
				    a->gs_cs[ix] != GEL_C_NONE) ?
				    a->gs_cf[ix] : 0;
				double	fm = 0.5 * (fo + b->gs_cf[ix]);
				double	dpc = w->gw_dpc[ix];

				e_in += fm * dpc;
				ed += fm * (dpc - dq);
				b->gs_cv[ix] = (dpc - dq) / dt;
				if (cs != GEL_C_STICK)
					b->gs_slip[ix] += fabs(dpc - dq);
				if (cs == GEL_C_STICK)
					b->gs_age[ix] += dt;
				else
					b->gs_age[ix] = 0;
			} else {
				b->gs_cf[ix] = 0;
				b->gs_cv[ix] = 0;
			}
			if (w->gw_ext[ix] != 0)	/* indentation: stored */
				e_in += 0.5 * (w->gw_ext[ix] +
				    a->gs_tool_f[s]) * dp[s];
		}
	}
	if (!b->gs_punctured) {
		/* Indentation energy: k d^3 / 3 per quarter tip. */
		double	ei = 0;

		for (s = 0; s < NS; s++) {
			x = p_new[s] - b->gs_q[s];
			if (x > 0)
				ei += gc->gc_indent_k * x * x * x / 3.0;
		}
		b->gs_e_ind_j = ei;
	}
	for (s = 0; s < NS; s++) {
		b->gs_tool_f[s] = tool[s];
		if (tslice[s] < 0)
			continue;
		/* The tissue's motion where the tip's load sits. */
		i = tslice[s];
		x = (1 - twt[s]) * (b->gs_b[i] - a->gs_b[i]) + twt[s] *
		    (b->gs_b[i + 1] - a->gs_b[i + 1]);
		if (dp[s] == 0) {
			/* A held tip: its load's work on the moving gel. */
			b->gs_e_held_j += tool[s] * x;
			continue;
		}
		/* Cutting: the work beyond the tissue's own motion is lost. */
		e_in += tool[s] * dp[s];
		ed += tool[s] * (dp[s] - x);
	}
	b->gs_e_act_j += e_in;
	b->gs_e_diss_j += ed;
	b->gs_force_n = fsum;
	if (!isfinite(fsum))
		return -1;
	return 0;
}

/* Stored elastic energy of every spring. */
double
gel_stored_j(const struct gel_const *gc, const struct gel_state *gs)
{
	const int	n = gc->gc_nslice;
	double		e = 0, g = gc->gc_g_inf;
	int		i, s;
	size_t		ix;

	for (i = 0; i < n; i++) {
		e += kelvin_energy(g, gc->gc_k_wall, gs->gs_m_wall[i],
		    gs->gs_b[i] - gs->gs_ubox);
		if (i + 1 < n)
			e += kelvin_energy(g, gc->gc_k_axial,
			    gs->gs_m_axial[i], gs->gs_b[i + 1] - gs->gs_b[i]);
	}
	e += kelvin_energy(g, gc->gc_k_front, gs->gs_m_front,
	    gs->gs_b[0] - gs->gs_ubox);
	for (i = 0; i < gs->gs_nact; i++)
		for (s = 0; s < NS; s++) {
			ix = (size_t)i * NS + s;
			e += kelvin_energy(g, gc->gc_k_radial,
			    gs->gs_m_rad[ix], gs->gs_q[ix] - gs->gs_b[i]);
			e += kelvin_energy(g, gc->gc_k_circ, gs->gs_m_circ[ix],
			    gs->gs_q[ix] - gs->gs_q[(size_t)i * NS +
			    (s + 1) % NS]);
		}
	return e + gs->gs_e_ind_j;
}

void
gel_sample_at(const struct gel_const *gc, const struct gel_state *gs,
    double x_m, double q_out[NS], double *b_out)
{
	const int	n = gc->gc_nslice;
	double		u = x_m / gc->gc_h_m - 0.5, f, qa, qb;
	int		i, s;

	if (u < 0)
		u = 0;
	if (u > n - 1)
		u = n - 1;
	i = (int)u;
	if (i >= n - 1)
		i = n - 2;
	f = u - i;
	*b_out = (1 - f) * gs->gs_b[i] + f * gs->gs_b[i + 1];
	for (s = 0; s < NS; s++) {
		qa = i < gs->gs_nact ? gs->gs_q[(size_t)i * NS + s] :
		    gs->gs_b[i];
		qb = i + 1 < gs->gs_nact ? gs->gs_q[(size_t)(i + 1) * NS + s] :
		    gs->gs_b[i + 1];
		q_out[s] = (1 - f) * qa + f * qb;
	}
}
