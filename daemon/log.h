/*
 * log.h -- one-line diagnostics on stderr, after OpenBSD's log.c: a level,
 * a module prefix in the message, never the token, never a secret.
 */
#ifndef LOG_H
#define LOG_H

#include <stdarg.h>

enum log_level {
	LOG_L_WARN = 0,		/* something failed or was refused */
	LOG_L_INFO = 1,		/* state changes an operator wants to see */
	LOG_L_DEBUG = 2		/* every transition */
};

/* Set the most verbose level printed (default LOG_L_INFO); not thread-safe. */
void	log_init(enum log_level max, const char *progname);

void	log_warnx(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
void	log_info(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
void	log_debug(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

#endif /* LOG_H */
