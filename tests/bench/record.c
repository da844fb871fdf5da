/*
 * record.c -- bench the recording path's baselines, and read back what the
 * daemon recorded end to end, for tests/bench/run-bench.
 *
 *   record -d DIR [-n rows] [-r reps]
 *	Insert the same rows (trial 1, seq 0.., t_ns 1 ms apart, a force
 *	in N) into the force_samples table of the real schema three ways,
 *	best of reps:
 *	raw_1000.*  a plain sqlite3 loop: the table's own CREATE TABLE (its
 *		    receive-time and source columns too, from schema 3), WAL,
 *		    synchronous=NORMAL, one prepared INSERT, BEGIN IMMEDIATE /
 *		    COMMIT every 1000 rows (the baseline of issue 6 (2));
 *	raw_100.*   the same, a COMMIT every 100 rows (the daemon's 100 ms
 *		    grant window at 1 kHz);
 *	store.*     store_open() and store_force() of storage/store.h (foreign
 *		    keys on, a real campaign and trial row), a commit every
 *		    100 rows as the daemon does.
 *	Each prints <name>.rows_per_s.
 *
 *   record -e DB
 *	What the daemon recorded in DB: e2e.rows (force samples), e2e.wall_s
 *	(first trial's started_at to the last one's ended_at, the wall clock
 *	SQLite stamped), e2e.rows_per_s, e2e.lost (samples missing inside
 *	each trial's seq span, plus force_gap events, plus each completed
 *	trial's rows short of one per ms from t_start_ns to t_end_ns).
 *
 * Owns nothing beyond its own files.  Includes sqlite3.h (STYLE.md 14
 * keeps SQL in storage/): a baseline must be SQLite without our layer.
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <sqlite3.h>

#include "store.h"

/*
 * The force_samples table exactly as storage/schema.sql.h leaves it: since
 * schema 3 with the receive time and the source (store_force() takes them).
 */
#if STORE_SCHEMA_VERSION >= 3
#define REC_EXTRA_COLS \
	"  rx_ns INTEGER," \
	"  source_id INTEGER REFERENCES sources(id),"
#define REC_INSERT \
	"INSERT INTO force_samples (trial_id, seq, t_ns, force_n, rx_ns," \
	" source_id) VALUES (?1, ?2, ?3, ?4, ?5, ?6)"
#else
#define REC_EXTRA_COLS	""
#define REC_INSERT \
	"INSERT INTO force_samples (trial_id, seq, t_ns, force_n)" \
	" VALUES (?1, ?2, ?3, ?4)"
#endif
#define REC_TABLE \
	"CREATE TABLE force_samples (" \
	"  trial_id INTEGER NOT NULL REFERENCES trials(id) ON DELETE CASCADE," \
	"  seq INTEGER NOT NULL," \
	"  t_ns INTEGER NOT NULL," \
	"  force_n REAL NOT NULL," \
	REC_EXTRA_COLS \
	"  PRIMARY KEY (trial_id, seq)) WITHOUT ROWID;"

#if STORE_SCHEMA_VERSION >= 3
/* A receive time like the daemon's: the wall clock, ns since the epoch. */
static int64_t
rec_rx_ns(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_REALTIME, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}
#endif

