/*
 * http_svg.c -- plots drawn by the daemon as SVG: one trial's force
 * against time, a campaign's force profiles overlaid by method (the
 * paper's Fig. 7(b)) and its X (Fig. 11(b)) or Y displacement at [1,3] and
 * [5,3].
 *
 * Borrows struct http (the connection pool).  Design notes:
 * (1) Every series is decimated in the database (a stride that leaves at
 *     most HTTP_SVG_POINTS rows per trial), so a plot of a whole campaign
 *     stays a few hundred kilobytes whatever the sampling rate.
 * (2) Time is seconds from the trial's insertion start (t_insert_ns), so
 *     the trials of a campaign line up as the paper plots them.  The
 *     displacements end where the retraction starts, as the paper's
 *     Figs. 9-11 do: pulled out, the probe drags the box off its bearing
 *     (model/README.md), tens of mm that would flatten the rest.
 * (3) Colours are by method index, the same palette as the page.
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <microhttpd.h>

#include "http_int.h"
#include "log.h"

#define HTTP_SVG_POINTS		600	/* per trial (1) */
#define HTTP_SVG_MAXTRIALS	256
#define HTTP_SVG_W		760
#define HTTP_SVG_H		420
#define HTTP_SVG_ML		64	/* margins: left, right, top, bottom */
#define HTTP_SVG_MR		200
#define HTTP_SVG_MT		36
#define HTTP_SVG_MB		48

/* (3) */
static const char *const http_svg_colours[] = {
	"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
	"#e377c2", "#17becf"
};

struct http_svg_line {
	int	 sl_colour;
	int	 sl_dashed;
	size_t	 sl_n;
	double	*sl_x, *sl_y;
};

struct http_svg {
	struct http_svg_line	 sv_line[HTTP_SVG_MAXTRIALS * 2];
	int			 sv_nline;
	char			 sv_legend[8][64];	/* by colour */
	char			 sv_dash_legend[2][32];
	double			 sv_x0, sv_x1, sv_y0, sv_y1;
};

static void
http_svg_free(struct http_svg *sv)
{
	int	i;

	if (sv == NULL)
		return;
	for (i = 0; i < sv->sv_nline; i++) {
		free(sv->sv_line[i].sl_x);
		free(sv->sv_line[i].sl_y);
	}
	free(sv);
}

static int
http_col(struct query *q, const char *name)
{
	int	i;

	for (i = 0; i < query_ncols(q); i++)
		if (strcmp(query_col_name(q, i), name) == 0)
			return i;
	return -1;
}

/*
 * Load one trial's series (query rows with t_ns and the value columns
 * vcols[0..nv)) as nv lines, decimated (1), time from t0_ns (2).
 * @retval 0 / -1
 */
static int
http_svg_load(struct http_svg *sv, struct query *q, enum query_id rows,
    enum query_id count, int64_t trial, int64_t t0_ns, int64_t t1_ns,
    const char *const *vcols, int nv, int colour)
{
	struct query_arg	 cargs[3] = { QUERY_INT(trial),
	    QUERY_INT(INT64_MIN), QUERY_INT(t1_ns) };
	struct http_svg_line	*l[2];
	int64_t			 n, stride;
	size_t			 cap;
	int			 rc, k, it, iv[2];

	if (nv > 2 || sv->sv_nline + nv > HTTP_SVG_MAXTRIALS * 2)
		return 0;
	if ((n = query_count(q, count, cargs, 3)) < 0)
		return -1;
	stride = n > HTTP_SVG_POINTS ? (n + HTTP_SVG_POINTS - 1) /
	    HTTP_SVG_POINTS : 1;
	cap = (size_t)(n / stride + 2);
	for (k = 0; k < nv; k++) {
		l[k] = &sv->sv_line[sv->sv_nline++];
		l[k]->sl_colour = colour;
		l[k]->sl_dashed = k == 1;
		l[k]->sl_x = calloc(cap, sizeof(double));
		l[k]->sl_y = calloc(cap, sizeof(double));
		if (l[k]->sl_x == NULL || l[k]->sl_y == NULL)
			return -1;
	}
	{
		struct query_arg	args[4] = { QUERY_INT(trial),
		    QUERY_INT(INT64_MIN), QUERY_INT(t1_ns),
		    QUERY_INT(stride) };

		if (query_start(q, rows, args, 4) == -1)
			return -1;
	}
	it = http_col(q, "t_ns");
	for (k = 0; k < nv; k++)
		if ((iv[k] = http_col(q, vcols[k])) < 0 || it < 0) {
			query_end(q);
			return -1;
		}
	while ((rc = query_step(q)) == 1) {
		for (k = 0; k < nv; k++) {
			if (l[k]->sl_n >= cap ||
			    query_col_type(q, iv[k]) == QUERY_T_NULL)
				continue;
			l[k]->sl_x[l[k]->sl_n] = (double)(query_col_int(q, it) -
			    t0_ns) * 1e-9;
			l[k]->sl_y[l[k]->sl_n] = query_col_real(q, iv[k]);
			l[k]->sl_n++;
		}
	}
	return rc == -1 ? -1 : 0;
}

