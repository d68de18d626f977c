# Images for the Cortex-M4F under qemu mps2-an386.
#
#   cortexm_add_image(<target> SOURCES <src...> [LIBRARIES <lib...>]
#                     [STACK_SIZE <bytes>])
#     An executable linked with the mps2-an386 linker script and our startup.
#     After linking, the ELF's symbols are checked (no heap, no exception
#     machinery, no typeinfo; check_image_symbols.cmake) -- a violation fails
#     the build and deletes the ELF -- and arm-none-eabi-size is printed.
#     The image lands in ${CMAKE_BINARY_DIR}/bin with a .map beside it.
#
#   cortexm_add_qemu_test(NAME <test> IMAGE <target> EXPECT <file>
#                         [EXIT_CODE <n>] [TIMEOUT <s>] [ICOUNT <shift>|OFF]
#                         [SERIAL_EXPECT <hexfile> | SERIAL_FILE] [SEMIHOST_ARGS <arg...>]
#                         [LOAD_FILE <file> LOAD_ADDR <addr>])
#     Runs the image in qemu-system-arm -M mps2-an386 with semihosting and
#     checks its exit status and that the lines of <file> appear in order in
#     its output (run_qemu.cmake). ICOUNT defaults to 0: see README.md.
#     SERIAL_EXPECT: UART0 (qemu's serial 0) goes to a file
#     (<build dir>/<test>.serial), which must equal the bytes written in hex
#     in <hexfile> exactly. SERIAL_FILE: the same file, not compared (keeps
#     a binary stream off the console). SEMIHOST_ARGS: the semihosting command line
#     (SYS_GET_CMDLINE), joined by spaces; no commas in an argument.

# Paths are taken from the function's own directory: the functions run in
# their callers' directory scopes, where variables set here are not visible.
find_program(CORTEXM_NM NAMES arm-none-eabi-nm REQUIRED)
find_program(CORTEXM_CXXFILT NAMES arm-none-eabi-c++filt)
find_program(CORTEXM_SIZE NAMES ${CMAKE_SIZE} arm-none-eabi-size REQUIRED)
find_program(CORTEXM_QEMU NAMES qemu-system-arm)
find_program(CORTEXM_TIMEOUT NAMES timeout)

function(cortexm_add_image target)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "STACK_SIZE" "SOURCES;LIBRARIES")
  get_filename_component(ld ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/../mps2_an386.ld ABSOLUTE)
  if(NOT arg_STACK_SIZE)
    set(arg_STACK_SIZE 0x8000)  # 32 KiB: room for a few 18x18 float matrices
  endif()
  add_executable(${target} ${arg_SOURCES})
  probe_target(${target})
  target_link_libraries(${target} PRIVATE hal_cortexm_startup hal_cortexm ${arg_LIBRARIES})
  # -nostartfiles: no crt0/crti/crtbegin; Reset_Handler does their work.
  # No --specs: nano.specs would shrink stdio we do not use, and nosys.specs
  # would answer syscalls with a quiet ENOSYS where runtime.cpp fails loudly.
  target_link_options(${target} PRIVATE
    -nostartfiles
    -T${ld}
    -Wl,--defsym=__stack_size__=${arg_STACK_SIZE}
    -Wl,-Map=$<TARGET_FILE:${target}>.map
    -Wl,--print-memory-usage)
  set_target_properties(${target} PROPERTIES
    LINK_DEPENDS ${ld}
    RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  add_custom_command(TARGET ${target} POST_BUILD
    COMMAND ${CMAKE_COMMAND} -DNM=${CORTEXM_NM} -DCXXFILT=${CORTEXM_CXXFILT}
            -DELF=$<TARGET_FILE:${target}> -DMAP=$<TARGET_FILE:${target}>.map
            -P ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/check_image_symbols.cmake
    COMMAND ${CORTEXM_SIZE} $<TARGET_FILE:${target}>
    COMMENT "Checking symbols of ${target} (no heap, no exceptions, no RTTI)"
    VERBATIM)
endfunction()

# cortexm_missing_qemu_test(<name>): without qemu-system-arm (or timeout) a
# qemu test is registered as a failure that says so, not left out: a
# ctest run that skipped the image's tests would pass with them missing.
# scripts/setup.sh installs qemu-system-arm.
function(cortexm_missing_qemu_test name)
  add_test(NAME ${name}
    COMMAND sh -c "echo '${name}: qemu-system-arm or timeout not found at configure time (scripts/setup.sh installs qemu-system-arm; reconfigure)' >&2; exit 1")
  set_tests_properties(${name} PROPERTIES LABELS qemu)
endfunction()

function(cortexm_add_qemu_test)
  cmake_parse_arguments(PARSE_ARGV 0 arg "SERIAL_FILE"
                        "NAME;IMAGE;EXPECT;EXIT_CODE;TIMEOUT;ICOUNT;SERIAL_EXPECT;LOAD_FILE;LOAD_ADDR"
                        "SEMIHOST_ARGS")
  if(NOT DEFINED arg_EXIT_CODE)
    set(arg_EXIT_CODE 0)
  endif()
  if(NOT arg_TIMEOUT)
    set(arg_TIMEOUT 60)
  endif()
  if(NOT DEFINED arg_ICOUNT)
    set(arg_ICOUNT 0)
  endif()
  if(NOT CORTEXM_QEMU OR NOT CORTEXM_TIMEOUT)
    message(WARNING "qemu-system-arm or timeout not found: test ${arg_NAME} registered as a failure")
    cortexm_missing_qemu_test(${arg_NAME})
    return()
  endif()
  set(extra "")
  if(arg_SERIAL_EXPECT)
    list(APPEND extra -DSERIAL_EXPECT=${arg_SERIAL_EXPECT}
                      -DSERIAL_OUT=${CMAKE_CURRENT_BINARY_DIR}/${arg_NAME}.serial)
  elseif(arg_SERIAL_FILE)
    list(APPEND extra -DSERIAL_OUT=${CMAKE_CURRENT_BINARY_DIR}/${arg_NAME}.serial)
  endif()
  if(arg_SEMIHOST_ARGS)
    # qemu's option syntax: ",arg=a,arg=b"; a ';' list would not survive add_test.
    list(TRANSFORM arg_SEMIHOST_ARGS PREPEND "arg=")
    list(JOIN arg_SEMIHOST_ARGS "," semihost_args)
    list(APPEND extra -DSEMIHOST_ARGS=${semihost_args})
  endif()
  if(arg_LOAD_FILE)
    list(APPEND extra -DLOAD_FILE=${arg_LOAD_FILE} -DLOAD_ADDR=${arg_LOAD_ADDR})
  endif()
  add_test(NAME ${arg_NAME}
    COMMAND ${CMAKE_COMMAND}
            -DQEMU=${CORTEXM_QEMU} -DTIMEOUT_CMD=${CORTEXM_TIMEOUT}
            -DIMAGE=$<TARGET_FILE:${arg_IMAGE}> -DEXPECT=${arg_EXPECT}
            -DEXIT_CODE=${arg_EXIT_CODE} -DTIMEOUT=${arg_TIMEOUT} -DICOUNT=${arg_ICOUNT}
            ${extra}
            -P ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/run_qemu.cmake)
  # ctest's own limit is only a backstop behind `timeout` inside the script.
  math(EXPR backstop "${arg_TIMEOUT} + 15")
  set_tests_properties(${arg_NAME} PROPERTIES TIMEOUT ${backstop} LABELS qemu)
endfunction()
