/*
 * store.c -- the SQLite layer: open and migrate the database, prepare every
 * statement once, and write and read the experiment's record.
 *
 * Owns struct store (one connection, one thread).  Design notes:
 * (1) Every statement is a row of store_sql[], prepared at open, reset
 *     before each use, finalized at close.
 * (2) Writes happen inside BEGIN IMMEDIATE ... COMMIT that the caller
 *     batches (the daemon commits once per rig time window), so a sample
 *     acknowledged as committed survives a crash of the daemon (WAL).
 * (3) synchronous=NORMAL in WAL mode: a commit is durable against a crash of
 *     the process; only a power loss can take back the last commits.
 * (4) Force rows go in STORE_FORCE_CHUNK-row INSERTs, whatever the caller's
 *     batches: store_force_rows() keeps the remainder (fewer than a chunk)
 *     in st->fbuf and carries it to the next call; store_commit() (and a
 *     change of trial or source, and any read of the series) writes what
 *     is left in power-of-two INSERTs.  Rows are written in the order
 *     given, so recording order (= seq order) is kept.
 * (5) No foreign keys on the sample tables (schema 5): store_orphans()
 *     checks instead.  No automatic checkpoints: store_commit() runs a
 *     passive one after a trial's end and whenever the WAL passes
 *     STORE_CKPT_FRAMES pages, on whichever thread commits (the writer's,
 *     storage/writer.h, when there is one).
 * (6) At open the writer runs PRAGMA quick_check, bounded by
 *     STORE_CHECK_S of wall time (a progress handler interrupts it; the
 *     file is then used unchecked and store_open_note() says so): a
 *     corrupt file is refused before anything reads or writes it.
 * (7) Migrations run with foreign keys off (a table rebuild drops and
 *     renames tables, schema.sql.h 6) and PRAGMA foreign_key_check must
 *     come back empty before they commit; foreign keys are on after.
 * (8) Errors keep SQLite's words, with a full disk called "disk full";
 *     a failed COMMIT is rolled back only if SQLite has not done so
 *     itself, so the message is the cause and not "cannot rollback".
 * (9) A trial's end says what the store holds of it: store_trial_finish()
 *     counts its force and displacement rows, and if the recorder counted
 *     more (a write that failed was rolled back), n_force is the store's
 *     count, the trial is not complete, its flags add rows_lost, and it
 *     has no digest (the digest covers rows that are not there).  The
 *     count walks the primary key: some 10 ms for a 300,000-row trial.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <sqlite3.h>

#include "schema.sql.h"
#include "store.h"

enum store_stmt {
	SQL_BEGIN,
	SQL_COMMIT,
	SQL_CAMPAIGN_INSERT,
	SQL_CAMPAIGN_STATUS,
	SQL_CAMPAIGN_STARTED,
	SQL_CAMPAIGN_NEXT,
	SQL_CAMPAIGN_GET_STATUS,
	SQL_CAMPAIGN_DELETE,
	SQL_AUDIT,
	SQL_LATCH_SET,
	SQL_LATCH_GET,
	SQL_LATCH_ACK,
	SQL_SAMPLE_INSERT,
	SQL_SAMPLE_EXISTS,
	SQL_TRIAL_INSERT,
	SQL_TRIAL_INTERRUPT,
	SQL_TRIAL_MARK_RUNNING,
	SQL_TRIAL_START,
	SQL_TRIAL_PHASE,
	SQL_TRIAL_TARE,
	SQL_TRIAL_FINISH,
	SQL_TRIAL_ROWS,
	SQL_SOURCE_INSERT,
	SQL_SOURCE_GET,
	SQL_FORCE,
	SQL_DISP,
	SQL_STATE,
	SQL_EVENT,
	SQL_SERIES_TIMES,
	SQL_SERIES_FORCE,
	SQL_SERIES_PROBE,
	SQL_SERIES_X53,
	SQL_TRIAL_RESULTS,
	SQL_TRIAL_LIST,
	SQL_CAMPAIGN_QUEUED,
	SQL_ORPHANS,
	SQL_CAMPAIGN_CHILD,
	SQL_CAMPAIGN_PARENT,
	SQL_CAMPAIGN_CHILDREN,
	SQL_CAMPAIGN_UNSETTLED,
	SQL_CAMPAIGN_BIND,
	SQL_N
};

#define GRID_NAMES(p) \
	p "_1_1," p "_1_2," p "_1_3," p "_1_4," p "_1_5," p "_1_6," \
	p "_2_1," p "_2_2," p "_2_3," p "_2_4," p "_2_5," p "_2_6," \
	p "_3_1," p "_3_2," p "_3_3," p "_3_4," p "_3_5," p "_3_6," \
	p "_4_1," p "_4_2," p "_4_3," p "_4_4," p "_4_5," p "_4_6," \
	p "_5_1," p "_5_2," p "_5_3," p "_5_4," p "_5_5," p "_5_6"
#define Q10 "?,?,?,?,?,?,?,?,?,?"
#define STORE_FORCE_CHUNK	256	/* rows per multi-row INSERT (measured) */
#define STORE_FORCE_NSTMT	9	/* chunk, chunk / 2, ... 1 */
#define STORE_PAGE_SIZE		16384	/* for new files (tests/bench) */
#define STORE_CKPT_FRAMES	2048	/* checkpoint beyond this WAL size (32 MiB) */

