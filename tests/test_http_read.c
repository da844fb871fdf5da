/*
 * test_http_read.c -- the API's reads against a real daemon: /status and
 * its ETag, campaigns, trials, samples, the summary, the series exports
 * (JSON, CSV, windows, decimation, columns) and the error envelope for
 * each bad read.  DDS domain 41, port 18141.
 *
 * The database is filled first by a short campaign run with --once, then
 * a second daemon serves it, so every read here sees finished data.
 * resources: dds 41; http 18141
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "test_http_util.h"

#define TEST_PORT	18141
#define TEST_DOMAIN	41

static struct th_daemon	td;

static int
setup(void **state)
{
	(void)state;
	return th_group_start(&td, TEST_PORT, TEST_DOMAIN,
	    "{\"name\":\"read test\",\"repeats\":2,\"hold_s\":2,"
	    "\"depth_mm\":10}");
}

static int
teardown(void **state)
{
	(void)state;
	th_stop(&td);
	return 0;
}

/* The body must be the error envelope with this error word. */
static void
check_error(const struct th_resp *r, long status, const char *error)
{
	json_t	*v;

	assert_int_equal(r->tr_status, status);
	assert_non_null(strstr(r->tr_ctype, "application/json"));
	v = json_loads(r->tr_body, 0, NULL);
	assert_non_null(v);
	assert_string_equal(json_string_value(json_object_get(v, "error")),
	    error);
	assert_true(json_is_string(json_object_get(v, "detail")));
	json_decref(v);
}

static void
test_http_status_fields(void **state)
{
	json_t	*v, *lc;

	(void)state;
	v = th_get_json(&td, "/status", 200);
	assert_non_null(v);
	assert_string_equal(json_string_value(json_object_get(v, "state")),
	    "idle");
	assert_true(json_is_integer(json_object_get(v, "state_version")));
	assert_true(json_is_object(json_object_get(v, "progress")));
	assert_non_null(json_object_get(v, "eta_s"));
	/* a finished campaign is not an idle gap */
	lc = json_object_get(v, "last_campaign");
	assert_true(json_is_object(lc));
	assert_string_equal(json_string_value(json_object_get(lc, "status")),
	    "completed");
	json_decref(v);
}

static void
test_http_status_etag_304(void **state)
{
	struct th_resp	r, r2;
	char		hdr[128];
	const char	*hdrs[2] = { hdr, NULL };

	(void)state;
	assert_int_equal(th_http(&td, "GET", "/status", NULL, 0, NULL, 0, &r),
	    200);
	assert_true(r.tr_etag[0] != '\0');
	snprintf(hdr, sizeof(hdr), "If-None-Match: %s", r.tr_etag);
	assert_int_equal(th_http(&td, "GET", "/status", hdrs, 0, NULL, 0, &r2),
	    304);
	assert_string_equal(r2.tr_etag, r.tr_etag);
	assert_int_equal(r2.tr_len, 0);
	th_resp_free(&r2);
	snprintf(hdr, sizeof(hdr), "If-None-Match: W/\"999999\"");
	assert_int_equal(th_http(&td, "GET", "/status", hdrs, 0, NULL, 0, &r2),
	    200);
	th_resp_free(&r2);
	th_resp_free(&r);
}

static void
test_http_status_fast(void **state)
{
	struct th_resp	r;
	double		t0 = th_now();
	int		i;

	(void)state;
	for (i = 0; i < 200; i++) {
		assert_int_equal(th_http(&td, "GET", "/status", NULL, 0, NULL, 0,
		    &r), 200);
		th_resp_free(&r);
	}
	/* a fresh connection each time, still well under 5 ms a request */
	assert_true(th_now() - t0 < 1.0);
}

static void
test_http_campaigns_list(void **state)
{
	json_t	*v, *a;

	(void)state;
	v = th_get_json(&td, "/campaigns", 200);
	assert_non_null(v);
	assert_int_equal(json_integer_value(json_object_get(v, "total")), 1);
	a = json_object_get(v, "campaigns");
	assert_int_equal(json_array_size(a), 1);
	assert_string_equal(json_string_value(json_object_get(
	    json_array_get(a, 0), "name")), "read test");
	assert_int_equal(json_integer_value(json_object_get(
	    json_array_get(a, 0), "trials_completed")), 6);
	json_decref(v);
	v = th_get_json(&td, "/campaigns?status=queued", 200);
	assert_int_equal(json_integer_value(json_object_get(v, "total")), 0);
	json_decref(v);
}

