/*
 * calibrate.c -- fit the simulator's parameters to the paper's Tables I
 * and II, or evaluate a parameter set against them.
 *
 *   calibrate          fit (weighted least squares over the table cells,
 *                      the onset and the paper's curve shapes), print the
 *                      fitted set, the table, the shapes, the hold's
 *                      compliance and every residual;
 *                      the defaults' structure (a Stribeck law, run-in,
 *                      resting interfaces that relax, model/README.md);
 *                      -s says the same (it was the option for it)
 *   calibrate -o       the same for the old structure (the feasibility
 *                      study's: static friction below sliding)
 *   calibrate -e       evaluate the defaults: the campaign's table vs the
 *                      paper (quick)
 *   calibrate -t       time one direct trial (speed figure)
 *   calibrate -d m     print a trial's series of method m (0 direct,
 *                      1 reciprocal 4 mm/s, 2 reciprocal 1 mm/s)
 *   -n n               evaluate n samples per method (1..6, default 6)
 *   -m n               fit the mean of n samples per method, with their
 *                      spread (default: the one nominal sample, no spread)
 *   -w w               the shapes' weight divisor (default 3: a third of
 *                      a table cell)
 *   -h step            the Jacobian's step in the fit's variables (0.05)
 *   -S seed            the model's seed (default 1, the daemon's: the
 *                      samples `make run` records)
 *
 * Drives the model exactly as the daemon's simulator node does (see
 * calib_trial()) and analyses each trial with daemon/core/analysis.c, so the
 * figures are the ones the daemon will report.  Owns its buffers; exits
 * only from main().
 */
#include <sys/types.h>
#include <sys/wait.h>

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "analysis.h"
#include "model.h"
#include "model_params.h"
#include "plan.h"

#define CALIB_NMETH	3
#define CALIB_NREP	6
#define CALIB_SEED	1ULL	/* the daemon's default seed */
#define CALIB_HOLD_MS	30000
#define CALIB_TARE_MS	200
#define CALIB_MAXMS	400000

/* The paper's numbers: Table I and Table II (SD 0: not reported). */
static const struct calib_target {
	const char	*ct_name;
	struct plan_spec ct_spec;
	double		 ct_peak, ct_peak_sd, ct_work, ct_work_sd;
	double		 ct_xpk, ct_xpk_sd, ct_xrel, ct_xrel_sd;
	double		 ct_xpl, ct_xpl_sd;
} calib_targets[CALIB_NMETH] = {
	{ "direct 1 mm/s", { PLAN_DIRECT, 1.0, 5.0, 70.0 },
	    0.69, 0.04, 25.23, 0.73, 3.68, 0.28, 1.78, 0.13, 3.63, 0.25 },
	{ "recip Vs 4 mm/s", { PLAN_RECIPROCAL, 4.0, 5.0, 70.0 },
	    0.56, 0.08, 19.69, 0.97, 3.53, 0.19, 1.65, 0.09, 2.92, 0.14 },
	{ "recip Vs 1 mm/s", { PLAN_RECIPROCAL, 1.0, 5.0, 70.0 },
	    0.37, 0, 12.92, 0, 2.96, 0.21, 2.29, 0.18, 2.24, 0.17 },
};

/* The model's seed (-S): the daemon's seed reproduces `make run`'s samples. */
static uint64_t	calib_seed = CALIB_SEED;
/*
 * The Jacobian's forward-difference step in the transformed variables
 * (-h): a step wider than the stick/slip switches' jitter averages the
 * cost's small steps out (a secant, not a tangent).
 */
static double	calib_hstep = 0.05;

/* One trial's recording. */
struct calib_rec {
	int64_t	*cr_ft;
	double	*cr_f;
	size_t	 cr_nf;
	int64_t	*cr_pt;
	double	*cr_p;
	size_t	 cr_np;
	int64_t	*cr_dt;
	double	*cr_x;
	double	*cr_xr[MODEL_PIV_AXIAL];	/* X at [1..5,3], mm */
	double	*cr_y;				/* Y at [5,3], mm */
	double	*cr_tip;			/* mean tip, mm */
	size_t	 cr_nd;
	int64_t	 cr_t0, cr_t1, cr_t2;
	double	 cr_tare;
};

struct calib_fig {
	double	cf_peak, cf_work, cf_xpk, cf_xrel, cf_xpl;
	double	cf_onset_s;
	/* Shapes (calib_shapes()). */
	double	cf_rise53, cf_rise13;	/* X rise after the tip passed */
	double	cf_grad;		/* X[5,3] peak / max of [1..4,3] peaks */
	double	cf_d53, cf_d13;		/* deformation phase lengths, s */
	double	cf_ycomp;		/* Y[5,3] mean over compression, mm */
	double	cf_yrel;		/* Y[5,3] hold end / insertion end */
	double	cf_step;		/* largest 100 ms rise near onset / peak */
	double	cf_hold;		/* force hold end / insertion end */
	double	cf_hold_n;		/* force at the hold's end, N */
	double	cf_xper;		/* X[5,3] relax / cf_hold_n, mm/N */
	double	cf_drop53;		/* X[5,3] drop in 2 s / drop in the hold */
	double	cf_drop13;		/* X[1,3]'s, the same */
	double	cf_knee;		/* largest rise over 3 mm after onset / mean */
};

static int
calib_rec_alloc(struct calib_rec *r)
{
	int	a;

	memset(r, 0, sizeof(*r));
	r->cr_ft = calloc(CALIB_MAXMS, sizeof(int64_t));
	r->cr_f = calloc(CALIB_MAXMS, sizeof(double));
	r->cr_pt = calloc(CALIB_MAXMS / 50, sizeof(int64_t));
	r->cr_p = calloc(CALIB_MAXMS / 50, sizeof(double));
	r->cr_dt = calloc(CALIB_MAXMS / 50, sizeof(int64_t));
	r->cr_x = calloc(CALIB_MAXMS / 50, sizeof(double));
	r->cr_y = calloc(CALIB_MAXMS / 50, sizeof(double));
	r->cr_tip = calloc(CALIB_MAXMS / 50, sizeof(double));
	for (a = 0; a < MODEL_PIV_AXIAL; a++)
		if ((r->cr_xr[a] = calloc(CALIB_MAXMS / 50,
		    sizeof(double))) == NULL)
			return -1;
	if (r->cr_y == NULL || r->cr_tip == NULL ||r->cr_ft == NULL || r->cr_f == NULL || r->cr_pt == NULL ||
	    r->cr_p == NULL || r->cr_dt == NULL || r->cr_x == NULL)
		return -1;
	return 0;
}

static void
calib_rec_free(struct calib_rec *r)
{
	int	a;

	free(r->cr_ft);
	free(r->cr_f);
	free(r->cr_pt);
	free(r->cr_p);
	free(r->cr_dt);
	free(r->cr_x);
	free(r->cr_y);
	free(r->cr_tip);
	for (a = 0; a < MODEL_PIV_AXIAL; a++)
		free(r->cr_xr[a]);
}

