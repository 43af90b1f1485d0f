# A program that embeds gaitsweep through its installed CMake package:
#   cmake -S embed/example -B example-build -DCMAKE_PREFIX_PATH=<gaitsweep's install prefix>
cmake_minimum_required(VERSION 3.22)
project(gaitsweep_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)

find_package(gaitsweep 0.1 REQUIRED)

add_executable(predict_gait predict_gait.cpp)
target_link_libraries(predict_gait PRIVATE gaitsweep::predictor)

add_executable(polish_gait polish_gait.cpp)
target_link_libraries(polish_gait PRIVATE gaitsweep::polish)

add_executable(plan_walk plan_walk.cpp)
target_link_libraries(plan_walk PRIVATE gaitsweep::planner)
