# A consumer of the installed package: find_package(empc) and link empc::empc.
cmake_minimum_required(VERSION 3.25)
project(empc_consumer LANGUAGES CXX)
find_package(empc 0.1 REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE empc::empc)
target_compile_definitions(consumer PRIVATE EMPC_PACKAGE_VERSION="${empc_VERSION}")
