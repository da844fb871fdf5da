/*
 * http.c -- serve the HTTP API: the route table, the request context, the
 * dispatcher and the pool of read-only database connections.
 *
 * Owns struct http and MHD's daemon.  Borrows struct probed for the status
 * snapshot, the live feed and the command queue.  Design notes:
 * (1) http_uri_seen() allocates struct http_req when MHD has read the
 *     request line (before it decodes the target, see (8)).  MHD then calls
 *     http_dispatch() at least twice: first to announce the request (we
 *     check the framing and match the route), then once per body chunk,
 *     then with *upload_data_size == 0 to ask for the reply.  The context
 *     is freed in http_completed() only, which MHD calls for every request
 *     whose line it logged, dispatched or not.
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
 * (7) A query argument the route does not read is 400 naming it: a typo
 *     (?campagin=3) must not silently widen the answer.
 * (8) Strict framing, checked before routing, answered 400 with
 *     "Connection: close" (what follows cannot be trusted): a control
 *     byte in the target, raw or percent-encoded (MHD decodes %00 into a
 *     NUL that would cut the path short, so http_uri_seen() looks at the
 *     raw target MHD logs before decoding); Content-Length twice, or with
 *     Transfer-Encoding; HTTP/1.1 without Host.
 * (9) The listening socket is ours (socket, bind, listen, handed to MHD),
 *     so a port that is taken is an error that says so; there is no
 *     SO_REUSEPORT, which would let a second daemon share the port and
 *     receive half of the operators' requests.
 * (10) Capacity: MHD in epoll mode holds HTTP_CONN_MAX connections (the
 *     file limit is raised to fit), and http_guard.c evicts the oldest
 *     connection still without complete headers when fewer than
 *     HTTP_CONN_SPARE slots are left, so a crowd of half-open
 *     connections never keeps an operator from /status or an abort.
 */
#include <sys/resource.h>
#include <sys/socket.h>
#include <netinet/in.h>
#include <arpa/inet.h>

#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include <jansson.h>
#include <microhttpd.h>

#include "http.h"
#include "http_int.h"
#include "log.h"
#include "probed.h"

#define HTTP_THREADS	2

/*
 * (2), (7): method, path, handler, needs the token, and the query
 * arguments the handler reads (comma-separated; NULL: none).  openapi.json
 * lists the same arguments per route (tests/strict_http.sh checks).
 */
