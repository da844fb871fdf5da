/*
 * http_export.c -- stream a trial's recorded series (force, displacement
 * fields, segment states) as JSON or CSV, straight from the read-only
 * database into MHD's buffers.
 *
 * Owns struct http_stream, which belongs to the MHD response: it is freed
 * (and its pooled connection given back) by the response's free callback.
 * Design notes:
 * (1) A series can be ~320,000 rows: nothing is gathered in memory.  The
 *     reader callback steps the query and formats rows into hs_buf, which
 *     is drained into MHD's buffer; one row never straddles a refill.
 * (2) Values are SQLite's own text of each column (query.h (2)), so a CSV
 *     export is byte for byte what `sqlite3 -csv` prints for the same
 *     SELECT and costs a memcpy per value; JSON differs only in framing
 *     (and null for NULL or a non-finite real).
 * (3) Parameters: from_s / to_s, seconds from the trial's start (its
 *     t_start_ns), bound the rows by t_ns; every=N keeps one row in N,
 *     points=N picks the stride that leaves at most N; columns=a,b picks
 *     and orders columns.  Anything else malformed is a 400.
 * (4) The format is ?format=csv|json, else the Accept header (text/csv
 *     selects CSV), else JSON: {"trial_id", "columns": [...],
 *     "rows": [[...], ...]}.
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <microhttpd.h>

#include "http_int.h"
#include "log.h"

#define HTTP_STREAM_BUF		(64 * 1024)
#define HTTP_STREAM_ROW_MAX	(8 * 1024)	/* room kept for one more row */
#define HTTP_STREAM_MAXCOLS	64

enum http_stream_state {
	HS_HEAD = 0,
	HS_ROWS,
	HS_TAIL,
	HS_DONE
};

struct http_stream {
	struct http		*hs_h;
	struct query		*hs_q;		/* pooled; given back on free */
	int			 hs_csv;
	enum http_stream_state	 hs_state;
	int64_t			 hs_trial;
	int			 hs_ncols;	/* columns kept */
	int			 hs_col[HTTP_STREAM_MAXCOLS];	/* their index */
	int			 hs_nrows;
	char			 hs_buf[HTTP_STREAM_BUF];
	size_t			 hs_off, hs_len;
};

/* The series each endpoint streams. */
struct http_series {
	const char	*se_name;
	enum query_id	 se_rows;
	enum query_id	 se_count;
};

static const struct http_series http_series_force = {
	"force", QUERY_FORCE, QUERY_FORCE_COUNT
};
static const struct http_series http_series_disp = {
	"displacement", QUERY_DISP, QUERY_DISP_COUNT
};
static const struct http_series http_series_segments = {
	"segments", QUERY_SEGMENTS, QUERY_SEGMENTS_COUNT
};

static void
http_stream_free(void *cls)
{
	struct http_stream	*hs = cls;

	if (hs == NULL)
		return;
	http_db_put(hs->hs_h, hs->hs_q);
	free(hs);
}

static int
http_stream_put(struct http_stream *hs, const char *s, size_t n)
{
	if (hs->hs_len + n > sizeof(hs->hs_buf))
		return -1;
	memcpy(hs->hs_buf + hs->hs_len, s, n);
	hs->hs_len += n;
	return 0;
}

/* One value in CSV: text is quoted if it must be. */
static void
http_stream_csv_val(struct http_stream *hs, int i)
{
	enum query_type	 type = query_col_type(hs->hs_q, i);
	const char	*t;
	size_t		 n, k;

	/* the type first: it is undefined once the value is converted */
	if (type == QUERY_T_NULL)
		return;
	t = query_col_text(hs->hs_q, i, &n);
	if (type != QUERY_T_TEXT ||
	    strpbrk(t, ",\"\r\n") == NULL) {
		(void)http_stream_put(hs, t, n);
		return;
	}
	(void)http_stream_put(hs, "\"", 1);
	for (k = 0; k < n; k++) {
		if (t[k] == '"')
			(void)http_stream_put(hs, "\"", 1);
		(void)http_stream_put(hs, t + k, 1);
	}
	(void)http_stream_put(hs, "\"", 1);
}

static void
http_stream_json_val(struct http_stream *hs, int i)
{
	const char	*t;
	char		 tmp[HTTP_STREAM_ROW_MAX];
	size_t		 n;
	int		 len;

	switch (query_col_type(hs->hs_q, i)) {
	case QUERY_T_NULL:
		(void)http_stream_put(hs, "null", 4);
		return;
	case QUERY_T_REAL:
		if (!isfinite(query_col_real(hs->hs_q, i))) {
			(void)http_stream_put(hs, "null", 4);
			return;
		}
		/* FALLTHROUGH */
	case QUERY_T_INT:
		t = query_col_text(hs->hs_q, i, &n);
		(void)http_stream_put(hs, t, n);
		return;
	case QUERY_T_TEXT:
		t = query_col_text(hs->hs_q, i, NULL);
		if ((len = http_json_str(tmp, sizeof(tmp), t)) < 0)
			(void)http_stream_put(hs, "null", 4);
		else
			(void)http_stream_put(hs, tmp, (size_t)len);
		return;
	}
}

