#include "psocal/hal/mbedtls/hmac_authenticator.hpp"

#include <mbedtls/md.h>
#include <mbedtls/platform_util.h>

#include <cstring>

namespace psocal::hal {

HmacAuthenticator::HmacAuthenticator(const std::uint8_t* key, std::size_t length) {
  if (key != nullptr && length > 0 && length <= kMaxKey) {
    std::memcpy(key_.data(), key, length);
    length_ = length;
  }
}

HmacAuthenticator::~HmacAuthenticator() { mbedtls_platform_zeroize(key_.data(), key_.size()); }

Result HmacAuthenticator::mac(const std::uint8_t* message, std::size_t length,
                              std::uint8_t (&out)[kMacSize]) {
  if (length_ == 0) return Result::kUnavailable;
  const mbedtls_md_info_t* sha256 = mbedtls_md_info_from_type(MBEDTLS_MD_SHA256);
  if (sha256 == nullptr) return Result::kUnavailable;
  return mbedtls_md_hmac(sha256, key_.data(), length_, message, length, out) == 0
             ? Result::kOk
             : Result::kIoError;
}

}  // namespace psocal::hal