static const char *const store_sql[SQL_N] = {
	[SQL_BEGIN] = "BEGIN IMMEDIATE",
	[SQL_COMMIT] = "COMMIT",
	[SQL_CAMPAIGN_INSERT] =
	    "INSERT INTO campaigns (name, operator, spec) VALUES (?1, ?2, ?3)",
	[SQL_CAMPAIGN_STATUS] =
	    "UPDATE campaigns SET status = ?2, reason = CASE WHEN ?3 IS NOT NULL"
	    " THEN ?3 WHEN ?2 = 'running' AND status = 'paused' THEN NULL"
	    " ELSE reason END,"
	    " ended_at = CASE WHEN ?2 IN ('completed','failed','stopped',"
	    "'aborted') THEN " NOW " ELSE ended_at END WHERE id = ?1",
	[SQL_CAMPAIGN_STARTED] =
	    "UPDATE campaigns SET started_at = coalesce(started_at, " NOW ")"
	    " WHERE id = ?1",
	[SQL_CAMPAIGN_NEXT] =
	    "SELECT id, spec, status, rig_id IS NULL AND parent_id IS NULL"
	    " FROM campaigns c WHERE status IN ('running','paused','queued')"
	    " AND (?1 IS NULL OR rig_id IS NULL OR rig_id = ?1)"
	    " AND NOT EXISTS (SELECT 1 FROM campaigns k WHERE k.parent_id = c.id)"
	    " ORDER BY status = 'queued', id LIMIT 1",
	[SQL_CAMPAIGN_CHILD] =
	    "INSERT INTO campaigns (name, operator, spec, parent_id, rig_id)"
	    " VALUES (?1, ?2, ?3, ?4, ?5)",
	[SQL_CAMPAIGN_BIND] =
	    "UPDATE campaigns SET rig_id = ?2 WHERE id = ?1 AND rig_id IS NULL",
	[SQL_CAMPAIGN_PARENT] =
	    "SELECT coalesce(parent_id, 0) FROM campaigns WHERE id = ?1",
	[SQL_CAMPAIGN_CHILDREN] =
	    "SELECT count(*), total(status = 'completed'),"
	    " total(status IN ('queued','running','paused')),"
	    " total(status = 'aborted'),"
	    " total(status = 'stopped' AND reason NOT LIKE '%handed over%'),"
	    " total(status = 'stopped' AND reason LIKE '%handed over%')"
	    " FROM campaigns WHERE parent_id = ?1",
	[SQL_CAMPAIGN_UNSETTLED] =
	    "SELECT p.id FROM campaigns p WHERE p.status IN ('queued','running',"
	    "'paused') AND EXISTS (SELECT 1 FROM campaigns c WHERE c.parent_id ="
	    " p.id) AND NOT EXISTS (SELECT 1 FROM campaigns c WHERE c.parent_id"
	    " = p.id AND c.status IN ('queued','running','paused'))"
	    " ORDER BY p.id LIMIT ?1",
	[SQL_CAMPAIGN_GET_STATUS] = "SELECT status FROM campaigns WHERE id = ?1",
	[SQL_CAMPAIGN_DELETE] =
	    "DELETE FROM campaigns WHERE id = ?1 AND status = 'queued'",
	[SQL_AUDIT] =
	    "INSERT INTO audit (actor, action, campaign_id, trial_id, note,"
	    " result, rig_id) VALUES (?1, ?2, nullif(?3, 0), nullif(?4, 0), ?5,"
	    " ?6, nullif(?7, ''))",
	[SQL_LATCH_SET] =
	    "INSERT INTO safety_stops (campaign_id, trial_id, reason, rig_id)"
	    " VALUES (nullif(?1, 0), nullif(?2, 0), ?3, nullif(?4, ''))",
	[SQL_LATCH_GET] =
	    "SELECT reason FROM safety_stops WHERE acked_at IS NULL"
	    " AND (rig_id IS NULL OR ?1 IS NULL OR rig_id = ?1)"
	    " ORDER BY id DESC LIMIT 1",
	[SQL_LATCH_ACK] =
	    "UPDATE safety_stops SET acked_at = " NOW ", acked_by = ?1"
	    " WHERE acked_at IS NULL"
	    " AND (rig_id IS NULL OR ?2 IS NULL OR rig_id = ?2)",
	[SQL_SAMPLE_INSERT] =
	    "INSERT INTO samples (id, rig_id, source, properties, loaded_t_ns)"
	    " VALUES (?1, ?2, ?3, ?4, ?5) ON CONFLICT (id) DO NOTHING",
	[SQL_SAMPLE_EXISTS] = "SELECT source FROM samples WHERE id = ?1",
	[SQL_TRIAL_INSERT] =
	    "INSERT INTO trials (campaign_id, seq, method_idx, method,"
	    " speed_mm_s, stroke_mm, depth_mm, hold_s)"
	    " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
	[SQL_TRIAL_INTERRUPT] =
	    "UPDATE trials SET status = 'interrupted', ended_at = " NOW ","
	    " reason = 'the daemon stopped during the trial' WHERE"
	    " campaign_id = ?1 AND status = 'running'",
	[SQL_TRIAL_MARK_RUNNING] =
	    "UPDATE trials SET status = ?2, ended_at = " NOW ", reason = ?3,"
	    " phase = 'done' WHERE campaign_id = ?1 AND status = 'running'",
	[SQL_TRIAL_START] =
	    "UPDATE trials SET status = 'running', rig_id = ?2, sample_id = ?3,"
	    " t_start_ns = ?4, phase = 'tare', started_at = " NOW
	    " WHERE id = ?1",
	[SQL_TRIAL_PHASE] =
	    "UPDATE trials SET phase = ?2,"
	    " t_insert_ns = CASE ?2 WHEN 'insert' THEN ?3 ELSE t_insert_ns END,"
	    " t_hold_ns = CASE ?2 WHEN 'hold' THEN ?3 ELSE t_hold_ns END,"
	    " t_retract_ns = CASE ?2 WHEN 'retract' THEN ?3 ELSE t_retract_ns"
	    " END WHERE id = ?1",
	[SQL_TRIAL_TARE] = "UPDATE trials SET tare_n = ?2 WHERE id = ?1",
	[SQL_TRIAL_FINISH] =
	    "UPDATE trials SET status = ?2, reason = ?3, t_end_ns = ?4,"
	    " phase = 'done', ended_at = " NOW ", n_force = ?5,"
	    " peak_force_n = ?6, work_mj = ?7, x53_peak_mm = ?8,"
	    " x53_relax_mm = ?9, x53_plateau_mm = ?10, t_cut_ns = ?11,"
	    " t_relax_ns = ?12, expected_samples = ?13, complete = ?14,"
	    " gaps = ?15, sha256 = ?16, flags = ?17 WHERE id = ?1",
	[SQL_TRIAL_ROWS] =
	    "SELECT (SELECT count(*) FROM force_samples WHERE trial_id = ?1),"
	    " (SELECT count(*) FROM displacement_fields WHERE trial_id = ?1)",
	[SQL_SOURCE_INSERT] =
	    "INSERT INTO sources (rig_id, writer) VALUES (?1, ?2)"
	    " ON CONFLICT (rig_id, writer) DO NOTHING",
	[SQL_SOURCE_GET] =
	    "SELECT id FROM sources WHERE rig_id = ?1 AND writer = ?2",
	[SQL_FORCE] =
	    "INSERT INTO force_samples (trial_id, seq, t_ns, force_n, rx_ns,"
	    " source_id) VALUES (?1, ?2, ?3, ?4, ?5, ?6)"
	    " ON CONFLICT (trial_id, seq) DO NOTHING",
	[SQL_DISP] =
	    "INSERT INTO displacement_fields (trial_id, seq, t_ns, rx_ns,"
	    " source_id, " GRID_NAMES("x") "," GRID_NAMES("y") ") VALUES"
	    " (?,?,?,?,?," Q10 "," Q10 "," Q10 "," Q10 "," Q10 "," Q10 ")"
	    " ON CONFLICT (trial_id, seq) DO NOTHING",
	[SQL_STATE] =
	    "INSERT INTO segment_states (trial_id, t_ns, pos_0_mm, pos_1_mm,"
	    " pos_2_mm, pos_3_mm, vel_0_mm_s, vel_1_mm_s, vel_2_mm_s,"
	    " vel_3_mm_s) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)",
	[SQL_EVENT] =
	    "INSERT INTO events (t_ns, campaign_id, trial_id, kind, detail)"
	    " VALUES (?1, nullif(?2, 0), nullif(?3, 0), ?4, ?5)",
	[SQL_SERIES_TIMES] =
	    "SELECT coalesce(t_insert_ns, -1), coalesce(t_hold_ns, -1),"
	    " coalesce(t_retract_ns, -1), coalesce(tare_n, 0),"
	    " (SELECT count(*) FROM force_samples WHERE trial_id = ?1),"
	    " (SELECT count(*) FROM segment_states WHERE trial_id = ?1),"
	    " (SELECT count(*) FROM displacement_fields WHERE trial_id = ?1)"
	    " FROM trials WHERE id = ?1",
	[SQL_SERIES_FORCE] =
	    "SELECT t_ns, force_n FROM force_samples WHERE trial_id = ?1"
	    " ORDER BY seq",
	[SQL_SERIES_PROBE] =
	    "SELECT t_ns, (pos_0_mm + pos_1_mm + pos_2_mm + pos_3_mm) / 4"
	    " FROM segment_states WHERE trial_id = ?1 ORDER BY t_ns, rowid",
	[SQL_SERIES_X53] =
	    "SELECT t_ns, x_5_3 FROM displacement_fields WHERE trial_id = ?1"
	    " ORDER BY seq",
	/*
	 * Sample rows whose trial does not exist, in the whole file: the
	 * ranges of ids between trials (few: ids are only skipped by a
	 * deleted queued campaign), each one primary-key range count.  With
	 * ?1 > 0, also that trial's rows naming a source that does not exist
	 * (one pass over its rows).  See (5).
	 */
	[SQL_ORPHANS] =
	    "WITH gaps (lo, hi) AS ("
	    "  SELECT -9223372036854775807 - 1, coalesce(min(id) - 1,"
	    "   9223372036854775807) FROM trials"
	    "  UNION ALL SELECT prev + 1, id - 1 FROM (SELECT id, lag(id) OVER"
	    "   (ORDER BY id) AS prev FROM trials) WHERE id > prev + 1"
	    "  UNION ALL SELECT max(id) + 1, 9223372036854775807 FROM trials"
	    "   HAVING max(id) IS NOT NULL AND max(id) < 9223372036854775807)"
	    "SELECT (SELECT count(*) FROM gaps g CROSS JOIN force_samples f"
	    "   WHERE f.trial_id BETWEEN g.lo AND g.hi)"
	    " + (SELECT count(*) FROM gaps g CROSS JOIN displacement_fields d"
	    "   WHERE d.trial_id BETWEEN g.lo AND g.hi)"
	    " + (SELECT count(*) FROM gaps g CROSS JOIN segment_states s"
	    "   WHERE s.trial_id BETWEEN g.lo AND g.hi)"
	    " + (SELECT count(*) FROM force_samples f WHERE ?1 > 0 AND"
	    "   f.trial_id = ?1 AND f.source_id IS NOT NULL AND NOT EXISTS"
	    "   (SELECT 1 FROM sources s WHERE s.id = f.source_id))"
	    " + (SELECT count(*) FROM displacement_fields d WHERE ?1 > 0 AND"
	    "   d.trial_id = ?1 AND d.source_id IS NOT NULL AND NOT EXISTS"
	    "   (SELECT 1 FROM sources s WHERE s.id = d.source_id))",
	[SQL_TRIAL_RESULTS] =
	    "SELECT id, method_idx, method, speed_mm_s, coalesce(stroke_mm, 0),"
	    " peak_force_n, work_mj, x53_peak_mm, x53_relax_mm, x53_plateau_mm,"
	    " depth_mm, hold_s"
	    " FROM trials WHERE (campaign_id = ?1 OR campaign_id IN (SELECT k.id"
	    " FROM campaigns k WHERE k.parent_id = ?1)) AND status = 'completed'"
	    " ORDER BY campaign_id, seq",
	[SQL_TRIAL_LIST] =
	    "SELECT id, seq, method_idx, status FROM trials"
	    " WHERE campaign_id = ?1 ORDER BY seq",
	[SQL_CAMPAIGN_QUEUED] =
	    "SELECT count(*) FROM campaigns WHERE status = 'queued'"
};

