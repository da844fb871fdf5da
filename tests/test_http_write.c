/*
 * test_http_write.c -- the API's state-changing requests against a real
 * daemon: the bearer token (401, and the token never in the log), the
 * bad-input table (400, 413, 422: nothing changes), submitting a campaign
 * and running it to the end, pause/resume/abort, delete (queued only: 409
 * otherwise), unknown ids (404) and operator samples.  DDS domain 42,
 * port 18142.
 * resources: dds 42; http 18142
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "test_http_util.h"

#define TEST_PORT	18142
#define TEST_DOMAIN	42
#define TW_WAIT_S	60	/* the bound on a wait; reached only on failure */
#define SHORT		"{\"name\":\"short\",\"repeats\":1,\"hold_s\":2," \
			"\"depth_mm\":10}"
/* long enough in rig time to be caught running (hold 20 min per trial) */
#define LONG		"{\"name\":\"long\",\"repeats\":2,\"hold_s\":1200," \
			"\"depth_mm\":10}"

static struct th_daemon	td;

static int
setup(void **state)
{
	(void)state;
	return th_group_start(&td, TEST_PORT, TEST_DOMAIN, NULL);
}

static int
teardown(void **state)
{
	(void)state;
	th_stop(&td);
	return 0;
}

static long
post(const char *path, const char *body, int auth, struct th_resp *r)
{
	return th_http(&td, "POST", path, NULL, auth, body,
	    body != NULL ? strlen(body) : 0, r);
}

static json_int_t
count_campaigns(void)
{
	json_t		*v = th_get_json(&td, "/campaigns", 200);
	json_int_t	 n;

	assert_non_null(v);
	n = json_integer_value(json_object_get(v, "total"));
	json_decref(v);
	return n;
}

static const char *
error_of(const struct th_resp *r, char *buf, size_t len)
{
	json_t	*v = json_loads(r->tr_body, 0, NULL);

	snprintf(buf, len, "%s", v != NULL ? json_string_value(
	    json_object_get(v, "error")) : "(not JSON)");
	json_decref(v);
	return buf;
}

static json_int_t
submit(const char *doc)
{
	struct th_resp	r;
	json_t		*v;
	json_int_t	 id;

	assert_int_equal(post("/campaigns", doc, 1, &r), 201);
	v = json_loads(r.tr_body, 0, NULL);
	assert_non_null(v);
	id = json_integer_value(json_object_get(v, "id"));
	assert_true(id > 0);
	assert_non_null(strstr(r.tr_location, "/campaigns/"));
	json_decref(v);
	th_resp_free(&r);
	return id;
}

static const char *
campaign_status(json_int_t id, char *buf, size_t len)
{
	char	 path[64];
	json_t	*v;

	struct th_resp	r;

	snprintf(path, sizeof(path), "/campaigns/%" JSON_INTEGER_FORMAT, id);
	v = th_http(&td, "GET", path, NULL, 0, NULL, 0, &r) == 200 ?
	    json_loads(r.tr_body, 0, NULL) : NULL;
	th_resp_free(&r);
	snprintf(buf, len, "%s", v != NULL ? json_string_value(
	    json_object_get(v, "status")) : "?");
	json_decref(v);
	return buf;
}

/* Wait until campaign id has the status want; -1 on timeout. */
static int
wait_status(json_int_t id, const char *want, double timeout_s)
{
	char	st[32];
	double	t0 = th_now();

	while (th_now() - t0 < timeout_s) {
		if (strcmp(campaign_status(id, st, sizeof(st)), want) == 0)
			return 0;
		th_sleep_ms(50);
	}
	fprintf(stderr, "campaign %" JSON_INTEGER_FORMAT ": %s, not %s\n", id,
	    st, want);
	return -1;
}

