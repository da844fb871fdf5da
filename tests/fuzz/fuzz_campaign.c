/*
 * fuzz_campaign.c -- libFuzzer harness for the campaign document: strict
 * parsing and physical validation (campaign_spec_parse()), and for what a
 * valid campaign then drives: its normalised form, its trial order and
 * every method's plan.
 *
 * Invariants checked (a violation aborts, which libFuzzer reports): a
 * document that parses dumps to one that parses again to the same dump;
 * the trial order names only existing methods; every move of a valid
 * campaign's plan stays within the depth and the probe's length.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "campaign_doc.h"
#include "plan.h"

int	LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct campaign_spec	 cs, cs2;
	struct plan_spec	 ps;
	struct plan_move	 pm;
	char			 err[CAMPAIGN_ERR_LEN], *d1 = NULL, *d2 = NULL;
	int			 order[CAMPAIGN_MAX_METHODS * CAMPAIGN_REPEATS_MAX];
	int			 i, n, m, k;

	if (campaign_spec_parse((const char *)data, size, &cs, err) != 0) {
		if (memchr(err, '\0', sizeof(err)) == NULL)
			abort();
		return 0;
	}
	if ((d1 = campaign_spec_dump(&cs)) == NULL)
		abort();
	if (campaign_spec_parse(d1, strlen(d1), &cs2, err) != 0) {
		fprintf(stderr, "re-parse failed: %s: %s\n", err, d1);
		abort();
	}
	if ((d2 = campaign_spec_dump(&cs2)) == NULL || strcmp(d1, d2) != 0)
		abort();
	n = campaign_order(&cs, order);
	if (n != cs.cs_nmethods * cs.cs_repeats)
		abort();
	for (i = 0; i < n; i++)
		if (order[i] < 0 || order[i] >= cs.cs_nmethods)
			abort();
	for (m = 0; m < cs.cs_nmethods; m++) {
		campaign_plan(&cs, m, &ps);
		if (plan_check(&ps, NULL) != 0 || (k = plan_count(&ps)) < 1)
			abort();
		for (i = 0; i < k && i < 4096; i++) {
			if (plan_move(&ps, i, &pm) == -1)
				abort();
			if (!(pm.pm_target_mm >= 0) ||
			    pm.pm_target_mm > cs.cs_depth_mm + 1e-9 ||
			    pm.pm_target_mm > CAMPAIGN_PROBE_MM ||
			    !(pm.pm_speed_mm_s > 0) ||
			    pm.pm_speed_mm_s > CAMPAIGN_SPEED_MAX_MM_S)
				abort();
		}
		if (!(plan_duration_s(&ps) >= 0))
			abort();
	}
	free(d1);
	free(d2);
	return 0;
}
