/*
 * model.c -- the simulator's public interface (model.h): samples, segment
 * commands, simulated time, the force sensor and the PIV grid, on top of
 * the gel chain of gel.c.
 *
 * Owns struct model: the parameters, the present sample's constants, two
 * gel states and the segment commands.  No I/O, no clock, no globals.
 *
 * Design notes.
 * (1) Segment kinematics are exact and analytic: a command is (start time,
 *     start position, target, speed), so model_segment() and the step ends
 *     never drift.  Internal steps end at every move's completion.
 * (2) Time is kept in two gel states: the base, at t_a, and the step ahead,
 *     at t_b > t_a, computed with the commands in force.  model_run()
 *     reads the sensor at every ms in (t_a, t_b] by linear interpolation
 *     between the two (the gel is quasi-static between steps, see
 *     model/README.md), so a 1 ms call costs an interpolation, not a step.
 * (3) A command (model_move, model_stop_all) first re-takes the step ahead
 *     from the base to the present instant with the old commands, so the
 *     gel's history is exactly what the commands were.
 * (4) The radial (Y) field has a state of its own in each gel state (the
 *     drained fraction and the part opened by a lone quarter tip, at each
 *     PIV location), advanced with every step (model_y_step()).
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "model_int.h"

#define NS	MODEL_NSEG

struct model_cmd {
	int64_t	mc_t0_ns;	/* when commanded */
	int64_t	mc_end_ns;	/* when it reaches the target */
	double	mc_pos0_m;	/* position when commanded */
	double	mc_target_m;
	double	mc_speed_m_s;
};

struct model {
	struct model_params	 m_p;
	uint64_t		 m_seed;
	struct model_sample	 m_sample;
	struct gel_const	 m_gc;
	struct gel_state	*m_st[2];	/* [m_cur] base, other ahead */
	struct gel_work		*m_work;
	int			 m_cur;
	int			 m_ahead;	/* the step ahead is valid */
	int			 m_failed;
	int64_t			 m_t_ns;	/* now */
	int64_t			 m_ta_ns;	/* base state's time */
	int64_t			 m_tb_ns;	/* step ahead's time */
	struct model_cmd	 m_cmd[NS];
	struct rng		 m_noise;	/* sensor error */
	/*
	 * The shear-lag profile's logarithms at each PIV row's radius (k = 0
	 * at the probe, 1, 2 outwards): log(r / a), log(R_n / a) inside the
	 * near field, log(R_w / r), log(R_w / R_n) outside; fixed by the
	 * parameters (model_piv_logs()).
	 */
	double			 m_piv_log[MODEL_PIV_ROWS / 2][4];
};

static double
model_cmd_pos(const struct model_cmd *c, int64_t t_ns)
{
	double	d = c->mc_target_m - c->mc_pos0_m, run;

	if (t_ns >= c->mc_end_ns)
		return c->mc_target_m;
	if (t_ns <= c->mc_t0_ns)
		return c->mc_pos0_m;
	run = c->mc_speed_m_s * (double)(t_ns - c->mc_t0_ns) * 1e-9;
	return c->mc_pos0_m + (d >= 0 ? run : -run);
}

static void
model_cmd_set(struct model_cmd *c, int64_t t_ns, double pos_m,
    double target_m, double speed_m_s)
{
	c->mc_t0_ns = t_ns;
	c->mc_pos0_m = pos_m;
	c->mc_target_m = target_m;
	c->mc_speed_m_s = speed_m_s;
	c->mc_end_ns = t_ns + llround(fabs(target_m - pos_m) / speed_m_s * 1e9);
}