/* Refill hs_buf (it is empty): the head, rows while they fit, the tail. */
static int
http_stream_fill(struct http_stream *hs)
{
	char	head[128];
	int	j, rc, n;

	hs->hs_off = hs->hs_len = 0;
	if (hs->hs_state == HS_HEAD) {
		if (!hs->hs_csv) {
			n = snprintf(head, sizeof(head), "{\"trial_id\":%" PRId64
			    ",\"columns\":[", hs->hs_trial);
			(void)http_stream_put(hs, head, (size_t)n);
		}
		for (j = 0; j < hs->hs_ncols; j++) {
			const char *name = query_col_name(hs->hs_q,
			    hs->hs_col[j]);

			if (j > 0)
				(void)http_stream_put(hs, ",", 1);
			if (!hs->hs_csv)
				(void)http_stream_put(hs, "\"", 1);
			(void)http_stream_put(hs, name, strlen(name));
			if (!hs->hs_csv)
				(void)http_stream_put(hs, "\"", 1);
		}
		if (hs->hs_csv)
			(void)http_stream_put(hs, "\n", 1);
		else
			(void)http_stream_put(hs, "],\"rows\":[", 10);
		hs->hs_state = HS_ROWS;
	}
	/* (1) */
	while (hs->hs_state == HS_ROWS &&
	    hs->hs_len + HTTP_STREAM_ROW_MAX <= sizeof(hs->hs_buf)) {
		if ((rc = query_step(hs->hs_q)) == -1) {
			log_warnx("http: export trial %" PRId64 ": %s",
			    hs->hs_trial, query_errmsg(hs->hs_q));
			return -1;
		}
		if (rc == 0) {
			hs->hs_state = HS_TAIL;
			break;
		}
		if (!hs->hs_csv)
			(void)http_stream_put(hs, hs->hs_nrows > 0 ? ",[" : "[",
			    hs->hs_nrows > 0 ? 2 : 1);
		for (j = 0; j < hs->hs_ncols; j++) {
			if (j > 0)
				(void)http_stream_put(hs, ",", 1);
			if (hs->hs_csv)
				http_stream_csv_val(hs, hs->hs_col[j]);
			else
				http_stream_json_val(hs, hs->hs_col[j]);
		}
		(void)http_stream_put(hs, hs->hs_csv ? "\n" : "]", 1);
		hs->hs_nrows++;
	}
	if (hs->hs_state == HS_TAIL) {
		if (!hs->hs_csv)
			(void)http_stream_put(hs, "]}\n", 3);
		hs->hs_state = HS_DONE;
	}
	return 0;
}

static ssize_t
http_stream_read(void *cls, uint64_t pos, char *buf, size_t max)
{
	struct http_stream	*hs = cls;
	size_t			 out = 0, n;

	(void)pos;
	while (out < max) {
		if (hs->hs_off < hs->hs_len) {
			n = hs->hs_len - hs->hs_off;
			if (n > max - out)
				n = max - out;
			memcpy(buf + out, hs->hs_buf + hs->hs_off, n);
			hs->hs_off += n;
			out += n;
			continue;
		}
		if (hs->hs_state == HS_DONE)
			break;
		if (http_stream_fill(hs) == -1)
			return MHD_CONTENT_READER_END_WITH_ERROR;
	}
	if (out == 0)
		return MHD_CONTENT_READER_END_OF_STREAM;
	return (ssize_t)out;
}

/* (4): 1 for CSV, 0 for JSON, -1 for an unknown ?format. */
static int
http_want_csv(struct MHD_Connection *c)
{
	const char	*f, *a;

	f = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "format");
	if (f != NULL)
		return strcmp(f, "csv") == 0 ? 1 : strcmp(f, "json") == 0 ? 0 :
		    -1;
	a = MHD_lookup_connection_value(c, MHD_HEADER_KIND,
	    MHD_HTTP_HEADER_ACCEPT);
	return a != NULL && strstr(a, "text/csv") != NULL;
}

/* (3): pick the columns named in spec (comma-separated); -1 if unknown. */
static int
http_stream_columns(struct http_stream *hs, const char *spec)
{
	const char	*p, *e;
	size_t		 n;
	int		 i, nc = query_ncols(hs->hs_q);

	if (nc > HTTP_STREAM_MAXCOLS)
		return -1;
	hs->hs_ncols = 0;
	if (spec == NULL) {
		for (i = 0; i < nc; i++)
			hs->hs_col[hs->hs_ncols++] = i;
		return 0;
	}
	for (p = spec; *p != '\0'; p = *e != '\0' ? e + 1 : e) {
		e = strchr(p, ',');
		if (e == NULL)
			e = p + strlen(p);
		n = (size_t)(e - p);
		for (i = 0; i < nc; i++) {
			const char *name = query_col_name(hs->hs_q, i);

			if (strlen(name) == n && strncmp(name, p, n) == 0)
				break;
		}
		if (i == nc || hs->hs_ncols == HTTP_STREAM_MAXCOLS)
			return -1;
		hs->hs_col[hs->hs_ncols++] = i;
	}
	return hs->hs_ncols > 0 ? 0 : -1;
}

