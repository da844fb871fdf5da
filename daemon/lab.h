/*
 * lab.h -- a lab of rigs (lab.c): which rig a command names, a campaign
 * split over the rigs that run it, the split campaign's end.
 */
#ifndef LAB_H
#define LAB_H

#include <stddef.h>
#include <stdint.h>

struct probed;
struct probed_rig;
struct campaign_spec;

/*
 * Open the lab's next rig: its link (rig id; "" the first that reports),
 * its core, its time line and, with --sim, its simulator (seed --seed +
 * its index, so each rig's data is its own and the same in every run).
 * Whatever it opened is closed by lab_close_rig(), also on failure.
 * @retval 0 / -1 (logged)
 */
int	lab_open_rig(struct probed *pd, const char *id);
void	lab_close_rig(struct probed_rig *pr);

/* --rig '*': open a link for each rig the scan found since (once a second). */
void	lab_discover(struct probed *pd, int64_t mono_ns);

/* The rig's id: as it reported, else as configured. */
const char *lab_rig_name(const struct probed_rig *pr);

/* The rig id the store binds the rig's rows to: NULL on a one-rig daemon. */
const char *lab_bound(const struct probed_rig *pr);

/* The rig of that id ("" or NULL: the only rig of a one-rig daemon). */
struct probed_rig *lab_find(struct probed *pd, const char *id);

/* "a, b, c": every rig's id. */
void	lab_names(const struct probed *pd, char *out, size_t len);

/*
 * Campaign id (queued, bound to no rig) is at the head of the queue and
 * rig asker wants work: split it over the rigs that may run it now.
 * @retval 1 split (every child queued, the parent running)
 * @retval 0 not split: the asker runs it whole
 * @retval 2 not for the asker (it names other rigs): leave it queued
 * @retval -1 a store failure
 */
int	lab_split(struct probed_rig *asker, int64_t id,
	    const struct campaign_spec *cs);

/*
 * Rig pr's share was paused by the core (a fault, a safety stop): hand
 * the rest to the other rigs that are clear, and stop the share (lab.c
 * (4)).  The effects are the caller's to carry out.
 */
void	lab_handover(struct probed_rig *pr);

/*
 * Sum up every split campaign whose children all ended but whose own end
 * is not recorded (lab.c (3), (5)): after a share's end, at start-up, and
 * again while the store refuses it.
 * @retval 0 / -1 (the store refused; try again later)
 */
int	lab_settle(struct probed *pd);

#endif /* LAB_H */
