# A downstream project: finds the installed lucent package and links the
# header-only runtime. Built by the CTest case "package.consumer".
cmake_minimum_required(VERSION 3.21)
project(lucent_consumer LANGUAGES CXX)
find_package(lucent 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE lucent::runtime)
