/*
 * record.c -- the loop's side of recording: the core's store effects
 * handed to the writer thread, or written directly while the loop holds
 * the store; taking the store back; failures on the writer thread.
 *
 * Borrows the daemon context (main loop thread only); the writer
 * (pd_writer) is opened and closed here.  Design notes:
 * (1) One function, record_apply(), carries a store effect out on a
 *     store; it runs on the writer thread (a writer_call() of a copy of
 *     the effect) or on the loop's (holding the store), so both write
 *     the same rows.  The hot rows (force, displacement, segment state,
 *     events) skip the copy: writer_force() and its kin.
 * (2) Holding the store (record.h) needs every batch handed over
 *     committed: after writer_barrier() returns, the writer thread has
 *     published its last commit and touches the store no more until the
 *     next batch; the writer's mutex orders the two threads' use of it.
 * (3) A sample handed over is in pd_pend with the sequence of its batch
 *     until that batch is committed: then the loop's read-only connection
 *     sees it.  So record_sample_known() is exact without waiting.
 * (4) What the loop records does not change: the same rows in the same
 *     order (the writer applies batches in order, and the loop hands
 *     nothing over while it holds the store), and the digests are the
 *     core's, computed on the loop's thread.
 * (5) Another connection holding the database (storage/writer.c (5)):
 *     the writer keeps every batch, in order, and says so once through
 *     writer_error(), so the loop stops the rig as for any failed write;
 *     but while it waits no barrier completes, so record_own() fails
 *     (the loop must not touch the store then).  Not after RECORD_OWN_MS:
 *     as soon as a try of the writer's that began after the call found
 *     the lock still held (at most ~120 ms: a lock let go just before
 *     the call, as before an operator's resume, is seen), and at once if
 *     the store failed already this turn; record_settle() does not wait.
 *     The loop, which must stop the rig, is so never held long.  Once the
 *     lock is gone the writer commits what it kept and record_own()
 *     succeeds again.
 */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "core.h"
#include "log.h"
#include "probed.h"
#include "record.h"
#include "rig.h"
#include "store.h"
#include "writer.h"

#define RECORD_COMMIT_MS	20	/* the writer commits this often: loop.c (3) */
#define RECORD_SLICE_MS		10	/* (5): record_own() looks this often */

/* An effect, copied for the writer thread (pointers into the core: gone). */
struct record_call {
	struct core_fx			rc_fx;
	struct core_trial_result	rc_res;		/* *fx_result */
	int				rc_has_res;
	int64_t				rc_trial;	/* the store's id */
	char				rc_rig[40];	/* the rig's id */
	char				rc_bound[40];	/* lab_bound(): latch rows */
	int				rc_has_bound;	/* ... "" is not NULL */
};

int
record_open(struct probed *pd)
{
	struct writer_opts	wo;

	char			err[STORE_ERR_LEN];

	memset(&wo, 0, sizeof(wo));
	wo.wo_commit_ms = RECORD_COMMIT_MS;
	if (pd->pd_dirty && store_commit(pd->pd_store) == -1)
		log_warnx("store: commit: %s", store_errmsg(pd->pd_store));
	pd->pd_dirty = 0;
	if (store_open_readonly(&pd->pd_ro_store, pd->pd_cfg.pc_db, err) == -1) {
		log_warnx("%s", err);
		return -1;
	}
	if (writer_open(&pd->pd_writer, pd->pd_store, &wo) == -1) {
		log_warnx("store: cannot start the writer thread");
		return -1;
	}
	return 0;
}

int
record_close(struct probed *pd)
{
	struct writer_stats	ws;
	char			msg[WRITER_ERR_LEN];
	int			rc;

	store_close(pd->pd_ro_store);
	pd->pd_ro_store = NULL;
	pd->pd_npend = 0;
	if (pd->pd_writer == NULL)
		return 0;
	writer_stats(pd->pd_writer, &ws);
	rc = writer_close_err(pd->pd_writer, msg);
	pd->pd_writer = NULL;
	log_debug("store: writer: %" PRIu64 " rows, %" PRIu64 " commits, "
	    "waited %" PRIu64 " times (%.3f s) for a batch, %d in flight at "
	    "most", ws.ws_rows, ws.ws_commits, ws.ws_waits,
	    (double)ws.ws_wait_us * 1e-6, ws.ws_inflight_max);
	if (ws.ws_busy > 0)
		log_info("store: writer: %" PRIu64 " time(s) another connection "
		    "held the database", ws.ws_busy);
	if (rc == -1)
		log_warnx("store: a write failed before the writer stopped: %s",
		    msg);
	return rc;
}

