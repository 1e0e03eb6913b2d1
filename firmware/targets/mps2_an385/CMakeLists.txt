# Cortex-M3 images (QEMU mps2-an385): the Q16 fixed-point target-SIL.
set(ld ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an385.ld)
set(tsil ${CMAKE_CURRENT_SOURCE_DIR}/../target_sil)
tjc_add_target_sim_hal()
tjc_add_image(tjc_target_sil_mps2_an385_q16
  LINKER_SCRIPT ${ld} STACK_SIZE 49152 HEAP_TRAP
  SOURCES main_target_sil.cpp vectors.cpp ${tsil}/heap_trap.cpp
  LIBS tjc_app tjc_sim_hal_target)
target_include_directories(tjc_target_sil_mps2_an385_q16 PRIVATE ${tsil})
# -O3 for the tick, with if-conversion (the saturations' IT blocks: stm32f405/CMakeLists.txt).
set_source_files_properties(main_target_sil.cpp PROPERTIES COMPILE_OPTIONS "-O3")
