/*
 * http_sse.c -- GET /events: the live feed (state changes, live force) as
 * a Server-Sent Events stream per client, resumable with Last-Event-ID.
 *
 * Owns struct http_sse (the ticker thread and the list of open streams)
 * and each struct http_sse_conn, which belongs to its MHD response and is
 * freed by the response's free callback.  Design notes:
 * (1) MHD calls the reader whenever the socket can take data.  With nothing
 *     to send the reader suspends its connection (MHD_suspend_connection())
 *     and returns 0, so an idle stream costs no CPU; the ticker resumes it
 *     when the feed has moved on or a keep-alive comment is due.
 * (2) sc_suspended is read and written only under hs_mtx, and a connection
 *     is resumed only while it is suspended: MHD does not close a suspended
 *     connection, so the pointer the ticker resumes is valid.
 * (3) A stream starts after the newest event (or after Last-Event-ID /
 *     ?last_event_id=).  Events that fell off the ring are reported as one
 *     "lost" event {"from": first lost id, "to": last lost id}.
 * (4) At shutdown every stream is resumed and ends (http_sse_shutdown()),
 *     then MHD stops and frees them, then the list is freed.
 */
#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <microhttpd.h>

#include "cmdq.h"
#include "feed.h"
#include "http_int.h"
#include "log.h"
#include "probed.h"

#define HTTP_SSE_TICK_MS	50
#define HTTP_SSE_KEEPALIVE_MS	15000

struct http_sse_conn {
	struct http_sse_conn	*sc_next;
	struct http_sse		*sc_sse;
	struct MHD_Connection	*sc_conn;
	uint64_t		 sc_pos;	/* last event id sent */
	int			 sc_suspended;	/* (2) */
	int			 sc_hello;	/* the retry: line is out */
	int64_t			 sc_last_ms;	/* last write, monotonic */
	char			 sc_buf[FEED_DATA_LEN + 256];
	size_t			 sc_off, sc_len;
};

struct http_sse {
	pthread_mutex_t		 hs_mtx;
	pthread_t		 hs_thr;
	int			 hs_thr_ok;
	int			 hs_closing;
	struct feed		*hs_feed;
	struct probed_cmdq	*hs_cmdq;	/* its expired calls, cancelled each tick */
	struct http_sse_conn	*hs_list;
};

