// The subcommands of `rotkit`. Each takes the arguments after its name and
// returns the exit code; errors are thrown and mapped to exit codes in main.
#pragma once

namespace rotkit {
namespace cli {

int run_convert(int argc, char** argv);
int run_average(int argc, char** argv);
int run_average_graph(int argc, char** argv);
int run_fit(int argc, char** argv);
int run_still_segments(int argc, char** argv);
int run_interpolate(int argc, char** argv);
int run_generate(int argc, char** argv);
int run_bench(int argc, char** argv);
int run_evaluate(int argc, char** argv);
int run_register(int argc, char** argv);

}  // namespace cli
}  // namespace rotkit
