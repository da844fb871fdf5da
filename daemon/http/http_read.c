/*
 * http_read.c -- the API's small reads: GET /status (from the snapshot,
 * with a weak ETag on the state version), and the campaigns, trials,
 * samples, audit log and per-method summary (from the read-only database).
 *
 * Borrows struct http for the snapshot and the connection pool.  Notes:
 * (1) /status is the hot path pollers hit: no JSON library, no database
 *     except one look-up per state version (the campaign that ended last,
 *     so a finished campaign is never taken for an idle gap), one copy.
 * (2) The ETag is W/"<ss_version>": it changes when the state does, not
 *     with the live force, so a poller's 304 means "nothing happened".
 * (3) The answer is built once per publication of the snapshot (ss_gen)
 *     and the response object shared by every request until the next
 *     one (MHD counts its references): pollers between two loop turns
 *     cost one look at the snapshot.
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>
#include <microhttpd.h>

#include "analysis.h"
#include "campaign.h"
#include "http_int.h"
#include "log.h"
#include "probed.h"
#include "status.h"

#define HTTP_SUMMARY_MAX	128	/* trials per method summarised */
#define HTTP_NFIG		5

/* The figures of Tables I and II, in query order (QUERY_RESULTS 5..9). */
static const char *const http_fig_names[HTTP_NFIG] = {
	"peak_force_n", "work_mj", "x53_peak_mm", "x53_relax_mm",
	"x53_plateau_mm"
};

static const char *const http_trial_statuses[] = {
	"pending", "running", "completed", "faulted", "aborted",
	"aborted_safety", "interrupted", NULL
};

static const char *const http_campaign_statuses[] = {
	"queued", "running", "paused", "completed", "failed", "stopped",
	"aborted", NULL
};

static int
http_in_set(const char *s, const char *const *set)
{
	for (; *set != NULL; set++)
		if (strcmp(s, *set) == 0)
			return 1;
	return 0;
}

static void
http_num(char *buf, size_t len, double v, int prec)
{
	if (isfinite(v))
		snprintf(buf, len, "%.*g", prec, v);
	else
		snprintf(buf, len, "null");
}

/* (1): the last ended campaign as JSON, looked up once per version. */
static void
http_last_campaign(struct http *h, uint64_t version, char *out, size_t len)
{
	struct query	*q;
	json_t		*o = NULL;
	char		*s = NULL;

	pthread_mutex_lock(&h->h_last_mtx);
	if (h->h_last_version == version && h->h_last_json[0] != '\0') {
		snprintf(out, len, "%s", h->h_last_json);
		pthread_mutex_unlock(&h->h_last_mtx);
		return;
	}
	pthread_mutex_unlock(&h->h_last_mtx);
	snprintf(out, len, "null");
	if ((q = http_db_get(h)) == NULL)
		return;
	if (query_start(q, QUERY_LAST_ENDED, NULL, 0) == 0 &&
	    query_step(q) == 1)
		o = http_row_json(q);
	http_db_put(h, q);
	if (o != NULL && (s = json_dumps(o, JSON_COMPACT)) != NULL &&
	    strlen(s) < len)
		snprintf(out, len, "%s", s);
	free(s);
	json_decref(o);
	pthread_mutex_lock(&h->h_last_mtx);
	if (strlen(out) < sizeof(h->h_last_json)) {
		snprintf(h->h_last_json, sizeof(h->h_last_json), "%s", out);
		h->h_last_version = version;
	}
	pthread_mutex_unlock(&h->h_last_mtx);
}

/*
 * Every rig of the lab, as a JSON array into out (the top level of
 * /status is the first rig's, for one-rig clients).  @retval 0 / -1
 */