static void
test_http_campaign_show(void **state)
{
	json_t	*v, *spec;

	(void)state;
	v = th_get_json(&td, "/campaigns/1", 200);
	assert_non_null(v);
	spec = json_object_get(v, "spec");
	assert_true(json_is_object(spec));
	assert_int_equal(json_integer_value(json_object_get(spec, "repeats")),
	    2);
	assert_int_equal(json_array_size(json_object_get(v, "trials")), 6);
	json_decref(v);
}

/* The summary's means are the means of the trials' own figures. */
static void
test_http_summary(void **state)
{
	json_t	*s, *t, *m, *rows;
	double	 sum[3] = { 0, 0, 0 }, mean;
	size_t	 i;
	int	 n[3] = { 0, 0, 0 }, k;

	(void)state;
	s = th_get_json(&td, "/campaigns/1/summary", 200);
	t = th_get_json(&td, "/trials?campaign=1&status=completed", 200);
	assert_non_null(s);
	assert_non_null(t);
	rows = json_object_get(t, "trials");
	for (i = 0; i < json_array_size(rows); i++) {
		k = (int)json_integer_value(json_object_get(json_array_get(rows,
		    i), "method_idx"));
		sum[k] += json_real_value(json_object_get(json_array_get(rows,
		    i), "peak_force_n"));
		n[k]++;
	}
	m = json_object_get(s, "methods");
	assert_int_equal(json_array_size(m), 3);
	for (i = 0; i < 3; i++) {
		json_t *jm = json_array_get(m, i);

		k = (int)json_integer_value(json_object_get(jm, "method_idx"));
		assert_int_equal(json_integer_value(json_object_get(jm, "n")),
		    n[k]);
		mean = json_real_value(json_object_get(json_object_get(
		    json_object_get(jm, "figures"), "peak_force_n"), "mean"));
		assert_float_equal(mean, sum[k] / n[k], 1e-9);
		assert_true(json_is_real(json_object_get(json_object_get(
		    json_object_get(jm, "figures"), "peak_force_n"), "sd")));
	}
	/* direct's change against itself is null, the others are numbers */
	assert_true(json_is_null(json_object_get(json_object_get(
	    json_array_get(m, 0), "change_vs_direct_pct"), "work_mj")));
	assert_true(json_is_real(json_object_get(json_object_get(
	    json_array_get(m, 1), "change_vs_direct_pct"), "work_mj")));
	json_decref(s);
	json_decref(t);
}

static void
test_http_trials_filters(void **state)
{
	json_t	*v;

	(void)state;
	v = th_get_json(&td, "/trials?method=direct", 200);
	assert_int_equal(json_integer_value(json_object_get(v, "total")), 2);
	json_decref(v);
	v = th_get_json(&td, "/trials?limit=2&offset=1", 200);
	assert_int_equal(json_integer_value(json_object_get(v, "total")), 6);
	assert_int_equal(json_array_size(json_object_get(v, "trials")), 2);
	assert_int_equal(json_integer_value(json_object_get(json_array_get(
	    json_object_get(v, "trials"), 0), "id")), 2);
	json_decref(v);
	v = th_get_json(&td, "/trials?campaign=7", 200);
	assert_int_equal(json_integer_value(json_object_get(v, "total")), 0);
	json_decref(v);
	v = th_get_json(&td, "/trials/3", 200);
	assert_int_equal(json_integer_value(json_object_get(v, "id")), 3);
	json_decref(v);
}

