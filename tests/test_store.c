/*
 * test_store.c -- the SQLite layer on a real file in a scratch directory:
 * schema creation and re-open, WAL, sample uniqueness, a trial's life,
 * series read-back, the audit log, read-only connections; force rows
 * through the multi-row INSERTs whatever the batches (the carried
 * remainder); the orphan check that stands in for the sample tables'
 * foreign keys (schema 5); a trial's end that says what the store holds.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>
#include <sqlite3.h>

#include "store.h"
#include "schema.sql.h"

struct fixture {
	char	dir[256];
	char	path[300];
};

static int
setup(void **state)
{
	struct fixture	*f = calloc(1, sizeof(*f));
	const char	*tmp = getenv("TEST_TMP");

	if (f == NULL)
		return -1;
	snprintf(f->dir, sizeof(f->dir), "%s/storeXXXXXX",
	    tmp != NULL ? tmp : "/tmp");
	if (mkdtemp(f->dir) == NULL)
		return -1;
	snprintf(f->path, sizeof(f->path), "%s/t.db", f->dir);
	*state = f;
	return 0;
}

static int
teardown(void **state)
{
	struct fixture	*f = *state;
	char		 cmd[400];

	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", f->dir);
	if (system(cmd) != 0)
		return -1;
	free(f);
	return 0;
}

/* store_trial_list()'s rows: the last one's id and status, and how many. */
struct trial_seen {
	int64_t	ts_id;
	int	ts_n, ts_completed;
	char	ts_status[16];
};

static int
trial_seen_row(void *arg, int64_t id, int seq, int method_idx,
    const char *status)
{
	struct trial_seen	*ts = arg;

	(void)seq;
	(void)method_idx;
	ts->ts_id = id;
	ts->ts_n++;
	ts->ts_completed += strcmp(status, "completed") == 0;
	snprintf(ts->ts_status, sizeof(ts->ts_status), "%s", status);
	return 0;
}

static int64_t
add_trial(struct store *st, int64_t cid, int seq, const char *method)
{
	struct store_trial	tr;

	memset(&tr, 0, sizeof(tr));
	tr.st_campaign_id = cid;
	tr.st_seq = seq;
	snprintf(tr.st_method, sizeof(tr.st_method), "%s", method);
	tr.st_speed_mm_s = 1;
	tr.st_stroke_mm = 5;
	tr.st_depth_mm = 70;
	tr.st_hold_s = 30;
	assert_int_equal(store_trial_insert(st, &tr), 0);
	return tr.st_id;
}

static void
test_store_open_creates_schema_and_reopens(void **state)
{
	struct fixture	*f = *state;
	struct store	*st = NULL;
	char		 err[STORE_ERR_LEN], status[16];
	int64_t		 id;

	assert_int_equal(store_open(&st, f->path, err), 0);
	assert_int_equal(store_begin(st), 0);
	id = store_campaign_insert(st, "c", NULL, "{}");
	assert_true(id > 0);
	assert_int_equal(store_commit(st), 0);
	store_close(st);
	/* Re-open: the schema is there, the row too. */
	assert_int_equal(store_open(&st, f->path, err), 0);
	assert_int_equal(store_campaign_get_status(st, id, status), 1);
	assert_string_equal(status, "queued");
	store_close(st);
	store_close(NULL);	/* safe */
}

static void
test_store_open_unwritable_names_the_file(void **state)
{
	struct store	*st = (struct store *)1;
	char		 err[STORE_ERR_LEN];

	(void)state;
	assert_int_equal(store_open(&st, "/nonexistent-dir/x.db", err), -1);
	assert_null(st);
	assert_non_null(strstr(err, "/nonexistent-dir/x.db"));
}

static void
test_store_sample_never_reused(void **state)
{
	struct fixture	*f = *state;
	struct store	*st;
	char		 err[STORE_ERR_LEN];
	int64_t		 cid, t1, t2;

	assert_int_equal(store_open(&st, f->path, err), 0);
	assert_int_equal(store_begin(st), 0);
	assert_int_equal(store_sample_insert(st, "s-1", "sim0", "simulator",
	    NULL, 0), 0);
	assert_int_equal(store_sample_insert(st, "s-1", "sim0", "simulator",
	    NULL, 0), 1);
	cid = store_campaign_insert(st, "c", NULL, "{}");
	t1 = add_trial(st, cid, 0, "direct");
	t2 = add_trial(st, cid, 1, "direct");
	assert_int_equal(store_trial_start(st, t1, "sim0", "s-1", 0), 0);
	/* The UNIQUE constraint refuses a second trial on the sample. */
	assert_int_equal(store_trial_start(st, t2, "sim0", "s-1", 0), -1);
	assert_int_equal(store_commit(st), 0);
	store_close(st);
}

