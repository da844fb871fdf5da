/*
 * http.c -- serve the HTTP API: the route table, the request context, and
 * http_reply_json()/http_reply_error(), the only ways a reply leaves.
 *
 * Owns struct http and MHD's daemon.  Borrows struct probed for the status
 * snapshot (under its mutex) only.  Errors are JSON {"error", "detail"}:
 * 404 unknown path, 405 wrong method, 500 our own fault.
 */
#include <sys/socket.h>
#include <netinet/in.h>
#include <arpa/inet.h>

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>
#include <microhttpd.h>

#include "http.h"
#include "log.h"
#include "probed.h"
#include "status.h"

struct http {
	struct MHD_Daemon	*h_mhd;
	struct probed		*h_pd;
	int			 h_port;
};

typedef enum MHD_Result (*http_handler)(struct http *, struct MHD_Connection *,
    const char *url);

static enum MHD_Result	http_get_status(struct http *, struct MHD_Connection *,
			    const char *);
static enum MHD_Result	http_get_root(struct http *, struct MHD_Connection *,
			    const char *);

static const struct http_route {
	const char	*hr_method;
	const char	*hr_path;
	http_handler	 hr_fn;
} http_routes[] = {
	{ "GET",	"/",		http_get_root },
	{ "GET",	"/status",	http_get_status },
	{ NULL,		NULL,		NULL }
};

static enum MHD_Result
http_reply(struct MHD_Connection *c, unsigned int code, const char *type,
    const char *body, size_t len)
{
	struct MHD_Response	*r;
	enum MHD_Result		 ret;

	r = MHD_create_response_from_buffer(len, (void *)(uintptr_t)body,
	    MHD_RESPMEM_MUST_COPY);
	if (r == NULL)
		return MHD_NO;
	MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, type);
	MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
	ret = MHD_queue_response(c, code, r);
	MHD_destroy_response(r);
	return ret;
}

/* Reply with a JSON value; takes ownership of v. */
static enum MHD_Result
http_reply_json(struct MHD_Connection *c, unsigned int code, json_t *v)
{
	enum MHD_Result	 ret;
	char		*s;

	s = v != NULL ? json_dumps(v, JSON_COMPACT) : NULL;
	json_decref(v);
	if (s == NULL)
		return http_reply(c, MHD_HTTP_INTERNAL_SERVER_ERROR,
		    "application/json", "{\"error\":\"internal\",\"detail\":"
		    "\"out of memory\"}", 47);
	ret = http_reply(c, code, "application/json", s, strlen(s));
	free(s);
	return ret;
}

static enum MHD_Result
http_reply_error(struct MHD_Connection *c, unsigned int code,
    const char *error, const char *detail)
{
	return http_reply_json(c, code, json_pack("{s:s, s:s}", "error", error,
	    "detail", detail != NULL ? detail : ""));
}

static enum MHD_Result
http_get_status(struct http *h, struct MHD_Connection *c, const char *url)
{
	struct status_snap	s;
	json_t			*v, *trial = json_null(), *camp = json_null();

	(void)url;
	status_read(&h->h_pd->pd_status, &s);
	if (s.ss_campaign_id != 0)
		camp = json_pack("{s:I, s:s, s:s}", "id",
		    (json_int_t)s.ss_campaign_id, "name", s.ss_campaign_name,
		    "status", s.ss_campaign_status);
	if (s.ss_trial_id != 0)
		trial = json_pack("{s:I, s:i, s:s, s:f, s:s, s:s}", "id",
		    (json_int_t)s.ss_trial_id, "seq", s.ss_trial_seq, "method",
		    s.ss_method, "speed_mm_s", s.ss_speed_mm_s, "phase",
		    s.ss_phase, "sample_id", s.ss_sample_id);
	v = json_pack("{s:s, s:s, s:o, s:o, s:s, s:{s:i, s:i}, s:f, s:I, "
	    "s:f, s:{s:s, s:s}, s:I, s:I}",
	    "version", PROBED_VERSION,
	    "state", s.ss_state,
	    "campaign", camp,
	    "trial", trial,
	    "phase", s.ss_trial_id != 0 ? s.ss_phase : "",
	    "progress", "done", s.ss_trials_done, "total", s.ss_trials_total,
	    "last_force_n", s.ss_last_force_n,
	    "sensor_t_ns", (json_int_t)s.ss_sensor_t_ns,
	    "probe_mm", s.ss_probe_mm,
	    "rig", "id", s.ss_rig_id, "kind", s.ss_rig_kind,
	    "force_samples", (json_int_t)s.ss_force_samples,
	    "state_version", (json_int_t)s.ss_version);
	return http_reply_json(c, MHD_HTTP_OK, v);
}

