/*
 * test_writer.c -- the recording thread (storage/writer.h) on a real SQLite
 * file: rows of every kind in order and committed at the barrier, the
 * same rows as the store writes directly; the owner never waits for
 * SQLite; a bounded barrier; errors (a failed call, a full disk)
 * reported back for the owner to poll; a locked database reported but
 * nothing lost (kept until the lock goes, given up only at close);
 * memory bounded by the batch pool.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>
#include <sqlite3.h>

#include "store.h"
#include "writer.h"

struct fixture {
	char		 dir[256];
	char		 path[300];
	struct store	*st;
	int64_t		 cid, tid, src;
};

static int64_t
fx_campaign(struct store *st, void *arg)
{
	(void)arg;
	return store_campaign_insert(st, "c", "op", "{}");
}

static int
setup(void **state)
{
	struct fixture		*f = calloc(1, sizeof(*f));
	const char		*tmp = getenv("TEST_TMP");
	char			 err[STORE_ERR_LEN];
	struct store_trial	 tr;

	if (f == NULL)
		return -1;
	snprintf(f->dir, sizeof(f->dir), "%s/writerXXXXXX",
	    tmp != NULL ? tmp : "/tmp");
	if (mkdtemp(f->dir) == NULL)
		return -1;
	snprintf(f->path, sizeof(f->path), "%s/t.db", f->dir);
	if (store_open(&f->st, f->path, err) == -1 || store_begin(f->st) == -1)
		return -1;
	f->cid = fx_campaign(f->st, NULL);
	memset(&tr, 0, sizeof(tr));
	tr.st_campaign_id = f->cid;
	snprintf(tr.st_method, sizeof(tr.st_method), "direct");
	tr.st_speed_mm_s = 1;
	tr.st_depth_mm = 70;
	tr.st_hold_s = 30;
	if (store_trial_insert(f->st, &tr) == -1)
		return -1;
	f->tid = tr.st_id;
	f->src = store_source(f->st, "sim0", "0a0b");
	if (f->src <= 0 || store_commit(f->st) == -1)
		return -1;
	*state = f;
	return 0;
}

static int
teardown(void **state)
{
	struct fixture	*f = *state;
	char		 cmd[400];

	store_close(f->st);
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", f->dir);
	if (system(cmd) != 0)
		return -1;
	free(f);
	return 0;
}

/* An outsider's count on its own connection: only committed rows. */
static int64_t
raw_count(const char *path, const char *sql)
{
	sqlite3		*db = NULL;
	sqlite3_stmt	*s = NULL;
	int64_t		 n = -1;

	assert_int_equal(sqlite3_open(path, &db), SQLITE_OK);
	sqlite3_busy_timeout(db, 2000);
	assert_int_equal(sqlite3_prepare_v2(db, sql, -1, &s, NULL), SQLITE_OK);
	if (sqlite3_step(s) == SQLITE_ROW)
		n = sqlite3_column_int64(s, 0);
	sqlite3_finalize(s);
	sqlite3_close(db);
	return n;
}

static void
fill(struct store_force_row *r, size_t n, uint64_t seq0)
{
	size_t	i;

	for (i = 0; i < n; i++) {
		r[i].fr_seq = seq0 + i;
		r[i].fr_t_ns = (int64_t)(seq0 + i) * 1000000;
		r[i].fr_force_n = (double)(seq0 + i) / 3;
		r[i].fr_rx_ns = 42;
	}
}

static int64_t
fx_sleep(struct store *st, void *arg)
{
	(void)st;
	usleep(*(unsigned int *)arg);
	return 0;
}

/* Holds the writer thread until the test opens the gate. */
static volatile int	gate_open;

static int64_t
fx_gate(struct store *st, void *arg)
{
	(void)st;
	(void)arg;
	while (!__atomic_load_n(&gate_open, __ATOMIC_ACQUIRE))
		usleep(1000);
	return 0;
}

static int64_t
fx_count_force(struct store *st, void *arg)
{
	(void)arg;
	/* A read on the writer's connection: store_orphans() flushes. */
	if (store_orphans(st, 0) != 0)
		return -1;
	return 7;
}

static int64_t
fx_fail(struct store *st, void *arg)
{
	(void)st;
	(void)arg;
	return -1;
}

