/*
 * campaign.c -- a campaign's pure parts: the paper's defaults, a method's
 * plan at the campaign's depth, and the trial order (blocked, interleaved
 * or a seeded shuffle).  The JSON document is campaign_doc.c's, outside
 * the core.
 *
 * Pure functions of their arguments.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "campaign.h"

void
campaign_spec_default(struct campaign_spec *cs)
{
	memset(cs, 0, sizeof(*cs));
	snprintf(cs->cs_name, sizeof(cs->cs_name), "paper protocol");
	cs->cs_methods[0] = (struct campaign_method){ PLAN_DIRECT, 1.0, 0 };
	cs->cs_methods[1] = (struct campaign_method){ PLAN_RECIPROCAL, 4.0, 5.0 };
	cs->cs_methods[2] = (struct campaign_method){ PLAN_RECIPROCAL, 1.0, 5.0 };
	cs->cs_nmethods = 3;
	cs->cs_depth_mm = 70.0;
	cs->cs_repeats = 6;
	cs->cs_hold_s = 30.0;
	cs->cs_order = CAMPAIGN_ORDER_BLOCKED;
	cs->cs_order_seed = 1;
	cs->cs_retry_limit = 6;
}

const char *
campaign_method_name(enum plan_method m)
{
	return m == PLAN_DIRECT ? "direct" : "reciprocal";
}

void
campaign_plan(const struct campaign_spec *cs, int method_idx,
    struct plan_spec *ps)
{
	const struct campaign_method	*cm = &cs->cs_methods[method_idx];

	ps->ps_method = cm->cm_method;
	ps->ps_speed_mm_s = cm->cm_speed_mm_s;
	ps->ps_stroke_mm = cm->cm_stroke_mm;
	ps->ps_depth_mm = cs->cs_depth_mm;
}

/* splitmix64: a small, well-mixed generator for the randomized order. */
static uint64_t
campaign_rand(uint64_t *x)
{
	uint64_t	z = (*x += UINT64_C(0x9e3779b97f4a7c15));

	z = (z ^ (z >> 30)) * UINT64_C(0xbf58476d1ce4e5b9);
	z = (z ^ (z >> 27)) * UINT64_C(0x94d049bb133111eb);
	return z ^ (z >> 31);
}

int
campaign_order(const struct campaign_spec *cs, int *out)
{
	uint64_t	x = cs->cs_order_seed;
	int		n = cs->cs_nmethods * cs->cs_repeats, i, j, t;

	for (i = 0; i < n; i++)
		out[i] = cs->cs_order == CAMPAIGN_ORDER_BLOCKED ?
		    i / cs->cs_repeats : i % cs->cs_nmethods;
	if (cs->cs_order == CAMPAIGN_ORDER_RANDOMIZED)
		for (i = n - 1; i > 0; i--) {	/* Fisher-Yates */
			j = (int)(campaign_rand(&x) % (uint64_t)(i + 1));
			t = out[i];
			out[i] = out[j];
			out[j] = t;
		}
	return n;
}

int
campaign_is_paper(const struct campaign_spec *cs)
{
	struct campaign_spec	p;
	int			m;

	campaign_spec_default(&p);
	if (cs->cs_nmethods != p.cs_nmethods || cs->cs_depth_mm !=
	    p.cs_depth_mm || cs->cs_hold_s != p.cs_hold_s)
		return 0;
	for (m = 0; m < p.cs_nmethods; m++)
		if (cs->cs_methods[m].cm_method != p.cs_methods[m].cm_method ||
		    cs->cs_methods[m].cm_speed_mm_s !=
		    p.cs_methods[m].cm_speed_mm_s ||
		    (p.cs_methods[m].cm_method == PLAN_RECIPROCAL &&
		    cs->cs_methods[m].cm_stroke_mm !=
		    p.cs_methods[m].cm_stroke_mm))
			return 0;
	return 1;
}

void
campaign_describe(const struct campaign_spec *cs, char *out, size_t len)
{
	const struct campaign_method	*cm;
	size_t				 n = 0;
	int				 m;

	if (campaign_is_paper(cs)) {
		snprintf(out, len, "paper protocol");
		return;
	}
	out[0] = '\0';
	for (m = 0; m < cs->cs_nmethods && n < len; m++) {
		cm = &cs->cs_methods[m];
		if (cm->cm_method == PLAN_RECIPROCAL)
			n += (size_t)snprintf(out + n, len - n, "%sreciprocal "
			    "%g mm/s x %g mm", m ? " + " : "", cm->cm_speed_mm_s,
			    cm->cm_stroke_mm);
		else
			n += (size_t)snprintf(out + n, len - n, "%sdirect %g mm/s",
			    m ? " + " : "", cm->cm_speed_mm_s);
	}
	if (n < len)
		snprintf(out + n, len - n, ", %g mm", cs->cs_depth_mm);
}