/* Per-sample constants from the parameters and the sample's draws. */
static void
model_gel_const(struct model *m)
{
	const struct model_params	*p = &m->m_p;
	const struct model_sample	*sm = &m->m_sample;
	struct gel_const		*gc = &m->m_gc;
	double				 G = sm->ms_shear_modulus_pa, h, a;

	gc->gc_nslice = (int)ceil(p->mp_box_len_m / p->mp_slice_m - 1e-9);
	if (gc->gc_nslice < 2)
		gc->gc_nslice = 2;
	h = gc->gc_h_m = p->mp_box_len_m / gc->gc_nslice;
	a = gc->gc_radius_m = 0.5 * p->mp_probe_diam_m;
	gc->gc_tip_m = p->mp_tip_len_m;
	gc->gc_perim_m = M_PI * p->mp_probe_diam_m / NS;
	/* Shear lag: coaxial cylinders, 2 pi G h / ln(R_out / R_in). */
	gc->gc_k_wall = 2 * M_PI * G * h /
	    log(p->mp_wall_radius_m / p->mp_near_radius_m);
	gc->gc_k_radial = 0.5 * M_PI * G * h /
	    log(p->mp_near_radius_m / a);
	gc->gc_k_circ = p->mp_circ_coupling * G * h;
	/* Bulk bar, E = 3 G (incompressible); the front wall clamps slice 0. */
	gc->gc_k_axial = 3 * G * p->mp_bulk_area_m2 / h;
	gc->gc_k_front = 2 * gc->gc_k_axial;
	gc->gc_g_inf = p->mp_g_inf;
	gc->gc_tau_s = sm->ms_relax_time_s;
	gc->gc_coulomb_pa = p->mp_coulomb_pa * sm->ms_friction_scale;
	/*
	 * The static level varies on its own beside the sliding one: in a
	 * Stribeck law (breakaway above Coulomb) the excess varies, so no
	 * sample falls below its Coulomb level; otherwise the level itself.
	 */
	if (p->mp_breakaway_pa > p->mp_coulomb_pa)
		gc->gc_breakaway_pa = gc->gc_coulomb_pa + (p->mp_breakaway_pa -
		    p->mp_coulomb_pa) * sm->ms_friction_scale *
		    sm->ms_static_scale;
	else
		gc->gc_breakaway_pa = p->mp_breakaway_pa *
		    sm->ms_friction_scale * sm->ms_static_scale;
	gc->gc_viscous_pa_s_m = p->mp_viscous_pa_s_m * sm->ms_friction_scale;
	gc->gc_rate_exp = p->mp_rate_exp;
	friction_pow_init(&gc->gc_pow, p->mp_rate_exp);
	friction_strb_init(&gc->gc_strb);
	gc->gc_stribeck_m_s = p->mp_stribeck_m_s;
	gc->gc_stick_m_s = p->mp_stick_band_m_s;
	gc->gc_grip_inf = p->mp_grip_inf;
	gc->gc_grip_time_s = p->mp_grip_time_s;
	gc->gc_static_hold = p->mp_static_hold;
	gc->gc_fresh_hold = p->mp_fresh_hold;
	gc->gc_age_s = p->mp_age_s;
	gc->gc_hold_min = p->mp_grip_inf * (p->mp_fresh_hold < 1 ? 1 +
	    (p->mp_static_hold - 1) * p->mp_fresh_hold : p->mp_static_hold);
	gc->gc_fgrad = sm->ms_fgrad;
	gc->gc_entry_scale = sm->ms_entry_scale;
	gc->gc_entry_i = (int)floor(p->mp_entry_m / h + 0.5);
	gc->gc_box_m = p->mp_box_len_m;
	gc->gc_cut_n = sm->ms_cut_force_n;
	gc->gc_cut_open_m = p->mp_cut_open_m;
	gc->gc_close0 = p->mp_close0;
	gc->gc_close_s = p->mp_close_s;
	gc->gc_tip_hold = p->mp_tip_hold;
	gc->gc_indent_k = p->mp_indent_k_n_m2 * sm->ms_indent_scale / NS;
	gc->gc_puncture_n = p->mp_puncture_n * sm->ms_toughness_scale;
	gc->gc_weak_inf = p->mp_weak_inf;
	gc->gc_weak_m = p->mp_weak_m;
	gc->gc_rest_inf = p->mp_rest_inf;
	gc->gc_rest_s = p->mp_rest_s;
}

static void
model_piv_logs(struct model *m)
{
	const struct model_params	*p = &m->m_p;
	double				 a = 0.5 * p->mp_probe_diam_m, r;
	int				 k;

	for (k = 0; k < MODEL_PIV_ROWS / 2; k++) {
		r = a + p->mp_piv_gap_m + k * p->mp_piv_row_m;
		m->m_piv_log[k][0] = log(r / a);
		m->m_piv_log[k][1] = log(p->mp_near_radius_m / a);
		m->m_piv_log[k][2] = log(p->mp_wall_radius_m / r);
		m->m_piv_log[k][3] = log(p->mp_wall_radius_m /
		    p->mp_near_radius_m);
	}
}