static void
calib_probe_sample(struct model *m, struct calib_rec *r)
{
	double	pos, sum = 0;
	int	s;

	if (r->cr_np >= CALIB_MAXMS / 50)
		return;
	for (s = 0; s < MODEL_NSEG; s++) {
		(void)model_segment(m, s, &pos, NULL);
		sum += pos;
	}
	r->cr_pt[r->cr_np] = model_time_ns(m);
	r->cr_p[r->cr_np++] = sum / MODEL_NSEG * 1e3;
}

/*
 * Run n ms, recording force (if rec_force), and the probe and PIV at every
 * 100 ms of model time.
 */
static int
calib_run(struct model *m, struct calib_rec *r, unsigned int n, int rec_force)
{
	double		 f[100], x[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	double		 y[MODEL_PIV_AXIAL][MODEL_PIV_ROWS];
	unsigned int	 k, chunk, j;
	int64_t		 t;

	for (k = 0; k < n; k += chunk) {
		t = model_time_ns(m) / 1000000;
		chunk = 100 - (unsigned int)(t % 100);
		if (chunk > n - k)
			chunk = n - k;
		if (model_run(m, chunk, f) == -1)
			return -1;
		t = model_time_ns(m);
		for (j = 0; j < chunk && rec_force; j++) {
			if (r->cr_nf >= CALIB_MAXMS)
				break;
			r->cr_ft[r->cr_nf] = t - (int64_t)(chunk - 1 - j) * 1000000;
			r->cr_f[r->cr_nf++] = f[j] - r->cr_tare;
		}
		if ((t / 1000000) % 100 == 0 && rec_force) {
			calib_probe_sample(m, r);
			model_piv(m, x, y);
			if (r->cr_nd < CALIB_MAXMS / 50) {
				r->cr_dt[r->cr_nd] = t;
				for (j = 0; j < MODEL_PIV_AXIAL; j++)
					r->cr_xr[j][r->cr_nd] = x[j][2] * 1e3;
				r->cr_y[r->cr_nd] = y[4][2] * 1e3;
				r->cr_tip[r->cr_nd] = r->cr_p[r->cr_np - 1];
				r->cr_x[r->cr_nd++] = x[4][2] * 1e3;
			}
		}
	}
	return 0;
}

/* The paper's PIV grid along the probe (mm from the aperture). */
#define CALIB_PIV_X0_MM	25.0
#define CALIB_PIV_DX_MM	6.6
#define CALIB_TIP_MM	3.0

/* Centred moving mean of v[0..n-1] over w samples into out. */
static void
calib_smooth(const double *v, size_t n, size_t w, double *out)
{
	size_t	i, lo, hi, j;
	double	s;

	for (i = 0; i < n; i++) {
		lo = i > w / 2 ? i - w / 2 : 0;
		hi = i + w / 2 + 1 < n ? i + w / 2 + 1 : n;
		s = 0;
		for (j = lo; j < hi; j++)
			s += v[j];
		out[i] = s / (double)(hi - lo);
	}
}

/*
 * The 50 ms means of the force samples after lo_ns and up to hi_ns (a
 * partial last 50 ms dropped), at most nmax of them, into out.
 *
 * @retval how many means were written
 */
static size_t
calib_force_bins(const struct calib_rec *r, int64_t lo_ns, int64_t hi_ns,
    double *out, size_t nmax)
{
	size_t	i, nb = 0, c = 0;
	double	s = 0;

	for (i = 0; i < r->cr_nf && nb < nmax; i++) {
		if (r->cr_ft[i] <= lo_ns || r->cr_ft[i] > hi_ns)
			continue;
		s += r->cr_f[i];
		if (++c == 50) {
			out[nb++] = s / 50;
			s = 0;
			c = 0;
		}
	}
	return nb;
}

/*
 * A displacement series' drop in the hold's first 2 s (20 samples of
 * 100 ms after the insertion's end, ni) over its whole drop in the hold
 * (to the last sample, nd - 1).
 */
static double
calib_drop(const double *x, size_t ni, size_t nd)
{
	return (x[ni] - x[ni + 20]) / fmax(1e-9, x[ni] - x[nd - 1]);
}

/*
 * The shape figures of one trial (the definitions of
 * tests/tools/model_curves.py, on one trial instead of a method's mean).
 */
static void
calib_shapes(const struct calib_rec *r, size_t win, int64_t onset_ns,
    double peak, struct calib_fig *fig)
{
	static double	xs[CALIB_MAXMS / 50];
	size_t		i, i0 = 0, ni, k10, k95, kp, a;
	double		pk[MODEL_PIV_AXIAL], d[MODEL_PIV_AXIAL], m, s;
	double		f0, f1, fa, fb;
	size_t		n0, n1;

	fig->cf_rise53 = fig->cf_rise13 = fig->cf_grad = NAN;
	fig->cf_d53 = fig->cf_d13 = fig->cf_ycomp = fig->cf_yrel = NAN;
	fig->cf_step = fig->cf_hold = fig->cf_drop53 = fig->cf_knee = NAN;
	fig->cf_drop13 = fig->cf_hold_n = NAN;
	while (i0 < r->cr_nd && r->cr_dt[i0] < r->cr_t0)
		i0++;
	ni = i0;
	while (ni + 1 < r->cr_nd && r->cr_dt[ni + 1] <= r->cr_t1)
		ni++;
	if (ni <= i0 + 10 || ni + 21 >= r->cr_nd)
		return;
	for (a = 0; a < MODEL_PIV_AXIAL; a++) {
		calib_smooth(r->cr_xr[a] + i0, ni - i0 + 1, win, xs);
		pk[a] = -INFINITY;
		for (i = 0; i <= ni - i0; i++)
			if (xs[i] > pk[a])
				pk[a] = xs[i];
		for (k10 = 0; k10 < ni - i0 && xs[k10] < 0.10 * pk[a]; k10++)
			continue;
		for (k95 = 0; k95 < ni - i0 && xs[k95] < 0.95 * pk[a]; k95++)
			continue;
		d[a] = (double)(k95 - k10) * 0.1;
		if (a != 0 && a != MODEL_PIV_AXIAL - 1)
			continue;
		/* The tip a tip length past the tissue the point follows:
		 * its start plus its X then (as tests/tools/model_curves.py). */
		for (kp = 0; kp < ni - i0 && r->cr_tip[i0 + kp] <
		    CALIB_PIV_X0_MM + a * CALIB_PIV_DX_MM + CALIB_TIP_MM +
		    r->cr_xr[a][i0 + kp]; kp++)
			continue;
		s = (xs[ni - i0] - xs[kp]) / fmax(1e-9, xs[kp]);
		if (a == 0)
			fig->cf_rise13 = s;
		else
			fig->cf_rise53 = s;
	}
	m = -INFINITY;
	for (a = 0; a + 1 < MODEL_PIV_AXIAL; a++)
		if (pk[a] > m)
			m = pk[a];
	fig->cf_grad = pk[MODEL_PIV_AXIAL - 1] / m;
	fig->cf_d53 = d[MODEL_PIV_AXIAL - 1];
	fig->cf_d13 = d[0];
	fig->cf_drop53 = calib_drop(r->cr_x, ni, r->cr_nd);
	fig->cf_drop13 = calib_drop(r->cr_xr[0], ni, r->cr_nd);

	/* Y[5,3]: the compression level and the hold's relaxation. */
	m = -INFINITY;
	for (i = i0; i <= ni; i++)
		if (r->cr_y[i] > m)
			m = r->cr_y[i];
	for (k95 = i0; k95 < ni && r->cr_y[k95] < 0.90 * m; k95++)
		continue;
	s = 0;
	for (i = k95; i <= ni; i++)
		s += r->cr_y[i];
	fig->cf_ycomp = s / (double)(ni - k95 + 1);
	fig->cf_yrel = r->cr_y[ni] > 0 ? r->cr_y[r->cr_nd - 1] / r->cr_y[ni] :
	    NAN;

	/* Force: the largest 100 ms rise near the onset; the hold ratio. */
	fig->cf_step = 0;
	if (onset_ns >= 0 && peak > 0) {
		int64_t	lo = onset_ns - 2000000000LL;
		double	fm[280];
		size_t	nb;

		if (lo < r->cr_t0)
			lo = r->cr_t0;
		nb = calib_force_bins(r, lo, INT64_MAX, fm, 280);
		for (i = 0; i + 2 < nb; i++)
			if ((fm[i + 2] - fm[i]) / peak > fig->cf_step)
				fig->cf_step = (fm[i + 2] - fm[i]) / peak;
	}
	/*
	 * The rise at the curve's scale: the largest rise of the 50 ms means
	 * over 3 mm of the probe's overall advance (70 mm over the
	 * insertion) after the onset, against the mean rise per 3 mm from
	 * the onset to the insertion's end.
	 */
	if (onset_ns >= 0 && onset_ns < r->cr_t1) {
		double	fk[CALIB_MAXMS / 50];	/* 64 KB, on the stack */
		size_t	nb, w;

		nb = calib_force_bins(r, onset_ns, r->cr_t1, fk,
		    CALIB_MAXMS / 50);
		w = (size_t)((double)(r->cr_t1 - r->cr_t0) * 3.0 / 70.0 /
		    5e7 + 0.5);
		if (w > 0 && nb > w + 1 && fk[nb - 1] > fk[0]) {
			m = 0;
			for (i = 0; i + w < nb; i++)
				if (fk[i + w] - fk[i] > m)
					m = fk[i + w] - fk[i];
			fig->cf_knee = m / ((fk[nb - 1] - fk[0]) *
			    (double)w / (double)(nb - 1));
		}
	}
	f0 = f1 = 0;
	n0 = n1 = 0;
	for (i = 0; i < r->cr_nf; i++) {
		if (r->cr_ft[i] > r->cr_t1 - 150000000LL &&
		    r->cr_ft[i] <= r->cr_t1) {
			f0 += r->cr_f[i];
			n0++;
		}
		if (r->cr_ft[i] > r->cr_t2 - 500000000LL &&
		    r->cr_ft[i] <= r->cr_t2) {
			f1 += r->cr_f[i];
			n1++;
		}
	}
	fa = n0 ? f0 / (double)n0 : NAN;
	fb = n1 ? f1 / (double)n1 : NAN;
	fig->cf_hold = fb / fa;
	fig->cf_hold_n = fb;
}

/* One trial on sample index, driven as the simulator node drives it. */
static int
calib_trial(struct model *m, const struct plan_spec *ps, uint32_t index,
    struct calib_rec *r, struct calib_fig *fig)
{
	struct analysis_input	in;
	struct analysis_result	ar;
	struct plan_move	mv;
	double			tare[CALIB_TARE_MS], pos, dur, d;
	int			i, n, s, s0, s1;
	long			ms;

	r->cr_nf = r->cr_np = r->cr_nd = 0;
	r->cr_tare = 0;
	(void)model_new_sample(m, index, NULL);
	if (model_run(m, CALIB_TARE_MS, tare) == -1)
		return -1;
	for (i = 0; i < CALIB_TARE_MS; i++)
		r->cr_tare += tare[i] / CALIB_TARE_MS;
	r->cr_t0 = model_time_ns(m);
	calib_probe_sample(m, r);
	n = plan_count(ps);
	for (i = 0; i < n; i++) {
		if (plan_move(ps, i, &mv) == -1)
			return -1;
		s0 = mv.pm_seg == PLAN_ALL ? 0 : mv.pm_seg;
		s1 = mv.pm_seg == PLAN_ALL ? MODEL_NSEG - 1 : mv.pm_seg;
		dur = 0;
		for (s = s0; s <= s1; s++) {
			(void)model_segment(m, s, &pos, NULL);
			d = fabs(mv.pm_target_mm * 1e-3 - pos) /
			    (mv.pm_speed_mm_s * 1e-3);
			if (d > dur)
				dur = d;
			if (model_move(m, s, mv.pm_target_mm * 1e-3,
			    mv.pm_speed_mm_s * 1e-3) == -1)
				return -1;
		}
		ms = lround(dur * 1e3);
		if (calib_run(m, r, (unsigned int)ms, 1) == -1)
			return -1;
		for (s = 0; s < MODEL_NSEG; s++)
			if (model_segment(m, s, NULL, NULL) != 0)
				return -1;
		calib_probe_sample(m, r);
	}
	r->cr_t1 = model_time_ns(m);
	if (calib_run(m, r, CALIB_HOLD_MS, 1) == -1)
		return -1;
	r->cr_t2 = model_time_ns(m);
	for (s = 0; s < MODEL_NSEG; s++)
		(void)model_move(m, s, 0, 10e-3);
	if (calib_run(m, r, 7000, 0) == -1)
		return -1;

	memset(&in, 0, sizeof(in));
	in.ai_force_t_ns = r->cr_ft;
	in.ai_force_n = r->cr_f;
	in.ai_nforce = r->cr_nf;
	in.ai_probe_t_ns = r->cr_pt;
	in.ai_probe_mm = r->cr_p;
	in.ai_nprobe = r->cr_np;
	in.ai_disp_t_ns = r->cr_dt;
	in.ai_x53_mm = r->cr_x;
	in.ai_ndisp = r->cr_nd;
	in.ai_insert_start_ns = r->cr_t0;
	in.ai_insert_end_ns = r->cr_t1;
	in.ai_hold_end_ns = r->cr_t2;
	if (analysis_trial(&in, &ar) == -1)
		return -1;
	fig->cf_peak = ar.ar_peak_force_n;
	fig->cf_work = ar.ar_work_mj;
	fig->cf_xpk = ar.ar_x53_peak_mm;
	fig->cf_xrel = ar.ar_x53_relax_mm;
	fig->cf_xpl = ar.ar_x53_plateau_mm;
	fig->cf_onset_s = ar.ar_deform_end_ns < 0 ? NAN :
	    (double)(ar.ar_deform_end_ns - r->cr_t0) * 1e-9;
	calib_shapes(r, ps->ps_method == PLAN_DIRECT ? 10 :
	    (ps->ps_speed_mm_s > 2 ? 50 : 200), ar.ar_deform_end_ns,
	    ar.ar_peak_force_n, fig);
	fig->cf_xper = fig->cf_xrel / fig->cf_hold_n;
	return 0;
}

/* Mean and SD over nrep trials of every method. */
static int
calib_campaign(const struct model_params *p, int nrep,
    struct calib_fig mean[CALIB_NMETH], struct calib_fig sd[CALIB_NMETH])
{
	struct calib_rec	 r;
	struct calib_fig	 fig[CALIB_NREP];
	struct model		*m = NULL;
	double			 v[CALIB_NREP];
	int			 k, j, rc = -1;
	size_t			 off[] = {
		offsetof(struct calib_fig, cf_peak),
		offsetof(struct calib_fig, cf_work),
		offsetof(struct calib_fig, cf_xpk),
		offsetof(struct calib_fig, cf_xrel),
		offsetof(struct calib_fig, cf_xpl),
		offsetof(struct calib_fig, cf_onset_s),
		offsetof(struct calib_fig, cf_rise53),
		offsetof(struct calib_fig, cf_rise13),
		offsetof(struct calib_fig, cf_grad),
		offsetof(struct calib_fig, cf_d53),
		offsetof(struct calib_fig, cf_d13),
		offsetof(struct calib_fig, cf_ycomp),
		offsetof(struct calib_fig, cf_yrel),
		offsetof(struct calib_fig, cf_step),
		offsetof(struct calib_fig, cf_hold),
		offsetof(struct calib_fig, cf_drop53),
		offsetof(struct calib_fig, cf_knee),
		offsetof(struct calib_fig, cf_drop13),
		offsetof(struct calib_fig, cf_xper),
	};
	size_t			 o;

	if (calib_rec_alloc(&r) == -1)
		goto done;
	if ((m = model_create(p, calib_seed)) == NULL)
		goto done;
	for (k = 0; k < CALIB_NMETH; k++) {
		for (j = 0; j < nrep; j++)
			if (calib_trial(m, &calib_targets[k].ct_spec,
			    (uint32_t)(k * CALIB_NREP + j), &r, &fig[j]) == -1)
				goto done;
		for (o = 0; o < sizeof(off) / sizeof(off[0]); o++) {
			for (j = 0; j < nrep; j++)
				v[j] = *(double *)(void *)((char *)&fig[j] +
				    off[o]);
			(void)analysis_mean_sd(v, (size_t)nrep,
			    (double *)(void *)((char *)&mean[k] + off[o]),
			    (double *)(void *)((char *)&sd[k] + off[o]));
		}
	}
	rc = 0;
done:
	model_destroy(m);
	calib_rec_free(&r);
	return rc;
}

/*
 * The hold's compliance (model/PASSES.md, Twenty-first pass): X[5,3]'s
 * relaxation displacement per newton the sensor reads at the hold's end.
 * With H the hold ratio, P the end force (the tables: the peak) and X
 * the relax displacement,
 * C_1mm / C_direct = (X_1mm / X_d) (H_d P_d) / (H_1mm P_1mm).  The hold
 * ratios within CALIB_HOLD_SPREAD of each other (model_curves'
 * hold_similar) put H_1mm <= H_d + CALIB_HOLD_SPREAD, so with Table I/II's
 * cells a model's 1 mm/s hold must be at least `need` times as compliant
 * as its direct hold: at the tables' means, and at the corners of their
 * one-SD boxes (the 1 mm/s peak, which has no SD, within
 * CALIB_R1_PEAK_TOL) that favour it most.  H_d is the model's own.
 */
#define CALIB_HOLD_SPREAD	0.15
#define CALIB_R1_PEAK_TOL	0.10

static void
calib_print_compliance(const struct calib_fig mean[CALIB_NMETH])
{
	const struct calib_target	*d = &calib_targets[0];
	const struct calib_target	*r = &calib_targets[CALIB_NMETH - 1];
	double				 h = mean[0].cf_hold;
	double				 q = h / (h + CALIB_HOLD_SPREAD);
	double				 need_mean, need_edge;

	need_mean = d->ct_peak * r->ct_xrel /
	    (r->ct_peak * d->ct_xrel) * q;
	need_edge = (d->ct_peak - d->ct_peak_sd) *
	    (r->ct_xrel - r->ct_xrel_sd) / (r->ct_peak *
	    (1 + CALIB_R1_PEAK_TOL) * (d->ct_xrel + d->ct_xrel_sd)) * q;
	printf("hold compliance: X53 relax / force at the hold's end, mm/N: "
	    "%s %.2f, %s %.2f, %s %.2f; %s / %s %.2f (similar holds need "
	    ">= %.2f at the tables' means, >= %.2f at their one-SD edges)\n",
	    d->ct_name, mean[0].cf_xper,
	    calib_targets[1].ct_name, mean[1].cf_xper,
	    r->ct_name, mean[CALIB_NMETH - 1].cf_xper, r->ct_name, d->ct_name,
	    mean[CALIB_NMETH - 1].cf_xper / mean[0].cf_xper, need_mean,
	    need_edge);
}

static void
calib_print(const struct calib_fig mean[CALIB_NMETH],
    const struct calib_fig sd[CALIB_NMETH])
{
	const struct calib_target	*t;
	int				 k;

	printf("%-16s %-15s %-15s %-13s %-13s %-13s %s\n", "method",
	    "peak N", "work mJ", "X53 peak", "X53 relax", "X53 plat",
	    "onset s");
	for (k = 0; k < CALIB_NMETH; k++) {
		t = &calib_targets[k];
		printf("%-16s %.3f+-%.3f    %5.2f+-%4.2f    %.2f+-%.2f    "
		    "%.2f+-%.2f    %.2f+-%.2f    %.1f\n", t->ct_name,
		    mean[k].cf_peak, sd[k].cf_peak, mean[k].cf_work,
		    sd[k].cf_work, mean[k].cf_xpk, sd[k].cf_xpk,
		    mean[k].cf_xrel, sd[k].cf_xrel, mean[k].cf_xpl,
		    sd[k].cf_xpl, mean[k].cf_onset_s);
		printf("%-16s %.3f+-%.3f    %5.2f+-%4.2f    %.2f+-%.2f    "
		    "%.2f+-%.2f    %.2f+-%.2f    ~7\n", "  paper",
		    t->ct_peak, t->ct_peak_sd, t->ct_work, t->ct_work_sd,
		    t->ct_xpk, t->ct_xpk_sd, t->ct_xrel, t->ct_xrel_sd,
		    t->ct_xpl, t->ct_xpl_sd);
	}
	printf("shapes: X rise after the tip passed [5,3] / [1,3]; [5,3] peak /"
	    " max [1..4,3]; deformation s [5,3] / [1,3]; X[5,3] / [1,3] drop in"
	    " 2 s / in the hold; Y[5,3] compression mm, hold end / insertion end;"
	    " force 100 ms step near onset / peak; force hold end / insertion"
	    " end; largest force rise over 3 mm after the onset / the mean\n");
	for (k = 0; k < CALIB_NMETH; k++)
		printf("  %-16s rise %+.2f / %+.2f  grad %.3f  deform %.1f / "
		    "%.1f  drop %.2f / %.2f  Y %.3f / %.3f  step %.4f  hold %.2f  "
		    "knee %.2f\n",
		    calib_targets[k].ct_name, mean[k].cf_rise53,
		    mean[k].cf_rise13, mean[k].cf_grad, mean[k].cf_d53,
		    mean[k].cf_d13, mean[k].cf_drop53, mean[k].cf_drop13,
		    mean[k].cf_ycomp,
		    mean[k].cf_yrel, mean[k].cf_step, mean[k].cf_hold,
		    mean[k].cf_knee);
	calib_print_compliance(mean);
}


/*
 * The fit.  Free parameters, each through a logistic transform of its
 * logarithm that keeps it inside its physical bounds; an angle (cf_deg)
 * has no bounds: it moves CALIB_DEG_PER_U degrees per unit, modulo 360,
 * so the fit can carry it across 0.
 */
struct calib_free {
	const char	*cf_name;
	double		 cf_lo, cf_hi;	/* bounds (an angle's: its printed range) */
	int		 cf_deg;	/* an angle in degrees, periodic */
};

#define CALIB_DEG_PER_U	60.0

/*
 * calibrate -o: the old structure's fit (the feasibility study's
 * mechanism: static friction below sliding, see model/README.md), on its
 * original bounds, with the friction's rate exponent beside them.
 */
static const struct calib_free calib_free_old[] = {
	{ "shear_mod_pa",	100,	5000,	0 },
	{ "coulomb_pa",		10,	5000,	0 },
	{ "breakaway_pa",	10,	5000,	0 },
	{ "viscous_pa_s_m",	1e3,	1e7,	0 },
	{ "rate_exp",		0.2,	1.0,	0 },	/* hydrogel: sub-linear in speed */
	{ "g_inf",		0.05,	0.95,	0 },
	{ "relax_time_s",	1,	600,	0 },
	{ "grip_inf",		0.3,	1.0,	0 },
	{ "grip_time_s",	1,	300,	0 },
	{ "cut_force_n",	1e-3,	0.2,	0 },
	{ "bulk_area_m2",	1e-5,	1.76e-3,	0 },	/* the box's section */
	{ "wall_radius_m",	8e-3,	30e-3,	0 },
	{ "puncture_n",		1e-3,	0.2,	0 },
	{ "y_drain",		0.02,	0.5,	0 },
	{ "y_drain_s",		10,	600,	0 },
	{ "y_split",		0.02,	0.6,	0 },
};

/*
 * The defaults' structure, a Stribeck law (breakaway above Coulomb, friction
 * run-in, walls where the box's walls are, the box's section, a stuck
 * contact's threshold above the sliding law's start, ageing from a share of
 * it, a resting segment's interface relaxing while the others slide),
 * every bound a physical range model/README.md sources.
 */
static const struct calib_free calib_free_stribeck[] = {
	{ "shear_mod_pa",	300,	4000,	0 },	/* 6% gelatin */
	{ "coulomb_pa",		50,	2000,	0 },
	{ "static_ratio",	1.05,	3.0,	0 },	/* breakaway / Coulomb */
	{ "viscous_pa_s_m",	1e3,	1e6,	0 },
	{ "rate_exp",		0.2,	1.0,	0 },	/* hydrogel: sub-linear in speed */
	{ "stribeck_m_s",	5e-5,	2e-2,	0 },	/* hydrogel friction transition */
	{ "g_inf",		0.2,	0.97,	0 },
	{ "relax_time_s",	1,	300,	0 },
	{ "cut_force_n",	1e-3,	0.03,	0 },	/* toughness 0.3-10 J/m^2 */
	{ "wall_radius_m",	14.25e-3, 30.9e-3,	0 },	/* the box's half-widths */
	{ "puncture_n",		5e-3,	0.2,	0 },
	{ "indent_k_n_m2",	100,	5000,	0 },
	{ "y_drain",		0.02,	0.5,	0 },
	{ "y_drain_s",		10,	600,	0 },
	{ "y_split",		0.02,	0.6,	0 },
	{ "weak_inf",		0.1,	0.9,	0 },
	{ "weak_m",		2e-3,	0.1,	0 },
	/* the shear-lag profile's energy-consistent area (model/README.md) */
	{ "bulk_area_m2",	1.2e-4,	6e-4,	0 },
	{ "circ_coupling",	0.1,	3.0,	0 },
	/* the quadrant's own field: its n = 2 and n = 1 modes' decay, a e^(1/n) */
	{ "near_radius_m",	4.5e-3,	8.5e-3,	0 },
	/* the light sheet's azimuth, deg (the paper does not state it) */
	{ "piv_azimuth_deg",	0,	360,	1 },
	/* a stuck contact's threshold over the sliding law's F(0+) */
	{ "static_hold",	1.0,	3.0,	0 },
	/* a resting segment's interface while the others slide */
	{ "rest_inf",		0.3,	1.0,	0 },
	{ "rest_s",		1,	60,	0 },
	/* static friction ageing: a just-stuck contact's share, its time */
	{ "fresh_hold",		0.02,	1.0,	0 },
	{ "age_s",		0.5,	60,	0 },
	/* the torn surface closing onto the dimple's shaft: share, time */
	{ "close0",		0.05,	1.0,	0 },
	{ "close_s",		2,	120,	0 },
};

static const struct calib_free	*calib_free = calib_free_stribeck;
static size_t			 calib_nfree = sizeof(calib_free_stribeck) /
				    sizeof(calib_free_stribeck[0]);
#define CALIB_NFREE_MAX	28
_Static_assert(sizeof(calib_free_stribeck) / sizeof(calib_free_stribeck[0]) <=
    CALIB_NFREE_MAX && sizeof(calib_free_old) / sizeof(calib_free_old[0]) <=
    CALIB_NFREE_MAX, "the fit's arrays hold CALIB_NFREE_MAX parameters");

#define CALIB_NSHAPE	33
/* Shapes weigh a third of a table cell, unless -w says otherwise. */
static double			 calib_shape_w = 3.0;
/* The fit's samples per method: 1 the nominal one, else the mean (-m). */
static int			 calib_fit_nrep = 1;
#define CALIB_TABLE1_W	2.0	/* Table I cells weigh double */
#define CALIB_NRES	(CALIB_NMETH * 5 + 1 + CALIB_NSHAPE)
#define CALIB_ONSET_S	7.0	/* the paper, III.B */
#define CALIB_ONSET_SD	1.0	/* "approximately" */
#define CALIB_R1_REL	0.05	/* r1 has no SD: 10% is two of these */

/* The fit's variables: parameters, and breakaway as a ratio to Coulomb. */
static void
calib_param_set(struct model_params *p, const char *name, double v)
{
	if (strcmp(name, "static_ratio") == 0)
		p->mp_breakaway_pa = v * p->mp_coulomb_pa;
	else
		(void)model_params_set(p, name, v);
}

static void
calib_param_get(const struct model_params *p, const char *name, double *v)
{
	if (strcmp(name, "static_ratio") == 0)
		*v = p->mp_breakaway_pa / p->mp_coulomb_pa;
	else
		(void)model_params_get(p, name, v);
}

static void
calib_to_params(const double *u, struct model_params *p)
{
	size_t	i;
	double	v, lo, hi;

	for (i = 0; i < calib_nfree; i++) {
		if (calib_free[i].cf_deg) {
			v = fmod(u[i] * CALIB_DEG_PER_U, 360.0);
			if (v < 0)
				v += 360.0;
		} else {
			lo = log(calib_free[i].cf_lo);
			hi = log(calib_free[i].cf_hi);
			v = exp(lo + (hi - lo) / (1.0 + exp(-u[i])));
		}
		calib_param_set(p, calib_free[i].cf_name, v);
	}
}

static void
calib_from_params(const struct model_params *p, double *u)
{
	size_t	i;
	double	v, lo, hi, f;

	for (i = 0; i < calib_nfree; i++) {
		calib_param_get(p, calib_free[i].cf_name, &v);
		if (calib_free[i].cf_deg) {
			u[i] = v / CALIB_DEG_PER_U;
			continue;
		}
		lo = log(calib_free[i].cf_lo);
		hi = log(calib_free[i].cf_hi);
		f = (log(v) - lo) / (hi - lo);
		if (f < 1e-3)
			f = 1e-3;
		if (f > 1 - 1e-3)
			f = 1 - 1e-3;
		u[i] = log(f / (1.0 - f));
	}
}

/*
 * A plateau's residual: the X rise after the tip passed (a fraction) on a
 * scale of 0.5, plus a hinge from 8% on a scale of 2%, so that a fit sees
 * the check's 10% limit (tests/tools/model_curves.py) before it reaches it.
 */
static double
calib_rise_res(double rise)
{
	double	a = fabs(rise) - 0.08;

	return (rise / 0.50 + (a > 0 ? copysign(a / 0.02, rise) : 0)) /
	    calib_shape_w;
}

/* Weighted residuals of the mean figures: (model - paper) / SD. */
static void
calib_residuals(const struct calib_fig mean[CALIB_NMETH], double *r)
{
	const struct calib_target	*t;
	int				 k, j = 0;

#define RES(m, v, sd) r[j++] = ((m) - (v)) / ((sd) > 0 ? (sd) : \
	    CALIB_R1_REL * (v))
	for (k = 0; k < CALIB_NMETH; k++) {
		t = &calib_targets[k];
		/* Table I counts twice: the paper's headline, a calibrated sensor. */
		RES(mean[k].cf_peak, t->ct_peak, t->ct_peak_sd);
		r[j - 1] *= CALIB_TABLE1_W;
		RES(mean[k].cf_work, t->ct_work, t->ct_work_sd);
		r[j - 1] *= CALIB_TABLE1_W;
		RES(mean[k].cf_xpk, t->ct_xpk, t->ct_xpk_sd);
		RES(mean[k].cf_xrel, t->ct_xrel, t->ct_xrel_sd);
		RES(mean[k].cf_xpl, t->ct_xpl, t->ct_xpl_sd);
	}
	RES(mean[0].cf_onset_s, CALIB_ONSET_S, CALIB_ONSET_SD);
#undef RES
	/*
	 * Shapes (the paper's observations; tests/tools/model_curves.py
	 * checks them on the recorded data).  Hinges are 0 when they hold.
	 */
#define HINGE(x, sc) r[j++] = (x) > 0 ? (x) / (sc) / calib_shape_w : 0
	for (k = 0; k < CALIB_NMETH; k++) {
		double	m = (mean[0].cf_hold + mean[1].cf_hold +
		    mean[2].cf_hold) / 3;

		r[j++] = calib_rise_res(mean[k].cf_rise53);	/* plateau */
		r[j++] = calib_rise_res(mean[k].cf_rise13);
		HINGE(1.02 - mean[k].cf_grad, 0.05);	/* [5,3] largest */
		HINGE(mean[k].cf_d13 - mean[k].cf_d53 + 1, 10.0);
		if (k == 0)				/* Y either side of 1.5 */
			HINGE(1.55 - mean[k].cf_ycomp, 0.05);
		else
			HINGE(mean[k].cf_ycomp - 1.45, 0.05);
		HINGE(mean[k].cf_yrel - 0.95, 0.02);	/* Y relaxes */
		HINGE(mean[k].cf_step - 0.007, 0.003);	/* no step */
		r[j++] = (mean[k].cf_hold - m) / 0.05 / calib_shape_w;
		HINGE(0.6 - mean[k].cf_drop53, 0.1);	/* immediate drop */
		HINGE(mean[k].cf_knee - 1.8, 0.5);	/* no knee */
		HINGE(0.6 - mean[k].cf_drop13, 0.1);	/* [1,3] drops too */
	}
#undef HINGE
}