/* Round a span to a tick step of 1, 2 or 5 times a power of ten. */
static double
http_svg_step(double span)
{
	double	p, f;

	if (!(span > 0))
		return 1;
	p = pow(10, floor(log10(span / 5)));
	f = span / 5 / p;
	return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * p;
}

static void
http_svg_draw(struct http_svg *sv, struct http_buf *b, const char *title,
    const char *xlabel, const char *ylabel)
{
	const double	pw = HTTP_SVG_W - HTTP_SVG_ML - HTTP_SVG_MR;
	const double	ph = HTTP_SVG_H - HTTP_SVG_MT - HTTP_SVG_MB;
	double		x0 = INFINITY, x1 = -INFINITY, y0 = 0, y1 = -INFINITY;
	double		step, v, sx, sy;
	size_t		j;
	int		i, npts = 0;

	for (i = 0; i < sv->sv_nline; i++)
		for (j = 0; j < sv->sv_line[i].sl_n; j++) {
			x0 = fmin(x0, sv->sv_line[i].sl_x[j]);
			x1 = fmax(x1, sv->sv_line[i].sl_x[j]);
			y0 = fmin(y0, sv->sv_line[i].sl_y[j]);
			y1 = fmax(y1, sv->sv_line[i].sl_y[j]);
		}
	if (!isfinite(x0) || !(x1 > x0)) {
		x0 = 0;
		x1 = 1;
	}
	if (!isfinite(y1) || !(y1 > y0))
		y1 = y0 + 1;
	y1 += (y1 - y0) * 0.05;
	sx = pw / (x1 - x0);
	sy = ph / (y1 - y0);
	http_buf_add(b, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
	    "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" "
	    "height=\"%d\" viewBox=\"0 0 %d %d\" font-family=\"sans-serif\" "
	    "font-size=\"12\">\n<rect width=\"100%%\" height=\"100%%\" "
	    "fill=\"white\"/>\n<text x=\"%d\" y=\"22\" font-size=\"14\">%s"
	    "</text>\n", HTTP_SVG_W, HTTP_SVG_H, HTTP_SVG_W, HTTP_SVG_H,
	    HTTP_SVG_ML, title);
	/* axes and ticks */
	http_buf_add(b, "<g stroke=\"#888\" fill=\"none\"><rect x=\"%d\" "
	    "y=\"%d\" width=\"%.0f\" height=\"%.0f\"/></g>\n", HTTP_SVG_ML,
	    HTTP_SVG_MT, pw, ph);
	step = http_svg_step(x1 - x0);
	for (v = ceil(x0 / step) * step; v <= x1 + 1e-9; v += step)
		http_buf_add(b, "<text x=\"%.1f\" y=\"%d\" text-anchor=\"middle\">"
		    "%g</text>\n", HTTP_SVG_ML + (v - x0) * sx,
		    HTTP_SVG_H - HTTP_SVG_MB + 16, fabs(v) < step * 1e-6 ? 0 : v);
	step = http_svg_step(y1 - y0);
	for (v = ceil(y0 / step) * step; v <= y1 + 1e-12; v += step)
		http_buf_add(b, "<text x=\"%d\" y=\"%.1f\" text-anchor=\"end\">"
		    "%g</text><line x1=\"%d\" x2=\"%.0f\" y1=\"%.1f\" y2=\"%.1f\" "
		    "stroke=\"#eee\"/>\n", HTTP_SVG_ML - 6,
		    HTTP_SVG_MT + ph - (v - y0) * sy + 4,
		    fabs(v) < step * 1e-6 ? 0 : v, HTTP_SVG_ML,
		    HTTP_SVG_ML + pw, HTTP_SVG_MT + ph - (v - y0) * sy,
		    HTTP_SVG_MT + ph - (v - y0) * sy);
	http_buf_add(b, "<text x=\"%.0f\" y=\"%d\" text-anchor=\"middle\">%s"
	    "</text>\n<text transform=\"translate(16 %.0f) rotate(-90)\" "
	    "text-anchor=\"middle\">%s</text>\n", HTTP_SVG_ML + pw / 2,
	    HTTP_SVG_H - 10, xlabel, HTTP_SVG_MT + ph / 2, ylabel);
	/* the lines */
	for (i = 0; i < sv->sv_nline; i++) {
		struct http_svg_line *l = &sv->sv_line[i];

		if (l->sl_n == 0)
			continue;
		http_buf_add(b, "<polyline class=\"series\" fill=\"none\" "
		    "stroke=\"%s\" stroke-width=\"1.2\"%s data-n=\"%zu\" "
		    "points=\"", http_svg_colours[l->sl_colour % 8],
		    l->sl_dashed ? " stroke-dasharray=\"5 3\"" : "", l->sl_n);
		for (j = 0; j < l->sl_n; j++)
			http_buf_add(b, "%s%.1f,%.1f", j > 0 ? " " : "",
			    HTTP_SVG_ML + (l->sl_x[j] - x0) * sx,
			    HTTP_SVG_MT + ph - (l->sl_y[j] - y0) * sy);
		http_buf_add(b, "\"/>\n");
		npts += (int)l->sl_n;
	}
	/* the legend */
	for (i = 0, j = 0; i < 8; i++) {
		if (sv->sv_legend[i][0] == '\0')
			continue;
		http_buf_add(b, "<line x1=\"%d\" x2=\"%d\" y1=\"%zu\" y2=\"%zu\" "
		    "stroke=\"%s\" stroke-width=\"2\"/><text x=\"%d\" y=\"%zu\">"
		    "%s</text>\n", HTTP_SVG_W - HTTP_SVG_MR + 12,
		    HTTP_SVG_W - HTTP_SVG_MR + 36, HTTP_SVG_MT + 8 + j * 18,
		    HTTP_SVG_MT + 8 + j * 18, http_svg_colours[i],
		    HTTP_SVG_W - HTTP_SVG_MR + 42, HTTP_SVG_MT + 12 + j * 18,
		    sv->sv_legend[i]);
		j++;
	}
	for (i = 0; i < 2; i++) {
		if (sv->sv_dash_legend[i][0] == '\0')
			continue;
		http_buf_add(b, "<line x1=\"%d\" x2=\"%d\" y1=\"%zu\" y2=\"%zu\" "
		    "stroke=\"#444\"%s/><text x=\"%d\" y=\"%zu\">%s</text>\n",
		    HTTP_SVG_W - HTTP_SVG_MR + 12, HTTP_SVG_W - HTTP_SVG_MR + 36,
		    HTTP_SVG_MT + 8 + j * 18, HTTP_SVG_MT + 8 + j * 18,
		    i == 1 ? " stroke-dasharray=\"5 3\"" : "",
		    HTTP_SVG_W - HTTP_SVG_MR + 42, HTTP_SVG_MT + 12 + j * 18,
		    sv->sv_dash_legend[i]);
		j++;
	}
	if (npts == 0)
		http_buf_add(b, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\" "
		    "fill=\"#888\">no data</text>\n", HTTP_SVG_ML + pw / 2,
		    HTTP_SVG_MT + ph / 2);
	http_buf_add(b, "</svg>\n");
}

