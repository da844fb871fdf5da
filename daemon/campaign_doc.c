/*
 * campaign_doc.c -- the campaign document: strict parsing and physical
 * validation (jansson), and the normalised form stored in SQLite.
 *
 * Pure functions of their arguments.  Validation happens here once, at the
 * boundary: a campaign that parsed is safe to run (see core/plan.h for
 * what each method's plan then guarantees).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "campaign_doc.h"

static const char *const campaign_order_names[] = {
	"blocked", "interleaved", "randomized"
};

/* A number field: absent keeps *v; present must be a finite number. */
static int
campaign_num(json_t *o, const char *key, double *v, char *err)
{
	json_t	*j = json_object_get(o, key);

	if (j == NULL)
		return 0;
	if (!json_is_number(j)) {
		snprintf(err, CAMPAIGN_ERR_LEN, "%s: must be a number", key);
		return 400;
	}
	*v = json_number_value(j);
	if (!isfinite(*v)) {
		snprintf(err, CAMPAIGN_ERR_LEN, "%s: must be finite", key);
		return 422;
	}
	return 0;
}

static int
campaign_str(json_t *o, const char *key, char *v, size_t vlen, char *err)
{
	json_t	*j = json_object_get(o, key);

	if (j == NULL)
		return 0;
	if (!json_is_string(j)) {
		snprintf(err, CAMPAIGN_ERR_LEN, "%s: must be a string", key);
		return 400;
	}
	if (json_string_length(j) >= vlen) {
		snprintf(err, CAMPAIGN_ERR_LEN, "%s: longer than %zu bytes", key,
		    vlen - 1);
		return 422;
	}
	snprintf(v, vlen, "%s", json_string_value(j));
	return 0;
}

/* Reject keys not in the list: a typo must not silently take a default. */
static int
campaign_known(json_t *o, const char *const *keys, const char *where,
    char *err)
{
	const char	*k, *const *p;
	json_t		*v;

	json_object_foreach(o, k, v) {
		for (p = keys; *p != NULL; p++)
			if (strcmp(k, *p) == 0)
				break;
		if (*p == NULL) {
			snprintf(err, CAMPAIGN_ERR_LEN, "%s: unknown field \"%s\"",
			    where, k);
			return 400;
		}
	}
	return 0;
}

static int
campaign_parse_method(json_t *m, int i, struct campaign_method *cm, char *err)
{
	static const char *const keys[] = {
		"method", "speed_mm_s", "stroke_mm", NULL
	};
	char	name[16] = "", where[32];
	int	rc;

	snprintf(where, sizeof(where), "methods[%d]", i);
	if (!json_is_object(m)) {
		snprintf(err, CAMPAIGN_ERR_LEN, "%s: must be an object", where);
		return 400;
	}
	if ((rc = campaign_known(m, keys, where, err)) != 0 ||
	    (rc = campaign_str(m, "method", name, sizeof(name), err)) != 0)
		return rc;
	if (strcmp(name, "direct") == 0)
		*cm = (struct campaign_method){ PLAN_DIRECT, 1.0, 0 };
	else if (strcmp(name, "reciprocal") == 0)
		*cm = (struct campaign_method){ PLAN_RECIPROCAL, 4.0, 5.0 };
	else {
		snprintf(err, CAMPAIGN_ERR_LEN, "%s.method: must be \"direct\" "
		    "or \"reciprocal\"", where);
		return name[0] == '\0' ? 400 : 422;
	}
	if ((rc = campaign_num(m, "speed_mm_s", &cm->cm_speed_mm_s, err)) != 0 ||
	    (rc = campaign_num(m, "stroke_mm", &cm->cm_stroke_mm, err)) != 0)
		return rc;
	if (cm->cm_method == PLAN_DIRECT && json_object_get(m, "stroke_mm")) {
		snprintf(err, CAMPAIGN_ERR_LEN, "%s.stroke_mm: only for "
		    "reciprocal insertion", where);
		return 422;
	}
	return 0;
}

