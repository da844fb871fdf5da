/*
 * analysis.c -- one trial's figures from its recorded series: peak force,
 * work (force integrated over the probe's advance), the X displacement at
 * PIV point [5,3] (peak, after relaxation, mean over the cutting plateau)
 * and the phase boundaries (end of deformation, end of cutting).
 *
 * Pure computation over the caller's arrays; owns nothing.  The paper's
 * definitions (sections III.B-D) and ours where it gives none:
 * (1) peak force: the maximum over insertion and hold;
 * (2) work: sum of F dx, F the mean of two successive force samples, dx
 *     the probe advance between them (piecewise linear between probe
 *     samples), from insertion start to insertion end; N mm = mJ;
 * (3) deformation ends (puncture, force onset) where the force, averaged
 *     over ANALYSIS_SMOOTH_NS, first exceeds ANALYSIS_ONSET_FRAC of the
 *     peak; cutting ends where the probe first reaches its final depth;
 * (4) X peak: the maximum over insertion and hold; X relaxation: the mean
 *     over the last ANALYSIS_TAIL_NS of the hold; X plateau: the mean from
 *     where the X averaged over ANALYSIS_XSMOOTH_NS first reaches
 *     ANALYSIS_PLATEAU_FRAC of its insertion maximum, to the end of
 *     cutting.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "analysis.h"

#define ANALYSIS_ONSET_FRAC	0.05
#define ANALYSIS_SMOOTH_NS	100000000LL	/* 100 ms */
#define ANALYSIS_TAIL_NS	500000000LL	/* 0.5 s */
#define ANALYSIS_XSMOOTH_NS	1000000000LL	/* 1 s */
#define ANALYSIS_PLATEAU_FRAC	0.90

static int
analysis_sorted(const int64_t *t, size_t n)
{
	size_t	i;

	for (i = 1; i < n; i++)
		if (t[i] < t[i - 1])
			return 0;
	return 1;
}

/* The probe advance at t, linear between samples, held beyond the ends. */
static double
analysis_probe_at(const struct analysis_input *in, int64_t t, size_t *hint)
{
	size_t	i = *hint, n = in->ai_nprobe;
	double	f;

	if (t <= in->ai_probe_t_ns[0])
		return in->ai_probe_mm[0];
	if (t >= in->ai_probe_t_ns[n - 1])
		return in->ai_probe_mm[n - 1];
	if (i >= n - 1 || in->ai_probe_t_ns[i] > t)
		i = 0;
	while (i + 1 < n && in->ai_probe_t_ns[i + 1] < t)
		i++;
	*hint = i;
	if (in->ai_probe_t_ns[i + 1] == in->ai_probe_t_ns[i])
		return in->ai_probe_mm[i + 1];
	f = (double)(t - in->ai_probe_t_ns[i]) /
	    (double)(in->ai_probe_t_ns[i + 1] - in->ai_probe_t_ns[i]);
	return in->ai_probe_mm[i] + f * (in->ai_probe_mm[i + 1] -
	    in->ai_probe_mm[i]);
}

/*
 * The first time from index i0 at which the trailing mean of v over win_ns
 * reaches level; -1 if never.
 */
static int64_t
analysis_first_reach(const int64_t *t, const double *v, size_t n, size_t i0,
    int64_t t_end, int64_t win_ns, double level)
{
	size_t	i, j = i0;
	double	sum = 0;

	for (i = i0; i < n && t[i] <= t_end; i++) {
		if (isnan(v[i]))
			continue;
		sum += v[i];
		while (t[j] < t[i] - win_ns || isnan(v[j])) {
			if (!isnan(v[j]))
				sum -= v[j];
			j++;
		}
		if (sum / (double)(i - j + 1) >= level)
			return t[i];
	}
	return -1;
}

