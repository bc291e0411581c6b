# Test doubles of the HAL interfaces (stubs, spies, fakes), one for each interface: CanLink
# (CanLinkSpy), Clock (ClockStub), DigitalIo (DigitalIoStub), EntropySource (EntropyStub),
# MessageAuthenticator (MacStub), PulseSource (PulseSourceScript, fixed capacity), Storage
# (StorageFake, on StorageFaults, which the simulator's SimStorage shares). Host only.
add_library(psocal_hal_doubles INTERFACE)
add_library(psocal::hal_doubles ALIAS psocal_hal_doubles)
target_include_directories(psocal_hal_doubles INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(psocal_hal_doubles INTERFACE psocal::hal)