static int
http_status_rigs(const struct status_snap *rigs, int n, char *out, size_t len)
{
	const struct status_snap	*r;
	char				 id[80], kind[40], st[40], why[420];
	char				 next[420], meth[40], ph[40], smp[140];
	char				 err[340], force[32], probe[32];
	size_t				 k = 0;
	int				 i, m;

	if (len < 3)
		return -1;
	out[k++] = '[';
	for (i = 0; i < n; i++) {
		r = &rigs[i];
		if (http_json_text(id, sizeof(id), r->ss_rig_id) == -1 ||
		    http_json_text(kind, sizeof(kind), r->ss_rig_kind) == -1 ||
		    http_json_text(st, sizeof(st), r->ss_state) == -1 ||
		    http_json_text(why, sizeof(why), r->ss_reason) == -1 ||
		    http_json_text(next, sizeof(next), r->ss_action) == -1 ||
		    http_json_text(meth, sizeof(meth), r->ss_method) == -1 ||
		    http_json_text(ph, sizeof(ph), r->ss_trial_id != 0 ?
		    r->ss_phase : "") == -1 ||
		    http_json_text(smp, sizeof(smp), r->ss_sample_id) == -1 ||
		    http_json_text(err, sizeof(err), r->ss_error) == -1)
			return -1;
		http_num(force, sizeof(force), r->ss_last_force_n, 6);
		http_num(probe, sizeof(probe), r->ss_probe_mm, 6);
		m = snprintf(out + k, len - k, "%s{\"id\":%s,\"kind\":%s,"
		    "\"state\":%s,\"reason\":%s,\"next_action\":%s,"
		    "\"campaign_id\":%" PRId64 ",\"trial_id\":%" PRId64 ","
		    "\"method\":%s,\"phase\":%s,\"sample_id\":%s,"
		    "\"done\":%d,\"total\":%d,\"last_force_n\":%s,"
		    "\"probe_mm\":%s,\"safety_latched\":%s,"
		    "\"force_samples\":%" PRId64 ",\"error\":%s}", i ? "," : "",
		    id, kind, st, why, next, r->ss_campaign_id, r->ss_trial_id,
		    meth, ph, smp, r->ss_trials_done, r->ss_trials_total, force,
		    probe, r->ss_safety_latched ? "true" : "false",
		    r->ss_force_samples, err);
		if (m < 0 || (size_t)m >= len - k - 1)
			return -1;
		k += (size_t)m;
	}
	out[k++] = ']';
	out[k] = '\0';
	return 0;
}

/* GET /rigs: {"rigs": [...]} as in /status. */
enum MHD_Result
http_get_rigs(struct http_req *rq, struct MHD_Connection *c)
{
	struct status_snap	 rigs[STATUS_MAX_RIGS];
	char			 body[STATUS_MAX_RIGS * 1400 + 16];
	int			 n;

	n = status_read_all(&rq->rq_h->h_pd->pd_status, rigs, STATUS_MAX_RIGS);
	memcpy(body, "{\"rigs\":", 8);
	if (http_status_rigs(rigs, n, body + 8, sizeof(body) - 10) == -1)
		return http_reply_error(rq, c, 500, "internal", "rigs");
	strcat(body, "}");
	return http_reply(rq, c, MHD_HTTP_OK, "application/json", body,
	    strlen(body));
}