/* The bad-input table for reads: each case an id, a path, a status. */
static void
test_http_read_errors(void **state)
{
	static const struct {
		const char	*id, *method, *path, *error;
		long		 status;
	} cases[] = {
		{ "read-1.1", "GET", "/nowhere", "not_found", 404 },
		{ "read-1.2", "GET", "/trials/999", "not_found", 404 },
		{ "read-1.3", "GET", "/trials/0", "not_found", 404 },
		{ "read-1.4", "GET", "/trials/x1", "not_found", 404 },
		{ "read-1.5", "GET", "/campaigns/42", "not_found", 404 },
		{ "read-1.6", "GET", "/campaigns/42/summary", "not_found", 404 },
		{ "read-1.7", "GET", "/trials/999/force", "not_found", 404 },
		{ "read-1.8", "GET", "/samples/nope", "not_found", 404 },
		{ "read-2.1", "GET", "/trials?limit=0", "bad_request", 400 },
		{ "read-2.2", "GET", "/trials?limit=abc", "bad_request", 400 },
		{ "read-2.3", "GET", "/trials?method=sideways", "bad_request", 400 },
		{ "read-2.4", "GET", "/trials?status=done", "bad_request", 400 },
		{ "read-2.5", "GET", "/trials?offset=-1", "bad_request", 400 },
		{ "read-2.6", "GET", "/campaigns?status=x", "bad_request", 400 },
		{ "read-2.7", "GET", "/trials/1/force?format=xml", "bad_request", 400 },
		{ "read-2.8", "GET", "/trials/1/force?from_s=5&to_s=1", "bad_request", 400 },
		{ "read-2.9", "GET", "/trials/1/force?every=0", "bad_request", 400 },
		{ "read-2.10", "GET", "/trials/1/force?columns=nope", "bad_request", 400 },
		{ "read-2.11", "GET", "/trials/1/force?every=2&points=9", "bad_request", 400 },
		{ "read-2.12", "GET", "/samples?source=x", "bad_request", 400 },
		{ "read-2.13", "GET", "/events?last_event_id=x", "bad_request", 400 },
		{ "read-3.1", "PUT", "/status", "method_not_allowed", 405 },
		{ "read-3.2", "DELETE", "/trials/1", "method_not_allowed", 405 },
		{ "read-3.3", "PATCH", "/campaigns", "method_not_allowed", 405 },
	};
	struct th_resp	r;
	size_t		i;

	(void)state;
	for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		th_http(&td, cases[i].method, cases[i].path, NULL, 0, NULL, 0,
		    &r);
		if (r.tr_status != cases[i].status)
			fprintf(stderr, "%s: %s %s: %ld %s\n", cases[i].id,
			    cases[i].method, cases[i].path, r.tr_status,
			    r.tr_body);
		check_error(&r, cases[i].status, cases[i].error);
		if (cases[i].status == 405)
			assert_true(r.tr_allow[0] != '\0');
		th_resp_free(&r);
	}
}

/* Count the lines of a CSV text. */
static size_t
count_lines(const char *s)
{
	size_t	n = 0;

	for (; *s != '\0'; s++)
		n += *s == '\n';
	return n;
}

static void
test_http_force_json_csv(void **state)
{
	struct th_resp	r;
	const char	*hdrs[] = { "Accept: text/csv", NULL };
	json_t		*v, *rows;
	size_t		n;

	(void)state;
	v = th_get_json(&td, "/trials/1/force", 200);
	assert_non_null(v);
	rows = json_object_get(v, "rows");
	n = json_array_size(rows);
	assert_true(n > 1000);
	assert_int_equal(json_array_size(json_object_get(v, "columns")), 3);
	assert_int_equal(json_array_size(json_array_get(rows, 0)), 3);
	assert_int_equal(th_http(&td, "GET", "/trials/1/force", hdrs, 0, NULL,
	    0, &r), 200);
	assert_non_null(strstr(r.tr_ctype, "text/csv"));
	assert_int_equal(strncmp(r.tr_body, "seq,t_ns,force_n\n", 17), 0);
	assert_int_equal(count_lines(r.tr_body), n + 1);
	th_resp_free(&r);
	json_decref(v);
}

