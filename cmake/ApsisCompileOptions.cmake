# Compile options shared by every Apsis target: warnings (as errors by default)
# and the optional ASan/UBSan instrumentation. Generated code does not use it.

if(APSIS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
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