enum MHD_Result
http_get_status(struct http_req *rq, struct MHD_Connection *c)
{
	struct http		*h = rq->rq_h;
	struct MHD_Response	*r, *old;
	struct status_snap	 s, rigs[STATUS_MAX_RIGS];
	enum MHD_Result		 ret;
	const char		*inm;
	char			 rigsj[STATUS_MAX_RIGS * 1400];
	char			 etag[32], tag[28], body[4096 + sizeof(rigsj)], camp[512];
	char			 trial[768], last[512], eta[32], frac[32];
	char			 force[32], probe[32], tp[32], pace[32];
	char			 e1[300], e2[80], e3[40], e4[80], e5[40], e6[40];
	char			 e7[40], e8[400], why[420], next[420];
	int			 n, nrigs;

	status_read(&h->h_pd->pd_status, 0, &s);
	snprintf(tag, sizeof(tag), "\"%" PRIu64 "\"", s.ss_version);
	snprintf(etag, sizeof(etag), "W/%s", tag);
	/* (2) */
	inm = MHD_lookup_connection_value(c, MHD_HEADER_KIND,
	    MHD_HTTP_HEADER_IF_NONE_MATCH);
	if (inm != NULL && (strstr(inm, tag) != NULL ||
	    strcmp(inm, "*") == 0)) {
		r = MHD_create_response_from_buffer(0, NULL,
		    MHD_RESPMEM_PERSISTENT);
		if (r == NULL)
			return MHD_NO;
		MHD_add_response_header(r, MHD_HTTP_HEADER_ETAG, etag);
		MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL,
		    "no-cache");
		return http_queue(rq, c, MHD_HTTP_NOT_MODIFIED, r);
	}
	/* (3) */
	pthread_mutex_lock(&h->h_last_mtx);
	if (h->h_status_resp != NULL && h->h_status_gen == s.ss_gen) {
		rq->rq_status = MHD_HTTP_OK;
		ret = MHD_queue_response(c, MHD_HTTP_OK, h->h_status_resp);
		pthread_mutex_unlock(&h->h_last_mtx);
		return ret;
	}
	pthread_mutex_unlock(&h->h_last_mtx);
	/* every rig, at one generation: the first rig's fields from the same copy */
	nrigs = status_read_all(&h->h_pd->pd_status, rigs, STATUS_MAX_RIGS);
	s = rigs[0];
	snprintf(tag, sizeof(tag), "\"%" PRIu64 "\"", s.ss_version);
	snprintf(etag, sizeof(etag), "W/%s", tag);
	http_last_campaign(h, s.ss_version, last, sizeof(last));
	snprintf(camp, sizeof(camp), "null");
	if (s.ss_campaign_id != 0 &&
	    http_json_text(e1, sizeof(e1), s.ss_campaign_name) != -1 &&
	    http_json_text(e2, sizeof(e2), s.ss_campaign_status) != -1)
		snprintf(camp, sizeof(camp), "{\"id\":%" PRId64 ",\"name\":%s,"
		    "\"status\":%s}", s.ss_campaign_id, e1, e2);
	snprintf(trial, sizeof(trial), "null");
	http_num(tp, sizeof(tp), s.ss_trial_progress, 4);
	if (s.ss_trial_id != 0 &&
	    http_json_text(e3, sizeof(e3), s.ss_method) != -1 &&
	    http_json_text(e4, sizeof(e4), s.ss_sample_id) != -1 &&
	    http_json_text(e5, sizeof(e5), s.ss_phase) != -1)
		snprintf(trial, sizeof(trial), "{\"id\":%" PRId64 ",\"seq\":%d,"
		    "\"method\":%s,\"speed_mm_s\":%.6g,\"stroke_mm\":%.6g,"
		    "\"phase\":%s,\"sample_id\":%s,\"progress\":%s}",
		    s.ss_trial_id, s.ss_trial_seq, e3, s.ss_speed_mm_s,
		    s.ss_stroke_mm, e5, e4, tp);
	if (s.ss_eta_s >= 0)
		http_num(eta, sizeof(eta), s.ss_eta_s, 6);
	else
		snprintf(eta, sizeof(eta), "null");
	if (s.ss_trials_total > 0)
		http_num(frac, sizeof(frac), (double)s.ss_trials_done /
		    (double)s.ss_trials_total, 4);
	else
		snprintf(frac, sizeof(frac), "null");
	if (s.ss_pace > 0)
		http_num(pace, sizeof(pace), s.ss_pace, 4);
	else
		snprintf(pace, sizeof(pace), "null");
	http_num(force, sizeof(force), s.ss_last_force_n, 6);
	http_num(probe, sizeof(probe), s.ss_probe_mm, 6);
	if (http_json_text(e6, sizeof(e6), s.ss_state) == -1 ||
	    http_json_text(e1, sizeof(e1), s.ss_rig_id) == -1 ||
	    http_json_text(e7, sizeof(e7), s.ss_rig_kind) == -1 ||
	    (s.ss_error[0] == '\0' ? snprintf(e8, sizeof(e8), "null") :
	    http_json_text(e8, sizeof(e8), s.ss_error)) == -1 ||
	    http_json_text(e5, sizeof(e5), s.ss_trial_id != 0 ? s.ss_phase :
	    "") == -1 ||
	    http_json_text(why, sizeof(why), s.ss_reason) == -1 ||
	    http_json_text(next, sizeof(next), s.ss_action) == -1)
		return http_reply_error(rq, c, 500, "internal", "status");
	n = snprintf(body, sizeof(body), "{\"version\":\"" PROBED_VERSION "\","
	    "\"state\":%s,\"pausing\":%s,\"reason\":%s,\"next_action\":%s,"
	    "\"pace\":%s,"
	    "\"state_version\":%" PRIu64 ",\"campaign\":%s,"
	    "\"trial\":%s,\"phase\":%s,\"progress\":{\"done\":%d,\"total\":%d,"
	    "\"fraction\":%s},\"eta_s\":%s,\"last_force_n\":%s,"
	    "\"sensor_t_ns\":%" PRId64 ",\"probe_mm\":%s,\"rig\":{\"id\":%s,"
	    "\"kind\":%s},\"force_samples\":%" PRId64 ",\"campaigns_queued\":%d,"
	    "\"error\":%s,\"last_campaign\":%s,\"rigs\":%s}",
	    e6, strcmp(s.ss_state, "pausing") == 0 ? "true" : "false", why,
	    next, pace, s.ss_version, camp, trial, e5, s.ss_trials_done,
	    s.ss_trials_total, frac, eta, force, s.ss_sensor_t_ns, probe, e1,
	    e7, s.ss_force_samples, s.ss_campaigns_queued, e8, last,
	    http_status_rigs(rigs, nrigs, rigsj, sizeof(rigsj)) == 0 ? rigsj :
	    "[]");
	if (n < 0 || (size_t)n >= sizeof(body))
		return http_reply_error(rq, c, 500, "internal",
		    "status too long");
	r = MHD_create_response_from_buffer((size_t)n, body,
	    MHD_RESPMEM_MUST_COPY);
	if (r == NULL)
		return MHD_NO;
	MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE,
	    "application/json");
	MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
	MHD_add_response_header(r, MHD_HTTP_HEADER_ETAG, etag);
	rq->rq_status = MHD_HTTP_OK;
	ret = MHD_queue_response(c, MHD_HTTP_OK, r);
	/* (3): our reference goes to the cache if this is the newest. */
	pthread_mutex_lock(&h->h_last_mtx);
	if (h->h_status_resp == NULL || s.ss_gen > h->h_status_gen) {
		old = h->h_status_resp;
		h->h_status_resp = r;
		h->h_status_gen = s.ss_gen;
		r = old;
	}
	pthread_mutex_unlock(&h->h_last_mtx);
	if (r != NULL)
		MHD_destroy_response(r);
	return ret;
}

