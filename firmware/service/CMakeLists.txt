# sw_service: what keeps the box's settings whole and its history honest —
# parameter sets (schema, container, two-slot store), the event log and the
# service protocol's frames and messages. No hardware, no threads, no
# science: app wires it to the serial port and the measuring loop.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
get_filename_component(sw_root ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)  # also built alone by fuzz/
set(gen ${CMAKE_BINARY_DIR}/generated)
set(decl ${CMAKE_CURRENT_SOURCE_DIR}/declarations)
add_custom_command(OUTPUT ${gen}/param_schema_decl.hpp
  COMMAND Python3::Interpreter ${sw_root}/tools/gen/service_decl.py schema cpp ${gen}/param_schema_decl.hpp
  DEPENDS ${decl}/param_schema.json ${sw_root}/tools/gen/service_decl.py
  COMMENT "param_schema_decl.hpp from param_schema.json")
add_custom_command(OUTPUT ${gen}/service_decl.hpp
  COMMAND Python3::Interpreter ${sw_root}/tools/gen/service_decl.py protocol cpp ${gen}/service_decl.hpp
  DEPENDS ${decl}/protocol.json ${sw_root}/tools/gen/service_decl.py
  COMMENT "service_decl.hpp from protocol.json")

add_library(sw_service STATIC
  ${gen}/param_schema_decl.hpp
  ${gen}/service_decl.hpp
  src/audit_anchor.cpp
  src/codec.cpp
  src/container.cpp
  src/event_log.cpp
  src/files.cpp
  src/frame.cpp
  src/param_set.cpp
  src/param_store.cpp
  src/schema.cpp
  src/sha256.cpp
)
target_include_directories(sw_service PUBLIC include ${gen})
target_link_libraries(sw_service PUBLIC nlohmann_json::nlohmann_json PRIVATE OpenSSL::Crypto ZLIB::ZLIB sw_warnings sw_cold)
