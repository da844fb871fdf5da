/*
 * query.c -- the API's read-only SQL: a read-only connection, every
 * statement of query_sql[] prepared once, and a row cursor over them.
 *
 * Owns struct query.  Design notes:
 * (1) The connection is opened with SQLITE_OPEN_READONLY beside the
 *     daemon's writer; WAL gives each query a consistent snapshot that
 *     begins at the first query_step() and ends at its reset, so a query
 *     never sees half of a batch.
 * (2) Statements are reset as soon as they are done (query_step() returning
 *     0, query_end(), the next query_start()), so no read transaction
 *     outlives its request and checkpoints are not held back.
 * (3) Time windows default to the whole series (INT64_MIN..INT64_MAX) and
 *     decimation keeps every stride-th row by the series' own sequence
 *     number; stride 1 keeps all.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sqlite3.h>

#include "query.h"

#define QUERY_GRID(p) \
	p "_1_1," p "_1_2," p "_1_3," p "_1_4," p "_1_5," p "_1_6," \
	p "_2_1," p "_2_2," p "_2_3," p "_2_4," p "_2_5," p "_2_6," \
	p "_3_1," p "_3_2," p "_3_3," p "_3_4," p "_3_5," p "_3_6," \
	p "_4_1," p "_4_2," p "_4_3," p "_4_4," p "_4_5," p "_4_6," \
	p "_5_1," p "_5_2," p "_5_3," p "_5_4," p "_5_5," p "_5_6"

/* A campaign's trials: its own and, split over a lab's rigs, its children's. */
#define QUERY_OF_CAMPAIGN(col, id) \
	" (" col " = " id " OR " col " IN (SELECT k.id FROM campaigns k" \
	" WHERE k.parent_id = " id "))"

#define QUERY_CAMPAIGN_COLS \
	"id, name, operator, status, reason, created_at, started_at," \
	" ended_at," \
	" (SELECT count(*) FROM trials t WHERE" \
	QUERY_OF_CAMPAIGN("t.campaign_id", "c.id") ")" \
	"  AS trials_total," \
	" (SELECT count(*) FROM trials t WHERE" \
	QUERY_OF_CAMPAIGN("t.campaign_id", "c.id") " AND" \
	"  t.status = 'completed') AS trials_completed," \
	" parent_id, rig_id"

#define QUERY_TRIAL_COLS \
	"id, campaign_id, seq, method_idx, method, speed_mm_s, stroke_mm," \
	" depth_mm, hold_s, status, phase, reason, sample_id, rig_id, tare_n," \
	" t_start_ns, t_insert_ns, t_hold_ns, t_retract_ns, t_end_ns, n_force," \
	" peak_force_n, work_mj, x53_peak_mm, x53_relax_mm, x53_plateau_mm," \
	" t_cut_ns, t_relax_ns, started_at, ended_at, expected_samples," \
	" complete, gaps AS gaps_json, sha256, flags"

#define QUERY_TRIAL_WHERE \
	" WHERE (?1 IS NULL OR" QUERY_OF_CAMPAIGN("campaign_id", "?1") ")" \
	" AND (?2 IS NULL OR method = ?2) AND (?3 IS NULL OR status = ?3)"

