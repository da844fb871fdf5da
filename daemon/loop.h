/*
 * loop.h -- the main loop: the one thread that owns the experiment.
 */
#ifndef LOOP_H
#define LOOP_H

struct probed;

/*
 * Wait for the rig, then run the campaign queue until a stop is requested
 * (*pd_stop) or, with --once, until the queue is empty.
 * @retval 0 stopped as asked
 * @retval -1 no rig, or a DDS or store failure (logged)
 */
int	loop_run(struct probed *pd);

#endif /* LOOP_H */
