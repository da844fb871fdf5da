/*
 * model.h -- the probe/tissue simulator's interface: four position-driven
 * probe segments, friction and cutting at the probe-gel interface, a
 * viscoelastic gel held in its box, the force sensor behind the box and the
 * PIV displacement grid.
 *
 * A pure library: no I/O, no clock, no globals, no DDS or SQLite.  Every
 * random draw comes from the seed given to model_create() and the sample
 * index given to model_new_sample(), so the same (seed, index, commands)
 * give bit-identical output.  SI units inside and at this interface
 * (m, m/s, N, s, J); the DDS adapter converts to the mm/mm/s/N/mJ of the
 * topics.
 *
 * Geometry (the paper, section II.B/II.C and Fig. 6): probe position 0 is
 * the tip at the sample surface (the box aperture); positive is inward.
 * The sensor reads the reaction force of the box on the sensor, positive
 * when the probe pushes the gel towards the sensor.
 */
#ifndef MODEL_H
#define MODEL_H

#include <stdint.h>

#define MODEL_NSEG		4	/* probe segments (quarter sections) */
#define MODEL_PIV_AXIAL		5	/* PIV grid: axial locations [1..5] */
#define MODEL_PIV_ROWS		6	/* PIV grid: rows [1..6] */
#define MODEL_SENSOR_HZ		1000	/* force sensor sampling rate */

struct model;
struct model_params;		/* defined in model_params.h */

/*
 * What a new sample drew: the tissue properties of this gelatin sample.
 */
struct model_sample {
	uint32_t	ms_index;		/* sample index, as passed in */
	double		ms_shear_modulus_pa;	/* gel shear modulus G (Pa) */
	double		ms_relax_time_s;	/* viscoelastic relaxation time (s) */
	double		ms_friction_scale;	/* friction level, x the default */
	double		ms_cut_force_n;		/* cutting force per segment (N) */
	/* Added by issue 14: independent sources of variation. */
	double		ms_static_scale;	/* breakaway / Coulomb ratio, x the default */
	double		ms_indent_scale;	/* surface stiffness, x the default */
	double		ms_toughness_scale;	/* fracture toughness: cutting and puncture */
	double		ms_fgrad;		/* interface levels' slope, front to far end */
	double		ms_entry_scale;		/* friction within entry_m of the front wall, x the rest's */
};

/*
 * Energy bookkeeping since the last model_new_sample() (J).
 * actuator + held = dissipated + stored, within the tolerance
 * model/README.md states.
 */
struct model_energy {
	double	me_actuator_work_j;	/* work done by the four actuators */
	double	me_dissipated_j;	/* friction, cutting, viscous damping */
	double	me_stored_j;		/* elastic energy now in the gel */
	double	me_held_j;		/* work of the loads tips held at the crack front keep (tip_hold) */
};

/*
 * Create a simulator with the given parameters (NULL: the calibrated
 * defaults) and seed.
 *
 * @param[in] p     parameters, copied; NULL for the defaults
 * @param[in] seed  the seed of every random draw
 * @retval    a new model, owned by the caller (model_destroy())
 * @retval    NULL on allocation failure or out-of-range parameters
 */
struct model	*model_create(const struct model_params *p, uint64_t seed);

/* Free a model; NULL is fine. */
void		 model_destroy(struct model *m);

/*
 * Load a fresh gelatin sample: draw its properties from (seed, index),
 * reset the gel to rest, put every segment at position 0 (tip at the
 * surface), at rest, and zero the energy bookkeeping.  Time continues.
 *
 * @param[in]  m      the model
 * @param[in]  index  sample index (0, 1, 2, ...): the same index always
 *                    draws the same sample for the same seed
 * @param[out] out    what was drawn; may be NULL
 * @retval 0 done
 */
int		 model_new_sample(struct model *m, uint32_t index,
		    struct model_sample *out);

/*
 * Command segment seg to move to target_m at speed_m_s (> 0), starting now.
 * The actuator is position-driven: the segment moves at that speed until it
 * reaches the target, then holds it.  A new command replaces the old one.
 *
 * @retval  0 accepted
 * @retval -1 seg out of 0..3, speed not > 0, or a value not finite
 */
int		 model_move(struct model *m, int seg, double target_m,
		    double speed_m_s);

/* Stop every segment where it is now (hold position). */
void		 model_stop_all(struct model *m);

/*
 * Advance simulated time by n sensor periods (1 ms each) and write the
 * force sensor's reading at the end of each period into force_n[0..n-1]
 * (N, with the sensor's error and clipped to its 0-14.7 N range).
 *
 * @param[in]  m        the model
 * @param[in]  n        periods to advance
 * @param[out] force_n  n readings; may be NULL to discard them
 * @retval 0 done
 * @retval -1 the integration failed (a non-finite state); the model is
 *            left stopped and must get a new sample
 */
int		 model_run(struct model *m, unsigned int n, double *force_n);

/* Simulated time since model_create() (ns). */
int64_t		 model_time_ns(const struct model *m);

/*
 * The state of segment seg now.
 *
 * @param[out] pos_m    tip position (m, 0 at the surface, inward positive)
 * @param[out] vel_m_s  velocity (m/s)
 * @retval 1 the segment is moving (has not reached its target)
 * @retval 0 the segment is at rest
 * @retval -1 seg out of range
 */
int		 model_segment(const struct model *m, int seg, double *pos_m,
		    double *vel_m_s);

/*
 * The tissue displacement now at the PIV grid of the paper's Fig. 8:
 * x_m[a][r] axial (X, inward positive) and y_m[a][r] radial (Y, away from
 * the probe positive) for axial location a (0..4 = [1..5]) and row r
 * (0..5 = [..,1..6]).
 */
void		 model_piv(const struct model *m,
		    double x_m[MODEL_PIV_AXIAL][MODEL_PIV_ROWS],
		    double y_m[MODEL_PIV_AXIAL][MODEL_PIV_ROWS]);

/* Energy since the last model_new_sample(). */
void		 model_energy(const struct model *m, struct model_energy *e);

#endif /* MODEL_H */
