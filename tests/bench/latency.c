/*
 * latency.c -- bench a paced run: how long a force sample takes from the
 * rig's publication to a committed row in SQLite, and what CPU the daemon
 * uses meanwhile, for tests/bench/run-bench.
 *
 * Usage: latency -D domain -d DB -p PID [-t seconds] [-r ID[,ID...]]
 *
 * With -r, a lab: one reader per rig (each in its rig's partition), the
 * committed seq of each rig's running trial, and the figures per rig
 * ("rig=ID samples=... p50_ms=... p99_ms=... max_ms=..." lines) beside the
 * totals.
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
#define LAT_RIGS	16

/* One rig's stream: its reader, arrival stamps by seq, commits seen. */
struct lat_rig {
	char		 lr_id[33];
	struct topics_set lr_ts;
	dds_entity_t	 lr_rc;
	double		*lr_arrive;
	double		*lr_lat;
	size_t		 lr_nlat;
	int64_t		 lr_done;
};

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

/*
 * The newest committed seq of each rig (lab: of its running trial; one
 * rig: the newest row), into top[] (-1: none yet).
 * @retval 0, -1 not readable yet
 */
static int
lat_committed(sqlite3 **db, sqlite3_stmt **s, const char *path, int lab,
    struct lat_rig *rigs, int nrigs, int64_t *top)
{
	const char	*id;
	int		 i;

