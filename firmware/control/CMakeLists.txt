# The control core: pure math, no project dependencies. Header templates over the scalar type,
# plus the configuration-time design and validation code (double precision, never in the tick).
add_library(tjc_control STATIC
  src/cascade_design.cpp
  src/config_validation.cpp
  src/instantiations.cpp
  src/reference_feedforward.cpp)
target_include_directories(tjc_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tjc_control PRIVATE tjc_warnings)
