/* mbedTLS configuration of the Cortex-M build: HMAC-SHA-256 through the message-digest layer,
 * nothing else. The md layer asks for its two contexts with mbedtls_calloc; they come from a
 * fixed pool of two blocks in static RAM (mbedtls_static_pool.cpp), so no allocator is linked. */
#ifndef PSOCAL_MBEDTLS_CONFIG_H
#define PSOCAL_MBEDTLS_CONFIG_H

#include <stddef.h>

#define MBEDTLS_MD_C
#define MBEDTLS_SHA256_C
/* SHA-256's unrolled rounds (MBEDTLS_SHA256_SMALLER left unset): some flash for a
 * response's HMAC that fits one poll's instruction budget. */
#define MBEDTLS_PLATFORM_C
#define MBEDTLS_PLATFORM_MEMORY
#define MBEDTLS_PLATFORM_CALLOC_MACRO psocal_mbedtls_calloc
#define MBEDTLS_PLATFORM_FREE_MACRO psocal_mbedtls_free

#ifdef __cplusplus
extern "C" {
#endif
void* psocal_mbedtls_calloc(size_t count, size_t size);
void psocal_mbedtls_free(void* block);
#ifdef __cplusplus
}
#endif

#include "mbedtls/check_config.h"

#endif
