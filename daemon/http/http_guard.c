/*
 * http_guard.c -- the HTTP connection guard: drop a connection that does
 * not send a complete request in time (slowloris), and limit failed bearer
 * tokens per client address (429).
 *
 * Owns struct http_guard: the list of open connections and the reaper
 * thread, and a small table of client addresses.  Borrows MHD's
 * connections through MHD_OPTION_NOTIFY_CONNECTION.  Design notes:
 * (1) MHD's own timeout counts idle time only, so a client that trickles
 *     one header byte a second is never idle.  Each connection gets a
 *     deadline: HTTP_HEADER_S from accept, or from the end of its last
 *     reply, to get its next request's headers in.  The reaper wakes twice
 *     a second and shuts down (never closes) a late connection's socket;
 *     MHD then sees the end of the stream and closes it the usual way.  A
 *     connection is removed from the list, under the lock, before MHD
 *     closes its socket, so the reaper never touches a reused descriptor.
 * (2) A request whose headers are in is busy and never reaped: a long
 *     reply or an event stream is the handler's business.
 * (3) Failed tokens: a bucket per IPv4 address, HTTP_AUTH_BURST deep,
 *     refilled one every HTTP_AUTH_REFILL_S.  An empty bucket answers 429
 *     without comparing the token.  The table holds HTTP_GUARD_ADDRS
 *     addresses and forgets the one seen longest ago.
 * (4) Eviction (http.c (10)): when a new connection leaves fewer than
 *     HTTP_CONN_SPARE of HTTP_CONN_MAX slots, the oldest connection that
 *     has not finished its headers is shut down as in (1).  The list is
 *     kept in accept order (newest first, hg_tail the oldest), so the
 *     newcomer, who is about to send its request, is the last to go, and
 *     a busy request (2) is never evicted.
 */
#include <sys/socket.h>
#include <netinet/in.h>

#include <errno.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <microhttpd.h>

#include "http_int.h"
#include "log.h"

#define HTTP_GUARD_ADDRS	64
#define HTTP_GUARD_TICK_MS	500

struct http_conn {
	struct http_conn	*hc_next, *hc_prev;
	int			 hc_fd;
	int			 hc_busy;	/* (2) */
	int			 hc_reaped;
	struct timespec		 hc_since;	/* accept or last reply */
};

struct http_guard_addr {
	uint32_t	ga_addr;	/* network order; 0: free slot */
	double		ga_tokens;
	struct timespec	ga_seen;
};

struct http_guard {
	pthread_mutex_t		 hg_mtx;
	pthread_cond_t		 hg_cv;
	pthread_t		 hg_thr;
	int			 hg_stop;
	struct http_conn	*hg_conns;		/* newest first */
	struct http_conn	*hg_tail;		/* the oldest */
	int			 hg_nconns;
	struct http_guard_addr	 hg_addr[HTTP_GUARD_ADDRS];
};

static double
http_guard_since(const struct timespec *t, const struct timespec *now)
{
	return (double)(now->tv_sec - t->tv_sec) +
	    (double)(now->tv_nsec - t->tv_nsec) / 1e9;
}

static void *
http_guard_reaper(void *arg)
{
	struct http_guard	*hg = arg;
	struct http_conn	*hc;
	struct timespec		 now, until;

	pthread_mutex_lock(&hg->hg_mtx);
	while (!hg->hg_stop) {
		clock_gettime(CLOCK_MONOTONIC, &now);
		for (hc = hg->hg_conns; hc != NULL; hc = hc->hc_next) {
			if (hc->hc_busy || hc->hc_reaped ||
			    http_guard_since(&hc->hc_since, &now) <
			    HTTP_HEADER_S)
				continue;
			/* (1) */
			(void)shutdown(hc->hc_fd, SHUT_RDWR);
			hc->hc_reaped = 1;
			log_debug("http: dropped a connection that sent no "
			    "complete request in %d s", HTTP_HEADER_S);
		}
		clock_gettime(CLOCK_REALTIME, &until);
		until.tv_nsec += HTTP_GUARD_TICK_MS * 1000000L;
		if (until.tv_nsec >= 1000000000L) {
			until.tv_sec++;
			until.tv_nsec -= 1000000000L;
		}
		(void)pthread_cond_timedwait(&hg->hg_cv, &hg->hg_mtx, &until);
	}
	pthread_mutex_unlock(&hg->hg_mtx);
	return NULL;
}

int
http_guard_open(struct http *h)
{
	struct http_guard	*hg;

	if ((hg = calloc(1, sizeof(*hg))) == NULL)
		return -1;
	if (pthread_mutex_init(&hg->hg_mtx, NULL) != 0)
		goto fail_mtx;
	if (pthread_cond_init(&hg->hg_cv, NULL) != 0)
		goto fail_cv;
	if (pthread_create(&hg->hg_thr, NULL, http_guard_reaper, hg) != 0)
		goto fail_thr;
	h->h_guard = hg;
	return 0;
fail_thr:
	pthread_cond_destroy(&hg->hg_cv);
fail_cv:
	pthread_mutex_destroy(&hg->hg_mtx);
fail_mtx:
	free(hg);
	return -1;
}

void
http_guard_close(struct http *h)
{
	struct http_guard	*hg = h->h_guard;
	struct http_conn	*hc;

	if (hg == NULL)
		return;
	pthread_mutex_lock(&hg->hg_mtx);
	hg->hg_stop = 1;
	pthread_cond_signal(&hg->hg_cv);
	pthread_mutex_unlock(&hg->hg_mtx);
	pthread_join(hg->hg_thr, NULL);
	while ((hc = hg->hg_conns) != NULL) {
		hg->hg_conns = hc->hc_next;
		free(hc);
	}
	pthread_cond_destroy(&hg->hg_cv);
	pthread_mutex_destroy(&hg->hg_mtx);
	free(hg);
	h->h_guard = NULL;
}

