/*
 * http_int.h -- what the http_*.c files share: struct http, the request
 * context, the reply vocabulary, the read-only connection pool and the
 * handlers the route table in http.c points at.  Private to daemon/http*.c.
 */
#ifndef HTTP_INT_H
#define HTTP_INT_H

#include <pthread.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

#include <jansson.h>
#include <microhttpd.h>

#include "query.h"

#define HTTP_BODY_MAX		(64 * 1024)	/* a larger body gets 413 */
#define HTTP_TOKEN_LEN		64		/* hex digits of 32 random bytes */
#define HTTP_DB_POOL		8		/* idle read-only connections kept */
#define HTTP_CALL_MS		5000		/* wait for the main loop */
#define HTTP_LIST_MAX		1000		/* ?limit= ceiling */
#define HTTP_NROUTES_MAX	40
/* Limits against a shared network: see http.c (6). */
#define HTTP_CONN_MAX		4096		/* connections in total: http.c (10) */
#define HTTP_CONN_SPARE		256		/* kept free by evicting half-open ones */
#define HTTP_CONN_PER_IP	32		/* connections from one address */
#define HTTP_CONN_MEMORY	(32 * 1024)	/* per connection: headers fit */
#define HTTP_IDLE_S		30		/* MHD drops an idle connection */
#define HTTP_HEADER_S		10		/* to send a request's headers */
#define HTTP_AUTH_BURST		20		/* failed tokens before 429 */
#define HTTP_AUTH_REFILL_S	2		/* one more failure allowed per */
#define HTTP_SID_LEN		80		/* {sid}: under this many bytes */
#define HTTP_QUERY_MAX		16		/* query arguments per request */
#define HTTP_QUERY_KEY_MAX	32		/* bytes of an argument's name */
#define HTTP_QUERY_VALUE_MAX	1024		/* bytes of an argument's value */

/* Status codes counted per route for GET /metrics. */
#define HTTP_NCODES		17

struct probed;
struct http_sse;
struct http_guard;

/* One slot of the read-only connection pool. */
struct http_db {
	pthread_mutex_t	 hd_mtx;
	struct query	*hd_idle[HTTP_DB_POOL];
	int		 hd_nidle;
};

struct http {
	struct MHD_Daemon	*h_mhd;
	struct probed		*h_pd;
	int			 h_port;
	char			 h_token[HTTP_TOKEN_LEN + 1];
	struct http_db		 h_db;
	struct http_sse		*h_sse;
	struct http_guard	*h_guard;
	/* the last ended campaign, looked up once per status version, and
	   the last /status answer, built once per publication (ss_gen) */
	pthread_mutex_t		 h_last_mtx;
	uint64_t		 h_last_version;	/* 0: not looked up */
	char			 h_last_json[512];
	struct MHD_Response	*h_status_resp;		/* NULL: none yet */
	uint64_t		 h_status_gen;
	/* GET /metrics: requests by route and status */
	atomic_uint_fast64_t	 h_nreq[HTTP_NROUTES_MAX + 1][HTTP_NCODES];
};

/* The query arguments seen so far, for http_query_add(). */
struct http_query {
	char		 hq_key[HTTP_QUERY_MAX][HTTP_QUERY_KEY_MAX + 1];
	int		 hq_n;
	const char	*hq_err;	/* the first problem: static text, or the request's rq_unknown */
};

/* The per-request context: allocated on the first call, freed on completion. */
struct http_req {
	struct http	*rq_h;
	int		 rq_started;	/* http_dispatch() has seen it: see http.c (1) */
	const char	*rq_bad;	/* malformed (400): static text, see http.c (8) */
	int		 rq_route;	/* index into http_routes, or -1 */
	int		 rq_status;	/* the status replied, for metrics */
	int		 rq_authed;	/* a valid bearer token came */
	int64_t		 rq_id;		/* {id} in the path */
	char		 rq_sid[HTTP_SID_LEN];	/* {sid} in the path (a sample id) */
	char		*rq_body;	/* NUL-terminated, malloc'ed */
	size_t		 rq_len;
	int		 rq_too_large;
	int		 rq_limited;	/* 429: too many failed tokens */
	struct http_query rq_query;	/* the query arguments, checked */
	/* a write waiting for the main loop, its connection suspended */
	struct probed_call *rq_call;
	struct MHD_Connection *rq_conn;
	int		 rq_cmd_type;	/* enum probed_cmd_type */
	int64_t		 rq_cmd_id;
	const char	*rq_what;
	char		 rq_unknown[200];	/* (7): hq_err for an unknown argument */
};

/*
 * The main loop answered (or the command was cancelled): reply now.  Called
 * by the dispatcher when a suspended write is resumed (http_write.c).
 */
enum MHD_Result http_call_finish(struct http_req *rq, struct MHD_Connection *c);