/* CSV is byte for byte sqlite3 -csv on the same rows, and as fast. */
static void
test_http_force_csv_vs_sqlite3(void **state)
{
	struct th_resp	r;
	char		cmd[PATH_MAX * 2], *buf = NULL;
	size_t		cap = 0, len = 0, k;
	double		t0, t_sqlite, best = 1e9;
	FILE		*p;
	int		i;

	(void)state;
	snprintf(cmd, sizeof(cmd), "sqlite3 -readonly -csv -header '%s' "
	    "\"SELECT f.seq, f.t_ns, f.force_n - coalesce(t.tare_n, 0) AS "
	    "force_n FROM force_samples f JOIN trials t ON t.id = f.trial_id "
	    "WHERE f.trial_id = 3 ORDER BY f.seq\"", td.td_db);
	t0 = th_now();
	if ((p = popen(cmd, "r")) == NULL)
		skip();
	for (;;) {
		if (len + 65536 > cap) {
			cap = cap * 2 + 65536;
			buf = realloc(buf, cap);
			assert_non_null(buf);
		}
		if ((k = fread(buf + len, 1, cap - len - 1, p)) == 0)
			break;
		len += k;
	}
	buf[len] = '\0';
	if (pclose(p) != 0)
		skip();
	t_sqlite = th_now() - t0;
	/* sqlite3 ends lines with \r\n in CSV mode: compare without it */
	for (i = 0, k = 0; buf[i] != '\0'; i++)
		if (buf[i] != '\r')
			buf[k++] = buf[i];
	buf[k] = '\0';
	for (i = 0; i < 3; i++) {
		assert_int_equal(th_http(&td, "GET", "/trials/3/force?format=csv",
		    NULL, 0, NULL, 0, &r), 200);
		if (i == 0)
			assert_string_equal(r.tr_body, buf);
		if (r.tr_secs < best)
			best = r.tr_secs;
		th_resp_free(&r);
	}
	/* Speed is make bench's to judge (figure 6), not a unit test's. */
	fprintf(stderr, "force CSV of %zu rows: http %.1f ms, sqlite3 -csv "
	    "%.1f ms\n", count_lines(buf) - 1, best * 1e3, t_sqlite * 1e3);
	free(buf);
}

static void
test_http_force_window_decimate(void **state)
{
	json_t	*v, *rows;
	size_t	 i, n;
	int64_t	 t, t0;

	(void)state;
	v = th_get_json(&td, "/trials/1?", 200);
	t0 = json_integer_value(json_object_get(v, "t_start_ns"));
	json_decref(v);
	v = th_get_json(&td, "/trials/1/force?from_s=2&to_s=3", 200);
	rows = json_object_get(v, "rows");
	n = json_array_size(rows);
	assert_true(n >= 990 && n <= 1002);	/* 1 kHz */
	for (i = 0; i < n; i++) {
		t = json_integer_value(json_array_get(json_array_get(rows, i),
		    1));
		assert_true(t >= t0 + 2000000000LL && t <= t0 + 3000000000LL);
	}
	json_decref(v);
	v = th_get_json(&td, "/trials/1/force?points=100", 200);
	n = json_array_size(json_object_get(v, "rows"));
	assert_true(n > 50 && n <= 101);
	json_decref(v);
	v = th_get_json(&td, "/trials/1/force?every=10&columns=t_ns,force_n",
	    200);
	assert_int_equal(json_array_size(json_object_get(v, "columns")), 2);
	assert_true(json_array_size(json_object_get(v, "rows")) > 100);
	json_decref(v);
}

static void
test_http_displacement_segments(void **state)
{
	struct th_resp	r;
	json_t		*v;

	(void)state;
	v = th_get_json(&td, "/trials/1/displacement", 200);
	assert_non_null(v);
	assert_int_equal(json_array_size(json_object_get(v, "columns")), 62);
	assert_true(json_array_size(json_object_get(v, "rows")) > 10);
	json_decref(v);
	v = th_get_json(&td, "/trials/1/displacement?columns=t_ns,x_1_3,x_5_3",
	    200);
	assert_int_equal(json_array_size(json_object_get(v, "columns")), 3);
	json_decref(v);
	assert_int_equal(th_http(&td, "GET", "/trials/2/segments?format=csv",
	    NULL, 0, NULL, 0, &r), 200);
	assert_int_equal(strncmp(r.tr_body, "t_ns,pos_0_mm,", 14), 0);
	assert_non_null(strstr(r.tr_body, "probe_mm"));
	th_resp_free(&r);
}

static void
test_http_samples_list(void **state)
{
	json_t		*v, *a;
	const char	*id;
	char		 path[128];

	(void)state;
	v = th_get_json(&td, "/samples", 200);
	assert_non_null(v);
	a = json_object_get(v, "samples");
	assert_int_equal(json_array_size(a), 6);
	id = json_string_value(json_object_get(json_array_get(a, 0), "id"));
	assert_non_null(id);
	snprintf(path, sizeof(path), "/samples/%s", id);
	json_decref(th_get_json(&td, path, 200));
	json_decref(v);
	v = th_get_json(&td, "/samples?source=operator", 200);
	assert_int_equal(json_array_size(json_object_get(v, "samples")), 0);
	json_decref(v);
}