/* limit and offset, or a 400 already queued (*ret set, -1). */
static int
http_paging(struct http_req *rq, struct MHD_Connection *c, int64_t *limit,
    int64_t *offset, enum MHD_Result *ret)
{
	if (http_arg_int(c, "limit", 1, HTTP_LIST_MAX, 100, limit) == -1) {
		*ret = http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "limit: an integer 1..1000");
		return -1;
	}
	if (http_arg_int(c, "offset", 0, INT64_MAX / 2, 0, offset) == -1) {
		*ret = http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "offset: a non-negative integer");
		return -1;
	}
	return 0;
}

/*
 * Reply a page of a list: {"total", "limit", "offset", key: rows}; takes
 * ownership of rows (NULL, or total < 0: the query failed, 500).
 */
static enum MHD_Result
http_reply_page(struct http_req *rq, struct MHD_Connection *c, json_t *rows,
    int64_t total, int64_t limit, int64_t offset, const char *key)
{
	if (rows == NULL || total < 0) {
		json_decref(rows);
		return http_reply_json(rq, c, 500, NULL);
	}
	return http_reply_json(rq, c, MHD_HTTP_OK, json_pack("{s:I, s:I, s:I, "
	    "s:o}", "total", (json_int_t)total, "limit", (json_int_t)limit,
	    "offset", (json_int_t)offset, key, rows));
}

enum MHD_Result
http_get_campaigns(struct http_req *rq, struct MHD_Connection *c)
{
	struct query	*q;
	json_t		*a;
	const char	*status;
	int64_t		 limit, offset, total;
	enum MHD_Result	 ret;

	if (http_paging(rq, c, &limit, &offset, &ret) == -1)
		return ret;
	status = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND,
	    "status");
	if (status != NULL && !http_in_set(status, http_campaign_statuses))
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "status: queued, running, paused, "
		    "completed, failed, stopped or aborted");
	if ((q = http_db_get(rq->rq_h)) == NULL)
		return http_reply_error(rq, c, 503, "unavailable",
		    "the database cannot be opened");
	{
		struct query_arg	 args[3] = { QUERY_TEXT(status),
		    QUERY_INT(limit), QUERY_INT(offset) };

		total = query_count(q, QUERY_CAMPAIGNS_COUNT, args, 1);
		a = http_rows_json(q, QUERY_CAMPAIGNS, args, 3);
	}
	http_db_put(rq->rq_h, q);
	return http_reply_page(rq, c, a, total, limit, offset, "campaigns");
}

