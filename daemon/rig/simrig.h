/*
 * simrig.h -- the simulated rig's behaviour as a pure part over model/:
 * commands and heartbeats in, what a rig publishes out, no DDS.
 *
 * simrig owns the model, the rig's clock and the time grant, the motion
 * buffer, the rig-side interlocks, sessions and incarnations, the
 * hardware-like motion profile and fault injection (the design notes are
 * in simrig.c).  It does no I/O, reads no clock and sleeps nowhere: wall
 * time (monotonic ns), where the watchdog needs it, comes in as an
 * argument, and whatever is to be published leaves through a struct
 * simrig_sink of callbacks, in the order the contract wants
 * (protocol-defs/README.md).  simnode.c is its DDS adapter.
 *
 * The types below mirror the IDL's (probe.idl) in plain C, so that this
 * part and its tests need no Cyclone header.
 */
#ifndef SIMRIG_H
#define SIMRIG_H

#include <stddef.h>
#include <stdint.h>

#define SIMRIG_NSEG		4	/* probe.idl NSEG, model.h MODEL_NSEG */
#define SIMRIG_PIV_AXIAL	5
#define SIMRIG_PIV_ROWS		6
#define SIMRIG_SEG_ALL		(-1)
#define SIMRIG_BATCH_MAX	1000	/* probe.idl FORCE_BATCH_MAX */
#define SIMRIG_MAX_FAULTS	8
#define SIMRIG_RETRACT_MM_S	10.0	/* CMD_RETRACT's safe speed */
#define SIMRIG_PERIOD_NS	INT64_C(100000000)	/* state, PIV: 10 Hz */
#define SIMRIG_MS_NS		INT64_C(1000000)

/* --- what comes in ------------------------------------------------------ */

enum simrig_cmd_kind {
	SIMRIG_CMD_MOVE = 0,
	SIMRIG_CMD_STOP_ALL,
	SIMRIG_CMD_NEW_SAMPLE,
	SIMRIG_CMD_ACK_SAFETY,
	SIMRIG_CMD_RETRACT,
	SIMRIG_CMD_OTHER	/* a kind this rig does not know: accepted, no effect */
};

/* SegmentCommand, less the rig id (the adapter routes by it). */
struct simrig_cmd {
	uint64_t		cm_session;
	uint64_t		cm_incarnation;	/* the rig incarnation it is meant for */
	uint64_t		cm_id;
	enum simrig_cmd_kind	cm_kind;
	int			cm_segment;	/* 0..3 or SIMRIG_SEG_ALL */
	double			cm_target_mm;
	double			cm_speed_mm_s;
	uint64_t		cm_after_id;	/* start once this completed; 0: now */
};

/* Heartbeat, less the rig id. */
struct simrig_hb {
	uint64_t	hb_session;
	uint64_t	hb_incarnation;
	uint64_t	hb_last_cmd_id;	/* every command up to here was sent */
	int64_t		hb_grant_ns;	/* lock-step: run to here; -1 free */
	uint32_t	hb_watchdog_ms;
};

/* --- what goes out ------------------------------------------------------ */

struct simrig_force {
	int64_t		fs_t_ns;
	uint64_t	fs_seq;
	double		fs_force_n;
};

struct simrig_disp {
	int64_t		df_t_ns;
	uint64_t	df_seq;
	double		df_x_mm[SIMRIG_PIV_AXIAL][SIMRIG_PIV_ROWS];
	double		df_y_mm[SIMRIG_PIV_AXIAL][SIMRIG_PIV_ROWS];
};

struct simrig_state {
	int64_t		ss_t_ns;
	uint64_t	ss_session;
	double		ss_position_mm[SIMRIG_NSEG];
	double		ss_velocity_mm_s[SIMRIG_NSEG];
	int		ss_moving[SIMRIG_NSEG];
	uint64_t	ss_completed[SIMRIG_NSEG];
	uint64_t	ss_last_cmd_id;
	uint64_t	ss_force_seq_next;
	uint64_t	ss_disp_seq_next;
};

struct simrig_status {
	int		st_hardware;	/* RIG_HARDWARE, else RIG_SIMULATED */
	uint64_t	st_incarnation;
	uint64_t	st_session;
	int64_t		st_t_ns;
	int		st_sample_loaded;
	char		st_sample_id[65];
	uint64_t	st_last_cmd_id;
	int		st_latched;
	char		st_fault[129];
	double		st_max_travel_mm;
	double		st_max_lead_mm;
	double		st_max_speed_mm_s;
};

