# The stm32f405 preset's compile database for the cross lint (tests/lint/CMakeLists.txt): configure
# build/stm32f405 and generate the protocol headers its units include. No image is built (the
# qemu tests' fixture builds them, under the same RESOURCE_LOCK).
#   cmake -DSOURCE_DIR=<repo> -P prepare_cross.cmake
foreach(step "--preset;stm32f405" "--build;build/stm32f405;--target;tjc_protocol_generate")
  execute_process(COMMAND ${CMAKE_COMMAND} ${step} WORKING_DIRECTORY ${SOURCE_DIR}
                  RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "cmake ${step}: exit ${rc}")
  endif()
endforeach()
