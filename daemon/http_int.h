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

/* Status codes counted per route for GET /metrics. */
#define HTTP_NCODES		17

struct probed;
struct http_sse;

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
	/* the last ended campaign, looked up once per status version */
	pthread_mutex_t		 h_last_mtx;
	uint64_t		 h_last_version;	/* 0: not looked up */
	char			 h_last_json[512];
	/* GET /metrics: requests by route and status */
	atomic_uint_fast64_t	 h_nreq[HTTP_NROUTES_MAX + 1][HTTP_NCODES];
};

/* The per-request context: allocated on the first call, freed on completion. */
struct http_req {
	struct http	*rq_h;
	int		 rq_route;	/* index into http_routes, or -1 */
	int		 rq_status;	/* the status replied, for metrics */
	int		 rq_authed;	/* a valid bearer token came */
	int64_t		 rq_id;		/* {id} in the path */
	char		 rq_sid[80];	/* {sid} in the path (a sample id) */
	char		*rq_body;	/* NUL-terminated, malloc'ed */
	size_t		 rq_len;
	int		 rq_too_large;
};

typedef enum MHD_Result (*http_handler)(struct http_req *,
    struct MHD_Connection *);

struct http_route {
	const char	*hr_method;
	const char	*hr_path;	/* {id}: a positive integer, {sid}: a word */
	http_handler	 hr_fn;
	int		 hr_auth;	/* changes state: needs the bearer token */
};

extern const struct http_route http_routes[];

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
 * Append s to buf as a JSON string literal (quoted, escaped).
 * @retval the bytes written, or -1 when it does not fit in len
 */
int	http_json_str(char *buf, size_t len, const char *s);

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
