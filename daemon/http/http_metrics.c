/*
 * http_metrics.c -- GET /metrics in the Prometheus text format (0.0.4):
 * the daemon's state and phase, trials by method and status, samples, force
 * samples recorded and lost, the live force and probe position, campaign
 * progress, and HTTP requests by route and status.
 *
 * Borrows struct http (snapshot, pool, request counters).  Every family has
 * HELP and TYPE lines; enumerations are one series per value (1 for the
 * current one, 0 for the others) so a dashboard can graph them.
 */
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <microhttpd.h>

#include "http_int.h"
#include "probed.h"
#include "status.h"
#include "core.h"
#include "vocab.h"

static void
http_family(struct http_buf *b, const char *name, const char *type,
    const char *help)
{
	http_buf_add(b, "# HELP %s %s\n# TYPE %s %s\n", name, help, name, type);
}

static double
http_finite(double v)
{
	return isfinite(v) ? v : 0;
}

enum MHD_Result
http_get_metrics(struct http_req *rq, struct MHD_Connection *c)
{
	struct http		*h = rq->rq_h;
	struct status_snap	 s, rigs[STATUS_MAX_RIGS];
	struct http_buf		 b;
	struct MHD_Response	*r;
	struct query		*q;
	uint64_t		 n;
	int64_t			 lost = -1;
	int			 i, j, k, rc, nr, ns;

	memset(&b, 0, sizeof(b));
	if ((b.b_s = malloc(b.b_cap = 8192)) == NULL)
		return http_reply_json(rq, c, 500, NULL);
	ns = status_read_all(&h->h_pd->pd_status, rigs, STATUS_MAX_RIGS);
	s = rigs[0];

	http_family(&b, "probed_info", "gauge", "The daemon's version.");
	http_buf_add(&b, "probed_info{version=\"%s\"} 1\n", PROBED_VERSION);
	http_family(&b, "probed_rigs", "gauge", "Rigs this daemon drives.");
	http_buf_add(&b, "probed_rigs %d\n", ns);
	http_family(&b, "probed_state", "gauge",
	    "Each rig's state (1 for the current one).");
	for (j = 0; j < ns; j++)
		for (i = 0; i < VOCAB_STATE_N; i++)
			http_buf_add(&b, "probed_state{rig=\"%s\",state=\"%s\"} "
			    "%d\n", rigs[j].ss_rig_id, vocab_state_names[i],
			    strcmp(rigs[j].ss_state, vocab_state_names[i]) == 0);
	http_family(&b, "probed_state_changes_total", "counter",
	    "State changes published since start-up (the /status ETag).");
	http_buf_add(&b, "probed_state_changes_total %" PRIu64 "\n",
	    s.ss_version);
	http_family(&b, "probed_phase", "gauge",
	    "Each rig's running trial's phase (1 for the current one; idle: "
	    "none).");
	for (j = 0; j < ns; j++)
		for (i = 0; i < CORE_T_N; i++)
			http_buf_add(&b, "probed_phase{rig=\"%s\",phase=\"%s\"} "
			    "%d\n", rigs[j].ss_rig_id, core_trial_state_names[i],
			    rigs[j].ss_trial_id != 0 ? strcmp(rigs[j].ss_phase,
			    core_trial_state_names[i]) == 0 : i == CORE_T_IDLE);
	http_family(&b, "probed_force_newtons", "gauge",
	    "Each rig's last force sample, tare subtracted (N).");
	for (j = 0; j < ns; j++)
		http_buf_add(&b, "probed_force_newtons{rig=\"%s\"} %.9g\n",
		    rigs[j].ss_rig_id, http_finite(rigs[j].ss_last_force_n));
	http_family(&b, "probed_probe_position_mm", "gauge",
	    "Each rig's mean segment position (mm).");
	for (j = 0; j < ns; j++)
		http_buf_add(&b, "probed_probe_position_mm{rig=\"%s\"} %.9g\n",
		    rigs[j].ss_rig_id, http_finite(rigs[j].ss_probe_mm));
	http_family(&b, "probed_force_samples_recorded_total", "counter",
	    "Force samples recorded since start-up, per rig.");
	for (j = 0; j < ns; j++)
		http_buf_add(&b, "probed_force_samples_recorded_total{rig=\"%s\"} "
		    "%" PRId64 "\n", rigs[j].ss_rig_id, rigs[j].ss_force_samples);
	http_family(&b, "probed_grants_total", "counter",
	    "Time grants to a lock-step rig, per rig: kind drained (the rig "
	    "had used its time), ahead (a window granted while one ran).");
	for (j = 0; j < ns; j++) {
		http_buf_add(&b, "probed_grants_total{rig=\"%s\",kind=\"drained\"} "
		    "%" PRId64 "\n", rigs[j].ss_rig_id, rigs[j].ss_grants[0]);
		http_buf_add(&b, "probed_grants_total{rig=\"%s\",kind=\"ahead\"} "
		    "%" PRId64 "\n", rigs[j].ss_rig_id, rigs[j].ss_grants[1]);
	}
	http_family(&b, "probed_commands_held_total", "counter",
	    "Commands held until a lock-step rig stood at the end of its "
	    "grant, per rig.");
	for (j = 0; j < ns; j++)
		http_buf_add(&b, "probed_commands_held_total{rig=\"%s\"} %" PRId64
		    "\n", rigs[j].ss_rig_id, rigs[j].ss_cmds_held);
	http_family(&b, "probed_campaign_trials", "gauge",
	    "Trials of each rig's running campaign: completed and needed.");
	for (j = 0; j < ns; j++) {
		http_buf_add(&b, "probed_campaign_trials{rig=\"%s\",kind=\"done\"}"
		    " %d\n", rigs[j].ss_rig_id, rigs[j].ss_trials_done);
		http_buf_add(&b, "probed_campaign_trials{rig=\"%s\","
		    "kind=\"total\"} %d\n", rigs[j].ss_rig_id,
		    rigs[j].ss_trials_total);
	}
	http_family(&b, "probed_campaign_eta_seconds", "gauge",
	    "Rig seconds left in each rig's running campaign (-1: unknown).");
	for (j = 0; j < ns; j++)
		http_buf_add(&b, "probed_campaign_eta_seconds{rig=\"%s\"} %.6g\n",
		    rigs[j].ss_rig_id, rigs[j].ss_eta_s >= 0 &&
		    isfinite(rigs[j].ss_eta_s) ? rigs[j].ss_eta_s : -1.0);
	http_family(&b, "probed_safety_latched", "gauge",
	    "1 while a rig's safety stop awaits acknowledgement.");
	for (j = 0; j < ns; j++)
		http_buf_add(&b, "probed_safety_latched{rig=\"%s\"} %d\n",
		    rigs[j].ss_rig_id, rigs[j].ss_safety_latched);
	http_family(&b, "probed_campaigns_queued", "gauge",
	    "Campaigns waiting to run.");
	http_buf_add(&b, "probed_campaigns_queued %d\n", s.ss_campaigns_queued);

	if ((q = http_db_get(h)) != NULL) {
		http_family(&b, "probed_trials", "gauge",
		    "Trials in the database by method and status.");
		rc = query_start(q, QUERY_METRIC_TRIALS, NULL, 0);
		while (rc == 0 && query_step(q) == 1)
			http_buf_add(&b, "probed_trials{method=\"%s\","
			    "status=\"%s\"} %" PRId64 "\n",
			    query_col_text(q, 0, NULL),
			    query_col_text(q, 1, NULL), query_col_int(q, 2));
		http_family(&b, "probed_samples", "gauge",
		    "Gelatin samples recorded, by source.");
		rc = query_start(q, QUERY_METRIC_SAMPLES, NULL, 0);
		while (rc == 0 && query_step(q) == 1)
			http_buf_add(&b, "probed_samples{source=\"%s\"} %"
			    PRId64 "\n", query_col_text(q, 0, NULL),
			    query_col_int(q, 1));
		lost = query_count(q, QUERY_METRIC_LOST, NULL, 0);
		http_db_put(h, q);
	}
	if (lost >= 0) {
		http_family(&b, "probed_force_samples_lost", "gauge",
		    "Force samples missing (sequence gaps) in finished trials.");
		http_buf_add(&b, "probed_force_samples_lost %" PRId64 "\n",
		    lost);
	}
	http_family(&b, "probed_http_requests_total", "counter",
	    "HTTP requests answered, by route and status.");
	for (nr = 0; http_routes[nr].hr_path != NULL; nr++)
		continue;
	for (i = 0; i <= nr; i++) {
		int	ri = i < nr ? i : HTTP_NROUTES_MAX;
		char	code[16];

		for (k = 0; k < HTTP_NCODES; k++) {
			if ((n = atomic_load(&h->h_nreq[ri][k])) == 0)
				continue;
			if (http_codes[k] != 0)
				snprintf(code, sizeof(code), "%u",
				    http_codes[k]);
			else
				snprintf(code, sizeof(code), "other");
			http_buf_add(&b, "probed_http_requests_total{"
			    "route=\"%s %s\",code=\"%s\"} %" PRIu64 "\n",
			    i < nr ? http_routes[i].hr_method : "*",
			    i < nr ? http_routes[i].hr_path : "unknown",
			    code, n);
		}
	}
	if (b.b_err) {
		free(b.b_s);
		return http_reply_json(rq, c, 500, NULL);
	}
	r = MHD_create_response_from_buffer(b.b_len, b.b_s,
	    MHD_RESPMEM_MUST_FREE);
	if (r == NULL) {
		free(b.b_s);
		return MHD_NO;
	}
	MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE,
	    "text/plain; version=0.0.4; charset=utf-8");
	return http_queue(rq, c, MHD_HTTP_OK, r);
}
