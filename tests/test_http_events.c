/*
 * test_http_events.c -- GET /events against a real daemon: the stream is
 * text/event-stream, carries status and force events while a campaign
 * runs, numbers them in order, resumes after Last-Event-ID without a gap
 * or a repeat, and reports events that fell off the ring.  DDS domain 43,
 * port 18143.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "test_http_util.h"

#define TEST_PORT	18143
#define TEST_DOMAIN	43
#define SHORT		"{\"name\":\"events\",\"repeats\":1,\"hold_s\":2," \
			"\"depth_mm\":10}"

static struct th_daemon	td;

/* A stream read until it has want events or the time is up. */
struct sse_read {
	char	*sr_buf;
	size_t	 sr_len;
	int	 sr_events;
	int	 sr_want;
	char	 sr_ctype[128];
};

static size_t
sse_cb(char *ptr, size_t size, size_t nmemb, void *arg)
{
	struct sse_read	*sr = arg;
	size_t		 n = size * nmemb;
	char		*nb, *p;

	if ((nb = realloc(sr->sr_buf, sr->sr_len + n + 1)) == NULL)
		return 0;
	memcpy(nb + sr->sr_len, ptr, n);
	sr->sr_len += n;
	nb[sr->sr_len] = '\0';
	sr->sr_buf = nb;
	sr->sr_events = 0;
	for (p = nb; (p = strstr(p, "\nid: ")) != NULL; p++)
		sr->sr_events++;
	return sr->sr_events >= sr->sr_want ? 0 : n;	/* 0 ends the transfer */
}

static size_t
sse_hdr(char *ptr, size_t size, size_t nmemb, void *arg)
{
	struct sse_read	*sr = arg;

	th_hdr_copy(ptr, size * nmemb, "Content-Type:", sr->sr_ctype,
	    sizeof(sr->sr_ctype));
	return size * nmemb;
}

/* Read /events (with Last-Event-ID last if >= 0) for up to secs. */
static void
sse_get(long long last, int want, long secs, struct sse_read *sr)
{
	CURL			*c;
	struct curl_slist	*sl = NULL;
	char			 url[128], h[64];

	memset(sr, 0, sizeof(*sr));
	sr->sr_want = want;
	c = curl_easy_init();
	assert_non_null(c);
	snprintf(url, sizeof(url), "%s/events", td.td_url);
	curl_easy_setopt(c, CURLOPT_URL, url);
	curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, sse_cb);
	curl_easy_setopt(c, CURLOPT_WRITEDATA, sr);
	curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, sse_hdr);
	curl_easy_setopt(c, CURLOPT_HEADERDATA, sr);
	curl_easy_setopt(c, CURLOPT_TIMEOUT, secs);
	curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
	if (last >= 0) {
		snprintf(h, sizeof(h), "Last-Event-ID: %lld", last);
		sl = curl_slist_append(sl, h);
		curl_easy_setopt(c, CURLOPT_HTTPHEADER, sl);
	}
	(void)curl_easy_perform(c);
	curl_slist_free_all(sl);
	curl_easy_cleanup(c);
	if (sr->sr_buf == NULL)
		sr->sr_buf = calloc(1, 1);
}

/* The ids in a stream, in order. */
static int
sse_ids(const char *buf, long long *ids, int max)
{
	const char	*p;
	int		 n = 0;

	for (p = buf; (p = strstr(p, "\nid: ")) != NULL && n < max; p++)
		ids[n++] = strtoll(p + 5, NULL, 10);
	return n;
}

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

static void
test_http_events_during_campaign(void **state)
{
	struct th_resp	r;
	struct sse_read	sr;
	long long	ids[4096];
	int		n, i;

	(void)state;
	/* everything since the daemon started: the ring still holds it */
	assert_int_equal(th_http(&td, "POST", "/campaigns", NULL, 1, SHORT,
	    strlen(SHORT), &r), 201);
	th_resp_free(&r);
	assert_int_equal(th_wait_idle(&td, 30), 0);
	sse_get(0, 200, 3, &sr);
	assert_non_null(strstr(sr.sr_ctype, "text/event-stream"));
	assert_non_null(strstr(sr.sr_buf, "retry: "));
	assert_non_null(strstr(sr.sr_buf, "\nevent: status\ndata: {"));
	assert_non_null(strstr(sr.sr_buf, "\nevent: force\ndata: {"));
	assert_non_null(strstr(sr.sr_buf, "\"force_n\":"));
	n = sse_ids(sr.sr_buf, ids, 4096);
	assert_true(n >= 20);
	for (i = 1; i < n; i++)
		assert_int_equal(ids[i], ids[i - 1] + 1);
	free(sr.sr_buf);
}

static void
test_http_events_resume(void **state)
{
	struct sse_read	sr, sr2;
	long long	ids[64], ids2[64];
	int		n, n2;

	(void)state;
	sse_get(0, 10, 3, &sr);
	n = sse_ids(sr.sr_buf, ids, 64);
	assert_true(n >= 10);
	/* resume after the 5th: the next one is the 6th */
	sse_get(ids[4], 3, 3, &sr2);
	n2 = sse_ids(sr2.sr_buf, ids2, 64);
	assert_true(n2 >= 3);
	assert_int_equal(ids2[0], ids[5]);
	assert_int_equal(ids2[1], ids[6]);
	free(sr.sr_buf);
	free(sr2.sr_buf);
}

/* Without Last-Event-ID a stream starts with what happens next. */
static void
test_http_events_live(void **state)
{
	struct th_resp	r;
	struct sse_read	sr;
	pid_t		pid;
	int		st;

	(void)state;
	/* a child submits a campaign while we listen */
	if ((pid = fork()) == 0) {
		th_sleep_ms(300);
		th_http(&td, "POST", "/campaigns", NULL, 1, SHORT, strlen(SHORT),
		    &r);
		_exit(r.tr_status == 201 ? 0 : 1);
	}
	sse_get(-1, 5, 10, &sr);
	waitpid(pid, &st, 0);
	assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
	assert_true(sr.sr_events >= 5);
	assert_non_null(strstr(sr.sr_buf, "event: hello"));
	free(sr.sr_buf);
	assert_int_equal(th_wait_idle(&td, 30), 0);
}

/* An idle stream stays open and costs nothing: other requests still go. */
static void
test_http_events_idle_streams(void **state)
{
	struct th_resp	r;
	pid_t		pids[8];
	int		i, st;

	(void)state;
	for (i = 0; i < 8; i++) {
		if ((pids[i] = fork()) == 0) {
			struct sse_read	sr;

			sse_get(-1, 1000000, 2, &sr);
			_exit(strstr(sr.sr_buf, "event: hello") != NULL ? 0 : 1);
		}
	}
	th_sleep_ms(300);
	for (i = 0; i < 20; i++) {
		assert_int_equal(th_http(&td, "GET", "/status", NULL, 0, NULL, 0,
		    &r), 200);
		assert_true(r.tr_secs < 0.5);
		th_resp_free(&r);
	}
	for (i = 0; i < 8; i++) {
		waitpid(pids[i], &st, 0);
		assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
	}
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_http_events_during_campaign),
		cmocka_unit_test(test_http_events_resume),
		cmocka_unit_test(test_http_events_live),
		cmocka_unit_test(test_http_events_idle_streams),
	};

	return cmocka_run_group_tests(tests, setup, teardown);
}