static enum MHD_Result
http_svg_reply(struct http_req *rq, struct MHD_Connection *c,
    struct http_buf *b)
{
	struct MHD_Response	*r;

	if (b->b_err) {
		free(b->b_s);
		return http_reply_json(rq, c, 500, NULL);
	}
	r = MHD_create_response_from_buffer(b->b_len, b->b_s,
	    MHD_RESPMEM_MUST_FREE);
	if (r == NULL) {
		free(b->b_s);
		return MHD_NO;
	}
	MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE,
	    "image/svg+xml");
	MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
	return http_queue(rq, c, MHD_HTTP_OK, r);
}

/* The trials to draw: one (trial) or a campaign's completed ones. */
struct http_svg_trial {
	int64_t	st_id;
	int64_t	st_t0_ns;
	int64_t	st_retract_ns;	/* INT64_MAX: none recorded */
	int	st_midx;
};

/*
 * Collect the trials: by trial id (campaign 0) or the completed trials of
 * campaign.  @retval the count, 0 for none found, -1 on error
 */
static int
http_svg_trials(struct query *q, int64_t trial, int64_t campaign,
    struct http_svg_trial *out, int max, struct http_svg *sv)
{
	struct query_arg	one = QUERY_INT(trial);
	struct query_arg	args[5] = { QUERY_INT(campaign), QUERY_NULL,
	    QUERY_TEXT("completed"), QUERY_INT(max), QUERY_INT(0) };
	int			rc, n = 0, iid, it0, its, itr, im, imeth, isp,
				istk;