enum MHD_Result
http_get_campaign(struct http_req *rq, struct MHD_Connection *c)
{
	struct query		*q;
	struct query_arg	 id = QUERY_INT(rq->rq_id);
	struct query_arg	 targs[5] = { QUERY_INT(rq->rq_id), QUERY_NULL,
	    QUERY_NULL, QUERY_INT(HTTP_LIST_MAX * 10), QUERY_INT(0) };
	json_t			*o = NULL, *trials = NULL;
	int			 rc;

	if ((q = http_db_get(rq->rq_h)) == NULL)
		return http_reply_error(rq, c, 503, "unavailable",
		    "the database cannot be opened");
	rc = query_start(q, QUERY_CAMPAIGN, &id, 1) == 0 ? query_step(q) : -1;
	if (rc == 1)
		o = http_row_json(q);
	query_end(q);
	if (o != NULL)
		trials = http_rows_json(q, QUERY_TRIALS, targs, 5);
	http_db_put(rq->rq_h, q);
	if (o == NULL && rc == 0)
		return http_reply_error(rq, c, MHD_HTTP_NOT_FOUND, "not_found",
		    "no such campaign");
	if (o == NULL || trials == NULL) {
		json_decref(o);
		json_decref(trials);
		return http_reply_json(rq, c, 500, NULL);
	}
	json_object_set_new(o, "trials", trials);
	return http_reply_json(rq, c, MHD_HTTP_OK, o);
}

/* One method's trials, gathered for the summary. */
/* A lab: one method's trials on one rig (the summary's by_rig). */
struct http_summary_rig {
	char	sr_rig[33];
	size_t	sr_n;
	double	sr_sum[HTTP_NFIG];
	size_t	sr_nfin[HTTP_NFIG];
};

struct http_summary_method {
	int	sm_used;
	char	sm_method[16];
	double	sm_speed, sm_stroke;
	size_t	sm_n;
	double	sm_v[HTTP_NFIG][HTTP_SUMMARY_MAX];
	struct http_summary_rig sm_rigs[STATUS_MAX_RIGS];
	int	sm_nrigs;
};

/*
 * The method slot of a row: its method index, unless that slot holds
 * another method (a lab's handed-over share runs one method as its index
 * 0): then the slot of the same method, speed and stroke, or a free one.
 */
static int
http_summary_slot(struct http_summary_method *sm, int midx, const char *meth,
    double speed, double stroke)
{
	int	i;

	for (i = -1; i < CAMPAIGN_MAX_METHODS; i++) {
		struct http_summary_method *m = &sm[i < 0 ? midx : i];

		if (!m->sm_used || (strcmp(m->sm_method, meth) == 0 &&
		    m->sm_speed == speed && m->sm_stroke == stroke))
			return i < 0 ? midx : i;
	}
	return -1;
}

/* Count a row's figures into its rig's entry. */
static void
http_summary_rig_add(struct http_summary_method *m, const char *rig,
    const double *v)
{
	struct http_summary_rig	*r = NULL;
	int			 i;

	if (*rig == '\0')
		return;
	for (i = 0; i < m->sm_nrigs && r == NULL; i++)
		if (strcmp(m->sm_rigs[i].sr_rig, rig) == 0)
			r = &m->sm_rigs[i];
	if (r == NULL) {
		if (m->sm_nrigs == STATUS_MAX_RIGS)
			return;
		r = &m->sm_rigs[m->sm_nrigs++];
		snprintf(r->sr_rig, sizeof(r->sr_rig), "%s", rig);
	}
	r->sr_n++;
	for (i = 0; i < HTTP_NFIG; i++)
		if (isfinite(v[i])) {
			r->sr_sum[i] += v[i];
			r->sr_nfin[i]++;
		}
}