int
record_own(struct probed *pd)
{
	struct writer_stats	ws0, ws;
	int64_t			seq;
	int			waited, busy;

	if (pd->pd_writer == NULL || pd->pd_dirty)
		return 0;
	/* -1: no batch came free, the writer is stuck (the store is not ours) */
	seq = writer_submit(pd->pd_writer, 1);
	writer_stats(pd->pd_writer, &ws0);
	/* (5): not twice a turn for a writer kept waiting on a lock */
	busy = pd->pd_store_failed && writer_busy(pd->pd_writer);
	for (waited = 0; seq != -1 && !busy && waited < RECORD_OWN_MS;
	    waited += RECORD_SLICE_MS) {
		/* -1 (rolled back) leaves it idle too: record_submit() says. */
		if (writer_wait(pd->pd_writer, seq, RECORD_SLICE_MS) != 1)
			return 0;
		writer_stats(pd->pd_writer, &ws);
		busy = writer_busy(pd->pd_writer) &&
		    ws.ws_busy_tries > ws0.ws_busy_tries;
	}
	if (!pd->pd_store_failed && busy)
		snprintf(pd->pd_store_errmsg, sizeof(pd->pd_store_errmsg),
		    "another connection holds the database: the writer keeps "
		    "what it has until it is free");
	else if (!pd->pd_store_failed)
		snprintf(pd->pd_store_errmsg, sizeof(pd->pd_store_errmsg),
		    "the writer did not commit within %d ms", RECORD_OWN_MS);
	pd->pd_store_failed = 1;
	return -1;
}

/* (1): a trial's end, as the store takes it. */
static int
record_finish(struct store *st, const struct core_fx *fx, int64_t trial)
{
	struct store_trial_result	 res;
	const struct core_trial_result	*cr = fx->fx_result;

	if (cr != NULL) {
		memset(&res, 0, sizeof(res));
		res.tr_n_force = cr->cr_n_force;
		res.tr_n_disp = cr->cr_n_disp;
		res.tr_peak_force_n = cr->cr_peak_force_n;
		res.tr_work_mj = cr->cr_work_mj;
		res.tr_x53_peak_mm = cr->cr_x53_peak_mm;
		res.tr_x53_relax_mm = cr->cr_x53_relax_mm;
		res.tr_x53_plateau_mm = cr->cr_x53_plateau_mm;
		res.tr_cut_start_ns = cr->cr_cut_start_ns;
		res.tr_relax_start_ns = cr->cr_relax_start_ns;
		res.tr_expected = cr->cr_expected;
		res.tr_complete = cr->cr_complete;
		snprintf(res.tr_gaps, sizeof(res.tr_gaps), "%s", cr->cr_gaps);
		snprintf(res.tr_sha256, sizeof(res.tr_sha256), "%s",
		    cr->cr_sha256);
		snprintf(res.tr_flags, sizeof(res.tr_flags), "%s", cr->cr_flags);
	}
	return store_trial_finish(st, trial, fx->fx_text,
	    fx->fx_reason[0] ? fx->fx_reason : NULL, fx->fx_t_ns,
	    cr != NULL ? &res : NULL);
}

