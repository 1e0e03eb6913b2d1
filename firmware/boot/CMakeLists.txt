# The bootloader's core (issue 20): the update image header, the boot decision and the update
# session, generic over hal::SectorFlash like the parameter store, so the board's bootloader,
# joint_sil and the host tests run the same code. No heap, no exceptions.
add_library(tjc_boot STATIC src/image_header.cpp src/bootloader_check.cpp)
add_library(tjc::boot ALIAS tjc_boot)
target_include_directories(tjc_boot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(tjc_boot PUBLIC cxx_std_20)
target_link_libraries(tjc_boot PUBLIC tjc_hal_interface tjc_storage tjc_protocol PRIVATE tjc_warnings)
