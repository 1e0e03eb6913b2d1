# `cmake --install` and CPack (README.md, "Install"): the host tools, the generated DBC files,
# the SIL's configurations, the docs, and the Python package (tools/python/CMakeLists.txt) in a
# prefix; `cpack` in the build directory makes the Debian packages tjc-tools and python3-tjc.
include(GNUInstallDirs)

foreach(tool IN ITEMS jointctl joint_sil hil_bench can_replay busload canif)
  if(TARGET ${tool})
    install(TARGETS ${tool} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tools)
  endif()
endforeach()
# The plot scripts of joint_sil --plot, hil_bench and can_replay firmware --plot: an installed
# tool finds them in share/tjc/plot from its bin folder (tool_common/shipped_files.hpp).
install(FILES tools/plot/plot_sil.py tools/plot/plot_common.py tools/plot/plot_identify.py
              tools/hil_bench/plot_run.py tools/can_replay/plot_replay.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/tjc/plot COMPONENT tools)
install(FILES ${TJC_PROTOCOL_DBC} ${TJC_PROTOCOL_DBC_FD}
        DESTINATION ${CMAKE_INSTALL_DATADIR}/tjc/dbc COMPONENT tools)
install(DIRECTORY tools/joint_sil/configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/tjc/joint_sil
        COMPONENT tools)
install(FILES README.md LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT tools)
# Debian policy 12.5: each package's copyright in /usr/share/doc/<package>/.
install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/tjc-tools RENAME copyright
        COMPONENT tools)
install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/python3-tjc RENAME copyright
        COMPONENT python)
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT tools)
install(DIRECTORY examples/python/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples/python
        COMPONENT python)

set(CPACK_PACKAGE_NAME tjc)
set(CPACK_PACKAGE_VENDOR "tjc")
set(CPACK_PACKAGE_CONTACT "tjc maintainers <tjc@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL tools python)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_STRIP_FILES ON)  # the packages without the build's debug info (181 MB -> a few)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # the libraries' packages from the binaries (dpkg-dev)
set(CPACK_DEBIAN_TOOLS_PACKAGE_NAME tjc-tools)
set(CPACK_DEBIAN_TOOLS_PACKAGE_SECTION electronics)
# The --plot options run /usr/bin/python3 with matplotlib; everything else works without.
set(CPACK_DEBIAN_TOOLS_PACKAGE_RECOMMENDS "python3, python3-matplotlib")
set(CPACK_DEBIAN_PYTHON_PACKAGE_NAME python3-tjc)
set(CPACK_DEBIAN_PYTHON_PACKAGE_SECTION python)
set(CPACK_DEBIAN_PYTHON_PACKAGE_DEPENDS "python3 (>= 3.11), python3 (<< 3.12), python3-numpy")
# Byte-compiled on install and cleaned before removal, as dh_python3's scripts do: otherwise the
# first import as root writes __pycache__ and removal leaves the package's folder behind (seen on
# a fresh Debian 12: tests/install/fresh_debian_test.py).
set(CPACK_DEBIAN_PYTHON_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_LIST_DIR}/deb/python3-tjc/postinst ${CMAKE_CURRENT_LIST_DIR}/deb/python3-tjc/prerm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_COMPONENT_TOOLS_DESCRIPTION "jointctl, joint_sil, hil_bench, can_replay, busload, canif; DBCs")
set(CPACK_COMPONENT_PYTHON_DESCRIPTION "tjc: the joints and the SIL from Python")
include(CPack)
