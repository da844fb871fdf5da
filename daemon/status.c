/*
 * status.c -- publish and read the status snapshot under a mutex.
 *
 * The version counts changes of everything but the fields that move with
 * every sample (force, sensor time, probe position, sample count), so an
 * ETag built from it changes only when the state does.
 */
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include "status.h"

int
status_init(struct status *s)
{
	int	i;

	memset(s->st_rigs, 0, sizeof(s->st_rigs));
	/* before the loop's first publication: "starting", never "" */
	for (i = 0; i < STATUS_MAX_RIGS; i++)
		snprintf(s->st_rigs[i].ss_state, sizeof(s->st_rigs[i].ss_state),
		    "starting");
	s->st_version = 0;
	s->st_gen = 0;
	s->st_nrigs = 1;
	return pthread_mutex_init(&s->st_mtx, NULL) == 0 ? 0 : -1;
}

void
status_destroy(struct status *s)
{
	pthread_mutex_destroy(&s->st_mtx);
}

void
status_set_rigs(struct status *s, int nrigs)
{
	pthread_mutex_lock(&s->st_mtx);
	s->st_nrigs = nrigs < 1 ? 1 : nrigs > STATUS_MAX_RIGS ?
	    STATUS_MAX_RIGS : nrigs;
	pthread_mutex_unlock(&s->st_mtx);
}

int
status_nrigs(struct status *s)
{
	int	n;

	pthread_mutex_lock(&s->st_mtx);
	n = s->st_nrigs;
	pthread_mutex_unlock(&s->st_mtx);
	return n;
}

/* Compare two snapshots on their state fields only. */
static int
status_same_state(const struct status_snap *a, const struct status_snap *b)
{
	struct status_snap	x = *a, y = *b;

	x.ss_version = y.ss_version = 0;
	x.ss_gen = y.ss_gen = 0;
	x.ss_last_force_n = y.ss_last_force_n = 0;
	x.ss_sensor_t_ns = y.ss_sensor_t_ns = 0;
	x.ss_probe_mm = y.ss_probe_mm = 0;
	x.ss_force_samples = y.ss_force_samples = 0;
	x.ss_force_lost = y.ss_force_lost = 0;
	memset(x.ss_grants, 0, sizeof(x.ss_grants));
	memset(y.ss_grants, 0, sizeof(y.ss_grants));
	x.ss_cmds_held = y.ss_cmds_held = 0;
	x.ss_eta_s = y.ss_eta_s = 0;
	x.ss_trial_progress = y.ss_trial_progress = 0;
	return memcmp(&x, &y, sizeof(x)) == 0;
}

void
status_publish(struct status *s, int idx, const struct status_snap *snap)
{
	if (idx < 0 || idx >= STATUS_MAX_RIGS)
		return;
	pthread_mutex_lock(&s->st_mtx);
	if (!status_same_state(&s->st_rigs[idx], snap))
		s->st_version++;
	s->st_gen++;
	s->st_rigs[idx] = *snap;
	s->st_rigs[idx].ss_version = s->st_version;
	s->st_rigs[idx].ss_gen = s->st_gen;
	pthread_mutex_unlock(&s->st_mtx);
}

void
status_read(struct status *s, int idx, struct status_snap *out)
{
	if (idx < 0 || idx >= STATUS_MAX_RIGS)
		idx = 0;
	pthread_mutex_lock(&s->st_mtx);
	*out = s->st_rigs[idx];
	out->ss_version = s->st_version;
	out->ss_gen = s->st_gen;
	pthread_mutex_unlock(&s->st_mtx);
}

int
status_read_all(struct status *s, struct status_snap *out, int max)
{
	int	i, n;

	pthread_mutex_lock(&s->st_mtx);
	n = s->st_nrigs < max ? s->st_nrigs : max;
	for (i = 0; i < n; i++) {
		out[i] = s->st_rigs[i];
		out[i].ss_version = s->st_version;
		out[i].ss_gen = s->st_gen;
	}
	pthread_mutex_unlock(&s->st_mtx);
	return n;
}