#define STORE_CHECK_S	20	/* (6): quick_check's wall-time bound */

struct store {
	sqlite3		*db;
	sqlite3_stmt	*stmt[SQL_N];
	/* [k]: an INSERT of STORE_FORCE_CHUNK >> k force rows, see (4) */
	sqlite3_stmt	*fstmt[STORE_FORCE_NSTMT];
	struct store_force_row fbuf[STORE_FORCE_CHUNK];
	size_t		 fn;		/* rows in fbuf */
	int64_t		 f_trial, f_src;	/* whose rows fbuf holds */
	int64_t		 f_dups;	/* rows skipped as duplicates */
	int		 wal_frames;	/* WAL size after the last commit */
	int		 ckpt_due;	/* a trial ended: checkpoint */
	int		 in_tx;
	int		 readonly;
	char		 path[256];
	char		 lasterr[256];	/* (6): "" or the cause of the last failure */
	char		 note[160];	/* store_open_note() */
	struct timespec	 check_until;	/* (4) */
};

/* (6): SQLite's words for the last error, a full disk named as such. */
static void
store_note_err(struct store *st)
{
	int	code = sqlite3_extended_errcode(st->db) & 0xff;

	if (code == SQLITE_FULL)
		snprintf(st->lasterr, sizeof(st->lasterr), "disk full (%s)",
		    sqlite3_errmsg(st->db));
	else
		snprintf(st->lasterr, sizeof(st->lasterr), "%s",
		    sqlite3_errmsg(st->db));
}

static int
store_fail(struct store *st, char *err, const char *what)
{
	int	code = st->db != NULL ? sqlite3_extended_errcode(st->db) & 0xff :
		    SQLITE_NOMEM;

	if (err == NULL)
		return -1;
	if (code == SQLITE_CORRUPT || code == SQLITE_NOTADB)
		snprintf(err, STORE_ERR_LEN, "store: %s: %s: %s: the file is "
		    "corrupt or not a probed database; restore it from a "
		    "backup or move it away", st->path, what,
		    sqlite3_errmsg(st->db));
	else if (code == SQLITE_CANTOPEN)
		snprintf(err, STORE_ERR_LEN, "store: %s: %s: %s (does its "
		    "directory exist?)", st->path, what, sqlite3_errmsg(st->db));
	else
		snprintf(err, STORE_ERR_LEN, "store: %s: %s: %s", st->path, what,
		    st->db != NULL ? (code == SQLITE_FULL ? "disk full" :
		    sqlite3_errmsg(st->db)) : "out of memory");
	return -1;
}

/* (4): the progress handler; non-zero interrupts quick_check. */
static int
store_check_progress(void *arg)
{
	const struct store	*st = arg;
	struct timespec		 now;

	clock_gettime(CLOCK_MONOTONIC, &now);
	return now.tv_sec > st->check_until.tv_sec ||
	    (now.tv_sec == st->check_until.tv_sec &&
	    now.tv_nsec >= st->check_until.tv_nsec);
}

/* (4): refuse a corrupt file.  @retval 0 ok or unchecked (note set), -1 */
static int
store_quick_check(struct store *st, char *err)
{
	sqlite3_stmt	*s = NULL;
	const char	*t;
	int		 rc;

	clock_gettime(CLOCK_MONOTONIC, &st->check_until);
	st->check_until.tv_sec += STORE_CHECK_S;
	sqlite3_progress_handler(st->db, 10000, store_check_progress, st);
	if ((rc = sqlite3_prepare_v2(st->db, "PRAGMA quick_check(1)", -1, &s,
	    NULL)) == SQLITE_OK)
		rc = sqlite3_step(s);
	if (rc == SQLITE_ROW) {
		t = (const char *)sqlite3_column_text(s, 0);
		if (t == NULL || strcmp(t, "ok") != 0) {
			char	*nl;

			snprintf(err, STORE_ERR_LEN, "store: %s: the file is "
			    "corrupt (PRAGMA quick_check: %.300s); restore it "
			    "from a backup or move it away", st->path,
			    t != NULL ? t : "?");
			while ((nl = strchr(err, '\n')) != NULL)
				*nl = ' ';	/* one line */
			rc = -1;
		} else
			rc = 0;
	} else if ((sqlite3_extended_errcode(st->db) & 0xff) ==
	    SQLITE_INTERRUPT) {
		snprintf(st->note, sizeof(st->note), "the integrity check "
		    "(quick_check) did not finish in %d s: the file is used "
		    "unchecked", STORE_CHECK_S);
		rc = 0;
	} else
		rc = store_fail(st, err, "check the file");
	sqlite3_finalize(s);
	sqlite3_progress_handler(st->db, 0, NULL, NULL);
	return rc;
}

/* Reset a statement for reuse and clear its bindings. */
static sqlite3_stmt *
store_stmt(struct store *st, enum store_stmt id)
{
	sqlite3_stmt	*s = st->stmt[id];

	sqlite3_reset(s);
	sqlite3_clear_bindings(s);
	return s;
}

/* Step a statement that returns no rows. */
static int
store_exec_stmt(sqlite3_stmt *s)
{
	int	rc = sqlite3_step(s);

	sqlite3_reset(s);
	return rc == SQLITE_DONE ? 0 : -1;
}

static void
store_bind_text(sqlite3_stmt *s, int i, const char *v)
{
	if (v == NULL)
		sqlite3_bind_null(s, i);
	else
		sqlite3_bind_text(s, i, v, -1, SQLITE_TRANSIENT);
}

static void
store_bind_real(sqlite3_stmt *s, int i, double v)
{
	if (isnan(v))
		sqlite3_bind_null(s, i);
	else
		sqlite3_bind_double(s, i, v);
}

