// mbedtls_calloc / mbedtls_free of the Cortex-M build: two fixed blocks in static RAM, enough
// for one HMAC-SHA-256 (the digest context and the HMAC pads), handed out and taken back by
// mbedtls_md_setup / mbedtls_md_free within one mac() call. A request that does not fit gets
// NULL, which mbedTLS reports as MBEDTLS_ERR_MD_ALLOC_FAILED (mac() then says kIoError).
#include <mbedtls/sha256.h>

#include <cstddef>
#include <cstring>

namespace {

constexpr std::size_t kBlocks = 2;
constexpr std::size_t kBlockSize = 128;  // 2 x 64-byte pads; the SHA-256 context is smaller
static_assert(sizeof(mbedtls_sha256_context) <= kBlockSize, "pool block too small");

alignas(8) unsigned char g_blocks[kBlocks][kBlockSize];
bool g_used[kBlocks];

}  // namespace

extern "C" void* psocal_mbedtls_calloc(std::size_t count, std::size_t size) {
  if (count == 0 || size == 0 || count > kBlockSize / size) return nullptr;
  for (std::size_t i = 0; i < kBlocks; ++i) {
    if (!g_used[i]) {
      g_used[i] = true;
      std::memset(g_blocks[i], 0, kBlockSize);
      return g_blocks[i];
    }
  }
  return nullptr;
}

extern "C" void psocal_mbedtls_free(void* block) {
  for (std::size_t i = 0; i < kBlocks; ++i) {
    if (block == g_blocks[i]) g_used[i] = false;
  }
}
