/*
 * store.h -- the daemon's record: campaigns, samples, trials, the force and
 * displacement series, segment states and events, in one SQLite file (WAL).
 * The schema is part of the user interface; storage/README.md documents it.
 *
 * All SQL of the project lives in storage/.  One struct store is one
 * connection and is used by one thread; readers (HTTP) open their own with
 * store_open_readonly().  Units: ns, mm, mm/s, N, mJ, s.
 */
#ifndef STORE_H
#define STORE_H

#include <stddef.h>
#include <stdint.h>

#define STORE_SCHEMA_VERSION	7
#define STORE_ERR_LEN		1024
#define STORE_NGRID		30	/* PIV points, [axial 1..5] x [row 1..6] */

struct store;

/* What a finished trial's analysis found (NAN where none). */
struct store_trial_result {
	int64_t	tr_n_force;		/* force samples recorded */
	int64_t	tr_n_disp;		/* displacement fields recorded */
	double	tr_peak_force_n;
	double	tr_work_mj;
	double	tr_x53_peak_mm;
	double	tr_x53_relax_mm;
	double	tr_x53_plateau_mm;
	int64_t	tr_cut_start_ns;	/* deformation -> cutting */
	int64_t	tr_relax_start_ns;	/* cutting -> relaxation */
	/* completeness and integrity (all optional: 0 / "" = not computed) */
	int64_t	tr_expected;		/* force samples the trial's time span holds */
	int	tr_complete;		/* 1: every expected sample recorded */
	char	tr_gaps[512];		/* JSON list of missing seq ranges */
	char	tr_sha256[65];		/* hex SHA-256 over the recorded data */
	char	tr_flags[160];		/* comma list: nan_force, seq_gap, ... */
};

/* A trial as scheduled in a campaign. */
struct store_trial {
	int64_t	st_id;
	int64_t	st_campaign_id;
	int	st_seq;			/* position in the campaign, from 0 */
	int	st_method_idx;		/* index into the campaign's methods */
	char	st_method[16];		/* "direct" | "reciprocal" */
	double	st_speed_mm_s;
	double	st_stroke_mm;		/* 0 for direct */
	double	st_depth_mm;
	double	st_hold_s;
	char	st_status[16];
};

/*
 * Open (creating if need be) the database at path for writing: WAL mode,
 * foreign keys on, the schema created or migrated to STORE_SCHEMA_VERSION,
 * every statement prepared.
 *
 * @param[out] out   the store; NULL on failure
 * @param[in]  path  the file
 * @param[out] err   a one-line reason naming the file, on failure
 * @retval 0 open
 * @retval -1 failed
 */
int	store_open(struct store **out, const char *path,
	    char err[STORE_ERR_LEN]);

/*
 * Open an existing database read-only (for HTTP reads beside the writer).
 * @retval 0 / -1 as store_open()
 */
int	store_open_readonly(struct store **out, const char *path,
	    char err[STORE_ERR_LEN]);

/*
 * What the writer's open found worth saying without failing (the integrity
 * check ran out of time, store.c (4)), for the caller to log.
 * @retval a sentence, or NULL
 */
const char *store_open_note(const struct store *st);

/*
 * Process-wide SQLite settings; call once in main() before any store is
 * opened (no memory statistics: their mutex costs on the hot path).
 */
void	store_library_init(void);

/* Commit what is pending, finalize every statement, close.  NULL is fine. */
void	store_close(struct store *st);

/*
 * Why the last call failed: SQLite's message, "disk full (...)" for a full
 * disk, or what rolled a transaction back (store.c (6)).
 */
const char *store_errmsg(const struct store *st);

/*
 * Transactions: store_begin() opens a BEGIN IMMEDIATE unless one is open;
 * store_commit() writes the force rows store_force_rows() carries, commits,
 * and runs a passive checkpoint after a trial's end (store_trial_finish())
 * or once the WAL holds 2048 pages (the connection never checkpoints on
 * its own).  Every write below must be inside one.
 * @retval 0 / -1 (logged in store_errmsg())
 */
int	store_begin(struct store *st);
int	store_commit(struct store *st);

/*
 * Did the last call fail because another connection holds the database
 * (SQLITE_BUSY or SQLITE_LOCKED once the busy timeout ran out)?  A
 * store_begin() that failed so left nothing open: it can be tried again.
 * @retval 1 busy or locked / 0 any other cause, or no failure
 */