/* Physical limits; see campaign.h. */
static int
campaign_validate(const struct campaign_spec *cs, char *err)
{
	const struct campaign_method	*cm;
	int				 i;

	if (cs->cs_depth_mm <= 0 || cs->cs_depth_mm > CAMPAIGN_BOX_MM) {
		snprintf(err, CAMPAIGN_ERR_LEN, "depth_mm: %g is outside "
		    "(0, %.1f], the sample box", cs->cs_depth_mm,
		    CAMPAIGN_BOX_MM);
		return 422;
	}
	if (cs->cs_repeats < 1 || cs->cs_repeats > CAMPAIGN_REPEATS_MAX) {
		snprintf(err, CAMPAIGN_ERR_LEN, "repeats: must be 1..%d",
		    CAMPAIGN_REPEATS_MAX);
		return 422;
	}
	if (cs->cs_hold_s < 0 || cs->cs_hold_s > CAMPAIGN_HOLD_MAX_S) {
		snprintf(err, CAMPAIGN_ERR_LEN, "hold_s: must be 0..%g",
		    CAMPAIGN_HOLD_MAX_S);
		return 422;
	}
	if (cs->cs_retry_limit < 0 || cs->cs_retry_limit > 1000) {
		snprintf(err, CAMPAIGN_ERR_LEN, "retry_limit: must be 0..1000");
		return 422;
	}
	for (i = 0; i < cs->cs_nmethods; i++) {
		cm = &cs->cs_methods[i];
		if (!(cm->cm_speed_mm_s >= CAMPAIGN_SPEED_MIN_MM_S) ||
		    cm->cm_speed_mm_s > CAMPAIGN_SPEED_MAX_MM_S) {
			snprintf(err, CAMPAIGN_ERR_LEN, "methods[%d].speed_mm_s: "
			    "must be in [%g, %g]", i, CAMPAIGN_SPEED_MIN_MM_S,
			    CAMPAIGN_SPEED_MAX_MM_S);
			return 422;
		}
		if (cm->cm_method == PLAN_RECIPROCAL &&
		    (!(cm->cm_stroke_mm >= CAMPAIGN_STROKE_MIN_MM) ||
		    cm->cm_stroke_mm > cs->cs_depth_mm)) {
			snprintf(err, CAMPAIGN_ERR_LEN, "methods[%d].stroke_mm: "
			    "must be in [%g, depth_mm]", i,
			    CAMPAIGN_STROKE_MIN_MM);
			return 422;
		}
	}
	return 0;
}

/* "rigs": the rig ids a lab's campaign may use, each once. */
static int
campaign_parse_rigs(json_t *root, struct campaign_spec *cs,
    char err[CAMPAIGN_ERR_LEN])
{
	json_t		*j, *r;
	const char	*id;
	size_t		 i;
	int		 k;

	if ((j = json_object_get(root, "rigs")) == NULL)
		return 0;
	if (!json_is_array(j)) {
		snprintf(err, CAMPAIGN_ERR_LEN, "rigs: must be an array of rig ids");
		return 400;
	}
	if (json_array_size(j) < 1 || json_array_size(j) > CAMPAIGN_MAX_RIGS) {
		snprintf(err, CAMPAIGN_ERR_LEN, "rigs: 1..%d rig ids",
		    CAMPAIGN_MAX_RIGS);
		return 422;
	}
	json_array_foreach(j, i, r) {
		if (!json_is_string(r)) {
			snprintf(err, CAMPAIGN_ERR_LEN, "rigs[%zu]: must be a "
			    "string", i);
			return 400;
		}
		id = json_string_value(r);
		if (*id == '\0' || strlen(id) >= CAMPAIGN_RIG_ID_LEN) {
			snprintf(err, CAMPAIGN_ERR_LEN, "rigs[%zu]: 1..%d "
			    "characters", i, CAMPAIGN_RIG_ID_LEN - 1);
			return 422;
		}
		for (k = 0; k < cs->cs_nrigs; k++)
			if (strcmp(cs->cs_rigs[k], id) == 0) {
				snprintf(err, CAMPAIGN_ERR_LEN, "rigs: \"%.32s\" "
				    "twice", id);
				return 422;
			}
		snprintf(cs->cs_rigs[cs->cs_nrigs++], CAMPAIGN_RIG_ID_LEN, "%s",
		    id);
	}
	return 0;
}

