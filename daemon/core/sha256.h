/*
 * sha256.h -- SHA-256 (FIPS 180-4), incremental, for the integrity digest
 * of each trial's recorded data.
 */
#ifndef SHA256_H
#define SHA256_H

#include <stddef.h>
#include <stdint.h>

struct sha256 {
	uint32_t	sh_h[8];
	uint64_t	sh_len;		/* bytes hashed */
	uint8_t		sh_buf[64];
	size_t		sh_nbuf;
};

void	sha256_init(struct sha256 *c);
void	sha256_update(struct sha256 *c, const void *data, size_t len);
/* Finish and write the digest as 64 lowercase hex digits and a NUL. */
void	sha256_hex(struct sha256 *c, char out[65]);

#endif /* SHA256_H */
