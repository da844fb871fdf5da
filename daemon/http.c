/*
 * http.c -- serve the HTTP API: the route table, the request context, the
 * dispatcher and the pool of read-only database connections.
 *
 * Owns struct http and MHD's daemon.  Borrows struct probed for the status
 * snapshot, the live feed and the command queue.  Design notes:
 * (1) MHD calls http_dispatch() at least twice per request: first to
 *     announce it (we allocate struct http_req and match the route), then
 *     once per body chunk, then with *upload_data_size == 0 to ask for the
 *     reply.  The context is freed in http_completed() only.
 * (2) Routing is one table: method, path pattern, handler, whether it needs
 *     the bearer token.  A path that matches with another method gets 405
 *     and an Allow header; none gets 404.
 * (3) Authorization is checked before the body is looked at, so a request
 *     without the token changes nothing and learns nothing (401).  A body
 *     larger than HTTP_BODY_MAX is drained and answered with 413.
 * (4) Each MHD thread borrows a read-only connection from the pool for the
 *     length of a handler (or of a streamed reply) and gives it back.
 * (5) Query arguments are admitted by http_query_add() (http_route.c):
 *     a duplicate, an overlong or non-UTF-8 one is answered 400 before any
 *     handler sees it.
 * (6) Limits against a shared network (the numbers are in http_int.h):
 *     MHD caps connections in total and per address, the memory of one
 *     connection (so the header size: 431) and idle time; http_guard.c
 *     drops a connection that does not finish its request line and headers
 *     in time (slowloris), and answers 429 to an address that failed the
 *     token too often, without comparing the token at all.
 */
#include <sys/socket.h>
#include <netinet/in.h>
#include <arpa/inet.h>

#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>
#include <microhttpd.h>

#include "http.h"
#include "http_int.h"
#include "log.h"
#include "probed.h"

#define HTTP_THREADS	2

const struct http_route http_routes[] = {
	/* method	path					handler				auth */
	{ "GET",	"/",					http_get_root,			0 },
	{ "GET",	"/index.html",				http_get_root,			0 },
	{ "GET",	"/status",				http_get_status,		0 },
	{ "GET",	"/events",				http_get_events,		0 },
	{ "GET",	"/metrics",				http_get_metrics,		0 },
	{ "GET",	"/openapi.json",			http_get_openapi,		0 },
	{ "GET",	"/campaigns",				http_get_campaigns,		0 },
	{ "POST",	"/campaigns",				http_post_campaigns,		1 },
	{ "GET",	"/campaigns/{id}",			http_get_campaign,		0 },
	{ "DELETE",	"/campaigns/{id}",			http_delete_campaign,		1 },
	{ "GET",	"/campaigns/{id}/summary",		http_get_summary,		0 },
	{ "GET",	"/campaigns/{id}/force.svg",		http_get_campaign_svg,		0 },
	{ "GET",	"/campaigns/{id}/displacement.svg",	http_get_campaign_disp_svg,	0 },
	{ "POST",	"/campaigns/{id}/pause",		http_post_pause,		1 },
	{ "POST",	"/campaigns/{id}/resume",		http_post_resume,		1 },
	{ "POST",	"/campaigns/{id}/stop",			http_post_stop,			1 },
	{ "POST",	"/campaigns/{id}/abort",		http_post_abort,		1 },
	{ "GET",	"/trials",				http_get_trials,		0 },
	{ "GET",	"/trials/{id}",				http_get_trial,			0 },
	{ "GET",	"/trials/{id}/force",			http_get_force,			0 },
	{ "GET",	"/trials/{id}/displacement",		http_get_disp,			0 },
	{ "GET",	"/trials/{id}/segments",		http_get_segments,		0 },
	{ "GET",	"/trials/{id}/force.svg",		http_get_trial_svg,		0 },
	{ "GET",	"/samples",				http_get_samples,		0 },
	{ "POST",	"/samples",				http_post_samples,		1 },
	{ "POST",	"/safety/ack",				http_post_ack_safety,		1 },
	{ "POST",	"/rig/retract",				http_post_rig_retract,		1 },
	{ "GET",	"/audit",				http_get_audit,			0 },
	{ "GET",	"/samples/{sid}",			http_get_sample,		0 },
	{ NULL,		NULL,					NULL,				0 },
};

