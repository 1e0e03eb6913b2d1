# `cmake --install` into a temporary prefix, then the installed jointctl, joint_sil --plot (its
# plot script from the prefix) and Python package run from there (not from the build tree):
# cmake/Install.cmake.
add_test(NAME install.prefix
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
          -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/prefix
          -DWITH_PYTHON=$<TARGET_EXISTS:tjc_python_core>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(install.prefix PROPERTIES LABELS install TIMEOUT 300
                     RESOURCE_LOCK install_prefix)

# The Debian packages: cpack, their fields and contents, apt-get install --simulate of both, and
# the unpacked tree run (tests/install/deb_test.py says what this cannot prove).
find_program(TJC_DPKG_DEB dpkg-deb)
find_program(TJC_APT_GET_DEB apt-get)
if(TJC_DPKG_DEB AND TJC_APT_GET_DEB AND TARGET tjc_python_core)
  add_test(NAME install.deb
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/deb_test.py ${CMAKE_BINARY_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/deb)
  set_tests_properties(install.deb PROPERTIES LABELS install TIMEOUT 600
                       RESOURCE_LOCK install_prefix)
endif()
