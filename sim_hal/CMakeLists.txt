# The simulated joint for SIL and tests: flexible-joint plant (Eq. 1-3) plus sensor and drive models.
# Host only; the only project-side dependency is the warning set.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_library(tjc_sim_hal STATIC
  src/flexible_joint_plant.cpp
  src/friction_model.cpp
  src/plant_params.cpp
  src/rk4_reference_plant.cpp
  src/sensed_plant.cpp
  src/sensor_models.cpp)
add_library(tjc::sim_hal ALIAS tjc_sim_hal)
target_include_directories(tjc_sim_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(tjc_sim_hal PUBLIC cxx_std_20)
# Eigen is only used inside (matrix exponentials at construction): the headers do not need it.
target_link_libraries(tjc_sim_hal PRIVATE Eigen3::Eigen tjc_warnings)
# Sensor noise must be bit-identical on every machine: no fused multiply-add contraction
# (clang contracts by default where the target has FMA).
target_compile_options(tjc_sim_hal PRIVATE -ffp-contract=off)