/* by_rig: [{"rig", "n", "means": {figure: mean}}] of one method. */
static json_t *
http_summary_by_rig(const struct http_summary_method *m)
{
	const struct http_summary_rig	*r;
	json_t				*a = json_array(), *means;
	int				 i, k;

	for (i = 0; a != NULL && i < m->sm_nrigs; i++) {
		r = &m->sm_rigs[i];
		means = json_object();
		for (k = 0; k < HTTP_NFIG; k++)
			json_object_set_new(means, http_fig_names[k],
			    r->sr_nfin[k] > 0 ? json_real(r->sr_sum[k] /
			    (double)r->sr_nfin[k]) : json_null());
		json_array_append_new(a, json_pack("{s:s, s:I, s:o}", "rig",
		    r->sr_rig, "n", (json_int_t)r->sr_n, "means", means));
	}
	return a;
}

static json_t *
http_stat(const double *v, size_t n, double *mean_out)
{
	double	mean = NAN, sd = NAN;
	size_t	used;

	used = analysis_mean_sd(v, n, &mean, &sd);
	if (used == 0)
		mean = sd = NAN;
	if (used < 2)
		sd = NAN;
	*mean_out = mean;
	return json_pack("{s:o, s:o, s:I}",
	    "mean", isfinite(mean) ? json_real(mean) : json_null(),
	    "sd", isfinite(sd) ? json_real(sd) : json_null(),
	    "n", (json_int_t)used);
}