/* (1): one effect on st, on either thread.  @retval 0 / -1 */
static int64_t
record_apply(struct store *st, void *arg)
{
	struct record_call	*a = arg;
	const struct core_fx	*fx = &a->rc_fx;
	const char		*reason = fx->fx_reason[0] ? fx->fx_reason : NULL;
	int64_t			 trial = a->rc_trial;
	int			 n;

	if (a->rc_has_res)
		a->rc_fx.fx_result = &a->rc_res;
	switch (fx->fx_kind) {
	case CORE_FX_TRIAL_START:
		return store_trial_start(st, trial, a->rc_rig, fx->fx_text,
		    fx->fx_t_ns);
	case CORE_FX_TRIAL_TARE:
		return store_trial_tare(st, trial, fx->fx_value);
	case CORE_FX_TRIAL_PHASE:
		return store_trial_phase(st, trial, fx->fx_text, fx->fx_t_ns);
	case CORE_FX_TRIAL_FINISH:
		return record_finish(st, fx, trial);
	case CORE_FX_TRIAL_FAIL_RUNNING:
		return store_trial_mark_running(st, fx->fx_campaign, fx->fx_text,
		    reason) < 0 ? -1 : 0;
	case CORE_FX_EVENT:
		return store_event(st, fx->fx_campaign, trial, fx->fx_t_ns,
		    fx->fx_text, reason);
	case CORE_FX_SAMPLE_INSERT:
		if ((n = store_sample_insert(st, fx->fx_text, a->rc_rig,
		    fx->fx_origin, fx->fx_reason, fx->fx_t_ns)) == 1)
			log_warnx("store: sample %s was recorded already",
			    fx->fx_text);
		return n == -1 ? -1 : 0;
	case CORE_FX_FORCE_ROWS:
		n = store_force_rows(st, trial, fx->fx_src,
		    (const struct store_force_row *)(const void *)fx->fx_rows,
		    fx->fx_nrows);
		if (n >= 0 && (size_t)n != fx->fx_nrows)
			log_warnx("trial %" PRId64 ": %zu force samples were "
			    "recorded already", trial, fx->fx_nrows - (size_t)n);
		return n == -1 ? -1 : 0;
	case CORE_FX_DISP_ROW:
		return store_displacement(st, trial, fx->fx_disp->cd_seq,
		    fx->fx_disp->cd_t_ns, fx->fx_disp->cd_x_mm,
		    fx->fx_disp->cd_y_mm, fx->fx_disp->cd_rx_ns,
		    fx->fx_disp->cd_src);
	case CORE_FX_STATE_ROW:
		return store_segment_state(st, trial, fx->fx_t_ns, fx->fx_pos,
		    fx->fx_vel);
	case CORE_FX_CAMPAIGN_STATUS:
		return store_campaign_status(st, fx->fx_campaign, fx->fx_text,
		    reason);
	case CORE_FX_LATCH_SET:
		return store_latch_set(st, a->rc_has_bound ? a->rc_bound : NULL,
		    fx->fx_campaign, trial, fx->fx_reason);
	case CORE_FX_LATCH_ACK:
		return store_latch_ack(st, a->rc_has_bound ? a->rc_bound : NULL,
		    fx->fx_text);
	default:
		return 0;
	}
}

/* The layouts of a force row must agree for the casts here. */
_Static_assert(sizeof(struct core_force_row) == sizeof(struct store_force_row),
    "core and store force rows differ");

/* (3): sample id goes into the batch being filled now. */
static void
record_pend(struct probed *pd, const char *id)
{
	struct writer_stats	ws;
	int			i, n = 0;

	for (i = 0; i < pd->pd_npend; i++)	/* forget the committed */
		if (writer_wait(pd->pd_writer, pd->pd_pend[i].pp_seq, 0) == 1)
			pd->pd_pend[n++] = pd->pd_pend[i];
	if ((pd->pd_npend = n) == PROBED_NPEND) {
		/* the writer is far behind: let it catch up */
		(void)writer_barrier(pd->pd_writer, RECORD_OWN_MS);
		pd->pd_npend = 0;
	}
	writer_stats(pd->pd_writer, &ws);
	snprintf(pd->pd_pend[pd->pd_npend].pp_id,
	    sizeof(pd->pd_pend[pd->pd_npend].pp_id), "%.64s", id);
	pd->pd_pend[pd->pd_npend++].pp_seq = (int64_t)ws.ws_submitted + 1;
}