static int
store_migrate(struct store *st, char *err)
{
	sqlite3_stmt	*s = NULL;
	int		 version, n, i;
	char		 sql[64];

	n = (int)(sizeof(schema_migrations) / sizeof(schema_migrations[0]));
	if (sqlite3_prepare_v2(st->db, "PRAGMA user_version", -1, &s,
	    NULL) != SQLITE_OK || sqlite3_step(s) != SQLITE_ROW) {
		sqlite3_finalize(s);
		return store_fail(st, err, "read schema version");
	}
	version = sqlite3_column_int(s, 0);
	sqlite3_finalize(s);
	if (version > n) {
		snprintf(err, STORE_ERR_LEN, "store: %s: schema version %d is "
		    "newer than this probed (%d)", st->path, version, n);
		return -1;
	}
	if (version == n)
		return 0;
	if (st->readonly) {
		snprintf(err, STORE_ERR_LEN, "store: %s: schema version %d, "
		    "expected %d", st->path, version, n);
		return -1;
	}
	if (sqlite3_exec(st->db, "BEGIN IMMEDIATE", NULL, NULL, NULL) !=
	    SQLITE_OK)
		return store_fail(st, err, "begin migration");
	for (i = version; i < n; i++) {
		if (sqlite3_exec(st->db, schema_migrations[i], NULL, NULL,
		    NULL) != SQLITE_OK) {
			store_fail(st, err, "migrate schema");
			sqlite3_exec(st->db, "ROLLBACK", NULL, NULL, NULL);
			return -1;
		}
	}
	/* (5) */
	if (sqlite3_prepare_v2(st->db, "PRAGMA foreign_key_check", -1, &s,
	    NULL) != SQLITE_OK || (i = sqlite3_step(s)) != SQLITE_DONE) {
		sqlite3_finalize(s);
		if (i == SQLITE_ROW)
			snprintf(err, STORE_ERR_LEN, "store: %s: migrate schema: "
			    "a foreign key does not hold after the migration",
			    st->path);
		else
			store_fail(st, err, "check foreign keys");
		sqlite3_exec(st->db, "ROLLBACK", NULL, NULL, NULL);
		return -1;
	}
	sqlite3_finalize(s);
	snprintf(sql, sizeof(sql), "PRAGMA user_version = %d", n);
	if (sqlite3_exec(st->db, sql, NULL, NULL, NULL) != SQLITE_OK ||
	    sqlite3_exec(st->db, "COMMIT", NULL, NULL, NULL) != SQLITE_OK) {
		store_fail(st, err, "commit migration");
		sqlite3_exec(st->db, "ROLLBACK", NULL, NULL, NULL);
		return -1;
	}
	return 0;
}

#define STORE_XSTR(x)	#x
#define STORE_STR(x)	STORE_XSTR(x)

/* After every commit: the WAL's size in pages, for store_commit(). */
static int
store_wal_hook(void *arg, sqlite3 *db, const char *name, int frames)
{
	struct store	*st = arg;

	(void)db;
	(void)name;
	st->wal_frames = frames;
	return SQLITE_OK;
}

/*
 * fstmt[k]: INSERT of STORE_FORCE_CHUNK >> k rows; ?1 the trial, ?2 the
 * source, then seq, t_ns, force_n, rx_ns per row (4 binds a row, not 6).
 * OR IGNORE, not ON CONFLICT DO NOTHING: a statement that may abort half
 * way (a NOT NULL the upsert does not cover) keeps a statement journal of
 * every page it changes; this one cannot, so SQLite keeps none (the writer
 * thread's CPU for the default campaign: 1.59-1.62 s against 1.73-2.04 s
 * in three alternating runs each).  The one row OR IGNORE would skip
 * where the upsert aborted, a NaN force (bound as NULL), is refused
 * before, in store_force_exec(): still an error, never a silent gap.
 */
static int
store_prepare_force(struct store *st, int k)
{
	size_t	 rows = (size_t)STORE_FORCE_CHUNK >> k, i, n = 0, cap;
	char	*sql;
	int	 rc;

	cap = 160 + rows * 48;
	if ((sql = malloc(cap)) == NULL)
		return -1;
	n += (size_t)snprintf(sql, cap, "INSERT OR IGNORE INTO force_samples"
	    " (trial_id, seq, t_ns, force_n, rx_ns, source_id) VALUES ");
	for (i = 0; i < rows; i++)
		n += (size_t)snprintf(sql + n, cap - n, "%s(?1,?%zu,?%zu,?%zu,"
		    "?%zu,?2)", i ? "," : "", 3 + 4 * i, 4 + 4 * i, 5 + 4 * i,
		    6 + 4 * i);
	rc = sqlite3_prepare_v3(st->db, sql, -1, SQLITE_PREPARE_PERSISTENT,
	    &st->fstmt[k], NULL);
	free(sql);
	return rc == SQLITE_OK ? 0 : -1;
}

static int
store_open_flags(struct store **out, const char *path, int readonly,
    char err[STORE_ERR_LEN])
{
	struct store	*st = NULL;
	int		 i, rc, flags;

	*out = NULL;
	if ((st = calloc(1, sizeof(*st))) == NULL) {
		snprintf(err, STORE_ERR_LEN, "store: %s: out of memory", path);
		return -1;
	}
	snprintf(st->path, sizeof(st->path), "%s", path);
	st->readonly = readonly;
	flags = readonly ? SQLITE_OPEN_READONLY :
	    SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
	rc = sqlite3_open_v2(path, &st->db, flags | SQLITE_OPEN_NOMUTEX, NULL);
	if (rc != SQLITE_OK) {
		store_fail(st, err, "open");
		goto fail;
	}
	/*
	 * The writer is the main loop, which must never stall while a rig
	 * moves: in WAL mode only another writer can lock it out, and then
	 * it fails fast (and stops the rig) rather than wait.
	 */
	sqlite3_busy_timeout(st->db, readonly ? 2000 : 100);
	sqlite3_extended_result_codes(st->db, 1);
	/*
	 * WAL, durable against a crash of the process; a 16 MiB page cache;
	 * the page size for a new file (it takes effect only before the first
	 * table); no automatic checkpoints, see (5).  Temporary files in
	 * memory: a statement journal (the force INSERT's was one, before it
	 * became OR IGNORE, see store_prepare_force()) or a sort never
	 * becomes a file write; with 16 KiB pages the journals passed
	 * SQLite's 64 KiB spill size, and the default campaign wrote 966 MiB
	 * to a temp file (strace: 167k pwrite calls in all, 47k without).
	 */
	if (!readonly && (sqlite3_exec(st->db, "PRAGMA page_size = "
	    STORE_STR(STORE_PAGE_SIZE) ";", NULL, NULL, NULL) != SQLITE_OK ||
	    sqlite3_exec(st->db, "PRAGMA journal_mode = WAL;"
	    "PRAGMA synchronous = NORMAL; PRAGMA cache_size = -16384;"
	    "PRAGMA wal_autocheckpoint = 0; PRAGMA temp_store = MEMORY;"
	    "PRAGMA journal_size_limit = 67108864;", NULL, NULL, NULL) !=
	    SQLITE_OK)) {
		store_fail(st, err, "set WAL mode");
		goto fail;
	}
	if (!readonly)
		sqlite3_wal_hook(st->db, store_wal_hook, st);
	if (!readonly && store_quick_check(st, err) == -1)
		goto fail;
	/* (7): off for the migrations, on for good after them */
	if (sqlite3_exec(st->db, "PRAGMA foreign_keys = OFF;", NULL, NULL,
	    NULL) != SQLITE_OK) {
		store_fail(st, err, "disable foreign keys");
		goto fail;
	}
	if (store_migrate(st, err) == -1)
		goto fail;
	if (sqlite3_exec(st->db, "PRAGMA foreign_keys = ON;", NULL, NULL,
	    NULL) != SQLITE_OK) {
		store_fail(st, err, "enable foreign keys");
		goto fail;
	}
	for (i = 0; i < SQL_N; i++) {
		if (sqlite3_prepare_v3(st->db, store_sql[i], -1,
		    SQLITE_PREPARE_PERSISTENT, &st->stmt[i], NULL) != SQLITE_OK) {
			store_fail(st, err, store_sql[i]);
			goto fail;
		}
	}
	for (i = 0; i < STORE_FORCE_NSTMT && !readonly; i++) {
		if (store_prepare_force(st, i) == -1) {
			store_fail(st, err, "prepare the force INSERTs");
			goto fail;
		}
	}
	if (!readonly && (i = store_orphans(st, 0)) != 0) {
		if (i < 0)
			store_fail(st, err, "check the sample tables");
		else
			snprintf(err, STORE_ERR_LEN, "store: %s: %d sample rows "
			    "without their trial (storage/README.md shows the "
			    "query that finds them)", path, i);
		goto fail;
	}
	*out = st;
	return 0;
fail:
	store_close(st);
	return -1;
}