/*
 * Where the rig's output goes.  Each publishing callback returns 0, or -1
 * to make the simrig call that published fail (with -1).  Data passed in
 * is borrowed for the call only.
 */
struct simrig_sink {
	void	*sk_arg;
	int	(*sk_force)(void *arg, const struct simrig_force *fs,
		    uint32_t n);
	int	(*sk_disp)(void *arg, const struct simrig_disp *df);
	int	(*sk_state)(void *arg, const struct simrig_state *ss);
	int	(*sk_status)(void *arg, const struct simrig_status *st);
	/*
	 * Called before the model runs on from rig time rig_now_ns, so that
	 * a paced adapter can wait for the wall clock.  May be NULL.
	 */
	void	(*sk_pace)(void *arg, int64_t rig_now_ns);
	/*
	 * Asked between two slices of a grant: non-zero ends the grant's run
	 * early (the process is stopping; a grant, even a forged one of
	 * hours, must not keep it deaf to its signal).  May be NULL.
	 */
	int	(*sk_stop)(void *arg);
};

/* --- configuration ------------------------------------------------------- */

enum simrig_fault_kind {
	SIMRIG_F_NONE = 0,
	SIMRIG_F_DROPOUT,	/* simrig_gone(): the adapter leaves the domain */
	SIMRIG_F_SILENT,	/* publish nothing more */
	SIMRIG_F_STUCK,		/* segment arg stops and never completes */
	SIMRIG_F_SPIKE,		/* one force sample reads arg N */
	SIMRIG_F_NAN,		/* one force sample is NaN */
	SIMRIG_F_GAP,		/* one seq number is skipped */
	SIMRIG_F_DUP,		/* one force sample is sent twice */
	SIMRIG_F_BACKWARDS,	/* one force sample's time goes back 5 ms */
	SIMRIG_F_NOSTART,	/* never publish force at all */
	SIMRIG_F_LATESTART,	/* no force until S s after the first heartbeat */
	SIMRIG_F_NANPOS,	/* segment arg's position is NaN for 1 s */
	SIMRIG_F_CLOCKBACK,	/* the rig's clock steps back arg s (default 2) */
	SIMRIG_F_SEQRESET,	/* the force counter starts again at 0 */
	SIMRIG_F_N
};

/*
 * Contract-breaking behaviour on demand (probesim --break WHAT), to prove
 * that a conformance kit (build/rigcheck) can fail: each is something a
 * bad bridge does.  A mask of these bits; 0 is the faithful rig.
 */
enum simrig_break {
	SIMRIG_B_RETRACT = 1 << 0,	/* CMD_RETRACT taken and ignored */
	SIMRIG_B_COMPLETED = 1 << 1,	/* completed_cmd_id always 0 */
	SIMRIG_B_BACKWARDS = 1 << 2,	/* every 10th state 150 ms in the past */
	SIMRIG_B_TRAVEL = 1 << 3,	/* moves beyond max_travel_mm run */
	SIMRIG_B_STATERATE = 1 << 4,	/* states every 200 ms, not 100 */
	SIMRIG_B_WATCHDOG = 1 << 5,	/* no heartbeat watchdog */
	SIMRIG_B_BATCH = 1 << 6,	/* force written in full batches only */
	SIMRIG_B_OVERCOUNT = 1 << 7,	/* states count 1e9 samples too many */
	SIMRIG_B_ANNOUNCE = 1 << 8,	/* no state at a new session, none at start */
	SIMRIG_B_N = 9			/* how many */
};

/* The names of the bits above, in bit order ("retract", ...). */
extern const char *const simrig_break_names[SIMRIG_B_N];

/*
 * Add the break named name to *mask.
 * @retval 0 / -1 (no such break)
 */
int	simrig_break_parse(const char *name, unsigned int *mask);

struct simrig_fault {
	enum simrig_fault_kind	fl_kind;
	double			fl_at_s;	/* rig s after the first move */
	double			fl_arg;
};