int
record_sample_known(struct probed *pd, const char *sample_id)
{
	struct store	*st = pd->pd_store;
	char		 src[16];
	int		 i;

	if (pd->pd_writer != NULL && !pd->pd_dirty) {
		for (i = 0; i < pd->pd_npend; i++)
			if (strcmp(pd->pd_pend[i].pp_id, sample_id) == 0 &&
			    writer_wait(pd->pd_writer, pd->pd_pend[i].pp_seq,
			    0) != -1)
				return 1;
		st = pd->pd_ro_store;
	}
	return store_sample_exists(st, sample_id, src) != 0;
}

int
record_fx(struct probed *pd, const struct core_fx *fx, int64_t trial,
    const char *rig, const char *bound)
{
	struct writer		*w = pd->pd_writer;
	struct record_call	 a;

	if (w != NULL && !pd->pd_dirty) {
		switch (fx->fx_kind) {
		case CORE_FX_FORCE_ROWS:
			return writer_force(w, trial, fx->fx_src,
			    (const struct store_force_row *)(const void *)
			    fx->fx_rows, fx->fx_nrows);
		case CORE_FX_DISP_ROW:
			return writer_displacement(w, trial, fx->fx_disp->cd_seq,
			    fx->fx_disp->cd_t_ns, fx->fx_disp->cd_x_mm,
			    fx->fx_disp->cd_y_mm, fx->fx_disp->cd_rx_ns,
			    fx->fx_disp->cd_src);
		case CORE_FX_STATE_ROW:
			return writer_segment_state(w, trial, fx->fx_t_ns,
			    fx->fx_pos, fx->fx_vel);
		case CORE_FX_EVENT:
			return writer_event(w, fx->fx_campaign, trial,
			    fx->fx_t_ns, fx->fx_text, fx->fx_reason[0] ?
			    fx->fx_reason : NULL);
		default:
			break;
		}
	}
	memset(&a, 0, sizeof(a));
	a.rc_fx = *fx;
	a.rc_trial = trial;
	snprintf(a.rc_rig, sizeof(a.rc_rig), "%s", rig);
	if ((a.rc_has_bound = bound != NULL))
		snprintf(a.rc_bound, sizeof(a.rc_bound), "%s", bound);
	if (w == NULL || pd->pd_dirty)
		return (int)record_apply(pd->pd_store, &a);
	if (fx->fx_result != NULL) {
		a.rc_res = *fx->fx_result;
		a.rc_has_res = 1;
	}
	a.rc_fx.fx_result = NULL;
	a.rc_fx.fx_rows = NULL;
	a.rc_fx.fx_disp = NULL;
	if (fx->fx_kind == CORE_FX_SAMPLE_INSERT)
		record_pend(pd, fx->fx_text);
	return writer_call(w, record_apply, &a, sizeof(a));
}

int
record_event(struct probed *pd, int64_t campaign_id, int64_t trial_id,
    int64_t t_ns, const char *kind, const char *detail)
{
	if (pd->pd_writer == NULL || pd->pd_dirty)
		return store_event(pd->pd_store, campaign_id, trial_id, t_ns,
		    kind, detail);
	return writer_event(pd->pd_writer, campaign_id, trial_id, t_ns, kind,
	    detail);
}

int
record_submit(struct probed *pd, int commit)
{
	char	msg[WRITER_ERR_LEN];
	int	n;

	if (pd->pd_writer == NULL)
		return 0;
	(void)writer_submit(pd->pd_writer, commit);
	if ((n = writer_error(pd->pd_writer, msg)) == 0)
		return 0;
	log_warnx("store: %d write(s) failed: %s", n, msg);
	if (!pd->pd_store_failed)
		snprintf(pd->pd_store_errmsg, sizeof(pd->pd_store_errmsg),
		    "%.120s", msg);
	pd->pd_store_failed = 1;
	return n;
}

void
record_settle(struct probed *pd)
{
	char	msg[WRITER_ERR_LEN];

	if (pd->pd_writer == NULL || pd->pd_dirty)
		return;
	/* (5): kept behind a lock, they do not fail: no wait for them. */
	(void)writer_barrier(pd->pd_writer, writer_busy(pd->pd_writer) ? 0 :
	    RECORD_OWN_MS);
	(void)writer_error(pd->pd_writer, msg);
}