static enum MHD_Result
http_reply_405(struct http_req *rq, struct MHD_Connection *c,
    const char *url, const char *method)
{
	struct MHD_Response	*r;
	json_t			*v;
	char			 allow[64], body[256], *s;

	http_route_allow(url, allow, sizeof(allow));
	snprintf(body, sizeof(body), "%s not allowed here; allowed: %s", method,
	    allow);
	v = json_pack("{s:s, s:s}", "error", "method_not_allowed", "detail",
	    body);
	s = v != NULL ? json_dumps(v, JSON_COMPACT) : NULL;
	json_decref(v);
	if (s == NULL)
		return MHD_NO;
	r = MHD_create_response_from_buffer(strlen(s), s, MHD_RESPMEM_MUST_FREE);
	if (r == NULL) {
		free(s);
		return MHD_NO;
	}
	MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE,
	    "application/json");
	MHD_add_response_header(r, MHD_HTTP_HEADER_ALLOW, allow);
	return http_queue(rq, c, MHD_HTTP_METHOD_NOT_ALLOWED, r);
}

/* (5): collect the query arguments; the first problem stops the walk. */
static enum MHD_Result
http_query_each(void *cls, enum MHD_ValueKind kind, const char *key,
    const char *value)
{
	(void)kind;
	return http_query_add(cls, key, value) == 0 ? MHD_YES : MHD_NO;
}

static enum MHD_Result
http_dispatch(void *cls, struct MHD_Connection *c, const char *url,
    const char *method, const char *version, const char *upload_data,
    size_t *upload_data_size, void **req_cls)
{
	struct http	*h = cls;
	struct http_req	*rq = *req_cls;
	char		*nb;
	int		 known, badid;

	(void)version;
	/* (1) */
	if (rq == NULL) {
		if ((rq = calloc(1, sizeof(*rq))) == NULL)
			return MHD_NO;
		rq->rq_h = h;
		http_guard_busy(h, c, 1);
		rq->rq_route = http_route_find(url, method, &rq->rq_id,
		    rq->rq_sid, sizeof(rq->rq_sid), &known, &badid);
		if (rq->rq_route == -1 && badid)
			rq->rq_route = -2;
		else if (rq->rq_route == -1 && known)
			rq->rq_route = -3;
		if (rq->rq_route >= 0 && http_routes[rq->rq_route].hr_auth) {
			/* (6) */
			if (http_guard_auth_allowed(h, c) == 0)
				rq->rq_limited = 1;
			else if ((rq->rq_authed = http_auth_check(h, c)) == 0)
				http_guard_auth_failed(h, c);
		}
		MHD_get_connection_values(c, MHD_GET_ARGUMENT_KIND,
		    http_query_each, &rq->rq_query);
		*req_cls = rq;
		return MHD_YES;
	}
	if (*upload_data_size != 0) {
		/* (3): keep the body only for a route that reads one */
		if (rq->rq_route < 0 || !http_routes[rq->rq_route].hr_auth ||
		    !rq->rq_authed || rq->rq_too_large ||
		    rq->rq_len + *upload_data_size > HTTP_BODY_MAX) {
			if (rq->rq_len + *upload_data_size > HTTP_BODY_MAX)
				rq->rq_too_large = 1;
			*upload_data_size = 0;
			return MHD_YES;
		}
		if ((nb = realloc(rq->rq_body, rq->rq_len + *upload_data_size +
		    1)) == NULL)
			return MHD_NO;
		memcpy(nb + rq->rq_len, upload_data, *upload_data_size);
		rq->rq_len += *upload_data_size;
		nb[rq->rq_len] = '\0';
		rq->rq_body = nb;
		*upload_data_size = 0;
		return MHD_YES;
	}
	if (rq->rq_call != NULL)
		return http_call_finish(rq, c);	/* a write, answered */
	if (rq->rq_route == -3)
		return http_reply_405(rq, c, url, method);
	if (rq->rq_route < 0)
		return http_reply_error(rq, c, MHD_HTTP_NOT_FOUND, "not_found",
		    rq->rq_route == -2 ? "no such id" : "no such path");
	if (rq->rq_limited) {
		struct MHD_Response	*r;
		static const char	 body[] = "{\"error\":\"too_many_requests\","
		    "\"detail\":\"too many failed authorizations from this "
		    "address; try again later\"}";

		r = MHD_create_response_from_buffer(sizeof(body) - 1,
		    (void *)(uintptr_t)body, MHD_RESPMEM_PERSISTENT);
		if (r == NULL)
			return MHD_NO;
		MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE,
		    "application/json");
		MHD_add_response_header(r, MHD_HTTP_HEADER_RETRY_AFTER, "10");
		return http_queue(rq, c, MHD_HTTP_TOO_MANY_REQUESTS, r);
	}
	if (http_routes[rq->rq_route].hr_auth && !rq->rq_authed) {
		struct MHD_Response	*r;
		static const char	 body[] = "{\"error\":\"unauthorized\","
		    "\"detail\":\"this request changes state: send "
		    "Authorization: Bearer <token>\"}";

		r = MHD_create_response_from_buffer(sizeof(body) - 1,
		    (void *)(uintptr_t)body, MHD_RESPMEM_PERSISTENT);
		if (r == NULL)
			return MHD_NO;
		MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE,
		    "application/json");
		MHD_add_response_header(r, MHD_HTTP_HEADER_WWW_AUTHENTICATE,
		    "Bearer realm=\"probed\"");
		return http_queue(rq, c, MHD_HTTP_UNAUTHORIZED, r);
	}
	if (rq->rq_too_large) {
		char	detail[64];

		snprintf(detail, sizeof(detail), "the body exceeds %d bytes",
		    HTTP_BODY_MAX);
		return http_reply_error(rq, c, MHD_HTTP_CONTENT_TOO_LARGE,
		    "payload_too_large", detail);
	}
	if (rq->rq_query.hq_err != NULL)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", rq->rq_query.hq_err);
	return http_routes[rq->rq_route].hr_fn(rq, c);
}

