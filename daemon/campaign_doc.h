/*
 * campaign_doc.h -- the campaign's JSON document (outside the core, which
 * sees only struct campaign_spec): strict parsing, physical validation, and
 * the normalised form stored in SQLite.
 */
#ifndef CAMPAIGN_DOC_H
#define CAMPAIGN_DOC_H

#include <stddef.h>

#include "campaign.h"

/*
 * Parse and validate a campaign document; absent fields take the defaults.
 *
 * @param[in]  json    the document (need not be NUL-terminated)
 * @param[in]  len     its length
 * @param[out] cs      the campaign, on success
 * @param[out] err     a one-line reason, on failure
 * @retval 0 valid
 * @retval 400 malformed JSON or a field of the wrong type or unknown
 * @retval 422 a value out of range
 */
int	campaign_spec_parse(const char *json, size_t len,
	    struct campaign_spec *cs, char err[CAMPAIGN_ERR_LEN]);

/* The normalised document (every field explicit), malloc'ed, or NULL. */
char	*campaign_spec_dump(const struct campaign_spec *cs);

#endif /* CAMPAIGN_DOC_H */
