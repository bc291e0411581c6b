# The CAN protocol codec: frames <-> messages. Freestanding (no heap, no exceptions, no RTTI)
# and dependent on nothing, so the firmware, the host tools and the tests share one copy.
add_library(psocal_protocol STATIC src/codec.cpp src/any_frame.cpp src/auth_message.cpp)
add_library(psocal::protocol ALIAS psocal_protocol)
target_include_directories(psocal_protocol PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_features(psocal_protocol PUBLIC cxx_std_17)
target_link_libraries(psocal_protocol PRIVATE psocal_warnings psocal_embedded_rules)

# The bridge between the codec's frames and a HAL CAN link (header-only).
add_library(psocal_protocol_hal INTERFACE)
add_library(psocal::protocol_hal ALIAS psocal_protocol_hal)
target_link_libraries(psocal_protocol_hal INTERFACE psocal::protocol psocal::hal)