static void
test_store_trial_life_and_series(void **state)
{
	struct fixture			*f = *state;
	struct store			*st, *ro;
	struct store_series		 ss;
	struct store_trial_result	 res;
	struct trial_seen		 seen;
	char				 err[STORE_ERR_LEN];
	double				 x[STORE_NGRID], y[STORE_NGRID];
	double				 pos[4] = { 1, 2, 3, 4 }, vel[4] = { 0 };
	int64_t				 cid, tid;
	int				 i;

	assert_int_equal(store_open(&st, f->path, err), 0);
	assert_int_equal(store_begin(st), 0);
	cid = store_campaign_insert(st, "c", "op", "{}");
	tid = add_trial(st, cid, 0, "reciprocal");
	memset(&seen, 0, sizeof(seen));
	assert_int_equal(store_trial_list(st, cid, trial_seen_row, &seen), 1);
	assert_true(seen.ts_id == tid);
	assert_string_equal(seen.ts_status, "pending");
	assert_int_equal(store_sample_insert(st, "s-2", "sim0", "simulator",
	    NULL, 5), 0);
	assert_int_equal(store_trial_start(st, tid, "sim0", "s-2", 10), 0);
	assert_int_equal(store_trial_tare(st, tid, 0.5), 0);
	assert_int_equal(store_trial_phase(st, tid, "insert", 100), 0);
	for (i = 0; i < 1000; i++)
		assert_int_equal(store_force(st, tid, (uint64_t)i,
		    100 + i * 1000000, 0.5 + i * 0.001, 7, 0), 0);
	/* The same seq again is a duplicate, refused. */
	assert_int_equal(store_force(st, tid, 5, 0, 1.0, 7, 0), 1);
	for (i = 0; i < STORE_NGRID; i++)
		x[i] = y[i] = i;
	assert_int_equal(store_displacement(st, tid, 0, 200, x, y, 7, 0), 0);
	assert_int_equal(store_segment_state(st, tid, 300, pos, vel), 0);
	assert_int_equal(store_trial_phase(st, tid, "hold", 400), 0);
	memset(&res, 0, sizeof(res));
	res.tr_n_force = 1000;
	res.tr_peak_force_n = 0.999;
	res.tr_work_mj = NAN;
	res.tr_x53_peak_mm = res.tr_x53_relax_mm = NAN;
	res.tr_x53_plateau_mm = NAN;
	res.tr_cut_start_ns = res.tr_relax_start_ns = -1;
	assert_int_equal(store_trial_finish(st, tid, "completed", NULL, 900,
	    &res), 0);
	assert_int_equal(store_audit(st, NULL, "tp", "pause", cid, tid, "note",
	    "202 ok"), 0);
	assert_int_equal(store_commit(st), 0);
	memset(&seen, 0, sizeof(seen));
	assert_int_equal(store_trial_list(st, cid, trial_seen_row, &seen), 1);
	assert_int_equal(seen.ts_n, 1);
	assert_int_equal(seen.ts_completed, 1);
	assert_string_equal(seen.ts_status, "completed");

	/* A read-only connection beside the writer sees it all. */
	assert_int_equal(store_open_readonly(&ro, f->path, err), 0);
	assert_int_equal(store_series_load(ro, tid, &ss), 0);
	assert_int_equal((int)ss.ss_nforce, 1000);
	assert_true(fabs(ss.ss_force_n[0] - 0.0) < 1e-12);	/* tared */
	assert_true(fabs(ss.ss_force_n[999] - 0.999) < 1e-9);
	assert_int_equal((int)ss.ss_nprobe, 1);
	assert_true(fabs(ss.ss_probe_mm[0] - 2.5) < 1e-12);
	assert_int_equal((int)ss.ss_ndisp, 1);
	assert_true(ss.ss_x53_mm[0] == 4 * 6 + 2);		/* x_5_3 */
	assert_true(ss.ss_insert_ns == 100 && ss.ss_hold_ns == 400);
	store_series_free(&ss);
	store_close(ro);
	store_close(st);
}