static void
test_writer_rows_in_order_and_barrier(void **state)
{
	static const size_t	 batch[] = { 1, 100, 999, 256, 3, 1000, 17 };
	struct fixture		*f = *state;
	struct writer		*w = NULL;
	struct writer_stats	 ws;
	struct store_force_row	 rows[1000];
	double			 x[STORE_NGRID], y[STORE_NGRID], pos[4] = {
				    1, 2, 3, 4 }, vel[4] = { 0 };
	char			 sql[256], msg[WRITER_ERR_LEN];
	uint64_t		 seq = 0;
	size_t			 b, i;
	int64_t			 ret = 0;

	for (i = 0; i < STORE_NGRID; i++)
		x[i] = y[i] = (double)i / 7;
	assert_int_equal(writer_open(&w, f->st, NULL), 0);
	for (b = 0; b < sizeof(batch) / sizeof(batch[0]); b++) {
		fill(rows, batch[b], seq);
		assert_int_equal(writer_force(w, f->tid, f->src, rows,
		    batch[b]), 0);
		seq += batch[b];
		assert_int_equal(writer_displacement(w, f->tid, b, (int64_t)b,
		    x, y, 5, f->src), 0);
		assert_int_equal(writer_segment_state(w, f->tid, (int64_t)b,
		    pos, vel), 0);
		if (b % 2)
			assert_true(writer_submit(w, 0) > 0);
	}
	assert_int_equal(writer_event(w, f->cid, f->tid, 9, "phase", NULL),
	    0);
	assert_int_equal(writer_event(w, f->cid, f->tid, -1, "note", "d"), 0);
	/* A read through the writer sees what was handed over before it. */
	assert_int_equal(writer_call_sync(w, fx_count_force, NULL, 0, 5000,
	    &ret), 0);
	assert_int_equal(ret, 7);
	assert_int_equal(writer_barrier(w, 5000), 0);
	/* Committed: another connection sees every row, exactly. */
	snprintf(sql, sizeof(sql), "SELECT count(*) FROM force_samples WHERE "
	    "trial_id = %lld AND t_ns = seq * 1000000 AND force_n = seq / 3.0 "
	    "AND rx_ns = 42 AND source_id = %lld", (long long)f->tid,
	    (long long)f->src);
	assert_int_equal(raw_count(f->path, sql), (int64_t)seq);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM "
	    "displacement_fields WHERE x_5_6 = 29 / 7.0 AND rx_ns = 5"), 7);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM "
	    "segment_states WHERE pos_3_mm = 4"), 7);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM events "
	    "WHERE (kind = 'phase' AND t_ns = 9 AND detail IS NULL) OR "
	    "(kind = 'note' AND t_ns IS NULL AND detail = 'd')"), 2);
	writer_stats(w, &ws);
	assert_int_equal(ws.ws_rows, seq);
	assert_int_equal(ws.ws_duplicates, 0);
	assert_true(ws.ws_committed == ws.ws_submitted);
	/* A duplicate seq is skipped and counted, never a second row. */
	fill(rows, 1, 5);
	assert_int_equal(writer_force(w, f->tid, f->src, rows, 1), 0);
	assert_int_equal(writer_barrier(w, 5000), 0);
	writer_stats(w, &ws);
	assert_int_equal(ws.ws_duplicates, 1);
	assert_int_equal(writer_error(w, msg), 0);
	assert_string_equal(msg, "");
	/* An empty barrier is immediate; closing commits and joins. */
	assert_int_equal(writer_barrier(w, 0), 0);
	assert_int_equal(writer_close(w), 0);
	/* The store is the owner's again. */
	assert_int_equal(store_orphans(f->st, f->tid), 0);
}

static void
test_writer_owner_never_waits_and_barrier_is_bounded(void **state)
{
	struct fixture		*f = *state;
	struct writer		*w = NULL;
	struct writer_opts	 o = { .wo_nbatch = 4 };
	struct store_force_row	 rows[1000];
	int64_t			 seq = 0;
	int			 i;

	assert_int_equal(writer_open(&w, f->st, &o), 0);
	/* The writer held inside a batch... */
	__atomic_store_n(&gate_open, 0, __ATOMIC_RELEASE);
	assert_int_equal(writer_call(w, fx_gate, NULL, 0), 0);
	assert_true(writer_submit(w, 0) > 0);
	/* ... the owner still appends and hands over (pool not exhausted). */
	for (i = 0; i < 2; i++) {
		fill(rows, 1000, (uint64_t)i * 1000);
		assert_int_equal(writer_force(w, f->tid, f->src, rows, 1000),
		    0);
		assert_true((seq = writer_submit(w, 1)) > 0);
	}
	/* A barrier with a short bound times out (or just looks)... */
	assert_int_equal(writer_wait(w, seq, 20), 1);
	assert_int_equal(writer_wait(w, seq, 0), 1);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM "
	    "force_samples"), 0);
	/* ... and once the writer can go on, a long one holds. */
	__atomic_store_n(&gate_open, 1, __ATOMIC_RELEASE);
	assert_int_equal(writer_wait(w, seq, 5000), 0);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM "
	    "force_samples"), 2000);
	assert_int_equal(writer_close(w), 0);
}

