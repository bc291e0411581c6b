# core: the calibration mathematics. Depends on Eigen (fixed-size only) and nothing else.
add_library(psocal_core STATIC
  src/calibration_problem.cpp
  src/calibrator.cpp
  src/certificate.cpp
  src/closed_form.cpp
  src/outlier_search.cpp
  src/fisher.cpp
  src/fixture_alignment.cpp
  src/gauge.cpp
  src/levenberg_marquardt.cpp
  src/model.cpp
  src/static_detector.cpp
  src/newton.cpp
  src/pose_set.cpp
  src/quality.cpp
  src/swarm_optimizer.cpp
  src/thermal_model.cpp
)
add_library(psocal::core ALIAS psocal_core)
target_include_directories(psocal_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(psocal_core
  PUBLIC Eigen3::Eigen
  PRIVATE psocal_warnings psocal_embedded_rules)
# Eigen must never reach for the heap or for a static buffer it owns.
target_compile_definitions(psocal_core PUBLIC EIGEN_MPL2_ONLY EIGEN_NO_AUTOMATIC_RESIZING)

# Fuzz builds: no comparison tracing in the maths. Under UBSan every Eigen coefficient access
# carries an alignment check, and tracing those comparisons cost half of an app fuzz input;
# edge coverage of core stays on.
if(PSOCAL_FUZZ)
  target_compile_options(psocal_core PRIVATE -fno-sanitize-coverage=trace-cmp)
endif()
