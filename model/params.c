/*
 * params.c -- the simulator's calibrated default parameters and their
 * range check.  model/README.md lists every value with its unit and source
 * and how the fitted ones were found (tests/tools/model_search.py over
 * daemon/tools/calibrate.c, seeds 1, 7, 2 and 4; three of them set by hand
 * on tests/model_curves.sh over eleven seeds); `calibrate -e` evaluates them.
 */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "model_params.h"

void
model_params_default(struct model_params *p)
{
	p->mp_probe_diam_m = 6.0e-3;
	p->mp_tip_len_m = 3.0e-3;
	p->mp_box_len_m = 86.2e-3;
	p->mp_slice_m = 2.0e-3;
	p->mp_near_radius_m = 0.00737337;
	p->mp_wall_radius_m = 0.0232181;
	p->mp_bulk_area_m2 = 0.000307652;

	p->mp_shear_mod_pa = 870;
	p->mp_g_inf = 0.575;
	p->mp_relax_time_s = 106.131;
	p->mp_circ_coupling = 0.758966;

	p->mp_coulomb_pa = 414.476;
	p->mp_breakaway_pa = 485.59;
	p->mp_viscous_pa_s_m = 364029;
	p->mp_stribeck_m_s = 0.00127584;
	p->mp_stick_band_m_s = 1.0e-5;
	p->mp_grip_inf = 1;
	p->mp_grip_time_s = 86.755;

	p->mp_cut_force_n = 0.00562534;
	p->mp_indent_k_n_m2 = 784.904;
	p->mp_puncture_n = 0.0162726;

	p->mp_cv_shear = 0.05;
	p->mp_cv_relax = 0.05;
	p->mp_cv_friction = 0.05;
	p->mp_cv_cut = 0.10;

	p->mp_sensor_max_n = 14.7;
	p->mp_sensor_err = 0.01;

	p->mp_piv_x0_m = 25.0e-3;
	p->mp_piv_dx_m = 6.6e-3;
	p->mp_piv_gap_m = 0.5e-3;
	p->mp_piv_row_m = 4.0e-3;

	p->mp_dt_s = 0.040;
	p->mp_dt_rest_s = 0.200;

	p->mp_sensor_noise_n = 0.002;
	p->mp_cv_static = 0.05;
	p->mp_cv_indent = 0.20;
	p->mp_y_drain = 0.33;
	p->mp_y_drain_s = 74.9;
	p->mp_y_split = 0.30;
	p->mp_weak_inf = 0.240418;
	p->mp_weak_m = 0.0125385;
	p->mp_rate_exp = 0.591192;
	p->mp_piv_azimuth_deg = 325;
	p->mp_static_hold = 2.45363;
	p->mp_rest_inf = 0.832656;
	p->mp_rest_s = 2.42376;
	p->mp_cv_fgrad = 0;
	p->mp_cut_open_m = 3.0e-3;
	p->mp_cv_entry = 0.13;
	p->mp_entry_m = 18.5e-3;
	p->mp_fresh_hold = 0.197275;
	p->mp_age_s = 5.85537;
	p->mp_close0 = 0.55;
	p->mp_close_s = 100;
	p->mp_tip_hold = 1;
}

