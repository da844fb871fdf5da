/*
 * record.h -- the loop's side of recording: the core's store effects go to
 * the writer thread (storage/writer.h) while the loop runs on; for the few
 * things that need an answer from the store (a new id, a read, an operator
 * command) the loop takes the store back for a moment (record_own()).
 *
 * Main loop thread only.  Two modes, by pd_dirty (probed.h):
 * - handing over (pd_dirty 0): effects are appended to the writer's
 *   batch; the writer commits them (every 20 ms, or at once when asked);
 * - holding (pd_dirty 1, after loop_tx()): every handed-over batch is
 *   committed and the writer idle; the loop writes directly in its own
 *   transaction, which loop.c commits at the end of the turn before it
 *   hands anything over again.
 * With no writer (start-up, shutdown) everything is direct.
 */
#ifndef RECORD_H
#define RECORD_H

#include <stdint.h>

struct probed;
struct core_fx;

/*
 * Start the writer thread on pd_store; from here the loop owns the store
 * only through record_own().  What the loop's own transaction holds is
 * committed first.
 * @retval 0 / -1 (no thread; logged)
 */
int	record_open(struct probed *pd);

/*
 * Hand everything over, commit it, stop the writer: the store is the
 * loop's again.  Harmless without a writer.
 * @retval 0, or -1 if a write failed since the last record_submit()
 */
int	record_close(struct probed *pd);

/*
 * Take the store back: wait (at most RECORD_OWN_MS) until everything
 * handed over is committed or rolled back and the writer is idle.  Then
 * the loop may read and write pd_store directly until it next hands
 * anything over.
 * While another connection holds the database the writer keeps what it
 * has and cannot finish: then -1 within about 120 ms, at once if the
 * store failed already this turn (record.c (5)).
 * @retval 0 the store is the loop's
 * @retval -1 the writer did not finish in time (pd_store_failed set): the
 *	   loop must not touch pd_store
 */
int	record_own(struct probed *pd);
#define RECORD_OWN_MS	2000

/*
 * One store effect of the core (CORE_FX_TRIAL_INSERT excepted: it needs
 * the new id, see loop.c), for the store's trial id trial, of rig `rig`
 * (its id, for trials and samples) bound as `bound` (lab_bound(): the
 * safety latch's rig; NULL on a one-rig daemon): handed over, or written
 * directly while the loop holds the store.
 * @retval 0 / -1 (direct: SQLite's words in store_errmsg(); handed over:
 *	   rows dropped, see writer_force())
 */
int	record_fx(struct probed *pd, const struct core_fx *fx, int64_t trial,
	    const char *rig, const char *bound);

/*
 * Was this sample recorded, or handed over to be?  Read from what is
 * committed (a read-only connection) and the samples handed over since,
 * so it never waits for the writer.
 * @retval 1 yes (or the store cannot tell: refuse it), 0 no
 */
int	record_sample_known(struct probed *pd, const char *sample_id);

/* One event row (store_event()'s arguments), as record_fx(). */
int	record_event(struct probed *pd, int64_t campaign_id, int64_t trial_id,
	    int64_t t_ns, const char *kind, const char *detail);

/*
 * Hand the current batch to the writer; commit != 0: commit it at once.
 * Then look for failures on the writer thread since the last call: if
 * any, pd_store_failed is set with SQLite's words in pd_store_errmsg.
 * @retval the number of failed operations (0: all well)
 */
int	record_submit(struct probed *pd, int commit);

/*
 * After the core was told of a failure: let what it wrote about it reach
 * the store (bounded), and forget failures up to here, so the same
 * failure is not reported twice.
 */
void	record_settle(struct probed *pd);

#endif /* RECORD_H */
