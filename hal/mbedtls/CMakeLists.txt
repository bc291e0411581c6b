# Backend: HMAC-SHA-256 device authentication with mbedTLS (Debian libmbedtls-dev).
find_path(MBEDTLS_INCLUDE_DIR mbedtls/md.h REQUIRED)
find_library(MBEDCRYPTO_LIBRARY mbedcrypto REQUIRED)
add_library(psocal_hal_mbedtls STATIC src/hmac_authenticator.cpp)
add_library(psocal::hal_mbedtls ALIAS psocal_hal_mbedtls)
target_include_directories(psocal_hal_mbedtls PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(psocal_hal_mbedtls SYSTEM PRIVATE ${MBEDTLS_INCLUDE_DIR})
target_link_libraries(psocal_hal_mbedtls PUBLIC psocal::hal PRIVATE ${MBEDCRYPTO_LIBRARY} psocal_warnings)
