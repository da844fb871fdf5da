/*
 * campaign.h -- a campaign: methods x repeats on fresh samples (its JSON
 * document is campaign_doc.h's).  Every field defaults to the paper's
 * protocol (section II.F), so "{}" is the paper's campaign.
 */
#ifndef CAMPAIGN_H
#define CAMPAIGN_H

#include <stddef.h>
#include <stdint.h>

#include "plan.h"
#include "vocab.h"

#define CAMPAIGN_MAX_METHODS	8
#define CAMPAIGN_ERR_LEN	256

/* Limits a campaign is validated against (mm, mm/s, s). */
#define CAMPAIGN_SPEED_MAX_MM_S	VOCAB_SPEED_MAX_MM_S	/* the actuators' top speed */
#define CAMPAIGN_SPEED_MIN_MM_S	0.01	/* slower is not an insertion */
#define CAMPAIGN_STROKE_MIN_MM	0.1	/* 4 x 862 moves at most */
#define CAMPAIGN_BOX_MM		VOCAB_BOX_MM		/* sample box length */
#define CAMPAIGN_PROBE_MM	VOCAB_PROBE_MM		/* probe length */
#define CAMPAIGN_REPEATS_MAX	100
#define CAMPAIGN_HOLD_MAX_S	3600.0
#define CAMPAIGN_MAX_RIGS	16	/* rigs a campaign may name */
#define CAMPAIGN_RIG_ID_LEN	33	/* a rig id and its NUL */

enum campaign_order {
	CAMPAIGN_ORDER_BLOCKED = 0,	/* all repeats of a method, then the next */
	CAMPAIGN_ORDER_INTERLEAVED,	/* one of each method in turn */
	CAMPAIGN_ORDER_RANDOMIZED	/* a seeded shuffle */
};

struct campaign_method {
	enum plan_method cm_method;
	double		 cm_speed_mm_s;	/* probe (direct) or segment (reciprocal) speed */
	double		 cm_stroke_mm;	/* reciprocal only */
};

struct campaign_spec {
	char			cs_name[128];
	char			cs_operator[64];
	struct campaign_method	cs_methods[CAMPAIGN_MAX_METHODS];
	int			cs_nmethods;
	double			cs_depth_mm;
	int			cs_repeats;	/* per method */
	double			cs_hold_s;
	enum campaign_order	cs_order;
	uint64_t		cs_order_seed;
	int			cs_retry_limit;	/* replacement trials, in total */
	/* the rigs it may use (a lab); none named: every rig that is ready */
	char			cs_rigs[CAMPAIGN_MAX_RIGS][CAMPAIGN_RIG_ID_LEN];
	int			cs_nrigs;
	char			cs_notes[1024];
};

/* The paper's campaign. */
void	campaign_spec_default(struct campaign_spec *cs);

/* The method's name as stored: "direct" | "reciprocal". */
const char *campaign_method_name(enum plan_method m);

/* A method's plan spec at the campaign's depth. */
void	campaign_plan(const struct campaign_spec *cs, int method_idx,
	    struct plan_spec *ps);

/*
 * The trial order: method index of each of the nmethods x repeats trials.
 * @param[out] out  at least cs_nmethods * cs_repeats entries
 * @retval the number of trials
 */
int	campaign_order(const struct campaign_spec *cs, int *out);

/* Is this the paper's protocol (methods, depth, hold; repeats may differ)? */
int	campaign_is_paper(const struct campaign_spec *cs);

/*
 * A name for a campaign that was given none, after what it runs:
 * "paper protocol", or e.g. "reciprocal 1 mm/s x 5 mm, 70 mm".
 */
void	campaign_describe(const struct campaign_spec *cs, char *out, size_t len);

#endif /* CAMPAIGN_H */
