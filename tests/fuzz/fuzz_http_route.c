/*
 * fuzz_http_route.c -- libFuzzer harness for the HTTP request line: route
 * matching against the daemon's own table (http_route_find(),
 * http_route_allow()) and the query-argument checks and strict number
 * parsing every handler relies on (http_query_add(), http_parse_int(),
 * http_parse_real()), all in daemon/http/http_route.c.
 *
 * Input: one byte picks the method, then "path[?query]".  The query is
 * split at & and = and percent-decoded with MHD's own MHD_http_unescape(),
 * as the server's MHD does before http.c sees the arguments.  Invariants:
 * a matched route's method is the one asked for, an {id} is positive, a
 * {sid} is a word; a parsed integer is in range, a parsed real is finite;
 * http_utf8_ok() agrees with jansson's UTF-8 check; http_target_ok() refuses
 * every target with a control byte; an argument http_query_unknown() names
 * is one of those admitted and not in the route's list.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>
#include <microhttpd.h>

#include "http_int.h"

int	LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static const char *const fuzz_methods[] = {
	"GET", "POST", "DELETE", "PUT", "HEAD", "OPTIONS", "PATCH", ""
};

static void
fuzz_query(char *qs, const char *known)
{
	struct http_query	 hq;
	char			*kv, *val, *next;
	const char		*unk;
	int64_t			 iv;
	double			 dv;

	memset(&hq, 0, sizeof(hq));
	for (kv = qs; kv != NULL; kv = next) {
		if ((next = strchr(kv, '&')) != NULL)
			*next++ = '\0';
		if ((val = strchr(kv, '=')) != NULL) {
			*val++ = '\0';
			MHD_http_unescape(val);
		}
		MHD_http_unescape(kv);
		if (http_query_add(&hq, kv, val) == -1) {
			if (hq.hq_err == NULL)
				abort();
			break;
		}
		if (val == NULL)
			continue;
		if (http_parse_int(val, 1, HTTP_LIST_MAX, &iv) == 0 &&
		    (iv < 1 || iv > HTTP_LIST_MAX))
			abort();
		if (http_parse_int(val, INT64_MIN, INT64_MAX, &iv) == 0 &&
		    http_parse_real(val, &dv) != 0)
			abort();
		if (http_parse_real(val, &dv) == 0 && !isfinite(dv))
			abort();
	}
	if ((unk = http_query_unknown(&hq, known)) != NULL &&
	    (unk < hq.hq_key[0] || unk >= hq.hq_key[hq.hq_n] ||
	    (known != NULL && strstr(known, unk) == known && (known[strlen(unk)]
	    == ',' || known[strlen(unk)] == '\0'))))
		abort();
}

int
LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	const char	*method;
	json_t		*j;
	char		*buf, *qs, sid[HTTP_SID_LEN], allow[64];
	int64_t		 id;
	size_t		 k;
	int		 r, known, badid;

	if (size < 1)
		return 0;
	method = fuzz_methods[data[0] & 7];
	data++;
	size--;
	if (memchr(data, '\0', size) == NULL) {
		j = json_stringn((const char *)data, size);
		if ((j != NULL) != http_utf8_ok((const char *)data, size))
			abort();
		json_decref(j);
	}
	if ((buf = malloc(size + 1)) == NULL)
		return 0;
	memcpy(buf, data, size);
	buf[size] = '\0';
	for (k = 0; k < strlen(buf); k++)
		if (((unsigned char)buf[k] < 0x20 || buf[k] == 0x7f) &&
		    http_target_ok(buf))
			abort();
	if ((qs = strchr(buf, '?')) != NULL)
		*qs++ = '\0';
	r = http_route_find(buf, method, &id, sid, sizeof(sid), &known, &badid);
	if (r >= 0) {
		if (strcmp(http_routes[r].hr_method, method) != 0 || !known)
			abort();
		if (strstr(http_routes[r].hr_path, "{id}") != NULL && id <= 0)
			abort();
		if (strstr(http_routes[r].hr_path, "{sid}") != NULL &&
		    !http_word_ok(sid, strlen(sid)))
			abort();
	} else if (known) {
		http_route_allow(buf, allow, sizeof(allow));
		if (allow[0] == '\0' && !badid)
			abort();
	}
	if (qs != NULL)
		fuzz_query(qs, r >= 0 ? http_routes[r].hr_query : "limit,offset");
	free(buf);
	return 0;
}
