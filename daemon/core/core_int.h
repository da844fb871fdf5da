/*
 * core_int.h -- private to daemon/core/: the effect emitters the state
 * machines share, and the two machines' entry points (also used by the
 * unit test that walks every (state, event) pair).
 */
#ifndef CORE_INT_H
#define CORE_INT_H

#include "core.h"

/* Append an effect of kind k (zeroed but for campaign/seq); NULL if lost. */
struct core_fx *core_fx_add(struct core *c, enum core_fx_kind k);

/* An effect about the current trial (fx_campaign, fx_seq filled). */
struct core_fx *core_fx_trial(struct core *c, enum core_fx_kind k);

/* A log line (level 0 info, 1 warning, 2 debug). */
void	core_log(struct core *c, int level, const char *fmt, ...)
	    __attribute__((format(printf, 3, 4)));

/* A recorded event about the current trial (or campaign if seq -1). */
void	core_event(struct core *c, int64_t t_ns, enum vocab_event kind,
	    const char *detail);

/* Rig commands: give the next id, append the effect.  @retval the id */
uint64_t core_rig_move(struct core *c, int seg, double target_mm,
	    double speed_mm_s, uint64_t after);
uint64_t core_rig_plain(struct core *c, enum core_fx_kind k);

/* The trial machine (core_trial.c). */
void	core_trial_reset(struct core_trial *t);	/* keeps the series' memory */
void	core_trial_free(struct core_trial *t);	/* and frees it */
int	core_trial_fsm(struct core *c, enum core_trial_event ev, int64_t t_ns);
int	core_trial_start(struct core *c, int seq);
void	core_trial_fault(struct core *c, int64_t t_ns, const char *reason);
double	core_retract_mm_s(const struct core *c);
/* Within the surface's tolerance (NaN: not known, so not). */
int	core_at_surface(double pos_mm);
/* Is a segment away from the surface?  *seg says which. */
int	core_inside(const struct core *c, int *seg);
int64_t	core_retract_budget_ns(const struct core *c);
void	core_trial_flush(struct core *c);
void	core_trial_tick(struct core *c, int advanced);
int	core_trial_may_run_ahead(const struct core *c, int64_t horizon_ns);
void	core_trial_on_state(struct core *c, const struct core_state_ev *ev);
void	core_trial_on_sample(struct core *c, const struct core_status_ev *ev);
void	core_trial_use_pending(struct core *c);
int	core_trial_preflight(const struct core *c, char *why, size_t len);

/* The campaign machine (core_campaign.c). */
int	core_camp_fsm(struct core *c, enum core_camp_event ev);
/*
 * Let go of the campaign without ending it and ask the adapter to load
 * it again (CORE_FX_LOAD_CAMPAIGN): its trial rows as the store has them.
 */
void	core_camp_reload(struct core *c);
/* Latch a safety stop (idempotent) and pause the campaign. */
void	core_latch(struct core *c, const char *reason);

/* Is this trial state one of LOADING .. RETRACT? */
#define CORE_T_ACTIVE_MASK	((1u << CORE_T_LOADING) | (1u << CORE_T_TARE) | \
	(1u << CORE_T_PREFLIGHT) | (1u << CORE_T_INSERT) | \
	(1u << CORE_T_HOLD) | (1u << CORE_T_RETRACT))
#define CORE_T_IS_ACTIVE(s)	((CORE_T_ACTIVE_MASK >> (s)) & 1u)

#endif /* CORE_INT_H */