static double
rec_now_s(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static double
rec_force_n(long i)
{
	return 0.5 + 0.2 * sin((double)i * 1e-3);
}

static void
rec_unlink_db(const char *path)
{
	char	p[1100];

	(void)unlink(path);
	snprintf(p, sizeof(p), "%s-wal", path);
	(void)unlink(p);
	snprintf(p, sizeof(p), "%s-shm", path);
	(void)unlink(p);
}

/* The plain loop: @retval seconds, or -1. */
static double
rec_raw(const char *path, long rows, long batch)
{
	sqlite3		*db = NULL;
	sqlite3_stmt	*ins = NULL;
	double		 t0, t = -1;
	long		 i;

	rec_unlink_db(path);
	if (sqlite3_open(path, &db) != SQLITE_OK ||
	    sqlite3_exec(db, "PRAGMA journal_mode = WAL;"
	    "PRAGMA synchronous = NORMAL;" REC_TABLE, NULL, NULL, NULL) !=
	    SQLITE_OK ||
	    sqlite3_prepare_v2(db, REC_INSERT, -1, &ins, NULL) != SQLITE_OK)
		goto out;
	t0 = rec_now_s();
	for (i = 0; i < rows; i++) {
		if (i % batch == 0 && sqlite3_exec(db, "BEGIN IMMEDIATE", NULL,
		    NULL, NULL) != SQLITE_OK)
			goto out;
		sqlite3_bind_int64(ins, 1, 1);
		sqlite3_bind_int64(ins, 2, i);
		sqlite3_bind_int64(ins, 3, (sqlite3_int64)i * 1000000);
		sqlite3_bind_double(ins, 4, rec_force_n(i));
#if STORE_SCHEMA_VERSION >= 3
		sqlite3_bind_int64(ins, 5, rec_rx_ns());
		sqlite3_bind_int64(ins, 6, 1);
#endif
		if (sqlite3_step(ins) != SQLITE_DONE)
			goto out;
		sqlite3_reset(ins);
		if ((i % batch == batch - 1 || i == rows - 1) &&
		    sqlite3_exec(db, "COMMIT", NULL, NULL, NULL) != SQLITE_OK)
			goto out;
	}
	t = rec_now_s() - t0;
out:
	if (t < 0)
		fprintf(stderr, "record: %s: %s\n", path, sqlite3_errmsg(db));
	sqlite3_finalize(ins);
	sqlite3_close(db);
	return t;
}

/* Through storage/store.h, as the daemon records. */
static double
rec_store(const char *path, long rows, long batch)
{
	struct store		*st = NULL;
	struct store_trial	 tr;
	char			 err[STORE_ERR_LEN];
	double			 t0, t = -1;
	int64_t			 cid, src = 0;
	long			 i;

	(void)src;
	rec_unlink_db(path);
	if (store_open(&st, path, err) == -1) {
		fprintf(stderr, "record: %s\n", err);
		return -1;
	}
	memset(&tr, 0, sizeof(tr));
	if (store_begin(st) == -1 ||
	    (cid = store_campaign_insert(st, "bench", "bench", "{}")) == -1)
		goto out;
	tr.st_campaign_id = cid;
	snprintf(tr.st_method, sizeof(tr.st_method), "direct");
	tr.st_speed_mm_s = 1;
	tr.st_depth_mm = 70;
	tr.st_hold_s = 30;
	if (store_trial_insert(st, &tr) == -1)
		goto out;
#if STORE_SCHEMA_VERSION >= 3
	if ((src = store_source(st, "bench", "bench-writer")) == -1)
		goto out;
#endif
	if (store_commit(st) == -1)
		goto out;
	t0 = rec_now_s();
	for (i = 0; i < rows; i++) {
		if (i % batch == 0 && store_begin(st) == -1)
			goto out;
#if STORE_SCHEMA_VERSION >= 3
		if (store_force(st, tr.st_id, (uint64_t)i, (int64_t)i * 1000000,
		    rec_force_n(i), rec_rx_ns(), src) != 0)
			goto out;
#else
		if (store_force(st, tr.st_id, (uint64_t)i, (int64_t)i * 1000000,
		    rec_force_n(i)) == -1)
			goto out;
#endif
		if ((i % batch == batch - 1 || i == rows - 1) &&
		    store_commit(st) == -1)
			goto out;
	}
	t = rec_now_s() - t0;
out:
	if (t < 0)
		fprintf(stderr, "record: %s: %s\n", path, store_errmsg(st));
	store_close(st);
	return t;
}

static int64_t
rec_q1(sqlite3 *db, const char *sql, double *real)
{
	sqlite3_stmt	*s = NULL;
	int64_t		 v = -1;

	if (sqlite3_prepare_v2(db, sql, -1, &s, NULL) == SQLITE_OK &&
	    sqlite3_step(s) == SQLITE_ROW) {
		v = sqlite3_column_int64(s, 0);
		if (real != NULL)
			*real = sqlite3_column_double(s, 0);
	} else
		fprintf(stderr, "record: %s: %s\n", sql, sqlite3_errmsg(db));
	sqlite3_finalize(s);
	return v;
}

static int
rec_e2e(const char *path)
{
	sqlite3	*db = NULL;
	int64_t	 rows, holes, gaps, shorts, lost;
	double	 wall = 0;

	if (sqlite3_open_v2(path, &db, SQLITE_OPEN_READONLY, NULL) !=
	    SQLITE_OK) {
		fprintf(stderr, "record: %s: %s\n", path, sqlite3_errmsg(db));
		sqlite3_close(db);
		return -1;
	}
	rows = rec_q1(db, "SELECT count(*) FROM force_samples", NULL);
	holes = rec_q1(db, "SELECT coalesce(sum(span - n), 0) FROM (SELECT"
	    " max(seq) - min(seq) + 1 span, count(*) n FROM force_samples"
	    " GROUP BY trial_id)", NULL);
	gaps = rec_q1(db, "SELECT count(*) FROM events WHERE kind ="
	    " 'force_gap'", NULL);
	shorts = rec_q1(db, "SELECT coalesce(sum(max(0, (t_end_ns - t_start_ns)"
	    " / 1000000 - (SELECT count(*) FROM force_samples f WHERE"
	    " f.trial_id = t.id))), 0) FROM trials t WHERE status ="
	    " 'completed'", NULL);
	(void)rec_q1(db, "SELECT (julianday(max(ended_at)) -"
	    " julianday(min(started_at))) * 86400.0 FROM trials WHERE"
	    " started_at IS NOT NULL", &wall);
	sqlite3_close(db);
	if (rows < 0 || holes < 0 || gaps < 0 || shorts < 0)
		return -1;
	lost = holes + gaps + shorts;
	printf("e2e.rows=%" PRId64 "\n", rows);
	printf("e2e.wall_s=%.3f\n", wall);
	printf("e2e.rows_per_s=%.0f\n", wall > 0 ? (double)rows / wall : 0);
	printf("e2e.lost=%" PRId64 "\n", lost);
	return 0;
}

int
main(int argc, char *argv[])
{
	const char	*dir = NULL, *e2e = NULL;
	char		 path[1024];
	double		 t, best[3];
	long		 rows = 317200;
	int		 ch, r, reps = 3;

	while ((ch = getopt(argc, argv, "d:e:n:r:")) != -1) {
		switch (ch) {
		case 'd':
			dir = optarg;
			break;
		case 'e':
			e2e = optarg;
			break;
		case 'n':
			rows = atol(optarg);
			break;
		case 'r':
			reps = atoi(optarg);
			break;
		default:
			goto usage;
		}
	}
	if (e2e != NULL)
		return rec_e2e(e2e) == 0 ? 0 : 1;
	if (dir == NULL || rows < 1)
		goto usage;
	best[0] = best[1] = best[2] = INFINITY;
	for (r = 0; r < (reps < 1 ? 1 : reps); r++) {
		snprintf(path, sizeof(path), "%s/raw.db", dir);
		if ((t = rec_raw(path, rows, 1000)) < 0)
			return 1;
		best[0] = fmin(best[0], t);
		if ((t = rec_raw(path, rows, 100)) < 0)
			return 1;
		best[1] = fmin(best[1], t);
		snprintf(path, sizeof(path), "%s/store.db", dir);
		if ((t = rec_store(path, rows, 100)) < 0)
			return 1;
		best[2] = fmin(best[2], t);
	}
	printf("rows=%ld\n", rows);
	printf("raw_1000.rows_per_s=%.0f\n", (double)rows / best[0]);
	printf("raw_100.rows_per_s=%.0f\n", (double)rows / best[1]);
	printf("store.rows_per_s=%.0f\n", (double)rows / best[2]);
	return 0;
usage:
	fprintf(stderr, "usage: record -d DIR [-n rows] [-r reps] | "
	    "record -e DB\n");
	return 2;
}