typedef enum MHD_Result (*http_handler)(struct http_req *,
    struct MHD_Connection *);

struct http_route {
	const char	*hr_method;
	const char	*hr_path;	/* {id}: a positive integer, {sid}: a word */
	http_handler	 hr_fn;
	int		 hr_auth;	/* changes state: needs the bearer token */
	const char	*hr_query;	/* the query arguments it reads: "a,b"; NULL: none */
};

extern const struct http_route http_routes[];

/* --- the request line (http_route.c): pure, shared with the fuzzer ------ */

/*
 * Match url against one route's pattern.
 * @param[out] id   {id}: a positive decimal integer without sign or spaces
 * @param[out] sid  {sid}: a word (A-Z a-z 0-9 - _ . :) under sidlen bytes
 * @retval 1 matched
 * @retval 0 not
 * @retval -1 the shape matched but {id} or {sid} is not valid (404)
 */
int	http_route_match(const char *pat, const char *url, int64_t *id,
	    char *sid, size_t sidlen);

/*
 * Find the route for method and url in http_routes[].
 * @param[out] known  1 if some route's path matches (so: 405, not 404)
 * @param[out] badid  1 if the path matched but its id is not valid
 * @retval the route's index, or -1
 */
int	http_route_find(const char *url, const char *method, int64_t *id,
	    char *sid, size_t sidlen, int *known, int *badid);

/* The methods url allows, as "GET, POST" in allow (len bytes). */
void	http_route_allow(const char *url, char *allow, size_t len);

/* @retval 1 if s[0..n) is a non-empty word (A-Z a-z 0-9 - _ . :), else 0 */
int	http_word_ok(const char *s, size_t n);

/* @retval 1 if s[0..n) is valid UTF-8 without NUL, overlongs, surrogates */
int	http_utf8_ok(const char *s, size_t n);


/*
 * Admit one query argument: a word for a name, a bounded UTF-8 value, no
 * name twice, at most HTTP_QUERY_MAX.  Zero hq before the first call.
 * @retval 0 admitted
 * @retval -1 refused; hq_err says why (the request gets 400)
 */
int	http_query_add(struct http_query *hq, const char *key,
	    const char *value);

/*
 * The first admitted argument that known does not list.
 * @param[in] known  comma-separated names (a route's hr_query); NULL: none
 * @retval the name (inside hq), or NULL when every one is known
 */
const char *http_query_unknown(const struct http_query *hq,
	    const char *known);

/*
 * Whether a raw request target (as the client sent it, before decoding)
 * is free of control bytes: none below 0x20 nor 0x7f, raw or as %XX.
 * @retval 1 clean, 0 not (the request gets 400)
 */
int	http_target_ok(const char *raw);

/*
 * Parse a strict decimal integer in [min, max] (no sign '+', no spaces).
 * @retval 0 *out set / -1 not one
 */
int	http_parse_int(const char *s, int64_t min, int64_t max, int64_t *out);

/* Parse a strict finite number.  @retval 0 *out set / -1 not one */
int	http_parse_real(const char *s, double *out);

/* --- replies (http_reply.c) -------------------------------------------- */

/*
 * Queue a reply from a buffer (copied) with Content-Type type.
 * @retval MHD's answer to MHD_queue_response()
 */
enum MHD_Result	http_reply(struct http_req *rq, struct MHD_Connection *c,
		    unsigned int code, const char *type, const char *body,
		    size_t len);

/* Queue a JSON reply; takes ownership of v (NULL: 500). */
enum MHD_Result	http_reply_json(struct http_req *rq, struct MHD_Connection *c,
		    unsigned int code, json_t *v);

/* Queue the error envelope {"error": error, "detail": detail}. */
enum MHD_Result	http_reply_error(struct http_req *rq,
		    struct MHD_Connection *c, unsigned int code,
		    const char *error, const char *detail);

/* Queue an already built response and destroy it; counts the status. */
enum MHD_Result	http_queue(struct http_req *rq, struct MHD_Connection *c,
		    unsigned int code, struct MHD_Response *r);

/* The index into the metrics table of a status code. */
int		http_code_idx(unsigned int code);
extern const unsigned int http_codes[HTTP_NCODES];

/*
 * The current row as a JSON object: column names as keys, see query.h (1).
 * @retval a new object, or NULL (out of memory)
 */
json_t	*http_row_json(struct query *q);

/*
 * Run a query and collect every row as an array of objects.
 * @retval a new array, or NULL (error; logged)
 */
json_t	*http_rows_json(struct query *q, enum query_id id,
	    const struct query_arg *args, int nargs);

/*
 * Write s to buf as a JSON string literal (quoted, escaped; bytes that are
 * not UTF-8 as U+FFFD).
 * @retval the bytes written, or -1 when it does not fit in len
 */
