/*
 * simnode.h -- the built-in simulator as a rig: model/ behind the DDS
 * topics of protocol-defs/, speaking exactly what a hardware bridge speaks.
 * Runs as a thread inside probed (--sim) or as the probesim process.
 */
#ifndef SIMNODE_H
#define SIMNODE_H

#include <stddef.h>
#include <stdint.h>

struct simnode_config {
	uint32_t	sc_domain;	/* DDS domain id */
	uint64_t	sc_seed;	/* the model's seed */
	double		sc_pace;	/* x real time; 0: as fast as granted */
	char		sc_rig_id[33];	/* this rig's id on the topics */
	int		sc_verbose;
};

struct simnode;

/*
 * Create the model and join the domain as a rig.
 * @param[out] out   the node; NULL on failure
 * @param[in]  cfg   copied
 * @param[out] err   a one-line reason on failure
 * @retval 0 / -1
 */
int	simnode_open(struct simnode **out, const struct simnode_config *cfg,
	    char *err, size_t errlen);

/*
 * Serve the topics until simnode_stop(): take commands, advance the model
 * as the daemon's time grants allow (or at the configured pace), publish
 * force, displacement, segment state and rig status.
 * @retval 0 stopped on request
 * @retval -1 a DDS or model failure (logged)
 */
int	simnode_run(struct simnode *sn);

/* Ask simnode_run() to return; safe from any thread and signal handlers. */
void	simnode_stop(struct simnode *sn);

/* Run simnode_run() in a new thread / join it.  @retval 0 / -1 */
int	simnode_start_thread(struct simnode *sn);
int	simnode_join(struct simnode *sn);

/* Leave the domain and free everything.  NULL is fine. */
void	simnode_close(struct simnode *sn);

#endif /* SIMNODE_H */