void
store_library_init(void)
{
	(void)sqlite3_config(SQLITE_CONFIG_MEMSTATUS, 0);
}

int
store_open(struct store **out, const char *path, char err[STORE_ERR_LEN])
{
	return store_open_flags(out, path, 0, err);
}

int
store_open_readonly(struct store **out, const char *path,
    char err[STORE_ERR_LEN])
{
	return store_open_flags(out, path, 1, err);
}

void
store_close(struct store *st)
{
	int	i;

	if (st == NULL)
		return;
	if (st->in_tx)
		(void)store_commit(st);
	for (i = 0; i < SQL_N; i++)
		sqlite3_finalize(st->stmt[i]);
	for (i = 0; i < STORE_FORCE_NSTMT; i++)
		sqlite3_finalize(st->fstmt[i]);
	if (st->db != NULL)
		sqlite3_close(st->db);
	free(st);
}

const char *
store_errmsg(const struct store *st)
{
	if (st == NULL || st->db == NULL)
		return "no database";
	/* (6) */
	if (st->lasterr[0] != '\0')
		return st->lasterr;
	if ((sqlite3_extended_errcode(st->db) & 0xff) == SQLITE_FULL)
		return "disk full (database or disk is full)";
	return sqlite3_errmsg(st->db);
}

const char *
store_open_note(const struct store *st)
{
	return st != NULL && st->note[0] != '\0' ? st->note : NULL;
}

int
store_begin(struct store *st)
{
	if (st->in_tx)
		return 0;
	if (store_exec_stmt(store_stmt(st, SQL_BEGIN)) == -1) {
		store_note_err(st);
		return -1;
	}
	st->lasterr[0] = '\0';
	st->in_tx = 1;
	return 0;
}

int
store_busy(const struct store *st)
{
	int	code;

	if (st == NULL || st->db == NULL)
		return 0;
	code = sqlite3_extended_errcode(st->db) & 0xff;
	return code == SQLITE_BUSY || code == SQLITE_LOCKED;
}

int
store_commit(struct store *st)
{
	int	rc = 0;

	if (!st->in_tx)
		return 0;
	if (store_force_flush(st) == -1)
		rc = -1;
	st->in_tx = 0;
	if (rc == -1 || sqlite3_get_autocommit(st->db)) {
		/* (8): a failed write (a full disk does) rolled it all back */
		if (st->lasterr[0] == '\0')
			store_note_err(st);
		if (!sqlite3_get_autocommit(st->db))
			sqlite3_exec(st->db, "ROLLBACK", NULL, NULL, NULL);
		st->fn = 0;
		return -1;
	}
	if (store_exec_stmt(store_stmt(st, SQL_COMMIT)) == -1) {
		store_note_err(st);
		/* A failed COMMIT may leave the transaction open: end it. */
		if (!sqlite3_get_autocommit(st->db))
			sqlite3_exec(st->db, "ROLLBACK", NULL, NULL, NULL);
		st->fn = 0;
		return -1;
	}
	if (st->ckpt_due || st->wal_frames >= STORE_CKPT_FRAMES)
		(void)store_checkpoint(st);
	return 0;
}

int
store_limit_pages(struct store *st, int64_t extra)
{
	sqlite3_stmt	*s = NULL;
	int64_t		 pages = -1;
	char		 sql[64];

	if (sqlite3_prepare_v2(st->db, "PRAGMA page_count", -1, &s, NULL) ==
	    SQLITE_OK && sqlite3_step(s) == SQLITE_ROW)
		pages = sqlite3_column_int64(s, 0);
	sqlite3_finalize(s);
	if (pages < 0)
		return -1;
	snprintf(sql, sizeof(sql), "PRAGMA max_page_count = %lld",
	    (long long)(pages + extra));
	return sqlite3_exec(st->db, sql, NULL, NULL, NULL) == SQLITE_OK ? 0 :
	    -1;
}

int
store_rollback(struct store *st)
{
	int	rc = 0;

	st->fn = 0;
	if (!st->in_tx)
		return 0;
	/* SQLite may have rolled back already (SQLITE_FULL, IOERR). */
	if (!sqlite3_get_autocommit(st->db) && sqlite3_exec(st->db,
	    "ROLLBACK", NULL, NULL, NULL) != SQLITE_OK)
		rc = -1;
	st->in_tx = 0;
	return rc;
}

int
store_checkpoint(struct store *st)
{
	int	rc;

	if (st->in_tx)
		return 0;
	st->ckpt_due = 0;
	/* PASSIVE: never waits for a reader; what a reader pins waits. */
	rc = sqlite3_wal_checkpoint_v2(st->db, NULL, SQLITE_CHECKPOINT_PASSIVE,
	    NULL, NULL);
	if (rc == SQLITE_OK)
		st->wal_frames = 0;
	return rc == SQLITE_OK || rc == SQLITE_BUSY ? 0 : -1;
}

int
store_orphans(struct store *st, int64_t trial_id)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_ORPHANS);
	int		 rc, n = -1;

	if (store_force_flush(st) == -1)
		return -1;
	sqlite3_bind_int64(s, 1, trial_id);
	rc = sqlite3_step(s);
	if (rc == SQLITE_ROW)
		n = sqlite3_column_int(s, 0);
	sqlite3_reset(s);
	return n;
}

/* --- campaigns ------------------------------------------------------------ */

int64_t
store_campaign_insert(struct store *st, const char *name, const char *oper,
    const char *spec_json)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_CAMPAIGN_INSERT);

	store_bind_text(s, 1, name);
	store_bind_text(s, 2, oper);
	store_bind_text(s, 3, spec_json);
	if (store_exec_stmt(s) == -1)
		return -1;
	return sqlite3_last_insert_rowid(st->db);
}

int
store_campaign_status(struct store *st, int64_t id, const char *status,
    const char *reason)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_CAMPAIGN_STATUS);

	sqlite3_bind_int64(s, 1, id);
	store_bind_text(s, 2, status);
	store_bind_text(s, 3, reason);
	if (store_exec_stmt(s) == -1)
		return -1;
	if (strcmp(status, "running") == 0) {
		s = store_stmt(st, SQL_CAMPAIGN_STARTED);
		sqlite3_bind_int64(s, 1, id);
		return store_exec_stmt(s);
	}
	return 0;
}

int
store_campaign_next(struct store *st, const char *rig_id, int64_t *id,
    char **spec_json, char status[16], int *unbound)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_CAMPAIGN_NEXT);
	const char	*t;
	int		 rc;

	*spec_json = NULL;
	store_bind_text(s, 1, rig_id);
	rc = sqlite3_step(s);
	if (rc == SQLITE_DONE) {
		sqlite3_reset(s);
		return 0;
	}
	if (rc != SQLITE_ROW) {
		sqlite3_reset(s);
		return -1;
	}
	*id = sqlite3_column_int64(s, 0);
	t = (const char *)sqlite3_column_text(s, 1);
	*spec_json = strdup(t != NULL ? t : "{}");
	t = (const char *)sqlite3_column_text(s, 2);
	snprintf(status, 16, "%s", t != NULL ? t : "");
	if (unbound != NULL)
		*unbound = sqlite3_column_int(s, 3);
	sqlite3_reset(s);
	return *spec_json != NULL ? 1 : -1;
}

int64_t
store_campaign_child(struct store *st, int64_t parent, const char *rig_id,
    const char *name, const char *operator_, const char *spec_json)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_CAMPAIGN_CHILD);

	store_bind_text(s, 1, name);
	store_bind_text(s, 2, operator_);
	store_bind_text(s, 3, spec_json);
	sqlite3_bind_int64(s, 4, parent);
	store_bind_text(s, 5, rig_id);
	if (store_exec_stmt(s) == -1)
		return -1;
	return sqlite3_last_insert_rowid(st->db);
}

