# A separate CMake project that uses an installed keel (cmake --install, then
# -DCMAKE_PREFIX_PATH=<prefix>): the UH-60 min-Psi realization search through keel::studies.
# scripts/check-install.sh builds and runs it in CI.
cmake_minimum_required(VERSION 3.25)
project(keel_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(keel 0.1 REQUIRED)
add_executable(uh60_search uh60_search.cpp)
target_link_libraries(uh60_search PRIVATE keel::studies)