const struct http_route http_routes[] = {
	/* method	path					handler				auth	query arguments */
	{ "GET",	"/",					http_get_root,			0,	NULL },
	{ "GET",	"/index.html",				http_get_root,			0,	NULL },
	{ "GET",	"/status",				http_get_status,		0,	NULL },
	{ "GET",	"/events",				http_get_events,		0,	"last_event_id" },
	{ "GET",	"/metrics",				http_get_metrics,		0,	NULL },
	{ "GET",	"/openapi.json",			http_get_openapi,		0,	NULL },
	{ "GET",	"/campaigns",				http_get_campaigns,		0,	"limit,offset,status" },
	{ "POST",	"/campaigns",				http_post_campaigns,		1,	NULL },
	{ "GET",	"/campaigns/{id}",			http_get_campaign,		0,	NULL },
	{ "DELETE",	"/campaigns/{id}",			http_delete_campaign,		1,	NULL },
	{ "GET",	"/campaigns/{id}/summary",		http_get_summary,		0,	NULL },
	{ "GET",	"/campaigns/{id}/force.svg",		http_get_campaign_svg,		0,	NULL },
	{ "GET",	"/campaigns/{id}/displacement.svg",	http_get_campaign_disp_svg,	0,	"axis" },
	{ "POST",	"/campaigns/{id}/pause",		http_post_pause,		1,	NULL },
	{ "POST",	"/campaigns/{id}/resume",		http_post_resume,		1,	NULL },
	{ "POST",	"/campaigns/{id}/stop",			http_post_stop,			1,	NULL },
	{ "POST",	"/campaigns/{id}/abort",		http_post_abort,		1,	NULL },
	{ "GET",	"/trials",				http_get_trials,		0,	"limit,offset,campaign,method,status" },
	{ "GET",	"/trials/{id}",				http_get_trial,			0,	NULL },
	{ "GET",	"/trials/{id}/force",			http_get_force,			0,	"format,from_s,to_s,every,points,columns" },
	{ "GET",	"/trials/{id}/displacement",		http_get_disp,			0,	"format,from_s,to_s,every,points,columns" },
	{ "GET",	"/trials/{id}/segments",		http_get_segments,		0,	"format,from_s,to_s,every,points,columns" },
	{ "GET",	"/trials/{id}/force.svg",		http_get_trial_svg,		0,	NULL },
	{ "GET",	"/samples",				http_get_samples,		0,	"limit,offset,source" },
	{ "POST",	"/samples",				http_post_samples,		1,	"rig" },
	{ "POST",	"/safety/ack",				http_post_ack_safety,		1,	"rig" },
	{ "POST",	"/rig/retract",				http_post_rig_retract,		1,	"rig" },
	{ "GET",	"/rigs",				http_get_rigs,			0,	NULL },
	{ "POST",	"/stop-all",				http_post_stop_all,		1,	NULL },
	{ "GET",	"/audit",				http_get_audit,			0,	"limit,offset,campaign" },
	{ "GET",	"/samples/{sid}",			http_get_sample,		0,	NULL },
	{ NULL,		NULL,					NULL,				0,	NULL },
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

/* (8): a 400 after which the connection closes. */
static enum MHD_Result
http_reply_bad(struct http_req *rq, struct MHD_Connection *c,
    const char *detail)
{
	struct MHD_Response	*r;
	json_t			*v;
	char			*s;

	v = json_pack("{s:s, s:s}", "error", "bad_request", "detail", detail);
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
	MHD_add_response_header(r, MHD_HTTP_HEADER_CONNECTION, "close");
	return http_queue(rq, c, MHD_HTTP_BAD_REQUEST, r);
}

/* (8): count the framing headers. */
struct http_framing {
	int	hf_clen;	/* Content-Length headers */
	int	hf_te;		/* Transfer-Encoding headers */
	int	hf_host;	/* Host headers */
};

static enum MHD_Result
http_framing_each(void *cls, enum MHD_ValueKind kind, const char *key,
    const char *value)
{
	struct http_framing	*hf = cls;

	(void)kind;
	(void)value;
	if (strcasecmp(key, MHD_HTTP_HEADER_CONTENT_LENGTH) == 0)
		hf->hf_clen++;
	else if (strcasecmp(key, MHD_HTTP_HEADER_TRANSFER_ENCODING) == 0)
		hf->hf_te++;
	else if (strcasecmp(key, MHD_HTTP_HEADER_HOST) == 0)
		hf->hf_host++;
	return MHD_YES;
}

/* (8): what is wrong with the request's framing, or NULL. */
static const char *
http_framing_bad(struct MHD_Connection *c, const char *version)
{
	struct http_framing	hf;

	memset(&hf, 0, sizeof(hf));
	MHD_get_connection_values(c, MHD_HEADER_KIND, http_framing_each, &hf);
	if (hf.hf_clen > 1)
		return "Content-Length given more than once";
	if (hf.hf_clen > 0 && hf.hf_te > 0)
		return "both Content-Length and Transfer-Encoding";
	if (hf.hf_te > 1)
		return "Transfer-Encoding given more than once";
	if (version != NULL && strcmp(version, MHD_HTTP_VERSION_1_1) == 0 &&
	    hf.hf_host != 1)
		return hf.hf_host == 0 ? "HTTP/1.1 needs a Host header" :
		    "Host given more than once";
	return NULL;
}

/*
 * (1), (8): MHD_OPTION_URI_LOG_CALLBACK, called with the raw target
 * before MHD decodes it; what it returns is the request's first *req_cls.
 */
static void *
http_uri_seen(void *cls, const char *uri, struct MHD_Connection *c)
{
	struct http_req	*rq;

	(void)c;
	if ((rq = calloc(1, sizeof(*rq))) == NULL)
		return NULL;	/* http_dispatch() allocates, unchecked */
	rq->rq_h = cls;
	rq->rq_route = -1;
	if (uri != NULL && !http_target_ok(uri))
		rq->rq_bad = "a control byte in the request target";
	/*
	 * A raw NUL ends the string MHD gives us early, so look past it:
	 * MHD parses the request line in place and ends the target by
	 * writing a NUL over the space before "HTTP/1.x" (or over the line's
	 * end, where the next byte is the CR's NUL).  Anything else after our
	 * string's end means the target itself held a NUL.
	 */
	if (uri != NULL && rq->rq_bad == NULL) {
		const char	*end = uri + strlen(uri);

		if (end[1] != '\0' && strncmp(end + 1, "HTTP/", 5) != 0)
			rq->rq_bad = "a NUL byte in the request target";
	}
	return rq;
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
	const char	*unknown;
	char		*nb;
	int		 known, badid;

	/* (1): rq comes from http_uri_seen(), or is NULL if that failed */
	if (rq == NULL || !rq->rq_started) {
		if (rq == NULL && (rq = calloc(1, sizeof(*rq))) == NULL)
			return MHD_NO;
		rq->rq_h = h;
		rq->rq_started = 1;
		http_guard_busy(h, c, 1);
		if (rq->rq_bad == NULL)
			rq->rq_bad = http_framing_bad(c, version);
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
		/* (7) */
		if (rq->rq_query.hq_err == NULL && rq->rq_route >= 0 &&
		    (unknown = http_query_unknown(&rq->rq_query,
		    http_routes[rq->rq_route].hr_query)) != NULL) {
			snprintf(rq->rq_unknown, sizeof(rq->rq_unknown),
			    "unknown query parameter \"%s\" (%s %s takes: %s)",
			    unknown, http_routes[rq->rq_route].hr_method,
			    http_routes[rq->rq_route].hr_path,
			    http_routes[rq->rq_route].hr_query != NULL ?
			    http_routes[rq->rq_route].hr_query : "none");
			rq->rq_query.hq_err = rq->rq_unknown;
		}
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
	if (rq->rq_bad != NULL)
		return http_reply_bad(rq, c, rq->rq_bad);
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

/*
 * (10): room for HTTP_CONN_MAX connections and the rest of the daemon's
 * descriptors (DDS, SQLite, the pool): raise the soft limit toward the hard.
 */
static void
http_raise_nofile(void)
{
	struct rlimit	rl;
	rlim_t		want = (rlim_t)HTTP_CONN_MAX + 512;

	if (getrlimit(RLIMIT_NOFILE, &rl) == -1 || rl.rlim_cur >= want)
		return;
	rl.rlim_cur = rl.rlim_max == RLIM_INFINITY || rl.rlim_max >= want ?
	    want : rl.rlim_max;
	if (setrlimit(RLIMIT_NOFILE, &rl) == -1)
		log_warnx("http: cannot raise the file limit to %ju: %s",
		    (uintmax_t)rl.rlim_cur, strerror(errno));
}

/* (9): bind and listen; @retval the socket, or -1 with err set. */
static int
http_listen(const struct sockaddr_in *sin, const char *addr, int port,
    char *err, size_t errlen)
{
	int	fd, one = 1;

	if ((fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0)) == -1) {
		snprintf(err, errlen, "http: socket: %s", strerror(errno));
		return -1;
	}
	/* SO_REUSEADDR only skips TIME_WAIT; it never shares a listener. */
	if (setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one)) == -1 ||
	    bind(fd, (const struct sockaddr *)sin, sizeof(*sin)) == -1 ||
	    listen(fd, 511) == -1) {
		if (errno == EADDRINUSE)
			snprintf(err, errlen, "http: cannot listen on %s:%d: "
			    "address in use (another probed, or another "
			    "program, has the port)", addr, port);
		else
			snprintf(err, errlen, "http: cannot listen on %s:%d: %s",
			    addr, port, strerror(errno));
		close(fd);
		return -1;
	}
	return fd;
}