static const char *calib_shape_name[CALIB_NSHAPE / CALIB_NMETH] = {
	"rise [5,3]", "rise [1,3]", "gradient", "deform [5,3]>[1,3]",
	"Y level", "Y relaxes", "onset step", "hold vs mean", "X drop 2 s",
	"onset knee", "X drop 2 s [1,3]",
};

/* Residuals of a parameter vector on the nominal sample; NAN-safe. */
static double
calib_cost(const struct model_params *base, const double *u, double *r)
{
	struct model_params	p = *base;
	struct calib_fig	mean[CALIB_NMETH], sd[CALIB_NMETH];
	double			c = 0;
	int			i;

	calib_to_params(u, &p);
	if (calib_fit_nrep <= 1)	/* the nominal sample */
		p.mp_cv_shear = p.mp_cv_relax = p.mp_cv_friction =
		    p.mp_cv_cut = p.mp_cv_static = p.mp_cv_indent =
		    p.mp_cv_entry = 0;
	if (model_params_check(&p, NULL) == -1 ||
	    calib_campaign(&p, calib_fit_nrep, mean, sd) == -1) {
		for (i = 0; i < (int)CALIB_NRES; i++)
			r[i] = 1e3;
		return 1e9;
	}
	calib_residuals(mean, r);
	for (i = 0; i < (int)CALIB_NRES; i++) {
		if (!isfinite(r[i]))
			r[i] = 1e3;
		c += r[i] * r[i];
	}
	return c;
}

