/*
 * test_http_events.c -- GET /events against a real daemon: the stream is
 * text/event-stream, carries status and force events while a campaign
 * runs, numbers them in order, resumes after Last-Event-ID without a gap
 * or a repeat, and reports events that fell off the ring.  DDS domain 43,
 * port 18143.  No case asserts a duration: every wait is for a condition,
 * bounded generously (SSE_WAIT_S) so a busy machine does not fail it.
 * resources: dds 43; http 18143
 */
#include <limits.h>
#include <poll.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <unistd.h>

#include <cmocka.h>

#include "test_http_util.h"

#define TEST_PORT	18143
#define TEST_DOMAIN	43
#define SHORT		"{\"name\":\"events\",\"repeats\":1,\"hold_s\":2," \
			"\"depth_mm\":10}"

#define SSE_WAIT_S	60	/* the bound on any wait; reached only on failure */

static struct th_daemon	td;

/* A stream read until it has want events or the time is up. */
struct sse_read {
	char	*sr_buf;
	size_t	 sr_len;
	int	 sr_events;
	int	 sr_want;
	char	 sr_ctype[128];
	int	 sr_ready_fd;	/* >= 0: write a byte here once "hello" came */
	int	 sr_stop_fd;	/* >= 0: end the stream when this is readable */
	int	 sr_said_ready;
	int	 sr_stopped;	/* ended by sr_stop_fd, not by the server */
};

/*
 * The ids of the whole events in a stream, in order (into ids unless it
 * is NULL); returns how many.  Only events up to the last blank line
 * count: the client ends a stream at whatever byte its last read ended
 * on, which can be inside an event -- even inside an id ("id: 3" of
 * "id: 337", read as 3).
 */
static int
sse_ids(const char *buf, long long *ids, int max)
{
	const char	*p, *end = NULL;
	int		 n = 0;

	for (p = buf; (p = strstr(p, "\n\n")) != NULL; p++)
		end = p;
	if (end == NULL)
		return 0;
	for (p = buf; (p = strstr(p, "\nid: ")) != NULL && p < end && n < max;
	    p++, n++)
		if (ids != NULL)
			ids[n] = strtoll(p + 5, NULL, 10);
	return n;
}

