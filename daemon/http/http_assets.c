/*
 * http_assets.c -- the files the daemon serves as they are: the monitoring
 * page (daemon/http/web/index.html, GET /) and the OpenAPI document
 * (daemon/http/openapi.json, GET /openapi.json), embedded into the binary.
 *
 * The files are pulled in by the assembler (.incbin, paths relative to the
 * top of the tree, where make runs), each followed by a NUL, so they stay
 * ordinary files that the validators and the browser test read directly.
 * The Makefile names them as prerequisites of this object, so that an
 * edit rebuilds it (-MMD cannot see an .incbin).
 */
#include <string.h>

#include <microhttpd.h>

#include "http_int.h"

__asm__(
    "	.section .rodata\n"
    "	.globl http_asset_index\n"
    "	.hidden http_asset_index\n"
    "	.balign 16\n"
    "http_asset_index:\n"
    "	.incbin \"daemon/http/web/index.html\"\n"
    "	.byte 0\n"
    "	.globl http_asset_openapi\n"
    "	.hidden http_asset_openapi\n"
    "	.balign 16\n"
    "http_asset_openapi:\n"
    "	.incbin \"daemon/http/openapi.json\"\n"
    "	.byte 0\n"
    "	.previous\n");

extern const char http_asset_index[];
extern const char http_asset_openapi[];

enum MHD_Result
http_get_root(struct http_req *rq, struct MHD_Connection *c)
{
	return http_reply(rq, c, MHD_HTTP_OK, "text/html; charset=utf-8",
	    http_asset_index, strlen(http_asset_index));
}

enum MHD_Result
http_get_openapi(struct http_req *rq, struct MHD_Connection *c)
{
	return http_reply(rq, c, MHD_HTTP_OK, "application/json",
	    http_asset_openapi, strlen(http_asset_openapi));
}