/* Solve the n x n system a x = b in place (Gauss, partial pivoting). */
static int
calib_solve(double *a, double *b, int n)
{
	int	i, j, k, piv;
	double	f, t;

	for (k = 0; k < n; k++) {
		piv = k;
		for (i = k + 1; i < n; i++)
			if (fabs(a[i * n + k]) > fabs(a[piv * n + k]))
				piv = i;
		if (fabs(a[piv * n + k]) < 1e-300)
			return -1;
		if (piv != k) {
			for (j = 0; j < n; j++) {
				t = a[k * n + j];
				a[k * n + j] = a[piv * n + j];
				a[piv * n + j] = t;
			}
			t = b[k];
			b[k] = b[piv];
			b[piv] = t;
		}
		for (i = k + 1; i < n; i++) {
			f = a[i * n + k] / a[k * n + k];
			for (j = k; j < n; j++)
				a[i * n + j] -= f * a[k * n + j];
			b[i] -= f * b[k];
		}
	}
	for (k = n - 1; k >= 0; k--) {
		for (j = k + 1; j < n; j++)
			b[k] -= a[k * n + j] * b[j];
		b[k] /= a[k * n + k];
	}
	return 0;
}

/*
 * Levenberg-Marquardt over the transformed parameters, forward-difference
 * Jacobian.  The Jacobian's columns are computed by two processes.
 */
