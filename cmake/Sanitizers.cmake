# SW_SANITIZE: AddressSanitizer + UndefinedBehaviorSanitizer, abort on first report.
# The host-asan preset builds it with clang-14 (the fuzzer's compiler):
# clang compiles this Debug build in 160 s where GCC 12 took 590 s on 2
# cores (GCC's -O0 with both sanitizers), and its UBSan also checks pointer
# overflow, which GCC's does not. Not -O1: clang took 411 s for one Highway
# sweep file at -O1 with ASan (GCC's -O1 and -O2 are as slow).
if(SW_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(SW_SANITIZED)  # tests/unit/draws.hpp
endif()