struct model *
model_create(const struct model_params *p, uint64_t seed)
{
	struct model	*m = NULL;
	int		 n;

	if ((m = calloc(1, sizeof(*m))) == NULL)
		goto fail;
	if (p != NULL)
		m->m_p = *p;
	else
		model_params_default(&m->m_p);
	if (model_params_check(&m->m_p, NULL) == -1)
		goto fail;
	m->m_seed = seed;
	model_piv_logs(m);
	n = (int)ceil(m->m_p.mp_box_len_m / m->m_p.mp_slice_m - 1e-9);
	if (n < 2)
		n = 2;
	if ((m->m_st[0] = gel_state_new(n)) == NULL ||
	    (m->m_st[1] = gel_state_new(n)) == NULL ||
	    (m->m_work = gel_work_new(n)) == NULL)
		goto fail;
	(void)model_new_sample(m, 0, NULL);
	return m;
fail:
	model_destroy(m);
	return NULL;
}

void
model_destroy(struct model *m)
{
	if (m == NULL)
		return;
	gel_state_free(m->m_st[0]);
	gel_state_free(m->m_st[1]);
	gel_work_free(m->m_work);
	free(m);
}

int
model_new_sample(struct model *m, uint32_t index, struct model_sample *out)
{
	const struct model_params	*p = &m->m_p;
	struct model_sample		*sm = &m->m_sample;
	struct rng			 r;
	int				 s;

	/* A fixed order of draws from the sample's own stream. */
	rng_seed(&r, m->m_seed, index, 0);
	sm->ms_index = index;
	sm->ms_shear_modulus_pa = p->mp_shear_mod_pa *
	    rng_lognormal1(&r, p->mp_cv_shear);
	sm->ms_relax_time_s = p->mp_relax_time_s *
	    rng_lognormal1(&r, p->mp_cv_relax);
	sm->ms_friction_scale = rng_lognormal1(&r, p->mp_cv_friction);
	sm->ms_toughness_scale = rng_lognormal1(&r, p->mp_cv_cut);
	sm->ms_cut_force_n = p->mp_cut_force_n * sm->ms_toughness_scale;
	sm->ms_static_scale = rng_lognormal1(&r, p->mp_cv_static);
	sm->ms_indent_scale = rng_lognormal1(&r, p->mp_cv_indent);
	/* A slope of +-3 SD at most: no level below a quarter of its mean. */
	sm->ms_fgrad = p->mp_cv_fgrad * fmax(-3.0, fmin(3.0, rng_gauss(&r)));
	sm->ms_entry_scale = rng_lognormal1(&r, p->mp_cv_entry);
	rng_seed(&m->m_noise, m->m_seed, index, 1);
	model_gel_const(m);
	gel_state_reset(m->m_st[m->m_cur], m->m_gc.gc_nslice);
	gel_work_reset(m->m_work, m->m_gc.gc_nslice);
	m->m_ahead = 0;
	m->m_failed = 0;
	m->m_ta_ns = m->m_t_ns;
	for (s = 0; s < NS; s++)
		model_cmd_set(&m->m_cmd[s], m->m_t_ns, 0, 0, 1);
	if (out != NULL)
		*out = *sm;
	return 0;
}

/* How far quarter tip s has opened the cavity at x_m (0..1). */
static double
model_open(const struct gel_const *gc, double p_m, double x_m)
{
	double	o = gc->gc_tip_m > 0 ? (p_m - x_m) / gc->gc_tip_m :
	    (p_m > x_m);

	return o < 0 ? 0 : (o > 1 ? 1 : o);
}

/*
 * The radial (Y) state over a step from a to b (see model/README.md):
 * the part of each quarter's opening made while a neighbouring quarter
 * had opened less (a lone quarter tip wedges its own cut open), and the
 * drained fraction of the cavity's radial push, relaxing towards
 * y_drain x the section's mean opening with the time y_drain_s (scaled
 * with the sample's relaxation time).
 */
