/*
 * args.h -- strict command-line value parsing shared by probed and
 * probesim: a bad value is a one-line error naming the option, exit 2.
 */
#ifndef ARGS_H
#define ARGS_H

#include <stdint.h>

/* Print "<prog>: <message> (see --help)" and exit 2. */
void	args_die(const char *prog, const char *fmt, ...)
	    __attribute__((noreturn, format(printf, 2, 3)));

/* A decimal integer in 0..max, nothing trailing; else args_die(). */
uint64_t args_u64(const char *prog, const char *opt, const char *s,
	    uint64_t max);

/* A finite number > 0, nothing trailing; else args_die(). */
double	args_pos(const char *prog, const char *opt, const char *s);

#endif /* ARGS_H */
