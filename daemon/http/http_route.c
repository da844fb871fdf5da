/*
 * http_route.c -- the request line as data: match a path against the route
 * table, list the methods a path allows, and check query-string arguments
 * (no duplicates, bounded length, valid UTF-8, strict numbers).
 *
 * Pure functions of their arguments and of the read-only http_routes[]:
 * the server (http.c, http_reply.c) and the fuzz harness
 * (tests/fuzz/fuzz_http_route.c) call the same code.  Nothing here touches
 * MHD's connection, the database or the network.
 */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "http_int.h"

int
http_route_match(const char *pat, const char *url, int64_t *id, char *sid,
    size_t sidlen)
{
	const char	*p = pat, *u = url, *e;
	char		*end;
	size_t		 n;
	long long	 v;
	int		 bad = 0;

	while (*p != '\0' && *u != '\0') {
		if (strncmp(p, "{id}", 4) == 0 || strncmp(p, "{sid}", 5) == 0) {
			e = strchr(u, '/');
			n = e != NULL ? (size_t)(e - u) : strlen(u);
			if (n == 0)
				return 0;
			if (p[1] == 'i') {
				if (n > 19 || *u < '0' || *u > '9')
					bad = 1;
				else {
					errno = 0;
					v = strtoll(u, &end, 10);
					if (end != u + n || errno != 0 || v <= 0)
						bad = 1;
					else
						*id = v;
				}
				p += 4;
			} else {
				if (n >= sidlen || !http_word_ok(u, n))
					bad = 1;
				else {
					memcpy(sid, u, n);
					sid[n] = '\0';
				}
				p += 5;
			}
			u += n;
			continue;
		}
		if (*p != *u)
			return 0;
		p++;
		u++;
	}
	if (*p != '\0' || *u != '\0')
		return 0;
	return bad ? -1 : 1;
}

int
http_route_find(const char *url, const char *method, int64_t *id, char *sid,
    size_t sidlen, int *known, int *badid)
{
	int	i, m;

	*known = *badid = 0;
	for (i = 0; http_routes[i].hr_path != NULL; i++) {
		*id = 0;
		sid[0] = '\0';
		if ((m = http_route_match(http_routes[i].hr_path, url, id, sid,
		    sidlen)) == 0)
			continue;
		*known = 1;
		if (strcmp(method, http_routes[i].hr_method) != 0)
			continue;
		if (m == -1) {
			*badid = 1;
			continue;
		}
		return i;
	}
	*id = 0;
	sid[0] = '\0';
	return -1;
}

void
http_route_allow(const char *url, char *allow, size_t len)
{
	char	sid[HTTP_SID_LEN];
	int64_t	id;
	size_t	n;
	int	i;

	allow[0] = '\0';
	for (i = 0; http_routes[i].hr_path != NULL; i++) {
		if (http_route_match(http_routes[i].hr_path, url, &id, sid,
		    sizeof(sid)) == 0)
			continue;
		if (strstr(allow, http_routes[i].hr_method) != NULL)
			continue;
		n = strlen(allow);
		snprintf(allow + n, len - n, "%s%s", n > 0 ? ", " : "",
		    http_routes[i].hr_method);
	}
}

int
http_word_ok(const char *s, size_t n)
{
	size_t	i;

	for (i = 0; i < n; i++)
		if (!((s[i] >= 'a' && s[i] <= 'z') ||
		    (s[i] >= 'A' && s[i] <= 'Z') ||
		    (s[i] >= '0' && s[i] <= '9') ||
		    s[i] == '-' || s[i] == '_' || s[i] == '.' || s[i] == ':'))
			return 0;
	return n > 0;
}

int
http_utf8_ok(const char *s, size_t n)
{
	const unsigned char	*p = (const unsigned char *)s;
	size_t			 i = 0, k, len;
	uint32_t		 cp;

	while (i < n) {
		if (p[i] < 0x80) {
			if (p[i] == 0)
				return 0;
			i++;
			continue;
		}
		if ((p[i] & 0xe0) == 0xc0) {
			len = 2;
			cp = p[i] & 0x1f;
		} else if ((p[i] & 0xf0) == 0xe0) {
			len = 3;
			cp = p[i] & 0x0f;
		} else if ((p[i] & 0xf8) == 0xf0) {
			len = 4;
			cp = p[i] & 0x07;
		} else
			return 0;
		if (n - i < len)
			return 0;
		for (k = 1; k < len; k++) {
			if ((p[i + k] & 0xc0) != 0x80)
				return 0;
			cp = cp << 6 | (p[i + k] & 0x3f);
		}
		/* overlong forms, surrogates, beyond U+10FFFF */
		if ((len == 2 && cp < 0x80) || (len == 3 && cp < 0x800) ||
		    (len == 4 && cp < 0x10000) || cp > 0x10ffff ||
		    (cp >= 0xd800 && cp <= 0xdfff))
			return 0;
		i += len;
	}
	return 1;
}