static const char *const query_sql[QUERY_N] = {
	[QUERY_CAMPAIGNS] =
	    "SELECT " QUERY_CAMPAIGN_COLS " FROM campaigns c"
	    " WHERE (?1 IS NULL OR status = ?1) ORDER BY id LIMIT ?2 OFFSET ?3",
	[QUERY_CAMPAIGNS_COUNT] =
	    "SELECT count(*) FROM campaigns WHERE (?1 IS NULL OR status = ?1)",
	[QUERY_CAMPAIGN] =
	    "SELECT " QUERY_CAMPAIGN_COLS ", spec AS spec_json"
	    " FROM campaigns c WHERE id = ?1",
	[QUERY_LAST_ENDED] =
	    "SELECT id, name, status, reason, ended_at FROM campaigns"
	    " WHERE ended_at IS NOT NULL ORDER BY ended_at DESC, id DESC"
	    " LIMIT 1",
	[QUERY_TRIALS] =
	    "SELECT " QUERY_TRIAL_COLS " FROM trials" QUERY_TRIAL_WHERE
	    " ORDER BY id LIMIT ?4 OFFSET ?5",
	[QUERY_TRIALS_COUNT] =
	    "SELECT count(*) FROM trials" QUERY_TRIAL_WHERE,
	[QUERY_TRIAL] =
	    "SELECT " QUERY_TRIAL_COLS " FROM trials WHERE id = ?1",
	/* force_n is net of the tare, as the analysis saw it */
	[QUERY_FORCE] =
	    "SELECT seq, t_ns, force_n - coalesce((SELECT tare_n FROM trials"
	    " WHERE id = ?1), 0) AS force_n FROM force_samples"
	    " WHERE trial_id = ?1 AND t_ns BETWEEN ?2 AND ?3 AND"
	    " seq % ?4 = 0 ORDER BY seq",
	[QUERY_FORCE_COUNT] =
	    "SELECT count(*) FROM force_samples WHERE trial_id = ?1 AND"
	    " t_ns BETWEEN ?2 AND ?3",
	[QUERY_DISP] =
	    "SELECT seq, t_ns, " QUERY_GRID("x") ", " QUERY_GRID("y")
	    " FROM displacement_fields WHERE trial_id = ?1 AND"
	    " t_ns BETWEEN ?2 AND ?3 AND seq % ?4 = 0 ORDER BY seq",
	[QUERY_DISP_COUNT] =
	    "SELECT count(*) FROM displacement_fields WHERE trial_id = ?1 AND"
	    " t_ns BETWEEN ?2 AND ?3",
	[QUERY_SEGMENTS] =
	    "SELECT t_ns, pos_0_mm, pos_1_mm, pos_2_mm, pos_3_mm,"
	    " (pos_0_mm + pos_1_mm + pos_2_mm + pos_3_mm) / 4 AS probe_mm,"
	    " vel_0_mm_s, vel_1_mm_s, vel_2_mm_s, vel_3_mm_s"
	    " FROM segment_states WHERE trial_id = ?1 AND"
	    " t_ns BETWEEN ?2 AND ?3 AND rowid % ?4 = 0 ORDER BY t_ns, rowid",
	[QUERY_SEGMENTS_COUNT] =
	    "SELECT count(*) FROM segment_states WHERE trial_id = ?1 AND"
	    " t_ns BETWEEN ?2 AND ?3",
	[QUERY_SAMPLES] =
	    "SELECT s.id, s.rig_id, s.source, s.properties AS properties_json,"
	    " s.loaded_t_ns, s.created_at, t.id AS trial_id"
	    " FROM samples s LEFT JOIN trials t ON t.sample_id = s.id"
	    " WHERE (?1 IS NULL OR s.source = ?1)"
	    " ORDER BY s.created_at, s.id LIMIT ?2 OFFSET ?3",
	[QUERY_SAMPLE] =
	    "SELECT s.id, s.rig_id, s.source, s.properties AS properties_json,"
	    " s.loaded_t_ns, s.created_at, t.id AS trial_id"
	    " FROM samples s LEFT JOIN trials t ON t.sample_id = s.id"
	    " WHERE s.id = ?1",
	[QUERY_AUDIT] =
	    "SELECT id, at, actor, action, campaign_id, trial_id, note, result"
	    " FROM audit WHERE (?1 IS NULL OR campaign_id = ?1)"
	    " ORDER BY id LIMIT ?2 OFFSET ?3",
	[QUERY_RESULTS] =
	    "SELECT id, method_idx, method, speed_mm_s, coalesce(stroke_mm, 0),"
	    " peak_force_n, work_mj, x53_peak_mm, x53_relax_mm, x53_plateau_mm,"
	    " coalesce(rig_id, '')"
	    " FROM trials WHERE" QUERY_OF_CAMPAIGN("campaign_id", "?1")
	    " AND status = 'completed' ORDER BY campaign_id, seq",
	[QUERY_METRIC_TRIALS] =
	    "SELECT method, status, count(*) FROM trials GROUP BY 1, 2"
	    " ORDER BY 1, 2",
	[QUERY_METRIC_SAMPLES] =
	    "SELECT source, count(*) FROM samples GROUP BY 1 ORDER BY 1",
	/* min and max come from the primary key, n_force from the row */
	[QUERY_METRIC_LOST] =
	    "SELECT coalesce(sum(max(0, (SELECT max(seq) FROM force_samples f"
	    " WHERE f.trial_id = t.id) - (SELECT min(seq) FROM force_samples f"
	    " WHERE f.trial_id = t.id) + 1 - t.n_force)), 0) FROM trials t"
	    " WHERE t.n_force > 0",
};

struct query {
	sqlite3		*q_db;
	sqlite3_stmt	*q_stmt[QUERY_N];
	sqlite3_stmt	*q_cur;		/* the running query, or NULL */
	char		 q_path[256];
};