static int
calib_fit(struct model_params *p, int maxit)
{
	double	u[CALIB_NFREE_MAX], un[CALIB_NFREE_MAX], r[CALIB_NRES];
	double	rn[CALIB_NRES], J[CALIB_NRES][CALIB_NFREE_MAX];
	double	A[CALIB_NFREE_MAX * CALIB_NFREE_MAX], g[CALIB_NFREE_MAX];
	double	c, cn, lambda = 1e-2, hstep = calib_hstep;
	int	it, i, j, k, tries, n = (int)calib_nfree;
	int	fd[2];
	pid_t	pid;

	calib_from_params(p, u);
	c = calib_cost(p, u, r);
	printf("fit: start cost %.3f\n", c);
	for (it = 0; it < maxit; it++) {
		/* Columns n/2.. in a child, written back through a pipe. */
		if (pipe(fd) == -1)
			return -1;
		fflush(stdout);
		if ((pid = fork()) == -1)
			return -1;
		if (pid == 0) {
			close(fd[0]);
			for (j = n / 2; j < n; j++) {
				memcpy(un, u, sizeof(u));
				un[j] += hstep;
				(void)calib_cost(p, un, rn);
				if (write(fd[1], rn, sizeof(rn)) !=
				    (ssize_t)sizeof(rn))
					_exit(1);
			}
			_exit(0);
		}
		close(fd[1]);
		for (j = 0; j < n / 2; j++) {
			memcpy(un, u, sizeof(u));
			un[j] += hstep;
			(void)calib_cost(p, un, rn);
			for (i = 0; i < (int)CALIB_NRES; i++)
				J[i][j] = (rn[i] - r[i]) / hstep;
		}
		for (j = n / 2; j < n; j++) {
			size_t	got = 0;
			ssize_t	rr;

			while (got < sizeof(rn)) {
				rr = read(fd[0], (char *)rn + got,
				    sizeof(rn) - got);
				if (rr <= 0)
					break;
				got += (size_t)rr;
			}
			if (got < sizeof(rn)) {
				close(fd[0]);
				return -1;
			}
			for (i = 0; i < (int)CALIB_NRES; i++)
				J[i][j] = (rn[i] - r[i]) / hstep;
		}
		close(fd[0]);
		(void)waitpid(pid, NULL, 0);

		cn = c;
		for (tries = 0; tries < 6; tries++) {
			for (i = 0; i < n; i++) {
				g[i] = 0;
				for (k = 0; k < (int)CALIB_NRES; k++)
					g[i] -= J[k][i] * r[k];
				for (j = 0; j < n; j++) {
					A[i * n + j] = 0;
					for (k = 0; k < (int)CALIB_NRES; k++)
						A[i * n + j] += J[k][i] * J[k][j];
				}
				A[i * n + i] *= 1.0 + lambda;
				A[i * n + i] += 1e-9;
			}
			if (calib_solve(A, g, n) == -1)
				break;
			for (i = 0; i < n; i++) {
				if (g[i] > 1.0)
					g[i] = 1.0;
				if (g[i] < -1.0)
					g[i] = -1.0;
				un[i] = u[i] + g[i];
			}
			cn = calib_cost(p, un, rn);
			if (cn < c) {
				memcpy(u, un, sizeof(u));
				memcpy(r, rn, sizeof(r));
				lambda = lambda / 3 > 1e-6 ? lambda / 3 : 1e-6;
				break;
			}
			lambda *= 4;
			cn = c;
		}
		printf("fit: iteration %d cost %.3f (lambda %.2g)\n", it + 1,
		    cn < c ? cn : c, lambda);
		for (i = 0; i < n; i++) {
			struct model_params	q = *p;
			double			v;

			calib_to_params(u, &q);
			if (strcmp(calib_free[i].cf_name, "static_ratio") == 0) {
				printf(" -p breakaway_pa=%.5g", q.mp_breakaway_pa);
				continue;
			}
			calib_param_get(&q, calib_free[i].cf_name, &v);
			printf(" -p %s=%.5g", calib_free[i].cf_name, v);
		}
		printf("\n");
		if (cn >= c && lambda > 1e4)
			break;
		if (cn < c && c - cn < 1e-3 * c) {
			c = cn;
			break;
		}
		if (cn < c)
			c = cn;
	}
	calib_to_params(u, p);
	return 0;
}

