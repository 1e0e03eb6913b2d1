# Parameter storage that survives power loss: versioned (id, value) records with CRC32 in two
# flash sectors (banks A and B) with sequence numbers. The record format is plain functions over
# bytes (param_record); the store is a template over a hal::SectorFlash. No heap, no exceptions.
add_library(tjc_storage STATIC src/crc32.cpp src/param_record.cpp src/param_store_check.cpp)
add_library(tjc::storage ALIAS tjc_storage)
target_include_directories(tjc_storage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(tjc_storage PUBLIC cxx_std_20)
target_link_libraries(tjc_storage PUBLIC tjc_hal_interface PRIVATE tjc_warnings)