struct simrig_config {
	uint64_t	cf_seed;		/* the model's seed */
	double		cf_pace;		/* > 0: paced (smaller batches) */
	int		cf_hardware_like;	/* see simnode.h */
	double		cf_accel_mm_s2;		/* hardware-like */
	double		cf_encoder_mm;		/* hardware-like */
	double		cf_force_limit_n;	/* (4) */
	double		cf_max_travel_mm;
	double		cf_max_lead_mm;
	double		cf_max_speed_mm_s;
	struct simrig_fault cf_faults[SIMRIG_MAX_FAULTS];
	int		cf_nfaults;
	unsigned int	cf_breaks;		/* enum simrig_break bits */
};

struct simrig;

/* --- life ---------------------------------------------------------------- */

/*
 * Create a rig with a fresh model.
 * @param[out] out          the rig, owned by the caller (simrig_destroy());
 *                          NULL on failure
 * @param[in]  cfg          copied
 * @param[in]  incarnation  this start's random incarnation (RigStatus)
 * @retval 0 / -1 (out of memory, or the model refused to start)
 */
int	simrig_create(struct simrig **out, const struct simrig_config *cfg,
	    uint64_t incarnation);

/* Free the rig and its model.  NULL is fine. */
void	simrig_destroy(struct simrig *r);

/* --- input --------------------------------------------------------------- */

/*
 * A command from the daemon: checked against the incarnation and the
 * session (5), and queued in the motion buffer (2).  Nothing runs until
 * simrig_poll() or simrig_advance().
 * @retval 0 queued
 * @retval 1 ignored: for another incarnation, a duplicate, or the queue
 *           is full (logged)
 */
int	simrig_command(struct simrig *r, const struct simrig_cmd *c);

/*
 * A heartbeat: the time grant (1) and the watchdog (4).
 * @param[in] wall_ns  monotonic wall time of its arrival (ns)
 * @retval 0 taken
 * @retval 1 ignored: for another incarnation
 */
int	simrig_heartbeat(struct simrig *r, const struct simrig_hb *hb,
	    int64_t wall_ns);

/* --- running -------------------------------------------------------------- */

/*
 * Say who we are at start: a status and a state.
 * @param[in] wall_ns  monotonic wall time now: the watchdog starts here
 * @retval 0 / -1 (a sink failed)
 */
int	simrig_start(struct simrig *r, const struct simrig_sink *sk,
	    int64_t wall_ns);

/*
 * Execute what the motion buffer allows now, and after a new session
 * announce the status and a state.  Does nothing while silent.
 * @retval 0 / -1 (a sink failed)
 */
int	simrig_poll(struct simrig *r, const struct simrig_sink *sk);

/*
 * Run the model as far as it may go now, publishing as the contract says:
 * lock-step, up to the newest grant once every command it presumes has
 * arrived (1); hardware-like, up to rt_until_ns (how far real time x pace
 * has come, in rig time; grants are ignored), after the watchdog check.
 * @param[in] wall_ns      monotonic wall time now (watchdog)
 * @param[in] rt_until_ns  hardware-like only: run to here (rig ns)
 * @retval 0 / -1 (a sink failed)
 */
int	simrig_advance(struct simrig *r, const struct simrig_sink *sk,
	    int64_t wall_ns, int64_t rt_until_ns);

/* Publish the status now (the adapter's "still here" every second). */
int	simrig_status(struct simrig *r, const struct simrig_sink *sk);

/* --- queries ---------------------------------------------------------------- */

/* The rig's clock (ns). */
int64_t	simrig_now_ns(const struct simrig *r);

/* Has a dropout fault fired (the adapter should leave the domain)? */
int	simrig_gone(const struct simrig *r);

/* Has a silent fault fired (nothing is published any more)? */
int	simrig_silent(const struct simrig *r);

/* What a SegmentState published now would say. */
void	simrig_get_state(const struct simrig *r, struct simrig_state *out);

/* What a RigStatus published now would say. */
void	simrig_get_status(const struct simrig *r, struct simrig_status *out);

/*
 * A command of the current session arrived at wall_ns: the daemon is alive
 * (the watchdog counts from here as from a heartbeat, so a move that
 * arrives before the heartbeat after a stall is not stopped at once).
 */
void	simrig_touch(struct simrig *r, int64_t wall_ns);

#endif /* SIMRIG_H */