int	http_json_str(char *buf, size_t len, const char *s);
/* The same for a display text: what does not fit ends in "...". */
int	http_json_text(char *buf, size_t len, const char *s);

/* A growing text buffer for built replies (metrics, SVG). */
struct http_buf {
	char	*b_s;		/* malloc'ed; the reply takes it */
	size_t	 b_len, b_cap;
	int	 b_err;		/* out of memory: the text is incomplete */
};

/* Append printf-style to b; on failure b_err is set and later calls do nothing. */
void	http_buf_add(struct http_buf *b, const char *fmt, ...)
	    __attribute__((format(printf, 2, 3)));

/* --- parameters (http_reply.c) --------------------------------------- */

/*
 * Strict integer query argument name in [min, max]; absent: *out = def.
 * @retval 0 ok
 * @retval -1 present and not an integer in range (the caller replies 400)
 */
int	http_arg_int(struct MHD_Connection *c, const char *name, int64_t min,
	    int64_t max, int64_t def, int64_t *out);

/* A strict number (finite), as http_arg_int(). */
int	http_arg_real(struct MHD_Connection *c, const char *name, double def,
	    double *out, int *present);

/* --- the read-only connection pool (http.c) ---------------------------- */

/* A connection for this thread's use; NULL when the database won't open. */
struct query	*http_db_get(struct http *h);

/* Give it back (NULL is fine). */
void		 http_db_put(struct http *h, struct query *q);

/* --- handlers ----------------------------------------------------------- */

/* http_read.c */
enum MHD_Result	http_get_status(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_get_campaigns(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_get_campaign(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_get_summary(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_get_trials(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_get_trial(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_get_samples(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_get_sample(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_get_audit(struct http_req *, struct MHD_Connection *);

/* http_write.c */
enum MHD_Result	http_post_campaigns(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_post_pause(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_post_resume(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_post_stop(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_post_abort(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_delete_campaign(struct http_req *,
		    struct MHD_Connection *);
enum MHD_Result	http_post_samples(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_post_stop_all(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_get_rigs(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_post_rig_retract(struct http_req *,
		    struct MHD_Connection *);
enum MHD_Result	http_post_ack_safety(struct http_req *,
		    struct MHD_Connection *);

/* http_export.c */
enum MHD_Result	http_get_force(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_get_disp(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_get_segments(struct http_req *, struct MHD_Connection *);

/* http_sse.c */
/*
 * The event streams' ticker: started by http_open(); http_sse_shutdown()
 * ends every stream and the ticker (before MHD stops), http_sse_close()
 * frees (after).  Both accept a half-built or absent state.
 */
int		http_sse_open(struct http *h);
void		http_sse_shutdown(struct http *h);
void		http_sse_close(struct http *h);
enum MHD_Result	http_get_events(struct http_req *, struct MHD_Connection *);

/* http_metrics.c */
enum MHD_Result	http_get_metrics(struct http_req *, struct MHD_Connection *);

/* http_svg.c */
enum MHD_Result	http_get_trial_svg(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_get_campaign_svg(struct http_req *,
		    struct MHD_Connection *);
enum MHD_Result	http_get_campaign_disp_svg(struct http_req *,
		    struct MHD_Connection *);

/* http_assets.c */
enum MHD_Result	http_get_root(struct http_req *, struct MHD_Connection *);
enum MHD_Result	http_get_openapi(struct http_req *, struct MHD_Connection *);

/* http_guard.c: the connection guard, see http.c (6) */

/* Start / stop the guard's reaper thread.  Close accepts a half-built state. */
int	http_guard_open(struct http *h);
void	http_guard_close(struct http *h);

/* MHD_OPTION_NOTIFY_CONNECTION: track a connection from accept to close. */
void	http_guard_notify(void *cls, struct MHD_Connection *c,
	    void **socket_context, enum MHD_ConnectionNotificationCode toe);

/* A request's headers have arrived (busy 1) or its reply is done (0). */
void	http_guard_busy(struct http *h, struct MHD_Connection *c, int busy);

/* @retval 1 if the client may try the token now, 0 if it gets 429 */
int	http_guard_auth_allowed(struct http *h, struct MHD_Connection *c);

/* Count a failed token against the client's address. */
void	http_guard_auth_failed(struct http *h, struct MHD_Connection *c);

/* http_auth.c */

/*
 * Load the bearer token from path, creating the file (mode 0600, 32 random
 * bytes in hex) if it does not exist.  The token is never logged.
 * @param[out] tok  HTTP_TOKEN_LEN hex digits and a NUL
 * @retval 0 / -1 (err says why, without the token)
 */
int	http_auth_load(const char *path, char tok[HTTP_TOKEN_LEN + 1],
	    char *err, size_t errlen);

/* Whether the request carries "Authorization: Bearer <tok>" (constant time). */
int	http_auth_check(const struct http *h, struct MHD_Connection *c);

#endif /* HTTP_INT_H */
