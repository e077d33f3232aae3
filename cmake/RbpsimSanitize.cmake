# Sanitizer and fuzzing builds (issue 16).
#
#   -DRBPSIM_SANITIZE=address,undefined   ASan + UBSan; every finding aborts (no recovery),
#                                         so a test that trips one fails.
#   -DRBPSIM_SANITIZE=thread              ThreadSanitizer (not combinable with address).
#   -DRBPSIM_FUZZ=ON                      libFuzzer targets under fuzz/ (clang only); the
#                                         whole tree is built with coverage instrumentation
#                                         plus ASan + UBSan unless RBPSIM_SANITIZE says otherwise.
#
# The flags go on every target of the project (add_compile_options), not on the
# prebuilt libraries (Embree, OpenCV, TBB, LibTorch), which stay uninstrumented.
set(RBPSIM_SANITIZE "" CACHE STRING "Comma list passed to -fsanitize= (address,undefined or thread)")
option(RBPSIM_FUZZ "Build the libFuzzer targets under fuzz/ (needs clang)" OFF)

if(RBPSIM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RBPSIM_FUZZ needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14)")
  endif()
  if(NOT RBPSIM_SANITIZE)
    set(RBPSIM_SANITIZE "address,undefined")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

if(RBPSIM_SANITIZE)
  if(RBPSIM_SANITIZE MATCHES "thread" AND RBPSIM_SANITIZE MATCHES "address")
    message(FATAL_ERROR "RBPSIM_SANITIZE: thread and address cannot be combined")
  endif()
  add_compile_options(-fsanitize=${RBPSIM_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=${RBPSIM_SANITIZE})
  if(RBPSIM_SANITIZE MATCHES "undefined")
    # -fsanitize=vptr needs RTTI of every polymorphic base, including those of
    # the uninstrumented prebuilt libraries; a false positive there is no finding.
    add_compile_options(-fno-sanitize=vptr)
    if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
      # No UBSan checks inside Eigen's own functions (why: the file's comment).
      add_compile_options(-fsanitize-ignorelist=${CMAKE_CURRENT_LIST_DIR}/ubsan_ignorelist.txt)
    endif()
  endif()
  message(STATUS "rbpsim: sanitizers ${RBPSIM_SANITIZE}")
endif()