/* One row per field: its offset, the open lower bound, the upper bound. */
static const struct params_range {
	const char	*pr_name;
	size_t		 pr_off;
	double		 pr_lo;		/* value must be > lo (>= if pr_ge) */
	double		 pr_hi;		/* value must be <= hi */
	int		 pr_ge;
} params_ranges[] = {
#define R(f, lo, hi, ge) { #f, offsetof(struct model_params, f), lo, hi, ge }
	R(mp_probe_diam_m,	0,	0.1,	0),
	R(mp_tip_len_m,		0,	0.05,	1),
	R(mp_box_len_m,		0,	1,	0),
	R(mp_slice_m,		1e-4,	0.02,	1),
	R(mp_near_radius_m,	0,	1,	0),
	R(mp_wall_radius_m,	0,	1,	0),
	R(mp_bulk_area_m2,	0,	1,	0),
	R(mp_shear_mod_pa,	0,	1e9,	0),
	R(mp_g_inf,		0,	1,	0),
	R(mp_relax_time_s,	0,	1e9,	0),
	R(mp_circ_coupling,	0,	1e6,	1),
	R(mp_coulomb_pa,	0,	1e9,	1),
	R(mp_breakaway_pa,	0,	1e9,	1),
	R(mp_viscous_pa_s_m,	0,	1e12,	1),
	R(mp_stribeck_m_s,	0,	10,	0),
	R(mp_stick_band_m_s,	0,	10,	0),
	R(mp_grip_inf,		0,	1,	1),
	R(mp_grip_time_s,	0,	1e9,	1),
	R(mp_cut_force_n,	0,	100,	1),
	R(mp_indent_k_n_m2,	0,	1e12,	0),
	R(mp_puncture_n,	0,	100,	1),
	R(mp_cv_shear,		0,	1,	1),
	R(mp_cv_relax,		0,	1,	1),
	R(mp_cv_friction,	0,	1,	1),
	R(mp_cv_cut,		0,	1,	1),
	R(mp_sensor_max_n,	0,	1e6,	0),
	R(mp_sensor_err,	0,	1,	1),
	R(mp_piv_x0_m,		0,	1,	1),
	R(mp_piv_dx_m,		0,	1,	1),
	R(mp_piv_gap_m,		0,	1,	1),
	R(mp_piv_row_m,		0,	1,	1),
	R(mp_dt_s,		1e-6,	1,	1),
	R(mp_dt_rest_s,		1e-6,	10,	1),
	R(mp_sensor_noise_n,	0,	1,	1),
	R(mp_cv_static,		0,	1,	1),
	R(mp_cv_indent,		0,	1,	1),
	R(mp_y_drain,		0,	0.9,	1),
	R(mp_y_drain_s,		0,	1e6,	0),
	R(mp_y_split,		0,	0.9,	1),
	R(mp_weak_inf,		0.05,	1,	1),
	R(mp_weak_m,		1e-4,	10,	1),
	R(mp_rate_exp,		0.05,	1,	1),
	R(mp_piv_azimuth_deg,	0,	360,	1),
	R(mp_static_hold,	1,	3,	1),
	R(mp_rest_inf,		0.05,	1,	1),
	R(mp_rest_s,		0,	1e6,	0),
	R(mp_cv_fgrad,		0,	0.5,	1),
	R(mp_cut_open_m,	0,	0.05,	1),
	R(mp_cv_entry,		0,	0.5,	1),
	R(mp_entry_m,		0,	1,	1),
	R(mp_fresh_hold,	0,	1,	1),
	R(mp_age_s,		0,	1e6,	0),
	R(mp_close0,		0,	1,	1),
	R(mp_close_s,		0,	1e6,	0),
	R(mp_tip_hold,		0,	1,	1),
#undef R
};

static const struct params_range *
params_find(const char *name)
{
	size_t	i;

	for (i = 0; i < sizeof(params_ranges) / sizeof(params_ranges[0]); i++)
		if (strcmp(params_ranges[i].pr_name, name) == 0 ||
		    strcmp(params_ranges[i].pr_name + 3, name) == 0)
			return &params_ranges[i];
	return NULL;
}

int
model_params_set(struct model_params *p, const char *name, double v)
{
	const struct params_range	*r;

	if ((r = params_find(name)) == NULL)
		return -1;
	*(double *)(void *)((char *)p + r->pr_off) = v;
	return 0;
}

int
model_params_get(const struct model_params *p, const char *name, double *v)
{
	const struct params_range	*r;

	if ((r = params_find(name)) == NULL)
		return -1;
	*v = *(const double *)(const void *)((const char *)p + r->pr_off);
	return 0;
}

const char *
model_params_name(int i)
{
	if (i < 0 || (size_t)i >= sizeof(params_ranges) /
	    sizeof(params_ranges[0]))
		return NULL;
	return params_ranges[i].pr_name;
}

int
model_params_check(const struct model_params *p, const char **why)
{
	const struct params_range	*r;
	double				 v;
	size_t				 i;

	for (i = 0; i < sizeof(params_ranges) / sizeof(params_ranges[0]);
	    i++) {
		r = &params_ranges[i];
		v = *(const double *)(const void *)((const char *)p + r->pr_off);
		if (!isfinite(v) || v > r->pr_hi ||
		    (r->pr_ge ? v < r->pr_lo : v <= r->pr_lo)) {
			if (why != NULL)
				*why = r->pr_name;
			return -1;
		}
	}
	if (p->mp_near_radius_m <= p->mp_probe_diam_m / 2 ||
	    p->mp_wall_radius_m <= p->mp_near_radius_m) {
		if (why != NULL)
			*why = "mp_near_radius_m";
		return -1;
	}
	if (why != NULL)
		*why = NULL;
	return 0;
}