int	store_busy(const struct store *st);

/*
 * Cap this connection's file at its present size plus extra pages (PRAGMA
 * max_page_count): beyond it a write fails as on a full disk (SQLITE_FULL).
 * For the tests of a full disk.  @retval 0 / -1
 */
int	store_limit_pages(struct store *st, int64_t extra);

/* Roll back the open transaction and drop the carried force rows. */
int	store_rollback(struct store *st);

/*
 * A passive checkpoint now (outside a transaction; nothing if inside one):
 * copies what no reader pins from the WAL to the file, never waits.
 * @retval 0 (done, or partly: a reader holds some) / -1 error
 */
int	store_checkpoint(struct store *st);

/*
 * Integrity of the sample tables, which have no foreign keys (schema 5):
 * the number of force, displacement and state rows whose trial does not
 * exist (whole file, a range count per hole in the trial ids), plus, when
 * trial_id > 0, that trial's force and displacement rows naming a source
 * that does not exist.  store_open() refuses a file with any (0 checked).
 * @retval the count (0: sound), or -1 on error
 */
int	store_orphans(struct store *st, int64_t trial_id);

/* --- campaigns ---------------------------------------------------------- */

/*
 * Queue a campaign.
 * @param[in] name      campaign name
 * @param[in] oper      operator (may be NULL)
 * @param[in] spec_json the campaign document, normalised (every default filled)
 * @retval the new campaign id, or -1
 */
int64_t	store_campaign_insert(struct store *st, const char *name,
	    const char *oper, const char *spec_json);

/*
 * Set a campaign's status (queued, running, paused, completed, failed,
 * stopped, aborted) and, for an ending status, its reason and end time.
 * A NULL reason keeps the one it has, except that a paused campaign
 * running again without one has none (why it paused is over; the events
 * keep it).
 * @retval 0 / -1
 */
int	store_campaign_status(struct store *st, int64_t id, const char *status,
	    const char *reason);

/*
 * The campaign to run next for rig_id (NULL: any): the oldest one bound
 * to that rig or to none, running or paused, else the
 * oldest queued.
 *
 * @param[out] id         its id
 * @param[out] spec_json  its document, malloc'ed: the caller frees it
 * @param[out] status     its status, in a buffer of 16
 * @param[out] unbound    1 if it is bound to no rig and no parent (NULL ok)
 * @retval 1 found
 * @retval 0 none unfinished
 * @retval -1 error
 */
int	store_campaign_next(struct store *st, const char *rig_id, int64_t *id,
	    char **spec_json, char status[16], int *unbound);

/*
 * A lab's campaign split over its rigs (schema 7): queue parent's share
 * for one rig as a child campaign.  @retval its id, or -1
 */
int64_t	store_campaign_child(struct store *st, int64_t parent,
	    const char *rig_id, const char *name, const char *operator_,
	    const char *spec_json);

/*
 * Bind a campaign bound to no rig to rig_id (a lab runs it whole on that
 * rig: no other rig loads it).  @retval 0 / -1
 */
int	store_campaign_bind(struct store *st, int64_t id, const char *rig_id);

/* The campaign's parent (0: none).  @retval the id, or -1 */
int64_t	store_campaign_parent(struct store *st, int64_t id);

/* How a split campaign's children stand. */
struct store_children {
	int	sc_n;		/* children */
	int	sc_completed;
	int	sc_live;	/* queued, running or paused */
	int	sc_aborted;
	int	sc_stopped;	/* by an operator */
	int	sc_handed;	/* stopped: the rest handed to other rigs */
};

/* @retval 0 / -1 */
int	store_campaign_children(struct store *st, int64_t parent,
	    struct store_children *out);

/*
 * Split campaigns not ended whose children all have: their end was not
 * recorded (a write refused when the last child ended).  Up to max ids.
 * @retval how many, or -1
 */
int	store_campaign_unsettled(struct store *st, int64_t *ids, int max);

/*
 * A campaign's status.
 * @retval 1 found (status filled, 16 bytes)
 * @retval 0 no such campaign
 * @retval -1 error
 */
int	store_campaign_get_status(struct store *st, int64_t id, char status[16]);

/*
 * Delete a campaign that is still queued (never one that ran).
 * @retval 1 deleted
 * @retval 0 not found or not queued
 * @retval -1 error
 */
