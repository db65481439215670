# Compile options shared by every Apsis target: warnings (as errors by default)
# and the optional ASan/UBSan instrumentation. Generated code does not use it.

if(APSIS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # GCC 12's flow analysis under -fsanitize reports maybe-uninitialized for std::function moved
  # out of std::optional (a documented class of false positives with sanitizer instrumentation).
  add_compile_options(-Wno-maybe-uninitialized)
endif()

if(APSIS_SANITIZE_THREAD)
  if(APSIS_SANITIZE)
    message(FATAL_ERROR "APSIS_SANITIZE_THREAD and APSIS_SANITIZE cannot be combined")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
  add_compile_options(-Wno-maybe-uninitialized -Wno-tsan)
endif()

if(APSIS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "APSIS_FUZZ needs clang (scripts/fuzz.sh uses clang++-16)")
  endif()
  # Coverage for libFuzzer in every Apsis target, with ASan and UBSan; the fuzz targets link
  # -fsanitize=fuzzer themselves.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

function(apsis_target_options target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast
                                           -Woverloaded-virtual)
  if(APSIS_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
