/*
 * status.h -- the snapshots of the daemon's state that the main loop
 * publishes and HTTP handlers read: the only state shared between threads
 * besides the command queue.  One snapshot per rig of the lab; copy in,
 * copy out, under one mutex.
 */
#ifndef STATUS_H
#define STATUS_H

#include <pthread.h>
#include <stdint.h>

#define STATUS_MAX_RIGS		16

struct status_snap {
	uint64_t	ss_version;		/* +1 on every change of any rig's */
	uint64_t	ss_gen;			/* +1 on every publication of any rig's */
	char		ss_state[24];		/* daemon: vocab_state_names (core/vocab.h) */
	char		ss_reason[200];		/* why not running ("" when running) */
	char		ss_action[200];		/* what clears it, the next step */
	char		ss_rig_id[33];
	char		ss_rig_kind[16];	/* simulated | hardware | "" */
	int64_t		ss_campaign_id;		/* 0: none */
	char		ss_campaign_name[128];
	char		ss_campaign_status[16];
	int64_t		ss_trial_id;		/* 0: none */
	int		ss_trial_seq;
	char		ss_method[16];
	double		ss_speed_mm_s;
	double		ss_stroke_mm;
	char		ss_phase[16];		/* core_trial_state_names (core/core.h) */
	char		ss_sample_id[65];
	int		ss_trials_done;		/* completed trials of the campaign */
	int		ss_trials_total;	/* trials the campaign needs */
	double		ss_last_force_n;	/* last force sample, tare subtracted */
	int64_t		ss_sensor_t_ns;		/* rig time of the last sample */
	double		ss_probe_mm;		/* mean segment position */
	int64_t		ss_force_samples;	/* recorded since start-up */
	int64_t		ss_force_lost;		/* seq numbers missing, since start-up */
	int64_t		ss_grants[2];		/* lock-step grants: drained, ahead (grant.c) */
	int64_t		ss_cmds_held;		/* commands held to a window's end */
	int		ss_safety_latched;	/* a safety stop awaits acknowledgement */
	char		ss_error[160];		/* the last fault the daemon could not fix */
	int		ss_campaigns_queued;
	double		ss_eta_s;		/* rig seconds left in the campaign; -1 unknown */
	double		ss_trial_progress;	/* 0..1 of the running trial's rig time */
	double		ss_pace;		/* rig s per wall s, measured in motion; -1 unknown */
};

struct status {
	pthread_mutex_t		st_mtx;
	uint64_t		st_version;
	uint64_t		st_gen;
	int			st_nrigs;
	struct status_snap	st_rigs[STATUS_MAX_RIGS];
};

int	status_init(struct status *s);
void	status_destroy(struct status *s);

/* How many rigs the lab has (set once, before HTTP starts). */
void	status_set_rigs(struct status *s, int nrigs);
int	status_nrigs(struct status *s);

/*
 * Publish rig idx's new snapshot (the main loop); bumps the version if its
 * state differs.
 */
void	status_publish(struct status *s, int idx, const struct status_snap *snap);

/* Copy rig idx's snapshot out (any thread); idx 0 is the first rig. */
void	status_read(struct status *s, int idx, struct status_snap *out);

/* Copy every rig's out (at most max).  @retval how many */
int	status_read_all(struct status *s, struct status_snap *out, int max);

#endif /* STATUS_H */
