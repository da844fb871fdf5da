/*
 * http_reply.c -- the reply vocabulary of the HTTP API: every reply leaves
 * through http_queue(), JSON through http_reply_json(), errors through
 * http_reply_error() as {"error": <word>, "detail": <sentence>}; plus the
 * row-to-JSON writer and strict query-argument parsing.
 *
 * Owns nothing beyond each call.  http_queue() destroys the response it
 * queues (STYLE.md (7)) and records the status for GET /metrics.
 */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>
#include <microhttpd.h>

#include "http_int.h"
#include "log.h"

const unsigned int http_codes[HTTP_NCODES] = {
	200, 201, 202, 204, 206, 304, 400, 401, 403, 404, 405, 409, 413, 422,
	500, 503, 0 /* any other */
};

int
http_code_idx(unsigned int code)
{
	int	i;

	for (i = 0; i < HTTP_NCODES - 1; i++)
		if (http_codes[i] == code)
			return i;
	return HTTP_NCODES - 1;
}

enum MHD_Result
http_queue(struct http_req *rq, struct MHD_Connection *c, unsigned int code,
    struct MHD_Response *r)
{
	enum MHD_Result	ret;

	if (r == NULL)
		return MHD_NO;
	if (rq != NULL)
		rq->rq_status = (int)code;
	ret = MHD_queue_response(c, code, r);
	MHD_destroy_response(r);
	return ret;
}

enum MHD_Result
http_reply(struct http_req *rq, struct MHD_Connection *c, unsigned int code,
    const char *type, const char *body, size_t len)
{
	struct MHD_Response	*r;

	r = MHD_create_response_from_buffer(len, (void *)(uintptr_t)body,
	    MHD_RESPMEM_MUST_COPY);
	if (r == NULL)
		return MHD_NO;
	MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, type);
	MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
	return http_queue(rq, c, code, r);
}

enum MHD_Result
http_reply_json(struct http_req *rq, struct MHD_Connection *c,
    unsigned int code, json_t *v)
{
	static const char	 oom[] = "{\"error\":\"internal\",\"detail\":"
	    "\"out of memory or a database error\"}";
	struct MHD_Response	*r;
	char			*s;

	s = v != NULL ? json_dumps(v, JSON_COMPACT | JSON_REAL_PRECISION(15)) :
	    NULL;
	json_decref(v);
	if (s == NULL)
		return http_reply(rq, c, MHD_HTTP_INTERNAL_SERVER_ERROR,
		    "application/json", oom, sizeof(oom) - 1);
	r = MHD_create_response_from_buffer(strlen(s), s, MHD_RESPMEM_MUST_FREE);
	if (r == NULL) {
		free(s);
		return MHD_NO;
	}
	MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE,
	    "application/json");
	MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
	return http_queue(rq, c, code, r);
}

enum MHD_Result
http_reply_error(struct http_req *rq, struct MHD_Connection *c,
    unsigned int code, const char *error, const char *detail)
{
	return http_reply_json(rq, c, code, json_pack("{s:s, s:s}", "error",
	    error, "detail", detail != NULL ? detail : ""));
}

json_t *
http_row_json(struct query *q)
{
	json_t		*o, *v;
	json_error_t	 je;
	const char	*name, *t;
	char		 key[64];
	size_t		 n, len;
	int		 i, nc = query_ncols(q);
	double		 d;

	if ((o = json_object()) == NULL)
		return NULL;
	for (i = 0; i < nc; i++) {
		name = query_col_name(q, i);
		n = strlen(name);
		v = NULL;
		switch (query_col_type(q, i)) {
		case QUERY_T_INT:
			v = json_integer((json_int_t)query_col_int(q, i));
			break;
		case QUERY_T_REAL:
			d = query_col_real(q, i);
			v = isfinite(d) ? json_real(d) : json_null();
			break;
		case QUERY_T_TEXT:
			t = query_col_text(q, i, &len);
			/* query.h (1) */
			if (n > 5 && strcmp(name + n - 5, "_json") == 0) {
				v = json_loadb(t, len, JSON_DECODE_ANY, &je);
				if (v == NULL)
					v = json_stringn(t, len);
			} else
				v = json_stringn(t, len);
			break;
		case QUERY_T_NULL:
			v = json_null();
			break;
		}
		if (n > 5 && strcmp(name + n - 5, "_json") == 0 &&
		    n - 5 < sizeof(key)) {
			memcpy(key, name, n - 5);
			key[n - 5] = '\0';
			name = key;
		}
		if (v == NULL || json_object_set_new(o, name, v) == -1) {
			json_decref(o);
			return NULL;
		}
	}
	return o;
}

json_t *
http_rows_json(struct query *q, enum query_id id, const struct query_arg *args,
    int nargs)
{
	json_t	*a, *o;
	int	 rc;

	if ((a = json_array()) == NULL)
		return NULL;
	if (query_start(q, id, args, nargs) == -1)
		goto fail;
	while ((rc = query_step(q)) == 1) {
		if ((o = http_row_json(q)) == NULL ||
		    json_array_append_new(a, o) == -1)
			goto fail;
	}
	if (rc == -1)
		goto fail;
	return a;
fail:
	log_warnx("http: query %d: %s", (int)id, query_errmsg(q));
	query_end(q);
	json_decref(a);
	return NULL;
}

