/*
 * report.h -- the per-method tables of a campaign (the paper's Tables I and
 * II computed from the recorded trials), for the terminal.
 */
#ifndef REPORT_H
#define REPORT_H

#include <stdint.h>
#include <stdio.h>

struct store;

/*
 * Print campaign id's per-method table: trials, mean +- SD of peak force
 * (N) and work (mJ), and the X displacement at [5,3] (mm), beside the
 * paper's values where the method is one of the paper's.
 * @retval 0 / -1 (store failure)
 */
int	report_campaign(struct store *st, int64_t id, FILE *out);

#endif /* REPORT_H */
