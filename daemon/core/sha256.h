/*
 * sha256.h -- SHA-256 (FIPS 180-4), incremental, for the integrity digest
 * of each trial's recorded data.  OpenSSL's libcrypto (EVP) does the
 * compression, with the CPU's SHA instructions where it has them; small
 * updates (the recording hands 8 bytes at a time) are gathered in a buffer
 * first, so an update costs a memcpy.
 */
#ifndef SHA256_H
#define SHA256_H

#include <stddef.h>
#include <stdint.h>

#define SHA256_BUF	4096	/* bytes gathered before libcrypto sees them */

struct sha256 {
	void		*sh_ctx;	/* EVP_MD_CTX, NULL until needed */
	size_t		 sh_nbuf;
	int		 sh_failed;	/* libcrypto failed: the digest is "" */
	uint8_t		 sh_buf[SHA256_BUF];
};

/*
 * Start a digest in any struct sha256 but one holding an unfinished digest
 * (sha256_free() that first: this does not free).
 */
void	sha256_init(struct sha256 *c);
void	sha256_update(struct sha256 *c, const void *data, size_t len);
/*
 * Finish and write the digest as 64 lowercase hex digits and a NUL (an
 * empty string if libcrypto failed); frees what sha256_init() took.
 */
void	sha256_hex(struct sha256 *c, char out[65]);
/* Drop a digest never finished (NULL context is fine). */
void	sha256_free(struct sha256 *c);

#endif /* SHA256_H */