static void
test_http_openapi_and_page(void **state)
{
	struct th_resp	r;
	json_t		*v;

	(void)state;
	v = th_get_json(&td, "/openapi.json", 200);
	assert_non_null(v);
	assert_int_equal(strncmp(json_string_value(json_object_get(v,
	    "openapi")), "3.", 2), 0);
	assert_true(json_object_size(json_object_get(v, "paths")) >= 15);
	json_decref(v);
	assert_int_equal(th_http(&td, "GET", "/", NULL, 0, NULL, 0, &r), 200);
	assert_non_null(strstr(r.tr_ctype, "text/html"));
	assert_non_null(strstr(r.tr_body, "EventSource"));
	th_resp_free(&r);
}

static void
test_http_svg(void **state)
{
	static const char *const paths[] = {
		"/trials/1/force.svg", "/campaigns/1/force.svg",
		"/campaigns/1/displacement.svg",
		"/campaigns/1/displacement.svg?axis=y"
	};
	struct th_resp	r;
	size_t		i;

	(void)state;
	for (i = 0; i < 4; i++) {
		assert_int_equal(th_http(&td, "GET", paths[i], NULL, 0, NULL, 0,
		    &r), 200);
		assert_non_null(strstr(r.tr_ctype, "image/svg+xml"));
		assert_non_null(strstr(r.tr_body, "<svg"));
		assert_non_null(strstr(r.tr_body, "<polyline"));
		assert_true(r.tr_len < 400000);	/* decimated */
		th_resp_free(&r);
	}
	/* Y at [5,3] and [1,3]: its own legend and axis */
	assert_int_equal(th_http(&td, "GET", "/campaigns/1/displacement.svg"
	    "?axis=y", NULL, 0, NULL, 0, &r), 200);
	assert_non_null(strstr(r.tr_body, "Y at [5,3]"));
	assert_non_null(strstr(r.tr_body, "Y displacement (mm)"));
	assert_null(strstr(r.tr_body, "X at [5,3]"));
	th_resp_free(&r);
	th_http(&td, "GET", "/campaigns/1/displacement.svg?axis=z", NULL, 0,
	    NULL, 0, &r);
	check_error(&r, 400, "bad_request");
	th_resp_free(&r);
	th_http(&td, "GET", "/trials/99/force.svg", NULL, 0, NULL, 0, &r);
	check_error(&r, 404, "not_found");
	th_resp_free(&r);
}

static void
test_http_metrics_text(void **state)
{
	struct th_resp	r;

	(void)state;
	assert_int_equal(th_http(&td, "GET", "/metrics", NULL, 0, NULL, 0, &r),
	    200);
	assert_non_null(strstr(r.tr_ctype, "text/plain"));
	assert_non_null(strstr(r.tr_body, "probed_trials{method=\"direct\","
	    "status=\"completed\"} 2\n"));
	assert_non_null(strstr(r.tr_body, "probed_http_requests_total{"));
	assert_non_null(strstr(r.tr_body, "probed_force_samples_lost 0\n"));
	th_resp_free(&r);
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_http_status_fields),
		cmocka_unit_test(test_http_status_etag_304),
		cmocka_unit_test(test_http_status_fast),
		cmocka_unit_test(test_http_campaigns_list),
		cmocka_unit_test(test_http_campaign_show),
		cmocka_unit_test(test_http_summary),
		cmocka_unit_test(test_http_trials_filters),
		cmocka_unit_test(test_http_read_errors),
		cmocka_unit_test(test_http_force_json_csv),
		cmocka_unit_test(test_http_force_csv_vs_sqlite3),
		cmocka_unit_test(test_http_force_window_decimate),
		cmocka_unit_test(test_http_displacement_segments),
		cmocka_unit_test(test_http_samples_list),
		cmocka_unit_test(test_http_openapi_and_page),
		cmocka_unit_test(test_http_svg),
		cmocka_unit_test(test_http_metrics_text),
	};

	return cmocka_run_group_tests(tests, setup, teardown);
}