int
query_open(struct query **out, const char *path, char err[QUERY_ERR_LEN])
{
	struct query	*q = NULL;
	sqlite3_stmt	*s = NULL;
	int		 i, rc;

	*out = NULL;
	if ((q = calloc(1, sizeof(*q))) == NULL) {
		snprintf(err, QUERY_ERR_LEN, "query: %s: out of memory", path);
		return -1;
	}
	snprintf(q->q_path, sizeof(q->q_path), "%s", path);
	rc = sqlite3_open_v2(path, &q->q_db, SQLITE_OPEN_READONLY |
	    SQLITE_OPEN_NOMUTEX, NULL);
	if (rc != SQLITE_OK) {
		snprintf(err, QUERY_ERR_LEN, "query: %s: open: %s", path,
		    q->q_db != NULL ? sqlite3_errmsg(q->q_db) :
		    sqlite3_errstr(rc));
		goto fail;
	}
	sqlite3_busy_timeout(q->q_db, 2000);
	if (sqlite3_prepare_v2(q->q_db, "PRAGMA user_version", -1, &s,
	    NULL) != SQLITE_OK || sqlite3_step(s) != SQLITE_ROW ||
	    sqlite3_column_int(s, 0) < 1) {
		snprintf(err, QUERY_ERR_LEN, "query: %s: no probed schema: %s",
		    path, sqlite3_errmsg(q->q_db));
		sqlite3_finalize(s);
		goto fail;
	}
	sqlite3_finalize(s);
	for (i = 0; i < QUERY_N; i++) {
		if (sqlite3_prepare_v3(q->q_db, query_sql[i], -1,
		    SQLITE_PREPARE_PERSISTENT, &q->q_stmt[i], NULL) !=
		    SQLITE_OK) {
			snprintf(err, QUERY_ERR_LEN, "query: %s: prepare %d: %s",
			    path, i, sqlite3_errmsg(q->q_db));
			goto fail;
		}
	}
	*out = q;
	return 0;
fail:
	query_close(q);
	return -1;
}

void
query_close(struct query *q)
{
	int	i;

	if (q == NULL)
		return;
	for (i = 0; i < QUERY_N; i++)
		sqlite3_finalize(q->q_stmt[i]);
	sqlite3_close(q->q_db);
	free(q);
}

void
query_end(struct query *q)
{
	if (q->q_cur != NULL) {
		sqlite3_reset(q->q_cur);
		sqlite3_clear_bindings(q->q_cur);
	}
	q->q_cur = NULL;
}

int
query_start(struct query *q, enum query_id id, const struct query_arg *args,
    int nargs)
{
	sqlite3_stmt	*s;
	int		 i, rc = SQLITE_OK;

	query_end(q);
	if ((int)id < 0 || id >= QUERY_N)
		return -1;
	s = q->q_stmt[id];
	for (i = 0; i < nargs && rc == SQLITE_OK; i++) {
		switch (args[i].qa_type) {
		case QUERY_T_INT:
			rc = sqlite3_bind_int64(s, i + 1, args[i].qa_int);
			break;
		case QUERY_T_REAL:
			rc = sqlite3_bind_double(s, i + 1, args[i].qa_real);
			break;
		case QUERY_T_TEXT:
			rc = sqlite3_bind_text(s, i + 1, args[i].qa_text, -1,
			    SQLITE_TRANSIENT);
			break;
		case QUERY_T_NULL:
			rc = sqlite3_bind_null(s, i + 1);
			break;
		}
	}
	if (rc != SQLITE_OK) {
		sqlite3_clear_bindings(s);
		return -1;
	}
	q->q_cur = s;
	return 0;
}

int
query_step(struct query *q)
{
	int	rc;

	if (q->q_cur == NULL)
		return 0;
	rc = sqlite3_step(q->q_cur);
	if (rc == SQLITE_ROW)
		return 1;
	/* (2) */
	sqlite3_reset(q->q_cur);
	sqlite3_clear_bindings(q->q_cur);
	q->q_cur = NULL;
	return rc == SQLITE_DONE ? 0 : -1;
}

int
query_ncols(const struct query *q)
{
	return q->q_cur != NULL ? sqlite3_column_count(q->q_cur) : 0;
}

const char *
query_col_name(const struct query *q, int i)
{
	return q->q_cur != NULL ? sqlite3_column_name(q->q_cur, i) : NULL;
}

enum query_type
query_col_type(const struct query *q, int i)
{
	switch (sqlite3_column_type(q->q_cur, i)) {
	case SQLITE_INTEGER:
		return QUERY_T_INT;
	case SQLITE_FLOAT:
		return QUERY_T_REAL;
	case SQLITE_TEXT:
	case SQLITE_BLOB:
		return QUERY_T_TEXT;
	default:
		return QUERY_T_NULL;
	}
}

int64_t
query_col_int(const struct query *q, int i)
{
	return sqlite3_column_int64(q->q_cur, i);
}

double
query_col_real(const struct query *q, int i)
{
	return sqlite3_column_double(q->q_cur, i);
}

const char *
query_col_text(struct query *q, int i, size_t *len)
{
	const unsigned char	*t;

	t = sqlite3_column_text(q->q_cur, i);
	if (len != NULL)
		*len = t != NULL ? (size_t)sqlite3_column_bytes(q->q_cur, i) : 0;
	return (const char *)t;
}

int64_t
query_count(struct query *q, enum query_id id, const struct query_arg *args,
    int nargs)
{
	int64_t	n;

	if (query_start(q, id, args, nargs) == -1 || query_step(q) != 1)
		return -1;
	n = query_col_int(q, 0);
	query_end(q);
	return n;
}

const char *
query_errmsg(const struct query *q)
{
	return q->q_db != NULL ? sqlite3_errmsg(q->q_db) : "out of memory";
}
