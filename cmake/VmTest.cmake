# The SocketCAN VM test harness: ctests (label vm) that boot a throw-away qemu VM on Debian's own
# kernel with the CAN modules, vcan0 up, the given programs and can-utils in the initramfs, and run
# a shell script as the guest's test (sh -e: the first failing command fails the test).
# The host kernel has no CAN (socket(AF_CAN) fails, no vcan module); see tests/vm/README.md.
#
#   tjc_add_vm_test(NAME name SCRIPT script.sh
#                   [PROGRAMS target...]      project targets, in the guest's PATH (/test/bin)
#                   [TOOLS program...]        host programs found on PATH (/usr/bin), besides the
#                                             default can-utils (candump cansend cangen canbusload
#                                             canplayer; busybox gives ip, timeout, ...)
#                   [FILES src=dst...]        other files (dst is a guest path)
#                   [KVASER]                  two emulated SJA1000 controllers: can0, can1
#                   [HOST_FS]                 the host's /usr, /etc/alternatives and this
#                                             project's source and build folders, read-only,
#                                             in a root at /host:
#                                             `chroot /host python3 ...` (host programs)
#                   [TIMEOUT seconds]         hard limit of one run, default 60: "VM hung"
#                   [LABELS label...])        more ctest labels besides vm
#   -> ctest vm.<name>, built by the target vm_<name> (in ALL); run it alone with
#      `ctest -L vm -R <name> -V` (the guest log is printed either way).
#
#   tjc_add_vm_run(NAME name SCRIPT script.sh ...same options...)
#   -> no ctest; a target run_vm_<name> that boots the VM and prints its log (benchmarks).
#
# The kernel (linux-image-amd64's dependency, apt-get download) is fetched once per build folder
# into ${TJC_VM_DIR}/kernel at build time. TJC_VM_TESTS=OFF turns the harness off.
include_guard(GLOBAL)

find_program(TJC_QEMU_X86 qemu-system-x86_64)
find_program(TJC_BUSYBOX_STATIC busybox PATHS /bin /usr/bin NO_DEFAULT_PATH)
find_program(TJC_APT_GET apt-get)
find_package(Python3 COMPONENTS Interpreter)
set(tjc_vm_default ON)
if(NOT TJC_QEMU_X86 OR NOT TJC_BUSYBOX_STATIC OR NOT TJC_APT_GET OR NOT Python3_Interpreter_FOUND
   OR TJC_SANITIZE)
  set(tjc_vm_default OFF)
endif()
option(TJC_VM_TESTS "SocketCAN tests in a qemu VM (label vm; needs qemu-system-x86, busybox-static)"
       ${tjc_vm_default})
if(TJC_VM_TESTS AND NOT tjc_vm_default)
  message(WARNING "TJC_VM_TESTS is ON but qemu-system-x86_64, busybox, apt-get or python3 is "
                  "missing (scripts/bootstrap.sh installs them), or TJC_SANITIZE is on")
endif()
if(NOT TJC_VM_TESTS)
  message(STATUS "VM tests (label vm) off: qemu-system-x86/busybox-static missing, sanitizer "
                 "build, or TJC_VM_TESTS=OFF")
endif()

set(TJC_VM_DIR ${PROJECT_BINARY_DIR}/vm CACHE INTERNAL "")
set(TJC_VM_SOURCE_DIR ${PROJECT_SOURCE_DIR}/tests/vm CACHE INTERNAL "")
set(TJC_VM_DEFAULT_TOOLS candump cansend cangen canbusload canplayer)

if(TJC_VM_TESTS AND NOT TARGET tjc_vm_kernel)
  add_custom_command(
    OUTPUT ${TJC_VM_DIR}/kernel/vmlinux
    COMMAND ${TJC_VM_SOURCE_DIR}/fetch_kernel.sh ${TJC_VM_DIR}/kernel ${Python3_EXECUTABLE}
    DEPENDS ${TJC_VM_SOURCE_DIR}/fetch_kernel.sh ${TJC_VM_SOURCE_DIR}/extract_vmlinux.py
    COMMENT "VM tests: fetching Debian's kernel (linux-image-amd64) and its CAN modules"
    VERBATIM)
  add_custom_target(tjc_vm_kernel DEPENDS ${TJC_VM_DIR}/kernel/vmlinux)
endif()

# The parsed VM_* options as an argument list again (everything but NAME).
macro(_tjc_vm_forward out)
  set(${out} SCRIPT ${VM_SCRIPT})
  if(VM_KVASER)
    list(APPEND ${out} KVASER)
  endif()
  if(VM_HOST_FS)
    list(APPEND ${out} HOST_FS)
  endif()
  if(VM_TIMEOUT)
    list(APPEND ${out} TIMEOUT ${VM_TIMEOUT})
  endif()
  foreach(kw PROGRAMS TOOLS FILES LABELS)
    if(VM_${kw})
      list(APPEND ${out} ${kw} ${VM_${kw}})
    endif()
  endforeach()
endmacro()

