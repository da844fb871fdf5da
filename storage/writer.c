/*
 * writer.c -- the recording thread: batches of rows and calls from the
 * owner thread, applied in order to one struct store and committed.
 *
 * Owns struct writer, its thread and its batches; borrows the store from
 * writer_open() to writer_close().  Design notes:
 * (1) A batch is a byte arena of entries {kind, size} + payload, 8-byte
 *     aligned.  Consecutive force rows of one trial and source extend one
 *     entry, so the writer hands them to store_force_rows() in one call
 *     (256-row INSERTs, the remainder carried by the store, see store.c
 *     (4)).  Batches come from a fixed pool (wo_nbatch): the owner fills
 *     w_cur, writer_submit() queues it; the writer returns it to the free
 *     list once applied.  No allocation on the hot path once the buffers
 *     have grown to their working size.
 * (2) Sequence numbers: the n-th batch handed over is sequence n.  The
 *     writer opens a transaction at the first batch after a commit and
 *     commits when a batch asks (barrier), when wo_commit_ms have passed
 *     since the transaction began, or when it is idle that long.  Then
 *     w_done_seq = the last batch applied: everything up to it is
 *     committed, or was rolled back or given up (a range in w_fail, which
 *     keeps the last WRITER_NFAIL of them).
 * (3) A failure (a row, a call, the BEGIN or the COMMIT) rolls the
 *     transaction back, skips the rest of that batch, and is counted with
 *     SQLite's words for writer_error(): the owner polls it and stops the
 *     rig, as it did when it wrote itself.  Later batches start afresh.
 *     Except (5).
 * (4) One mutex guards the queue, the free list, the sequence numbers, the
 *     error and the counters; the store is the writer thread's alone.
 * (5) A BEGIN that fails because another connection holds the database
 *     (store_busy()) loses nothing: nothing was applied, so the batch
 *     stays at the head of the queue (it leaves it only once applied),
 *     later ones wait behind it, and the writer tries again after
 *     WRITER_RETRY_MS (each try also waits the store's busy timeout;
 *     ws_busy_tries counts them) until a BEGIN succeeds; then they are
 *     all applied in order as if nothing happened.  The owner is told at
 *     once, once per such wait (writer_error(): it stops the rig, it
 *     cannot record), and writer_busy() says the writer is waiting;
 *     their sequences stay not done (writer_wait() times out), never
 *     failed.  Closing wakes the wait: one last try, then the whole queue
 *     is given up as one failed range, with a message saying how much
 *     was not recorded.  While it waits, an owner that finds no free
 *     batch gets a new one (w_extra) instead of waiting wo_block_ms and
 *     dropping rows: memory grows by what is recorded until the rig
 *     stops, and stays with the pool.  A COMMIT is not retried: it ends a
 *     BEGIN IMMEDIATE that holds the write lock, which in WAL mode waits
 *     on no other connection, so a failed COMMIT stays (3).
 */
#define _GNU_SOURCE		/* pthread_setname_np() */
#include <errno.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "store.h"
#include "writer.h"

enum writer_kind {
	WRITER_K_FORCE = 1,
	WRITER_K_DISP,
	WRITER_K_STATE,
	WRITER_K_EVENT,
	WRITER_K_CALL
};

struct writer_hdr {
	uint32_t	wh_kind;
	uint32_t	wh_size;	/* the whole entry, header included */
};

struct writer_force_e {
	int64_t		we_trial, we_src;
	uint64_t	we_n;		/* rows follow */
};

struct writer_disp_e {
	int64_t		we_trial;
	uint64_t	we_seq;
	int64_t		we_t_ns, we_rx_ns, we_src;
	double		we_x[STORE_NGRID], we_y[STORE_NGRID];
};

struct writer_state_e {
	int64_t		we_trial, we_t_ns;
	double		we_pos[4], we_vel[4];
};

struct writer_event_e {
	int64_t		we_campaign, we_trial, we_t_ns;
	int32_t		we_kind_len, we_detail_len;	/* -1: NULL detail */
	/* kind NUL detail NUL follow */
};

struct writer_call_e {
	writer_fn	we_fn;
	uint32_t	we_len;		/* arg bytes follow */
	uint32_t	we_sync;
};

