/*
 * writer.h -- recording on its own thread: the owner thread (the main loop)
 * appends rows and calls to a batch, hands the batch to the writer thread
 * and carries on at once; the writer applies batches in order to its
 * struct store, in BEGIN IMMEDIATE ... COMMIT transactions, and commits
 * when it runs out of work (at most every wo_commit_ms) or at once for a
 * barrier.  Every batch has a sequence number; writer_wait() waits, with a
 * bound, until a sequence is committed: "an operator command is answered
 * only once committed" is writer_barrier() before the reply.
 *
 * One owner thread calls everything below except writer_stats(), which
 * any thread may call.  While the writer runs, the owner must not touch
 * the store it borrowed; reads go through writer_call_sync().
 * Memory is bounded: wo_nbatch batches in flight, each soft-capped at
 * wo_batch_bytes; when every one is in flight the owner waits for one
 * (back-pressure, bounded by wo_block_ms).
 */
#ifndef WRITER_H
#define WRITER_H

#include <stddef.h>
#include <stdint.h>

#include "store.h"

#define WRITER_ERR_LEN		STORE_ERR_LEN

struct writer;

struct writer_opts {
	int	wo_commit_ms;	/* commit at most this often, idle: 20 */
	int	wo_block_ms;	/* the owner's longest wait for a batch: 2000 */
	int	wo_nbatch;	/* batches in flight: 8 */
	size_t	wo_batch_bytes;	/* a batch is handed over past this: 256 KiB */
};

/* Counters (any thread; a snapshot). */
struct writer_stats {
	uint64_t	ws_submitted;	/* last sequence handed over */
	uint64_t	ws_committed;	/* last sequence committed (or failed) */
	uint64_t	ws_commits;
	uint64_t	ws_rows;	/* force rows applied */
	int64_t		ws_duplicates;	/* force rows skipped: seq recorded */
	uint64_t	ws_errors;	/* failed operations since open */
	uint64_t	ws_waits;	/* times the owner waited for a batch */
	uint64_t	ws_wait_us;	/* and how long in all (back-pressure) */
	uint64_t	ws_busy;	/* times a BEGIN found the file locked */
	uint64_t	ws_busy_tries;	/* BEGINs that found it locked, in all */
	uint64_t	ws_extra;	/* batches added to the pool meanwhile */
	int		ws_inflight_max;/* most batches ever in flight */
	size_t		ws_batch_max;	/* largest batch, bytes */
};

/*
 * Start the writer thread on st.
 *
 * @param[out] out  the writer; NULL on failure
 * @param[in]  st   an open writable store, borrowed: only the writer thread
 *		    uses it until writer_close() returns
 * @param[in]  o    options (NULL: the defaults above; a 0 field: its default)
 * @retval 0 / -1 (out of memory, or no thread)
 */
int	writer_open(struct writer **out, struct store *st,
	    const struct writer_opts *o);

/*
 * Hand over what is pending, commit it, stop and join the thread.  The
 * store is the owner's again.  NULL is fine.  If another connection still
 * holds the database (see writer_busy()), one last try, then what is
 * queued is given up: an error, not recorded.
 * @param[out] msg  writer_close_err(): the first error not yet seen by
 *		    writer_error(), or the one saying what was given up; ""
 *		    if none (WRITER_ERR_LEN bytes)
 * @retval 0, or -1 if anything failed since the last writer_error()
 */
int	writer_close(struct writer *w);
int	writer_close_err(struct writer *w, char msg[WRITER_ERR_LEN]);

/* --- rows (appended to the current batch; never block but see above) ---- */

/*
 * n force rows of one trial and source, as store_force_rows(); copied.
 * Consecutive calls for one trial and source make one run of rows.
 * @retval 0 appended
 * @retval -1 out of memory, or no batch came free within wo_block_ms (the
 *	   rows are dropped and counted as an error)
 */
int	writer_force(struct writer *w, int64_t trial_id, int64_t source_id,
	    const struct store_force_row *rows, size_t n);

/* As store_displacement(), store_segment_state(), store_event(). */
int	writer_displacement(struct writer *w, int64_t trial_id, uint64_t seq,
	    int64_t t_ns, const double x_mm[STORE_NGRID],
	    const double y_mm[STORE_NGRID], int64_t rx_ns, int64_t source_id);
int	writer_segment_state(struct writer *w, int64_t trial_id, int64_t t_ns,
	    const double pos_mm[4], const double vel_mm_s[4]);
int	writer_event(struct writer *w, int64_t campaign_id, int64_t trial_id,
	    int64_t t_ns, const char *kind, const char *detail);

/*
 * Any other write, in order with the rows: fn(st, copy of arg) runs on the
 * writer thread inside its transaction; fn returns -1 for a failure (an
 * error, as a failed row).  arg (len bytes) is copied; fn must not keep
 * pointers into it, nor commit.
 * @retval 0 appended / -1 as writer_force()
 */
typedef int64_t	(*writer_fn)(struct store *st, void *arg);
int	writer_call(struct writer *w, writer_fn fn, const void *arg,
	    size_t len);

/*
 * writer_call(), then wait (at most timeout_ms) until it ran and its
 * transaction committed: for writes whose result the owner needs (a new
 * id) and for reads (they see every write handed over before).
 * @param[out] ret  fn's return value, when 0 is returned
 * @retval 0 done and committed
 * @retval 1 timed out (the call still runs later; ret is not written)
 * @retval -1 fn or the commit failed (see writer_error()), or appending
 */
int	writer_call_sync(struct writer *w, writer_fn fn, const void *arg,
	    size_t len, int timeout_ms, int64_t *ret);

/* --- handing over and the commit barrier ------------------------------------ */

/*
 * Hand the current batch to the writer (nothing if empty) and return the
 * sequence number that covers everything appended so far.  commit != 0
 * asks the writer to commit right after it (no wo_commit_ms wait).
 * Waits only when every batch is in flight (at most wo_block_ms).
 * @retval the sequence (> 0, or 0 if nothing was ever appended), or -1
 */
int64_t	writer_submit(struct writer *w, int commit);

/*
 * Wait (at most timeout_ms; 0: just look) until sequence seq is committed.
 * @retval 0 committed
 * @retval 1 not yet (timed out; also while writer_busy(): kept, not lost)
 * @retval -1 its transaction failed and was rolled back (see writer_error();
 *	   known for the last 16 rolled-back transactions)
 */
int	writer_wait(struct writer *w, int64_t seq, int timeout_ms);

/* writer_submit(w, 1) then writer_wait(): the commit barrier. */
int	writer_barrier(struct writer *w, int timeout_ms);

/* --- status ----------------------------------------------------------------- */

/*
 * Errors since the last call (then reset): how many operations failed on
 * the writer thread (a row, a call, a commit: the transaction holding it
 * was rolled back; or a BEGIN that found the database locked, counted
 * once per wait, nothing lost: see writer_busy()) and SQLite's words for
 * the first one.
 * @param[out] msg  the first error, "" if none (WRITER_ERR_LEN bytes)
 * @retval the count (0: all well)
 */
int	writer_error(struct writer *w, char msg[WRITER_ERR_LEN]);

/*
 * Is the writer waiting for another connection to let go of the database?
 * Then it holds every batch handed over, in order, and retries its BEGIN
 * (every 20 ms plus the store's busy timeout); it cannot record until
 * then, but loses nothing.
 * @retval 1 waiting / 0 not
 */
int	writer_busy(struct writer *w);

void	writer_stats(struct writer *w, struct writer_stats *ws);

#endif /* WRITER_H */
