/*
 * simnode.h -- the built-in simulator as a rig: model/ behind the DDS
 * topics of protocol-defs/, speaking exactly what a hardware bridge speaks.
 * Runs as a thread inside probed (--sim) or as the probesim process.
 * The rig's behaviour is simrig.h's (pure, no DDS); this is its DDS node.
 */
#ifndef SIMNODE_H
#define SIMNODE_H

#include <stddef.h>
#include <signal.h>
#include <stdint.h>

/* Faults on demand, for tests (probesim --fault KIND@S[:ARG]). */
enum simnode_fault_kind {
	SIMNODE_F_NONE = 0,
	SIMNODE_F_DROPOUT,	/* leave the domain: the rig vanishes */
	SIMNODE_F_SILENT,	/* stay, but publish nothing more */
	SIMNODE_F_STUCK,	/* segment ARG stops and never completes */
	SIMNODE_F_SPIKE,	/* one force sample reads ARG N */
	SIMNODE_F_NAN,		/* one force sample is NaN */
	SIMNODE_F_GAP,		/* one seq number is skipped */
	SIMNODE_F_DUP,		/* one force sample is sent twice */
	SIMNODE_F_BACKWARDS,	/* one force sample's time goes back 5 ms */
	SIMNODE_F_NOSTART,	/* never publish force at all */
	SIMNODE_F_LATESTART,	/* no force until S s after the first heartbeat */
	SIMNODE_F_NANPOS,	/* segment ARG's position is NaN for 1 s */
	SIMNODE_F_CLOCKBACK,	/* the rig's clock steps back ARG s (default 2) */
	SIMNODE_F_SEQRESET,	/* the force counter starts again at 0 */
	SIMNODE_F_N
};

extern const char *const simnode_fault_names[SIMNODE_F_N];

#define SIMNODE_MAX_FAULTS	8

struct simnode_fault {
	enum simnode_fault_kind	sf_kind;
	double			sf_at_s;	/* rig s after the first move */
	double			sf_arg;
};

struct simnode_config {
	uint32_t	sc_domain;	/* DDS domain id */
	uint64_t	sc_seed;	/* the model's seed */
	double		sc_pace;	/* x real time; 0: as fast as granted */
	char		sc_rig_id[33];	/* this rig's id on the topics */
	int		sc_verbose;
	/*
	 * Behave like a real rig: report RIG_HARDWARE, run free in real
	 * time (x sc_pace, 1 by default) ignoring time grants, limit the
	 * motors' acceleration, quantise the encoders, ignore CMD_NEW_SAMPLE
	 * (positions persist across samples).
	 */
	int		sc_hardware_like;
	double		sc_accel_mm_s2;		/* motor acceleration limit */
	double		sc_encoder_mm;		/* encoder resolution */
	/* rig-side interlocks, as a bridge should have them */
	double		sc_force_limit_n;	/* latch above this raw force */
	double		sc_max_travel_mm;	/* no target beyond this */
	double		sc_max_lead_mm;		/* no segment ahead by more */
	double		sc_max_speed_mm_s;	/* no move faster */
	struct simnode_fault sc_faults[SIMNODE_MAX_FAULTS];
	int		sc_nfaults;
	/*
	 * Hardware-like: force and displacement written this long (wall
	 * time) after simrig emits them, so after the states that count
	 * them, as over a slow link (the contract allows 1 s, R21); 0: none.
	 */
	int64_t		sc_data_late_ns;
	/*
	 * Hardware-like: the rig's clock reads this much at its start (a
	 * bridge may count from any epoch: contract, "Conventions"); 0 by
	 * default.  Added to every t_ns the rig writes.
	 */
	int64_t		sc_clock0_ns;
	/* Contract breaks, for rigcheck's tests: simrig.h enum simrig_break. */
	unsigned int	sc_breaks;
	/*
	 * Polled on every turn (at least every 100 ms): non-zero stops
	 * simnode_run().  For a signal handler, which may only set a
	 * sig_atomic_t (simnode_stop() is not async-signal-safe).  May be NULL.
	 */
	const volatile sig_atomic_t *sc_stop_signal;
};

/* Defaults for everything but domain, seed and rig id. */
void	simnode_config_default(struct simnode_config *sc);

/*
 * Parse "KIND@SECONDS[:ARG]" (e.g. "dropout@5", "stuck@2:1",
 * "spike@10:8.5", "nostart") into sc's fault list.
 * @retval 0 / -1 (err says why)
 */
int	simnode_parse_fault(struct simnode_config *sc, const char *s,
	    char *err, size_t errlen);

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