static enum MHD_Result
http_export(struct http_req *rq, struct MHD_Connection *c,
    const struct http_series *se)
{
	struct http_stream	*hs = NULL;
	struct MHD_Response	*r;
	struct query_arg	 id = QUERY_INT(rq->rq_id);
	const char		*cols;
	double			 from_s, to_s;
	int64_t			 every, points, t0 = 0, from_ns, to_ns, n;
	int			 csv, rc, have_from, have_to, i;
	char			 disp[96], detail[160];

	/* (3), (4): every argument is checked before the database is. */
	if ((csv = http_want_csv(c)) == -1)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "format: csv or json");
	if (http_arg_real(c, "from_s", 0, &from_s, &have_from) == -1 ||
	    http_arg_real(c, "to_s", 0, &to_s, &have_to) == -1 ||
	    (have_from && have_to && to_s < from_s) ||
	    fabs(from_s) > 1e9 || fabs(to_s) > 1e9)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "from_s, to_s: seconds from the trial's "
		    "start, from_s <= to_s");
	if (http_arg_int(c, "every", 1, 1000000, 1, &every) == -1 ||
	    http_arg_int(c, "points", 1, 10000000, 0, &points) == -1)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "every, points: positive integers");
	if (MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "every") !=
	    NULL && points != 0)
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", "give every or points, not both");
	cols = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "columns");

	if ((hs = calloc(1, sizeof(*hs))) == NULL)
		return http_reply_json(rq, c, 500, NULL);
	hs->hs_h = rq->rq_h;
	hs->hs_csv = csv;
	hs->hs_trial = rq->rq_id;
	if ((hs->hs_q = http_db_get(rq->rq_h)) == NULL) {
		http_stream_free(hs);
		return http_reply_error(rq, c, 503, "unavailable",
		    "the database cannot be opened");
	}
	rc = query_start(hs->hs_q, QUERY_TRIAL, &id, 1) == 0 ?
	    query_step(hs->hs_q) : -1;
	if (rc == 1) {
		for (i = 0; i < query_ncols(hs->hs_q); i++)
			if (strcmp(query_col_name(hs->hs_q, i),
			    "t_start_ns") == 0)
				t0 = query_col_int(hs->hs_q, i);
	}
	query_end(hs->hs_q);
	if (rc != 1) {
		http_stream_free(hs);
		if (rc == 0)
			return http_reply_error(rq, c, MHD_HTTP_NOT_FOUND,
			    "not_found", "no such trial");
		return http_reply_json(rq, c, 500, NULL);
	}
	from_ns = have_from ? t0 + (int64_t)llround(from_s * 1e9) : INT64_MIN;
	to_ns = have_to ? t0 + (int64_t)llround(to_s * 1e9) : INT64_MAX;
	if (points > 0) {
		struct query_arg	cargs[3] = { QUERY_INT(rq->rq_id),
		    QUERY_INT(from_ns), QUERY_INT(to_ns) };

		if ((n = query_count(hs->hs_q, se->se_count, cargs, 3)) < 0) {
			http_stream_free(hs);
			return http_reply_json(rq, c, 500, NULL);
		}
		every = n > points ? (n + points - 1) / points : 1;
	}
	{
		struct query_arg	args[4] = { QUERY_INT(rq->rq_id),
		    QUERY_INT(from_ns), QUERY_INT(to_ns), QUERY_INT(every) };

		if (query_start(hs->hs_q, se->se_rows, args, 4) == -1) {
			http_stream_free(hs);
			return http_reply_json(rq, c, 500, NULL);
		}
	}
	if (http_stream_columns(hs, cols) == -1) {
		snprintf(detail, sizeof(detail), "columns: a comma-separated "
		    "list of this series' columns (GET without columns= "
		    "lists them)");
		http_stream_free(hs);
		return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
		    "bad_request", detail);
	}
	r = MHD_create_response_from_callback(MHD_SIZE_UNKNOWN, 32 * 1024,
	    http_stream_read, hs, http_stream_free);
	if (r == NULL) {
		http_stream_free(hs);
		return MHD_NO;
	}
	MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, csv ?
	    "text/csv; charset=utf-8" : "application/json");
	snprintf(disp, sizeof(disp), "inline; filename=\"trial-%" PRId64
	    "-%s.%s\"", rq->rq_id, se->se_name, csv ? "csv" : "json");
	MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_DISPOSITION, disp);
	MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
	return http_queue(rq, c, MHD_HTTP_OK, r);
}

enum MHD_Result
http_get_force(struct http_req *rq, struct MHD_Connection *c)
{
	return http_export(rq, c, &http_series_force);
}

enum MHD_Result
http_get_disp(struct http_req *rq, struct MHD_Connection *c)
{
	return http_export(rq, c, &http_series_disp);
}

enum MHD_Result
http_get_segments(struct http_req *rq, struct MHD_Connection *c)
{
	return http_export(rq, c, &http_series_segments);
}