	for (i = 0; i < nrigs; i++)
		top[i] = -1;
	if (*db == NULL) {
		if (access(path, R_OK) != 0 || sqlite3_open_v2(path, db,
		    SQLITE_OPEN_READONLY, NULL) != SQLITE_OK ||
		    sqlite3_prepare_v2(*db, lab ? "SELECT t.rig_id, (SELECT"
		    " max(seq) FROM force_samples f WHERE f.trial_id = t.id)"
		    " FROM trials t WHERE t.status = 'running'" :
		    "SELECT '', seq FROM force_samples"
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
	while (sqlite3_step(*s) == SQLITE_ROW) {
		if (sqlite3_column_type(*s, 1) == SQLITE_NULL)
			continue;
		id = (const char *)sqlite3_column_text(*s, 0);
		for (i = 0; i < nrigs; i++)
			if (!lab || (id != NULL && strcmp(id, rigs[i].lr_id) == 0))
				top[i] = sqlite3_column_int64(*s, 1);
	}
	sqlite3_reset(*s);
	return 0;
}

int
main(int argc, char *argv[])
{
	struct lat_rig		 rigs[LAT_RIGS], *r;
	dds_sample_info_t	 info[LAT_TAKE];
	void			*ptrs[LAT_TAKE];
	const probe_ForceBatch	*fb;
	sqlite3			*db = NULL;
	sqlite3_stmt		*st = NULL;
	const char		*path = NULL, *list = NULL, *p, *comma;
	double			*all = NULL, now, t_first = -1;
	double			 cpu0 = -1, cpu1, secs = 20, t_end = 0, t_start;
	char			 err[256];
	int64_t			 seq, top[LAT_RIGS];
	long			 pid = 0;
	dds_entity_t		 ws;
	uint32_t		 domain = 0, k;
	size_t			 nall = 0, late = 0, len;
	int			 ch, n, i, j, nrigs = 0, ret = 1;

	memset(rigs, 0, sizeof(rigs));
	while ((ch = getopt(argc, argv, "D:d:p:t:r:")) != -1) {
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
		case 'r':
			list = optarg;
			break;
		default:
			goto usage;
		}
	}
	if (path == NULL || pid <= 0 || secs <= 0)
		goto usage;
	/* The rigs: -r a,b,c, or the one rig of a one-rig daemon. */
	for (p = list != NULL ? list : ""; nrigs < LAT_RIGS; p = comma + 1) {
		comma = strchr(p, ',');
		len = comma != NULL ? (size_t)(comma - p) : strlen(p);
		if (len >= sizeof(rigs[0].lr_id))
			goto usage;
		memcpy(rigs[nrigs].lr_id, p, len);
		rigs[nrigs++].lr_id[len] = '\0';
		if (comma == NULL)
			break;
	}
	if ((all = calloc(LAT_MAXSEQ, sizeof(*all))) == NULL)
		return 1;
	for (i = 0; i < nrigs; i++) {
		r = &rigs[i];
		r->lr_done = -1;
		r->lr_arrive = calloc(LAT_MAXSEQ, sizeof(*r->lr_arrive));
		r->lr_lat = calloc(LAT_MAXSEQ, sizeof(*r->lr_lat));
		if (r->lr_arrive == NULL || r->lr_lat == NULL)
			goto out;
		if (topics_open(&r->lr_ts, domain, TOPICS_SIDE_DAEMON,
		    r->lr_id[0] ? r->lr_id : NULL, err, sizeof(err)) == -1) {
			fprintf(stderr, "latency: %s\n", err);
			goto out;
		}
		r->lr_rc = dds_create_readcondition(
		    r->lr_ts.ts_reader[TOPIC_FORCE], DDS_ANY_STATE);
		if (r->lr_rc < 0) {
			fprintf(stderr, "latency: read condition\n");
			goto out;
		}
	}
	ws = dds_create_waitset(rigs[0].lr_ts.ts_participant);
	if (ws < 0 || dds_waitset_attach(ws, rigs[0].lr_rc, 0) < 0) {
		fprintf(stderr, "latency: waitset\n");
		goto out;
	}
	t_start = lat_now_s();
	for (;;) {
		(void)dds_waitset_wait(ws, NULL, 0, DDS_MSECS(1));
		now = lat_now_s();
		for (j = 0; j < nrigs; j++) {
			r = &rigs[j];
			while ((n = dds_take(r->lr_rc, ptrs, info, LAT_TAKE,
			    LAT_TAKE)) > 0) {
				for (i = 0; i < n; i++) {
					fb = ptrs[i];
					if (!info[i].valid_data)
						continue;
					for (k = 0; k < fb->samples._length; k++) {
						seq = (int64_t)fb->samples._buffer[k].seq;
						if (seq >= 0 && seq < LAT_MAXSEQ)
							r->lr_arrive[seq] = now;
					}
					if (t_first < 0 && fb->samples._length > 0) {
						t_first = now;
						t_end = now + secs;
						cpu0 = lat_cpu_s(pid);
					}
				}
				ptrs[0] = NULL;
				(void)dds_return_loan(r->lr_rc, ptrs, n);
				ptrs[0] = NULL;
			}
		}
		ptrs[0] = NULL;
		if (lat_committed(&db, &st, path, list != NULL, rigs, nrigs,
		    top) == 0) {
			now = lat_now_s();
			for (j = 0; j < nrigs; j++) {
				r = &rigs[j];
				if (top[j] <= r->lr_done)
					continue;
				for (seq = r->lr_done + 1; r->lr_done >= 0 &&
				    seq <= top[j] && seq < LAT_MAXSEQ; seq++) {
					if (r->lr_arrive[seq] == 0)
						late++;
					else if (t_first >= 0) {
						r->lr_lat[r->lr_nlat++] = now -
						    r->lr_arrive[seq];
						all[nall++ % LAT_MAXSEQ] = now -
						    r->lr_arrive[seq];
					}
				}
				/* a lab's first look at a trial: from here on */
				r->lr_done = top[j];
			}
		}
		if (t_first >= 0 && now >= t_end)
			break;
		/* No sample yet: give up if the daemon died or after 60 s. */
		if (t_first < 0 && (kill((pid_t)pid, 0) == -1 ||
		    now - t_start > 60))
			break;
	}
	cpu1 = lat_cpu_s(pid);
	if (nall > LAT_MAXSEQ)
		nall = LAT_MAXSEQ;
	if (t_first < 0 || cpu0 < 0 || cpu1 < 0 || nall == 0) {
		fprintf(stderr, "latency: no samples recorded\n");
		goto out;
	}
	qsort(all, nall, sizeof(*all), lat_cmp);
	printf("samples=%zu\n", nall);
	printf("p50_ms=%.2f\n", all[nall / 2] * 1e3);
	printf("p99_ms=%.2f\n", all[(size_t)((double)nall * 0.99)] * 1e3);
	printf("max_ms=%.2f\n", all[nall - 1] * 1e3);
	printf("late=%zu\n", late);
	printf("wall_s=%.2f\n", now - t_first);
	printf("cpu_pct=%.2f\n", (cpu1 - cpu0) / (now - t_first) * 100);
	for (j = 0; list != NULL && j < nrigs; j++) {
		r = &rigs[j];
		if (r->lr_nlat == 0) {
			printf("rig=%s samples=0\n", r->lr_id);
			continue;
		}
		qsort(r->lr_lat, r->lr_nlat, sizeof(*r->lr_lat), lat_cmp);
		printf("rig=%s samples=%zu p50_ms=%.2f p99_ms=%.2f max_ms=%.2f\n",
		    r->lr_id, r->lr_nlat, r->lr_lat[r->lr_nlat / 2] * 1e3,
		    r->lr_lat[(size_t)((double)r->lr_nlat * 0.99)] * 1e3,
		    r->lr_lat[r->lr_nlat - 1] * 1e3);
	}
	ret = 0;
out:
	sqlite3_finalize(st);
	sqlite3_close(db);
	for (j = 0; j < nrigs; j++) {
		topics_close(&rigs[j].lr_ts);
		free(rigs[j].lr_arrive);
		free(rigs[j].lr_lat);
	}
	free(all);
	return ret;
usage:
	fprintf(stderr, "usage: latency -D domain -d DB -p PID [-t seconds] "
	    "[-r ID[,ID...]]\n");
	return 2;
}
