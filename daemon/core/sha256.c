/*
 * sha256.c -- SHA-256 through OpenSSL's EVP interface (libcrypto picks
 * the SHA-NI / AVX2 block function at run time), fed in SHA256_BUF-byte
 * slices from a local buffer so that the recording's 8-byte updates do
 * not each pay EVP's dispatch.
 *
 * Owns the EVP_MD_CTX of each struct sha256: allocated on the first slice,
 * freed by sha256_hex() or sha256_free().  The digest is the standard one:
 * tests/test_interlock.c checks the FIPS 180-4 vectors.
 */
#include <stdio.h>
#include <string.h>

#include <openssl/evp.h>

#include "sha256.h"

/* Hand the buffered bytes to libcrypto. */
static void
sha256_drain(struct sha256 *c)
{
	if (c->sh_nbuf == 0 || c->sh_failed)
		goto out;
	if (c->sh_ctx == NULL) {
		if ((c->sh_ctx = EVP_MD_CTX_new()) == NULL ||
		    EVP_DigestInit_ex(c->sh_ctx, EVP_sha256(), NULL) != 1) {
			c->sh_failed = 1;
			goto out;
		}
	}
	if (EVP_DigestUpdate(c->sh_ctx, c->sh_buf, c->sh_nbuf) != 1)
		c->sh_failed = 1;
out:
	c->sh_nbuf = 0;
}

void
sha256_init(struct sha256 *c)
{
	c->sh_ctx = NULL;
	c->sh_nbuf = 0;
	c->sh_failed = 0;
}

void
sha256_update(struct sha256 *c, const void *data, size_t len)
{
	const uint8_t	*p = data;
	size_t		 n;

	while (len > 0) {
		n = SHA256_BUF - c->sh_nbuf < len ? SHA256_BUF - c->sh_nbuf :
		    len;
		memcpy(c->sh_buf + c->sh_nbuf, p, n);
		c->sh_nbuf += n;
		p += n;
		len -= n;
		if (c->sh_nbuf == SHA256_BUF)
			sha256_drain(c);
	}
}

void
sha256_hex(struct sha256 *c, char out[65])
{
	unsigned char	md[EVP_MAX_MD_SIZE];
	unsigned int	mdlen = 0, i;

	out[0] = '\0';
	/* An empty message still needs a context. */
	if (c->sh_ctx == NULL && !c->sh_failed &&
	    ((c->sh_ctx = EVP_MD_CTX_new()) == NULL ||
	    EVP_DigestInit_ex(c->sh_ctx, EVP_sha256(), NULL) != 1))
		c->sh_failed = 1;
	sha256_drain(c);
	if (!c->sh_failed && EVP_DigestFinal_ex(c->sh_ctx, md, &mdlen) == 1 &&
	    mdlen == 32)
		for (i = 0; i < 32; i++)
			snprintf(out + 2 * i, 3, "%02x", md[i]);
	sha256_free(c);
}

void
sha256_free(struct sha256 *c)
{
	EVP_MD_CTX_free(c->sh_ctx);
	c->sh_ctx = NULL;
	c->sh_nbuf = 0;
}
