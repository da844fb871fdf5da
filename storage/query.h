/*
 * query.h -- read-only queries for the HTTP API: one read-only SQLite
 * connection per struct query, every statement prepared once at open, and
 * a cursor that hands rows out column by column.
 *
 * The HTTP layer never sees SQL: it names a query (enum query_id), binds
 * its parameters in order (?1, ?2, ...) and reads the rows back by column
 * name and type, so one generic writer turns any query into JSON or CSV.
 * Conventions the writers rely on:
 * (1) a column whose name ends in "_json" holds JSON text, emitted as a
 *     JSON value under the name without the suffix;
 * (2) REAL columns are rendered by SQLite itself (query_col_text()), the
 *     same digits `sqlite3 -csv` prints;
 * (3) one cursor per struct query: query_start() resets whatever ran before.
 *
 * A struct query is used by one thread at a time; the HTTP layer keeps a
 * small pool of them.  Units as in store.h: ns, mm, mm/s, N, mJ.
 */
#ifndef QUERY_H
#define QUERY_H

#include <stddef.h>
#include <stdint.h>

#define QUERY_ERR_LEN	512

struct query;

enum query_id {
	QUERY_CAMPAIGNS,	/* ?1 status|NULL, ?2 limit, ?3 offset */
	QUERY_CAMPAIGNS_COUNT,	/* ?1 status|NULL */
	QUERY_CAMPAIGN,		/* ?1 id */
	QUERY_LAST_ENDED,	/* the campaign that ended last */
	QUERY_TRIALS,		/* ?1 campaign|NULL ?2 method|NULL ?3 status|NULL ?4 limit ?5 offset */
	QUERY_TRIALS_COUNT,	/* ?1 campaign|NULL ?2 method|NULL ?3 status|NULL */
	QUERY_TRIAL,		/* ?1 id */
	QUERY_FORCE,		/* ?1 trial ?2 from_ns ?3 to_ns ?4 stride */
	QUERY_FORCE_COUNT,	/* ?1 trial ?2 from_ns ?3 to_ns */
	QUERY_DISP,		/* ?1 trial ?2 from_ns ?3 to_ns ?4 stride */
	QUERY_DISP_COUNT,	/* ?1 trial ?2 from_ns ?3 to_ns */
	QUERY_SEGMENTS,		/* ?1 trial ?2 from_ns ?3 to_ns ?4 stride */
	QUERY_SEGMENTS_COUNT,	/* ?1 trial ?2 from_ns ?3 to_ns */
	QUERY_SAMPLES,		/* ?1 source|NULL ?2 limit ?3 offset */
	QUERY_SAMPLE,		/* ?1 id */
	QUERY_AUDIT,		/* ?1 campaign|NULL ?2 limit ?3 offset */
	QUERY_RESULTS,		/* ?1 campaign: its completed trials' figures */
	QUERY_METRIC_TRIALS,	/* method, status, n */
	QUERY_METRIC_SAMPLES,	/* source, n */
	QUERY_METRIC_LOST,	/* force samples missing from finished trials */
	QUERY_N
};

/* What a column holds in the current row. */
enum query_type {
	QUERY_T_NULL = 0,
	QUERY_T_INT,
	QUERY_T_REAL,
	QUERY_T_TEXT
};

/* One bound parameter: NULL, an integer, a real or a text (borrowed). */
struct query_arg {
	enum query_type	 qa_type;
	int64_t		 qa_int;
	double		 qa_real;
	const char	*qa_text;
};

#define QUERY_NULL	 { QUERY_T_NULL, 0, 0, NULL }
#define QUERY_INT(v)	 { QUERY_T_INT, (v), 0, NULL }
#define QUERY_TEXT(v)	 { (v) != NULL ? QUERY_T_TEXT : QUERY_T_NULL, 0, 0, (v) }

/*
 * Open the database at path read-only (SQLITE_OPEN_READONLY) and prepare
 * every query.  The database must exist at the schema version this build
 * knows or a later one that only adds (the writer migrates it).
 *
 * @param[out] out   the connection; NULL on failure
 * @param[in]  path  the database file
 * @param[out] err   a one-line reason, on failure
 * @retval 0 open
 * @retval -1 failed
 */
int	query_open(struct query **out, const char *path,
	    char err[QUERY_ERR_LEN]);

/* Finalize every statement and close.  NULL is fine. */
void	query_close(struct query *q);

/*
 * Start a query: reset the cursor, bind args to ?1..?nargs.
 * @param[in] args   nargs parameters (texts are copied)
 * @retval 0 ready for query_step()
 * @retval -1 bind error (query_errmsg())
 */
int	query_start(struct query *q, enum query_id id,
	    const struct query_arg *args, int nargs);

/*
 * Advance the cursor.
 * @retval 1 a row is available
 * @retval 0 no more rows (the read transaction ends)
 * @retval -1 error (query_errmsg())
 */
int	query_step(struct query *q);

/* End the current query early and release its read transaction. */
void	query_end(struct query *q);

/* The current query's columns: count, name, and the current row's values. */
int		 query_ncols(const struct query *q);
const char	*query_col_name(const struct query *q, int i);
enum query_type	 query_col_type(const struct query *q, int i);
int64_t		 query_col_int(const struct query *q, int i);
double		 query_col_real(const struct query *q, int i);

/*
 * The value as text (see (2)); NULL for NULL.  Valid until the next
 * query_step(); *len gets its length when len is not NULL.
 */
const char	*query_col_text(struct query *q, int i, size_t *len);

/*
 * Run a query expected to give one integer (a count); -1 on error.
 */
int64_t	query_count(struct query *q, enum query_id id,
	    const struct query_arg *args, int nargs);

/* The last error of this connection. */
const char *query_errmsg(const struct query *q);

#endif /* QUERY_H */
