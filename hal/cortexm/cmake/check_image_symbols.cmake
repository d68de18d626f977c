# cmake -DNM=<nm> -DELF=<image.elf> [-DMAP=<image.map>] [-DCXXFILT=<c++filt>] -P check_image_symbols.cmake
cmake_minimum_required(VERSION 3.25)
#
# Fails (and deletes the ELF, so a stale image cannot be run or flashed) if
# the linked image contains heap, exception or RTTI machinery:
#  - the allocator: malloc, free, realloc, calloc and friends, newlib's
#    reentrant _*_r versions, _sbrk_r;
#  - exceptions: __cxa_allocate_exception, __cxa_throw, __cxa_rethrow,
#    __cxa_begin_catch, __gxx_personality_v0, _Unwind_RaiseException/Resume;
#  - operator new / new[] in any form (_Znw*, _Zna*);
#  - operator delete / delete[] (_Zdl*, _Zda*) unless the symbol sits at the
#    address of one of hal_cortexm's cortexm_delete_trap* functions (see
#    runtime.cpp: vtables reference delete through deleting destructors);
#  - typeinfo objects and names (_ZTI*, _ZTS*): there should be none at all
#    with -fno-rtti and no exceptions, for our types or the library's.
foreach(v NM ELF)
  if(NOT ${v})
    message(FATAL_ERROR "check_image_symbols: ${v} not given")
  endif()
endforeach()

execute_process(COMMAND ${NM} ${ELF} OUTPUT_VARIABLE out RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "check_image_symbols: ${NM} ${ELF} failed (${rc})")
endif()
string(REPLACE "\n" ";" lines "${out}")

set(forbidden_exact
  malloc free realloc calloc memalign aligned_alloc posix_memalign valloc pvalloc
  _malloc_r _free_r _realloc_r _calloc_r _memalign_r _sbrk_r
  __cxa_allocate_exception __cxa_free_exception __cxa_throw __cxa_rethrow
  __cxa_begin_catch __cxa_end_catch __gxx_personality_v0
  _Unwind_RaiseException _Unwind_Resume)

# First pass: the trap addresses.
set(trap_addrs "")
foreach(line IN LISTS lines)
  if(line MATCHES "^([0-9a-fA-F]+) [tTW] (cortexm_delete_trap[a-z_]*)$")
    list(APPEND trap_addrs ${CMAKE_MATCH_1})
  endif()
endforeach()

set(bad "")
foreach(line IN LISTS lines)
  # "<addr> <type> <name>" or "         U <name>" (undefined: weak refs only,
  # in a linked image, but a reference is as bad as a definition).
  if(NOT line MATCHES "^([0-9a-fA-F]*) +([A-Za-z?]) (.+)$")
    continue()
  endif()
  set(addr ${CMAKE_MATCH_1})
  set(name ${CMAKE_MATCH_3})
  set(why "")
  if(name IN_LIST forbidden_exact)
    set(why "heap/exception runtime")
  elseif(name MATCHES "^_Zn[wa]")
    set(why "operator new")
  elseif(name MATCHES "^_Zd[la]")
    if(addr STREQUAL "" OR NOT addr IN_LIST trap_addrs)
      set(why "operator delete that is not hal_cortexm's trap")
    endif()
  elseif(name MATCHES "^_ZT[IS]")
    set(why "typeinfo (RTTI)")
  endif()
  if(why)
    set(pretty "${name}")
    if(CXXFILT AND name MATCHES "^_Z")
      execute_process(COMMAND ${CXXFILT} ${name} OUTPUT_VARIABLE pretty OUTPUT_STRIP_TRAILING_WHITESPACE)
    endif()
    list(APPEND bad "  ${name} (${pretty}): ${why}")
  endif()
endforeach()

if(bad)
  list(JOIN bad "\n" report)
  set(hint "")
  if(MAP AND EXISTS ${MAP})
    set(hint "\nWho pulled them in: the \"Archive member included to satisfy reference by file (symbol)\" table at the top of ${MAP}.")
  endif()
  file(REMOVE ${ELF})
  message(FATAL_ERROR "${ELF}: forbidden symbols in the image (deleted it):\n${report}${hint}")
endif()
message(STATUS "${ELF}: symbol check passed (no heap, exceptions or typeinfo)")