int
store_campaign_bind(struct store *st, int64_t id, const char *rig_id)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_CAMPAIGN_BIND);

	sqlite3_bind_int64(s, 1, id);
	store_bind_text(s, 2, rig_id);
	return store_exec_stmt(s);
}

int64_t
store_campaign_parent(struct store *st, int64_t id)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_CAMPAIGN_PARENT);
	int64_t		 parent = 0;
	int		 rc;

	sqlite3_bind_int64(s, 1, id);
	if ((rc = sqlite3_step(s)) == SQLITE_ROW)
		parent = sqlite3_column_int64(s, 0);
	sqlite3_reset(s);
	return rc == SQLITE_ROW || rc == SQLITE_DONE ? parent : -1;
}

int
store_campaign_children(struct store *st, int64_t parent,
    struct store_children *out)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_CAMPAIGN_CHILDREN);
	int		 rc;

	memset(out, 0, sizeof(*out));
	sqlite3_bind_int64(s, 1, parent);
	if ((rc = sqlite3_step(s)) == SQLITE_ROW) {
		out->sc_n = sqlite3_column_int(s, 0);
		out->sc_completed = sqlite3_column_int(s, 1);
		out->sc_live = sqlite3_column_int(s, 2);
		out->sc_aborted = sqlite3_column_int(s, 3);
		out->sc_stopped = sqlite3_column_int(s, 4);
		out->sc_handed = sqlite3_column_int(s, 5);
	}
	sqlite3_reset(s);
	return rc == SQLITE_ROW ? 0 : -1;
}

int
store_campaign_unsettled(struct store *st, int64_t *ids, int max)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_CAMPAIGN_UNSETTLED);
	int		 rc, n = 0;

	sqlite3_bind_int(s, 1, max);
	while ((rc = sqlite3_step(s)) == SQLITE_ROW && n < max)
		ids[n++] = sqlite3_column_int64(s, 0);
	sqlite3_reset(s);
	return rc == SQLITE_DONE || rc == SQLITE_ROW ? n : -1;
}

int
store_campaign_get_status(struct store *st, int64_t id, char status[16])
{
	sqlite3_stmt	*s = store_stmt(st, SQL_CAMPAIGN_GET_STATUS);
	int		 rc;

	sqlite3_bind_int64(s, 1, id);
	rc = sqlite3_step(s);
	if (rc == SQLITE_ROW)
		snprintf(status, 16, "%s", (const char *)sqlite3_column_text(s,
		    0));
	sqlite3_reset(s);
	return rc == SQLITE_ROW ? 1 : rc == SQLITE_DONE ? 0 : -1;
}

int
store_campaign_delete_queued(struct store *st, int64_t id)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_CAMPAIGN_DELETE);

	sqlite3_bind_int64(s, 1, id);
	if (store_exec_stmt(s) == -1)
		return -1;
	return sqlite3_changes(st->db) == 1 ? 1 : 0;
}

int
store_audit(struct store *st, const char *rig_id, const char *actor,
    const char *action, int64_t campaign_id, int64_t trial_id,
    const char *note, const char *result)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_AUDIT);

	store_bind_text(s, 7, rig_id != NULL ? rig_id : "");
	store_bind_text(s, 1, actor);
	store_bind_text(s, 2, action);
	sqlite3_bind_int64(s, 3, campaign_id);
	sqlite3_bind_int64(s, 4, trial_id);
	store_bind_text(s, 5, note != NULL && *note ? note : NULL);
	store_bind_text(s, 6, result);
	return store_exec_stmt(s);
}

/* --- safety stops -------------------------------------------------------------- */

int
store_latch_set(struct store *st, const char *rig_id, int64_t campaign_id,
    int64_t trial_id, const char *reason)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_LATCH_SET);

	store_bind_text(s, 4, rig_id != NULL ? rig_id : "");
	sqlite3_bind_int64(s, 1, campaign_id);
	sqlite3_bind_int64(s, 2, trial_id);
	store_bind_text(s, 3, reason);
	return store_exec_stmt(s);
}

int
store_latch_get(struct store *st, const char *rig_id, char *reason,
    size_t len)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_LATCH_GET);
	int		 rc;

	store_bind_text(s, 1, rig_id);
	rc = sqlite3_step(s);
	if (rc == SQLITE_ROW)
		snprintf(reason, len, "%s", (const char *)sqlite3_column_text(s,
		    0));
	sqlite3_reset(s);
	return rc == SQLITE_ROW ? 1 : rc == SQLITE_DONE ? 0 : -1;
}

int
store_latch_ack(struct store *st, const char *rig_id, const char *actor)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_LATCH_ACK);

	store_bind_text(s, 1, actor);
	store_bind_text(s, 2, rig_id);
	return store_exec_stmt(s);
}

/* --- samples ---------------------------------------------------------------- */

int
store_sample_insert(struct store *st, const char *sample_id,
    const char *rig_id, const char *source, const char *properties,
    int64_t loaded_t_ns)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_SAMPLE_INSERT);

	store_bind_text(s, 1, sample_id);
	store_bind_text(s, 2, rig_id);
	store_bind_text(s, 3, source);
	store_bind_text(s, 4, properties);
	sqlite3_bind_int64(s, 5, loaded_t_ns);
	if (store_exec_stmt(s) == -1)
		return -1;
	return sqlite3_changes(st->db) == 1 ? 0 : 1;
}

int
store_sample_exists(struct store *st, const char *sample_id, char source[16])
{
	sqlite3_stmt	*s = store_stmt(st, SQL_SAMPLE_EXISTS);
	int		 rc;

	store_bind_text(s, 1, sample_id);
	rc = sqlite3_step(s);
	if (rc == SQLITE_ROW)
		snprintf(source, 16, "%s", (const char *)sqlite3_column_text(s,
		    0));
	sqlite3_reset(s);
	return rc == SQLITE_ROW ? 1 : rc == SQLITE_DONE ? 0 : -1;
}

/* --- trials ----------------------------------------------------------------- */

int
store_trial_insert(struct store *st, struct store_trial *tr)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_TRIAL_INSERT);

	sqlite3_bind_int64(s, 1, tr->st_campaign_id);
	sqlite3_bind_int(s, 2, tr->st_seq);
	sqlite3_bind_int(s, 3, tr->st_method_idx);
	store_bind_text(s, 4, tr->st_method);
	sqlite3_bind_double(s, 5, tr->st_speed_mm_s);
	if (strcmp(tr->st_method, "reciprocal") == 0)
		sqlite3_bind_double(s, 6, tr->st_stroke_mm);
	sqlite3_bind_double(s, 7, tr->st_depth_mm);
	sqlite3_bind_double(s, 8, tr->st_hold_s);
	if (store_exec_stmt(s) == -1)
		return -1;
	tr->st_id = sqlite3_last_insert_rowid(st->db);
	snprintf(tr->st_status, sizeof(tr->st_status), "pending");
	return 0;
}

int
store_trial_mark_interrupted(struct store *st, int64_t campaign_id)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_TRIAL_INTERRUPT);

	sqlite3_bind_int64(s, 1, campaign_id);
	if (store_exec_stmt(s) == -1)
		return -1;
	return sqlite3_changes(st->db);
}

int
store_trial_mark_running(struct store *st, int64_t campaign_id,
    const char *status, const char *reason)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_TRIAL_MARK_RUNNING);

	sqlite3_bind_int64(s, 1, campaign_id);
	store_bind_text(s, 2, status);
	store_bind_text(s, 3, reason);
	if (store_exec_stmt(s) == -1)
		return -1;
	return sqlite3_changes(st->db);
}

int
store_trial_start(struct store *st, int64_t trial_id, const char *rig_id,
    const char *sample_id, int64_t t_ns)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_TRIAL_START);

	sqlite3_bind_int64(s, 1, trial_id);
	store_bind_text(s, 2, rig_id);
	store_bind_text(s, 3, sample_id);
	sqlite3_bind_int64(s, 4, t_ns);
	return store_exec_stmt(s);
}