static int64_t
http_sse_now_ms(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static void *
http_sse_ticker(void *arg)
{
	struct http_sse		*hs = arg;
	struct http_sse_conn	*sc;
	struct timespec		 ts = { 0, HTTP_SSE_TICK_MS * 1000000L };
	uint64_t		 last;
	int64_t			 now;
	int			 closing;

	for (;;) {
		nanosleep(&ts, NULL);
		last = feed_last_id(hs->hs_feed);
		now = http_sse_now_ms();
		pthread_mutex_lock(&hs->hs_mtx);
		closing = hs->hs_closing;
		for (sc = hs->hs_list; sc != NULL; sc = sc->sc_next) {
			if (!sc->sc_suspended)
				continue;
			if (closing || sc->sc_pos < last ||
			    now - sc->sc_last_ms >= HTTP_SSE_KEEPALIVE_MS) {
				sc->sc_suspended = 0;
				MHD_resume_connection(sc->sc_conn);
			}
		}
		pthread_mutex_unlock(&hs->hs_mtx);
		if (closing)
			return NULL;
		/* Writes the main loop did not take in time: cancelled. */
		(void)cmdq_expire(hs->hs_cmdq);
	}
}

int
http_sse_open(struct http *h)
{
	struct http_sse	*hs;

	if ((hs = calloc(1, sizeof(*hs))) == NULL)
		return -1;
	if (pthread_mutex_init(&hs->hs_mtx, NULL) != 0) {
		free(hs);
		return -1;
	}
	hs->hs_feed = h->h_pd->pd_feed;
	hs->hs_cmdq = &h->h_pd->pd_cmdq;
	h->h_sse = hs;
	if (hs->hs_feed == NULL)
		return 0;	/* no feed: GET /events answers 503 */
	if (pthread_create(&hs->hs_thr, NULL, http_sse_ticker, hs) != 0) {
		http_sse_close(h);
		return -1;
	}
	hs->hs_thr_ok = 1;
	return 0;
}

void
http_sse_shutdown(struct http *h)
{
	struct http_sse		*hs;
	struct http_sse_conn	*sc;

	if (h == NULL || (hs = h->h_sse) == NULL)
		return;
	pthread_mutex_lock(&hs->hs_mtx);
	hs->hs_closing = 1;
	/* (4) */
	for (sc = hs->hs_list; sc != NULL; sc = sc->sc_next)
		if (sc->sc_suspended) {
			sc->sc_suspended = 0;
			MHD_resume_connection(sc->sc_conn);
		}
	pthread_mutex_unlock(&hs->hs_mtx);
	if (hs->hs_thr_ok) {
		pthread_join(hs->hs_thr, NULL);
		hs->hs_thr_ok = 0;
	}
}

void
http_sse_close(struct http *h)
{
	struct http_sse		*hs;
	struct http_sse_conn	*sc;

	if (h == NULL || (hs = h->h_sse) == NULL)
		return;
	http_sse_shutdown(h);
	while ((sc = hs->hs_list) != NULL) {
		hs->hs_list = sc->sc_next;
		free(sc);
	}
	pthread_mutex_destroy(&hs->hs_mtx);
	free(hs);
	h->h_sse = NULL;
}

static void
http_sse_free(void *cls)
{
	struct http_sse_conn	*sc = cls, **pp;
	struct http_sse		*hs = sc->sc_sse;

	pthread_mutex_lock(&hs->hs_mtx);
	for (pp = &hs->hs_list; *pp != NULL; pp = &(*pp)->sc_next)
		if (*pp == sc) {
			*pp = sc->sc_next;
			break;
		}
	pthread_mutex_unlock(&hs->hs_mtx);
	free(sc);
}

/* Format the next thing to send into sc_buf; 0 if there is none. */
static int
http_sse_next(struct http_sse_conn *sc)
{
	struct feed_event	ev;
	int			rc, n;

	sc->sc_off = sc->sc_len = 0;
	if (!sc->sc_hello) {
		sc->sc_hello = 1;
		n = snprintf(sc->sc_buf, sizeof(sc->sc_buf), "retry: 2000\n"
		    "event: hello\ndata: {\"last_id\":%" PRIu64 "}\n\n",
		    sc->sc_pos);
		sc->sc_len = (size_t)n;
		return 1;
	}
	rc = feed_next(sc->sc_sse->hs_feed, sc->sc_pos, &ev);
	if (rc == 0)
		return 0;
	if (rc == 2) {
		/* (3) */
		n = snprintf(sc->sc_buf, sizeof(sc->sc_buf), "event: lost\n"
		    "data: {\"from\":%" PRIu64 ",\"to\":%" PRIu64 "}\n\n",
		    sc->sc_pos + 1, ev.fe_id - 1);
		sc->sc_pos = ev.fe_id - 1;
		sc->sc_len = (size_t)n;
		return 1;
	}
	n = snprintf(sc->sc_buf, sizeof(sc->sc_buf), "id: %" PRIu64 "\n"
	    "event: %s\ndata: %s\n\n", ev.fe_id, ev.fe_type, ev.fe_data);
	if (n < 0 || (size_t)n >= sizeof(sc->sc_buf))
		n = 0;
	sc->sc_pos = ev.fe_id;
	sc->sc_len = (size_t)n;
	return 1;
}

static ssize_t
http_sse_read(void *cls, uint64_t pos, char *buf, size_t max)
{
	struct http_sse_conn	*sc = cls;
	struct http_sse		*hs = sc->sc_sse;
	size_t			 out = 0, n;
	int64_t			 now;
	int			 closing;

	(void)pos;
	pthread_mutex_lock(&hs->hs_mtx);
	closing = hs->hs_closing;
	pthread_mutex_unlock(&hs->hs_mtx);
	if (closing)
		return MHD_CONTENT_READER_END_OF_STREAM;
	while (out < max) {
		if (sc->sc_off < sc->sc_len) {
			n = sc->sc_len - sc->sc_off;
			if (n > max - out)
				n = max - out;
			memcpy(buf + out, sc->sc_buf + sc->sc_off, n);
			sc->sc_off += n;
			out += n;
			continue;
		}
		if (!http_sse_next(sc))
			break;
	}
	now = http_sse_now_ms();
	if (out == 0 && now - sc->sc_last_ms >= HTTP_SSE_KEEPALIVE_MS) {
		static const char	ka[] = ": keep-alive\n\n";

		if (max >= sizeof(ka) - 1) {
			memcpy(buf, ka, sizeof(ka) - 1);
			out = sizeof(ka) - 1;
		}
	}
	if (out > 0) {
		sc->sc_last_ms = now;
		return (ssize_t)out;
	}
	/* (1), (2) */
	pthread_mutex_lock(&hs->hs_mtx);
	if (!hs->hs_closing) {
		sc->sc_suspended = 1;
		MHD_suspend_connection(sc->sc_conn);
	}
	pthread_mutex_unlock(&hs->hs_mtx);
	return 0;
}

enum MHD_Result
http_get_events(struct http_req *rq, struct MHD_Connection *c)
{
	struct http_sse		*hs = rq->rq_h->h_sse;
	struct http_sse_conn	*sc;
	struct MHD_Response	*r;
	const char		*v;
	char			*end;
	unsigned long long	 after;
	uint64_t		 last;

	if (hs == NULL || hs->hs_feed == NULL)
		return http_reply_error(rq, c, 503, "unavailable",
		    "no live feed in this daemon");
	last = feed_last_id(hs->hs_feed);
	after = last;
	/* (3) */
	v = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Last-Event-ID");
	if (v == NULL)
		v = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND,
		    "last_event_id");
	if (v != NULL) {
		errno = 0;
		after = strtoull(v, &end, 10);
		if (*v == '\0' || *v == '-' || *end != '\0' || errno != 0)
			return http_reply_error(rq, c, MHD_HTTP_BAD_REQUEST,
			    "bad_request", "Last-Event-ID: an event id");
		if (after > last)
			after = last;	/* a restarted daemon's ids */
	}
	if ((sc = calloc(1, sizeof(*sc))) == NULL)
		return http_reply_json(rq, c, 500, NULL);
	sc->sc_sse = hs;
	sc->sc_conn = c;
	sc->sc_pos = after;
	sc->sc_last_ms = http_sse_now_ms();
	r = MHD_create_response_from_callback(MHD_SIZE_UNKNOWN, 4096,
	    http_sse_read, sc, http_sse_free);
	if (r == NULL) {
		free(sc);
		return MHD_NO;
	}
	pthread_mutex_lock(&hs->hs_mtx);
	sc->sc_next = hs->hs_list;
	hs->hs_list = sc;
	pthread_mutex_unlock(&hs->hs_mtx);
	MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE,
	    "text/event-stream");
	MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
	MHD_add_response_header(r, "X-Accel-Buffering", "no");
	return http_queue(rq, c, MHD_HTTP_OK, r);
}
