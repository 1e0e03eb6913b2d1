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

# The packages on a fresh Debian 12 (label fresh_debian; tests/install/fresh_debian_test.py): a
# debootstrap'ed bookworm root, both packages installed by apt-get with their dependencies from
# Debian's mirror, the installed tools and package run there, then removed. Skipped (exit 77, the
# reason printed: ctest -V) without root, debootstrap or the mirror. A run takes 3-4 min (the
# first: debootstrap downloads ~30 MB into the build's debootstrap-cache; apt then ~35 MB).
if(TJC_DPKG_DEB AND TARGET tjc_python_core)
  add_test(NAME install.fresh_debian
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fresh_debian_test.py ${CMAKE_BINARY_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/fresh ${CMAKE_CURRENT_BINARY_DIR}/debootstrap-cache)
  set_tests_properties(install.fresh_debian PROPERTIES LABELS "install;fresh_debian"
                       TIMEOUT 1200 SKIP_RETURN_CODE 77 RESOURCE_LOCK install_prefix)
endif()