int
campaign_spec_parse(const char *json, size_t len, struct campaign_spec *cs,
    char err[CAMPAIGN_ERR_LEN])
{
	static const char *const keys[] = {
		"name", "operator", "methods", "depth_mm", "repeats", "hold_s",
		"order", "order_seed", "retry_limit", "notes", "rigs", NULL
	};
	json_error_t	 je;
	json_t		*root, *j, *m;
	double		 v;
	char		 order[16] = "";
	size_t		 i;
	int		 rc = 0, k;

	campaign_spec_default(cs);
	root = json_loadb(json, len, JSON_REJECT_DUPLICATES, &je);
	if (root == NULL) {
		snprintf(err, CAMPAIGN_ERR_LEN, "malformed JSON at line %d "
		    "column %d: %s", je.line, je.column, je.text);
		return 400;
	}
	if (!json_is_object(root)) {
		snprintf(err, CAMPAIGN_ERR_LEN, "a campaign must be a JSON object");
		rc = 400;
		goto done;
	}
	if ((rc = campaign_known(root, keys, "campaign", err)) != 0 ||
	    (rc = campaign_str(root, "name", cs->cs_name, sizeof(cs->cs_name),
	    err)) != 0 ||
	    (rc = campaign_str(root, "operator", cs->cs_operator,
	    sizeof(cs->cs_operator), err)) != 0 ||
	    (rc = campaign_str(root, "notes", cs->cs_notes,
	    sizeof(cs->cs_notes), err)) != 0 ||
	    (rc = campaign_num(root, "depth_mm", &cs->cs_depth_mm, err)) != 0 ||
	    (rc = campaign_num(root, "hold_s", &cs->cs_hold_s, err)) != 0 ||
	    (rc = campaign_str(root, "order", order, sizeof(order), err)) != 0 ||
	    (rc = campaign_parse_rigs(root, cs, err)) != 0)
		goto done;
	/* Counts and seeds must be integers. */
	for (k = 0; k < 3; k++) {
		const char *key = k == 0 ? "repeats" : k == 1 ? "order_seed" :
		    "retry_limit";

		if ((j = json_object_get(root, key)) == NULL)
			continue;
		if (!json_is_integer(j)) {
			snprintf(err, CAMPAIGN_ERR_LEN, "%s: must be an integer",
			    key);
			rc = 400;
			goto done;
		}
		v = (double)json_integer_value(j);
		if (k == 0)
			cs->cs_repeats = v < -1e6 || v > 1e6 ? -1 : (int)v;
		else if (k == 1) {
			if (json_integer_value(j) < 0) {
				snprintf(err, CAMPAIGN_ERR_LEN,
				    "order_seed: must be >= 0");
				rc = 422;
				goto done;
			}
			cs->cs_order_seed = (uint64_t)json_integer_value(j);
		} else
			cs->cs_retry_limit = v < -1e6 || v > 1e6 ? -1 : (int)v;
	}
	if (order[0] != '\0') {
		for (k = 0; k < 3; k++)
			if (strcmp(order, campaign_order_names[k]) == 0)
				break;
		if (k == 3) {
			snprintf(err, CAMPAIGN_ERR_LEN, "order: must be blocked, "
			    "interleaved or randomized");
			rc = 422;
			goto done;
		}
		cs->cs_order = (enum campaign_order)k;
	}
	if ((j = json_object_get(root, "methods")) != NULL) {
		if (!json_is_array(j)) {
			snprintf(err, CAMPAIGN_ERR_LEN, "methods: must be an array");
			rc = 400;
			goto done;
		}
		if (json_array_size(j) < 1 ||
		    json_array_size(j) > CAMPAIGN_MAX_METHODS) {
			snprintf(err, CAMPAIGN_ERR_LEN, "methods: 1..%d entries",
			    CAMPAIGN_MAX_METHODS);
			rc = 422;
			goto done;
		}
		cs->cs_nmethods = (int)json_array_size(j);
		json_array_foreach(j, i, m) {
			if ((rc = campaign_parse_method(m, (int)i,
			    &cs->cs_methods[i], err)) != 0)
				goto done;
		}
	}
	rc = campaign_validate(cs, err);
	/* An unnamed campaign is named after what it runs. */
	if (rc == 0 && json_object_get(root, "name") == NULL)
		campaign_describe(cs, cs->cs_name, sizeof(cs->cs_name));
done:
	json_decref(root);
	return rc;
}

char *
campaign_spec_dump(const struct campaign_spec *cs)
{
	const struct campaign_method	*cm;
	json_t				*root, *ms, *m, *rs;
	char				*s;
	int				 i;

	if ((root = json_object()) == NULL || (ms = json_array()) == NULL) {
		json_decref(root);
		return NULL;
	}
	for (i = 0; i < cs->cs_nmethods; i++) {
		cm = &cs->cs_methods[i];
		m = json_pack("{s:s, s:f}", "method",
		    campaign_method_name(cm->cm_method), "speed_mm_s",
		    cm->cm_speed_mm_s);
		if (m != NULL && cm->cm_method == PLAN_RECIPROCAL)
			json_object_set_new(m, "stroke_mm",
			    json_real(cm->cm_stroke_mm));
		json_array_append_new(ms, m);
	}
	json_object_set_new(root, "name", json_string(cs->cs_name));
	json_object_set_new(root, "operator", json_string(cs->cs_operator));
	json_object_set_new(root, "methods", ms);
	json_object_set_new(root, "depth_mm", json_real(cs->cs_depth_mm));
	json_object_set_new(root, "repeats", json_integer(cs->cs_repeats));
	json_object_set_new(root, "hold_s", json_real(cs->cs_hold_s));
	json_object_set_new(root, "order",
	    json_string(campaign_order_names[cs->cs_order]));
	json_object_set_new(root, "order_seed",
	    json_integer((json_int_t)cs->cs_order_seed));
	json_object_set_new(root, "retry_limit",
	    json_integer(cs->cs_retry_limit));
	json_object_set_new(root, "notes", json_string(cs->cs_notes));
	if (cs->cs_nrigs > 0 && (rs = json_array()) != NULL) {
		for (i = 0; i < cs->cs_nrigs; i++)
			json_array_append_new(rs, json_string(cs->cs_rigs[i]));
		json_object_set_new(root, "rigs", rs);
	}
	s = json_dumps(root, JSON_COMPACT | JSON_REAL_PRECISION(17));
	json_decref(root);
	return s;
}