/* (4): shut down the oldest connection without its headers; lock held. */
static void
http_guard_evict(struct http_guard *hg)
{
	struct http_conn	*hc;

	for (hc = hg->hg_tail; hc != NULL; hc = hc->hc_prev) {
		if (hc->hc_busy || hc->hc_reaped)
			continue;
		(void)shutdown(hc->hc_fd, SHUT_RDWR);
		hc->hc_reaped = 1;
		log_debug("http: %d connections: evicted the oldest that had "
		    "not sent its headers", hg->hg_nconns);
		return;
	}
}

void
http_guard_notify(void *cls, struct MHD_Connection *c, void **socket_context,
    enum MHD_ConnectionNotificationCode toe)
{
	struct http		*h = cls;
	struct http_guard	*hg = h->h_guard;
	struct http_conn	*hc = *socket_context;
	const union MHD_ConnectionInfo *ci;

	if (toe == MHD_CONNECTION_NOTIFY_STARTED) {
		ci = MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
		if (ci == NULL || (hc = calloc(1, sizeof(*hc))) == NULL)
			return;	/* untracked: MHD's idle timeout still applies */
		hc->hc_fd = ci->connect_fd;
		clock_gettime(CLOCK_MONOTONIC, &hc->hc_since);
		pthread_mutex_lock(&hg->hg_mtx);
		hc->hc_next = hg->hg_conns;
		if (hg->hg_conns != NULL)
			hg->hg_conns->hc_prev = hc;
		else
			hg->hg_tail = hc;
		hg->hg_conns = hc;
		if (++hg->hg_nconns > HTTP_CONN_MAX - HTTP_CONN_SPARE)
			http_guard_evict(hg);
		pthread_mutex_unlock(&hg->hg_mtx);
		*socket_context = hc;
		return;
	}
	if (hc == NULL)
		return;
	pthread_mutex_lock(&hg->hg_mtx);
	if (hc->hc_prev != NULL)
		hc->hc_prev->hc_next = hc->hc_next;
	else
		hg->hg_conns = hc->hc_next;
	if (hc->hc_next != NULL)
		hc->hc_next->hc_prev = hc->hc_prev;
	else
		hg->hg_tail = hc->hc_prev;
	hg->hg_nconns--;
	pthread_mutex_unlock(&hg->hg_mtx);
	free(hc);
	*socket_context = NULL;
}

void
http_guard_busy(struct http *h, struct MHD_Connection *c, int busy)
{
	const union MHD_ConnectionInfo	*ci;
	struct http_guard		*hg = h->h_guard;
	struct http_conn		*hc;

	ci = MHD_get_connection_info(c, MHD_CONNECTION_INFO_SOCKET_CONTEXT);
	if (hg == NULL || ci == NULL || (hc = ci->socket_context) == NULL)
		return;
	pthread_mutex_lock(&hg->hg_mtx);
	hc->hc_busy = busy;
	if (!busy)
		clock_gettime(CLOCK_MONOTONIC, &hc->hc_since);
	pthread_mutex_unlock(&hg->hg_mtx);
}

/* (3): the client's slot, refilled to now; NULL for a non-IPv4 client. */
static struct http_guard_addr *
http_guard_addr(struct http_guard *hg, struct MHD_Connection *c)
{
	const union MHD_ConnectionInfo	*ci;
	const struct sockaddr_in	*sin;
	struct http_guard_addr		*ga, *old = NULL;
	struct timespec			 now;
	int				 i;

	ci = MHD_get_connection_info(c, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
	if (ci == NULL || ci->client_addr == NULL ||
	    ci->client_addr->sa_family != AF_INET)
		return NULL;
	sin = (const struct sockaddr_in *)(const void *)ci->client_addr;
	clock_gettime(CLOCK_MONOTONIC, &now);
	for (i = 0; i < HTTP_GUARD_ADDRS; i++) {
		ga = &hg->hg_addr[i];
		if (ga->ga_addr == sin->sin_addr.s_addr && ga->ga_addr != 0)
			break;
		if (old == NULL || ga->ga_addr == 0 || (old->ga_addr != 0 &&
		    http_guard_since(&ga->ga_seen, &old->ga_seen) > 0))
			old = ga;
	}
	if (i == HTTP_GUARD_ADDRS) {
		ga = old;
		ga->ga_addr = sin->sin_addr.s_addr;
		ga->ga_tokens = HTTP_AUTH_BURST;
	} else {
		ga->ga_tokens += http_guard_since(&ga->ga_seen, &now) /
		    HTTP_AUTH_REFILL_S;
		if (ga->ga_tokens > HTTP_AUTH_BURST)
			ga->ga_tokens = HTTP_AUTH_BURST;
	}
	ga->ga_seen = now;
	return ga;
}

int
http_guard_auth_allowed(struct http *h, struct MHD_Connection *c)
{
	struct http_guard_addr	*ga;
	int			 ok;

	pthread_mutex_lock(&h->h_guard->hg_mtx);
	ga = http_guard_addr(h->h_guard, c);
	ok = ga == NULL || ga->ga_tokens >= 1;
	pthread_mutex_unlock(&h->h_guard->hg_mtx);
	return ok;
}

void
http_guard_auth_failed(struct http *h, struct MHD_Connection *c)
{
	struct http_guard_addr	*ga;

	pthread_mutex_lock(&h->h_guard->hg_mtx);
	if ((ga = http_guard_addr(h->h_guard, c)) != NULL && ga->ga_tokens >= 1)
		ga->ga_tokens -= 1;
	pthread_mutex_unlock(&h->h_guard->hg_mtx);
}
