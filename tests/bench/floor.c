/*
 * floor.c -- the recording floor, for tests/bench/run-bench: the rows a
 * campaign recorded (read from its database), written again
 *
 *   raw_rows_<P>  by the fastest plain SQLite program for the rows layout
 *		   (schema 5's three sample tables, no foreign keys, WAL,
 *		   synchronous=NORMAL, no autocheckpoint, 256-row INSERTs, one
 *		   transaction and one passive checkpoint per trial), page
 *		   size P = 4096, 16384, 65536;
 *   raw_blocks    by the same program for the blocks layout: one JSON text
 *		   row per 1000 force samples ([[seq,t_ns,force_n,rx_ns],..],
 *		   %.17g) behind a view force_samples with the same columns;
 *   store_direct  through storage/store.h on the calling thread, in the
 *		   daemon's 1 s grant windows, a commit every 20 ms of wall
 *		   time (the pattern of daemon/loop.c today);
 *   store_writer  through storage/writer.h: the windows handed to the
 *		   writer thread, a barrier at each trial's end (the
 *		   recording alone, as the daemon will do it); also the
 *		   owner thread's own time (what the main loop would pay).
 *
 * best of reps, each as <name>.s, <name>.rows_per_s, <name>.bytes; then
 * read.<layout>_ms, one trial's force series (the longest) as the daemon
 * and the README read it, best of 5; digest.<layout>: how many trials'
 * README digests (computed from the layout's force_samples relation, view
 * or table, with libcrypto) equal the source's trials.sha256.
 *
 *   floor -l SRC.db -d DIR [-r reps] [-c commit_ms]
 *
 * owner_s is the owner thread's time less its back-pressure waits (here
 * the rows come faster than any writer takes them).
 *
 * Owns its files in DIR.  Includes sqlite3.h: a floor must be SQLite
 * without our layer (STYLE.md 14 keeps the daemon's SQL in storage/).
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <openssl/evp.h>
#include <sqlite3.h>

#include "store.h"
#include "writer.h"

struct fl_disp {
	int64_t	seq, t_ns, rx_ns, src;
	double	x[STORE_NGRID], y[STORE_NGRID];
};

struct fl_state {
	int64_t	t_ns;
	double	pos[4], vel[4];
};

struct fl_trial {
	int64_t			 id, src, t0_ns;
	char			 sha[65];
	struct store_force_row	*f;
	size_t			 nf;
	struct fl_disp		*d;
	size_t			 nd;
	struct fl_state		*s;
	size_t			 ns;
};

static struct {
	struct fl_trial	*tr;
	size_t		 ntr;
	int64_t		 nforce, nrows;	/* force; all sample rows */
	struct writer_opts wo;
	double		 wait_s;	/* the owner's back-pressure waits */
} fl;

#define FL_CHUNK	256