static void
test_store_interrupted_and_delete(void **state)
{
	struct fixture	*f = *state;
	struct store	*st;
	char		 err[STORE_ERR_LEN], status[16];
	int64_t		 c1, c2, tid;

	assert_int_equal(store_open(&st, f->path, err), 0);
	assert_int_equal(store_begin(st), 0);
	c1 = store_campaign_insert(st, "a", NULL, "{}");
	c2 = store_campaign_insert(st, "b", NULL, "{}");
	tid = add_trial(st, c1, 0, "direct");
	assert_int_equal(store_sample_insert(st, "s-3", "r", "simulator", NULL,
	    0), 0);
	assert_int_equal(store_trial_start(st, tid, "r", "s-3", 0), 0);
	assert_int_equal(store_campaign_status(st, c1, "running", NULL), 0);
	assert_int_equal(store_trial_mark_interrupted(st, c1), 1);
	assert_int_equal(store_campaign_delete_queued(st, c1), 0);
	assert_int_equal(store_campaign_delete_queued(st, c2), 1);
	assert_int_equal(store_campaign_get_status(st, c2, status), 0);
	assert_int_equal(store_commit(st), 0);
	store_close(st);
}

/* Run one statement on a plain connection (an outsider's write). */
static void
raw_exec(const char *path, const char *sql)
{
	sqlite3	*db = NULL;

	assert_int_equal(sqlite3_open(path, &db), SQLITE_OK);
	sqlite3_busy_timeout(db, 2000);
	assert_int_equal(sqlite3_exec(db, sql, NULL, NULL, NULL), SQLITE_OK);
	sqlite3_close(db);
}

static int64_t
raw_count(const char *path, const char *sql)
{
	sqlite3		*db = NULL;
	sqlite3_stmt	*s = NULL;
	int64_t		 n = -1;

	assert_int_equal(sqlite3_open(path, &db), SQLITE_OK);
	assert_int_equal(sqlite3_prepare_v2(db, sql, -1, &s, NULL), SQLITE_OK);
	if (sqlite3_step(s) == SQLITE_ROW)
		n = sqlite3_column_int64(s, 0);
	sqlite3_finalize(s);
	sqlite3_close(db);
	return n;
}

