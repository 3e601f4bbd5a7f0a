# SW_SANITIZE: AddressSanitizer + UndefinedBehaviorSanitizer, abort on first report.
if(SW_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(SW_SANITIZED)  # tests/unit/draws.hpp
endif()