int
store_trial_phase(struct store *st, int64_t trial_id, const char *phase,
    int64_t t_ns)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_TRIAL_PHASE);

	sqlite3_bind_int64(s, 1, trial_id);
	store_bind_text(s, 2, phase);
	sqlite3_bind_int64(s, 3, t_ns);
	return store_exec_stmt(s);
}

int
store_trial_tare(struct store *st, int64_t trial_id, double tare_n)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_TRIAL_TARE);

	sqlite3_bind_int64(s, 1, trial_id);
	store_bind_real(s, 2, tare_n);
	return store_exec_stmt(s);
}

/*
 * (9): the rows of trial_id the store holds (its carried force rows
 * written first).  @retval 0 / -1
 */
static int
store_trial_rows(struct store *st, int64_t trial_id, int64_t *nforce,
    int64_t *ndisp)
{
	sqlite3_stmt	*s;
	int		 rc;

	if (st->fn > 0 && st->f_trial == trial_id && store_force_flush(st) == -1)
		return -1;
	s = store_stmt(st, SQL_TRIAL_ROWS);
	sqlite3_bind_int64(s, 1, trial_id);
	if ((rc = sqlite3_step(s)) != SQLITE_ROW) {
		sqlite3_reset(s);
		return -1;
	}
	*nforce = sqlite3_column_int64(s, 0);
	*ndisp = sqlite3_column_int64(s, 1);
	sqlite3_reset(s);
	return 0;
}

int
store_trial_finish(struct store *st, int64_t trial_id, const char *status,
    const char *reason, int64_t t_end_ns, const struct store_trial_result *rr)
{
	sqlite3_stmt			*s;
	struct store_trial_result	 lost;
	const struct store_trial_result	*r = rr;
	int64_t				 nf, nd;
	size_t				 n;

	/*
	 * (9): fewer rows than the recorder counted (a write that failed
	 * and was rolled back, storage/writer.c (3)): the end says what
	 * the store holds, not what was sent.
	 */
	if (r != NULL) {
		if (store_trial_rows(st, trial_id, &nf, &nd) == -1)
			return -1;
		if (nf < r->tr_n_force || nd < r->tr_n_disp) {
			lost = *r;
			lost.tr_n_force = nf;
			lost.tr_n_disp = nd;
			lost.tr_complete = 0;
			lost.tr_sha256[0] = '\0';
			n = strlen(lost.tr_flags);
			snprintf(lost.tr_flags + n, sizeof(lost.tr_flags) - n,
			    "%srows_lost", n ? "," : "");
			r = &lost;
		}
	}
	s = store_stmt(st, SQL_TRIAL_FINISH);
	st->ckpt_due = 1;
	sqlite3_bind_int64(s, 1, trial_id);
	store_bind_text(s, 2, status);
	store_bind_text(s, 3, reason);
	sqlite3_bind_int64(s, 4, t_end_ns);
	if (r != NULL) {
		sqlite3_bind_int64(s, 5, r->tr_n_force);
		store_bind_real(s, 6, r->tr_peak_force_n);
		store_bind_real(s, 7, r->tr_work_mj);
		store_bind_real(s, 8, r->tr_x53_peak_mm);
		store_bind_real(s, 9, r->tr_x53_relax_mm);
		store_bind_real(s, 10, r->tr_x53_plateau_mm);
		if (r->tr_cut_start_ns >= 0)
			sqlite3_bind_int64(s, 11, r->tr_cut_start_ns);
		if (r->tr_relax_start_ns >= 0)
			sqlite3_bind_int64(s, 12, r->tr_relax_start_ns);
		if (r->tr_expected > 0) {
			sqlite3_bind_int64(s, 13, r->tr_expected);
			sqlite3_bind_int(s, 14, r->tr_complete);
			store_bind_text(s, 15, r->tr_gaps);
		}
		if (r->tr_sha256[0] != '\0')
			store_bind_text(s, 16, r->tr_sha256);
		if (r->tr_flags[0] != '\0')
			store_bind_text(s, 17, r->tr_flags);
	}
	return store_exec_stmt(s);
}

/* --- the recorded series ------------------------------------------------------ */

int64_t
store_source(struct store *st, const char *rig_id, const char *writer)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_SOURCE_INSERT);
	int64_t		 id = -1;

	store_bind_text(s, 1, rig_id);
	store_bind_text(s, 2, writer);
	if (store_exec_stmt(s) == -1)
		return -1;
	s = store_stmt(st, SQL_SOURCE_GET);
	store_bind_text(s, 1, rig_id);
	store_bind_text(s, 2, writer);
	if (sqlite3_step(s) == SQLITE_ROW)
		id = sqlite3_column_int64(s, 0);
	sqlite3_reset(s);
	return id;
}

/* Write n buffered-or-given rows with fstmt[k] (n = CHUNK >> k). */
static int
store_force_exec(struct store *st, int k, int64_t trial_id, int64_t source_id,
    const struct store_force_row *rows)
{
	sqlite3_stmt	*s = st->fstmt[k];
	size_t		 n = (size_t)STORE_FORCE_CHUNK >> k, i;
	int		 p = 3, rc;

	/* The hot path: every parameter is rebound, so no clear_bindings. */
	sqlite3_bind_int64(s, 1, trial_id);
	if (source_id > 0)
		sqlite3_bind_int64(s, 2, source_id);
	else
		sqlite3_bind_null(s, 2);
	for (i = 0; i < n; i++) {
		if (isnan(rows[i].fr_force_n)) {
			snprintf(st->lasterr, sizeof(st->lasterr), "force row "
			    "seq %llu: NaN is not a force (force_n NOT NULL)",
			    (unsigned long long)rows[i].fr_seq);
			return -1;
		}
		sqlite3_bind_int64(s, p++, (sqlite3_int64)rows[i].fr_seq);
		sqlite3_bind_int64(s, p++, rows[i].fr_t_ns);
		sqlite3_bind_double(s, p++, rows[i].fr_force_n);
		sqlite3_bind_int64(s, p++, rows[i].fr_rx_ns);
	}
	rc = sqlite3_step(s);
	sqlite3_reset(s);
	if (rc != SQLITE_DONE)
		return -1;
	return (int)n - sqlite3_changes(st->db);	/* the duplicates */
}

int
store_force_flush(struct store *st)
{
	size_t	off = 0;
	int	k, d;

	/* fn < STORE_FORCE_CHUNK: one INSERT per bit of fn, largest first. */
	for (k = 1; k < STORE_FORCE_NSTMT && off < st->fn; k++) {
		if (st->fn & ((size_t)STORE_FORCE_CHUNK >> k)) {
			if ((d = store_force_exec(st, k, st->f_trial, st->f_src,
			    st->fbuf + off)) == -1)
				return -1;
			st->f_dups += d;
			off += (size_t)STORE_FORCE_CHUNK >> k;
		}
	}
	st->fn = 0;
	return 0;
}

int64_t
store_force_duplicates(struct store *st)
{
	int64_t	n = st->f_dups;

	st->f_dups = 0;
	return n;
}

int
store_force(struct store *st, int64_t trial_id, uint64_t seq, int64_t t_ns,
    double force_n, int64_t rx_ns, int64_t source_id)
{
	struct store_force_row	r = { seq, t_ns, force_n, rx_ns };
	int			d;

	if (store_force_flush(st) == -1 ||
	    (d = store_force_exec(st, STORE_FORCE_NSTMT - 1, trial_id,
	    source_id, &r)) == -1)
		return -1;
	return d;
}

int
store_force_rows(struct store *st, int64_t trial_id, int64_t source_id,
    const struct store_force_row *rows, size_t n)
{
	int64_t	dups0 = st->f_dups;
	size_t	i = 0, take;
	int	d;

	if (st->fn > 0 && (st->f_trial != trial_id || st->f_src != source_id)
	    && store_force_flush(st) == -1)
		return -1;
	st->f_trial = trial_id;
	st->f_src = source_id;
	/* Top up the carried remainder to a chunk first, see (4). */
	if (st->fn > 0) {
		take = STORE_FORCE_CHUNK - st->fn < n ? STORE_FORCE_CHUNK -
		    st->fn : n;
		memcpy(st->fbuf + st->fn, rows, take * sizeof(*rows));
		st->fn += take;
		i = take;
		if (st->fn < STORE_FORCE_CHUNK)
			return (int)n;
		if ((d = store_force_exec(st, 0, trial_id, source_id,
		    st->fbuf)) == -1)
			return -1;
		st->f_dups += d;
		st->fn = 0;
	}
	for (; i + STORE_FORCE_CHUNK <= n; i += STORE_FORCE_CHUNK) {
		if ((d = store_force_exec(st, 0, trial_id, source_id,
		    rows + i)) == -1)
			return -1;
		st->f_dups += d;
	}
	memcpy(st->fbuf, rows + i, (n - i) * sizeof(*rows));
	st->fn = n - i;
	return (int)(n - (size_t)(st->f_dups - dups0));
}