/* The bad-input table for writes: each leaves the campaigns untouched. */
static void
test_http_write_errors(void **state)
{
	static const struct {
		const char	*id, *method, *path, *body, *error;
		int		 auth;
		long		 status;
	} cases[] = {
		{ "write-1.1", "POST", "/campaigns", SHORT, "unauthorized", 0, 401 },
		{ "write-1.2", "POST", "/campaigns/1/pause", NULL, "unauthorized", 0, 401 },
		{ "write-1.3", "DELETE", "/campaigns/1", NULL, "unauthorized", 0, 401 },
		{ "write-1.4", "POST", "/samples", "{\"id\":\"s1\"}", "unauthorized", 0, 401 },
		{ "write-2.1", "POST", "/campaigns", "{\"repeats\":", "bad_request", 1, 400 },
		{ "write-2.2", "POST", "/campaigns", "[1,2]", "bad_request", 1, 400 },
		{ "write-2.3", "POST", "/campaigns", "{\"colour\":\"red\"}", "bad_request", 1, 400 },
		{ "write-2.4", "POST", "/campaigns", "{\"repeats\":\"two\"}", "bad_request", 1, 400 },
		{ "write-2.5", "POST", "/campaigns", "", "bad_request", 1, 400 },
		{ "write-2.6", "POST", "/campaigns/1/pause", "{\"note\":5}", "bad_request", 1, 400 },
		{ "write-2.7", "POST", "/samples", "{\"name\":\"x\"}", "bad_request", 1, 400 },
		{ "write-3.1", "POST", "/campaigns", "{\"repeats\":0}", "out_of_range", 1, 422 },
		{ "write-3.2", "POST", "/campaigns", "{\"depth_mm\":500}", "out_of_range", 1, 422 },
		{ "write-3.3", "POST", "/campaigns", "{\"methods\":[{\"method\":\"direct\",\"speed_mm_s\":99}]}", "out_of_range", 1, 422 },
		{ "write-3.4", "POST", "/campaigns", "{\"hold_s\":-1}", "out_of_range", 1, 422 },
		{ "write-3.5", "POST", "/samples", "{\"id\":\"bad id!\"}", "out_of_range", 1, 422 },
		{ "write-4.1", "POST", "/campaigns/999/pause", NULL, "not_found", 1, 404 },
		{ "write-4.2", "POST", "/campaigns/999/abort", NULL, "not_found", 1, 404 },
		{ "write-4.3", "DELETE", "/campaigns/999", NULL, "not_found", 1, 404 },
		{ "write-4.4", "POST", "/campaigns/0/resume", NULL, "not_found", 1, 404 },
		{ "write-5.1", "GET", "/campaigns/1/pause", NULL, "method_not_allowed", 1, 405 },
		{ "write-5.2", "PUT", "/campaigns", NULL, "method_not_allowed", 1, 405 },
	};
	struct th_resp	r;
	json_int_t	n0;
	size_t		i;
	char		err[64];

	(void)state;
	n0 = count_campaigns();
	for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		th_http(&td, cases[i].method, cases[i].path, NULL,
		    cases[i].auth, cases[i].body, cases[i].body != NULL ?
		    strlen(cases[i].body) : 0, &r);
		if (r.tr_status != cases[i].status)
			fprintf(stderr, "%s: %s %s: %ld %s\n", cases[i].id,
			    cases[i].method, cases[i].path, r.tr_status,
			    r.tr_body);
		assert_int_equal(r.tr_status, cases[i].status);
		assert_string_equal(error_of(&r, err, sizeof(err)),
		    cases[i].error);
		th_resp_free(&r);
	}
	assert_int_equal(count_campaigns(), n0);
}

static void
test_http_wrong_token(void **state)
{
	struct th_resp	r;
	const char	*hdrs[] = { "Authorization: Bearer 0000", NULL };
	const char	*hdrs2[] = { "Authorization: Basic eDp5", NULL };

	(void)state;
	assert_int_equal(th_http(&td, "POST", "/campaigns", hdrs, 0, SHORT,
	    strlen(SHORT), &r), 401);
	th_resp_free(&r);
	assert_int_equal(th_http(&td, "POST", "/campaigns", hdrs2, 0, SHORT,
	    strlen(SHORT), &r), 401);
	th_resp_free(&r);
	assert_int_equal(count_campaigns(), 0);
}

static void
test_http_body_too_large(void **state)
{
	struct th_resp	r;
	char		*big, err[64];
	size_t		 n = 70 * 1024;

	(void)state;
	big = malloc(n + 1);
	assert_non_null(big);
	memset(big, ' ', n);
	big[0] = '{';
	big[n - 1] = '}';
	big[n] = '\0';
	assert_int_equal(post("/campaigns", big, 1, &r), 413);
	assert_string_equal(error_of(&r, err, sizeof(err)), "payload_too_large");
	th_resp_free(&r);
	free(big);
	assert_int_equal(count_campaigns(), 0);
}