static void
calib_print_params(const struct model_params *p)
{
	size_t	i;
	double	v;

	printf("fitted parameters (paste into model_params_default()):\n");
	for (i = 0; i < calib_nfree; i++) {
		calib_param_get(p, calib_free[i].cf_name, &v);
		printf("  %-16s %-10.5g (range %g-%g%s)%s\n",
		    calib_free[i].cf_name, v, calib_free[i].cf_lo,
		    calib_free[i].cf_hi, calib_free[i].cf_deg ? ", periodic" :
		    "", !calib_free[i].cf_deg &&
		    (v < calib_free[i].cf_lo * 1.02 ||
		    v > calib_free[i].cf_hi / 1.02) ? "  AT A BOUND" : "");
	}
}

static void
calib_print_residuals(const struct calib_fig mean[CALIB_NMETH])
{
	static const char	*cell[] = { "peak", "work", "X53 peak",
	    "X53 relax", "X53 plateau" };
	double			 r[CALIB_NRES], ss = 0;
	int			 k, j;

	calib_residuals(mean, r);
	for (k = 0; k < CALIB_NMETH; k++) {	/* print them unweighted */
		r[k * 5] /= CALIB_TABLE1_W;
		r[k * 5 + 1] /= CALIB_TABLE1_W;
	}
	printf("residuals (model - paper) / SD (r1 peak, work: / 5%% of the "
	    "value); shapes: hinge / scale / %g (0 when the observation "
	    "holds):\n", calib_shape_w);
	for (k = 0; k < CALIB_NMETH; k++) {
		printf("  %-16s", calib_targets[k].ct_name);
		for (j = 0; j < 5; j++) {
			printf(" %s %+.2f", cell[j], r[k * 5 + j]);
			ss += r[k * 5 + j] * r[k * 5 + j];
		}
		printf("\n");
	}
	ss += r[CALIB_NMETH * 5] * r[CALIB_NMETH * 5];
	printf("  onset %+.2f\n", r[CALIB_NMETH * 5]);
	for (k = 0; k < CALIB_NMETH; k++) {
		printf("  %-16s", calib_targets[k].ct_name);
		for (j = 0; j < CALIB_NSHAPE / CALIB_NMETH; j++) {
			double	v = r[CALIB_NMETH * 5 + 1 +
			    k * (CALIB_NSHAPE / CALIB_NMETH) + j];

			printf(" %s %+.2f;", calib_shape_name[j], v);
			ss += v * v;
		}
		printf("\n");
	}
	printf("  sum of squares %.2f\n", ss);
}