#define WRITER_NFAIL	16	/* rolled-back ranges writer_wait() knows */
#define WRITER_RETRY_MS	20	/* (5): between two tries of a locked BEGIN */

struct writer_batch {
	struct writer_batch	*wb_next;
	struct writer_batch	*wb_extra;	/* (5): the next in w_extra */
	uint8_t			*wb_buf;
	size_t			 wb_len, wb_cap;
	size_t			 wb_force_off;	/* last entry, if a force run */
	int64_t			 wb_seq;
	int			 wb_commit;
};

struct writer {
	struct store		*w_st;
	struct writer_opts	 w_o;
	pthread_t		 w_thread;
	int			 w_started;
	pthread_mutex_t		 w_mu;
	pthread_cond_t		 w_work;	/* to the writer */
	pthread_cond_t		 w_done;	/* to the owner */
	struct writer_batch	*w_pool;	/* wo_nbatch of them */
	struct writer_batch	*w_extra;	/* (5): added while busy */
	struct writer_batch	*w_free;
	struct writer_batch	*w_qhead, *w_qtail;
	struct writer_batch	*w_cur;		/* the owner's */
	int64_t			 w_seq;		/* owner: last handed over */
	int64_t			 w_done_seq;	/* see (2) */
	int64_t			 w_fail[WRITER_NFAIL][2];	/* ring */
	int			 w_nfail;
	int64_t			 w_sync_seq, w_sync_ret;
	int			 w_stop;
	int			 w_busy;	/* (5): the head waits for a lock */
	int			 w_inflight;
	int			 w_nerr;
	char			 w_err[WRITER_ERR_LEN];
	struct writer_stats	 w_stats;
};

#define WRITER_NONE	SIZE_MAX
#define WRITER_ALIGN(n)	(((n) + 7) & ~(size_t)7)