/* (1): the request is over; count it and free its context. */
static void
http_completed(void *cls, struct MHD_Connection *c, void **req_cls,
    enum MHD_RequestTerminationCode toe)
{
	struct http	*h = cls;
	struct http_req	*rq = *req_cls;
	int		 route;

	if (rq == NULL)
		return;
	http_guard_busy(h, c, 0);
	probed_call_release(rq->rq_call);
	route = rq->rq_route >= 0 ? rq->rq_route : HTTP_NROUTES_MAX;
	/* the path only: headers (and so the token) are never logged */
	log_debug("http: %s %s: %d%s", rq->rq_route >= 0 ?
	    http_routes[rq->rq_route].hr_method : "-", rq->rq_route >= 0 ?
	    http_routes[rq->rq_route].hr_path : "(no route)", rq->rq_status,
	    toe == MHD_REQUEST_TERMINATED_COMPLETED_OK ? "" : " (cut short)");
	if (rq->rq_status != 0)
		atomic_fetch_add(&h->h_nreq[route][http_code_idx(
		    (unsigned int)rq->rq_status)], 1);
	free(rq->rq_body);
	free(rq);
	*req_cls = NULL;
}

struct query *
http_db_get(struct http *h)
{
	struct query	*q = NULL;
	char		 err[QUERY_ERR_LEN];

	pthread_mutex_lock(&h->h_db.hd_mtx);
	if (h->h_db.hd_nidle > 0)
		q = h->h_db.hd_idle[--h->h_db.hd_nidle];
	pthread_mutex_unlock(&h->h_db.hd_mtx);
	if (q != NULL)
		return q;
	if (query_open(&q, h->h_pd->pd_cfg.pc_db, err) == -1) {
		log_warnx("http: %s", err);
		return NULL;
	}
	return q;
}

void
http_db_put(struct http *h, struct query *q)
{
	if (q == NULL)
		return;
	query_end(q);
	pthread_mutex_lock(&h->h_db.hd_mtx);
	if (h->h_db.hd_nidle < HTTP_DB_POOL) {
		h->h_db.hd_idle[h->h_db.hd_nidle++] = q;
		q = NULL;
	}
	pthread_mutex_unlock(&h->h_db.hd_mtx);
	query_close(q);
}