# The initramfs of one VM image; sets ${out_var} to its path.
function(_tjc_vm_image name out_var)
  cmake_parse_arguments(PARSE_ARGV 2 VM "KVASER;HOST_FS" "SCRIPT;TIMEOUT" "PROGRAMS;TOOLS;FILES;LABELS")
  if(NOT VM_SCRIPT)
    message(FATAL_ERROR "tjc_add_vm_test(${name}): SCRIPT is required")
  endif()
  get_filename_component(script ${VM_SCRIPT} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
  set(initrd ${TJC_VM_DIR}/${name}.initrd.gz)
  set(args --out ${initrd} --modules ${TJC_VM_DIR}/kernel/modules --busybox ${TJC_BUSYBOX_STATIC}
           --init ${TJC_VM_SOURCE_DIR}/init.sh --lib ${TJC_VM_SOURCE_DIR}/lib.sh --script ${script})
  set(deps ${script} ${TJC_VM_SOURCE_DIR}/init.sh ${TJC_VM_SOURCE_DIR}/lib.sh
           ${TJC_VM_SOURCE_DIR}/make_initramfs.py ${TJC_VM_DIR}/kernel/vmlinux)
  foreach(program IN LISTS VM_PROGRAMS)
    list(APPEND args --program $<TARGET_FILE:${program}>)
    list(APPEND deps ${program})
  endforeach()
  foreach(tool IN LISTS TJC_VM_DEFAULT_TOOLS VM_TOOLS)
    list(APPEND args --tool ${tool})
  endforeach()
  if(VM_HOST_FS)  # the host's library paths for the dynamic loader in the chroot
    list(APPEND VM_FILES /etc/ld.so.cache=/host/etc/ld.so.cache)
  endif()
  foreach(file IN LISTS VM_FILES)
    string(REPLACE "=" ";" pair "${file}")
    list(GET pair 0 src)
    get_filename_component(src ${src} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
    list(LENGTH pair n)
    if(n GREATER 1)
      list(GET pair 1 dst)
      list(APPEND args --file ${src}=${dst})
    else()
      list(APPEND args --file ${src})
    endif()
    list(APPEND deps ${src})
  endforeach()
  add_custom_command(
    OUTPUT ${initrd}
    COMMAND ${Python3_EXECUTABLE} ${TJC_VM_SOURCE_DIR}/make_initramfs.py ${args}
    DEPENDS ${deps} tjc_vm_kernel
    COMMENT "VM image ${name}: initramfs with busybox, CAN modules, can-utils and test programs"
    VERBATIM)
  set(${out_var} ${initrd} PARENT_SCOPE)
endfunction()

function(_tjc_vm_command name initrd out_var)
  cmake_parse_arguments(PARSE_ARGV 3 VM "KVASER;HOST_FS" "SCRIPT;TIMEOUT" "PROGRAMS;TOOLS;FILES;LABELS")
  if(NOT VM_TIMEOUT)
    set(VM_TIMEOUT 60)
  endif()
  set(cmd ${TJC_VM_SOURCE_DIR}/run_vm.sh --name ${name} --kernel ${TJC_VM_DIR}/kernel/vmlinux
          --initrd ${initrd} --log ${TJC_VM_DIR}/${name}.log --timeout ${VM_TIMEOUT})
  if(VM_KVASER)
    list(APPEND cmd --kvaser)
  endif()
  if(VM_HOST_FS)
    # /etc/alternatives: the symlinks some libraries are found through (numpy's libblas.so.3).
    list(APPEND cmd --share /usr --share /etc/alternatives --share ${PROJECT_SOURCE_DIR})
    string(FIND "${PROJECT_BINARY_DIR}/" "${PROJECT_SOURCE_DIR}/" at)
    if(NOT at EQUAL 0)
      list(APPEND cmd --share ${PROJECT_BINARY_DIR})
    endif()
  endif()
  set(${out_var} ${cmd} PARENT_SCOPE)
endfunction()

function(tjc_add_vm_test)
  cmake_parse_arguments(PARSE_ARGV 0 VM "KVASER;HOST_FS" "NAME;SCRIPT;TIMEOUT" "PROGRAMS;TOOLS;FILES;LABELS")
  if(NOT TJC_VM_TESTS)
    return()
  endif()
  if(NOT VM_NAME)
    message(FATAL_ERROR "tjc_add_vm_test: NAME is required")
  endif()
  _tjc_vm_forward(fwd)
  _tjc_vm_image(${VM_NAME} initrd ${fwd})
  add_custom_target(vm_${VM_NAME} ALL DEPENDS ${initrd})
  _tjc_vm_command(${VM_NAME} ${initrd} cmd ${fwd})
  if(NOT VM_TIMEOUT)
    set(VM_TIMEOUT 60)
  endif()
  add_test(NAME vm.${VM_NAME} COMMAND ${cmd})
  math(EXPR ctest_timeout "${VM_TIMEOUT} + 20")
  # One VM at a time: two emulators beside the rest of a -j2 run starve each other's guest (the
  # timeouts hold at a 5x slowdown, TJC_VM_SLOWDOWN; no need to test more than that).
  set_tests_properties(vm.${VM_NAME} PROPERTIES LABELS "vm;${VM_LABELS}" TIMEOUT ${ctest_timeout}
                       PROCESSORS 1 RESOURCE_LOCK tjc_vm)
endfunction()

function(tjc_add_vm_run)
  cmake_parse_arguments(PARSE_ARGV 0 VM "KVASER;HOST_FS" "NAME;SCRIPT;TIMEOUT" "PROGRAMS;TOOLS;FILES;LABELS")
  if(NOT TJC_VM_TESTS)
    return()
  endif()
  if(NOT VM_NAME)
    message(FATAL_ERROR "tjc_add_vm_run: NAME is required")
  endif()
  _tjc_vm_forward(fwd)
  _tjc_vm_image(${VM_NAME} initrd ${fwd})
  _tjc_vm_command(${VM_NAME} ${initrd} cmd ${fwd})
  add_custom_target(run_vm_${VM_NAME} COMMAND ${cmd} DEPENDS ${initrd} USES_TERMINAL VERBATIM
                    COMMENT "Booting the VM ${VM_NAME}")
endfunction()