static void
test_store_force_rows_carry_and_orphans(void **state)
{
	static const size_t		 batch[] = { 1, 7, 300, 3, 255, 256, 1,
					    600, 0, 2 };
	struct fixture			*f = *state;
	struct store			*st = NULL;
	struct store_force_row		 rows[600];
	struct store_series		 ss;
	char				 err[STORE_ERR_LEN], sql[200];
	int64_t				 cid, tid, tid2, src;
	size_t				 b, i, seq = 0, total = 0;

	assert_int_equal(store_open(&st, f->path, err), 0);
	assert_int_equal(store_begin(st), 0);
	cid = store_campaign_insert(st, "c", "op", "{}");
	tid = add_trial(st, cid, 0, "direct");
	tid2 = add_trial(st, cid, 1, "direct");
	src = store_source(st, "sim0", "0102");
	assert_true(src > 0);
	for (b = 0; b < sizeof(batch) / sizeof(batch[0]); b++) {
		for (i = 0; i < batch[b]; i++, seq++) {
			rows[i].fr_seq = seq;
			rows[i].fr_t_ns = (int64_t)seq * 1000000;
			rows[i].fr_force_n = (double)seq / 7;
			rows[i].fr_rx_ns = 5;
		}
		assert_int_equal(store_force_rows(st, tid, src, rows,
		    batch[b]), (int)batch[b]);
		total += batch[b];
		if (b == 4) {	/* a commit mid-way writes the remainder */
			assert_int_equal(store_commit(st), 0);
			assert_int_equal(store_begin(st), 0);
		}
	}
	/* Another trial's rows write the carried ones first. */
	rows[0].fr_seq = 0;
	assert_int_equal(store_force_rows(st, tid2, src, rows, 1), 1);
	/* A duplicate is skipped and counted, once it is written. */
	rows[0].fr_seq = 5;
	assert_int_equal(store_force_rows(st, tid, src, rows, 1), 1);
	assert_int_equal(store_force_flush(st), 0);
	assert_int_equal(store_force_duplicates(st), 1);
	/* A NaN force is an error, as the NOT NULL column makes it: the
	 * chunk holding it is refused, not written without that row. */
	for (i = 0; i < 256; i++) {
		rows[i].fr_seq = 1000 + i;
		rows[i].fr_t_ns = (int64_t)(1000 + i) * 1000000;
		rows[i].fr_force_n = i == 100 ? NAN : 1.0;
		rows[i].fr_rx_ns = 5;
	}
	assert_int_equal(store_force_rows(st, tid2, src, rows, 256), -1);
	assert_non_null(strstr(store_errmsg(st), "NaN"));
	/* A read on the writing connection sees every row. */
	assert_int_equal(store_series_load(st, tid, &ss), 0);
	store_series_free(&ss);
	assert_int_equal(store_commit(st), 0);
	snprintf(sql, sizeof(sql), "SELECT count(*) FROM force_samples WHERE "
	    "trial_id = %lld", (long long)tid);
	assert_int_equal(raw_count(f->path, sql), (int64_t)total);
	snprintf(sql, sizeof(sql), "SELECT count(*) FROM force_samples WHERE "
	    "trial_id = %lld AND t_ns = seq * 1000000 AND force_n = seq / 7.0 "
	    "AND source_id = %lld", (long long)tid, (long long)src);
	assert_int_equal(raw_count(f->path, sql), (int64_t)total);
	assert_int_equal(store_orphans(st, 0), 0);
	assert_int_equal(store_orphans(st, tid), 0);

	/* Orphans written behind the store's back are found... */
	raw_exec(f->path, "INSERT INTO force_samples (trial_id, seq, t_ns, "
	    "force_n) VALUES (999, 0, 0, 1)");
	assert_int_equal(store_orphans(st, 0), 1);
	raw_exec(f->path, "INSERT INTO segment_states (trial_id, t_ns) "
	    "VALUES (-4, 0)");
	assert_int_equal(store_orphans(st, 0), 2);
	snprintf(sql, sizeof(sql), "INSERT INTO displacement_fields (trial_id,"
	    " seq, t_ns, source_id) VALUES (%lld, 0, 0, 77)", (long long)tid);
	raw_exec(f->path, sql);
	assert_int_equal(store_orphans(st, 0), 2);	/* trial check only */
	assert_int_equal(store_orphans(st, tid), 3);	/* and the source */
	store_close(st);
	/* ... and a file holding rows without their trial is refused. */
	assert_int_equal(store_open(&st, f->path, err), -1);
	assert_non_null(strstr(err, "without their trial"));
	raw_exec(f->path, "DELETE FROM force_samples WHERE trial_id = 999;"
	    "DELETE FROM segment_states WHERE trial_id = -4");
	assert_int_equal(store_open(&st, f->path, err), 0);
	store_close(st);
	/* Deleting a trial deletes its series (the trigger, ON DELETE CASCADE's
	 * effect without its per-row cost). */
	snprintf(sql, sizeof(sql), "DELETE FROM trials WHERE id = %lld",
	    (long long)tid);
	raw_exec(f->path, sql);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM "
	    "force_samples"), 1);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM "
	    "displacement_fields"), 0);
	assert_int_equal(raw_count(f->path, "PRAGMA user_version"),
	    STORE_SCHEMA_VERSION);
}

/*
 * A file of schema 4 (the sample tables with foreign keys) migrates to 6:
 * 5 drops those foreign keys, 6 rebuilds the tables with AUTOINCREMENT
 * (the trigger of 5 must survive the rebuild of trials).
 */