static void
test_http_submit_runs_to_end(void **state)
{
	json_int_t	 id;
	json_t		*v;
	char		 path[64];

	(void)state;
	id = submit(SHORT);
	assert_int_equal(wait_status(id, "completed", TW_WAIT_S), 0);
	assert_int_equal(th_wait_idle(&td, TW_WAIT_S), 0);
	snprintf(path, sizeof(path), "/trials?campaign=%" JSON_INTEGER_FORMAT
	    "&status=completed", id);
	v = th_get_json(&td, path, 200);
	assert_int_equal(json_integer_value(json_object_get(v, "total")), 3);
	json_decref(v);
	/* the status no longer shows it running, but says it completed */
	v = th_get_json(&td, "/status", 200);
	assert_int_equal(json_integer_value(json_object_get(json_object_get(v,
	    "last_campaign"), "id")), id);
	json_decref(v);
}

static void
test_http_operator_header(void **state)
{
	struct th_resp	 r;
	const char	*hdrs[] = { "X-Operator: alice", NULL };
	json_t		*v;
	json_int_t	 id;
	char		 path[64];

	(void)state;
	assert_int_equal(th_http(&td, "POST", "/campaigns", hdrs, 1, SHORT,
	    strlen(SHORT), &r), 201);
	v = json_loads(r.tr_body, 0, NULL);
	id = json_integer_value(json_object_get(v, "id"));
	json_decref(v);
	th_resp_free(&r);
	assert_int_equal(wait_status(id, "completed", TW_WAIT_S), 0);
	snprintf(path, sizeof(path), "/campaigns/%" JSON_INTEGER_FORMAT, id);
	v = th_get_json(&td, path, 200);
	assert_string_equal(json_string_value(json_object_get(v, "operator")),
	    "alice");
	json_decref(v);
	/* the audit log names the operator */
	snprintf(path, sizeof(path), "/audit?campaign=%" JSON_INTEGER_FORMAT, id);
	v = th_get_json(&td, path, 200);
	assert_non_null(v);
	assert_true(json_array_size(json_object_get(v, "audit")) >= 1);
	assert_string_equal(json_string_value(json_object_get(json_array_get(
	    json_object_get(v, "audit"), 0), "actor")), "alice");
	json_decref(v);
}

static void
test_http_pause_resume_abort_delete(void **state)
{
	struct th_resp	r;
	json_int_t	a, b;
	char		path[96], err[64];
	long		st = 0;
	int		i;

	(void)state;
	assert_int_equal(th_wait_idle(&td, TW_WAIT_S), 0);
	a = submit(LONG);
	b = submit(SHORT);
	assert_int_equal(wait_status(a, "running", TW_WAIT_S), 0);

	/* b is queued: deleting it works; deleting the running a is 409 */
	snprintf(path, sizeof(path), "/campaigns/%" JSON_INTEGER_FORMAT, b);
	assert_int_equal(th_http(&td, "DELETE", path, NULL, 1, NULL, 0, &r),
	    200);
	th_resp_free(&r);
	/* the reply may come before the main loop's commit: wait for it */
	for (i = 0; i < TW_WAIT_S * 20; i++) {
		st = th_http(&td, "GET", path, NULL, 0, NULL, 0, &r);
		th_resp_free(&r);
		if (st == 404)
			break;
		th_sleep_ms(50);
	}
	assert_int_equal(st, 404);
	snprintf(path, sizeof(path), "/campaigns/%" JSON_INTEGER_FORMAT, a);
	assert_int_equal(th_http(&td, "DELETE", path, NULL, 1, NULL, 0, &r),
	    409);
	assert_string_equal(error_of(&r, err, sizeof(err)), "conflict");
	th_resp_free(&r);

	/* resume when not paused is 409; pause, pause again 409, resume */
	snprintf(path, sizeof(path), "/campaigns/%" JSON_INTEGER_FORMAT
	    "/resume", a);
	assert_int_equal(post(path, NULL, 1, &r), 409);
	th_resp_free(&r);
	snprintf(path, sizeof(path), "/campaigns/%" JSON_INTEGER_FORMAT
	    "/pause", a);
	assert_true(post(path, "{\"note\":\"coffee\"}", 1, &r) / 100 == 2);
	th_resp_free(&r);
	assert_int_equal(post(path, NULL, 1, &r), 409);
	th_resp_free(&r);
	snprintf(path, sizeof(path), "/campaigns/%" JSON_INTEGER_FORMAT
	    "/resume", a);
	assert_true(post(path, NULL, 1, &r) / 100 == 2);
	th_resp_free(&r);

	/* abort: stop now, the campaign ends aborted */
	snprintf(path, sizeof(path), "/campaigns/%" JSON_INTEGER_FORMAT
	    "/abort", a);
	assert_true(post(path, "{\"note\":\"test over\"}", 1, &r) / 100 == 2);
	th_resp_free(&r);
	assert_int_equal(wait_status(a, "aborted", TW_WAIT_S), 0);
	assert_int_equal(post(path, NULL, 1, &r), 409);
	th_resp_free(&r);
	assert_int_equal(th_wait_idle(&td, TW_WAIT_S), 0);
}