int
http_query_add(struct http_query *hq, const char *key, const char *value)
{
	size_t	klen, vlen;
	int	i;

	if (hq->hq_err != NULL)
		return -1;
	if (key == NULL || *key == '\0') {
		hq->hq_err = "an argument without a name";
		return -1;
	}
	klen = strnlen(key, HTTP_QUERY_KEY_MAX + 1);
	vlen = value != NULL ? strnlen(value, HTTP_QUERY_VALUE_MAX + 1) : 0;
	if (klen > HTTP_QUERY_KEY_MAX || vlen > HTTP_QUERY_VALUE_MAX) {
		hq->hq_err = "an argument name or value is too long";
		return -1;
	}
	if (!http_word_ok(key, klen)) {
		hq->hq_err = "an argument name is not a word";
		return -1;
	}
	if (value != NULL && !http_utf8_ok(value, vlen)) {
		hq->hq_err = "an argument value is not valid UTF-8";
		return -1;
	}
	if (hq->hq_n >= HTTP_QUERY_MAX) {
		hq->hq_err = "too many arguments";
		return -1;
	}
	for (i = 0; i < hq->hq_n; i++)
		if (strcmp(hq->hq_key[i], key) == 0) {
			hq->hq_err = "an argument is given twice";
			return -1;
		}
	memcpy(hq->hq_key[hq->hq_n++], key, klen + 1);
	return 0;
}

int
http_parse_int(const char *s, int64_t min, int64_t max, int64_t *out)
{
	char		*end;
	long long	 v;

	if (*s == '\0' || isspace((unsigned char)*s) || *s == '+')
		return -1;
	errno = 0;
	v = strtoll(s, &end, 10);
	if (*end != '\0' || errno != 0 || v < min || v > max)
		return -1;
	*out = v;
	return 0;
}

int
http_parse_real(const char *s, double *out)
{
	char	*end;
	double	 v;

	if (*s == '\0' || isspace((unsigned char)*s))
		return -1;
	errno = 0;
	v = strtod(s, &end);
	if (*end != '\0' || errno != 0 || !isfinite(v))
		return -1;
	*out = v;
	return 0;
}

const char *
http_query_unknown(const struct http_query *hq, const char *known)
{
	const char	*p, *e;
	size_t		 n;
	int		 i;

	for (i = 0; i < hq->hq_n; i++) {
		n = strlen(hq->hq_key[i]);
		for (p = known; p != NULL && *p != '\0'; p = *e ? e + 1 : e) {
			if ((e = strchr(p, ',')) == NULL)
				e = p + strlen(p);
			if ((size_t)(e - p) == n && strncmp(p, hq->hq_key[i],
			    n) == 0)
				break;
		}
		if (p == NULL || *p == '\0')
			return hq->hq_key[i];
	}
	return NULL;
}

static int
http_hexval(int ch)
{
	if (ch >= '0' && ch <= '9')
		return ch - '0';
	if (ch >= 'a' && ch <= 'f')
		return ch - 'a' + 10;
	if (ch >= 'A' && ch <= 'F')
		return ch - 'A' + 10;
	return -1;
}

int
http_target_ok(const char *raw)
{
	const unsigned char	*p;
	int			 hi, lo, v;

	for (p = (const unsigned char *)raw; *p != '\0'; p++) {
		if (*p < 0x20 || *p == 0x7f)
			return 0;
		if (*p != '%')
			continue;
		if ((hi = http_hexval(p[1])) == -1 || (lo = http_hexval(p[2])) ==
		    -1)
			continue;	/* not an escape: routing decides */
		v = hi * 16 + lo;
		if (v < 0x20 || v == 0x7f)
			return 0;
		p += 2;
	}
	return 1;
}