static void
model_y_step(const struct model *m, const struct gel_state *a,
    struct gel_state *b, double dt_s)
{
	const struct model_params	*p = &m->m_p;
	const struct gel_const		*gc = &m->m_gc;
	double				 x, oa[NS], ob[NS], om, e, tau;
	int				 ia, s, t, u;

	tau = p->mp_y_drain_s * m->m_sample.ms_relax_time_s /
	    p->mp_relax_time_s;
	e = exp(-dt_s / tau);
	for (ia = 0; ia < MODEL_PIV_AXIAL; ia++) {
		x = p->mp_piv_x0_m + ia * p->mp_piv_dx_m;
		for (s = 0; s < NS; s++) {
			oa[s] = model_open(gc, a->gs_p[s], x);
			ob[s] = model_open(gc, b->gs_p[s], x);
		}
		for (s = 0; s < NS; s++) {
			t = (s + 1) & (NS - 1);	/* the lagging neighbour */
			u = (s + NS - 1) & (NS - 1);
			if (oa[u] + ob[u] < oa[t] + ob[t])
				t = u;
			if (ob[s] > oa[s] && 0.5 * (oa[t] + ob[t]) <
			    0.5 * (oa[s] + ob[s]) - 1e-9)
				b->gs_ysp[ia][s] = fmin(1, a->gs_ysp[ia][s] +
				    ob[s] - oa[s]);
		}
		for (om = 0, s = 0; s < NS; s++)
			om += 0.5 * (oa[s] + ob[s]) / NS;
		b->gs_ydr[ia] = p->mp_y_drain * om +
		    (a->gs_ydr[ia] - p->mp_y_drain * om) * e;
	}
}

/* Take the step ahead from the base, ending no later than t_end_ns. */
static int
model_step_ahead(struct model *m, int64_t t_end_ns)
{
	const struct model_params	*p = &m->m_p;
	double				 pn[NS];
	int64_t				 tb, dt_ns;
	int				 s, moving = 0;

	for (s = 0; s < NS; s++)
		if (m->m_cmd[s].mc_end_ns > m->m_ta_ns)
			moving = 1;
	dt_ns = llround((moving ? p->mp_dt_s : p->mp_dt_rest_s) * 1e9);
	if (dt_ns < 1)
		dt_ns = 1;
	tb = m->m_ta_ns + dt_ns;
	for (s = 0; s < NS; s++)
		if (m->m_cmd[s].mc_end_ns > m->m_ta_ns &&
		    m->m_cmd[s].mc_end_ns < tb)
			tb = m->m_cmd[s].mc_end_ns;
	if (t_end_ns > m->m_ta_ns && t_end_ns < tb)
		tb = t_end_ns;
	for (s = 0; s < NS; s++)
		pn[s] = model_cmd_pos(&m->m_cmd[s], tb);
	if (gel_step(&m->m_gc, m->m_work, m->m_st[m->m_cur],
	    m->m_st[m->m_cur ^ 1], pn, (double)(tb - m->m_ta_ns) * 1e-9) == -1)
		return -1;
	model_y_step(m, m->m_st[m->m_cur], m->m_st[m->m_cur ^ 1],
	    (double)(tb - m->m_ta_ns) * 1e-9);
	m->m_tb_ns = tb;
	m->m_ahead = 1;
	return 0;
}

static void
model_commit(struct model *m)
{
	m->m_cur ^= 1;
	m->m_ta_ns = m->m_tb_ns;
	m->m_ahead = 0;
}

/* Bring the base state to now, before a command changes the motion. */
static int
model_sync(struct model *m)
{
	if (m->m_failed)
		return -1;
	if (m->m_ahead && m->m_tb_ns > m->m_t_ns) {
		if (m->m_t_ns == m->m_ta_ns) {
			m->m_ahead = 0;
			return 0;
		}
		if (model_step_ahead(m, m->m_t_ns) == -1)
			goto fail;
	}
	if (m->m_ahead)
		model_commit(m);
	while (m->m_ta_ns < m->m_t_ns) {
		if (model_step_ahead(m, m->m_t_ns) == -1)
			goto fail;
		model_commit(m);
	}
	return 0;
fail:
	m->m_failed = 1;
	return -1;
}