enum MHD_Result
http_get_summary(struct http_req *rq, struct MHD_Connection *c)
{
	static const int		 ncols = 11;
	struct http_summary_method	*sm = NULL, *m;
	struct query			*q;
	struct query_arg		 id = QUERY_INT(rq->rq_id);
	json_t				*methods = NULL, *jm, *fig, *chg, *st;
	double				 mean[CAMPAIGN_MAX_METHODS][HTTP_NFIG];
	double				 row[HTTP_NFIG];
	int				 rc, exists, i, k, midx, direct = -1;
	char				 label[64];

	if ((q = http_db_get(rq->rq_h)) == NULL)
		return http_reply_error(rq, c, 503, "unavailable",
		    "the database cannot be opened");
	exists = query_start(q, QUERY_CAMPAIGN, &id, 1) == 0 &&
	    query_step(q) == 1;
	query_end(q);
	if (!exists) {
		http_db_put(rq->rq_h, q);
		return http_reply_error(rq, c, MHD_HTTP_NOT_FOUND, "not_found",
		    "no such campaign");
	}
	if ((sm = calloc(CAMPAIGN_MAX_METHODS, sizeof(*sm))) == NULL) {
		http_db_put(rq->rq_h, q);
		return http_reply_json(rq, c, 500, NULL);
	}
	rc = query_start(q, QUERY_RESULTS, &id, 1);
	while (rc == 0 && (rc = query_step(q)) == 1) {
		rc = 0;
		if (query_ncols(q) != ncols)
			break;
		midx = (int)query_col_int(q, 1);
		if (midx < 0 || midx >= CAMPAIGN_MAX_METHODS ||
		    (midx = http_summary_slot(sm, midx, query_col_text(q, 2,
		    NULL), query_col_real(q, 3), query_col_real(q, 4))) < 0)
			continue;
		m = &sm[midx];
		if (!m->sm_used) {
			m->sm_used = 1;
			snprintf(m->sm_method, sizeof(m->sm_method), "%s",
			    query_col_text(q, 2, NULL));
			m->sm_speed = query_col_real(q, 3);
			m->sm_stroke = query_col_real(q, 4);
		}
		if (m->sm_n >= HTTP_SUMMARY_MAX)
			continue;
		for (k = 0; k < HTTP_NFIG; k++)
			m->sm_v[k][m->sm_n] = query_col_type(q, 5 + k) ==
			    QUERY_T_NULL ? NAN : query_col_real(q, 5 + k);
		for (k = 0; k < HTTP_NFIG; k++)
			row[k] = m->sm_v[k][m->sm_n];
		http_summary_rig_add(m, query_col_text(q, 10, NULL), row);
		m->sm_n++;
	}
	http_db_put(rq->rq_h, q);
	if (rc == -1 || (methods = json_array()) == NULL)
		goto fail;
	for (i = 0; i < CAMPAIGN_MAX_METHODS; i++) {
		m = &sm[i];
		if (!m->sm_used)
			continue;
		if (direct == -1 && strcmp(m->sm_method, "direct") == 0)
			direct = i;
		fig = json_object();
		for (k = 0; k < HTTP_NFIG; k++) {
			st = http_stat(m->sm_v[k], m->sm_n, &mean[i][k]);
			json_object_set_new(fig, http_fig_names[k], st);
		}
		if (strcmp(m->sm_method, "direct") == 0)
			snprintf(label, sizeof(label), "direct, %g mm/s",
			    m->sm_speed);
		else
			snprintf(label, sizeof(label), "reciprocal, %g mm/s x "
			    "%g mm", m->sm_speed, m->sm_stroke);
		jm = json_pack("{s:i, s:s, s:s, s:f, s:o, s:I, s:o}",
		    "method_idx", i, "method", m->sm_method, "label", label,
		    "speed_mm_s", m->sm_speed, "stroke_mm",
		    strcmp(m->sm_method, "direct") == 0 ? json_null() :
		    json_real(m->sm_stroke), "n", (json_int_t)m->sm_n,
		    "figures", fig);
		if (jm == NULL || json_array_append_new(methods, jm) == -1)
			goto fail;
		if (m->sm_nrigs > 1)
			json_object_set_new(jm, "by_rig", http_summary_by_rig(m));
	}
	/* The change against direct insertion, in percent of direct. */
	for (i = 0; i < CAMPAIGN_MAX_METHODS; i++) {
		if (!sm[i].sm_used)
			continue;
		chg = json_object();
		for (k = 0; k < HTTP_NFIG; k++) {
			double	d = direct >= 0 ? mean[direct][k] : NAN;
			double	p = (mean[i][k] - d) / fabs(d) * 100.0;

			json_object_set_new(chg, http_fig_names[k],
			    direct >= 0 && i != direct && isfinite(p) ?
			    json_real(p) : json_null());
		}
		for (k = 0; k < (int)json_array_size(methods); k++) {
			jm = json_array_get(methods, (size_t)k);
			if (json_integer_value(json_object_get(jm,
			    "method_idx")) == i)
				json_object_set(jm, "change_vs_direct_pct",
				    chg);
		}
		json_decref(chg);
	}
	free(sm);
	return http_reply_json(rq, c, MHD_HTTP_OK, json_pack("{s:I, s:o, s:o}",
	    "campaign_id", (json_int_t)rq->rq_id, "direct_method_idx",
	    direct >= 0 ? json_integer(direct) : json_null(),
	    "methods", methods));
fail:
	free(sm);
	json_decref(methods);
	return http_reply_json(rq, c, 500, NULL);
}

enum MHD_Result
http_get_trials(struct http_req *rq, struct MHD_Connection *c)
{
	struct query	*q;
	json_t		*a;
	const char	*method, *status;
	int64_t		 limit, offset, camp, total;
	enum MHD_Result	 ret;

	if (http_paging(rq, c, &limit, &offset, &ret) == -1)
		return ret;
	if (http_arg_int(c, "campaign", 1, INT64_MAX, 0, &camp) == -1)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "campaign: a campaign id");
	method = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND,
	    "method");
	if (method != NULL && strcmp(method, "direct") != 0 &&
	    strcmp(method, "reciprocal") != 0)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "method: direct or reciprocal");
	status = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND,
	    "status");
	if (status != NULL && !http_in_set(status, http_trial_statuses))
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "status: pending, running, completed, "
		    "faulted, aborted, aborted_safety or interrupted");
	if ((q = http_db_get(rq->rq_h)) == NULL)
		return http_reply_error(rq, c, 503, "unavailable",
		    "the database cannot be opened");
	{
		struct query_arg	args[5] = { QUERY_NULL, QUERY_TEXT(method),
		    QUERY_TEXT(status), QUERY_INT(limit), QUERY_INT(offset) };

		if (camp != 0) {
			args[0].qa_type = QUERY_T_INT;
			args[0].qa_int = camp;
		}
		total = query_count(q, QUERY_TRIALS_COUNT, args, 3);
		a = http_rows_json(q, QUERY_TRIALS, args, 5);
	}
	http_db_put(rq->rq_h, q);
	return http_reply_page(rq, c, a, total, limit, offset, "trials");
}