static void
test_writer_memory_bounded(void **state)
{
	struct fixture		*f = *state;
	struct writer		*w = NULL;
	struct writer_opts	 o = { .wo_nbatch = 3, .wo_batch_bytes = 16384 };
	struct writer_stats	 ws;
	struct store_force_row	 rows[700];
	unsigned int		 us = 50000;
	int			 i;

	assert_int_equal(writer_open(&w, f->st, &o), 0);
	assert_int_equal(writer_call(w, fx_sleep, &us, sizeof(us)), 0);
	for (i = 0; i < 200; i++) {
		fill(rows, 700, (uint64_t)i * 700);
		assert_int_equal(writer_force(w, f->tid, f->src, rows, 700),
		    0);
	}
	assert_int_equal(writer_barrier(w, 10000), 0);
	writer_stats(w, &ws);
	/* Back-pressure: the owner waited; never more than the pool. */
	assert_true(ws.ws_waits > 0);
	assert_true(ws.ws_inflight_max <= 3);
	assert_true(ws.ws_batch_max <= 16384 + 64);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM "
	    "force_samples"), 140000);
	assert_int_equal(writer_close(w), 0);
}

static void
test_writer_errors_reported(void **state)
{
	struct fixture		*f = *state;
	struct writer		*w = NULL;
	struct store_force_row	 rows[300];
	char			 msg[WRITER_ERR_LEN];
	int64_t			 ret = 0;

	assert_int_equal(writer_open(&w, f->st, NULL), 0);
	/* A failed call rolls its transaction back, rows with it. */
	fill(rows, 300, 0);
	assert_int_equal(writer_force(w, f->tid, f->src, rows, 300), 0);
	assert_int_equal(writer_call(w, fx_fail, NULL, 0), 0);
	assert_int_equal(writer_barrier(w, 5000), -1);
	assert_int_equal(writer_error(w, msg), 1);
	assert_non_null(strstr(msg, "writer: record"));
	assert_int_equal(writer_error(w, msg), 0);	/* reset */
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM "
	    "force_samples"), 0);
	/* Later batches start afresh. */
	assert_int_equal(writer_force(w, f->tid, f->src, rows, 300), 0);
	assert_int_equal(writer_barrier(w, 5000), 0);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM "
	    "force_samples"), 300);
	/* And a later call still runs. */
	assert_int_equal(writer_call_sync(w, fx_campaign, NULL, 0, 5000, &ret),
	    0);
	assert_true(ret > f->cid);
	assert_int_equal(writer_error(w, msg), 0);
	assert_int_equal(writer_close(w), 0);
}

/* Another connection holds the write lock: BEGIN EXCLUSIVE on the file. */
static sqlite3 *
lock_db(const char *path)
{
	sqlite3	*db = NULL;

	assert_int_equal(sqlite3_open(path, &db), SQLITE_OK);
	assert_int_equal(sqlite3_exec(db, "BEGIN EXCLUSIVE", NULL, NULL, NULL),
	    SQLITE_OK);
	return db;
}

/* Wait (bounded) until the writer reports an error; its count. */
static int
wait_error(struct writer *w, char msg[WRITER_ERR_LEN], int timeout_ms)
{
	int	n, waited;

	for (waited = 0; waited < timeout_ms; waited += 10) {
		if ((n = writer_error(w, msg)) > 0)
			return n;
		usleep(10000);
	}
	return 0;
}