int
model_move(struct model *m, int seg, double target_m, double speed_m_s)
{
	double	pos;

	if (seg < 0 || seg >= NS || !isfinite(target_m) ||
	    !isfinite(speed_m_s) || speed_m_s <= 0)
		return -1;
	(void)model_sync(m);
	pos = model_cmd_pos(&m->m_cmd[seg], m->m_t_ns);
	model_cmd_set(&m->m_cmd[seg], m->m_t_ns, pos, target_m, speed_m_s);
	return 0;
}

void
model_stop_all(struct model *m)
{
	double	pos;
	int	s;

	(void)model_sync(m);
	for (s = 0; s < NS; s++) {
		pos = model_cmd_pos(&m->m_cmd[s], m->m_t_ns);
		model_cmd_set(&m->m_cmd[s], m->m_t_ns, pos, pos, 1);
	}
}

/* Fraction of the way from the base to the step ahead, now. */
static double
model_frac(const struct model *m)
{
	if (!m->m_ahead || m->m_tb_ns <= m->m_ta_ns)
		return 0;
	return (double)(m->m_t_ns - m->m_ta_ns) /
	    (double)(m->m_tb_ns - m->m_ta_ns);
}

int
model_run(struct model *m, unsigned int n, double *force_n)
{
	const struct gel_state	*a, *b;
	double			 f, fr, r;
	unsigned int		 k;

	for (k = 0; k < n; k++) {
		if (m->m_failed)
			return -1;
		m->m_t_ns += 1000000;
		while (!m->m_ahead || m->m_tb_ns < m->m_t_ns) {
			if (m->m_ahead)
				model_commit(m);
			if (model_step_ahead(m, INT64_MAX) == -1) {
				m->m_failed = 1;
				model_stop_all(m);
				return -1;
			}
		}
		a = m->m_st[m->m_cur];
		b = m->m_st[m->m_cur ^ 1];
		fr = model_frac(m);
		f = a->gs_force_n + fr * (b->gs_force_n - a->gs_force_n);
		/*
		 * The sensor: 1 sigma error of a fraction of the reading, and
		 * an additive noise floor (bridge, amplifier and converter).
		 */
		r = f * (1.0 + m->m_p.mp_sensor_err * rng_gauss(&m->m_noise));
		r += m->m_p.mp_sensor_noise_n * rng_gauss(&m->m_noise);
		if (r < 0)
			r = 0;
		if (r > m->m_p.mp_sensor_max_n)
			r = m->m_p.mp_sensor_max_n;
		if (force_n != NULL)
			force_n[k] = r;
	}
	return 0;
}

int64_t
model_time_ns(const struct model *m)
{
	return m->m_t_ns;
}

int
model_segment(const struct model *m, int seg, double *pos_m, double *vel_m_s)
{
	const struct model_cmd	*c;
	int			 moving;

	if (seg < 0 || seg >= NS)
		return -1;
	c = &m->m_cmd[seg];
	moving = m->m_t_ns < c->mc_end_ns;
	if (pos_m != NULL)
		*pos_m = model_cmd_pos(c, m->m_t_ns);
	if (vel_m_s != NULL)
		*vel_m_s = !moving ? 0 : (c->mc_target_m >= c->mc_pos0_m ?
		    c->mc_speed_m_s : -c->mc_speed_m_s);
	return moving;
}

/*
 * What the light sheet sees of the near field on one side, at azimuth
 * th_q (in quadrants from segment 0's middle toward segment 1's): the two
 * quadrants whose middles bracket it, weighted linearly by angle.
 */
static double
model_side(const double q[NS], double th_q)
{
	double	k = floor(th_q), w = th_q - k;
	int	k0 = (int)k & (NS - 1);

	return (1 - w) * q[k0] + w * q[(k0 + 1) & (NS - 1)];
}

/*
 * The PIV field of one gel state.  X: the axial displacement, from the
 * near field at the probe surface to the bulk at R_n by the shear-lag
 * (logarithmic) profile, then to zero at the walls.  Y: the radial push of
 * the probe's volume, an incompressible cavity opening to the probe's
 * radius over the conical tip, less the share of the section's opening
 * that lone quarter tips made (they wedge their own cut open), less the
 * drained share.  Rows 1-3 lie at the sheet's azimuth, rows 4-6 opposite.
 */