static int64_t
writer_now_ms(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static void
writer_deadline(struct timespec *ts, int ms)
{
	clock_gettime(CLOCK_MONOTONIC, ts);
	ts->tv_sec += ms / 1000;
	ts->tv_nsec += (long)(ms % 1000) * 1000000;
	if (ts->tv_nsec >= 1000000000) {
		ts->tv_sec++;
		ts->tv_nsec -= 1000000000;
	}
}

/* Count an error; keep the first message (the mutex is held). */
static void
writer_fail_locked(struct writer *w, const char *what, const char *why)
{
	if (w->w_nerr++ == 0)
		snprintf(w->w_err, sizeof(w->w_err), "writer: %.15s: %.990s",
		    what, why);
	w->w_stats.ws_errors++;
}

static void
writer_fail(struct writer *w, const char *what, const char *why)
{
	pthread_mutex_lock(&w->w_mu);
	writer_fail_locked(w, what, why);
	pthread_mutex_unlock(&w->w_mu);
}

/* --- the writer thread --------------------------------------------------------- */

/* Apply one entry.  @retval 0 / -1 */
static int
writer_apply_one(struct writer *w, const struct writer_hdr *h, int64_t seq,
    uint64_t *rows)
{
	const uint8_t	*p = (const uint8_t *)(h + 1);
	struct store	*st = w->w_st;
	int64_t		 r;

	switch (h->wh_kind) {
	case WRITER_K_FORCE: {
		const struct writer_force_e *e = (const void *)p;

		*rows += e->we_n;
		return store_force_rows(st, e->we_trial, e->we_src,
		    (const struct store_force_row *)(e + 1),
		    (size_t)e->we_n) == -1 ? -1 : 0;
	}
	case WRITER_K_DISP: {
		const struct writer_disp_e *e = (const void *)p;

		return store_displacement(st, e->we_trial, e->we_seq,
		    e->we_t_ns, e->we_x, e->we_y, e->we_rx_ns, e->we_src);
	}
	case WRITER_K_STATE: {
		const struct writer_state_e *e = (const void *)p;

		return store_segment_state(st, e->we_trial, e->we_t_ns,
		    e->we_pos, e->we_vel);
	}
	case WRITER_K_EVENT: {
		const struct writer_event_e *e = (const void *)p;
		const char *kind = (const char *)(e + 1);

		return store_event(st, e->we_campaign, e->we_trial, e->we_t_ns,
		    kind, e->we_detail_len < 0 ? NULL : kind +
		    e->we_kind_len + 1);
	}
	case WRITER_K_CALL: {
		const struct writer_call_e *e = (const void *)p;

		/* The arg copy is the writer's: fn may scribble on it. */
		r = e->we_fn(st, (void *)(uintptr_t)(e + 1));
		if (e->we_sync) {
			pthread_mutex_lock(&w->w_mu);
			w->w_sync_seq = seq;
			w->w_sync_ret = r;
			pthread_mutex_unlock(&w->w_mu);
		}
		return r == -1 ? -1 : 0;
	}
	}
	return -1;
}

/*
 * Apply a batch inside the open transaction (beginning one if need be).
 * @retval 0 / -1 (the transaction is rolled back, the rest skipped)
 * @retval 1 the BEGIN found the database locked: nothing applied, (5)
 */
static int
writer_apply(struct writer *w, struct writer_batch *b, int *in_tx,
    int64_t *tx_ms)
{
	const struct writer_hdr	*h;
	size_t			 off;
	uint64_t		 rows = 0;

	if (!*in_tx && b->wb_len > 0) {
		if (store_begin(w->w_st) == -1) {
			if (store_busy(w->w_st))
				return 1;
			writer_fail(w, "begin", store_errmsg(w->w_st));
			return -1;
		}
		*in_tx = 1;
		*tx_ms = writer_now_ms();
	}
	for (off = 0; off < b->wb_len; off += h->wh_size) {
		h = (const struct writer_hdr *)(b->wb_buf + off);
		if (writer_apply_one(w, h, b->wb_seq, &rows) == -1) {
			writer_fail(w, "record", store_errmsg(w->w_st));
			(void)store_rollback(w->w_st);
			*in_tx = 0;
			return -1;
		}
	}
	pthread_mutex_lock(&w->w_mu);
	w->w_stats.ws_rows += rows;
	pthread_mutex_unlock(&w->w_mu);
	return 0;
}

/* Sequences up to last are done; first..last failed if failed (mutex held). */
static void
writer_done_locked(struct writer *w, int failed, int64_t first, int64_t last)
{
	if (failed) {
		w->w_fail[w->w_nfail % WRITER_NFAIL][0] = first;
		w->w_fail[w->w_nfail % WRITER_NFAIL][1] = last;
		w->w_nfail++;
	}
	w->w_done_seq = last;
	w->w_stats.ws_committed = (uint64_t)last;
}

/* Commit; publish seq as done (and as failed, from tx_first, if it did). */
static void
writer_commit(struct writer *w, int *in_tx, int failed, int64_t tx_first,
    int64_t seq)
{
	const char	*why = NULL;
	char		 msg[WRITER_ERR_LEN - 32];

	if (*in_tx && !failed && store_commit(w->w_st) == -1) {
		snprintf(msg, sizeof(msg), "%s", store_errmsg(w->w_st));
		why = msg;
		failed = 1;
	}
	*in_tx = 0;
	pthread_mutex_lock(&w->w_mu);
	if (why != NULL)
		writer_fail_locked(w, "commit", why);
	writer_done_locked(w, failed, tx_first, seq);
	w->w_stats.ws_commits++;
	w->w_stats.ws_duplicates += store_force_duplicates(w->w_st);
	pthread_cond_broadcast(&w->w_done);
	pthread_mutex_unlock(&w->w_mu);
}

/* A batch applied (or given up) back to the free list (mutex held). */
static void
writer_free_locked(struct writer *w, struct writer_batch *b)
{
	b->wb_len = 0;
	b->wb_commit = 0;
	b->wb_force_off = WRITER_NONE;
	b->wb_next = w->w_free;
	w->w_free = b;
	w->w_inflight--;
	pthread_cond_broadcast(&w->w_done);
}

/*
 * (5): the BEGIN of the head batch found the database locked (mutex
 * held): tell the owner, once per wait, then wait WRITER_RETRY_MS or
 * until closing, the head left where it is.
 */
static void
writer_retain_locked(struct writer *w, const char *why)
{
	struct timespec	ts;
	char		msg[WRITER_ERR_LEN - 32];

	w->w_stats.ws_busy_tries++;
	if (!w->w_busy) {
		w->w_busy = 1;
		w->w_stats.ws_busy++;
		pthread_cond_broadcast(&w->w_done);	/* an owner in writer_cur() */
		snprintf(msg, sizeof(msg), "%.200s: nothing is lost, the rows "
		    "wait until it is free", why);
		writer_fail_locked(w, "begin", msg);
	}
	writer_deadline(&ts, WRITER_RETRY_MS);
	while (!w->w_stop && pthread_cond_timedwait(&w->w_work, &w->w_mu,
	    &ts) != ETIMEDOUT)
		;
}

/*
 * (5): closing, and the last try found the database still locked (mutex
 * held): every batch queued fails, one range; the message says so, over
 * any earlier one (it is what the owner's last look must see).
 */
static void
writer_give_up_locked(struct writer *w, const char *why)
{
	struct writer_batch	*b;
	int64_t			 first = w->w_qhead->wb_seq, last = first;
	int			 n = 0, nerr = w->w_nerr;
	char			 msg[WRITER_ERR_LEN - 32];

	while ((b = w->w_qhead) != NULL) {
		w->w_qhead = b->wb_next;
		last = b->wb_seq;
		n++;
		writer_free_locked(w, b);
	}
	w->w_qtail = NULL;
	snprintf(msg, sizeof(msg), "%.200s at close: %d batch(es) (sequences "
	    "%lld-%lld) not recorded", why, n, (long long)first,
	    (long long)last);
	w->w_nerr = 0;
	writer_fail_locked(w, "begin", msg);
	w->w_nerr += nerr;
	w->w_busy = 0;
	writer_done_locked(w, 1, first, last);
}

static void *
writer_main(void *arg)
{
	struct writer		*w = arg;
	struct writer_batch	*b;
	struct timespec		 ts;
	int64_t			 tx_ms = 0, tx_first = 0, applied = 0, left;
	int			 in_tx = 0, pending = 0, failed, commit, rc;
	int			 stopping;
	char			 why[WRITER_ERR_LEN - 64];

	pthread_mutex_lock(&w->w_mu);
	for (;;) {
		while (w->w_qhead == NULL && !w->w_stop) {
			if (!pending) {
				pthread_cond_wait(&w->w_work, &w->w_mu);
				continue;
			}
			/* Idle with a transaction open: commit in time, (2). */
			left = tx_ms + w->w_o.wo_commit_ms - writer_now_ms();
			if (left <= 0)
				break;
			writer_deadline(&ts, (int)left);
			(void)pthread_cond_timedwait(&w->w_work, &w->w_mu, &ts);
		}
		if (w->w_qhead == NULL) {
			if (pending) {
				pthread_mutex_unlock(&w->w_mu);
				writer_commit(w, &in_tx, 0, tx_first, applied);
				pending = 0;
				pthread_mutex_lock(&w->w_mu);
				continue;
			}
			if (w->w_stop)
				break;
			continue;
		}
		/* The head stays queued until applied: (5) may keep it. */
		b = w->w_qhead;
		stopping = w->w_stop;
		pthread_mutex_unlock(&w->w_mu);

		if ((rc = writer_apply(w, b, &in_tx, &tx_ms)) == 1) {
			snprintf(why, sizeof(why), "%s", store_errmsg(w->w_st));
			if (pending) {	/* only empty batches: nothing open */
				writer_commit(w, &in_tx, 0, tx_first, applied);
				pending = 0;
			}
			pthread_mutex_lock(&w->w_mu);
			if (stopping)
				writer_give_up_locked(w, why);
			else
				writer_retain_locked(w, why);
			continue;
		}
		pthread_mutex_lock(&w->w_mu);
		w->w_busy = 0;
		if ((w->w_qhead = b->wb_next) == NULL)
			w->w_qtail = NULL;
		commit = b->wb_commit;	/* writer_submit() may set it: queued */
		pthread_mutex_unlock(&w->w_mu);

		if (!pending)
			tx_first = b->wb_seq;
		failed = rc == -1;
		applied = b->wb_seq;
		pending = 1;
		commit = failed || commit ||
		    writer_now_ms() - tx_ms >= w->w_o.wo_commit_ms;
		if (commit) {
			writer_commit(w, &in_tx, failed, tx_first, applied);
			pending = 0;
		}

		pthread_mutex_lock(&w->w_mu);
		writer_free_locked(w, b);
	}
	pthread_mutex_unlock(&w->w_mu);
	return NULL;
}

/* --- the owner's side ------------------------------------------------------------ */

int
writer_open(struct writer **out, struct store *st, const struct writer_opts *o)
{
	struct writer		*w = NULL;
	pthread_condattr_t	 ca;
	int			 i;

	*out = NULL;
	if ((w = calloc(1, sizeof(*w))) == NULL)
		return -1;
	w->w_st = st;
	if (o != NULL)
		w->w_o = *o;
	if (w->w_o.wo_commit_ms <= 0)
		w->w_o.wo_commit_ms = 20;
	if (w->w_o.wo_block_ms <= 0)
		w->w_o.wo_block_ms = 2000;
	if (w->w_o.wo_nbatch <= 0)
		w->w_o.wo_nbatch = 8;
	if (w->w_o.wo_batch_bytes == 0)
		w->w_o.wo_batch_bytes = 256 * 1024;
	pthread_mutex_init(&w->w_mu, NULL);
	pthread_condattr_init(&ca);
	pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
	pthread_cond_init(&w->w_work, &ca);
	pthread_cond_init(&w->w_done, &ca);
	pthread_condattr_destroy(&ca);
	if ((w->w_pool = calloc((size_t)w->w_o.wo_nbatch,
	    sizeof(*w->w_pool))) == NULL)
		goto fail;
	for (i = 0; i < w->w_o.wo_nbatch; i++) {
		w->w_pool[i].wb_force_off = WRITER_NONE;
		w->w_pool[i].wb_next = w->w_free;
		w->w_free = &w->w_pool[i];
	}
	if (pthread_create(&w->w_thread, NULL, writer_main, w) != 0)
		goto fail;
	w->w_started = 1;
	(void)pthread_setname_np(w->w_thread, "writer");	/* for top, perf */
	*out = w;
	return 0;
fail:
	(void)writer_close(w);
	return -1;
}

int
writer_close(struct writer *w)
{
	return writer_close_err(w, NULL);
}

int
writer_close_err(struct writer *w, char msg[WRITER_ERR_LEN])
{
	struct writer_batch	*b;
	int			 i, rc;

	if (msg != NULL)
		msg[0] = '\0';
	if (w == NULL)
		return 0;
	if (w->w_started) {
		(void)writer_submit(w, 1);
		pthread_mutex_lock(&w->w_mu);
		w->w_stop = 1;
		pthread_cond_signal(&w->w_work);
		pthread_mutex_unlock(&w->w_mu);
		pthread_join(w->w_thread, NULL);
	}
	rc = w->w_nerr > 0 ? -1 : 0;
	if (msg != NULL)
		snprintf(msg, WRITER_ERR_LEN, "%s", w->w_err);
	for (i = 0; w->w_pool != NULL && i < w->w_o.wo_nbatch; i++)
		free(w->w_pool[i].wb_buf);
	while ((b = w->w_extra) != NULL) {
		w->w_extra = b->wb_extra;
		free(b->wb_buf);
		free(b);
	}
	free(w->w_pool);
	pthread_cond_destroy(&w->w_work);
	pthread_cond_destroy(&w->w_done);
	pthread_mutex_destroy(&w->w_mu);
	free(w);
	return rc;
}

/* (5): one more batch on the free list, the writer busy (mutex held). */
static int
writer_extra_locked(struct writer *w)
{
	struct writer_batch	*b;

	if ((b = calloc(1, sizeof(*b))) == NULL)
		return -1;
	b->wb_force_off = WRITER_NONE;
	b->wb_extra = w->w_extra;
	w->w_extra = b;
	b->wb_next = w->w_free;
	w->w_free = b;
	w->w_stats.ws_extra++;
	return 0;
}

/*
 * The owner's batch, waiting (bounded) for a free one, or a new one while
 * the writer waits on a lock, (5).  NULL: none came.
 */
static struct writer_batch *
writer_cur(struct writer *w)
{
	struct timespec	ts, t0, t1;
	int		waited = 0;

	if (w->w_cur != NULL)
		return w->w_cur;
	pthread_mutex_lock(&w->w_mu);
	writer_deadline(&ts, w->w_o.wo_block_ms);
	while (w->w_free == NULL) {
		if (w->w_busy && writer_extra_locked(w) == 0)
			break;
		if (!waited++) {
			w->w_stats.ws_waits++;
			clock_gettime(CLOCK_MONOTONIC, &t0);
		}
		if (pthread_cond_timedwait(&w->w_done, &w->w_mu, &ts) ==
		    ETIMEDOUT && w->w_free == NULL &&
		    (!w->w_busy || writer_extra_locked(w) == -1)) {
			writer_fail_locked(w, "queue", "no batch came free in "
			    "time (the writer is stuck): rows dropped");
			pthread_mutex_unlock(&w->w_mu);
			return NULL;
		}
	}
	if (waited) {
		clock_gettime(CLOCK_MONOTONIC, &t1);
		w->w_stats.ws_wait_us += (uint64_t)((t1.tv_sec - t0.tv_sec) *
		    1000000 + (t1.tv_nsec - t0.tv_nsec) / 1000);
	}
	w->w_cur = w->w_free;
	w->w_free = w->w_cur->wb_next;
	w->w_cur->wb_next = NULL;
	pthread_mutex_unlock(&w->w_mu);
	return w->w_cur;
}

/* Room for an entry of size bytes (header included), zero-filled. */
static struct writer_hdr *
writer_entry(struct writer *w, enum writer_kind kind, size_t size)
{
	struct writer_batch	*b;
	struct writer_hdr	*h;
	uint8_t			*nb;
	size_t			 cap;

	if ((b = writer_cur(w)) == NULL)
		return NULL;
	size = WRITER_ALIGN(size);
	if (b->wb_len + size > b->wb_cap) {
		cap = b->wb_cap ? b->wb_cap : 64 * 1024;
		while (cap < b->wb_len + size)
			cap *= 2;
		if ((nb = realloc(b->wb_buf, cap)) == NULL) {
			writer_fail(w, "queue", "out of memory: rows dropped");
			return NULL;
		}
		b->wb_buf = nb;
		b->wb_cap = cap;
	}
	h = (struct writer_hdr *)(b->wb_buf + b->wb_len);
	memset(h, 0, size);
	h->wh_kind = kind;
	h->wh_size = (uint32_t)size;
	b->wb_len += size;
	b->wb_force_off = WRITER_NONE;
	return h;
}

/* After an append: hand a full batch over. */
static int
writer_after(struct writer *w)
{
	if (w->w_cur != NULL && w->w_cur->wb_len >= w->w_o.wo_batch_bytes)
		return writer_submit(w, 0) == -1 ? -1 : 0;
	return 0;
}

int
writer_force(struct writer *w, int64_t trial_id, int64_t source_id,
    const struct store_force_row *rows, size_t n)
{
	struct writer_batch	*b;
	struct writer_hdr	*h;
	struct writer_force_e	*e;
	size_t			 off, take, room, max;

	/* Whole runs up to the batch's soft size; a longer one is split. */
	max = w->w_o.wo_batch_bytes > sizeof(*h) + sizeof(*e) + sizeof(*rows) ?
	    (w->w_o.wo_batch_bytes - sizeof(*h) - sizeof(*e)) / sizeof(*rows) :
	    1;
	while (n > 0) {
		if ((b = writer_cur(w)) == NULL)
			return -1;
		off = b->wb_force_off;
		e = off == WRITER_NONE ? NULL :
		    (struct writer_force_e *)(b->wb_buf + off + sizeof(*h));
		if (e != NULL && e->we_trial == trial_id &&
		    e->we_src == source_id && e->we_n < max) {
			/* Extend the last run in place. */
			take = max - e->we_n < n ? max - e->we_n : n;
			room = b->wb_cap - b->wb_len;
			if (take * sizeof(*rows) > room) {
				size_t	cap = b->wb_cap * 2;
				uint8_t	*nb;

				while (cap - b->wb_len < take * sizeof(*rows))
					cap *= 2;
				if ((nb = realloc(b->wb_buf, cap)) == NULL) {
					writer_fail(w, "queue", "out of memory: "
					    "rows dropped");
					return -1;
				}
				b->wb_buf = nb;
				b->wb_cap = cap;
				e = (struct writer_force_e *)(b->wb_buf + off +
				    sizeof(*h));
			}
			memcpy(b->wb_buf + b->wb_len, rows, take * sizeof(*rows));
			b->wb_len += take * sizeof(*rows);
			e->we_n += take;
			h = (struct writer_hdr *)(b->wb_buf + off);
			h->wh_size += (uint32_t)(take * sizeof(*rows));
		} else {
			take = n < max ? n : max;
			if ((h = writer_entry(w, WRITER_K_FORCE, sizeof(*h) +
			    sizeof(*e) + take * sizeof(*rows))) == NULL)
				return -1;
			b = w->w_cur;
			e = (struct writer_force_e *)(h + 1);
			e->we_trial = trial_id;
			e->we_src = source_id;
			e->we_n = take;
			memcpy(e + 1, rows, take * sizeof(*rows));
			b->wb_force_off = (size_t)((uint8_t *)h - b->wb_buf);
		}
		rows += take;
		n -= take;
		if (writer_after(w) == -1)
			return -1;
	}
	return 0;
}

int
writer_displacement(struct writer *w, int64_t trial_id, uint64_t seq,
    int64_t t_ns, const double x_mm[STORE_NGRID],
    const double y_mm[STORE_NGRID], int64_t rx_ns, int64_t source_id)
{
	struct writer_hdr	*h;
	struct writer_disp_e	*e;

	if ((h = writer_entry(w, WRITER_K_DISP, sizeof(*h) + sizeof(*e))) ==
	    NULL)
		return -1;
	e = (struct writer_disp_e *)(h + 1);
	e->we_trial = trial_id;
	e->we_seq = seq;
	e->we_t_ns = t_ns;
	e->we_rx_ns = rx_ns;
	e->we_src = source_id;
	memcpy(e->we_x, x_mm, sizeof(e->we_x));
	memcpy(e->we_y, y_mm, sizeof(e->we_y));
	return writer_after(w);
}

int
writer_segment_state(struct writer *w, int64_t trial_id, int64_t t_ns,
    const double pos_mm[4], const double vel_mm_s[4])
{
	struct writer_hdr	*h;
	struct writer_state_e	*e;

	if ((h = writer_entry(w, WRITER_K_STATE, sizeof(*h) + sizeof(*e))) ==
	    NULL)
		return -1;
	e = (struct writer_state_e *)(h + 1);
	e->we_trial = trial_id;
	e->we_t_ns = t_ns;
	memcpy(e->we_pos, pos_mm, sizeof(e->we_pos));
	memcpy(e->we_vel, vel_mm_s, sizeof(e->we_vel));
	return writer_after(w);
}

int
writer_event(struct writer *w, int64_t campaign_id, int64_t trial_id,
    int64_t t_ns, const char *kind, const char *detail)
{
	struct writer_hdr	*h;
	struct writer_event_e	*e;
	size_t			 kl = strlen(kind), dl;
	char			*p;

	dl = detail != NULL ? strlen(detail) : 0;
	if ((h = writer_entry(w, WRITER_K_EVENT, sizeof(*h) + sizeof(*e) +
	    kl + 1 + dl + 1)) == NULL)
		return -1;
	e = (struct writer_event_e *)(h + 1);
	e->we_campaign = campaign_id;
	e->we_trial = trial_id;
	e->we_t_ns = t_ns;
	e->we_kind_len = (int32_t)kl;
	e->we_detail_len = detail != NULL ? (int32_t)dl : -1;
	p = (char *)(e + 1);
	memcpy(p, kind, kl + 1);
	if (detail != NULL)
		memcpy(p + kl + 1, detail, dl + 1);
	return writer_after(w);
}

static int
writer_call_flags(struct writer *w, writer_fn fn, const void *arg,
    size_t len, int sync)
{
	struct writer_hdr	*h;
	struct writer_call_e	*e;

	if ((h = writer_entry(w, WRITER_K_CALL, sizeof(*h) + sizeof(*e) +
	    len)) == NULL)
		return -1;
	e = (struct writer_call_e *)(h + 1);
	e->we_fn = fn;
	e->we_len = (uint32_t)len;
	e->we_sync = (uint32_t)sync;
	if (len > 0)
		memcpy(e + 1, arg, len);
	return sync ? 0 : writer_after(w);
}

int
writer_call(struct writer *w, writer_fn fn, const void *arg, size_t len)
{
	return writer_call_flags(w, fn, arg, len, 0);
}

int
writer_call_sync(struct writer *w, writer_fn fn, const void *arg, size_t len,
    int timeout_ms, int64_t *ret)
{
	int64_t	seq;
	int	rc;

	if (writer_call_flags(w, fn, arg, len, 1) == -1 ||
	    (seq = writer_submit(w, 1)) == -1)
		return -1;
	if ((rc = writer_wait(w, seq, timeout_ms)) != 0)
		return rc;
	pthread_mutex_lock(&w->w_mu);
	if (w->w_sync_seq == seq && ret != NULL)
		*ret = w->w_sync_ret;
	pthread_mutex_unlock(&w->w_mu);
	return 0;
}

int64_t
writer_submit(struct writer *w, int commit)
{
	struct writer_batch	*b = w->w_cur;
	size_t			 len;

	if (b == NULL || b->wb_len == 0) {
		/*
		 * Nothing new: a barrier still commits what is pending; the
		 * last batch, if still queued, carries it (no batch taken
		 * from the pool, which (5) may hold full).
		 */
		pthread_mutex_lock(&w->w_mu);
		len = w->w_done_seq < w->w_seq;
		if (commit && len && w->w_qtail != NULL) {
			w->w_qtail->wb_commit = 1;
			len = 0;
		}
		pthread_mutex_unlock(&w->w_mu);
		if (!commit || !len)
			return w->w_seq;
		if ((b = writer_cur(w)) == NULL)
			return -1;
	}
	w->w_cur = NULL;
	b->wb_seq = ++w->w_seq;
	b->wb_commit = commit;
	b->wb_next = NULL;
	pthread_mutex_lock(&w->w_mu);
	if (w->w_qtail != NULL)
		w->w_qtail->wb_next = b;
	else
		w->w_qhead = b;
	w->w_qtail = b;
	w->w_inflight++;
	if (w->w_inflight > w->w_stats.ws_inflight_max)
		w->w_stats.ws_inflight_max = w->w_inflight;
	if (b->wb_len > w->w_stats.ws_batch_max)
		w->w_stats.ws_batch_max = b->wb_len;
	w->w_stats.ws_submitted = (uint64_t)b->wb_seq;
	pthread_cond_signal(&w->w_work);
	pthread_mutex_unlock(&w->w_mu);
	return b->wb_seq;
}

int
writer_wait(struct writer *w, int64_t seq, int timeout_ms)
{
	struct timespec	ts;
	int		rc = 0, i;

	pthread_mutex_lock(&w->w_mu);
	writer_deadline(&ts, timeout_ms > 0 ? timeout_ms : 0);
	while (w->w_done_seq < seq) {
		if (timeout_ms <= 0 || pthread_cond_timedwait(&w->w_done,
		    &w->w_mu, &ts) == ETIMEDOUT) {
			if (w->w_done_seq >= seq)
				break;
			pthread_mutex_unlock(&w->w_mu);
			return 1;
		}
	}
	for (i = 0; i < WRITER_NFAIL && i < w->w_nfail; i++)
		if (seq >= w->w_fail[i][0] && seq <= w->w_fail[i][1])
			rc = -1;
	pthread_mutex_unlock(&w->w_mu);
	return rc;
}

int
writer_barrier(struct writer *w, int timeout_ms)
{
	int64_t	seq;

	if ((seq = writer_submit(w, 1)) == -1)
		return -1;
	return writer_wait(w, seq, timeout_ms);
}

int
writer_busy(struct writer *w)
{
	int	busy;

	pthread_mutex_lock(&w->w_mu);
	busy = w->w_busy;
	pthread_mutex_unlock(&w->w_mu);
	return busy;
}

int
writer_error(struct writer *w, char msg[WRITER_ERR_LEN])
{
	int	n;

	pthread_mutex_lock(&w->w_mu);
	n = w->w_nerr;
	snprintf(msg, WRITER_ERR_LEN, "%s", n > 0 ? w->w_err : "");
	w->w_nerr = 0;
	w->w_err[0] = '\0';
	pthread_mutex_unlock(&w->w_mu);
	return n;
}

void
writer_stats(struct writer *w, struct writer_stats *ws)
{
	pthread_mutex_lock(&w->w_mu);
	*ws = w->w_stats;
	pthread_mutex_unlock(&w->w_mu);
}
