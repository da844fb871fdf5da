/*
 * test_vocab.c -- one vocabulary: the words of daemon/core/vocab.h and the
 * trial states of core.h against the schema's CHECK lists
 * (storage/schema.sql.h) and the OpenAPI document's enums
 * (daemon/http/openapi.json), so that a new word cannot be missing from one of
 * them.  /metrics and /status take their words from the same tables.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <jansson.h>

#include "core.h"
#include "schema.sql.h"
#include "vocab.h"

/* The words of `table` (n of them) are those of `words` (a JSON array). */
static void
same_words(const char *what, const char *const *table, int n,
    const json_t *words, int skip_empty)
{
	size_t	i;
	int	k, m = 0;

	assert_non_null(words);
	for (i = 0; i < json_array_size(words); i++) {
		const char *w = json_string_value(json_array_get(words, i));

		assert_non_null(w);
		if (skip_empty && *w == '\0')
			continue;
		if (vocab_find(table, n, w) == -1)
			fail_msg("%s: \"%s\" is in the document, not in the "
			    "vocabulary", what, w);
		m++;
	}
	for (k = 0; k < n; k++) {
		int	found = 0;

		for (i = 0; i < json_array_size(words); i++)
			found |= strcmp(json_string_value(json_array_get(words,
			    i)), table[k]) == 0;
		if (!found)
			fail_msg("%s: \"%s\" is in the vocabulary, not in the "
			    "document", what, table[k]);
	}
	assert_int_equal(m, n);
}

static json_t *
openapi(void)
{
	const char	*dir = getenv("PROBED_SRC");
	char		 path[512];
	json_error_t	 je;
	json_t		*d;

	snprintf(path, sizeof(path), "%s/daemon/http/openapi.json", dir ? dir : ".");
	if ((d = json_load_file(path, 0, &je)) == NULL)
		fail_msg("%s: %s", path, je.text);
	return d;
}

static json_t *
schema_enum(json_t *d, const char *schema, const char *prop)
{
	return json_object_get(json_object_get(json_object_get(json_object_get(
	    json_object_get(json_object_get(d, "components"), "schemas"),
	    schema), "properties"), prop), "enum");
}

static void
test_openapi(void **state)
{
	json_t	*d = openapi();

	(void)state;
	same_words("Status.state", vocab_state_names, VOCAB_STATE_N,
	    schema_enum(d, "Status", "state"), 0);
	same_words("Status.phase", core_trial_state_names, CORE_T_N,
	    schema_enum(d, "Status", "phase"), 1);
	same_words("Trial.status", vocab_trial_status_names, VOCAB_TRIAL_N,
	    schema_enum(d, "Trial", "status"), 0);
	same_words("Campaign.status", vocab_campaign_status_names,
	    VOCAB_CAMPAIGN_N, schema_enum(d, "Campaign", "status"), 0);
	json_decref(d);
}

/* The CHECK (status IN (...)) list of `table` in the schema, as words. */
static json_t *
schema_check(const char *table)
{
	char	 key[64], sql[16384] = "";
	char	*p, *end;
	json_t	*a = json_array();
	size_t	 i;

	for (i = 0; i < sizeof(schema_migrations) / sizeof(*schema_migrations);
	    i++)
		strncat(sql, schema_migrations[i], sizeof(sql) - strlen(sql) - 1);
	snprintf(key, sizeof(key), "CREATE TABLE %s (", table);
	assert_non_null(p = strstr(sql, key));
	assert_non_null(p = strstr(p, "status TEXT NOT NULL"));
	assert_non_null(p = strstr(p, "IN"));
	assert_non_null(p = strchr(p, '('));
	assert_non_null(end = strchr(p, ')'));
	while ((p = strchr(p, '\'')) != NULL && p < end) {
		char	*q = strchr(p + 1, '\'');

		json_array_append_new(a, json_stringn(p + 1, (size_t)(q - p - 1)));
		p = q + 1;
	}
	return a;
}

static void
test_schema(void **state)
{
	json_t	*a;

	(void)state;
	same_words("trials.status", vocab_trial_status_names, VOCAB_TRIAL_N,
	    a = schema_check("trials"), 0);
	json_decref(a);
	same_words("campaigns.status", vocab_campaign_status_names,
	    VOCAB_CAMPAIGN_N, a = schema_check("campaigns"), 0);
	json_decref(a);
}

/* No word twice in a table; the phases are the trial states' names. */
static void
test_tables(void **state)
{
	const struct { const char *const *t; int n; } tbl[] = {
		{ vocab_trial_status_names, VOCAB_TRIAL_N },
		{ vocab_campaign_status_names, VOCAB_CAMPAIGN_N },
		{ vocab_state_names, VOCAB_STATE_N },
		{ vocab_phase_names, VOCAB_PHASE_N },
		{ vocab_event_names, VOCAB_EV_N },
	};
	size_t	i;
	int	j, k;

	(void)state;
	for (i = 0; i < sizeof(tbl) / sizeof(tbl[0]); i++)
		for (j = 0; j < tbl[i].n; j++) {
			assert_non_null(tbl[i].t[j]);
			for (k = j + 1; k < tbl[i].n; k++)
				assert_string_not_equal(tbl[i].t[j], tbl[i].t[k]);
		}
	assert_int_equal(VOCAB_PHASE_N, CORE_T_N);
	for (j = 0; j < CORE_T_N; j++)
		assert_string_equal(vocab_phase_names[j],
		    core_trial_state_names[j]);
}

int
main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_openapi),
		cmocka_unit_test(test_schema),
		cmocka_unit_test(test_tables),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
