/*
 * test_interlock.c -- the interlock rules (travel, lead, force) and the
 * classification of force samples, case by case; and SHA-256 against the
 * FIPS 180-4 test vectors.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "interlock.h"
#include "sha256.h"

static void
test_interlock_travel_and_lead(void **state)
{
	static const struct {
		const char	*id;
		double		 cmd[4];
		int		 seg;
		double		 target;
		int		 want;
	} cases[] = {
		{ "il-1.1", { 0, 0, 0, 0 }, -1, 70.0, 0 },
		{ "il-1.2", { 0, 0, 0, 0 }, -1, 72.0, 0 },	/* depth + margin */
		{ "il-1.3", { 0, 0, 0, 0 }, -1, 72.1, -1 },
		{ "il-1.4", { 0, 0, 0, 0 }, -1, -0.1, -1 },
		{ "il-1.5", { 0, 0, 0, 0 }, -1, NAN, -1 },
		{ "il-1.6", { 0, 0, 0, 0 }, 4, 5.0, -1 },
		{ "il-1.7", { 5, 5, 5, 0 }, 0, 10.0, -1 },	/* leads by 10 */
		{ "il-1.8", { 5, 5, 5, 5 }, 0, 10.0, 0 },	/* leads by 5 */
		{ "il-1.9", { 10, 5, 5, 5 }, 1, 10.0, 0 },
	};
	struct interlock	il = { 5.0, 70.0, 5.0 };
	char			why[128];
	size_t			i;

	(void)state;
	for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++)
		if (interlock_move_ok(&il, cases[i].cmd, cases[i].seg,
		    cases[i].target, why, sizeof(why)) != cases[i].want)
			fail_msg("%s: want %d", cases[i].id, cases[i].want);
	/* Never beyond the probe, whatever the depth. */
	il.il_depth_mm = 200;
	assert_int_equal(interlock_move_ok(&il, cases[0].cmd, -1, 130.5, why,
	    sizeof(why)), -1);
}

static void
test_interlock_classify_and_force(void **state)
{
	struct interlock	il = { 5.0, 70.0, 0 };

	(void)state;
	assert_int_equal(interlock_classify(1, 0, 0, 7, 100, 0.1),
	    INTERLOCK_S_OK);
	assert_int_equal(interlock_classify(0, 7, 100, 8, 101, 0.1),
	    INTERLOCK_S_OK);
	assert_int_equal(interlock_classify(0, 7, 100, 10, 103, 0.1),
	    INTERLOCK_S_GAP);
	assert_int_equal(interlock_classify(0, 7, 100, 7, 101, 0.1),
	    INTERLOCK_S_DUPLICATE);
	assert_int_equal(interlock_classify(0, 7, 100, 8, 99, 0.1),
	    INTERLOCK_S_BACKWARDS);
	assert_int_equal(interlock_classify(0, 7, 100, 8, 101, NAN),
	    INTERLOCK_S_NAN);
	assert_int_equal(interlock_classify(0, 7, 100, 8, 101, INFINITY),
	    INTERLOCK_S_NAN);
	assert_false(interlock_over_force(&il, 5.0));
	assert_true(interlock_over_force(&il, 5.001));
	assert_false(interlock_over_force(&il, NAN));
}

static void
test_sha256_fips_vectors(void **state)
{
	static const struct {
		const char	*msg;
		const char	*hex;
	} v[] = {
		{ "", "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855" },
		{ "abc", "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad" },
		{ "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq",
		  "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1" },
	};
	struct sha256	c;
	char		h[65];
	size_t		i;

	(void)state;
	for (i = 0; i < sizeof(v) / sizeof(v[0]); i++) {
		sha256_init(&c);
		sha256_update(&c, v[i].msg, strlen(v[i].msg));
		sha256_hex(&c, h);
		assert_string_equal(h, v[i].hex);
	}
	sha256_init(&c);		/* a million 'a', fed unevenly */
	for (i = 0; i < 1000000; i += 7)
		sha256_update(&c, "aaaaaaa", i + 7 <= 1000000 ? 7 : 1000000 - i);
	sha256_hex(&c, h);
	assert_string_equal(h,
	    "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_interlock_travel_and_lead),
		cmocka_unit_test(test_interlock_classify_and_force),
		cmocka_unit_test(test_sha256_fips_vectors),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
