/*
 * args.c -- parse option values strictly (strtonum style: reject trailing
 * characters, signs where none belong, and ERANGE).  Called from main()
 * only, which is the only place allowed to exit.
 */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "args.h"

void
args_die(const char *prog, const char *fmt, ...)
{
	va_list	ap;

	fprintf(stderr, "%s: ", prog);
	va_start(ap, fmt);
	vfprintf(stderr, fmt, ap);
	va_end(ap);
	fprintf(stderr, " (see --help)\n");
	exit(2);
}

uint64_t
args_u64(const char *prog, const char *opt, const char *s, uint64_t max)
{
	unsigned long long	v;
	char			*end;

	errno = 0;
	if (*s < '0' || *s > '9')
		args_die(prog, "--%s: \"%s\" is not a non-negative integer",
		    opt, s);
	v = strtoull(s, &end, 10);
	if (errno != 0 || *end != '\0' || v > max)
		args_die(prog, "--%s: \"%s\" is not an integer in 0..%" PRIu64,
		    opt, s, max);
	return v;
}

double
args_pos(const char *prog, const char *opt, const char *s)
{
	double	 v;
	char	*end;

	errno = 0;
	v = strtod(s, &end);
	if (*s == '\0' || errno != 0 || *end != '\0' || !isfinite(v) || v <= 0)
		args_die(prog, "--%s: \"%s\" is not a number > 0", opt, s);
	return v;
}