static double
calib_now_s(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static int
calib_eval(const struct model_params *p, int nrep)
{
	struct calib_fig	mean[CALIB_NMETH], sd[CALIB_NMETH];
	double			t0 = calib_now_s();

	if (calib_campaign(p, nrep, mean, sd) == -1) {
		fprintf(stderr, "calibrate: a trial failed\n");
		return -1;
	}
	calib_print(mean, sd);
	calib_print_residuals(mean);
	printf("(%d trials per method, %.2f s)\n", nrep, calib_now_s() - t0);
	return 0;
}

/* Time trials of each method: wall time per trial and real-time factor. */
static int
calib_time(void)
{
	struct calib_rec	 r;
	struct calib_fig	 fig;
	struct model		*m;
	double			 t0, el, sim;
	int			 k, j, reps = 5;

	if (calib_rec_alloc(&r) == -1 || (m = model_create(NULL,
	    calib_seed)) == NULL) {
		calib_rec_free(&r);
		return -1;
	}
	for (k = 0; k < CALIB_NMETH; k++) {
		t0 = calib_now_s();
		sim = (double)model_time_ns(m);
		for (j = 0; j < reps; j++)
			if (calib_trial(m, &calib_targets[k].ct_spec,
			    (uint32_t)j, &r, &fig) == -1)
				break;
		el = (calib_now_s() - t0) / reps;
		sim = ((double)model_time_ns(m) - sim) * 1e-9 / reps;
		printf("%-16s %.1f ms per trial (%.0f s simulated, %.0fx real "
		    "time)\n", calib_targets[k].ct_name, el * 1e3, sim,
		    sim / el);
	}
	model_destroy(m);
	calib_rec_free(&r);
	return 0;
}

/* Print one trial's series, one line per second: t, probe, force, X53. */
static int
calib_dump(const struct model_params *p, int k)
{
	struct calib_rec	 r;
	struct calib_fig	 fig;
	struct model		*m;
	size_t			 i, j = 0, d = 0;
	int			 rc = -1;

	if (calib_rec_alloc(&r) == -1 || (m = model_create(p,
	    calib_seed)) == NULL) {
		calib_rec_free(&r);
		return -1;
	}
	if (calib_trial(m, &calib_targets[k].ct_spec, (uint32_t)(k *
	    CALIB_NREP), &r, &fig) == -1)
		goto done;
	printf("# %s: t_s probe_mm force_n x53_mm x13_mm y53_mm\n",
	    calib_targets[k].ct_name);
	for (i = 0; i < r.cr_nf; i += 500) {
		while (j + 1 < r.cr_np && r.cr_pt[j + 1] <= r.cr_ft[i])
			j++;
		while (d + 1 < r.cr_nd && r.cr_dt[d + 1] <= r.cr_ft[i])
			d++;
		printf("%7.2f %6.2f %6.3f %6.3f %6.3f %6.3f\n",
		    (double)(r.cr_ft[i] - r.cr_t0) * 1e-9, r.cr_p[j], r.cr_f[i],
		    r.cr_x[d], r.cr_xr[0][d], r.cr_y[d]);
	}
	rc = 0;
done:
	model_destroy(m);
	calib_rec_free(&r);
	return rc;
}

/* A count of samples per method from option -opt: 1..CALIB_NREP. */
static int
calib_reps(int opt, const char *arg, int *out)
{
	int	n = atoi(arg);

	if (n < 1 || n > CALIB_NREP) {
		fprintf(stderr, "calibrate: -%c 1..%d\n", opt, CALIB_NREP);
		return -1;
	}
	*out = n;
	return 0;
}

int
main(int argc, char *argv[])
{
	struct model_params	 p;
	const char		*why;
	char			*eq, *end;
	double			 v;
	int			 ch, mode = 'c', nrep = CALIB_NREP, dump = 0;
	int			 iters = 30;

	model_params_default(&p);
	while ((ch = getopt(argc, argv, "d:eh:i:m:n:op:sS:tw:")) != -1) {
		switch (ch) {
		case 'd':
			mode = ch;
			dump = atoi(optarg);
			if (dump < 0 || dump >= CALIB_NMETH) {
				fprintf(stderr, "calibrate: -d 0..%d\n",
				    CALIB_NMETH - 1);
				return 2;
			}
			break;
		case 'e':
		case 't':
			mode = ch;
			break;
		case 'h':
			calib_hstep = atof(optarg);
			if (!(calib_hstep > 0 && calib_hstep < 2)) {
				fprintf(stderr, "calibrate: -h 0..2\n");
				return 2;
			}
			break;
		case 'i':
			iters = atoi(optarg);
			break;
		case 'm':
			if (calib_reps('m', optarg, &calib_fit_nrep) == -1)
				return 2;
			break;
		case 'w':
			calib_shape_w = atof(optarg);
			if (!(calib_shape_w > 0)) {
				fprintf(stderr, "calibrate: -w > 0\n");
				return 2;
			}
			break;
		case 's':	/* the default */
			break;
		case 'o':
			calib_free = calib_free_old;
			calib_nfree = sizeof(calib_free_old) /
			    sizeof(calib_free_old[0]);
			break;
		case 'S':
			calib_seed = strtoull(optarg, NULL, 0);
			break;
		case 'n':
			if (calib_reps('n', optarg, &nrep) == -1)
				return 2;
			break;
		case 'p':
			if ((eq = strchr(optarg, '=')) == NULL) {
				fprintf(stderr, "calibrate: -p name=value\n");
				return 2;
			}
			*eq++ = '\0';
			errno = 0;
			v = strtod(eq, &end);
			if (errno != 0 || end == eq || *end != '\0' ||
			    model_params_set(&p, optarg, v) == -1) {
				fprintf(stderr, "calibrate: bad -p %s\n",
				    optarg);
				return 2;
			}
			break;
		default:
			fprintf(stderr, "usage: calibrate [-e | -t | -d method] [-s | -o] [-S seed] [-h step] [-i iters] [-m fit_reps] [-n reps] [-w shape_w] "
			    "[-p name=value ...]\n");
			return 2;
		}
	}
	if (model_params_check(&p, &why) == -1) {
		fprintf(stderr, "calibrate: parameter %s out of range\n", why);
		return 2;
	}
	if (mode == 'd')
		return calib_dump(&p, dump) == -1 ? 1 : 0;
	if (mode == 'c') {
		if (calib_fit(&p, iters) == -1) {
			fprintf(stderr, "calibrate: the fit failed\n");
			return 1;
		}
		calib_print_params(&p);
	}
	if (mode == 'e' || mode == 'c')
		return calib_eval(&p, nrep) == -1 ? 1 : 0;
	return calib_time() == -1 ? 1 : 0;
}