	if (campaign == 0)
		rc = query_start(q, QUERY_TRIAL, &one, 1);
	else
		rc = query_start(q, QUERY_TRIALS, args, 5);
	if (rc == -1)
		return -1;
	iid = http_col(q, "id");
	it0 = http_col(q, "t_insert_ns");
	its = http_col(q, "t_start_ns");
	itr = http_col(q, "t_retract_ns");
	im = http_col(q, "method_idx");
	imeth = http_col(q, "method");
	isp = http_col(q, "speed_mm_s");
	istk = http_col(q, "stroke_mm");
	while (n < max && (rc = query_step(q)) == 1) {
		int	midx = (int)query_col_int(q, im) & 7;

		out[n].st_id = query_col_int(q, iid);
		out[n].st_t0_ns = query_col_type(q, it0) != QUERY_T_NULL ?
		    query_col_int(q, it0) : query_col_int(q, its);
		out[n].st_retract_ns = itr >= 0 && query_col_type(q, itr) !=
		    QUERY_T_NULL ? query_col_int(q, itr) : INT64_MAX;
		out[n].st_midx = midx;
		if (sv->sv_legend[midx][0] == '\0') {
			if (strcmp(query_col_text(q, imeth, NULL), "direct") == 0)
				snprintf(sv->sv_legend[midx],
				    sizeof(sv->sv_legend[midx]), "direct %g mm/s",
				    query_col_real(q, isp));
			else
				snprintf(sv->sv_legend[midx],
				    sizeof(sv->sv_legend[midx]), "reciprocal "
				    "%g mm/s x %g mm", query_col_real(q, isp),
				    query_col_real(q, istk));
		}
		n++;
	}
	query_end(q);
	return rc == -1 ? -1 : n;
}

/*
 * Draw the force (disp 0), X (disp 1) or Y (disp 2) at [1,3],[5,3] of a
 * trial or a campaign.
 */
