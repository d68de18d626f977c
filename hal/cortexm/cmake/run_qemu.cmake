# cmake -DQEMU=<qemu-system-arm> -DTIMEOUT_CMD=<timeout> -DIMAGE=<elf>
#       -DEXPECT=<file> -DEXIT_CODE=<n> -DTIMEOUT=<s> -DICOUNT=<shift|OFF>
#       -P run_qemu.cmake
#
# Runs the image on qemu's mps2-an386 with semihosting (console and exit
# status), then checks: the exit status equals EXIT_CODE, and every line of
# EXPECT (blank lines and lines starting with # skipped) appears as a whole
# output line, in that order; other output lines may come between. A line
# "re:<regex>" matches any output line the CMake regex matches instead.
cmake_minimum_required(VERSION 3.25)
foreach(v QEMU TIMEOUT_CMD IMAGE EXPECT EXIT_CODE TIMEOUT)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_qemu: ${v} not given")
  endif()
endforeach()

set(cmd ${TIMEOUT_CMD} --kill-after=5 ${TIMEOUT}
        ${QEMU} -M mps2-an386 -nographic
        -semihosting-config enable=on,target=native)
if(NOT ICOUNT STREQUAL "OFF" AND NOT ICOUNT STREQUAL "")
  # Deterministic time: 2^ICOUNT ns of virtual time per instruction, no
  # coupling to the host clock (align=off), idle time skipped (sleep=off).
  list(APPEND cmd -icount shift=${ICOUNT},align=off,sleep=off)
endif()
list(APPEND cmd -kernel ${IMAGE})
list(JOIN cmd " " cmd_text)
message("run: ${cmd_text}")

# One stream: qemu 7.2 writes the semihosting console to stderr (when no
# chardev= is given), its serial port and monitor to stdout (-nographic).
execute_process(COMMAND ${cmd}
  INPUT_FILE /dev/null
  OUTPUT_VARIABLE out ERROR_VARIABLE out RESULT_VARIABLE rc)
string(REPLACE "\r" "" out "${out}")
message("---- output ----\n${out}---- end (exit status ${rc}) ----")

set(failures "")
if(rc EQUAL 124 OR rc EQUAL 137)
  list(APPEND failures "timed out after ${TIMEOUT} s (hung image?)")
elseif(NOT rc EQUAL EXIT_CODE)
  list(APPEND failures "exit status ${rc}, expected ${EXIT_CODE}")
endif()

# Lines are taken apart with string(FIND), not CMake lists: output may hold
# ';' or unbalanced '[' that list splitting would mangle.
macro(pop_line text line)
  string(FIND "${${text}}" "\n" nl)
  if(nl EQUAL -1)
    set(${line} "${${text}}")
    set(${text} "")
  else()
    string(SUBSTRING "${${text}}" 0 ${nl} ${line})
    math(EXPR nl "${nl} + 1")
    string(SUBSTRING "${${text}}" ${nl} -1 ${text})
  endif()
endmacro()

file(READ ${EXPECT} want)
set(rest "${out}")
while(NOT want STREQUAL "")
  pop_line(want line)
  if(line STREQUAL "" OR line MATCHES "^#")
    continue()
  endif()
  set(found FALSE)
  while(NOT rest STREQUAL "")
    pop_line(rest g)
    if(line MATCHES "^re:(.*)$")
      if(g MATCHES "${CMAKE_MATCH_1}")
        set(found TRUE)
        break()
      endif()
    elseif(g STREQUAL line)
      set(found TRUE)
      break()
    endif()
  endwhile()
  if(NOT found)
    list(APPEND failures "expected line not found (in order): '${line}'")
    break()
  endif()
endwhile()

if(failures)
  list(JOIN failures "\n  " report)
  message(FATAL_ERROR "FAILED:\n  ${report}")
endif()
message("PASSED")