static double
fl_now(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* CPU time of the whole process (every thread): less noisy than wall. */
static double
fl_cpu(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void
fl_unlink(const char *path)
{
	char	p[1100];

	(void)unlink(path);
	snprintf(p, sizeof(p), "%s-wal", path);
	(void)unlink(p);
	snprintf(p, sizeof(p), "%s-shm", path);
	(void)unlink(p);
}

/* Frames each commit appends to the WAL, summed (the WAL hook). */
static struct {
	int	last;
	double	frames;
} fl_wal;

static int
fl_wal_hook(void *arg, sqlite3 *db, const char *name, int frames)
{
	(void)arg;
	(void)db;
	(void)name;
	fl_wal.frames += frames >= fl_wal.last ? frames - fl_wal.last : frames;
	fl_wal.last = frames;
	return SQLITE_OK;
}

static long long
fl_bytes(const char *path)
{
	char	p[1100];
	FILE	*fp;
	long long n = 0;

	snprintf(p, sizeof(p), "%s", path);
	if ((fp = fopen(p, "rb")) != NULL) {
		fseek(fp, 0, SEEK_END);
		n = ftell(fp);
		fclose(fp);
	}
	return n;
}

/* --- the rows, from the source -------------------------------------------------- */

#define FL_GRID(p) \
	p "_1_1," p "_1_2," p "_1_3," p "_1_4," p "_1_5," p "_1_6," \
	p "_2_1," p "_2_2," p "_2_3," p "_2_4," p "_2_5," p "_2_6," \
	p "_3_1," p "_3_2," p "_3_3," p "_3_4," p "_3_5," p "_3_6," \
	p "_4_1," p "_4_2," p "_4_3," p "_4_4," p "_4_5," p "_4_6," \
	p "_5_1," p "_5_2," p "_5_3," p "_5_4," p "_5_5," p "_5_6"

static int
fl_load(const char *path)
{
	sqlite3		*db = NULL;
	sqlite3_stmt	*t = NULL, *f = NULL, *d = NULL, *s = NULL;
	struct fl_trial	*tr;
	size_t		 cap, i;
	int		 rc = -1, k;

	if (sqlite3_open_v2(path, &db, SQLITE_OPEN_READONLY, NULL) !=
	    SQLITE_OK ||
	    sqlite3_prepare_v2(db, "SELECT id, coalesce(sha256, ''),"
	    " coalesce(t_start_ns, 0), (SELECT count(*) FROM force_samples x"
	    " WHERE x.trial_id = trials.id) FROM trials WHERE t_start_ns IS"
	    " NOT NULL ORDER BY id", -1, &t, NULL) != SQLITE_OK ||
	    sqlite3_prepare_v2(db, "SELECT seq, t_ns, force_n, rx_ns,"
	    " coalesce(source_id, 0) FROM force_samples WHERE trial_id = ?1"
	    " ORDER BY seq", -1, &f, NULL) != SQLITE_OK ||
	    sqlite3_prepare_v2(db, "SELECT seq, t_ns, rx_ns, coalesce(source_id,"
	    " 0), " FL_GRID("x") "," FL_GRID("y") " FROM displacement_fields"
	    " WHERE trial_id = ?1 ORDER BY seq", -1, &d, NULL) != SQLITE_OK ||
	    sqlite3_prepare_v2(db, "SELECT t_ns, pos_0_mm, pos_1_mm, pos_2_mm,"
	    " pos_3_mm, vel_0_mm_s, vel_1_mm_s, vel_2_mm_s, vel_3_mm_s FROM"
	    " segment_states WHERE trial_id = ?1 ORDER BY rowid", -1, &s,
	    NULL) != SQLITE_OK)
		goto out;
	while (sqlite3_step(t) == SQLITE_ROW) {
		if ((tr = realloc(fl.tr, (fl.ntr + 1) * sizeof(*tr))) == NULL)
			goto out;
		fl.tr = tr;
		tr = &fl.tr[fl.ntr++];
		memset(tr, 0, sizeof(*tr));
		tr->id = sqlite3_column_int64(t, 0);
		snprintf(tr->sha, sizeof(tr->sha), "%s",
		    (const char *)sqlite3_column_text(t, 1));
		tr->t0_ns = sqlite3_column_int64(t, 2);
		cap = (size_t)sqlite3_column_int64(t, 3) + 1;
		if ((tr->f = malloc(cap * sizeof(*tr->f))) == NULL)
			goto out;
		sqlite3_bind_int64(f, 1, tr->id);
		while (sqlite3_step(f) == SQLITE_ROW && tr->nf < cap) {
			tr->f[tr->nf].fr_seq = (uint64_t)sqlite3_column_int64(f, 0);
			tr->f[tr->nf].fr_t_ns = sqlite3_column_int64(f, 1);
			tr->f[tr->nf].fr_force_n = sqlite3_column_double(f, 2);
			tr->f[tr->nf].fr_rx_ns = sqlite3_column_int64(f, 3);
			tr->src = sqlite3_column_int64(f, 4);
			tr->nf++;
		}
		sqlite3_reset(f);
		sqlite3_bind_int64(d, 1, tr->id);
		cap = 0;
		while (sqlite3_step(d) == SQLITE_ROW) {
			if (tr->nd == cap) {
				struct fl_disp *nd;

				cap = cap ? cap * 2 : 1024;
				if ((nd = realloc(tr->d, cap * sizeof(*nd))) ==
				    NULL)
					goto out;
				tr->d = nd;
			}
			tr->d[tr->nd].seq = sqlite3_column_int64(d, 0);
			tr->d[tr->nd].t_ns = sqlite3_column_int64(d, 1);
			tr->d[tr->nd].rx_ns = sqlite3_column_int64(d, 2);
			tr->d[tr->nd].src = sqlite3_column_int64(d, 3);
			for (k = 0; k < STORE_NGRID; k++) {
				tr->d[tr->nd].x[k] = sqlite3_column_double(d, 4 + k);
				tr->d[tr->nd].y[k] = sqlite3_column_double(d,
				    4 + STORE_NGRID + k);
			}
			tr->nd++;
		}
		sqlite3_reset(d);
		sqlite3_bind_int64(s, 1, tr->id);
		cap = 0;
		while (sqlite3_step(s) == SQLITE_ROW) {
			if (tr->ns == cap) {
				struct fl_state *ns;

				cap = cap ? cap * 2 : 1024;
				if ((ns = realloc(tr->s, cap * sizeof(*ns))) ==
				    NULL)
					goto out;
				tr->s = ns;
			}
			tr->s[tr->ns].t_ns = sqlite3_column_int64(s, 0);
			for (k = 0; k < 4; k++) {
				tr->s[tr->ns].pos[k] = sqlite3_column_double(s,
				    1 + k);
				tr->s[tr->ns].vel[k] = sqlite3_column_double(s,
				    5 + k);
			}
			tr->ns++;
		}
		sqlite3_reset(s);
		fl.nforce += (int64_t)tr->nf;
		fl.nrows += (int64_t)(tr->nf + tr->nd + tr->ns);
	}
	for (i = 0; i < fl.ntr; i++)
		if (fl.tr[i].src <= 0)
			fl.tr[i].src = 1;
	rc = fl.ntr > 0 ? 0 : -1;
out:
	if (rc == -1)
		fprintf(stderr, "floor: %s: %s\n", path, sqlite3_errmsg(db));
	sqlite3_finalize(t);
	sqlite3_finalize(f);
	sqlite3_finalize(d);
	sqlite3_finalize(s);
	sqlite3_close(db);
	return rc;
}

/* --- the raw programs ------------------------------------------------------------ */

#define FL_GRIDDEF(p) \
	p "_1_1 REAL," p "_1_2 REAL," p "_1_3 REAL," p "_1_4 REAL," p "_1_5 REAL," p "_1_6 REAL," \
	p "_2_1 REAL," p "_2_2 REAL," p "_2_3 REAL," p "_2_4 REAL," p "_2_5 REAL," p "_2_6 REAL," \
	p "_3_1 REAL," p "_3_2 REAL," p "_3_3 REAL," p "_3_4 REAL," p "_3_5 REAL," p "_3_6 REAL," \
	p "_4_1 REAL," p "_4_2 REAL," p "_4_3 REAL," p "_4_4 REAL," p "_4_5 REAL," p "_4_6 REAL," \
	p "_5_1 REAL," p "_5_2 REAL," p "_5_3 REAL," p "_5_4 REAL," p "_5_5 REAL," p "_5_6 REAL,"
#define FL_DISP_COLS "trial_id, seq, t_ns, " FL_GRID("x") "," FL_GRID("y") \
	", rx_ns, source_id"
#define FL_TABLES_REST \
	"CREATE TABLE displacement_fields (trial_id INTEGER NOT NULL," \
	" seq INTEGER NOT NULL, t_ns INTEGER NOT NULL," \
	FL_GRIDDEF("x") FL_GRIDDEF("y") \
	" rx_ns INTEGER, source_id INTEGER, PRIMARY KEY (trial_id, seq))" \
	" WITHOUT ROWID;" \
	"CREATE TABLE segment_states (trial_id INTEGER NOT NULL," \
	" t_ns INTEGER NOT NULL, pos_0_mm REAL, pos_1_mm REAL, pos_2_mm REAL," \
	" pos_3_mm REAL, vel_0_mm_s REAL, vel_1_mm_s REAL, vel_2_mm_s REAL," \
	" vel_3_mm_s REAL);" \
	"CREATE INDEX segment_states_trial ON segment_states (trial_id, t_ns);"
#define FL_ROWS_TABLE \
	"CREATE TABLE force_samples (trial_id INTEGER NOT NULL," \
	" seq INTEGER NOT NULL, t_ns INTEGER NOT NULL, force_n REAL NOT NULL," \
	" rx_ns INTEGER, source_id INTEGER, PRIMARY KEY (trial_id, seq))" \
	" WITHOUT ROWID;"
/* The blocks layout: the same relation, as a view. */
#define FL_BLOCKS_TABLE \
	"CREATE TABLE force_blocks (trial_id INTEGER NOT NULL," \
	" seq0 INTEGER NOT NULL, source_id INTEGER, data TEXT NOT NULL," \
	" PRIMARY KEY (trial_id, seq0)) WITHOUT ROWID;" \
	"CREATE VIEW force_samples (trial_id, seq, t_ns, force_n, rx_ns," \
	" source_id) AS SELECT b.trial_id, j.value ->> 0, j.value ->> 1," \
	" j.value ->> 2, j.value ->> 3, b.source_id" \
	" FROM force_blocks b, json_each(b.data) j;"

static int
fl_exec(sqlite3 *db, const char *sql)
{
	if (sqlite3_exec(db, sql, NULL, NULL, NULL) == SQLITE_OK)
		return 0;
	fprintf(stderr, "floor: %.60s: %s\n", sql, sqlite3_errmsg(db));
	return -1;
}

/* "INSERT ... VALUES" + n row groups of the ?1 trial, ?2 source form. */
static char *
fl_force_sql(size_t n)
{
	size_t	cap = 160 + n * 48, len = 0, i;
	char	*sql = malloc(cap);

	if (sql == NULL)
		return NULL;
	len += (size_t)snprintf(sql, cap, "INSERT INTO force_samples (trial_id,"
	    " seq, t_ns, force_n, rx_ns, source_id) VALUES ");
	for (i = 0; i < n; i++)
		len += (size_t)snprintf(sql + len, cap - len, "%s(?1,?%zu,?%zu,"
		    "?%zu,?%zu,?2)", i ? "," : "", 3 + 4 * i, 4 + 4 * i,
		    5 + 4 * i, 6 + 4 * i);
	return sql;
}

static void
fl_bind_force(sqlite3_stmt *s, const struct fl_trial *tr,
    const struct store_force_row *r, size_t n)
{
	size_t	i;
	int	p = 3;

	sqlite3_bind_int64(s, 1, tr->id);
	sqlite3_bind_int64(s, 2, tr->src);
	for (i = 0; i < n; i++) {
		sqlite3_bind_int64(s, p++, (sqlite3_int64)r[i].fr_seq);
		sqlite3_bind_int64(s, p++, r[i].fr_t_ns);
		sqlite3_bind_double(s, p++, r[i].fr_force_n);
		sqlite3_bind_int64(s, p++, r[i].fr_rx_ns);
	}
}

/* Append "%.17g"-exact JSON for rows [i, i + n) to buf. */
static size_t
fl_block_json(char *buf, size_t cap, const struct store_force_row *r,
    size_t n)
{
	size_t	len = 0, i;

	buf[len++] = '[';
	for (i = 0; i < n && len + 96 < cap; i++)
		len += (size_t)snprintf(buf + len, cap - len, "%s[%" PRIu64
		    ",%" PRId64 ",%.17g,%" PRId64 "]", i ? "," : "",
		    r[i].fr_seq, r[i].fr_t_ns, r[i].fr_force_n, r[i].fr_rx_ns);
	buf[len++] = ']';
	buf[len] = '\0';
	return len;
}

/*
 * The fastest raw program for a layout.  rt != 0: the real-time pattern
 * instead, the first trial only, a commit every 20 force rows (20 ms of
 * rig time at 1 kHz), *wal_bytes the WAL written.  @retval seconds, or -1
 */
static double
fl_raw_rt(const char *path, int page, int blocks, int rt, double *wal_bytes);

static double
fl_raw(const char *path, int page, int blocks)
{
	return fl_raw_rt(path, page, blocks, 0, NULL);
}

static double
fl_raw_rt(const char *path, int page, int blocks, int rt, double *wal_bytes)
{
	sqlite3		*db = NULL;
	sqlite3_stmt	*fk = NULL, *f1 = NULL, *d = NULL, *s = NULL, *b = NULL;
	char		 sql[256], *q, *json = NULL;
	double		 t0, t = -1;
	size_t		 i, j, n;
	int		 k, p;

	fl_unlink(path);
	snprintf(sql, sizeof(sql), "PRAGMA page_size = %d;", page);
	if (sqlite3_open(path, &db) != SQLITE_OK || fl_exec(db, sql) == -1 ||
	    fl_exec(db, "PRAGMA journal_mode = WAL; PRAGMA synchronous = NORMAL;"
	    "PRAGMA cache_size = -16384; PRAGMA wal_autocheckpoint = 0;") == -1 ||
	    fl_exec(db, blocks ? FL_BLOCKS_TABLE FL_TABLES_REST :
	    FL_ROWS_TABLE FL_TABLES_REST) == -1)
		goto out;
	fl_wal.last = 0;
	fl_wal.frames = 0;
	sqlite3_wal_hook(db, fl_wal_hook, NULL);
	if (blocks) {
		if (sqlite3_prepare_v3(db, "INSERT INTO force_blocks VALUES"
		    " (?1, ?2, ?3, ?4)", -1, SQLITE_PREPARE_PERSISTENT, &b,
		    NULL) != SQLITE_OK ||
		    (json = malloc(1000 * 96 + 16)) == NULL)
			goto out;
	} else {
		if ((q = fl_force_sql(FL_CHUNK)) == NULL)
			goto out;
		k = sqlite3_prepare_v3(db, q, -1, SQLITE_PREPARE_PERSISTENT,
		    &fk, NULL);
		free(q);
		if (k != SQLITE_OK || (q = fl_force_sql(1)) == NULL)
			goto out;
		k = sqlite3_prepare_v3(db, q, -1, SQLITE_PREPARE_PERSISTENT,
		    &f1, NULL);
		free(q);
		if (k != SQLITE_OK)
			goto out;
	}
	if (rt && f1 == NULL) {
		if ((q = fl_force_sql(1)) == NULL)
			goto out;
		k = sqlite3_prepare_v3(db, q, -1, SQLITE_PREPARE_PERSISTENT,
		    &f1, NULL);
		free(q);
		if (k != SQLITE_OK)
			goto out;
	}
	if (sqlite3_prepare_v3(db, "INSERT INTO displacement_fields ("
	    FL_DISP_COLS ") VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,"
	    "?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,"
	    "?,?,?,?,?,?,?,?,?,?,?,?)", -1, SQLITE_PREPARE_PERSISTENT, &d,
	    NULL) != SQLITE_OK ||
	    sqlite3_prepare_v3(db, "INSERT INTO segment_states VALUES (?,?,?,?,"
	    "?,?,?,?,?,?)", -1, SQLITE_PREPARE_PERSISTENT, &s, NULL) !=
	    SQLITE_OK)
		goto out;
	t0 = fl_now();
	for (i = 0; i < (rt ? 1 : fl.ntr); i++) {
		const struct fl_trial *tr = &fl.tr[i];

		if (fl_exec(db, "BEGIN IMMEDIATE") == -1)
			goto out;
		for (j = 0; j < tr->nf; j += n) {
			if (rt && j > 0 && j % 20 == 0) {
				if (fl_exec(db, "COMMIT") == -1 ||
				    (j % 20000 == 0 && sqlite3_wal_checkpoint_v2(
				    db, NULL, SQLITE_CHECKPOINT_PASSIVE, NULL,
				    NULL) != SQLITE_OK) ||
				    fl_exec(db, "BEGIN IMMEDIATE") == -1)
					goto out;
			}
			if (rt) {
				n = 1;
				fl_bind_force(f1, tr, tr->f + j, n);
				k = sqlite3_step(f1);
				sqlite3_reset(f1);
			} else if (blocks) {
				n = tr->nf - j < 1000 ? tr->nf - j : 1000;
				size_t len = fl_block_json(json, 1000 * 96 + 16,
				    tr->f + j, n);
				sqlite3_bind_int64(b, 1, tr->id);
				sqlite3_bind_int64(b, 2,
				    (sqlite3_int64)tr->f[j].fr_seq);
				sqlite3_bind_int64(b, 3, tr->src);
				sqlite3_bind_text(b, 4, json, (int)len,
				    SQLITE_STATIC);
				k = sqlite3_step(b);
				sqlite3_reset(b);
			} else if (tr->nf - j >= FL_CHUNK) {
				n = FL_CHUNK;
				fl_bind_force(fk, tr, tr->f + j, n);
				k = sqlite3_step(fk);
				sqlite3_reset(fk);
			} else {
				n = 1;
				fl_bind_force(f1, tr, tr->f + j, n);
				k = sqlite3_step(f1);
				sqlite3_reset(f1);
			}
			if (k != SQLITE_DONE)
				goto out;
		}
		for (j = 0; j < tr->nd; j++) {
			const struct fl_disp *r = &tr->d[j];

			p = 1;
			sqlite3_bind_int64(d, p++, tr->id);
			sqlite3_bind_int64(d, p++, r->seq);
			sqlite3_bind_int64(d, p++, r->t_ns);
			for (k = 0; k < STORE_NGRID; k++)
				sqlite3_bind_double(d, p++, r->x[k]);
			for (k = 0; k < STORE_NGRID; k++)
				sqlite3_bind_double(d, p++, r->y[k]);
			sqlite3_bind_int64(d, p++, r->rx_ns);
			sqlite3_bind_int64(d, p++, r->src);
			k = sqlite3_step(d);
			sqlite3_reset(d);
			if (k != SQLITE_DONE)
				goto out;
		}
		for (j = 0; j < tr->ns; j++) {
			const struct fl_state *r = &tr->s[j];

			sqlite3_bind_int64(s, 1, tr->id);
			sqlite3_bind_int64(s, 2, r->t_ns);
			for (k = 0; k < 4; k++) {
				sqlite3_bind_double(s, 3 + k, r->pos[k]);
				sqlite3_bind_double(s, 7 + k, r->vel[k]);
			}
			k = sqlite3_step(s);
			sqlite3_reset(s);
			if (k != SQLITE_DONE)
				goto out;
		}
		if (fl_exec(db, "COMMIT") == -1 ||
		    sqlite3_wal_checkpoint_v2(db, NULL,
		    SQLITE_CHECKPOINT_PASSIVE, NULL, NULL) != SQLITE_OK)
			goto out;
	}
	t = fl_now() - t0;
	if (wal_bytes != NULL)
		*wal_bytes = fl_wal.frames * page;
out:
	if (t < 0)
		fprintf(stderr, "floor: raw %s: %s\n", path, sqlite3_errmsg(db));
	free(json);
	sqlite3_finalize(fk);
	sqlite3_finalize(f1);
	sqlite3_finalize(d);
	sqlite3_finalize(s);
	sqlite3_finalize(b);
	sqlite3_close(db);
	return t;
}

/* --- through our layer ------------------------------------------------------------- */

static int64_t
fl_insert_trial(struct store *st, void *arg)
{
	struct store_trial	tr;

	(void)arg;
	memset(&tr, 0, sizeof(tr));
	tr.st_campaign_id = 1;
	tr.st_seq = *(int *)arg;
	snprintf(tr.st_method, sizeof(tr.st_method), "direct");
	tr.st_speed_mm_s = 1;
	tr.st_depth_mm = 70;
	tr.st_hold_s = 30;
	return store_trial_insert(st, &tr) == -1 ? -1 : tr.st_id;
}

struct fl_finish {
	int64_t	id, t_end_ns;
};

static int64_t
fl_finish_trial(struct store *st, void *arg)
{
	const struct fl_finish	*a = arg;

	return store_trial_finish(st, a->id, "completed", NULL, a->t_end_ns,
	    NULL);
}

/*
 * Through the store: writer != 0 on the writer thread, else on this one
 * with the loop's 20 ms commits.  *owner_s: this thread's time in the
 * store or writer calls (barrier waits excluded).
 * @retval seconds, or -1
 */
static double
fl_store(const char *path, int use_writer, double *owner_s)
{
	struct store		*st = NULL;
	struct writer		*w = NULL;
	struct fl_finish	 fin;
	char			 err[STORE_ERR_LEN];
	double			 t0, t = -1, tx = 0, ow = 0, a;
	int64_t			 id, src, end;
	size_t			 i, jf, jd, js, n;
	int			 seq;

	fl_unlink(path);
	fl.wait_s = 0;
	if (store_open(&st, path, err) == -1) {
		fprintf(stderr, "floor: %s\n", err);
		return -1;
	}
	if (store_begin(st) == -1 ||
	    store_campaign_insert(st, "floor", NULL, "{}") != 1 ||
	    (src = store_source(st, "sim0", "floor")) <= 0 ||
	    store_commit(st) == -1)
		goto out;
	if (use_writer && writer_open(&w, st, &fl.wo) == -1)
		goto out;
	t0 = fl_now();
	for (i = 0; i < fl.ntr; i++) {
		const struct fl_trial *tr = &fl.tr[i];

		seq = (int)i;
		a = fl_now();
		if (w != NULL) {
			if (writer_call_sync(w, fl_insert_trial, &seq,
			    sizeof(seq), 10000, &id) != 0)
				goto out;
		} else if (store_begin(st) == -1 ||
		    (id = fl_insert_trial(st, &seq)) == -1)
			goto out;
		/* 1 s grant windows of rig time, as the loop hands them. */
		jf = jd = js = 0;
		for (end = tr->t0_ns + 1000000000; jf < tr->nf || jd < tr->nd ||
		    js < tr->ns; end += 1000000000) {
			for (n = jf; n < tr->nf && tr->f[n].fr_t_ns <= end; n++)
				;
			if (w != NULL) {
				if (writer_force(w, id, src, tr->f + jf,
				    n - jf) == -1)
					goto out;
			} else if (store_begin(st) == -1 ||
			    store_force_rows(st, id, src, tr->f + jf, n - jf) ==
			    -1)
				goto out;
			jf = n;
			for (; jd < tr->nd && tr->d[jd].t_ns <= end; jd++) {
				const struct fl_disp *r = &tr->d[jd];

				if ((w != NULL ? writer_displacement(w, id,
				    (uint64_t)r->seq, r->t_ns, r->x, r->y,
				    r->rx_ns, src) : store_displacement(st, id,
				    (uint64_t)r->seq, r->t_ns, r->x, r->y,
				    r->rx_ns, src)) == -1)
					goto out;
			}
			for (; js < tr->ns && tr->s[js].t_ns <= end; js++) {
				const struct fl_state *r = &tr->s[js];

				if ((w != NULL ? writer_segment_state(w, id,
				    r->t_ns, r->pos, r->vel) :
				    store_segment_state(st, id, r->t_ns, r->pos,
				    r->vel)) == -1)
					goto out;
			}
			if (w != NULL) {
				if (writer_submit(w, 0) == -1)
					goto out;
			} else if (fl_now() - tx >= 0.020) {
				if (store_commit(st) == -1)
					goto out;
				tx = fl_now();
			}
		}
		fin.id = id;
		fin.t_end_ns = end;
		if (w != NULL) {
			if (writer_call(w, fl_finish_trial, &fin,
			    sizeof(fin)) == -1)
				goto out;
			ow += fl_now() - a;
			/* The trial's end is answered once committed. */
			if (writer_barrier(w, 10000) != 0)
				goto out;
		} else {
			if (fl_finish_trial(st, &fin) == -1 ||
			    store_commit(st) == -1)
				goto out;
			ow += fl_now() - a;
		}
	}
	if (w != NULL) {
		struct writer_stats	ws;

		writer_stats(w, &ws);
		fl.wait_s = (double)ws.ws_wait_us * 1e-6;
		if (writer_close(w) == -1)
			goto out;
		w = NULL;
	}
	t = fl_now() - t0;
	*owner_s = ow - fl.wait_s;
out:
	if (t < 0)
		fprintf(stderr, "floor: store %s: %s\n", path, store_errmsg(st));
	if (w != NULL) {
		char	msg[WRITER_ERR_LEN];

		if (writer_error(w, msg) > 0)
			fprintf(stderr, "floor: %s\n", msg);
		(void)writer_close(w);
	}
	store_close(st);
	return t;
}

/* --- reading back --------------------------------------------------------------- */

/* One trial's force series as the daemon reads it.  @retval ms, or -1 */
static double
fl_read(const char *path, int64_t id, size_t want)
{
	sqlite3		*db = NULL;
	sqlite3_stmt	*s = NULL;
	double		 t0, best = -1, sum;
	size_t		 n;
	int		 r;

	if (sqlite3_open_v2(path, &db, SQLITE_OPEN_READONLY, NULL) !=
	    SQLITE_OK || sqlite3_prepare_v2(db, "SELECT t_ns, force_n FROM"
	    " force_samples WHERE trial_id = ?1 ORDER BY seq", -1, &s, NULL) !=
	    SQLITE_OK)
		goto out;
	for (r = 0; r < 5; r++) {
		t0 = fl_now();
		sqlite3_bind_int64(s, 1, id);
		for (n = 0, sum = 0; sqlite3_step(s) == SQLITE_ROW; n++)
			sum += sqlite3_column_double(s, 1) +
			    (double)sqlite3_column_int64(s, 0);
		sqlite3_reset(s);
		t0 = (fl_now() - t0) * 1e3;
		if (n != want || !isfinite(sum))
			goto out;
		if (best < 0 || t0 < best)
			best = t0;
	}
out:
	if (best < 0)
		fprintf(stderr, "floor: read %s: %s\n", path, sqlite3_errmsg(db));
	sqlite3_finalize(s);
	sqlite3_close(db);
	return best;
}

static void
fl_hash_u64(EVP_MD_CTX *c, uint64_t v)
{
	uint8_t	b[8];
	int	i;

	for (i = 0; i < 8; i++)
		b[i] = (uint8_t)(v >> (56 - 8 * i));
	EVP_DigestUpdate(c, b, 8);
}

static void
fl_hex(EVP_MD_CTX *c, char out[65])
{
	unsigned char	md[32];
	unsigned int	n = 0, i;

	EVP_DigestFinal_ex(c, md, &n);
	for (i = 0; i < 32; i++)
		snprintf(out + 2 * i, 3, "%02x", md[i]);
}

/* Trials whose README digest, from this file's relations, is the source's. */
static int
fl_digests(const char *path, int renumbered)
{
	sqlite3		*db = NULL;
	sqlite3_stmt	*f = NULL, *d = NULL;
	EVP_MD_CTX	*hf = EVP_MD_CTX_new(), *hd = EVP_MD_CTX_new(),
			*ha = EVP_MD_CTX_new();
	char		 xf[65], xd[65], xa[65];
	double		 v;
	uint64_t	 u;
	size_t		 i;
	int		 k, ok = 0;

	if (sqlite3_open_v2(path, &db, SQLITE_OPEN_READONLY, NULL) !=
	    SQLITE_OK || sqlite3_prepare_v2(db, "SELECT seq, t_ns, force_n FROM"
	    " force_samples WHERE trial_id = ?1 ORDER BY seq", -1, &f, NULL) !=
	    SQLITE_OK || sqlite3_prepare_v2(db, "SELECT seq, t_ns, "
	    FL_GRID("x") "," FL_GRID("y") " FROM displacement_fields WHERE"
	    " trial_id = ?1 ORDER BY seq", -1, &d, NULL) != SQLITE_OK) {
		fprintf(stderr, "floor: digest %s: %s\n", path,
		    sqlite3_errmsg(db));
		ok = -1;
		goto out;
	}
	for (i = 0; i < fl.ntr; i++) {
		EVP_DigestInit_ex(hf, EVP_sha256(), NULL);
		EVP_DigestInit_ex(hd, EVP_sha256(), NULL);
		EVP_DigestInit_ex(ha, EVP_sha256(), NULL);
		sqlite3_bind_int64(f, 1, renumbered ? (int64_t)i + 1 :
		    fl.tr[i].id);
		while (sqlite3_step(f) == SQLITE_ROW) {
			fl_hash_u64(hf, (uint64_t)sqlite3_column_int64(f, 0));
			fl_hash_u64(hf, (uint64_t)sqlite3_column_int64(f, 1));
			v = sqlite3_column_double(f, 2);
			memcpy(&u, &v, 8);
			fl_hash_u64(hf, u);
		}
		sqlite3_reset(f);
		sqlite3_bind_int64(d, 1, renumbered ? (int64_t)i + 1 :
		    fl.tr[i].id);
		while (sqlite3_step(d) == SQLITE_ROW) {
			for (k = 0; k < 2 + 2 * STORE_NGRID; k++) {
				if (k < 2)
					u = (uint64_t)sqlite3_column_int64(d, k);
				else {
					v = sqlite3_column_double(d, k);
					memcpy(&u, &v, 8);
				}
				fl_hash_u64(hd, u);
			}
		}
		sqlite3_reset(d);
		fl_hex(hf, xf);
		fl_hex(hd, xd);
		EVP_DigestUpdate(ha, xf, 64);
		EVP_DigestUpdate(ha, xd, 64);
		fl_hex(ha, xa);
		ok += strcmp(xa, fl.tr[i].sha) == 0;
	}
out:
	EVP_MD_CTX_free(hf);
	EVP_MD_CTX_free(hd);
	EVP_MD_CTX_free(ha);
	sqlite3_finalize(f);
	sqlite3_finalize(d);
	sqlite3_close(db);
	return ok;
}

static void
fl_put(const char *name, double s, double cpu, const char *path)
{
	printf("%s.s=%.4f\n", name, s);
	printf("%s.cpu_s=%.4f\n", name, cpu);
	printf("%s.rows_per_s=%.0f\n", name, (double)fl.nrows / s);
	if (path != NULL)
		printf("%s.bytes=%lld\n", name, fl_bytes(path));
}

int
main(int argc, char *argv[])
{
	static const int	 pages[] = { 4096, 16384, 65536 };
	const char		*src = NULL, *dir = NULL;
	char			 path[1024], name[64];
	double			 t, ow, c0, best[6], cbest[6], obest[2];
	size_t			 i, longest = 0;
	int			 ch, r, reps = 3, k;

	while ((ch = getopt(argc, argv, "c:l:d:r:")) != -1) {
		switch (ch) {
		case 'c':
			fl.wo.wo_commit_ms = atoi(optarg);
			break;
		case 'l':
			src = optarg;
			break;
		case 'd':
			dir = optarg;
			break;
		case 'r':
			reps = atoi(optarg);
			break;
		default:
			goto usage;
		}
	}
	if (src == NULL || dir == NULL)
		goto usage;
	store_library_init();
	if (fl_load(src) == -1)
		return 1;
	for (i = 0; i < fl.ntr; i++)
		if (fl.tr[i].nf > fl.tr[longest].nf)
			longest = i;
	printf("trials=%zu\nforce_rows=%" PRId64 "\nrows=%" PRId64 "\n",
	    fl.ntr, fl.nforce, fl.nrows);
	for (k = 0; k < 6; k++)
		best[k] = cbest[k] = INFINITY;
	obest[0] = obest[1] = INFINITY;
	/* Interleaved, so that the machine's noise falls on all alike. */
	for (r = 0; r < (reps < 1 ? 1 : reps); r++) {
		for (k = 0; k < 3; k++) {
			snprintf(path, sizeof(path), "%s/raw_rows_%d.db", dir,
			    pages[k]);
			c0 = fl_cpu();
			if ((t = fl_raw(path, pages[k], 0)) < 0)
				return 1;
			best[k] = fmin(best[k], t);
			cbest[k] = fmin(cbest[k], fl_cpu() - c0);
		}
		snprintf(path, sizeof(path), "%s/raw_blocks.db", dir);
		c0 = fl_cpu();
		if ((t = fl_raw(path, 16384, 1)) < 0)
			return 1;
		best[3] = fmin(best[3], t);
		cbest[3] = fmin(cbest[3], fl_cpu() - c0);
		snprintf(path, sizeof(path), "%s/store_direct.db", dir);
		c0 = fl_cpu();
		if ((t = fl_store(path, 0, &ow)) < 0)
			return 1;
		best[4] = fmin(best[4], t);
		cbest[4] = fmin(cbest[4], fl_cpu() - c0);
		obest[0] = fmin(obest[0], ow);
		snprintf(path, sizeof(path), "%s/store_writer.db", dir);
		c0 = fl_cpu();
		if ((t = fl_store(path, 1, &ow)) < 0)
			return 1;
		best[5] = fmin(best[5], t);
		cbest[5] = fmin(cbest[5], fl_cpu() - c0);
		obest[1] = fmin(obest[1], ow);
	}
	for (k = 0; k < 3; k++) {
		snprintf(name, sizeof(name), "raw_rows_%d", pages[k]);
		snprintf(path, sizeof(path), "%s/raw_rows_%d.db", dir, pages[k]);
		fl_put(name, best[k], cbest[k], path);
	}
	snprintf(path, sizeof(path), "%s/raw_blocks.db", dir);
	fl_put("raw_blocks", best[3], cbest[3], path);
	snprintf(path, sizeof(path), "%s/store_direct.db", dir);
	fl_put("store_direct", best[4], cbest[4], path);
	printf("store_direct.owner_s=%.4f\n", obest[0]);
	snprintf(path, sizeof(path), "%s/store_writer.db", dir);
	fl_put("store_writer", best[5], cbest[5], path);
	printf("store_writer.owner_s=%.4f\n", obest[1]);
	/* The real-time pattern per page size: CPU and WAL per rig second. */
	for (k = 0; k < 3; k++) {
		double	wal = 0, rig = (double)fl.tr[0].nf / 1000, cb = INFINITY;

		snprintf(path, sizeof(path), "%s/rt_%d.db", dir, pages[k]);
		for (r = 0; r < (reps < 1 ? 1 : reps); r++) {
			c0 = fl_cpu();
			if (fl_raw_rt(path, pages[k], 0, 1, &wal) < 0)
				return 1;
			cb = fmin(cb, fl_cpu() - c0);
		}
		printf("rt_%d.cpu_ms_per_rig_s=%.3f\n", pages[k], cb * 1e3 /
		    rig);
		printf("rt_%d.wal_kib_per_rig_s=%.1f\n", pages[k], wal / 1024 /
		    rig);
	}
	/* Reading one trial back, and the digests, per layout. */
	snprintf(path, sizeof(path), "%s/raw_rows_16384.db", dir);
	printf("read.rows_ms=%.2f\n", fl_read(path, fl.tr[longest].id,
	    fl.tr[longest].nf));
	printf("digest.rows=%d\n", fl_digests(path, 0));
	snprintf(path, sizeof(path), "%s/raw_blocks.db", dir);
	printf("read.blocks_ms=%.2f\n", fl_read(path, fl.tr[longest].id,
	    fl.tr[longest].nf));
	printf("digest.blocks=%d\n", fl_digests(path, 0));
	snprintf(path, sizeof(path), "%s/store_writer.db", dir);
	printf("digest.store_writer=%d\n", fl_digests(path, 1));
	printf("read.trial_rows=%zu\n", fl.tr[longest].nf);
	/* Leave nothing behind: these files are large. */
	for (k = 0; k < 3; k++) {
		snprintf(path, sizeof(path), "%s/raw_rows_%d.db", dir, pages[k]);
		fl_unlink(path);
		snprintf(path, sizeof(path), "%s/rt_%d.db", dir, pages[k]);
		fl_unlink(path);
	}
	snprintf(path, sizeof(path), "%s/raw_blocks.db", dir);
	fl_unlink(path);
	snprintf(path, sizeof(path), "%s/store_direct.db", dir);
	fl_unlink(path);
	snprintf(path, sizeof(path), "%s/store_writer.db", dir);
	fl_unlink(path);
	return 0;
usage:
	fprintf(stderr, "usage: floor -l SRC.db -d DIR [-r reps]\n");
	return 2;
}