int
http_open(struct http **out, struct probed *pd, const char *addr, int port,
    char *err, size_t errlen)
{
	struct sockaddr_in	 sin;
	socklen_t		 slen = sizeof(sin);
	struct http		*h = NULL;
	int			 have_mtx = 0, have_last = 0, n, lfd = -1;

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
	http_raise_nofile();
	if ((lfd = http_listen(&sin, addr, port, err, errlen)) == -1)
		goto fail;
	h->h_mhd = MHD_start_daemon(MHD_USE_INTERNAL_POLLING_THREAD |
	    MHD_USE_EPOLL_LINUX_ONLY | MHD_ALLOW_SUSPEND_RESUME,
	    (uint16_t)port, NULL, NULL, http_dispatch, h,
	    MHD_OPTION_LISTEN_SOCKET, lfd,
	    MHD_OPTION_URI_LOG_CALLBACK, http_uri_seen, h,
	    MHD_OPTION_THREAD_POOL_SIZE, (unsigned int)HTTP_THREADS,
	    MHD_OPTION_CONNECTION_TIMEOUT, (unsigned int)HTTP_IDLE_S,
	    MHD_OPTION_CONNECTION_LIMIT, (unsigned int)HTTP_CONN_MAX,
	    MHD_OPTION_PER_IP_CONNECTION_LIMIT, (unsigned int)HTTP_CONN_PER_IP,
	    MHD_OPTION_CONNECTION_MEMORY_LIMIT, (size_t)HTTP_CONN_MEMORY,
	    MHD_OPTION_NOTIFY_COMPLETED, http_completed, h,
	    MHD_OPTION_NOTIFY_CONNECTION, http_guard_notify, h,
	    MHD_OPTION_END);
	if (h->h_mhd == NULL) {
		snprintf(err, errlen, "http: cannot serve on %s:%d", addr,
		    port);
		goto fail;
	}
	/* MHD owns lfd now and closes it in MHD_stop_daemon(). */
	h->h_port = getsockname(lfd, (struct sockaddr *)&sin, &slen) == 0 ?
	    ntohs(sin.sin_port) : port;
	*out = h;
	return 0;
fail:
	if (lfd != -1)
		close(lfd);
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
	if (h->h_status_resp != NULL)
		MHD_destroy_response(h->h_status_resp);
	pthread_mutex_destroy(&h->h_last_mtx);
	explicit_bzero(h->h_token, sizeof(h->h_token));
	free(h);
}

int
http_port(const struct http *h)
{
	return h->h_port;
}
