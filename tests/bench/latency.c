/*
 * latency.c -- bench a paced run: how long a force sample takes from the
 * rig's publication to a committed row in SQLite, and what CPU the daemon
 * uses meanwhile, for tests/bench/run-bench.
 *
 * Usage: latency -D domain -d DB -p PID [-t seconds]
 *
 * Joins DDS domain `domain` as a second reader of probe_force, beside the
 * daemon (a KEEP_ALL reader that takes every millisecond, so it never
 * holds the rig back), and stamps each sample's arrival with
 * CLOCK_MONOTONIC.  Every millisecond it asks the database (read-only,
 * beside the daemon's WAL writer) for the newest committed seq and stamps
 * each newly visible sample's commit.  The latency of a sample is commit
 * minus arrival: the daemon's share of sensor-to-database latency (its
 * DDS receive, trial logic and the transaction's commit), plus at most
 * 1 ms of polling.  It does not include the rig's own batching: the
 * simulator publishes each 100 ms batch at the start of its window, ahead
 * of the samples' rig time, so rig time against the wall clock would say
 * nothing about the daemon.
 *
 * From the first sample on, for `seconds`: the daemon's CPU (utime + stime
 * of /proc/PID/stat) over the wall time.  Prints "key=value" lines:
 * samples, p50_ms, p99_ms, max_ms, late (samples the database showed
 * before this reader got them), cpu_pct (of one core).
 */
#include <inttypes.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <dds/dds.h>
#include <sqlite3.h>

#include "topics.h"

#define LAT_MAXSEQ	(1 << 20)	/* 17 min of samples at 1 kHz */
#define LAT_TAKE	16

static double
lat_now_s(void)
{
	struct timespec	ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* utime + stime of pid in seconds, or -1. */
static double
lat_cpu_s(long pid)
{
	char		 path[64], buf[1024], *p;
	unsigned long	 ut, st;
	FILE		*f;
	size_t		 n;

	snprintf(path, sizeof(path), "/proc/%ld/stat", pid);
	if ((f = fopen(path, "r")) == NULL)
		return -1;
	n = fread(buf, 1, sizeof(buf) - 1, f);
	fclose(f);
	buf[n] = '\0';
	/* Fields after the command name, which may hold spaces: state is 3. */
	if ((p = strrchr(buf, ')')) == NULL ||
	    sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu",
	    &ut, &st) != 2)
		return -1;
	return (double)(ut + st) / (double)sysconf(_SC_CLK_TCK);
}

