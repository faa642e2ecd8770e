// The keel command as a function, so that a program of its own can register solvers (or, later,
// problem kinds) and then offer every keel subcommand with them: the `keel` executable is
// `main` calling run(); tests/toy/keel_toy.cpp is the same with a toy solver registered first.
#pragma once

namespace keel::cli {

/// Runs the keel command line on argv (as main would get it) and returns the exit status: 0 on
/// success, 1 on a failed run, 2 on bad input, 3 when a loop's stability is not established.
/// With no subcommand it runs the built-in default, `keel uh60`. `keel bench` handles SIGINT and
/// SIGTERM while it runs; built with MPI, run() initializes and finalizes MPI.
int run(int argc, char** argv);

}  // namespace keel::cli