int	store_campaign_delete_queued(struct store *st, int64_t id);

/* --- the audit log -------------------------------------------------------- */

/*
 * Record an operator action: who, what, on which campaign/trial (0: none),
 * the optional note and the result ("accepted", "refused: ...").
 */
int	store_audit(struct store *st, const char *rig_id, const char *actor,
	    const char *action, int64_t campaign_id, int64_t trial_id,
	    const char *note, const char *result);

/* --- safety stops --------------------------------------------------------- */

/*
 * Latch a safety stop: it stays until store_latch_ack(), across restarts.
 * @retval 0 / -1
 */
int	store_latch_set(struct store *st, const char *rig_id,
	    int64_t campaign_id, int64_t trial_id, const char *reason);

/*
 * The safety stop still latched, if any.
 * @param[out] reason  its reason (at least 160 bytes)
 * @retval 1 latched, 0 none, -1 error
 */
int	store_latch_get(struct store *st, const char *rig_id, char *reason,
	    size_t len);

/*
 * Acknowledge every latched stop of rig_id (NULL: of every rig; stops
 * bound to no rig go with any), by actor.  @retval 0 / -1
 */
int	store_latch_ack(struct store *st, const char *rig_id, const char *actor);

/* --- samples ------------------------------------------------------------- */

/*
 * Record a newly loaded sample.  A sample id is never reused: inserting
 * one that exists fails.
 * @param[in] source      "simulator" | "operator"
 * @param[in] properties  JSON text of what the rig reported (may be NULL)
 * @retval 0 recorded
 * @retval 1 the id exists already (the sample was seen before)
 * @retval -1 error
 */
int	store_sample_insert(struct store *st, const char *sample_id,
	    const char *rig_id, const char *source, const char *properties,
	    int64_t loaded_t_ns);

/*
 * Was this sample recorded before?
 * @retval 1 yes (source filled, 16 bytes), 0 no, -1 error
 */
int	store_sample_exists(struct store *st, const char *sample_id,
	    char source[16]);

/* --- trials -------------------------------------------------------------- */

/*
 * Schedule a trial (status pending) in a campaign.
 * @param[in,out] tr  st_campaign_id, st_seq, method fields in; st_id out
 * @retval 0 / -1
 */
int	store_trial_insert(struct store *st, struct store_trial *tr);

/*
 * Mark every trial of the campaign left 'running' (the daemon died in it)
 * as 'interrupted', its sample consumed.
 * @retval the number marked, or -1
 */
int	store_trial_mark_interrupted(struct store *st, int64_t campaign_id);

/*
 * Mark every trial of the campaign left 'running' with status and reason
 * (a trial whose end could not be written, e.g. while the database was
 * locked).  @retval the number marked, or -1
 */
int	store_trial_mark_running(struct store *st, int64_t campaign_id,
	    const char *status, const char *reason);

/* The trial begins on a sample: status running, rig, sample, start time. */
int	store_trial_start(struct store *st, int64_t trial_id,
	    const char *rig_id, const char *sample_id, int64_t t_ns);

/*
 * A phase begins at rig time t_ns: "tare", "insert", "hold", "retract".
 * Also records the phase's time column.
 */
int	store_trial_phase(struct store *st, int64_t trial_id,
	    const char *phase, int64_t t_ns);

/* The tare baseline (N), measured before contact. */
int	store_trial_tare(struct store *st, int64_t trial_id, double tare_n);

/*
 * The trial ends: status (completed, faulted, aborted, interrupted), the
 * reason (may be NULL), the end time, and the analysis (may be NULL).
 */
int	store_trial_finish(struct store *st, int64_t trial_id,
	    const char *status, const char *reason, int64_t t_end_ns,
	    const struct store_trial_result *res);

/* --- the recorded series ------------------------------------------------- */

/*
 * The id of a data source (a rig and one of its DDS writers), created on
 * first use.
 * @param[in] writer  the writer's GUID as text
 * @retval the id (> 0), or -1
 */
int64_t	store_source(struct store *st, const char *rig_id, const char *writer);

/*
 * One force sample: the raw sensor reading (N) at rig time t_ns, the
 * daemon's receive time rx_ns (wall clock, ns since the epoch) and the
 * source it came from.
 * @retval 0 queued in the transaction
 * @retval 1 a sample with this seq is recorded already (a duplicate)
 * @retval -1 error
 */