static void
test_store_migrates_4_to_6(void **state)
{
	struct fixture	*f = *state;
	struct store	*st = NULL;
	sqlite3		*db = NULL;
	char		 err[STORE_ERR_LEN];
	int		 i;

	assert_int_equal(sqlite3_open(f->path, &db), SQLITE_OK);
	for (i = 0; i < 4; i++)
		assert_int_equal(sqlite3_exec(db, schema_migrations[i], NULL,
		    NULL, NULL), SQLITE_OK);
	assert_int_equal(sqlite3_exec(db, "PRAGMA user_version = 4;"
	    "INSERT INTO campaigns (name, spec) VALUES ('c', '{}');"
	    "INSERT INTO trials (campaign_id, seq, method_idx, method,"
	    " speed_mm_s, depth_mm, hold_s, tare_n) VALUES (1, 0, 0, 'direct',"
	    " 1, 70, 30, 0.25);"
	    "INSERT INTO sources (rig_id, writer) VALUES ('sim0', 'ab');"
	    "INSERT INTO force_samples VALUES (1, 0, 10, 1.5, 7, 1),"
	    " (1, 1, 20, 2.5, 8, 1);"
	    "INSERT INTO displacement_fields (trial_id, seq, t_ns, x_5_3, rx_ns,"
	    " source_id) VALUES (1, 0, 100, 0.125, 9, 1);"
	    "INSERT INTO segment_states (trial_id, t_ns, pos_0_mm) VALUES"
	    " (1, 100, 3);", NULL, NULL, NULL), SQLITE_OK);
	sqlite3_close(db);

	assert_int_equal(store_open(&st, f->path, err), 0);
	store_close(st);
	assert_int_equal(raw_count(f->path, "PRAGMA user_version"), STORE_SCHEMA_VERSION);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM sqlite_schema"
	    " WHERE name = 'campaigns' AND sql LIKE '%AUTOINCREMENT%'"), 1);
	/* Same rows and columns, the view still there, no foreign keys. */
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM force_samples"
	    " WHERE (seq, t_ns, force_n, rx_ns, source_id) IN (VALUES"
	    " (0, 10, 1.5, 7, 1), (1, 20, 2.5, 8, 1))"), 2);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM force_net"
	    " WHERE force_n IN (1.25, 2.25)"), 2);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM"
	    " displacement_fields WHERE x_5_3 = 0.125 AND rx_ns = 9 AND"
	    " source_id = 1"), 1);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM"
	    " segment_states WHERE pos_0_mm = 3"), 1);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM"
	    " pragma_foreign_key_list('force_samples')"), 0);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM"
	    " pragma_foreign_key_list('displacement_fields')"), 0);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM"
	    " pragma_foreign_key_list('segment_states')"), 0);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM sqlite_schema"
	    " WHERE name IN ('segment_states_trial', 'trials_delete_series')"),
	    2);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM"
	    " pragma_integrity_check WHERE integrity_check = 'ok'"), 1);
}

/* Does campaign id's row meet the SQL condition cond (1 / 0)? */
static int64_t
campaign_holds(const char *path, int64_t id, const char *cond)
{
	char	sql[200];

	snprintf(sql, sizeof(sql), "SELECT %s FROM campaigns WHERE id = %lld",
	    cond, (long long)id);
	return raw_count(path, sql);
}

/*
 * A campaign's reason: a paused one running again without a reason has
 * none; a reason given is taken; a pause without one keeps what it has.
 */
static void
test_store_campaign_reason(void **state)
{
	struct fixture	*f = *state;
	struct store	*st;
	char		 err[STORE_ERR_LEN];
	int64_t		 c1;

	assert_int_equal(store_open(&st, f->path, err), 0);
	assert_int_equal(store_begin(st), 0);
	c1 = store_campaign_insert(st, "a", NULL, "{}");
	assert_int_equal(store_campaign_status(st, c1, "paused", "rig lost"), 0);
	assert_int_equal(store_campaign_status(st, c1, "running", NULL), 0);
	assert_int_equal(store_commit(st), 0);
	assert_int_equal(campaign_holds(f->path, c1, "reason IS NULL"), 1);
	assert_int_equal(store_begin(st), 0);
	assert_int_equal(store_campaign_status(st, c1, "running", "split"), 0);
	assert_int_equal(store_campaign_status(st, c1, "paused", NULL), 0);
	assert_int_equal(store_commit(st), 0);
	assert_int_equal(campaign_holds(f->path, c1, "reason = 'split'"), 1);
	store_close(st);
}

