# tjc, the Python package (docs/PYTHON.md): the pybind11 module tjc._core over the host library
# and the SIL, and the pure-Python package around it. The build puts an importable package in
# ${CMAKE_BINARY_DIR}/python (PYTHONPATH for the tests and the examples); `cmake --install`
# puts it in the prefix's site-packages (TJC_PYTHON_INSTALL_DIR).
#
# Not under TJC_SANITIZE: an ASan-instrumented extension needs libasan preloaded into the
# interpreter (LD_PRELOAD) and reports CPython's own allocations; the C++ it wraps is covered by
# the sanitizer runs of the host library's and the SIL's tests.
if(TJC_SANITIZE)
  message(STATUS "tjc Python package: skipped under TJC_SANITIZE (see tools/python/CMakeLists.txt)")
  return()
endif()
# Debian's interpreter (python3-numpy, python3-pytest are its packages), not one earlier on PATH.
if(EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG)
if(NOT pybind11_FOUND OR NOT Python3_FOUND)
  message(STATUS "tjc Python package: pybind11-dev / python3-dev missing (scripts/bootstrap.sh)")
  return()
endif()

# The extension is a shared object: the static libraries it links must be position independent.
function(tjc_make_pic target)
  get_target_property(aliased ${target} ALIASED_TARGET)
  if(aliased)
    set(target ${aliased})
  endif()
  get_target_property(type ${target} TYPE)
  get_target_property(imported ${target} IMPORTED)
  if(imported OR NOT type STREQUAL "STATIC_LIBRARY" AND NOT type STREQUAL "INTERFACE_LIBRARY")
    return()
  endif()
  get_property(done GLOBAL PROPERTY tjc_pic_${target})
  if(done)
    return()
  endif()
  set_property(GLOBAL PROPERTY tjc_pic_${target} TRUE)
  if(type STREQUAL "STATIC_LIBRARY")
    set_property(TARGET ${target} PROPERTY POSITION_INDEPENDENT_CODE ON)
    get_target_property(deps ${target} LINK_LIBRARIES)
  else()
    set(deps "")
  endif()
  get_target_property(ideps ${target} INTERFACE_LINK_LIBRARIES)
  foreach(dep IN LISTS deps ideps)
    if(TARGET ${dep})
      tjc_make_pic(${dep})
    endif()
  endforeach()
endfunction()

set(TJC_PYTHON_BUILD_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "importable tjc package")
pybind11_add_module(tjc_python_core MODULE tjc_module.cpp)
set_target_properties(tjc_python_core PROPERTIES OUTPUT_NAME _core
                      LIBRARY_OUTPUT_DIRECTORY ${TJC_PYTHON_BUILD_DIR}/tjc)
target_link_libraries(tjc_python_core PRIVATE tjc_joint_transports tjc_warnings)
tjc_make_pic(tjc_joint_transports)

# The Python sources next to the extension, so the build tree's package imports as installed.
set(tjc_py_sources __init__.py _core.pyi py.typed)
foreach(f IN LISTS tjc_py_sources)
  add_custom_command(OUTPUT ${TJC_PYTHON_BUILD_DIR}/tjc/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/tjc/${f}
            ${TJC_PYTHON_BUILD_DIR}/tjc/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tjc/${f})
  list(APPEND tjc_py_outputs ${TJC_PYTHON_BUILD_DIR}/tjc/${f})
endforeach()
add_custom_target(tjc_python ALL DEPENDS ${tjc_py_outputs} tjc_python_core)

# Debian's python3 finds packages in /usr/lib/python3/dist-packages (apt) and
# <prefix>/lib/python3/dist-packages for /usr/local; other prefixes need PYTHONPATH.
set(TJC_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "where `cmake --install` puts the tjc package, relative to the prefix")
install(TARGETS tjc_python_core LIBRARY DESTINATION ${TJC_PYTHON_INSTALL_DIR}/tjc COMPONENT python)
install(FILES ${tjc_py_outputs} DESTINATION ${TJC_PYTHON_INSTALL_DIR}/tjc COMPONENT python)