static void
model_piv_state(const struct model *m, const struct gel_state *gs,
    double x_m[MODEL_PIV_AXIAL][MODEL_PIV_ROWS],
    double y_m[MODEL_PIV_AXIAL][MODEL_PIV_ROWS])
{
	const struct model_params	*p = &m->m_p;
	const struct gel_const		*gc = &m->m_gc;
	double				 q[NS], bb, x, r, qs, u, ac2, o, sp;
	double				 a = gc->gc_radius_m;
	double				 rn = p->mp_near_radius_m;
	double				 rw = p->mp_wall_radius_m;
	double				 th = p->mp_piv_azimuth_deg / 90;
	int				 ia, row, side, k, s;

	for (ia = 0; ia < MODEL_PIV_AXIAL; ia++) {
		x = p->mp_piv_x0_m + ia * p->mp_piv_dx_m;
		gel_sample_at(gc, gs, x, q, &bb);
		/*
		 * The cavity's section at x: the four quarter sectors opened
		 * to a x their opening, pi ac2 in all (m^2 / pi).  Every ring
		 * of the incompressible tissue around it moves out by the
		 * same area (r^2 - r0^2 = ac2), whichever quarter opened it.
		 */
		for (ac2 = 0, sp = 0, s = 0; s < NS; s++) {
			o = model_open(gc, gs->gs_p[s], x) * a;
			ac2 += o * o / NS;
			sp += gs->gs_ysp[ia][s] / NS;
		}
		for (row = 0; row < MODEL_PIV_ROWS; row++) {
			side = row < MODEL_PIV_ROWS / 2 ? 0 : 1;
			k = side == 0 ? MODEL_PIV_ROWS / 2 - 1 - row :
			    row - MODEL_PIV_ROWS / 2;
			r = a + p->mp_piv_gap_m + k * p->mp_piv_row_m;
			qs = model_side(q, th + 2 * side);
			if (r <= rn)
				u = qs + (bb - qs) * m->m_piv_log[k][0] /
				    m->m_piv_log[k][1];
			else if (r < rw)	/* the walls move with the box */
				u = gs->gs_ubox + (bb - gs->gs_ubox) *
				    m->m_piv_log[k][2] / m->m_piv_log[k][3];
			else
				u = gs->gs_ubox;
			x_m[ia][row] = u;
			y_m[ia][row] = (r - sqrt(fmax(0, r * r - ac2))) *
			    (1 - p->mp_y_split * sp) * (1 - gs->gs_ydr[ia]);
		}
	}
}

void
model_piv(const struct model *m, double x_m[MODEL_PIV_AXIAL][MODEL_PIV_ROWS],
    double y_m[MODEL_PIV_AXIAL][MODEL_PIV_ROWS])
{
	double	xb[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	double	yb[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	double	fr = model_frac(m);
	int	i, j;

	model_piv_state(m, m->m_st[m->m_cur], x_m, y_m);
	if (fr <= 0)
		return;
	model_piv_state(m, m->m_st[m->m_cur ^ 1], xb, yb);
	for (i = 0; i < MODEL_PIV_AXIAL; i++)
		for (j = 0; j < MODEL_PIV_ROWS; j++) {
			x_m[i][j] += fr * (xb[i][j] - x_m[i][j]);
			y_m[i][j] += fr * (yb[i][j] - y_m[i][j]);
		}
}

void
model_energy(const struct model *m, struct model_energy *e)
{
	const struct gel_state	*a = m->m_st[m->m_cur];
	const struct gel_state	*b = m->m_st[m->m_cur ^ 1];
	double			 fr = model_frac(m), sa, sb;

	sa = gel_stored_j(&m->m_gc, a);
	e->me_actuator_work_j = a->gs_e_act_j;
	e->me_dissipated_j = a->gs_e_diss_j;
	e->me_stored_j = sa;
	e->me_held_j = a->gs_e_held_j;
	if (fr <= 0)
		return;
	sb = gel_stored_j(&m->m_gc, b);
	e->me_actuator_work_j += fr * (b->gs_e_act_j - a->gs_e_act_j);
	e->me_dissipated_j += fr * (b->gs_e_diss_j - a->gs_e_diss_j);
	e->me_stored_j += fr * (sb - sa);
	e->me_held_j += fr * (b->gs_e_held_j - a->gs_e_held_j);
}
