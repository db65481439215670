# CMake initial cache for CI's builds (.ci/run passes it with -C): debug information as line
# tables only (-g1), which is what the sanitizers' and valgrind's reports use (functions, files
# and lines), instead of -g's full debug information. Measured with GCC 12 on 2 cores:
# core/src/averaged_dynamics.cpp compiles in 31 s instead of 42 s (25.6 s with none),
# tests/server/service_test.cpp in 11.7 s instead of 13.7 s. Users' builds keep CMake's -g.
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG" CACHE STRING "RelWithDebInfo, line tables only")
