/*
 * report.c -- print a campaign's per-method results beside the paper's.
 *
 * Reads the completed trials through store_trial_results() and reduces them
 * with analysis_mean_sd(); pure formatting otherwise.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "analysis.h"
#include "report.h"
#include "store.h"

#define REPORT_MAX_METHODS	8
#define REPORT_MAX_TRIALS	128
#define REPORT_NFIG		5	/* peak, work, x53 peak, relax, plateau */

struct report_method {
	char	rm_label[48];
	int	rm_n;
	double	rm_v[REPORT_NFIG][REPORT_MAX_TRIALS];
	int	rm_used;
	char	rm_method[16];
	double	rm_speed;
	double	rm_stroke, rm_depth, rm_hold;	/* mm, mm, s */
};

struct report_acc {
	struct report_method	ra_m[REPORT_MAX_METHODS];
};

/* The paper's Tables I and II (section III): mean, SD (NAN: not given). */
static const struct report_paper {
	const char	*rp_method;
	double		 rp_speed_mm_s;
	double		 rp_mean[REPORT_NFIG];
	double		 rp_sd[REPORT_NFIG];
} report_paper[] = {
	{ "direct", 1.0, { 0.69, 25.23, 3.68, 1.78, 3.63 },
	    { 0.04, 0.73, 0.28, 0.13, 0.25 } },
	{ "reciprocal", 4.0, { 0.56, 19.69, 3.53, 1.65, 2.92 },
	    { 0.08, 0.97, 0.19, 0.09, 0.14 } },
	{ "reciprocal", 1.0, { 0.37, 12.92, 2.96, 2.29, 2.24 },
	    { NAN, NAN, 0.21, 0.18, 0.17 } },
};

static void
report_add(const struct store_trial_row *r, void *arg)
{
	struct report_acc	*ra = arg;
	struct report_method	*m;
	int			 i;

	if (r->method_idx < 0 || r->method_idx >= REPORT_MAX_METHODS)
		return;
	/*
	 * Its method index's slot, unless that holds another method (a lab's
	 * handed-over share runs one method as its index 0): then the slot of
	 * the same method, speed and stroke, or a free one.
	 */
	m = &ra->ra_m[r->method_idx];
	for (i = 0; m->rm_used && (strcmp(m->rm_method, r->method) != 0 ||
	    m->rm_speed != r->speed_mm_s || m->rm_stroke != r->stroke_mm); i++) {
		if (i == REPORT_MAX_METHODS)
			return;
		m = &ra->ra_m[i];
	}
	if (!m->rm_used) {
		m->rm_used = 1;
		snprintf(m->rm_method, sizeof(m->rm_method), "%s", r->method);
		m->rm_speed = r->speed_mm_s;
		m->rm_stroke = r->stroke_mm;
		m->rm_depth = r->depth_mm;
		m->rm_hold = r->hold_s;
		if (strcmp(r->method, "direct") == 0)
			snprintf(m->rm_label, sizeof(m->rm_label),
			    "direct, %g mm/s", r->speed_mm_s);
		else
			snprintf(m->rm_label, sizeof(m->rm_label),
			    "reciprocal, %g mm/s x %g mm", r->speed_mm_s,
			    r->stroke_mm);
	}
	if (m->rm_n >= REPORT_MAX_TRIALS)
		return;
	m->rm_v[0][m->rm_n] = r->peak_force_n;
	m->rm_v[1][m->rm_n] = r->work_mj;
	m->rm_v[2][m->rm_n] = r->x53_peak_mm;
	m->rm_v[3][m->rm_n] = r->x53_relax_mm;
	m->rm_v[4][m->rm_n] = r->x53_plateau_mm;
	m->rm_n++;
}

/*
 * The paper's row for a method run as the paper ran it: the same method
 * and speed, 5 mm strokes, 70 mm deep, a 30 s hold.  Anything else has no
 * "paper" row (its values would not compare).
 */