/* A trial's end with `claimed` force rows counted by the recorder. */
static void
finish_claiming(struct store *st, int64_t tid, int64_t claimed)
{
	struct store_trial_result	res;

	memset(&res, 0, sizeof(res));
	res.tr_n_force = claimed;
	res.tr_n_disp = 1;
	res.tr_peak_force_n = 0.5;
	res.tr_work_mj = res.tr_x53_peak_mm = res.tr_x53_relax_mm = NAN;
	res.tr_x53_plateau_mm = NAN;
	res.tr_cut_start_ns = res.tr_relax_start_ns = -1;
	res.tr_expected = 300;
	res.tr_complete = 1;
	snprintf(res.tr_gaps, sizeof(res.tr_gaps), "[]");
	snprintf(res.tr_sha256, sizeof(res.tr_sha256), "%064d", 7);
	assert_int_equal(store_trial_finish(st, tid, "completed", NULL, 900,
	    &res), 0);
}

/*
 * store.c (9): a trial's end says what the store holds.  Its rows all
 * there (a remainder still carried is written first): the recorder's
 * figures stand.  Fewer (a write that was rolled back): the store's count,
 * not complete, rows_lost, no digest.
 */
static void
test_store_finish_says_what_it_holds(void **state)
{
	struct fixture			*f = *state;
	struct store			*st = NULL;
	struct store_force_row		 rows[300];
	double				 x[STORE_NGRID], y[STORE_NGRID];
	char				 err[STORE_ERR_LEN], sql[200];
	int64_t				 cid, tid, tid2, src;
	size_t				 i;

	assert_int_equal(store_open(&st, f->path, err), 0);
	assert_int_equal(store_begin(st), 0);
	cid = store_campaign_insert(st, "c", "op", "{}");
	tid = add_trial(st, cid, 0, "direct");
	tid2 = add_trial(st, cid, 1, "direct");
	src = store_source(st, "sim0", "0102");
	for (i = 0; i < 300; i++) {
		rows[i].fr_seq = i;
		rows[i].fr_t_ns = (int64_t)i * 1000000;
		rows[i].fr_force_n = 0.001 * (double)i;
		rows[i].fr_rx_ns = 0;
	}
	memset(x, 0, sizeof(x));
	memset(y, 0, sizeof(y));
	/* 300 rows: 256 written, 44 carried until the end counts them */
	assert_int_equal(store_force_rows(st, tid, src, rows, 300), 300);
	assert_int_equal(store_displacement(st, tid, 0, 200, x, y, 0, src), 0);
	finish_claiming(st, tid, 300);
	/* the other trial's last 20 rows lost with a rolled-back batch */
	assert_int_equal(store_force_rows(st, tid2, src, rows, 280), 280);
	assert_int_equal(store_displacement(st, tid2, 0, 200, x, y, 0, src), 0);
	finish_claiming(st, tid2, 300);
	assert_int_equal(store_commit(st), 0);
	store_close(st);

	snprintf(sql, sizeof(sql), "SELECT n_force = 300 AND complete = 1 AND "
	    "sha256 IS NOT NULL AND flags IS NULL FROM trials WHERE id = %lld",
	    (long long)tid);
	assert_int_equal(raw_count(f->path, sql), 1);
	snprintf(sql, sizeof(sql), "SELECT n_force = 280 AND complete = 0 AND "
	    "sha256 IS NULL AND flags = 'rows_lost' FROM trials WHERE id = "
	    "%lld", (long long)tid2);
	assert_int_equal(raw_count(f->path, sql), 1);
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(
		    test_store_open_creates_schema_and_reopens, setup, teardown),
		cmocka_unit_test(test_store_open_unwritable_names_the_file),
		cmocka_unit_test_setup_teardown(test_store_sample_never_reused,
		    setup, teardown),
		cmocka_unit_test_setup_teardown(test_store_trial_life_and_series,
		    setup, teardown),
		cmocka_unit_test_setup_teardown(
		    test_store_force_rows_carry_and_orphans, setup, teardown),
		cmocka_unit_test_setup_teardown(test_store_migrates_4_to_6,
		    setup, teardown),
		cmocka_unit_test_setup_teardown(test_store_interrupted_and_delete,
		    setup, teardown),
		cmocka_unit_test_setup_teardown(
		    test_store_finish_says_what_it_holds, setup, teardown),
		cmocka_unit_test_setup_teardown(test_store_campaign_reason,
		    setup, teardown),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
