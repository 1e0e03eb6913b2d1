# `cmake --install` into a temporary prefix, then the installed jointctl and Python package run
# from there (not from the build tree): cmake/Install.cmake.
add_test(NAME install.prefix
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
          -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/prefix
          -DWITH_PYTHON=$<TARGET_EXISTS:tjc_python_core>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(install.prefix PROPERTIES LABELS install TIMEOUT 300
                     RESOURCE_LOCK install_prefix)