static int
lat_cmp(const void *a, const void *b)
{
	double	x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

/* The newest committed seq, or -1 (no row yet, or not readable yet). */
static int64_t
lat_committed(sqlite3 **db, sqlite3_stmt **s, const char *path)
{
	int64_t	v = -1;

	if (*db == NULL) {
		if (access(path, R_OK) != 0 || sqlite3_open_v2(path, db,
		    SQLITE_OPEN_READONLY, NULL) != SQLITE_OK ||
		    sqlite3_prepare_v2(*db, "SELECT seq FROM force_samples"
		    " ORDER BY trial_id DESC, seq DESC LIMIT 1", -1, s,
		    NULL) != SQLITE_OK) {
			sqlite3_finalize(*s);
			sqlite3_close(*db);
			*s = NULL;
			*db = NULL;
			return -1;
		}
		sqlite3_busy_timeout(*db, 100);
	}
	if (sqlite3_step(*s) == SQLITE_ROW)
		v = sqlite3_column_int64(*s, 0);
	sqlite3_reset(*s);
	return v;
}

int
main(int argc, char *argv[])
{
	struct topics_set	 ts;
	dds_sample_info_t	 info[LAT_TAKE];
	void			*ptrs[LAT_TAKE];
	const probe_ForceBatch	*fb;
	sqlite3			*db = NULL;
	sqlite3_stmt		*st = NULL;
	const char		*path = NULL;
	double			*arrive = NULL, *lat = NULL, now, t_first = -1;
	double			 cpu0 = -1, cpu1, secs = 20, t_end = 0, t_start;
	char			 err[256];
	int64_t			 seq, top, done = -1;
	long			 pid = 0;
	dds_entity_t		 ws, rc;
	uint32_t		 domain = 0, k;
	size_t			 nlat = 0, late = 0;
	int			 ch, n, i, ret = 1;

	while ((ch = getopt(argc, argv, "D:d:p:t:")) != -1) {
		switch (ch) {
		case 'D':
			domain = (uint32_t)atoi(optarg);
			break;
		case 'd':
			path = optarg;
			break;
		case 'p':
			pid = atol(optarg);
			break;
		case 't':
			secs = atof(optarg);
			break;
		default:
			goto usage;
		}
	}
	if (path == NULL || pid <= 0 || secs <= 0)
		goto usage;
	arrive = calloc(LAT_MAXSEQ, sizeof(*arrive));
	lat = calloc(LAT_MAXSEQ, sizeof(*lat));
	if (arrive == NULL || lat == NULL)
		return 1;
	if (topics_open(&ts, domain, TOPICS_SIDE_DAEMON, NULL, err,
	    sizeof(err)) == -1) {
		fprintf(stderr, "latency: %s\n", err);
		return 1;
	}
	ws = dds_create_waitset(ts.ts_participant);
	rc = dds_create_readcondition(ts.ts_reader[TOPIC_FORCE], DDS_ANY_STATE);
	if (ws < 0 || rc < 0 || dds_waitset_attach(ws, rc, 0) < 0) {
		fprintf(stderr, "latency: waitset\n");
		goto out;
	}
	t_start = lat_now_s();
	for (;;) {
		(void)dds_waitset_wait(ws, NULL, 0, DDS_MSECS(1));
		now = lat_now_s();
		while ((n = dds_take(rc, ptrs, info, LAT_TAKE, LAT_TAKE)) > 0) {
			for (i = 0; i < n; i++) {
				fb = ptrs[i];
				if (!info[i].valid_data)
					continue;
				for (k = 0; k < fb->samples._length; k++) {
					seq = (int64_t)fb->samples._buffer[k].seq;
					if (seq >= 0 && seq < LAT_MAXSEQ)
						arrive[seq] = now;
				}
				if (t_first < 0 && fb->samples._length > 0) {
					t_first = now;
					t_end = now + secs;
					cpu0 = lat_cpu_s(pid);
				}
			}
			ptrs[0] = NULL;
			(void)dds_return_loan(rc, ptrs, n);
			ptrs[0] = NULL;
		}
		ptrs[0] = NULL;
		if ((top = lat_committed(&db, &st, path)) > done) {
			now = lat_now_s();
			for (seq = done + 1; seq <= top && seq < LAT_MAXSEQ;
			    seq++) {
				if (arrive[seq] == 0)
					late++;
				else if (t_first >= 0)
					lat[nlat++] = now - arrive[seq];
			}
			done = top;
		}
		if (t_first >= 0 && now >= t_end)
			break;
		/* No sample yet: give up if the daemon died or after 60 s. */
		if (t_first < 0 && (kill((pid_t)pid, 0) == -1 ||
		    now - t_start > 60))
			break;
	}
	cpu1 = lat_cpu_s(pid);
	if (t_first < 0 || cpu0 < 0 || cpu1 < 0 || nlat == 0) {
		fprintf(stderr, "latency: no samples recorded\n");
		goto out;
	}
	qsort(lat, nlat, sizeof(*lat), lat_cmp);
	printf("samples=%zu\n", nlat);
	printf("p50_ms=%.2f\n", lat[nlat / 2] * 1e3);
	printf("p99_ms=%.2f\n", lat[(size_t)((double)nlat * 0.99)] * 1e3);
	printf("max_ms=%.2f\n", lat[nlat - 1] * 1e3);
	printf("late=%zu\n", late);
	printf("wall_s=%.2f\n", now - t_first);
	printf("cpu_pct=%.2f\n", (cpu1 - cpu0) / (now - t_first) * 100);
	ret = 0;
out:
	sqlite3_finalize(st);
	sqlite3_close(db);
	topics_close(&ts);
	free(arrive);
	free(lat);
	return ret;
usage:
	fprintf(stderr, "usage: latency -D domain -d DB -p PID [-t seconds]\n");
	return 2;
}
