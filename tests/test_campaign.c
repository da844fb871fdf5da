/*
 * test_campaign.c -- campaign documents: "{}" is the paper's protocol,
 * every bad field gets 400 or 422 with a message, the normalised form
 * parses back to the same campaign, and the trial orders.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "campaign_doc.h"

static void
test_campaign_empty_is_paper(void **state)
{
	struct campaign_spec	cs;
	char			err[CAMPAIGN_ERR_LEN];

	(void)state;
	assert_int_equal(campaign_spec_parse("{}", 2, &cs, err), 0);
	assert_int_equal(cs.cs_nmethods, 3);
	assert_int_equal(cs.cs_methods[0].cm_method, PLAN_DIRECT);
	assert_true(cs.cs_methods[0].cm_speed_mm_s == 1.0);
	assert_int_equal(cs.cs_methods[1].cm_method, PLAN_RECIPROCAL);
	assert_true(cs.cs_methods[1].cm_speed_mm_s == 4.0);
	assert_true(cs.cs_methods[1].cm_stroke_mm == 5.0);
	assert_true(cs.cs_methods[2].cm_speed_mm_s == 1.0);
	assert_true(cs.cs_depth_mm == 70.0);
	assert_int_equal(cs.cs_repeats, 6);
	assert_true(cs.cs_hold_s == 30.0);
	assert_int_equal(cs.cs_order, CAMPAIGN_ORDER_BLOCKED);
}

static void
test_campaign_bad_input_table(void **state)
{
	static const struct {
		const char	*id;
		const char	*json;
		int		 want;
	} cases[] = {
		{ "bad-1.1", "", 400 },
		{ "bad-1.2", "[]", 400 },
		{ "bad-1.3", "{\"depth_mm\":", 400 },
		{ "bad-1.4", "{\"depth\":70}", 400 },		/* unknown field */
		{ "bad-1.5", "{\"depth_mm\":\"70\"}", 400 },
		{ "bad-1.6", "{\"depth_mm\":90}", 422 },	/* box is 86.2 */
		{ "bad-1.7", "{\"depth_mm\":0}", 422 },
		{ "bad-1.8", "{\"repeats\":0}", 422 },
		{ "bad-1.9", "{\"repeats\":101}", 422 },
		{ "bad-1.10", "{\"repeats\":1.5}", 400 },
		{ "bad-1.11", "{\"methods\":[]}", 422 },
		{ "bad-1.12", "{\"methods\":[{\"method\":\"drill\"}]}", 422 },
		{ "bad-1.13", "{\"methods\":[{\"method\":\"direct\",\"speed_mm_s\":0}]}", 422 },
		{ "bad-1.14", "{\"methods\":[{\"method\":\"direct\",\"speed_mm_s\":-1}]}", 422 },
		{ "bad-1.15", "{\"methods\":[{\"method\":\"direct\",\"speed_mm_s\":1e9}]}", 422 },
		{ "bad-1.16", "{\"methods\":[{\"method\":\"reciprocal\",\"stroke_mm\":80}]}", 422 },
		{ "bad-1.17", "{\"methods\":[{\"method\":\"direct\",\"stroke_mm\":5}]}", 422 },
		{ "bad-1.18", "{\"name\":\"a\",\"name\":\"b\"}", 400 },	/* duplicate */
		{ "bad-1.19", "{\"order\":\"sideways\"}", 422 },
		{ "bad-1.20", "{\"hold_s\":-1}", 422 },
		{ "bad-1.21", "{\"methods\":[1]}", 400 },
		{ "bad-1.22", "{\"order_seed\":-3}", 422 },
	};
	struct campaign_spec	cs;
	char			err[CAMPAIGN_ERR_LEN];
	size_t			i;
	int			rc;

	(void)state;
	for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		err[0] = '\0';
		rc = campaign_spec_parse(cases[i].json, strlen(cases[i].json),
		    &cs, err);
		if (rc != cases[i].want)
			fail_msg("%s: %s: got %d, want %d (%s)", cases[i].id,
			    cases[i].json, rc, cases[i].want, err);
		if (err[0] == '\0')
			fail_msg("%s: no message", cases[i].id);
	}
}

static void
test_campaign_dump_round_trips(void **state)
{
	static const char doc[] = "{\"name\":\"short\",\"operator\":\"tp\","
	    "\"methods\":[{\"method\":\"reciprocal\",\"speed_mm_s\":2.5,"
	    "\"stroke_mm\":2}],\"depth_mm\":12,\"repeats\":3,\"hold_s\":1.5,"
	    "\"order\":\"randomized\",\"order_seed\":9,\"notes\":\"n\"}";
	struct campaign_spec	a, b;
	char			err[CAMPAIGN_ERR_LEN], *s;

	(void)state;
	assert_int_equal(campaign_spec_parse(doc, strlen(doc), &a, err), 0);
	assert_non_null(s = campaign_spec_dump(&a));
	assert_int_equal(campaign_spec_parse(s, strlen(s), &b, err), 0);
	free(s);
	assert_string_equal(b.cs_name, "short");
	assert_string_equal(b.cs_operator, "tp");
	assert_int_equal(b.cs_nmethods, 1);
	assert_true(b.cs_methods[0].cm_speed_mm_s == 2.5);
	assert_true(b.cs_methods[0].cm_stroke_mm == 2.0);
	assert_true(b.cs_depth_mm == 12.0);
	assert_int_equal(b.cs_repeats, 3);
	assert_true(b.cs_hold_s == 1.5);
	assert_int_equal(b.cs_order, CAMPAIGN_ORDER_RANDOMIZED);
	assert_int_equal((int)b.cs_order_seed, 9);
}

static void
test_campaign_orders(void **state)
{
	struct campaign_spec	cs;
	int			o[18], o2[18], i, count[3];

	(void)state;
	campaign_spec_default(&cs);
	assert_int_equal(campaign_order(&cs, o), 18);
	for (i = 0; i < 18; i++)
		assert_int_equal(o[i], i / 6);
	cs.cs_order = CAMPAIGN_ORDER_INTERLEAVED;
	campaign_order(&cs, o);
	for (i = 0; i < 18; i++)
		assert_int_equal(o[i], i % 3);
	cs.cs_order = CAMPAIGN_ORDER_RANDOMIZED;
	cs.cs_order_seed = 42;
	campaign_order(&cs, o);
	campaign_order(&cs, o2);
	assert_memory_equal(o, o2, sizeof(o));	/* seeded: repeatable */
	memset(count, 0, sizeof(count));
	for (i = 0; i < 18; i++)
		count[o[i]]++;
	for (i = 0; i < 3; i++)
		assert_int_equal(count[i], 6);	/* a permutation */
	cs.cs_order_seed = 43;
	campaign_order(&cs, o2);
	assert_memory_not_equal(o, o2, sizeof(o));
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_campaign_empty_is_paper),
		cmocka_unit_test(test_campaign_bad_input_table),
		cmocka_unit_test(test_campaign_dump_round_trips),
		cmocka_unit_test(test_campaign_orders),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