static void
test_writer_locked_kept(void **state)
{
	struct fixture		*f = *state;
	struct writer		*w = NULL;
	struct writer_opts	 o = { .wo_nbatch = 2 };
	struct writer_stats	 ws;
	struct store_force_row	 rows[100];
	sqlite3			*db;
	char			 msg[WRITER_ERR_LEN], sql[256];
	int64_t			 seq[5], ret = 0;
	int			 i;

	/* Two batches: more are handed over than the pool holds. */
	assert_int_equal(writer_open(&w, f->st, &o), 0);
	db = lock_db(f->path);
	/* Batches handed over while the file is locked... */
	for (i = 0; i < 5; i++) {
		fill(rows, 100, (uint64_t)i * 100);
		assert_int_equal(writer_force(w, f->tid, f->src, rows, 100), 0);
		assert_int_equal(writer_event(w, f->cid, f->tid, i, "lk", NULL),
		    0);
		assert_true((seq[i] = writer_submit(w, i % 2)) > 0);
		if (i == 0) {
			/* ... are reported at once, and once, as locked ... */
			assert_int_equal(wait_error(w, msg, 10000), 1);
			assert_non_null(strstr(msg, "locked"));
		}
	}
	/* ... but kept, not rolled back: none is done, none failed... */
	assert_int_equal(writer_wait(w, seq[0], 300), 1);
	assert_int_equal(writer_wait(w, seq[4], 0), 1);
	assert_int_equal(writer_error(w, msg), 0);
	assert_int_equal(writer_busy(w), 1);
	/* ... and the pool grew rather than drop rows. */
	writer_stats(w, &ws);
	assert_true(ws.ws_extra > 0);
	assert_int_equal(ws.ws_busy, 1);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM "
	    "force_samples"), 0);
	/* The other connection lets go: everything lands, in order. */
	assert_int_equal(sqlite3_exec(db, "COMMIT", NULL, NULL, NULL),
	    SQLITE_OK);
	sqlite3_close(db);
	assert_int_equal(writer_barrier(w, 10000), 0);
	for (i = 0; i < 5; i++)
		assert_int_equal(writer_wait(w, seq[i], 0), 0);
	assert_int_equal(writer_busy(w), 0);
	snprintf(sql, sizeof(sql), "SELECT count(*) FROM force_samples WHERE "
	    "trial_id = %lld AND t_ns = seq * 1000000 AND force_n = seq / 3.0 "
	    "AND rx_ns = 42 AND source_id = %lld", (long long)f->tid,
	    (long long)f->src);
	assert_int_equal(raw_count(f->path, sql), 500);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM events "
	    "WHERE kind = 'lk'"), 5);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM events a "
	    "JOIN events b ON b.kind = 'lk' AND b.id > a.id WHERE a.kind = "
	    "'lk' AND b.t_ns <= a.t_ns"), 0);
	/* The writer goes on as before. */
	assert_int_equal(writer_call_sync(w, fx_campaign, NULL, 0, 5000, &ret),
	    0);
	assert_true(ret > f->cid);
	assert_int_equal(writer_error(w, msg), 0);
	assert_int_equal(writer_close(w), 0);
}

static void
test_writer_locked_to_the_end(void **state)
{
	struct fixture		*f = *state;
	struct writer		*w = NULL;
	struct store_force_row	 rows[100];
	sqlite3			*db;
	char			 msg[WRITER_ERR_LEN];

	assert_int_equal(writer_open(&w, f->st, NULL), 0);
	db = lock_db(f->path);
	fill(rows, 100, 0);
	assert_int_equal(writer_force(w, f->tid, f->src, rows, 100), 0);
	assert_true(writer_submit(w, 1) > 0);
	assert_int_equal(wait_error(w, msg, 10000), 1);
	/* Closing still locked: a last try, then given up and said so. */
	assert_int_equal(writer_close_err(w, msg), -1);
	assert_non_null(strstr(msg, "not recorded"));
	assert_int_equal(sqlite3_exec(db, "COMMIT", NULL, NULL, NULL),
	    SQLITE_OK);
	sqlite3_close(db);
	assert_int_equal(raw_count(f->path, "SELECT count(*) FROM "
	    "force_samples"), 0);
	/* The store is the owner's again, and works. */
	assert_int_equal(store_begin(f->st), 0);
	assert_true(fx_campaign(f->st, NULL) > f->cid);
	assert_int_equal(store_commit(f->st), 0);
}

/* Full disk on the writer's connection: max_page_count via the store. */
static int64_t
fx_disk_full(struct store *st, void *arg)
{
	(void)arg;
	return store_limit_pages(st, 0) == -1 ? -1 : 0;
}

static void
test_writer_disk_full(void **state)
{
	struct fixture		*f = *state;
	struct writer		*w = NULL;
	struct store_force_row	 rows[1000];
	char			 msg[WRITER_ERR_LEN];
	int			 i, rc = 0;

	assert_int_equal(writer_open(&w, f->st, NULL), 0);
	assert_int_equal(writer_call(w, fx_disk_full, NULL, 0), 0);
	assert_int_equal(writer_barrier(w, 5000), 0);
	for (i = 0; i < 20 && rc == 0; i++) {
		fill(rows, 1000, (uint64_t)i * 1000);
		assert_int_equal(writer_force(w, f->tid, f->src, rows, 1000),
		    0);
		rc = writer_barrier(w, 5000);
	}
	assert_int_equal(rc, -1);
	assert_true(writer_error(w, msg) >= 1);
	assert_non_null(strstr(msg, "full"));
	assert_int_equal(writer_close(w), 0);
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(
		    test_writer_rows_in_order_and_barrier, setup, teardown),
		cmocka_unit_test_setup_teardown(
		    test_writer_owner_never_waits_and_barrier_is_bounded, setup,
		    teardown),
		cmocka_unit_test_setup_teardown(test_writer_memory_bounded,
		    setup, teardown),
		cmocka_unit_test_setup_teardown(test_writer_errors_reported,
		    setup, teardown),
		cmocka_unit_test_setup_teardown(test_writer_locked_kept, setup,
		    teardown),
		cmocka_unit_test_setup_teardown(test_writer_locked_to_the_end,
		    setup, teardown),
		cmocka_unit_test_setup_teardown(test_writer_disk_full, setup,
		    teardown),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
