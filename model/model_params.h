/*
 * model_params.h -- every parameter of the probe/tissue simulator, with its
 * unit and where its value comes from, and the calibrated defaults.
 *
 * Sources are abbreviated: [P] the paper (reference/000_...txt) with its
 * section, [M] shared/MODEL.md with its section, [C] fitted to the paper's
 * Tables I and II and curves (tests/tools/model_search.py over
 * daemon/tools/calibrate.c), [S] our choice (a
 * numerical or modelling choice, justified in model/README.md).
 * SI units throughout.
 */
#ifndef MODEL_PARAMS_H
#define MODEL_PARAMS_H

struct model_params {
	/* Geometry. */
	double	mp_probe_diam_m;	/* 6.0e-3 m, [P] II.B */
	double	mp_tip_len_m;		/* conical tip length, 3.0e-3 m, [S] */
	double	mp_box_len_m;		/* gel length along the axis, 86.2e-3 m, [P] II.C */
	double	mp_slice_m;		/* axial slice of the gel chain, 2.0e-3 m, [S] */
	double	mp_near_radius_m;	/* near-field radius R_n, m, [C] in 4.5-8.5 mm (README) */
	double	mp_wall_radius_m;	/* equivalent box-wall radius R_w, m, [C] in the box's 14.25-30.9 mm */
	double	mp_bulk_area_m2;	/* bulk cross-section carrying axial load, m^2, [C] (README) */

	/* Gel: standard linear solid (Modified Kelvin), shared by every spring. */
	double	mp_shear_mod_pa;	/* mean shear modulus G, Pa, [C] */
	double	mp_g_inf;		/* long-term fraction of stiffness, 1, [C] */
	double	mp_relax_time_s;	/* mean relaxation time tau, s, [C] */
	double	mp_circ_coupling;	/* quadrant-to-quadrant spring / (G h), 1, [S] */

	/* Friction per unit contact area (segment lateral surface). */
	double	mp_coulomb_pa;		/* Coulomb shear stress, Pa, [C] */
	double	mp_breakaway_pa;	/* breakaway (static) shear stress, Pa, [C] */
	double	mp_viscous_pa_s_m;	/* viscous coefficient, Pa s/m, [C] */
	double	mp_stribeck_m_s;	/* Stribeck velocity, m/s, [C] ([M] 9 before) */
	double	mp_stick_band_m_s;	/* stick band: |v| below it re-sticks, m/s, [M] 1 */
	double	mp_grip_inf;		/* long-term fraction of grip at rest, 1, [C] */
	double	mp_grip_time_s;		/* grip relaxation time at rest, s, [C] */

	/* Cutting and puncture at the tips. */
	double	mp_cut_force_n;		/* mean cutting force per segment, N, [C] */
	double	mp_indent_k_n_m2;	/* surface indentation F = k d^2 (whole probe), N/m^2, [C] */
	double	mp_puncture_n;		/* surface puncture force (whole probe), N, [C] */

	/* Sample-to-sample variation: coefficients of variation (lognormal). */
	double	mp_cv_shear;		/* of G, 1, [C] */
	double	mp_cv_relax;		/* of tau, 1, [S] */
	double	mp_cv_friction;		/* of the friction level, 1, [C] */
	double	mp_cv_cut;		/* of the cutting force, 1, [S] */

	/* Force sensor (Honeywell FSS). */
	double	mp_sensor_max_n;	/* range, 14.7 N, [P] II.D */
	double	mp_sensor_err;		/* error, fraction of reading (1 sigma), 0.01, [P] II.D */

	/* PIV grid (Fig. 8). */
	double	mp_piv_x0_m;		/* axial location [1], from the aperture, m, [M] 5 / [S] */
	double	mp_piv_dx_m;		/* axial spacing, 6.6e-3 m, [P] III.C */
	double	mp_piv_gap_m;		/* rows 3/4 from the probe surface, 0.5e-3 m, [P] III.C */
	double	mp_piv_row_m;		/* spacing of rows 2/5, 1/6 outwards, m, [S] */

	/* Integration. */
	double	mp_dt_s;		/* internal step while moving, s, [S] */
	double	mp_dt_rest_s;		/* internal step when every segment rests, s, [S] */

	/* Added by issue 14 (at the end: the struct only grows). */
	double	mp_sensor_noise_n;	/* additive noise floor (1 sigma), N, [S] README */
	double	mp_cv_static;		/* of the breakaway / Coulomb ratio, 1, [S] */
	double	mp_cv_indent;		/* of the surface stiffness (puncture depth), 1, [S] */
	double	mp_y_drain;		/* drained fraction of the cavity's radial push, 1, [C] */
	double	mp_y_drain_s;		/* its drainage time, s, [C] */
	double	mp_y_split;		/* radial push a lone quarter tip leaves to its cut, 1, [C] */
	double	mp_weak_inf;		/* interface friction left after long sliding, 1, [C] */
	double	mp_weak_m;		/* slid distance of that run-in, m, [C] */
	double	mp_rate_exp;		/* friction's rate term ~ v^n (1: linear viscous), 1, [C] */
	double	mp_piv_azimuth_deg;	/* the light sheet's rows 1-3 from segment 0's middle toward segment 1's, 0-360 deg, [C] */
	double	mp_static_hold;		/* stuck contacts hold static_hold x F_brk (x grip); >= 1, [F] */
	double	mp_rest_inf;		/* a resting segment's interface levels after long rest, 1 (1: off), [F] */
	double	mp_rest_s;		/* their relaxation time at rest, s, [F] */
	double	mp_cv_fgrad;		/* SD of the interface levels' slope along the box (front to far end), 1, [S] */
	double	mp_cut_open_m;		/* the crack opens to full width over this much advance past puncture (0: at once), m, [S] */
	double	mp_cv_entry;		/* of the friction within entry_m of the front wall, 1, [S] */
	double	mp_entry_m;		/* that layer's depth from the front wall, m, [P] III.C / [S] */
	double	mp_fresh_hold;		/* a just-stuck contact's share of static_hold's excess over F_brk, ageing to 1 (1: off), [S] */
	double	mp_age_s;		/* that ageing's time, s, [S] */
	double	mp_close0;		/* share of the shaft in front of the puncture depth in contact at puncture (1: all, off), 1, [C] */
	double	mp_close_s;		/* the torn surface's closing onto it, s, [C] */
	double	mp_tip_hold;		/* share of its cutting load a tip held at the crack front keeps (0: none, off), 1, [S] */
};

/*
 * Fill p with the calibrated defaults.
 *
 * @param[out] p  the parameters
 */
void	model_params_default(struct model_params *p);

/*
 * Check a parameter set: every value finite and in its physical range.
 *
 * @param[in]  p    the parameters
 * @param[out] why  the first offending field's name (static), may be NULL
 * @retval  0 valid
 * @retval -1 invalid
 */
int	model_params_check(const struct model_params *p, const char **why);

/*
 * Set / get one parameter by its field name, with or without the "mp_"
 * prefix (e.g. "shear_mod_pa").  No range check: see model_params_check().
 *
 * @retval  0 done
 * @retval -1 no such parameter
 */
int	model_params_set(struct model_params *p, const char *name, double v);
int	model_params_get(const struct model_params *p, const char *name,
	    double *v);

/*
 * The field name of parameter i (0, 1, ...), to list them all.
 * @retval the name (static), or NULL past the last one
 */
const char *model_params_name(int i);

#endif /* MODEL_PARAMS_H */
