/*
 * probed.h -- the daemon context: configuration, the rig link, the store,
 * the HTTP server, the status snapshot and the experiment's state, in one
 * struct probed created in main() and passed to every module.
 *
 * Threads: the main loop owns everything here except pd_status (shared with
 * HTTP under its own mutex) and pd_cmdq (the queue HTTP posts commands to).
 */
#ifndef PROBED_H
#define PROBED_H

#include <pthread.h>
#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include "campaign.h"
#include "status.h"
#include "trial.h"

#define PROBED_VERSION		"0.1.0"
#define PROBED_MAX_RAN		64
#define PROBED_GRANT_NS		INT64_C(100000000)	/* lock-step window: 100 ms */

struct rig;
struct store;
struct http;
struct simnode;

struct probed_config {
	char		pc_db[512];
	char		pc_http_addr[64];
	int		pc_http_port;
	uint64_t	pc_seed;
	double		pc_pace;		/* 0: as fast as possible */
	int		pc_sim;			/* run the simulator in-process */
	int		pc_once;
	char		pc_campaign_file[512];
	uint32_t	pc_domain;
	char		pc_rig_id[33];
	int		pc_verbose;
	double		pc_rig_timeout_s;	/* wall time to wait for a rig */
};

/* Commands posted by other threads to the main loop (see STYLE.md (9)). */
enum probed_cmd_type {
	PROBED_CMD_NONE = 0,
	PROBED_CMD_WAKE,	/* re-read the campaign queue */
	PROBED_CMD_QUIT
};

struct probed_cmd {
	enum probed_cmd_type	pcmd_type;
	int64_t			pcmd_id;
};

#define PROBED_CMDQ_LEN	64

struct probed_cmdq {
	pthread_mutex_t		cq_mtx;
	struct probed_cmd	cq_ring[PROBED_CMDQ_LEN];
	unsigned int		cq_head, cq_len;
};

/* The campaign being run. */
struct probed_campaign {
	int64_t			pca_id;		/* 0: none */
	struct campaign_spec	pca_spec;
	int			pca_total;	/* trials it needs: methods x repeats */
	int			pca_done;	/* completed trials */
	int			pca_retries;	/* replacement trials scheduled */
};

struct probed {
	struct probed_config	 pd_cfg;
	struct rig		*pd_rig;
	struct store		*pd_store;
	struct http		*pd_http;
	struct simnode		*pd_sim;
	struct status		 pd_status;
	struct probed_cmdq	 pd_cmdq;
	volatile sig_atomic_t	*pd_stop;	/* set by the signal handler */

	/* rig time, see rig.h and simnode.c (1) */
	int			 pd_rig_seen;		/* a RigStatus arrived */
	int			 pd_rig_hardware;
	int64_t			 pd_complete_ns;	/* all data up to here is in */
	int64_t			 pd_granted_ns;		/* granted up to here */
	uint64_t		 pd_force_next;		/* next force seq expected */
	uint64_t		 pd_disp_next;
	int64_t			 pd_state_t_ns;		/* last state's time */
	double			 pd_pos_mm[4];		/* last state's positions */
	int64_t			 pd_last_force_t_ns;
	double			 pd_last_force_n;	/* raw */
	int64_t			 pd_nforce;
	char			 pd_sample_id[65];	/* the rig's current sample */
	int			 pd_sample_loaded;
	uint64_t		 pd_status_cmd_id;	/* RigStatus.last_cmd_id */
	int			 pd_dirty;		/* uncommitted writes */

	struct probed_campaign	 pd_camp;
	struct trial		 pd_trial;
	int			 pd_queue_empty;	/* no unfinished campaign */
	int			 pd_failed;		/* a campaign did not complete */
	int64_t			 pd_ran[PROBED_MAX_RAN];	/* campaigns ended this run */
	int			 pd_nran;
	int64_t			 pd_pend_t_ns;		/* a state waiting for its data */
	uint64_t		 pd_pend_force, pd_pend_disp;
};

/* Post a command to the main loop and wake it; any thread.  @retval 0 / -1 (full) */
int	probed_post(struct probed *pd, const struct probed_cmd *cmd);

#endif /* PROBED_H */
