# cmake -DQEMU=<qemu-system-arm> -DTIMEOUT_CMD=<timeout> -DIMAGE=<elf>
#       -DEXPECT=<file> -DEXIT_CODE=<n> -DTIMEOUT=<s> -DICOUNT=<shift|OFF>
#       -P run_qemu.cmake
#
# Runs the image on qemu's mps2-an386 with semihosting (console and exit
# status), then checks: the exit status equals EXIT_CODE, and every line of
# EXPECT (blank lines and lines starting with # skipped) appears as a whole
# output line, in that order; other output lines may come between. A line
# "re:<regex>" matches any output line the CMake regex matches instead.
#
# Optional: -DSERIAL_EXPECT=<hexfile> -DSERIAL_OUT=<file>: qemu's serial port
# 0 (UART0) writes to <file> (-serial file:, so nothing of it reaches
# stdout; the monitor is turned off), which must then hold exactly the bytes
# listed in <hexfile> (hex pairs, any whitespace, '#' to end of line a
# comment). -DSEMIHOST_ARGS=arg=a,arg=b: the semihosting command line.
# -DLOAD_FILE=<file> -DLOAD_ADDR=<addr>: the file's bytes in memory at addr.
cmake_minimum_required(VERSION 3.25)
foreach(v QEMU TIMEOUT_CMD IMAGE EXPECT EXIT_CODE TIMEOUT)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_qemu: ${v} not given")
  endif()
endforeach()

set(semihosting enable=on,target=native)
if(SEMIHOST_ARGS)
  string(APPEND semihosting ",${SEMIHOST_ARGS}")
endif()
set(cmd ${TIMEOUT_CMD} --kill-after=5 ${TIMEOUT}
        ${QEMU} -M mps2-an386 -nographic
        -semihosting-config ${semihosting})
if(SERIAL_EXPECT AND NOT SERIAL_OUT)
  message(FATAL_ERROR "run_qemu: SERIAL_EXPECT needs SERIAL_OUT")
endif()
if(SERIAL_OUT)
  file(REMOVE ${SERIAL_OUT})  # a stale file must not pass for this run's
  list(APPEND cmd -serial file:${SERIAL_OUT} -monitor none)
endif()
if(NOT ICOUNT STREQUAL "OFF" AND NOT ICOUNT STREQUAL "")
  # Deterministic time: 2^ICOUNT ns of virtual time per instruction, no
  # coupling to the host clock (align=off), idle time skipped (sleep=off).
  list(APPEND cmd -icount shift=${ICOUNT},align=off,sleep=off)
endif()
if(LOAD_FILE)
  # qemu's generic loader puts the file's bytes at LOAD_ADDR before the image
  # starts (a blob already in the board's non-volatile memory).
  if(NOT EXISTS ${LOAD_FILE} OR NOT LOAD_ADDR)
    message(FATAL_ERROR "run_qemu: LOAD_FILE ${LOAD_FILE} missing, or no LOAD_ADDR")
  endif()
  list(APPEND cmd -device loader,file=${LOAD_FILE},addr=${LOAD_ADDR},force-raw=on)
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

# Serial output: byte for byte. file(READ ... HEX) gives lowercase pairs.
if(SERIAL_EXPECT)
  file(READ ${SERIAL_EXPECT} want_hex)
  string(REGEX REPLACE "#[^\n]*" "" want_hex "${want_hex}")
  string(REGEX REPLACE "[ \t\r\n]" "" want_hex "${want_hex}")
  string(TOLOWER "${want_hex}" want_hex)
  if(NOT want_hex MATCHES "^([0-9a-f][0-9a-f])*$")
    message(FATAL_ERROR "run_qemu: ${SERIAL_EXPECT} is not a list of hex byte pairs")
  endif()
  if(NOT EXISTS ${SERIAL_OUT})
    list(APPEND failures "no serial output file ${SERIAL_OUT}")
  else()
    file(READ ${SERIAL_OUT} got_hex HEX)
    string(LENGTH "${want_hex}" want_n)
    string(LENGTH "${got_hex}" got_n)
    math(EXPR want_n "${want_n} / 2")
    math(EXPR got_n "${got_n} / 2")
    message("serial: ${got_n} bytes (expected ${want_n})")
    if(NOT got_hex STREQUAL want_hex)
      set(i 0)
      while(i LESS want_n AND i LESS got_n)
        math(EXPR at "${i} * 2")
        string(SUBSTRING "${want_hex}" ${at} 2 w)
        string(SUBSTRING "${got_hex}" ${at} 2 g)
        if(NOT w STREQUAL g)
          break()
        endif()
        math(EXPR i "${i} + 1")
      endwhile()
      if(i LESS want_n AND i LESS got_n)
        list(APPEND failures "serial output differs at byte ${i}: 0x${g}, expected 0x${w}")
      else()
        list(APPEND failures "serial output is ${got_n} bytes, expected ${want_n} (equal up to byte ${i})")
      endif()
    endif()
  endif()
endif()

if(failures)
  list(JOIN failures "\n  " report)
  message(FATAL_ERROR "FAILED:\n  ${report}")
endif()
message("PASSED")