static enum MHD_Result
http_get_root(struct http *h, struct MHD_Connection *c, const char *url)
{
	static const char page[] =
	    "probed: GET /status for the daemon's state as JSON.\n";

	(void)h;
	(void)url;
	return http_reply(c, MHD_HTTP_OK, "text/plain; charset=utf-8", page,
	    sizeof(page) - 1);
}

static enum MHD_Result
http_dispatch(void *cls, struct MHD_Connection *c, const char *url,
    const char *method, const char *version, const char *upload_data,
    size_t *upload_data_size, void **req_cls)
{
	const struct http_route	*r;
	struct http		*h = cls;
	int			 path_known = 0;

	(void)version;
	(void)upload_data;
	/* The first call only announces the request: nothing to keep yet. */
	if (*req_cls == NULL) {
		*req_cls = h;
		return MHD_YES;
	}
	if (*upload_data_size != 0) {
		*upload_data_size = 0;	/* no route takes a body yet */
		return MHD_YES;
	}
	for (r = http_routes; r->hr_path != NULL; r++) {
		if (strcmp(url, r->hr_path) != 0)
			continue;
		path_known = 1;
		if (strcmp(method, r->hr_method) == 0)
			return r->hr_fn(h, c, url);
	}
	if (path_known)
		return http_reply_error(c, MHD_HTTP_METHOD_NOT_ALLOWED,
		    "method_not_allowed", method);
	return http_reply_error(c, MHD_HTTP_NOT_FOUND, "not_found", url);
}

int
http_open(struct http **out, struct probed *pd, const char *addr, int port,
    char *err, size_t errlen)
{
	struct sockaddr_in	 sin;
	const union MHD_DaemonInfo *di;
	struct http		*h;

	*out = NULL;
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
	h->h_mhd = MHD_start_daemon(MHD_USE_INTERNAL_POLLING_THREAD |
	    MHD_USE_EPOLL_LINUX_ONLY, (uint16_t)port, NULL, NULL,
	    http_dispatch, h,
	    MHD_OPTION_SOCK_ADDR, (struct sockaddr *)&sin,
	    MHD_OPTION_THREAD_POOL_SIZE, 2,
	    MHD_OPTION_CONNECTION_TIMEOUT, 30,
	    MHD_OPTION_CONNECTION_MEMORY_LIMIT, (size_t)64 * 1024,
	    MHD_OPTION_END);
	if (h->h_mhd == NULL) {
		snprintf(err, errlen, "http: cannot listen on %s:%d (in use?)",
		    addr, port);
		free(h);
		return -1;
	}
	di = MHD_get_daemon_info(h->h_mhd, MHD_DAEMON_INFO_BIND_PORT);
	h->h_port = di != NULL ? di->port : port;
	*out = h;
	return 0;
}

void
http_close(struct http *h)
{
	if (h == NULL)
		return;
	if (h->h_mhd != NULL)
		MHD_stop_daemon(h->h_mhd);
	free(h);
}

int
http_port(const struct http *h)
{
	return h->h_port;
}