static void
test_http_stop_queued(void **state)
{
	struct th_resp	r;
	json_int_t	a, b;
	char		path[96];

	(void)state;
	a = submit(LONG);
	b = submit(SHORT);
	assert_int_equal(wait_status(a, "running", TW_WAIT_S), 0);
	snprintf(path, sizeof(path), "/campaigns/%" JSON_INTEGER_FORMAT
	    "/stop", b);
	assert_int_equal(post(path, NULL, 1, &r), 200);
	th_resp_free(&r);
	assert_int_equal(wait_status(b, "stopped", TW_WAIT_S), 0);
	snprintf(path, sizeof(path), "/campaigns/%" JSON_INTEGER_FORMAT
	    "/abort", a);
	assert_true(post(path, NULL, 1, &r) / 100 == 2);
	th_resp_free(&r);
	assert_int_equal(wait_status(a, "aborted", TW_WAIT_S), 0);
}

/* The simulator loads its own samples: an operator's is refused, 409. */
static void
test_http_sample_on_simulator(void **state)
{
	struct th_resp	r;
	json_t		*v;

	(void)state;
	assert_int_equal(post("/samples", "{\"id\":\"gel-2024-01\","
	    "\"recipe\":\"10% gelatin\",\"rest_h\":12}", 1, &r), 409);
	th_resp_free(&r);
	v = th_get_json(&td, "/samples?source=operator", 200);
	assert_int_equal(json_array_size(json_object_get(v, "samples")), 0);
	json_decref(v);
	assert_int_equal(post("/safety/ack", NULL, 1, &r), 409);
	th_resp_free(&r);
}

/* The token reaches the daemon on every request and never its log. */
static void
test_http_token_not_logged(void **state)
{
	char	 path[PATH_MAX + 16], line[4096];
	FILE	*f;
	int	 lines = 0;

	(void)state;
	snprintf(path, sizeof(path), "%s/probed.log", td.td_dir);
	f = fopen(path, "r");
	assert_non_null(f);
	while (fgets(line, sizeof(line), f) != NULL) {
		assert_null(strstr(line, td.td_token));
		lines++;
	}
	fclose(f);
	assert_true(lines > 0);
	snprintf(path, sizeof(path), "%s/token", td.td_dir);
	{
		struct stat	sb;

		assert_int_equal(stat(path, &sb), 0);
		assert_int_equal(sb.st_mode & 0777, 0600);
	}
	assert_int_equal(strlen(td.td_token), 64);
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_http_write_errors),
		cmocka_unit_test(test_http_wrong_token),
		cmocka_unit_test(test_http_body_too_large),
		cmocka_unit_test(test_http_submit_runs_to_end),
		cmocka_unit_test(test_http_operator_header),
		cmocka_unit_test(test_http_pause_resume_abort_delete),
		cmocka_unit_test(test_http_stop_queued),
		cmocka_unit_test(test_http_sample_on_simulator),
		cmocka_unit_test(test_http_token_not_logged),
	};

	return cmocka_run_group_tests(tests, setup, teardown);
}