int
store_displacement(struct store *st, int64_t trial_id, uint64_t seq,
    int64_t t_ns, const double x_mm[STORE_NGRID],
    const double y_mm[STORE_NGRID], int64_t rx_ns, int64_t source_id)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_DISP);
	int		 i;

	sqlite3_bind_int64(s, 1, trial_id);
	sqlite3_bind_int64(s, 2, (sqlite3_int64)seq);
	sqlite3_bind_int64(s, 3, t_ns);
	sqlite3_bind_int64(s, 4, rx_ns);
	if (source_id > 0)
		sqlite3_bind_int64(s, 5, source_id);
	for (i = 0; i < STORE_NGRID; i++) {
		store_bind_real(s, 6 + i, x_mm[i]);
		store_bind_real(s, 6 + STORE_NGRID + i, y_mm[i]);
	}
	return store_exec_stmt(s);
}

int
store_segment_state(struct store *st, int64_t trial_id, int64_t t_ns,
    const double pos_mm[4], const double vel_mm_s[4])
{
	sqlite3_stmt	*s = store_stmt(st, SQL_STATE);
	int		 i;

	sqlite3_bind_int64(s, 1, trial_id);
	sqlite3_bind_int64(s, 2, t_ns);
	for (i = 0; i < 4; i++) {
		store_bind_real(s, 3 + i, pos_mm[i]);
		store_bind_real(s, 7 + i, vel_mm_s[i]);
	}
	return store_exec_stmt(s);
}

int
store_event(struct store *st, int64_t campaign_id, int64_t trial_id,
    int64_t t_ns, const char *kind, const char *detail)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_EVENT);

	if (t_ns >= 0)
		sqlite3_bind_int64(s, 1, t_ns);
	sqlite3_bind_int64(s, 2, campaign_id);
	sqlite3_bind_int64(s, 3, trial_id);
	store_bind_text(s, 4, kind);
	store_bind_text(s, 5, detail);
	return store_exec_stmt(s);
}

/* --- reading back -------------------------------------------------------------- */

void
store_series_free(struct store_series *ss)
{
	free(ss->ss_force_t_ns);
	free(ss->ss_force_n);
	free(ss->ss_probe_t_ns);
	free(ss->ss_probe_mm);
	free(ss->ss_disp_t_ns);
	free(ss->ss_x53_mm);
	memset(ss, 0, sizeof(*ss));
}

/* Read a (t_ns, value) query into two arrays of at most max rows. */
static int
store_read_pairs(struct store *st, enum store_stmt id, int64_t trial_id,
    size_t max, int64_t **t, double **v, size_t *n, double offset)
{
	sqlite3_stmt	*s = store_stmt(st, id);
	int		 rc;

	*n = 0;
	*t = malloc((max ? max : 1) * sizeof(**t));
	*v = malloc((max ? max : 1) * sizeof(**v));
	if (*t == NULL || *v == NULL)
		return -1;
	sqlite3_bind_int64(s, 1, trial_id);
	while ((rc = sqlite3_step(s)) == SQLITE_ROW && *n < max) {
		(*t)[*n] = sqlite3_column_int64(s, 0);
		(*v)[*n] = sqlite3_column_double(s, 1) - offset;
		(*n)++;
	}
	sqlite3_reset(s);
	return rc == SQLITE_DONE || rc == SQLITE_ROW ? 0 : -1;
}

int
store_series_load(struct store *st, int64_t trial_id, struct store_series *ss)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_SERIES_TIMES);
	size_t		 nf, np, nd;
	double		 tare;

	memset(ss, 0, sizeof(*ss));
	if (!st->readonly && store_force_flush(st) == -1)
		return -1;
	sqlite3_bind_int64(s, 1, trial_id);
	if (sqlite3_step(s) != SQLITE_ROW) {
		sqlite3_reset(s);
		return -1;
	}
	ss->ss_insert_ns = sqlite3_column_int64(s, 0);
	ss->ss_hold_ns = sqlite3_column_int64(s, 1);
	ss->ss_retract_ns = sqlite3_column_int64(s, 2);
	tare = sqlite3_column_double(s, 3);
	nf = (size_t)sqlite3_column_int64(s, 4);
	np = (size_t)sqlite3_column_int64(s, 5);
	nd = (size_t)sqlite3_column_int64(s, 6);
	sqlite3_reset(s);
	if (store_read_pairs(st, SQL_SERIES_FORCE, trial_id, nf,
	    &ss->ss_force_t_ns, &ss->ss_force_n, &ss->ss_nforce, tare) == -1 ||
	    store_read_pairs(st, SQL_SERIES_PROBE, trial_id, np,
	    &ss->ss_probe_t_ns, &ss->ss_probe_mm, &ss->ss_nprobe, 0) == -1 ||
	    store_read_pairs(st, SQL_SERIES_X53, trial_id, nd,
	    &ss->ss_disp_t_ns, &ss->ss_x53_mm, &ss->ss_ndisp, 0) == -1) {
		store_series_free(ss);
		return -1;
	}
	return 0;
}

int
store_trial_results(struct store *st, int64_t campaign_id,
    void (*fn)(const struct store_trial_row *, void *), void *arg)
{
	sqlite3_stmt		*s = store_stmt(st, SQL_TRIAL_RESULTS);
	struct store_trial_row	 r;
	int			 rc;

	sqlite3_bind_int64(s, 1, campaign_id);
	while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
		r.id = sqlite3_column_int64(s, 0);
		r.method_idx = sqlite3_column_int(s, 1);
		r.method = (const char *)sqlite3_column_text(s, 2);
		r.speed_mm_s = sqlite3_column_double(s, 3);
		r.stroke_mm = sqlite3_column_double(s, 4);
		r.depth_mm = sqlite3_column_double(s, 10);
		r.hold_s = sqlite3_column_double(s, 11);
#define COLD(i) (sqlite3_column_type(s, (i)) == SQLITE_NULL ? NAN : \
		    sqlite3_column_double(s, (i)))
		r.peak_force_n = COLD(5);
		r.work_mj = COLD(6);
		r.x53_peak_mm = COLD(7);
		r.x53_relax_mm = COLD(8);
		r.x53_plateau_mm = COLD(9);
#undef COLD
		fn(&r, arg);
	}
	sqlite3_reset(s);
	return rc == SQLITE_DONE ? 0 : -1;
}

int
store_trial_list(struct store *st, int64_t campaign_id,
    int (*cb)(void *arg, int64_t id, int seq, int method_idx,
    const char *status), void *arg)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_TRIAL_LIST);
	int		 rc, n = 0;

	sqlite3_bind_int64(s, 1, campaign_id);
	while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
		if (cb(arg, sqlite3_column_int64(s, 0), sqlite3_column_int(s, 1),
		    sqlite3_column_int(s, 2),
		    (const char *)sqlite3_column_text(s, 3)) == -1) {
			rc = SQLITE_ERROR;
			break;
		}
		n++;
	}
	sqlite3_reset(s);
	return rc == SQLITE_DONE ? n : -1;
}

int
store_campaign_queued(struct store *st)
{
	sqlite3_stmt	*s = store_stmt(st, SQL_CAMPAIGN_QUEUED);
	int		 n = -1;

	if (sqlite3_step(s) == SQLITE_ROW)
		n = sqlite3_column_int(s, 0);
	sqlite3_reset(s);
	return n;
}