/* One row by key, or 404 with what. */
static enum MHD_Result
http_get_one(struct http_req *rq, struct MHD_Connection *c, enum query_id id,
    const struct query_arg *arg, const char *what)
{
	struct query	*q;
	json_t		*o = NULL;
	int		 rc = -1;

	if ((q = http_db_get(rq->rq_h)) == NULL)
		return http_reply_error(rq, c, 503, "unavailable",
		    "the database cannot be opened");
	if (query_start(q, id, arg, 1) == 0 && (rc = query_step(q)) == 1)
		o = http_row_json(q);
	http_db_put(rq->rq_h, q);
	if (rc == 0)
		return http_reply_error(rq, c, MHD_HTTP_NOT_FOUND, "not_found",
		    what);
	return http_reply_json(rq, c, o != NULL ? MHD_HTTP_OK : 500, o);
}

enum MHD_Result
http_get_trial(struct http_req *rq, struct MHD_Connection *c)
{
	struct query_arg	id = QUERY_INT(rq->rq_id);

	return http_get_one(rq, c, QUERY_TRIAL, &id, "no such trial");
}

enum MHD_Result
http_get_sample(struct http_req *rq, struct MHD_Connection *c)
{
	struct query_arg	id = QUERY_TEXT(rq->rq_sid);

	return http_get_one(rq, c, QUERY_SAMPLE, &id, "no such sample");
}

enum MHD_Result
http_get_samples(struct http_req *rq, struct MHD_Connection *c)
{
	struct query	*q;
	json_t		*a;
	const char	*source;
	int64_t		 limit, offset;
	enum MHD_Result	 ret;

	if (http_paging(rq, c, &limit, &offset, &ret) == -1)
		return ret;
	source = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND,
	    "source");
	if (source != NULL && strcmp(source, "simulator") != 0 &&
	    strcmp(source, "operator") != 0)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "source: simulator or operator");
	if ((q = http_db_get(rq->rq_h)) == NULL)
		return http_reply_error(rq, c, 503, "unavailable",
		    "the database cannot be opened");
	{
		struct query_arg	args[3] = { QUERY_TEXT(source),
		    QUERY_INT(limit), QUERY_INT(offset) };

		a = http_rows_json(q, QUERY_SAMPLES, args, 3);
	}
	http_db_put(rq->rq_h, q);
	if (a == NULL)
		return http_reply_json(rq, c, 500, NULL);
	return http_reply_json(rq, c, MHD_HTTP_OK, json_pack("{s:I, s:I, s:o}",
	    "limit", (json_int_t)limit, "offset", (json_int_t)offset,
	    "samples", a));
}

enum MHD_Result
http_get_audit(struct http_req *rq, struct MHD_Connection *c)
{
	struct query	*q;
	json_t		*a;
	int64_t		 limit, offset, camp;
	enum MHD_Result	 ret;

	if (http_paging(rq, c, &limit, &offset, &ret) == -1)
		return ret;
	if (http_arg_int(c, "campaign", 1, INT64_MAX, 0, &camp) == -1)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "campaign: a campaign id");
	if ((q = http_db_get(rq->rq_h)) == NULL)
		return http_reply_error(rq, c, 503, "unavailable",
		    "the database cannot be opened");
	{
		struct query_arg	args[3] = { QUERY_NULL, QUERY_INT(limit),
		    QUERY_INT(offset) };

		if (camp != 0) {
			args[0].qa_type = QUERY_T_INT;
			args[0].qa_int = camp;
		}
		a = http_rows_json(q, QUERY_AUDIT, args, 3);
	}
	http_db_put(rq->rq_h, q);
	if (a == NULL)
		return http_reply_json(rq, c, 500, NULL);
	return http_reply_json(rq, c, MHD_HTTP_OK, json_pack("{s:I, s:I, s:o}",
	    "limit", (json_int_t)limit, "offset", (json_int_t)offset,
	    "audit", a));
}
