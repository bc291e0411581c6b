# HMAC-SHA-256 for the Cortex-M build: mbedTLS built from Debian's source package, the very
# version of the host's libmbedtls-dev (Debian 12: 2.28.3-1), fetched at configure time by
# fetch_debian_source.sh, compiled with psocal_mbedtls_config.h (md + sha256 only), and the
# host's own HmacAuthenticator source on top. Defines psocal::hal_mbedtls when it can; without
# the source (no network, no dpkg-dev) it says so and leaves the target undefined.
# (One line per installed architecture of it: the cross builds install arm64 and armhf too.)
execute_process(COMMAND dpkg-query -W -f=\${Version}\n libmbedtls-dev
                OUTPUT_VARIABLE _mbedtls_version RESULT_VARIABLE _mbedtls_query
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT _mbedtls_query EQUAL 0 OR _mbedtls_version STREQUAL "")
  message(STATUS "mbedTLS for the MCU skipped: libmbedtls-dev is not installed (make deps)")
  return()
endif()
string(REGEX REPLACE "\n.*" "" _mbedtls_version "${_mbedtls_version}")
string(REGEX REPLACE "^([0-9]+:)?([^-]+)(-.*)?$" "\\2" _mbedtls_upstream "${_mbedtls_version}")
set(_mbedtls_dir ${CMAKE_BINARY_DIR}/_deps/mbedtls-debian)
set(PSOCAL_MBEDTLS_SOURCE ${_mbedtls_dir}/mbedtls-${_mbedtls_upstream})
if(NOT EXISTS ${PSOCAL_MBEDTLS_SOURCE}/library/md.c)
  message(STATUS "fetching Debian's mbedtls ${_mbedtls_version} source (apt-get source)")
  execute_process(COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/fetch_debian_source.sh
                          mbedtls ${_mbedtls_version} ${_mbedtls_dir}
                  RESULT_VARIABLE _mbedtls_fetched)
  if(NOT _mbedtls_fetched EQUAL 0 OR NOT EXISTS ${PSOCAL_MBEDTLS_SOURCE}/library/md.c)
    message(STATUS "mbedTLS for the MCU skipped: apt-get source mbedtls=${_mbedtls_version} failed")
    return()
  endif()
endif()
message(STATUS "mbedTLS for the MCU: Debian source ${_mbedtls_version}")

add_library(psocal_mbedcrypto_mcu STATIC
  ${PSOCAL_MBEDTLS_SOURCE}/library/md.c
  ${PSOCAL_MBEDTLS_SOURCE}/library/sha256.c
  ${PSOCAL_MBEDTLS_SOURCE}/library/platform_util.c
  ${CMAKE_CURRENT_LIST_DIR}/../src/mbedtls_static_pool.cpp)
target_include_directories(psocal_mbedcrypto_mcu SYSTEM PUBLIC
  ${PSOCAL_MBEDTLS_SOURCE}/include ${CMAKE_CURRENT_LIST_DIR})
target_compile_definitions(psocal_mbedcrypto_mcu PUBLIC
  MBEDTLS_CONFIG_FILE="psocal_mbedtls_config.h")

add_library(psocal_hal_mbedtls STATIC ${CMAKE_CURRENT_LIST_DIR}/../src/hmac_authenticator.cpp)
add_library(psocal::hal_mbedtls ALIAS psocal_hal_mbedtls)
target_include_directories(psocal_hal_mbedtls PUBLIC ${CMAKE_CURRENT_LIST_DIR}/../include)
target_link_libraries(psocal_hal_mbedtls PUBLIC psocal::hal
  PRIVATE psocal_mbedcrypto_mcu psocal_warnings psocal_embedded_rules)