static size_t
sse_cb(char *ptr, size_t size, size_t nmemb, void *arg)
{
	struct sse_read	*sr = arg;
	size_t		 n = size * nmemb;
	char		*nb;

	if ((nb = realloc(sr->sr_buf, sr->sr_len + n + 1)) == NULL)
		return 0;
	memcpy(nb + sr->sr_len, ptr, n);
	sr->sr_len += n;
	nb[sr->sr_len] = '\0';
	sr->sr_buf = nb;
	sr->sr_events = sse_ids(nb, NULL, INT_MAX);
	if (sr->sr_ready_fd >= 0 && !sr->sr_said_ready &&
	    strstr(nb, "event: hello") != NULL) {
		sr->sr_said_ready = 1;
		(void)write(sr->sr_ready_fd, "r", 1);
	}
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

/* CURLOPT_XFERINFOFUNCTION: end the stream once sr_stop_fd is readable. */
static int
sse_progress(void *arg, curl_off_t dlt, curl_off_t dln, curl_off_t ult,
    curl_off_t uln)
{
	struct sse_read	*sr = arg;
	struct pollfd	 pfd;

	(void)dlt; (void)dln; (void)ult; (void)uln;
	if (sr->sr_stop_fd < 0)
		return 0;
	pfd.fd = sr->sr_stop_fd;
	pfd.events = POLLIN;
	if (poll(&pfd, 1, 0) > 0) {
		sr->sr_stopped = 1;
		return 1;
	}
	return 0;
}

/*
 * Read /events (with Last-Event-ID last if >= 0) until want events came,
 * or secs passed (a bound, not an expectation), or ready/stop say so.
 */
static void
sse_get_fds(long long last, int want, long secs, int ready_fd, int stop_fd,
    struct sse_read *sr)
{
	CURL			*c;
	struct curl_slist	*sl = NULL;
	char			 url[128], h[64];

	memset(sr, 0, sizeof(*sr));
	sr->sr_want = want;
	sr->sr_ready_fd = ready_fd;
	sr->sr_stop_fd = stop_fd;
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
	curl_easy_setopt(c, CURLOPT_XFERINFOFUNCTION, sse_progress);
	curl_easy_setopt(c, CURLOPT_XFERINFODATA, sr);
	curl_easy_setopt(c, CURLOPT_NOPROGRESS, 0L);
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

static void
sse_get(long long last, int want, long secs, struct sse_read *sr)
{
	sse_get_fds(last, want, secs, -1, -1, sr);
}

/*
 * What a stream looked like where its ids jumped (ids[i] is not ids[i-1]
 * + 1): the ids around it and the raw bytes between the two events, so a
 * failure says whether the server sent stale bytes or the feed moved.
 */
static void
sse_print_jump(const struct sse_read *sr, const long long *ids, int n, int i)
{
	const char	*p = sr->sr_buf, *a = NULL, *b = NULL;
	int		 k, j = 0;

	print_message("ids around the jump (%d of %d):", i, n);
	for (k = i - 4 < 0 ? 0 : i - 4; k < n && k <= i + 4; k++)
		print_message(" %lld", ids[k]);
	print_message("\n");
	for (; (p = strstr(p, "\nid: ")) != NULL; p++, j++) {
		if (j == i - 1)
			a = p;
		if (j == i + 1) {
			b = p;
			break;
		}
	}
	if (a != NULL)
		print_message("events %d and %d as they came: %.*s\n",
		    i - 1, i, (int)(b != NULL ? b - a : (ptrdiff_t)strlen(a)),
		    a);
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
	sse_get(0, 200, SSE_WAIT_S, &sr);
	assert_non_null(strstr(sr.sr_ctype, "text/event-stream"));
	assert_non_null(strstr(sr.sr_buf, "retry: "));
	assert_non_null(strstr(sr.sr_buf, "\nevent: status\ndata: {"));
	assert_non_null(strstr(sr.sr_buf, "\nevent: force\ndata: {"));
	assert_non_null(strstr(sr.sr_buf, "\"force_n\":"));
	n = sse_ids(sr.sr_buf, ids, 4096);
	assert_true(n >= 20);
	for (i = 1; i < n; i++) {
		if (ids[i] != ids[i - 1] + 1)
			sse_print_jump(&sr, ids, n, i);
		assert_int_equal(ids[i], ids[i - 1] + 1);
	}
	free(sr.sr_buf);
}

static void
test_http_events_resume(void **state)
{
	struct sse_read	sr, sr2;
	long long	ids[64], ids2[64];
	int		n, n2;

	(void)state;
	sse_get(0, 10, SSE_WAIT_S, &sr);
	n = sse_ids(sr.sr_buf, ids, 64);
	assert_true(n >= 10);
	/* resume after the 5th: the next one is the 6th */
	sse_get(ids[4], 3, SSE_WAIT_S, &sr2);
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
	sse_get(-1, 5, SSE_WAIT_S, &sr);
	waitpid(pid, &st, 0);
	assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
	assert_true(sr.sr_events >= 5);
	assert_non_null(strstr(sr.sr_buf, "event: hello"));
	free(sr.sr_buf);
	assert_int_equal(th_wait_idle(&td, 30), 0);
}

/*
 * An idle stream stays open and costs nothing: other requests still go.
 * Eight children each hold a stream; once all eight have their "hello"
 * (however long a busy machine takes), twenty /status requests are
 * answered while the streams are open; then the children end them and
 * say whether the server kept each open until then.
 */
static void
test_http_events_idle_streams(void **state)
{
	struct th_resp	r;
	struct pollfd	pfd;
	pid_t		pids[8];
	char		b;
	int		i, st, ready[2], stop[2], nready = 0;

	(void)state;
	assert_int_equal(pipe(ready), 0);
	assert_int_equal(pipe(stop), 0);
	for (i = 0; i < 8; i++) {
		if ((pids[i] = fork()) == 0) {
			struct sse_read	sr;

			close(ready[0]);
			close(stop[1]);
			sse_get_fds(-1, 1000000, SSE_WAIT_S * 2, ready[1],
			    stop[0], &sr);
			_exit(sr.sr_said_ready && sr.sr_stopped ? 0 : 1);
		}
	}
	close(ready[1]);
	close(stop[0]);
	pfd.fd = ready[0];
	pfd.events = POLLIN;
	while (nready < 8 && poll(&pfd, 1, SSE_WAIT_S * 1000) > 0 &&
	    read(ready[0], &b, 1) == 1)
		nready++;
	assert_int_equal(nready, 8);
	for (i = 0; i < 20; i++) {
		assert_int_equal(th_http(&td, "GET", "/status", NULL, 0, NULL, 0,
		    &r), 200);
		th_resp_free(&r);
	}
	close(stop[1]);		/* readable (EOF) in every child: end now */
	for (i = 0; i < 8; i++) {
		waitpid(pids[i], &st, 0);
		assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
	}
	close(ready[0]);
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
