/*
 * status.c -- publish and read the status snapshot under a mutex.
 *
 * The version counts changes of everything but the fields that move with
 * every sample (force, sensor time, probe position, sample count), so an
 * ETag built from it changes only when the state does.
 */
#include <pthread.h>
#include <string.h>

#include "status.h"

int
status_init(struct status *s)
{
	memset(&s->st_snap, 0, sizeof(s->st_snap));
	return pthread_mutex_init(&s->st_mtx, NULL) == 0 ? 0 : -1;
}

void
status_destroy(struct status *s)
{
	pthread_mutex_destroy(&s->st_mtx);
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
	x.ss_eta_s = y.ss_eta_s = 0;
	x.ss_trial_progress = y.ss_trial_progress = 0;
	return memcmp(&x, &y, sizeof(x)) == 0;
}

void
status_publish(struct status *s, const struct status_snap *snap)
{
	uint64_t	v, g;

	pthread_mutex_lock(&s->st_mtx);
	v = s->st_snap.ss_version;
	g = s->st_snap.ss_gen + 1;
	if (!status_same_state(&s->st_snap, snap))
		v++;
	s->st_snap = *snap;
	s->st_snap.ss_version = v;
	s->st_snap.ss_gen = g;
	pthread_mutex_unlock(&s->st_mtx);
}

void
status_read(struct status *s, struct status_snap *out)
{
	pthread_mutex_lock(&s->st_mtx);
	*out = s->st_snap;
	pthread_mutex_unlock(&s->st_mtx);
}
