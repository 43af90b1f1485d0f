#pragma once
// The condensed KKT solver as Ipopt's MA27 (libhsl.so, src/ma27.cpp). A program that calls
// gaitsweep_kkt_ma27_available() links the library, so that it is loaded when Ipopt looks
// for libhsl.so and `linear_solver ma27` runs the condensed solver.
extern "C" int gaitsweep_kkt_ma27_available();