static const struct report_paper *
report_find_paper(const struct report_method *m)
{
	size_t	i;

	if (fabs(m->rm_depth - 70.0) > 1e-9 || fabs(m->rm_hold - 30.0) > 1e-9 ||
	    (strcmp(m->rm_method, "reciprocal") == 0 &&
	    fabs(m->rm_stroke - 5.0) > 1e-9))
		return NULL;
	for (i = 0; i < sizeof(report_paper) / sizeof(report_paper[0]); i++)
		if (strcmp(report_paper[i].rp_method, m->rm_method) == 0 &&
		    fabs(report_paper[i].rp_speed_mm_s - m->rm_speed) < 1e-9)
			return &report_paper[i];
	return NULL;
}

static void
report_cell(FILE *out, double mean, double sd, int prec)
{
	char	buf[32];

	if (isnan(mean))
		snprintf(buf, sizeof(buf), "-");
	else if (isnan(sd))
		snprintf(buf, sizeof(buf), "%.*f", prec, mean);
	else
		snprintf(buf, sizeof(buf), "%.*f +- %.*f", prec, mean, prec, sd);
	fprintf(out, " %15s", buf);
}

int
report_campaign(struct store *st, int64_t id, FILE *out)
{
	static const char *const fig[REPORT_NFIG] = {
		"peak N", "work mJ", "X[5,3] peak", "X[5,3] relax",
		"X[5,3] plateau"
	};
	static const int prec[REPORT_NFIG] = { 3, 2, 2, 2, 2 };
	static struct report_acc	 ra;	/* large; one report at a time */
	const struct report_paper	*p, *pd0 = NULL;
	struct report_method		*m, *d0 = NULL;
	double				 mean, sd, dmean[REPORT_NFIG];
	int				 i, k;

	memset(&ra, 0, sizeof(ra));
	if (store_trial_results(st, id, report_add, &ra) == -1)
		return -1;
	fprintf(out, "\ncampaign %lld: completed trials per method (model) and "
	    "the paper's values\n", (long long)id);
	fprintf(out, "%-32s %3s", "method", "n");
	for (k = 0; k < REPORT_NFIG; k++)
		fprintf(out, " %15s", fig[k]);
	fprintf(out, "\n");
	for (i = 0; i < REPORT_MAX_METHODS; i++) {
		m = &ra.ra_m[i];
		if (!m->rm_used)
			continue;
		fprintf(out, "%-32s %3d", m->rm_label, m->rm_n);
		for (k = 0; k < REPORT_NFIG; k++) {
			if (analysis_mean_sd(m->rm_v[k], (size_t)m->rm_n, &mean,
			    &sd) == 0)
				mean = sd = NAN;
			report_cell(out, mean, sd, prec[k]);
			if (d0 == NULL && strcmp(m->rm_method, "direct") == 0)
				dmean[k] = mean;
		}
		fprintf(out, "\n");
		p = report_find_paper(m);
		if (d0 == NULL && strcmp(m->rm_method, "direct") == 0) {
			d0 = m;
			pd0 = p;
		}
		if (p != NULL) {
			fprintf(out, "%-32s %3s", "  paper", "");
			for (k = 0; k < REPORT_NFIG; k++)
				report_cell(out, p->rp_mean[k], p->rp_sd[k],
				    prec[k]);
			fprintf(out, "\n");
		}
		if (d0 == NULL || m == d0)
			continue;
		/* The change against direct insertion, as the paper reports it. */
		fprintf(out, "%-32s %3s", "  change vs direct (paper)", "");
		for (k = 0; k < REPORT_NFIG; k++) {
			char	buf[32];
			double	me;

			(void)analysis_mean_sd(m->rm_v[k], (size_t)m->rm_n,
			    &me, &sd);
			if (p != NULL && pd0 != NULL)
				snprintf(buf, sizeof(buf), "%+.0f%% (%+.0f%%)",
				    100 * (me / dmean[k] - 1), 100 *
				    (p->rp_mean[k] / pd0->rp_mean[k] - 1));
			else
				snprintf(buf, sizeof(buf), "%+.0f%%",
				    100 * (me / dmean[k] - 1));
			fprintf(out, " %15s", buf);
		}
		fprintf(out, "\n");
	}
	return 0;
}
