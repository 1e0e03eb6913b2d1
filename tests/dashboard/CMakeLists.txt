# jointctl dashboard in headless Chromium (tests/dashboard/browser_test.py): Debian's python3 has
# Selenium; the test skips (77) when Chromium, chromedriver or Selenium is missing.
find_program(TJC_DEBIAN_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(TJC_DEBIAN_PYTHON)
  add_test(NAME dashboard.browser
    COMMAND ${TJC_DEBIAN_PYTHON} -B ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.py
      --jointctl $<TARGET_FILE:jointctl> --screenshot ${CMAKE_CURRENT_BINARY_DIR}/dashboard.png
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  # Two pages, a lost (simulated) bus, the server restarted under an open page.
  add_test(NAME dashboard.resilience
    COMMAND ${TJC_DEBIAN_PYTHON} -B ${CMAKE_CURRENT_SOURCE_DIR}/resilience_test.py
      --jointctl $<TARGET_FILE:jointctl>
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  # Pause and zoom (the Window) while telemetry is recorded.
  add_test(NAME dashboard.pause_zoom
    COMMAND ${TJC_DEBIAN_PYTHON} -B ${CMAKE_CURRENT_SOURCE_DIR}/pause_zoom_test.py
      --jointctl $<TARGET_FILE:jointctl>
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(dashboard.browser dashboard.resilience dashboard.pause_zoom
                       PROPERTIES LABELS browser
                       TIMEOUT 180 SKIP_RETURN_CODE 77)
  # Access rules and request checks over plain HTTP (no browser: about a second).
  add_test(NAME dashboard.access
    COMMAND ${TJC_DEBIAN_PYTHON} -B ${CMAKE_CURRENT_SOURCE_DIR}/access_test.py
      --jointctl $<TARGET_FILE:jointctl>)
  set_tests_properties(dashboard.access PROPERTIES LABELS dashboard TIMEOUT 60)
endif()