int
analysis_trial(const struct analysis_input *in, struct analysis_result *out)
{
	size_t	i, hint = 0, i0, nx;
	double	pk = -INFINITY, work = 0, x, xprev = 0, fprev = 0, depth;
	double	xmax, xins, sum;
	int64_t	t0 = in->ai_insert_start_ns, t1 = in->ai_insert_end_ns;
	int64_t	t2 = in->ai_hold_end_ns, tp;
	int	have = 0;

	out->ar_peak_force_n = out->ar_work_mj = NAN;
	out->ar_x53_peak_mm = out->ar_x53_relax_mm = NAN;
	out->ar_x53_plateau_mm = NAN;
	out->ar_deform_end_ns = out->ar_cut_end_ns = -1;
	if (in->ai_nforce == 0 || in->ai_force_t_ns == NULL ||
	    in->ai_force_n == NULL)
		return -1;
	if (!analysis_sorted(in->ai_force_t_ns, in->ai_nforce) ||
	    (in->ai_nprobe > 0 && !analysis_sorted(in->ai_probe_t_ns,
	    in->ai_nprobe)) || (in->ai_ndisp > 0 &&
	    !analysis_sorted(in->ai_disp_t_ns, in->ai_ndisp)))
		return -1;

	/* (1), (2) */
	for (i = 0; i < in->ai_nforce; i++) {
		int64_t	t = in->ai_force_t_ns[i];
		double	f = in->ai_force_n[i];

		if (t < t0 || t > t2 || isnan(f))
			continue;
		if (f > pk)
			pk = f;
		if (in->ai_nprobe == 0 || t > t1)
			continue;
		x = analysis_probe_at(in, t, &hint);
		if (have)
			work += 0.5 * (f + fprev) * (x - xprev);
		xprev = x;
		fprev = f;
		have = 1;
	}
	if (pk == -INFINITY)
		return -1;
	out->ar_peak_force_n = pk;
	if (in->ai_nprobe > 0)
		out->ar_work_mj = work;

	/* (3) */
	for (i0 = 0; i0 < in->ai_nforce && in->ai_force_t_ns[i0] < t0; i0++)
		continue;
	if (pk > 0)
		out->ar_deform_end_ns = analysis_first_reach(in->ai_force_t_ns,
		    in->ai_force_n, in->ai_nforce, i0, t2, ANALYSIS_SMOOTH_NS,
		    ANALYSIS_ONSET_FRAC * pk);
	out->ar_cut_end_ns = t1;
	if (in->ai_nprobe > 0) {
		hint = 0;
		depth = analysis_probe_at(in, t1, &hint);
		for (i = 0; i < in->ai_nprobe; i++)
			if (in->ai_probe_t_ns[i] >= t0 &&
			    in->ai_probe_mm[i] >= depth - 1e-6) {
				out->ar_cut_end_ns = in->ai_probe_t_ns[i];
				break;
			}
	}

	/* (4) */
	if (in->ai_ndisp == 0 || in->ai_x53_mm == NULL)
		return 0;
	xmax = xins = -INFINITY;
	for (i = 0; i < in->ai_ndisp; i++) {
		int64_t	t = in->ai_disp_t_ns[i];

		x = in->ai_x53_mm[i];
		if (t < t0 || t > t2 || isnan(x))
			continue;
		if (x > xmax)
			xmax = x;
		if (t <= t1 && x > xins)
			xins = x;
	}
	if (xmax == -INFINITY)
		return 0;
	out->ar_x53_peak_mm = xmax;
	sum = 0;
	nx = 0;
	for (i = 0; i < in->ai_ndisp; i++) {
		int64_t	t = in->ai_disp_t_ns[i];

		if (t >= t2 - ANALYSIS_TAIL_NS && t <= t2 &&
		    !isnan(in->ai_x53_mm[i])) {
			sum += in->ai_x53_mm[i];
			nx++;
		}
	}
	if (nx > 0)
		out->ar_x53_relax_mm = sum / (double)nx;
	if (xins == -INFINITY)
		return 0;
	for (i0 = 0; i0 < in->ai_ndisp && in->ai_disp_t_ns[i0] < t0; i0++)
		continue;
	tp = analysis_first_reach(in->ai_disp_t_ns, in->ai_x53_mm,
	    in->ai_ndisp, i0, t1, ANALYSIS_XSMOOTH_NS,
	    ANALYSIS_PLATEAU_FRAC * xins);
	if (tp < 0)
		tp = t1;
	sum = 0;
	nx = 0;
	for (i = 0; i < in->ai_ndisp; i++) {
		int64_t	t = in->ai_disp_t_ns[i];

		if (t >= tp && t <= out->ar_cut_end_ns &&
		    !isnan(in->ai_x53_mm[i])) {
			sum += in->ai_x53_mm[i];
			nx++;
		}
	}
	if (nx > 0)
		out->ar_x53_plateau_mm = sum / (double)nx;
	return 0;
}

size_t
analysis_mean_sd(const double *v, size_t n, double *mean, double *sd)
{
	size_t	i, k = 0;
	double	s = 0, ss = 0, mu;

	for (i = 0; i < n; i++)
		if (!isnan(v[i])) {
			s += v[i];
			k++;
		}
	mu = k > 0 ? s / (double)k : NAN;
	for (i = 0; i < n; i++)
		if (!isnan(v[i]))
			ss += (v[i] - mu) * (v[i] - mu);
	if (mean != NULL)
		*mean = mu;
	if (sd != NULL)
		*sd = k > 1 ? sqrt(ss / (double)(k - 1)) : (k == 1 ? 0 : NAN);
	return k;
}
