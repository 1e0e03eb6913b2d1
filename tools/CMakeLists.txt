# Host tools. Each folder is one program (and its library, where tests need its parts).
add_subdirectory(joint_sil)
add_subdirectory(busload)
