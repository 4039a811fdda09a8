# cmake -DINPUT=file -DOUTPUT=header -DNAME=identifier -P embed_text.cmake
# Writes OUTPUT, a C++ header that defines `inline constexpr std::string_view NAME` holding the bytes of
# INPUT as one raw string literal. Fails when INPUT contains the literal's closing delimiter.
if(NOT DEFINED INPUT OR NOT DEFINED OUTPUT OR NOT DEFINED NAME)
  message(FATAL_ERROR "embed_text.cmake: INPUT, OUTPUT and NAME are required")
endif()
file(READ "${INPUT}" text)
set(delim "empc_embed")
string(FIND "${text}" ")${delim}\"" pos)
if(NOT pos EQUAL -1)
  message(FATAL_ERROR "${INPUT} contains )${delim}\", the raw-string delimiter of embed_text.cmake")
endif()
get_filename_component(input_name "${INPUT}" NAME)
file(WRITE "${OUTPUT}.tmp"
  "// Generated from ${input_name} by embed_text.cmake at build time: do not edit.\n"
  "#pragma once\n#include <string_view>\n\n"
  "inline constexpr std::string_view ${NAME} = R\"${delim}(${text})${delim}\";\n")
file(RENAME "${OUTPUT}.tmp" "${OUTPUT}")
