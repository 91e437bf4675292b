cmake_minimum_required(VERSION 3.20)
project(paplan_consumer LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(paplan REQUIRED)

add_executable(paplan_consumer main.cc)
target_link_libraries(paplan_consumer PRIVATE paplan::scheduler)
