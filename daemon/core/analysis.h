/*
 * analysis.h -- per-trial figures computed from recorded data: peak force,
 * work, and the X displacement at PIV grid point [5,3] (peak, relaxation,
 * plateau average), plus the phase boundaries (deformation, cutting,
 * relaxation).  The paper's Tables I and II, per trial.
 *
 * Pure computation over arrays, shared by the daemon (at the end of each
 * trial), the summary endpoint and the model's calibration.  Units at this
 * interface: ns, N, mm, mJ.
 */
#ifndef ANALYSIS_H
#define ANALYSIS_H

#include <stddef.h>
#include <stdint.h>

/*
 * One trial's recorded series.  Every series is sorted by time.  Force is
 * as recorded (the daemon has already subtracted the tare).  The probe
 * advance is the mean of the four segment positions (mm from the sample
 * surface).
 */
struct analysis_input {
	const int64_t	*ai_force_t_ns;		/* force sample times */
	const double	*ai_force_n;		/* force (N) */
	size_t		 ai_nforce;
	const int64_t	*ai_probe_t_ns;		/* probe advance sample times */
	const double	*ai_probe_mm;		/* mean segment position (mm) */
	size_t		 ai_nprobe;
	const int64_t	*ai_disp_t_ns;		/* displacement frame times */
	const double	*ai_x53_mm;		/* X displacement at [5,3] (mm) */
	size_t		 ai_ndisp;
	int64_t		 ai_insert_start_ns;	/* first motion (contact) */
	int64_t		 ai_insert_end_ns;	/* probe at depth, hold begins */
	int64_t		 ai_hold_end_ns;	/* hold ends, retraction begins */
};

struct analysis_result {
	double	ar_peak_force_n;	/* max force, insertion and hold (N) */
	double	ar_work_mj;		/* integral of force over probe advance (mJ) */
	double	ar_x53_peak_mm;		/* max X at [5,3] (mm) */
	double	ar_x53_relax_mm;	/* X at [5,3] after relaxation (mm) */
	double	ar_x53_plateau_mm;	/* mean X at [5,3] over the cutting plateau (mm) */
	int64_t	ar_deform_end_ns;	/* end of deformation, start of cutting */
	int64_t	ar_cut_end_ns;		/* end of cutting, start of relaxation */
};

/*
 * Compute one trial's figures.
 *
 * @param[in]  in   the recorded series
 * @param[out] out  the figures; a figure without data is NAN
 * @retval 0 computed
 * @retval -1 no force data, or series out of order
 */
int	analysis_trial(const struct analysis_input *in,
	    struct analysis_result *out);

/*
 * Mean and sample standard deviation of n values (NAN ignored).
 * @retval the number of values used
 */
size_t	analysis_mean_sd(const double *v, size_t n, double *mean, double *sd);

#endif /* ANALYSIS_H */