int	store_force(struct store *st, int64_t trial_id, uint64_t seq,
	    int64_t t_ns, double force_n, int64_t rx_ns, int64_t source_id);

/* A force row for store_force_rows(). */
struct store_force_row {
	uint64_t	fr_seq;
	int64_t		fr_t_ns;
	double		fr_force_n;
	int64_t		fr_rx_ns;
};

/*
 * n force rows of one trial and source (the recording hot path).  Every
 * row goes through 256-row INSERTs: a remainder below 256 is carried to
 * the next call, and written at the latest by store_commit() (or a call
 * for another trial or source, or store_force_flush()), in power-of-two
 * INSERTs.  Rows whose seq is recorded already are skipped.
 * @retval n less the duplicates found by the INSERTs this call ran (a
 *	   carried row's duplicate shows in store_force_duplicates()), or -1
 */
int	store_force_rows(struct store *st, int64_t trial_id, int64_t source_id,
	    const struct store_force_row *rows, size_t n);

/* Write the carried force rows now (inside the transaction).  @retval 0/-1 */
int	store_force_flush(struct store *st);

/* Force rows skipped as duplicates since the last call (then reset). */
int64_t	store_force_duplicates(struct store *st);

/*
 * One displacement field: x_mm and y_mm [axial 0..4][row 0..5],
 * row-major, with its receive time and source as store_force().
 */
int	store_displacement(struct store *st, int64_t trial_id, uint64_t seq,
	    int64_t t_ns, const double x_mm[STORE_NGRID],
	    const double y_mm[STORE_NGRID], int64_t rx_ns, int64_t source_id);

/* One segment state: positions (mm) and velocities (mm/s) of segments 0..3. */
int	store_segment_state(struct store *st, int64_t trial_id, int64_t t_ns,
	    const double pos_mm[4], const double vel_mm_s[4]);

/*
 * An event: a state change, a fault, an operator action.
 * @param[in] campaign_id  0 for none
 * @param[in] trial_id     0 for none
 * @param[in] t_ns         rig time, or -1 if none applies
 * @param[in] kind         short word ("trial_start", "phase", "fault", ...)
 * @param[in] detail       free text or JSON (may be NULL)
 */
int	store_event(struct store *st, int64_t campaign_id, int64_t trial_id,
	    int64_t t_ns, const char *kind, const char *detail);

/* --- reading back -------------------------------------------------------- */

/*
 * A trial's recorded series, for analysis: force (tare subtracted), probe
 * advance (the mean segment position) and X at [5,3].  Arrays are malloc'ed
 * and owned by the caller (store_series_free()).
 */
struct store_series {
	int64_t	*ss_force_t_ns;
	double	*ss_force_n;
	size_t	 ss_nforce;
	int64_t	*ss_probe_t_ns;
	double	*ss_probe_mm;
	size_t	 ss_nprobe;
	int64_t	*ss_disp_t_ns;
	double	*ss_x53_mm;
	size_t	 ss_ndisp;
	int64_t	 ss_insert_ns, ss_hold_ns, ss_retract_ns;
};
int	store_series_load(struct store *st, int64_t trial_id,
	    struct store_series *ss);
void	store_series_free(struct store_series *ss);

/*
 * Per-method results of a campaign's completed trials, for the summary:
 * calls fn once per completed trial, in seq order.
 */
struct store_trial_row {
	int64_t		 id;
	int		 method_idx;
	const char	*method;
	double		 speed_mm_s;
	double		 stroke_mm;
	double		 peak_force_n, work_mj;
	double		 x53_peak_mm, x53_relax_mm, x53_plateau_mm;
	double		 depth_mm, hold_s;
};
int	store_trial_results(struct store *st, int64_t campaign_id,
	    void (*fn)(const struct store_trial_row *, void *), void *arg);

/*
 * Every trial row of a campaign, in seq order: cb(arg, id, seq,
 * method_idx, status) for each; a cb returning -1 stops the walk.
 * @retval the number of rows, or -1
 */
int	store_trial_list(struct store *st, int64_t campaign_id,
	    int (*cb)(void *arg, int64_t id, int seq, int method_idx,
	    const char *status), void *arg);

/* The number of queued campaigns, or -1. */
int	store_campaign_queued(struct store *st);

#endif /* STORE_H */