/*
 * The length of the UTF-8 sequence at p, or 0 when it is not one (a stray
 * continuation byte, an overlong or surrogate form, a sequence cut short).
 */
static size_t
http_utf8_len(const unsigned char *p)
{
	size_t		n, k;
	unsigned int	cp;

	if (p[0] < 0x80)
		return 1;
	if (p[0] >= 0xc2 && p[0] <= 0xdf)
		n = 2, cp = p[0] & 0x1f;
	else if (p[0] >= 0xe0 && p[0] <= 0xef)
		n = 3, cp = p[0] & 0x0f;
	else if (p[0] >= 0xf0 && p[0] <= 0xf4)
		n = 4, cp = p[0] & 0x07;
	else
		return 0;
	for (k = 1; k < n; k++) {
		if ((p[k] & 0xc0) != 0x80)
			return 0;
		cp = cp << 6 | (p[k] & 0x3f);
	}
	if ((n == 3 && (cp < 0x800 || (cp >= 0xd800 && cp <= 0xdfff))) ||
	    (n == 4 && (cp < 0x10000 || cp > 0x10ffff)))
		return 0;
	return n;
}

/*
 * s as a JSON string literal in buf: quotes and backslashes escaped,
 * control characters as \u00XX, bytes that are not UTF-8 as U+FFFD.
 * What does not fit fails (-1), or with cut, ends in "..." (a display
 * text: a rig's fault text may hold anything).
 */
static int
http_json_quote(char *buf, size_t len, const char *s, int cut)
{
	static const char	 hex[] = "0123456789abcdef";
	const unsigned char	*p;
	size_t			 o = 0, n, k, safe;
	char			 esc[8];

	if (len < 6)
		return -1;
	buf[o++] = '"';
	safe = o;		/* the last place "...", the quote and NUL fit */
	for (p = (const unsigned char *)s; *p != '\0'; p += n) {
		if ((n = http_utf8_len(p)) == 0) {
			memcpy(esc, "\\ufffd", 6);
			k = 6;
			n = 1;
		} else if (*p == '"' || *p == '\\') {
			esc[0] = '\\';
			esc[1] = (char)*p;
			k = 2;
		} else if (*p < 0x20) {
			memcpy(esc, "\\u00", 4);
			esc[4] = hex[*p >> 4];
			esc[5] = hex[*p & 15];
			k = 6;
		} else {
			memcpy(esc, p, n);
			k = n;
		}
		if (o + k + 2 > len) {		/* the piece, the quote, NUL */
			if (!cut)
				return -1;
			memcpy(buf + safe, "...", 3);
			o = safe + 3;
			break;
		}
		memcpy(buf + o, esc, k);
		o += k;
		if (o + 5 <= len)
			safe = o;
	}
	buf[o++] = '"';
	buf[o] = '\0';
	return (int)o;
}

int
http_json_str(char *buf, size_t len, const char *s)
{
	return http_json_quote(buf, len, s, 0);
}

int
http_json_text(char *buf, size_t len, const char *s)
{
	return http_json_quote(buf, len, s, 1);
}

int
http_arg_int(struct MHD_Connection *c, const char *name, int64_t min,
    int64_t max, int64_t def, int64_t *out)
{
	const char	*s;
	int64_t		 v;

	*out = def;
	s = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, name);
	if (s == NULL)
		return 0;
	if (http_parse_int(s, min, max, &v) == -1)
		return -1;
	*out = v;
	return 0;
}

int
http_arg_real(struct MHD_Connection *c, const char *name, double def,
    double *out, int *present)
{
	const char	*s;
	double		 v;

	*out = def;
	if (present != NULL)
		*present = 0;
	s = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, name);
	if (s == NULL)
		return 0;
	if (http_parse_real(s, &v) == -1)
		return -1;
	*out = v;
	if (present != NULL)
		*present = 1;
	return 0;
}

void
http_buf_add(struct http_buf *b, const char *fmt, ...)
{
	va_list	 ap;
	char	*ns;
	size_t	 cap;
	int	 n;

	if (b->b_err)
		return;
	for (;;) {
		va_start(ap, fmt);
		n = vsnprintf(b->b_s != NULL ? b->b_s + b->b_len : NULL,
		    b->b_cap - b->b_len, fmt, ap);
		va_end(ap);
		if (n < 0) {
			b->b_err = 1;
			return;
		}
		if (b->b_s != NULL && (size_t)n < b->b_cap - b->b_len) {
			b->b_len += (size_t)n;
			return;
		}
		cap = b->b_cap * 2 + (size_t)n + 4096;
		if ((ns = realloc(b->b_s, cap)) == NULL) {
			b->b_err = 1;
			return;
		}
		b->b_s = ns;
		b->b_cap = cap;
	}
}