int
http_open(struct http **out, struct probed *pd, const char *addr, int port,
    char *err, size_t errlen)
{
	struct sockaddr_in	 sin;
	const union MHD_DaemonInfo *di;
	struct http		*h = NULL;
	int			 have_mtx = 0, have_last = 0, n;

	*out = NULL;
	for (n = 0; http_routes[n].hr_path != NULL; n++)
		continue;
	if (n > HTTP_NROUTES_MAX) {
		snprintf(err, errlen, "http: %d routes, HTTP_NROUTES_MAX is %d",
		    n, HTTP_NROUTES_MAX);
		return -1;
	}
	memset(&sin, 0, sizeof(sin));
	sin.sin_family = AF_INET;
	sin.sin_port = htons((uint16_t)port);
	if (inet_pton(AF_INET, addr, &sin.sin_addr) != 1) {
		snprintf(err, errlen, "http: %s: not an IPv4 address", addr);
		return -1;
	}
	if ((h = calloc(1, sizeof(*h))) == NULL) {
		snprintf(err, errlen, "http: out of memory");
		return -1;
	}
	h->h_pd = pd;
	if (pthread_mutex_init(&h->h_db.hd_mtx, NULL) != 0) {
		snprintf(err, errlen, "http: cannot create a mutex");
		goto fail;
	}
	have_mtx = 1;
	if (pthread_mutex_init(&h->h_last_mtx, NULL) != 0) {
		snprintf(err, errlen, "http: cannot create a mutex");
		goto fail;
	}
	have_last = 1;
	if (http_auth_load(pd->pd_cfg.pc_token_file, h->h_token, err,
	    errlen) == -1)
		goto fail;
	if (http_sse_open(h) == -1) {
		snprintf(err, errlen, "http: cannot start the event feed");
		goto fail;
	}
	if (http_guard_open(h) == -1) {
		snprintf(err, errlen, "http: cannot start the connection guard");
		goto fail;
	}
	h->h_mhd = MHD_start_daemon(MHD_USE_INTERNAL_POLLING_THREAD |
	    MHD_USE_EPOLL_LINUX_ONLY | MHD_ALLOW_SUSPEND_RESUME,
	    (uint16_t)port, NULL, NULL, http_dispatch, h,
	    MHD_OPTION_SOCK_ADDR, (struct sockaddr *)&sin,
	    MHD_OPTION_LISTENING_ADDRESS_REUSE, (unsigned int)1,
	    MHD_OPTION_THREAD_POOL_SIZE, (unsigned int)HTTP_THREADS,
	    MHD_OPTION_CONNECTION_TIMEOUT, (unsigned int)HTTP_IDLE_S,
	    MHD_OPTION_CONNECTION_LIMIT, (unsigned int)HTTP_CONN_MAX,
	    MHD_OPTION_PER_IP_CONNECTION_LIMIT, (unsigned int)HTTP_CONN_PER_IP,
	    MHD_OPTION_CONNECTION_MEMORY_LIMIT, (size_t)HTTP_CONN_MEMORY,
	    MHD_OPTION_NOTIFY_COMPLETED, http_completed, h,
	    MHD_OPTION_NOTIFY_CONNECTION, http_guard_notify, h,
	    MHD_OPTION_END);
	if (h->h_mhd == NULL) {
		snprintf(err, errlen, "http: cannot listen on %s:%d (in use?)",
		    addr, port);
		goto fail;
	}
	di = MHD_get_daemon_info(h->h_mhd, MHD_DAEMON_INFO_BIND_PORT);
	h->h_port = di != NULL ? di->port : port;
	*out = h;
	return 0;
fail:
	http_guard_close(h);
	http_sse_close(h);
	if (have_last)
		pthread_mutex_destroy(&h->h_last_mtx);
	if (have_mtx)
		pthread_mutex_destroy(&h->h_db.hd_mtx);
	explicit_bzero(h->h_token, sizeof(h->h_token));
	free(h);
	return -1;
}

void
http_close(struct http *h)
{
	int	i;

	if (h == NULL)
		return;
	/* Wake the suspended event streams so MHD can close them. */
	http_sse_shutdown(h);
	if (h->h_mhd != NULL)
		MHD_stop_daemon(h->h_mhd);
	http_guard_close(h);
	http_sse_close(h);
	for (i = 0; i < h->h_db.hd_nidle; i++)
		query_close(h->h_db.hd_idle[i]);
	pthread_mutex_destroy(&h->h_db.hd_mtx);
	pthread_mutex_destroy(&h->h_last_mtx);
	explicit_bzero(h->h_token, sizeof(h->h_token));
	free(h);
}

int
http_port(const struct http *h)
{
	return h->h_port;
}