static enum MHD_Result
http_svg_plot(struct http_req *rq, struct MHD_Connection *c, int64_t trial,
    int64_t campaign, int disp)
{
	static const char *const force_cols[] = { "force_n" };
	static const char *const disp_cols[2][2] = {
		{ "x_5_3", "x_1_3" }, { "y_5_3", "y_1_3" }
	};
	const char		*axis = disp == 2 ? "Y" : "X";
	struct http_svg_trial	*tr = NULL;
	struct http_svg		*sv = NULL;
	struct http_buf		 b;
	struct query		*q;
	struct query_arg	 id = QUERY_INT(campaign);
	char			 title[128], ylabel[32];
	int			 n, i, exists = 1;

	memset(&b, 0, sizeof(b));
	if ((q = http_db_get(rq->rq_h)) == NULL)
		return http_reply_error(rq, c, 503, "unavailable",
		    "the database cannot be opened");
	sv = calloc(1, sizeof(*sv));
	tr = calloc(HTTP_SVG_MAXTRIALS, sizeof(*tr));
	if (sv == NULL || tr == NULL)
		goto fail;
	if (campaign != 0) {
		exists = query_start(q, QUERY_CAMPAIGN, &id, 1) == 0 &&
		    query_step(q) == 1;
		query_end(q);
	}
	n = exists ? http_svg_trials(q, trial, campaign, tr,
	    HTTP_SVG_MAXTRIALS, sv) : 0;
	if (n == -1)
		goto fail;
	if (!exists || (campaign == 0 && n == 0)) {
		http_db_put(rq->rq_h, q);
		http_svg_free(sv);
		free(tr);
		return http_reply_error(rq, c, MHD_HTTP_NOT_FOUND, "not_found",
		    campaign != 0 ? "no such campaign" : "no such trial");
	}
	for (i = 0; i < n; i++)
		if (http_svg_load(sv, q, disp ? QUERY_DISP : QUERY_FORCE,
		    disp ? QUERY_DISP_COUNT : QUERY_FORCE_COUNT, tr[i].st_id,
		    tr[i].st_t0_ns, disp ? tr[i].st_retract_ns : INT64_MAX,
		    disp ? disp_cols[disp - 1] : force_cols, disp ? 2 : 1,
		    tr[i].st_midx) == -1)
			goto fail;
	http_db_put(rq->rq_h, q);
	q = NULL;
	if (disp) {
		snprintf(sv->sv_dash_legend[0], sizeof(sv->sv_dash_legend[0]),
		    "%s at [5,3]", axis);
		snprintf(sv->sv_dash_legend[1], sizeof(sv->sv_dash_legend[1]),
		    "%s at [1,3]", axis);
	}
	snprintf(ylabel, sizeof(ylabel), "%s displacement (mm)", axis);
	if (campaign != 0)
		snprintf(title, sizeof(title), "campaign %" PRId64 ": %s%s, %d "
		    "completed trials", campaign, disp ? axis : "force",
		    disp ? " displacement" : "", n);
	else
		snprintf(title, sizeof(title), "trial %" PRId64 ": force", trial);
	http_svg_draw(sv, &b, title, "time from insertion start (s)", disp ?
	    ylabel : "force (N)");
	http_svg_free(sv);
	free(tr);
	return http_svg_reply(rq, c, &b);
fail:
	if (q != NULL)
		log_warnx("http: svg: %s", query_errmsg(q));
	http_db_put(rq->rq_h, q);
	http_svg_free(sv);
	free(tr);
	free(b.b_s);
	return http_reply_json(rq, c, 500, NULL);
}

enum MHD_Result
http_get_trial_svg(struct http_req *rq, struct MHD_Connection *c)
{
	return http_svg_plot(rq, c, rq->rq_id, 0, 0);
}

enum MHD_Result
http_get_campaign_svg(struct http_req *rq, struct MHD_Connection *c)
{
	return http_svg_plot(rq, c, 0, rq->rq_id, 0);
}

/* ?axis=x (the default, Fig. 11(b)) or y. */
enum MHD_Result
http_get_campaign_disp_svg(struct http_req *rq, struct MHD_Connection *c)
{
	const char	*a = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND,
			    "axis");

	if (a != NULL && strcmp(a, "x") != 0 && strcmp(a, "y") != 0)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "axis: x or y");
	return http_svg_plot(rq, c, 0, rq->rq_id, a != NULL &&
	    strcmp(a, "y") == 0 ? 2 : 1);
}
